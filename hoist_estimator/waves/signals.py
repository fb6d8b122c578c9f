"""Signal tools: Welch PSD, 4 sigma, relative error, filters, sensor resampling, log decrement.

- :func:`welch_psd`: one-sided PSD in angular frequency, scaled so that its integral equals the
  variance of the signal (thesis 2.5: "m0 ... and the variance sigma^2 ... is equal").
- :func:`significant_double_amplitude`: 4 sigma (thesis 6.1, Figure 6.11).
- :func:`relative_error`: eq. 6.2, (sigma_ref - sigma) / sigma_ref * 100 %.
- :func:`bandpass`, :func:`lowpass`: Butterworth, zero-phase by default (scipy ``sosfiltfilt``),
  the band-pass of thesis 6.3 that limits a model trace to what a 1 Hz crane logger can see.
- :func:`resample_to_rate`, :func:`sample_and_hold`: a sensor/PLC sampling a signal at its own
  rate (e.g. 1 Hz or 10 Hz) after an anti-alias low-pass (thesis 6.3).
- :func:`log_decrement`, :func:`damping_ratio_from_log_decrement`,
  :func:`log_decrement_from_damping_ratio`: eq. 2.17-2.18.
"""

from __future__ import annotations

import math

import numpy as np
from scipy import signal as sps

from hoist_estimator.errors import InputError
from hoist_estimator.waves import _checks

__all__ = [
    "welch_psd",
    "significant_double_amplitude",
    "relative_error",
    "bandpass",
    "lowpass",
    "resample_to_rate",
    "sample_and_hold",
    "oscillation_peaks",
    "log_decrement",
    "damping_ratio_from_log_decrement",
    "log_decrement_from_damping_ratio",
]


def _signal(name: str, x: object, min_size: int = 2) -> np.ndarray:
    return _checks.finite_array(name, x, ndim=1, min_size=min_size)


def welch_psd(
    x: object,
    fs: float,
    nperseg: int | None = None,
    overlap: float = 0.75,
    window: str = "hann",
) -> tuple[np.ndarray, np.ndarray]:
    """One-sided Welch PSD over angular frequency, with integral S d omega = variance.

    Wraps ``scipy.signal.welch`` (density scaling, constant detrend per segment) and converts
    P(f) [u^2/Hz] to S(omega) = P(f) / (2 pi) [u^2 s/rad] at omega = 2 pi f.

    Parameters
    ----------
    x : array_like, shape (N,), [u]
        Uniformly sampled signal, finite.
    fs : float, [Hz]
        Sampling rate, > 0.
    nperseg : int, optional
        Samples per segment. Default: the largest power of two <= N/16 (at least 256, at most
        N), about 60 segments at the default overlap. Resolution d_omega = 2 pi fs / nperseg.
    overlap : float, [-]
        Fraction of a segment shared with the next one, 0 <= overlap < 1. The default 0.75
        makes the squared Hann windows sum to a constant, so every sample away from the ends
        weighs the same in the integral (with 0.5 the integral follows the wave groups).
    window : str
        scipy window name.

    Returns
    -------
    omega : ndarray, shape (nperseg // 2 + 1,), [rad/s]
        0 ... pi fs.
    S : ndarray, shape (nperseg // 2 + 1,), [u^2 s/rad]
        ``spectral_moment(omega, S, 0)`` is close to ``x.var()`` (minus the per-segment means).
    """
    xx = _signal("x", x)
    fs_ = _checks.positive("fs", fs)
    if nperseg is None:
        seg = _default_nperseg(xx.size)
    else:
        seg = _checks.positive_int("nperseg", nperseg, 2)
    if seg > xx.size:
        raise InputError(f"nperseg must be <= len(x) = {xx.size}, got {seg}")
    ov = _checks.finite_scalar("overlap", overlap)
    if not 0.0 <= ov < 1.0:
        raise InputError(f"overlap must be in [0, 1), got {ov!r}")
    f, p = sps.welch(
        xx, fs=fs_, window=window, nperseg=seg, noverlap=int(round(ov * seg)),
        detrend="constant", scaling="density", return_onesided=True,
    )
    return 2.0 * math.pi * f, p / (2.0 * math.pi)


def _default_nperseg(n: int) -> int:
    target = max(256, 2 ** int(math.floor(math.log2(max(n / 16.0, 1.0)))))
    return int(min(n, target))


