"""Test cases of the diagnosis: bags with a hidden effect, drawn at random from documented ranges.

A case is a simulated lift (:func:`~hoist_estimator.simulation.scenarios.simulate_lift`)
whose truth runs the baseline's effects plus the hidden ones, and the baseline the
diagnosis starts from (the config's effects less the hidden ones). Drawn per case:

=====================  =====================================================================
scenario               ``free_hanging`` (the waves fade in over 30 s from rest), dual lift;
                       for a hidden ``nonlinear_wire_stiffness`` ``quay_lift`` (see below);
                       ``crane_ops`` on request (``scenario``: hoists and lowers of 1 m at
                       0.1 m/s every 60 s from 36 s on)
duration               ``duration_s`` (default 360 s)
sea state              Hs uniform 1.5-3.0 m, Tp uniform 8-12 s, gamma 3.3, heading uniform
                       120-180 deg (bow-quartering to head seas); ``quay_lift``: a sheltered
                       harbour, Hs uniform 0.05-0.15 m, Tp uniform 4-6 s
load                   the config's lift plan (``load.mass_t``)
hidden effect values   :func:`~hoist_estimator.diagnosis.catalogue.draw_hidden` (the
                       catalogue's ranges)
seeds                  the case seed sets the draw, the wave phases and the pin noise
=====================  =====================================================================

Why a quay lift for a hidden nonlinear stiffness: while the load hangs free its heave mode on
the hoist wires (0.87 s at 6000 t, ``hoist-estimator modes``) lies far above the wave band,
so the hook load follows the vessel quasi-statically and hardly depends on the rope's
stiffness: the effect changed the pins of free-hanging bags by 2 % of their noise at 6000 t,
and at 1500-2500 t (0.1-0.15 % strain, EA 15-35 % below the plateau) it was named in 4 of 10
cases (an earlier study). When the winches lift a landed load off, the hook load follows the
payout through the rope's stiffness from the landed tension up to the weight, across the
whole strain range where EA(eps) differs from the linear rope: that is where an engineer
would look for it. The quay does not move with the waves; a crane vessel lifts off a fixed
support only in sheltered water (at Hs 0.5 m the boom tips heave centimetres against the
landed load and the rope goes slack), hence the harbour sea state.
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from hoist_estimator.diagnosis.catalogue import draw_hidden, with_effect
from hoist_estimator.io.config import Config, replace_effects
from hoist_estimator.simulation.recording import Recording
from hoist_estimator.simulation.scenarios import LiftScenario, SeaState, simulate_lift

__all__ = ["Case", "draw_case", "case_configs", "simulate_case", "RecalCase", "RECAL_RANGES",
           "DRIFT_RANGE_N", "draw_recal_case", "recal_case_configs", "add_pin_drift",
           "simulate_recal_case"]


@dataclass(frozen=True)
class Case:
    """One drawn case.

    Attributes
    ----------
    hidden : tuple of str
        Effects in the truth that the baseline lacks (empty: a control).
    values : dict
        Their drawn parameters, by effect.
    baseline : tuple of str
        The baseline's effects.
    load_t : float
        Load mass of truth and baseline [t].
    scenario : LiftScenario
    seed : int
    """

    hidden: tuple[str, ...]
    values: dict
    baseline: tuple[str, ...]
    load_t: float
    scenario: LiftScenario
    seed: int

    def describe(self) -> str:
        sea = self.scenario.sea
        eff = "; ".join(f"{n} " + ", ".join(f"{k} {v:.4g}" for k, v in self.values[n].items())
                        for n in self.hidden) or "control"
        return (f"seed {self.seed}: {eff}; Hs {sea.hs_m:.2f} m Tp {sea.tp_s:.1f} s, "
                f"load {self.load_t:.0f} t")


def draw_case(cfg: Config, hidden: tuple[str, ...] | list[str], seed: int, *,
              duration_s: float = 360.0, scenario: str | None = None) -> Case:
    """Draw a case with these hidden effects (``()``: a control) from the ranges above.

    ``scenario`` ``"free_hanging"``, ``"quay_lift"`` or ``"crane_ops"`` overrides the table's
    choice (e.g. a quay-lift control)."""
    if scenario not in (None, "free_hanging", "quay_lift", "crane_ops"):
        raise ValueError(f"scenario must be free_hanging, quay_lift or crane_ops, "
                         f"got {scenario!r}")
    rng = np.random.default_rng(int(seed))
    hidden = tuple(hidden)
    values = {name: draw_hidden(name, rng) for name in hidden}
    load = float(cfg.load.mass_t)
    if scenario is None:
        scenario = "quay_lift" if "nonlinear_wire_stiffness" in hidden else "free_hanging"
    quay = scenario == "quay_lift"
    if quay:
        sea = SeaState(hs_m=float(rng.uniform(0.05, 0.15)), tp_s=float(rng.uniform(4.0, 6.0)),
                       gamma=3.3, heading_rad=math.radians(float(rng.uniform(120.0, 180.0))))
    else:
        sea = SeaState(hs_m=float(rng.uniform(1.5, 3.0)), tp_s=float(rng.uniform(8.0, 12.0)),
                       gamma=3.3, heading_rad=math.radians(float(rng.uniform(120.0, 180.0))))
    sc = LiftScenario(name=scenario, duration_s=duration_s,
                      sea=sea, seed=int(rng.integers(2 ** 31)))
    baseline = tuple(e for e in cfg.effects.enabled if e not in hidden)
    return Case(hidden, values, baseline, load, sc, int(seed))


def case_configs(cfg: Config, case: Case) -> tuple[Config, Config]:
    """(truth, baseline) configs of a case."""
    base = replace_effects(cfg, case.baseline)
    base = dataclasses.replace(base, load=dataclasses.replace(base.load, mass_t=case.load_t))
    truth = base
    for name in case.hidden:
        truth = with_effect(truth, name, case.values[name])
    return truth, base


def simulate_case(cfg: Config, case: Case) -> tuple[Recording, Config]:
    """The case's bag (in memory) and the baseline config to diagnose it with."""
    truth, base = case_configs(cfg, case)
    rec, _ = simulate_lift(truth, case.scenario)
    return rec, base


