"""The gap between model and measurement, and the score test of a candidate's footprint.

Gap (one definition throughout: ``gap_before``, ``gap_after``, per step)
------------------------------------------------------------------------
Over the pins of a :class:`~hoist_estimator.diagnosis.prediction.PinPrediction` (a time
segment of it), with residual r = measured - predicted reading and measured reading y::

    gap = sqrt( max(sum_pins sum_t r^2 - sum_pins n_pin sigma_pin^2, 0)
                / sum_pins sum_t (y - mean(y))^2 )

sigma_pin is the pin's white-noise level from the config (``cranes.<c>.pins.noise_std_N``,
the sensor's data sheet): the part of the residual that no model can explain is taken out,
so a model that explains everything but the noise has gap ~0 and "the gap shrank by 50 %"
measures the model, not the noise. The denominator is the measured signal's own variance
about its mean (the gap is a normalised RMS residual, dimensionless).

Floor (evidence: how much of a gap no model can remove)
-------------------------------------------------------
Two runs of one model whose inputs differ by less than anything measures them still part
when the sheaves stick and slip: the self-excited stick-slip next to the measuring sheaves
has no stable phase, and which sheave slips at a grazing moment decides the later readings
(a wire-damping factor 1e-4 off moved a free-hanging bag's held-out gap from 0.016 to 0.25).
:func:`model_spread` is the gap's normalised RMS between two predictions of the same bag
(the same denominator, no noise)::

    spread = sqrt( sum_pins sum_t (m_a - m_b)^2 / sum_pins sum_t (y - mean(y))^2 )

Model and truth that are alike in everything but the stick-slip's phase differ by about the
spread between two such runs (each carries its own unpredictable part), so a held-out gap near
the floor is what the stick-slip leaves, not a missing effect.

Spectral gap (evidence: the gap of the pins' spectra, blind to the phase)
------------------------------------------------------------------------
Over the pins, with S_y(f) and S_m(f) the Welch PSDs [N^2/Hz] of the measured and the
predicted readings (each about its mean; Hann windows of ``SPECTRAL_NPERSEG`` samples, half
overlapping; the bins f > 0 up to the pin's Nyquist frequency) and S_n = 2 sigma_pin^2 / fs
the pin noise's one-sided PSD::

    spectral_gap = sqrt( sum_pins sum_f (S_y - S_m - S_n)^2 / sum_pins sum_f S_y^2 )

A model that reproduces the readings but not the phase of their unpredictable part (the
stick-slip's) has a spectral gap near the Welch estimate's own scatter, where the gap above is
about sqrt(2) times that part; a model whose readings are ``a`` times the truth's has a spectral
gap of about ``|1 - a^2|`` (the pin noise small against the signal). It changes no decision
of the diagnosis.

Score test (the signature of a candidate)
-----------------------------------------
A candidate effect switched on (or moved off its nominal) changes the predicted readings by
d(t) per pin: its footprint. If the effect is missing from the model, the residual contains
a multiple of its footprint; if not, r and d are unrelated. The statistic is the
heteroscedasticity-and-autocorrelation-consistent (Newey-West, Bartlett kernel) t-value of
sum(d r) (a Lagrange-multiplier / score test, Söderström & Stoica 1989, ch. 11)::

    t = sum_pins sum_t d r / sqrt( sum_pins LRV(d r) )

with LRV the long-run variance (the sum over lags of the autocovariance of u = d r, weighted
1 - |k| / (L + 1)). Under "the effect is not missing" t ~ N(0, 1).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import signal

from hoist_estimator.diagnosis.prediction import PinPrediction
from hoist_estimator.io.config import Config

__all__ = ["GapStats", "gap", "noise_variances", "model_spread", "spectral_gap", "score_t",
           "explained_fraction", "effective_samples",
           "NEWEY_WEST_LAGS", "SPECTRAL_NPERSEG"]

#: Lags of the Newey-West long-run variance [samples] (5 s at 10 Hz: longer than the hoist
#: system's modes, shorter than the wave groups).
NEWEY_WEST_LAGS = 50

#: Welch segment of :func:`spectral_gap` [samples] (25.6 s at 10 Hz: bins of 0.04 Hz, the
#: wave band's lower edge; a 144 s held-out part gives 10 segments).
SPECTRAL_NPERSEG = 256


@dataclass(frozen=True)
class GapStats:
    """The gap of a prediction segment (module docstring).

    Attributes
    ----------
    gap : float
        Normalised RMS residual beyond the pin noise [-].
    rms_residual_N : float
        RMS residual over all pins [N] (noise included).
    noise_rms_N : float
        The pins' noise level [N] (RMS over the pins of the config's sigma).
    n : int
        Pin samples used.
    sse_N2 : float
        Sum of the squared residuals [N^2].
    """

    gap: float
    rms_residual_N: float
    noise_rms_N: float
    n: int
    sse_N2: float

    @property
    def excess_rms_N(self) -> float:
        """RMS residual beyond the pin noise [N]: ``sqrt(max(rms^2 - noise^2, 0))``."""
        return math.sqrt(max(self.rms_residual_N ** 2 - self.noise_rms_N ** 2, 0.0))


def noise_variances(cfg: Config, pred: PinPrediction) -> list[float]:
    """Each trace's noise variance [N^2] from the config's ``pins.noise_std_N``."""
    return [float(cfg.cranes[tr.crane].pins.noise_std_N) ** 2 for tr in pred.traces]


def gap(cfg: Config, pred: PinPrediction) -> GapStats:
    """The gap of ``pred`` (all its traces, the segment it covers)."""
    sse = noise = den = 0.0
    n = 0
    for tr, var in zip(pred.traces, noise_variances(cfg, pred)):
        r = np.asarray(tr.residual_N, dtype=float)
        y = np.asarray(tr.pin_force_N, dtype=float)
        ok = np.isfinite(r) & np.isfinite(y)
        if not np.any(ok):
            continue
        r, y = r[ok], y[ok]
        sse += float(r @ r)
        noise += r.size * var
        den += float(np.sum((y - y.mean()) ** 2))
        n += r.size
    if n == 0 or den <= 0:
        return GapStats(float("nan"), float("nan"), float("nan"), n, float("nan"))
    return GapStats(math.sqrt(max(sse - noise, 0.0) / den), math.sqrt(sse / n),
                    math.sqrt(noise / n), n, sse)


def model_spread(a: PinPrediction, b: PinPrediction) -> float:
    """Normalised RMS difference of the predicted readings of ``a`` and ``b`` [-] (module
    docstring, "Floor"): two predictions of the same bag and segment, the traces in the same
    order on the same samples; ``y`` are the measured readings. NaN if nothing is covered."""
    num = den = 0.0
    for ta, tb in zip(a.traces, b.traces):
        if (ta.crane, ta.sensor_id) != (tb.crane, tb.sensor_id) or ta.t_s.shape != tb.t_s.shape:
            raise ValueError(f"predictions differ in pin {ta.crane}/{ta.sensor_id} or its "
                             "samples")
        d = np.asarray(ta.model_pin_force_N, float) - np.asarray(tb.model_pin_force_N, float)
        y = np.asarray(ta.pin_force_N, dtype=float)
        ok = np.isfinite(d) & np.isfinite(y)
        if not np.any(ok):
            continue
        num += float(d[ok] @ d[ok])
        den += float(np.sum((y[ok] - y[ok].mean()) ** 2))
    return math.sqrt(num / den) if den > 0 else float("nan")


def spectral_gap(cfg: Config, pred: PinPrediction, nperseg: int = SPECTRAL_NPERSEG) -> float:
    """The spectral gap of ``pred`` (module docstring) [-]: all its traces, the segment it
    covers; ``nperseg`` [samples] is cut to a trace's length. NaN if no trace has 8 samples."""
    num = den = 0.0
    for tr, var in zip(pred.traces, noise_variances(cfg, pred)):
        y = np.asarray(tr.pin_force_N, dtype=float)
        m = np.asarray(tr.model_pin_force_N, dtype=float)
        ok = np.isfinite(y) & np.isfinite(m)
        if np.count_nonzero(ok) < 8:
            continue
        y, m = y[ok], m[ok]
        fs = tr.rate_hz
        nper = int(min(nperseg, y.size))
        f, s_y = signal.welch(y - y.mean(), fs=fs, nperseg=nper)
        _, s_m = signal.welch(m - m.mean(), fs=fs, nperseg=nper)
        bins = f > 0
        num += float(np.sum((s_y[bins] - s_m[bins] - 2.0 * var / fs) ** 2))
        den += float(np.sum(s_y[bins] ** 2))
    return math.sqrt(num / den) if den > 0 else float("nan")


