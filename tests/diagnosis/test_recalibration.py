"""Recalibration: a baseline effect with the wrong numbers is named and refitted, and a
disagreement nothing explains is reported as such.

Real bags: simulated (the truth's friction off the config's, or a slow drift added to one
pin), written with ``write_recording`` and read back with ``read_recording`` (sensor topics
only) before the diagnosis; fixed seeds, the diagnoses two at a time (module fixture). The
random-case study is ``benchmarks/study_recalibration.py``.
"""
from __future__ import annotations

import multiprocessing as mp

import pytest

from hoist_estimator.diagnosis.cases import (draw_recal_case, recal_case_configs,
                                             simulate_recal_case)
from hoist_estimator.diagnosis.recalibration import groups_for, parameters_file
from hoist_estimator.diagnosis.workflow import (EXPLAINED_FLOOR_FACTOR, EXPLAINED_MARGIN,
                                                diagnose, explained_verdict)
from hoist_estimator.io.config import load_config
from hoist_estimator.io.recording_bag import read_recording, write_recording

CFG = load_config()

#: label -> (groups off, seed, scenario, drift)
CASES = {
    "friction": (("friction",), 11, "free_hanging", False),
    "control": ((), 12, "free_hanging", False),
    "drift": ((), 13, "free_hanging", True),
}
DURATION_S = 300.0


def _run(args):
    label, tmp = args
    groups, seed, scenario, drift = CASES[label]
    case = draw_recal_case(CFG, groups, seed, scenario=scenario, duration_s=DURATION_S,
                           drift=drift)
    if label == "friction":  # the case: both friction factors x1.8
        case = type(case)({"friction": 1.8}, case.baseline, case.scenario, case.seed)
    rec, base = simulate_recal_case(CFG, case)
    path = f"{tmp}/{label}"
    write_recording(rec, path)
    res = diagnose(base, read_recording(path))
    truth, _ = recal_case_configs(CFG, case)
    page = None
    if label in ("friction", "drift"):  # the report with a recalibration / a verdict "no"
        from hoist_estimator.diagnosis.report import write_report

        page = write_report(res, base, f"{tmp}/{label}_report").read_text(encoding="utf-8")
    return label, {"json": res.to_json(), "describe": case.describe(), "page": page,
                   "truth_mu": (truth.effects.sheave_friction.mu_kin,
                                truth.effects.sheave_friction.mu_stat),
                   "final_mu": (res.config.effects.sheave_friction.mu_kin,
                                res.config.effects.sheave_friction.mu_stat)}


