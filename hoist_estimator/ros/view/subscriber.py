"""The view's rclpy side: subscribe to the estimator's outputs, feed :class:`ViewState`, and
hand the same serialized messages to the Foxglove bridge when one runs.

Topics (relative, so ``--ros-args -r __ns:=/vessel1`` and remapping apply as for the node):
``crane/<c>/hook_load`` (HookLoadEstimate; reliable, volatile, as the node publishes),
``crane/<c>/alarm`` (HookLoadAlarm; reliable, transient local: the view starting late still
gets the node's last alarms, so the active ones are shown at once) and ``/diagnostics``.
Each subscription takes the serialized message (``raw=True``): it is deserialized once for the
page, and the bytes go to Foxglove as they came (CDR) without a second encoding.
"""
from __future__ import annotations

from typing import Any, Callable

from diagnostic_msgs.msg import DiagnosticArray
from rclpy.serialization import deserialize_message

from hoist_estimator.msg import HookLoadAlarm, HookLoadEstimate
from hoist_estimator.ros.qos import alarm_qos, diagnostics_qos, estimate_qos
from hoist_estimator.ros.view.state import Estimate, ViewState

__all__ = ["ViewSubscriber", "topics"]

#: message type names, as in the ROS graph and in the Foxglove schemas
ESTIMATE_TYPE = "hoist_estimator/msg/HookLoadEstimate"
ALARM_TYPE = "hoist_estimator/msg/HookLoadAlarm"
DIAGNOSTICS_TYPE = "diagnostic_msgs/msg/DiagnosticArray"


def topics(cranes) -> list[tuple[str, str]]:
    """(relative topic name, message type) of everything the view subscribes to."""
    out = []
    for c in cranes:
        out += [(f"crane/{c}/hook_load", ESTIMATE_TYPE), (f"crane/{c}/alarm", ALARM_TYPE)]
    return out + [("/diagnostics", DIAGNOSTICS_TYPE)]


def _stamp_s(stamp: Any) -> float:
    return int(stamp.sec) + int(stamp.nanosec) * 1e-9


class ViewSubscriber:
    """Subscriptions of the view on ``node``.

    Parameters
    ----------
    node : rclpy.node.Node
    state : ViewState
        Fed from the node's executor thread.
    forward : callable, optional
        ``forward(full_topic_name, serialized_bytes)`` for every message (the Foxglove bridge).
    """

    def __init__(self, node, state: ViewState,
                 forward: Callable[[str, bytes], None] | None = None) -> None:
        self.node = node
        self.state = state
        self.forward = forward
        self.received = 0
        self.errors = 0
        self.full_names: dict[str, str] = {}
        self._subs = []
        for c in state.cranes:
            self._add(f"crane/{c}/hook_load", HookLoadEstimate, estimate_qos(),
                      lambda m, c=c: self._on_estimate(c, m))
            self._add(f"crane/{c}/alarm", HookLoadAlarm, alarm_qos(),
                      lambda m, c=c: self._on_alarm(c, m))
        self._add("/diagnostics", DiagnosticArray, diagnostics_qos(), self._on_diagnostics)

    def _add(self, topic: str, cls, qos, handle) -> None:
        full = self.node.resolve_topic_name(topic)
        self.full_names[topic] = full

        def callback(data: bytes) -> None:
            self.received += 1
            for step in (lambda: handle(deserialize_message(data, cls)),
                         None if self.forward is None else lambda: self.forward(full, data)):
                if step is None:
                    continue
                try:
                    step()
                except Exception as err:  # a bad message must not take the view down
                    self.errors += 1
                    self.node.get_logger().error(f"{full}: {type(err).__name__}: {err}")

        self._subs.append(self.node.create_subscription(cls, topic, callback, qos, raw=True))

    def _on_estimate(self, crane: str, m) -> None:
        self.state.on_estimate(m.crane or crane, Estimate(
            _stamp_s(m.header.stamp), m.hook_load, m.hook_load_sigma, m.static_load,
            m.dynamic_amplification, m.plc_load, m.correction_factor, int(m.winch_mode),
            bool(m.sheaves_stuck)))

    def _on_alarm(self, crane: str, m) -> None:
        self.state.on_alarm(m.crane or crane, int(m.level), m.code, m.message, m.value,
                            m.limit, _stamp_s(m.header.stamp))

    def _on_diagnostics(self, m) -> None:
        self.state.on_diagnostics([
            (st.level[0] if isinstance(st.level, (bytes, bytearray)) else int(st.level),
             st.name, st.message, {kv.key: kv.value for kv in st.values})
            for st in m.status])
