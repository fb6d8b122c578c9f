"""The rclpy hook-load estimator node: a thin shell around a ready :class:`Estimator`.

Topics (DESIGN.md; relative names, so ``--ros-args -r __ns:=/vessel1`` and remapping work)
------------------------------------------------------------------------------------------
in (SensorDataQoS, REP 2003): ``mru/motion`` (VesselMotion), ``crane/<c>/load_pin``
(LoadPin), ``crane/<c>/state`` (CraneState);
out: ``crane/<c>/hook_load`` (HookLoadEstimate, reliable), ``crane/<c>/alarm``
(HookLoadAlarm, reliable + transient local, so a late subscriber sees the active alarms),
``/diagnostics`` (diagnostic_msgs/DiagnosticArray, every ``diagnostics_period_s``; absolute,
where diagnostic aggregators listen). In the root namespace the names are ``/mru/motion``,
``/crane/<c>/load_pin`` and so on.

Parameters (``--ros-args --params-file node.yaml``; see ``config/hook_load_estimator.params.yaml``)
-------------------------------------------------------------------------------------------------
Each has a descriptor (description, range, read-only: read at start-up), shown by
``ros2 param describe``; :data:`PARAMETERS` lists them. A value of the wrong type or out of
range is one error log line and exit 1.

config_file (str, default: the package's config/thialf_dual_4x20.yaml)
    Vessel/crane/reeving/alarm configuration.
cranes (str[], default: all cranes of the config)
    Cranes to estimate.
plant (str, "coupled"; [ADVANCED])
    Model run beside the crane: "coupled" (reevings + multibody, the measured vessel motion
    imposed) or "reeving" (each crane's reeving alone, vessel at rest).
reorder_latency_s (float, 0.25 s, 0-10 s; [ADVANCED])
    Inputs are applied in header-stamp order once a newer stamp is this far ahead.
max_stamp_lead_s (float, 1.0 s, 0.05-3600 s; [ADVANCED])
    An input stamped more than this ahead of the inputs' time (the newest accepted stamp,
    run on by the node's clock) is rejected as INPUT_INVALID, unless an input of another
    crane or the MRU confirms the jump (:mod:`hoist_estimator.estimation.inputs`).
diagnostics_period_s (float, 1.0 s, 0.05-60 s)
    Period of /diagnostics and of the staleness check.
idle_grace_s (float, 1.0 s, 0-60 s; [ADVANCED])
    Input time is extrapolated with the clock (to release held inputs and detect stale ones
    when every input stopped) only after no message arrived for this long: a node that falls
    briefly behind its queue must not declare the queued messages late.
input_queue_depth (int, 100, 1-100000; [ADVANCED])
    History depth of the sensor subscriptions (best effort, REP 2003): 1 s of inputs at
    100 msg/s, so a pause of the node (GC, a re-hang of the model) loses no sample.
use_sim_time (bool, false)
    Standard ROS parameter; the staleness clock then follows /clock.
inputs.* (the topic map; default: the package's own messages on the topics above)
    Which topic and message type each input comes on: sensor_msgs/Imu plus a heave topic for
    the MRU, WrenchStamped / Float64 / Float64MultiArray load cells, JointState winches
    (:mod:`hoist_estimator.io.topic_map`; each converted by :mod:`hoist_estimator.io.adapters`,
    the same code the bag readers use). A message without a header stamp is stamped with the
    node's clock at its arrival, and ``/diagnostics`` says so
    (``hoist_estimator/adapter/<topic>``, WARN, with the adapter's last problem).

Stamps: every input is used at its header stamp (float seconds since the whole second of the
first stamp, see :class:`Epoch`); every output carries the stamp of the tick it belongs to,
strictly increasing per topic. A callback never raises: bad input becomes an
INPUT_INVALID alarm and a diagnostic, and the estimate continues.
"""
from __future__ import annotations

import dataclasses
import math
import os
import signal
import threading
import time
from typing import Any

import rclpy
import rclpy.executors
from builtin_interfaces.msg import Time
from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor
from rclpy.context import Context
from rclpy.exceptions import ParameterException
from rclpy.parameter import Parameter
from rclpy.signals import SignalHandlerOptions
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue

