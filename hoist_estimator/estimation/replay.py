"""Offline replay: a recording's sensor streams through the estimator, in stamp order.

The same :class:`~hoist_estimator.estimation.estimator.Estimator` code path as the live node
(samples pushed one by one, processed as they become ready), so offline and live runs of the
same messages agree. Errors against the simulator's truth are computed here for tests and
reports; the estimator itself never sees the truth.

:func:`replay` runs a :class:`~hoist_estimator.simulation.recording.Recording` held in memory
and keeps every estimate; :func:`replay_stream` runs any iterable of samples (e.g. a bag read
as it goes, :class:`~hoist_estimator.io.recording_bag.SampleStream`) and hands each output to
a callback, and :class:`StreamSummary` sums up what the ``replay`` command reports (the
loads, the errors against the truth, a decimated series for a figure) in memory that does
not grow with the bag.
"""
from __future__ import annotations

import heapq
import math
import operator
from collections import deque
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass, field, fields

import numpy as np

from hoist_estimator.estimation.crane_parameters import CraneParameters
from hoist_estimator.estimation.estimator import (Estimator, EstimatorOutput,
                                                  EstimatorSettings, HookLoadEstimateRecord)
from hoist_estimator.estimation.plant import Plant
from hoist_estimator.estimation.records import (AlarmEvent, CraneStateSample, MruSample,
                                                PinSample)
from hoist_estimator.io.config import Config
from hoist_estimator.simulation.recording import Recording

__all__ = ["recording_samples", "ReplayResult", "replay", "replay_stream", "StreamSummary",
           "truth_errors", "static_errors_after_operations"]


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
    merged = _sorted_samples(rec)
    if merged is not None:
        return merged
    streams = [] if rec.mru is None else [_mru_samples(rec.mru)]
    streams += [_pin_samples(p) for p in rec.pins]
    streams += [_state_samples(s) for s in rec.states]
    return heapq.merge(*streams, key=lambda x: x.t_s)


#: Samples of the longest stream per block of :func:`_sorted_samples` (bounds its memory).
_BLOCK = 4096


def _columns_ok(n: int, *columns, rows: int = 1) -> bool:
    """Numeric arrays of at least ``n`` values (``rows == 1``) or rows (2-D), as the
    generators above index them."""
    for x in columns:
        if not isinstance(x, np.ndarray) or x.dtype.kind not in "fiu":
            return False
        if (x.ndim != (1 if rows == 1 else 2)) or x.shape[0] < n:
            return False
    return True


