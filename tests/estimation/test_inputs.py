"""Tests of hoist_estimator.estimation.inputs: finite, in range, known, in order, fresh.

Bounds are written here from their documented values (|heave| <= 20 m, |roll|,|pitch| <=
0.35 rad, pin force <= 2.5 x the rated pin force, ...) and the rated pin force from thesis
eq. 3.1 by hand, not read back from the validator.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from hoist_estimator.estimation.inputs import (
    MRU_SOURCE,
    CraneInputSpec,
    InputLimits,
    InputValidator,
    rated_pin_force_N,
)
from hoist_estimator.estimation.records import (
    CraneStateSample,
    Level,
    MruSample,
    PinSample,
    Source,
)
from hoist_estimator.io.config import load_config

G = 9.81
# 7100 t on 80 falls: 870.6 kN per wire; the pin carries both wires over its sheave (beta 0)
RATED_PIN_N = 2 * 7100e3 * G / 80
PIN_MAX_N = 2.5 * RATED_PIN_N


@pytest.fixture(scope="module")
def cfg():
    return load_config()


@pytest.fixture()
def v(cfg) -> InputValidator:
    return InputValidator.from_config(cfg, start_s=0.0)


def mru(t=0.0, **kw) -> MruSample:
    base = dict(heave_m=0.3, roll_rad=0.01, pitch_rad=-0.005, heave_rate=0.1, roll_rate=0.0,
                pitch_rate=0.0, heave_accel=0.05, roll_accel=0.0, pitch_accel=0.0)
    base.update(kw)
    return MruSample(t, **base)


def state(t=0.0, crane="ps", **kw) -> CraneStateSample:
    base = dict(boom_angle_rad=1.0472, slew_angle_rad=0.3, hoist_length_m=60.0,
                winch_payout_m=(0.0, 0.1, 0.0, 0.1), winch_speed_m_s=(0.0, 0.0, 0.0, 0.0))
    base.update(kw)
    return CraneStateSample(t, crane, **base)


def pin(t=0.0, crane="ps", sid=1, force=754e3) -> PinSample:
    return PinSample(t, crane, sid, force)


def fields(check):
    return [i.field for i in check.issues]


# ------------------------------------------------------------------------------------------
# Rated pin force (thesis eq. 3.1) and the configured sources
# ------------------------------------------------------------------------------------------


def test_rated_pin_force_follows_eq_3_1():
    assert rated_pin_force_N(7100e3 * G, 80, 0.0) == pytest.approx(1.741275e6, rel=1e-6)
    # beta = 60 deg: cos = 0.5, the pin force equals one wire force
    assert rated_pin_force_N(8e6, 80, math.pi / 3) == pytest.approx(1e5, rel=1e-12)
    with pytest.raises(ValueError):
        rated_pin_force_N(1e6, 0, 0.0)


def test_from_config_expects_mru_state_and_two_pins_per_crane(v):
    assert [str(s) for s in v.sources] == [
        "mru", "ps/state", "ps/pin1", "ps/pin2", "sb/state", "sb/pin1", "sb/pin2"]
    # 4-winch thialf reeving; rated pin force from 7100 t, 80 falls, beta 0
    spec = v.crane_spec("ps")
    assert spec.n_winches == 4 and spec.sensor_ids == (1, 2)
    assert spec.rated_pin_force_N == pytest.approx(RATED_PIN_N, rel=1e-12)


# ------------------------------------------------------------------------------------------
# Non-finite values
# ------------------------------------------------------------------------------------------


def test_valid_samples_are_accepted(v):
    for check in (v.check_mru(mru()), v.check_crane_state(state()), v.check_pin(pin())):
        assert check.accepted and check.issues == () and not check.late


@pytest.mark.parametrize("name", ["heave_m", "roll_rad", "pitch_rate"])
@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
def test_mru_non_finite_required_field_is_invalid(v, name, bad):
    check = v.check_mru(mru(**{name: bad}))
    assert not check.accepted and fields(check) == [name]
    assert "not a finite number" in check.issues[0].message
    assert check.issues[0].crane is None  # the MRU concerns every crane


def test_mru_nan_accelerations_are_not_provided_not_invalid(v):
    check = v.check_mru(mru(heave_accel=math.nan, roll_accel=math.nan, pitch_accel=math.nan))
    assert check.accepted and check.issues == ()
    assert check.not_provided == ("heave_accel", "roll_accel", "pitch_accel")


def test_mru_infinite_acceleration_is_invalid(v):
    check = v.check_mru(mru(roll_accel=math.inf))
    assert not check.accepted and fields(check) == ["roll_accel"]


def test_pin_nan_and_inf_are_invalid(v):
    for t, bad in ((0.0, math.nan), (0.1, math.inf)):
        check = v.check_pin(pin(t, force=bad))
        assert not check.accepted and fields(check) == ["pin_force_N"]
        assert check.issues[0].crane == "ps"


def test_state_non_finite_fields_are_invalid(v):
    check = v.check_crane_state(state(slew_angle_rad=math.nan, hoist_length_m=math.inf,
                                      winch_payout_m=(0.0, math.nan, 0.0, 0.0)))
    assert not check.accepted
    assert fields(check) == ["slew_angle_rad", "hoist_length_m", "winch_payout_m[1]"]


def test_stamp_not_finite_is_invalid(v):
    check = v.check_pin(pin(math.nan))
    assert not check.accepted and fields(check) == ["t_s"]


# ------------------------------------------------------------------------------------------
# Physical ranges
# ------------------------------------------------------------------------------------------


def test_negative_pin_force_is_invalid(v):
    check = v.check_pin(pin(force=-5_000.0))
    assert not check.accepted
    (issue,) = check.issues
    assert issue.value == -5_000.0 and issue.limit == 0.0 and "-5.0 kN" in issue.message


def test_absurd_pin_force_is_invalid_and_the_bound_is_2_5_rated(v):
    check = v.check_pin(pin(0.0, force=1e8))
    assert not check.accepted
    (issue,) = check.issues
    assert issue.value == 1e8 and issue.limit == pytest.approx(PIN_MAX_N, rel=1e-12)
    assert "100000 kN" in issue.message and f"{PIN_MAX_N / 1e3:.0f} kN" in issue.message
    assert v.check_pin(pin(0.1, force=PIN_MAX_N * 0.999)).accepted
    assert not v.check_pin(pin(0.2, force=PIN_MAX_N * 1.001)).accepted
    assert v.check_pin(pin(0.3, force=0.0)).accepted


@pytest.mark.parametrize(
    "kw, field, limit",
    [
        (dict(heave_m=20.5), "heave_m", 20.0),
        (dict(heave_m=-25.0), "heave_m", 20.0),
        (dict(roll_rad=0.36), "roll_rad", 0.35),
        (dict(pitch_rad=-0.4), "pitch_rad", 0.35),
    ],
)
def test_mru_out_of_range(v, kw, field, limit):
    check = v.check_mru(mru(**kw))
    assert not check.accepted and fields(check) == [field]
    assert check.issues[0].limit == limit


def test_mru_range_edges_accepted(v):
    assert v.check_mru(mru(0.0, heave_m=-20.0, roll_rad=0.35, pitch_rad=-0.35)).accepted


@pytest.mark.parametrize(
    "kw, field",
    [
        (dict(boom_angle_rad=0.0), "boom_angle_rad"),
        (dict(boom_angle_rad=-0.1), "boom_angle_rad"),
        (dict(boom_angle_rad=math.pi / 2), "boom_angle_rad"),
        (dict(hoist_length_m=0.0), "hoist_length_m"),
        (dict(hoist_length_m=500.01), "hoist_length_m"),
        (dict(winch_speed_m_s=(0.0, 2.5, 0.0, 0.0)), "winch_speed_m_s[1]"),
        (dict(winch_speed_m_s=(0.0, 0.0, 0.0, -2.01)), "winch_speed_m_s[3]"),
    ],
)
def test_crane_state_out_of_range(v, kw, field):
    check = v.check_crane_state(state(**kw))
    assert not check.accepted and fields(check) == [field]


def test_crane_state_range_edges_accepted(v):
    assert v.check_crane_state(state(0.0, hoist_length_m=500.0,
                                     winch_speed_m_s=(2.0, -2.0, 0.0, 0.0))).accepted


@pytest.mark.parametrize("n", [0, 3, 5])
def test_wrong_winch_array_length(v, n):
    check = v.check_crane_state(state(winch_payout_m=(0.0,) * n))
    assert not check.accepted and fields(check) == ["winch_payout_m"]
    issue = check.issues[0]
    assert issue.value == n and issue.limit == 4 and f"{n} entries, expected 4" in issue.message


def test_numpy_winch_arrays_accepted(v):
    assert v.check_crane_state(state(winch_payout_m=np.zeros(4),
                                     winch_speed_m_s=np.full(4, 0.5))).accepted


def test_custom_limits_and_two_winch_crane():
    spec = CraneInputSpec(sensor_ids=(1, 2), n_winches=2, rated_pin_force_N=1e5)
    v = InputValidator({"main": spec}, 2.0, InputLimits(heave_max_m=5.0, pin_force_max_factor=1.5))
    assert not v.check_mru(mru(heave_m=6.0)).accepted
    assert v.check_crane_state(state(crane="main", winch_payout_m=(0.0, 0.0),
                                     winch_speed_m_s=(0.0, 0.0))).accepted
    assert not v.check_pin(pin(crane="main", force=1.6e5)).accepted
    assert v.check_pin(pin(crane="main", force=1.4e5)).accepted


# ------------------------------------------------------------------------------------------
# Unknown crane / sensor
# ------------------------------------------------------------------------------------------


def test_unknown_crane(v):
    for check in (v.check_pin(pin(crane="bow")), v.check_crane_state(state(crane="bow"))):
        assert not check.accepted and fields(check) == ["crane"]
        issue = check.issues[0]
        assert issue.crane is None  # not attributable: concerns every crane
        assert "unknown crane 'bow'" in issue.message and "'ps', 'sb'" in issue.message
    assert v.unattributed_rejected == 2


def test_unknown_sensor_id(v):
    check = v.check_pin(pin(sid=3))
    assert not check.accepted and fields(check) == ["sensor_id"]
    assert check.issues[0].crane == "ps" and check.issues[0].value == 3.0
    assert "sensor id 3" in check.issues[0].message


# ------------------------------------------------------------------------------------------
# Time order: backwards, duplicates, late
# ------------------------------------------------------------------------------------------


def test_stamp_going_backwards_is_rejected_with_the_step_back(v):
    assert v.check_pin(pin(10.0)).accepted
    check = v.check_pin(pin(9.25))
    assert not check.accepted and fields(check) == ["t_s"]
    issue = check.issues[0]
    assert issue.value == pytest.approx(0.75) and issue.limit == 0.0
    assert "0.750 s" in issue.message
    assert v.last_stamp(Source("pin", "ps", 1)) == 10.0  # the rejected stamp is not kept
    assert v.check_pin(pin(10.1)).accepted
    # another source is independent
    assert v.check_pin(pin(9.9, sid=2)).accepted
    assert v.counts(Source("pin", "ps", 1)).rejected == 1


def test_duplicate_stamps_rejected_silently_and_counted(v):
    assert v.check_mru(mru(1.0)).accepted
    for _ in range(3):
        check = v.check_mru(mru(1.0))
        assert not check.accepted and check.duplicate and check.issues == ()
    assert v.counts(MRU_SOURCE).duplicates == 3 and v.duplicates == 3
    assert v.counts(MRU_SOURCE).accepted == 1 and v.counts(MRU_SOURCE).rejected == 0


def test_late_sample_accepted_but_flagged(v):
    assert v.check_mru(mru(10.0)).accepted
    check = v.check_pin(pin(9.0))  # 1.0 s behind the newest stamp of any source (tol 0.5 s)
    assert check.accepted and check.late and check.lateness_s == pytest.approx(1.0)
    check = v.check_pin(pin(9.7, sid=2))  # 0.3 s behind: within the tolerance
    assert check.accepted and not check.late and check.lateness_s == pytest.approx(0.3)
    assert v.counts(Source("pin", "ps", 1)).late == 1


# ------------------------------------------------------------------------------------------
# Staleness
# ------------------------------------------------------------------------------------------


def feed_all(v, t, skip=()):
    v.check_mru(mru(t))
    for crane in ("ps", "sb"):
        v.check_crane_state(state(t, crane))
        for sid in (1, 2):
            if (crane, sid) not in skip:
                v.check_pin(pin(t, crane, sid))


def test_gap_of_10s_on_one_pin_goes_stale_and_recovers(v):
    silent = Source("pin", "sb", 1)
    history = []
    for k in range(251):  # 25 s at 10 Hz; sb/pin1 silent from 5.0 s to 15.0 s
        t = 0.1 * k
        feed_all(v, t, skip=[("sb", 1)] if 5.0 - 1e-9 <= t < 15.0 - 1e-9 else [])
        history.append((t, v.stale_sources(t)))
    for t, stale in history:
        if 4.9 + 2.0 + 1e-6 < t < 15.0 - 1e-6:  # older than the 2 s timeout, not yet back
            assert [s for s, _ in stale] == [silent]
            assert stale[0][1] == pytest.approx(t - 4.9)  # age from the last sample at 4.9 s
        else:
            assert stale == [], t
    last_ages = [s[0][1] for t, s in history if s]
    assert max(last_ages) == pytest.approx(10.0)  # 14.9 - 4.9


def test_source_never_heard_from_goes_stale_after_the_timeout(cfg):
    v = InputValidator.from_config(cfg, start_s=100.0)
    assert v.stale_sources(101.9) == []
    stale = v.stale_sources(102.5)
    assert [str(s) for s, _ in stale] == [str(s) for s in v.sources]
    assert all(age == pytest.approx(2.5) for _, age in stale)


def test_invalid_samples_do_not_keep_a_source_fresh(v):
    v.check_pin(pin(0.0))
    for k in range(1, 40):
        assert not v.check_pin(pin(0.1 * k, force=math.nan)).accepted
    assert Source("pin", "ps", 1) in dict(v.stale_sources(3.9))


def test_input_diagnostics(v):
    feed_all(v, 0.0, skip=[("ps", 2)])
    v.check_mru(mru(0.0))  # duplicate
    recs = {r.name: r for r in v.diagnostics(2.5)}
    assert recs["hoist_estimator/input/ps/pin2"].level == Level.STALE
    assert "no data yet for 2.5 s" in recs["hoist_estimator/input/ps/pin2"].message
    mru_rec = recs["hoist_estimator/input/mru"]
    assert mru_rec.level == Level.STALE and mru_rec.values["duplicates"] == "1"
    recs = {r.name: r for r in v.diagnostics(1.0)}
    assert recs["hoist_estimator/input/ps/pin1"].level == Level.OK
    assert recs["hoist_estimator/input/ps/pin1"].values["age_s"] == "1.000"


def test_validators_share_no_state(cfg):
    a = InputValidator.from_config(cfg)
    b = InputValidator.from_config(cfg)
    assert a.check_pin(pin(5.0)).accepted
    assert b.check_pin(pin(1.0)).accepted  # not "backwards": b has its own stamps
    assert b.last_stamp(MRU_SOURCE) is None and a.last_stamp(Source("pin", "ps", 1)) == 5.0


# ------------------------------------------------------------------------------------------
# Stamps that run ahead of the inputs' time (max_lead_s, default 1 s)
# ------------------------------------------------------------------------------------------


class Clock:
    """A settable receiver clock (seconds in the stamps' time base)."""

    def __init__(self, t=None):
        self.t = t

    def __call__(self):
        return self.t


def test_one_pin_stamped_an_hour_ahead_is_rejected_and_locks_nothing_out(v):
    feed_all(v, 10.0)
    check = v.check_pin(pin(10.05 + 3600.0))
    # held: not accepted, no alarm yet, the inputs' time unchanged
    assert not check.accepted and check.held and check.issues == ()
    assert check.lead_s == pytest.approx(3600.05)
    assert v.newest_s == 10.0 and v.last_stamp(Source("pin", "ps", 1)) == 10.0
    # the next good sample of any source rejects it: INPUT_INVALID, value = the lead
    check = v.check_mru(mru(10.1))
    assert check.accepted and fields(check) == ["t_s"]
    issue = check.issues[0]
    assert issue.source == Source("pin", "ps", 1) and issue.crane == "ps"
    assert issue.value == pytest.approx(3599.95) and issue.limit == 1.0
    assert "3600.0 s ahead" in issue.message
    # the pin's next real sample is accepted (not "going back in time")
    assert v.check_pin(pin(10.15)).accepted
    assert v.newest_s == pytest.approx(10.15)
    c = v.counts(Source("pin", "ps", 1))
    assert (c.accepted, c.rejected, c.ahead, c.held) == (2, 1, 1, 0)
    assert v.held() == {}
    assert v.stale_sources(10.2) == []


def test_a_stamp_within_the_bound_is_accepted(v):
    feed_all(v, 10.0)
    check = v.check_pin(pin(10.95))
    assert check.accepted and check.lead_s == pytest.approx(0.95)
    # the bound counts from the newest accepted stamp, now 10.95
    assert v.check_pin(pin(11.9, sid=2)).accepted
    assert v.check_pin(pin(12.95, sid=1)).held


def test_a_source_whose_clock_runs_ahead_is_rejected_for_as_long_as_it_does(v):
    for k in range(30):
        t = 10.0 + 0.1 * k
        feed_all(v, t, skip=[("sb", 2)])
        check = v.check_pin(pin(t + 3600.0, "sb", 2))
        assert check.held and not check.accepted
    c = v.counts(Source("pin", "sb", 2))
    assert c.accepted == 0 and c.ahead == 29 and c.rejected == 29  # the last is still held
    assert v.newest_s == pytest.approx(12.9)
    assert Source("pin", "sb", 2) in dict(v.stale_sources(12.9))


def test_pins_of_one_crane_do_not_confirm_each_other(v):
    feed_all(v, 10.0)
    assert v.check_pin(pin(3610.0, "ps", 1)).held
    assert v.check_pin(pin(3610.0, "ps", 2)).held
    assert v.check_crane_state(state(3610.0, "ps")).held
    check = v.check_mru(mru(10.1))
    assert check.accepted and len(check.issues) == 3 and v.newest_s == pytest.approx(10.1)


def test_every_input_resuming_after_a_pause_is_accepted(cfg):
    # without a clock: the first resumed sample is held until another group confirms it
    v = InputValidator.from_config(cfg, start_s=0.0)
    feed_all(v, 10.0)
    assert v.check_mru(mru(25.0)).held
    assert v.check_mru(mru(25.1)).held  # same source: supersedes, confirms nothing
    check = v.check_crane_state(state(25.05, "ps"))
    assert check.accepted and check.issues == ()
    assert v.check_mru(mru(25.2)).accepted and v.check_pin(pin(25.06)).accepted
    assert v.counts(MRU_SOURCE).held == 2 and v.counts(MRU_SOURCE).ahead == 0
    # with a clock that saw the pause, the first resumed sample is accepted at once
    clock = Clock(100.0)
    v = InputValidator.from_config(cfg, start_s=0.0, clock=clock)
    feed_all(v, 10.0)
    clock.t = 115.0
    assert v.input_time_s() == pytest.approx(25.0)
    assert v.check_mru(mru(25.5)).accepted
    assert v.counts(MRU_SOURCE).held == 0


def test_the_clock_judges_the_first_sample(cfg):
    clock = Clock(50.0)
    v = InputValidator.from_config(cfg, start_s=50.0, clock=clock)
    assert v.input_time_s() == 50.0
    assert v.check_pin(pin(3650.0)).held
    check = v.check_mru(mru(50.01))
    assert check.accepted and fields(check) == ["t_s"]
    assert v.check_pin(pin(50.02)).accepted
    # a clock that has no time yet (simulated time before /clock) is no reference
    v = InputValidator.from_config(cfg, clock=Clock(None))
    assert v.input_time_s() is None and v.check_pin(pin(3650.0)).accepted


def test_max_lead_is_a_limit(cfg):
    v = InputValidator.from_config(cfg, InputLimits(max_lead_s=5.0), start_s=0.0)
    feed_all(v, 10.0)
    assert v.check_pin(pin(14.9)).accepted
    assert v.check_pin(pin(20.0, sid=2)).held


# ------------------------------------------------------------------------------------------
# Rates against the configured ones
# ------------------------------------------------------------------------------------------


def test_diagnostics_report_each_rate_against_the_expected_one(v):
    for k in range(61):  # 6 s; everything at 10 Hz but ps/pin2 at 5 Hz
        t = 0.1 * k
        feed_all(v, t, skip=[("ps", 2)] if k % 2 else [])
    recs = {r.name: r for r in v.diagnostics(6.0)}
    mru_rec, slow = recs["hoist_estimator/input/mru"], recs["hoist_estimator/input/ps/pin2"]
    assert mru_rec.level == Level.OK and mru_rec.values["rate_hz"] == "10.00"
    assert mru_rec.values["expected_rate_hz"] == "10"
    assert slow.level == Level.WARN and slow.values["rate_hz"] == "5.00"
    assert slow.message == "rate 5.0 Hz, expected 10 Hz (0.8-1.25 x)"
    assert v.rate_hz(Source("pin", "sb", 1), 6.0) == pytest.approx(10.0)
    # not measured before a full window
    assert math.isnan(v.rate_hz(MRU_SOURCE, 4.9))
    assert v.diagnostics(4.9)[0].values["rate_hz"] == "nan"
