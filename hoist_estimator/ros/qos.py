"""QoS profiles of hoist_estimator's topics (REP 2003) and of topics replayed from bags.

======================  ===========  ===============  ===========  ==============================
profile                 reliability  durability       history      used for
======================  ===========  ===============  ===========  ==============================
:func:`sensor_qos`      best effort  volatile         keep last 5  /mru/motion, /crane/*/load_pin,
                                                                   /crane/*/state (in and out)
:func:`estimate_qos`    reliable     volatile         keep last 10 /crane/*/hook_load
:func:`alarm_qos`       reliable     transient local  keep last 10 /crane/*/alarm (latched)
:func:`diagnostics_qos` reliable     volatile         keep last 10 /diagnostics
:func:`clock_qos`       best effort  volatile         keep last 1  /clock (as rclpy's TimeSource)
======================  ===========  ===============  ===========  ==============================

REP 2003: sensor drivers publish with the sensor-data profile and their first consumers subscribe
with it; a best-effort publisher and a reliable subscriber never connect. Every function returns
a new :class:`rclpy.qos.QoSProfile` (rclpy's module-level presets are mutable objects; they are
never handed out).
"""
from __future__ import annotations

from rclpy.qos import (
    DurabilityPolicy,
    HistoryPolicy,
    QoSProfile,
    ReliabilityPolicy,
    qos_profile_sensor_data,
)

from hoist_estimator.errors import InputError
from hoist_estimator.io.bags import QOS_PROFILES, QosInfo

__all__ = [
    "sensor_qos",
    "estimate_qos",
    "alarm_qos",
    "diagnostics_qos",
    "clock_qos",
    "qos_from_bag_profile",
    "qos_from_info",
]


def _profile(
    reliability: ReliabilityPolicy, durability: DurabilityPolicy, depth: int
) -> QoSProfile:
    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST,
        depth=depth,
        reliability=reliability,
        durability=durability,
    )


def sensor_qos(depth: int | None = None) -> QoSProfile:
    """SensorDataQoS: best effort, volatile, keep last 5 (``rmw_qos_profile_sensor_data``).

    ``depth`` overrides the history depth (a local setting of the reader or writer; it does not
    affect QoS matching): the node's subscriptions keep more so a short pause loses nothing.
    """
    preset = qos_profile_sensor_data
    if depth is not None and depth < 1:
        raise ValueError(f"depth must be >= 1, got {depth}")
    return QoSProfile(
        history=preset.history,
        depth=preset.depth if depth is None else int(depth),
        reliability=preset.reliability,
        durability=preset.durability,
    )


def estimate_qos() -> QoSProfile:
    """Hook-load estimates: reliable, volatile, keep last 10."""
    return _profile(ReliabilityPolicy.RELIABLE, DurabilityPolicy.VOLATILE, 10)


def alarm_qos() -> QoSProfile:
    """Alarms: reliable, transient local (late subscribers get the last alarms), keep last 10."""
    return _profile(ReliabilityPolicy.RELIABLE, DurabilityPolicy.TRANSIENT_LOCAL, 10)


def diagnostics_qos() -> QoSProfile:
    """``/diagnostics``: reliable, volatile, keep last 10 (what diagnostic aggregators expect)."""
    return _profile(ReliabilityPolicy.RELIABLE, DurabilityPolicy.VOLATILE, 10)


def clock_qos() -> QoSProfile:
    """``/clock``: best effort, keep last 1, the profile rclpy's TimeSource subscribes with."""
    return _profile(ReliabilityPolicy.BEST_EFFORT, DurabilityPolicy.VOLATILE, 1)


_RELIABILITY = {
    "reliable": ReliabilityPolicy.RELIABLE,
    "best_effort": ReliabilityPolicy.BEST_EFFORT,
    "system_default": ReliabilityPolicy.SYSTEM_DEFAULT,
}
_DURABILITY = {
    "volatile": DurabilityPolicy.VOLATILE,
    "transient_local": DurabilityPolicy.TRANSIENT_LOCAL,
    "system_default": DurabilityPolicy.SYSTEM_DEFAULT,
}
_HISTORY = {
    "keep_last": HistoryPolicy.KEEP_LAST,
    "keep_all": HistoryPolicy.KEEP_ALL,
    "system_default": HistoryPolicy.SYSTEM_DEFAULT,
}


def qos_from_info(info: QosInfo) -> QoSProfile:
    """rclpy profile of an offered profile recorded in a bag.

    Policies rclpy does not know (``unknown``, ``best_available``) fall back to the system
    default; a keep-last depth of 0 becomes 1.

    Parameters
    ----------
    info : hoist_estimator.io.bags.QosInfo
        As in :attr:`hoist_estimator.io.bags.TopicInfo.qos`.
    """
    return QoSProfile(
        history=_HISTORY.get(info.history, HistoryPolicy.SYSTEM_DEFAULT),
        depth=max(1, int(info.depth)),
        reliability=_RELIABILITY.get(info.reliability, ReliabilityPolicy.SYSTEM_DEFAULT),
        durability=_DURABILITY.get(info.durability, DurabilityPolicy.SYSTEM_DEFAULT),
    )


def qos_from_bag_profile(name: str) -> QoSProfile:
    """rclpy profile of a ``qos=`` name of :meth:`~hoist_estimator.io.bags.BagWriter.add_topic`.

    Parameters
    ----------
    name : {"sensor", "reliable", "transient_local"}
        A key of :data:`~hoist_estimator.io.bags.QOS_PROFILES`; ``"sensor"`` gives
        :func:`sensor_qos`, the others the same policies and depth as stored in the bag
        (reliable/volatile/10 and reliable/transient-local/1).

    Raises
    ------
    InputError
        Unknown name.
    """
    if name not in QOS_PROFILES:
        raise InputError(
            f"unknown bag QoS profile {name!r}; expected one of {', '.join(QOS_PROFILES)}"
        )
    if name == "sensor":
        return sensor_qos()
    return qos_from_info(QosInfo.from_qos(QOS_PROFILES[name]))
