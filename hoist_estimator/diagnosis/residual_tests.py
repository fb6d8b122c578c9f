"""Residual tests: where do the model's predicted pin readings and the measured ones disagree?

Plain numpy/scipy on uniformly sampled arrays (no model runs), in the system-identification
tradition (L. Ljung, *System Identification: Theory for the User*, 2nd ed. 1999, 16.6 "Model
validation and residual analysis"): a model that explains the data leaves a residual that is
white and uncorrelated with past inputs. The tests say in which respect it is not:

============================  =============================================================
:func:`whiteness`             autocorrelation, Ljung-Box portmanteau test
:func:`input_cross_correlation`  cross-correlation with the inputs (winch speed, heave, ...)
:func:`psd_bands`             measured vs predicted power per frequency band (Welch)
:func:`pin_pair`              coherence, phase and gain of pin 1 -> pin 2, data vs model
:func:`by_segment`            residual mean per label (winch mode, idle stretch index)
:func:`amplitude_dependence`  measured/predicted gain vs fluctuation size (log-log slope)
:func:`load_level_dependence`  residual vs load level (slope)
============================  =============================================================

Every test returns a small frozen dataclass with its statistic, a p-value or threshold and a
boolean ``significant`` (at level ``alpha``, default 0.05). The residuals of a crane model are
rarely white, so tests of a mean or a slope use the long-run (heteroscedasticity and
autocorrelation consistent, HAC) variance of Newey & West (1987, Econometrica 55(3) 703-708)
with a Bartlett kernel of ``hac_lags`` lags (default ``ceil(sqrt(n))``) instead of the i.i.d.
variance, and the cross-correlation bound uses Bartlett's formula for the variance of a
sample cross-correlation (Box, Jenkins & Reinsel, *Time Series Analysis*, 4th ed., 11.1.3).

Units: the tests take any consistent unit (pin forces in N in the diagnosis); powers come in
that unit squared, power spectral densities in unit^2/Hz.
"""
from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
from scipy import signal, stats

from hoist_estimator.errors import InputError

__all__ = [
    "DEFAULT_BANDS_HZ",
    "Whiteness",
    "whiteness",
    "InputCorrelation",
    "CrossCorrelation",
    "input_cross_correlation",
    "PsdBands",
    "psd_bands",
    "PairStats",
    "PinPair",
    "pin_pair",
    "SegmentStats",
    "by_segment",
    "segment_labels_between_operations",
    "AmplitudeDependence",
    "amplitude_dependence",
    "LoadLevelDependence",
    "load_level_dependence",
]

#: Frequency bands [Hz] of :func:`psd_bands`: below the wave band (slow drift, pendulum
#: swing 15-20 s), the wave band split at the typical peak periods (25-8 s), the heave and
#: roll modes of the load on the hoist wires (~1 s), the block and sling modes, up to the
#: Nyquist frequency of the 10 Hz load pins (config ``pins.rate_hz``). Bands above fs/2 are
#: reported as NaN.
DEFAULT_BANDS_HZ: tuple[tuple[float, float], ...] = (
    (0.02, 0.05), (0.05, 0.08), (0.08, 0.12), (0.12, 0.2), (0.2, 0.5), (0.5, 1.0), (1.0, 2.5),
    (2.5, 5.0))


# ---------------------------------------------------------------------------------------------
# helpers
# ---------------------------------------------------------------------------------------------


def _series(x: object, name: str, min_n: int = 3) -> np.ndarray:
    a = np.asarray(x, dtype=float)
    if a.ndim != 1:
        raise InputError(f"{name} must be one-dimensional, got shape {a.shape}")
    if a.size < min_n:
        raise InputError(f"{name} needs at least {min_n} samples, got {a.size}")
    if not np.all(np.isfinite(a)):
        raise InputError(f"{name} has non-finite values (NaN or inf)")
    return a


def _same_length(*arrays: tuple[np.ndarray, str]) -> None:
    n = arrays[0][0].size
    for a, name in arrays[1:]:
        if a.size != n:
            raise InputError(f"{name} has {a.size} samples, {arrays[0][1]} {n}")


def _autocorrelation(x: np.ndarray, max_lag: int) -> np.ndarray:
    """Sample autocorrelation ``r_k = sum_t x_t x_{t+k} / sum_t x_t^2``, k = 0..max_lag, of a
    zero-mean series (the biased estimator of Box-Jenkins; FFT)."""
    n = x.size
    nfft = 1 << int(math.ceil(math.log2(2 * n - 1)))
    f = np.fft.rfft(x, nfft)
    acf = np.fft.irfft(f * np.conj(f), nfft)[:max_lag + 1]
    d = acf[0]
    return acf / d if d > 0 else np.zeros(max_lag + 1)


def _hac_lags(n: int, hac_lags: int | None) -> int:
    if hac_lags is None:
        return int(min(n - 1, math.ceil(math.sqrt(n))))
    if hac_lags < 0:
        raise InputError(f"hac_lags must be >= 0, got {hac_lags}")
    return int(min(n - 1, hac_lags))


def _long_run_variance(u: np.ndarray, lags: int) -> float:
    """Newey-West long-run variance of a zero-mean series:
    ``gamma_0 + 2 sum_{l=1}^{L} (1 - l/(L+1)) gamma_l``, ``gamma_l = sum_t u_t u_{t-l} / n``
    (Bartlett kernel; never negative)."""
    n = u.size
    nfft = 1 << int(math.ceil(math.log2(2 * n - 1)))
    f = np.fft.rfft(u, nfft)
    g = np.fft.irfft(f * np.conj(f), nfft)[:lags + 1] / n
    w = 1.0 - np.arange(1, lags + 1) / (lags + 1.0)
    return float(max(g[0] + 2.0 * np.sum(w * g[1:]), 0.0))


def _welch_settings(n: int, fs: float, resolution_hz: float, nperseg: int | None
                    ) -> tuple[int, int]:
    if nperseg is None:
        want = int(2 ** math.ceil(math.log2(max(fs / resolution_hz, 8.0))))
        nperseg = min(n, want)
    nperseg = int(min(max(nperseg, 8), n))
    return nperseg, nperseg // 2