# ---------------------------------------------------------------------------------------------
# recalibration cases: an effect the baseline has, with the wrong numbers
# ---------------------------------------------------------------------------------------------

#: The parameter groups a recalibration case puts off, with the truth's factor (or, for
#: ``ea0``, relative change) range and the magnitudes not drawn (too close to the baseline to
#: be a meaningful case): ``(effect, lo, hi, excluded (lo, hi), log)``.
RECAL_RANGES = {
    "friction": ("sheave_friction", 0.4, 2.5, (0.8, 1.25), True),
    "ea0": ("nonlinear_wire_stiffness", -0.20, 0.20, (-0.05, 0.05), False),
    "damping": ("wire_damping", 0.3, 3.0, (0.67, 1.5), True),
    "sensor_tau": ("sensor_dynamics", 0.5, 2.0, (0.8, 1.25), True),
}

#: Range of the slow pin drift of an ``unexplained`` case [N]: its end value, 2-5 % of a
#: 735 kN pin reading.
DRIFT_RANGE_N = (15e3, 40e3)


@dataclass(frozen=True)
class RecalCase:
    """A recalibration case: the truth is the baseline with ``offsets`` applied (a factor per
    group, for ``ea0`` a relative change), and optionally a slow drift added to one pin.

    Attributes
    ----------
    offsets : dict
        Group name (:data:`RECAL_RANGES`) -> the truth's factor or change.
    baseline : tuple of str
    scenario : LiftScenario
    seed : int
    drift : tuple (crane, sensor_id, end value [N], shape) or None
        ``shape`` "ramp" (linear from 0 at the start) or "bend" (a half sine: up and back).
    """

    offsets: dict
    baseline: tuple[str, ...]
    scenario: LiftScenario
    seed: int
    drift: tuple | None = None

    def describe(self) -> str:
        sea = self.scenario.sea
        off = ", ".join(f"{g} x{v:.3g}" if RECAL_RANGES[g][4] else f"{g} {100 * v:+.1f} %"
                        for g, v in self.offsets.items()) or "control"
        dr = (f"; drift {self.drift[0]}/{self.drift[1]} {self.drift[2] / 1e3:.0f} kN "
              f"{self.drift[3]}" if self.drift else "")
        return (f"seed {self.seed}: {off}{dr}; {self.scenario.name} Hs {sea.hs_m:.2f} m "
                f"Tp {sea.tp_s:.1f} s")


