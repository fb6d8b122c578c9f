"""Study: the diagnosis on bags whose baseline has an effect with the wrong numbers.

Random cases from the documented ranges (:data:`hoist_estimator.diagnosis.cases.RECAL_RANGES`:
friction factors x0.4-2.5, EA0 +-20 %, wire damping x0.3-3, the pins' time constant x0.5-2,
the magnitudes nearest the baseline left out), one group off at a time and two at once,
in free-hanging and crane_ops bags (EA0 in quay lifts: a free-hanging load does not carry the
rope's stiffness to the pins), several sea states and seeds; and cases the catalogue cannot
explain (a slow drift of one pin, 15-40 kN, a ramp or a half sine) with their controls.

Per case: is the off group named in ``recalibrated`` (and nothing else recalibrated or
identified), its parameter error against the truth, the held-out gap's shrink (the spectral
gap's for the damping), and the ``explained`` verdict. Writes
``benchmarks/results/recalibration_study.json`` and ``.md``.

    .venv/bin/python benchmarks/study_recalibration.py [--seeds 5] [--first-seed 5000] [--jobs 2]
"""
from __future__ import annotations

import argparse
import json
import math
import multiprocessing as mp
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from machine import machine  # noqa: E402

from hoist_estimator.diagnosis.cases import (RECAL_RANGES, draw_recal_case,  # noqa: E402
                                             recal_case_configs, simulate_recal_case)
from hoist_estimator.diagnosis.workflow import diagnose  # noqa: E402
from hoist_estimator.io.config import load_config  # noqa: E402

RESULTS = Path(__file__).resolve().parent / "results"
CFG = load_config()

#: Accuracy a named group's parameters must reach [relative]: friction 10 % (the issue's),
#: the others as documented in the README ("Recalibration study").
ACCURACY = {"friction": 0.10, "ea0": 0.10, "damping": 0.25, "sensor_tau": 0.10}

#: label -> (groups off, scenario, drift)
GROUPS = {
    "friction": (("friction",), "free_hanging", False),
    "friction_ops": (("friction",), "crane_ops", False),
    "sensor_tau": (("sensor_tau",), "free_hanging", False),
    "sensor_tau_ops": (("sensor_tau",), "crane_ops", False),
    "damping": (("damping",), "free_hanging", False),
    "ea0_quay": (("ea0",), "quay_lift", False),
    "friction+sensor_tau": (("friction", "sensor_tau"), "free_hanging", False),
    "friction+damping_ops": (("friction", "damping"), "crane_ops", False),
    "drift": ((), "free_hanging", True),
    "drift_ops": ((), "crane_ops", True),
    "control": ((), "free_hanging", False),
    "control_ops": ((), "crane_ops", False),
}


def _truth_value(group: str, truth) -> float:
    eff = RECAL_RANGES[group][0]
    if group == "friction":
        return truth.effects.sheave_friction.mu_kin
    if group == "ea0":
        return truth.effects.nonlinear_wire_stiffness.ea_poly_N[0]
    if group == "damping":
        return truth.effects.wire_damping.log_decrement_factor
    return getattr(truth.effects, eff).time_constant_s


def _fitted_value(group: str, step: dict) -> float:
    key = {"friction": "mu_kin", "ea0": "ea0_N", "damping": "log_decrement_factor",
           "sensor_tau": "time_constant_s"}[group]
    return float(step["params_after"][key])


