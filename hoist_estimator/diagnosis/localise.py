"""Where the baseline and the measurement disagree: regions in time and in frequency.

Built from the residual tests (:mod:`~hoist_estimator.diagnosis.residual_tests`) on the
baseline's prediction, per pin:

* time, by winch mode: the residual's RMS beyond the pin noise while idle, hoisting and
  lowering (``excess`` = sqrt(max(ms - sigma^2, 0)) / sigma);
* time, the steps after operations: the idle stretches between operations whose residual
  mean differs from the others' (the friction state an operation leaves);
* frequency: the bands where measured and predicted power, or the coherent gain and phase,
  differ significantly (:func:`~hoist_estimator.diagnosis.residual_tests.psd_bands`), with
  "model has energy the data lacks" (ratio < 1) or the reverse;
* amplitude: the measured / predicted fluctuation gain binned by the fluctuation size
  (10 s running RMS) and its log-log slope: a gain that grows with the size (small
  fluctuations held back by sticking sheaves) is the friction's signature;
* load level: the residual against the model's hook load (a scale error shows as a slope);
* between sensors: pin 1 vs pin 2 of each crane (coherence, phase, gain) against the model's
  (:func:`~hoist_estimator.diagnosis.residual_tests.pin_pair`), in the wave band;
* the residual tests of the system-identification tradition: whiteness and the
  cross-correlation with the inputs (winch speed, heave, roll, pitch and their rates).

Every region is a JSON-ready dict with ``kind`` ("time", "frequency", "amplitude",
"load level", "sensors", "residual"), the pin, and the numbers.
"""
from __future__ import annotations

import math

import numpy as np

from hoist_estimator.diagnosis import residual_tests as rt
from hoist_estimator.diagnosis.prediction import PinPrediction
from hoist_estimator.io.config import Config

__all__ = ["localise", "WAVE_BAND_HZ"]

#: Band of pin 1 vs pin 2 comparisons [Hz] (wave periods 5-20 s).
WAVE_BAND_HZ = (0.05, 0.2)

_MODES = {0: "idle", 1: "hoisting", 2: "lowering"}


def _r(x, nd=4):
    x = float(x)
    return round(x, nd) if math.isfinite(x) else None


def _uniform(tr) -> bool:
    return tr.t_s.size > 64 and np.all(np.isfinite(tr.pin_force_N)) \
        and np.all(np.isfinite(tr.model_pin_force_N))


