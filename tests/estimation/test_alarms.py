"""Tests of hoist_estimator.estimation.alarms: every code raises and clears, latching, no chatter.

Limits are recomputed here from the config numbers (7100 t rated, 80 falls, beta 0,
latch 3 s, ...) rather than read back from the manager, so the tests check the rules, not the
code against itself. Updates run at 10 Hz (dt = 0.1 s) like the live inputs.
"""
from __future__ import annotations

import dataclasses
import math
import subprocess
import sys

import numpy as np
import pytest

from hoist_estimator.estimation.alarms import (
    DAF_CLEAR_MARGIN,
    DISAGREE_RAISE_DELAY_S,
    AlarmManager,
    CraneAlarmLimits,
    crane_alarm_limits,
)
from hoist_estimator.estimation.inputs import InputValidator
from hoist_estimator.estimation.records import (
    ALARM_CODES,
    AlarmEvent,
    Level,
    MruSample,
    PinSample,
    CraneStateSample,
)
from hoist_estimator.io.config import load_config

G = 9.81
RATED_N = 7100e3 * G  # thesis 2.2: 7100 t with 4x20 reeving
DT = 0.1  # 10 Hz
LATCH = 3.0  # alarms.latch_time_s
PIN_PER_HOOK = 2.0 / 80  # 2 cos(0) / falls
STATIC_N = 3075e3 * G  # half of 6000 t + 150 t rigging
BLOCK_N = 236e3 * G  # main block: the falls and the pins carry it too


@pytest.fixture(scope="module")
def cfg():
    c = load_config()
    # The numbers these tests are written against (a change in the shipped config must be
    # deliberate and update the tests).
    a = c.alarms
    assert (a.overload_fraction, a.overload_clear_fraction) == (1.0, 0.98)
    assert (a.daf_design, a.slack_min_tension_N, a.sensor_disagree_fraction) == (1.1, 2e4, 0.05)
    assert (a.sensor_stale_timeout_s, a.divergence_sigma, a.divergence_time_s) == (2.0, 4.0, 10.0)
    assert a.latch_time_s == LATCH
    assert c.cranes["ps"].rated_capacity_t == 7100 and c.cranes["ps"].reeving.falls == 80
    return c


@pytest.fixture()
def mgr(cfg) -> AlarmManager:
    return AlarmManager.from_config(cfg)


def times(t0: float, t1: float) -> np.ndarray:
    """10 Hz update times from t0 up to and including t1 (integer steps, no drift)."""
    n = int(round((t1 - t0) / DT))
    return t0 + DT * np.arange(n + 1)


def drive(mgr: AlarmManager, ts, crane="ps", **series) -> list[AlarmEvent]:
    """Call update at each time; each keyword is a constant or a function of t."""
    events = []
    for t in ts:
        kw = {k: (v(t) if callable(v) else v) for k, v in series.items()}
        events += mgr.update(float(t), crane, **kw)
    return events


def only(events, code):
    return [e for e in events if e.code == code]


def raise_then_clear_times(events, code):
    ev = only(events, code)
    return [(e.t_s, e.raised) for e in ev]


# ------------------------------------------------------------------------------------------
# Limits from the config
# ------------------------------------------------------------------------------------------


def test_crane_limits_from_config(cfg):
    lim = crane_alarm_limits(cfg)
    assert list(lim) == ["ps", "sb"]
    assert lim["ps"].rated_capacity_N == pytest.approx(RATED_N, rel=1e-12)
    assert lim["ps"].pin_force_per_hook_load == pytest.approx(PIN_PER_HOOK, rel=1e-12)
    # 5 sigma of the difference of two pins with 2 kN white noise each
    assert lim["ps"].pin_difference_floor_N == pytest.approx(5 * math.sqrt(2) * 2000.0)


# ------------------------------------------------------------------------------------------
# OVERLOAD
# ------------------------------------------------------------------------------------------


def test_overload_raises_error_with_value_limit_message(mgr):
    load = 7312e3 * G
    (ev,) = mgr.update(0.0, "ps", hook_load_N=load)
    assert (ev.code, ev.level, ev.crane, ev.t_s) == ("OVERLOAD", Level.ERROR, "ps", 0.0)
    assert ev.value == pytest.approx(load)
    assert ev.limit == pytest.approx(RATED_N)
    assert "7312 t" in ev.message and "7100 t" in ev.message and "100 %" in ev.message
    assert mgr.level("ps") == Level.ERROR and mgr.level("sb") == Level.OK
    assert [e.code for e in mgr.active()] == ["OVERLOAD"]
    assert mgr.update(0.1, "ps", hook_load_N=load) == []  # transitions only


