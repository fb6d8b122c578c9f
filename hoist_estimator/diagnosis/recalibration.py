"""Recalibration: the baseline's own effects tested for wrong numbers, beside the missing ones.

On a real vessel the commoner disagreement between model and pins is an effect the model has
with the wrong parameters (the sheaves' friction of the config, not the crane's). Every
effect the baseline has enabled is a parameter *group* (:class:`Group`) that the workflow
(:func:`~hoist_estimator.diagnosis.workflow.diagnose`) treats like a missing-effect
candidate, in the same rounds, with the same three stages and thresholds:

1. Signature: the footprint of the group's parameters moved off their current values (the
   probes below) against the current model, on the fit part; it fires on the score test and
   the explained share of the residual power, as a missing effect's does.
2. Fit on the fit part (the workflow's fitters: a zooming grid for one parameter, Nelder-Mead
   for two, least squares for a pin's scale and offset), over the range below around the
   baseline's value.
3. Held-out judgement: the BIC change with the residual's effective sample count, the
   relative and absolute gap shrink. For ``wire_damping`` (phase-free: its footprint is the
   size of the stick-slip's unpredictable phase, README "Known gaps") a shrink of the
   spectral gap by the same share and absolute drop counts as well.

The best step of a round, a recalibration or an added effect, is taken; a recalibrated group
is refitted with every effect added after it, as the added effects are.

Groups and ranges (relative to the baseline's value ``x0``)
-----------------------------------------------------------
``sheave_friction``
    ``friction_scale`` k, 0.2-5 (log): mu_kin = k mu_kin0, mu_stat = k mu_stat0 (the
    config's ratio kept, as the estimator's friction learning does). In a bag with winch
    operations the estimator's own identification
    (:func:`~hoist_estimator.estimation.friction_fit.calibrate_crane`, the steps the
    operations leave) is run first and its k is one of the fit's grid points, so that
    the diagnosis and ``calibrate`` agree where both apply.
``nonlinear_wire_stiffness``
    ``ea0_N`` 0.7-1.4 x0 on the catalogue's family (EA rises to the 2.0e8 N plateau at 0.5 %
    strain); tested only in a bag whose hook load changes by ``min_load_range`` (a lift-off
    or set-down: a free-hanging load does not carry the rope's stiffness to the pins).
``block_rotation``
    ``pin_lever_arm_m`` 0.5-2 x0 and ``block_inertia_kg_m2`` 0.25-4 x0 (log).
``sensor_dynamics``
    ``time_constant_s`` 0.25-4 x0 (log) and ``latency_s`` 0 - max(0.4, 2 x0) s.
``pin_calibration``
    ``scale`` 0.97-1.03 and ``offset_N`` +-20 kN of the pin that fits best (the catalogue's).
``wire_damping``
    ``log_decrement_factor`` 0.2-5 x0 (log).
``boom_flexibility``
    ``boom_wire_ea_N`` 0.5-2 x0 (log).

The JSON of a recalibration step (``recalibrated``) gives the group's parameters before and
after in the config's own terms (``mu_kin``, ``mu_stat``, ``ea0_N``, ...), the held-out gap
before and after and the evidence; :func:`parameters_file` turns the final friction into
the parameters file that ``replay --params`` and the node's ``params_file`` read.
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Callable, Mapping

import numpy as np

from hoist_estimator.diagnosis.catalogue import CATALOGUE, Param, set_effect_params
from hoist_estimator.io.config import Config
from hoist_estimator.simulation.recording import Recording

__all__ = ["Group", "groups_for", "calibrated_friction_scale", "parameters_file",
           "PHASE_FREE", "PARAMS_LOG_SIGMA"]

#: Effects whose parameters are judged by the spectral gap too (module docstring, stage 3).
PHASE_FREE = frozenset({"wire_damping"})

#: 1-sigma of ln(mu_kin) written to the parameters file for a friction the diagnosis fitted
#: [-]: the fit's grid ends at 2.7 % steps of the scale, and the study's friction errors are
#: of that order (README, "Recalibration study").
PARAMS_LOG_SIGMA = 0.05


@dataclass(frozen=True)
class Group:
    """A parameter group of an effect the model has (module docstring).

    It has the attributes the workflow's fitters read from a
    :class:`~hoist_estimator.diagnosis.catalogue.Candidate` (``name``, ``params``, ``rerun``,
    ``discrete``, ``apply``, ``nominal``), and ``physical(cfg)``: the group's values in the
    config's terms, as reported.
    """

    name: str
    params: tuple[Param, ...]
    rerun: bool
    setter: Callable[[Config, Mapping[str, float]], Config]
    physical: Callable[[Config], dict[str, float]]
    probes: tuple[dict[str, float], ...]
    discrete: Mapping[str, tuple[int, ...]] = field(default_factory=dict)
    needs_load_change: bool = False
    #: Gives the unit-range points the one-parameter fit evaluates besides its grid (the
    #: friction that ``calibrate``'s identification gives); called once, when the fit first
    #: asks (the identification replays the bag's operations: it costs what a few model
    #: runs do, spent only on a group whose signature fired).
    seeder: Callable[[], tuple[float, ...]] | None = None
    _seeds: dict = field(default_factory=dict, compare=False, repr=False)

    @property
    def seeds(self) -> tuple[float, ...]:
        if "u" not in self._seeds:
            self._seeds["u"] = tuple(self.seeder()) if self.seeder is not None else ()
        return self._seeds["u"]

    @property
    def seeded(self) -> bool:
        """Whether :attr:`seeds` was asked for (so the evidence may report it)."""
        return "u" in self._seeds

    @property
    def phase_free(self) -> bool:
        return self.name in PHASE_FREE

    def apply(self, cfg: Config, values: Mapping[str, float]) -> Config:
        """``cfg`` with this group's parameters set to ``values``."""
        return self.setter(cfg, values)

    def nominal(self) -> dict[str, float]:
        """The baseline's values (the starting point of the fit)."""
        return {p.name: p.start for p in self.params}


