"""Pin faults the input validator passes (in range, in order) held out by the plausibility gate.

One dual-lift bag in Hs 2 m with winch operations, made by the coupled model; faults are
injected into its pin streams (bursts of a constant, spikes, a frozen channel, a ramp, on one
pin or both, idle or while the winches move). After each fault the static estimate must be
back within 0.5 % of the truth within 5 s of the last bad sample, no OVERLOAD may be raised,
and INPUT_INVALID must name the pin.
"""
from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from hoist_estimator.estimation.plausibility import PinGate, PlausibilitySettings
from hoist_estimator.estimation.replay import replay
from hoist_estimator.io.config import load_config
from hoist_estimator.simulation.recording import PinStream
from hoist_estimator.simulation.scenarios import LiftScenario, SeaState, simulate_lift

CFG = load_config()
# crane_ops: operations of 10 s (1 m at 0.1 m/s) start at 60, 120, 180 s
OPS_START = (60.0, 120.0, 180.0)


@pytest.fixture(scope="module")
def bag():
    rec, _ = simulate_lift(CFG, LiftScenario("crane_ops", 240.0, SeaState(2.0, 10.0), seed=31))
    return rec


@pytest.fixture(scope="module")
def clean(bag):
    return replay(CFG, bag.without_truth())


def _inject(rec, crane: str, sensors, t0: float, t1: float, fault):
    """A copy of ``rec`` whose pins ``sensors`` of ``crane`` read ``fault(t, x)`` in
    [t0, t1]."""
    pins = []
    for p in rec.pins:
        if p.crane == crane and p.sensor_id in sensors:
            y = p.pin_force_N.copy()
            m = (p.t_s >= t0) & (p.t_s <= t1)
            y[m] = fault(p.t_s[m], y[m])
            p = PinStream(p.crane, p.sensor_id, p.t_s, y)
        pins.append(p)
    return dataclasses.replace(rec, pins=pins)


def _static_error(res, rec, crane: str, t: float) -> float:
    est, tr = res.estimates[crane], rec.truth_of(crane)
    k = int(np.searchsorted(est["t_s"], t))
    return float(est["static_load_N"][k] / np.interp(est["t_s"][k], tr.t_s, tr.static_load_N)
                 - 1.0)


FAULTS = {
    # name: (sensors, t0, t1, fault)
    "burst_4MN_one_pin": ((1,), 40.0, 41.4, lambda t, x: np.full_like(x, 4.0e6)),
    "burst_4MN_both_pins": ((1, 2), 40.0, 41.4, lambda t, x: np.full_like(x, 4.0e6)),
    "burst_10s_one_pin": ((2,), 35.0, 45.0, lambda t, x: np.full_like(x, 4.0e6)),
    "spikes_one_pin": ((1,), 40.0, 45.0, lambda t, x: np.where(np.arange(x.size) % 5 == 0,
                                                                  3.0 * x, x)),
    "stuck_one_pin": ((1,), 40.0, 50.0, lambda t, x: np.full_like(x, x[0])),
    "ramp_one_pin": ((1,), 40.0, 45.0, lambda t, x: x * (1.0 + 0.3 * (t - 40.0) / 5.0)),
    "zero_both_pins": ((1, 2), 40.0, 40.5, lambda t, x: np.zeros_like(x)),
    "burst_while_hoisting": ((1,), 63.0, 64.4, lambda t, x: np.full_like(x, 4.0e6)),
}


@pytest.mark.parametrize("name", list(FAULTS))
def test_fault_is_held_out_and_the_estimate_recovers(bag, clean, name):
    sensors, t0, t1, fault = FAULTS[name]
    rec = _inject(bag, "ps", sensors, t0, t1, fault)
    res = replay(CFG, rec.without_truth())
    for crane in ("ps", "sb"):
        err = _static_error(res, bag, crane, t1 + 5.0)
        ref = _static_error(clean, bag, crane, t1 + 5.0)
        assert abs(err) <= 0.005, (crane, err, ref)
        assert abs(err - ref) <= 0.004, (crane, err, ref)
    codes = {(a.crane, a.code) for a in res.alarms if a.level > 0}
    assert ("ps", "OVERLOAD") not in codes
    invalid = [a for a in res.alarms if a.code == "INPUT_INVALID" and a.level > 0
               and a.crane == "ps" and t0 - 0.1 <= a.t_s <= t1 + 1.0]
    if name != "ramp_one_pin":   # a slow ramp may stay within the gate until its end
        assert invalid, res.alarms


def test_a_real_load_change_is_accepted_after_the_gate_time(bag):
    """A level both pins hold for longer than any glitch (here both read 6 % more, idle) is a
    real load change: after ``accept_after_s`` the estimate follows it (the pins carry the
    block too, so the hook load rises by 6 % x (hook + block) / hook)."""
    rec = _inject(bag, "ps", (1, 2), 20.0, 60.0, lambda t, x: 1.06 * x)
    res = replay(CFG, rec.without_truth())
    est = res.estimates["ps"]
    t = est["t_s"]
    accept = 20.0 + PlausibilitySettings().accept_after_s
    before = float(np.mean(est["static_load_N"][(t > 10.0) & (t < 20.0)]))
    after = float(np.mean(est["static_load_N"][(t > accept + 3.0) & (t < 58.0)]))
    held = float(np.mean(est["static_load_N"][(t > 21.0) & (t < accept - 2.0)]))
    block = CFG.cranes["ps"].block_mass_kg * CFG.gravity_m_per_s2
    assert held / before - 1.0 == pytest.approx(0.0, abs=0.002)
    assert after / before - 1.0 == pytest.approx(0.06 * (before + block) / before, abs=0.01)


