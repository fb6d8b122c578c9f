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

``--oracle`` adds per case what no fit can beat: the truth's own config run on the bag (the
same settling and split as the diagnosis), its held-out gap and spectral gap, the shrink it
would bring (``oracle_shrink``, of the judged gap), and the residual beyond the pin noise of
the baseline, the final model and the truth (``excess_rms_N``, against ``noise_rms_N``): where
even the truth's parameters do not halve the gap, the "gap -50 %" criterion cannot be met.

``--oracle-only`` skips the diagnosis and measures only that: per case the baseline's and
the truth's held-out gap and spectral gap, the truth's floor (its twins with the load mass
1e-4 off), the residual beyond the noise, and for a case with two groups off each group's
truth alone (how much of the gap is that group's); ``--offset ea0=0.2`` sets a group's
offset instead of drawing it (the ends of a range). Writes ``NAME.json`` and ``NAME.md``.

    .venv/bin/python benchmarks/study_recalibration.py [--seeds 5] [--first-seed 5000] [--jobs 2]
        [--groups friction,ea0_quay] [--oracle] [--oracle-only [--offset ea0=-0.2]]
"""
from __future__ import annotations

import argparse
import dataclasses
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
from hoist_estimator.diagnosis.gap import gap, spectral_gap  # noqa: E402
from hoist_estimator.diagnosis.prediction import DEFAULT_SETTLE_S, predict_pins  # noqa: E402
from hoist_estimator.diagnosis.workflow import diagnose, floor_gap, starts_at_rest  # noqa: E402
from hoist_estimator.io.config import load_config  # noqa: E402

RESULTS = Path(__file__).resolve().parent / "results"
CFG = load_config()
#: set by --oracle, --oracle-only and --offset (read in the forked workers)
ORACLE = False
ORACLE_ONLY = False
OFFSETS: dict[str, float] = {}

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
    if OFFSETS:
        case = dataclasses.replace(case, offsets={g: OFFSETS.get(g, v)
                                                  for g, v in case.offsets.items()})
    if ORACLE_ONLY:
        return _oracle_only(label, case)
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
    oracle = _oracle(truth, base, rec, res, g_before, phase_free) if ORACLE else {}
    return {**oracle, "group": label, "seed": seed, "case": case.describe(),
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


def _oracle(truth, base, rec, res, judged_before: float, phase_free: bool) -> dict:
    """The truth's config on the bag (module docstring, ``--oracle``)."""
    settle = 0.0 if starts_at_rest(rec.without_truth()) else DEFAULT_SETTLE_S
    held = predict_pins(truth, rec, settle_s=settle).segment(res.split_s, None)
    g = gap(truth, held)
    spec = spectral_gap(truth, held)
    judged = spec if phase_free else g.gap
    before = gap(base, res.before.segment(res.split_s, None))
    after = gap(res.config, res.after.segment(res.split_s, None))
    return {"oracle_gap": g.gap, "oracle_spectral_gap": spec,
            "oracle_shrink": 1.0 - judged / judged_before if judged_before > 0 else 0.0,
            "excess_rms_N": {"baseline": before.excess_rms_N, "final": after.excess_rms_N,
                             "truth": g.excess_rms_N},
            "noise_rms_N": g.noise_rms_N}


def _oracle_only(label: str, case) -> dict:
    """The baseline, the truth and each group's truth alone on the case's bag (module
    docstring, ``--oracle-only``), split and settled as the diagnosis does."""
    truth, base = recal_case_configs(CFG, case)
    rec, _ = simulate_recal_case(CFG, case)
    t0 = time.perf_counter()
    settle = 0.0 if starts_at_rest(rec.without_truth()) else DEFAULT_SETTLE_S
    base_pred = predict_pins(base, rec, settle_s=settle)
    split = base_pred.t_start_s + 0.6 * (base_pred.t_end_s - base_pred.t_start_s)
    models = {"baseline": (base, base_pred), "truth": (truth, None)}
    if len(case.offsets) > 1:
        for g, v in case.offsets.items():
            alone = dataclasses.replace(case, offsets={g: v})
            models[f"{g} alone"] = (recal_case_configs(CFG, alone)[0], None)
    out = {}
    for name, (cfg, pred) in models.items():
        pred = pred if pred is not None else predict_pins(cfg, rec, settle_s=settle)
        held = pred.segment(split, None)
        g = gap(cfg, held)
        out[name] = {"gap": g.gap, "spectral_gap": spectral_gap(cfg, held),
                     "excess_rms_N": g.excess_rms_N, "noise_rms_N": g.noise_rms_N}
        if name == "truth":
            out[name]["floor_gap"] = floor_gap(cfg, rec, pred, split, settle_s=settle)
    phase_free = "damping" in case.offsets
    key = "spectral_gap" if phase_free else "gap"
    before = out["baseline"][key]
    return {"group": label, "seed": case.seed, "case": case.describe(),
            "offsets": case.offsets, "judged_by": key, "models": out,
            "truth_shrink": 1.0 - out["truth"][key] / before if before > 0 else 0.0,
            "elapsed_s": time.perf_counter() - t0}


def _oracle_only_report(rows: list[dict], args, wall: float) -> None:
    lines = [f"Recalibration oracle (`--oracle-only`): {args.seeds} cases per group, "
             f"{args.duration:.0f} s dual-lift bags, seeds {args.first_seed}-"
             f"{args.first_seed + args.seeds - 1}"
             + (", offsets set: " + ", ".join(f"{k} {v:g}" for k, v in OFFSETS.items())
                if OFFSETS else "") + f"; {machine()['cpu_model']}, {args.jobs} jobs, "
             f"{wall / 60:.1f} min.", "",
             "The held-out gap (spectral gap where the damping is off, marked *) of the "
             "baseline, of the truth's config and of each group's truth alone; the truth's "
             "floor; the RMS residual beyond the pin noise [kN].", "",
             "| case | judged by | baseline | truth | truth's shrink | groups alone | "
             "truth's floor | excess baseline / truth [kN] | pin noise [kN] |",
             "|---|---|---|---|---|---|---|---|---|"]
    for r in sorted(rows, key=lambda r: (r["group"], r["seed"])):
        m, k = r["models"], r["judged_by"]
        alone = ", ".join(f"{n[:-6]} {v[k]:.3f}" for n, v in m.items()
                          if n.endswith(" alone")) or "-"
        lines.append(f"| {r['case']} | {'spectral*' if k == 'spectral_gap' else 'gap'} | "
                     f"{m['baseline'][k]:.3f} | {m['truth'][k]:.3f} | "
                     f"{_pct(r['truth_shrink'])} | {alone} | {m['truth']['floor_gap']:.3f} | "
                     f"{m['baseline']['excess_rms_N'] / 1e3:.2f} / "
                     f"{m['truth']['excess_rms_N'] / 1e3:.2f} | "
                     f"{m['truth']['noise_rms_N'] / 1e3:.2f} |")
    (RESULTS / f"{args.name}.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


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
    ap.add_argument("--oracle", action="store_true",
                    help="also run the truth's config on each bag (what no fit can beat)")
    ap.add_argument("--oracle-only", action="store_true",
                    help="no diagnosis: the baseline, the truth and each group's truth alone")
    ap.add_argument("--offset", action="append", default=[], metavar="GROUP=VALUE",
                    help="set a group's offset instead of drawing it (e.g. ea0=-0.2)")
    args = ap.parse_args()
    global ORACLE, ORACLE_ONLY
    ORACLE = bool(args.oracle)
    ORACLE_ONLY = bool(args.oracle_only)
    for item in args.offset:
        g, _, v = item.partition("=")
        if g not in RECAL_RANGES or not v:
            ap.error(f"--offset wants GROUP=VALUE with GROUP one of {', '.join(RECAL_RANGES)}")
        OFFSETS[g] = float(v)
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
            if ORACLE_ONLY:
                print(f"[{i}/{len(jobs)} {time.perf_counter() - t0:6.0f} s] {r['case']}: "
                      + ", ".join(f"{n} {v[r['judged_by']]:.3f}"
                                  for n, v in r["models"].items()), flush=True)
            else:
                print(f"[{i}/{len(jobs)} {time.perf_counter() - t0:6.0f} s] {r['case']}: "
                      f"recalibrated {r['recalibrated']} identified {r['identified']} "
                      f"errors {({k: round(v, 3) for k, v in r['param_errors'].items()})} "
                      f"gap {r['judged_gap_before']:.3f} -> {r['judged_gap_after']:.3f} "
                      f"explained {r['explained']} ({r['elapsed_s']:.0f} s)", flush=True)
            # partial results as they come (a study stopped early keeps what it has)
            out_json.write_text(json.dumps({"partial": i < len(jobs), "cases": rows},
                                           indent=1) + "\n")
    wall = time.perf_counter() - t0
    if ORACLE_ONLY:
        out_json.write_text(json.dumps({"machine": machine(), "seeds": args.seeds,
                                        "first_seed": args.first_seed, "offsets": OFFSETS,
                                        "duration_s": args.duration, "wall_s": wall,
                                        "partial": False, "cases": rows}, indent=1) + "\n")
        _oracle_only_report(rows, args, wall)
        return 0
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
        if ORACLE:
            p.update({
                "oracle_shrink_ge_50_share": float(np.mean([r["oracle_shrink"] >= 0.5
                                                            for r in sel])),
                "median_oracle_shrink": float(np.median([r["oracle_shrink"] for r in sel])),
                "median_excess_rms_N": {k: float(np.median([r["excess_rms_N"][k] for r in sel]))
                                        for k in ("baseline", "final", "truth")},
                "noise_rms_N": float(np.median([r["noise_rms_N"] for r in sel]))})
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
    if ORACLE:
        lines += ["", "What no fit can beat (`--oracle`: the truth's config on the bag): the "
                  "judged gap's shrink it brings, and the held-out RMS residual beyond the pin "
                  "noise of the baseline, the diagnosis's final model and the truth [kN].", "",
                  "| case | cases | truth halves the gap | median truth shrink | median diagnosis "
                  "shrink | excess baseline / final / truth [kN] | pin noise [kN] |",
                  "|---|---|---|---|---|---|---|"]
        for g, p in per.items():
            if "median_excess_rms_N" not in p:
                continue
            ex = p["median_excess_rms_N"]
            lines.append(f"| {g} | {p['cases']} | {_pct(p['oracle_shrink_ge_50_share'])} | "
                         f"{_pct(p['median_oracle_shrink'])} | "
                         f"{_pct(p.get('median_shrink'))} | {ex['baseline'] / 1e3:.2f} / "
                         f"{ex['final'] / 1e3:.2f} / {ex['truth'] / 1e3:.2f} | "
                         f"{p['noise_rms_N'] / 1e3:.2f} |")
    (RESULTS / f"{args.name}.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines[:len(per) + 4]))
    return 0


if __name__ == "__main__":
    sys.exit(main())
