"""Signal tools against analytic signals: 4 sigma, filters, resampling, log decrement."""

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from hoist_estimator.errors import InputError
from hoist_estimator.waves.signals import (
    bandpass,
    damping_ratio_from_log_decrement,
    log_decrement,
    log_decrement_from_damping_ratio,
    lowpass,
    oscillation_peaks,
    relative_error,
    resample_to_rate,
    sample_and_hold,
    significant_double_amplitude,
    welch_psd,
)
from hoist_estimator.waves.spectrum import spectral_moment


def _amplitude(t, x, f):
    """Least-squares amplitude of the f [Hz] sinusoid in x (with a constant)."""
    a = np.column_stack([np.cos(2 * np.pi * f * t), np.sin(2 * np.pi * f * t), np.ones_like(t)])
    c, *_ = np.linalg.lstsq(a, x, rcond=None)
    return math.hypot(c[0], c[1])


@pytest.mark.parametrize("duration", [100.0, 123.4])   # whole and fractional number of periods
def test_four_sigma_of_sinusoid(duration):
    t = np.arange(0.0, duration, 0.01)
    amp = 3.2
    x = amp * np.sin(2 * np.pi * 0.2 * t + 0.3)
    assert significant_double_amplitude(x) == pytest.approx(4 * amp / math.sqrt(2), rel=0.01)


def test_relative_error_eq_6_2():
    # Thesis eq. 6.2: (sigma_no_friction - sigma_with_friction) / sigma_no_friction * 100 %.
    assert relative_error(80.0, 60.0) == pytest.approx(25.0)
    assert relative_error(80.0, 80.0) == 0.0
    assert relative_error(50.0, 55.0) == pytest.approx(-10.0)
    with pytest.raises(InputError, match="sigma_reference"):
        relative_error(0.0, 1.0)


