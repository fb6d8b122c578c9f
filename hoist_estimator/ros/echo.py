"""Print a topic's messages as YAML, like ``ros2 topic echo`` (for machines without ros2cli).

The message type is taken from the ROS graph; the subscription's QoS follows the publishers
(the rule of ``ros2 topic echo``): start from the sensor-data profile (best effort, volatile,
keep last 5), ask for *reliable* only if every publisher offers it and for *transient local*
only if every publisher offers it, so the subscription connects to all of them and still gets a
latched topic's last messages.
"""
from __future__ import annotations

import os
import sys
import time
from dataclasses import dataclass
from typing import IO, Any

import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.expand_topic_name import expand_topic_name
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rclpy.validate_full_topic_name import validate_full_topic_name

from hoist_estimator.ros.session import own_node
from hoist_estimator.errors import InputError
from hoist_estimator.ros.convert import (
    check_field_path,
    field_value,
    message_class,
    to_dict,
    to_yaml,
)
from hoist_estimator.ros.qos import sensor_qos

__all__ = ["WAITING_NOTE_S", "EchoResult", "choose_qos", "echo"]

WAITING_NOTE_S = 2.0
"""After this long [s] without a publisher, :func:`echo` says once on stderr that it waits."""

_POLL_S = 0.05  # graph polling / spin period [s]


@dataclass(frozen=True)
class EchoResult:
    """What :func:`echo` did.

    Attributes
    ----------
    topic : str
        Fully qualified topic name.
    msgtype : str
        ``"pkg/msg/Name"`` of the topic.
    received : int
        Messages printed.
    reliable, transient_local : bool
        QoS the subscription asked for (chosen from the publishers).
    """

    topic: str
    msgtype: str
    received: int
    reliable: bool
    transient_local: bool


def choose_qos(publishers: list[Any]) -> QoSProfile:
    """Subscription QoS that connects to every publisher in ``publishers``.

    Parameters
    ----------
    publishers : list of rclpy.topic_endpoint_info.TopicEndpointInfo
        From ``node.get_publishers_info_by_topic(topic)``.

    Returns
    -------
    QoSProfile
        Sensor-data profile (best effort, volatile, keep last 5), made reliable if all
        publishers are reliable and transient local if all are transient local.
    """
    qos = sensor_qos()
    if publishers:
        if all(p.qos_profile.reliability == ReliabilityPolicy.RELIABLE for p in publishers):
            qos.reliability = ReliabilityPolicy.RELIABLE
        if all(
            p.qos_profile.durability == DurabilityPolicy.TRANSIENT_LOCAL for p in publishers
        ):
            qos.durability = DurabilityPolicy.TRANSIENT_LOCAL
    return qos


def _full_name(topic: str, node: Any = None) -> str:
    """The topic's full name: in the node's namespace and with its remapping when given,
    else in the root namespace."""
    try:
        if node is not None:
            name = node.resolve_topic_name(topic)
        else:
            name = expand_topic_name(topic, "hoist_echo", "/")
        validate_full_topic_name(name)
    except Exception as err:  # noqa: BLE001 - rclpy raises several exception types here
        raise InputError(f"invalid topic name {topic!r}: {' '.join(str(err).split())}") from None
    return name


def _wait_for_topic(node: Any, topic: str, deadline: float | None,
                    wait_s: float | None) -> tuple[str, list]:
    """Wait until ``topic`` has a publisher and a single type (for ever when ``deadline``
    is None, saying so once on stderr); return (type, publishers)."""
    types: list[str] = []
    start = time.monotonic()
    noted = False
    while True:
        types = dict(node.get_topic_names_and_types()).get(topic, [])
        publishers = node.get_publishers_info_by_topic(topic) if types else []
        if types and publishers:
            break
        now = time.monotonic()
        if deadline is not None and now >= deadline:
            if types:
                raise InputError(f"topic {topic} has no publisher (waited {wait_s:g} s)")
            raise InputError(f"topic {topic} did not appear within {wait_s:g} s")
        if deadline is None and not noted and now - start >= WAITING_NOTE_S:
            print(f"waiting for a publisher on {topic} ...", file=sys.stderr, flush=True)
            noted = True
        time.sleep(_POLL_S)
    if len(types) > 1:
        raise InputError(
            f"cannot echo topic {topic}: it has more than one type ({', '.join(types)})"
        )
    return types[0], publishers


