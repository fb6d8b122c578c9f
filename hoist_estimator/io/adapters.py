"""Standard ROS messages -> the package's own input samples (ROS-free, numpy only).

One adapter per input of a vessel's existing ROS 2 graph, chosen per input in a topic map
(:mod:`hoist_estimator.io.topic_map`). Each turns a standard message into the sample the
package's own message gives (:class:`~hoist_estimator.estimation.records.MruSample`,
``PinSample``, ``CraneStateSample``). The adapters read message *attributes* only
(``msg.orientation.x``, ``msg.header.stamp.sec``, ...), so the same code takes rclpy messages
(the node) and rosbags-decoded dataclasses (``replay``, ``calibrate``, ``diagnose``, ``batch``
through :func:`hoist_estimator.io.recording_bag.read_recording`).

Frames and signs (REP 103, REP 145)
-----------------------------------
The package's vessel frame is REP 103's body frame at the vessel's CoG: x forward, y to port,
z up (FLU). ``VesselMotion.roll`` is the right-handed rotation about x (starboard down
positive), ``pitch`` about y (bow down positive), ``heave`` the CoG's vertical displacement,
up positive.

- ``sensor_msgs/Imu`` (REP 145): ``orientation`` is the rotation of the IMU's body frame
  (FLU, mounted parallel to the vessel axes) relative to a level frame with z up (ENU or any
  other yaw: the yaw is not used). Roll and pitch are its intrinsic Z-Y-X (yaw, pitch, roll)
  Euler angles, as tf2's ``getRPY`` gives them; with these axes they are exactly the signs of
  ``VesselMotion``. ``angular_velocity`` is the body rate [rad/s] in the IMU frame; the roll
  and pitch rates are the Euler-angle rates from it (:func:`euler_rates`), which for small
  angles are ``angular_velocity.x`` and ``.y``. ``linear_acceleration`` is not used (it is the
  specific force at the MRU, not the heave acceleration of the CoG). An MRU that works in NED
  (x forward, y starboard, z down) must be published in FLU/ENU as REP 103 asks.
- A quaternion whose norm is within :data:`QUATERNION_NORM_TOLERANCE` of 1 is normalised; one
  further off (or not finite) is invalid input: the sample carries NaN roll and pitch, the
  estimator rejects it (INPUT_INVALID on ``mru``) and the adapter names the reason
  (:attr:`Adapter.issues`, in the node's ``/diagnostics``).
- Heave [m, up +]: ``geometry_msgs/PointStamped`` ``point.z``; ``nav_msgs/Odometry``
  ``pose.pose.position.z`` with ``twist.twist.linear.z`` [m/s] as the heave rate (publish the
  twist in a level frame); ``std_msgs/Float64`` ``data``. Where the message gives no rate
  (PointStamped, Float64) it is derived causally: the backward difference of the last two
  heave samples, ``(z_k - z_{k-1}) / (t_k - t_{k-1})`` (it lags half a sample period; the first
  heave sample gives no MRU sample). The accelerations are NaN ("not provided"): the Imu has
  no angular acceleration, and the estimator's model then differences the rates itself, as
  for a ``VesselMotion`` MRU without accelerations.
- The MRU sample is made at the Imu's stamp with the newest heave stamped at most
  ``sync_tolerance_s`` after it; an Imu message waits until a heave stamped no more than
  ``sync_tolerance_s`` before it has arrived, or the next Imu message (:class:`MruCombiner`),
  so the pairing does not depend on which of the two topics arrives first.
- Load pins [N]: ``geometry_msgs/WrenchStamped`` one component of ``wrench.force`` (``x``,
  ``y``, ``z``, ``-x``, ``-y``, ``-z``: the load cell's measuring axis, signed so that the
  load reads positive; or ``norm``, the magnitude of the force vector);
  ``std_msgs/Float64`` ``data``; ``std_msgs/Float64MultiArray`` ``data[index]``; each times
  ``scale`` [N per unit of the message, default 1]. The value is the pin's raw force, as
  ``LoadPin.pin_force``. NaN or an index beyond the array gives a NaN force, rejected as
  INPUT_INVALID.
- Winches: ``sensor_msgs/JointState``; per winch (in the crane's winch order, LF, RF, LR, RR)
  a joint name: ``position`` x ``scale`` = payout [m, + paying out], ``velocity`` x ``scale`` =
  winch speed [m/s, + paying out] (``scale`` [m per joint unit], 1 for a prismatic joint in
  metres, the drum's effective radius for a revolute joint in radians). Boom angle [rad above
  the horizontal], slew angle [rad, counter-clockwise from x] and hoist length [m] are each
  another joint's position or a fixed number. A joint missing from the message (or an empty
  ``velocity``) gives NaN there: INPUT_INVALID on ``<crane>/state``, the adapter names the
  joint.

Stamps: ``header.stamp`` [ns since the epoch]. A message without a header (Float64,
Float64MultiArray) or with a zero stamp gets the receive time (the node's clock; in a bag the
log time) and is counted in :attr:`Adapter.receive_stamped` (the node's ``/diagnostics`` WARN
``hoist_estimator/adapter/<topic>``).
"""
from __future__ import annotations