def test_bandpass_passes_in_band_and_removes_out_of_band():
    fs = 10.0
    t = np.arange(0.0, 2000.0, 1.0 / fs)
    in_band, low, high = 0.15, 0.01, 2.0       # band 0.05-0.5 Hz: periods 2-20 s (thesis 6.3)
    x = 1.0 * np.sin(2 * np.pi * in_band * t) + 1.0 * np.sin(2 * np.pi * low * t + 1.0) \
        + 1.0 * np.sin(2 * np.pi * high * t + 2.0)
    y = bandpass(x, fs, 0.05, 0.5)
    mid = slice(t.size // 4, 3 * t.size // 4)
    assert _amplitude(t[mid], y[mid], in_band) == pytest.approx(1.0, rel=0.01)
    assert _amplitude(t[mid], y[mid], low) < 0.01
    assert _amplitude(t[mid], y[mid], high) < 0.01


def test_lowpass_zero_phase_has_no_lag_causal_has_lag():
    fs = 10.0
    t = np.arange(0.0, 600.0, 1.0 / fs)
    x = np.sin(2 * np.pi * 0.1 * t)
    mid = slice(t.size // 4, 3 * t.size // 4)
    y0 = lowpass(x, fs, 1.0, order=4)
    np.testing.assert_allclose(y0[mid], x[mid], atol=1e-3)
    y1 = lowpass(x, fs, 1.0, order=4, zero_phase=False)
    lag = np.argmax(np.correlate(y1[mid], x[mid], "full")) - (x[mid].size - 1)
    assert lag > 0      # the causal (hardware-like) filter delays the signal


def test_white_noise_psd_level():
    # One-sided PSD of white noise of variance s2 sampled at fs: S = s2 / (pi fs) [u^2 s/rad].
    fs, s2 = 10.0, 4.0
    x = np.random.default_rng(5).normal(0.0, math.sqrt(s2), 200_000)
    omega, s = welch_psd(x, fs)
    inner = (omega > 0.5) & (omega < math.pi * fs - 0.5)
    assert s[inner].mean() == pytest.approx(s2 / (math.pi * fs), rel=0.02)
    assert spectral_moment(omega, s) == pytest.approx(x.var(), rel=0.01)


def test_resampling_antialias_removes_component_above_new_nyquist():
    fs, rate = 10.0, 1.0                         # model at 10 Hz, crane logger at 1 Hz
    t = np.arange(0.0, 1000.0, 1.0 / fs)
    x = np.sin(2 * np.pi * 0.1 * t) + 0.5 * np.sin(2 * np.pi * 0.8 * t)   # 0.8 Hz aliases to 0.2 Hz
    ts, ys = resample_to_rate(x, fs, rate)
    np.testing.assert_allclose(np.diff(ts), 1.0)
    mid = slice(ts.size // 4, 3 * ts.size // 4)
    assert _amplitude(ts[mid], ys[mid], 0.1) == pytest.approx(1.0, rel=0.01)
    assert _amplitude(ts[mid], ys[mid], 0.2) < 0.01 * 0.5
    # Without the anti-alias filter the 0.8 Hz component comes back at 0.2 Hz, full size.
    ta, ya = resample_to_rate(x, fs, rate, antialias=False)
    assert _amplitude(ta[mid], ya[mid], 0.2) == pytest.approx(0.5, rel=0.01)


def test_decimation_takes_latest_sample_and_hold_holds_it():
    fs = 10.0
    x = np.arange(100, dtype=float)              # value = sample index
    t, y = resample_to_rate(x, fs, 3.0, antialias=False)
    assert np.all(t <= np.arange(t.size) / 3.0 + 1e-12)
    assert np.all(np.arange(t.size) / 3.0 < t + 1.0 / fs)
    np.testing.assert_array_equal(y, np.round(t * fs))
    held = sample_and_hold(x, fs, 1.0, antialias=False)
    np.testing.assert_array_equal(held, 10.0 * np.floor(x / 10.0))


def _decay(zeta, wn=2 * math.pi / 5.0, fs=50.0, periods=20, offset=0.0):
    t = np.arange(0.0, periods * 2 * math.pi / wn, 1.0 / fs)
    wd = wn * math.sqrt(1.0 - zeta ** 2)
    return offset + np.exp(-zeta * wn * t) * np.cos(wd * t)


@pytest.mark.parametrize("zeta", [0.005, 0.016, 0.05, 0.1])
def test_log_decrement_of_analytic_decay(zeta):
    exact = 2 * math.pi * zeta / math.sqrt(1 - zeta ** 2)
    x = _decay(zeta)
    for n in (None, 2, 5):       # all peaks / eq. 2.17 with x_i and x_{i+2} / i+5
        delta = log_decrement(x, n=n)
        assert delta == pytest.approx(exact, rel=0.01)
        assert damping_ratio_from_log_decrement(delta) == pytest.approx(zeta, rel=0.01)


def test_log_decrement_about_static_offset():
    x = _decay(0.03, offset=735e3 / 1e3)   # e.g. a hook load oscillating about 735 (kN)
    assert log_decrement(x, equilibrium=735.0) == pytest.approx(
        2 * math.pi * 0.03 / math.sqrt(1 - 0.03 ** 2), rel=0.01)


def test_log_decrement_of_simulated_oscillator():
    # m x'' + b x' + k x = 0 integrated numerically; zeta = b / b_crit, b_crit = 2 sqrt(k m)
    # (thesis eq. 2.11); the decrement must give it back through eq. 2.18.
    m, k = 3.0e5, 4.7e6
    zeta = 0.016
    b = zeta * 2.0 * math.sqrt(k * m)
    fs = 50.0
    t = np.arange(0.0, 60.0, 1.0 / fs)
    sol = solve_ivp(lambda _t, y: [y[1], -(b * y[1] + k * y[0]) / m], (0, t[-1]), [1.0, 0.0],
                    t_eval=t, rtol=1e-10, atol=1e-12, method="DOP853")
    delta = log_decrement(sol.y[0])
    assert damping_ratio_from_log_decrement(delta) == pytest.approx(zeta, rel=0.01)


def test_eq_2_18_thesis_value_and_inverse():
    # Thesis 4.4: delta = 0.1 -> zeta ~ 1.6 %.
    zeta = damping_ratio_from_log_decrement(0.1)
    assert zeta == pytest.approx(0.0159, abs=5e-5)
    for delta in (0.02, 0.1, 0.2, 1.0):
        assert log_decrement_from_damping_ratio(damping_ratio_from_log_decrement(delta)) == \
            pytest.approx(delta, rel=1e-12)
    assert damping_ratio_from_log_decrement(0.0) == 0.0


def test_peaks_are_refined_between_samples():
    fs, f = 4.0, 0.3                 # coarse sampling: peaks fall between samples
    t = np.arange(0.0, 20.0, 1.0 / fs)
    idx, amp = oscillation_peaks(np.cos(2 * np.pi * f * t))
    np.testing.assert_allclose(amp, 1.0, atol=0.02)
    np.testing.assert_allclose(idx / fs * f, np.round(idx / fs * f), atol=0.02)


def test_input_validation():
    with pytest.raises(InputError, match="non-finite"):
        significant_double_amplitude([1.0, float("nan"), 2.0])
    with pytest.raises(InputError, match="fs/2"):
        bandpass(np.zeros(1000), 1.0, 0.1, 0.6)
    with pytest.raises(InputError, match="rate"):
        resample_to_rate(np.zeros(100), 1.0, 2.0)
    with pytest.raises(InputError, match="peaks"):
        log_decrement(np.linspace(0.0, 1.0, 50))
    with pytest.raises(InputError, match="zeta"):
        log_decrement_from_damping_ratio(1.0)
    with pytest.raises(InputError, match="delta"):
        damping_ratio_from_log_decrement(-0.1)
