"""SLACK_WIRE against the crane's own smallest fall tension.

A ``full_lift`` on the coupled model (the load on a barge, lift-off, operations, set-down) in
waves, with both friction factors of the crane about twice the estimator's config. Before the
lift-off the hooks carry block and rigging only, and the estimator reads that load a third
light through the config's friction; the falls carry the block's known 236 t besides. The
simulation records each crane's smallest fall tension (``CoupledRun.min_fall_tension_N``),
the quantity the alarm judges: the estimator's must follow it, so that a limit a fifth below
the crane's smallest tension raises nothing, and a limit above it over the lift-off's wait
raises the alarm on both cranes before the lift-off.
"""
from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from hoist_estimator.estimation.replay import replay
from hoist_estimator.io.config import load_config
from hoist_estimator.models import friction_parameters
from hoist_estimator.simulation.scenarios import LiftScenario, SeaState, simulate_lift

CFG = load_config()


@pytest.fixture(scope="module")
def lift():
    f = CFG.effects.sheave_friction
    sc = LiftScenario("full_lift", 800.0, SeaState(1.74, 9.45), seed=8,
                      friction=friction_parameters(CFG, mu_kin=2.0 * f.mu_kin,
                                                   mu_stat=2.3 * f.mu_stat))
    rec, run = simulate_lift(CFG, sc)
    return rec, run


def _slack_events(rec, limit_N: float):
    cfg = dataclasses.replace(CFG, alarms=dataclasses.replace(CFG.alarms,
                                                              slack_min_tension_N=limit_N))
    res = replay(cfg, rec.without_truth())
    return [a for a in res.alarms if a.code == "SLACK_WIRE" and a.level > 0]


def test_slack_wire_follows_the_cranes_smallest_fall_tension(lift):
    """A limit 0.8 of the crane's smallest fall tension over the whole lift: no SLACK_WIRE
    (scaled by the hook load alone, the model's tension read a third low before the
    lift-off and raised it at 0.75). A limit 1.1 x the largest of the crane's smallest
    tension while the load rests on the barge: SLACK_WIRE on both cranes before the
    lift-off."""
    rec, run = lift
    lowest = run.min_fall_tension_N.min()
    assert _slack_events(rec, 0.8 * lowest) == []
    before = run.t_s < rec.meta["phases_s"]["transfer"][0]
    high = 1.1 * run.min_fall_tension_N[before].max()
    events = _slack_events(rec, high)
    lift_off = rec.meta["phases_s"]["transfer"][0]
    assert {a.crane for a in events if a.t_s < lift_off} == {"ps", "sb"}
