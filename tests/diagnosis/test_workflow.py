"""The missing-effect workflow on simulated bags with hidden effects.

Cases are drawn at random from the documented ranges (:mod:`hoist_estimator.diagnosis.cases`)
with fixed seeds; the diagnoses run two at a time (module fixture). A larger batch, with the
confusion matrix, is ``benchmarks/study_diagnosis.py``.
"""
from __future__ import annotations

import multiprocessing as mp

import numpy as np
import pytest

from hoist_estimator.diagnosis.cases import draw_case, simulate_case
from hoist_estimator.diagnosis.workflow import DiagnoseSettings, diagnose, starts_at_rest
from hoist_estimator.io.config import load_config
from hoist_estimator.io.bags import BagWriter, read_messages
from hoist_estimator.io.recording_bag import read_recording, write_recording
from hoist_estimator.io.typestore import build_typestore

CFG = load_config()

#: (label, hidden effects, seed, variant)
CASES = [
    ("friction", ("sheave_friction",), 101, None),
    ("calibration", ("pin_calibration",), 101, None),
    ("sensor", ("sensor_dynamics",), 101, None),
    ("damping", ("wire_damping",), 101, None),
    ("block", ("block_rotation",), 101, None),
    ("boom", ("boom_flexibility",), 101, None),
    ("stiffness", ("nonlinear_wire_stiffness",), 101, None),
    ("control_1", (), 201, None),
    ("control_2", (), 202, None),
    ("control_quay", (), 203, "quay"),
    ("two", ("sheave_friction", "sensor_dynamics"), 301, None),
    ("sqlite", ("block_rotation",), 101, "sqlite3"),
    ("jitter", ("block_rotation",), 101, "jitter"),
    ("cut", ("boom_flexibility",), 401, "cut"),
]


def _rewrite_with_arrival_jitter(src, dst, rng, max_s=0.08):
    """Copy a bag with every message's arrival (log) time late by a random 0-80 ms, so the
    topics interleave out of stamp order; header stamps (the sensors' own) unchanged."""
    msgs = [(t + int(rng.uniform(0.0, max_s) * 1e9), topic, msg)
            for topic, t, msg in read_messages(src, typestore=build_typestore())]
    msgs.sort(key=lambda m: m[0])
    with BagWriter(dst) as bag:
        for topic in sorted({m[1] for m in msgs}):
            bag.add_topic(topic, next(m[2] for m in msgs if m[1] == topic).__msgtype__)
        for t, topic, msg in msgs:
            bag.write(topic, t, msg)


def _run(args):
    label, hidden, seed, variant, tmp = args
    duration = 720.0 if variant == "cut" else 360.0
    case = draw_case(CFG, hidden, seed, duration_s=duration,
                     scenario="quay_lift" if variant == "quay" else None)
    rec, base = simulate_case(CFG, case)
    if variant in ("sqlite3", "jitter", "cut"):
        path = f"{tmp}/{label}"
        write_recording(rec, path, storage="sqlite3" if variant == "sqlite3" else "mcap")
        if variant == "jitter":
            _rewrite_with_arrival_jitter(path, path + "_jitter", np.random.default_rng(seed))
            path += "_jitter"
        rec = read_recording(path, start_s=120.0 if variant == "cut" else None)
    # the storage, jitter and cut variants test the way into the bag, not the search: they
    # skip the recalibration of the baseline's own effects (their reference recalibrates
    # nothing, which test_result_does_not_depend_on_storage_or_arrival_jitter checks)
    settings = DiagnoseSettings(recalibrate=variant is None or variant == "quay")
    res = diagnose(base, rec, settings=settings)
    first = res.rounds[0] if res.rounds else []
    return label, {"identified": res.identified, "gap_before": res.gap_before,
                   "recalibrated": [s.name for s in res.recalibrated],
                   "gap_after": res.gap_after, "describe": case.describe(),
                   "fired": [c.name for c in first if c.fired], "stop": res.stop_reason,
                   "elapsed_s": res.elapsed_s, "at_rest": starts_at_rest(rec),
                   "where_kinds": sorted({w["kind"] for w in res.where}),
                   "params": {s.name: s.params for s in res.steps}}