def _rel(name: str, x0: float, lo: float, hi: float, log: bool = True) -> Param:
    return Param(name, lo * x0, hi * x0, x0, log=log)


def _friction_group(cfg: Config) -> Group:
    f = cfg.effects.sheave_friction
    mk0, ms0 = float(f.mu_kin), float(f.mu_stat)

    def setter(c, v):
        k = float(v["friction_scale"])
        return set_effect_params(c, "sheave_friction", mu_kin=k * mk0, mu_stat=k * ms0)

    def physical(c):
        g = c.effects.sheave_friction
        return {"mu_kin": float(g.mu_kin), "mu_stat": float(g.mu_stat)}

    return Group("sheave_friction", (Param("friction_scale", 0.2, 5.0, 1.0, log=True),), True,
                 setter, physical, ({"friction_scale": 0.6}, {"friction_scale": 1.6}))


def _stiffness_group(cfg: Config) -> Group:
    ea0 = float(cfg.effects.nonlinear_wire_stiffness.ea_poly_N[0])
    cat = CATALOGUE["nonlinear_wire_stiffness"]
    return Group("nonlinear_wire_stiffness", (_rel("ea0_N", ea0, 0.7, 1.4, log=False),), True,
                 cat.setter,
                 lambda c: {"ea0_N": float(c.effects.nonlinear_wire_stiffness.ea_poly_N[0])},
                 ({"ea0_N": 0.85 * ea0}, {"ea0_N": 1.15 * ea0}), needs_load_change=True)


def _block_group(cfg: Config) -> Group:
    b = cfg.effects.block_rotation
    arm, inertia = float(b.pin_lever_arm_m), float(b.block_inertia_kg_m2)
    return Group("block_rotation", (_rel("pin_lever_arm_m", arm, 0.5, 2.0),
                                    _rel("block_inertia_kg_m2", inertia, 0.25, 4.0)), True,
                 CATALOGUE["block_rotation"].setter,
                 lambda c: {"pin_lever_arm_m": float(c.effects.block_rotation.pin_lever_arm_m),
                            "block_inertia_kg_m2":
                                float(c.effects.block_rotation.block_inertia_kg_m2)},
                 tuple({"pin_lever_arm_m": arm * a, "block_inertia_kg_m2": inertia * i}
                       for a, i in ((1.0, 0.5), (1.0, 2.0), (0.7, 1.0), (1.4, 1.0))))


def _sensor_group(cfg: Config) -> Group:
    s = cfg.effects.sensor_dynamics
    tau, lat = float(s.time_constant_s), float(s.latency_s)
    tau_param = (_rel("time_constant_s", tau, 0.25, 4.0) if tau > 0
                 else Param("time_constant_s", 0.02, 2.0, 0.02, log=True))
    return Group("sensor_dynamics",
                 (tau_param, Param("latency_s", 0.0, max(0.4, 2.0 * lat), lat)), False,
                 CATALOGUE["sensor_dynamics"].setter,
                 lambda c: {"time_constant_s": float(c.effects.sensor_dynamics.time_constant_s),
                            "latency_s": float(c.effects.sensor_dynamics.latency_s)},
                 tuple({"time_constant_s": t, "latency_s": l}
                       for t, l in ((tau_param.start * 0.6, lat), (tau_param.start * 1.6, lat),
                                    (tau_param.start, lat + 0.1),
                                    (tau_param.start, max(lat - 0.1, 0.0)))))


