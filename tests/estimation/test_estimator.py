"""The estimator on simulated crane operations with friction in the truth.

Bags are made by the reeving model (the truth) with noisy 10 Hz pins; the estimator sees only
what a vessel records. The truth's static load is the reference.
"""
from __future__ import annotations

import dataclasses
import random

import numpy as np
import pytest

from hoist_estimator.estimation.estimator import Estimator
from hoist_estimator.estimation.coupled_plant import make_plant
from hoist_estimator.estimation.replay import (recording_samples, replay,
                                               static_errors_after_operations, truth_errors)
from hoist_estimator.io.config import load_config
from hoist_estimator.simulation.crane_ops import CraneOpsScenario, simulate_crane_ops
from hoist_estimator.simulation.recording import Recording
from hoist_estimator.simulation.schedule import WinchOperation, alternating_operations

CFG = load_config()
G = CFG.gravity_m_per_s2


@pytest.fixture(scope="module")
def ops_recording():
    ops = alternating_operations(30.0, 60.0, 330.0, payout_m=1.0, speed_m_s=0.1)
    sc = CraneOpsScenario(330.0, {"ps": ops}, {"ps": 3000e3}, seed=11)
    return simulate_crane_ops(CFG, sc), ops


@pytest.fixture(scope="module")
def ops_result(ops_recording):
    rec, _ = ops_recording
    return replay(CFG, rec.without_truth())


def test_static_load_within_half_a_percent_after_hoists_and_lowers(ops_recording, ops_result):
    rec, ops = ops_recording
    truth = rec.truth_of("ps")
    est = ops_result.estimates["ps"]
    checked = 0
    for op in ops:
        t_read = op.t_end_s + 40.0  # after the operation and the settling
        k = int(np.searchsorted(est["t_s"], t_read))
        true_static = float(np.interp(t_read, truth.t_s, truth.static_load_N))
        static_err = 100 * (est["static_load_N"][k] - true_static) / true_static
        plc_err = 100 * (est["plc_load_N"][k] - true_static) / true_static
        assert abs(static_err) < 0.5, (op, static_err)
        assert abs(plc_err) > 3.0, (op, plc_err)   # the friction step the PLC keeps (~5 %)
        checked += 1
    assert checked == len(ops) == 5


def test_hook_load_error_is_far_below_the_plc_error(ops_recording, ops_result):
    rec, _ = ops_recording
    err = truth_errors(ops_result, rec)["ps"]
    assert err["hook_load_rms_N"] * 5 < err["plc_load_rms_N"]


def test_live_correction_factor_tracks_the_truth(ops_recording, ops_result):
    """C_f = mean fall force / measuring-sheave force: hoist > 1, lower < 1 (eq. 3.3)."""
    rec, ops = ops_recording
    truth = rec.truth_of("ps")
    est = ops_result.estimates["ps"]
    falls = CFG.cranes["ps"].reeving.falls
    block = CFG.cranes["ps"].block_mass_kg * G
    for op in ops:
        t_read = op.t_end_s + 40.0
        k = int(np.searchsorted(truth.t_s, t_read))
        true_cf = ((truth.static_load_N[k] + block) / falls) / truth.pin_wire_force_N[k].mean()
        j = int(np.searchsorted(est["t_s"], t_read))
        assert est["correction_factor"][j] == pytest.approx(true_cf, abs=0.005)
        assert (true_cf > 1.0) == (op.payout_m < 0)


def test_replay_is_deterministic_and_arrival_order_does_not_matter(ops_recording):
    rec, _ = ops_recording
    short = _cut(rec.without_truth(), 120.0)
    a = replay(CFG, short).estimates["ps"]
    b = replay(CFG, short).estimates["ps"]
    for key in ("hook_load_N", "static_load_N", "plc_load_N", "correction_factor"):
        np.testing.assert_array_equal(a[key], b[key])
    # the same samples arriving interleaved differently (each source delayed by a random
    # 0-0.2 s on the way, its own order kept, as DDS keeps a writer's order): same estimates
    samples = list(recording_samples(short))
    rng = random.Random(5)
    last_arrival: dict = {}
    arrival = []
    for s in samples:
        src = (type(s).__name__, getattr(s, "crane", ""), getattr(s, "sensor_id", 0))
        when = max(last_arrival.get(src, -1.0), s.t_s + rng.uniform(0.0, 0.2))
        last_arrival[src] = when
        arrival.append((when, s))
    keyed = [s for _, s in sorted(arrival, key=lambda x: x[0])]
    est = Estimator(CFG, make_plant(CFG, ["ps"]))
    got = []
    for s in keyed:
        est.push(s)
        got += est.process().estimates
    got += est.process(flush=True).estimates
    np.testing.assert_allclose([e.hook_load_N for e in got], a["hook_load_N"], rtol=1e-12)


