"""Plain records shared by the estimator core and the ROS node: samples, alarms, diagnostics.

The node converts each incoming message to one of the ``*Sample`` records (ROS time to float
seconds, exactly at that boundary) and maps :class:`AlarmEvent` / :class:`DiagnosticRecord`
back to ``HookLoadAlarm`` and ``diagnostic_msgs/DiagnosticStatus``. Nothing here imports rclpy,
rosbags or numpy; every record is a frozen dataclass in SI units.

Field names follow ``msg/*.msg`` with the unit appended (``heave`` -> ``heave_m``).
"""
from __future__ import annotations

import enum
import math
from dataclasses import dataclass, field
from typing import Literal

__all__ = [
    "Level",
    "ALARM_CODES",
    "MruSample",
    "PinSample",
    "CraneStateSample",
    "Source",
    "InputIssue",
    "AlarmEvent",
    "DiagnosticRecord",
]


class Level(enum.IntEnum):
    """Alarm / diagnostic level, numerically equal to ``HookLoadAlarm.msg`` and
    ``diagnostic_msgs/DiagnosticStatus`` (OK=0, WARN=1, ERROR=2, STALE=3).

    The numbers are the message constants, not a severity order: where levels are combined
    (:meth:`worst`), ERROR outranks STALE, which outranks WARN, which outranks OK, so a stale
    input never hides an overload.
    """

    OK = 0
    WARN = 1
    ERROR = 2
    STALE = 3

    @property
    def severity(self) -> int:
        """Rank for combining levels [-]: OK 0 < WARN 1 < STALE 2 < ERROR 3."""
        return _SEVERITY[self]

    @staticmethod
    def worst(levels: "list[Level] | tuple[Level, ...]") -> "Level":
        """Return the most severe of ``levels`` (``OK`` for none)."""
        return max(levels, key=lambda lv: _SEVERITY[lv], default=Level.OK)


_SEVERITY = {Level.OK: 0, Level.WARN: 1, Level.STALE: 2, Level.ERROR: 3}

#: The stable alarm codes of ``HookLoadAlarm.msg``, in the order diagnostics list them.
ALARM_CODES: tuple[str, ...] = (
    "OVERLOAD",
    "DAF_EXCEEDED",
    "SLACK_WIRE",
    "SENSOR_DISAGREE",
    "SENSOR_STALE",
    "INPUT_INVALID",
    "MODEL_DIVERGENCE",
    "FRICTION_ABNORMAL",
)


@dataclass(frozen=True, slots=True)
class MruSample:
    """One vessel-motion sample at the vessel CoG (``VesselMotion.msg``, REP-103 axes).

    Attributes
    ----------
    t_s : float
        Stamp of the MRU sample [s].
    heave_m : float
        Heave, up positive [m].
    roll_rad, pitch_rad : float
        Roll (starboard down +) and pitch (bow down +) [rad].
    heave_rate, roll_rate, pitch_rate : float
        Time derivatives [m/s], [rad/s], [rad/s].
    heave_accel, roll_accel, pitch_accel : float
        Second time derivatives [m/s^2], [rad/s^2], [rad/s^2]; NaN where the MRU does not
        give them ("not provided", which is valid).
    """

    t_s: float
    heave_m: float
    roll_rad: float
    pitch_rad: float
    heave_rate: float
    roll_rate: float
    pitch_rate: float
    heave_accel: float = math.nan
    roll_accel: float = math.nan
    pitch_accel: float = math.nan


@dataclass(frozen=True, slots=True)
class PinSample:
    """One load-pin sample (``LoadPin.msg``).

    Attributes
    ----------
    t_s : float
        Stamp of the sample [s].
    crane : str
        Crane name, e.g. ``"ps"``.
    sensor_id : int
        Sensor number on that crane (1 or 2).
    pin_force_N : float
        Raw force on the pin before any correction factor [N]
        (wire force = 0.5 pin_force / cos(beta), thesis eq. 3.1).
    """

    t_s: float
    crane: str
    sensor_id: int
    pin_force_N: float


