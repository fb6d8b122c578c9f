"""The missing-effect workflow: compare, test each candidate's signature, fit, select, repeat.

1. The baseline model (a config and its enabled effects) runs on the bag's measured inputs
   (:func:`~hoist_estimator.diagnosis.prediction.predict_pins`). The bag is split in time: the
   first ``1 - holdout_fraction`` is the fit part, the rest the held-out part. Nothing but the
   sensor streams is used (no ``/truth``, no bag metadata).
2. Signature of each candidate not yet in the model (:mod:`~hoist_estimator.diagnosis.
   catalogue`): its footprint d = prediction with the effect at its probe values - baseline
   prediction, on the fit part. It fires when the residual holds a significant multiple of
   d (the score test, :func:`~hoist_estimator.diagnosis.gap.score_t`, ``|t| >
   score_threshold``) that explains a real share of the residual power beyond the noise
   (:func:`~hoist_estimator.diagnosis.gap.explained_fraction` ``> explained_threshold``):
   a missing effect's footprint explains most of the residual (measured 73-97 %), the other
   candidates' a few percent.
   ``pin_calibration`` has four footprints (scale and offset of pin 1 or pin 2) and fires on
   the largest. ``nonlinear_wire_stiffness`` is only tested in a bag whose hook load changes
   by at least ``min_load_range`` of the largest reading (:func:`load_range`: a lift-off or a
   set-down, where the rope's strain sweeps its range): while the load hangs free the heave
   mode is far above the waves, the stiffness hardly reaches the pins, and its footprint is
   the chaotic part of the stick-slip (in earlier studies of free-hanging bags it was
   added after the right effect 3 times in 60 cases and fitted only that floor).
3. Every candidate that fired is fitted on the fit part (one parameter: a 7-point grid and
   three zooming grids around the best point, 17 model runs; Nelder-Mead for two parameters;
   linear least squares for a pin's scale and offset), then judged on the held-out part:
   its held-out residual against the current model's, as a BIC change
   ``n_eff ln(SSE_new / SSE_old) + k ln(n_eff)`` with ``n_eff`` the held-out residual's
   effective sample count (:func:`~hoist_estimator.diagnosis.gap.effective_samples`; the
   residual of a model that misses something is not white, and counting every sample would
   make any extra parameter look significant).
4. The candidate with the most negative BIC change is added if that change is below
   ``-bic_threshold`` and it shrinks the held-out gap by at least ``min_gain`` (and by
   ``min_gap_drop`` absolute, or the residual beyond the noise by ``min_excess_drop`` pin-noise
   stds); its fitted
   parameters stay in the model. Repeat from 2 until nothing fires, nothing helps enough,
   ``max_effects`` were added, or the held-out residual is white and uncorrelated with the
   inputs. The held-out residual's Ljung-Box Q before and after is reported as evidence; it
   is no criterion (an earlier rule required Q to grow by at most 10 %, against a stiffness added
   after a pin calibration in a free-hanging bag; the load-range gate of step 2 now keeps
   that out, and the Q rule blocked a right ``sensor_dynamics`` after ``sheave_friction``
   whose remaining residual, the stick-slip floor, is coloured: 0.378 -> 0.268).
5. Evidence on what is left: the floor (:func:`~hoist_estimator.diagnosis.gap.model_spread`),
   the held-out spread between the final model and the same model with the load mass changed
   by ``+-FLOOR_MASS_CHANGE`` (two more runs, not counted in ``model_runs``): how far apart two
   runs that no measurement could tell apart end up. A final gap near it is the stick-slip's
   unpredictability. And the spectral gap before and after
   (:func:`~hoist_estimator.diagnosis.gap.spectral_gap`): the held-out gap of the pins' PSDs,
   which the stick-slip's phase does not scramble. It decides nothing either.
6. Recalibration (:mod:`~hoist_estimator.diagnosis.recalibration`): every effect the model
   has is a parameter group offered in each round beside the missing effects, with the same
   signature, fit and held-out judgement; the best step of a round, of either kind, is
   taken. Accepted groups are ``recalibrated`` and refitted with later steps like added
   effects.
7. The verdict (:func:`explained_verdict`): ``explained`` is False when the final held-out
   gap exceeds ``max(EXPLAINED_FLOOR_FACTOR floor, floor + EXPLAINED_MARGIN)`` (after a
   phase-free step, the spectral gap exceeds ``EXPLAINED_SPECTRAL_LIMIT``); then
   :func:`remaining_regions` says where, per pin and per window of the held-out part.
"""
from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import dataclass, field
from typing import Callable

import numpy as np
from scipy.optimize import minimize

from hoist_estimator.diagnosis.catalogue import CATALOGUE, Candidate, Param
from hoist_estimator.diagnosis.gap import (GapStats, effective_samples, explained_fraction, gap,
                                           model_spread, noise_variances, score_t,
                                           spectral_gap)
from hoist_estimator.diagnosis.prediction import PinPrediction, predict_pins
from hoist_estimator.diagnosis.residual_tests import input_cross_correlation, whiteness
from hoist_estimator.errors import InputError
from hoist_estimator.io.config import Config, replace_effects
from hoist_estimator.simulation.recording import Recording

__all__ = ["DiagnoseSettings", "CandidateResult", "DiagnosisStep", "DiagnosisResult",
           "diagnose", "starts_at_rest", "load_range", "floor_gap", "FLOOR_MASS_CHANGE",
           "PROBES", "explained_verdict", "remaining_regions", "EXPLAINED_FLOOR_FACTOR",
           "EXPLAINED_MARGIN", "EXPLAINED_SPECTRAL_LIMIT"]

#: Parameter values at which a candidate's footprints are taken (module docstring, step 2);
#: the signature is the strongest of them. Default: the catalogue's nominal. Several where
#: the footprint's shape depends on the value (a latency shifts it in time; less and more
#: damping than nominal; a softer and a stiffer rope or boom wire).
PROBES: dict[str, list[dict[str, float]]] = {
    "nonlinear_wire_stiffness": [{"ea0_N": 1.2e8}, {"ea0_N": 0.95e8}],
    "sensor_dynamics": [{"time_constant_s": tau, "latency_s": lat}
                        for tau in (0.15, 0.5) for lat in (0.05, 0.2, 0.4)],
    "wire_damping": [{"log_decrement_factor": 0.4}, {"log_decrement_factor": 2.5}],
    "boom_flexibility": [{"boom_wire_ea_N": 2.0e8}, {"boom_wire_ea_N": 1.2e8}],
}


