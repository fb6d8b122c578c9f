"""Hoist-wire segment: axial stiffness (linear or strain dependent) and damping (thesis 2.2-2.3).

A wire segment between two sheaves is a massless spring-dashpot (thesis eq. 2.1, 4.15-4.16):

    T = k e + c de/dt,   k = EA / L,   T >= 0 (a wire cannot push),

with ``e`` [m] the elongation and ``L`` [m] the unstretched length of the wire between the two
contact points.

Strain-dependent stiffness (effect ``nonlinear_wire_stiffness``, thesis eq. 2.5-2.6): the
polynomial ``EA(eps) = c1 + c2 eps + c3 eps^2`` [N] is a *secant* stiffness, ``T = EA(eps) eps``
(eq. 2.6 writes the force as EA(eps) times the strain).  For ``c3 < 0`` the parabola has its vertex
at ``eps_v = -c2 / (2 c3)``; above the vertex EA is held at ``EA(eps_v)`` (a rope does not soften
under more load).  The *tangent* ``dT/deps = c1 + 2 c2 eps + 3 c3 eps^2`` (below the vertex) equals
``EA(eps_v)`` at the vertex, so T(eps) is continuous with a continuous slope.  The time stepping
linearises T about the state at the start of each step with this tangent (one Newton step per
time step), so a static equilibrium satisfies the secant law eq. 2.6 exactly and small
oscillations about it see the tangent stiffness, which is what a mean-load stiffness (thesis 2.2)
stands for.  For ``eps <= 0`` the trial force is ``c1 eps`` (negative: the segment is slack).

Damping (thesis 2.3, 4.4): the logarithmic decrement ``delta`` gives the damping ratio
``zeta = 1 / sqrt(1 + (2 pi / delta)^2)`` (eq. 2.18).  How ``zeta`` becomes a dashpot per segment
is a reeving-level choice (see :mod:`hoist_estimator.physics.sheave_chain`).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit

__all__ = [
    "WireProperties",
    "damping_ratio_from_log_decrement",
    "ea_of_strain",
    "elastic_tension",
    "tangent_ea",
]


@dataclass(frozen=True)
class WireProperties:
    """Axial properties of the hoist wire (thesis Table 2.1, eq. 2.1, 2.5, 2.18).

    Attributes
    ----------
    ea_N : float
        Linear axial stiffness E*A_eff [N] (used when the strain-dependent stiffness is off).
    ea_poly_N : tuple of 3 float
        ``(c1, c2, c3)`` of ``EA(eps) = c1 + c2 eps + c3 eps^2`` [N] (eq. 2.5), used when the
        effect ``nonlinear_wire_stiffness`` is on.
    log_decrement : float
        Logarithmic decrement delta [-] of the block's heave mode on the reeving (thesis 4.4:
        0.1, i.e. zeta = 1.6 %).
    """

    ea_N: float = 2.0e8
    ea_poly_N: tuple[float, float, float] = (1.2e8, 3.2e10, -3.2e12)
    log_decrement: float = 0.1

    def __post_init__(self) -> None:
        if not self.ea_N > 0.0:
            raise ValueError(f"ea_N must be > 0, got {self.ea_N}")
        if len(self.ea_poly_N) != 3 or not self.ea_poly_N[0] > 0.0:
            raise ValueError(f"ea_poly_N must be (c1 > 0, c2, c3), got {self.ea_poly_N}")
        if not self.log_decrement >= 0.0:
            raise ValueError(f"log_decrement must be >= 0, got {self.log_decrement}")

    @property
    def damping_ratio(self) -> float:
        """Damping ratio zeta [-] from the logarithmic decrement (eq. 2.18)."""
        return damping_ratio_from_log_decrement(self.log_decrement)


def damping_ratio_from_log_decrement(delta: float) -> float:
    """Damping ratio from the logarithmic decrement (thesis eq. 2.18).

    Parameters
    ----------
    delta : float
        Logarithmic decrement [-] (ln of the ratio of successive peaks).

    Returns
    -------
    float
        ``zeta = 1 / sqrt(1 + (2 pi / delta)^2)`` [-]; 0 for delta = 0.
    """
    if delta <= 0.0:
        return 0.0
    return 1.0 / np.sqrt(1.0 + (2.0 * np.pi / delta) ** 2)


@njit(cache=True)
def _vertex_strain(c2: float, c3: float) -> float:
    """Strain [-] above which EA is held (vertex of the parabola); inf if there is none."""
    if c3 < 0.0:
        return -c2 / (2.0 * c3)
    return np.inf


@njit(cache=True)
def _tension_tangent(eps: float, nonlinear: bool, ea: float, c1: float, c2: float,
                     c3: float) -> tuple[float, float]:
    """Elastic trial tension [N] and tangent dT/deps [N] at strain ``eps`` (eq. 2.5-2.6).

    Readable form: T = EA(eps) * eps with EA(eps) = c1 + c2 eps + c3 eps^2 held above the vertex;
    linear: T = ea * eps.  For eps <= 0 the nonlinear trial force is c1 * eps.
    """
    if not nonlinear:
        return ea * eps, ea
    if eps <= 0.0:
        return c1 * eps, c1
    ev = _vertex_strain(c2, c3)
    if eps >= ev:
        ea_v = c1 + c2 * ev + c3 * ev * ev
        return ea_v * eps, ea_v
    ea_e = c1 + c2 * eps + c3 * eps * eps
    return ea_e * eps, c1 + 2.0 * c2 * eps + 3.0 * c3 * eps * eps


def ea_of_strain(eps: np.ndarray | float, ea_poly_N: tuple[float, float, float]) -> np.ndarray:
    """Secant stiffness EA(eps) [N] of eq. 2.5, held at its vertex value above the vertex strain.

    Parameters
    ----------
    eps : array_like
        Strain [-], any shape.
    ea_poly_N : (c1, c2, c3)
        Polynomial coefficients [N].

    Returns
    -------
    numpy.ndarray
        EA [N], same shape as ``eps``; ``c1`` for eps <= 0.
    """
    c1, c2, c3 = (float(c) for c in ea_poly_N)
    e = np.asarray(eps, dtype=float)
    ev = float(_vertex_strain(c2, c3))
    ec = np.clip(e, 0.0, ev)
    return c1 + c2 * ec + c3 * ec * ec


def elastic_tension(eps: np.ndarray | float, ea_N: float | None = None,
                    ea_poly_N: tuple[float, float, float] | None = None) -> np.ndarray:
    """Elastic wire force [N] at strain ``eps`` (eq. 2.1 linear, eq. 2.6 nonlinear), >= 0.

    Give exactly one of ``ea_N`` (linear, T = EA eps) and ``ea_poly_N`` (T = EA(eps) eps).
    """
    e = np.asarray(eps, dtype=float)
    if (ea_N is None) == (ea_poly_N is None):
        raise ValueError("give exactly one of ea_N and ea_poly_N")
    t = ea_N * e if ea_poly_N is None else ea_of_strain(e, ea_poly_N) * e
    return np.maximum(t, 0.0)


def tangent_ea(eps: np.ndarray | float, ea_poly_N: tuple[float, float, float]) -> np.ndarray:
    """Tangent stiffness dT/deps [N] of T = EA(eps) eps (eq. 2.6), EA held above the vertex."""
    c1, c2, c3 = (float(c) for c in ea_poly_N)
    e = np.asarray(eps, dtype=float)
    ev = float(_vertex_strain(c2, c3))
    ec = np.clip(e, 0.0, ev)
    below = c1 + 2.0 * c2 * ec + 3.0 * c3 * ec * ec
    at_v = c1 + c2 * ev + c3 * ev * ev if np.isfinite(ev) else np.inf
    return np.where(e >= ev, at_v, below)
