"""Load pins at the measuring sheaves and the PLC's hook-load reading (thesis 3.1-3.2).

* A load pin is the axle of a measuring (equalizer) sheave and measures the force on it in one
  direction.  Both wires make the angle beta with that direction (thesis Fig. 3.2), so the pin
  sees ``F_pin = (T_a + T_b) cos(beta)`` and the PLC takes the wire force as
  ``F_wire = 0.5 F_pin / cos(beta)`` (eq. 3.1), the mean of the two tensions.
* The PLC assumes every fall carries that wire force: with two sensors per crane each stands
  for ``falls / 2`` falls (40 for 4x20, thesis 3.1.2; the same factor for a Balder-like crane
  whose two pins sit on the two winch wires), and the reading is
  ``Load = C_f (S_1 + S_2) falls / 2`` (eq. 3.2) with the constant correction factor ``C_f``.
* The correction factor that would cancel an observed step ``dLoad`` is
  ``C_f = Load / (Load + dLoad)`` (eq. 3.3).
"""
from __future__ import annotations

import numpy as np

__all__ = [
    "pin_force_from_tensions",
    "wire_force_from_pin",
    "falls_factor",
    "plc_load",
    "correction_factor",
]


def pin_force_from_tensions(t_a_N, t_b_N, beta_rad: float = 0.0) -> np.ndarray:
    """Force on the load pin in its measuring direction [N]: ``(T_a + T_b) cos(beta)``.

    Parameters
    ----------
    t_a_N, t_b_N : array_like
        Tensions [N] of the two wires over the measuring sheave (broadcast together).
    beta_rad : float
        Angle [rad] between each wire and the pin's measuring direction.
    """
    return (np.asarray(t_a_N, dtype=float) + np.asarray(t_b_N, dtype=float)) * np.cos(beta_rad)


def wire_force_from_pin(pin_force_N, beta_rad: float = 0.0) -> np.ndarray:
    """Wire force [N] from the pin force, ``0.5 F_pin / cos(beta)`` (eq. 3.1)."""
    return 0.5 * np.asarray(pin_force_N, dtype=float) / np.cos(beta_rad)


def falls_factor(falls: int, n_sensors: int = 2) -> float:
    """Falls each sensor's wire force stands for: ``falls / n_sensors`` (40 for 4x20)."""
    if falls <= 0 or n_sensors <= 0 or falls % n_sensors:
        raise ValueError(f"falls ({falls}) must be a positive multiple of n_sensors ({n_sensors})")
    return falls / n_sensors


def plc_load(wire_force_N, falls: int, correction_factor_: float = 1.0,
             tare_N: float = 0.0) -> np.ndarray:
    """PLC hook-load reading [N] (eq. 3.2): ``C_f (sum_s S_s falls / n_s - tare)``.

    Parameters
    ----------
    wire_force_N : array_like, shape (..., n_sensors)
        Wire force of each sensor [N] (eq. 3.1), sensors along the last axis.
    falls : int
        Falls of the reeving.
    correction_factor_ : float
        C_f [-] of the PLC.
    tare_N : float
        Reading at zero load that the PLC's calibration takes as zero (block, rigging) [N].

    Returns
    -------
    numpy.ndarray
        Load [N], shape ``wire_force_N.shape[:-1]``.
    """
    s = np.asarray(wire_force_N, dtype=float)
    n_s = s.shape[-1]
    return correction_factor_ * (np.sum(s, axis=-1) * falls_factor(falls, n_s) - tare_N)


def correction_factor(load_N, delta_load_N) -> np.ndarray:
    """Correction factor ``C_f = Load / (Load + dLoad)`` (eq. 3.3) [-].

    ``dLoad`` is the step of the reading relative to the true load (negative after hoisting at
    a Thialf-like crane, giving C_f > 1).
    """
    load = np.asarray(load_N, dtype=float)
    return load / (load + np.asarray(delta_load_N, dtype=float))
