"""The live node in its own process, fed by the live bag player in another, observed by rclpy
subscribers in a third (real DDS, real bags)."""
from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from hoist_estimator.estimation.replay import replay
from hoist_estimator.io.config import load_config
from hoist_estimator.io.recording_bag import read_recording, write_recording
from hoist_estimator.simulation.crane_ops import CraneOpsScenario, simulate_crane_ops
from hoist_estimator.simulation.recording import PinStream
from hoist_estimator.simulation.schedule import WinchOperation

from .conftest import HERE, LIVE_REORDER_S, reorder_args, settle_s, spawn

CFG = load_config()
CLI = [sys.executable, "-m", "hoist_estimator.cli"]


@pytest.fixture(scope="module")
def bag(tmp_path_factory):
    """45 s of one crane: a hoist at 5 s; pin 2 silent from 30 s to 40 s (a 10 s dropout)."""
    sc = CraneOpsScenario(45.0, {"ps": [WinchOperation(5.0, -1.0, 0.1)]}, {"ps": 3000e3}, seed=9)
    rec = simulate_crane_ops(CFG, sc)
    p2 = rec.pin("ps", 2)
    keep = (p2.t_s < 30.0) | (p2.t_s >= 40.0)
    rec.pins = [p for p in rec.pins if p.sensor_id != 2] + [
        PinStream("ps", 2, p2.t_s[keep], p2.pin_force_N[keep])]
    path = tmp_path_factory.mktemp("node") / "lift"
    write_recording(rec, path)
    return path


def _start(cmd, env):
    return subprocess.Popen(cmd, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True)


def _stop(proc, timeout=10):
    """SIGINT, then read its output while it ends (a child whose pipe is full would never end
    while the parent only waits), killed after ``timeout`` [s]."""
    if proc.poll() is None:
        proc.send_signal(signal.SIGINT)
    try:
        return proc.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        proc.kill()
        return proc.communicate()


def _run_live(bag, env, rate, extra=None, record_s=60.0, echo=False, reorder_s=None):
    """Node, recorder (and ``extra`` scripts) up, the bag played at ``rate``; the node runs with
    ``reorder_s`` as its reorder window [s] if given, and is stopped once the bag's last window
    has been released."""
    args = () if reorder_s is None else reorder_args(reorder_s)
    node = _start(CLI + ["node", "--ros-args", "-p", "cranes:=[ps]", *args], env)
    echo_proc = (_start(CLI + ["echo", "/crane/ps/hook_load", "--count", "3", "--timeout", "60"],
                        env) if echo else None)
    rec = spawn("record_topics.py", "ps", str(record_s), env=env)
    assert json.loads(rec.stdout.readline())["kind"] == "ready"
    others = [spawn(s, *a, env=env) for s, a in (extra or [])]
    time.sleep(1.0)
    play = subprocess.run(CLI + ["play", str(bag), "--rate", str(rate), "--wait-subscribers",
                                 "40"], env=env, capture_output=True, text=True, timeout=180)
    time.sleep(settle_s() if reorder_s is None else settle_s(reorder_s))
    alive = node.poll() is None
    # a node still working through its queue on a loaded machine may take a while to log its
    # summary after SIGINT (a 10 s wait was once too short with 4 other busy processes)
    node_out = _stop(node, timeout=60)
    rec_out = _stop(rec)
    extra_out = [_stop(o) for o in others]
    if echo_proc is not None:
        extra_out.append(echo_proc.communicate(timeout=30))
        assert echo_proc.returncode == 0, extra_out[-1][1]
    assert play.returncode == 0, play.stderr
    lines = [json.loads(x) for x in rec_out[0].splitlines() if x.strip()]
    return alive, lines, node_out, extra_out


def test_live_replay_matches_offline_replay(bag, ros_env):
    env = dict(ros_env, PYTHONPATH=str(HERE / "scripts") + os.pathsep + ros_env["PYTHONPATH"])
    alive, lines, node_out, extra = _run_live(bag, env, rate=3.0, echo=True,
                                              reorder_s=LIVE_REORDER_S)
    assert alive, node_out[1][-2000:]
    # the node received every input in time (none dropped as late)
    assert " 0 late" in node_out[1], node_out[1][-2000:]
    # `hoist-estimator echo` received them too, printed as ros2 topic echo does
    import yaml
    docs = [d for d in yaml.safe_load_all(extra[-1][0]) if d]
    assert len(docs) == 3 and docs[0]["crane"] == "ps" and docs[0]["hook_load"] > 2.9e7
    live = {round(x["t"], 6): x["hook"] for x in lines if x["kind"] == "est"}
    offline = replay(CFG, read_recording(bag))
    est = offline.estimates["ps"]
    t0 = read_recording(bag).t0_ns
    off = {round((t0 + int(round(t * 1e9))) / 1e9, 6): h
           for t, h in zip(est["t_s"], est["hook_load_N"])}
    common = set(live) & set(off)
    assert len(common) >= 0.95 * len(off), (len(common), len(off))
    rel = np.array([abs(live[t] - off[t]) / off[t] for t in common])
    assert rel.max() < 1e-9, (np.median(rel), rel.max(), node_out[1][-600:])
    stamps = sorted(live)
    assert all(b > a for a, b in zip(stamps, stamps[1:]))  # strictly increasing output stamps


def test_bad_input_never_stops_the_node(bag, ros_env):
    env = dict(ros_env, PYTHONPATH=str(HERE / "scripts") + os.pathsep + ros_env["PYTHONPATH"])
    alive, lines, node_out, extra = _run_live(
        bag, env, rate=1.0, extra=[("inject_faults.py", ("ps", "60"))], record_s=80.0)
    assert alive, node_out[1][-2000:]
    faults = [json.loads(x)["fault"] for x in extra[0][0].splitlines() if x.strip()]
    assert len(faults) == 8, faults
    alarms = [x for x in lines if x["kind"] == "alarm"]
    codes = {(a["code"], a["level"] > 0) for a in alarms}
    assert ("INPUT_INVALID", True) in codes
    assert ("SENSOR_STALE", True) in codes and ("SENSOR_STALE", False) in codes
    est = [x for x in lines if x["kind"] == "est"]
    t0 = est[0]["t"]
    truth = read_recording(bag, include_truth=True).truth_of("ps")
    # estimates kept coming through every fault and the dropout, and recovered within 5 s
    t = np.array([x["t"] - t0 for x in est])
    hook = np.array([x["hook"] for x in est])
    assert t[-1] > 42.0 and np.max(np.diff(t)) < 1.0
    late = t > 45.0 - 5.0
    true = np.interp(t[late], truth.t_s - truth.t_s[0], truth.hook_load_N)
    assert np.max(np.abs(hook[late] - true) / true) < 0.01