def test_overload_clears_with_hysteresis_and_latch(mgr):
    ev = drive(mgr, times(0.0, 0.9), hook_load_N=1.03 * RATED_N)
    assert raise_then_clear_times(ev, "OVERLOAD") == [(0.0, True)]
    # 99 % of rated: below the raise limit but above the 98 % clear limit -> stays raised
    ev = drive(mgr, times(1.0, 60.0), hook_load_N=0.99 * RATED_N)
    assert ev == [] and mgr.is_active("ps", "OVERLOAD")
    # below 98 % from t = 60.1: not cleared before the latch time, cleared within one update
    ev = drive(mgr, times(60.1, 70.0), hook_load_N=0.97 * RATED_N)
    (clear,) = only(ev, "OVERLOAD")
    assert clear.level == Level.OK and not clear.raised
    assert 60.1 + LATCH - 1e-6 <= clear.t_s <= 60.1 + LATCH + DT + 1e-6
    assert clear.limit == pytest.approx(0.98 * RATED_N)
    assert clear.value == pytest.approx(0.97 * RATED_N)
    assert "98 %" in clear.message and f"{0.97 * 7100:.0f} t" in clear.message
    assert mgr.level("ps") == Level.OK and mgr.active() == []


def test_overload_raised_within_1s_of_a_ramp_crossing_the_limit(mgr):
    # 90 % -> 110 % of rated over 100 s: crosses 100 % at t = 50 s exactly
    ramp = lambda t: RATED_N * (0.9 + 0.2 * t / 100.0)  # noqa: E731
    ev = drive(mgr, times(0.0, 100.0), hook_load_N=ramp)
    (raised,) = only(ev, "OVERLOAD")
    assert 50.0 < raised.t_s <= 51.0
    assert raised.value > RATED_N


# ------------------------------------------------------------------------------------------
# DAF_EXCEEDED
# ------------------------------------------------------------------------------------------


def test_daf_exceeded_raises_warn(mgr):
    (ev,) = mgr.update(5.0, "sb", daf=1.153)
    assert (ev.code, ev.level, ev.crane) == ("DAF_EXCEEDED", Level.WARN, "sb")
    assert ev.value == pytest.approx(1.153) and ev.limit == pytest.approx(1.10)
    assert "1.153" in ev.message and "1.10" in ev.message
    assert mgr.level("sb") == Level.WARN
    assert mgr.update(5.1, "sb", daf=1.10) == []  # not above: nothing new


def test_daf_exceeded_clears_below_margin_after_latch(mgr):
    assert DAF_CLEAR_MARGIN == pytest.approx(0.02)
    drive(mgr, times(0.0, 1.0), daf=1.12)
    # 1.09 is inside the hysteresis band (1.08, 1.10): no clear however long
    assert drive(mgr, times(1.1, 40.0), daf=1.09) == []
    ev = drive(mgr, times(40.1, 50.0), daf=1.07)
    (clear,) = only(ev, "DAF_EXCEEDED")
    assert clear.level == Level.OK
    assert 40.1 + LATCH - 1e-6 <= clear.t_s <= 40.1 + LATCH + DT + 1e-6
    assert clear.limit == pytest.approx(1.08) and "1.070" in clear.message


# ------------------------------------------------------------------------------------------
# SLACK_WIRE
# ------------------------------------------------------------------------------------------


def test_slack_wire_raises_error(mgr):
    (ev,) = mgr.update(2.0, "ps", min_tension_N=12_300.0)
    assert (ev.code, ev.level) == ("SLACK_WIRE", Level.ERROR)
    assert ev.value == 12_300.0 and ev.limit == 20_000.0
    assert "12.3 kN" in ev.message and "20.0 kN" in ev.message


def test_slack_wire_clears_after_latch(mgr):
    drive(mgr, times(0.0, 2.0), min_tension_N=5_000.0)
    ev = drive(mgr, times(2.1, 2.1 + LATCH - DT), min_tension_N=300e3)
    assert ev == [] and mgr.is_active("ps", "SLACK_WIRE")  # latched
    ev = drive(mgr, times(2.1 + LATCH, 2.1 + LATCH + DT), min_tension_N=300e3)
    (clear,) = only(ev, "SLACK_WIRE")
    assert clear.level == Level.OK and clear.t_s <= 2.1 + LATCH + DT + 1e-6
    assert "300.0 kN" in clear.message


