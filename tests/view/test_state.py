""":class:`ViewState` through its API (no ROS, a hand-driven clock): tonnes, the capacity
share, the trend's spacing, window and incremental cursor, alarms raised and cleared,
diagnostics, staleness."""
from __future__ import annotations

import json

import pytest

from hoist_estimator.io.config import load_config
from hoist_estimator.ros.view.state import Estimate, ViewState, limits_from_config

CFG = load_config()
G = CFG.gravity_m_per_s2


class Clock:
    def __init__(self) -> None:
        self.t = 100.0

    def __call__(self) -> float:
        return self.t


def _est(t_s: float, tonnes: float) -> Estimate:
    n = tonnes * 1000 * G
    return Estimate(t_s, n, 0.01 * n, n, 1.02, 0.95 * n, 1 / 0.95, 1, False)


@pytest.fixture
def state():
    clock = Clock()
    s = ViewState(limits_from_config(CFG), G, stale_after_s=1.0, trend_window_s=60.0,
                  trend_step_s=0.5, clock=clock)
    s.clock = clock
    return s


def test_latest_estimate_in_tonnes_and_share(state):
    state.on_estimate("ps", _est(10.0, 3550.0))
    snap, _ = state.snapshot()
    json.dumps(snap, allow_nan=False)
    ps = snap["cranes"][0]
    assert ps["hook_load_t"] == pytest.approx(3550.0, abs=1e-3)
    assert ps["capacity_share"] == pytest.approx(3550.0 / CFG.cranes["ps"].rated_capacity_t,
                                                 abs=1e-5)
    assert ps["plc_load_t"] == pytest.approx(0.95 * 3550.0, abs=1e-3)
    assert ps["winch_mode"] == "hoisting" and not ps["stale"]
    assert snap["cranes"][1]["stale"] and snap["cranes"][1]["age_s"] is None  # sb: nothing yet
    assert snap["stale"]
    info = state.info()["cranes"][0]
    assert info["warning_fraction"] == 0.95
    assert info["overload_fraction"] == CFG.alarms.overload_fraction


def test_nan_becomes_null(state):
    state.on_estimate("ps", Estimate(1.0, float("nan"), 0.0, 0.0, float("inf"), 0.0, 1.0, 0,
                                     False))
    snap, _ = state.snapshot()
    json.dumps(snap, allow_nan=False)
    assert snap["cranes"][0]["hook_load_t"] is None and snap["cranes"][0]["daf"] is None


def test_stale_after_the_wall_clock_passes(state):
    for c in ("ps", "sb"):
        state.on_estimate(c, _est(10.0, 3000.0))
    assert not state.snapshot()[0]["stale"]
    state.clock.t += 1.01
    snap, _ = state.snapshot()
    assert snap["stale"] and all(c["stale"] for c in snap["cranes"])
    assert snap["cranes"][0]["age_s"] == pytest.approx(1.01)


def test_trend_spacing_window_and_cursor(state):
    for k in range(200):  # 20 s at 10 Hz
        state.on_estimate("ps", _est(0.1 * k, 3000.0 + k))
    snap, cursor = state.snapshot()
    trend = snap["cranes"][0]["trend"]
    assert snap["cranes"][0]["trend_reset"]
    assert len(trend) == 40 and trend[1][0] - trend[0][0] == pytest.approx(0.5)
    for k in range(200, 210):
        state.on_estimate("ps", _est(0.1 * k, 3000.0))
    snap, cursor = state.snapshot(cursor)
    assert not snap["cranes"][0]["trend_reset"] and len(snap["cranes"][0]["trend"]) == 2
    for k in range(210, 1000):  # 100 s: the window keeps the last 60 s
        state.on_estimate("ps", _est(0.1 * k, 3000.0))
    snap, _ = state.snapshot()
    t = [p[0] for p in snap["cranes"][0]["trend"]]
    assert t[-1] - t[0] <= 60.0 and t[-1] == pytest.approx(99.5)
    # time going back (a bag played again) restarts the trend
    state.on_estimate("ps", _est(5.0, 3000.0))
    snap, _ = state.snapshot(cursor)
    assert snap["cranes"][0]["trend_reset"] and len(snap["cranes"][0]["trend"]) == 1


def test_alarms_raise_refresh_clear(state):
    state.on_alarm("ps", 2, "OVERLOAD", "above", 7.2e7, 7.0e7, 50.0)
    state.on_alarm("sb", 1, "SENSOR_STALE", "pin 2 silent", 2.5, 2.0, 51.0)
    state.on_alarm("ps", 2, "OVERLOAD", "still above", 7.3e7, 7.0e7, 52.0)
    alarms = state.snapshot()[0]["alarms"]
    assert [(a["crane"], a["code"], a["level_name"]) for a in alarms] == [
        ("ps", "OVERLOAD", "ERROR"), ("sb", "SENSOR_STALE", "WARN")]
    assert alarms[0]["since_s"] == 50.0 and alarms[0]["stamp_s"] == 52.0
    assert alarms[0]["message"] == "still above"
    state.on_alarm("ps", 0, "OVERLOAD", "back below", 6.0e7, 7.0e7, 53.0)
    assert [a["code"] for a in state.snapshot()[0]["alarms"]] == ["SENSOR_STALE"]


def test_diagnostics_keep_the_latest_status_per_name(state):
    state.on_diagnostics([(0, "hoist_estimator/input/mru", "receiving", {}),
                          (1, "hoist_estimator/input/ps/pin2", "7 Hz", {"rate_hz": "7"})])
    state.clock.t += 2.0
    state.on_diagnostics([(2, "hoist_estimator/input/ps/pin2", "stale", {})])
    snap, _ = state.snapshot()
    d = {x["name"]: x for x in snap["diagnostics"]}
    assert d["hoist_estimator/input/ps/pin2"]["level_name"] == "ERROR"
    assert d["hoist_estimator/input/mru"]["age_s"] == 2.0 and snap["diagnostics_age_s"] == 0.0
