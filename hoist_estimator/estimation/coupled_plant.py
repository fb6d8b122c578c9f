"""The coupled plant: the estimator's model with the measured vessel motion imposed.

Each crane's sheave-friction reeving is coupled to the multibody vessel/boom/block/load model
(:class:`~hoist_estimator.physics.coupled.CoupledLift`, thesis 5.4) and driven by the MRU
samples (heave, roll, pitch and their rates; accelerations where the MRU gives them, else
differenced from the rates) and the winch payouts. The load it carries is the estimated one:
on (re)set the config's load mass is replaced by the sum of the estimated static hook loads
(less the rigging), split between the cranes by the lift's CoG geometry.
"""
from __future__ import annotations

import dataclasses
import math

import numpy as np
from numba import njit

from hoist_estimator.estimation.plant import PlantOutput, warm_up_inputs
from hoist_estimator.io.config import Config
from hoist_estimator.models import coupled_lift, crane_config

__all__ = ["CoupledPlant", "PLANTS", "make_plant"]


#: At a (re)set, a measured static hook load below this fraction of the planned lift's (the
#: config's load and rigging) means the load rests on its support: the model is built with the
#: planned load and a support force carrying the difference (:meth:`CoupledPlant.reset`).
#: A free-hanging load is rarely lighter than half the planned one; the hooks of a load on a
#: barge carry the rigging (2-3 %), on a quay before lift-off a pre-tension of ~10 %.
SUPPORTED_BELOW = 0.3