def _welch_dof_per_bin(n: int, nperseg: int, noverlap: int) -> tuple[float, np.ndarray]:
    """Equivalent degrees of freedom of one Welch (Hann) PSD bin, and the correlation of the
    power estimates of bins j = 0, 1, 2, ... apart.

    ``nu = 2 K / (1 + 2 sum_{m=1}^{K-1} (1 - m/K) rho_m^2)``, K segments, ``rho_m =
    sum_t h_t h_{t+mS}`` for the unit-energy window h at shift S (Percival & Walden,
    *Spectral Analysis for Physical Applications*, 1993, eq. 292b); the bin correlation of a
    white (locally flat) spectrum is ``c_j = |sum_t h_t^2 exp(-2 pi i j t / N)|^2``
    (ibid. 6.6; Hann: c_1 = 4/9, c_2 = 1/36).
    """
    h = signal.get_window("hann", nperseg)
    step = nperseg - noverlap
    k = 1 + (n - nperseg) // step
    hn = h / math.sqrt(np.sum(h * h))
    s = 0.0
    for m in range(1, k):
        if m * step >= nperseg:
            break
        rho = float(np.sum(hn[:nperseg - m * step] * hn[m * step:]))
        s += (1.0 - m / k) * rho * rho
    nu = 2.0 * k / (1.0 + 2.0 * s)
    c = np.abs(np.fft.fft(hn * hn)[:8]) ** 2
    return nu, c


def _band_mask(f: np.ndarray, lo: float, hi: float) -> np.ndarray:
    return (f >= lo) & (f <= hi)


def _band_dof(nu_bin: float, bin_corr: np.ndarray, n_bins: int) -> float:
    """Degrees of freedom of a sum of ``n_bins`` adjacent Welch bins:
    ``nu M / (1 + 2 sum_{j=1}^{M-1} (1 - j/M) c_j)`` (equal bin powers assumed)."""
    m = int(n_bins)
    j = np.arange(1, min(m, bin_corr.size))
    denom = 1.0 + 2.0 * float(np.sum((1.0 - j / m) * bin_corr[j]))
    return nu_bin * m / denom


# ---------------------------------------------------------------------------------------------
# whiteness
# ---------------------------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class Whiteness:
    """Result of :func:`whiteness`.

    Attributes
    ----------
    lags : ndarray of int, shape (max_lag,)
        1..max_lag [samples].
    autocorrelation : ndarray, shape (max_lag,)
        Normalised autocorrelation r_k of the mean-removed residual [-].
    bound_95 : float
        1.96 / sqrt(n): the 95 % band of one r_k of a white series.
    q_statistic : float
        Ljung-Box ``Q = n (n + 2) sum_{k=1}^{h} r_k^2 / (n - k)``.
    dof : int
        ``h - n_fitted_params``; Q ~ chi2(dof) for a white residual.
    p_value : float
    n : int
    significant : bool
        ``p_value < alpha``: the residual is not white.
    """

    lags: np.ndarray
    autocorrelation: np.ndarray
    bound_95: float
    q_statistic: float
    dof: int
    p_value: float
    n: int
    significant: bool


def whiteness(residual: np.ndarray, max_lag: int, *, n_fitted_params: int = 0,
              alpha: float = 0.05) -> Whiteness:
    """Is the residual white? Ljung-Box portmanteau test on its autocorrelation.

    The mean is removed; ``r_k = sum_t e_t e_{t+k} / sum_t e_t^2`` (k = 1..h, h = max_lag);
    ``Q = n (n + 2) sum_k r_k^2 / (n - k)`` is chi-square with ``h - n_fitted_params`` degrees
    of freedom for a white series (G. M. Ljung & G. E. P. Box, "On a measure of lack of fit in
    time series models", Biometrika 65(2), 1978, 297-303).

    Parameters
    ----------
    residual : ndarray, shape (n,)
        Uniformly sampled residual (any unit).
    max_lag : int
        h, the number of lags tested [samples] (1 <= h < n).
    n_fitted_params : int
        Parameters fitted on this same residual (reduce the degrees of freedom).
    alpha : float
        Significance level.

    Returns
    -------
    Whiteness
    """
    e = _series(residual, "residual")
    n = e.size
    h = int(max_lag)
    if not 1 <= h < n:
        raise InputError(f"max_lag must be in [1, {n - 1}], got {max_lag}")
    dof = h - int(n_fitted_params)
    if dof < 1:
        raise InputError(f"max_lag {h} leaves no degrees of freedom after {n_fitted_params} "
                         "fitted parameters")
    r = _autocorrelation(e - e.mean(), h)[1:]
    k = np.arange(1, h + 1)
    q = float(n * (n + 2.0) * np.sum(r * r / (n - k)))
    p = float(stats.chi2.sf(q, dof))
    return Whiteness(k, r, 1.96 / math.sqrt(n), q, dof, p, n, bool(p < alpha))


# ---------------------------------------------------------------------------------------------
# cross-correlation with the inputs
# ---------------------------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class InputCorrelation:
    """Cross-correlation of the residual with one input (:func:`input_cross_correlation`).

    Attributes
    ----------
    name : str
    lags : ndarray of int, shape (2 L + 1,)
        -L..L [samples]; lag tau > 0: the residual at t goes with the input at t - tau
        (the input leads).
    rho : ndarray, shape (2 L + 1,)
        ``rho(tau) = sum_t e_t u_{t-tau} / sqrt(sum e^2 sum u^2)`` (means removed) [-].
    max_abs_rho : float
    lag_at_max : int
        Lag of the largest |rho| [samples].
    lag_at_max_s : float
        The same in seconds (NaN without ``fs``).
    bound_95 : float
        1.96 / sqrt(n): the per-lag 95 % band for a white residual independent of the input.
    threshold : float
        The familywise bound |rho| is compared with (see :func:`input_cross_correlation`).
    bartlett_factor : float
        ``sqrt(sum_k r_e(k) r_u(k))`` (>= 1): how much the residual's and the input's own
        correlation widen the null distribution.
    p_value : float
        Familywise (Bonferroni) p-value of ``max_abs_rho``.
    significant : bool
        ``max_abs_rho > threshold``.
    """

    name: str
    lags: np.ndarray
    rho: np.ndarray
    max_abs_rho: float
    lag_at_max: int
    lag_at_max_s: float
    bound_95: float
    threshold: float
    bartlett_factor: float
    p_value: float
    significant: bool