@dataclass(frozen=True)
class DiagnoseSettings:
    """Tuning of :func:`diagnose`.

    Attributes
    ----------
    holdout_fraction : float
        Share of the bag (its end) held out for judging [-].
    settle_s : float or None
        Model settling time dropped at the start [s]. None: 0 when the bag starts with the
        vessel at rest (:func:`starts_at_rest`: the model, which starts at rest, is then in
        step from the first sample), else the prediction's default
        (:data:`~hoist_estimator.diagnosis.prediction.DEFAULT_SETTLE_S`).
    score_threshold : float
        |t| of the score test a firing signature needs [-].
    explained_threshold : float
        Share of the residual power beyond the noise a firing signature must explain [-].
    bic_threshold : float
        BIC decrease an added effect must bring on the held-out part [-].
    min_gain : float
        Relative shrink of the held-out gap an added effect must bring [-].
    min_gap_drop : float
        Absolute shrink of the held-out gap an added effect must bring [-] (near the floor of
        the friction's stick-slip a fifth of a small gap is no evidence), unless it lowers
        the held-out RMS residual beyond the noise by ``min_excess_drop`` pin-noise stds.
    min_excess_drop : float
        A drop of the held-out RMS residual beyond the noise (:attr:`GapStats.excess_rms_N`)
        of this many pin-noise stds counts as an absolute shrink whatever the gap's scale [-].
        The gap is normalised by the pins' variance, which a lift-off from a landed load makes
        ~40x larger than the waves do: a 5 kN drop there is a gap drop of 0.02 (measured, quay
        lift with EA0 1.56e8 N: 0.027 -> 0.008). In a free-hanging bag one noise std (2 kN) is
        a gap drop of 0.25 or more, so this adds nothing there.
    max_effects : int
        Most effects added.
    jobs : int
        Worker processes for the fits of one round, the grid points of a one-parameter fit,
        the probes that re-run the model and the floor's two runs (forked; 1: all in this
        process, as inside a worker process of a study), for bags of at least
        ``PARALLEL_MIN_S``. The result does not depend on it.
    fit_window_s : float
        Length of the fit part used by the fits and the probes that re-run the model [s]
        (bounds the cost of a long bag; the closed-form fits and the probes of the sensor
        effects use the whole fit part). 360 s is the whole fit part of a 600 s bag, the
        longest of the studies; with 600 s the benchmark's 30 min bag
        (``benchmarks/bench_diagnose.py``) took 144 s against 103 s at the same load, for the
        same result (both effects named, held-out gap 0.270).
    max_evals : int
        Model runs per parameter of a fit that re-runs the model.
    min_load_range : float
        Range of the 10 s mean pin readings, as a share of the largest, a bag needs for the
        candidates with ``needs_load_change`` (``nonlinear_wire_stiffness``) to be tested
        [-] (module docstring, step 2).
    recalibrate : bool
        Also test the parameters of the effects the model has
        (:mod:`~hoist_estimator.diagnosis.recalibration`), in the same rounds.
    """

    holdout_fraction: float = 0.4
    settle_s: float | None = None
    score_threshold: float = 3.0
    explained_threshold: float = 0.25
    bic_threshold: float = 10.0
    min_gain: float = 0.2
    min_gap_drop: float = 0.03
    min_excess_drop: float = 1.0
    max_effects: int = 3
    jobs: int = 1
    fit_window_s: float = 360.0
    max_evals: int = 17
    min_load_range: float = 0.25
    recalibrate: bool = True

    def __post_init__(self) -> None:
        if not 0.1 <= self.holdout_fraction <= 0.7:
            raise InputError(f"holdout fraction must be in [0.1, 0.7], got {self.holdout_fraction}")
        if self.max_effects < 0:
            raise InputError("max_effects must be >= 0")


@dataclass
class CandidateResult:
    """One candidate in one round: its signature, and its fit if the signature fired."""

    name: str
    score_t: float
    fired: bool
    explained: float = 0.0
    note: str = ""
    #: "effect" (a missing effect added) or "recalibration" (an effect the model has, its
    #: parameters refitted)
    kind: str = "effect"
    spectral_gap: float = float("nan")
    params: dict[str, float] = field(default_factory=dict)
    fit_gap: float = float("nan")
    heldout_gap: float = float("nan")
    delta_bic: float = float("nan")
    model_runs: int = 0
    refits: dict = field(default_factory=dict)
    whiteness: tuple = ()
    # the fitted model (held for the selection; not part of the JSON)
    prediction: PinPrediction | None = field(default=None, repr=False)
    config: Config | None = field(default=None, repr=False)
    heldout: GapStats | None = field(default=None, repr=False)

    def to_json(self) -> dict:
        return {"name": self.name, "kind": self.kind, "score_t": _r(self.score_t),
                "fired": self.fired,
                "explained": _r(self.explained), "note": self.note,
                "params": {k: _r(v) for k, v in self.params.items()},
                "fit_gap": _r(self.fit_gap), "heldout_gap": _r(self.heldout_gap),
                "delta_bic": _r(self.delta_bic), "spectral_gap": _r(self.spectral_gap),
                "model_runs": self.model_runs,
                "refitted": {n: {k: _r(v) for k, v in p.items()} for n, p in self.refits.items()}}


@dataclass
class DiagnosisStep:
    """An added effect (``kind`` "effect"), or an effect the model has whose parameters were
    refitted (``kind`` "recalibration"): its fitted parameters, the held-out gap before and
    after, evidence. A recalibration also has its parameters before and after in the config's
    terms (``params`` are the fitted ones, e.g. the friction's scale)."""

    name: str
    params: dict[str, float]
    gap_before: float
    gap_after: float
    evidence: dict
    kind: str = "effect"
    params_before: dict[str, float] = field(default_factory=dict)
    params_after: dict[str, float] = field(default_factory=dict)

    def to_json(self) -> dict:
        if self.kind == "recalibration":
            return {"name": self.name,
                    "params_before": {k: _r(v) for k, v in self.params_before.items()},
                    "params_after": {k: _r(v) for k, v in self.params_after.items()},
                    "fitted": {k: _r(v) for k, v in self.params.items()},
                    "gap_before": _r(self.gap_before), "gap_after": _r(self.gap_after),
                    "evidence": self.evidence}
        return {"name": self.name, "params": {k: _r(v) for k, v in self.params.items()},
                "gap_before": _r(self.gap_before), "gap_after": _r(self.gap_after),
                "evidence": self.evidence}