class CoupledPlant:
    """The :class:`~hoist_estimator.estimation.plant.Plant` of a single or dual lift.

    Parameters
    ----------
    cfg : Config
    cranes : sequence of str
        One or two cranes of the config (a dual lift shares one load).
    """

    def __init__(self, cfg: Config, cranes=None) -> None:
        self.cfg = cfg
        self.cranes = tuple(cranes or list(cfg.cranes)[:2])
        self._lift = None
        self._t = 0.0
        self._presc = np.zeros(9)
        self._hermite: dict[tuple, tuple] = {}
        self._accel_measured = False
        self._falls = {c: crane_config(cfg, c)[1].reeving.falls for c in self.cranes}
        self._friction: dict[str, tuple[float, float]] = {}

    def falls(self, crane: str) -> int:
        return int(self._falls[crane])

    def block_weight_N(self, crane: str) -> float:
        return crane_config(self.cfg, crane)[1].block_mass_kg * self.cfg.gravity_m_per_s2

    def warm_up(self) -> None:
        """Build and step the model once with the config's load (loads the compiled kernels,
        ~5 s in a fresh process), so that the first real tick does not stall the inputs."""
        share, zero = warm_up_inputs(self.cfg, self.cranes)
        self.reset(0.0, share, zero)
        self.advance(0.1, None, zero)
        self._lift = None
        self._presc = np.zeros(9)
        self._t = 0.0

    def _vector(self, vessel, dt: float) -> np.ndarray:
        """9-vector [z, roll, pitch, rates, accelerations] with NaN accelerations differenced."""
        if vessel is None:
            return np.zeros(9)
        v = np.array(vessel, dtype=float).reshape(9)
        for i in range(6):
            if not math.isfinite(v[i]):
                v[i] = self._presc[i]
        for i in range(3):
            if not math.isfinite(v[6 + i]):
                v[6 + i] = ((v[3 + i] - self._presc[3 + i]) / dt if dt > 0 else 0.0)
        return v

    def reset(self, t_s, hook_static_N, payout_m) -> None:
        g = self.cfg.gravity_m_per_s2
        measured_N = sum(max(float(hook_static_N[c]), 0.0) for c in self.cranes)
        load = self.cfg.load
        planned_N = (load.mass_t + load.rigging_mass_t) * 1000.0 * g
        # a hook load far below the planned lift's: the load rests on its support (a barge, a
        # quay) and the hooks carry the rigging and a part of it; the model carries the
        # planned load with the support taking the rest, so that its inertia and its
        # sheaves' loading are the real ones when the load is lifted off
        supported = measured_N < SUPPORTED_BELOW * planned_N
        mass_t = (load.mass_t if supported
                  else max(measured_N / g / 1000.0 - load.rigging_mass_t, 1.0))
        cfg = dataclasses.replace(self.cfg, load=dataclasses.replace(load, mass_t=mass_t))
        self._lift = coupled_lift(cfg, list(self.cranes))
        self._lift.reset(self._presc if np.any(self._presc) else None)
        # after the reset, which restores the settled model's parameters too
        for crane, (mu_kin, mu_stat) in self._friction.items():
            self._lift.reevings[self.cranes.index(crane)].set_friction(mu_kin, mu_stat)
        self._static0 = self._lift.static_hook_load_N()
        self._share = self._lift.support_response()
        carried = 0.0
        if supported:
            w = mass_t * 1000.0 * g
            carried = min(max(float(np.sum(self._static0)) - measured_N, 0.0), w)
            # set down as a crane does: the winches pay out while the support takes the load
            self._lift.set_down(carried)
        self._pay = np.array([np.asarray(payout_m[c], dtype=float) for c in self.cranes])
        # the new model's reevings are settled at zero payout (or at the set-down's): the
        # measured payout at the (re)set is its reference (handing the model the absolute
        # payout after a hoist would pull metres of wire in one step)
        self._pay_ref = self._pay - self._lift.payout_m
        self._t = float(t_s)
        self._sample = self._lift.sample()
        self._support = carried
        self._support_target = carried
        self._static = self._static0 + self._share * carried

    @property
    def load_mass_kg(self) -> float:
        """Mass of the model's load [kg] (the measured one at the last :meth:`reset`, or the
        planned one where the load rested on its support)."""
        return float(self._lift.lift.geometry.load_mass_kg) if self._lift is not None \
            else float("nan")

    @property
    def supported(self) -> bool:
        """A support force carries part of the model's load (:meth:`reset` of a load resting
        on a barge or quay, or :meth:`carry`); the load's changes go through it."""
        return self._lift is not None and (self._support != 0.0 or self._support_target != 0.0)

    @property
    def resting(self) -> bool:
        """The model's load rests on its support: the support carries more than half of the
        load's weight (a load on a barge or quay before its lift-off or after its set-down;
        the small support force by which the model follows a free-hanging load's estimate
        is not this)."""
        return (self._lift is not None
                and self._support_target > 0.5 * self.load_mass_kg * self.cfg.gravity_m_per_s2)

    def set_friction(self, crane: str, mu_kin: float, mu_stat: float) -> None:
        """The crane's sheaves run with these friction factors [-] from now on, also after a
        :meth:`reset` (which rebuilds the model from the config)."""
        self._friction[crane] = (float(mu_kin), float(mu_stat))
        if self._lift is not None:
            self._lift.reevings[self.cranes.index(crane)].set_friction(mu_kin, mu_stat)

    def carry(self, hook_static_N: dict[str, float]) -> None:
        """Make the model carry these static hook loads [N] from the next :meth:`advance` on
        (ramped over it): the difference to the hung load acts as an upward external force on
        the load (as a barge's support does), so a load that grows while the winches run
        loads the model's falls and sheaves as it loads the real ones. Only the total of a
        dual lift can be followed (one load)."""
        if self._lift is None:
            return
        want = sum(float(hook_static_N.get(c, self._static[i]))
                   for i, c in enumerate(self.cranes))
        self._support_target = float(np.sum(self._static0)) - want

    def advance(self, t_s, vessel, payout_m) -> None:
        """Step to ``t_s``. Between two MRU samples the vessel follows a Hermite path through
        both samples: quintic through displacements, rates and accelerations when the MRU
        measures the accelerations (at both samples), else cubic through displacements and
        rates with the accelerations linear. A linear ramp of the displacements kinks the
        forcing at every sample and the stiff hoist system answers those kinks (measured:
        +10-15 % hook-load std at 10 Hz MRU); the quintic path also keeps the sheaves'
        stick-slip in step with the real one, which reacts to micrometres (see
        :func:`hoist_estimator.diagnosis.prediction.vessel_path`)."""
        dt = float(t_s) - self._t
        if dt <= 0.0 or self._lift is None:
            return
        measured = (vessel is not None
                    and bool(np.all(np.isfinite(np.asarray(vessel, dtype=float).reshape(9)[6:]))))
        v1 = self._vector(vessel, dt)
        v0 = self._presc
        pay1 = np.array([np.asarray(payout_m.get(c, self._pay[i]), dtype=float)
                         for i, c in enumerate(self.cranes)])
        pay0 = self._pay
        n = max(1, int(round(dt / self._lift.dt_s)))
        quintic = measured and self._accel_measured
        sgrid, basis = self._basis(n, quintic)
        path = np.empty((n + 1, 9))
        pay_path = np.empty((n + 1,) + pay0.shape)
        sup_path = np.empty(n + 1)
        _input_paths(dt, v0, v1, quintic, sgrid, basis[0], basis[1],
                     basis[2] if quintic else basis[1], pay0, pay1, self._pay_ref,
                     self._support, self._support_target, path, pay_path, sup_path)
        self._accel_measured = measured
        self._lift.run_inputs(path, pay_path, sup_path)
        self._support = self._support_target
        self._static = self._static0 + self._share * self._support
        self._sample = self._lift.sample()
        self._presc = v1
        self._pay = pay1
        self._t = float(t_s)

    def _basis(self, n: int, quintic: bool):
        """Hermite basis on n + 1 points of [0, 1] (cached): cubic (values, d/ds) or quintic
        (values, d/ds, d2/ds2) for the coefficients (x0, h v0, h^2 a0, h^2 a1, h v1, x1)."""
        key = (n, quintic)
        if key not in self._hermite:
            s = np.arange(n + 1) / n
            if quintic:
                h = np.stack([1 - 10 * s**3 + 15 * s**4 - 6 * s**5,
                              s - 6 * s**3 + 8 * s**4 - 3 * s**5,
                              0.5 * (s**2 - 3 * s**3 + 3 * s**4 - s**5),
                              0.5 * (s**3 - 2 * s**4 + s**5),
                              -4 * s**3 + 7 * s**4 - 3 * s**5,
                              10 * s**3 - 15 * s**4 + 6 * s**5])
                dh = np.stack([-30 * s**2 + 60 * s**3 - 30 * s**4,
                               1 - 18 * s**2 + 32 * s**3 - 15 * s**4,
                               0.5 * (2 * s - 9 * s**2 + 12 * s**3 - 5 * s**4),
                               0.5 * (3 * s**2 - 8 * s**3 + 5 * s**4),
                               -12 * s**2 + 28 * s**3 - 15 * s**4,
                               30 * s**2 - 60 * s**3 + 30 * s**4])
                ddh = np.stack([-60 * s + 180 * s**2 - 120 * s**3,
                                -36 * s + 96 * s**2 - 60 * s**3,
                                0.5 * (2 - 18 * s + 36 * s**2 - 20 * s**3),
                                0.5 * (6 * s - 24 * s**2 + 20 * s**3),
                                -24 * s + 84 * s**2 - 60 * s**3,
                                60 * s - 180 * s**2 + 120 * s**3])
                self._hermite[key] = (s, (h, dh, ddh))
            else:
                self._hermite[key] = (s, (
                    np.stack([2 * s**3 - 3 * s**2 + 1, s**3 - 2 * s**2 + s,
                              -2 * s**3 + 3 * s**2, s**3 - s**2]),
                    np.stack([6 * s**2 - 6 * s, 3 * s**2 - 4 * s + 1,
                              -6 * s**2 + 6 * s, 3 * s**2 - 2 * s])))
        return self._hermite[key]

    def output(self, crane: str) -> PlantOutput:
        i = self.cranes.index(crane)
        s = self._sample
        hoist = np.asarray(s.hoist_force_N).reshape(len(self.cranes), -1)[i]
        wire = np.asarray(s.measuring_wire_force_N).reshape(len(self.cranes), -1)[i]
        stuck = np.asarray(s.n_stuck).reshape(-1)[i]
        reeving = self._lift.reevings[i]
        return PlantOutput(self._t, float(hoist.sum()), wire.copy(),
                           float(np.asarray(s.hook_load_N).reshape(-1)[i]),
                           float(np.asarray(self._static).reshape(-1)[i]),
                           float(np.min(reeving.fall_tensions_N())),
                           bool(stuck >= reeving.topology.n_sheaves))