def _lrv(u: np.ndarray, lags: int) -> float:
    """Newey-West long-run variance of u (not demeaned: E[u] = 0 under the null) times n."""
    n = u.size
    s = float(u @ u)
    for k in range(1, min(lags, n - 1) + 1):
        s += 2.0 * (1.0 - k / (lags + 1.0)) * float(u[k:] @ u[:-k])
    return max(s, 0.0)


def score_t(residuals: list[np.ndarray], footprints: list[np.ndarray],
            lags: int = NEWEY_WEST_LAGS) -> float:
    """HAC t-value of ``sum d r`` (module docstring); residuals and footprints per pin, each
    shape (n_pin,) [N]. NaN samples are skipped; 0 if the footprint is zero."""
    num = var = 0.0
    for r, d in zip(residuals, footprints):
        r = np.asarray(r, dtype=float)
        d = np.asarray(d, dtype=float)
        ok = np.isfinite(r) & np.isfinite(d)
        u = d[ok] * r[ok]
        if u.size < 3:
            continue
        num += float(u.sum())
        var += _lrv(u, lags)
    if var <= 0.0:
        return 0.0
    return num / math.sqrt(var)


def explained_fraction(residuals: list[np.ndarray], footprints: list[np.ndarray],
                       noise_var: list[float], max_multiple: float = 3.0) -> float:
    """Share of the residual's power beyond the noise that removing ``beta d`` takes away,
    with beta the least-squares multiple ``sum d r / sum d^2`` limited to ``+-max_multiple``
    (a footprint the residual holds only at ten times its probe size is not this effect's)
    [-], clipped to [0, 1]."""
    dr = dd = rr = 0.0
    for r, d, var in zip(residuals, footprints, noise_var):
        r = np.asarray(r, dtype=float)
        d = np.asarray(d, dtype=float)
        ok = np.isfinite(r) & np.isfinite(d)
        r, d = r[ok], d[ok]
        dr += float(d @ r)
        dd += float(d @ d)
        rr += float(r @ r) - r.size * var
    if dd <= 0 or rr <= 0:
        return 0.0
    beta = float(np.clip(dr / dd, -max_multiple, max_multiple))
    return float(min(max((2.0 * beta * dr - beta * beta * dd) / rr, 0.0), 1.0))


def effective_samples(residuals: list[np.ndarray], max_lag: int = 200) -> float:
    """Effective number of independent samples of the residuals, n / tau with tau the
    integrated autocorrelation time (1 + 2 sum of the autocorrelation up to its first
    non-positive value), summed over pins [-]."""
    total = 0.0
    for r in residuals:
        r = np.asarray(r, dtype=float)
        r = r[np.isfinite(r)]
        if r.size < 4:
            continue
        x = r - r.mean()
        c0 = float(x @ x)
        if c0 <= 0:
            total += r.size
            continue
        tau = 1.0
        for k in range(1, min(max_lag, r.size - 1) + 1):
            rho = float(x[k:] @ x[:-k]) / c0
            if rho <= 0:
                break
            tau += 2.0 * rho
        total += r.size / tau
    return total
