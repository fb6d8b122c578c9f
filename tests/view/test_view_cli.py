"""``hoist-estimator view`` as a user meets it: --help, one-line errors with exit 1, usage
errors with exit 2; the Foxglove layout in config/ is the one the configuration gives."""
from __future__ import annotations

import json
import socket
import subprocess

import pytest

from hoist_estimator.cli import main
from hoist_estimator.io.config import load_config
from hoist_estimator.ros.view.foxglove_layout import build_layout
from hoist_estimator.ros.view.subscriber import topics

from .conftest import CLI, REPO


def _run(*args, env, timeout=60):
    return subprocess.run(CLI + ["view", *args], env=env, capture_output=True, text=True,
                          timeout=timeout)


def test_help_teaches(capsys):
    with pytest.raises(SystemExit) as exit_:
        main(["view", "--help"])
    assert exit_.value.code == 0
    out = capsys.readouterr().out
    for word in ("--bind", "127.0.0.1", "--port", "--foxglove", "STALE", "examples:",
                 "read-only", "foxglove_layout.json"):
        assert word in out, word


def test_unknown_crane_is_one_line_and_exit_1(capsys):
    assert main(["view", "--cranes", "ps,xx", "--port", "0"]) == 1
    assert capsys.readouterr().err.strip().splitlines() == [
        "hoist-estimator view: error: --cranes: xx not in the configuration (cranes: ps, sb)"]


def test_port_in_use_is_one_line_and_exit_1(view_env):
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        s.listen()
        port = s.getsockname()[1]
        r = _run("--port", str(port), env=view_env)
    assert r.returncode == 1, r.stderr
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(
        f"hoist-estimator view: error: cannot listen on 127.0.0.1:{port}: "), lines


@pytest.mark.parametrize("args", [["--port", "70000"], ["--update-hz", "0"],
                                  ["--stale-after", "x"], ["--cranes", ","]])
def test_bad_option_values_are_usage_errors(args, capsys):
    with pytest.raises(SystemExit) as exit_:
        main(["view", *args])
    assert exit_.value.code == 2
    assert "error: argument" in capsys.readouterr().err


def test_foxglove_layout_file_is_the_generated_one():
    cfg = load_config()
    path = REPO / "config" / "foxglove_layout.json"
    assert path.read_text() == build_layout(cfg) + "\n", (
        "regenerate: python -m hoist_estimator.ros.view.foxglove_layout "
        "--out config/foxglove_layout.json")
    layout = json.loads(path.read_text())
    text = json.dumps(layout)
    known = {"/" + t.lstrip("/") for t, _ in topics(cfg.cranes)}
    for c in cfg.cranes:
        assert f"/crane/{c}/hook_load.dynamic_amplification" in text
        assert f'export const inputs = [\\"/crane/{c}/hook_load\\"]' in text
    # every panel reads a project topic or a script's output
    def panels(node):
        if node.get("type") == "panel":
            yield node
        for item in node.get("items", []):
            yield from panels(item["content"])
    found = list(panels(layout["content"]))
    assert {p["panelType"] for p in found} >= {"Gauge", "Plot", "StateTransitions",
                                               "RawMessages", "DiagnosticsSummary"}
    for p in found:
        cfgp = p["config"]
        paths = ([s["value"] for s in cfgp.get("paths", [])]
                 + [cfgp[k] for k in ("path", "topicPath", "topicToRender") if k in cfgp])
        for value in paths:
            topic = value.split(".")[0]
            assert topic in known or topic.startswith("/studio_script/"), value