# ------------------------------------------------------------------------------------------
# SENSOR_DISAGREE
# ------------------------------------------------------------------------------------------


def test_sensor_disagree_beyond_model_raises_warn_once_it_persists(mgr):
    share = (STATIC_N + BLOCK_N) * PIN_PER_HOOK  # per-pin static force, ~812 kN
    # ~40.6 kN, above the 14.1 kN noise floor, and half the modelled difference (its own
    # uncertainty: the split comes from the friction between the pins)
    limit = 0.05 * share + 0.5 * 5e3
    kw = dict(pin_difference_N=60e3, predicted_pin_difference_N=5e3, static_load_N=STATIC_N)
    # beyond the limit at every evaluation: raised after DISAGREE_RAISE_DELAY_S, not before
    assert drive(mgr, times(1.0, 1.0 + DISAGREE_RAISE_DELAY_S - DT), **kw) == []
    (ev,) = mgr.update(1.0 + DISAGREE_RAISE_DELAY_S, "ps", **kw)
    assert (ev.code, ev.level) == ("SENSOR_DISAGREE", Level.WARN)
    assert ev.value == pytest.approx(55e3) and ev.limit == pytest.approx(limit)
    assert "55.0 kN" in ev.message and f"{limit / 1e3:.1f} kN" in ev.message
    assert f"for {DISAGREE_RAISE_DELAY_S:.1f} s" in ev.message


def test_sensor_disagree_not_raised_by_a_swing_shorter_than_the_delay(mgr):
    # the sheaves between the pins slipping at once: the difference swings from -15 kN to
    # +60 kN and back within 0.6 s, with both pins sound (the limit is ~41 kN)
    swing = {0.0: -15e3, 0.1: -15e3, 0.2: 20e3, 0.3: 60e3, 0.4: 60e3, 0.5: 60e3, 0.6: 20e3}
    diff = lambda t: swing.get(round(t % 10.0, 1), 2e3)  # noqa: E731
    ev = drive(mgr, times(0.0, 60.0), pin_difference_N=diff, predicted_pin_difference_N=1e3,
               static_load_N=STATIC_N)
    assert only(ev, "SENSOR_DISAGREE") == []


def test_sensor_disagree_not_raised_when_the_model_explains_it(mgr):
    # a 60 kN difference the model predicts (e.g. block rotation) is no disagreement
    ev = drive(mgr, times(0.0, 10.0), pin_difference_N=60e3, predicted_pin_difference_N=58e3,
               static_load_N=STATIC_N)
    assert ev == []


def test_sensor_disagree_limit_grows_with_the_modelled_difference(mgr):
    # the model splits the pins by 30 kN; half of that is its own uncertainty: a 42 kN
    # deviation from it (beyond 5 % of the share alone) is within the limit, 60 kN is not
    share = (STATIC_N + BLOCK_N) * PIN_PER_HOOK
    limit = 0.05 * share + 0.5 * 30e3
    assert drive(mgr, times(0.0, 5.0), pin_difference_N=-12e3, predicted_pin_difference_N=30e3,
                 static_load_N=STATIC_N) == []
    (ev,) = drive(mgr, times(5.1, 5.1 + DISAGREE_RAISE_DELAY_S), pin_difference_N=-30e3,
                  predicted_pin_difference_N=30e3, static_load_N=STATIC_N)
    assert ev.code == "SENSOR_DISAGREE" and ev.limit == pytest.approx(limit)
    assert "50 % of the modelled 30.0 kN" in ev.message


def test_sensor_disagree_unloaded_crane_uses_noise_floor(mgr):
    # static load ~0: 5 % of nothing would alarm on noise; the 14.1 kN floor holds
    assert drive(mgr, times(0.0, 5.0), pin_difference_N=8e3, predicted_pin_difference_N=0.0,
                 static_load_N=0.0) == []
    (ev,) = drive(mgr, times(5.1, 5.1 + DISAGREE_RAISE_DELAY_S), pin_difference_N=20e3,
                  predicted_pin_difference_N=0.0, static_load_N=0.0)
    assert ev.limit == pytest.approx(5 * math.sqrt(2) * 2000.0)


