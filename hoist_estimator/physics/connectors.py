"""Spring-dashpot connectors between a point on body a and a point on body b (thesis 5.2.2).

A connector is an in-line spring and dashpot (a hoist wire, a sling or grommet, thesis App. A)
from point P_a of body a to point P_b of body b, with unit vector ``e = (P_b - P_a) / L0`` at
the reference (static equilibrium) and static tension T0 [N] (> 0 pulls the points together).

Linearised (for K*, B* in the free-body coordinates of the two bodies, 6 + 6)::

    d        = u_Pb - u_Pa = D [x_a; x_b],     D = [-G_a, G_b],  G = [I, -[r x]]  (eq. 5.7)
    f_b      = -(k e e' + T0/L0 (I - e e')) d - (c e e' + c_lat (I - e e')) d'   (force on b)
    K_conn   = D' (k e e' + T0/L0 (I - e e')) D + H_a + H_b
    B_conn   = D' (c e e' + c_lat (I - e e')) D

``k e e'`` is the axial (elastic) stiffness, ``T0/L0 (I - e e')`` the geometric stiffness of the
static tension (the pendulum restoring of a hanging mass), and ``H`` the moment-arm term of the
static force ``f0`` acting at the offset ``r`` from the body's CoG when the body rotates: the
Hessian of ``-f0 . R(theta) r`` in the rotation vector, ``H = (f0 . r) I - (f0 r' + r f0') / 2``
(rotation-rotation block; symmetric; e.g. ``W h`` of a body hung at height h above its CoG).
At equilibrium these are the exact second-order terms of the potential energy (tested against a
numerical Hessian of the exact energy in ``tests/physics/test_multibody.py``).

Nonlinear (post-processing, eq. 5.9-5.12): the attachment points are moved with the bodies'
motions (exactly, with the rotation matrix, or with T_motion as in the thesis), then::

    L  = |P_b - P_a|  (5.9),   L0 = |P_b0 - P_a0|  (5.10),   dL = L - L0  (5.11)
    F  = T0 + k dL + c d(dL)/dt  (5.12, plus the static tension), clipped at 0 if tension-only
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hoist_estimator.physics.rigid_body import exact_point_position, point_motion, skew

__all__ = [
    "Connector",
    "point_force_hessian",
    "relative_motion_matrix",
    "elongation_row",
    "connector_stiffness",
    "connector_damping",
    "nonlinear_elongation",
    "nonlinear_tension",
    "linear_force_on_b",
    "nonlinear_force_on_b",
]


@dataclass(frozen=True)
class Connector:
    """An in-line spring-dashpot from point ``point_a_m`` of body a to ``point_b_m`` of body b.

    Parameters
    ----------
    name : str
        Unique label, e.g. ``"hoist_ps_g1"``, ``"sling_ps_3"``.
    body_a, body_b : str
        Names of the two bodies (different).
    point_a_m, point_b_m : array_like, shape (3,)
        Global positions of the attachment points at the reference [m]; distinct.
    stiffness_N_per_m : float
        Axial stiffness k [N/m], >= 0 (EA/L of the wire or sling, or an equivalent stiffness).
    damping_Ns_per_m : float
        Axial damping c [N s/m], >= 0.
    lateral_damping_Ns_per_m : float
        Damping c_lat [N s/m] of the relative motion normal to the connector, >= 0 (a modelling
        device that damps the pendulum motions, which the axial dashpot does not touch).
    tension_only : bool
        A wire or sling: the nonlinear force is clipped at zero (slack) in post-processing.
    kind : str
        Category for the mode descriptions: ``"hoist"``, ``"sling"``, ``"boom"`` or any label.
    """

    name: str
    body_a: str
    point_a_m: np.ndarray
    body_b: str
    point_b_m: np.ndarray
    stiffness_N_per_m: float
    damping_Ns_per_m: float = 0.0
    lateral_damping_Ns_per_m: float = 0.0
    tension_only: bool = True
    kind: str = "connector"

    def __post_init__(self) -> None:
        pa = np.asarray(self.point_a_m, dtype=float)
        pb = np.asarray(self.point_b_m, dtype=float)
        if pa.shape != (3,) or pb.shape != (3,):
            raise ValueError(f"connector {self.name!r}: points must be 3-vectors")
        if self.body_a == self.body_b:
            raise ValueError(f"connector {self.name!r}: body_a and body_b must differ")
        if np.linalg.norm(pb - pa) <= 1e-9:
            raise ValueError(f"connector {self.name!r}: attachment points coincide")
        for label, v in (
            ("stiffness_N_per_m", self.stiffness_N_per_m),
            ("damping_Ns_per_m", self.damping_Ns_per_m),
            ("lateral_damping_Ns_per_m", self.lateral_damping_Ns_per_m),
        ):
            if not (np.isfinite(v) and v >= 0.0):
                raise ValueError(f"connector {self.name!r}: {label} must be >= 0, got {v!r}")
        object.__setattr__(self, "point_a_m", pa)
        object.__setattr__(self, "point_b_m", pb)

    @property
    def length0_m(self) -> float:
        """Reference (static equilibrium) length L0 [m] (eq. 5.10)."""
        return float(np.linalg.norm(self.point_b_m - self.point_a_m))

    @property
    def direction(self) -> np.ndarray:
        """Unit vector e from P_a to P_b at the reference, shape (3,) [-]."""
        return (self.point_b_m - self.point_a_m) / self.length0_m


def point_force_hessian(force: object, offset: object) -> np.ndarray:
    """Moment-arm stiffness of a constant force at an offset from a body's CoG, shape (3, 3).

    The Hessian of the potential ``-f . R(theta) r`` with respect to the rotation vector theta
    at theta = 0: ``(f . r) I - (f r' + r f') / 2`` [N m/rad].

    Parameters
    ----------
    force : array_like, shape (3,)
        Static force f on the body [N].
    offset : array_like, shape (3,)
        Point of application minus the body's CoG, r [m].
    """
    f = np.asarray(force, dtype=float)
    r = np.asarray(offset, dtype=float)
    return float(f @ r) * np.eye(3) - 0.5 * (np.outer(f, r) + np.outer(r, f))


def relative_motion_matrix(connector: Connector, cog_a: object, cog_b: object) -> np.ndarray:
    """D with ``u_Pb - u_Pa = D @ [x_a; x_b]`` (eq. 5.7 at both ends), shape (3, 12) [-, m].

    Parameters
    ----------
    connector : Connector
    cog_a, cog_b : array_like, shape (3,)
        Reference CoG positions of body a and body b [m].
    """
    d = np.zeros((3, 12))
    d[:, 0:3] = -np.eye(3)
    d[:, 3:6] = skew(connector.point_a_m - np.asarray(cog_a, dtype=float))
    d[:, 6:9] = np.eye(3)
    d[:, 9:12] = -skew(connector.point_b_m - np.asarray(cog_b, dtype=float))
    return d


def elongation_row(connector: Connector, cog_a: object, cog_b: object) -> np.ndarray:
    """Linearised elongation ``dL = row @ [x_a; x_b]`` (eq. 5.11 to first order), shape (12,)."""
    return connector.direction @ relative_motion_matrix(connector, cog_a, cog_b)


def connector_stiffness(
    connector: Connector,
    cog_a: object,
    cog_b: object,
    tension0_N: float,
    axial_stiffness_N_per_m: float | None = None,
) -> np.ndarray:
    """Stiffness contribution K_conn to the two bodies' free-body coordinates, shape (12, 12).

    Parameters
    ----------
    connector : Connector
    cog_a, cog_b : array_like, shape (3,)
        Reference CoG positions of the two bodies [m].
    tension0_N : float
        Static tension T0 [N] (geometric stiffness ``T0/L0`` and moment-arm terms).
    axial_stiffness_N_per_m : float, optional
        Axial stiffness to put in the matrix instead of ``connector.stiffness_N_per_m`` (e.g.
        0 or a tangent stiffness when the connector's force is applied as an external pair).

    Returns
    -------
    K : ndarray, shape (12, 12) [N/m, N, N m/rad]
        Symmetric; order ``[x_a (6), x_b (6)]``.
    """
    k = connector.stiffness_N_per_m if axial_stiffness_N_per_m is None else axial_stiffness_N_per_m
    e = connector.direction
    ee = np.outer(e, e)
    kc = k * ee + tension0_N / connector.length0_m * (np.eye(3) - ee)
    d = relative_motion_matrix(connector, cog_a, cog_b)
    out = d.T @ kc @ d
    f_on_a = tension0_N * e
    out[3:6, 3:6] += point_force_hessian(f_on_a, connector.point_a_m - np.asarray(cog_a, float))
    out[9:12, 9:12] += point_force_hessian(-f_on_a, connector.point_b_m - np.asarray(cog_b, float))
    return 0.5 * (out + out.T)


def connector_damping(
    connector: Connector,
    cog_a: object,
    cog_b: object,
    axial_damping_Ns_per_m: float | None = None,
) -> np.ndarray:
    """Damping contribution B_conn to the two bodies' free-body coordinates, shape (12, 12).

    ``axial_damping_Ns_per_m`` replaces ``connector.damping_Ns_per_m`` if given (see
    :func:`connector_stiffness`); the lateral damping is always kept.
    """
    c = connector.damping_Ns_per_m if axial_damping_Ns_per_m is None else axial_damping_Ns_per_m
    e = connector.direction
    ee = np.outer(e, e)
    cc = c * ee + connector.lateral_damping_Ns_per_m * (np.eye(3) - ee)
    d = relative_motion_matrix(connector, cog_a, cog_b)
    out = d.T @ cc @ d
    return 0.5 * (out + out.T)


def _attachment_points(connector, cog_a, cog_b, x_a, x_b, exact):
    if exact:
        pa = exact_point_position(x_a, cog_a, connector.point_a_m)
        pb = exact_point_position(x_b, cog_b, connector.point_b_m)
    else:
        pa = connector.point_a_m + point_motion(x_a, cog_a, connector.point_a_m)[..., :3]
        pb = connector.point_b_m + point_motion(x_b, cog_b, connector.point_b_m)[..., :3]
    return pa, pb


def nonlinear_elongation(
    connector: Connector,
    cog_a: object,
    cog_b: object,
    x_a: object,
    x_b: object,
    v_a: object | None = None,
    v_b: object | None = None,
    exact_rotation: bool = True,
) -> tuple[np.ndarray, np.ndarray | None]:
    """Geometric elongation of a connector after finite body motions (eq. 5.9-5.11).

    Parameters
    ----------
    connector : Connector
    cog_a, cog_b : array_like, shape (3,)
        Reference CoG positions [m].
    x_a, x_b : array_like, shape (6,) or (n, 6)
        Free-body motions of body a and b at their CoGs [m, rad].
    v_a, v_b : array_like, same shape, optional
        Their rates [m/s, rad/s]; if both given the elongation rate is returned too.
    exact_rotation : bool
        Move the points with the exact rotation matrix (True) or with T_motion, eq. 5.7-5.8,
        as the thesis does (False).

    Returns
    -------
    dl : ndarray, shape () or (n,)
        ``L - L0`` [m].
    dl_rate : ndarray or None
        ``dL/dt = e(t) . (v_Pb - v_Pa)`` [m/s], with the point velocities
        ``u' + theta' x (P - CoG)`` (first order in the rotation).
    """
    pa, pb = _attachment_points(connector, cog_a, cog_b, x_a, x_b, exact_rotation)
    rel = pb - pa
    length = np.linalg.norm(rel, axis=-1)
    dl = length - connector.length0_m
    if v_a is None or v_b is None:
        return dl, None
    va = np.asarray(v_a, dtype=float)
    vb = np.asarray(v_b, dtype=float)
    ca = np.asarray(cog_a, dtype=float)
    cb = np.asarray(cog_b, dtype=float)
    xa = np.asarray(x_a, dtype=float)
    xb = np.asarray(x_b, dtype=float)
    vpa = va[..., :3] + np.cross(va[..., 3:], pa - (ca + xa[..., :3]))
    vpb = vb[..., :3] + np.cross(vb[..., 3:], pb - (cb + xb[..., :3]))
    rate = np.sum(rel * (vpb - vpa), axis=-1) / length
    return dl, rate


def nonlinear_tension(
    connector: Connector, tension0_N: float, dl: object, dl_rate: object | None = None
) -> np.ndarray:
    """Connector tension ``T0 + k dL + c dL'`` (eq. 5.12 plus the static tension) [N].

    Clipped at zero (slack) if the connector is tension-only.
    """
    t = tension0_N + connector.stiffness_N_per_m * np.asarray(dl, dtype=float)
    if dl_rate is not None:
        t = t + connector.damping_Ns_per_m * np.asarray(dl_rate, dtype=float)
    if connector.tension_only:
        t = np.maximum(t, 0.0)
    return t


def nonlinear_force_on_b(
    connector: Connector,
    cog_a: object,
    cog_b: object,
    x_a: object,
    x_b: object,
    tension0_N: float,
    exact_rotation: bool = True,
) -> np.ndarray:
    """Static-plus-elastic force of the connector on body b after finite motions [N].

    ``-T(L) (P_b - P_a)/L`` with ``T = T0 + k (L - L0)`` (no damping, no clipping): the exact
    counterpart of :func:`linear_force_on_b`. Shape (3,) or (n, 3).
    """
    pa, pb = _attachment_points(connector, cog_a, cog_b, x_a, x_b, exact_rotation)
    rel = pb - pa
    length = np.linalg.norm(rel, axis=-1, keepdims=True)
    tension = tension0_N + connector.stiffness_N_per_m * (length - connector.length0_m)
    return -tension * rel / length


def linear_force_on_b(
    connector: Connector,
    cog_a: object,
    cog_b: object,
    x_a: object,
    x_b: object,
    tension0_N: float,
) -> np.ndarray:
    """Linearised force of the connector on body b: ``-T0 e - K_c D [x_a; x_b]`` [N], (3,)."""
    e = connector.direction
    ee = np.outer(e, e)
    kc = connector.stiffness_N_per_m * ee + tension0_N / connector.length0_m * (np.eye(3) - ee)
    d = relative_motion_matrix(connector, cog_a, cog_b)
    x = np.concatenate([np.asarray(x_a, float), np.asarray(x_b, float)])
    return -tension0_N * e - kc @ (d @ x)