def _draw_offset(group: str, rng: np.random.Generator) -> float:
    _, lo, hi, ex, log = RECAL_RANGES[group]
    while True:
        u = rng.uniform()
        x = math.exp(math.log(lo) + u * (math.log(hi) - math.log(lo))) if log \
            else lo + u * (hi - lo)
        if not ex[0] < x < ex[1]:
            return float(x)


def draw_recal_case(cfg: Config, groups: tuple[str, ...] | list[str], seed: int, *,
                    scenario: str = "free_hanging", duration_s: float = 360.0,
                    drift: bool = False) -> RecalCase:
    """Draw a recalibration case: the config's effects plus those of ``groups`` are the
    baseline (their config values), the truth has each group off by a factor drawn from
    :data:`RECAL_RANGES`; ``drift`` adds a slow drift (:data:`DRIFT_RANGE_N`, a ramp or a
    half sine over the bag) to a random pin, which no catalogue effect makes. Sea state as
    :func:`draw_case` (``quay_lift``: the harbour)."""
    rng = np.random.default_rng(int(seed) + 7919)
    offsets = {g: _draw_offset(g, rng) for g in groups}
    baseline = list(cfg.effects.enabled)
    for g in groups:
        if RECAL_RANGES[g][0] not in baseline:
            baseline.append(RECAL_RANGES[g][0])
    base = draw_case(cfg, (), seed, duration_s=duration_s, scenario=scenario)
    dr = None
    if drift:
        crane = list(cfg.cranes)[int(rng.integers(2))]
        dr = (crane, int(rng.integers(1, 3)), float(rng.uniform(*DRIFT_RANGE_N))
              * float(rng.choice([-1.0, 1.0])), str(rng.choice(["ramp", "bend"])))
    return RecalCase(offsets, tuple(baseline), base.scenario, int(seed), dr)


def recal_case_configs(cfg: Config, case: RecalCase) -> tuple[Config, Config]:
    """(truth, baseline) configs of a recalibration case."""
    from hoist_estimator.diagnosis.recalibration import groups_for

    base = replace_effects(cfg, case.baseline)
    truth = base
    for g, v in case.offsets.items():
        eff = RECAL_RANGES[g][0]
        ef = getattr(truth.effects, eff)
        if g == "friction":
            sub = dataclasses.replace(ef, mu_kin=ef.mu_kin * v, mu_stat=ef.mu_stat * v)
        elif g == "ea0":
            group = next(x for x in groups_for(truth) if x.name == eff)
            truth = group.apply(truth, {"ea0_N": ef.ea_poly_N[0] * (1.0 + v)})
            continue
        elif g == "damping":
            sub = dataclasses.replace(ef, log_decrement_factor=ef.log_decrement_factor * v)
        else:
            sub = dataclasses.replace(ef, time_constant_s=ef.time_constant_s * v)
        truth = dataclasses.replace(truth, effects=dataclasses.replace(truth.effects,
                                                                        **{eff: sub}))
    return truth, base


def add_pin_drift(rec: Recording, crane: str, sensor_id: int, end_N: float,
                  shape: str = "ramp") -> Recording:
    """``rec`` with a slow drift added to one pin's readings (in place, returned): ``ramp``
    grows linearly from 0 at the pin's first sample to ``end_N`` [N] at its last, ``bend``
    is a half sine, 0 at both ends and ``end_N`` in the middle."""
    for p in rec.pins:
        if p.crane == crane and p.sensor_id == sensor_id and p.t_s.size:
            x = (p.t_s - p.t_s[0]) / max(p.t_s[-1] - p.t_s[0], 1e-9)
            w = x if shape == "ramp" else np.sin(np.pi * x)
            p.pin_force_N = np.asarray(p.pin_force_N, float) + end_N * w
    return rec


def simulate_recal_case(cfg: Config, case: RecalCase) -> tuple[Recording, Config]:
    """The recalibration case's bag (in memory) and the baseline config to diagnose it
    with."""
    truth, base = recal_case_configs(cfg, case)
    rec, _ = simulate_lift(truth, case.scenario)
    if case.drift is not None:
        add_pin_drift(rec, *case.drift)
    return rec, base