def test_sensor_disagree_clears_after_latch(mgr):
    kw = dict(predicted_pin_difference_N=0.0, static_load_N=STATIC_N)
    drive(mgr, times(0.0, 1.0), pin_difference_N=80e3, **kw)
    ev = drive(mgr, times(1.1, 1.1 + LATCH - DT), pin_difference_N=2e3, **kw)
    assert ev == []
    ev = drive(mgr, times(1.1 + LATCH, 1.1 + LATCH + DT), pin_difference_N=2e3, **kw)
    (clear,) = only(ev, "SENSOR_DISAGREE")
    assert clear.level == Level.OK and "2.0 kN" in clear.message


# ------------------------------------------------------------------------------------------
# SENSOR_STALE (with the validator's stale list)
# ------------------------------------------------------------------------------------------


def feed_all(v: InputValidator, t: float, skip=()):
    """One valid sample on every source at time t, except those in skip."""
    if "mru" not in skip:
        v.check_mru(MruSample(t, 0.1, 0.01, 0.0, 0.0, 0.0, 0.0))
    for crane in ("ps", "sb"):
        if (crane, "state") not in skip:
            v.check_crane_state(
                CraneStateSample(t, crane, 1.0472, 0.0, 60.0, (0.0,) * 4, (0.0,) * 4)
            )
        for sid in (1, 2):
            if (crane, sid) not in skip:
                v.check_pin(PinSample(t, crane, sid, 754e3))


def test_sensor_stale_raised_for_the_crane_of_the_silent_pin(cfg, mgr):
    v = InputValidator.from_config(cfg, start_s=0.0)
    events = []
    for t in times(0.0, 20.0):
        gap = 5.0 <= t < 15.0  # ps/pin2 silent for 10 s (last sample at 4.9 s)
        feed_all(v, float(t), skip=[("ps", 2)] if gap else [])
        events += mgr.update_inputs(float(t), stale=v.stale_sources(float(t)))
    stale = only(events, "SENSOR_STALE")
    raised = [e for e in stale if e.raised]
    assert len(raised) == 1 and raised[0].crane == "ps"  # sb unaffected
    ev = raised[0]
    assert ev.level == Level.STALE and ev.limit == 2.0
    # last ps/pin2 stamp 4.9 s; first age above 2 s at the 7.0 s update (age 2.1 s)
    assert ev.t_s == pytest.approx(7.0) and ev.value == pytest.approx(2.1)
    assert "ps/pin2" in ev.message and "2.1 s" in ev.message
    # data back at 15.0 s: cleared latch_time later, not before
    (clear,) = [e for e in stale if not e.raised]
    assert 15.0 + LATCH - 1e-6 <= clear.t_s <= 15.0 + LATCH + DT + 1e-6
    assert clear.level == Level.OK and clear.crane == "ps"


def test_sensor_stale_mru_concerns_every_crane(cfg, mgr):
    v = InputValidator.from_config(cfg, start_s=0.0)
    for t in times(0.0, 1.0):
        feed_all(v, float(t))
    events = []
    for t in times(1.1, 4.0):  # MRU silent, everything else fresh
        feed_all(v, float(t), skip=["mru"])
        events += mgr.update_inputs(float(t), stale=v.stale_sources(float(t)))
    assert sorted(e.crane for e in events) == ["ps", "sb"]
    for e in events:
        assert e.code == "SENSOR_STALE" and e.t_s == pytest.approx(3.1)
        assert e.message == "no data from mru for 2.1 s (timeout 2 s)"


# ------------------------------------------------------------------------------------------
# INPUT_INVALID (with the validator's issues)
# ------------------------------------------------------------------------------------------


def test_input_invalid_raised_for_the_crane_of_the_bad_sample(cfg, mgr):
    v = InputValidator.from_config(cfg)
    check = v.check_pin(PinSample(3.0, "sb", 1, -5_000.0))
    assert not check.accepted
    (ev,) = mgr.update_inputs(3.0, check.issues)
    assert (ev.code, ev.level, ev.crane) == ("INPUT_INVALID", Level.WARN, "sb")
    assert ev.value == -5_000.0 and ev.limit == 0.0
    assert "-5.0 kN" in ev.message
    assert mgr.level("ps") == Level.OK