@dataclass(frozen=True, slots=True)
class CraneStateSample:
    """One crane-state sample from the crane PLC (``CraneState.msg``).

    Attributes
    ----------
    t_s : float
        Stamp of the sample [s].
    crane : str
        Crane name.
    boom_angle_rad : float
        Boom angle above the horizontal [rad].
    slew_angle_rad : float
        Slew angle of the crane house, counter-clockwise from the vessel x axis [rad].
    hoist_length_m : float
        Boom tip (main fall axle) to main block [m].
    winch_payout_m : tuple of float, shape (n_winches,)
        Payout of each hoist winch since the reference, + paying out [m] (LF, RF, LR, RR).
    winch_speed_m_s : tuple of float, shape (n_winches,)
        Speed of each hoist winch, + paying out [m/s] (same order).
    """

    t_s: float
    crane: str
    boom_angle_rad: float
    slew_angle_rad: float
    hoist_length_m: float
    winch_payout_m: tuple[float, ...] = ()
    winch_speed_m_s: tuple[float, ...] = ()


@dataclass(frozen=True, slots=True, order=True)
class Source:
    """One input stream whose stamps and age are tracked.

    Attributes
    ----------
    kind : {"mru", "state", "pin"}
        The message type.
    crane : str or None
        Crane name (None for the MRU, which all cranes share).
    sensor_id : int or None
        Pin number for ``kind == "pin"``, else None.

    ``str(source)`` is ``"mru"``, ``"ps/state"`` or ``"ps/pin1"``.
    """

    kind: Literal["mru", "state", "pin"]
    crane: str | None = None
    sensor_id: int | None = None

    def __str__(self) -> str:
        if self.kind == "mru":
            return "mru"
        if self.kind == "pin":
            return f"{self.crane}/pin{self.sensor_id}"
        return f"{self.crane}/{self.kind}"


@dataclass(frozen=True, slots=True)
class InputIssue:
    """One reason an input sample is invalid (becomes an INPUT_INVALID alarm).

    Attributes
    ----------
    t_s : float
        Stamp of the offending sample [s] (NaN when the stamp itself is not finite).
    source : Source
        Stream the sample came on.
    crane : str or None
        Configured crane the issue concerns; None when it concerns every crane (MRU, or a
        sample naming an unknown crane).
    field : str
        Offending field, e.g. ``"pin_force_N"``, ``"t_s"``, ``"crane"``.
    message : str
        Human sentence with the number and unit.
    value : float
        Offending value in the field's SI unit (for a stamp going backwards: the step back [s];
        NaN where there is no number, e.g. an unknown crane name).
    limit : float
        Limit it broke, same unit (NaN where there is none).
    """

    t_s: float
    source: Source
    crane: str | None
    field: str
    message: str
    value: float = math.nan
    limit: float = math.nan


@dataclass(frozen=True, slots=True)
class AlarmEvent:
    """An alarm raise or clear (``HookLoadAlarm.msg``).

    Attributes
    ----------
    t_s : float
        Time of the input that raised or cleared the alarm [s].
    crane : str
        Crane name.
    level : Level
        ``OK`` for a clear; WARN / ERROR / STALE for a raise.
    code : str
        One of :data:`ALARM_CODES`.
    message : str
        Human sentence with the number and its unit.
    value : float
        Value checked, in the code's SI unit (N for loads and tensions, - for DAF, s for ages).
    limit : float
        Limit it was checked against, same unit.
    """

    t_s: float
    crane: str
    level: Level
    code: str
    message: str
    value: float
    limit: float

    @property
    def raised(self) -> bool:
        """True for a raise (level not OK), False for a clear."""
        return self.level != Level.OK


@dataclass(frozen=True, slots=True)
class DiagnosticRecord:
    """One ``diagnostic_msgs/DiagnosticStatus`` as a plain record.

    Attributes
    ----------
    level : Level
        Status level.
    name : str
        Status name, e.g. ``"hoist_estimator/ps/alarms"``.
    message : str
        One-line summary.
    values : dict of str to str
        Key/value pairs (``KeyValue`` entries).
    """

    level: Level
    name: str
    message: str
    values: dict[str, str] = field(default_factory=dict)