def echo(
    topic: str,
    *,
    count: int | None = None,
    timeout: float | None = None,
    field: str | None = None,
    stream: IO[str] | None = None,
    ros_args: list[str] | None = None,
) -> EchoResult:
    """Subscribe to ``topic`` and print every message as YAML (:func:`~.convert.to_yaml`).

    Parameters
    ----------
    topic : str
        Topic name; a relative name is taken in the node's namespace (the root namespace
        unless ``ros_args`` set one), and ``ros_args`` remapping applies.
    count : int, optional
        Stop after this many messages (``--once`` is ``count=1``); default: run until
        ``timeout`` or Ctrl-C.
    timeout : float, optional
        Overall limit [s], counted from the call: the topic must appear within it, and with
        ``count`` the messages must arrive within it. Without ``count`` the echo just ends at
        ``timeout``. Default: no limit; like ``ros2 topic echo``, wait for a publisher for as
        long as it takes (saying so once on stderr after :data:`WAITING_NOTE_S`).
    field : str, optional
        Dotted field path (``"pin_force"``, ``"header.stamp"``): print only that field, as
        ``ros2 topic echo --field`` does (a scalar as one YAML scalar line).
    stream : text file, optional
        Where to print; default ``sys.stdout``. Each message is flushed at once.
    ros_args : list of str, optional
        ROS arguments for the echo's node (``["-r", "__ns:=/vessel1"]``).

    Returns
    -------
    EchoResult

    Raises
    ------
    InputError
        Invalid topic name or field, the topic does not appear (or has no publisher, or has
        more than one type) in time, its type is not importable, or fewer than ``count``
        messages arrived within ``timeout``.
    KeyboardInterrupt
        Ctrl-C; the node is shut down first.
    """
    if count is not None and count < 1:
        raise InputError(f"count must be at least 1, got {count}")
    if timeout is not None and not timeout > 0:
        raise InputError(f"timeout must be positive, got {timeout}")
    out = sys.stdout if stream is None else stream
    _full_name(topic)  # a bad name fails before any DDS set-up
    start = time.monotonic()
    end = None if timeout is None else start + timeout
    received = 0

    with own_node(f"_hoist_echo_{os.getpid()}", ros_args=ros_args) as node:
        name = _full_name(topic, node)
        msgtype, publishers = _wait_for_topic(node, name, end, timeout)
        cls = message_class(msgtype)
        parts = check_field_path(cls, field) if field is not None else None
        qos = choose_qos(publishers)

        def callback(msg: Any) -> None:
            nonlocal received
            if count is not None and received >= count:
                return
            data = to_dict(msg)
            text = to_yaml(field_value(data, parts) if parts else data)
            out.write(text)
            out.flush()
            received += 1

        subscription = node.create_subscription(cls, name, callback, qos)
        executor = SingleThreadedExecutor(context=node.context)
        executor.add_node(node)
        try:
            while count is None or received < count:
                now = time.monotonic()
                if end is not None and now >= end:
                    break
                step = _POLL_S * 2 if end is None else min(_POLL_S * 2, end - now)
                executor.spin_once(timeout_sec=max(step, 0.0))
        finally:
            executor.shutdown(timeout_sec=0)
            node.destroy_subscription(subscription)

    if count is not None and received < count:
        raise InputError(
            f"received {received} of {count} message(s) on {name} within {timeout:g} s"
        )
    return EchoResult(
        topic=name,
        msgtype=msgtype,
        received=received,
        reliable=qos.reliability == ReliabilityPolicy.RELIABLE,
        transient_local=qos.durability == DurabilityPolicy.TRANSIENT_LOCAL,
    )