def _one(job):
    label, seed, duration = job
    groups, scenario, drift = GROUPS[label]
    case = draw_recal_case(CFG, groups, seed, scenario=scenario, duration_s=duration,
                           drift=drift)
    truth, _ = recal_case_configs(CFG, case)
    rec, base = simulate_recal_case(CFG, case)
    t0 = time.perf_counter()
    res = diagnose(base, rec)
    elapsed = time.perf_counter() - t0
    js = res.to_json()
    recal = {s["name"]: s for s in js["recalibrated"]}
    want = {RECAL_RANGES[g][0] for g in groups}
    errors = {}
    for g in groups:
        eff = RECAL_RANGES[g][0]
        if eff in recal:
            t = _truth_value(g, truth)
            errors[g] = _fitted_value(g, recal[eff]) / t - 1.0
    phase_free = any(g == "damping" for g in groups)
    g_before = res.spectral_gap_before if phase_free else res.gap_before
    g_after = res.spectral_gap_after if phase_free else res.gap_after
    return {"group": label, "seed": seed, "case": case.describe(),
            "scenario": scenario, "offsets": case.offsets, "drift": case.drift,
            "baseline": list(case.baseline),
            "recalibrated": sorted(recal), "identified": res.identified,
            "named": want <= set(recal) if want else None,
            "named_exactly": (set(recal) == want and not res.identified) if want else None,
            "param_errors": errors,
            "gap_before": res.gap_before, "gap_after": res.gap_after,
            "spectral_gap_before": res.spectral_gap_before,
            "spectral_gap_after": res.spectral_gap_after,
            "judged_gap_before": g_before, "judged_gap_after": g_after,
            "floor_gap": res.floor_gap, "explained": res.explained,
            "explained_by": res.explained_by, "explained_limit": res.explained_limit,
            "stop": res.stop_reason, "elapsed_s": elapsed, "model_runs": res.model_runs,
            "calibrate_friction_scale": next(
                (s["evidence"].get("calibrate_friction_scale") for s in js["recalibrated"]
                 if s["name"] == "sheave_friction"), None)}