def significant_double_amplitude(x: object) -> float:
    """Significant double amplitude 4 sigma of a signal (thesis 6.1).

    Parameters
    ----------
    x : array_like, shape (N,), [u]
        Signal, finite, N >= 2.

    Returns
    -------
    float, [u]
        4 x standard deviation (population, ddof = 0). A sine of amplitude a gives 4 a/sqrt(2).
    """
    return 4.0 * float(np.std(_signal("x", x)))


def relative_error(sigma_reference: float, sigma: float) -> float:
    """Relative error of a standard deviation, thesis eq. 6.2.

    ``Error = (sigma_no_friction - sigma_with_friction) / sigma_no_friction * 100 %``: positive
    when the measured fluctuation is smaller than the reference (friction hides load).

    Parameters
    ----------
    sigma_reference : float, [u]
        Reference standard deviation (no friction / applied load), > 0.
    sigma : float, [u]
        Compared standard deviation (with friction / measured load), >= 0.

    Returns
    -------
    float, [%]
    """
    ref = _checks.positive("sigma_reference", sigma_reference)
    s = _checks.nonnegative("sigma", sigma)
    return (ref - s) / ref * 100.0


def _filter(x: np.ndarray, sos: np.ndarray, zero_phase: bool) -> np.ndarray:
    if zero_phase:
        padlen = 3 * (2 * sos.shape[0] + 1)
        if x.size <= padlen:
            raise InputError(f"signal too short for a zero-phase filter: need > {padlen} samples")
        return sps.sosfiltfilt(sos, x)
    return sps.sosfilt(sos, x)


def _order(order: object) -> int:
    return _checks.positive_int("order", order)


def bandpass(
    x: object, fs: float, low_hz: float, high_hz: float, order: int = 4, zero_phase: bool = True
) -> np.ndarray:
    """Butterworth band-pass (thesis 6.3), zero-phase by default (``sosfiltfilt``).

    With ``zero_phase`` the filter runs forward and backward: no phase shift and a magnitude of
    |H_butter|^2 (-6 dB at the edges, twice the roll-off).

    Parameters
    ----------
    x : array_like, shape (N,), [u]
        Uniformly sampled signal.
    fs : float, [Hz]
        Sampling rate, > 0.
    low_hz, high_hz : float, [Hz]
        Band edges, 0 < low_hz < high_hz < fs/2.
    order : int
        Butterworth order of the analogue prototype (the digital band-pass has 2 x order poles).
    zero_phase : bool
        True: ``sosfiltfilt``; False: causal ``sosfilt`` (like hardware).

    Returns
    -------
    y : ndarray, shape (N,), [u]
    """
    xx = _signal("x", x)
    fs_ = _checks.positive("fs", fs)
    lo = _checks.positive("low_hz", low_hz)
    hi = _checks.positive("high_hz", high_hz)
    if not lo < hi < 0.5 * fs_:
        raise InputError(
            f"band must satisfy 0 < low_hz < high_hz < fs/2 = {0.5 * fs_!r}, got [{lo!r}, {hi!r}]"
        )
    sos = sps.butter(_order(order), [lo, hi], btype="bandpass", fs=fs_, output="sos")
    return _filter(xx, sos, zero_phase)


def lowpass(
    x: object, fs: float, cutoff_hz: float, order: int = 4, zero_phase: bool = True
) -> np.ndarray:
    """Butterworth low-pass (anti-alias), zero-phase by default (``sosfiltfilt``).

    Parameters
    ----------
    x : array_like, shape (N,), [u]
        Uniformly sampled signal.
    fs : float, [Hz]
        Sampling rate, > 0.
    cutoff_hz : float, [Hz]
        -3 dB frequency of the Butterworth (-6 dB when zero-phase), 0 < cutoff_hz < fs/2.
    order : int
        Butterworth order.
    zero_phase : bool
        True: ``sosfiltfilt``; False: causal ``sosfilt``.

    Returns
    -------
    y : ndarray, shape (N,), [u]
    """
    xx = _signal("x", x)
    fs_ = _checks.positive("fs", fs)
    fc = _checks.positive("cutoff_hz", cutoff_hz)
    if fc >= 0.5 * fs_:
        raise InputError(f"cutoff_hz must be < fs/2 = {0.5 * fs_!r}, got {fc!r}")
    sos = sps.butter(_order(order), fc, btype="lowpass", fs=fs_, output="sos")
    return _filter(xx, sos, zero_phase)


