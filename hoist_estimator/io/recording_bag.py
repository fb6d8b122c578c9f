"""A :class:`~hoist_estimator.simulation.recording.Recording` to and from a rosbag2 bag.

Topics (DESIGN.md): ``/mru/motion`` (VesselMotion), ``/crane/<c>/load_pin`` (LoadPin, one
message per sensor sample), ``/crane/<c>/state`` (CraneState), and the simulator's ground
truth ``/truth/crane/<c>/hook_load`` (HookLoadEstimate with ``hook_load``, ``static_load``,
``pin_wire_force_corrected`` (= the noise-free wire forces), ``winch_mode`` and
``sheaves_stuck`` filled). Bag time = header stamp = ``t0_ns + round(t_s * 1e9)``; reading
converts back to float seconds since ``t0_ns``, the whole second of the first sensor stamp.
"""
from __future__ import annotations

import heapq
import os
import re
from collections import defaultdict
from collections.abc import Callable, Iterator

import numpy as np

from hoist_estimator.errors import BagError
from hoist_estimator.io.bags import BagWriter, open_bag, read_messages
from hoist_estimator.io.typestore import build_typestore, make_message
from hoist_estimator.simulation.recording import (CraneStateStream, MruStream, PinStream,
                                                  Recording, TruthStream)

__all__ = ["MRU_TOPIC", "pin_topic", "state_topic", "truth_topic", "write_recording",
           "read_recording"]

MRU_TOPIC = "/mru/motion"
_PIN_RE = re.compile(r"^/crane/([a-z][a-z0-9_]*)/load_pin$")
_STATE_RE = re.compile(r"^/crane/([a-z][a-z0-9_]*)/state$")
_TRUTH_RE = re.compile(r"^/truth/crane/([a-z][a-z0-9_]*)/hook_load$")


def pin_topic(crane: str) -> str:
    """``/crane/<crane>/load_pin``."""
    return f"/crane/{crane}/load_pin"


def state_topic(crane: str) -> str:
    """``/crane/<crane>/state``."""
    return f"/crane/{crane}/state"


def truth_topic(crane: str) -> str:
    """``/truth/crane/<crane>/hook_load`` (simulator ground truth)."""
    return f"/truth/crane/{crane}/hook_load"


def _ns(t0_ns: int, t_s: np.ndarray) -> np.ndarray:
    return t0_ns + np.round(np.asarray(t_s, dtype=float) * 1e9).astype(np.int64)


def _streams(rec: Recording, ts) -> list[Iterator[tuple[int, int, str, object]]]:
    """One lazy iterator of (t_ns, stream, topic, msg) per stream, each in time order."""
    streams = []
    if rec.mru is not None:
        m = rec.mru
        stamps = _ns(rec.t0_ns, m.t_s)

        def mru_gen(m=m, stamps=stamps):
            for k, tn in enumerate(stamps):
                yield int(tn), MRU_TOPIC, make_message(
                    ts, "VesselMotion", int(tn), "vessel_cog", heave=float(m.heave_m[k]),
                    roll=float(m.roll_rad[k]), pitch=float(m.pitch_rad[k]),
                    heave_rate=float(m.heave_rate[k]), roll_rate=float(m.roll_rate[k]),
                    pitch_rate=float(m.pitch_rate[k]), heave_accel=float(m.heave_accel[k]),
                    roll_accel=float(m.roll_accel[k]), pitch_accel=float(m.pitch_accel[k]))
        streams.append(mru_gen())
    for p in rec.pins:
        stamps = _ns(rec.t0_ns, p.t_s)

        def pin_gen(p=p, stamps=stamps):
            topic = pin_topic(p.crane)
            frame = f"{p.crane}_pin{p.sensor_id}"
            for k, tn in enumerate(stamps):
                yield int(tn), topic, make_message(ts, "LoadPin", int(tn), frame, crane=p.crane,
                                                   sensor_id=p.sensor_id,
                                                   pin_force=float(p.pin_force_N[k]))
        streams.append(pin_gen())
    for s in rec.states:
        stamps = _ns(rec.t0_ns, s.t_s)

        def state_gen(s=s, stamps=stamps):
            topic = state_topic(s.crane)
            for k, tn in enumerate(stamps):
                yield int(tn), topic, make_message(
                    ts, "CraneState", int(tn), s.crane, crane=s.crane,
                    boom_angle=float(s.boom_angle_rad[k]), slew_angle=float(s.slew_angle_rad[k]),
                    hoist_length=float(s.hoist_length_m[k]), winch_payout=s.winch_payout_m[k],
                    winch_speed=s.winch_speed_m_s[k])
        streams.append(state_gen())
    for tr in rec.truth:
        stamps = _ns(rec.t0_ns, tr.t_s)

        def truth_gen(tr=tr, stamps=stamps):
            topic = truth_topic(tr.crane)
            for k, tn in enumerate(stamps):
                yield int(tn), topic, make_message(
                    ts, "HookLoadEstimate", int(tn), tr.crane, crane=tr.crane,
                    hook_load=float(tr.hook_load_N[k]), static_load=float(tr.static_load_N[k]),
                    pin_wire_force_corrected=tr.pin_wire_force_N[k],
                    winch_mode=int(tr.winch_mode[k]), sheaves_stuck=bool(tr.sheaves_stuck[k]))
        streams.append(truth_gen())
    return [((tn, i, topic, msg) for tn, topic, msg in gen) for i, gen in enumerate(streams)]