def _input_paths_reference(dt, v0, v1, quintic, sgrid, basis, pay0, pay1, pay_ref, support,
                           support_target):
    """The model's inputs over one tick as numpy expressions (the reference of
    :func:`_input_paths`): the vessel's Hermite path (n + 1, 9), the winch payouts
    (n + 1, n_cranes, n_winches) [m] and the load's support force (n + 1,) [N]."""
    n = sgrid.size - 1
    x0, r0, a0, x1, r1, a1 = v0[:3], v0[3:6], v0[6:], v1[:3], v1[3:6], v1[6:]
    path = np.empty((n + 1, 9))
    if quintic:
        h, dh, ddh = basis
        coef = (x0, dt * r0, dt * dt * a0, dt * dt * a1, dt * r1, x1)
        path[:, :3] = sum(np.outer(h[k], coef[k]) for k in range(6))
        path[:, 3:6] = sum(np.outer(dh[k], coef[k]) for k in range(6)) / dt
        path[:, 6:] = sum(np.outer(ddh[k], coef[k]) for k in range(6)) / (dt * dt)
    else:
        hb, db = basis
        path[:, :3] = np.outer(hb[0], x0) + np.outer(hb[1], dt * r0) + np.outer(hb[2], x1) \
            + np.outer(hb[3], dt * r1)
        path[:, 3:6] = (np.outer(db[0], x0) + np.outer(db[2], x1)) / dt \
            + np.outer(db[1], r0) + np.outer(db[3], r1)
        path[:, 6:] = np.outer(1 - sgrid, a0) + np.outer(sgrid, a1)
    path[0] = v0  # the model's current vessel motion, exactly
    pay_path = ((1 - sgrid)[:, None, None] * pay0[None] + sgrid[:, None, None] * pay1[None]
                - pay_ref[None])
    sup_path = (1 - sgrid) * support + sgrid * support_target
    return path, pay_path, sup_path