def test_input_invalid_clears_latch_after_the_last_bad_input(cfg, mgr):
    v = InputValidator.from_config(cfg)
    bad = v.check_mru(MruSample(0.0, math.nan, 0.0, 0.0, 0.0, 0.0, 0.0)).issues
    ev = mgr.update_inputs(0.0, bad)
    assert sorted(e.crane for e in ev) == ["ps", "sb"]  # the MRU concerns every crane
    # a second bad sample at 2.0 s restarts the latch
    events = []
    for t in times(0.1, 10.0):
        issues = bad if abs(t - 2.0) < 1e-9 else ()
        events += mgr.update_inputs(float(t), issues)
    clears = [e for e in events if e.code == "INPUT_INVALID"]
    assert all(not e.raised for e in clears) and len(clears) == 2
    for e in clears:
        assert 2.0 + LATCH - 1e-6 <= e.t_s <= 2.0 + LATCH + DT + 1e-6
        assert e.value == pytest.approx(LATCH) and e.limit == LATCH


def test_input_invalid_clears_through_measurement_updates_too(mgr, cfg):
    v = InputValidator.from_config(cfg)
    mgr.update_inputs(0.0, v.check_pin(PinSample(0.0, "ps", 1, math.inf)).issues)
    ev = drive(mgr, times(0.1, 5.0), hook_load_N=0.5 * RATED_N)
    (clear,) = only(ev, "INPUT_INVALID")
    assert clear.t_s == pytest.approx(LATCH)


# ------------------------------------------------------------------------------------------
# MODEL_DIVERGENCE
# ------------------------------------------------------------------------------------------


def test_model_divergence_needs_10s_continuously(mgr):
    sigma = 20e3
    ev = drive(mgr, times(0.0, 9.9), residual_N=5 * sigma, residual_sigma_N=sigma)
    assert ev == []
    (ev,) = mgr.update(10.0, "ps", residual_N=-5 * sigma, residual_sigma_N=sigma)
    assert (ev.code, ev.level) == ("MODEL_DIVERGENCE", Level.WARN)
    assert ev.value == pytest.approx(5 * sigma) and ev.limit == pytest.approx(4 * sigma)
    assert "-100.0 kN" in ev.message and "80.0 kN" in ev.message and "10.0 s" in ev.message


def test_model_divergence_one_good_sample_restarts_the_timer(mgr):
    sigma = 20e3
    res = lambda t: 0.0 if abs(t - 6.0) < 1e-9 else 5 * sigma  # noqa: E731
    ev = drive(mgr, times(0.0, 20.0), residual_N=res, residual_sigma_N=sigma)
    (raised,) = only(ev, "MODEL_DIVERGENCE")
    assert raised.t_s == pytest.approx(16.1)  # 10 s after the run that starts at 6.1 s


def test_model_divergence_clears_after_half_the_divergence_time(mgr):
    sigma = 20e3
    drive(mgr, times(0.0, 12.0), residual_N=6 * sigma, residual_sigma_N=sigma)
    assert mgr.is_active("ps", "MODEL_DIVERGENCE")
    ev = drive(mgr, times(12.1, 30.0), residual_N=sigma, residual_sigma_N=sigma)
    (clear,) = only(ev, "MODEL_DIVERGENCE")
    # max(latch 3 s, 10 s / 2) = 5 s after the residual came back under
    assert 12.1 + 5.0 - 1e-6 <= clear.t_s <= 12.1 + 5.0 + DT + 1e-6
    assert clear.level == Level.OK


# ------------------------------------------------------------------------------------------
# Anti-chatter, combination, diagnostics
# ------------------------------------------------------------------------------------------

FLICKER = {
    # code: (keyword arguments as functions of an "above" flag)
    "OVERLOAD": lambda up: dict(hook_load_N=RATED_N * (1.003 if up else 0.997)),
    "DAF_EXCEEDED": lambda up: dict(daf=1.101 if up else 1.099),
    "SLACK_WIRE": lambda up: dict(min_tension_N=19_000.0 if up else 21_000.0),
    "SENSOR_DISAGREE": lambda up: dict(
        pin_difference_N=0.05 * (STATIC_N + BLOCK_N) * PIN_PER_HOOK * (1.02 if up else 0.98),
        predicted_pin_difference_N=0.0, static_load_N=STATIC_N),
    "MODEL_DIVERGENCE": lambda up: dict(residual_N=4.1e3 if up else 3.9e3,
                                        residual_sigma_N=1e3),
}

