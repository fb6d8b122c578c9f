"""Winch schedules: crane operations as payout histories.

An operation moves all winches of one crane together at a constant speed (thesis 4.6: 1.0 m
in 10 s), the way the crane operator hoists or lowers during the free-hanging phase.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hoist_estimator.errors import InputError

__all__ = ["WinchOperation", "payout_history", "alternating_operations", "winch_mode"]


@dataclass(frozen=True)
class WinchOperation:
    """One hoist or lower.

    Attributes
    ----------
    t_start_s : float
        Start [s].
    payout_m : float
        Wire paid out by each winch [m]: negative hoists (pays in), positive lowers.
    speed_m_s : float
        Winch speed magnitude [m/s] (> 0).
    ramp_s : float
        Duration of the cosine speed ramps at start and stop [s] (thesis 4.6 scenario: 1 s;
        0 gives speed steps, which make the block's heave mode ring).
    """

    t_start_s: float
    payout_m: float
    speed_m_s: float = 0.1
    ramp_s: float = 1.0

    @property
    def duration_s(self) -> float:
        """Duration of the movement [s] (the ramps add ``ramp_s`` in all)."""
        return abs(self.payout_m) / self.speed_m_s + min(self.ramp_s,
                                                          abs(self.payout_m) / self.speed_m_s)

    @property
    def t_end_s(self) -> float:
        """End of the movement [s]."""
        return self.t_start_s + self.duration_s


def payout_history(t_s: np.ndarray, operations: list[WinchOperation], n_winches: int,
                   ) -> tuple[np.ndarray, np.ndarray]:
    """Payout and speed of every winch over time.

    Parameters
    ----------
    t_s : ndarray, shape (n,) [s]
    operations : list of WinchOperation (must not overlap)
    n_winches : int

    Returns
    -------
    (payout_m, speed_m_s) : ndarrays of shape (n, n_winches), + paying out
    """
    t = np.asarray(t_s, dtype=float)
    ops = sorted(operations, key=lambda o: o.t_start_s)
    for a, b in zip(ops, ops[1:]):
        if b.t_start_s < a.t_end_s:
            raise InputError(f"operations overlap: {a.t_start_s:g} s and {b.t_start_s:g} s")
    from hoist_estimator.physics.sheave_chain import payout_ramp_m

    p = np.zeros_like(t)
    for op in ops:
        if not op.speed_m_s > 0:
            raise InputError(f"winch speed must be > 0, got {op.speed_m_s}")
        ramp = min(op.ramp_s, abs(op.payout_m) / op.speed_m_s)
        p += payout_ramp_m(t, op.t_start_s, op.payout_m, op.speed_m_s, ramp)
    v = np.gradient(p, t) if t.size > 1 else np.zeros_like(t)
    return (np.repeat(p[:, None], n_winches, axis=1), np.repeat(v[:, None], n_winches, axis=1))


def alternating_operations(t_first_s: float, interval_s: float, duration_s: float, *,
                           payout_m: float = 1.0, speed_m_s: float = 0.1,
                           first: str = "hoist") -> list[WinchOperation]:
    """Hoists and lowers taking turns every ``interval_s`` until ``duration_s``.

    The sequence is hoist, lower, lower, hoist (repeated) when ``first`` is "hoist", so the
    block returns to its start height every four operations and both kinds follow both
    kinds (the thesis's steps come from such mixed sequences, Table 3.2).
    """
    pattern = [-1, 1, 1, -1] if first == "hoist" else [1, -1, -1, 1]
    ops = []
    t = t_first_s
    k = 0
    while t + payout_m / speed_m_s < duration_s:
        ops.append(WinchOperation(t, pattern[k % 4] * payout_m, speed_m_s))
        t += interval_s
        k += 1
    return ops


def winch_mode(speed_m_s: np.ndarray, threshold_m_s: float = 0.01) -> np.ndarray:
    """Winch mode per sample: 0 idle, 1 hoisting (paying in), 2 lowering (HookLoadEstimate).

    Parameters
    ----------
    speed_m_s : ndarray, shape (n, n_winches) or (n,), + paying out
    """
    v = np.asarray(speed_m_s, dtype=float)
    mean = v.mean(axis=1) if v.ndim == 2 else v
    return np.where(mean < -threshold_m_s, 1, np.where(mean > threshold_m_s, 2, 0)).astype(
        np.uint8)