@dataclass
class DiagnosisResult:
    """What :func:`diagnose` found (``to_json`` gives the CLI's ``--json``)."""

    identified: list[str]
    gap_before: float
    gap_after: float
    steps: list[DiagnosisStep]
    where: list[dict]
    rounds: list[list[CandidateResult]]
    baseline_effects: list[str]
    split_s: float
    span_s: tuple[float, float]
    stop_reason: str
    elapsed_s: float
    model_runs: int
    floor_gap: float
    spectral_gap_before: float
    spectral_gap_after: float
    config: Config
    before: PinPrediction
    after: PinPrediction
    #: recalibrations of the baseline's own effects (kind "recalibration"), in the order taken
    recalibrated: list[DiagnosisStep] = field(default_factory=list)
    #: every step taken, both kinds, in order (the gap chart)
    sequence: list[DiagnosisStep] = field(default_factory=list)
    #: the verdict (:func:`explained_verdict`): False when the final gap stays above the floor
    #: by more than the margin
    explained: bool = True
    explained_by: str = "gap"
    explained_limit: float = float("nan")
    #: where the final model and the pins still disagree (empty when explained)
    remaining: list[dict] = field(default_factory=list)

    def to_json(self) -> dict:
        return {"identified": list(self.identified),
                "recalibrated": [s.to_json() for s in self.recalibrated],
                "explained": bool(self.explained), "explained_by": self.explained_by,
                "explained_limit": _r(self.explained_limit), "remaining": self.remaining,
                "gap_before": _r(self.gap_before),
                "gap_after": _r(self.gap_after), "steps": [s.to_json() for s in self.steps],
                "sequence": [{"kind": s.kind, "name": s.name, "gap_before": _r(s.gap_before),
                              "gap_after": _r(s.gap_after)} for s in self.sequence],
                "where": self.where, "baseline_effects": list(self.baseline_effects),
                "landed_support_N": _r(self.before.landed_support_N),
                "fit_part_s": [_r(self.span_s[0]), _r(self.split_s)],
                "heldout_part_s": [_r(self.split_s), _r(self.span_s[1])],
                "rounds": [[c.to_json() for c in r] for r in self.rounds],
                "stop_reason": self.stop_reason, "floor_gap": _r(self.floor_gap),
                "spectral_gap_before": _r(self.spectral_gap_before),
                "spectral_gap_after": _r(self.spectral_gap_after),
                "elapsed_s": _r(self.elapsed_s), "model_runs": self.model_runs}


def _r(x: float) -> float | None:
    x = float(x)
    return round(x, 6) if math.isfinite(x) else None


# ---------------------------------------------------------------------------------------------
# helpers on predictions
# ---------------------------------------------------------------------------------------------


def _aligned(a: PinPrediction, b: PinPrediction, t0: float, t1: float, noise: list[float]):
    """Per pin: residual of ``a``, the footprint b - a on the samples both cover, and the pin's
    noise variance (``noise`` per trace of ``a``); pins without common samples are left out."""
    res, foot, var = [], [], []
    for tr, v in zip(a.traces, noise):
        try:
            tb = b.pin(tr.crane, tr.sensor_id)
        except KeyError:
            continue
        lo = max(t0, tr.t_s[0] if tr.t_s.size else t0, tb.t_s[0] if tb.t_s.size else t0)
        hi = min(t1, tr.t_s[-1] if tr.t_s.size else t1, tb.t_s[-1] if tb.t_s.size else t1)
        ma = (tr.t_s >= lo) & (tr.t_s <= hi)
        mb = (tb.t_s >= lo) & (tb.t_s <= hi)
        if ma.sum() != mb.sum() or ma.sum() < 3:
            continue
        res.append(tr.residual_N[ma])
        foot.append(tb.model_pin_force_N[mb] - tr.model_pin_force_N[ma])
        var.append(v)
    return res, foot, var


def _residuals(pred: PinPrediction) -> list[np.ndarray]:
    return [tr.residual_N for tr in pred.traces]


def _to_unit(p: Param, x: float) -> float:
    if p.log:
        return (math.log(x) - math.log(p.lo)) / (math.log(p.hi) - math.log(p.lo))
    return (x - p.lo) / (p.hi - p.lo)


def _from_unit(p: Param, u: float) -> float:
    u = min(max(float(u), 0.0), 1.0)
    if p.log:
        return math.exp(math.log(p.lo) + u * (math.log(p.hi) - math.log(p.lo)))
    return p.lo + u * (p.hi - p.lo)


class _Runner:
    """Model runs of one diagnosis (counts them; one place for the prediction's options)."""

    def __init__(self, rec: Recording, settle_s: float | None) -> None:
        self.rec = rec
        self.kw = {} if settle_s is None else {"settle_s": float(settle_s)}
        self.runs = 0

    def predict(self, cfg: Config, t_end_s: float | None = None) -> PinPrediction:
        self.runs += 1
        return predict_pins(cfg, self.rec, t_end_s=t_end_s, **self.kw)


# ---------------------------------------------------------------------------------------------
# fits
# ---------------------------------------------------------------------------------------------


def _sse(pred: PinPrediction) -> float:
    s = 0.0
    for tr in pred.traces:
        r = tr.residual_N
        r = r[np.isfinite(r)]
        s += float(r @ r)
    return s


#: Offsets of the zoom grids of a one-parameter fit, in units of the current grid step (a third
#: of the previous one): the coarse grid's step 0.15 (unit range) ends at 0.0083.
_ZOOMS = ((-2 / 3, -1 / 3, 1 / 3, 2 / 3), (-2 / 3, -1 / 3, 1 / 3, 2 / 3), (-1 / 2, 1 / 2))


