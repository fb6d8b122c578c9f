"""Real load changes while the winches stand still: ballast, water filling a module.

With every sheave stuck, a growing load reaches the dead-end pins only in part (+4.2 % at the
pins for +6 % of load here), and both pins move together. The static filter gives such a
common change to the load (not to the pins' friction factors), and the coupled model then
carries the new load, so its stuck sheaves pass the change to its pins as the crane's do. The
bags come from the reeving model (the truth, vessel at rest); the estimator runs its default
coupled plant.
"""
from __future__ import annotations

import numpy as np
import pytest

from hoist_estimator.estimation.replay import replay
from hoist_estimator.io.config import load_config
from hoist_estimator.simulation.crane_ops import CraneOpsScenario, simulate_crane_ops
from hoist_estimator.simulation.schedule import WinchOperation

CFG = load_config()
W_N = 3000e3 * CFG.gravity_m_per_s2


@pytest.mark.parametrize("fraction,ramp_s,seed", [(0.06, 20.0, 13), (0.06, 80.0, 13),
                                                   (-0.05, 30.0, 7)])
def test_a_slowly_changing_idle_load_is_followed(fraction, ramp_s, seed):
    t_end = 20.0 + ramp_s
    extra = {"ps": (np.array([0.0, 20.0, t_end, 200.0]),
                    np.array([0.0, 0.0, fraction * W_N, fraction * W_N]))}
    sc = CraneOpsScenario(200.0, {"ps": [WinchOperation(150.0, -1.0, 0.1)]}, {"ps": 3000e3},
                          seed=seed, extra_load_N=extra)
    rec = simulate_crane_ops(CFG, sc)
    res = replay(CFG, rec.without_truth())
    est, tr = res.estimates["ps"], rec.truth_of("ps")
    pins = rec.truth_of("ps").pin_wire_force_N.mean(axis=1)
    seen = float(np.interp(t_end + 5, tr.t_s, pins) / np.interp(15.0, tr.t_s, pins) - 1.0)
    assert abs(seen) < 0.8 * abs(fraction)        # the stuck sheaves pass only part of it
    for t in (t_end + 30.0, 140.0, 195.0):        # settled, before and after a later hoist
        k = int(np.searchsorted(est["t_s"], t))
        err = est["static_load_N"][k] / np.interp(t, tr.t_s, tr.static_load_N) - 1.0
        assert abs(err) < 0.005, (t, err)
    assert not [a for a in res.alarms if a.level > 0 and a.code != "INPUT_INVALID"]