import dataclasses
import math
from collections import deque
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from hoist_estimator.estimation.records import CraneStateSample, MruSample, PinSample

__all__ = [
    "QUATERNION_NORM_TOLERANCE",
    "SYNC_TOLERANCE_S",
    "FORCE_COMPONENTS",
    "Adapted",
    "Adapter",
    "roll_pitch_from_quaternion",
    "euler_rates",
    "quaternion_from_roll_pitch",
    "body_rates",
    "stamp_ns",
    "MruCombiner",
    "ImuAdapter",
    "HeaveAdapter",
    "PinAdapter",
    "JointStateAdapter",
]

#: |q| within 1 +- this is normalised; further off the orientation is invalid input [-].
QUATERNION_NORM_TOLERANCE = 0.01
#: Largest stamp difference of an Imu and a heave message that belong together [s].
SYNC_TOLERANCE_S = 0.005
#: ``force`` choices of a WrenchStamped load cell.
FORCE_COMPONENTS = ("x", "y", "z", "-x", "-y", "-z", "norm")

_NAN = math.nan


@dataclass(frozen=True, slots=True)
class Adapted:
    """One sample made by an adapter.

    Attributes
    ----------
    t_ns : int
        Its stamp [ns since the epoch]: the header stamp, or the receive time.
    sample : MruSample, PinSample or CraneStateSample
        The sample with ``t_s = 0.0``; :meth:`at` gives it with the caller's float seconds.
    receive_time : bool
        The stamp is the receive time (the message had no header stamp).
    """

    t_ns: int
    sample: MruSample | PinSample | CraneStateSample
    receive_time: bool = False

    def at(self, t_s: float) -> MruSample | PinSample | CraneStateSample:
        """The sample stamped ``t_s`` [s] (float seconds since the caller's epoch)."""
        return dataclasses.replace(self.sample, t_s=float(t_s))


def stamp_ns(msg, receive_ns: int) -> tuple[int, bool]:
    """``(stamp [ns], receive_time)``: the header stamp, or ``receive_ns`` (and True) for a
    message without a header or with a zero stamp."""
    header = getattr(msg, "header", None)
    if header is None:
        return int(receive_ns), True
    ns = int(header.stamp.sec) * 1_000_000_000 + int(header.stamp.nanosec)
    if ns == 0:
        return int(receive_ns), True
    return ns, False


# --------------------------------------------------------------------------------------------
# attitude


def roll_pitch_from_quaternion(x: float, y: float, z: float, w: float,
                               tolerance: float = QUATERNION_NORM_TOLERANCE
                               ) -> tuple[float, float, str | None]:
    """Roll and pitch [rad] of a body-to-level quaternion (REP 103 axes, Z-Y-X Euler angles).

    ``roll = atan2(2 (w x + y z), 1 - 2 (x^2 + y^2))``,
    ``pitch = asin(2 (w y - z x))`` of the normalised quaternion; roll is positive starboard
    down, pitch positive bow down (``VesselMotion``).

    Returns
    -------
    roll, pitch : float
        [rad]; NaN when the quaternion is invalid.
    problem : str or None
        Why it is invalid: not finite, or ``|q|`` more than ``tolerance`` from 1.
    """
    q = np.array([x, y, z, w], dtype=float)
    if not np.all(np.isfinite(q)):
        return _NAN, _NAN, f"orientation quaternion is not finite ({x!r}, {y!r}, {z!r}, {w!r})"
    norm = float(np.sqrt(q @ q))
    if abs(norm - 1.0) > tolerance:
        return _NAN, _NAN, (f"orientation quaternion norm {norm:.6g} is more than "
                            f"{tolerance:g} from 1")
    if norm != 1.0:
        q = q / norm
    x, y, z, w = (float(v) for v in q)
    roll = math.atan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y))
    pitch = math.asin(max(-1.0, min(1.0, 2.0 * (w * y - z * x))))
    return roll, pitch, None