def _fit_rerun(cand: Candidate, cfg: Config, runner: _Runner, t_fit: tuple[float, float],
               max_evals: int, jobs: int = 1) -> tuple[dict[str, float], int]:
    """Fit a candidate that re-runs the model: minimise the fit window's SSE (the points of
    each grid of a one-parameter fit in ``jobs`` worker processes; the same result)."""
    params = cand.params
    runs0 = runner.runs
    cache: dict[tuple, float] = {}

    def _key(u) -> tuple:
        return tuple(round(float(x), 4) for x in np.atleast_1d(u))

    def sse_at(key: tuple) -> float:
        vals = {p.name: _from_unit(p, x) for p, x in zip(params, key)}
        try:
            pred = runner.predict(cand.apply(cfg, vals), t_end_s=t_fit[1])
            return _sse(pred.segment(t_fit[0], t_fit[1]))
        except Exception:  # a parameter set the model cannot run is simply bad
            return math.inf

    def sse_of(u: np.ndarray) -> float:
        key = _key(u)
        if key not in cache:
            cache[key] = sse_at(key)
        return cache[key]

    def sse_many(us, budget: bool = False) -> None:
        """Evaluate the points ``us`` not yet evaluated, in order; with ``budget`` only
        while the evaluated points stay below ``max_evals`` (as one at a time would)."""
        new: list[tuple] = []
        for u in us:
            key = _key(u)
            if key in cache or key in new:
                continue
            if budget and len(cache) + len(new) >= max_evals:
                break
            new.append(key)
        values, in_children = _map(sse_at, new, jobs)
        if in_children:
            runner.runs += len(new)
        cache.update(zip(new, values))

    if len(params) == 1:
        # a coarse grid first, then grids zooming in on the best point so far (the
        # stick-slip makes the objective rough: a bounded Brent search between the best grid
        # point's neighbours was led astray by it and often ended on the grid point itself,
        # e.g. a damping factor 3.48 for a true 3.72 in a crane_ops bag, whose held-out gap
        # was 0.060 against 0.028 at the truth)
        step = 0.15
        grid = np.linspace(0.05, 0.95, 7)
        # (the identified start of a recalibration after the grid)
        sse_many(list(grid) + list(getattr(cand, "seeds", ())))
        for offsets in _ZOOMS:
            if len(cache) >= max_evals:
                break
            u_best = min(cache, key=cache.get)[0]
            sse_many([u_best + o * step for o in offsets if 0.0 <= u_best + o * step <= 1.0],
                     budget=True)
            step /= 3.0
        best = np.array([min(cache, key=cache.get)[0]])
    else:
        x0 = np.array([_to_unit(p, p.start) for p in params])
        res = minimize(sse_of, x0, method="Nelder-Mead", bounds=[(0.0, 1.0)] * len(params),
                       options={"maxfev": max_evals * len(params), "xatol": 0.02,
                                "fatol": 1e-4 * max(sse_of(x0), 1.0),
                                "initial_simplex": np.vstack([x0] + [
                                    np.clip(x0 + 0.3 * np.eye(len(params))[i], 0, 1)
                                    if x0[i] < 0.7 else x0 - 0.3 * np.eye(len(params))[i]
                                    for i in range(len(params))])})
        best = np.atleast_1d(res.x)
    # the best evaluated point (the optimiser's last x may not be one)
    key = min(cache, key=cache.get) if cache else tuple(best)
    return {p.name: _from_unit(p, x) for p, x in zip(params, key)}, runner.runs - runs0


def _fit_sensor_dynamics(cand: Candidate, cfg: Config, base: PinPrediction,
                         t_fit: tuple[float, float]) -> dict[str, float]:
    params = cand.params
    seg = base.segment(*t_fit)

    def sse_of(u):
        vals = {p.name: _from_unit(p, x) for p, x in zip(params, u)}
        return _sse(seg.with_sensor_effects(cand.apply(cfg, vals)))

    best, best_f = None, math.inf
    for start in ((0.3, 0.2), (0.7, 0.6), (0.2, 0.7)):
        res = minimize(sse_of, np.array(start), method="Nelder-Mead",
                       bounds=[(0.0, 1.0)] * 2, options={"maxfev": 80, "xatol": 0.005})
        if res.fun < best_f:
            best, best_f = res.x, res.fun
    return {p.name: _from_unit(p, x) for p, x in zip(params, best)}


def _fit_pin_calibration(cand: Candidate, base: PinPrediction, t_fit: tuple[float, float]
                         ) -> dict[str, float]:
    """Least squares of measured = scale x predicted + offset on the pins of one sensor id,
    for each id; the id whose fit removes the most squared residual."""
    seg = base.segment(*t_fit)
    (p_scale, p_off) = cand.params
    best = None
    for sid in cand.discrete["sensor_id"]:
        xs, ys = [], []
        for tr in seg.traces:
            if tr.sensor_id == sid:
                ok = np.isfinite(tr.pin_force_N) & np.isfinite(tr.model_pin_force_N)
                xs.append(tr.model_pin_force_N[ok])
                ys.append(tr.pin_force_N[ok])
        if not xs:
            continue
        x, y = np.concatenate(xs), np.concatenate(ys)
        a, b = np.linalg.lstsq(np.column_stack([x, np.ones_like(x)]), y, rcond=None)[0]
        a = float(np.clip(a, p_scale.lo, p_scale.hi))
        b = float(np.clip(np.mean(y - a * x), p_off.lo, p_off.hi))
        gain = float(np.sum((y - x) ** 2) - np.sum((y - a * x - b) ** 2))
        if best is None or gain > best[0]:
            best = (gain, {"sensor_id": float(sid), p_scale.name: a, p_off.name: b})
    return best[1] if best else cand.nominal()


# ---------------------------------------------------------------------------------------------
# the workflow
# ---------------------------------------------------------------------------------------------


def _fit_one(cand: Candidate, cfg: Config, pred: PinPrediction, runner: _Runner,
             t_fit: tuple[float, float], t_fit_rerun: tuple[float, float],
             settings: DiagnoseSettings) -> dict[str, float]:
    """Fit one candidate onto ``cfg`` (whose prediction is ``pred``)."""
    if cand.name == "pin_calibration":
        return _fit_pin_calibration(cand, pred.with_sensor_effects(_without(cfg, cand.name)),
                                    t_fit)
    if not cand.rerun:
        return _fit_sensor_dynamics(cand, cfg, pred, t_fit)
    return _fit_rerun(cand, cfg, runner, t_fit_rerun, settings.max_evals, settings.jobs)[0]


_MAPPED: tuple[Callable, list] | None = None


def _call_mapped(i: int):
    fn, items = _MAPPED
    return fn(items[i])


def _map(fn: Callable, items: list, jobs: int) -> tuple[list, bool]:
    """``[fn(x) for x in items]``, in up to ``jobs`` forked worker processes where there are
    several items (the fits of one round are independent); sequential inside a worker
    process or with ``jobs`` 1. Returns the results and whether workers ran them."""
    import multiprocessing as mp

    global _MAPPED
    if jobs <= 1 or len(items) <= 1 or mp.current_process().daemon \
            or "fork" not in mp.get_all_start_methods():
        return [fn(x) for x in items], False
    _MAPPED = (fn, items)  # the workers inherit it (only indices and results are pickled)
    try:
        with mp.get_context("fork").Pool(min(jobs, len(items))) as pool:
            return pool.map(_call_mapped, range(len(items)), chunksize=1), True
    finally:
        _MAPPED = None


