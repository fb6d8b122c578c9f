"""Random-phase synthesis: variance = m0, Welch PSD = target, seeds, return period, kernels."""

import math

import numpy as np
import pytest

from hoist_estimator.errors import InputError
from hoist_estimator.waves import synthesis
from hoist_estimator.waves.signals import welch_psd
from hoist_estimator.waves.spectrum import jonswap, spectral_moment
from hoist_estimator.waves.synthesis import (
    WaveComponents,
    evaluate,
    frequency_grid,
    frequency_grid_for_duration,
    n_components_for_duration,
    return_period,
    synthesize,
    wave_components,
)

HS, TP, GAMMA = 2.0, 10.0, 3.3
WP = 2.0 * math.pi / TP
BAND = (0.5 * WP, 5.0 * WP)           # holds 99.8 % of m0
DURATION, FS = 3 * 3600.0, 10.0       # 3 h at 10 Hz


def _m0_continuous():
    w = np.linspace(1e-3, 60.0 * WP, 400_001)
    return spectral_moment(w, jonswap(w, HS, TP, GAMMA))


@pytest.fixture(scope="module")
def long_record():
    omega, d_omega = frequency_grid_for_duration(DURATION, *BAND)
    s = jonswap(omega, HS, TP, GAMMA)
    comp = wave_components(omega, s, d_omega, np.random.default_rng(2017))
    return comp, synthesize(comp, 1.0 / FS, int(DURATION * FS))


def test_long_record_variance_equals_m0(long_record):
    comp, x = long_record
    assert x.size == 108_000
    assert x.var() == pytest.approx(_m0_continuous(), rel=0.03)      # measured -0.13 %
    # Orthogonal components over one return period: variance = sum a_k^2/2 to rounding.
    assert x.var() == pytest.approx(comp.variance, rel=1e-6)


def test_welch_psd_integrates_to_variance(long_record):
    _, x = long_record
    omega, s = welch_psd(x, FS)
    assert spectral_moment(omega, s) == pytest.approx(x.var(), rel=0.01)


def test_welch_psd_matches_target_near_peak(long_record):
    # Tolerance: 5 % on the band 0.8-1.2 wp, 10 % on three sub-bands (Welch with ~60 segments
    # of 410 s: ~4 % scatter per sub-band, Hann smoothing over 0.015 rad/s).
    _, x = long_record
    omega, s = welch_psd(x, FS)
    target = jonswap(omega, HS, TP, GAMMA)
    for lo, hi, tol in ((0.8, 1.2, 0.05), (0.8, 0.95, 0.10), (0.95, 1.05, 0.10), (1.05, 1.2, 0.10)):
        sel = (omega > lo * WP) & (omega < hi * WP)
        ratio = np.trapezoid(s[sel], omega[sel]) / np.trapezoid(target[sel], omega[sel])
        assert ratio == pytest.approx(1.0, abs=tol), (lo, hi)


def _short(seed, jitter_seed=None):
    rng_jitter = None if jitter_seed is None else np.random.default_rng(jitter_seed)
    omega, d_omega = frequency_grid(0.3, 2.0, 200, rng_jitter)
    s = jonswap(omega, HS, TP, GAMMA)
    comp = wave_components(omega, s, d_omega, np.random.default_rng(seed))
    return synthesize(comp, 0.1, 3000)


def test_same_seed_identical_different_seed_differs():
    np.testing.assert_array_equal(_short(7), _short(7))
    a, b = _short(7), _short(8)
    assert np.corrcoef(a, b)[0, 1] < 0.5
    assert not np.allclose(a, b)


def test_equidistant_grid_repeats_after_return_period_jittered_does_not():
    omega, d_omega = frequency_grid(0.3, 2.0, 100)
    t_rep = return_period(d_omega[0])
    assert t_rep == pytest.approx(2.0 * math.pi * 100 / 1.7)
    s = jonswap(omega, HS, TP, GAMMA)
    comp = wave_components(omega, s, d_omega, np.random.default_rng(1))
    t = np.linspace(0.0, 600.0, 6001)
    x0, x1 = evaluate(comp, t), evaluate(comp, t + t_rep)
    np.testing.assert_allclose(x1, x0, atol=1e-9 * np.abs(x0).max())

    rng = np.random.default_rng(1)
    omega_j, d_omega_j = frequency_grid(0.3, 2.0, 100, rng)
    comp_j = wave_components(omega_j, jonswap(omega_j, HS, TP, GAMMA), d_omega_j, rng)
    y0, y1 = evaluate(comp_j, t), evaluate(comp_j, t + t_rep)
    assert abs(np.corrcoef(y0, y1)[0, 1]) < 0.3


