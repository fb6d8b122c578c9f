"""Residual tests on synthetic signals with known answers (no model runs)."""
from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import signal

from hoist_estimator.diagnosis.residual_tests import (DEFAULT_BANDS_HZ, amplitude_dependence,
                                                      by_segment, input_cross_correlation,
                                                      load_level_dependence, pin_pair,
                                                      psd_bands,
                                                      segment_labels_between_operations,
                                                      whiteness)
from hoist_estimator.errors import InputError
from hoist_estimator.simulation.sensors import first_order_lowpass


def _ar1(rng: np.random.Generator, n: int, phi: float) -> np.ndarray:
    return signal.lfilter([1.0], [1.0, -phi], rng.normal(size=n))


# --- whiteness -----------------------------------------------------------------------------------


def test_white_noise_is_white_at_its_nominal_false_positive_rate():
    """Ljung-Box at alpha = 0.05 on 200 white series: the rejections are Binomial(200, 0.05)
    (mean 10, sd 3.1); accept 3..20, and the p-values are uniform (KS)."""
    from scipy import stats
    p = []
    for seed in range(200):
        e = np.random.default_rng(seed).normal(5.0, 3.0, 1000)   # mean is removed
        p.append(whiteness(e, 20).p_value)
    p = np.array(p)
    assert 3 <= np.sum(p < 0.05) <= 20
    assert stats.kstest(p, "uniform").pvalue > 0.01


def test_ar1_is_not_white_and_its_autocorrelation_is_phi_to_the_k():
    e = _ar1(np.random.default_rng(1), 4000, 0.5)
    w = whiteness(e, 10)
    assert w.significant and w.p_value < 1e-10
    # r_k of an AR(1) is phi^k; sampling error ~ 1/sqrt(n) = 0.016
    np.testing.assert_allclose(w.autocorrelation[:4], 0.5 ** np.arange(1, 5), atol=0.05)
    assert w.bound_95 == pytest.approx(1.96 / math.sqrt(4000))


def test_whiteness_refuses_bad_input():
    with pytest.raises(InputError, match="max_lag"):
        whiteness(np.zeros(10), 10)
    with pytest.raises(InputError, match="non-finite"):
        whiteness(np.array([0.0, np.nan, 1.0, 2.0]), 1)


# --- cross-correlation with the inputs -----------------------------------------------------------


def test_delayed_input_in_the_residual_shows_at_its_lag():
    """e = 0.3 u(t - 7) + white noise, u a coloured AR(1) input: the peak is at lag +7 with
    rho = 0.3 std(u) / std(e); an unrelated input is not significant."""
    rng = np.random.default_rng(2)
    n, d = 6000, 7
    u = _ar1(rng, n + d, 0.8)
    other = _ar1(rng, n, 0.95)
    noise = rng.normal(size=n)
    e = 0.3 * u[:n] + noise                 # e_t = 0.3 x_{t-d} with x_t = u[t + d]
    x = u[d:]
    res = input_cross_correlation(e, {"heave": x, "roll": other}, 30, fs=10.0)
    h = res["heave"]
    assert h.significant and h.lag_at_max == d and h.lag_at_max_s == pytest.approx(0.7)
    expected = 0.3 * x.std() / e.std()
    assert h.max_abs_rho == pytest.approx(expected, rel=0.1)
    assert not res["roll"].significant
    assert res.significant and res.strongest.name == "heave"
    assert res.n_comparisons == 2 * 61


def test_coloured_residual_and_coloured_input_are_not_falsely_correlated():
    """Two independent narrow-band series correlate by chance far beyond 1.96/sqrt(n); the
    Bartlett-widened familywise bound keeps the false alarms near alpha (here: <= 4 of 40),
    the plain white bound does not."""
    hits, hits_white = 0, 0
    for seed in range(40):
        rng = np.random.default_rng(100 + seed)
        e = _ar1(rng, 3000, 0.97)
        u = _ar1(rng, 3000, 0.97)
        hits += input_cross_correlation(e, {"u": u}, 20).significant
        hits_white += input_cross_correlation(e, {"u": u}, 20, colored=False).significant
    assert hits <= 4
    assert hits_white >= 15


# --- power per band ------------------------------------------------------------------------------