SETTLED = {
    "OVERLOAD": dict(hook_load_N=0.95 * RATED_N),
    "DAF_EXCEEDED": dict(daf=1.05),
    "SLACK_WIRE": dict(min_tension_N=300e3),
    "SENSOR_DISAGREE": dict(pin_difference_N=1e3, predicted_pin_difference_N=0.0,
                            static_load_N=STATIC_N),
    "MODEL_DIVERGENCE": dict(residual_N=1e3, residual_sigma_N=1e3),
}


#: how long a code's condition must hold before it is raised [s]
RAISE_DELAY = {"MODEL_DIVERGENCE": 10.0, "SENSOR_DISAGREE": DISAGREE_RAISE_DELAY_S}


@pytest.mark.parametrize("code", sorted(FLICKER))
def test_flicker_at_10hz_for_60s_gives_one_raise_then_one_clear(mgr, code):
    events = []
    rng = np.random.default_rng(7)
    ts = times(0.0, 60.0)
    # alternate every sample for 30 s, then a random flicker (fixed seed)
    ups = [i % 2 == 0 for i in range(300)] + list(rng.random(len(ts) - 300) < 0.5)
    for t, up in zip(ts, ups):
        if t <= RAISE_DELAY.get(code, 0.0) + 1e-9:
            up = True  # needs that long over to raise at all
        up = True if t >= 60.0 - 1e-9 else up  # the condition ends after the 60 s sample
        events += mgr.update(float(t), "ps", **FLICKER[code](up))
    mine = only(events, code)
    assert len(mine) == 1 and mine[0].raised
    # settles on the safe side (clear side of any hysteresis): one clear, after the latch
    events = []
    for t in times(60.1, 80.0):
        events += mgr.update(float(t), "ps", **SETTLED[code])
    mine = only(events, code)
    assert len(mine) == 1 and not mine[0].raised
    delay = 5.0 if code == "MODEL_DIVERGENCE" else LATCH
    assert 60.1 + delay - 1e-6 <= mine[0].t_s <= 60.1 + delay + DT + 1e-6


def test_overload_sine_around_limit_gives_one_raise(mgr):
    # +-3 % at 0.13 Hz around 100 %: dips below the 98 % clear limit only briefly (< latch)
    load = lambda t: RATED_N * (1.0 + 0.03 * math.sin(2 * math.pi * 0.13 * t))  # noqa: E731
    ev = drive(mgr, times(0.0, 60.0), hook_load_N=load)
    assert [e.raised for e in only(ev, "OVERLOAD")] == [True]


def test_stale_outranks_warn_and_error_outranks_stale(cfg, mgr):
    v = InputValidator.from_config(cfg, start_s=0.0)
    mgr.update(0.0, "ps", daf=1.2)
    assert mgr.level("ps") == Level.WARN
    mgr.update_inputs(3.0, stale=v.stale_sources(3.0))  # nothing ever received
    assert mgr.level("ps") == Level.STALE
    mgr.update(3.0, "ps", hook_load_N=1.1 * RATED_N)
    assert mgr.level("ps") == Level.ERROR
    assert [e.code for e in mgr.active() if e.crane == "ps"] == [
        "OVERLOAD", "DAF_EXCEEDED", "SENSOR_STALE"]


def test_diagnostics_summarise_every_code_per_crane(mgr):
    mgr.update(0.0, "ps", hook_load_N=1.05 * RATED_N)
    ps, sb = mgr.diagnostics()
    assert ps.name == "hoist_estimator/ps/alarms" and sb.name == "hoist_estimator/sb/alarms"
    assert list(ps.values) == list(ALARM_CODES)
    assert ps.level == Level.ERROR and ps.message == "OVERLOAD"
    assert ps.values["OVERLOAD"].startswith("ERROR: hook load 7455 t")
    assert all(ps.values[c] == "OK" for c in ALARM_CODES if c != "OVERLOAD")
    assert sb.level == Level.OK and sb.message == "OK"


def test_active_event_refreshes_value_keeps_raise_time(mgr):
    mgr.update(0.0, "ps", hook_load_N=1.01 * RATED_N)
    mgr.update(0.1, "ps", hook_load_N=1.04 * RATED_N)
    (a,) = mgr.active()
    assert a.t_s == 0.0 and a.value == pytest.approx(1.04 * RATED_N)
    assert f"{1.04 * 7100:.0f} t" in a.message


