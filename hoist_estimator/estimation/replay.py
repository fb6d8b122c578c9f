"""Offline replay: a recording's sensor streams through the estimator, in stamp order.

The same :class:`~hoist_estimator.estimation.estimator.Estimator` code path as the live node
(samples pushed one by one, processed as they become ready), so offline and live runs of the
same messages agree. Errors against the simulator's truth are computed here for tests and
reports; the estimator itself never sees the truth.
"""
from __future__ import annotations

import heapq
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field, fields

import numpy as np

from hoist_estimator.estimation.crane_parameters import CraneParameters
from hoist_estimator.estimation.estimator import (Estimator, EstimatorSettings,
                                                  HookLoadEstimateRecord)
from hoist_estimator.estimation.plant import Plant
from hoist_estimator.estimation.records import (AlarmEvent, CraneStateSample, MruSample,
                                                PinSample)
from hoist_estimator.io.config import Config
from hoist_estimator.simulation.recording import Recording

__all__ = ["recording_samples", "ReplayResult", "replay", "truth_errors",
           "static_errors_after_operations"]


def _mru_samples(m) -> Iterator[MruSample]:
    for k in range(m.t_s.size):
        yield MruSample(float(m.t_s[k]), float(m.heave_m[k]), float(m.roll_rad[k]),
                        float(m.pitch_rad[k]), float(m.heave_rate[k]), float(m.roll_rate[k]),
                        float(m.pitch_rate[k]), float(m.heave_accel[k]), float(m.roll_accel[k]),
                        float(m.pitch_accel[k]))


def _pin_samples(p) -> Iterator[PinSample]:
    for k in range(p.t_s.size):
        yield PinSample(float(p.t_s[k]), p.crane, p.sensor_id, float(p.pin_force_N[k]))


def _state_samples(s) -> Iterator[CraneStateSample]:
    for k in range(s.t_s.size):
        yield CraneStateSample(float(s.t_s[k]), s.crane, float(s.boom_angle_rad[k]),
                               float(s.slew_angle_rad[k]), float(s.hoist_length_m[k]),
                               tuple(map(float, s.winch_payout_m[k])),
                               tuple(map(float, s.winch_speed_m_s[k])))


def recording_samples(rec: Recording) -> Iterator[MruSample | PinSample | CraneStateSample]:
    """Every sensor sample of a recording as estimator inputs, merged in stamp order."""
    streams = [] if rec.mru is None else [_mru_samples(rec.mru)]
    streams += [_pin_samples(p) for p in rec.pins]
    streams += [_state_samples(s) for s in rec.states]
    return heapq.merge(*streams, key=lambda x: x.t_s)


@dataclass
class ReplayResult:
    """Estimates as arrays per crane, and the alarm events.

    Attributes
    ----------
    estimates : dict crane -> dict field -> ndarray (fields of HookLoadEstimateRecord;
        ``pin_wire_force_corrected_N`` has shape (n, n_sensors))
    records : dict crane -> list of HookLoadEstimateRecord
    alarms : list of AlarmEvent
    ticks : int
    estimator : Estimator or None
        The estimator after the run: what it learned (``learned_parameters()``,
        ``friction(crane)``) and its diagnostics.
    """

    estimates: dict[str, dict[str, np.ndarray]] = field(default_factory=dict)
    records: dict[str, list[HookLoadEstimateRecord]] = field(default_factory=dict)
    alarms: list[AlarmEvent] = field(default_factory=list)
    ticks: int = 0
    estimator: Estimator | None = None