def _without(cfg: Config, name: str) -> Config:
    # (not validated again: see Candidate.apply)
    return dataclasses.replace(cfg, effects=dataclasses.replace(
        cfg.effects, enabled=tuple(e for e in cfg.effects.enabled if e != name)))


def _predict_like(runner: _Runner, cfg: Config, pred: PinPrediction, cand: Candidate
                  ) -> PinPrediction:
    """The prediction of ``cfg``: a new run if ``cand`` changes the model, else ``pred``'s
    model record with ``cfg``'s sensor effects."""
    return runner.predict(cfg) if cand.rerun else pred.with_sensor_effects(cfg)


def _refit_added(steps: list, cfg: Config, pred: PinPrediction, runner: _Runner,
                 t_fit: tuple[float, float], t_fit_rerun: tuple[float, float],
                 settings: DiagnoseSettings, fitters: dict
                 ) -> tuple[Config, PinPrediction, dict]:
    """One coordinate pass over the steps of earlier rounds (added effects and
    recalibrations, ``fitters[(kind, name)]`` the candidate or group of each): each refitted
    with all the others (and the new candidate) held. An effect fitted while another was
    missing absorbs part of it (a low-pass the model lacks makes the friction fit high)."""
    refits = {}
    for step in steps:
        cand = fitters[(step.kind, step.name)]
        params = _fit_one(cand, cfg, pred, runner, t_fit, t_fit_rerun, settings)
        cfg = cand.apply(cfg, params)
        pred = _predict_like(runner, cfg, pred, cand)
        refits[step.name] = params
    return cfg, pred, refits


def _probe(cand: Candidate, cfg: Config, base: PinPrediction, runner: _Runner,
           t_fit: tuple[float, float], t_probe: tuple[float, float] | None = None
           ) -> tuple[float, float]:
    """The signature on the fit part (step 2): the score-test |t| and the explained share of
    the residual power of the candidate's strongest footprint. A candidate that re-runs the
    model is probed on ``t_probe`` (the fit window) where that is shorter."""
    t0, t1 = t_fit
    seg = base.segment(t0, t1 - 1.0)
    noise = noise_variances(cfg, seg)
    best = (0.0, 0.0)
    if cand.name == "pin_calibration":
        for sid in cand.discrete["sensor_id"]:
            for kind in ("scale", "offset"):
                res, foot = [], []
                for tr in seg.traces:
                    res.append(tr.residual_N)
                    if tr.sensor_id != sid:
                        foot.append(np.zeros_like(tr.residual_N))
                    elif kind == "scale":  # a 1 % scale error of this pin
                        foot.append(0.01 * tr.model_pin_force_N)
                    else:  # a 7 kN offset (a third of the range, see the catalogue)
                        foot.append(np.full_like(tr.residual_N, 7e3))
                t = abs(score_t(res, foot))
                if t > best[0]:
                    best = (t, explained_fraction(res, foot, noise))
        return best
    if cand.rerun and t_probe is not None:  # a long bag: the fit window bounds the cost
        t1 = min(t1, t_probe[1])
    for probe_values in getattr(cand, "probes", None) or PROBES.get(cand.name, [{}]):
        vals = {**cand.nominal(), **probe_values}
        if cand.rerun:
            probe = runner.predict(cand.apply(cfg, vals), t_end_s=t1)
        else:
            probe = base.with_sensor_effects(cand.apply(cfg, vals))
        res, foot, var = _aligned(base, probe, t0, t1 - 1.0, noise)
        t = abs(score_t(res, foot))
        if t > best[0]:
            best = (t, explained_fraction(res, foot, var))
    return best


def _ljung_box_total(pred: PinPrediction, max_lag: int = 50) -> float:
    """Sum over the pins of the Ljung-Box Q of the residual (its autocorrelation's size)."""
    q = 0.0
    for tr in pred.traces:
        r = tr.residual_N[np.isfinite(tr.residual_N)]
        if r.size > 4 * max_lag:
            q += whiteness(r, max_lag).q_statistic
    return q


def _residual_is_white(pred: PinPrediction, max_lag: int = 50) -> bool:
    """Every pin's held-out residual passes the Ljung-Box test and shows no significant
    cross-correlation with the inputs (winch speed, heave, roll, pitch, their rates)."""
    for tr in pred.traces:
        r = tr.residual_N
        if r.size <= 4 * max_lag or not np.all(np.isfinite(r)):
            return False
        if whiteness(r, max_lag).significant:
            return False
        if input_cross_correlation(r, tr.inputs(), max_lag).significant:
            return False
    return True


def load_range(pred: PinPrediction, window_s: float = 10.0) -> float:
    """How much the hook load changes over a bag [-]: per pin the range of its measured
    readings' ``window_s`` moving mean over the largest |reading| of that mean; the largest
    over the pins (a free-hanging bag: a few %, the waves average out; a lift-off from the
    landed tension: ~0.8)."""
    out = 0.0
    for tr in pred.traces:
        y = tr.pin_force_N[np.isfinite(tr.pin_force_N)]
        if y.size < 3:
            continue
        dt = float(np.median(np.diff(tr.t_s))) if tr.t_s.size > 1 else 1.0
        n = max(1, min(y.size, int(round(window_s / max(dt, 1e-9)))))
        m = np.convolve(y, np.ones(n) / n, mode="valid")
        top = float(np.max(np.abs(m)))
        if top > 0.0:
            out = max(out, float(m.max() - m.min()) / top)
    return out


def starts_at_rest(rec: Recording, window_s: float = 2.0, fraction: float = 0.02) -> bool:
    """Whether the MRU shows the vessel at rest in the bag's first ``window_s`` [s]: every
    motion and rate below ``fraction`` of its standard deviation over the bag."""
    m = rec.mru
    if m is None or np.asarray(m.t_s).size < 10:
        return False
    t = np.asarray(m.t_s, dtype=float)
    first = t <= t[0] + window_s
    for name in ("heave_m", "roll_rad", "pitch_rad", "heave_rate", "roll_rate", "pitch_rate"):
        x = np.asarray(getattr(m, name), dtype=float)
        sd = float(np.nanstd(x))
        if sd > 0 and float(np.nanmax(np.abs(x[first]))) > fraction * sd:
            return False
    return True


