"""kill -9 of the live node mid-lift and a restart from its state file.

The node runs in its own process with a state file, the bag player in another, a recorder in a
third (real DDS, own ROS domain, localhost discovery). The crane's friction is 1.4 times the
config's, and the node is killed (SIGKILL: no shutdown handler runs) after two operations, with
the sheaves stuck after a hoist whose attribution is still pending. A new node started with
the same state file must publish estimates within 2 s of having received every kind of input
(the MRU, the crane state, the pins: DDS discovers the running player's writers one by one,
0.1-3 s apart on a loaded machine; both times from the node's own log, since the recorder
receives the new node's estimates only once it has discovered its writer), the first of them
flagged re-initialising and within 0.5 % of the true static load, and raise no DAF_EXCEEDED.
(Without the state file the first estimate carries the stuck sheaves' step:
``tests/estimation/test_restart.py``.)
"""
from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import threading
import time

import numpy as np
import pytest

from hoist_estimator.estimation.crane_parameters import load_parameters
from hoist_estimator.io.config import load_config
from hoist_estimator.io.recording_bag import read_recording, write_recording
from hoist_estimator.models import friction_parameters
from hoist_estimator.simulation.crane_ops import CraneOpsScenario, simulate_crane_ops
from hoist_estimator.simulation.schedule import WinchOperation

from .conftest import spawn

CFG = load_config()
CLI = [sys.executable, "-m", "hoist_estimator.cli"]
RATE = 2.0
KILL_AT_S = 66.0      # bag time: after the hoist at 45-57 s, before its attribution (69 s)


@pytest.fixture(scope="module")
def bag(tmp_path_factory):
    f = CFG.effects.sheave_friction
    ops = [WinchOperation(5.0, 1.0, 0.1), WinchOperation(45.0, -1.2, 0.1)]
    sc = CraneOpsScenario(110.0, {"ps": ops}, {"ps": 3000e3}, seed=17,
                          friction=friction_parameters(CFG, mu_kin=1.4 * f.mu_kin,
                                                       mu_stat=1.4 * f.mu_stat))
    path = tmp_path_factory.mktemp("restart") / "lift"
    write_recording(simulate_crane_ops(CFG, sc), path)
    return path


class _Node:
    """A node process whose stderr is read in a thread (to see when it is ready)."""

    def __init__(self, env, state_file):
        cmd = CLI + ["node", "--ros-args", "-p", "cranes:=[ps]", "-p", "plant:=reeving",
                     "-p", f"state_file:={state_file}", "-p", "state_period_s:=0.5"]
        self.proc = subprocess.Popen(cmd, env=env, stdout=subprocess.DEVNULL,
                                     stderr=subprocess.PIPE, text=True)
        self.lines: list[tuple[float, str]] = []
        self.ready_wall = None
        #: wall time of the first input of each kind (the node logs "first input <kind>")
        self.first_input_walls: dict[str, float] = {}
        self.first_estimate_wall = None
        self._t = threading.Thread(target=self._read, daemon=True)
        self._t.start()

    def _read(self):
        for line in self.proc.stderr:
            self.lines.append((time.time(), line))
            if "hook_load_estimator: cranes" in line and self.ready_wall is None:
                self.ready_wall = time.time()
            if "first input" in line:
                kind = line.split("first input", 1)[1].split()[0]
                self.first_input_walls.setdefault(kind, time.time())
            if "first estimate published" in line and self.first_estimate_wall is None:
                self.first_estimate_wall = time.time()

    def wait_ready(self, timeout=120.0):
        end = time.time() + timeout
        while self.ready_wall is None and time.time() < end and self.proc.poll() is None:
            time.sleep(0.05)
        assert self.ready_wall is not None, "".join(x for _, x in self.lines)[-3000:]

    def log(self) -> str:
        return "".join(x for _, x in self.lines)


