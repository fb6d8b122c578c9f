"""The live node against a LoadPin stamped an hour ahead, sent among the bag's good ones.

The node runs in its own process, the bag player in another, the injector
(``scripts/inject_future_stamp.py``: one pin sample stamped +3600 s, 8 s into the bag) in a
third, and the recorder in a fourth (real DDS, own ROS domain, localhost discovery). The bad
stamp must be rejected at once (INPUT_INVALID), the estimates must keep coming with the bag's
stamps and equal the offline replay of the clean bag, and SENSOR_STALE must never be raised.
"""
from __future__ import annotations

import json

import numpy as np
import pytest

from hoist_estimator.estimation.replay import replay
from hoist_estimator.io.config import load_config
from hoist_estimator.io.recording_bag import read_recording, write_recording
from hoist_estimator.simulation.crane_ops import CraneOpsScenario, simulate_crane_ops
from hoist_estimator.simulation.schedule import WinchOperation

from .conftest import LIVE_REORDER_S
from .test_node import _run_live

CFG = load_config()
AT_S = 8.0


@pytest.fixture(scope="module")
def bag(tmp_path_factory):
    """25 s of one crane, a hoist at 5 s."""
    sc = CraneOpsScenario(25.0, {"ps": [WinchOperation(5.0, -1.0, 0.1)]}, {"ps": 3000e3},
                          seed=21)
    path = tmp_path_factory.mktemp("node_time") / "lift"
    write_recording(simulate_crane_ops(CFG, sc), path)
    return path


def test_a_pin_stamped_an_hour_ahead_is_rejected_and_the_estimates_go_on(bag, scripts_env):
    alive, lines, node_out, extra = _run_live(
        bag, scripts_env, rate=2.0, extra=[("inject_future_stamp.py", ("ps", str(AT_S), "60"))],
        record_s=60.0, reorder_s=LIVE_REORDER_S)
    assert alive, node_out[1][-2000:]
    sent = [json.loads(x) for x in extra[0][0].splitlines() if x.strip()]
    assert len(sent) == 1, extra[0]
    sent_at, bad = sent[0]["sent_at"], sent[0]["bad_stamp"]
    rec = read_recording(bag)
    t0 = rec.t0_ns / 1e9
    t_end = t0 + max(p.t_s[-1] for p in rec.pins)
    est = [x for x in lines if x["kind"] == "est"]
    alarms = [x for x in lines if x["kind"] == "alarm"]
    t = np.array([x["t"] for x in est])
    # sane stamps: never beyond the bag's end, strictly increasing, and they kept coming
    # after the bad sample up to the end of the bag
    assert t.max() <= t_end + 0.5, (t.max() - t_end)
    assert np.all(np.diff(t) > -1e-6)  # (ns stamps printed as float seconds)
    after = t[t > sent_at]
    assert after.size and after[-1] > t_end - 1.0
    assert np.max(np.diff(t[t > sent_at - 2.0])) < 0.5
    # rejected at once as INPUT_INVALID; SENSOR_STALE never raised
    assert not [a for a in alarms if a["code"] == "SENSOR_STALE" and a["level"] > 0], alarms
    raised = [a for a in alarms if a["code"] == "INPUT_INVALID" and a["level"] > 0]
    assert len(raised) == 1 and "ahead" in raised[0]["message"], alarms
    detect_s = raised[0]["t"] - sent_at
    # (an input alarm carries the node's input time, up to the reorder window before the stamp
    # of the sample that raised it)
    assert -(LIVE_REORDER_S + 0.25) < detect_s < 0.5, detect_s
    cleared = [a for a in alarms if a["code"] == "INPUT_INVALID" and a["level"] == 0]
    assert cleared and cleared[0]["t"] > raised[0]["t"]
    assert bad > t_end + 3000
    # and the estimates are those of the clean bag offline
    off_res = replay(CFG, rec)
    off = {round((rec.t0_ns + int(round(x * 1e9))) / 1e9, 6): h
           for x, h in zip(off_res.estimates["ps"]["t_s"], off_res.estimates["ps"]["hook_load_N"])}
    live = {round(x["t"], 6): x["hook"] for x in est}
    common = set(live) & set(off)
    assert len(common) >= 0.95 * len(off), (len(common), len(off))
    rel = max(abs(live[k] - off[k]) / off[k] for k in common)
    assert rel < 1e-9, (rel, node_out[1][-600:])
    print(f"bad stamp +{bad - sent_at:.0f} s: INPUT_INVALID {detect_s:+.3f} s after it was sent "
          f"(bag time), cleared {cleared[0]['t'] - raised[0]['t']:.1f} s later; "
          f"{after.size} estimates after it, last {t_end - after[-1]:.2f} s before the bag's end")