def _calibration_group(cfg: Config) -> Group:
    cat = CATALOGUE["pin_calibration"]
    return Group("pin_calibration", cat.params, False, cat.setter,
                 lambda c: {"sensor_id": float(c.effects.pin_calibration.sensor_id),
                            "scale": float(c.effects.pin_calibration.scale),
                            "offset_N": float(c.effects.pin_calibration.offset_N)},
                 (), discrete=cat.discrete)


def _damping_group(cfg: Config) -> Group:
    f0 = float(cfg.effects.wire_damping.log_decrement_factor)
    return Group("wire_damping", (_rel("log_decrement_factor", f0, 0.2, 5.0),), True,
                 CATALOGUE["wire_damping"].setter,
                 lambda c: {"log_decrement_factor":
                            float(c.effects.wire_damping.log_decrement_factor)},
                 ({"log_decrement_factor": 0.5 * f0}, {"log_decrement_factor": 2.0 * f0}))


def _boom_group(cfg: Config) -> Group:
    ea = float(cfg.effects.boom_flexibility.boom_wire_ea_N)
    return Group("boom_flexibility", (_rel("boom_wire_ea_N", ea, 0.5, 2.0),), True,
                 CATALOGUE["boom_flexibility"].setter,
                 lambda c: {"boom_wire_ea_N": float(c.effects.boom_flexibility.boom_wire_ea_N)},
                 ({"boom_wire_ea_N": 0.7 * ea}, {"boom_wire_ea_N": 1.4 * ea}))


_BUILDERS = {"sheave_friction": _friction_group,
             "nonlinear_wire_stiffness": _stiffness_group,
             "block_rotation": _block_group, "sensor_dynamics": _sensor_group,
             "pin_calibration": _calibration_group, "wire_damping": _damping_group,
             "boom_flexibility": _boom_group}


def groups_for(cfg: Config, rec: Recording | None = None) -> list[Group]:
    """The parameter groups of the effects ``cfg`` has enabled, in the catalogue's order.
    With ``rec`` (the bag), the friction group gets the estimator's identification from the
    bag's winch operations as a seed of its fit (:func:`calibrated_friction_scale`)."""
    out = []
    for name in CATALOGUE:
        if name not in cfg.effects.enabled:
            continue
        g = _BUILDERS[name](cfg)
        if name == "sheave_friction" and rec is not None:
            g = dataclasses.replace(g, seeder=_friction_seeder(cfg, rec, g.params[0]))
        out.append(g)
    return out


def _friction_seeder(cfg: Config, rec: Recording, p: Param) -> Callable[[], tuple[float, ...]]:
    def seeds() -> tuple[float, ...]:
        k = calibrated_friction_scale(cfg, rec)
        if k is None:
            return ()
        u = (math.log(k) - math.log(p.lo)) / (math.log(p.hi) - math.log(p.lo))
        return (u,) if 0.0 < u < 1.0 else ()
    return seeds


def calibrated_friction_scale(cfg: Config, rec: Recording) -> float | None:
    """The friction scale (fitted mu_kin over the config's) that the estimator's friction
    identification (:func:`~hoist_estimator.estimation.friction_fit.calibrate_crane`, the
    steps of the bag's winch operations) gives, the geometric mean over the cranes with a
    fit; None in a bag without operations (free hanging) or where it cannot fit."""
    from hoist_estimator.estimation.friction_fit import calibrate_crane

    mk0 = float(cfg.effects.sheave_friction.mu_kin)
    if mk0 <= 0:
        return None
    logs = []
    for crane in sorted({p.crane for p in rec.pins if np.asarray(p.t_s).size}):
        if crane not in cfg.cranes:
            continue
        try:
            cal = calibrate_crane(cfg, rec, crane)
        except Exception:  # no operations, no steps: nothing to seed the fit with
            continue
        if math.isfinite(cal.mu_kin) and cal.mu_kin > 0:
            logs.append(math.log(cal.mu_kin / mk0))
    return math.exp(float(np.mean(logs))) if logs else None


def parameters_file(cfg: Config, cranes, source: str = "diagnose",
                    log_sigma: float = PARAMS_LOG_SIGMA, operations: int = 0):
    """The learned-parameters file's contents
    (:class:`~hoist_estimator.estimation.crane_parameters.CraneParameters`) for the friction
    of ``cfg`` (the diagnosis's final model), the same for each of ``cranes``; empty when the
    model has no ``sheave_friction``. Only the friction has a place in that file so far."""
    from hoist_estimator.estimation.crane_parameters import CraneParameters, LearnedFriction

    if "sheave_friction" not in cfg.effects.enabled:
        return CraneParameters({}, source)
    f = cfg.effects.sheave_friction
    fr = LearnedFriction(float(f.mu_kin), float(f.mu_stat), float(log_sigma), int(operations))
    return CraneParameters({str(c): fr for c in cranes}, source)
