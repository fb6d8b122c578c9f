"""JONSWAP / Pierson-Moskowitz spectra, moments and S(T) against their analytic properties."""

import math

import numpy as np
import pytest
from scipy.special import gamma as gamma_fn

from hoist_estimator.errors import InputError
from hoist_estimator.waves.spectrum import (
    dnv_peak_enhancement,
    jonswap,
    jonswap_normalisation,
    pierson_moskowitz,
    significant_wave_height,
    spectral_moment,
    spectral_moments,
    spectrum_in_period,
)

HS, TP = 2.5, 11.0
WP = 2.0 * math.pi / TP
# Fine and wide grid: the w^-5 tail above 60 wp holds < 1e-7 of m0 and < 0.05 % of m2.
OMEGA = np.linspace(1e-3, 60.0 * WP, 400_001)


@pytest.mark.parametrize("gamma", [1.0, 1.5, 2.0, 3.3, 5.0, 7.0])
def test_exact_normalisation_gives_m0_hs2_over_16(gamma):
    m0 = spectral_moment(OMEGA, jonswap(OMEGA, HS, TP, gamma, exact_m0=True))
    assert m0 == pytest.approx(HS ** 2 / 16.0, rel=1e-3)


@pytest.mark.parametrize("gamma", [1.0, 1.5, 2.0, 3.3, 5.0])
def test_dnv_normalisation_m0_within_1_percent(gamma):
    m0 = spectral_moment(OMEGA, jonswap(OMEGA, HS, TP, gamma))
    assert m0 == pytest.approx(HS ** 2 / 16.0, rel=0.01)


def test_dnv_normalisation_is_approximate_at_gamma_7():
    # 1 - 0.287 ln(gamma) underestimates m0 by ~1.8 % at gamma = 7: documented, not hidden.
    m0 = spectral_moment(OMEGA, jonswap(OMEGA, HS, TP, 7.0))
    err = m0 / (HS ** 2 / 16.0) - 1.0
    assert -0.025 < err < -0.01
    assert jonswap_normalisation(7.0) == pytest.approx(1.0 - 0.287 * math.log(7.0))


@pytest.mark.parametrize("gamma", [1.0, 2.0, 3.3, 7.0])
def test_peak_at_wp(gamma):
    w = np.linspace(0.5 * WP, 2.0 * WP, 150_001)
    s = jonswap(w, HS, TP, gamma)
    assert abs(w[np.argmax(s)] - WP) <= (w[1] - w[0])


def test_gamma_one_equals_pierson_moskowitz_exactly():
    np.testing.assert_array_equal(jonswap(OMEGA, HS, TP, 1.0), pierson_moskowitz(OMEGA, HS, TP))


def test_pierson_moskowitz_formula_at_peak_and_zero():
    # DNV-RP-C205 3.5.5: S_PM(wp) = 5/16 Hs^2 wp^-1 exp(-5/4); S(0) = 0.
    s = pierson_moskowitz([0.0, WP], HS, TP)
    assert s[0] == 0.0
    assert s[1] == pytest.approx(5.0 / 16.0 * HS ** 2 / WP * math.exp(-1.25), rel=1e-12)


def test_pm_moments_match_gamma_function_closed_form():
    # m_n = 5/64 Hs^2 wp^n 1.25^((n-4)/4) Gamma(1 - n/4) (substitute v = 1.25 (wp/w)^4).
    mom = spectral_moments(OMEGA, pierson_moskowitz(OMEGA, HS, TP))
    for n, value in ((0, mom.m0), (1, mom.m1), (2, mom.m2)):
        exact = 5.0 / 64.0 * HS ** 2 * WP ** n * 1.25 ** ((n - 4) / 4.0) * gamma_fn(1.0 - n / 4.0)
        assert value == pytest.approx(exact, rel=5e-3), n
    assert mom.hs == pytest.approx(HS, rel=1e-4)
    assert significant_wave_height(HS ** 2 / 16.0) == pytest.approx(HS)


@pytest.mark.parametrize("gamma", [1.0, 3.3, 5.0])
def test_zero_crossing_period_matches_dnv_tz_over_tp(gamma):
    # DNV-RP-C205 3.5.5.4: Tz/Tp = 0.6673 + 0.05037 g - 0.006230 g^2 + 0.0003341 g^3.
    mom = spectral_moments(OMEGA, jonswap(OMEGA, HS, TP, gamma))
    ratio = 0.6673 + 0.05037 * gamma - 0.006230 * gamma ** 2 + 0.0003341 * gamma ** 3
    assert mom.tm02 / TP == pytest.approx(ratio, rel=0.01)


def test_period_spectrum_preserves_integral():
    w = np.linspace(0.2 * WP, 8.0 * WP, 20_001)
    s = jonswap(w, HS, TP, 3.3)
    period, s_t = spectrum_in_period(w, s)
    assert np.all(np.diff(period) > 0.0)
    assert np.trapezoid(s_t, period) == pytest.approx(np.trapezoid(s, w), rel=1e-3)
    # eq. 2.30 pointwise: S(T) = S(w) 2 pi / T^2 at T = 2 pi / w.
    assert s_t[-1] == pytest.approx(s[0] * 2.0 * math.pi / period[-1] ** 2)


def test_dnv_peak_enhancement_limits():
    assert dnv_peak_enhancement(4.0, 6.0) == 5.0          # Tp/sqrt(Hs) = 3
    assert dnv_peak_enhancement(1.0, 10.0) == 1.0         # 10
    g = dnv_peak_enhancement(4.0, 8.0)                    # 4
    assert g == pytest.approx(math.exp(5.75 - 1.15 * 4.0))


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"hs": -1.0}, "hs"),
        ({"tp": 0.0}, "tp"),
        ({"tp": -3.0}, "tp"),
        ({"gamma": 0.9}, "gamma"),
        ({"hs": float("nan")}, "hs"),
    ],
)
def test_bad_sea_state_rejected(kwargs, match):
    args = {"hs": HS, "tp": TP, "gamma": 3.3} | kwargs
    with pytest.raises(InputError, match=match):
        jonswap(OMEGA[:10], **args)


def test_bad_arrays_rejected():
    with pytest.raises(InputError, match="non-finite"):
        jonswap([0.1, float("nan")], HS, TP)
    with pytest.raises(InputError, match=">= 0"):
        pierson_moskowitz([-0.1, 0.5], HS, TP)
    with pytest.raises(InputError, match="increasing"):
        spectral_moment([0.5, 0.4], [1.0, 1.0])
    with pytest.raises(InputError, match="> 0"):
        spectrum_in_period([0.0, 0.5], [1.0, 1.0])