def euler_rates(roll: float, pitch: float, wx: float, wy: float, wz: float
                ) -> tuple[float, float]:
    """Roll and pitch rates [rad/s] from the body rates ``(wx, wy, wz)`` [rad/s] (Z-Y-X):
    ``d roll/dt = wx + tan(pitch) (sin(roll) wy + cos(roll) wz)``,
    ``d pitch/dt = cos(roll) wy - sin(roll) wz``."""
    sr, cr = math.sin(roll), math.cos(roll)
    return (wx + math.tan(pitch) * (sr * wy + cr * wz), cr * wy - sr * wz)


def quaternion_from_roll_pitch(roll: float, pitch: float, yaw: float = 0.0
                               ) -> tuple[float, float, float, float]:
    """``(x, y, z, w)`` of the Z-Y-X rotation (yaw, then pitch, then roll) [rad]; the inverse
    of :func:`roll_pitch_from_quaternion` (for writers of test bags)."""
    cr, sr = math.cos(roll / 2), math.sin(roll / 2)
    cp, sp = math.cos(pitch / 2), math.sin(pitch / 2)
    cy, sy = math.cos(yaw / 2), math.sin(yaw / 2)
    return (sr * cp * cy - cr * sp * sy, cr * sp * cy + sr * cp * sy,
            cr * cp * sy - sr * sp * cy, cr * cp * cy + sr * sp * sy)


def body_rates(roll: float, pitch: float, roll_rate: float, pitch_rate: float,
               yaw_rate: float = 0.0) -> tuple[float, float, float]:
    """Body rates ``(wx, wy, wz)`` [rad/s] from Euler angles and rates; the inverse of
    :func:`euler_rates`."""
    sr, cr = math.sin(roll), math.cos(roll)
    sp, cp = math.sin(pitch), math.cos(pitch)
    return (roll_rate - sp * yaw_rate, cr * pitch_rate + sr * cp * yaw_rate,
            -sr * pitch_rate + cr * cp * yaw_rate)


# --------------------------------------------------------------------------------------------
# adapters


class Adapter:
    """One input topic: ``convert(msg, receive_ns)`` -> list of :class:`Adapted`.

    Attributes
    ----------
    topic : str
    msgtype : str
        ``pkg/msg/Name`` of the messages it takes.
    messages : int
        Messages converted.
    receive_stamped : int
        Messages without a header stamp (stamped with the receive time).
    issues : int
        Problems the adapter found (the sample carries NaN there): one per message, or per
        pin of a Float64MultiArray.
    last_issue : str
        The newest problem, in words.
    """

    msgtype = ""

    def __init__(self, topic: str) -> None:
        self.topic = topic
        self.messages = 0
        self.receive_stamped = 0
        self.issues = 0
        self.last_issue = ""

    def convert(self, msg, receive_ns: int) -> list[Adapted]:
        """The samples this message makes (none, one, or several)."""
        self.messages += 1
        t_ns, by_receive = stamp_ns(msg, receive_ns)
        self.receive_stamped += by_receive
        try:
            return self._convert(msg, t_ns, by_receive)
        except (AttributeError, TypeError, ValueError, IndexError) as err:
            self._issue(f"unreadable {self.msgtype}: {type(err).__name__}: {err}")
            return []

    @property
    def dropped(self) -> int:
        """Messages that made no sample and never will (an Imu message without a heave)."""
        return 0

    def _issue(self, text: str) -> None:
        self.issues += 1
        self.last_issue = text

    def _convert(self, msg, t_ns: int, by_receive: bool) -> list[Adapted]:  # pragma: no cover
        raise NotImplementedError