@dataclass(frozen=True, eq=False)
class CrossCorrelation:
    """Result of :func:`input_cross_correlation`.

    Attributes
    ----------
    inputs : tuple of InputCorrelation
        One per input, in the order given.
    n : int
        Samples.
    n_comparisons : int
        Inputs x lags covered by the familywise bound.
    significant : bool
        Any input significant.
    """

    inputs: tuple[InputCorrelation, ...]
    n: int
    n_comparisons: int
    significant: bool

    def __getitem__(self, name: str) -> InputCorrelation:
        for r in self.inputs:
            if r.name == name:
                return r
        raise KeyError(f"no input {name!r}; have {', '.join(r.name for r in self.inputs)}")

    @property
    def strongest(self) -> InputCorrelation:
        """The input with the largest ``max_abs_rho / threshold``."""
        return max(self.inputs, key=lambda r: r.max_abs_rho / r.threshold)


def input_cross_correlation(residual: np.ndarray, inputs: Mapping[str, np.ndarray],
                            max_lag: int, *, fs: float | None = None, alpha: float = 0.05,
                            colored: bool = True, bartlett_lags: int | None = None,
                            ) -> CrossCorrelation:
    """Does the residual still depend on an input? Normalised cross-correlation over lags.

    For each input u: ``rho(tau) = sum_t e_t u_{t-tau} / sqrt(sum e^2 sum u^2)``, means
    removed, tau = -L..L (Ljung 1999, 16.6: for a model that explains the data the residual
    is uncorrelated with past inputs; correlation at negative lags points at feedback or a
    timing error).

    The per-lag 95 % band of a white residual independent of u is 1.96 / sqrt(n). The largest
    |rho| of m = (inputs x lags) comparisons is judged against the familywise (Bonferroni)
    bound ``z_{1 - alpha / (2 m)} s / sqrt(n)``: with m = 7 x 101 and alpha = 0.05 that is
    about 3.8 / sqrt(n), so a single input crossing it is not the one-in-twenty lag that
    crosses 1.96 / sqrt(n) by chance. With ``colored`` (default) ``s^2 = max(1, sum_{|k| <=
    K} r_e(k) r_u(k))`` (Bartlett's formula for the variance of a sample cross-correlation
    of two independent series; Box, Jenkins & Reinsel, 11.1.3): a residual that is not white
    correlates by chance with a narrow-band input such as heave much more than 1.96 /
    sqrt(n) suggests; without, s = 1 (white residual assumed).

    Parameters
    ----------
    residual : ndarray, shape (n,)
    inputs : mapping of str to ndarray, shape (n,)
        The inputs on the residual's time grid (winch speed, heave, roll, pitch, rates).
    max_lag : int
        L [samples].
    fs : float, optional
        Sample rate [Hz], for ``lag_at_max_s``.
    alpha : float
        Familywise significance level.
    colored : bool
        Widen the bound by Bartlett's factor (see above).
    bartlett_lags : int, optional
        K (default ``min(n - 1, max(L, n // 10))``).

    Returns
    -------
    CrossCorrelation
    """
    e = _series(residual, "residual")
    n = e.size
    L = int(max_lag)
    if not 0 <= L < n:
        raise InputError(f"max_lag must be in [0, {n - 1}], got {max_lag}")
    if not inputs:
        raise InputError("input_cross_correlation needs at least one input")
    e = e - e.mean()
    se = math.sqrt(float(np.sum(e * e)))
    K = int(min(n - 1, max(L, n // 10))) if bartlett_lags is None else int(min(n - 1,
                                                                               bartlett_lags))
    re = _autocorrelation(e, K) if colored else None
    m = len(inputs) * (2 * L + 1)
    z = float(stats.norm.isf(alpha / (2.0 * m)))
    lags_all = signal.correlation_lags(n, n)
    sel = (lags_all >= -L) & (lags_all <= L)
    out = []
    for name, u in inputs.items():
        u = _series(u, f"input {name!r}")
        _same_length((e, "residual"), (u, f"input {name!r}"))
        u = u - u.mean()
        su = math.sqrt(float(np.sum(u * u)))
        lags = lags_all[sel]
        if se == 0.0 or su == 0.0:
            rho = np.zeros(lags.size)
        else:
            rho = signal.correlate(e, u, mode="full", method="fft")[sel] / (se * su)
        factor = 1.0
        if colored and se > 0.0 and su > 0.0:
            ru = _autocorrelation(u, K)
            s2 = re[0] * ru[0] + 2.0 * float(np.sum(re[1:] * ru[1:]))
            factor = math.sqrt(max(1.0, s2))
        i = int(np.argmax(np.abs(rho)))
        mx = float(abs(rho[i]))
        thr = z * factor / math.sqrt(n)
        p = float(min(1.0, 2.0 * m * stats.norm.sf(mx * math.sqrt(n) / factor)))
        out.append(InputCorrelation(
            name, lags, rho, mx, int(lags[i]),
            float(lags[i] / fs) if fs else float("nan"), 1.96 / math.sqrt(n), thr, factor, p,
            bool(mx > thr)))
    return CrossCorrelation(tuple(out), n, m, any(r.significant for r in out))


# ---------------------------------------------------------------------------------------------
# power per frequency band
# ---------------------------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class PsdBands:
    """Result of :func:`psd_bands`. Band arrays have shape (n_bands,); NaN for a band beyond
    fs/2 or without a Welch bin.

    Attributes
    ----------
    f_hz : ndarray, shape (n_f,)
        Welch frequencies [Hz].
    psd_measured, psd_predicted, psd_residual : ndarray, shape (n_f,)
        One-sided PSDs of the mean-removed measured and predicted signals and of the residual
        measured - predicted [unit^2/Hz].
    bands_hz : ndarray, shape (n_bands, 2)
    power_measured, power_predicted, power_residual : ndarray
        Band powers (PSD summed over the band's bins times the bin width) [unit^2].
    power_noise : ndarray
        White measurement noise expected in the band's bins, ``noise_std^2 n_bins df /
        (fs / 2)`` [unit^2] (0 without ``noise_std``).
    ratio : ndarray
        ``(power_measured - power_noise) / power_predicted`` [-]: < 1 where the model has
        energy the data lacks, > 1 the reverse. Meaningful where ``snr`` >> 1.
    snr : ndarray
        ``power_predicted / power_noise`` (inf without ``noise_std``) [-].
    gain : ndarray
        ``|S_pm| / S_pp``: the coherent gain predicted -> measured in the band (H1 estimate,
        not biased by measurement noise) [-]. Attenuation the model misses: gain < 1 at high
        coherence; extra energy the model lacks: ratio > 1 at gain ~ 1.
    phase_deg : ndarray
        ``angle(S_pm)`` [deg]: < 0 when the measurement lags the prediction.
    coherence : ndarray
        Band coherence ``|S_pm|^2 / (S_pp S_mm)`` [-].
    gain_rel_se : ndarray
        Relative standard error of ``gain`` (Bendat & Piersol eq. 9.90), also the phase's
        standard error in rad.
    dof : ndarray
        Approximate equivalent degrees of freedom of each band estimate (Welch EDOF of a bin
        times the number of bins, reduced by the correlation of adjacent Hann bins).
    p_ratio : ndarray
        Two-sided p of ``power_measured / (power_predicted + power_noise)`` under F(dof, dof)
        (the two estimates treated as independent: conservative).
    p_gain : ndarray
        p of the transfer predicted -> measured being 1 (gain 1, phase 0):
        ``F = (dof - 2)/2 |H - 1|^2 coh / ((1 - coh) |H|^2)`` ~ F(2, dof - 2) (the confidence
        region of the H1 estimate, Bendat & Piersol eq. 9.93 with n_d = dof / 2); a missed
        attenuation or a delay both show here.
    p_residual : ndarray
        One-sided p of ``power_residual / power_noise`` under chi2(dof)/dof: residual power
        above the noise floor (NaN without ``noise_std``).
    p_value : ndarray
        Per band: the smallest of the available p's times their number (Bonferroni).
    significant_bands : ndarray of bool
        ``p_value < alpha / n_bands`` (Bonferroni over the bands).
    significant : bool
        Any band significant.
    """

    f_hz: np.ndarray
    psd_measured: np.ndarray
    psd_predicted: np.ndarray
    psd_residual: np.ndarray
    bands_hz: np.ndarray
    power_measured: np.ndarray
    power_predicted: np.ndarray
    power_residual: np.ndarray
    power_noise: np.ndarray
    ratio: np.ndarray
    snr: np.ndarray
    gain: np.ndarray
    phase_deg: np.ndarray
    coherence: np.ndarray
    gain_rel_se: np.ndarray
    dof: np.ndarray
    p_ratio: np.ndarray
    p_gain: np.ndarray
    p_residual: np.ndarray
    p_value: np.ndarray
    significant_bands: np.ndarray
    significant: bool


def psd_bands(measured: np.ndarray, predicted: np.ndarray, fs: float,
              bands: Sequence[tuple[float, float]] = DEFAULT_BANDS_HZ, *,
              noise_std: float = 0.0, resolution_hz: float = 0.01,
              nperseg: int | None = None, alpha: float = 0.05) -> PsdBands:
    """Measured vs predicted power per frequency band (Welch PSDs of the dynamic parts).

    Welch (Hann window, 50 % overlap, segments of ``nperseg`` samples: by default the power of
    two giving a resolution of at most ``resolution_hz``, or the whole record if shorter) of
    ``measured - mean``, ``predicted - mean`` and ``measured - predicted``
    (:func:`scipy.signal.welch`, one-sided, unit^2/Hz), and the cross-spectrum predicted ->
    measured (:func:`scipy.signal.csd`). Band quantities sum the bins with
    ``f_lo <= f <= f_hi``. Three tests per band (see :class:`PsdBands`): the power ratio
    (F), the coherent transfer being 1 (F, Bendat & Piersol) and, with ``noise_std``, the
    residual power above the noise floor (chi-square).

    Parameters
    ----------
    measured, predicted : ndarray, shape (n,)
        Uniformly sampled signals (e.g. pin readings [N]).
    fs : float
        Sample rate [Hz].
    bands : sequence of (f_lo, f_hi)
        Bands [Hz].
    noise_std : float
        Standard deviation of the white measurement noise on ``measured`` (config
        ``pins.noise_std_N``; 0: unknown).
    resolution_hz : float
        Wanted frequency resolution [Hz] (default 0.01 Hz: 3 bins in the 0.02-0.05 Hz band).
    nperseg : int, optional
        Welch segment length [samples] (overrides ``resolution_hz``).
    alpha : float

    Returns
    -------
    PsdBands
    """
    x = _series(measured, "measured", 8)
    y = _series(predicted, "predicted", 8)
    _same_length((x, "measured"), (y, "predicted"))
    if not (math.isfinite(fs) and fs > 0):
        raise InputError(f"fs must be > 0 Hz, got {fs}")
    if not noise_std >= 0.0:
        raise InputError(f"noise_std must be >= 0, got {noise_std}")
    seg, ov = _welch_settings(x.size, fs, resolution_hz, nperseg)
    kw = dict(fs=fs, window="hann", nperseg=seg, noverlap=ov, detrend="constant")
    xd, yd = x - x.mean(), y - y.mean()
    f, px = signal.welch(xd, **kw)
    _, py = signal.welch(yd, **kw)
    _, pyx = signal.csd(yd, xd, **kw)
    r = xd - yd
    _, pr = signal.welch(r, **kw)
    df = float(f[1] - f[0])
    nu_bin, bin_corr = _welch_dof_per_bin(x.size, seg, ov)
    b = np.asarray(bands, dtype=float).reshape(-1, 2)
    nb = b.shape[0]
    cols = {k: np.full(nb, np.nan) for k in (
        "pm", "pp", "pres", "pn", "ratio", "snr", "gain", "phase", "coh", "gse", "dof",
        "p_ratio", "p_gain", "p_res", "p")}
    for i, (lo, hi) in enumerate(b):
        if not 0.0 <= lo < hi:
            raise InputError(f"band {i} must have 0 <= f_lo < f_hi, got ({lo}, {hi})")
        mask = _band_mask(f, lo, hi)
        if hi > fs / 2.0 + 1e-12 or not mask.any():
            continue
        pm = float(np.sum(px[mask]) * df)
        pp = float(np.sum(py[mask]) * df)
        pn = noise_std ** 2 * float(mask.sum()) * df / (fs / 2.0)
        s = complex(np.sum(pyx[mask]) * df)
        nu = _band_dof(nu_bin, bin_corr, int(mask.sum()))
        c = cols
        c["pm"][i], c["pp"][i], c["pn"][i], c["dof"][i] = pm, pp, pn, nu
        c["pres"][i] = float(np.sum(pr[mask]) * df)
        c["snr"][i] = pp / pn if pn > 0 else math.inf
        c["ratio"][i] = (pm - pn) / pp if pp > 0 else np.nan
        ps = []
        if pm > 0 and pp + pn > 0:
            cdf = stats.f.cdf(pm / (pp + pn), nu, nu)
            c["p_ratio"][i] = float(min(1.0, 2.0 * min(cdf, 1.0 - cdf)))
            ps.append(c["p_ratio"][i])
        if pp > 0 and pm > 0 and abs(s) > 0:
            coh = min(1.0, abs(s) ** 2 / (pp * pm))
            se = math.sqrt(max(1.0 - coh, 0.0)) / (math.sqrt(coh) * math.sqrt(nu))
            c["gain"][i], c["coh"][i], c["gse"][i] = abs(s) / pp, coh, se
            c["phase"][i] = math.degrees(math.atan2(s.imag, s.real))
            h = s / pp
            if coh < 1.0 and nu > 2.0:
                # H = 1 (gain 1, phase 0): Bendat & Piersol's confidence region of H1,
                # (nu - 2)/2 |H^ - H|^2 g^2 / ((1 - g^2) |H^|^2) ~ F(2, nu - 2)
                fstat = (nu - 2.0) / 2.0 * abs(h - 1.0) ** 2 * coh / ((1.0 - coh) * abs(h) ** 2)
                c["p_gain"][i] = float(stats.f.sf(fstat, 2.0, nu - 2.0))
                ps.append(c["p_gain"][i])
        if pn > 0:
            c["p_res"][i] = float(stats.chi2.sf(c["pres"][i] / pn * nu, nu))
            ps.append(c["p_res"][i])
        if ps:
            c["p"][i] = min(1.0, min(ps) * len(ps))
    pval = cols["p"]
    n_valid = max(1, int(np.sum(np.isfinite(pval))))
    sig = np.isfinite(pval) & (pval < alpha / n_valid)
    return PsdBands(f, px, py, pr, b, cols["pm"], cols["pp"], cols["pres"], cols["pn"],
                    cols["ratio"], cols["snr"], cols["gain"], cols["phase"], cols["coh"],
                    cols["gse"], cols["dof"], cols["p_ratio"], cols["p_gain"], cols["p_res"],
                    pval, sig, bool(sig.any()))


# ---------------------------------------------------------------------------------------------
# pin pair
# ---------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class PairStats:
    """Coherence, phase and gain of signal 1 -> signal 2 in a band (:func:`pin_pair`).

    Attributes
    ----------
    coherence : float
        Band coherence ``|S12|^2 / (S11 S22)`` of the band-summed Welch (cross-)spectra [-].
    mean_coherence : float
        Mean of the per-bin magnitude-squared coherence in the band [-].
    phase_deg : float
        ``angle(S12)`` [deg]: > 0 when signal 2 leads signal 1.
    gain : float
        ``|S12| / S11``: the H1 transfer estimate 1 -> 2 in the band [-].
    phase_se_deg : float
        Standard error of the phase, ``sqrt(1 - g^2) / (|g| sqrt(2 n_d))`` rad (Bendat &
        Piersol, *Random Data*, 4th ed. 2010, eq. 9.52), n_d = dof / 2 averages [deg].
    gain_rel_se : float
        Relative standard error of the gain, same expression (ibid. eq. 9.90) [-].
    """

    coherence: float
    mean_coherence: float
    phase_deg: float
    gain: float
    phase_se_deg: float
    gain_rel_se: float


@dataclass(frozen=True)
class PinPair:
    """Result of :func:`pin_pair`.

    Attributes
    ----------
    band_hz : tuple of float
    measured : PairStats
        Measured pin 1 -> pin 2.
    model : PairStats or None
        Predicted pin 1 -> pin 2 (None when not given).
    phase_difference_deg : float
        Measured - model (or - 0 without a model) phase [deg].
    gain_ratio : float
        Measured / model gain (or / 1) [-].
    z_phase, z_gain : float
        The differences over their combined standard errors (log gain for the gain).
    p_value : float
        Two-sided p of the larger |z| (Student t with dof - 2), Bonferroni over the two.
    significant : bool
        ``p_value < alpha``: the pins' relation differs from the model's (or from equal,
        in-phase pins).
    """

    band_hz: tuple[float, float]
    measured: PairStats
    model: PairStats | None
    phase_difference_deg: float
    gain_ratio: float
    z_phase: float
    z_gain: float
    p_value: float
    significant: bool


def _pair_stats(a: np.ndarray, b: np.ndarray, kw: dict, lo: float, hi: float, nu_bin: float,
                bin_corr: np.ndarray) -> PairStats:
    f, pab = signal.csd(a - a.mean(), b - b.mean(), **kw)
    _, paa = signal.welch(a - a.mean(), **kw)
    _, pbb = signal.welch(b - b.mean(), **kw)
    mask = _band_mask(f, lo, hi)
    if not mask.any():
        raise InputError(f"no Welch frequency bin in the band {lo}-{hi} Hz; use a longer "
                         "record or a wider band")
    s12 = complex(np.sum(pab[mask]))
    s11 = float(np.sum(paa[mask]))
    s22 = float(np.sum(pbb[mask]))
    coh = abs(s12) ** 2 / (s11 * s22) if s11 > 0 and s22 > 0 else 0.0
    with np.errstate(divide="ignore", invalid="ignore"):
        cb = np.abs(pab[mask]) ** 2 / (paa[mask] * pbb[mask])
    mean_coh = float(np.nanmean(cb)) if np.any(np.isfinite(cb)) else 0.0
    nd = _band_dof(nu_bin, bin_corr, int(mask.sum())) / 2.0
    g = math.sqrt(max(coh, 1e-300))
    err = math.sqrt(max(1.0 - coh, 0.0)) / (g * math.sqrt(2.0 * nd))
    return PairStats(coh, mean_coh, math.degrees(math.atan2(s12.imag, s12.real)),
                     abs(s12) / s11 if s11 > 0 else float("nan"), math.degrees(err), err)


def pin_pair(p1: np.ndarray, p2: np.ndarray, fs: float, band: tuple[float, float], *,
             p1_model: np.ndarray | None = None, p2_model: np.ndarray | None = None,
             resolution_hz: float = 0.01, nperseg: int | None = None,
             alpha: float = 0.05) -> PinPair:
    """Pin 1 vs pin 2 in a band: coherence, phase and gain, measured and predicted.

    Welch cross-spectrum ``S12`` (:func:`scipy.signal.csd`, conj(P1) P2) and auto-spectra of
    the mean-removed signals, summed over the band's bins. Two pins of one crane read the two
    equalizer circuits: in phase with equal gain when the block heaves, out of phase when it
    rotates. With the model's pins the test compares the measured phase and gain with the
    predicted ones (so "the two pins went out of phase" or "one pin's gain differs" stands
    out); without, with in-phase pins of equal gain.

    Parameters
    ----------
    p1, p2 : ndarray, shape (n,)
        Measured pin readings on a common time grid.
    fs : float
        Sample rate [Hz].
    band : (f_lo, f_hi)
        Band [Hz].
    p1_model, p2_model : ndarray, shape (n,), optional
        The predicted readings of the same pins.
    resolution_hz, nperseg : see :func:`psd_bands`.
    alpha : float

    Returns
    -------
    PinPair
    """
    a = _series(p1, "p1", 8)
    b = _series(p2, "p2", 8)
    _same_length((a, "p1"), (b, "p2"))
    lo, hi = float(band[0]), float(band[1])
    if not 0.0 <= lo < hi <= fs / 2.0 + 1e-12:
        raise InputError(f"band must have 0 <= f_lo < f_hi <= fs/2, got ({lo}, {hi})")
    seg, ov = _welch_settings(a.size, fs, resolution_hz, nperseg)
    kw = dict(fs=fs, window="hann", nperseg=seg, noverlap=ov, detrend="constant")
    nu_bin, bin_corr = _welch_dof_per_bin(a.size, seg, ov)
    meas = _pair_stats(a, b, kw, lo, hi, nu_bin, bin_corr)
    model = None
    if (p1_model is None) != (p2_model is None):
        raise InputError("give both p1_model and p2_model, or neither")
    if p1_model is not None:
        ma = _series(p1_model, "p1_model", 8)
        mb = _series(p2_model, "p2_model", 8)
        _same_length((a, "p1"), (ma, "p1_model"), (mb, "p2_model"))
        model = _pair_stats(ma, mb, kw, lo, hi, nu_bin, bin_corr)
    ref_phase = model.phase_deg if model else 0.0
    ref_gain = model.gain if model else 1.0
    dphi = (meas.phase_deg - ref_phase + 180.0) % 360.0 - 180.0
    se_phi = math.hypot(meas.phase_se_deg, model.phase_se_deg if model else 0.0)
    ratio = meas.gain / ref_gain if ref_gain > 0 else float("nan")
    se_g = math.hypot(meas.gain_rel_se, model.gain_rel_se if model else 0.0)
    z_phi = dphi / se_phi if se_phi > 0 else (math.inf if dphi else 0.0)
    z_g = math.log(ratio) / se_g if (se_g > 0 and ratio > 0) else (
        0.0 if ratio == 1.0 else math.inf)
    zmax = max(abs(z_phi), abs(z_g))
    # Student t with nu - 2 dof: the normal errors of Bendat & Piersol are large-sample ones
    nu = _band_dof(nu_bin, bin_corr, int(np.sum(_band_mask(
        np.fft.rfftfreq(seg, 1.0 / fs), lo, hi))))
    p = float(min(1.0, 2.0 * 2.0 * stats.t.sf(zmax, max(nu - 2.0, 1.0))))
    return PinPair((lo, hi), meas, model, dphi, ratio, z_phi, z_g, p, bool(p < alpha))


# ---------------------------------------------------------------------------------------------
# in time: per segment label
# ---------------------------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class SegmentStats:
    """Result of :func:`by_segment`. Arrays have shape (n_labels,).

    Attributes
    ----------
    labels : ndarray
        The distinct labels (sorted).
    mean, std : ndarray
        Residual mean and standard deviation per label.
    count : ndarray of int
    mean_se : ndarray
        Standard error of each mean: ``std sqrt(f / count)``, f = long-run / plain variance
        of the residual's deviations from its label means (Newey-West, ``hac_lags``; >= 1).
    chi2 : float
        ``sum_i (mean_i - m_w)^2 / mean_se_i^2``, m_w the inverse-variance weighted mean.
    dof : int
        n_labels - 1.
    p_value : float
    significant : bool
        ``p_value < alpha``: the residual's level differs between the labels.
    """

    labels: np.ndarray
    mean: np.ndarray
    std: np.ndarray
    count: np.ndarray
    mean_se: np.ndarray
    chi2: float
    dof: int
    p_value: float
    significant: bool

    def of(self, label: object) -> tuple[float, float, int]:
        """``(mean, std, count)`` of one label (KeyError if absent)."""
        hit = np.flatnonzero(self.labels == label)
        if hit.size == 0:
            raise KeyError(f"no label {label!r}")
        i = int(hit[0])
        return float(self.mean[i]), float(self.std[i]), int(self.count[i])


def by_segment(residual: np.ndarray, labels: np.ndarray, *, ignore: Sequence = (),
               hac_lags: int | None = None, alpha: float = 0.05) -> SegmentStats:
    """Residual mean, std and count per label, and a test that the means are equal.

    Labels are e.g. the winch mode (0 idle, 1 hoisting, 2 lowering) or the index of the idle
    stretch between operations (:func:`segment_labels_between_operations`, with
    ``ignore=(-1,)``). The standard error of each mean allows for the residual's
    autocorrelation through one long-run variance factor of the deviations from the label
    means (Newey-West with ``hac_lags`` lags; assumes the same correlation structure in every
    segment); the
    equal-means test is the Wald chi-square of the means about their weighted mean.

    Parameters
    ----------
    residual : ndarray, shape (n,)
    labels : ndarray, shape (n,)
        Any hashable, sortable labels (ints).
    ignore : sequence
        Labels left out (e.g. -1 for "during an operation").
    hac_lags : int, optional
        Bartlett-kernel lags (default ceil(sqrt(n))).
    alpha : float

    Returns
    -------
    SegmentStats
    """
    e = _series(residual, "residual", 2)
    lab = np.asarray(labels)
    if lab.shape != e.shape:
        raise InputError(f"labels need shape {e.shape}, got {lab.shape}")
    keep = ~np.isin(lab, np.asarray(list(ignore))) if len(ignore) else np.ones(e.size, bool)
    if not keep.any():
        raise InputError("by_segment: every sample has an ignored label")
    uniq = np.unique(lab[keep])
    # deviations from each label's own mean (a level step between labels is not noise)
    dev = e[keep].copy()
    for u in uniq:
        sel = lab[keep] == u
        dev[sel] -= dev[sel].mean()
    var = float(np.mean(dev ** 2))
    lrv = _long_run_variance(dev, _hac_lags(dev.size, hac_lags))
    f = max(1.0, lrv / var) if var > 0 else 1.0
    mean, std, cnt, se = (np.zeros(uniq.size) for _ in range(4))
    for i, u in enumerate(uniq):
        x = e[keep & (lab == u)]
        mean[i], cnt[i] = x.mean(), x.size
        std[i] = x.std(ddof=1) if x.size > 1 else 0.0
        se[i] = (std[i] if x.size > 1 else math.sqrt(var)) * math.sqrt(f / x.size)
    cnt = cnt.astype(int)
    if uniq.size < 2 or not np.all(se > 0):
        return SegmentStats(uniq, mean, std, cnt, se, 0.0, max(uniq.size - 1, 0), 1.0, False)
    w = 1.0 / se ** 2
    mw = float(np.sum(w * mean) / np.sum(w))
    chi2 = float(np.sum(w * (mean - mw) ** 2))
    dof = uniq.size - 1
    p = float(stats.chi2.sf(chi2, dof))
    return SegmentStats(uniq, mean, std, cnt, se, chi2, dof, p, bool(p < alpha))


def segment_labels_between_operations(winch_mode: np.ndarray) -> np.ndarray:
    """Label every idle stretch with the number of operations before it.

    An operation is a run of samples with a non-zero winch mode (1 hoisting, 2 lowering).
    Idle samples before the first operation get 0, those after the k-th operation k; samples
    during an operation get -1. So label k > 0 is the stretch in which the sheaves hold the
    friction state the k-th operation left (the "steps after operations" of thesis 3.2).

    Parameters
    ----------
    winch_mode : ndarray of int, shape (n,)

    Returns
    -------
    ndarray of int, shape (n,)
    """
    m = np.asarray(winch_mode).reshape(-1)
    moving = m != 0
    starts = moving & ~np.concatenate([[False], moving[:-1]])
    n_ops = np.cumsum(starts)
    return np.where(moving, -1, n_ops).astype(int)


# ---------------------------------------------------------------------------------------------
# in amplitude and load level
# ---------------------------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class AmplitudeDependence:
    """Result of :func:`amplitude_dependence`. Bin arrays have shape (n_bins,).

    Attributes
    ----------
    size : ndarray
        Predicted fluctuation size per bin (RMS of the binning measure in the bin) [unit].
    gain : ndarray
        Least-squares gain measured / predicted in the bin, ``sum m p / sum p^2`` [-].
    gain_se : ndarray
        Its standard error (heteroscedasticity-robust, times the autocorrelation factor).
    count : ndarray of int
    slope : float
        d log(gain) / d log(size): 0 for a linear relation, < 0 for an attenuation that grows
        with the fluctuation size (saturation, friction), > 0 for the reverse.
    slope_se : float
        Its standard error (weighted least squares, inflated by sqrt(reduced chi2) when > 1).
    p_value : float
        Two-sided normal p-value of slope / slope_se.
    significant : bool
    """

    size: np.ndarray
    gain: np.ndarray
    gain_se: np.ndarray
    count: np.ndarray
    slope: float
    slope_se: float
    p_value: float
    significant: bool


def _running_rms(x: np.ndarray, window: int) -> np.ndarray:
    k = np.ones(int(window)) / int(window)
    return np.sqrt(np.maximum(np.convolve(x * x, k, mode="same"), 0.0))


def amplitude_dependence(measured_dyn: np.ndarray, predicted_dyn: np.ndarray,
                         n_bins: int = 8, *, window: int | None = None,
                         hac_lags: int | None = None, alpha: float = 0.05,
                         ) -> AmplitudeDependence:
    """Ratio of measured to predicted fluctuations as a function of the predicted size.

    Means removed. The samples are binned into ``n_bins`` equal-count bins of a size measure
    of the prediction: ``|p|`` (instantaneous, default) or, with ``window``, the centred
    running RMS of p over ``window`` samples (the fluctuation envelope, e.g. a wave group).
    In each bin the gain is the least-squares ``g = sum m p / sum p^2`` (unbiased under
    additive measurement noise, unlike |m| / |p|), with the robust standard error
    ``sqrt(f sum r^2 p^2) / sum p^2`` (r = m - g p; f = long-run / plain variance of the
    series r p, Newey-West). The log-log slope of gain against size is the weighted
    least-squares fit of ``log g = a + s log size`` (weights ``(g / se)^2``).

    Parameters
    ----------
    measured_dyn, predicted_dyn : ndarray, shape (n,)
        Dynamic parts of the measured and predicted readings (same unit).
    n_bins : int
        At least 3.
    window : int, optional
        Running-RMS window [samples]; None bins by |p|.
    hac_lags : int, optional
    alpha : float

    Returns
    -------
    AmplitudeDependence
    """
    m = _series(measured_dyn, "measured_dyn", 10)
    p = _series(predicted_dyn, "predicted_dyn", 10)
    _same_length((m, "measured_dyn"), (p, "predicted_dyn"))
    nb = int(n_bins)
    if nb < 3 or nb > p.size // 5:
        raise InputError(f"n_bins must be in [3, n/5 = {p.size // 5}], got {n_bins}")
    m = m - m.mean()
    p = p - p.mean()
    if window is not None and not 1 <= int(window) <= p.size:
        raise InputError(f"window must be in [1, {p.size}] samples, got {window}")
    size = np.abs(p) if window is None else _running_rms(p, int(window))
    edges = np.quantile(size, np.linspace(0.0, 1.0, nb + 1))
    idx = np.clip(np.searchsorted(edges, size, side="right") - 1, 0, nb - 1)
    xs, g, gse, cnt = (np.full(nb, np.nan) for _ in range(4))
    r_all = np.zeros_like(m)
    for b in range(nb):
        sel = idx == b
        spp = float(np.sum(p[sel] ** 2))
        cnt[b] = int(sel.sum())
        if cnt[b] < 2 or spp <= 0.0:
            continue
        g[b] = float(np.sum(m[sel] * p[sel]) / spp)
        r_all[sel] = m[sel] - g[b] * p[sel]
        xs[b] = math.sqrt(float(np.mean(size[sel] ** 2)))
    u = r_all * p
    var_u = float(np.mean(u * u))
    f = max(1.0, _long_run_variance(u - u.mean(), _hac_lags(u.size, hac_lags)) / var_u) \
        if var_u > 0 else 1.0
    for b in range(nb):
        sel = idx == b
        spp = float(np.sum(p[sel] ** 2))
        if np.isfinite(g[b]):
            gse[b] = math.sqrt(f * float(np.sum(u[sel] ** 2))) / spp
    ok = np.isfinite(g) & (g > 0) & np.isfinite(gse) & (gse > 0) & (xs > 0)
    slope, se, pv = float("nan"), float("nan"), 1.0
    if ok.sum() >= 3:
        lx, ly = np.log(xs[ok]), np.log(g[ok])
        w = (g[ok] / gse[ok]) ** 2
        xw = np.sum(w * lx) / np.sum(w)
        yw = np.sum(w * ly) / np.sum(w)
        sxx = float(np.sum(w * (lx - xw) ** 2))
        if sxx > 0:
            slope = float(np.sum(w * (lx - xw) * (ly - yw)) / sxx)
            resid = ly - (yw + slope * (lx - xw))
            red = float(np.sum(w * resid ** 2)) / (ok.sum() - 2)
            se = math.sqrt(max(1.0, red) / sxx)
            pv = float(2.0 * stats.norm.sf(abs(slope) / se))
    return AmplitudeDependence(xs, g, gse, cnt.astype(int), slope, se, pv,
                               bool(np.isfinite(slope) and pv < alpha))


@dataclass(frozen=True, eq=False)
class LoadLevelDependence:
    """Result of :func:`load_level_dependence`. Bin arrays have shape (n_bins,).

    Attributes
    ----------
    level : ndarray
        Mean load level per bin [level unit].
    mean, std : ndarray
        Residual mean and standard deviation per bin [residual unit].
    count : ndarray of int
    slope : float
        Least-squares slope d residual / d level [residual unit / level unit] over all
        samples (e.g. N/N: a scale error of the pins shows as the slope).
    slope_se : float
        Its Newey-West standard error.
    p_value : float
    significant : bool
    """

    level: np.ndarray
    mean: np.ndarray
    std: np.ndarray
    count: np.ndarray
    slope: float
    slope_se: float
    p_value: float
    significant: bool


def load_level_dependence(residual: np.ndarray, level: np.ndarray, n_bins: int = 8, *,
                          hac_lags: int | None = None,
                          alpha: float = 0.05) -> LoadLevelDependence:
    """Does the residual change with the load level (e.g. the model's hook load)?

    The samples are binned into ``n_bins`` equal-count bins of ``level``; per bin the
    residual's mean and std. The slope is the least-squares ``residual = a + s level`` over
    all samples, with the Newey-West standard error ``sqrt(LRV(x e)) sqrt(n) / sum x^2``
    (x = level - mean, e the fit residual; Bartlett kernel, ``hac_lags`` lags).

    Parameters
    ----------
    residual, level : ndarray, shape (n,)
    n_bins : int
    hac_lags : int, optional
    alpha : float

    Returns
    -------
    LoadLevelDependence
    """
    e = _series(residual, "residual", 10)
    x = _series(level, "level", 10)
    _same_length((e, "residual"), (x, "level"))
    nb = int(n_bins)
    if nb < 1 or nb > x.size // 2:
        raise InputError(f"n_bins must be in [1, n/2 = {x.size // 2}], got {n_bins}")
    edges = np.quantile(x, np.linspace(0.0, 1.0, nb + 1))
    idx = np.clip(np.searchsorted(edges, x, side="right") - 1, 0, nb - 1)
    lv, mn, sd, cnt = (np.full(nb, np.nan) for _ in range(4))
    for b in range(nb):
        sel = idx == b
        cnt[b] = int(sel.sum())
        if cnt[b]:
            lv[b], mn[b] = x[sel].mean(), e[sel].mean()
            sd[b] = e[sel].std(ddof=1) if cnt[b] > 1 else 0.0
    xc = x - x.mean()
    sxx = float(np.sum(xc * xc))
    if sxx <= 0.0:
        return LoadLevelDependence(lv, mn, sd, cnt.astype(int), float("nan"), float("nan"),
                                   1.0, False)
    slope = float(np.sum(xc * (e - e.mean())) / sxx)
    res = e - e.mean() - slope * xc
    u = xc * res
    lrv = _long_run_variance(u, _hac_lags(u.size, hac_lags))
    se = math.sqrt(lrv * u.size) / sxx
    pv = float(2.0 * stats.norm.sf(abs(slope) / se)) if se > 0 else (0.0 if slope else 1.0)
    return LoadLevelDependence(lv, mn, sd, cnt.astype(int), slope, se, pv, bool(pv < alpha))
