"""What a simulated (or recorded) lift holds: the sensor streams and the ground truth.

A :class:`Recording` is plain arrays in SI units with time in float seconds since the start of
the recording (``t0_ns`` gives the absolute epoch of t = 0 for bag stamps). It is the one
in-memory form that the simulator produces, the bag writer stores and the bag reader returns,
so the estimator, calibration and diagnosis never see ROS types.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

__all__ = ["MruStream", "PinStream", "CraneStateStream", "TruthStream", "Recording"]


@dataclass
class MruStream:
    """Vessel motion samples (``VesselMotion.msg``), arrays of shape (n,).

    Attributes
    ----------
    t_s : sample times [s]
    heave_m, roll_rad, pitch_rad : motions [m], [rad]
    heave_rate, roll_rate, pitch_rate : [m/s], [rad/s]
    heave_accel, roll_accel, pitch_accel : [m/s^2], [rad/s^2] (NaN where not measured)
    """

    t_s: np.ndarray
    heave_m: np.ndarray
    roll_rad: np.ndarray
    pitch_rad: np.ndarray
    heave_rate: np.ndarray
    roll_rate: np.ndarray
    pitch_rate: np.ndarray
    heave_accel: np.ndarray
    roll_accel: np.ndarray
    pitch_accel: np.ndarray

    FIELDS = ("heave_m", "roll_rad", "pitch_rad", "heave_rate", "roll_rate", "pitch_rate",
              "heave_accel", "roll_accel", "pitch_accel")

    @classmethod
    def still(cls, t_s: np.ndarray) -> MruStream:
        """A vessel at rest (all zeros, accelerations measured as 0)."""
        z = np.zeros_like(np.asarray(t_s, dtype=float))
        return cls(np.asarray(t_s, dtype=float), *(z.copy() for _ in cls.FIELDS))


@dataclass
class PinStream:
    """One load pin's samples (``LoadPin.msg``).

    Attributes
    ----------
    crane : str
    sensor_id : int
    t_s : ndarray, shape (n,), sample times [s]
    pin_force_N : ndarray, shape (n,), raw pin force [N]
    """

    crane: str
    sensor_id: int
    t_s: np.ndarray
    pin_force_N: np.ndarray


@dataclass
class CraneStateStream:
    """One crane's state samples (``CraneState.msg``).

    Attributes
    ----------
    crane : str
    t_s : ndarray, shape (n,) [s]
    boom_angle_rad, slew_angle_rad, hoist_length_m : ndarray, shape (n,)
    winch_payout_m, winch_speed_m_s : ndarray, shape (n, n_winches), + paying out
    """

    crane: str
    t_s: np.ndarray
    boom_angle_rad: np.ndarray
    slew_angle_rad: np.ndarray
    hoist_length_m: np.ndarray
    winch_payout_m: np.ndarray
    winch_speed_m_s: np.ndarray


@dataclass
class TruthStream:
    """Ground truth of one crane (``/truth/crane/<c>/hook_load`` as HookLoadEstimate).

    Attributes
    ----------
    crane : str
    t_s : ndarray, shape (n,) [s]
    hook_load_N : true hook load (static + dynamic) [N]
    static_load_N : true static load carried by this crane [N]
    pin_wire_force_N : ndarray, shape (n, n_sensors): noise-free wire force at each
        measuring sheave [N]
    winch_mode : ndarray of int, shape (n,): 0 idle, 1 hoisting, 2 lowering
    sheaves_stuck : ndarray of bool, shape (n,)
    """

    crane: str
    t_s: np.ndarray
    hook_load_N: np.ndarray
    static_load_N: np.ndarray
    pin_wire_force_N: np.ndarray
    winch_mode: np.ndarray
    sheaves_stuck: np.ndarray


@dataclass
class Recording:
    """Everything a lift bag holds, as arrays.

    Attributes
    ----------
    t0_ns : int
        Epoch [ns] of t = 0 (bag and header stamps are ``t0_ns + round(t_s * 1e9)``).
    mru : MruStream or None
    pins : list of PinStream
    states : list of CraneStateStream
    truth : list of TruthStream (empty for a real vessel's bag)
    meta : dict
        Free-form description (scenario, seed, effects); written nowhere a vessel would read.
    """

    t0_ns: int
    mru: MruStream | None = None
    pins: list[PinStream] = field(default_factory=list)
    states: list[CraneStateStream] = field(default_factory=list)
    truth: list[TruthStream] = field(default_factory=list)
    meta: dict = field(default_factory=dict)

    @property
    def cranes(self) -> list[str]:
        """Crane names, in the order they first appear."""
        names: list[str] = []
        for s in [*self.states, *self.pins, *self.truth]:
            if s.crane not in names:
                names.append(s.crane)
        return names

    def without_truth(self) -> Recording:
        """The same recording with the simulator's truth left out: what a vessel records, the
        only input the estimator, calibration and diagnosis are given."""
        return Recording(self.t0_ns, self.mru, self.pins, self.states, [], self.meta)

    def pin(self, crane: str, sensor_id: int) -> PinStream:
        """The stream of one pin (KeyError if absent)."""
        for p in self.pins:
            if p.crane == crane and p.sensor_id == sensor_id:
                return p
        raise KeyError(f"no pin {crane}/{sensor_id}")

    def state(self, crane: str) -> CraneStateStream:
        """The state stream of one crane (KeyError if absent)."""
        for s in self.states:
            if s.crane == crane:
                return s
        raise KeyError(f"no crane state for {crane}")

    def truth_of(self, crane: str) -> TruthStream:
        """The truth stream of one crane (KeyError if absent)."""
        for s in self.truth:
            if s.crane == crane:
                return s
        raise KeyError(f"no truth for {crane}")