class MruCombiner:
    """Pairs attitude (Imu) and heave samples into MRU samples at the attitude's stamps.

    An attitude sample at ``t`` is emitted once a heave stamped ``>= t - tol`` has arrived (or
    a newer attitude sample did), with the newest heave stamped ``<= t + tol``; before any such
    heave it is dropped (counted in ``waiting``). ``tol`` = ``sync_tolerance_s`` [s].
    """

    def __init__(self, sync_tolerance_s: float = SYNC_TOLERANCE_S) -> None:
        self.tol_ns = int(round(sync_tolerance_s * 1e9))
        self._attitude: deque = deque()
        self._heave: deque = deque(maxlen=64)   # (t_ns, z, rate)
        self.waiting = 0

    def add_attitude(self, t_ns: int, roll: float, pitch: float, roll_rate: float,
                     pitch_rate: float, by_receive: bool) -> list[Adapted]:
        self._attitude.append((t_ns, roll, pitch, roll_rate, pitch_rate, by_receive))
        return self._drain()

    def add_heave(self, t_ns: int, z: float, rate: float) -> list[Adapted]:
        if self._heave and t_ns < self._heave[-1][0]:
            return self._drain()   # a heave older than one held: not used
        self._heave.append((t_ns, z, rate))
        return self._drain()

    def _drain(self) -> list[Adapted]:
        out = []
        while self._attitude:
            t, roll, pitch, rr, pr, by_receive = self._attitude[0]
            caught_up = bool(self._heave) and self._heave[-1][0] >= t - self.tol_ns
            if not caught_up and len(self._attitude) < 2:
                break
            self._attitude.popleft()
            heave = None
            for h in reversed(self._heave):
                if h[0] <= t + self.tol_ns:
                    heave = h
                    break
            if heave is None:
                self.waiting += 1
                continue
            out.append(Adapted(t, MruSample(0.0, heave[1], roll, pitch, heave[2], rr, pr,
                                            _NAN, _NAN, _NAN), by_receive))
        return out


class ImuAdapter(Adapter):
    """``sensor_msgs/Imu`` -> the MRU's roll, pitch and their rates (see the module text)."""

    msgtype = "sensor_msgs/msg/Imu"

    def __init__(self, topic: str, combiner: MruCombiner,
                 quaternion_tolerance: float = QUATERNION_NORM_TOLERANCE) -> None:
        super().__init__(topic)
        self.combiner = combiner
        self.tolerance = float(quaternion_tolerance)

    @property
    def dropped(self) -> int:
        """Imu messages dropped because no heave had arrived for them."""
        return self.combiner.waiting

    def _convert(self, msg, t_ns, by_receive):
        o, w = msg.orientation, msg.angular_velocity
        roll, pitch, problem = roll_pitch_from_quaternion(
            float(o.x), float(o.y), float(o.z), float(o.w), self.tolerance)
        if problem is not None:
            self._issue(problem)
            rr = pr = _NAN
        else:
            rr, pr = euler_rates(roll, pitch, float(w.x), float(w.y), float(w.z))
        return self.combiner.add_attitude(t_ns, roll, pitch, rr, pr, by_receive)


#: Heave message kinds: name -> (msgtype, whether it carries the rate).
HEAVE_TYPES = {"point_stamped": ("geometry_msgs/msg/PointStamped", False),
               "odometry": ("nav_msgs/msg/Odometry", True),
               "float64": ("std_msgs/msg/Float64", False)}


class HeaveAdapter(Adapter):
    """Heave [m, up +] from PointStamped ``point.z``, Odometry ``pose.pose.position.z`` (rate
    ``twist.twist.linear.z``) or Float64 ``data``; the rate derived where not given."""

    def __init__(self, topic: str, kind: str, combiner: MruCombiner) -> None:
        super().__init__(topic)
        self.kind = kind
        self.msgtype, self._has_rate = HEAVE_TYPES[kind]
        self.combiner = combiner
        self._last: tuple[int, float] | None = None

    def _convert(self, msg, t_ns, by_receive):
        if self.kind == "point_stamped":
            z, rate = float(msg.point.z), _NAN
        elif self.kind == "odometry":
            z, rate = float(msg.pose.pose.position.z), float(msg.twist.twist.linear.z)
        else:
            z, rate = float(msg.data), _NAN
        if not self._has_rate:
            last, self._last = self._last, (t_ns, z)
            if last is None:
                return []   # the derived rate needs two samples
            dt = (t_ns - last[0]) / 1e9
            rate = (z - last[1]) / dt if dt > 0 else _NAN
            if not math.isfinite(rate):
                self._issue(f"heave rate not derivable (stamp step {dt:g} s, heave {z!r} m)")
        if not math.isfinite(z):
            self._issue(f"heave is not finite ({z!r})")
        return self.combiner.add_heave(t_ns, z, rate)


