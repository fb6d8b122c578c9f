"""The live bag player: a real bag (BagWriter) played by ``hoist-estimator play`` onto real DDS,
received by an rclpy subscriber in another process.

The bag (``scripts/play_bag.py``) holds 3 s of /mru/motion at 10 Hz, two load pins at 10 Hz each,
the crane state at 5 Hz, and ground truth on /truth/ps/hook_load. Checked: every sensor message
arrives (best effort on localhost: at most 2 % loss allowed) in order, field for field with the
recorded header stamps; /truth is never published; arrival times follow the recorded log times
scaled by the rate; /clock carries the bag time; Ctrl-C stops cleanly.
"""
from __future__ import annotations

import json
import math
import os
import pty
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from hoist_estimator.io.bags import read_messages
from hoist_estimator.io.typestore import message_to_dict

from .conftest import HERE, run_cli, spawn

sys.path.insert(0, str(HERE / "scripts"))
from play_bag import (  # noqa: E402
    LOG_DELAY_NS,
    SENSOR_TOPICS,
    SPAN_S,
    TRUTH_TOPIC,
    TYPES,
    write_play_bag,
)


def _nan_as_string(value):
    if isinstance(value, dict):
        return {k: _nan_as_string(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_nan_as_string(v) for v in value]
    if isinstance(value, float) and math.isnan(value):
        return "nan"
    return value


@pytest.fixture
def bag(tmp_path):
    """(path, recorded) with recorded[topic] = [(log time [ns], fields as a plain dict), ...]."""
    path = tmp_path / "play3s"
    n_sensor = write_play_bag(path)
    recorded = {}
    for topic, t_ns, msg in read_messages(path):
        recorded.setdefault(topic, []).append((t_ns, _nan_as_string(message_to_dict(msg))))
    assert sum(len(recorded[x]) for x in SENSOR_TOPICS) == n_sensor == 107
    return path, recorded


def _play(bag_path, env, *args, clock=False):
    """Start the subscriber, play the bag through the CLI; return (stats, records, player)."""
    expected = 107
    specs = [f"{topic}={TYPES[topic]}" for topic in (*SENSOR_TOPICS, TRUTH_TOPIC)]
    if clock:
        specs.append("/clock=Clock")
    sub = spawn("bag_sub.py", str(expected), "2.0", "40", *specs, env=env)
    try:
        assert sub.stdout.readline().strip() == "ready", sub.communicate()[1][-2000:]
        player = run_cli("play", str(bag_path), "--wait-subscribers", "15", "--json", *args,
                         env=env, timeout=60)
        out, err = sub.communicate(timeout=30)
    finally:
        if sub.poll() is None:
            sub.kill()
            sub.communicate()
    assert player.returncode == 0, player.stderr[-2000:]
    assert sub.returncode == 0, err[-2000:]
    stats = json.loads(player.stdout)
    records = [json.loads(line) for line in out.splitlines()]
    return stats, records, player


def _check_played(stats, records, recorded, rate):
    # the player's own account: every sensor message, no /truth, subscribers were there
    assert stats["counts"] == {topic: len(recorded[topic]) for topic in sorted(SENSOR_TOPICS)}
    assert stats["subscribers_matched"] is True and stats["interrupted"] is False
    assert stats["passes"] == 1 and stats["rate"] == rate

    by_topic = {}
    for rec in records:
        by_topic.setdefault(rec["topic"], []).append(rec)
    assert TRUTH_TOPIC not in by_topic, "ground truth must never be published"

    total_recorded = sum(len(recorded[x]) for x in SENSOR_TOPICS)
    total_received = sum(len(by_topic.get(x, [])) for x in SENSOR_TOPICS)
    assert total_received >= 0.98 * total_recorded, (total_received, total_recorded)

    arrivals = []  # (receive time [s], recorded log time [ns]) of every matched message
    matched = {}
    for topic in SENSOR_TOPICS:
        received = by_topic.get(topic, [])
        assert len(received) >= 0.9 * len(recorded[topic]), topic
        # in order and field for field (header stamps included): the received messages are a
        # subsequence of the recorded ones, each equal to its recorded original
        index = -1
        indices = []
        for rec in received:
            for j in range(index + 1, len(recorded[topic])):
                if recorded[topic][j][1] == rec["msg"]:
                    index = j
                    break
            else:
                pytest.fail(f"{topic}: received message not in the recording after index "
                            f"{index}: {rec['msg']}")
            indices.append(index)
            arrivals.append((rec["recv"], recorded[topic][index][0]))
        matched[topic] = indices
        stamps = [rec["msg"]["header"]["stamp"] for rec in received]
        log_times = [recorded[topic][j][0] for j in indices]
        # header stamps as recorded (= log time - 2 ms in this bag), not restamped at playback
        assert [s["sec"] * 10**9 + s["nanosec"] for s in stamps] == [
            t - LOG_DELAY_NS - (500_000 if topic.endswith("/state") else 0) for t in log_times
        ]

    # timing: /mru/motion's mean period, and the whole span, follow the recording / rate
    mru = by_topic["/mru/motion"]
    k = matched["/mru/motion"]
    period = (mru[-1]["recv"] - mru[0]["recv"]) / (k[-1] - k[0])
    assert period == pytest.approx(0.1 / rate, rel=0.10), period
    recv = np.array([a[0] for a in arrivals])
    assert recv.max() - recv.min() == pytest.approx(SPAN_S / rate, rel=0.10)
    # and each message arrives on schedule (relative to the first), within a loaded machine's
    # scheduling jitter
    log_s = np.array([a[1] for a in arrivals]) / 1e9
    offset = (recv - recv.min()) - (log_s - log_s.min()) / rate
    return by_topic, float(np.max(np.abs(offset - np.median(offset))))


def test_play_at_recorded_rate(bag, scripts_env):
    path, recorded = bag
    stats, records, player = _play(path, scripts_env)
    _, jitter = _check_played(stats, records, recorded, rate=1.0)
    assert jitter < 0.1, jitter
    assert stats["wall_s"] == pytest.approx(SPAN_S, rel=0.02)
    assert player.stderr == ""  # stderr is no terminal: no progress line, and --json on stdout
    assert stats["max_lag_s"] < 0.1
    assert stats["clock_published"] == 0


def test_play_at_rate_4_with_clock(bag, scripts_env):
    path, recorded = bag
    stats, records, _ = _play(path, scripts_env, "--rate", "4", "--clock", clock=True)
    by_topic, jitter = _check_played(stats, records, recorded, rate=4.0)
    assert jitter < 0.05, jitter
    # /clock: the bag (log) time of the messages, never going back
    log_times = sorted({t for topic in SENSOR_TOPICS for t, _ in recorded[topic]})
    assert stats["clock_published"] == len(log_times)
    clocks = [c["msg"]["clock"]["sec"] * 10**9 + c["msg"]["clock"]["nanosec"]
              for c in by_topic.get("/clock", [])]
    assert len(clocks) >= 0.98 * len(log_times)
    assert set(clocks) <= set(log_times)
    assert clocks == sorted(clocks)


def _read_until(master: int, marker: bytes | None, timeout_s: float) -> bytes:
    """What the child wrote to its terminal until ``marker`` appeared (None: until it closed
    the terminal), or the timeout."""
    import select

    seen = b""
    deadline = time.monotonic() + timeout_s
    while (marker is None or marker not in seen) and time.monotonic() < deadline:
        ready, _, _ = select.select([master], [], [], 0.2)
        if ready:
            try:
                data = os.read(master, 4096)
            except OSError:  # EIO: the child closed the terminal
                break
            if not data:
                break
            seen += data
    return seen


def test_progress_line_only_on_a_terminal(bag, scripts_env):
    path, _ = bag
    master, slave = pty.openpty()
    try:
        proc = subprocess.Popen(
            [sys.executable, str(HERE / "scripts" / "hoist_cli.py"), "play", str(path),
             "--rate", "6"],
            env=scripts_env, stdout=subprocess.PIPE, stderr=slave, text=True)
        os.close(slave)
        shown = _read_until(master, None, timeout_s=60.0).decode()
        proc.communicate(timeout=30)
    finally:
        os.close(master)
    assert proc.returncode == 0
    assert "\rplaying " in shown and "max lag" in shown
    assert shown.rstrip().splitlines()[-1].strip().startswith("hoist-estimator play: done: 107")


def test_ctrl_c_stops_cleanly_and_reports_counts(bag, scripts_env):
    path, _ = bag
    # stderr on a terminal: the progress line says when playing has begun, so the interrupt
    # is timed from there and not from the start of the process (a cold start, imports and
    # the first compilation of the kernels, took over 5 s on a loaded machine)
    master, slave = pty.openpty()
    try:
        proc = subprocess.Popen(
            [sys.executable, str(HERE / "scripts" / "hoist_cli.py"), "play", str(path),
             "--rate", "4", "--loop", "--json"],
            env=scripts_env, stdout=subprocess.PIPE, stderr=slave, text=True)
        os.close(slave)
        shown = _read_until(master, b"playing ", timeout_s=60.0)
        assert b"playing " in shown, shown.decode(errors="replace")[-2000:]
        # 0.75 s per pass at rate 4: at least two passes before the interrupt
        time.sleep(2.5)
        proc.send_signal(signal.SIGINT)
        out, _ = proc.communicate(timeout=20)
        shown += _read_until(master, b"\0", timeout_s=1.0)
    finally:
        os.close(master)
    err = shown.decode(errors="replace")
    assert proc.returncode == 130, err[-2000:]
    assert "Traceback" not in err
    stats = json.loads(out)
    assert stats["interrupted"] is True
    assert stats["passes"] >= 1  # looped at least once
    assert stats["counts"]["/mru/motion"] > 31  # more than one pass of the 31 MRU samples
    assert set(stats["counts"]) == set(SENSOR_TOPICS)


def test_truth_topics_and_unknown_topics_are_refused(bag, scripts_env):
    path, _ = bag
    result = run_cli("play", str(path), "--topics", TRUTH_TOPIC, env=scripts_env, timeout=30)
    assert result.returncode == 1
    assert result.stderr.strip().splitlines() == [
        f"hoist-estimator play: error: {TRUTH_TOPIC}: ground-truth topics are never published"]
    result = run_cli("play", str(path), "--topics", "/crane/*/load_pin", "/crane/sb/state",
                     env=scripts_env, timeout=30)
    assert result.returncode == 1 and "has no topic /crane/sb/state" in result.stderr


def test_topic_selection_and_qos_rules():
    from hoist_estimator.io.bags import QosInfo, TopicInfo
    from hoist_estimator.ros.bag_player import is_sensor_topic, topic_qos

    assert all(map(is_sensor_topic, ("/mru/motion", "/crane/ps/load_pin", "/crane/sb/state")))
    assert not any(map(is_sensor_topic, ("/crane/ps/hook_load", "/truth/ps/load_pin",
                                         "/crane/ps/x/load_pin", "/mru/motion2")))

    def policies(info):
        p = topic_qos(info)
        return p.reliability.name, p.durability.name, p.depth

    sensor = QosInfo("best_effort", "volatile", "keep_last", 5)
    latched = QosInfo("reliable", "transient_local", "keep_last", 1)
    reliable = QosInfo("reliable", "volatile", "keep_last", 10)
    assert policies(TopicInfo("/mru/motion", "x", 1, (sensor,))) == ("BEST_EFFORT", "VOLATILE", 5)
    assert policies(TopicInfo("/a", "x", 1, (latched,))) == ("RELIABLE", "TRANSIENT_LOCAL", 1)
    # no recorded QoS: sensor topics as sensor data, others reliable
    assert policies(TopicInfo("/crane/ps/state", "x", 1)) == ("BEST_EFFORT", "VOLATILE", 5)
    assert policies(TopicInfo("/crane/ps/hook_load", "x", 1)) == ("RELIABLE", "VOLATILE", 10)
    # several recorded publishers: a publisher offering what serves every subscriber they served
    assert policies(TopicInfo("/a", "x", 1, (sensor, latched))) == ("RELIABLE", "VOLATILE", 5)
    assert policies(TopicInfo("/a", "x", 1, (latched, reliable))) == ("RELIABLE", "VOLATILE", 10)
