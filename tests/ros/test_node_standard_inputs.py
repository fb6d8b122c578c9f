"""The live node fed standard ROS messages (sensor_msgs/Imu + nav_msgs/Odometry heave,
WrenchStamped load cells, JointState winches) by the bag player in another process, observed by
an rclpy subscriber in a third: the same estimates as the offline replay of the same lift
written in the package's own messages; a Float64 load cell without a header is stamped with
the receive time and /diagnostics says so; a bad inputs section stops the node with one
error line."""
from __future__ import annotations

import json
import os
import subprocess
import sys
import time

import numpy as np
import pytest

from hoist_estimator.estimation.replay import replay
from hoist_estimator.io.config import load_config
from hoist_estimator.io.recording_bag import read_recording, write_recording

from tests.io.test_standard_bags import STD_PARAMS, twin_lift

from .conftest import HERE, LIVE_REORDER_S, REPO, reorder_args, settle_s, spawn
from .test_node import _start, _stop

CFG = load_config()
CLI = [sys.executable, "-m", "hoist_estimator.cli"]
STD_TOPICS = ["/mru/imu", "/mru/heave", "/crane/ps/load_cell_*", "/crane/ps/joint_states"]


@pytest.fixture(scope="module")
def twins(tmp_path_factory):
    rec = twin_lift(45.0)
    root = tmp_path_factory.mktemp("live_twins")
    write_recording(rec, root / "own")
    write_recording(rec, root / "std", standard_messages=True)
    return root / "own", root / "std"


def _env(ros_env):
    return dict(ros_env, PYTHONPATH=str(HERE / "scripts") + os.pathsep + ros_env["PYTHONPATH"])


def test_live_node_on_standard_messages_matches_the_replay_of_its_twin(twins, ros_env):
    own, std = twins
    env = _env(ros_env)
    node = _start(CLI + ["node", "--ros-args", "--params-file", str(REPO / STD_PARAMS),
                         "-p", "cranes:=[ps]", *reorder_args(LIVE_REORDER_S)], env)
    rec = spawn("record_topics.py", "ps", "60", "--diagnostics=/diagnostics", env=env)
    assert json.loads(rec.stdout.readline())["kind"] == "ready"
    time.sleep(1.0)
    play = subprocess.run(CLI + ["play", str(std), "--rate", "3", "--wait-subscribers", "40",
                                 "--topics", *STD_TOPICS],
                          env=env, capture_output=True, text=True, timeout=180)
    time.sleep(settle_s(LIVE_REORDER_S))
    alive = node.poll() is None
    node_out = _stop(node, timeout=60)
    rec_out = _stop(rec)
    assert play.returncode == 0, play.stderr
    assert alive, node_out[1][-2000:]
    assert " 0 late" in node_out[1], node_out[1][-2000:]
    lines = [json.loads(x) for x in rec_out[0].splitlines() if x.strip()]
    live = {round(x["t"], 6): x["hook"] for x in lines if x["kind"] == "est"}
    offline = replay(CFG, read_recording(own))
    est = offline.estimates["ps"]
    t0 = read_recording(own).t0_ns
    off = {round((t0 + int(round(t * 1e9))) / 1e9, 6): h
           for t, h in zip(est["t_s"], est["hook_load_N"])}
    common = set(live) & set(off)
    assert len(common) >= 0.95 * len(off), (len(common), len(off))
    rel = np.array([abs(live[t] - off[t]) / off[t] for t in common])
    print(f"live (standard messages) vs offline (own messages): {len(common)} estimates, "
          f"largest relative difference {rel.max():.3g}")
    assert rel.max() < 1e-9, (np.median(rel), rel.max(), node_out[1][-600:])
    # every adapter is in /diagnostics, OK (every message has a header stamp)
    diag = {x["name"]: x for x in lines if x["kind"] == "diag"}
    for topic in ("mru/imu", "mru/heave", "crane/ps/load_cell_1", "crane/ps/load_cell_2",
                  "crane/ps/joint_states"):
        d = diag[f"hoist_estimator/adapter/{topic}"]
        assert d["level"] == 0 and d["values"]["issues"] == "0", d


def test_float64_pins_without_header_are_stamped_on_arrival(twins, ros_env, tmp_path):
    own, _ = twins
    env = _env(ros_env)
    params = tmp_path / "float64.params.yaml"
    params.write_text(
        "/**/hook_load_estimator:\n  ros__parameters:\n    inputs:\n      cranes:\n"
        "        ps:\n"
        "          pin1: {type: float64, topic: crane/ps/cell1_kN, scale: 1000.0}\n"
        "          pin2: {type: float64, topic: crane/ps/cell2_kN, scale: 1000.0}\n",
        encoding="utf-8")
    node = _start(CLI + ["node", "--ros-args", "--params-file", str(params),
                         "-p", "cranes:=[ps]"], env)
    rec = spawn("record_topics.py", "ps", "40", "--diagnostics=/diagnostics", env=env)
    assert json.loads(rec.stdout.readline())["kind"] == "ready"
    pub = spawn("pub_float64.py", "crane/ps/cell1_kN,crane/ps/cell2_kN", "1500.0", "4", "10",
                env=env)
    out = pub.communicate(timeout=120)
    assert pub.returncode == 0, out[1][-2000:]
    time.sleep(2.5)   # a /diagnostics period after the last message
    alive = node.poll() is None
    node_out = _stop(node, timeout=60)
    rec_out = _stop(rec)
    assert alive, node_out[1][-2000:]
    lines = [json.loads(x) for x in rec_out[0].splitlines() if x.strip()]
    diag = [x for x in lines if x["kind"] == "diag"
            and x["name"] == "hoist_estimator/adapter/crane/ps/cell1_kN"]
    assert diag, node_out[1][-2000:]
    last = diag[-1]
    assert last["level"] == 1 and "without a header stamp" in last["message"], last
    assert int(last["values"]["receive_time_stamped"]) >= 30
    assert last["values"]["receive_time_stamped"] == last["values"]["messages"]
    # the pins were used: the node's pin sources received them (at the receive time)
    pins = [x for x in lines
            if x["kind"] == "diag" and x["name"] == "hoist_estimator/input/ps/pin1"]
    assert pins and int(pins[-1]["values"]["accepted"]) >= 30, pins[-1:]


def test_a_bad_inputs_section_stops_the_node_with_one_error_line(ros_env, tmp_path):
    params = tmp_path / "bad.params.yaml"
    params.write_text(
        "/**/hook_load_estimator:\n  ros__parameters:\n    inputs:\n      cranes:\n"
        "        ps:\n          pin1: {type: wrench, topic: crane/ps/cell1, force: sideways}\n",
        encoding="utf-8")
    r = subprocess.run(CLI + ["node", "--ros-args", "--params-file", str(params)],
                       env=_env(ros_env), capture_output=True, text=True, timeout=120)
    assert r.returncode == 1, r.stderr[-2000:]
    errors = [x for x in r.stderr.splitlines() if "[ERROR]" in x]
    assert len(errors) == 1 and "inputs.cranes.ps.pin1.force: 'sideways' is not one of" in \
        errors[0], r.stderr[-2000:]
