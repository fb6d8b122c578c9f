"""The vessel network: the sensors (``hoist-estimator play``), the estimator node
(``hoist-estimator node``) and a monitor (``hoist-estimator echo``) on three hosts, network
namespaces linked by a bridge (:mod:`tests.ros.vessel_net`), with DDS discovery across them.

(a) the sensors' link is cut for 10 s and restored: SENSOR_STALE is raised and cleared, the
    estimates resume within 2 s of the link coming back;
(b) the node is killed (SIGKILL) and restarted: the monitor keeps receiving, and a monitor
    started after the restarted node's alarms still gets them (transient-local alarm topic);
(c) a monitor is killed: the node does not notice (its estimates keep their rate, nothing in
    its log).

Discovery: ``ROS_AUTOMATIC_DISCOVERY_RANGE=SUBNET`` (Fast DDS's multicast works across the
bridge) and ``ROS_STATIC_PEERS`` with the three addresses (unicast, so the test does not depend
on multicast). The processes use UDPv4 only (``FASTDDS_BUILTIN_TRANSPORTS=UDPv4``), as
processes on separate hosts would: the namespaces share /dev/shm, and Fast DDS's
shared-memory transport must not carry the data past a cut link (with its default transports
it did not use it between the namespaces either: the data stopped during a cut).

Root is needed for the namespaces (CI runs as root). As root, a machine that refuses them
(or lacks iproute2) fails the test with the command and the error; without root the test is
skipped with that reason (under ``CI=true`` it fails instead).
"""
from __future__ import annotations

import os
import re
import subprocess
import sys
import threading
import time

import pytest
import yaml

from hoist_estimator.ros.session import NodeProcess

from .conftest import REPO
from .vessel_net import NetnsError, VesselNet, sweep_leftovers, unavailable_reason

CLI = [sys.executable, "-m", "hoist_estimator.cli"]
BAG = REPO / "data" / "sample_lift"


