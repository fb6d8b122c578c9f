"""Sheave friction: Stribeck-type friction coefficient, pin normal force, sheave efficiency.

Thesis 2.4 and 4.2-4.3 (effect ``sheave_friction``):

* friction moment on a sheave ``M_fric = mu(v) F_pin r`` (eq. 2.23, 4.2), with ``r`` [m] the
  friction radius (arm of the friction force about the axle) and ``F_pin`` [N] the magnitude of the
  force on the axle, i.e. of the vector sum of the two wire tensions;
* ``mu(v) = mu_kin + (mu_stat - mu_kin) exp(-lambda |v|)`` (eq. 2.20), v [m/s] the wire speed
  over the sheave, lambda [s/m] (1000 in the thesis);
* stick: a sheave at rest stays at rest while the moment driving it is at most
  ``mu_stat F_pin r`` (set-valued law; the time stepping in
  :mod:`hoist_estimator.physics.sheave_chain` enforces it exactly).

In wire coordinates (u = R phi) the friction is a force ``M_fric / R = mu F_pin r / R`` on the wire.
A slipping sheave with wrap angle pi therefore has ``(T_hi - T_lo) R = mu (T_hi + T_lo) r``, so the
ratio of the tensions on its two sides is the *sheave efficiency*

    eta = T_lo / T_hi = (1 - mu r / R) / (1 + mu r / R),

and over a chain of slipping sheaves the tensions form a geometric series in eta (thesis 4.7).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = [
    "FrictionParameters",
    "friction_coefficient",
    "pin_normal_force",
    "sheave_efficiency",
]


@dataclass(frozen=True)
class FrictionParameters:
    """Friction law of every sheave (thesis eq. 2.20, 2.23; tuned values of thesis 4.7).

    Attributes
    ----------
    mu_kin : float
        Kinetic friction factor [-] (thesis 4.7: 0.261).
    mu_stat : float
        Static friction factor [-] (thesis 4.7: 0.524), >= mu_kin.
    stribeck_lambda_s_per_m : float
        Decay lambda [s/m] of mu from mu_stat to mu_kin with the wire speed (eq. 2.20: 1000).
    """

    mu_kin: float = 0.261
    mu_stat: float = 0.524
    stribeck_lambda_s_per_m: float = 1000.0

    def __post_init__(self) -> None:
        if not 0.0 <= self.mu_kin <= self.mu_stat:
            raise ValueError(f"need 0 <= mu_kin <= mu_stat, got {self.mu_kin}, {self.mu_stat}")
        if not self.stribeck_lambda_s_per_m >= 0.0:
            raise ValueError(f"stribeck_lambda_s_per_m must be >= 0, got "
                             f"{self.stribeck_lambda_s_per_m}")


def friction_coefficient(v_m_per_s: np.ndarray | float, mu_kin: float, mu_stat: float,
                         stribeck_lambda_s_per_m: float) -> np.ndarray:
    """Friction factor mu(v) [-] of eq. 2.20.

    Parameters
    ----------
    v_m_per_s : array_like
        Wire speed over the sheave [m/s], any shape (its sign is ignored).
    mu_kin, mu_stat : float
        Kinetic and static friction factors [-].
    stribeck_lambda_s_per_m : float
        lambda [s/m].

    Returns
    -------
    numpy.ndarray
        ``mu_kin + (mu_stat - mu_kin) exp(-lambda |v|)``, same shape as ``v_m_per_s``.
    """
    v = np.abs(np.asarray(v_m_per_s, dtype=float))
    return mu_kin + (mu_stat - mu_kin) * np.exp(-stribeck_lambda_s_per_m * v)


def pin_normal_force(t_a_N: np.ndarray | float, t_b_N: np.ndarray | float,
                     wrap_rad: np.ndarray | float = np.pi) -> np.ndarray:
    """Magnitude of the axle force [N] of a sheave from its two wire tensions.

    The two tensions pull away from the sheave along the wire; with a wrap angle ``w`` the angle
    between them is ``pi - w``, so ``|F|^2 = Ta^2 + Tb^2 - 2 Ta Tb cos(w)`` (= (Ta + Tb)^2 for the
    180 deg wrap of the axle sheaves).  A measuring sheave whose wires make the angle ``beta``
    with the pin's measuring direction (thesis Fig. 3.2) has ``w = pi - 2 beta``.

    Parameters
    ----------
    t_a_N, t_b_N : array_like
        Tensions [N] of the two wires on the sheave (broadcast together).
    wrap_rad : array_like
        Wrap angle [rad].

    Returns
    -------
    numpy.ndarray
        Axle force magnitude [N].
    """
    ta = np.asarray(t_a_N, dtype=float)
    tb = np.asarray(t_b_N, dtype=float)
    f2 = ta * ta + tb * tb - 2.0 * ta * tb * np.cos(wrap_rad)
    return np.sqrt(np.maximum(f2, 0.0))


def sheave_efficiency(mu: float, friction_radius_m: float, radius_m: float) -> float:
    """Tension ratio eta = T_lo / T_hi [-] across one slipping sheave with 180 deg wrap.

    From the moment balance ``(T_hi - T_lo) R = mu (T_hi + T_lo) r`` (eq. 2.23 with
    F_pin = T_hi + T_lo): ``eta = (1 - mu r / R) / (1 + mu r / R)``.
    """
    x = mu * friction_radius_m / radius_m
    if not 0.0 <= x < 1.0:
        raise ValueError(f"mu r / R must lie in [0, 1), got {x}")
    return (1.0 - x) / (1.0 + x)
