"""Quasi-static references of the reeving: equivalent stiffness, deflection, friction series.

Equivalent stiffness (thesis 4.5, derived here)
-----------------------------------------------
Frictionless sheaves let the wire redistribute, so in static equilibrium every segment of the
reeving carries the same tension ``T = F / n`` (n falls carrying the block force F).  If the
block goes down by ``dz`` with the drums fixed, each fall gets ``dz`` longer, i.e. the path
between the drums gets ``n dz`` longer, and that must be the total elastic stretch of all the
wire in the reeving:

    n dz = sum_j T L_j / EA = F sum_j L_j / (n EA)    =>    k_eq = F / dz = n^2 EA / sum_j L_j,

the sum running over *all* segments of all circuits (falls, serial parts, measuring segments).
With ``sum_j L_j = n L_hoist + c`` (c: all wire outside the falls),

    k_eq = n^2 EA / (n L_hoist + c) = n EA / (L_hoist + c / n).

The falls alone give ``n EA / L_hoist`` (eq. 4.20's ``k_hoist``); the serial wire counts with the
weight 1/n because it carries only ``F/n`` but its stretch is shared by the n falls.

Thesis eq. 4.20 as printed adds ``(2 F / n) / k_1-4`` for the serial parts, which over-counts
them by a factor n (the correct term is ``(2 F / n^2) / k_1-4``), and eq. 4.21,
``k_eq = EA n / (L_hoist n + c)``, is not what eq. 4.20 gives either (that would be
``n EA / (L_hoist + c)``) and is n times smaller than the result above (it is about one fall's
stiffness).  Eq. 4.22 gives ``c = 358.4 + 4 L2(alpha)`` [m], i.e. all the wire outside the falls
with the boom segment L2 of eq. 4.17 counted four times; that c is right and is what
:func:`equivalent_stiffness_N_per_m` uses (from the actual segment lengths).

Friction series (thesis 4.7)
----------------------------
A slipping sheave passes the tension on with the efficiency ``eta = (1 - mu r/R) / (1 + mu r/R)``
(:func:`hoist_estimator.physics.friction.sheave_efficiency`), so while hoisting the fall
tensions of one winch rise from the far end towards the winch as ``T_k = T_1 eta^-(k-1)``
(lowering: ``T_1 eta^(k-1)``), with the falls of all winches summing to the block force.
"""
from __future__ import annotations

import numpy as np

from .reeving import ReevingTopology

__all__ = [
    "equivalent_stiffness_N_per_m",
    "equivalent_stiffness_from_lengths_N_per_m",
    "thesis_eq_4_21_N_per_m",
    "thesis_eq_4_22_c_m",
    "static_deflection_m",
    "heave_period_s",
    "geometric_fall_tensions_N",
    "far_end_fall_ratio",
]


def equivalent_stiffness_N_per_m(topology: ReevingTopology, ea_N: float) -> float:
    """Frictionless static stiffness of the block on the reeving, ``n^2 EA / sum L`` [N/m].

    Parameters
    ----------
    topology : ReevingTopology
        Uses the unstretched wire lengths of all segments and the number of falls.
    ea_N : float
        Axial stiffness EA [N] (linear wire).
    """
    n = float(np.sum(topology.segment_is_fall))
    if n <= 0.0:
        raise ValueError("the topology has no falls")
    return n * n * ea_N / float(np.sum(topology.segment_wire_m))


def equivalent_stiffness_from_lengths_N_per_m(n_falls: int, hoist_length_m: float,
                                              other_wire_m: float, ea_N: float) -> float:
    """``k_eq = n^2 EA / (n L_hoist + c)`` [N/m], c [m] = all wire outside the falls."""
    n = float(n_falls)
    return n * n * ea_N / (n * hoist_length_m + other_wire_m)


def thesis_eq_4_22_c_m(boom_angle_rad: float) -> float:
    """Thesis eq. 4.22: ``c = 358.4 + 4 sqrt(440 + 911 cos a + 1780 cos^2 a - 1519 sin a +
    1780 sin^2 a)`` [m] (= 358.4 + 4 L2 of eq. 4.17 to rounding)."""
    ca, sa = np.cos(boom_angle_rad), np.sin(boom_angle_rad)
    return float(358.4 + 4.0 * np.sqrt(440.0 + 911.0 * ca + 1780.0 * ca * ca - 1519.0 * sa
                                       + 1780.0 * sa * sa))


def thesis_eq_4_21_N_per_m(n_falls: int, hoist_length_m: float, boom_angle_rad: float,
                           ea_N: float) -> float:
    """Thesis eq. 4.21 *as printed*: ``EA n / (L_hoist n + c)`` [N/m] (n times too small; see
    the module docstring).  Kept only to document the discrepancy."""
    c = thesis_eq_4_22_c_m(boom_angle_rad)
    return ea_N * n_falls / (hoist_length_m * n_falls + c)


def static_deflection_m(force_N: float, k_eq_N_per_m: float) -> float:
    """Quasi-static block deflection ``F / k_eq`` [m] under the block force F [N]."""
    return force_N / k_eq_N_per_m


def heave_period_s(mass_kg: float, k_eq_N_per_m: float) -> float:
    """Undamped heave period ``2 pi sqrt(m / k_eq)`` [s] of the suspended mass."""
    return float(2.0 * np.pi * np.sqrt(mass_kg / k_eq_N_per_m))


def geometric_fall_tensions_N(total_force_N: float, falls_per_winch: int, n_winches: int,
                              eta: float, hoisting: bool = True) -> np.ndarray:
    """Quasi-static fall tensions over slipping sheaves (thesis 4.7), shape (n_winches, falls).

    Every winch's falls, ordered from the far end towards the winch, follow
    ``T_k = T_1 eta^-(k-1)`` while hoisting (``T_1 eta^(k-1)`` while lowering); all falls sum to
    ``total_force_N``.

    Parameters
    ----------
    total_force_N : float
        Block force carried by all falls [N].
    falls_per_winch, n_winches : int
    eta : float
        Sheave efficiency (0, 1].
    hoisting : bool
    """
    k = np.arange(falls_per_winch, dtype=float)
    shape = eta ** (-k) if hoisting else eta ** k
    t1 = total_force_N / (n_winches * float(np.sum(shape)))
    return np.tile(t1 * shape, (n_winches, 1))


def far_end_fall_ratio(eta: float, falls_per_winch: int, hoisting: bool = True) -> float:
    """Far-end fall tension over the mean fall tension for the geometric series [-].

    ``n / sum_k eta^-k`` (hoisting) or ``n / sum_k eta^k`` (lowering), k = 0..n-1.  For a
    measuring sheave at the far end this is the quasi-static reading relative to the true load,
    apart from what the stuck sheaves next to it hold.
    """
    k = np.arange(falls_per_winch, dtype=float)
    shape = eta ** (-k) if hoisting else eta ** k
    return float(falls_per_winch / np.sum(shape))