def test_psd_ratio_of_a_twice_amplified_copy_is_four_in_every_band():
    rng = np.random.default_rng(3)
    fs = 10.0
    x = _ar1(rng, 12000, 0.9) + rng.normal(size=12000)
    r = psd_bands(2.0 * x, x, fs)
    assert r.bands_hz.shape == (len(DEFAULT_BANDS_HZ), 2)
    np.testing.assert_allclose(r.ratio, 4.0, rtol=1e-9)
    assert np.all(r.significant_bands)
    # residual = x: its band power is the predicted one
    np.testing.assert_allclose(r.power_residual, r.power_predicted, rtol=1e-9)
    # the same signal: ratio 1, nothing significant
    same = psd_bands(x, x, fs)
    np.testing.assert_allclose(same.ratio, 1.0)
    assert not same.significant


def test_psd_ratio_of_a_first_order_lowpass_follows_its_gain():
    """White input through tau y' + y = x: the band ratio is the band mean of
    |H|^2 = 1 / (1 + (2 pi f tau)^2) (white input: uniform weights), within 5 %."""
    fs, tau = 50.0, 0.5
    n = 2 ** 17
    t = np.arange(n) / fs
    x = np.random.default_rng(4).normal(size=n)
    y = first_order_lowpass(t, x, tau)
    bands = ((0.05, 0.1), (0.1, 0.2), (0.2, 0.5), (0.5, 1.0), (1.0, 2.5), (2.5, 5.0))
    r = psd_bands(y, x, fs, bands)
    for (lo, hi), ratio in zip(bands, r.ratio):
        f = r.f_hz[(r.f_hz >= lo) & (r.f_hz <= hi)]
        h2 = np.mean(1.0 / (1.0 + (2 * np.pi * f * tau) ** 2))
        assert ratio == pytest.approx(h2, rel=0.05), (lo, hi)
    assert r.ratio[-1] < 0.02 < r.ratio[0]
    assert np.all(np.diff(r.ratio) < 0)


def test_psd_noise_floor_is_removed_from_the_ratio():
    """measured = predicted + white noise of known std: ratio 1 in every band once the
    expected noise power is removed, and nothing significant."""
    rng = np.random.default_rng(5)
    fs = 10.0
    x = 10.0 * _ar1(rng, 2 ** 15, 0.9)
    m = x + rng.normal(0.0, 2.0, x.size)
    r = psd_bands(m, x, fs, noise_std=2.0)
    np.testing.assert_allclose(r.ratio, 1.0, atol=0.1)
    assert not r.significant
    np.testing.assert_allclose(r.power_residual, r.power_noise, rtol=0.2)


# --- pin pair ------------------------------------------------------------------------------------


def test_two_sinusoids_30_degrees_apart():
    fs = 10.0
    t = np.arange(0.0, 600.0, 1.0 / fs)
    rng = np.random.default_rng(6)
    f0 = 0.1
    p1 = np.sin(2 * np.pi * f0 * t) + 0.05 * rng.normal(size=t.size)
    p2 = 0.8 * np.sin(2 * np.pi * f0 * t + math.radians(30.0)) + 0.05 * rng.normal(size=t.size)
    r = pin_pair(p1, p2, fs, (0.05, 0.15))
    assert r.measured.phase_deg == pytest.approx(30.0, abs=1.0)
    assert r.measured.gain == pytest.approx(0.8, rel=0.02)
    assert r.measured.coherence > 0.95
    assert r.significant                      # vs in-phase, equal pins
    # the model predicts the same relation: nothing to report
    m1 = np.sin(2 * np.pi * f0 * t)
    m2 = 0.8 * np.sin(2 * np.pi * f0 * t + math.radians(30.0))
    r2 = pin_pair(p1, p2, fs, (0.05, 0.15), p1_model=m1, p2_model=m2)
    assert abs(r2.phase_difference_deg) < 1.0 and r2.gain_ratio == pytest.approx(1.0, rel=0.02)
    assert not r2.significant
    # the model predicts in-phase equal pins: the phase and the gain stand out
    r3 = pin_pair(p1, p2, fs, (0.05, 0.15), p1_model=m1, p2_model=m1.copy())
    assert r3.phase_difference_deg == pytest.approx(30.0, abs=1.0)
    assert r3.gain_ratio == pytest.approx(0.8, rel=0.02)
    assert r3.significant


