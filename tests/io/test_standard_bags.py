"""One simulated lift written twice, in the package's messages and in standard ROS messages
(sensor_msgs/Imu + nav_msgs/Odometry heave, WrenchStamped load cells, JointState winches):
the offline replay gives the same estimates; bad standard messages give INPUT_INVALID.

The MRU of both bags gives no accelerations (NaN): the standard messages have no field for
the roll and pitch accelerations, so the twin in the package's messages carries none either.
"""
from __future__ import annotations

import json
import math

import numpy as np
import pytest

from hoist_estimator.estimation.replay import replay
from hoist_estimator.io.bags import BagWriter, open_bag, read_messages
from hoist_estimator.io.config import load_config
from hoist_estimator.io.recording_bag import read_recording, write_recording
from hoist_estimator.io.topic_map import load_topic_map
from hoist_estimator.io.typestore import build_typestore
from hoist_estimator.models import parse_cranes
from hoist_estimator.simulation.scenarios import LiftScenario, SeaState, simulate_lift

CFG = load_config()
STD_PARAMS = "config/hook_load_estimator.standard_messages.params.yaml"


def twin_lift(duration_s: float = 70.0):
    """A single lift on ps in Hs 2 m with a hoist (crane_ops), MRU without accelerations."""
    sc = LiftScenario(name="crane_ops", duration_s=duration_s,
                      sea=SeaState(2.0, 10.0, 3.3, math.radians(150.0)),
                      cranes=parse_cranes(CFG, "ps"), seed=3)
    rec, _ = simulate_lift(CFG, sc)
    for f in ("heave_accel", "roll_accel", "pitch_accel"):
        setattr(rec.mru, f, np.full(rec.mru.t_s.size, np.nan))
    return rec


@pytest.fixture(scope="module")
def bags(tmp_path_factory):
    rec = twin_lift()
    root = tmp_path_factory.mktemp("twins")
    write_recording(rec, root / "own")
    write_recording(rec, root / "std", standard_messages=True)
    return root / "own", root / "std"


def test_the_standard_bag_has_standard_types(bags):
    own, std = bags
    types = {t: i.msgtype for t, i in open_bag(std).topics.items()}
    assert types == {"/mru/imu": "sensor_msgs/msg/Imu", "/mru/heave": "nav_msgs/msg/Odometry",
                     "/crane/ps/load_cell_1": "geometry_msgs/msg/WrenchStamped",
                     "/crane/ps/load_cell_2": "geometry_msgs/msg/WrenchStamped",
                     "/crane/ps/joint_states": "sensor_msgs/msg/JointState",
                     "/truth/crane/ps/hook_load": "hoist_estimator/msg/HookLoadEstimate"}


def test_replay_of_the_twins_gives_the_same_estimates(bags):
    own, std = bags
    tm = load_topic_map(STD_PARAMS, CFG)
    a, b = read_recording(own), read_recording(std, topics=tm)
    assert a.t0_ns == b.t0_ns and b.meta["receive_time_stamped"] == {}
    # the samples: roll and pitch through the quaternion and the body rates differ by
    # rounding only; heave, its rate, pins and winches are the same numbers
    for f in ("t_s", "heave_m", "heave_rate"):
        assert np.array_equal(getattr(a.mru, f), getattr(b.mru, f)), f
    for f in ("roll_rad", "pitch_rad", "roll_rate", "pitch_rate"):
        assert np.max(np.abs(getattr(a.mru, f) - getattr(b.mru, f))) < 1e-17, f
    for p, q in zip(a.pins, b.pins, strict=True):
        assert (p.crane, p.sensor_id) == (q.crane, q.sensor_id)
        assert np.array_equal(p.t_s, q.t_s) and np.array_equal(p.pin_force_N, q.pin_force_N)
    for s, t in zip(a.states, b.states, strict=True):
        for f in ("t_s", "boom_angle_rad", "slew_angle_rad", "hoist_length_m",
                  "winch_payout_m", "winch_speed_m_s"):
            assert np.array_equal(getattr(s, f), getattr(t, f)), f
    ra, rb = replay(CFG, a), replay(CFG, b)
    ea, eb = ra.estimates["ps"], rb.estimates["ps"]
    assert ea["t_s"].size > 600 and np.array_equal(ea["t_s"], eb["t_s"])
    worst = {}
    for f in ("hook_load_N", "static_load_N", "plc_load_N", "corrected_load_N"):
        ok = np.isfinite(ea[f])
        assert np.array_equal(ok, np.isfinite(eb[f]))
        worst[f] = float(np.max(np.abs(ea[f][ok] - eb[f][ok]) / np.abs(ea[f][ok])))
    assert max(worst.values()) < 1e-9, worst
    assert [(x.code, x.t_s) for x in ra.alarms] == [(x.code, x.t_s) for x in rb.alarms]
    print(f"largest relative difference of the twins' estimates: {worst}")