@pytest.fixture(scope="module")
def results(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("recalibration")
    with mp.get_context("fork").Pool(2) as pool:
        out = dict(pool.map(_run, [(label, str(tmp)) for label in CASES], chunksize=1))
    for label, r in out.items():
        j = r["json"]
        print(f"{label:9s} recalibrated {[s['name'] for s in j['recalibrated']]} identified "
              f"{j['identified']} gap {j['gap_before']:.3f} -> {j['gap_after']:.3f} floor "
              f"{j['floor_gap']:.3f} explained {j['explained']} ({j['elapsed_s']:.0f} s) "
              f"{r['describe']}")
    return out


def test_friction_off_by_1_8_is_recalibrated_within_10_percent(results):
    r = results["friction"]
    j = r["json"]
    assert [s["name"] for s in j["recalibrated"]] == ["sheave_friction"], j["recalibrated"]
    assert j["identified"] == []
    step = j["recalibrated"][0]
    assert step["params_before"]["mu_kin"] == pytest.approx(
        CFG.effects.sheave_friction.mu_kin)
    for got, true in zip((step["params_after"]["mu_kin"], step["params_after"]["mu_stat"]),
                         r["truth_mu"]):
        assert got == pytest.approx(true, rel=0.10)
    assert step["gap_after"] <= 0.5 * step["gap_before"]
    assert j["gap_after"] <= 0.5 * j["gap_before"]
    assert j["explained"] is True and j["remaining"] == []
    # the chart's sequence holds the recalibration
    assert [(s["kind"], s["name"]) for s in j["sequence"]] == [
        ("recalibration", "sheave_friction")]


def test_control_changes_nothing_and_is_explained(results):
    j = results["control"]["json"]
    assert j["recalibrated"] == [] and j["identified"] == [], j
    assert j["explained"] is True


def test_pin_drift_is_not_explained_and_says_where(results):
    j = results["drift"]["json"]
    assert j["explained"] is False, j
    assert j["explained_by"] == "gap"
    assert j["gap_after"] > j["explained_limit"]
    pins = {r["pin"] for r in j["remaining"] if r["kind"] == "sensors"}
    assert pins == {"ps/1", "ps/2", "sb/1", "sb/2"}
    windows = [r for r in j["remaining"] if r["kind"] == "time"]
    assert windows, j["remaining"]
    # the drifting pin is the worst one
    case = draw_recal_case(CFG, (), CASES["drift"][1], duration_s=DURATION_S, drift=True)
    crane, sid = case.drift[0], case.drift[1]
    worst = max((r for r in j["remaining"] if r["kind"] == "sensors"),
                key=lambda r: r["heldout_gap"])
    assert worst["pin"] == f"{crane}/{sid}"


def test_verdict_margin():
    """The documented margin: max(factor x floor, floor + margin); NaN floor counts as 0."""
    assert explained_verdict(0.19, 0.1, 0.5, False) == (True, "gap", 0.2)
    assert explained_verdict(0.21, 0.1, 0.5, False)[0] is False
    assert explained_verdict(0.55, 0.3, 0.5, False) == (True, "gap",
                                                        EXPLAINED_FLOOR_FACTOR * 0.3)
    assert explained_verdict(0.09, float("nan"), 0.5, False) == (True, "gap",
                                                                 EXPLAINED_MARGIN)
    assert explained_verdict(0.9, 0.1, 0.1, True)[:2] == (True, "spectral")
    assert explained_verdict(0.0, 0.1, 0.3, True)[0] is False


def test_groups_follow_the_baseline_and_the_parameters_file():
    """One group per enabled effect; the friction group scales both factors; the parameters
    file carries the model's friction per crane."""
    from hoist_estimator.io.config import replace_effects

    cfg = replace_effects(CFG, ["sheave_friction", "sensor_dynamics", "wire_damping"])
    groups = {g.name: g for g in groups_for(cfg)}
    assert list(groups) == ["sheave_friction", "sensor_dynamics", "wire_damping"]
    f = groups["sheave_friction"].apply(cfg, {"friction_scale": 2.0}).effects.sheave_friction
    assert (f.mu_kin, f.mu_stat) == pytest.approx((2 * CFG.effects.sheave_friction.mu_kin,
                                                   2 * CFG.effects.sheave_friction.mu_stat))
    # a friction recalibrated beyond the config file's bound (mu_stat > 1) still takes more
    # effects (the catalogue does not validate the config again)
    from hoist_estimator.diagnosis.catalogue import with_effect

    high = groups["sheave_friction"].apply(cfg, {"friction_scale": 2.5})
    assert high.effects.sheave_friction.mu_stat > 1.0
    assert "block_rotation" in with_effect(high, "block_rotation").effects.enabled
    params = parameters_file(cfg, ["ps", "sb"])
    assert set(params.friction) == {"ps", "sb"}
    assert params.friction["ps"].mu_kin == CFG.effects.sheave_friction.mu_kin
    assert parameters_file(replace_effects(CFG, []), ["ps"]).friction == {}


def test_report_shows_the_recalibration_and_the_verdict(results):
    page = results["friction"]["page"]
    assert "## Recalibrated effects" in page and "`sheave_friction`" in page
    assert "**Explained:** yes" in page
    assert "recalibrate `sheave_friction`" in page and "**recalibrated**" in page
    page = results["drift"]["page"]
    assert "**Explained:** **no**" in page and "## What remains" in page