def _sample_indices(n: int, fs: float, rate: float) -> np.ndarray:
    # Sensor sample k at t_k = k / rate takes the latest input sample at or before t_k.
    n_out = int(math.floor((n - 1) * rate / fs + 1e-9)) + 1
    idx = np.floor(np.arange(n_out) * (fs / rate) + 1e-9).astype(np.int64)
    return idx[idx < n]


def _antialiased(
    x: np.ndarray, fs: float, rate: float, antialias: bool, zero_phase: bool, order: int,
    cutoff_fraction: float,
) -> np.ndarray:
    if not antialias or rate == fs:
        return x
    frac = _checks.positive("cutoff_fraction", cutoff_fraction)
    if frac >= 1.0:
        raise InputError(f"cutoff_fraction must be in (0, 1), got {frac!r}")
    return lowpass(x, fs, frac * 0.5 * rate, order=order, zero_phase=zero_phase)


def _rates(fs: object, rate: object) -> tuple[float, float]:
    fs_ = _checks.positive("fs", fs)
    r = _checks.positive("rate", rate)
    if r > fs_:
        raise InputError(f"rate must be <= fs = {fs_!r} (downsampling only), got {r!r}")
    return fs_, r


def resample_to_rate(
    x: object,
    fs: float,
    rate: float,
    *,
    antialias: bool = True,
    zero_phase: bool = True,
    order: int = 8,
    cutoff_fraction: float = 0.8,
    t0: float = 0.0,
) -> tuple[np.ndarray, np.ndarray]:
    """Sample a signal as a slower sensor/PLC does: anti-alias low-pass, then decimate.

    Sample k is taken at t_k = t0 + k / rate from the latest input sample at or before t_k
    (exact decimation ``x[::m]`` when fs / rate is an integer m).

    Parameters
    ----------
    x : array_like, shape (N,), [u]
        Signal sampled at ``fs``, first sample at ``t0``.
    fs : float, [Hz]
        Input rate, > 0.
    rate : float, [Hz]
        Sensor rate, 0 < rate <= fs (e.g. 1 Hz crane load logger, 10 Hz PLC).
    antialias : bool
        Low-pass at ``cutoff_fraction * rate / 2`` first (Butterworth of ``order``).
    zero_phase : bool
        Zero-phase anti-alias filter (analysis) or causal (hardware-like, adds lag).
    order : int
        Butterworth order of the anti-alias filter.
    cutoff_fraction : float
        Cutoff as a fraction of the new Nyquist frequency, in (0, 1).
    t0 : float, [s]
        Time of the first input sample.

    Returns
    -------
    t : ndarray, shape (M,), [s]
        Sensor sample times (those of the input samples taken).
    y : ndarray, shape (M,), [u]
        Sensor samples.
    """
    xx = _signal("x", x)
    fs_, r = _rates(fs, rate)
    t0_ = _checks.finite_scalar("t0", t0)
    xf = _antialiased(xx, fs_, r, antialias, zero_phase, order, cutoff_fraction)
    idx = _sample_indices(xx.size, fs_, r)
    return t0_ + idx / fs_, xf[idx].copy()


def sample_and_hold(
    x: object,
    fs: float,
    rate: float,
    *,
    antialias: bool = True,
    zero_phase: bool = True,
    order: int = 8,
    cutoff_fraction: float = 0.8,
) -> np.ndarray:
    """A sensor/PLC value sampled at ``rate`` and held, seen on the input time grid.

    Same sampling as :func:`resample_to_rate`; between sensor samples the last value is held
    (what a fast logger records from a slow PLC).

    Parameters
    ----------
    x : array_like, shape (N,), [u]
        Signal sampled at ``fs``.
    fs : float, [Hz]
        Input rate, > 0.
    rate : float, [Hz]
        Sensor rate, 0 < rate <= fs.
    antialias, zero_phase, order, cutoff_fraction
        As in :func:`resample_to_rate`.

    Returns
    -------
    y : ndarray, shape (N,), [u]
    """
    xx = _signal("x", x)
    fs_, r = _rates(fs, rate)
    xf = _antialiased(xx, fs_, r, antialias, zero_phase, order, cutoff_fraction)
    idx = _sample_indices(xx.size, fs_, r)
    which = np.searchsorted(idx, np.arange(xx.size), side="right") - 1
    return xf[idx[which]]


