"""Sea-state spectra (JONSWAP, Pierson-Moskowitz), spectral moments and S(T) (thesis eq. 2.30).

All spectra are one-sided wave-elevation spectral densities in angular frequency,
``S(omega)`` [m^2 s/rad], with ``m0 = integral S d omega`` = variance of the elevation [m^2].
The JONSWAP form is that of DNV-RP-C205 section 3.5.5 (thesis section 6.1 uses JONSWAP sea
states with gamma = 1, i.e. Pierson-Moskowitz)::

    S_PM(w) = 5/16 Hs^2 wp^4 w^-5 exp(-5/4 (w/wp)^-4)
    S_J(w)  = A_gamma S_PM(w) gamma^exp(-0.5 ((w - wp)/(sigma wp))^2)
    A_gamma = 1 - 0.287 ln(gamma),  sigma = 0.07 (w <= wp), 0.09 (w > wp),  wp = 2 pi / Tp

``A_gamma`` is DNV's approximate normalisation: with it m0 equals Hs^2/16 to 0.3 % for
1 <= gamma <= 5 but 1.8 % low at gamma = 7 (measured by quadrature, see the tests);
``exact_m0=True`` replaces it by the exact normalisation computed by quadrature.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from scipy import integrate

from hoist_estimator.errors import InputError
from hoist_estimator.waves import _checks

__all__ = [
    "pierson_moskowitz",
    "jonswap",
    "jonswap_normalisation",
    "dnv_peak_enhancement",
    "spectral_moment",
    "spectral_moments",
    "SpectralMoments",
    "significant_wave_height",
    "spectrum_in_period",
]


def _omega_array(omega: object) -> np.ndarray:
    w = _checks.finite_array("omega", omega)
    if np.any(w < 0.0):
        raise InputError("omega must be >= 0 rad/s")
    return w


def _sea_state(hs: object, tp: object) -> tuple[float, float]:
    hs_ = _checks.nonnegative("hs", hs)
    tp_ = _checks.positive("tp", tp)
    return hs_, tp_


def _pm_unit(w: np.ndarray, wp: float) -> np.ndarray:
    """S_PM / Hs^2 [s/rad], evaluated in log form so that w -> 0 gives 0, not inf*0."""
    out = np.zeros_like(w)
    pos = w > 0.0
    u = w[pos] / wp
    # 5/16 wp^4 w^-5 exp(-5/4 u^-4) = 5/16 / wp * u^-5 exp(-5/4 u^-4)
    with np.errstate(over="ignore"):
        out[pos] = (5.0 / 16.0) / wp * np.exp(-5.0 * np.log(u) - 1.25 * u ** -4.0)
    return out


def pierson_moskowitz(omega: object, hs: float, tp: float) -> np.ndarray:
    """Pierson-Moskowitz spectrum (DNV-RP-C205 3.5.5), the JONSWAP spectrum with gamma = 1.

    Parameters
    ----------
    omega : array_like, shape (n,), [rad/s]
        Angular frequencies, >= 0 (S(0) = 0).
    hs : float, [m]
        Significant wave height, >= 0.
    tp : float, [s]
        Peak period, > 0.

    Returns
    -------
    S : ndarray, shape (n,), [m^2 s/rad]
        One-sided spectral density; its integral over omega is Hs^2/16.

    Raises
    ------
    InputError
        Negative or non-finite ``hs``, ``tp <= 0``, negative or non-finite ``omega``.
    """
    w = _omega_array(omega)
    hs_, tp_ = _sea_state(hs, tp)
    return hs_ ** 2 * _pm_unit(w, 2.0 * math.pi / tp_)


def _check_gamma_sigma(
    gamma: object, sigma_a: object, sigma_b: object
) -> tuple[float, float, float]:
    g = _checks.finite_scalar("gamma", gamma)
    if g < 1.0:
        raise InputError(f"gamma must be >= 1, got {g!r}")
    sa = _checks.positive("sigma_a", sigma_a)
    sb = _checks.positive("sigma_b", sigma_b)
    return g, sa, sb


@lru_cache(maxsize=64)
def _exact_normalisation(gamma: float, sigma_a: float, sigma_b: float) -> float:
    # With u = w/wp: m0 / Hs^2 = 1/16 * integral_0^inf 5 u^-5 exp(-5/4 u^-4) gamma^r(u) du.
    def shape(u: float, sigma: float) -> float:
        r = math.exp(-0.5 * ((u - 1.0) / sigma) ** 2)
        return 5.0 * u ** -5 * math.exp(-1.25 * u ** -4) * gamma ** r

    opts = dict(limit=200, epsabs=0.0, epsrel=1e-12)
    below, _ = integrate.quad(shape, 0.0, 1.0, args=(sigma_a,), **opts)
    above, _ = integrate.quad(shape, 1.0, np.inf, args=(sigma_b,), **opts)
    return 1.0 / (below + above)


def jonswap_normalisation(
    gamma: float, *, sigma_a: float = 0.07, sigma_b: float = 0.09, exact: bool = False
) -> float:
    """Normalising factor A_gamma of the JONSWAP spectrum (DNV-RP-C205 3.5.5).

    Parameters
    ----------
    gamma : float, [-]
        Peak-enhancement factor, >= 1.
    sigma_a, sigma_b : float, [-]
        Spectral width parameters below and above the peak (DNV: 0.07, 0.09).
    exact : bool
        False: DNV's ``1 - 0.287 ln(gamma)``. True: the factor that makes m0 = Hs^2/16
        exactly, by quadrature of the unnormalised shape (cached per gamma).

    Returns
    -------
    A_gamma : float, [-]
    """
    g, sa, sb = _check_gamma_sigma(gamma, sigma_a, sigma_b)
    if exact:
        return _exact_normalisation(g, sa, sb)
    return 1.0 - 0.287 * math.log(g)


def jonswap(
    omega: object,
    hs: float,
    tp: float,
    gamma: float = 3.3,
    *,
    sigma_a: float = 0.07,
    sigma_b: float = 0.09,
    exact_m0: bool = False,
) -> np.ndarray:
    """JONSWAP spectrum S_J(omega) of DNV-RP-C205 section 3.5.5 (thesis section 6.1).

    ``S_J = A_gamma S_PM gamma^exp(-0.5 ((w - wp)/(sigma wp))^2)``; gamma = 1 gives the
    Pierson-Moskowitz spectrum exactly.

    Parameters
    ----------
    omega : array_like, shape (n,), [rad/s]
        Angular frequencies, >= 0.
    hs : float, [m]
        Significant wave height, >= 0.
    tp : float, [s]
        Peak period, > 0 (wp = 2 pi / tp).
    gamma : float, [-]
        Peak-enhancement factor, >= 1 (DNV recommends 1 <= gamma <= 7; see
        :func:`dnv_peak_enhancement`). 3.3 is the mean JONSWAP value.
    sigma_a, sigma_b : float, [-]
        Spectral width parameters for w <= wp and w > wp.
    exact_m0 : bool
        Use the exact normalisation (m0 = Hs^2/16) instead of DNV's 1 - 0.287 ln(gamma).

    Returns
    -------
    S : ndarray, shape (n,), [m^2 s/rad]

    Raises
    ------
    InputError
        Negative ``hs``, ``tp <= 0``, ``gamma < 1``, non-positive sigmas, bad ``omega``.
    """
    w = _omega_array(omega)
    hs_, tp_ = _sea_state(hs, tp)
    g, sa, sb = _check_gamma_sigma(gamma, sigma_a, sigma_b)
    wp = 2.0 * math.pi / tp_
    a_gamma = jonswap_normalisation(g, sigma_a=sa, sigma_b=sb, exact=exact_m0)
    sigma = np.where(w <= wp, sa, sb)
    peak = g ** np.exp(-0.5 * ((w - wp) / (sigma * wp)) ** 2)
    return a_gamma * hs_ ** 2 * _pm_unit(w, wp) * peak


def dnv_peak_enhancement(hs: float, tp: float) -> float:
    """Peak-enhancement factor gamma recommended by DNV-RP-C205 3.5.5.5 when none is known.

    gamma = 5 for Tp/sqrt(Hs) <= 3.6; exp(5.75 - 1.15 Tp/sqrt(Hs)) for 3.6 < Tp/sqrt(Hs) < 5;
    1 for Tp/sqrt(Hs) >= 5 (Tp in s, Hs in m).

    Parameters
    ----------
    hs : float, [m]
        Significant wave height, > 0.
    tp : float, [s]
        Peak period, > 0.

    Returns
    -------
    gamma : float, [-], in [1, 5]
    """
    hs_ = _checks.positive("hs", hs)
    tp_ = _checks.positive("tp", tp)
    ratio = tp_ / math.sqrt(hs_)
    if ratio <= 3.6:
        return 5.0
    if ratio < 5.0:
        return math.exp(5.75 - 1.15 * ratio)
    return 1.0


def _spectrum_pair(omega: object, s: object) -> tuple[np.ndarray, np.ndarray]:
    w = _omega_array(omega)
    s_ = _checks.finite_array("S", s)
    _checks.same_shape("omega", w, "S", s_)
    _checks.increasing("omega", w)
    if w.size < 2:
        raise InputError("omega must have at least 2 entries to integrate")
    return w, s_


def spectral_moment(omega: object, s: object, order: int = 0) -> float:
    """Spectral moment m_n = integral omega^n S(omega) d omega (trapezoidal rule).

    Parameters
    ----------
    omega : array_like, shape (n,), [rad/s]
        Strictly increasing angular frequencies, >= 0.
    s : array_like, shape (n,), [u^2 s/rad]
        One-sided spectral density of a quantity in units u (u = m for wave elevation).
    order : int
        Moment order n >= 0.

    Returns
    -------
    m_n : float, [u^2 (rad/s)^n]
        m0 is the variance of the quantity.
    """
    w, s_ = _spectrum_pair(omega, s)
    if isinstance(order, bool) or not isinstance(order, (int, np.integer)) or order < 0:
        raise InputError(f"order must be an integer >= 0, got {order!r}")
    return float(integrate.trapezoid(w ** int(order) * s_, w))


@dataclass(frozen=True)
class SpectralMoments:
    """Moments m0, m1, m2 of a one-sided spectrum and the sea-state parameters they give.

    Attributes
    ----------
    m0 : float, [u^2]
        Variance.
    m1 : float, [u^2 rad/s]
    m2 : float, [u^2 (rad/s)^2]
    """

    m0: float
    m1: float
    m2: float

    @property
    def hs(self) -> float:
        """Significant height (spectral) Hm0 = 4 sqrt(m0) [u]."""
        return 4.0 * math.sqrt(self.m0)

    @property
    def tm01(self) -> float:
        """Mean period T1 = 2 pi m0/m1 [s] (inf if m1 = 0)."""
        return 2.0 * math.pi * self.m0 / self.m1 if self.m1 > 0.0 else math.inf

    @property
    def tm02(self) -> float:
        """Mean zero-up-crossing period Tz = 2 pi sqrt(m0/m2) [s] (inf if m2 = 0)."""
        return 2.0 * math.pi * math.sqrt(self.m0 / self.m2) if self.m2 > 0.0 else math.inf


def spectral_moments(omega: object, s: object) -> SpectralMoments:
    """Moments m0, m1, m2 of a one-sided spectrum (trapezoidal rule).

    Parameters
    ----------
    omega : array_like, shape (n,), [rad/s]
        Strictly increasing angular frequencies, >= 0.
    s : array_like, shape (n,), [u^2 s/rad]

    Returns
    -------
    SpectralMoments
    """
    w, s_ = _spectrum_pair(omega, s)
    return SpectralMoments(
        m0=float(integrate.trapezoid(s_, w)),
        m1=float(integrate.trapezoid(w * s_, w)),
        m2=float(integrate.trapezoid(w ** 2 * s_, w)),
    )


def significant_wave_height(m0: float) -> float:
    """Significant wave height Hs = Hm0 = 4 sqrt(m0).

    Parameters
    ----------
    m0 : float, [m^2]
        Zeroth spectral moment (variance of the elevation), >= 0.

    Returns
    -------
    hs : float, [m]
    """
    return 4.0 * math.sqrt(_checks.nonnegative("m0", m0))


def spectrum_in_period(omega: object, s: object) -> tuple[np.ndarray, np.ndarray]:
    """Spectral density over period, S(T) = S(omega) 2 pi / T^2 (thesis eq. 2.30).

    The factor is |d omega / d T| with omega = 2 pi / T, so integral S(T) dT = m0.

    Parameters
    ----------
    omega : array_like, shape (n,), [rad/s]
        Strictly increasing angular frequencies, > 0.
    s : array_like, shape (n,), [u^2 s/rad]
        S(omega).

    Returns
    -------
    T : ndarray, shape (n,), [s]
        Periods 2 pi / omega, increasing (the input order reversed).
    S_T : ndarray, shape (n,), [u^2/s]
        S(T) = S(omega) 2 pi / T^2, density per second of period (u^2 s/rad x rad/s^2).
    """
    w, s_ = _spectrum_pair(omega, s)
    if w[0] <= 0.0:
        raise InputError("omega must be > 0 to convert to periods")
    period = 2.0 * math.pi / w
    s_t = s_ * 2.0 * math.pi / period ** 2
    return period[::-1].copy(), s_t[::-1].copy()
