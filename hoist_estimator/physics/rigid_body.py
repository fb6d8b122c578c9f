"""Rigid bodies and the motion transformation of a point on a body (thesis 5.2.2, eq. 5.7-5.8).

Axes and signs (REP-103, thesis 2.1): a global frame fixed to the vessel's reference position,
x forward, y to port, z up, with its origin where the caller puts it (the lift builders put it
at the vessel CoG). Each body's six free-body coordinates are taken at its CoG in global axes,
in the order ``[x, y, z, rx, ry, rz]`` [m, m, m, rad, rad, rad]: surge, sway, heave, roll
(about +x, port side up), pitch (about +y, bow down), yaw (about +z). Rotations are small and
the rotation part is a rotation vector; :func:`rotation_matrix` gives the exact rotation of a
finite rotation vector (for the nonlinear checks).

Eq. 5.7: the motion of a point of interest b on the body, from the motion at a (the CoG)::

    x_b = T_motion(a->b) x_a,   T_motion = [[I, -[r x]], [0, I]],   r = b - a

i.e. u_b = u_a + theta x r: the small-rotation (first-order) part of the exact displacement
``(R(theta) - I) r``, which it matches to O(theta^2) (tested).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

__all__ = [
    "DOF_NAMES",
    "RigidBody",
    "skew",
    "motion_transformation",
    "point_motion",
    "rotation_matrix",
    "exact_point_position",
]

#: Free-body coordinates of a body at its CoG, in this order [m, m, m, rad, rad, rad].
DOF_NAMES: tuple[str, ...] = ("x", "y", "z", "rx", "ry", "rz")


def _vec3(name: str, value: object) -> np.ndarray:
    v = np.asarray(value, dtype=float)
    if v.shape != (3,) or not np.all(np.isfinite(v)):
        raise ValueError(f"{name} must be a finite 3-vector, got {value!r}")
    return v


@dataclass(frozen=True)
class RigidBody:
    """A rigid body: mass, inertia tensor about its CoG, CoG position at the reference.

    The reference is the static equilibrium configuration of the lift; the body's free-body
    motion is measured from there (6 coordinates at the CoG, see the module docstring).

    Parameters
    ----------
    name : str
        Unique label, e.g. ``"load"``, ``"block_ps"``.
    mass_kg : float
        Mass m [kg], > 0 (a massless body is not allowed: M* must be positive definite on the
        free coordinates).
    inertia_kg_m2 : array_like, shape (3, 3) or (3,)
        Inertia tensor about the CoG in global axes [kg m^2]; a 3-vector is the diagonal
        (principal axes along x, y, z). Symmetric, positive semi-definite.
    cog_m : array_like, shape (3,)
        Global position of the CoG at the reference [m].
    """

    name: str
    mass_kg: float
    inertia_kg_m2: np.ndarray
    cog_m: np.ndarray = field(default_factory=lambda: np.zeros(3))

    def __post_init__(self) -> None:
        if not self.name:
            raise ValueError("body name must not be empty")
        if not (np.isfinite(self.mass_kg) and self.mass_kg > 0.0):
            raise ValueError(f"body {self.name!r}: mass_kg must be > 0, got {self.mass_kg!r}")
        inertia = np.asarray(self.inertia_kg_m2, dtype=float)
        if inertia.shape == (3,):
            inertia = np.diag(inertia)
        if inertia.shape != (3, 3) or not np.all(np.isfinite(inertia)):
            raise ValueError(f"body {self.name!r}: inertia_kg_m2 must be (3, 3) or (3,)")
        scale = max(1.0, np.abs(inertia).max())
        if not np.allclose(inertia, inertia.T, rtol=1e-12, atol=1e-9 * scale):
            raise ValueError(f"body {self.name!r}: inertia tensor must be symmetric")
        if np.linalg.eigvalsh(inertia).min() < -1e-9 * scale:
            raise ValueError(f"body {self.name!r}: inertia tensor must be positive semi-definite")
        object.__setattr__(self, "inertia_kg_m2", inertia)
        object.__setattr__(self, "cog_m", _vec3(f"body {self.name!r}: cog_m", self.cog_m))

    def mass_matrix(self) -> np.ndarray:
        """Free-body mass matrix M* of this body at its CoG, shape (6, 6) [kg, kg m^2]."""
        m = np.zeros((6, 6))
        m[:3, :3] = self.mass_kg * np.eye(3)
        m[3:, 3:] = self.inertia_kg_m2
        return m


def skew(r: object) -> np.ndarray:
    """Cross-product matrix ``[r x]`` with ``skew(r) @ v == cross(r, v)``, shape (3, 3)."""
    x, y, z = _vec3("r", r)
    return np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])


def motion_transformation(a: object, b: object) -> np.ndarray:
    """Motion transformation T_motion a->b of thesis eq. 5.7, shape (6, 6) [-, m].

    Relates the six small motions of a rigid body at point ``a`` (usually its CoG) to the
    motions at point ``b`` of the same body: ``x_b = T @ x_a`` (eq. 5.8).

    Parameters
    ----------
    a, b : array_like, shape (3,)
        Global positions of the reference point and of the point of interest [m].

    Returns
    -------
    T : ndarray, shape (6, 6)
        ``[[I, -[r x]], [0, I]]`` with ``r = b - a``; row 1 reads
        ``u_bx = u_ax + (b_z - a_z) ry - (b_y - a_y) rz`` as printed in eq. 5.7.
    """
    r = _vec3("b", b) - _vec3("a", a)
    t = np.eye(6)
    t[:3, 3:] = -skew(r)
    return t


def point_motion(x_a: object, a: object, b: object) -> np.ndarray:
    """Motion of point ``b`` from the body motion at ``a`` (eq. 5.8), linear in the rotation.

    Parameters
    ----------
    x_a : array_like, shape (6,) or (n, 6)
        Body motion at ``a``: ``[x, y, z, rx, ry, rz]`` [m, rad]; a 2-D array is a time series.
    a, b : array_like, shape (3,)
        Global reference positions [m].

    Returns
    -------
    x_b : ndarray, same shape as ``x_a``
        Motion at ``b`` [m, rad] (the rotations are those of the body).
    """
    t = motion_transformation(a, b)
    x = np.asarray(x_a, dtype=float)
    if x.shape[-1] != 6:
        raise ValueError(f"x_a must have 6 columns [x, y, z, rx, ry, rz], got shape {x.shape}")
    return x @ t.T


def rotation_matrix(rotvec: object) -> np.ndarray:
    """Exact rotation matrix of a rotation vector (Rodrigues), shape (3, 3) or (n, 3, 3).

    Parameters
    ----------
    rotvec : array_like, shape (3,) or (n, 3)
        Rotation vector theta [rad]: axis theta/|theta|, angle |theta|.
    """
    th = np.asarray(rotvec, dtype=float)
    single = th.ndim == 1
    th = np.atleast_2d(th)
    angle = np.linalg.norm(th, axis=1)
    out = np.empty((th.shape[0], 3, 3))
    for i in range(th.shape[0]):
        k = skew(th[i])
        a = angle[i]
        if a < 1e-8:
            # series of sin(a)/a and (1 - cos a)/a^2 about a = 0
            s1 = 1.0 - a * a / 6.0
            s2 = 0.5 - a * a / 24.0
        else:
            s1 = np.sin(a) / a
            s2 = (1.0 - np.cos(a)) / (a * a)
        out[i] = np.eye(3) + s1 * k + s2 * (k @ k)
    return out[0] if single else out


def exact_point_position(x_a: object, a: object, b: object) -> np.ndarray:
    """Exact global position of body point ``b`` after a finite body motion ``x_a`` at ``a``.

    ``p = a + u + R(theta) (b - a)``: the nonlinear counterpart of :func:`point_motion`.

    Parameters
    ----------
    x_a : array_like, shape (6,) or (n, 6)
        Body motion at ``a`` [m, rad] (rotation vector).
    a, b : array_like, shape (3,)
        Reference positions [m].

    Returns
    -------
    p : ndarray, shape (3,) or (n, 3)
        Global position of the point [m].
    """
    a_ = _vec3("a", a)
    r = _vec3("b", b) - a_
    x = np.asarray(x_a, dtype=float)
    single = x.ndim == 1
    x = np.atleast_2d(x)
    rot = rotation_matrix(x[:, 3:])
    p = a_ + x[:, :3] + rot @ r
    return p[0] if single else p
