"""Vessel RAOs and motions against the wave field's physics; force RAO from cross-spectra."""

import math
import subprocess
import sys

import numpy as np
import pytest

from hoist_estimator.errors import InputError
from hoist_estimator.waves.rao import (
    SemiSubRAO,
    force_rao,
    response_spectrum,
    vessel_motion_from_waves,
)
from hoist_estimator.waves.spectrum import jonswap
from hoist_estimator.waves.synthesis import (
    WaveComponents,
    frequency_grid_for_duration,
    synthesize,
    wave_components,
)

G = 9.81
RAO = SemiSubRAO()


def _w(period):
    return 2 * math.pi / np.atleast_1d(np.asarray(period, dtype=float))


def test_heave_rao_limits_and_resonance():
    # Long waves: follows the surface; the damping lag 2 zeta Tn/T vanishes as T grows.
    assert abs(RAO.heave(_w(1000.0))[0] - 1.0) < 0.01
    assert abs(RAO.heave(_w(10000.0))[0] - 1.0) < 1e-3
    assert np.all(np.abs(RAO.heave(_w([3.0, 4.0]))) < 1e-3)      # short waves: no response
    assert np.all(np.abs(RAO.heave(_w([6.0, 8.0]))) < 0.1)       # small below ~10 s
    periods = np.linspace(12.0, 40.0, 2801)
    mag = np.abs(RAO.heave(_w(periods)))
    t_peak = periods[np.argmax(mag)]
    assert 18.0 < t_peak < 24.0                                 # near the 20 s natural period
    assert 1.2 < mag.max() < 4.0                                # finite, damping-limited


def test_rotations_follow_wave_slope_for_long_waves():
    # Wave field eta = Re(A exp(i (w t - k (x cos b + y sin b)))); REP-103: roll = d eta/dy
    # (port up +), pitch = -d eta/dx (bow down +). Finite differences of the field at the CoG.
    w = _w(20000.0)             # r = Tn/T ~ 0.003: damping lag and dynamics < 1e-3
    k = w[0] ** 2 / G
    a, dx = 1.0, 1e-3
    for beta in (0.3, math.pi / 2, 2.5, math.pi):
        def eta(x, y):
            return a * np.exp(-1j * k * (x * math.cos(beta) + y * math.sin(beta)))
        roll_ref = (eta(0, dx) - eta(0, -dx)) / (2 * dx)
        pitch_ref = -(eta(dx, 0) - eta(-dx, 0)) / (2 * dx)
        np.testing.assert_allclose(RAO.roll(w, beta)[0] * a, roll_ref, rtol=2e-3, atol=1e-9 * k)
        np.testing.assert_allclose(RAO.pitch(w, beta)[0] * a, pitch_ref, rtol=2e-3, atol=1e-9 * k)


def test_rotation_natural_periods():
    periods = np.linspace(30.0, 90.0, 6001)
    roll = np.abs(RAO.roll(_w(periods), math.pi / 2))
    pitch = np.abs(RAO.pitch(_w(periods), math.pi))
    assert 50.0 < periods[np.argmax(roll)] < 60.0
    assert 45.0 < periods[np.argmax(pitch)] < 55.0


@pytest.fixture(scope="module")
def narrow_band():
    # Narrow-band sea (JONSWAP gamma 7, Tp 14 s, band 0.8-1.25 wp) over one return period.
    hs, tp, gamma = 2.0, 14.0, 7.0
    wp = 2 * math.pi / tp
    duration, dt = 3600.0, 0.5
    omega, d_omega = frequency_grid_for_duration(duration, 0.8 * wp, 1.25 * wp)
    waves = wave_components(omega, jonswap(omega, hs, tp, gamma), d_omega, np.random.default_rng(4))
    heading = math.radians(150.0)
    motion = vessel_motion_from_waves(waves, heading, dt, int(duration / dt))
    fine = np.linspace(0.8 * wp, 1.25 * wp, 20_001)
    return dict(hs=hs, tp=tp, gamma=gamma, heading=heading, motion=motion, fine=fine, dt=dt)


@pytest.mark.parametrize("dof", ["heave", "roll", "pitch"])
def test_motion_variance_equals_integral_of_rao_squared_times_spectrum(narrow_band, dof):
    nb = narrow_band
    w = nb["fine"]
    s = jonswap(w, nb["hs"], nb["tp"], nb["gamma"])
    h = RAO.heave(w) if dof == "heave" else getattr(RAO, dof)(w, nb["heading"])
    s_resp = response_spectrum(s, h)                                 # eq. 5.1
    m = nb["motion"]
    for suffix, power in (("", 0), ("_rate", 2), ("_accel", 4)):
        predicted = np.trapezoid(w ** power * s_resp, w)
        assert getattr(m, dof + suffix).var() == pytest.approx(predicted, rel=0.05), suffix