def _delta_bic(sse_new: float, sse_old: float, n_eff: float, k: int) -> float:
    if not (sse_new > 0 and sse_old > 0 and n_eff > 1):
        return float("nan")
    return n_eff * math.log(sse_new / sse_old) + k * math.log(n_eff)


def diagnose(cfg: Config, rec: Recording, *, baseline_effects: list[str] | None = None,
             settings: DiagnoseSettings = DiagnoseSettings(),
             progress: Callable[[str], None] | None = None) -> DiagnosisResult:
    """Find the effects the model misses in a recording (module docstring).

    Parameters
    ----------
    cfg : Config
        The model's config; its ``effects.enabled`` is the baseline unless
        ``baseline_effects`` replaces it.
    rec : Recording
        The bag's sensor streams (truth and metadata are dropped before anything is used).
    baseline_effects : list of str, optional
        The baseline's effects (``[]``: none).
    settings : DiagnoseSettings
    progress : callable, optional
        ``progress(message)`` at every stage (one line each).

    Returns
    -------
    DiagnosisResult

    Notes
    -----
    Every BLAS call inside runs on one thread (:func:`~hoist_estimator.diagnosis.threads.
    blas_threads`; the parallelism is ``settings.jobs``).
    """
    from hoist_estimator.diagnosis.threads import blas_threads

    with blas_threads(1):
        return _diagnose(cfg, rec, baseline_effects, settings, progress)