def write_recording(rec: Recording, path: str | os.PathLike[str], *, storage: str = "mcap",
                    overwrite: bool = False, truth_rate_hz: float | None = 10.0,
                    progress: Callable[[float], None] | None = None) -> None:
    """Write a recording as a rosbag2 bag (atomic: nothing half-written on error).

    Parameters
    ----------
    rec : Recording
    path : bag directory to create
    storage : "mcap" or "sqlite3"
    overwrite : replace an existing bag
    truth_rate_hz : truth is decimated to this rate (None: as simulated)
    progress : callable(fraction), optional
    """
    ts = build_typestore()
    if truth_rate_hz is not None:
        rec = _decimated_truth(rec, truth_rate_hz)
    total = (0 if rec.mru is None else rec.mru.t_s.size) + sum(p.t_s.size for p in rec.pins) \
        + sum(s.t_s.size for s in rec.states) + sum(t.t_s.size for t in rec.truth)
    with BagWriter(path, storage=storage, typestore=ts, overwrite=overwrite) as bag:
        if rec.mru is not None:
            bag.add_topic(MRU_TOPIC, "VesselMotion", qos="sensor")
        for crane in rec.cranes:
            if any(p.crane == crane for p in rec.pins):
                bag.add_topic(pin_topic(crane), "LoadPin", qos="sensor")
            if any(s.crane == crane for s in rec.states):
                bag.add_topic(state_topic(crane), "CraneState", qos="sensor")
            if any(t.crane == crane for t in rec.truth):
                bag.add_topic(truth_topic(crane), "HookLoadEstimate", qos="reliable")
        # lazy k-way merge by time of the per-stream iterators (each already sorted)
        merged = heapq.merge(*_streams(rec, ts), key=lambda x: (x[0], x[1]))
        for n, (tn, _, topic, msg) in enumerate(merged, start=1):
            bag.write(topic, tn, msg)
            if progress is not None and n % 5000 == 0:
                progress(n / max(total, 1))
    if progress is not None:
        progress(1.0)


def _decimated_truth(rec: Recording, rate_hz: float) -> Recording:
    out = []
    for tr in rec.truth:
        if tr.t_s.size < 2:
            out.append(tr)
            continue
        step = max(1, int(round((1.0 / rate_hz) / float(tr.t_s[1] - tr.t_s[0]))))
        sl = slice(None, None, step)
        out.append(TruthStream(tr.crane, tr.t_s[sl], tr.hook_load_N[sl], tr.static_load_N[sl],
                               tr.pin_wire_force_N[sl], tr.winch_mode[sl], tr.sheaves_stuck[sl]))
    return Recording(rec.t0_ns, rec.mru, rec.pins, rec.states, out, rec.meta)