@pytest.fixture(scope="module")
def results(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("diagnosis")
    with mp.get_context("fork").Pool(2) as pool:
        out = dict(pool.map(_run, [(*c, str(tmp)) for c in CASES], chunksize=1))
    for label, r in out.items():
        print(f"{label:12s} {r['identified']} gap {r['gap_before']:.3f} -> {r['gap_after']:.3f} "
              f"({r['elapsed_s']:.0f} s) {r['describe']}")
    return out


def _named_and_shrunk(r, names):
    assert r["identified"] == list(names) or sorted(r["identified"]) == sorted(names), r
    assert r["gap_after"] <= 0.5 * r["gap_before"], r


@pytest.mark.parametrize("label,effect", [
    ("friction", "sheave_friction"), ("calibration", "pin_calibration"),
    ("sensor", "sensor_dynamics"), ("damping", "wire_damping"), ("block", "block_rotation"),
    ("boom", "boom_flexibility"), ("stiffness", "nonlinear_wire_stiffness")])
def test_hidden_effect_is_named_and_the_gap_halves(results, label, effect):
    _named_and_shrunk(results[label], [effect])


def test_fitted_parameters_are_the_hidden_ones(results):
    """The fit recovers what was hidden (not only a gap reduction)."""
    cases = {c[0]: draw_case(CFG, c[1], c[2]) for c in CASES if c[0] in (
        "friction", "sensor", "boom", "calibration", "stiffness")}
    p = results["friction"]["params"]["sheave_friction"]
    assert p["mu_kin"] == pytest.approx(cases["friction"].values["sheave_friction"]["mu_kin"],
                                        rel=0.15)
    p = results["sensor"]["params"]["sensor_dynamics"]
    true = cases["sensor"].values["sensor_dynamics"]
    assert p["latency_s"] + p["time_constant_s"] == pytest.approx(
        true["latency_s"] + true["time_constant_s"], abs=0.05)  # the group delay
    p = results["boom"]["params"]["boom_flexibility"]
    assert p["boom_wire_ea_N"] == pytest.approx(
        cases["boom"].values["boom_flexibility"]["boom_wire_ea_N"], rel=0.1)
    p = results["calibration"]["params"]["pin_calibration"]
    assert p["sensor_id"] == cases["calibration"].values["pin_calibration"]["sensor_id"]
    # (quay lift; the study's 20 cases fit EA0 within 17 %: the stick-slip of the winch runs)
    p = results["stiffness"]["params"]["nonlinear_wire_stiffness"]
    assert p["ea0_N"] == pytest.approx(
        cases["stiffness"].values["nonlinear_wire_stiffness"]["ea0_N"], rel=0.2)


def test_controls_identify_nothing(results):
    """Free-hanging controls, and a quay lift (winches lifting a landed load off and setting
    it down, the stiffness cases' scenario) whose truth is the baseline."""
    for label in ("control_1", "control_2", "control_quay"):
        assert results[label]["identified"] == [], results[label]


def test_two_hidden_effects_are_both_named(results):
    _named_and_shrunk(results["two"], ["sheave_friction", "sensor_dynamics"])


def test_result_does_not_depend_on_storage_or_arrival_jitter(results):
    ref = results["block"]
    assert ref["recalibrated"] == [], ref
    for label in ("sqlite", "jitter"):
        r = results[label]
        assert r["identified"] == ref["identified"], (label, r)
        assert r["gap_after"] == pytest.approx(ref["gap_after"], abs=0.03), (label, r)


def test_bag_cut_two_minutes_into_the_sea_state(results):
    """The bag starts mid-motion: the model settles first (not at rest), same finding."""
    r = results["cut"]
    assert not r["at_rest"]
    _named_and_shrunk(r, ["boom_flexibility"])


def test_where_reports_time_frequency_and_residual_regions(results):
    kinds = set(results["block"]["where_kinds"])
    assert {"frequency", "residual"} <= kinds, kinds
    assert "sensors" in set(results["block"]["where_kinds"]) | set(
        results["calibration"]["where_kinds"])