def _faulty_copy(src, dst):
    """The standard bag with an unnormalised quaternion (Imu 300), a JointState without one
    winch's joint (message 400) and a NaN load cell (pin 1, message 500)."""
    ts = build_typestore()
    info = open_bag(src)
    counts: dict[str, int] = {}
    with BagWriter(dst, typestore=ts) as bag:
        for topic, ti in info.topics.items():
            bag.add_topic(topic, ti.msgtype, qos="sensor")
        for topic, t_ns, msg in read_messages(src, typestore=ts):
            k = counts[topic] = counts.get(topic, -1) + 1
            if topic == "/mru/imu" and k == 300:
                o = msg.orientation
                o.x, o.y, o.z, o.w = 2 * o.x, 2 * o.y, 2 * o.z, 2 * o.w
            elif topic == "/crane/ps/joint_states" and k == 400:
                keep = [i for i, n in enumerate(msg.name) if n != "ps_winch_lr"]
                msg.name = [msg.name[i] for i in keep]
                msg.position, msg.velocity = msg.position[keep], msg.velocity[keep]
            elif topic == "/crane/ps/load_cell_1" and k == 500:
                msg.wrench.force.z = math.nan
            bag.write(topic, t_ns, msg)


def test_bad_standard_messages_give_input_invalid(bags, tmp_path):
    _, std = bags
    bad = tmp_path / "faulty"
    _faulty_copy(std, bad)
    rec = read_recording(bad, topics=load_topic_map(STD_PARAMS, CFG))
    issues = rec.meta["adapter_issues"]
    assert "norm 2 is more than 0.01 from 1" in issues["/mru/imu"][1]
    assert "JointState lacks ps_winch_lr (position), ps_winch_lr (velocity)" in \
        issues["/crane/ps/joint_states"][1]
    assert "force is not finite" in issues["/crane/ps/load_cell_1"][1]
    result = replay(CFG, rec)
    invalid = [a for a in result.alarms if a.code == "INPUT_INVALID" and a.level]
    text = " | ".join(a.message for a in invalid)
    for what in ("mru", "roll_rad", "ps/state", "winch_payout_m[2]", "ps/pin1", "pin_force_N"):
        assert what in text, text
    # the estimate went on: one per MRU sample but the rejected one
    assert result.estimates["ps"]["t_s"].size >= 699


def test_cli_simulate_and_replay_with_standard_messages(tmp_path, capsys):
    from hoist_estimator.cli import main

    out = tmp_path / "std"
    assert main(["simulate", "--scenario", "free_hanging", "--cranes", "ps", "--duration", "12",
                 "--standard-messages", "--out", str(out), "--json"]) == 0
    assert set(json.loads(capsys.readouterr().out)["topics"]) == {
        "/mru/imu", "/mru/heave", "/crane/ps/load_cell_1", "/crane/ps/load_cell_2",
        "/crane/ps/joint_states", "/truth/crane/ps/hook_load"}
    assert main(["replay", str(out), "--cranes", "ps", "--topics", STD_PARAMS, "--json"]) == 0
    s = json.loads(capsys.readouterr().out)
    assert s["inputs"] == {"receive_time_stamped": {}, "adapter_issues": {}}
    assert s["cranes"]["ps"]["errors"]["hook_load_rms_percent"] < 1.0
    # without the map the bag has no sensor topics it knows: one line, exit 1
    assert main(["replay", str(out), "--cranes", "ps"]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "no sensor topics" in err[0], err
