"""``hoist-estimator diagnose``: the subcommand run as a real process on real bags.

Bags are simulated with a hidden effect the baseline lacks (:mod:`hoist_estimator.diagnosis.
cases`) and written with ``write_recording``; the CLI reads only their sensor topics. Checked:
a hidden ``pin_calibration`` is named, on the pin that carries it, with the reading error it
adds, the held-out gap at least halves, and ``--report`` writes a page whose figures exist
(atomically: a failed write leaves an earlier report untouched, and only a folder the tool
wrote is replaced); ``--baseline-effects ""``
means no effect, and on a control bag whose truth has none nothing is identified; bad effect
names, a missing bag and a bag without pins exit 1 with one line on stderr and write nothing;
``--help`` teaches the gap. A bag with a pin drift nothing explains says so in words, with
exit 0, its JSON has the verdict's keys, and ``--params-out`` writes a parameters file that
``replay --params`` reads (a friction recalibrated within 10 % is
``tests/diagnosis/test_recalibration.py``).
"""
from __future__ import annotations

import json
import os
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from hoist_estimator.diagnosis.cases import draw_case, simulate_case
from hoist_estimator.io.config import load_config, replace_effects
from hoist_estimator.io.recording_bag import write_recording
from hoist_estimator.simulation.recording import Recording

REPO = Path(__file__).resolve().parents[2]
CLI = [sys.executable, "-m", "hoist_estimator.cli", "diagnose"]
PIN_SEED = 2       # a hidden scale and offset error of pin 1 (cases.py ranges)
CONTROL_SEED = 2
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def _run(*args: object, timeout: float = 300.0) -> subprocess.CompletedProcess:
    env = dict(os.environ)
    env["PYTHONPATH"] = str(REPO) + os.pathsep + env.get("PYTHONPATH", "")
    return subprocess.run([*CLI, *map(str, args)], cwd=REPO, env=env, capture_output=True,
                          text=True, timeout=timeout)


def _one_error_line(proc: subprocess.CompletedProcess) -> str:
    assert proc.returncode == 1, (proc.returncode, proc.stderr[-2000:])
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1, proc.stderr
    assert lines[0].startswith("hoist-estimator diagnose: error: "), lines[0]
    assert proc.stdout == ""
    return lines[0]


@pytest.fixture(scope="module")
def pin_bag(tmp_path_factory):
    """A 300 s dual lift whose truth has sheave friction and a pin calibration error; the
    baseline (the config's effects less the hidden one) lacks the calibration error."""
    cfg = load_config()
    case = draw_case(cfg, ("pin_calibration",), PIN_SEED, duration_s=300.0)
    rec, base = simulate_case(cfg, case)
    assert base.load.mass_t == cfg.load.mass_t  # the CLI's default config is the baseline's
    path = tmp_path_factory.mktemp("diagnose") / "pin_calibration"
    write_recording(rec, path)
    return path, case, rec


@pytest.fixture(scope="module")
def pin_run(pin_bag, tmp_path_factory):
    path, case, _ = pin_bag
    report = tmp_path_factory.mktemp("reports") / "pin_report"
    proc = _run(path, "--baseline-effects", ",".join(case.baseline), "--report", report,
                "--json")
    return proc, report


@pytest.fixture(scope="module")
def control_bag(tmp_path_factory):
    """A control: truth and baseline without any effect."""
    cfg = replace_effects(load_config(), [])
    case = draw_case(cfg, (), CONTROL_SEED, duration_s=300.0)
    rec, _ = simulate_case(cfg, case)
    path = tmp_path_factory.mktemp("diagnose") / "control"
    write_recording(rec, path)
    return path, rec