@njit(cache=True)
def _input_paths(dt, v0, v1, quintic, sgrid, b0, b1, b2, pay0, pay1, pay_ref, support,
                 support_target, path, pay_path, sup_path):  # pragma: no cover - numba
    """:func:`_input_paths_reference` into ``path``, ``pay_path``, ``sup_path`` with the same
    operations in the same order (the same bits). Quintic: ``b0, b1, b2`` the basis values
    and its first and second derivatives (6, n + 1) for the coefficients
    ``(x0, dt r0, dt^2 a0, dt^2 a1, dt r1, x1)``,
    ``x(s) = sum_k h_k(s) coef_k``, ``x' = sum_k h_k' coef_k / dt``,
    ``x'' = sum_k h_k'' coef_k / dt^2``; cubic: ``b0, b1`` (4, n + 1) for
    ``(x0, dt r0, x1, dt r1)``, the accelerations linear in s."""
    n1 = sgrid.size
    dt2 = dt * dt
    coef = np.empty((6, 3))
    for d in range(3):
        coef[0, d] = v0[d]
        coef[1, d] = dt * v0[3 + d]
        coef[2, d] = dt2 * v0[6 + d]
        coef[3, d] = dt2 * v1[6 + d]
        coef[4, d] = dt * v1[3 + d]
        coef[5, d] = v1[d]
    for j in range(n1):
        s = sgrid[j]
        for d in range(3):
            if quintic:
                x = 0.0
                r = 0.0
                a = 0.0
                for k in range(6):
                    x = x + b0[k, j] * coef[k, d]
                    r = r + b1[k, j] * coef[k, d]
                    a = a + b2[k, j] * coef[k, d]
                path[j, d] = x
                path[j, 3 + d] = r / dt
                path[j, 6 + d] = a / dt2
            else:
                path[j, d] = (b0[0, j] * v0[d] + b0[1, j] * coef[1, d] + b0[2, j] * v1[d]
                              + b0[3, j] * coef[4, d])
                path[j, 3 + d] = ((b1[0, j] * v0[d] + b1[2, j] * v1[d]) / dt
                                  + b1[1, j] * v0[3 + d] + b1[3, j] * v1[3 + d])
                path[j, 6 + d] = (1 - s) * v0[6 + d] + s * v1[6 + d]
        for c in range(pay0.shape[0]):
            for w in range(pay0.shape[1]):
                pay_path[j, c, w] = (1 - s) * pay0[c, w] + s * pay1[c, w] - pay_ref[c, w]
        sup_path[j] = (1 - s) * support + s * support_target
    for i in range(9):
        path[0, i] = v0[i]


PLANTS = ("coupled", "reeving")


def make_plant(cfg: Config, cranes, kind: str = "coupled"):
    """The estimator's plant by name: ``coupled`` (default; vessel motion imposed, one or two
    cranes sharing the load) or ``reeving`` (each crane's reeving alone, vessel at rest)."""
    from hoist_estimator.errors import InputError
    from hoist_estimator.estimation.plant import ReevingPlant

    if kind == "coupled":
        if not 1 <= len(cranes) <= 2:
            raise InputError(f"the coupled plant takes one or two cranes, got {len(cranes)}")
        return CoupledPlant(cfg, cranes)
    if kind == "reeving":
        return ReevingPlant(cfg, cranes)
    raise InputError(f"unknown plant {kind!r}: use {' or '.join(PLANTS)}")
