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
from typing import NamedTuple

import numpy as np

from hoist_estimator.errors import BagError
from hoist_estimator.estimation.records import CraneStateSample, MruSample, PinSample
from hoist_estimator.io.bags import BagWriter, open_bag, read_messages
from hoist_estimator.io.topic_map import TopicMap, bag_topic
from hoist_estimator.io.typestore import build_typestore, make_message
from hoist_estimator.simulation.recording import (CraneStateStream, MruStream, PinStream,
                                                  Recording, TruthStream)

__all__ = ["MRU_TOPIC", "STANDARD_TOPICS", "pin_topic", "state_topic", "truth_topic",
           "load_cell_topic", "joint_state_topic", "winch_joint_names", "write_recording",
           "read_recording", "TruthPoint", "SampleStream", "REORDER_WINDOW_S"]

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


def _streams(rec: Recording, ts, standard_messages: bool = False
             ) -> list[Iterator[tuple[int, int, str, object]]]:
    """One lazy iterator of (t_ns, stream, topic, msg) per stream, each in time order."""
    streams = _standard_sensor_streams(rec, ts) if standard_messages else []
    if rec.mru is not None and not standard_messages:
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
    for p in ([] if standard_messages else rec.pins):
        stamps = _ns(rec.t0_ns, p.t_s)

        def pin_gen(p=p, stamps=stamps):
            topic = pin_topic(p.crane)
            frame = f"{p.crane}_pin{p.sensor_id}"
            for k, tn in enumerate(stamps):
                yield int(tn), topic, make_message(ts, "LoadPin", int(tn), frame, crane=p.crane,
                                                   sensor_id=p.sensor_id,
                                                   pin_force=float(p.pin_force_N[k]))
        streams.append(pin_gen())
    for s in ([] if standard_messages else rec.states):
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
                    progress: Callable[[float], None] | None = None,
                    standard_messages: bool = False) -> None:
    """Write a recording as a rosbag2 bag (atomic: nothing half-written on error).

    Parameters
    ----------
    rec : Recording
    path : bag directory to create
    storage : "mcap" or "sqlite3"
    overwrite : replace an existing bag
    truth_rate_hz : truth is decimated to this rate (None: as simulated)
    progress : callable(fraction), optional
    standard_messages : bool
        Write the sensors as a vessel's ROS 2 graph publishes them (:data:`STANDARD_TOPICS`),
        for the topic map ``config/hook_load_estimator.standard_messages.params.yaml``:
        ``/mru/imu`` (sensor_msgs/Imu: orientation from roll and pitch, yaw 0; body rates
        from the roll and pitch rates; linear acceleration not given, its covariance[0] = -1
        as Imu.msg asks), ``/mru/heave`` (nav_msgs/Odometry: pose z = heave, twist z = heave
        rate), ``/crane/<c>/load_cell_<id>`` (geometry_msgs/WrenchStamped, force z = the pin
        force) and ``/crane/<c>/joint_states`` (sensor_msgs/JointState: ``<c>_winch_<lf|rf|
        lr|rr>`` position = payout, velocity = speed; ``<c>_boom``, ``<c>_slew``,
        ``<c>_hoist_length`` positions). The MRU's accelerations have no place in these
        messages and are not written.
    """
    ts = build_typestore()
    if truth_rate_hz is not None:
        rec = _decimated_truth(rec, truth_rate_hz)
    total = (0 if rec.mru is None else rec.mru.t_s.size) + sum(p.t_s.size for p in rec.pins) \
        + sum(s.t_s.size for s in rec.states) + sum(t.t_s.size for t in rec.truth)
    with BagWriter(path, storage=storage, typestore=ts, overwrite=overwrite) as bag:
        if rec.mru is not None:
            if standard_messages:
                bag.add_topic(STANDARD_TOPICS["imu"], "sensor_msgs/msg/Imu", qos="sensor")
                bag.add_topic(STANDARD_TOPICS["heave"], "nav_msgs/msg/Odometry", qos="sensor")
            else:
                bag.add_topic(MRU_TOPIC, "VesselMotion", qos="sensor")
        for crane in rec.cranes:
            if standard_messages:
                for p in rec.pins:
                    if p.crane == crane:
                        bag.add_topic(load_cell_topic(crane, p.sensor_id),
                                      "geometry_msgs/msg/WrenchStamped", qos="sensor")
                if any(s.crane == crane for s in rec.states):
                    bag.add_topic(joint_state_topic(crane), "sensor_msgs/msg/JointState",
                                  qos="sensor")
            else:
                if any(p.crane == crane for p in rec.pins):
                    bag.add_topic(pin_topic(crane), "LoadPin", qos="sensor")
                if any(s.crane == crane for s in rec.states):
                    bag.add_topic(state_topic(crane), "CraneState", qos="sensor")
            if any(t.crane == crane for t in rec.truth):
                bag.add_topic(truth_topic(crane), "HookLoadEstimate", qos="reliable")
        # lazy k-way merge by time of the per-stream iterators (each already sorted)
        merged = heapq.merge(*_streams(rec, ts, standard_messages), key=lambda x: (x[0], x[1]))
        for n, (tn, _, topic, msg) in enumerate(merged, start=1):
            bag.write(topic, tn, msg)
            if progress is not None and n % 5000 == 0:
                progress(n / max(total, 1))
    if progress is not None:
        progress(1.0)