def replay(cfg: Config, rec: Recording, *, plant: Plant | None = None,
           settings: EstimatorSettings = EstimatorSettings(),
           progress: Callable[[float], None] | None = None,
           learned: CraneParameters | None = None) -> ReplayResult:
    """Run the estimator over a recording (deterministic).

    Parameters
    ----------
    cfg : Config
    rec : Recording (truth is ignored)
    plant : Plant, optional
        Default: the coupled plant of the recording's cranes (vessel motion imposed).
    settings : EstimatorSettings
    progress : callable(fraction), optional
    learned : CraneParameters, optional
        A parameters file's contents: the estimator starts from what it holds.
    """
    cranes = [c for c in rec.cranes if c in cfg.cranes]
    if plant is None:
        from hoist_estimator.estimation.coupled_plant import make_plant
        plant = make_plant(cfg, cranes)
    est = Estimator(cfg, plant, settings, learned)
    result = ReplayResult(records={c: [] for c in est.plant.cranes}, estimator=est)
    t_end = max([p.t_s[-1] for p in rec.pins if p.t_s.size] + [1e-9])
    n = 0
    for sample in recording_samples(rec):
        est.push(sample)
        out = est.process()
        for e in out.estimates:
            result.records[e.crane].append(e)
        result.alarms += out.alarms
        n += 1
        if progress is not None and n % 2000 == 0:
            progress(min(sample.t_s / t_end, 1.0))
    out = est.process(flush=True)
    for e in out.estimates:
        result.records[e.crane].append(e)
    result.alarms += out.alarms
    result.ticks = est.ticks
    for crane, recs in result.records.items():
        arrays = {}
        for f in fields(HookLoadEstimateRecord):
            if f.name == "crane":
                continue
            vals = [getattr(r, f.name) for r in recs]
            arrays[f.name] = np.array(vals, dtype=float) if vals else np.zeros(0)
        result.estimates[crane] = arrays
    if progress is not None:
        progress(1.0)
    return result


def truth_errors(result: ReplayResult, rec: Recording) -> dict[str, dict[str, float]]:
    """Errors of the estimates against the recording's truth, per crane.

    Returns, per crane: ``hook_load_rms_N`` and ``plc_load_rms_N`` (RMS against the true hook
    load), ``static_load_rms_N`` (against the true static load), ``hook_load_rms_percent``,
    ``plc_load_rms_percent``, ``dynamic_std_ratio`` (std of the estimated dynamic hook load
    over the truth's), each over the ticks after the first 10 s.
    """
    out = {}
    for crane, est in result.estimates.items():
        try:
            truth = rec.truth_of(crane)
        except KeyError:
            continue
        t = est["t_s"]
        keep = t >= t[0] + 10.0 if t.size else t.astype(bool)
        h_true = np.interp(t, truth.t_s, truth.hook_load_N)
        s_true = np.interp(t, truth.t_s, truth.static_load_N)
        ok = keep & np.isfinite(est["plc_load_N"])
        e_h = est["hook_load_N"][ok] - h_true[ok]
        e_p = est["plc_load_N"][ok] - h_true[ok]
        e_s = est["static_load_N"][ok] - s_true[ok]
        mean_load = float(np.mean(s_true[ok]))
        dyn_est = est["hook_load_N"][ok] - est["static_load_N"][ok]
        dyn_true = h_true[ok] - s_true[ok]
        out[crane] = {
            "hook_load_rms_N": float(np.sqrt(np.mean(e_h ** 2))),
            "plc_load_rms_N": float(np.sqrt(np.mean(e_p ** 2))),
            "static_load_rms_N": float(np.sqrt(np.mean(e_s ** 2))),
            "hook_load_rms_percent": 100.0 * float(np.sqrt(np.mean(e_h ** 2))) / mean_load,
            "plc_load_rms_percent": 100.0 * float(np.sqrt(np.mean(e_p ** 2))) / mean_load,
            "dynamic_std_ratio": (float(np.std(dyn_est) / np.std(dyn_true))
                                  if np.std(dyn_true) > 0 else float("nan")),
        }
    return out


def static_errors_after_operations(result: ReplayResult, rec: Recording, crane: str,
                                   delay_s: float = 40.0, speed_threshold_m_s: float = 0.01
                                   ) -> list[tuple[float, float]]:
    """The static-load estimate's error against the truth ``delay_s`` [s] after the end of each
    winch operation of ``crane`` (mean winch speed above ``speed_threshold_m_s`` [m/s] in the
    recording's crane state): ``[(t_end_s, error_fraction), ...]``, error = estimate / true - 1.
    Operations ending later than ``delay_s`` before the last estimate are left out."""
    est, tr, st = result.estimates[crane], rec.truth_of(crane), rec.state(crane)
    v = st.winch_speed_m_s.mean(axis=1)
    moving = np.abs(v) > speed_threshold_m_s
    ends = st.t_s[1:][moving[:-1] & ~moving[1:]]
    out = []
    for t_end in ends:
        t_read = float(t_end) + delay_s
        if est["t_s"].size == 0 or t_read > est["t_s"][-1]:
            continue
        k = int(np.searchsorted(est["t_s"], t_read))
        true = float(np.interp(t_read, tr.t_s, tr.static_load_N))
        out.append((float(t_end), float(est["static_load_N"][k] / true - 1.0)))
    return out

