"""Resuming the estimator from its snapshot (what the node's state file holds).

A run is cut in two: the first part's estimator writes its snapshot, a new estimator (a new
plant, re-settled neutral) resumes from it on the second part only. The first static estimate
after the resume must be within 0.5 % of the truth although the crane's sheaves are stuck
after a hoist (the pins read about 7 % low), the first estimates are flagged re-initialising,
and the alarms active at the cut are active again.
"""
from __future__ import annotations

import numpy as np
import pytest

from hoist_estimator.estimation.coupled_plant import make_plant
from hoist_estimator.estimation.estimator import (STATUS_LEARNING, STATUS_OK,
                                                  STATUS_REINITIALIZING, Estimator)
from hoist_estimator.estimation.records import AlarmEvent, Level
from hoist_estimator.estimation.replay import recording_samples
from hoist_estimator.io.config import load_config
from hoist_estimator.models import friction_parameters
from hoist_estimator.simulation.crane_ops import CraneOpsScenario, simulate_crane_ops
from hoist_estimator.simulation.schedule import WinchOperation

CFG = load_config()
CUT_S = 140.0


@pytest.fixture(scope="module")
def lift():
    f = CFG.effects.sheave_friction
    ops = [WinchOperation(10.0, -1.0, 0.1), WinchOperation(50.0, 1.5, 0.1),
           WinchOperation(100.0, -1.2, 0.1), WinchOperation(180.0, 1.0, 0.1)]
    sc = CraneOpsScenario(240.0, {"ps": ops}, {"ps": 3000e3}, seed=77,
                          friction=friction_parameters(CFG, mu_kin=1.4 * f.mu_kin,
                                                       mu_stat=1.4 * f.mu_stat))
    return simulate_crane_ops(CFG, sc)


def _run(est, samples):
    out = []
    for s in samples:
        est.push(s)
        out += est.process().estimates
    return out + est.process(flush=True).estimates


def test_resume_from_the_snapshot(lift):
    samples = list(recording_samples(lift.without_truth()))
    first = Estimator(CFG, make_plant(CFG, ["ps"], "reeving"))
    _run(first, [s for s in samples if s.t_s < CUT_S])
    snap = first.snapshot()
    assert snap["cranes"]["ps"]["crane_ratio"][0] < 0.95      # stuck after the hoist
    again = Estimator(CFG, make_plant(CFG, ["ps"], "reeving"),
                      learned=first.learned_parameters("node"))
    again.resume(snap)
    late = [s for s in samples if s.t_s >= CUT_S + 3.0]      # the node was down for 3 s
    recs = _run(again, late)
    truth = lift.truth_of("ps")
    s0 = recs[0]
    true0 = float(np.interp(s0.t_s, truth.t_s, truth.static_load_N))
    assert abs(s0.static_load_N / true0 - 1.0) < 0.005
    assert recs[0].status == STATUS_REINITIALIZING
    assert recs[-1].status in (STATUS_OK, STATUS_LEARNING)
    # and the operation after the restart is right too (the friction was carried over)
    k = next(i for i, r in enumerate(recs) if r.t_s >= 180.0 + 10.0 + 40.0)
    true_k = float(np.interp(recs[k].t_s, truth.t_s, truth.static_load_N))
    assert abs(recs[k].static_load_N / true_k - 1.0) < 0.005
    # without the snapshot the first estimate carries the stuck sheaves' step
    cold = _run(Estimator(CFG, make_plant(CFG, ["ps"], "reeving")), late)
    assert abs(cold[0].static_load_N / true0 - 1.0) > 0.03
    # no DAF_EXCEEDED from the restart
    daf = [r.dynamic_amplification for r in recs if np.isfinite(r.dynamic_amplification)]
    assert daf and max(daf) < CFG.alarms.daf_design


def test_alarms_active_at_the_cut_are_restored():
    est = Estimator(CFG, make_plant(CFG, ["ps"], "reeving"))
    ev = AlarmEvent(12.0, "ps", Level.ERROR, "OVERLOAD", "hook load 7000 t above 100 % of "
                    "rated 6600 t", 6.9e7, 6.5e7)
    snap = est.snapshot()
    snap["alarms"] = [{"t_s": ev.t_s, "crane": ev.crane, "level": int(ev.level),
                       "code": ev.code, "message": ev.message, "value": ev.value,
                       "limit": ev.limit}]
    new = Estimator(CFG, make_plant(CFG, ["ps"], "reeving"))
    restored = new.resume(snap)
    assert [(a.crane, a.code, a.level) for a in restored] == [("ps", "OVERLOAD", Level.ERROR)]
    assert new.alarms.is_active("ps", "OVERLOAD")
    with pytest.raises(ValueError, match="not an estimator state"):
        new.resume({"format": "something else"})