def test_nan_or_missing_measurement_keeps_state(mgr):
    mgr.update(0.0, "ps", hook_load_N=1.05 * RATED_N)
    assert drive(mgr, times(0.1, 20.0), hook_load_N=math.nan) == []
    assert mgr.is_active("ps", "OVERLOAD")


def test_unknown_crane_is_a_caller_error(mgr):
    with pytest.raises(ValueError, match="unknown crane 'xx'"):
        mgr.update(0.0, "xx", daf=1.0)


def test_time_going_back_does_not_shorten_the_latch(mgr):
    mgr.update(10.0, "ps", min_tension_N=0.0)
    mgr.update(10.1, "ps", min_tension_N=1e6)
    # a late update stamped far earlier must not count as time passing or run timers backwards
    assert mgr.update(5.0, "ps", min_tension_N=1e6) == []
    assert mgr.update(13.0, "ps", min_tension_N=1e6) == []
    (clear,) = mgr.update(13.1, "ps", min_tension_N=1e6)
    assert clear.t_s == pytest.approx(13.1)


def test_normal_hour_raises_nothing(cfg, mgr):
    """An hour at 10 Hz of a calm dual lift: 2 % load fluctuation, DAF 1.05, pins agreeing."""
    rng = np.random.default_rng(2017)
    n = 36_000
    t = np.arange(n) * DT
    # sum of three wave-frequency components, 2 % of the static load in amplitude in total
    phases = rng.uniform(0, 2 * np.pi, 3)
    wave = sum(np.sin(2 * np.pi * f * t + p) for f, p in zip((0.08, 0.11, 0.14), phases)) / 3
    hook = STATIC_N * (1.0 + 0.02 * wave)
    daf = 1.05 + 0.005 * np.sin(2 * np.pi * t / 600.0)
    min_tension = hook / 80 * 0.97  # falls share the load, 3 % spread
    pin_noise = rng.normal(0.0, math.sqrt(2) * 2000.0, n)  # two pins, 2 kN noise each
    predicted = 3e3 * np.sin(2 * np.pi * 0.11 * t)
    sigma = 15e3
    residual = rng.normal(0.0, sigma, n)
    events = []
    for crane in ("ps", "sb"):
        for i in range(n):
            events += mgr.update(
                float(t[i]), crane, hook_load_N=float(hook[i]), daf=float(daf[i]),
                min_tension_N=float(min_tension[i]),
                pin_difference_N=float(predicted[i] + pin_noise[i]),
                predicted_pin_difference_N=float(predicted[i]), static_load_N=STATIC_N,
                residual_N=float(residual[i]), residual_sigma_N=sigma,
            )
    assert events == []
    assert mgr.active() == [] and mgr.level("ps") == mgr.level("sb") == Level.OK


def test_custom_limits_without_a_config_file(cfg):
    lim = {"main": CraneAlarmLimits(rated_capacity_N=1e6, pin_force_per_hook_load=0.1)}
    m = AlarmManager(cfg.alarms, lim, gravity_m_per_s2=10.0)
    (ev,) = m.update(0.0, "main", hook_load_N=1.5e6)
    assert "150 t above 100 % of rated 100 t" in ev.message


def test_estimation_core_imports_no_ros():
    code = (
        "import sys\n"
        "import hoist_estimator.estimation.alarms, hoist_estimator.estimation.inputs\n"
        "import hoist_estimator.estimation.records\n"
        "bad = [m for m in sys.modules if m.split('.')[0] in ('rclpy', 'rosbags')]\n"
        "assert not bad, bad\n"
    )
    subprocess.run([sys.executable, "-c", code], check=True)


def test_without_latch_the_same_flicker_chatters(cfg):
    """Control for the anti-chatter test: the flicker does cross the threshold every sample."""
    no_latch = dataclasses.replace(cfg.alarms, latch_time_s=0.0)
    m = AlarmManager(no_latch, crane_alarm_limits(cfg))
    events = []
    for i, t in enumerate(times(0.0, 60.0)):
        events += m.update(float(t), "ps", **FLICKER["SLACK_WIRE"](i % 2 == 0))
    assert len([e for e in events if e.raised]) == 301  # every other sample of 601