def _diagnose(cfg: Config, rec: Recording, baseline_effects: list[str] | None,
              settings: DiagnoseSettings, progress: Callable[[str], None] | None
              ) -> DiagnosisResult:
    t_start = time.perf_counter()
    say = progress or (lambda msg: None)
    rec = rec.without_truth()
    rec.meta = {}
    if baseline_effects is not None:
        cfg = replace_effects(cfg, baseline_effects)
    settle = settings.settle_s
    if settle is None and starts_at_rest(rec):
        settle = 0.0
    runner = _Runner(rec, settle)
    say("baseline model on the measured inputs ...")
    base_full = runner.predict(cfg)
    span = (base_full.t_start_s, base_full.t_end_s)
    split = span[0] + (1.0 - settings.holdout_fraction) * (span[1] - span[0])
    t_fit = (span[0], split)
    t_fit_rerun = (span[0], min(split, span[0] + settings.fit_window_s))
    held = lambda p: p.segment(split, None)  # noqa: E731
    if span[1] - span[0] < PARALLEL_MIN_S and settings.jobs > 1:
        settings = dataclasses.replace(settings, jobs=1)
    g0 = gap(cfg, held(base_full))
    load_span = load_range(base_full)
    say(f"baseline {list(cfg.effects.enabled) or 'none'}: held-out gap {g0.gap:.3f} "
        f"(RMS residual {g0.rms_residual_N / 1e3:.1f} kN, pin noise {g0.noise_rms_N / 1e3:.1f} kN)")
    current, cur_cfg, cur_gap = base_full, cfg, g0
    groups: list = []
    if settings.recalibrate:
        from hoist_estimator.diagnosis.recalibration import groups_for

        groups = groups_for(cfg, rec)
        if groups:
            say("recalibration groups (the baseline's own effects): "
                + ", ".join(g.name for g in groups))
    fitters: dict = {("recalibration", g.name): g for g in groups}
    fitters.update({("effect", c.name): c for c in CATALOGUE.values()})
    steps: list[DiagnosisStep] = []        # added effects
    recalibrated: list[DiagnosisStep] = []
    sequence: list[DiagnosisStep] = []     # both, in order
    rounds: list[list[CandidateResult]] = []
    stop = "max_effects reached"
    cur_spec = spectral_gap(cfg, held(base_full))
    while True:
        offered = [("recalibration", g) for g in groups
                   if g.name not in {s.name for s in recalibrated}]
        if len(steps) < settings.max_effects:
            offered += [("effect", c) for c in CATALOGUE.values()
                        if c.name not in cur_cfg.effects.enabled]
        if not offered:
            stop = "max_effects reached"
            break
        results = []
        n_eff = effective_samples(_residuals(held(current)))
        testable = [(kind, cand) for kind, cand in offered
                    if not (cand.needs_load_change and load_span < settings.min_load_range)]

        def probe(item):
            runs0 = runner.runs
            t, share = _probe(item[1], cur_cfg, current, runner, t_fit, t_fit_rerun)
            return t, share, runner.runs - runs0

        # the rerun probes are the costly ones: those go to the workers
        costly = [oc for oc in testable if oc[1].rerun]
        probed, in_children = _map(probe, costly, settings.jobs)
        if in_children:
            runner.runs += sum(p[2] for p in probed)
        signatures = {(oc[0], oc[1].name): p[:2] for oc, p in zip(costly, probed)}
        for kind, cand in offered:
            label = cand.name if kind == "effect" else f"recalibrate {cand.name}"
            if (kind, cand) not in testable:
                cr = CandidateResult(cand.name, 0.0, False, kind=kind, note=(
                    f"not testable: the hook load varies by {100 * load_span:.0f} % of its "
                    f"largest reading (needs {100 * settings.min_load_range:.0f} %: a lift-off "
                    "or set-down)"))
                results.append(cr)
                say(f"  signature {label}: {cr.note}")
                continue
            t, share = signatures.get((kind, cand.name)) or probe((kind, cand))[:2]
            cr = CandidateResult(cand.name, t, t > settings.score_threshold
                                 and share > settings.explained_threshold, explained=share,
                                 kind=kind)
            results.append(cr)
            say(f"  signature {label}: |t| = {t:.1f}, explains {100 * share:.0f} %"
                + (" fired" if cr.fired else ""))

        def fit_fired(cr: CandidateResult):
            cand = fitters[(cr.kind, cr.name)]
            runs0 = runner.runs
            params = _fit_one(cand, cur_cfg, current, runner, t_fit, t_fit_rerun, settings)
            new_cfg = cand.apply(cur_cfg, params)
            pred = _predict_like(runner, new_cfg, current, cand)
            refits: dict = {}
            if sequence:  # the earlier steps were fitted without this one: refit them once
                new_cfg, pred, refits = _refit_added(sequence, new_cfg, pred, runner, t_fit,
                                                     t_fit_rerun, settings, fitters)
                if not cand.rerun and refits:
                    params = _fit_one(cand, new_cfg, pred, runner, t_fit, t_fit_rerun,
                                      settings)
                    new_cfg = cand.apply(new_cfg, params)
                    pred = pred.with_sensor_effects(new_cfg)
            seeds = dict(getattr(cand, "_seeds", {}))
            return params, new_cfg, pred, refits, runner.runs - runs0, seeds

        fired = [cr for cr in results if cr.fired]
        outcomes, in_children = _map(fit_fired, fired, settings.jobs)
        for cr, (params, new_cfg, pred, refits, runs, seeds) in zip(fired, outcomes):
            cand = fitters[(cr.kind, cr.name)]
            if seeds and hasattr(cand, "_seeds"):
                cand._seeds.update(seeds)
            if in_children:  # the runs were counted in the worker processes
                runner.runs += runs
            cr.params, cr.refits = params, refits
            cr.model_runs = runs
            cr.fit_gap = gap(new_cfg, pred.segment(*t_fit)).gap
            gh = gap(new_cfg, held(pred))
            cr.heldout_gap = gh.gap
            cr.spectral_gap = spectral_gap(new_cfg, held(pred))
            k = len(cand.params) + len(cand.discrete)
            cr.delta_bic = _delta_bic(gh.sse_N2, cur_gap.sse_N2, n_eff, k)
            cr.prediction, cr.config, cr.heldout = pred, new_cfg, gh
            what = "fit" if cr.kind == "effect" else "refit"
            say(f"  {what} {cr.name}: {_fmt(cr.params)}; held-out gap {cur_gap.gap:.3f} -> "
                f"{gh.gap:.3f}, dBIC {cr.delta_bic:.0f}, spectral gap {cur_spec:.3f} -> "
                f"{cr.spectral_gap:.3f}")
        rounds.append(results)
        fitted = [c for c in results if c.fired and math.isfinite(c.delta_bic)]
        if not fitted:
            stop = "no candidate's signature fired"
            break

        def helps(c: CandidateResult) -> bool:
            by_gap = (c.delta_bic < -settings.bic_threshold
                      and c.heldout_gap <= (1.0 - settings.min_gain) * cur_gap.gap
                      and (cur_gap.gap - c.heldout_gap >= settings.min_gap_drop
                           or cur_gap.excess_rms_N - c.heldout.excess_rms_N
                           >= settings.min_excess_drop * cur_gap.noise_rms_N))
            if by_gap or not (c.kind == "recalibration" and c.name in _PHASE_FREE):
                return by_gap
            # a phase-free group (module recalibration): its spectra may decide, provided
            # the held-out residual does not grow
            return (c.spectral_gap <= (1.0 - settings.min_gain) * cur_spec
                    and cur_spec - c.spectral_gap >= settings.min_gap_drop
                    and c.heldout_gap <= cur_gap.gap)

        good = [c for c in fitted if helps(c)]
        best = min(good or fitted, key=lambda c: c.delta_bic)
        q_old, q_new = _ljung_box_total(held(current)), _ljung_box_total(held(best.prediction))
        best.whiteness = (q_old, q_new)
        if not good:
            stop = (f"no candidate helps enough (best {best.name}: held-out gap "
                    f"{cur_gap.gap:.3f} -> {best.heldout_gap:.3f}, dBIC {best.delta_bic:.0f}, "
                    f"Ljung-Box Q {q_old:.0f} -> {q_new:.0f})")
            break
        for earlier in sequence:
            if earlier.name in best.refits:
                fitter = fitters[(earlier.kind, earlier.name)]
                earlier.params = dict(best.refits[earlier.name])
                if earlier.kind == "recalibration":
                    earlier.params_after = fitter.physical(best.config)
        evidence = {"score_t": _r(best.score_t), "explained": _r(best.explained),
                    "delta_bic": _r(best.delta_bic), "fit_gap": _r(best.fit_gap),
                    "n_eff_heldout": _r(n_eff),
                    "spectral_gap_before": _r(cur_spec),
                    "spectral_gap_after": _r(best.spectral_gap),
                    "ljung_box_q_before": _r(q_old),
                    "ljung_box_q_after": _r(q_new),
                    "others": {(c.name if c.kind == "effect" else f"recalibrate {c.name}"):
                               {"score_t": _r(c.score_t), "heldout_gap": _r(c.heldout_gap),
                                "delta_bic": _r(c.delta_bic)}
                               for c in results if c is not best}}
        step = DiagnosisStep(best.name, dict(best.params), cur_gap.gap, best.heldout_gap,
                             evidence, kind=best.kind)
        if best.kind == "recalibration":
            group = fitters[("recalibration", best.name)]
            step.params_before = group.physical(cur_cfg)
            step.params_after = group.physical(best.config)
            if getattr(group, "seeded", False) and group.seeds:
                step.evidence["calibrate_friction_scale"] = _r(_from_unit(group.params[0],
                                                                          group.seeds[0]))
            recalibrated.append(step)
            say(f"recalibrated {best.name}: {_fmt(step.params_before)} -> "
                f"{_fmt(step.params_after)}; held-out gap {cur_gap.gap:.3f} -> "
                f"{best.heldout_gap:.3f}")
        else:
            steps.append(step)
            say(f"added {best.name}: held-out gap {cur_gap.gap:.3f} -> {best.heldout_gap:.3f}")
        sequence.append(step)
        current, cur_cfg, cur_gap = best.prediction, best.config, best.heldout
        cur_spec = best.spectral_gap
        if _residual_is_white(held(current)):
            stop = "the held-out residual is white and uncorrelated with the inputs"
            break
    from hoist_estimator.diagnosis.localise import localise
    where = localise(cfg, base_full, split)
    say(f"floor: the final model with the load mass {FLOOR_MASS_CHANGE:g} off, twice ...")
    floor = floor_gap(cur_cfg, rec, current, split, jobs=settings.jobs, **runner.kw)
    say(f"floor: {floor:.3f}, the held-out gap between those twins (final gap "
        f"{cur_gap.gap:.3f})")
    spec0, spec1 = spectral_gap(cfg, held(base_full)), spectral_gap(cur_cfg, held(current))
    say(f"spectral gap (the pins' PSDs, blind to the phase) {spec0:.3f} -> {spec1:.3f}")
    phase_free = any(s.name in _PHASE_FREE for s in sequence)
    explained, by, limit = explained_verdict(cur_gap.gap, floor, spec1, phase_free)
    remaining = [] if explained else remaining_regions(cur_cfg, held(current), limit)
    if explained:
        say(f"explained: the final {'spectral gap' if by == 'spectral' else 'held-out gap'} "
            f"{spec1 if by == 'spectral' else cur_gap.gap:.3f} is within the margin "
            f"({limit:.3f})")
    else:
        say(f"NOT explained: the final {'spectral gap' if by == 'spectral' else 'held-out gap'}"
            f" {spec1 if by == 'spectral' else cur_gap.gap:.3f} stays above the floor's "
            f"margin ({limit:.3f}); {len(remaining)} regions of disagreement remain")
    return DiagnosisResult(
        identified=[s.name for s in steps], gap_before=g0.gap, gap_after=cur_gap.gap,
        steps=steps, where=where, rounds=rounds,
        baseline_effects=list(cfg.effects.enabled), split_s=split, span_s=span,
        stop_reason=stop, elapsed_s=time.perf_counter() - t_start, model_runs=runner.runs,
        floor_gap=floor, spectral_gap_before=spec0, spectral_gap_after=spec1, config=cur_cfg,
        before=base_full, after=current, recalibrated=recalibrated, sequence=sequence,
        explained=explained, explained_by=by, explained_limit=limit, remaining=remaining)