def test_rates_are_time_derivatives():
    # Central differences at dt = 0.05 s (error (w dt)^2/6 < 1e-4 at 10 s) vs the exact rates.
    omega, d_omega = frequency_grid_for_duration(300.0, 0.3, 1.2)
    waves = wave_components(omega, jonswap(omega, 2.0, 10.0), d_omega, np.random.default_rng(8))
    dt = 0.05
    m = vessel_motion_from_waves(waves, math.radians(120.0), dt, 6000)
    for dof in ("heave", "roll", "pitch"):
        x, v, acc = getattr(m, dof), getattr(m, dof + "_rate"), getattr(m, dof + "_accel")
        np.testing.assert_allclose(np.gradient(x, dt)[1:-1], v[1:-1], atol=0.01 * v.std())
        np.testing.assert_allclose(np.gradient(v, dt)[1:-1], acc[1:-1], atol=0.01 * acc.std())
    np.testing.assert_allclose(m.t[:3], [0.0, 0.05, 0.1])


def test_roll_zero_in_head_seas_pitch_zero_in_beam_seas():
    omega, d_omega = frequency_grid_for_duration(600.0, 0.3, 1.5)
    waves = wave_components(omega, jonswap(omega, 2.0, 10.0), d_omega, np.random.default_rng(9))
    head = vessel_motion_from_waves(waves, math.pi, 0.5, 1200)
    beam = vessel_motion_from_waves(waves, math.pi / 2, 0.5, 1200)
    assert np.abs(head.roll).max() < 1e-12 * np.abs(head.pitch).max()
    assert np.abs(beam.pitch).max() < 1e-12 * np.abs(beam.roll).max()
    assert np.abs(head.pitch).max() > 1e-4 and np.abs(beam.roll).max() > 1e-4
    np.testing.assert_allclose(head.heave, beam.heave)


def test_long_wave_motion_equals_wave_elevation():
    # A 2000 s swell: the vessel heaves with the surface (RAO -> 1, phase -> 0).
    waves = WaveComponents(_w(2000.0), np.array([1.5]), np.array([0.4]), np.array([0.001]))
    motion = vessel_motion_from_waves(waves, math.pi, 2.0, 1000)
    eta = synthesize(waves, 2.0, 1000)
    np.testing.assert_allclose(motion.heave, eta, atol=0.01 * 1.5)


def _wave_like_force(seed, n, fs):
    omega, d_omega = frequency_grid_for_duration(n / fs, 0.3, 2.5)
    s = 1e10 * jonswap(omega, 2.0, 9.0)         # a force spectrum [N^2 s/rad], wave-shaped
    comp = wave_components(omega, s, d_omega, np.random.default_rng(seed))
    return synthesize(comp, 1.0 / fs, n)


def test_force_rao_identity_is_one():
    fs = 10.0
    f = _wave_like_force(1, 36_000, fs)
    res = force_rao(f, f, fs)
    ok = np.isfinite(res.rao)
    np.testing.assert_allclose(res.rao[ok], 1.0, rtol=1e-10)
    np.testing.assert_allclose(res.coherence[ok], 1.0, rtol=1e-10)


def test_force_rao_of_scaled_delayed_copy():
    fs, gain, delay = 10.0, 0.8, 5            # measured(t) = 0.8 applied(t - 0.5 s)
    f = _wave_like_force(2, 36_000 + delay, fs)
    applied, measured = f[delay:], gain * f[:-delay]
    res = force_rao(applied, measured, fs)
    band = (res.omega > 0.5) & (res.omega < 1.5)          # where the applied force has energy
    assert np.all(res.coherence[band] > 0.95)
    np.testing.assert_allclose(np.abs(res.rao[band]), gain, rtol=0.02)
    np.testing.assert_allclose(np.angle(res.rao[band]), -res.omega[band] * delay / fs, atol=0.05)


def test_input_validation():
    with pytest.raises(InputError, match="heave_damping_ratio"):
        SemiSubRAO(heave_damping_ratio=1.5)
    with pytest.raises(InputError, match="roll_period"):
        SemiSubRAO(roll_period=-1.0)
    with pytest.raises(InputError, match="heading"):
        RAO.roll(_w(10.0), float("nan"))
    with pytest.raises(InputError, match="same shape"):
        force_rao(np.zeros(1000), np.zeros(999), 10.0)
    with pytest.raises(InputError, match="WaveComponents"):
        vessel_motion_from_waves(np.zeros(3), 0.0, 0.1, 10)


def test_waves_import_no_ros():
    code = ("import sys, hoist_estimator.waves.rao, hoist_estimator.waves.signals; "
            "bad = [m for m in ('rclpy', 'rosbags') if m in sys.modules]; "
            "sys.exit(1 if bad else 0)")
    assert subprocess.run([sys.executable, "-c", code], cwd=".", check=False).returncode == 0
