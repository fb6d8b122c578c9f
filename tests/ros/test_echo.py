"""``hoist-estimator echo`` against real publishers in other processes (real DDS, no mocks).

The publishers (``scripts/echo_pub.py``) publish the samples of ``scripts/msg_samples.py`` with
the package's QoS profiles (best-effort sensor data, reliable estimates, a latched alarm); echo
runs as the real command line in its own process and its stdout is parsed back with
``yaml.safe_load``.
"""
from __future__ import annotations

import copy
import math
import subprocess
import sys
import time

import yaml

from .conftest import HERE, run_cli, spawn

sys.path.insert(0, str(HERE / "scripts"))
from msg_samples import SAMPLES  # noqa: E402


def _nan_safe(value):
    if isinstance(value, dict):
        return {k: _nan_safe(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_nan_safe(v) for v in value]
    if isinstance(value, float) and math.isnan(value):
        return "<nan>"
    return value


def _documents(text: str) -> list:
    """Each '---'-terminated document of echo's stdout, parsed with yaml.safe_load."""
    assert text.endswith("---\n"), text[-200:]
    chunks = text.split("---\n")[:-1]
    return [yaml.safe_load(chunk) for chunk in chunks]


def _echo(*args: str, env: dict) -> subprocess.Popen:
    return spawn("hoist_cli.py", "echo", *args, env=env)


def _finish(procs: dict, timeout: float = 40) -> dict:
    results = {}
    for key, proc in procs.items():
        out, err = proc.communicate(timeout=timeout)
        results[key] = (proc.returncode, out, err)
    return results


def _start_publishers(env, *specs):
    pubs = [spawn("echo_pub.py", *spec, env=env) for spec in specs]
    for pub in pubs:  # each prints one line once its publisher exists
        assert pub.stdout.readline().strip() == "publisher ready", pub.communicate()[1][-2000:]
    return pubs


def _stop(procs):
    for proc in procs:
        proc.kill()
        proc.communicate()


def test_echo_prints_published_messages_and_fields(scripts_env):
    pubs = _start_publishers(
        scripts_env,
        ("/test/load_pin", "sensor", "40"),        # best effort, as a sensor driver publishes
        ("/test/hook_load", "estimate", "40"),     # reliable
        ("/test/vessel_motion", "sensor", "40"),   # has a NaN field
    )
    try:
        procs = {
            "pin": _echo("/test/load_pin", "--count", "3", "--timeout", "30", env=scripts_env),
            "hook": _echo("/test/hook_load", "--count", "3", "--timeout", "30", env=scripts_env),
            "mru": _echo("/test/vessel_motion", "-n", "2", "--timeout", "30", env=scripts_env),
            "pin_force": _echo("/test/load_pin", "--count", "2", "--field", "pin_force",
                               "--timeout", "30", env=scripts_env),
            "array": _echo("/test/hook_load", "--count", "2", "--field",
                           "pin_wire_force_corrected", "--timeout", "30", env=scripts_env),
            "stamp": _echo("/test/hook_load", "--once", "--field", "header.stamp",
                           "--timeout", "30", env=scripts_env),
        }
        results = _finish(procs)
        topic_of = {"pin": "/test/load_pin", "hook": "/test/hook_load",
                    "mru": "/test/vessel_motion", "pin_force": "/test/load_pin",
                    "array": "/test/hook_load", "stamp": "/test/hook_load"}
    finally:
        _stop(pubs)
    for key, (rc, out, err) in results.items():
        assert rc == 0, (key, err[-2000:])
        # nothing on stderr but, on a slow discovery, the note that it waits
        assert err in ("", f"waiting for a publisher on {topic_of[key]} ...\n"), (key, err)

    for key, topic, count in (("pin", "/test/load_pin", 3), ("hook", "/test/hook_load", 3),
                              ("mru", "/test/vessel_motion", 2)):
        docs = _documents(results[key][1])
        assert len(docs) == count, key
        published = SAMPLES[topic][1]
        secs = [doc["header"]["stamp"]["sec"] for doc in docs]
        assert secs == sorted(secs) and len(set(secs)) == count, secs  # distinct, in order
        for doc in docs:
            # the publisher numbers its messages in header.stamp.sec; all else is the sample
            expected = copy.deepcopy(published)
            expected["header"]["stamp"]["sec"] = doc["header"]["stamp"]["sec"]
            assert doc["header"]["stamp"]["sec"] >= published["header"]["stamp"]["sec"]
            assert _nan_safe(doc) == _nan_safe(expected), key
            assert list(doc) == list(published), "field order of the .msg definition"
    assert "roll_accel: .nan\n" in results["mru"][1]

    assert _documents(results["pin_force"][1]) == [1471234.5, 1471234.5]
    assert results["pin_force"][1] == "1471234.5\n---\n1471234.5\n---\n"
    assert _documents(results["array"][1]) == [[367900.0, 368100.5]] * 2
    assert results["array"][1].startswith("- 367900.0\n- 368100.5\n---\n")
    (stamp,) = _documents(results["stamp"][1])
    assert set(stamp) == {"sec", "nanosec"} and stamp["nanosec"] == 7


def test_echo_gets_a_latched_alarm_in_the_ros2_layout(scripts_env):
    # the alarm is published once, before echo starts: only a reliable + transient-local
    # subscription (chosen from the publisher's QoS) receives it
    pubs = _start_publishers(scripts_env, ("/test/alarm", "alarm", "40", "--latched-once"))
    try:
        time.sleep(0.3)
        rc, out, err = _finish({"alarm": _echo("/test/alarm", "--once", "--timeout", "30",
                                               env=scripts_env)})["alarm"]
    finally:
        _stop(pubs)
    assert rc == 0, err[-2000:]
    assert out == (
        "header:\n"
        "  stamp:\n"
        "    sec: 1700000004\n"
        "    nanosec: 11\n"
        "  frame_id: sb\n"
        "crane: sb\n"
        "level: 2\n"
        "code: DAF_EXCEEDED\n"
        "message: dynamic amplification 1.14 above design 1.10\n"
        "value: 1.14\n"
        "limit: 1.1\n"
        "---\n"
    )
    assert _documents(out) == [SAMPLES["/test/alarm"][1]]


def test_echo_of_a_topic_that_never_appears_exits_1_within_the_timeout(scripts_env):
    # the cost of starting and stopping the command (interpreter, rclpy, DDS), measured in
    # the same run with the shortest timeout: what is left of the long run is the waiting
    start = time.monotonic()
    short = run_cli("echo", "/test/never_published", "--timeout", "0.01", env=scripts_env,
                    timeout=30)
    overhead = time.monotonic() - start
    assert short.returncode == 1, short.stderr
    start = time.monotonic()
    result = run_cli("echo", "/test/never_published", "--timeout", "1.5", env=scripts_env,
                     timeout=30)
    elapsed = time.monotonic() - start
    assert result.returncode == 1
    assert result.stdout == ""
    lines = result.stderr.splitlines()
    assert len(lines) == 1, result.stderr
    assert "/test/never_published" in lines[0] and "1.5 s" in lines[0]
    assert lines[0].startswith("hoist-estimator echo: error: ")
    # waited the timeout, then gave up promptly (beyond the start-up and shutdown)
    assert elapsed >= 1.5, elapsed
    assert elapsed - overhead < 1.5 + 2.0, (elapsed, overhead)


def test_echo_waits_for_a_publisher_by_default_and_takes_a_namespace(scripts_env):
    # no --timeout: it waits beyond the 10 s it used to give up after, as ros2 topic echo does;
    # the relative name is taken in the namespace given with --ros-args
    echo = _echo("load_pin", "--once", "--ros-args", "-r", "__ns:=/test", env=scripts_env)
    time.sleep(12.0)
    assert echo.poll() is None, echo.communicate()[1][-2000:]
    pubs = _start_publishers(scripts_env, ("/test/load_pin", "sensor", "40"))
    try:
        out, err = echo.communicate(timeout=40)
    finally:
        _stop(pubs)
    assert echo.returncode == 0, err[-2000:]
    assert err == "waiting for a publisher on /test/load_pin ...\n"
    (doc,) = _documents(out)
    assert doc["pin_force"] == 1471234.5


def test_echo_usage_errors_exit_2(scripts_env):
    result = run_cli("echo", "/x", "--once", "--count", "3", env=scripts_env, timeout=30)
    assert result.returncode == 2 and "not allowed with" in result.stderr