def read_recording(path: str | os.PathLike[str], *, include_truth: bool = False,
                   start_s: float | None = None) -> Recording:
    """Read a lift bag into a Recording (header stamps; time 0 = the whole second of the first
    sensor stamp).

    Parameters
    ----------
    path : bag directory or .mcap / .db3 file
    include_truth : also read ``/truth/...`` (tests and reports only; the estimator and the
        diagnosis never do)
    start_s : drop everything stamped before this time [s since ``t0_ns``]

    Raises
    ------
    BagError
        Unreadable bag, or no sensor topic in it.
    """
    info = open_bag(path)
    topics = [t for t in info.topics if t == MRU_TOPIC or _PIN_RE.match(t) or _STATE_RE.match(t)
              or (include_truth and _TRUTH_RE.match(t))]
    if not any(t == MRU_TOPIC or _PIN_RE.match(t) for t in topics):
        raise BagError(f"{path}: no sensor topics (/mru/motion, /crane/<c>/load_pin) in the bag; "
                       f"it has {', '.join(sorted(info.topics)) or 'none'}")
    mru: dict[str, list] = defaultdict(list)
    pins: dict[tuple[str, int], list] = defaultdict(list)
    states: dict[str, list] = defaultdict(list)
    truth: dict[str, list] = defaultdict(list)
    for topic, _t_ns, msg in read_messages(path, topics=topics):
        st = msg.header.stamp
        tn = int(st.sec) * 1_000_000_000 + int(st.nanosec)
        if topic == MRU_TOPIC:
            mru["t"].append(tn)
            for f in ("heave", "roll", "pitch", "heave_rate", "roll_rate", "pitch_rate",
                      "heave_accel", "roll_accel", "pitch_accel"):
                mru[f].append(getattr(msg, f))
        elif (m := _PIN_RE.match(topic)):
            pins[(msg.crane or m.group(1), int(msg.sensor_id))].append((tn, msg.pin_force))
        elif (m := _STATE_RE.match(topic)):
            states[msg.crane or m.group(1)].append(
                (tn, msg.boom_angle, msg.slew_angle, msg.hoist_length,
                 np.asarray(msg.winch_payout, dtype=float), np.asarray(msg.winch_speed, dtype=float)))
        elif (m := _TRUTH_RE.match(topic)):
            truth[msg.crane or m.group(1)].append(
                (tn, msg.hook_load, msg.static_load,
                 np.asarray(msg.pin_wire_force_corrected, dtype=float), msg.winch_mode,
                 msg.sheaves_stuck))
    firsts = [v[0][0] for v in pins.values() if v] + ([mru["t"][0]] if mru["t"] else []) + \
        [v[0][0] for v in states.values() if v]
    # epoch: the whole second of the first stamp (the live node uses the same rule, so live
    # and offline runs compute with identical float times)
    t0 = (min(firsts) // 1_000_000_000) * 1_000_000_000
    cut = -np.inf if start_s is None else float(start_s)

    def sec(ns_list):
        return (np.asarray(ns_list, dtype=np.int64) - t0) / 1e9

    rec = Recording(t0_ns=int(t0), meta={"source": str(path)})
    if mru["t"]:
        t = sec(mru["t"])
        order = np.argsort(t, kind="stable")
        keep = order[t[order] >= cut]
        rec.mru = MruStream(t[keep], *(np.asarray(mru[f], dtype=float)[keep] for f in (
            "heave", "roll", "pitch", "heave_rate", "roll_rate", "pitch_rate", "heave_accel",
            "roll_accel", "pitch_accel")))
    for (crane, sid), rows in sorted(pins.items()):
        t = sec([r[0] for r in rows])
        f = np.array([r[1] for r in rows], dtype=float)
        order = np.argsort(t, kind="stable")
        keep = order[t[order] >= cut]
        rec.pins.append(PinStream(crane, sid, t[keep], f[keep]))
    for crane, rows in sorted(states.items()):
        t = sec([r[0] for r in rows])
        order = np.argsort(t, kind="stable")
        keep = order[t[order] >= cut]
        nw = max(len(r[4]) for r in rows)
        pay = np.array([np.resize(r[4], nw) for r in rows])
        spd = np.array([np.resize(r[5], nw) for r in rows])
        rec.states.append(CraneStateStream(
            crane, t[keep], np.array([r[1] for r in rows])[keep],
            np.array([r[2] for r in rows])[keep], np.array([r[3] for r in rows])[keep],
            pay[keep], spd[keep]))
    for crane, rows in sorted(truth.items()):
        t = sec([r[0] for r in rows])
        order = np.argsort(t, kind="stable")
        keep = order[t[order] >= cut]
        rec.truth.append(TruthStream(
            crane, t[keep], np.array([r[1] for r in rows])[keep],
            np.array([r[2] for r in rows])[keep], np.array([r[3] for r in rows])[keep],
            np.array([r[4] for r in rows])[keep], np.array([r[5] for r in rows])[keep]))
    return rec
