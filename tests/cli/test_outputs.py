"""What the commands write and refuse to write, and the inputs they refuse, on real bags.

The rule: nothing a command did not write is deleted. An output that is an input (or inside
one, or holding one) is refused; ``--overwrite`` replaces only a bag folder (``--out``) or a
PNG (``--plot``); ``--report`` only an empty folder or a report the tool wrote; every check
runs before anything is written; a staging folder left by a killed run is removed by the next
run. Bad inputs (a bag whose cranes are not the config's lift, two pins under one sensor id,
pins without a finite reading) give exit 1 and one line on stderr. Each refusal is checked
against a snapshot of the user's files (bytes and mtimes) and of the folder around them.

The bags are written by ``hoist-estimator simulate`` (30 s, one crane) and variants made from
them with ``write_recording``; the commands run through :func:`hoist_estimator.cli.main` or
as a real process.
"""
from __future__ import annotations

import dataclasses
import json
import os
import shutil
import socket
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from hoist_estimator.cli import main
from hoist_estimator.io.bags import open_bag
from hoist_estimator.io.recording_bag import read_recording, write_recording
from hoist_estimator.simulation.recording import PinStream

REPO = Path(__file__).resolve().parents[2]
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def _snapshot(root: Path) -> dict:
    """Every entry under ``root`` (and ``root`` itself): bytes of files, mtimes, kinds."""
    out = {}
    if not root.exists():
        return out
    paths = [root, *sorted(root.rglob("*"))] if root.is_dir() else [root]
    for p in paths:
        st = p.lstat()
        rel = str(p.relative_to(root.parent))
        out[rel] = (p.is_dir(), st.st_mtime_ns, None if p.is_dir() else p.read_bytes())
    return out


def _error_line(capsys, command: str) -> str:
    cap = capsys.readouterr()
    lines = cap.err.strip().splitlines()
    assert len(lines) == 1, cap.err
    assert lines[0].startswith(f"hoist-estimator {command}: error: "), lines[0]
    assert cap.out == ""
    return lines[0]


def _refused(capsys, argv: list, *watch: Path) -> str:
    """Run ``argv``; exit 1 with one stderr line and every path in ``watch`` untouched."""
    before = {str(w): _snapshot(w) for w in watch}
    assert main([str(a) for a in argv]) == 1
    line = _error_line(capsys, str(argv[0]))
    for w in watch:
        assert _snapshot(w) == before[str(w)], (argv, w)
    return line


@pytest.fixture(scope="module")
def bag(tmp_path_factory) -> Path:
    """A 30 s single-crane (ps) lift with winch operations, written by the CLI."""
    path = tmp_path_factory.mktemp("bags") / "lift_ps"
    assert main(["simulate", "--duration", "30", "--cranes", "ps", "--scenario", "crane_ops",
                 "--seed", "3", "--out", str(path)]) == 0
    return path


@pytest.fixture(scope="module")
def variants(bag, tmp_path_factory) -> dict:
    """Bags made from ``bag``: both pins under sensor_id 1, pins that read only NaN, a pin
    with sensor_id 3."""
    rec = read_recording(bag, include_truth=True)
    root = tmp_path_factory.mktemp("variants")
    out = {}

    def write(name, pins):
        path = root / name
        write_recording(dataclasses.replace(rec, pins=pins), path, truth_rate_hz=None)
        out[name] = path

    write("same_sensor_id", [PinStream(p.crane, 1, p.t_s, p.pin_force_N) for p in rec.pins])
    write("nan_pins", [PinStream(p.crane, p.sensor_id, p.t_s, np.full_like(p.pin_force_N,
                                                                            np.nan))
                       for p in rec.pins])
    write("sensor_id_3", [PinStream(p.crane, p.sensor_id + 1, p.t_s, p.pin_force_N)
                          for p in rec.pins])
    return out


# --------------------------------------------------------------------------------------------
# outputs


def test_report_never_empties_a_users_folder(bag, tmp_path, capsys):
    docs = tmp_path / "docs"
    docs.mkdir()
    (docs / "thesis.txt").write_text("my notes")
    line = _refused(capsys, ["diagnose", bag, "--cranes", "ps", "--report", docs], docs, bag)
    assert "--report" in line and "did not write" in line
    # the input bag itself, a folder inside it, and a folder holding it
    line = _refused(capsys, ["diagnose", bag, "--cranes", "ps", "--report", bag], bag)
    assert "is the input" in line
    line = _refused(capsys, ["diagnose", bag, "--cranes", "ps", "--report", bag / "report"],
                    bag)
    assert "inside the input" in line
    line = _refused(capsys, ["diagnose", bag, "--cranes", "ps", "--report", bag.parent],
                    bag.parent)
    assert "holds the input" in line
    assert sorted(p.name for p in tmp_path.iterdir()) == ["docs"]