def _sorted_samples(rec: Recording) -> Iterator[MruSample | PinSample | CraneStateSample] | None:
    """:func:`recording_samples` without a heap where every stream's stamps are numbers in
    order (no NaN), None otherwise. ``heapq.merge`` then gives the samples by stamp, equal
    stamps in stream order, each stream in its own order: a stable sort of the streams one
    after the other. That sort is taken block by block of stamps (at most ``_BLOCK`` samples of
    the longest stream each), and each block's samples are built from its values as floats
    (``float`` of each, as the generators above do), so memory does not grow with the bag."""
    streams = []    # (stamps, make(lo, hi) -> the samples lo..hi - 1)
    if rec.mru is not None:
        m = rec.mru
        cols = (m.t_s, m.heave_m, m.roll_rad, m.pitch_rad, m.heave_rate, m.roll_rate,
                m.pitch_rate, m.heave_accel, m.roll_accel, m.pitch_accel)
        if not _columns_ok(m.t_s.size, *cols):
            return None
        streams.append((m.t_s, lambda lo, hi, cols=cols: list(map(
            MruSample, *(np.asarray(x[lo:hi], dtype=float).tolist() for x in cols)))))
    for p in rec.pins:
        if not _columns_ok(p.t_s.size, p.t_s, p.pin_force_N):
            return None
        streams.append((p.t_s, lambda lo, hi, p=p: [
            PinSample(t, p.crane, p.sensor_id, f) for t, f in zip(
                np.asarray(p.t_s[lo:hi], dtype=float).tolist(),
                np.asarray(p.pin_force_N[lo:hi], dtype=float).tolist())]))
    for st in rec.states:
        n = st.t_s.size
        if not (_columns_ok(n, st.t_s, st.boom_angle_rad, st.slew_angle_rad, st.hoist_length_m)
                and _columns_ok(n, st.winch_payout_m, st.winch_speed_m_s, rows=2)):
            return None

        def make(lo, hi, st=st):
            t, boom, slew, length, pay, speed = (
                np.asarray(x[lo:hi], dtype=float).tolist()
                for x in (st.t_s, st.boom_angle_rad, st.slew_angle_rad, st.hoist_length_m,
                          st.winch_payout_m, st.winch_speed_m_s))
            return [CraneStateSample(t[k], st.crane, boom[k], slew[k], length[k],
                                     tuple(pay[k]), tuple(speed[k])) for k in range(len(t))]
        streams.append((st.t_s, make))
    keys = [np.asarray(t, dtype=float) for t, _ in streams]
    for k in keys:
        if k.size and (np.isnan(k[0]) or not bool(np.all(k[1:] >= k[:-1]))):
            return None
    if not streams:
        return iter(())
    longest = max(keys, key=len)
    edges = longest[_BLOCK::_BLOCK].tolist()

    def samples():
        lo = [0] * len(streams)
        for j in range(len(edges) + 1):
            block, block_keys = [], []
            for i, ((_, make), k) in enumerate(zip(streams, keys)):
                # this block: the stamps before the next edge (the rest in the last block)
                hi = int(np.searchsorted(k, edges[j], "left")) if j < len(edges) else k.size
                if hi > lo[i]:
                    block += make(lo[i], hi)
                    block_keys.append(k[lo[i]:hi])
                    lo[i] = hi
            if not block:
                continue
            order = np.argsort(np.concatenate(block_keys), kind="stable").tolist()
            for q in order:
                yield block[q]

    return samples()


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
    result = ReplayResult(records={c: [] for c in plant.cranes})
    t_end = max([p.t_s[-1] for p in rec.pins if p.t_s.size] + [1e-9])

    def collect(out: EstimatorOutput) -> None:
        for e in out.estimates:
            result.records[e.crane].append(e)
        result.alarms += out.alarms

    est = replay_stream(cfg, recording_samples(rec), plant=plant, settings=settings,
                        learned=learned, on_output=collect,
                        progress=None if progress is None else
                        (lambda t_s: progress(min(t_s / t_end, 1.0))))
    result.estimator = est
    result.ticks = est.ticks
    for crane, recs in result.records.items():
        arrays = {}
        for f in fields(HookLoadEstimateRecord):
            if f.name == "crane":
                continue
            vals = list(map(operator.attrgetter(f.name), recs))
            arrays[f.name] = np.array(vals, dtype=float) if vals else np.zeros(0)
        result.estimates[crane] = arrays
    if progress is not None:
        progress(1.0)
    return result


def replay_stream(cfg: Config, samples: Iterable[MruSample | PinSample | CraneStateSample], *,
                  plant: Plant, settings: EstimatorSettings = EstimatorSettings(),
                  learned: CraneParameters | None = None,
                  on_output: Callable[[EstimatorOutput], None] | None = None,
                  progress: Callable[[float], None] | None = None) -> Estimator:
    """Run the estimator over samples in stamp order, each pushed and processed as the live
    node does, the rest flushed at the end; returns the estimator after the run.

    Parameters
    ----------
    cfg : Config
    samples : iterable of MruSample, PinSample, CraneStateSample
    plant : Plant
    settings : EstimatorSettings
    learned : CraneParameters, optional
    on_output : callable(EstimatorOutput), optional
        Called with what each sample's processing produced (and the final flush's).
    progress : callable(t_s), optional
        Called every 2000 samples with the current sample's stamp [s].
    """
    est = Estimator(cfg, plant, settings, learned)
    push, process = est.push, est.process
    n = 0
    for sample in samples:
        push(sample)
        out = process()
        if on_output is not None and (out.estimates or out.alarms or out.issues):
            on_output(out)
        n += 1
        if progress is not None and n % 2000 == 0:
            progress(sample.t_s)
    out = est.process(flush=True)
    if on_output is not None:
        on_output(out)
    return est


