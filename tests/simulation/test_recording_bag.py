"""A simulated recording survives a real bag round trip (mcap and sqlite3), and the bag has
the topics, types and rates of DESIGN.md."""
import numpy as np
import pytest
from rosbags.highlevel import AnyReader

from hoist_estimator.io.config import load_config
from hoist_estimator.io.recording_bag import read_recording, write_recording
from hoist_estimator.simulation.crane_ops import CraneOpsScenario, simulate_crane_ops
from hoist_estimator.simulation.schedule import WinchOperation


@pytest.fixture(scope="module")
def recording():
    cfg = load_config()
    ops = [WinchOperation(5.0, -0.5, 0.1)]
    sc = CraneOpsScenario(20.0, {"ps": ops, "sb": []}, {"ps": 3000e3, "sb": 2500e3}, seed=1)
    return simulate_crane_ops(cfg, sc)


@pytest.mark.parametrize("storage", ["mcap", "sqlite3"])
def test_round_trip(recording, tmp_path, storage):
    path = tmp_path / f"bag_{storage}"
    write_recording(recording, path, storage=storage)
    back = read_recording(path, include_truth=True)
    assert back.cranes == ["ps", "sb"]
    for p in recording.pins:
        q = back.pin(p.crane, p.sensor_id)
        np.testing.assert_array_equal(q.pin_force_N, p.pin_force_N)
        np.testing.assert_allclose(q.t_s, p.t_s, atol=1e-9)
    s, q = recording.state("ps"), back.state("ps")
    np.testing.assert_array_equal(q.winch_payout_m, s.winch_payout_m)
    np.testing.assert_array_equal(q.winch_speed_m_s, s.winch_speed_m_s)
    assert np.any(q.winch_speed_m_s < 0)  # the hoist is in the bag
    # without include_truth the truth stays out
    assert read_recording(path).truth == []
    with AnyReader([path]) as reader:
        topics = {c.topic: c.msgtype for c in reader.connections}
        counts = {c.topic: c.msgcount for c in reader.connections}
    assert topics == {
        "/mru/motion": "hoist_estimator/msg/VesselMotion",
        "/crane/ps/load_pin": "hoist_estimator/msg/LoadPin",
        "/crane/ps/state": "hoist_estimator/msg/CraneState",
        "/truth/crane/ps/hook_load": "hoist_estimator/msg/HookLoadEstimate",
        "/crane/sb/load_pin": "hoist_estimator/msg/LoadPin",
        "/crane/sb/state": "hoist_estimator/msg/CraneState",
        "/truth/crane/sb/hook_load": "hoist_estimator/msg/HookLoadEstimate",
    }
    assert counts["/mru/motion"] == 201            # 10 Hz over 20 s
    assert counts["/crane/ps/load_pin"] == 2 * 201  # two pins at 10 Hz


def test_start_cut(recording, tmp_path):
    path = tmp_path / "bag"
    write_recording(recording, path)
    cut = read_recording(path, start_s=10.0)
    assert cut.pin("ps", 1).t_s[0] >= 10.0