def test_report_replaces_only_its_own_report(bag, tmp_path, capsys):
    report = tmp_path / "report"
    report.mkdir()  # an empty folder takes a report
    # what a killed run leaves: its staging folder, marked with its (now gone) process id
    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"],
                          capture_output=True, text=True, check=True)
    left = tmp_path / f".report.{int(dead.stdout)}.k1ll.tmp"
    left.mkdir()
    (left / ".hoist_estimator_staging").write_text(json.dumps(
        {"pid": int(dead.stdout), "host": socket.gethostname()}))
    (left / "traces.png").write_bytes(PNG_MAGIC)
    argv = ["diagnose", str(bag), "--cranes", "ps", "--settle", "0", "--report", str(report)]
    assert main(argv) == 0
    assert not left.exists()
    capsys.readouterr()
    names = {p.name for p in report.iterdir()}
    assert {"report.md", "diagnosis.json", ".hoist_estimator_report"} <= names
    assert main(argv) == 0
    capsys.readouterr()
    assert {p.name for p in report.iterdir()} == names
    assert sorted(p.name for p in tmp_path.iterdir()) == ["report"]  # no temporary left
    (report / "mine.txt").write_text("added by the user")
    line = _refused(capsys, ["diagnose", bag, "--cranes", "ps", "--report", report], report)
    assert "mine.txt" in line


def test_overwrite_replaces_only_a_bag(bag, tmp_path, capsys):
    folder = tmp_path / "folder"
    folder.mkdir()
    (folder / "a.txt").write_text("data")
    file = tmp_path / "file.txt"
    file.write_text("data")
    bag_plus = tmp_path / "bag_plus"
    shutil.copytree(bag, bag_plus)
    (bag_plus / "notes.txt").write_text("beside the bag")
    link = tmp_path / "link"
    link.symlink_to(bag, target_is_directory=True)
    sim = ["simulate", "--duration", "2", "--cranes", "ps", "--overwrite", "--out"]
    for target, needle in ((folder, "without metadata.yaml"), (file, "is a file"),
                           (bag_plus, "notes.txt"), (link, "symbolic link")):
        line = _refused(capsys, [*sim, target], tmp_path, bag)
        assert needle in line and "replaces only a bag" in line, line
    # without --overwrite nothing existing is replaced, a bag neither
    copy = tmp_path / "copy"
    shutil.copytree(bag, copy)
    _refused(capsys, sim[:-2] + ["--out", copy], tmp_path)
    # a bag is replaced
    assert main([*sim, str(copy)]) == 0
    capsys.readouterr()
    assert read_recording(copy).pins[0].t_s[-1] < 3.0
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bag_plus", "copy", "file.txt",
                                                          "folder", "link"]


def test_replay_never_writes_over_or_into_its_input(bag, tmp_path, capsys):
    copy = tmp_path / "in"
    shutil.copytree(bag, copy)
    line = _refused(capsys, ["replay", copy, "--cranes", "ps", "--out", copy, "--overwrite"],
                    tmp_path)
    assert "is the input" in line
    line = _refused(capsys, ["replay", copy, "--cranes", "ps", "--out", copy / "est"],
                    tmp_path)
    assert "inside the input" in line
    line = _refused(capsys, ["replay", copy / "in.mcap", "--cranes", "ps", "--out", copy,
                             "--overwrite"], tmp_path)
    assert "holds the input" in line
    line = _refused(capsys, ["replay", copy, "--cranes", "ps", "--plot", copy / "lift.png"],
                    tmp_path)
    assert "--plot" in line and "inside the input" in line


def test_replay_checks_plot_before_writing_anything(bag, tmp_path, capsys):
    plots = tmp_path / "plots"
    plots.mkdir()
    notes = tmp_path / "notes.txt"
    notes.write_text("not a figure")
    out = tmp_path / "est"
    line = _refused(capsys, ["replay", bag, "--cranes", "ps", "--out", out, "--plot", plots],
                    tmp_path)
    assert "is a folder" in line
    line = _refused(capsys, ["replay", bag, "--cranes", "ps", "--out", out, "--plot", notes,
                             "--overwrite"], tmp_path)
    assert "not a PNG" in line
    assert not out.exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["notes.txt", "plots"]