def _pct(x) -> str:
    return "-" if x is None or not math.isfinite(x) else f"{100 * x:.0f} %"


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=5, help="cases per group")
    ap.add_argument("--first-seed", type=int, default=5000)
    ap.add_argument("--duration", type=float, default=360.0, help="bag length [s]")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--name", default="recalibration_study")
    ap.add_argument("--groups", default=None,
                    help=f"comma-separated groups (default all: {', '.join(GROUPS)})")
    args = ap.parse_args()
    chosen = list(GROUPS) if args.groups is None else [g.strip() for g in args.groups.split(",")]
    bad = [g for g in chosen if g not in GROUPS]
    if bad:
        ap.error(f"unknown group(s) {', '.join(bad)}; known: {', '.join(GROUPS)}")
    # interleave the groups so that a study stopped early has some of each
    jobs = [(g, args.first_seed + k, args.duration) for k in range(args.seeds) for g in chosen]
    t0 = time.perf_counter()
    rows = []
    out_json = RESULTS / f"{args.name}.json"
    RESULTS.mkdir(exist_ok=True)
    with mp.get_context("fork").Pool(args.jobs) as pool:
        for i, r in enumerate(pool.imap_unordered(_one, jobs), 1):
            rows.append(r)
            print(f"[{i}/{len(jobs)} {time.perf_counter() - t0:6.0f} s] {r['case']}: "
                  f"recalibrated {r['recalibrated']} identified {r['identified']} "
                  f"errors {({k: round(v, 3) for k, v in r['param_errors'].items()})} "
                  f"gap {r['judged_gap_before']:.3f} -> {r['judged_gap_after']:.3f} "
                  f"explained {r['explained']} ({r['elapsed_s']:.0f} s)", flush=True)
            # partial results as they come (a study stopped early keeps what it has)
            out_json.write_text(json.dumps({"partial": i < len(jobs), "cases": rows},
                                           indent=1) + "\n")
    wall = time.perf_counter() - t0
    per = {}
    for label in chosen:
        sel = [r for r in rows if r["group"] == label]
        if not sel:
            continue
        groups, _, drift = GROUPS[label]
        p = {"cases": len(sel), "explained_share": float(np.mean([r["explained"] for r in sel])),
             "median_elapsed_s": float(np.median([r["elapsed_s"] for r in sel]))}
        if groups:
            shrink = [1.0 - r["judged_gap_after"] / r["judged_gap_before"]
                      if r["judged_gap_before"] > 0 else 0.0 for r in sel]
            acc = [all(abs(r["param_errors"].get(g, math.inf)) <= ACCURACY[g] for g in groups)
                   for r in sel]
            errs = {g: [abs(r["param_errors"][g]) for r in sel if g in r["param_errors"]]
                    for g in groups}
            p.update({
                "named_share": float(np.mean([r["named"] for r in sel])),
                "named_exactly_share": float(np.mean([r["named_exactly"] for r in sel])),
                "accurate_share": float(np.mean([r["named"] and a for r, a in zip(sel, acc)])),
                "shrink_ge_50_share": float(np.mean([r["named"] and s >= 0.5
                                                     for r, s in zip(sel, shrink)])),
                "median_shrink": float(np.median(shrink)), "min_shrink": float(np.min(shrink)),
                "median_abs_error": {g: float(np.median(v)) if v else None
                                     for g, v in errs.items()},
                "max_abs_error": {g: float(np.max(v)) if v else None for g, v in errs.items()}})
        per[label] = p
    out = {"machine": machine(), "seeds": args.seeds, "first_seed": args.first_seed,
           "duration_s": args.duration, "jobs": args.jobs, "wall_s": wall,
           "accuracy": ACCURACY, "ranges": {k: list(v[1:4]) for k, v in RECAL_RANGES.items()},
           "per_group": per, "partial": False, "cases": rows}
    out_json.write_text(json.dumps(out, indent=1) + "\n")
    lines = [f"Recalibration study: {args.seeds} cases per group, {args.duration:.0f} s dual-lift "
             f"bags, seeds {args.first_seed}-{args.first_seed + args.seeds - 1}; "
             f"{machine()['cpu_model']}, {args.jobs} jobs, {wall / 60:.1f} min.", "",
             "| case | cases | named | named, nothing else | params within accuracy | "
             "gap -50 % | median shrink | min shrink | explained | median param error | "
             "median time [s] |", "|---|---|---|---|---|---|---|---|---|---|---|"]
    for g, p in per.items():
        if "named_share" not in p:
            lines.append(f"| {g} | {p['cases']} | - | - | - | - | - | - | "
                         f"{_pct(p['explained_share'])} | - | {p['median_elapsed_s']:.0f} |")
            continue
        err = ", ".join(f"{k} {_pct(v)}" for k, v in p["median_abs_error"].items())
        lines.append(f"| {g} | {p['cases']} | {_pct(p['named_share'])} | "
                     f"{_pct(p['named_exactly_share'])} | {_pct(p['accurate_share'])} | "
                     f"{_pct(p['shrink_ge_50_share'])} | {_pct(p['median_shrink'])} | "
                     f"{_pct(p['min_shrink'])} | {_pct(p['explained_share'])} | {err} | "
                     f"{p['median_elapsed_s']:.0f} |")
    lines += ["", "Accuracy: " + ", ".join(f"{k} {100 * v:.0f} %" for k, v in ACCURACY.items())
              + "; the gap is the held-out gap, the spectral gap where damping is off. "
              "For drift and control cases only `explained` counts (drift: should be false; "
              "control: true).", "", "| case | recalibrated | identified | errors | gap | "
              "floor | explained |", "|---|---|---|---|---|---|---|"]
    for r in sorted(rows, key=lambda r: (r["group"], r["seed"])):
        lines.append(f"| {r['case']} | {', '.join(r['recalibrated']) or '-'} | "
                     f"{', '.join(r['identified']) or '-'} | "
                     f"{', '.join(f'{k} {100 * v:+.1f} %' for k, v in r['param_errors'].items()) or '-'}"
                     f" | {r['gap_before']:.3f} -> {r['gap_after']:.3f} | {r['floor_gap']:.3f} | "
                     f"{r['explained']} |")
    (RESULTS / f"{args.name}.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines[:len(per) + 4]))
    return 0


if __name__ == "__main__":
    sys.exit(main())
