"""Every custom message crosses real DDS between two rclpy processes, field for field."""
from __future__ import annotations

import json
import math
import sys

from .conftest import HERE, spawn

sys.path.insert(0, str(HERE / "scripts"))
from msg_samples import SAMPLES  # noqa: E402


def _plain(value):
    if isinstance(value, dict):
        return {k: _plain(v) for k, v in value.items()}
    if isinstance(value, float) and math.isnan(value):
        return "nan"
    return value


def test_each_custom_message_is_received_field_for_field(ros_env):
    env = dict(ros_env, PYTHONPATH=str(HERE / "scripts") + ":" + ros_env["PYTHONPATH"])
    sub = spawn("msg_sub.py", "40", env=env)
    pub = spawn("msg_pub.py", "45", env=env)
    try:
        out, err = sub.communicate(timeout=60)
    finally:
        pub.kill()
        pub.communicate()
    assert sub.returncode == 0, f"subscriber did not receive all messages: {err[-2000:]}"
    received = {}
    for line in out.splitlines():
        rec = json.loads(line)
        received[rec["topic"]] = rec
    assert set(received) == set(SAMPLES)
    for topic, (type_name, values) in SAMPLES.items():
        rec = received[topic]
        assert rec["type"] == type_name
        msg = rec["msg"]
        expected = _plain(values)
        for field, value in expected.items():
            assert msg[field] == value, (topic, field, msg[field], value)
        # every field of the type was checked (the sample fills all of them)
        assert set(msg) == set(expected), (topic, set(msg) ^ set(expected))