def test_replay_writes_bag_and_plot_and_replaces_only_with_overwrite(bag, tmp_path, capsys):
    out, png = tmp_path / "est", tmp_path / "lift.png"
    argv = ["replay", str(bag), "--cranes", "ps", "--out", str(out), "--plot", str(png)]
    assert main(argv) == 0
    capsys.readouterr()
    assert png.read_bytes()[:8] == PNG_MAGIC
    assert "/crane/ps/hook_load" in open_bag(out).topics
    line = _refused(capsys, argv, tmp_path)
    assert "exists already" in line
    assert main([*argv, "--overwrite"]) == 0
    capsys.readouterr()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["est", "lift.png"]


def test_killed_run_leaves_a_staging_folder_the_next_run_removes(bag, tmp_path, capsys):
    out = tmp_path / "est"
    # a real process that dies (SIGKILL) while its bag is half-written
    probe = (
        "import os, signal\n"
        "from hoist_estimator.io.bags import BagWriter\n"
        "from hoist_estimator.io.typestore import build_typestore, make_message\n"
        "ts = build_typestore()\n"
        f"w = BagWriter({str(out)!r}, typestore=ts).__enter__()\n"
        "w.add_topic('/crane/ps/load_pin', 'LoadPin')\n"
        "w.write('/crane/ps/load_pin', 1, make_message(ts, 'LoadPin', 1, pin_force=1.0))\n"
        "os.kill(os.getpid(), signal.SIGKILL)\n"
    )
    env = dict(os.environ, PYTHONPATH=str(REPO) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    proc = subprocess.run([sys.executable, "-c", probe], cwd=REPO, env=env, timeout=120)
    assert proc.returncode == -9
    left = [p.name for p in tmp_path.iterdir()]
    assert len(left) == 1 and left[0].startswith(".est.") and left[0].endswith(".partial")
    # a folder that only looks like one (no marker) is not ours and stays
    lookalike = tmp_path / ".est.1.abc.partial"
    lookalike.mkdir()
    (lookalike / "x").write_text("someone else's")
    assert main(["replay", str(bag), "--cranes", "ps", "--out", str(out)]) == 0
    capsys.readouterr()
    assert sorted(p.name for p in tmp_path.iterdir()) == [".est.1.abc.partial", "est"]
    assert (lookalike / "x").read_text() == "someone else's"


# --------------------------------------------------------------------------------------------
# inputs


def test_bag_whose_cranes_are_not_the_lift_is_refused(bag, tmp_path, capsys):
    report = tmp_path / "report"
    for command in (["replay", bag], ["diagnose", bag, "--report", report]):
        line = _refused(capsys, command, bag, tmp_path)
        assert "crane ps" in line and "ps, sb" in line and "--cranes ps" in line, line
    line = _refused(capsys, ["replay", bag, "--cranes", "sb"], bag)
    assert "the bag has crane ps" in line and "--cranes is sb" in line
    line = _refused(capsys, ["diagnose", bag, "--cranes", "xx"], bag)
    assert "--cranes" in line and "xx" in line
    assert sorted(tmp_path.iterdir()) == []


@pytest.mark.parametrize("name, needle", [
    ("same_sensor_id", "repeat another's stamp"),
    ("nan_pins", "no finite reading"),
    ("sensor_id_3", "sensor_id 1 and 2"),
])
@pytest.mark.parametrize("command", ["calibrate", "diagnose", "replay"])
def test_unusable_pins_are_one_line(variants, tmp_path, capsys, name, needle, command):
    path = variants[name]
    argv = [command, path] if command == "calibrate" else [command, path, "--cranes", "ps"]
    line = _refused(capsys, argv, path)
    assert needle in line and "crane ps" in line, line


@pytest.mark.skipif(not Path("/proc/self").is_dir(), reason="needs Linux /proc (no files)")
def test_plot_that_cannot_be_written_leaves_no_bag(bag, tmp_path, capsys):
    out = tmp_path / "est"
    _refused(capsys, ["replay", bag, "--cranes", "ps", "--out", out, "--plot",
                      "/proc/hoist_estimator_lift.png"], tmp_path)
    assert not out.exists() and sorted(tmp_path.iterdir()) == []
