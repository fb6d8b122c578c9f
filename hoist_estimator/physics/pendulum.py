"""3D spring pendulum with imposed suspension-point motion (thesis 5.2.1, App. I, eq. I.1-I.14).

A point mass m hangs from a spring of natural length r0 and stiffness k whose top (the crane
tip) follows a prescribed motion ``s(t)`` (App. I, Figure I.2). Position of the mass (I.11)::

    X = s(t) + r (sin(theta) cos(phi), sin(theta) sin(phi), -cos(theta))

Lagrangian with kinetic energy ``m/2 |X'|^2``, potential ``m g Z + k/2 (r - r0)^2`` (I.2-I.3),
dissipation ``R`` (I.4). In spherical coordinates the equations of motion are I.12-I.14
(:func:`spherical_rhs`). Two remarks on the printed equations:

- eq. I.14 as printed has ``- x''_imp cos(phi) / (r sin(theta))``; the Lagrangian gives
  ``+ x''_imp sin(phi) / (r sin(theta))`` (the generalized force of the inertial load
  ``-m s''`` on phi is ``-m s'' . dX/dphi = -m r sin(theta) (-x'' sin(phi) + y'' cos(phi))``).
  :func:`spherical_rhs` uses the derived form (the test checks it against the Cartesian form).
- the spherical form is singular at theta = 0, the rest position of a hanging load. The
  reference integration therefore uses the same Lagrangian in Cartesian coordinates relative
  to the suspension point (:func:`cartesian_rhs`)::

      m rho'' = -k (|rho| - r0) rho/|rho| - m g e_z - m s''(t) - b_r (rho' . u) u
                - b_t (rho' - (rho' . u) u),        u = rho/|rho|

  with radial damping ``b_r`` and lateral damping ``b_t``: R of eq. I.4 with
  ``b_theta = b_t r^2`` and ``b_phi = b_t r^2 sin^2(theta)``.

Integration: ``scipy.integrate.solve_ivp`` with DOP853 (8th order) and tight tolerances
(rtol 1e-10): the nonlinear single-lift reference for the linear multibody model.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_ivp

from hoist_estimator.physics.rigid_body import motion_transformation

__all__ = [
    "SpringPendulum",
    "HarmonicSuspension",
    "vessel_tip_suspension",
    "smooth_ramp",
    "spherical_rhs",
    "cartesian_rhs",
    "PendulumResult",
    "simulate_pendulum",
    "pendulum_energy",
]


@dataclass(frozen=True)
class SpringPendulum:
    """Parameters of the 3D spring pendulum (App. I).

    Parameters
    ----------
    mass_kg : float
        Point mass m [kg] (load + block + rigging for a single lift).
    stiffness_N_per_m : float
        Spring stiffness k [N/m] (the hoist wire's equivalent stiffness).
    natural_length_m : float
        Unstretched length r0 [m].
    gravity_m_per_s2 : float
        g [m/s^2].
    radial_damping_Ns_per_m, lateral_damping_Ns_per_m : float
        b_r and b_t [N s/m] (see the module docstring).
    """

    mass_kg: float
    stiffness_N_per_m: float
    natural_length_m: float
    gravity_m_per_s2: float = 9.81
    radial_damping_Ns_per_m: float = 0.0
    lateral_damping_Ns_per_m: float = 0.0

    def __post_init__(self) -> None:
        for name in ("mass_kg", "stiffness_N_per_m", "natural_length_m"):
            v = getattr(self, name)
            if not (np.isfinite(v) and v > 0):
                raise ValueError(f"{name} must be > 0, got {v!r}")

    @classmethod
    def from_static_length(cls, mass_kg: float, stiffness_N_per_m: float, static_length_m: float,
                           gravity_m_per_s2: float = 9.81, **kw: float) -> SpringPendulum:
        """Pendulum whose static (stretched) length is ``static_length_m`` [m]."""
        r0 = static_length_m - mass_kg * gravity_m_per_s2 / stiffness_N_per_m
        return cls(mass_kg, stiffness_N_per_m, r0, gravity_m_per_s2, **kw)

    @property
    def static_length_m(self) -> float:
        """Static length ``r0 + m g / k`` [m]."""
        return self.natural_length_m + self.mass_kg * self.gravity_m_per_s2 / self.stiffness_N_per_m

    @property
    def pendulum_period_s(self) -> float:
        """Small-amplitude pendulum period ``2 pi sqrt(L / g)`` with the static length [s]."""
        return 2 * math.pi * math.sqrt(self.static_length_m / self.gravity_m_per_s2)

    @property
    def spring_period_s(self) -> float:
        """Spring (bounce) period ``2 pi sqrt(m / k)`` [s]."""
        return 2 * math.pi * math.sqrt(self.mass_kg / self.stiffness_N_per_m)


@dataclass(frozen=True)
class HarmonicSuspension:
    """Suspension-point motion as a sum of harmonics: ``s(t) = sum_j a_j sin(w_j t + p_j)``.

    Parameters
    ----------
    amplitudes_m : array_like, shape (n, 3)
        Amplitude vector of each harmonic [m].
    omegas_rad_s : array_like, shape (n,)
        Angular frequencies [rad/s].
    phases_rad : array_like, shape (n,)
        Phases [rad].
    ramp_s : float
        Duration of a smooth start (:func:`smooth_ramp`) [s]; 0: none.
    """

    amplitudes_m: np.ndarray
    omegas_rad_s: np.ndarray
    phases_rad: np.ndarray
    ramp_s: float = 0.0

    def __post_init__(self) -> None:
        a = np.atleast_2d(np.asarray(self.amplitudes_m, float))
        w = np.atleast_1d(np.asarray(self.omegas_rad_s, float))
        p = np.atleast_1d(np.asarray(self.phases_rad, float))
        if a.shape != (w.size, 3) or p.shape != w.shape:
            raise ValueError("amplitudes (n, 3), omegas (n,), phases (n,) required")
        if not self.ramp_s >= 0.0:
            raise ValueError(f"ramp_s must be >= 0, got {self.ramp_s!r}")
        object.__setattr__(self, "amplitudes_m", a)
        object.__setattr__(self, "omegas_rad_s", w)
        object.__setattr__(self, "phases_rad", p)

    def _harmonics(self, t: object) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        arg = np.multiply.outer(np.asarray(t, float), self.omegas_rad_s) + self.phases_rad
        w = self.omegas_rad_s
        return (np.sin(arg) @ self.amplitudes_m, (np.cos(arg) * w) @ self.amplitudes_m,
                (-np.sin(arg) * w**2) @ self.amplitudes_m)

    def _ramp(self, t: object) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        r, rd, rdd = smooth_ramp(t, self.ramp_s)
        return r[..., None], rd[..., None], rdd[..., None]

    def position(self, t: object) -> np.ndarray:
        """s(t) [m], shape (..., 3)."""
        s, _, _ = self._harmonics(t)
        r, _, _ = self._ramp(t)
        return r * s

    def velocity(self, t: object) -> np.ndarray:
        """s'(t) [m/s], shape (..., 3)."""
        s, sd, _ = self._harmonics(t)
        r, rd, _ = self._ramp(t)
        return rd * s + r * sd

    def acceleration(self, t: object) -> np.ndarray:
        """s''(t) [m/s^2], shape (..., 3)."""
        s, sd, sdd = self._harmonics(t)
        r, rd, rdd = self._ramp(t)
        return rdd * s + 2.0 * rd * sd + r * sdd


def smooth_ramp(t: object, ramp_s: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Quintic smooth-step ramp w(t) from 0 (t <= 0) to 1 (t >= ramp_s) and w', w''.

    ``w = u^3 (10 - 15 u + 6 u^2)``, ``u = t / ramp_s``: w, w' and w'' are continuous, so a
    ramped harmonic motion starts without a jerk in acceleration (no start transient in the
    spring mode). ``ramp_s = 0``: w = 1.

    Returns
    -------
    w [-], w' [1/s], w'' [1/s^2] : ndarray, shape of t
    """
    tt = np.asarray(t, float)
    if ramp_s <= 0.0:
        return np.ones_like(tt), np.zeros_like(tt), np.zeros_like(tt)
    u = np.clip(tt / ramp_s, 0.0, 1.0)
    inside = (tt > 0.0) & (tt < ramp_s)
    w = u**3 * (10.0 - 15.0 * u + 6.0 * u**2)
    wd = np.where(inside, 30.0 * u**2 * (1.0 - u) ** 2 / ramp_s, 0.0)
    wdd = np.where(inside, 60.0 * u * (1.0 - u) * (1.0 - 2.0 * u) / ramp_s**2, 0.0)
    return w, wd, wdd


def vessel_tip_suspension(
    tip_m: object,
    cog_m: object,
    heave_amplitude_m: object,
    roll_amplitude_rad: object,
    pitch_amplitude_rad: object,
    omegas_rad_s: object,
    phases_rad: object,
    ramp_s: float = 0.0,
) -> HarmonicSuspension:
    """Crane-tip motion from harmonic vessel heave, roll, pitch through T_motion (eq. 5.7).

    Harmonic j: heave ``z_j sin(w_j t + p_j)``, roll and pitch with the same frequency and phase
    (amplitudes may be signed or zero). The tip translation is the first three rows of
    ``T_motion(cog -> tip)`` applied to ``[0, 0, z, roll, pitch, 0]`` (linear in the rotation,
    as thesis App. I: "translated by a transformation matrix").

    Returns
    -------
    HarmonicSuspension
    """
    t = motion_transformation(cog_m, tip_m)[:3]
    z = np.atleast_1d(np.asarray(heave_amplitude_m, float))
    r = np.atleast_1d(np.asarray(roll_amplitude_rad, float))
    p = np.atleast_1d(np.asarray(pitch_amplitude_rad, float))
    amps = np.array([t @ np.array([0.0, 0.0, z[j], r[j], p[j], 0.0]) for j in range(z.size)])
    return HarmonicSuspension(amps, omegas_rad_s, phases_rad, ramp_s)


def spherical_rhs(
    t: float, y: np.ndarray, p: SpringPendulum, suspension: HarmonicSuspension | None = None
) -> np.ndarray:
    """Eq. I.12-I.14 (with I.14's x'' term as derived, see the module docstring).

    Parameters
    ----------
    t : float
        Time [s].
    y : ndarray, shape (6,)
        ``[r, theta, phi, r', theta', phi']`` [m, rad, rad, m/s, rad/s, rad/s]; theta != 0.
    p : SpringPendulum
    suspension : HarmonicSuspension, optional
        Imposed suspension motion (None: fixed, eq. I.6-I.10).

    Returns
    -------
    dy : ndarray, shape (6,)
    """
    r, th, ph, rd, thd, phd = y
    m, k, r0, g = p.mass_kg, p.stiffness_N_per_m, p.natural_length_m, p.gravity_m_per_s2
    br = p.radial_damping_Ns_per_m
    bth = p.lateral_damping_Ns_per_m * r * r
    bph = p.lateral_damping_Ns_per_m * r * r * math.sin(th) ** 2
    ax = ay = az = 0.0
    if suspension is not None:
        ax, ay, az = suspension.acceleration(t)
    s, c = math.sin(th), math.cos(th)
    sp, cp = math.sin(ph), math.cos(ph)
    rdd = (r * phd**2 * s**2 + r * thd**2 + g * c - k * r / m + k * r0 / m - br * rd / m
           - ax * s * cp - ay * s * sp + az * c)
    thdd = (-2 * rd * thd / r + phd**2 * s * c - g * s / r - bth * thd / (m * r * r)
            - ax * c * cp / r - ay * c * sp / r - az * s / r)
    phdd = (-2 * phd * thd * c / s - 2 * rd * phd / r - bph * phd / (m * r * r * s * s)
            + ax * sp / (r * s) - ay * cp / (r * s))
    return np.array([rd, thd, phd, rdd, thdd, phdd])


def cartesian_rhs(
    t: float, y: np.ndarray, p: SpringPendulum, suspension: HarmonicSuspension | None = None
) -> np.ndarray:
    """The same Lagrangian in Cartesian coordinates relative to the suspension point.

    Parameters
    ----------
    y : ndarray, shape (6,)
        ``[rho (3), rho' (3)]``: mass position minus suspension position [m], and its rate.

    Returns
    -------
    dy : ndarray, shape (6,)
    """
    x, yy, z, vx, vy, vz = y
    m, k, r0, g = p.mass_kg, p.stiffness_N_per_m, p.natural_length_m, p.gravity_m_per_s2
    r = math.sqrt(x * x + yy * yy + z * z)
    ux, uy, uz = x / r, yy / r, z / r
    vr = vx * ux + vy * uy + vz * uz
    fs = -k * (r - r0) - p.radial_damping_Ns_per_m * vr
    bt = p.lateral_damping_Ns_per_m
    ax = ay = az = 0.0
    if suspension is not None:
        ax, ay, az = suspension.acceleration(t)
    return np.array([
        vx, vy, vz,
        (fs * ux - bt * (vx - vr * ux)) / m - ax,
        (fs * uy - bt * (vy - vr * uy)) / m - ay,
        (fs * uz - bt * (vz - vr * uz)) / m - g - az,
    ])


def pendulum_energy(p: SpringPendulum, rel_pos: object, rel_vel: object) -> np.ndarray:
    """Energy ``m/2 |v|^2 + m g z + k/2 (r - r0)^2`` for a fixed suspension [J], shape (n,).

    Measured from the static equilibrium (r = static length, hanging straight down), so it is
    the energy of the oscillation.
    """
    rp = np.atleast_2d(np.asarray(rel_pos, float))
    rv = np.atleast_2d(np.asarray(rel_vel, float))
    r = np.linalg.norm(rp, axis=1)
    e = (0.5 * p.mass_kg * np.sum(rv**2, axis=1) + p.mass_kg * p.gravity_m_per_s2 * rp[:, 2]
         + 0.5 * p.stiffness_N_per_m * (r - p.natural_length_m) ** 2)
    ls = p.static_length_m
    e0 = (-p.mass_kg * p.gravity_m_per_s2 * ls
          + 0.5 * p.stiffness_N_per_m * (ls - p.natural_length_m) ** 2)
    return e - e0


@dataclass(frozen=True)
class PendulumResult:
    """Output of :func:`simulate_pendulum`.

    Attributes
    ----------
    t_s : ndarray, shape (n,)
    rel_position_m, rel_velocity_m_per_s : ndarray, shape (n, 3)
        Mass relative to the suspension point.
    position_m : ndarray, shape (n, 3)
        Absolute mass position (suspension reference at the origin) [m].
    tension_N : ndarray, shape (n,)
        Spring force ``k (r - r0) + b_r r'`` [N].
    """

    t_s: np.ndarray
    rel_position_m: np.ndarray
    rel_velocity_m_per_s: np.ndarray
    position_m: np.ndarray
    tension_N: np.ndarray


def simulate_pendulum(
    p: SpringPendulum,
    t_eval_s: object,
    rel_position0_m: object | None = None,
    rel_velocity0_m_per_s: object | None = None,
    suspension: HarmonicSuspension | None = None,
    rtol: float = 1e-10,
    atol: float = 1e-10,
) -> PendulumResult:
    """Integrate the spring pendulum (Cartesian form of App. I) with DOP853.

    Parameters
    ----------
    p : SpringPendulum
    t_eval_s : array_like, shape (n,)
        Output times [s], increasing; the integration starts at ``t_eval_s[0]``.
    rel_position0_m : array_like, shape (3,), optional
        Initial mass position relative to the suspension point (default: static equilibrium,
        straight down at the static length).
    rel_velocity0_m_per_s : array_like, shape (3,), optional
        Initial relative velocity (default: ``-s'(t0)``, i.e. the mass at rest in space while
        the suspension starts moving; 0 for a fixed suspension).
    suspension : HarmonicSuspension, optional
    rtol, atol : float
        Tolerances of DOP853.

    Returns
    -------
    PendulumResult
    """
    t = np.asarray(t_eval_s, float)
    x0 = (np.array([0.0, 0.0, -p.static_length_m]) if rel_position0_m is None
          else np.asarray(rel_position0_m, float))
    if rel_velocity0_m_per_s is None:
        v0 = np.zeros(3) if suspension is None else -suspension.velocity(t[0])
    else:
        v0 = np.asarray(rel_velocity0_m_per_s, float)
    sol = solve_ivp(cartesian_rhs, (t[0], t[-1]), np.concatenate([x0, v0]), method="DOP853",
                    t_eval=t, rtol=rtol, atol=atol, args=(p, suspension))
    if not sol.success:
        raise RuntimeError(f"pendulum integration failed: {sol.message}")
    rp = sol.y[:3].T
    rv = sol.y[3:].T
    r = np.linalg.norm(rp, axis=1)
    vr = np.sum(rp * rv, axis=1) / r
    tension = p.stiffness_N_per_m * (r - p.natural_length_m) + p.radial_damping_Ns_per_m * vr
    s = np.zeros_like(rp) if suspension is None else suspension.position(t)
    return PendulumResult(t, rp, rv, rp + s, tension)