_PHASE_FREE = frozenset({"wire_damping"})

#: The margin of the verdict (:func:`explained_verdict`): a final held-out gap up to
#: ``max(EXPLAINED_FLOOR_FACTOR x floor, floor + EXPLAINED_MARGIN)`` is what the model's
#: stick-slip and the pin noise leave; for a model with a phase-free effect among its steps
#: (``wire_damping``) the spectral gap up to ``EXPLAINED_SPECTRAL_LIMIT``.
EXPLAINED_FLOOR_FACTOR = 2.0
EXPLAINED_MARGIN = 0.1
EXPLAINED_SPECTRAL_LIMIT = 0.15


def explained_verdict(final_gap: float, floor: float, final_spectral_gap: float,
                      phase_free: bool) -> tuple[bool, str, float]:
    """Whether the final model explains the bag: (explained, "gap" or "spectral", the limit
    it was judged against). The held-out gap must not exceed
    ``max(EXPLAINED_FLOOR_FACTOR floor, floor + EXPLAINED_MARGIN)`` (a floor that could not
    be computed counts as 0); after a phase-free step the spectral gap decides, against
    ``EXPLAINED_SPECTRAL_LIMIT``."""
    if phase_free and math.isfinite(final_spectral_gap):
        return final_spectral_gap <= EXPLAINED_SPECTRAL_LIMIT, "spectral", \
            EXPLAINED_SPECTRAL_LIMIT
    f = floor if math.isfinite(floor) else 0.0
    limit = max(EXPLAINED_FLOOR_FACTOR * f, f + EXPLAINED_MARGIN)
    return bool(math.isfinite(final_gap) and final_gap <= limit), "gap", limit


#: Window of :func:`remaining_regions` [s].
REMAINING_WINDOW_S = 30.0


def remaining_regions(cfg: Config, held: PinPrediction, limit: float,
                      window_s: float = REMAINING_WINDOW_S, most: int = 12) -> list[dict]:
    """Where the final model and the pins still disagree on the held-out part: per pin its
    held-out gap (``kind`` "sensors"), and the ``window_s`` windows whose own gap (normalised
    by the pin's held-out variance) exceeds ``limit`` (``kind`` "time"; the largest ``most``
    first), with the residual's mean and RMS beyond the noise there."""
    out: list[dict] = []
    windows: list[dict] = []
    for tr, var in zip(held.traces, noise_variances(cfg, held)):
        pin = f"{tr.crane}/{tr.sensor_id}"
        r = np.asarray(tr.residual_N, float)
        y = np.asarray(tr.pin_force_N, float)
        ok = np.isfinite(r) & np.isfinite(y)
        if np.count_nonzero(ok) < 8:
            continue
        t, r, y = tr.t_s[ok], r[ok], y[ok]
        den = float(np.mean((y - y.mean()) ** 2))
        if den <= 0:
            continue
        g = math.sqrt(max(float(np.mean(r * r)) - var, 0.0) / den)
        out.append({"kind": "sensors", "pin": pin, "heldout_gap": _r(g),
                    "mean_residual_N": _r(float(np.mean(r)))})
        for a in np.arange(t[0], t[-1], window_s):
            m = (t >= a) & (t < a + window_s)
            if np.count_nonzero(m) < 8:
                continue
            ms = float(np.mean(r[m] ** 2))
            gw = math.sqrt(max(ms - var, 0.0) / den)
            if gw > limit:
                windows.append({"kind": "time", "pin": pin, "t_start_s": _r(float(a)),
                                "t_end_s": _r(float(min(a + window_s, t[-1]))),
                                "gap": _r(gw), "mean_residual_N": _r(float(np.mean(r[m]))),
                                "excess_rms_N": _r(math.sqrt(max(ms - var, 0.0)))})
    windows.sort(key=lambda w: -(w["gap"] or 0.0))
    return out + windows[:most]


#: Shortest bag [s] whose diagnosis uses ``DiagnoseSettings.jobs`` worker processes: below,
#: the forks and the predictions sent back cost more than they save (a 240 s bag: 35 s with
#: two workers against 25 s in one process, on the 2-core VM with two other busy processes).
PARALLEL_MIN_S = 900.0


#: Relative change of the load mass for :func:`floor_gap` [-]: 600 kg on 6000 t, far below what
#: a lift plan knows the mass to (about 1 %).
FLOOR_MASS_CHANGE = 1e-4


def floor_gap(cfg: Config, rec: Recording, pred: PinPrediction, split_s: float,
              jobs: int = 1, **predict_kw) -> float:
    """The floor of a diagnosis (module docstring, step 5) [-]: RMS over the two signs of the
    :func:`~hoist_estimator.diagnosis.gap.model_spread` from ``split_s`` [s] on between ``pred``
    (``predict_pins(cfg, rec, **predict_kw)``) and the prediction of ``cfg`` with the load
    mass times ``1 +- FLOOR_MASS_CHANGE`` (the two runs in ``jobs`` worker processes)."""
    held = pred.segment(split_s, None)

    def spread(sign: float) -> float:
        load = dataclasses.replace(cfg.load,
                                   mass_t=cfg.load.mass_t * (1.0 + sign * FLOOR_MASS_CHANGE))
        other = predict_pins(dataclasses.replace(cfg, load=load), rec, **predict_kw)
        return model_spread(held, other.segment(split_s, None))

    spreads = _map(spread, [1.0, -1.0], jobs)[0]
    return math.sqrt(float(np.mean(np.square(spreads))))


def _fmt(params: dict[str, float]) -> str:
    return ", ".join(f"{k} {v:.4g}" for k, v in params.items())
