"""ROS conventions of the node for deployment, each against real processes (real DDS).

- a namespace (``-r __ns:=/vessel1``) moves every topic under it: a player and a recorder in
  that namespace talk to the node, a recorder in the root namespace hears nothing; a remap of
  an absolute name (``/diagnostics``) works too;
- ``/diagnostics`` reports each input's measured rate against its configured rate;
- the parameters have descriptors (description, range, read-only), read through the node's
  describe_parameters service as ``ros2 param describe`` does;
- a bad parameter is one error log line and exit 1.
"""
from __future__ import annotations

import json
import time

import pytest

from hoist_estimator.io.config import load_config
from hoist_estimator.io.recording_bag import write_recording
from hoist_estimator.simulation.crane_ops import CraneOpsScenario, simulate_crane_ops
from hoist_estimator.simulation.schedule import WinchOperation

from .conftest import spawn
from .test_node import CLI, _start, _stop

CFG = load_config()
NS = "/vessel1"


@pytest.fixture(scope="module")
def bag(tmp_path_factory):
    """15 s of one crane, a hoist at 5 s."""
    sc = CraneOpsScenario(15.0, {"ps": [WinchOperation(5.0, -1.0, 0.1)]}, {"ps": 3000e3},
                          seed=4)
    path = tmp_path_factory.mktemp("node_ns") / "lift"
    write_recording(simulate_crane_ops(CFG, sc), path)
    return path


def _jsonl(text):
    return [json.loads(x) for x in text.splitlines() if x.strip()]


def test_a_namespaced_node_talks_to_its_namespace_only(bag, scripts_env):
    env = scripts_env
    node = _start(CLI + ["node", "--ros-args", "-r", f"__ns:={NS}", "-r",
                         f"/diagnostics:={NS}/diagnostics", "-p", "cranes:=[ps]"], env)
    inside = spawn("record_topics.py", "ps", "60", f"--ns={NS}",
                   f"--diagnostics={NS}/diagnostics", env=env)
    root = spawn("record_topics.py", "ps", "60", "--diagnostics=/diagnostics", env=env)
    for r in (inside, root):
        assert json.loads(r.stdout.readline())["kind"] == "ready"
    describe = spawn("describe_params.py", f"{NS}/hook_load_estimator", "reorder_latency_s",
                     "input_queue_depth", "max_stamp_lead_s", "plant", "config_file", env=env)
    time.sleep(1.0)
    play = spawn("play_ns.py", str(bag), "2.0", NS, env=env)
    play_out = play.communicate(timeout=180)
    time.sleep(2.5)  # two more diagnostics periods
    alive = node.poll() is None
    node_out = _stop(node, timeout=60)
    inside_out, root_out = _stop(inside), _stop(root)
    described = describe.communicate(timeout=60)
    assert play.returncode == 0, play_out[1][-2000:]
    assert alive, node_out[1][-2000:]
    stats = json.loads(play_out[0].splitlines()[-1])
    assert stats["counts"]["/mru/motion"] > 100
    assert f"namespace {NS}" in node_out[1]

    got = _jsonl(inside_out[0])
    est = [x for x in got if x["kind"] == "est"]
    assert len(est) > 100 and est[-1]["hook"] > 2.9e7
    heard = _jsonl(root_out[0])
    assert heard == [], heard[:3]  # nothing on /crane/ps/... nor on /diagnostics

    # /diagnostics: each input's rate against the configured one (10 Hz for all here)
    # (the last ones measured while the bag played: once it ended, the rates fall)
    diag = [x for x in got if x["kind"] == "diag"]
    last = {}
    for d in diag:
        if d["values"].get("rate_hz", "nan") != "nan" and float(d["values"]["age_s"]) < 0.5:
            last[d["name"]] = d
    for src in ("mru", "ps/state", "ps/pin1", "ps/pin2"):
        d = last[f"hoist_estimator/input/{src}"]
        assert d["values"]["expected_rate_hz"] == "10"
        assert 9.0 <= float(d["values"]["rate_hz"]) <= 11.0, d
        assert d["level"] == 0, d

    # ros2 param describe: description, range, read-only
    desc = json.loads(described[0].splitlines()[-1])
    assert desc["reorder_latency_s"]["float_range"] == [[0.0, 10.0]]
    assert "stamp order" in desc["reorder_latency_s"]["description"]
    assert desc["input_queue_depth"]["int_range"] == [[1, 100000]]
    assert desc["max_stamp_lead_s"]["float_range"] == [[0.05, 3600.0]]
    assert desc["plant"]["additional_constraints"] == "one of: coupled, reeving"
    assert all(d["read_only"] and d["description"] for d in desc.values())


@pytest.mark.parametrize("arg, words", [
    ("input_queue_depth:=-5", ["input_queue_depth", "-5", "outside [1, 100000]"]),
    ("reorder_latency_s:=abc", ["reorder_latency_s", "expected a number", "'abc'"]),
    ("cranes:=[xx]", ["cranes", "xx", "ps, sb"]),
])
def test_a_bad_parameter_is_one_error_line_and_exit_1(arg, words, ros_env):
    proc = _start(CLI + ["node", "--ros-args", "-p", arg], ros_env)
    out, err = proc.communicate(timeout=120)
    assert proc.returncode == 1, err[-2000:]
    lines = [x for x in err.splitlines() if x.strip()]
    assert len(lines) == 1 and lines[0].startswith("[ERROR]"), err
    assert all(w in lines[0] for w in words), lines[0]
    assert out == ""


def test_the_shipped_params_file_names_every_parameter_and_applies_in_a_namespace():
    import rclpy
    import yaml
    from rclpy.context import Context

    from hoist_estimator.ros.node import PARAMETERS, declare_parameters
    from .conftest import REPO

    path = REPO / "config" / "hook_load_estimator.params.yaml"
    (key, body), = yaml.safe_load(path.read_text()).items()
    assert key == "/**/hook_load_estimator"
    shipped = body["ros__parameters"]
    assert set(shipped) == {p.name for p in PARAMETERS} | {"use_sim_time"}
    assert all(shipped[p.name] == p.default for p in PARAMETERS)
    # rcl reads it for the node in a namespace too (no DDS traffic: one in-process node)
    context = Context()
    rclpy.init(args=["x", "--ros-args", "--params-file", str(path), "-r", "__ns:=/vessel1",
                     "-p", "input_queue_depth:=7"], context=context)
    try:
        node = rclpy.create_node("hook_load_estimator", context=context,
                                 start_parameter_services=False, enable_rosout=False)
        values = declare_parameters(node)
        assert node.get_fully_qualified_name() == "/vessel1/hook_load_estimator"
        assert values["input_queue_depth"] == 7 and values["max_stamp_lead_s"] == 1.0
        node.destroy_node()
    finally:
        context.try_shutdown()