def test_kill_9_and_restart_resume_from_the_state_file(bag, scripts_env, tmp_path):
    state = tmp_path / "ps.state.yaml"
    rec_proc = spawn("record_topics.py", "ps", "200", env=scripts_env)
    assert json.loads(rec_proc.stdout.readline())["kind"] == "ready"
    node = _Node(scripts_env, state)
    node.wait_ready()
    play = subprocess.Popen(CLI + ["play", str(bag), "--rate", str(RATE), "--wait-subscribers",
                                   "40"], env=scripts_env, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    try:
        rec = read_recording(bag, include_truth=True)
        t0 = rec.t0_ns / 1e9
        # wait for the bag time of the kill, as the recorder sees it
        lines = []
        while True:
            line = rec_proc.stdout.readline()
            assert line, "recorder ended"
            x = json.loads(line)
            lines.append(x)
            if x["kind"] == "est" and x["t"] - t0 >= KILL_AT_S:
                break
        node.proc.send_signal(signal.SIGKILL)
        node.proc.wait(10)
        killed_wall = time.time()
        assert state.exists()
        saved = load_parameters(state)          # the state file is a parameters file too
        assert saved.friction["ps"].operations >= 1
        node2 = _Node(scripts_env, state)
        node2.wait_ready()
        assert "resuming from" in node2.log(), node2.log()[-2000:]
        out, err = play.communicate(timeout=180)
        assert play.returncode == 0, err
        time.sleep(1.5)
    finally:
        for p in (play,):
            if p.poll() is None:
                p.kill()
    node2.proc.send_signal(signal.SIGINT)
    node2.proc.wait(60)
    rec_proc.send_signal(signal.SIGINT)
    try:
        rest, _ = rec_proc.communicate(timeout=30)
    except subprocess.TimeoutExpired:
        # the recorder writes and flushes each line as it comes; on a loaded machine its DDS
        # shutdown can outlast the timeout, which loses nothing it has written
        rec_proc.kill()
        rest, _ = rec_proc.communicate()
    lines += [json.loads(x) for x in rest.splitlines() if x.strip()]
    est = [x for x in lines if x["kind"] == "est"]
    after = [x for x in est if x["wall"] > killed_wall]
    assert after, "no estimate after the restart"
    first = after[0]
    truth = rec.truth_of("ps")
    true0 = float(np.interp(first["t"] - t0, truth.t_s, truth.static_load_N))
    err0 = first["static"] / true0 - 1.0
    # from the moment the new node has every kind of input to its first estimate, both as the
    # node logs them (DDS discovery of the running player's writers takes its own 0.1-3 s
    # after the node is ready, one writer at a time, and the recorder's of the new node's
    # writer as long)
    kinds = {"MruSample", "CraneStateSample", "PinSample"}
    assert kinds <= set(node2.first_input_walls), node2.log()[-2000:]
    assert node2.first_estimate_wall is not None, node2.log()[-2000:]
    all_in_wall = max(node2.first_input_walls[k] for k in kinds)
    first_in_wall = min(node2.first_input_walls.values())
    resume_s = node2.first_estimate_wall - all_in_wall
    print(f"restart: node down {node2.ready_wall - killed_wall:.1f} s (process start and model "
          f"load), first input {first_in_wall - node2.ready_wall:.2f} s after it was "
          f"ready, every kind {all_in_wall - first_in_wall:.2f} s after that, first "
          f"estimate {resume_s:.2f} s after that ({first['wall'] - all_in_wall:.2f} s at the "
          f"recorder), static error {100 * err0:+.3f} %, status {first['status']}")
    assert resume_s < 2.0
    assert abs(err0) < 0.005
    assert first["status"] == 2                         # STATUS_REINITIALIZING
    alarms = [a for a in lines if a["kind"] == "alarm" and a["wall"] > killed_wall]
    assert not [a for a in alarms if a["code"] == "DAF_EXCEEDED" and a["level"] > 0], alarms
    # every later estimate stays within 0.5 % of the true static load
    static_err = [abs(x["static"] / float(np.interp(x["t"] - t0, truth.t_s,
                                                     truth.static_load_N)) - 1.0)
                  for x in after]
    assert max(static_err) < 0.005, max(static_err)
