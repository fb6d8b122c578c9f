"""The catalogue of candidate effects: what each adds to the model, its parameters, their range.

Every effect of DESIGN.md ("Effects") is a :class:`Candidate` with

* ``params``: the parameters the diagnosis fits, each with its unit, a physical range and a
  starting value (:class:`Param`); the ranges are also the ranges the tests and the study draw
  hidden effects from (``draw``);
* ``apply(cfg, values)``: the config with the effect enabled and those values set (the model
  extension is the effect's implementation in :mod:`hoist_estimator.physics` /
  :mod:`hoist_estimator.simulation.sensors`, switched on by ``effects.enabled``);
* ``rerun``: whether a change of the parameters needs a new model run (``sensor_dynamics`` and
  ``pin_calibration`` act on the pin signal after the model, so they are fitted on the
  baseline's predicted pins without re-running it).

Parameter ranges (and why)
--------------------------
``sheave_friction``
    ``mu_kin`` 0.10-0.40 [-] (thesis 4.7 tuned 0.261); ``mu_stat = 2.0 mu_kin`` (the thesis's
    ratio 0.524 / 0.261 is kept: one parameter).
``nonlinear_wire_stiffness``
    ``ea0_N`` 0.9e8-1.6e8 [N], the EA of a slack-settled rope; EA(eps) = c1 + c2 eps + c3 eps^2
    rises to the config's 2.0e8 N plateau at eps = 0.5 % with zero slope there (c1 = ea0,
    c2 = 2 d / 0.005, c3 = -d / 0.005^2 with d = 2.0e8 - ea0; the config's 1.2e8 N is this
    family's member).
``block_rotation``
    ``pin_lever_arm_m`` 0.8-3.0 [m] (equalizer offset) and ``block_inertia_kg_m2``
    0.7e6-6e6 [kg m^2] (236 t block, radius of gyration 1.7-5 m).
``sensor_dynamics``
    ``time_constant_s`` 0.1-1.0 [s] (pin amplifier low-pass), ``latency_s`` 0-0.4 [s].
``pin_calibration``
    ``sensor_id`` 1 or 2 (discrete: each is fitted), ``scale`` 0.97-1.03 [-], ``offset_N``
    -20 kN-+20 kN (about +-3 % of a 700 kN pin). A hidden effect is drawn with |scale - 1|
    >= 1 % or |offset| >= 7 kN (smaller ones are inside the friction's own scatter).
``wire_damping``
    ``log_decrement_factor`` 0.25-4 [-] (hidden: below 0.5 or above 2).
``boom_flexibility``
    ``boom_wire_ea_N`` 1.0e8-3.0e8 [N] per part (the other boom-wire data from the config).
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Callable, Mapping

import numpy as np

from hoist_estimator.io.config import EFFECT_NAMES, Config

__all__ = ["Param", "Candidate", "CATALOGUE", "candidate", "with_effect", "set_effect_params",
           "draw_hidden"]


@dataclass(frozen=True)
class Param:
    """A fitted parameter of a candidate effect.

    Attributes
    ----------
    name : str
        Name in the fitted ``params`` of the report (with its unit suffix).
    lo, hi : float
        Physical range (the fit's bounds).
    start : float
        Starting value of the fit (the config's nominal where it is inside the range).
    log : bool
        Fit and draw on a log scale (ranges spanning a factor > 3).
    hidden_exclude : (float, float) or None
        Magnitudes in this open interval are not drawn for a hidden effect (too close to the
        effect being absent to be a meaningful test case).
    """

    name: str
    lo: float
    hi: float
    start: float
    log: bool = False
    hidden_exclude: tuple[float, float] | None = None


@dataclass(frozen=True)
class Candidate:
    """One effect of the catalogue (see the module docstring)."""

    name: str
    params: tuple[Param, ...]
    rerun: bool
    setter: Callable[[Config, Mapping[str, float]], Config]
    discrete: Mapping[str, tuple[int, ...]] = dataclasses.field(default_factory=dict)
    #: Testable only in a bag whose hook load changes (a lift-off or set-down): the effect
    #: does not reach the pins of a free-hanging load (the workflow's ``min_load_range``).
    needs_load_change: bool = False

    def apply(self, cfg: Config, values: Mapping[str, float]) -> Config:
        """``cfg`` with this effect enabled and ``values`` (by :attr:`Param.name`) set."""
        enabled = list(cfg.effects.enabled)
        if self.name not in enabled:
            enabled.append(self.name)
            # the effect's name is the catalogue's (valid); the rest of ``cfg`` is not
            # validated again: a recalibrated friction may lie beyond the config file's
            # bounds (mu_stat above 1 at x2 the thesis friction) and still run
            cfg = dataclasses.replace(cfg, effects=dataclasses.replace(
                cfg.effects, enabled=tuple(enabled)))
        return self.setter(cfg, values)

    def nominal(self) -> dict[str, float]:
        """The starting values."""
        return {p.name: p.start for p in self.params}


def set_effect_params(cfg: Config, name: str, **changes) -> Config:
    """``cfg`` with the fields ``changes`` of effect ``name``'s section replaced (the effect's
    enabling untouched)."""
    sub = dataclasses.replace(getattr(cfg.effects, name), **changes)
    return dataclasses.replace(cfg, effects=dataclasses.replace(cfg.effects, **{name: sub}))


def _friction(cfg, v):
    mu = float(v["mu_kin"])
    return set_effect_params(cfg, "sheave_friction", mu_kin=mu, mu_stat=2.0 * mu)


_EA_PLATEAU_N, _EPS_PLATEAU = 2.0e8, 0.005


def _stiffness(cfg, v):
    ea0 = float(v["ea0_N"])
    d = _EA_PLATEAU_N - ea0
    return set_effect_params(cfg, "nonlinear_wire_stiffness",
                             ea_poly_N=(ea0, 2.0 * d / _EPS_PLATEAU, -d / _EPS_PLATEAU ** 2))


def _block(cfg, v):
    return set_effect_params(cfg, "block_rotation", pin_lever_arm_m=float(v["pin_lever_arm_m"]),
                             block_inertia_kg_m2=float(v["block_inertia_kg_m2"]))


def _sensor(cfg, v):
    return set_effect_params(cfg, "sensor_dynamics", time_constant_s=float(v["time_constant_s"]),
                             latency_s=float(v["latency_s"]))


def _calibration(cfg, v):
    return set_effect_params(cfg, "pin_calibration", sensor_id=int(v.get("sensor_id", 1)),
                             scale=float(v["scale"]), offset_N=float(v["offset_N"]))


def _damping(cfg, v):
    return set_effect_params(cfg, "wire_damping",
                             log_decrement_factor=float(v["log_decrement_factor"]))


def _boom(cfg, v):
    return set_effect_params(cfg, "boom_flexibility", boom_wire_ea_N=float(v["boom_wire_ea_N"]))


CATALOGUE: dict[str, Candidate] = {c.name: c for c in (
    Candidate("sheave_friction", (Param("mu_kin", 0.10, 0.40, 0.26),), True, _friction),
    Candidate("nonlinear_wire_stiffness", (Param("ea0_N", 0.9e8, 1.6e8, 1.2e8),), True,
              _stiffness, needs_load_change=True),
    Candidate("block_rotation", (Param("pin_lever_arm_m", 0.8, 3.0, 1.5, log=True),
                                 Param("block_inertia_kg_m2", 0.7e6, 6e6, 2e6, log=True)),
              True, _block),
    Candidate("sensor_dynamics", (Param("time_constant_s", 0.1, 1.0, 0.3, log=True),
                                  Param("latency_s", 0.0, 0.4, 0.1)), False, _sensor),
    Candidate("pin_calibration", (Param("scale", 0.97, 1.03, 1.0, hidden_exclude=(0.99, 1.01)),
                                  Param("offset_N", -20e3, 20e3, 0.0,
                                        hidden_exclude=(-7e3, 7e3))),
              False, _calibration, discrete={"sensor_id": (1, 2)}),
    Candidate("wire_damping", (Param("log_decrement_factor", 0.25, 4.0, 1.0, log=True,
                                     hidden_exclude=(0.5, 2.0)),), True, _damping),
    Candidate("boom_flexibility", (Param("boom_wire_ea_N", 1.0e8, 3.0e8, 2.0e8, log=True),),
              True, _boom),
)}
assert tuple(CATALOGUE) == EFFECT_NAMES


def candidate(name: str) -> Candidate:
    """The catalogue entry of effect ``name`` (ValueError naming the known ones otherwise)."""
    if name not in CATALOGUE:
        raise ValueError(f"unknown effect {name!r}; known: {', '.join(CATALOGUE)}")
    return CATALOGUE[name]


def with_effect(cfg: Config, name: str, values: Mapping[str, float] | None = None) -> Config:
    """``cfg`` with effect ``name`` enabled and ``values`` (default: the nominal) set."""
    c = candidate(name)
    return c.apply(cfg, {**c.nominal(), **dict(values or {})})


def draw_hidden(name: str, rng: np.random.Generator) -> dict[str, float]:
    """Draw the parameters of a hidden effect uniformly (log-uniformly for ``log`` params)
    from the catalogue's range, outside ``hidden_exclude`` (for ``pin_calibration`` one of
    scale or offset is drawn outside its exclusion, the other anywhere in range)."""
    c = candidate(name)
    out: dict[str, float] = {}
    strong = int(rng.integers(len(c.params))) if name == "pin_calibration" else None
    for k, p in enumerate(c.params):
        while True:
            u = rng.uniform()
            x = (math.exp(math.log(p.lo) + u * (math.log(p.hi) - math.log(p.lo))) if p.log
                 else p.lo + u * (p.hi - p.lo))
            ex = p.hidden_exclude
            if ex is None or (strong is not None and k != strong) or not ex[0] < x < ex[1]:
                break
        out[p.name] = x
    for key, choices in c.discrete.items():
        out[key] = float(choices[int(rng.integers(len(choices)))])
    return out