def localise(cfg: Config, pred: PinPrediction, split_s: float | None = None) -> list[dict]:
    """The regions of disagreement of ``pred`` (see the module docstring), most telling first
    within each kind. ``split_s`` only labels which part of the bag a time region is in."""
    out: list[dict] = []
    for tr in pred.traces:
        pin = f"{tr.crane}/{tr.sensor_id}"
        sigma = float(cfg.cranes[tr.crane].pins.noise_std_N)
        r = tr.residual_N
        if r.size < 64:
            continue
        level = float(np.mean(tr.pin_force_N))
        # -- time: winch modes
        for mode, name in _MODES.items():
            m = tr.winch_mode == mode
            if m.sum() < 20:
                continue
            ms = float(np.mean(r[m] ** 2))
            excess = math.sqrt(max(ms - sigma ** 2, 0.0)) / sigma
            if excess > 1.0:
                out.append({"kind": "time", "pin": pin, "what": f"while {name}",
                            "samples": int(m.sum()), "rms_residual_N": _r(math.sqrt(ms), 1),
                            "excess_over_noise": _r(excess, 2)})
        # -- time: idle stretches after operations
        labels = rt.segment_labels_between_operations(tr.winch_mode.astype(int))
        if np.unique(labels[labels >= 0]).size >= 2:
            seg = rt.by_segment(r, labels, ignore=(-1,))
            if seg.significant:
                for lab, mean, se, cnt in zip(seg.labels, seg.mean, seg.mean_se, seg.count):
                    if cnt < 20 or abs(mean) < 3.0 * max(se, 1e-9):
                        continue
                    ts = tr.t_s[labels == lab]
                    out.append({"kind": "time", "pin": pin,
                                "what": ("before the first operation" if lab == 0 else
                                         f"idle after operation {int(lab)}"),
                                "t_s": [_r(ts[0], 1), _r(ts[-1], 1)],
                                "part": ("held-out" if split_s is not None and ts[0] >= split_s
                                         else "fit"),
                                "mean_residual_N": _r(mean, 1),
                                "mean_residual_percent": _r(100.0 * mean / level, 3)})
        if not _uniform(tr):
            continue
        fs = tr.rate_hz
        # -- frequency
        try:
            bands = rt.psd_bands(tr.pin_force_N, tr.model_pin_force_N, fs, noise_std=sigma)
        except Exception:  # too short for a Welch estimate: no frequency region
            bands = None
        if bands is not None:
            for k in np.flatnonzero(bands.significant_bands):
                lo, hi = bands.bands_hz[k]
                ratio = float(bands.ratio[k])
                out.append({"kind": "frequency", "pin": pin, "band_hz": [_r(lo, 3), _r(hi, 3)],
                            "psd_ratio_measured_over_model": _r(ratio, 3),
                            "gain": _r(bands.gain[k], 3), "phase_deg": _r(bands.phase_deg[k], 1),
                            "coherence": _r(bands.coherence[k], 3),
                            "reading": ("model has energy the data lacks" if ratio < 1.0
                                        else "data has energy the model lacks"),
                            "p_value": float(f"{bands.p_value[k]:.3g}")})
        # -- amplitude: measured / predicted fluctuation gain against the fluctuation size
        try:
            amp = rt.amplitude_dependence(tr.pin_force_N - np.mean(tr.pin_force_N),
                                          tr.model_pin_force_N - np.mean(tr.model_pin_force_N),
                                          n_bins=6, window=int(round(10 * fs)))
            if amp.significant:
                out.append({"kind": "amplitude", "pin": pin,
                            "gain_by_size": [_r(g, 3) for g in amp.gain],
                            "size_N": [_r(x, 0) for x in amp.size],
                            "log_log_slope": _r(amp.slope, 3),
                            "slope_se": _r(amp.slope_se, 3),
                            "reading": ("large fluctuations reach the pins less than the "
                                        "model says (saturation)" if amp.slope < 0 else
                                        "small fluctuations reach the pins less than the model "
                                        "says (sheaves that stick hold them back)")})
        except Exception:  # too few samples for the bins: no amplitude region
            pass
        # -- load level: residual against the model's hook load
        try:
            lev = rt.load_level_dependence(r, tr.model_hook_load_N, n_bins=6)
            if lev.significant:
                out.append({"kind": "load level", "pin": pin, "slope_N_per_N": _r(lev.slope, 6),
                            "slope_se": _r(lev.slope_se, 6),
                            "mean_residual_by_level_N": [_r(m, 0) for m in lev.mean]})
        except Exception:
            pass
        # -- residual tests
        try:
            w = rt.whiteness(r, max_lag=min(100, r.size // 5))
            xc = rt.input_cross_correlation(r, tr.inputs(), max_lag=min(50, r.size // 10))
        except Exception:
            continue
        strongest = xc.strongest
        out.append({"kind": "residual", "pin": pin, "white": not w.significant,
                    "ljung_box_p": float(f"{w.p_value:.3g}"),
                    "strongest_input": strongest.name,
                    "input_max_abs_rho": _r(strongest.max_abs_rho, 3),
                    "input_lag_s": _r(strongest.lag_at_max / fs, 2),
                    "input_correlated": bool(strongest.significant)})
    # -- sensors: pin 1 vs pin 2 of each crane
    for crane in pred.cranes:
        try:
            a, b = pred.pin(crane, 1), pred.pin(crane, 2)
        except KeyError:
            continue
        n = min(a.t_s.size, b.t_s.size)
        if n < 256 or not (_uniform(a) and _uniform(b)):
            continue
        try:
            pp = rt.pin_pair(a.pin_force_N[:n], b.pin_force_N[:n], a.rate_hz, WAVE_BAND_HZ,
                             p1_model=a.model_pin_force_N[:n], p2_model=b.model_pin_force_N[:n])
        except Exception:
            continue
        if pp.significant:
            out.append({"kind": "sensors", "pin": f"{crane}/1-2", "band_hz": list(WAVE_BAND_HZ),
                        "phase_difference_deg": _r(pp.phase_difference_deg, 2),
                        "gain_ratio": _r(pp.gain_ratio, 4),
                        "coherence_measured": _r(pp.measured.coherence, 3),
                        "coherence_model": _r(pp.model.coherence, 3) if pp.model else None,
                        "p_value": float(f"{pp.p_value:.3g}")})
    return out