def test_gate_alone_level_pair_and_stuck():
    g = PinGate(2)
    f = 1.0e6
    assert g.check(0.0, 1, 2e6, f, f, 0.003, False).accept
    assert g.check(0.0, 2, 2e6, 1.002 * f, f, 0.003, False).accept
    v = g.check(0.1, 1, 8e6, 4.0 * f, f, 0.003, False)
    assert not v.accept and "static load" in v.reason
    assert g.check(0.2, 1, 2.001e6, 0.995 * f, f, 0.003, False).accept
    # while idle the pins' implied levels agree to 2 % (calm: 6 sigma of their difference,
    # 6 sqrt(2) 0.002 = 1.7 %, is narrower); the one further from the level is the odd one out
    v = g.check(0.3, 2, 2.03e6, 1.018 * f, f, 0.002, False)
    assert not v.accept and "other pin" in v.reason      # 2.3 % from pin 1
    assert v.limit == pytest.approx(0.02)
    # in waves the limit is 6 sigma of the difference: 6 sqrt(2) 0.003 = 2.55 %
    g3 = PinGate(2)
    assert g3.check(0.0, 1, 2e6, 0.99 * f, f, 0.003, False).accept
    assert g3.check(0.1, 2, 2.03e6, 1.013 * f, f, 0.003, False).accept     # 2.3 % apart
    v = g3.check(0.2, 2, 2.03e6, 1.017 * f, f, 0.003, False)               # 2.7 % apart
    assert not v.accept and "other pin" in v.reason
    assert v.limit == pytest.approx(6 * 2 ** 0.5 * 0.003)
    # while the winches move there is no pair test, and the level may be 5 % off
    assert g.check(0.5, 2, 2.08e6, 1.04 * f, f, 0.003, True).accept
    g2 = PinGate(2)
    verdicts = [g2.check(0.1 * k, 1, 2e6, f, f, 0.003, False) for k in range(12)]
    assert verdicts[8].accept and not verdicts[9].accept and "frozen" in verdicts[9].reason


def test_idle_pins_may_move_together_within_a_share_of_the_friction_step():
    """While the winches stand still, both pins moving 2.6 % together in a second (the
    crane's stuck sheaves letting part of a 6.5 % friction step go in a wave group) pass the
    level test, which then allows 0.6 of the step; with no step (a neutral crane) the 2 % limit
    holds them out; a single pin moving 2.6 % alone is still held out, by the pair test; and 4 %
    is beyond 0.6 of the step."""
    f, step = 1.0e6, 0.065
    g = PinGate(2)
    assert g.check(0.0, 1, 2e6, f, f, 0.003, False, step).accept
    assert g.check(0.0, 2, 2e6, f, f, 0.003, False, step).accept
    # over a second, the two readings by turns (10 Hz each)
    for k in range(1, 5):
        level = 1.0 + 0.0065 * k
        assert g.check(0.1 * k, 1, 2e6 * level, level * f, f, 0.003, False, step).accept
        assert g.check(0.1 * k, 2, 2e6 * level, level * f, f, 0.003, False, step).accept
    v = g.check(0.5, 1, 2.08e6, 1.04 * f, f, 0.003, False, step)
    assert not v.accept and v.limit == pytest.approx(0.6 * step)
    neutral = PinGate(2)
    assert not neutral.check(0.0, 1, 2.05e6, 1.026 * f, f, 0.003, False, 0.0).accept
    alone = PinGate(2)
    assert alone.check(0.0, 2, 2e6, f, f, 0.003, False, step).accept
    v = alone.check(0.1, 1, 2.05e6, 1.026 * f, f, 0.003, False, step)
    assert not v.accept and "other pin" in v.reason


def test_pins_stepping_together_at_one_stamp_are_compared_at_that_stamp():
    """Both pins read 3 % up at the same stamp (the crane's stuck sheaves letting part of a
    6.5 % friction step go in a wave group): the pair test compares the first with the
    second's reading at that stamp (``PinGate.preview``, as the estimator does for the pins of
    a stamp) and holds neither out; compared with the second's reading a sample before, the
    first was held out as disagreeing by 3 %. A pin that steps alone is still held out."""
    f, step = 1.0e6, 0.065
    for preview in (True, False):
        g = PinGate(2)
        assert g.check(0.0, 1, 2e6, f, f, 0.003, False, step).accept
        assert g.check(0.0, 2, 2e6, f, f, 0.003, False, step).accept
        if preview:
            g.preview(2, 1.03 * f)
        first = g.check(0.1, 1, 2.06e6, 1.03 * f, f, 0.003, False, step)
        second = g.check(0.1, 2, 2.06e6, 1.03 * f, f, 0.003, False, step)
        assert second.accept
        assert first.accept == preview, first
        if not preview:
            assert "other pin" in first.reason and first.deviation == pytest.approx(0.03)
    alone = PinGate(2)
    assert alone.check(0.0, 1, 2e6, f, f, 0.003, False, step).accept
    assert alone.check(0.0, 2, 2e6, f, f, 0.003, False, step).accept
    alone.preview(2, f)
    v = alone.check(0.1, 1, 2.06e6, 1.03 * f, f, 0.003, False, step)
    assert not v.accept and "other pin" in v.reason
