"""Sheave friction and the measured load fluctuation (thesis 6.1-6.2) on the coupled model.

For a sea state the free-hanging lift is simulated without and with sheave friction. At each
crane the *applied* force is the true hook load (the slings on the hook) and the *measured* one
is what the load pins give for it: the hoist-wire force from the measuring-sheave wire forces
(``falls_per_circuit x wire force``, summed over the equalizer groups, thesis eq. 3.1-3.2)
minus the block's weight and inertia, ``m_block (g + z_block'')``. Then

- the force RAO measured/applied, ``H1 = S_am / S_aa`` (thesis eq. 5.1,
  :func:`~hoist_estimator.waves.rao.force_rao`), averaged over the band that holds the applied
  force's energy (PSD >= 10 % of its peak, weighted by the PSD): 1 without friction, below 1
  with it (friction hides part of the fluctuation, thesis 6.1);
- the relative error of eq. 6.2, ``(sigma_no_friction - sigma_friction) / sigma_no_friction``
  of the measured force, against the significant double amplitude 4 sigma of the applied force
  (thesis Figure 6.10: it falls towards 0 as the fluctuation grows, because large motions keep
  the sheaves slipping).

Used by ``benchmarks/study_friction_raos.py`` (the full 3 x 3 study, figures and table) and by
a fast subset in the tests.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.signal import welch

from hoist_estimator.io.config import Config, replace_effects
from hoist_estimator.physics.coupled import CoupledRun
from hoist_estimator.physics.friction import FrictionParameters
from hoist_estimator.simulation.scenarios import LiftScenario, SeaState, simulate_lift
from hoist_estimator.waves.rao import force_rao
from hoist_estimator.waves.signals import relative_error, significant_double_amplitude

__all__ = ["CraneForces", "FrictionCase", "pin_derived_hook_load", "band_rao", "run_case",
           "relative_errors"]


@dataclass(frozen=True)
class CraneForces:
    """Applied and measured force of one crane in one run, and their force RAO.

    Attributes
    ----------
    crane : str
    fs_hz : float
        Sampling rate of the series [Hz].
    applied_N, measured_N : ndarray, shape (n,)
        True hook load and pin-derived hook load [N] (after the fade-in).
    rao : float
        Band-averaged |H1| measured/applied [-].
    omega_rad_s, rao_abs, coherence : ndarray
        The force RAO per frequency (:class:`~hoist_estimator.waves.rao.ForceRAO`).
    applied_4sigma_N, measured_4sigma_N : float
        Significant double amplitudes [N].
    """

    crane: str
    fs_hz: float
    applied_N: np.ndarray
    measured_N: np.ndarray
    rao: float
    omega_rad_s: np.ndarray
    rao_abs: np.ndarray
    coherence: np.ndarray
    applied_4sigma_N: float
    measured_4sigma_N: float


@dataclass(frozen=True)
class FrictionCase:
    """One sea state with one friction law (or none)."""

    hs_m: float
    tp_s: float
    friction: FrictionParameters | None
    cranes: tuple[CraneForces, ...]


def pin_derived_hook_load(cfg: Config, run: CoupledRun, crane_index: int,
                          falls_per_sensor: float) -> np.ndarray:
    """Hook load from the load pins: ``falls x sum of wire forces - m_block (g + z'')`` [N].

    Parameters
    ----------
    cfg : Config
    run : CoupledRun
    crane_index : int
    falls_per_sensor : float
        Falls of the circuit each measuring sheave's wire runs through (40 for 4x20).
    """
    name = run.crane_names[crane_index]
    m_b = cfg.cranes[name].block_mass_kg
    dt = float(run.t_s[1] - run.t_s[0])
    z = run.motion(f"block_{name}.z")
    acc = np.gradient(np.gradient(z, dt), dt)
    hoist = falls_per_sensor * run.measuring_wire_force_N[:, crane_index].sum(axis=1)
    return hoist - m_b * (cfg.gravity_m_per_s2 + acc)


def band_rao(applied: np.ndarray, measured: np.ndarray, fs_hz: float,
             level: float = 0.1) -> tuple[float, object]:
    """Force RAO measured/applied averaged over the applied force's energetic band.

    ``sum |H1| S_aa / sum S_aa`` over the frequencies where ``S_aa >= level x max S_aa``.
    Returns the mean and the :class:`~hoist_estimator.waves.rao.ForceRAO`.
    """
    n = applied.size
    nperseg = int(2 ** math.floor(math.log2(max(n // 4, 16))))
    fr = force_rao(applied, measured, fs_hz, nperseg=nperseg)
    _, s_aa = welch(applied - applied.mean(), fs=fs_hz, window="hann", nperseg=nperseg,
                    noverlap=int(0.75 * nperseg))
    band = np.isfinite(fr.rao) & (s_aa >= level * s_aa.max())
    mean = float(np.sum(np.abs(fr.rao[band]) * s_aa[band]) / np.sum(s_aa[band]))
    return mean, fr


def run_case(cfg: Config, sea: SeaState, *, friction: FrictionParameters | None,
             duration_s: float = 600.0, seed: int = 1, skip_s: float = 60.0,
             cranes: tuple[str, ...] | None = None) -> FrictionCase:
    """Simulate the free-hanging lift in ``sea`` and analyse each crane.

    ``friction`` None: frictionless sheaves (effects none); else ``sheave_friction`` with that
    law. Every other effect is off (the study isolates friction).
    """
    effects = [] if friction is None else ["sheave_friction"]
    c = replace_effects(cfg, effects)
    sc = LiftScenario("free_hanging", duration_s, sea, cranes=cranes, seed=seed,
                      friction=friction, record_rate_hz=20.0)
    _, run = simulate_lift(c, sc)
    fs = 1.0 / float(run.t_s[1] - run.t_s[0])
    keep = run.t_s >= skip_s
    out = []
    for i, name in enumerate(run.crane_names):
        falls = c.cranes[name].reeving.falls / 2.0       # two circuits, one pin each
        measured = pin_derived_hook_load(c, run, i, falls)[keep]
        applied = run.hook_load_N[keep, i]
        rao, fr = band_rao(applied, measured, fs)
        out.append(CraneForces(name, fs, applied, measured, rao, fr.omega, np.abs(fr.rao),
                               fr.coherence, significant_double_amplitude(applied),
                               significant_double_amplitude(measured)))
    return FrictionCase(sea.hs_m, sea.tp_s, friction, tuple(out))


def relative_errors(without: FrictionCase, with_: FrictionCase) -> list[float]:
    """Eq. 6.2 per crane: ``(sigma_no_friction - sigma_friction) / sigma_no_friction`` [%] of
    the measured (pin-derived) force."""
    return [relative_error(a.measured_4sigma_N / 4.0, b.measured_4sigma_N / 4.0)
            for a, b in zip(without.cranes, with_.cranes)]