from hoist_estimator.estimation.estimator import Estimator, EstimatorOutput
from hoist_estimator.estimation.records import CraneStateSample, MruSample, PinSample
from hoist_estimator.msg import CraneState, HookLoadAlarm, HookLoadEstimate, LoadPin, VesselMotion
from hoist_estimator.ros.qos import alarm_qos, diagnostics_qos, estimate_qos, sensor_qos

__all__ = ["HookLoadEstimatorNode", "Epoch", "PARAMETERS", "ParamSpec", "declare_parameters"]


class Epoch:
    """ROS time <-> the estimator's float seconds, in one place.

    The estimator works in float seconds since an epoch: the whole second of the first stamp
    received (as :func:`hoist_estimator.io.recording_bag.read_recording` does offline), so the
    float times, and with them the estimates, are the same live and offline. Conversions go
    through integer nanoseconds.
    """

    def __init__(self) -> None:
        self.ns: int | None = None

    def to_s(self, stamp: Any) -> float:
        """builtin_interfaces/Time -> float seconds since the epoch (set by the first call)."""
        return self.ns_to_s(int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec))

    def ns_to_s(self, ns: int) -> float:
        """Integer nanoseconds of ROS time -> float seconds since the epoch (set by the first
        call)."""
        if self.ns is None:
            self.ns = (ns // 1_000_000_000) * 1_000_000_000
        return (ns - self.ns) / 1e9

    def to_ns(self, t_s: float) -> int:
        """float seconds since the epoch -> integer nanoseconds of ROS time."""
        return (self.ns or 0) + int(round(t_s * 1e9))


def _f(x: float) -> float:
    return float(x) if x is not None else math.nan


@dataclasses.dataclass(frozen=True)
class ParamSpec:
    """One node parameter: name, default, description and, for numbers, the closed range."""

    name: str
    default: Any
    description: str
    low: float | None = None
    high: float | None = None
    choices: tuple[str, ...] = ()

    def descriptor(self) -> ParameterDescriptor:
        d = ParameterDescriptor(description=self.description, read_only=True)
        if isinstance(self.default, bool) or self.low is None:
            pass
        elif isinstance(self.default, int):
            d.integer_range = [IntegerRange(from_value=int(self.low), to_value=int(self.high),
                                            step=1)]
        else:
            d.floating_point_range = [FloatingPointRange(from_value=float(self.low),
                                                         to_value=float(self.high), step=0.0)]
        if self.choices:
            d.additional_constraints = "one of: " + ", ".join(self.choices)
        return d

    def check(self, value: Any) -> Any:
        """The value to declare (an integer given for a float becomes a float); raises
        ValueError with a one-line reason."""
        kind = type(self.default)
        if kind is float and isinstance(value, int) and not isinstance(value, bool):
            value = float(value)
        if kind is list:
            ok = isinstance(value, (list, tuple)) and all(isinstance(x, str) for x in value)
        else:
            ok = isinstance(value, kind) and not (kind is not bool and isinstance(value, bool))
        if not ok:
            want = {float: "a number", int: "an integer", str: "a string", bool: "true or false",
                    list: "a list of strings"}[kind]
            raise ValueError(f"parameter {self.name}: expected {want}, got {value!r} "
                             f"({self.description})")
        if self.low is not None and not (self.low <= value <= self.high):
            raise ValueError(f"parameter {self.name}: {value!r} is outside [{self.low:g}, "
                             f"{self.high:g}] ({self.description})")
        if self.choices and value not in self.choices:
            raise ValueError(f"parameter {self.name}: {value!r} is not one of "
                             f"{', '.join(self.choices)}")
        return value


#: The node's parameters (besides the standard use_sim_time).
PARAMETERS: tuple[ParamSpec, ...] = (
    ParamSpec("config_file", "", "vessel/crane/reeving/alarm configuration (YAML); empty: "
              "the package's config/thialf_dual_4x20.yaml"),
    ParamSpec("cranes", [""], "cranes to estimate; [''] = every crane of the config"),
    ParamSpec("plant", "coupled", "model run beside the crane: coupled (reevings + vessel/"
              "boom/block/load, measured vessel motion imposed) or reeving (reevings alone)",
              choices=("coupled", "reeving")),
    ParamSpec("reorder_latency_s", 0.25, "inputs are applied in stamp order once a newer "
              "stamp is this far ahead [s]", 0.0, 10.0),
    ParamSpec("max_stamp_lead_s", 1.0, "an input stamped more than this ahead of the inputs' "
              "time (newest stamp, run on by the clock) is rejected as INPUT_INVALID unless "
              "another crane or the MRU confirms the jump [s]", 0.05, 3600.0),
    ParamSpec("diagnostics_period_s", 1.0, "period of /diagnostics and of the staleness "
              "check [s]", 0.05, 60.0),
    ParamSpec("idle_grace_s", 1.0, "input time runs on with the clock only after no message "
              "arrived for this long [s]", 0.0, 60.0),
    ParamSpec("input_queue_depth", 100, "history depth of the best-effort sensor "
              "subscriptions [messages]", 1, 100000),
    ParamSpec("params_file", "", "learned crane parameters (YAML, written by `hoist-estimator "
              "calibrate --params-out`, `replay --params-out` or a node's state_file): the "
              "friction learner starts from them; empty: from the config"),
    ParamSpec("state_file", "", "where the node keeps its state (static loads, friction, "
              "active alarms; a parameters file too), written atomically every "
              "state_period_s and at shutdown; read at start to resume after a restart; "
              "empty: no state kept"),
    ParamSpec("state_period_s", 2.0, "period of the state file's writes [s]", 0.1, 3600.0),
    ParamSpec("state_max_age_s", 600.0, "a state file older than this is not resumed (the "
              "load may have changed); its learned parameters are still used [s]", 0.0, 1e7),
)


def declare_parameters(node, defaults: dict[str, Any] | None = None) -> dict[str, Any]:
    """Declare :data:`PARAMETERS` on ``node`` with their descriptors; return name -> value.

    ``defaults`` overrides a spec's default (e.g. the config file given on the command line).

    Raises
    ------
    ValueError
        A given value of the wrong type or out of range (one-line reason).
    """
    overrides = getattr(node, "_parameter_overrides", None)  # rclpy's --ros-args -p values
    values = {}
    for spec in PARAMETERS:
        default = (defaults or {}).get(spec.name, spec.default)
        if isinstance(overrides, dict) and spec.name in overrides:
            given = spec.check(overrides[spec.name].value)
            overrides[spec.name] = Parameter(spec.name, value=given)
        try:
            node.declare_parameter(spec.name, default, spec.descriptor())
        except ParameterException as err:  # what rclpy found, if the check above did not
            raise ValueError(f"parameter {spec.name}: {' '.join(str(err).split())}") from None
        values[spec.name] = node.get_parameter(spec.name).value
    if isinstance(overrides, dict):
        known = {p.name for p in PARAMETERS} | {"use_sim_time"}
        unknown = sorted(k for k in overrides if k not in known
                         and not k.startswith(("qos_", "inputs.")))
        if unknown:
            node.get_logger().warning(f"unknown parameter(s) ignored: {', '.join(unknown)} "
                                      f"(known: {', '.join(sorted(known))})")
    return values


class HookLoadEstimatorNode:
    """Wire a ready estimator to ROS topics.

    Parameters
    ----------
    node : rclpy.node.Node
        The node to create subscriptions, publishers and timers on.
    estimator : Estimator
    cranes : sequence of str
        Cranes whose topics are subscribed and published.
    diagnostics_period_s : float
    """

    def __init__(self, node, estimator: Estimator, cranes, diagnostics_period_s: float = 1.0,
                 idle_grace_s: float = 1.0, input_queue_depth: int = 100,
                 max_stamp_lead_s: float | None = None, state_file: str = "",
                 state_period_s: float = 2.0, topic_map=None) -> None:
        from hoist_estimator.io.topic_map import TopicMap
        from hoist_estimator.ros.convert import message_class

        self.node = node
        self.est = estimator
        self.cranes = tuple(cranes)
        self.log = node.get_logger()
        self._last_stamp: dict[str, int] = {}
        self._last_input_s = None
        self._last_input_wall = None
        self.epoch = Epoch()
        self.published = 0
        self.received = 0
        self.idle_grace_s = float(idle_grace_s)
        validator = estimator.validator
        if max_stamp_lead_s is not None:
            validator.limits = dataclasses.replace(validator.limits,
                                                   max_lead_s=float(max_stamp_lead_s))
        # the inputs' time runs on with the node's clock (wall or /clock) between samples
        validator.clock = self._clock_s
        qos_in = sensor_qos(depth=int(input_queue_depth))
        self.topic_map = topic_map if topic_map is not None else TopicMap()
        self._subs = []
        if (topic := self.topic_map.own_mru_topic()) is not None:
            self._subs.append(node.create_subscription(VesselMotion, topic, self._on_mru,
                                                       qos_in))
        self._est_pub, self._alarm_pub = {}, {}
        for c in self.cranes:
            if (topic := self.topic_map.own_pin_topic(c)) is not None:
                self._subs.append(node.create_subscription(
                    LoadPin, topic, lambda m, c=c: self._on_pin(m, c), qos_in))
            if (topic := self.topic_map.own_state_topic(c)) is not None:
                self._subs.append(node.create_subscription(
                    CraneState, topic, lambda m, c=c: self._on_state(m, c), qos_in))
            self._est_pub[c] = node.create_publisher(HookLoadEstimate, f"crane/{c}/hook_load",
                                                     estimate_qos())
            self._alarm_pub[c] = node.create_publisher(HookLoadAlarm, f"crane/{c}/alarm",
                                                       alarm_qos())
        # standard messages through the adapters (the bag readers use the same ones)
        self.adapters = [a for a in self.topic_map.adapters()
                         if getattr(a, "crane", None) in (None, *self.cranes)]
        for a in self.adapters:
            self._subs.append(node.create_subscription(
                message_class(a.msgtype), a.topic, lambda m, a=a: self._on_adapted(m, a),
                qos_in))
        self._adapter_warned: set[str] = set()
        #: kinds of input received so far (the first of each is logged: which topics are live)
        self._kinds_seen: set[str] = set()
        self._diag_pub = node.create_publisher(DiagnosticArray, "/diagnostics", diagnostics_qos())
        self._timer = node.create_timer(diagnostics_period_s, self._on_timer)
        self.state_file = state_file
        self.state_writes = 0
        self._state_timer = (node.create_timer(state_period_s, self.save_state)
                             if state_file else None)

    # ------------------------------------------------------------------ state file
    def save_state(self) -> None:
        """Write the state file (atomically): what the estimator learned and its snapshot,
        the alarms' stamps as absolute times."""
        if not self.state_file:
            return
        from hoist_estimator.estimation.crane_parameters import save_parameters

        try:
            snap = self.est.snapshot()
            snap["epoch_ns"] = self.epoch.ns
            save_parameters(self.state_file, self.est.learned_parameters("node"), snap)
            self.state_writes += 1
        except Exception as err:  # a full disk must not take the node down
            self.log.error(f"state file {self.state_file}: {type(err).__name__}: {err}")

    def publish_restored(self, events) -> None:
        """Publish alarms restored from the state file (transient-local: a monitor that
        starts later still gets them), stamped with the node's clock."""
        now = self.node.get_clock().now().to_msg()
        for a in events:
            pub = self._alarm_pub.get(a.crane)
            if pub is None:
                continue
            m = HookLoadAlarm()
            m.header.stamp = now
            m.header.frame_id = a.crane
            m.crane = a.crane
            m.level = int(a.level)
            m.code = a.code
            m.message = f"{a.message} (active before the restart)"
            m.value = _f(a.value)
            m.limit = _f(a.limit)
            pub.publish(m)
            self.log.warning(f"{a.crane} {a.code} level {int(a.level)} restored: {a.message}")

    # ------------------------------------------------------------------ callbacks
    def _guard(self, fn, *args) -> None:
        try:
            fn(*args)
        except Exception as err:  # a callback must never take the node down
            self.log.error(f"input dropped: {type(err).__name__}: {err}")

    def _on_mru(self, msg) -> None:
        self._guard(self._push, MruSample(
            self.epoch.to_s(msg.header.stamp), msg.heave, msg.roll, msg.pitch, msg.heave_rate,
            msg.roll_rate, msg.pitch_rate, msg.heave_accel, msg.roll_accel, msg.pitch_accel))

    def _on_pin(self, msg, topic_crane: str) -> None:
        self._guard(self._push, PinSample(self.epoch.to_s(msg.header.stamp), msg.crane or topic_crane,
                                          int(msg.sensor_id), msg.pin_force))

    def _on_state(self, msg, topic_crane: str) -> None:
        self._guard(self._push, CraneStateSample(
            self.epoch.to_s(msg.header.stamp), msg.crane or topic_crane, msg.boom_angle,
            msg.slew_angle, msg.hoist_length, tuple(msg.winch_payout), tuple(msg.winch_speed)))

    def _on_adapted(self, msg, adapter) -> None:
        """A standard message: the adapter's samples, stamped (without a header stamp: with
        the node's clock now)."""
        def push() -> None:
            issues = adapter.issues
            for item in adapter.convert(msg, self.node.get_clock().now().nanoseconds):
                self._push(item.at(self.epoch.ns_to_s(item.t_ns)))
            if adapter.issues != issues and adapter.topic not in self._adapter_warned:
                self._adapter_warned.add(adapter.topic)  # once per topic; /diagnostics keeps it
                self.log.warning(f"{adapter.topic}: {adapter.last_issue}")
        self._guard(push)

    def _clock_s(self) -> float | None:
        """The node's clock in the inputs' seconds (None before the first input, or while a
        simulated clock has not received /clock)."""
        if self.epoch.ns is None:
            return None
        ns = self.node.get_clock().now().nanoseconds
        return None if ns == 0 else (ns - self.epoch.ns) / 1e9

    def _push(self, sample) -> None:
        kind = type(sample).__name__
        if kind not in self._kinds_seen:
            self._kinds_seen.add(kind)
            self.log.info(f"first input {kind} at {sample.t_s:.3f} s")
        self.received += 1
        validator = self.est.validator
        accepted = validator.accepted_total
        self.est.push(sample)
        # only an accepted sample moves the input time: a stamp the validator held or
        # rejected (e.g. an hour ahead) must not make every input look stale
        if validator.accepted_total != accepted:
            self._last_input_s = validator.newest_s
            self._last_input_wall = time.monotonic()
        self._publish(self.est.process())

    def _now_s(self) -> float | None:
        """Input time now: the newest stamp, plus the clock time since it arrived beyond
        ``idle_grace_s`` (while messages flow, input time is what their stamps say)."""
        if self._last_input_s is None:
            return None
        quiet = time.monotonic() - self._last_input_wall
        return self._last_input_s + max(0.0, quiet - self.idle_grace_s)

    def _on_timer(self) -> None:
        try:
            now = self._now_s()
            if now is not None:
                self._publish(self.est.idle(now))
            self._publish_diagnostics()
        except Exception as err:
            self.log.error(f"timer: {type(err).__name__}: {err}")

    # ------------------------------------------------------------------ outputs
    def _stamp(self, key: str, t_s: float) -> Time:
        ns = self.epoch.to_ns(t_s)
        last = self._last_stamp.get(key)
        if last is not None and ns <= last:
            ns = last + 1
        self._last_stamp[key] = ns
        return Time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)

    def _publish(self, out: EstimatorOutput) -> None:
        for e in out.estimates:
            if e.crane not in self._est_pub:
                continue
            m = HookLoadEstimate()
            m.header.stamp = self._stamp(f"est/{e.crane}", e.t_s)
            m.header.frame_id = e.crane
            m.crane = e.crane
            m.hook_load = _f(e.hook_load_N)
            m.hook_load_sigma = _f(e.hook_load_sigma_N)
            m.static_load = _f(e.static_load_N)
            m.dynamic_amplification = _f(e.dynamic_amplification)
            m.plc_load = _f(e.plc_load_N)
            m.corrected_load = _f(e.corrected_load_N)
            m.pin_wire_force_corrected = [float(x) for x in e.pin_wire_force_corrected_N]
            m.correction_factor = _f(e.correction_factor)
            m.winch_mode = int(e.winch_mode)
            m.sheaves_stuck = bool(e.sheaves_stuck)
            m.model_residual = _f(e.model_residual_N)
            m.status = int(e.status)
            self._est_pub[e.crane].publish(m)
            if not self.published:
                self.log.info(f"first estimate published, {e.crane} at {e.t_s:.3f} s "
                              f"(status {int(e.status)})")
            self.published += 1
        for a in out.alarms:
            pub = self._alarm_pub.get(a.crane)
            if pub is None:
                continue
            m = HookLoadAlarm()
            m.header.stamp = self._stamp(f"alarm/{a.crane}", a.t_s)
            m.header.frame_id = a.crane
            m.crane = a.crane
            m.level = int(a.level)
            m.code = a.code
            m.message = a.message
            m.value = _f(a.value)
            m.limit = _f(a.limit)
            pub.publish(m)
            self.log.warning(f"{a.crane} {a.code} level {int(a.level)}: {a.message}") \
                if a.level else self.log.info(f"{a.crane} {a.code} cleared: {a.message}")

    def _publish_diagnostics(self) -> None:
        arr = DiagnosticArray()
        arr.header.stamp = self.node.get_clock().now().to_msg()
        for rec in self.est.diagnostics():
            st = DiagnosticStatus()
            st.level = bytes([int(rec.level)])
            st.name = rec.name
            st.message = rec.message
            st.hardware_id = "hoist_estimator"
            st.values = [KeyValue(key=str(k), value=str(v)) for k, v in rec.values.items()]
            arr.status.append(st)
        for a in self.adapters:
            st = DiagnosticStatus()
            problems = []
            if a.receive_stamped:
                problems.append(f"{a.receive_stamped} of {a.messages} messages without a header "
                                f"stamp: stamped with the receive time")
            if a.issues:
                problems.append(f"{a.issues} with a problem, the last: {a.last_issue}")
            if a.dropped:
                problems.append(f"{a.dropped} dropped (no heave for them)")
            st.level = bytes([1 if problems else 0])
            st.name = f"hoist_estimator/adapter/{a.topic}"
            st.message = "; ".join(problems) or f"receiving {a.msgtype}"
            st.hardware_id = "hoist_estimator"
            st.values = [KeyValue(key=k, value=str(v)) for k, v in (
                ("msgtype", a.msgtype), ("messages", a.messages),
                ("receive_time_stamped", a.receive_stamped), ("issues", a.issues),
                ("dropped", a.dropped),
                ("last_issue", a.last_issue))]
            arr.status.append(st)
        self._diag_pub.publish(arr)