def test_grid_for_duration_has_return_period_equal_to_duration():
    omega, d_omega = frequency_grid_for_duration(900.0, 0.3, 2.0)
    assert return_period(d_omega[0]) == pytest.approx(900.0)
    assert np.all((omega >= 0.3) & (omega <= 2.0))
    comp = wave_components(omega, jonswap(omega, HS, TP, GAMMA), d_omega, np.random.default_rng(3))
    t = np.linspace(0.0, 100.0, 1001)
    np.testing.assert_allclose(evaluate(comp, t + 900.0), evaluate(comp, t), atol=1e-9)
    assert n_components_for_duration(900.0, 0.3, 2.0) == math.ceil(900.0 * 1.7 / (2 * math.pi))


def test_jittered_grid_variance_unbiased_over_seeds():
    # Jittered (aperiodic) records scatter around m0 (~2 % over 3 h); their mean does not.
    # 1 Hz is enough here: the band ends at 0.5 wp..4 wp = 0.4 Hz < Nyquist.
    band = (0.5 * WP, 4.0 * WP)
    n = n_components_for_duration(DURATION, *band)
    ratios = []
    for seed in range(8):
        rng = np.random.default_rng(seed)
        omega, d_omega = frequency_grid(*band, n, rng)
        comp = wave_components(omega, jonswap(omega, HS, TP, GAMMA), d_omega, rng)
        ratios.append(synthesize(comp, 1.0, int(DURATION)).var() / comp.variance)
    ratios = np.array(ratios)
    assert abs(ratios.mean() - 1.0) < 0.015
    assert np.all(np.abs(ratios - 1.0) < 0.08)


# 1000: 6 frequency chunks x 2 block groups, last block partial; 1 << 20: one of each.
@pytest.mark.parametrize("block_elements", [1000, 1 << 20])
def test_block_synthesis_matches_direct_cosine_sum(monkeypatch, block_elements):
    monkeypatch.setattr(synthesis, "_BLOCK_ELEMENTS", block_elements)
    rng = np.random.default_rng(11)
    omega = np.sort(rng.uniform(0.2, 3.0, 37))
    comp = WaveComponents(omega, rng.uniform(0, 1, 37), rng.uniform(0, 6.3, 37), np.full(37, 0.05))
    dt, n, t0 = 0.07, 20_001, 1.0e4
    t = t0 + np.arange(n) * dt
    # Obviously correct references: x = sum a cos(w t + phi) and its exact derivatives.
    arg = np.outer(t, comp.omega) + comp.phase
    ref = [
        (np.cos(arg) * comp.amplitude).sum(axis=1),
        (-np.sin(arg) * comp.amplitude * comp.omega).sum(axis=1),
        (-np.cos(arg) * comp.amplitude * comp.omega ** 2).sum(axis=1),
    ]
    for p in range(3):
        np.testing.assert_allclose(synthesize(comp, dt, n, t0=t0, derivative=p), ref[p], atol=1e-9)
        np.testing.assert_allclose(evaluate(comp, t, derivative=p), ref[p], atol=1e-9)


def test_input_validation():
    omega, d_omega = frequency_grid(0.3, 2.0, 10)
    s = jonswap(omega, HS, TP)
    with pytest.raises(InputError, match="Generator"):
        wave_components(omega, s, d_omega, 42)
    with pytest.raises(InputError, match=">= 0"):
        wave_components(omega, -s, d_omega, np.random.default_rng(0))
    with pytest.raises(InputError, match="omega_max"):
        frequency_grid(2.0, 1.0, 10)
    with pytest.raises(InputError, match="n_components"):
        frequency_grid(0.3, 2.0, 0)
    comp = wave_components(omega, s, d_omega, np.random.default_rng(0))
    with pytest.raises(InputError, match="dt"):
        synthesize(comp, 0.0, 10)
    with pytest.raises(InputError, match="derivative"):
        synthesize(comp, 0.1, 10, derivative=3)
