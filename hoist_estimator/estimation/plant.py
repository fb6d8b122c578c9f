"""The physical model the estimator runs alongside the crane ("the plant").

The estimator needs, per crane and at every tick, what the model predicts for the quantities
the sensors see and for those they do not: the wire force at each measuring sheave, the total
force of the falls on the block, the true hook load, the smallest fall tension and whether
the sheaves stick. A plant is driven by the measured inputs only (vessel motion, winch
payout); the load it carries is set by the estimator.

Two plants share this interface:

- :class:`ReevingPlant` (here): each crane's sheave-chain reeving model with the block and its
  load as one hanging mass and the vessel at rest. It is exact for crane operations in calm
  water and is what calibration-style replays use.
- the coupled plant (:mod:`hoist_estimator.estimation.coupled_plant`): the reeving models
  coupled to the multibody vessel/boom/block/load model driven by the measured vessel motion.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np

from hoist_estimator.io.config import Config
from hoist_estimator.models import crane_config, reeving_model

__all__ = ["PlantOutput", "Plant", "ReevingPlant", "warm_up_inputs"]


@dataclass(frozen=True)
class PlantOutput:
    """Model prediction for one crane at one time.

    Attributes
    ----------
    t_s : float
        Model time [s].
    fall_force_N : float
        Sum of the fall tensions: the force of the reeving on the block [N].
    pin_wire_force_N : ndarray, shape (n_sensors,)
        Wire force at each measuring sheave [N] (what a perfect pin reports, eq. 3.1).
    hook_load_N : float
        True hook load: force of the load and rigging on the hook [N].
    hook_static_N : float
        The model's static hook load (the load it carries at rest) [N].
    min_tension_N : float
        Smallest fall tension [N].
    stuck : bool
        Every sheave in static friction.
    """

    t_s: float
    fall_force_N: float
    pin_wire_force_N: np.ndarray
    hook_load_N: float
    hook_static_N: float
    min_tension_N: float
    stuck: bool


class Plant(Protocol):
    """What the estimator needs of a model."""

    cranes: tuple[str, ...]

    def falls(self, crane: str) -> int:
        """Number of falls of the crane's reeving."""

    def block_weight_N(self, crane: str) -> float:
        """Weight of the crane's main block [N]."""

    def reset(self, t_s: float, hook_static_N: dict[str, float],
              payout_m: dict[str, np.ndarray]) -> None:
        """Hang the given static hook loads [N] in equilibrium at time ``t_s`` [s] with the
        winches at ``payout_m`` (frictionless equilibrium: every sheave stuck)."""

    def advance(self, t_s: float, vessel: np.ndarray | None,
                payout_m: dict[str, np.ndarray]) -> None:
        """Step the model to ``t_s`` [s]: vessel heave/roll/pitch and their rates and
        accelerations at ``t_s`` (shape (9,), or None for a vessel at rest) and the winch
        payouts [m] at ``t_s`` (ramped from the previous call)."""

    def output(self, crane: str) -> PlantOutput:
        """The prediction for ``crane`` at the current model time."""

    def set_friction(self, crane: str, mu_kin: float, mu_stat: float) -> None:
        """Run the crane's sheaves with these friction factors [-] from now on (kept across
        :meth:`reset`); the estimator sets what it has learned of the crane."""


def warm_up_inputs(cfg: Config, cranes) -> tuple[dict[str, float], dict[str, np.ndarray]]:
    """What a plant's ``warm_up`` hangs and pays out: the config's load (and rigging) shared
    equally by ``cranes`` [N], and zero winch payouts [m]."""
    g = cfg.gravity_m_per_s2
    load = (cfg.load.mass_t + cfg.load.rigging_mass_t) * 1000.0 * g
    share = {c: load / len(cranes) for c in cranes}
    zero = {c: np.zeros(len(cfg.cranes[c].reeving.winches)) for c in cranes}
    return share, zero


class ReevingPlant:
    """Each crane's reeving model with the block and load hanging as one mass; vessel at rest.

    Parameters
    ----------
    cfg : Config
        Reeving, sheaves, wire, friction and the enabled effects (as for the simulator).
    cranes : sequence of str, optional
        Cranes to model (default: all in the config).
    """

    def __init__(self, cfg: Config, cranes=None) -> None:
        self.cfg = cfg
        self.cranes = tuple(cranes or cfg.cranes)
        self._models = {}
        self._topo = {}
        self._load_kg = {}
        for c in self.cranes:
            model, topo = reeving_model(cfg, c)
            self._models[c] = model
            self._topo[c] = topo
            self._load_kg[c] = 0.0
        self._t = 0.0

    def falls(self, crane: str) -> int:
        return int(self._topo[crane].falls)

    def block_weight_N(self, crane: str) -> float:
        return crane_config(self.cfg, crane)[1].block_mass_kg * self.cfg.gravity_m_per_s2

    def reset(self, t_s, hook_static_N, payout_m) -> None:
        g = self.cfg.gravity_m_per_s2
        for c in self.cranes:
            model = self._models[c]
            model.set_state(winch_payout_m=np.asarray(payout_m[c], dtype=float))
            self._load_kg[c] = max(float(hook_static_N[c]) / g, 0.0)
            model.settle_static(self._load_kg[c])
        self._t = float(t_s)

    def set_friction(self, crane: str, mu_kin: float, mu_stat: float) -> None:
        self._models[crane].set_friction(mu_kin, mu_stat)

    def warm_up(self) -> None:
        """Step every crane's model once with the config's load (loads the compiled kernels
        before the first input; the first real tick hangs the estimated load anyway)."""
        share, zero = warm_up_inputs(self.cfg, self.cranes)
        self.reset(0.0, share, zero)
        self.advance(0.1, None, zero)
        self._t = 0.0

    def advance(self, t_s, vessel, payout_m) -> None:
        dt = float(t_s) - self._t
        if dt <= 0.0:
            return
        for c in self.cranes:
            self._models[c].step(dt, np.asarray(payout_m[c], dtype=float))
        self._t = float(t_s)

    def output(self, crane: str) -> PlantOutput:
        m = self._models[crane]
        g = self.cfg.gravity_m_per_s2
        f = m.fall_force_sum_N()
        load = self._load_kg[crane]
        # hook load = m_load (g + a), with m_tot a = F_falls - m_tot g
        hook = load * f / m.suspended_mass_kg if m.suspended_mass_kg > 0 else 0.0
        falls = m.fall_tensions_N()
        return PlantOutput(self._t, float(f), m.measuring_wire_force_N(), float(hook),
                           float(load * g), float(np.min(falls)), bool(np.all(m.stuck())))