def _learned_and_state(p: dict, log):
    """The learned parameters to start from (``state_file`` if it exists, else
    ``params_file``) and the estimator snapshot to resume (a state file younger than
    ``state_max_age_s``)."""
    from hoist_estimator.errors import InputError
    from hoist_estimator.estimation.crane_parameters import load_parameters, load_state

    learned = resume = None
    if p["params_file"]:
        learned = load_parameters(p["params_file"])   # InputError: one line, exit 1
    state_file = p["state_file"]
    if state_file:
        folder = os.path.dirname(os.path.abspath(state_file))
        if not os.path.isdir(folder) or not os.access(folder, os.W_OK):
            raise InputError(f"parameter state_file: cannot write into {folder} (a folder "
                             f"that exists and is writable is needed)")
        if os.path.isdir(state_file):
            raise InputError(f"parameter state_file: {state_file} is a folder")
    if state_file and os.path.exists(state_file):
        try:
            saved, snap, written = load_state(state_file)
        except InputError as err:
            log.warning(f"state file not used: {err}")
        else:
            learned = saved
            age = time.time() - written
            if snap is not None and 0 <= age <= float(p["state_max_age_s"]):
                resume = snap
            elif snap is not None:
                log.info(f"state file {state_file} is {age:.0f} s old: its learned parameters "
                         f"are used, its loads are not resumed")
    return learned, resume