def oscillation_peaks(
    x: object, equilibrium: float = 0.0, prominence: float | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """Positive maxima of an oscillation about ``equilibrium``, refined by a parabola.

    Parameters
    ----------
    x : array_like, shape (N,), [u]
        Uniformly sampled oscillation.
    equilibrium : float, [u]
        Value the oscillation decays to (subtracted first).
    prominence : float, optional, [u]
        Minimum prominence of a peak (``scipy.signal.find_peaks``); use it on noisy records.

    Returns
    -------
    index : ndarray, shape (p,), [samples]
        Fractional sample positions of the peaks.
    amplitude : ndarray, shape (p,), [u]
        Peak values above ``equilibrium`` (> 0).
    """
    y = _signal("x", x, min_size=3) - _checks.finite_scalar("equilibrium", equilibrium)
    kwargs = {}
    if prominence is not None:
        kwargs["prominence"] = _checks.positive("prominence", prominence)
    p, _ = sps.find_peaks(y, **kwargs)
    p = p[y[p] > 0.0]
    y0, y1, y2 = y[p - 1], y[p], y[p + 1]
    curv = y0 - 2.0 * y1 + y2
    with np.errstate(divide="ignore", invalid="ignore"):
        off = np.where(curv < 0.0, 0.5 * (y0 - y2) / curv, 0.0)
    off = np.clip(off, -0.5, 0.5)
    return p + off, y1 - 0.25 * (y0 - y2) * off


def log_decrement(
    x: object, n: int | None = None, equilibrium: float = 0.0, prominence: float | None = None
) -> float:
    """Logarithmic decrement of a free decaying oscillation, thesis eq. 2.17.

    ``delta = (1/n) ln(x_i / x_{i+n})`` from the first positive peak and the one n periods
    later; with ``n=None`` all peaks are used: delta is minus the least-squares slope of
    ln(peak) against the peak number (the same value for an exact exponential decay, less
    sensitive to noise on one peak).

    Parameters
    ----------
    x : array_like, shape (N,), [u]
        Decaying oscillation (free vibration), uniformly sampled.
    n : int, optional
        Periods between the two peaks of eq. 2.17, >= 1.
    equilibrium : float, [u]
        Static value the oscillation decays to.
    prominence : float, optional, [u]
        Passed to :func:`oscillation_peaks`.

    Returns
    -------
    delta : float, [-]
    """
    _, amp = oscillation_peaks(x, equilibrium=equilibrium, prominence=prominence)
    if amp.size < 2:
        raise InputError(f"need at least 2 positive peaks for a log decrement, found {amp.size}")
    if n is None:
        k = np.arange(amp.size, dtype=np.float64)
        slope = np.polyfit(k, np.log(amp), 1)[0]
        return float(-slope)
    n_ = _checks.positive_int("n", n)
    if n_ >= amp.size:
        raise InputError(f"n must be < number of peaks ({amp.size}), got {n_}")
    return float(math.log(amp[0] / amp[n_]) / n_)


def damping_ratio_from_log_decrement(delta: float) -> float:
    """Damping ratio zeta = b / b_crit = 1 / sqrt(1 + (2 pi / delta)^2), thesis eq. 2.18.

    Parameters
    ----------
    delta : float, [-]
        Logarithmic decrement, >= 0.

    Returns
    -------
    zeta : float, [-], in [0, 1)
        e.g. delta = 0.1 -> zeta = 0.0159 (thesis 4.4: ~1.6 %).
    """
    d = _checks.nonnegative("delta", delta)
    if d == 0.0:
        return 0.0
    return 1.0 / math.sqrt(1.0 + (2.0 * math.pi / d) ** 2)


def log_decrement_from_damping_ratio(zeta: float) -> float:
    """Inverse of eq. 2.18: delta = 2 pi zeta / sqrt(1 - zeta^2).

    Parameters
    ----------
    zeta : float, [-]
        Damping ratio, 0 <= zeta < 1 (underdamped).

    Returns
    -------
    delta : float, [-]
    """
    z = _checks.nonnegative("zeta", zeta)
    if z >= 1.0:
        raise InputError(f"zeta must be < 1 (underdamped), got {z!r}")
    return 2.0 * math.pi * z / math.sqrt(1.0 - z * z)