def test_hidden_pin_calibration_is_named_fitted_and_shrinks_the_gap(pin_bag, pin_run):
    _, case, rec = pin_bag
    proc, _ = pin_run
    assert proc.returncode == 0, proc.stderr[-3000:]
    out = json.loads(proc.stdout)  # exactly one JSON document on stdout
    assert out["identified"] == ["pin_calibration"], (case.describe(), out["stop_reason"])
    assert out["baseline_effects"] == list(case.baseline)
    assert out["gap_after"] < 0.5 * out["gap_before"], (out["gap_before"], out["gap_after"])
    (step,) = out["steps"]
    assert step["name"] == "pin_calibration"
    hidden = case.values["pin_calibration"]
    params = step["params"]
    assert {"sensor_id", "scale", "offset_N"} <= set(params)
    assert int(params["sensor_id"]) == int(hidden["sensor_id"])
    # scale and offset are nearly collinear over a narrow force range; what the bag fixes is
    # the reading error at the pin's level: (scale - 1) F + offset, truth vs fitted
    level = float(np.mean(rec.pin("ps", int(hidden["sensor_id"])).pin_force_N))
    err_true = (hidden["scale"] - 1.0) * level + hidden["offset_N"]
    err_fit = (params["scale"] - 1.0) * level + params["offset_N"]
    assert abs(err_fit - err_true) < 0.1 * abs(err_true) + 1e3, (err_fit, err_true)
    assert step["gap_before"] == pytest.approx(out["gap_before"])
    assert step["gap_after"] == pytest.approx(out["gap_after"])
    assert out["heldout_part_s"][0] == pytest.approx(out["fit_part_s"][1])
    # the floor (twin runs with the load mass 1e-4 off; its physics in test_prediction.py)
    assert out["floor_gap"] is not None and out["floor_gap"] >= 0.0, out["floor_gap"]
    # the pins' spectra (the spectral gap's physics in test_gap.py): an offset is not in them
    # and a scale of 0.988 moves one pin's PSD of four by 2.4 %, so both spectral gaps are
    # about the Welch scatter and the stick-slip (measured 0.045 -> 0.044)
    assert 0.0 <= out["spectral_gap_before"] < 0.1, out["spectral_gap_before"]
    assert 0.0 <= out["spectral_gap_after"] <= out["spectral_gap_before"] + 0.01, out
    # progress on stderr, each line prefixed with the elapsed seconds
    lines = proc.stderr.strip().splitlines()
    assert len(lines) >= 3 and all(re.match(r"^\[\s*\d+\.\d s\] ", ln) for ln in lines), lines


def test_report_page_references_existing_figures(pin_run):
    proc, report = pin_run
    assert proc.returncode == 0, proc.stderr[-3000:]
    out = json.loads(proc.stdout)
    page = report / "report.md"
    assert Path(out["report"]) == page and page.is_file()
    text = page.read_text(encoding="utf-8")
    figures = re.findall(r"!\[[^\]]*\]\(([^)]+\.png)\)", text)
    assert {"gap.png", "traces.png", "psd.png", "residual_tests.png"} <= set(figures)
    for name in figures:
        png = report / name
        assert png.is_file() and png.stat().st_size > 1000, name
        assert png.read_bytes()[:8] == PNG_MAGIC, name
    assert "pin_calibration" in text and "sensor_id" in text and "offset_N" in text
    assert "**Floor:**" in text
    assert json.loads((report / "diagnosis.json").read_text())["identified"] == out["identified"]
    # the temporary sibling folder is gone
    assert [p.name for p in report.parent.iterdir()] == [report.name]


def test_empty_baseline_on_a_control_and_unknown_effects(control_bag, tmp_path):
    path, _ = control_bag
    proc = _run(path, "--baseline-effects", "", "--json")
    assert proc.returncode == 0, proc.stderr[-3000:]
    out = json.loads(proc.stdout)
    assert out["baseline_effects"] == []
    assert out["identified"] == [], out["steps"]
    assert out["gap_after"] == out["gap_before"]
    report = tmp_path / "never"
    line = _one_error_line(_run(path, "--baseline-effects", "nonsense", "--report", report))
    assert "nonsense" in line and "sheave_friction" in line and "pin_calibration" in line
    assert not report.exists() and list(tmp_path.iterdir()) == []


def test_missing_bag_and_bag_without_pins(control_bag, tmp_path):
    _, rec = control_bag
    report = tmp_path / "never"
    line = _one_error_line(_run(tmp_path / "no_such_bag", "--report", report))
    assert "no_such_bag" in line
    no_pins = tmp_path / "no_pins"
    write_recording(Recording(rec.t0_ns, rec.mru, [], rec.states), no_pins)
    line = _one_error_line(_run(no_pins, "--report", report, "--json"))
    assert "load-pin" in line or "load_pin" in line
    assert not report.exists()


def test_help_explains_the_gap():
    proc = _run("--help", timeout=60.0)
    assert proc.returncode == 0, proc.stderr
    text = proc.stdout
    assert "Gap:" in text and "held-out" in text and "sigma_pin" in text
    assert "--baseline-effects" in text and "--report" in text and "JSON" in text