def run_node(args) -> int:
    """Build the estimator from the node's parameters and spin until Ctrl-C.

    Returns 0, or 1 after one error log line for a bad parameter (wrong type, out of range,
    an unknown crane or plant).
    """
    from hoist_estimator.errors import InputError
    from hoist_estimator.estimation.estimator import EstimatorSettings
    from hoist_estimator.estimation.coupled_plant import make_plant
    from hoist_estimator.io.config import default_config_path, load_config

    ros_args = list(args.ros_args or [])
    context = Context()
    try:
        rclpy.init(args=["hook_load_estimator", "--ros-args", *ros_args] if ros_args else None,
                   context=context, signal_handler_options=SignalHandlerOptions.NO)
    except Exception as err:  # noqa: BLE001 - rcl reports bad arguments as several types
        raise InputError(f"bad ROS arguments {' '.join(ros_args)!r}: "
                         f"{' '.join(str(err).split())[:300]}") from None
    node = rclpy.create_node("hook_load_estimator", context=context)
    log = node.get_logger()
    try:
        try:
            p = declare_parameters(node, {"config_file": str(args.config or default_config_path())})
        except ValueError as err:
            log.error(str(err))
            return 1
        cfg = load_config(p["config_file"] or None)
        cranes = [c for c in p["cranes"] if c] or list(cfg.cranes)
        unknown = [c for c in cranes if c not in cfg.cranes]
        if unknown:
            log.error(f"parameter cranes: {', '.join(unknown)} not in {p['config_file']} "
                      f"(cranes: {', '.join(cfg.cranes)})")
            return 1
        from hoist_estimator.io.topic_map import topic_map_from_parameters

        overrides = getattr(node, "_parameter_overrides", None) or {}
        try:
            topic_map = topic_map_from_parameters(
                {k: v.value for k, v in overrides.items() if k.startswith("inputs.")}, cfg)
        except InputError as err:
            log.error(str(err))
            return 1
        settings = EstimatorSettings(reorder_latency_s=float(p["reorder_latency_s"]))
        learned, resume = _learned_and_state(p, log)   # files checked before the model loads
        try:
            plant = make_plant(cfg, cranes, p["plant"])
        except InputError as err:
            log.error(f"parameters plant/cranes: {err}")
            return 1
        if hasattr(plant, "warm_up"):  # compile/load the kernels before any input arrives
            log.info("loading the model ...")
            plant.warm_up()
        est = Estimator(cfg, plant, settings, learned)
        restored = []
        if resume is not None:
            try:
                restored = est.resume(resume)
                log.info(f"resuming from {p['state_file']}: static loads "
                         + ", ".join(f"{c} {v['static_load_N'] / 9.81e3:.0f} t"
                                     for c, v in resume.get("cranes", {}).items()))
            except (ValueError, KeyError, TypeError) as err:
                log.warning(f"state file {p['state_file']} not resumed: {err}")
        shell = HookLoadEstimatorNode(
            node, est, cranes, float(p["diagnostics_period_s"]),
            idle_grace_s=float(p["idle_grace_s"]),
            input_queue_depth=int(p["input_queue_depth"]),
            max_stamp_lead_s=float(p["max_stamp_lead_s"]),
            state_file=p["state_file"], state_period_s=float(p["state_period_s"]),
            topic_map=topic_map)
        if resume is not None and resume.get("epoch_ns"):
            shell.epoch.ns = int(resume["epoch_ns"])
        shell.publish_restored(restored)
        ns = node.get_namespace()
        log.info(f"hook_load_estimator: cranes {', '.join(cranes)}, config {p['config_file']}"
                 + (f", namespace {ns}" if ns != "/" else "")
                 + "".join(f", {a.topic} ({a.msgtype})" for a in shell.adapters))
        executor = rclpy.executors.SingleThreadedExecutor(context=context)
        executor.add_node(node)
        # readiness: the model is loaded and the topics are up (`make demo` and the tests
        # wait for this line: hoist_estimator.ros.session.NODE_READY)
        log.info("ready: model loaded, inputs subscribed")
        # Ctrl-C / SIGTERM only set a flag that the spin loop checks every 0.1 s: a
        # KeyboardInterrupt thrown into whatever runs at that moment (a callback, the executor's
        # wait set) left the node hanging after SIGINT in 2 of 7 runs of the live-replay test
        # (killed 10 s and 60 s later, without its summary)
        stop = threading.Event()

        def _on_signal(signum, frame) -> None:
            stop.set()

        previous = {sig: signal.signal(sig, _on_signal) for sig in (signal.SIGINT, signal.SIGTERM)}
        try:
            while not stop.is_set() and context.ok():
                executor.spin_once(timeout_sec=0.1)
        finally:
            for sig, handler in previous.items():
                signal.signal(sig, handler)
        shell.save_state()
        log.info(f"received {shell.received} inputs, {est.late_dropped} late "
                 f"(dropped); published {shell.published} estimates")
    finally:
        node.destroy_node()
        context.try_shutdown()
    return 0