def test_pin_pair_of_a_pure_delay_in_broadband_noise():
    """p2 = p1 delayed by 0.2 s: phase -360 f d (band-averaged), gain 1."""
    fs, d = 10.0, 2
    x = np.random.default_rng(7).normal(size=20000 + d)
    p1, p2 = x[d:], x[:-d]
    r = pin_pair(p1, p2, fs, (0.2, 0.3))
    assert r.measured.phase_deg == pytest.approx(-360.0 * 0.25 * d / fs, abs=2.0)
    assert r.measured.gain == pytest.approx(1.0, rel=0.03)


# --- segments ------------------------------------------------------------------------------------


def test_labels_between_operations():
    mode = np.array([0, 0, 1, 1, 0, 0, 0, 2, 0, 2, 2, 0])
    np.testing.assert_array_equal(segment_labels_between_operations(mode),
                                  [0, 0, -1, -1, 1, 1, 1, -1, 2, -1, -1, 3])
    np.testing.assert_array_equal(segment_labels_between_operations(np.array([1, 0])), [-1, 1])


def test_by_segment_finds_a_step_after_an_operation_and_not_in_noise():
    """An offset of 0.5 sigma in the idle stretch after the 2nd operation (friction step)
    on an AR(1) residual: significant, the means right; without the step: not significant."""
    rng = np.random.default_rng(8)
    mode = np.zeros(6000, dtype=int)
    mode[1000:1100] = 1
    mode[3000:3100] = 2
    lab = segment_labels_between_operations(mode)
    e = _ar1(rng, mode.size, 0.5) / math.sqrt(1 / (1 - 0.25))
    r0 = by_segment(e, lab, ignore=(-1,))
    assert not r0.significant
    e1 = e + 0.5 * (lab == 2)
    r1 = by_segment(e1, lab, ignore=(-1,))
    assert r1.significant
    np.testing.assert_array_equal(r1.labels, [0, 1, 2])
    assert r1.of(2)[0] - r1.of(1)[0] == pytest.approx(0.5, abs=0.15)
    assert r1.of(2)[2] == 2900
    # the AR(1) widens the standard errors: long-run/plain variance (1 + phi)/(1 - phi) = 3
    se_iid = r1.std / np.sqrt(r1.count)
    np.testing.assert_allclose(r1.mean_se / se_iid, math.sqrt(3.0), rtol=0.2)


# --- amplitude and load level --------------------------------------------------------------------


def test_saturation_gives_a_negative_amplitude_slope_and_a_linear_gain_none():
    rng = np.random.default_rng(9)
    p = _ar1(rng, 20000, 0.9)
    p /= p.std()
    noise = 0.1 * rng.normal(size=p.size)
    sat = amplitude_dependence(np.tanh(p) + noise, p)
    assert sat.significant and sat.slope < -0.2
    assert np.all(np.diff(sat.gain) < 0)              # gain falls bin by bin
    lin = amplitude_dependence(0.8 * p + noise, p)
    assert not lin.significant
    assert abs(lin.slope) < 3 * lin.slope_se
    np.testing.assert_allclose(lin.gain, 0.8, atol=0.03)
    # by envelope (running RMS over 50 samples) the saturation shows too
    env = amplitude_dependence(np.tanh(p) + noise, p, window=50)
    assert env.significant and env.slope < 0


def test_load_level_slope_of_a_scale_error():
    """residual = (scale - 1) x level + noise: the slope is scale - 1."""
    rng = np.random.default_rng(10)
    level = 7e5 + 3e4 * _ar1(rng, 5000, 0.99) / 7.0
    e = 0.02 * (level - level.mean()) + 2000.0 * rng.normal(size=level.size)
    r = load_level_dependence(e, level)
    assert r.significant and r.slope == pytest.approx(0.02, rel=0.15)
    assert np.all(np.diff(r.mean) > 0)
    r0 = load_level_dependence(2000.0 * rng.normal(size=level.size), level)
    assert abs(r0.slope) < 4 * r0.slope_se