class _Decimated:
    """At most ``2 cap`` rows of a series, every ``stride``-th (doubled when full)."""

    def __init__(self, cap: int) -> None:
        self.cap = cap
        self.stride = 1
        self._n = 0
        self.rows: list[tuple[float, ...]] = []

    def add(self, row: tuple[float, ...]) -> None:
        if self._n % self.stride == 0:
            self.rows.append(row)
            if len(self.rows) >= 2 * self.cap:
                self.rows = self.rows[::2]
                self.stride *= 2
        self._n += 1

    def arrays(self, n: int) -> list[np.ndarray]:
        a = np.array(self.rows, dtype=float).reshape(-1, n)
        return [a[:, k] for k in range(n)]


class _Moments:
    """Count, mean and sum of squared deviations of a series, one value at a time (Welford)."""

    __slots__ = ("n", "mean", "m2")

    def __init__(self) -> None:
        self.n, self.mean, self.m2 = 0, 0.0, 0.0

    def add(self, x: float) -> None:
        self.n += 1
        d = x - self.mean
        self.mean += d / self.n
        self.m2 += d * (x - self.mean)

    @property
    def std(self) -> float:
        return math.sqrt(self.m2 / self.n) if self.n else float("nan")


class _CraneSums:
    """What the summary needs of one crane's estimates, and its errors against the truth."""

    def __init__(self) -> None:
        self.n = 0
        self.hook_sum = 0.0
        self.plc_sum, self.plc_n = 0.0, 0
        self.static_last = float("nan")
        self.t_first = None
        self.pending: deque = deque()    # (t, hook, plc, static) waiting for the truth
        self.truth: deque = deque()      # (t, hook, static) around them
        self.truth_seen = False
        self.err_n = 0
        self.e_h2 = self.e_p2 = self.e_s2 = self.s_true_sum = 0.0
        self.dyn_est, self.dyn_true = _Moments(), _Moments()