def test_report_replaces_an_earlier_report_only_after_success(control_bag, tmp_path,
                                                              monkeypatch):
    from hoist_estimator.diagnosis import report as report_mod
    from hoist_estimator.diagnosis.workflow import DiagnoseSettings, diagnose
    from hoist_estimator.errors import InputError

    _, rec = control_bag
    cfg = replace_effects(load_config(), [])
    result = diagnose(cfg, rec, settings=DiagnoseSettings(max_effects=0))  # baseline only
    out = tmp_path / "report"
    report_mod.write_report(result, cfg, out)  # an earlier report, marked as the tool's
    marker = json.loads((out / report_mod.REPORT_MARKER).read_text())
    assert set(marker["files"]) == {p.name for p in out.iterdir()} - {report_mod.REPORT_MARKER}
    earlier = {p.name: p.read_bytes() for p in out.iterdir()}

    def broken(*args, **kwargs):
        raise RuntimeError("figure failed")

    monkeypatch.setattr(report_mod, "_fig_psd", broken)
    with pytest.raises(RuntimeError, match="figure failed"):
        report_mod.write_report(result, cfg, out)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["report"]  # no temporary left
    assert {p.name: p.read_bytes() for p in out.iterdir()} == earlier  # the old one untouched
    monkeypatch.undo()
    page = report_mod.write_report(result, cfg, out)
    assert page == out / "report.md"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["report"]
    assert {"gap.png", "traces.png", "psd.png", "residual_tests.png"} <= {
        p.name for p in out.iterdir()}
    # a file of the user's in it: the folder is no longer the tool's alone, and is kept
    (out / "notes.txt").write_text("mine")
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    with pytest.raises(InputError, match="notes.txt"):
        report_mod.write_report(result, cfg, out)
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["report"]


@pytest.fixture(scope="module")
def drift_run(tmp_path_factory):
    """A 240 s bag whose pin ps/1 drifts by 25 kN (a ramp no catalogue effect makes),
    diagnosed in text mode with --report (its diagnosis.json is the --json document) and
    --params-out."""
    from hoist_estimator.diagnosis.cases import draw_recal_case, simulate_recal_case

    cfg = load_config()
    tmp = tmp_path_factory.mktemp("recal_cli")
    drift = draw_recal_case(cfg, (), 22, duration_s=240.0, drift=True)
    drift = type(drift)({}, drift.baseline, drift.scenario, drift.seed,
                        ("ps", 1, 25e3, "ramp"))
    rec, _ = simulate_recal_case(cfg, drift)
    write_recording(rec, tmp / "drift")
    params = tmp / "crane.params.yaml"
    proc = _run(tmp / "drift", "--params-out", params, "--report", tmp / "report",
                timeout=900.0)
    return tmp, params, proc


def test_unexplained_drift_json_params_out_and_words(drift_run):
    tmp, params, proc = drift_run
    assert proc.returncode == 0, proc.stderr[-3000:]  # a finding, not an error
    out = proc.stdout
    assert "explained: NO" in out, out
    assert "ps/1" in out  # the drifting pin is named where the disagreement remains
    assert f"parameters file: {params}" in out
    doc = json.loads((tmp / "report" / "diagnosis.json").read_text())
    assert {"identified", "recalibrated", "explained", "explained_by", "explained_limit",
            "remaining", "sequence"} <= set(doc)
    assert doc["explained"] is False and doc["explained_by"] == "gap"
    assert doc["gap_after"] > doc["explained_limit"]
    worst = max((r for r in doc["remaining"] if r["kind"] == "sensors"),
                key=lambda r: r["heldout_gap"])
    assert worst["pin"] == "ps/1"
    for step in doc["recalibrated"]:
        assert {"name", "params_before", "params_after", "gap_before", "gap_after",
                "evidence"} <= set(step)
    from hoist_estimator.estimation.crane_parameters import load_parameters

    cfg = load_config()
    learned = load_parameters(params)
    assert set(learned.friction) == {"ps", "sb"} and learned.source == "diagnose"
    if not doc["recalibrated"]:  # the model's friction, unchanged
        assert learned.friction["ps"].mu_kin == pytest.approx(
            cfg.effects.sheave_friction.mu_kin)
    # replay starts from it
    env = dict(os.environ)
    env["PYTHONPATH"] = str(REPO) + os.pathsep + env.get("PYTHONPATH", "")
    proc = subprocess.run([sys.executable, "-m", "hoist_estimator.cli", "replay",
                           str(tmp / "drift"), "--params", str(params), "--json"],
                          cwd=REPO, env=env, capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr[-3000:]
    # an existing parameters file is replaced only with --overwrite (refused before the run)
    line = _one_error_line(_run(tmp / "drift", "--params-out", params))
    assert "--params-out" in line and "--overwrite" in line