#: Pin message kinds: name -> msgtype.
PIN_TYPES = {"wrench": "geometry_msgs/msg/WrenchStamped", "float64": "std_msgs/msg/Float64",
             "float64_multi_array": "std_msgs/msg/Float64MultiArray"}


class PinAdapter(Adapter):
    """One load pin's raw force [N] from WrenchStamped (``force`` component), Float64 or
    Float64MultiArray (``data[index]``), times ``scale`` [N per unit].

    Several pins may share one Float64MultiArray topic: ``pins`` lists ``(sensor_id, index)``.
    """

    def __init__(self, topic: str, kind: str, crane: str,
                 pins: Sequence[tuple[int, int]], force: str = "z", scale: float = 1.0) -> None:
        super().__init__(topic)
        self.kind = kind
        self.msgtype = PIN_TYPES[kind]
        self.crane = crane
        self.pins = tuple((int(s), int(i)) for s, i in pins)
        if force not in FORCE_COMPONENTS:
            raise ValueError(f"force must be one of {', '.join(FORCE_COMPONENTS)}, got {force!r}")
        self.force = force
        self.scale = float(scale)

    def _value(self, msg, index: int) -> float:
        if self.kind == "wrench":
            f = msg.wrench.force
            if self.force == "norm":
                return math.sqrt(float(f.x) ** 2 + float(f.y) ** 2 + float(f.z) ** 2)
            v = float(getattr(f, self.force[-1]))
            return -v if self.force.startswith("-") else v
        if self.kind == "float64":
            return float(msg.data)
        data = msg.data
        if not 0 <= index < len(data):
            self._issue(f"Float64MultiArray has {len(data)} values, no index {index}")
            return _NAN
        return float(data[index])

    def _convert(self, msg, t_ns, by_receive):
        out = []
        for sensor_id, index in self.pins:
            issues = self.issues
            force = self._value(msg, index) * self.scale
            if not math.isfinite(force) and self.issues == issues:
                self._issue(f"{self.crane}/pin{sensor_id}: force is not finite ({force!r})")
            out.append(Adapted(t_ns, PinSample(0.0, self.crane, sensor_id, force), by_receive))
        return out


class JointStateAdapter(Adapter):
    """A crane's winches (and boom, slew, hoist length) from ``sensor_msgs/JointState``.

    Parameters
    ----------
    winches : sequence of str
        Joint name per winch, in the crane's winch order (LF, RF, LR, RR).
    boom_angle, slew_angle, hoist_length : str or float
        A joint name (its position) or a fixed value [rad], [rad], [m].
    scale : float
        Payout per unit of joint position [m per unit] (and speed per unit of velocity).
    """

    msgtype = "sensor_msgs/msg/JointState"

    def __init__(self, topic: str, crane: str, winches: Sequence[str],
                 boom_angle: str | float, slew_angle: str | float, hoist_length: str | float,
                 scale: float = 1.0) -> None:
        super().__init__(topic)
        self.crane = crane
        self.winches = tuple(winches)
        self.boom_angle, self.slew_angle, self.hoist_length = boom_angle, slew_angle, hoist_length
        self.scale = float(scale)

    def _convert(self, msg, t_ns, by_receive):
        names = list(msg.name)
        index = {n: i for i, n in enumerate(names)}
        pos, vel = list(msg.position), list(msg.velocity)
        missing = []

        def read(joint, values, what):
            i = index.get(joint)
            if i is None or i >= len(values):
                missing.append(f"{joint} ({what})")
                return _NAN
            return float(values[i])

        def fixed_or_joint(spec):
            return read(spec, pos, "position") if isinstance(spec, str) else float(spec)

        payout = tuple(read(j, pos, "position") * self.scale for j in self.winches)
        speed = tuple(read(j, vel, "velocity") * self.scale for j in self.winches)
        sample = CraneStateSample(0.0, self.crane, fixed_or_joint(self.boom_angle),
                                  fixed_or_joint(self.slew_angle),
                                  fixed_or_joint(self.hoist_length), payout, speed)
        if missing:
            self._issue(f"{self.crane}/state: JointState lacks {', '.join(missing)} "
                        f"(names: {', '.join(names) or 'none'})")
        return [Adapted(t_ns, sample, by_receive)]