class StreamSummary:
    """The ``replay`` command's summary of a replay, summed up as the estimates come.

    Per crane: the number of estimates, the mean hook load, the mean of the finite PLC-style
    readings, the last static load; with the truth (:meth:`add_truth`, in stamp order per
    crane) the errors :func:`truth_errors` computes over a whole result (the same
    definitions; the sums are taken one estimate after the other, so they can differ from
    numpy's pairwise sums in the last digits); with ``series_cap`` a decimated copy of the
    estimates and of the truth for a figure (at most ``2 series_cap`` points each). Memory
    does not grow with the bag.

    Parameters
    ----------
    cranes : sequence of str
    series_cap : int, optional
        Keep a decimated series of this many points (at least) for a figure; None: none.
    truth_cranes : collection of str, optional
        The cranes whose truth the stream holds (default: all); the others' estimates are
        not kept for it.
    """

    _BATCH = 256

    def __init__(self, cranes, series_cap: int | None = None, truth_cranes=None) -> None:
        self.cranes = list(cranes)
        self._c = {c: _CraneSums() for c in self.cranes}
        # estimates wait for the truth only where it comes (all cranes when not said)
        self._truth = set(self.cranes if truth_cranes is None else truth_cranes)
        self._series = ({c: (_Decimated(series_cap), _Decimated(series_cap))
                         for c in self.cranes} if series_cap else None)

    def add_output(self, out: EstimatorOutput) -> None:
        """Take the estimates of one :meth:`Estimator.process` output."""
        for e in out.estimates:
            c = self._c.get(e.crane)
            if c is None:
                continue
            c.n += 1
            c.hook_sum += e.hook_load_N
            if math.isfinite(e.plc_load_N):
                c.plc_sum += e.plc_load_N
                c.plc_n += 1
            c.static_last = e.static_load_N
            if c.t_first is None:
                c.t_first = e.t_s
            if e.crane in self._truth:
                c.pending.append((e.t_s, e.hook_load_N, e.plc_load_N, e.static_load_N))
            if self._series is not None:
                self._series[e.crane][0].add((e.t_s, e.plc_load_N, e.hook_load_N,
                                              e.static_load_N))
            if len(c.pending) >= self._BATCH:
                self._resolve(c, final=False)

    def add_truth(self, t_s: float, crane: str, hook_load_N: float,
                  static_load_N: float) -> None:
        """One truth sample of ``crane`` (stamp order per crane)."""
        c = self._c.get(crane)
        if c is None:
            return
        c.truth_seen = True
        c.truth.append((t_s, hook_load_N, static_load_N))
        if self._series is not None:
            self._series[crane][1].add((t_s, hook_load_N))
        if len(c.truth) >= 4 * self._BATCH:
            self._resolve(c, final=False)

    def _resolve(self, c: _CraneSums, final: bool) -> None:
        """Errors of the pending estimates whose truth is bracketed (all with ``final``)."""
        if not c.truth or not c.pending:
            if final:
                c.pending.clear()
            else:   # no estimate waits: the truth of the last seconds is all one can need
                while len(c.truth) > 1 and c.truth[1][0] <= c.truth[-1][0] - 10.0:
                    c.truth.popleft()
            return
        tt = np.array([x[0] for x in c.truth])
        last = tt[-1]
        k = len(c.pending) if final else 0
        if not final:
            while k < len(c.pending) and c.pending[k][0] < last:
                k += 1
        if k == 0:
            return
        est = np.array([c.pending.popleft() for _ in range(k)])
        t = est[:, 0]
        h_true = np.interp(t, tt, np.array([x[1] for x in c.truth]))
        s_true = np.interp(t, tt, np.array([x[2] for x in c.truth]))
        keep = (t >= c.t_first + 10.0) & np.isfinite(est[:, 2])
        for j in np.flatnonzero(keep).tolist():
            h, s = float(h_true[j]), float(s_true[j])
            e_h = est[j, 1] - h
            e_p = est[j, 2] - h
            e_s = est[j, 3] - s
            c.err_n += 1
            c.e_h2 += e_h * e_h
            c.e_p2 += e_p * e_p
            c.e_s2 += e_s * e_s
            c.s_true_sum += s
            c.dyn_est.add(float(est[j, 1] - est[j, 3]))
            c.dyn_true.add(h - s)
        # keep the truth from the last sample at or before the next pending estimate on
        nxt = c.pending[0][0] if c.pending else t[-1]
        while len(c.truth) > 1 and c.truth[1][0] <= nxt:
            c.truth.popleft()

    def finish(self) -> None:
        """Resolve what waits for the truth (the truth is complete)."""
        for c in self._c.values():
            self._resolve(c, final=True)

    def crane_summary(self, crane: str) -> dict[str, float] | None:
        """``n``, ``hook_load_mean_N``, ``plc_load_mean_N`` (NaN without a finite reading),
        ``static_load_N`` (the last) of a crane's estimates; None without estimates."""
        c = self._c[crane]
        if not c.n:
            return None
        return {"n": c.n, "hook_load_mean_N": c.hook_sum / c.n,
                "plc_load_mean_N": c.plc_sum / c.plc_n if c.plc_n else float("nan"),
                "static_load_N": c.static_last}

    def errors(self) -> dict[str, dict[str, float]]:
        """:func:`truth_errors` of the cranes with truth and estimates (call :meth:`finish`
        first)."""
        out = {}
        for crane, c in self._c.items():
            if not c.truth_seen or not c.n:
                continue
            n = c.err_n
            nan = float("nan")
            rms_h = math.sqrt(c.e_h2 / n) if n else nan
            rms_p = math.sqrt(c.e_p2 / n) if n else nan
            mean_load = c.s_true_sum / n if n else nan
            sd_true = c.dyn_true.std
            out[crane] = {
                "hook_load_rms_N": rms_h,
                "plc_load_rms_N": rms_p,
                "static_load_rms_N": math.sqrt(c.e_s2 / n) if n else nan,
                "hook_load_rms_percent": 100.0 * rms_h / mean_load,
                "plc_load_rms_percent": 100.0 * rms_p / mean_load,
                "dynamic_std_ratio": c.dyn_est.std / sd_true if sd_true > 0 else nan,
            }
        return out

    def series(self, crane: str) -> tuple[dict[str, np.ndarray], tuple[np.ndarray, np.ndarray]
                                          | None]:
        """The decimated estimates (``t_s``, ``plc_load_N``, ``hook_load_N``,
        ``static_load_N``) and truth (``t_s``, ``hook_load_N``, or None) of a crane."""
        est, truth = self._series[crane]
        t, plc, hook, static = est.arrays(4)
        tr = truth.arrays(2) if truth.rows else None
        return ({"t_s": t, "plc_load_N": plc, "hook_load_N": hook, "static_load_N": static},
                None if tr is None else (tr[0], tr[1]))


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

