"""The estimator's time against a stamp that runs ahead (one LoadPin stamped an hour ahead).

The samples of a simulated lift go through :class:`Estimator` as the node feeds them (push,
process, and ``idle`` at the inputs' time every 0.5 s); one pin sample among them is stamped
3600 s ahead. It must be rejected (INPUT_INVALID), the estimates must be those of the run
without it, their stamps sane, and SENSOR_STALE must never be raised.
"""
from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from hoist_estimator.estimation.coupled_plant import make_plant
from hoist_estimator.estimation.estimator import Estimator
from hoist_estimator.estimation.records import PinSample, Source
from hoist_estimator.estimation.replay import recording_samples
from hoist_estimator.io.config import load_config
from hoist_estimator.simulation.crane_ops import CraneOpsScenario, simulate_crane_ops
from hoist_estimator.simulation.schedule import WinchOperation

CFG = load_config()
T_BAD = 12.0


@pytest.fixture(scope="module")
def samples():
    sc = CraneOpsScenario(25.0, {"ps": [WinchOperation(5.0, -1.0, 0.1)]}, {"ps": 3000e3},
                          seed=5)
    return list(recording_samples(simulate_crane_ops(CFG, sc).without_truth()))


def _run(samples):
    est = Estimator(CFG, make_plant(CFG, ["ps"], "reeving"))
    estimates, alarms, next_idle = [], [], 0.5
    for s in samples:
        est.push(s)
        out = est.process()
        estimates += out.estimates
        alarms += out.alarms
        now = est.validator.input_time_s()
        if now is not None and now >= next_idle:
            out = est.idle(now)
            estimates += out.estimates
            alarms += out.alarms
            next_idle = now + 0.5
    out = est.process(flush=True)
    return est, estimates + out.estimates, alarms + out.alarms


def test_a_pin_stamped_an_hour_ahead_changes_nothing_but_an_input_alarm(samples):
    _, clean, clean_alarms = _run(samples)
    pin = next(s for s in samples if isinstance(s, PinSample) and s.t_s >= T_BAD)
    bad = dataclasses.replace(pin, t_s=pin.t_s + 3600.0)
    with_bad = samples[:samples.index(pin)] + [bad] + samples[samples.index(pin):]
    est, got, alarms = _run(with_bad)
    assert not [a for a in clean_alarms if a.level]
    t_last = samples[-1].t_s
    # estimates keep their stamps and values: the model time was not advanced
    assert max(e.t_s for e in got) <= t_last + 1e-9
    assert [e.t_s for e in got] == [e.t_s for e in clean]
    np.testing.assert_array_equal([e.hook_load_N for e in got], [e.hook_load_N for e in clean])
    codes = [(a.code, bool(a.level)) for a in alarms]
    assert ("SENSOR_STALE", True) not in codes
    raised = [a for a in alarms if a.code == "INPUT_INVALID" and a.level]
    assert len(raised) == 1 and "3600.0 s ahead" in raised[0].message
    assert raised[0].t_s == pytest.approx(pin.t_s, abs=0.2)  # at once, not at the bad stamp
    assert ("INPUT_INVALID", False) in codes  # cleared after the latch time
    c = est.validator.counts(Source("pin", bad.crane, bad.sensor_id))
    assert c.ahead == 1 and c.rejected == 1
    assert est.late_dropped == 0