class Monitor:
    """``hoist-estimator echo TOPIC`` in a namespace; each message (a YAML document ending
    with ``---``) is kept with its arrival time."""

    def __init__(self, prefix, topic, env, extra=()):
        self.topic = topic
        self.proc = subprocess.Popen(prefix + CLI + ["echo", topic, *extra], env=env,
                                     stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        self.docs: list[tuple[float, dict]] = []
        self._lock = threading.Lock()
        self._reader = threading.Thread(target=self._read, daemon=True)
        self._reader.start()

    def _read(self):
        lines = []
        for line in self.proc.stdout:
            if line.rstrip("\n") == "---":
                doc = yaml.safe_load("".join(lines))
                with self._lock:
                    self.docs.append((time.monotonic(), doc))
                lines = []
            else:
                lines.append(line)

    def snapshot(self):
        with self._lock:
            return list(self.docs)

    def wait_for(self, pred, timeout, what):
        """The first (arrival, doc) with ``pred(arrival, doc)`` within ``timeout`` [s]."""
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            hit = next(((t, d) for t, d in self.snapshot() if pred(t, d)), None)
            if hit:
                return hit
            if self.proc.poll() is not None:
                break
            time.sleep(0.05)
        raise AssertionError(f"{what}: not seen on {self.topic} within {timeout:g} s "
                             f"({len(self.docs)} messages; echo exit {self.proc.poll()}; "
                             f"stderr {self._stderr()!r})")

    def _stderr(self):
        if self.proc.poll() is None:
            return "(running)"
        return self.proc.stderr.read()[-500:]

    def kill(self):
        if self.proc.poll() is None:
            self.proc.kill()
        self.proc.wait()


def _stamp(doc):
    s = doc["header"]["stamp"]
    return s["sec"] + 1e-9 * s["nanosec"]


@pytest.fixture
def vessel_net():
    reason = unavailable_reason()
    if reason and os.geteuid() == 0:
        pytest.fail(f"network-namespace test cannot run: {reason}", pytrace=False)
    if reason:
        message = f"network-namespace test not run: {reason}"
        if os.environ.get("CI", "").lower() in ("1", "true", "yes"):
            pytest.fail(message)
        pytest.skip(message)
    sweep_leftovers()
    net = VesselNet()
    try:
        try:
            net.up()
        except NetnsError as err:
            pytest.fail(f"this machine refuses the network namespaces the test needs (running "
                        f"as root): {err}", pytrace=False)
        yield net
    finally:
        net.down()


@pytest.fixture
def net_env(ros_env, vessel_net):
    env = dict(ros_env)
    env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "SUBNET"
    env["ROS_STATIC_PEERS"] = vessel_net.static_peers()
    env["FASTDDS_BUILTIN_TRANSPORTS"] = "UDPv4"
    return env


def test_vessel_network_link_cut_node_restart_monitor_kill(vessel_net, net_env, tmp_path):
    net, env = vessel_net, net_env
    procs: list = []
    report = {}

    def start_node():
        node = NodeProcess(net.exec_prefix("est") + CLI + ["node"], env=env, cwd=tmp_path)
        procs.append(node)
        ready_s = node.wait_ready(180.0)
        return node, ready_s

    try:
        node, report["node_ready_s"] = start_node()
        est_a = Monitor(net.exec_prefix("mon"), "/crane/ps/hook_load", env)
        est_b = Monitor(net.exec_prefix("mon"), "/crane/ps/hook_load", env)
        alarms = Monitor(net.exec_prefix("mon"), "/crane/ps/alarm", env)
        procs += [est_a, est_b, alarms]
        player = subprocess.Popen(
            net.exec_prefix("sen") + CLI + ["play", str(BAG), "--wait-subscribers", "60"],
            env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
        procs.append(player)

        # estimates reach the monitor across the namespaces
        t_first, _ = est_a.wait_for(lambda t, d: True, 60.0, "a first estimate")
        time.sleep(4.0)

        # (a) the sensors' link cut for 10 s
        net.cut("sen")
        t_cut = time.monotonic()
        time.sleep(10.0)
        net.restore("sen")
        t_up = time.monotonic()
        raised, _ = alarms.wait_for(
            lambda t, d: d["code"] == "SENSOR_STALE" and d["level"] > 0 and t > t_cut,
            5.0, "SENSOR_STALE raised during the cut")
        before = [d for t, d in est_a.snapshot() if t < t_cut]
        last_stamp = _stamp(before[-1])
        resumed, _ = est_a.wait_for(
            lambda t, d: t > t_up and _stamp(d) > last_stamp + 9.0, 10.0,
            "an estimate from new inputs after the link came back")
        cleared, _ = alarms.wait_for(
            lambda t, d: d["code"] == "SENSOR_STALE" and d["level"] == 0 and t > t_up,
            15.0, "SENSOR_STALE cleared after the link came back")
        report.update(stale_after_cut_s=raised - t_cut, estimates_after_restore_s=resumed - t_up,
                      stale_cleared_after_restore_s=cleared - t_up)
        assert t_cut < raised < t_up, report
        assert resumed - t_up < 2.0, report
        # during the cut the node published no estimate from inputs it could not have had
        cut_docs = [d for t, d in est_a.snapshot() if t_cut + 1.0 < t < t_up]
        assert all(_stamp(d) < last_stamp + 2.0 for d in cut_docs), report

        # (b) the node killed and restarted; the monitors stay
        node.kill()
        t_kill = time.monotonic()
        node, report["restart_ready_s"] = start_node()
        t_back, doc = est_a.wait_for(lambda t, d: t > node.ready_at, 30.0,
                                     "an estimate of the restarted node")
        report["restart_first_estimate_s"] = t_back - t_kill
        # the restarted node's own alarms: a 4 s cut raises and clears SENSOR_STALE
        net.cut("sen")
        t_cut2 = time.monotonic()
        time.sleep(4.0)
        net.restore("sen")
        alarms.wait_for(lambda t, d: d["code"] == "SENSOR_STALE" and d["level"] > 0
                        and t > t_cut2, 5.0, "SENSOR_STALE of the restarted node")
        alarms.wait_for(lambda t, d: d["code"] == "SENSOR_STALE" and d["level"] == 0
                        and t > t_cut2 + 4.0, 15.0, "SENSOR_STALE cleared, restarted node")
        live = [(_stamp(d), d["code"], d["level"]) for t, d in alarms.snapshot() if t > t_cut2]
        late = Monitor(net.exec_prefix("mon"), "/crane/ps/alarm", env)
        procs.append(late)
        t_late0 = time.monotonic()
        t_late, _ = late.wait_for(
            lambda t, d: d["code"] == "SENSOR_STALE" and d["level"] == 0, 20.0,
            "the restarted node's latched SENSOR_STALE clear, at a monitor started late")
        report["late_monitor_latched_s"] = t_late - t_late0
        got = {(_stamp(d), d["code"], d["level"]) for t, d in late.snapshot()}
        assert set(live) <= got, (live, sorted(got))

        # (c) one monitor killed: the node does not notice
        time.sleep(2.0)
        est_a.kill()
        t_mkill = time.monotonic()
        time.sleep(5.0)
        arrivals = [t for t, d in est_b.snapshot()]
        n_before = sum(t_mkill - 4.0 < t <= t_mkill for t in arrivals)
        n_after = sum(t_mkill + 1.0 < t <= t_mkill + 5.0 for t in arrivals)
        window = [t for t in arrivals if t_mkill - 4.0 < t <= t_mkill + 5.0]
        report.update(estimates_4s_before_monitor_kill=n_before,
                      estimates_4s_after_monitor_kill=n_after,
                      largest_gap_around_monitor_kill_s=max(
                          b - a for a, b in zip(window, window[1:])))
        assert node.poll() is None, node.tail()
        assert n_before >= 30 and abs(n_after - n_before) <= 0.2 * n_before, report
        assert report["largest_gap_around_monitor_kill_s"] < 1.0, report
        # nothing in the node's log but its alarms (``<crane> <CODE> level N: ...``)
        after_kill = [line for t, line in node.lines if t > t_mkill]
        noticed = [x for x in after_kill if ("[ERROR]" in x or "[WARN]" in x)
                   and not re.search(r"\]: \w+ [A-Z_]+ level \d", x)]
        assert not noticed, noticed
        print("vessel network:", report)
    finally:
        for p in procs:
            p.kill()
        net.down()