def test_normal_operations_raise_no_alarm(ops_result):
    assert ops_result.alarms == []


def _cut(rec: Recording, t_end: float) -> Recording:
    def c(stream):
        keep = stream.t_s <= t_end
        return dataclasses.replace(stream, **{
            f.name: getattr(stream, f.name)[keep] for f in dataclasses.fields(stream)
            if isinstance(getattr(stream, f.name), np.ndarray)})
    return Recording(rec.t0_ns, c(rec.mru), [c(p) for p in rec.pins], [c(s) for s in rec.states],
                     [c(t) for t in rec.truth], rec.meta)


@pytest.mark.parametrize("seed", [3, 4, 5])
def test_overload_raised_within_one_second_of_the_truth_crossing(seed):
    """A load heavier than planned picked up while the winches hoist (load transfer: the
    barge lets go while the hoist wire comes in), crossing the rated capacity at 0.36 %/s.

    OVERLOAD must come no later than 1 s after the true hook load crosses the limit. It may
    come earlier, but only while the truth is already within 1 % of the limit (the
    estimate's scatter while the sheaves slip under a growing load is ~0.5 % RMS, so at this
    ramp rate the raise falls 0.5-2 s either side of the crossing; measured: 0.5-2.1 s early).
    (While every sheave sticks, a slowly growing load only stretches the falls and never
    reaches a dead-end pin until a sheave slips; that case is noted in the issue, not hidden.)
    """
    rated = CFG.cranes["ps"].rated_capacity_t * 1000 * G
    extra = (np.array([0.0, 30.0, 90.0, 150.0]), np.array([0.0, 0.0, 1500e3 * G, 1500e3 * G]))
    hoist = [WinchOperation(30.0, -1.2, 0.02)]  # 60 s of hoisting during the pick-up
    sc = CraneOpsScenario(150.0, {"ps": hoist}, {"ps": 5800e3}, seed=seed,
                          extra_load_N={"ps": extra})
    rec = simulate_crane_ops(CFG, sc)
    res = replay(CFG, rec.without_truth())
    truth = rec.truth_of("ps")
    limit = CFG.alarms.overload_fraction * rated
    t_cross = float(truth.t_s[np.argmax(truth.hook_load_N > limit)])
    raised = [a for a in res.alarms if a.code == "OVERLOAD" and a.level > 0]
    assert raised, "no OVERLOAD"
    t_raise = raised[0].t_s
    assert t_raise <= t_cross + 1.0, (t_cross, t_raise)
    truth_at_raise = float(np.interp(t_raise, truth.t_s, truth.hook_load_N))
    assert truth_at_raise >= 0.99 * limit, (t_cross, t_raise, truth_at_raise / limit)
    # and nothing else: the pick-up is no dynamic event (DAF) and the model stays consistent
    assert {a.code for a in res.alarms} == {"OVERLOAD"}, [a.code for a in res.alarms]


@pytest.fixture(scope="module")
def waves_result():
    """15 min of the dual lift in Hs 2 m with a hoist or lower every 150 s (coupled truth)."""
    from hoist_estimator.simulation.scenarios import LiftScenario, SeaState, simulate_lift
    sc = LiftScenario(name="crane_ops", duration_s=900.0, seed=2, operation_interval_s=150.0,
                      sea=SeaState(hs_m=2.0, tp_s=10.0))
    rec, _ = simulate_lift(CFG, sc)
    return rec, replay(CFG, rec.without_truth())


def test_in_waves_static_after_operations_and_hook_load_against_the_plc(waves_result):
    """Issue #5 point 1 in Hs 2 m: 40 s after each hoist and lower the static weight is within
    0.5 % of the truth on both cranes (the PLC reading is ~5 % off), the hook-load RMS error
    is at least 5 x smaller than the PLC's, and the dynamic part's std is within 10 % of the
    truth's; no alarm."""
    rec, res = waves_result
    err = truth_errors(res, rec)
    assert res.alarms == []
    for crane in ("ps", "sb"):
        assert err[crane]["plc_load_rms_N"] > 5.0 * err[crane]["hook_load_rms_N"], err[crane]
        assert abs(err[crane]["dynamic_std_ratio"] - 1.0) < 0.1, err[crane]
        assert err[crane]["plc_load_rms_percent"] > 3.0, err[crane]
        after = static_errors_after_operations(res, rec, crane)
        assert len(after) >= 4
        for t_end, e in after:
            assert abs(e) < 0.005, (crane, t_end, e)