STANDARD_TOPICS = {"imu": "/mru/imu", "heave": "/mru/heave"}
"""The MRU's topics in a bag written with ``standard_messages`` (the crane topics:
:func:`load_cell_topic`, :func:`joint_state_topic`)."""

_WINCH_JOINTS = ("lf", "rf", "lr", "rr")


def load_cell_topic(crane: str, sensor_id: int) -> str:
    """``/crane/<crane>/load_cell_<sensor_id>`` (WrenchStamped, ``standard_messages``)."""
    return f"/crane/{crane}/load_cell_{sensor_id}"


def joint_state_topic(crane: str) -> str:
    """``/crane/<crane>/joint_states`` (JointState, ``standard_messages``)."""
    return f"/crane/{crane}/joint_states"


def winch_joint_names(crane: str, n: int) -> list[str]:
    """``<crane>_winch_lf``, ``_rf``, ``_lr``, ``_rr`` (``<crane>_winch_<k>`` beyond four)."""
    return [f"{crane}_winch_{_WINCH_JOINTS[i] if i < 4 and n == 4 else i + 1}"
            for i in range(n)]


def _standard_sensor_streams(rec: Recording, ts) -> list[Iterator[tuple[int, str, object]]]:
    """The sensors' (t_ns, topic, msg) iterators in standard message types (see
    :func:`write_recording`)."""
    from hoist_estimator.io.adapters import body_rates, quaternion_from_roll_pitch

    streams = []
    vec = ts.types["geometry_msgs/msg/Vector3"]
    not_given = np.zeros(9)
    not_given[0] = -1.0
    if rec.mru is not None:
        m = rec.mru
        stamps = _ns(rec.t0_ns, m.t_s)

        def imu_gen(m=m, stamps=stamps):
            for k, tn in enumerate(stamps):
                roll, pitch = float(m.roll_rad[k]), float(m.pitch_rad[k])
                x, y, z, w = quaternion_from_roll_pitch(roll, pitch)
                wx, wy, wz = body_rates(roll, pitch, float(m.roll_rate[k]),
                                        float(m.pitch_rate[k]))
                yield int(tn), STANDARD_TOPICS["imu"], make_message(
                    ts, "sensor_msgs/msg/Imu", int(tn), "vessel_cog",
                    orientation={"x": x, "y": y, "z": z, "w": w},
                    angular_velocity=vec(x=wx, y=wy, z=wz),
                    linear_acceleration_covariance=not_given)

        def heave_gen(m=m, stamps=stamps):
            for k, tn in enumerate(stamps):
                yield int(tn), STANDARD_TOPICS["heave"], make_message(
                    ts, "nav_msgs/msg/Odometry", int(tn), "level", child_frame_id="level",
                    pose={"pose": {"position": {"z": float(m.heave_m[k])}}},
                    twist={"twist": {"linear": {"z": float(m.heave_rate[k])}}})
        streams += [imu_gen(), heave_gen()]
    for p in rec.pins:
        stamps = _ns(rec.t0_ns, p.t_s)

        def pin_gen(p=p, stamps=stamps):
            topic = load_cell_topic(p.crane, p.sensor_id)
            frame = f"{p.crane}_pin{p.sensor_id}"
            for k, tn in enumerate(stamps):
                yield int(tn), topic, make_message(
                    ts, "geometry_msgs/msg/WrenchStamped", int(tn), frame,
                    wrench={"force": {"z": float(p.pin_force_N[k])}})
        streams.append(pin_gen())
    for s in rec.states:
        stamps = _ns(rec.t0_ns, s.t_s)

        def state_gen(s=s, stamps=stamps):
            topic = joint_state_topic(s.crane)
            n = s.winch_payout_m.shape[1]
            names = winch_joint_names(s.crane, n) + [f"{s.crane}_boom", f"{s.crane}_slew",
                                                     f"{s.crane}_hoist_length"]
            for k, tn in enumerate(stamps):
                pos = np.concatenate([s.winch_payout_m[k], [s.boom_angle_rad[k],
                                                            s.slew_angle_rad[k],
                                                            s.hoist_length_m[k]]])
                vel = np.concatenate([s.winch_speed_m_s[k], np.zeros(3)])
                yield int(tn), topic, make_message(ts, "sensor_msgs/msg/JointState", int(tn),
                                                   s.crane, name=names, position=pos,
                                                   velocity=vel)
        streams.append(state_gen())
    return streams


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
                   start_s: float | None = None, topics: TopicMap | None = None) -> Recording:
    """Read a lift bag into a Recording (header stamps; time 0 = the whole second of the first
    sensor stamp).

    Parameters
    ----------
    path : bag directory or .mcap / .db3 file
    include_truth : also read ``/truth/...`` (tests and reports only; the estimator and the
        diagnosis never do)
    start_s : drop everything stamped before this time [s since ``t0_ns``]
    topics : TopicMap, optional
        Where each input is and in which message type (:func:`~hoist_estimator.io.topic_map.
        load_topic_map`, ``--topics FILE``): standard messages go through the adapters of
        :mod:`hoist_estimator.io.adapters`, the same the node uses; a message without a header
        stamp is stamped with its log time. Default: the package's own messages on their own
        topics. ``meta["receive_time_stamped"]`` (topic -> count) and
        ``meta["adapter_issues"]`` (topic -> (count, the last in words)) say what the
        adapters met.

    Raises
    ------
    BagError
        Unreadable bag, or no sensor topic in it.
    """
    tmap, adapters, pin_crane, state_crane, mru_topic, topics = _plan(path, include_truth,
                                                                       topics)
    mru: dict[str, list] = defaultdict(list)

    pins: dict[tuple[str, int], list] = defaultdict(list)
    states: dict[str, list] = defaultdict(list)
    truth: dict[str, list] = defaultdict(list)
    for topic, _t_ns, msg in read_messages(path, topics=topics):
        if topic not in adapters:
            st = msg.header.stamp
            tn = int(st.sec) * 1_000_000_000 + int(st.nanosec)
        if topic in adapters:
            _adapted(adapters[topic].convert(msg, _t_ns), mru, pins, states)
        elif topic == mru_topic:
            mru["t"].append(tn)
            for f in ("heave", "roll", "pitch", "heave_rate", "roll_rate", "pitch_rate",
                      "heave_accel", "roll_accel", "pitch_accel"):
                mru[f].append(getattr(msg, f))
        elif (c := pin_crane(topic)):
            pins[(msg.crane or c, int(msg.sensor_id))].append((tn, msg.pin_force))
        elif (c := state_crane(topic)):
            states[msg.crane or c].append(
                (tn, msg.boom_angle, msg.slew_angle, msg.hoist_length,
                 np.asarray(msg.winch_payout, dtype=float), np.asarray(msg.winch_speed, dtype=float)))
        elif (m := _TRUTH_RE.match(topic)):
            truth[msg.crane or m.group(1)].append(
                (tn, msg.hook_load, msg.static_load,
                 np.asarray(msg.pin_wire_force_corrected, dtype=float), msg.winch_mode,
                 msg.sheaves_stuck))
    if not (mru["t"] or pins or states):
        raise BagError(f"{path}: no sensor samples in the bag's sensor topics"
                       + (f" (topic map {tmap.source})" if tmap.source else ""))
    firsts = [v[0][0] for v in pins.values() if v] + ([mru["t"][0]] if mru["t"] else []) + \
        [v[0][0] for v in states.values() if v]
    # epoch: the whole second of the first stamp (the live node uses the same rule, so live
    # and offline runs compute with identical float times)
    t0 = (min(firsts) // 1_000_000_000) * 1_000_000_000
    cut = -np.inf if start_s is None else float(start_s)

    def sec(ns_list):
        return (np.asarray(ns_list, dtype=np.int64) - t0) / 1e9

    rec = Recording(t0_ns=int(t0), meta={"source": str(path)})
    if adapters:
        rec.meta["receive_time_stamped"] = {t: a.receive_stamped for t, a in adapters.items()
                                            if a.receive_stamped}
        rec.meta["adapter_issues"] = {t: (a.issues, a.last_issue) for t, a in adapters.items()
                                      if a.issues}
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


def _plan(path, include_truth: bool, topics: TopicMap | None):
    """What to read from a bag and how (:func:`read_recording`, :class:`SampleStream`): the
    topic map, the adapters by bag topic, the pin and state topics' cranes (functions of the
    topic), the MRU topic and the topics to read. Raises BagError without a sensor topic."""
    info = open_bag(path)
    tmap = topics if topics is not None else TopicMap()
    mapped = set(tmap.mapped_cranes())
    mru_own = tmap.own_mru_topic()
    mru_topic = bag_topic(mru_own) if mru_own is not None else None
    own_pins = {bag_topic(t): c for c in mapped if (t := tmap.own_pin_topic(c))}
    own_states = {bag_topic(t): c for c in mapped if (t := tmap.own_state_topic(c))}
    adapters = {bag_topic(a.topic): a for a in tmap.adapters()}

    def pin_crane(t):
        m = _PIN_RE.match(t)
        return own_pins.get(t) or (m.group(1) if m and m.group(1) not in mapped else None)

    def state_crane(t):
        m = _STATE_RE.match(t)
        return own_states.get(t) or (m.group(1) if m and m.group(1) not in mapped else None)

    read = [t for t in info.topics if t == mru_topic or pin_crane(t) or state_crane(t)
            or t in adapters or (include_truth and _TRUTH_RE.match(t))]
    if not any(t == mru_topic or pin_crane(t) or t in adapters for t in read):
        wanted = [x for x in [mru_topic, *own_pins, *adapters] if x] or [
            "/mru/motion", "/crane/<c>/load_pin"]
        raise BagError(f"{path}: no sensor topics ({', '.join(wanted)}"
                       + (f", topic map {tmap.source}" if tmap.source else "")
                       + f") in the bag; it has {', '.join(sorted(info.topics)) or 'none'}")
    return tmap, adapters, pin_crane, state_crane, mru_topic, read


#: How long after its stamp a message may be logged in a bag for :class:`SampleStream` to
#: put it in its place among the others [s].
REORDER_WINDOW_S = 120.0

_MRU_FIELDS = ("heave", "roll", "pitch", "heave_rate", "roll_rate", "pitch_rate",
               "heave_accel", "roll_accel", "pitch_accel")


class TruthPoint(NamedTuple):
    """One sample of the simulator's truth of a crane (``/truth/crane/<c>/hook_load``)."""

    t_s: float
    crane: str
    hook_load_N: float
    static_load_N: float


class SampleStream:
    """A bag's sensor samples in stamp order, read and decoded as they are needed.

    Iterating yields the estimator's inputs (:class:`MruSample`, :class:`PinSample`,
    :class:`CraneStateSample`; with ``include_truth`` also :class:`TruthPoint`) in the order
    of :func:`~hoist_estimator.estimation.replay.recording_samples` over
    :func:`read_recording` of the same arguments: by stamp, equal stamps by stream (the MRU,
    the pins by crane and sensor id, the crane states by crane) and then by their order in
    the bag, times in float seconds since ``t0_ns`` (the whole second of the first sensor
    stamp). Memory stays flat: the bag is read in its (log-time) order and only the last
    ``reorder_window_s`` of it is held to put each sample in its stamp's place.

    That order is exact for every message logged at most ``reorder_window_s`` after its own
    stamp (stamps ahead of the log time are always placed); a message logged later than that
    is passed on when it is read (the estimator drops it as late, as the live node would),
    and counted in :attr:`out_of_window`. A crane state's payouts and speeds are passed as
    they are (:func:`read_recording` pads a stream's shorter ones to its longest).

    Parameters
    ----------
    path, include_truth, start_s, topics
        As :func:`read_recording`.
    reorder_window_s : float
        See above [s].

    Attributes (after the iteration)
    ----------
    t0_ns : int or None
        The epoch of the float times [ns].
    meta : dict
        ``source``; with a topic map's adapters ``receive_time_stamped`` and
        ``adapter_issues`` as :func:`read_recording`.
    out_of_window : int
    max_held : int
        The most samples held at once (about ``reorder_window_s`` of the bag's).

    Raises
    ------
    BagError
        On construction: an unreadable bag, no sensor topic. While iterating: the read
        errors of :func:`~hoist_estimator.io.bags.read_messages`; at the end, no sensor
        sample in the sensor topics.
    """

    def __init__(self, path: str | os.PathLike[str], *, include_truth: bool = False,
                 start_s: float | None = None, topics: TopicMap | None = None,
                 reorder_window_s: float = REORDER_WINDOW_S) -> None:
        self.path = path
        self._plan = _plan(path, include_truth, topics)
        self._cut = -np.inf if start_s is None else float(start_s)
        self._window_ns = int(round(float(reorder_window_s) * 1e9))
        self.t0_ns: int | None = None
        self.meta: dict = {"source": str(path)}
        self.out_of_window = 0
        self.max_held = 0
        #: The cranes of the truth topics read (``include_truth``).
        self.truth_cranes = sorted(m.group(1) for t in self._plan[5]
                                   if (m := _TRUTH_RE.match(t)))

    def _items(self, topic: str, log_ns: int, msg) -> Iterator[tuple[int, tuple, tuple]]:
        """(stamp_ns, stream key, values) of one message (several for an adapter)."""
        tmap, adapters, pin_crane, state_crane, mru_topic, _ = self._plan
        if topic in adapters:
            for a in adapters[topic].convert(msg, log_ns):
                x = a.sample
                if isinstance(x, MruSample):
                    yield a.t_ns, (0,), (x.heave_m, x.roll_rad, x.pitch_rad, x.heave_rate,
                                         x.roll_rate, x.pitch_rate, x.heave_accel,
                                         x.roll_accel, x.pitch_accel)
                elif isinstance(x, PinSample):
                    yield a.t_ns, (1, x.crane, x.sensor_id), (x.pin_force_N,)
                else:
                    yield a.t_ns, (2, x.crane), (x.boom_angle_rad, x.slew_angle_rad,
                                                 x.hoist_length_m, x.winch_payout_m,
                                                 x.winch_speed_m_s)
            return
        st = msg.header.stamp
        tn = int(st.sec) * 1_000_000_000 + int(st.nanosec)
        if topic == mru_topic:
            yield tn, (0,), tuple(getattr(msg, f) for f in _MRU_FIELDS)
        elif (c := pin_crane(topic)):
            yield tn, (1, msg.crane or c, int(msg.sensor_id)), (msg.pin_force,)
        elif (c := state_crane(topic)):
            yield tn, (2, msg.crane or c), (msg.boom_angle, msg.slew_angle, msg.hoist_length,
                                            msg.winch_payout, msg.winch_speed)
        elif (m := _TRUTH_RE.match(topic)):
            yield tn, (3, msg.crane or m.group(1)), (msg.hook_load, msg.static_load)

    def _sample(self, stamp_ns: int, key: tuple, v: tuple):
        t = (stamp_ns - self.t0_ns) / 1e9
        if key[0] == 0:
            return MruSample(t, *(float(x) for x in v))
        if key[0] == 1:
            return PinSample(t, key[1], key[2], float(v[0]))
        if key[0] == 2:
            return CraneStateSample(t, key[1], float(v[0]), float(v[1]), float(v[2]),
                                    tuple(float(x) for x in v[3]),
                                    tuple(float(x) for x in v[4]))
        return TruthPoint(t, key[1], float(v[0]), float(v[1]))

    def __iter__(self) -> Iterator[MruSample | PinSample | CraneStateSample | TruthPoint]:
        tmap, adapters, _, _, _, topics = self._plan
        heap: list = []
        firsts: dict[tuple, int] = {}
        seq = 0
        released = None
        cut = self._cut
        for topic, log_ns, msg in read_messages(self.path, topics=topics):
            for stamp_ns, key, values in self._items(topic, log_ns, msg):
                if key[0] < 3 and key not in firsts:
                    firsts[key] = stamp_ns
                if released is not None and stamp_ns < released:
                    self.out_of_window += 1
                heapq.heappush(heap, (stamp_ns, key, seq, values))
                seq += 1
            if len(heap) > self.max_held:
                self.max_held = len(heap)
            bound = log_ns - self._window_ns
            if heap and heap[0][0] < bound and firsts:
                if self.t0_ns is None:
                    # the whole second of the first stamp, as read_recording (and the node)
                    self.t0_ns = (min(firsts.values()) // 1_000_000_000) * 1_000_000_000
                while heap and heap[0][0] < bound:
                    stamp_ns, key, _, values = heapq.heappop(heap)
                    released = stamp_ns
                    item = self._sample(stamp_ns, key, values)
                    if item.t_s >= cut:
                        yield item
        if not firsts:
            raise BagError(f"{self.path}: no sensor samples in the bag's sensor topics"
                           + (f" (topic map {tmap.source})" if tmap.source else ""))
        if self.t0_ns is None:
            self.t0_ns = (min(firsts.values()) // 1_000_000_000) * 1_000_000_000
        while heap:
            stamp_ns, key, _, values = heapq.heappop(heap)
            item = self._sample(stamp_ns, key, values)
            if item.t_s >= cut:
                yield item
        if adapters:
            self.meta["receive_time_stamped"] = {t: a.receive_stamped
                                                 for t, a in adapters.items()
                                                 if a.receive_stamped}
            self.meta["adapter_issues"] = {t: (a.issues, a.last_issue)
                                           for t, a in adapters.items() if a.issues}


def _adapted(items, mru, pins, states) -> None:
    """Adapters' samples (:mod:`hoist_estimator.io.adapters`) into the reader's lists."""
    for a in items:
        x = a.sample
        if isinstance(x, MruSample):
            mru["t"].append(a.t_ns)
            for f, v in zip(("heave", "roll", "pitch", "heave_rate", "roll_rate", "pitch_rate",
                             "heave_accel", "roll_accel", "pitch_accel"),
                            (x.heave_m, x.roll_rad, x.pitch_rad, x.heave_rate, x.roll_rate,
                             x.pitch_rate, x.heave_accel, x.roll_accel, x.pitch_accel)):
                mru[f].append(v)
        elif isinstance(x, PinSample):
            pins[(x.crane, x.sensor_id)].append((a.t_ns, x.pin_force_N))
        else:
            states[x.crane].append((a.t_ns, x.boom_angle_rad, x.slew_angle_rad, x.hoist_length_m,
                                    np.asarray(x.winch_payout_m, dtype=float),
                                    np.asarray(x.winch_speed_m_s, dtype=float)))
