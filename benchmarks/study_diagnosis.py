"""Study: the missing-effect workflow on a batch of random cases.

For every catalogue effect, ``--seeds`` bags with it hidden (drawn from the documented ranges of
:mod:`hoist_estimator.diagnosis.cases`), as many controls (truth = baseline) and as many bags
with two hidden effects (``sheave_friction`` + ``sensor_dynamics``); controls are free-hanging
(``none``), quay lifts (``none_quay``) and lifts with winch operations (``none_ops``, scenario
``crane_ops``); ``wire_damping_ops`` hides the damping in ``crane_ops`` bags. Each bag is
diagnosed from the config's effects less the hidden ones. Writes
``benchmarks/results/diagnosis_study.json`` and ``.md``: the confusion matrix (hidden ->
identified), per effect the share named, the share whose held-out gap shrank by at least 50 %,
and the median shrink; run times; the share of cases where no baseline effect was
recalibrated and the share the verdict calls explained.

    .venv/bin/python benchmarks/study_diagnosis.py [--seeds 10] [--first-seed 1000] [--jobs 2]
"""
from __future__ import annotations

import argparse
import json
import multiprocessing as mp
import sys
import time
from collections import Counter, defaultdict
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from machine import machine  # noqa: E402

from hoist_estimator.diagnosis.cases import draw_case, simulate_case  # noqa: E402
from hoist_estimator.diagnosis.workflow import diagnose  # noqa: E402
from hoist_estimator.io.config import EFFECT_NAMES, load_config  # noqa: E402

RESULTS = Path(__file__).resolve().parent / "results"
CFG = load_config()
TWO = ("sheave_friction", "sensor_dynamics")


def _one(job):
    label, hidden, scenario, seed, duration = job
    case = draw_case(CFG, hidden, seed, duration_s=duration, scenario=scenario)
    rec, base = simulate_case(CFG, case)
    t0 = time.perf_counter()
    res = diagnose(base, rec)
    return {"group": label, "hidden": list(hidden), "seed": seed, "case": case.describe(),
            "scenario": case.scenario.name,
            "identified": res.identified, "gap_before": res.gap_before,
            "gap_after": res.gap_after, "stop": res.stop_reason, "floor_gap": res.floor_gap,
            "spectral_gap_before": res.spectral_gap_before,
            "spectral_gap_after": res.spectral_gap_after,
            "elapsed_s": time.perf_counter() - t0, "model_runs": res.model_runs,
            "params": {s.name: s.params for s in res.steps},
            "recalibrated": [s.name for s in res.recalibrated],
            "recalibrated_params": {s.name: s.params_after for s in res.recalibrated},
            "explained": res.explained,
            "values": {k: dict(v) for k, v in case.values.items()}}


def _label(names) -> str:
    return "+".join(sorted(names)) if names else "none"


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=10, help="cases per effect (and controls)")
    ap.add_argument("--first-seed", type=int, default=1000)
    ap.add_argument("--duration", type=float, default=360.0, help="bag length [s]")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--name", default="diagnosis_study",
                    help="results file name (benchmarks/results/NAME.json and .md)")
    ap.add_argument("--groups", default=None,
                    help="comma-separated groups to run (default: all): effect names, 'none' "
                         "(free-hanging controls), 'none_quay' (quay-lift controls), 'none_ops' "
                         "(controls with winch operations, crane_ops), 'two' "
                         f"({'+'.join(TWO)}), 'wire_damping_ops' (a hidden wire_damping in "
                         "crane_ops bags)")
    args = ap.parse_args()
    every = {e: (e, (e,), None) for e in EFFECT_NAMES}
    every.update({"none": ("none", (), None), "none_quay": ("none_quay", (), "quay_lift"),
                  "none_ops": ("none_ops", (), "crane_ops"), "two": (_label(TWO), TWO, None),
                  "wire_damping_ops": ("wire_damping_ops", ("wire_damping",), "crane_ops")})
    chosen = list(every) if args.groups is None \
        else [g.strip() for g in args.groups.split(",") if g.strip()]
    unknown = [g for g in chosen if g not in every]
    if unknown or not chosen:
        ap.error(f"unknown group(s) {', '.join(unknown) or '(none given)'}; known: "
                 f"{', '.join(every)}")
    groups = [every[g] for g in chosen]
    jobs = [(*g, args.first_seed + k, args.duration) for g in groups for k in range(args.seeds)]
    t0 = time.perf_counter()
    rows = []
    with mp.get_context("fork").Pool(args.jobs) as pool:
        for i, r in enumerate(pool.imap_unordered(_one, jobs), 1):
            rows.append(r)
            # partial results as they come (a study stopped early keeps what it has)
            RESULTS.mkdir(exist_ok=True)
            (RESULTS / f"{args.name}.json").write_text(
                json.dumps({"partial": i < len(jobs), "cases": rows}, indent=1) + "\n")
            print(f"[{i}/{len(jobs)} {time.perf_counter() - t0:6.0f} s] {r['group']:40s}"
                  f" -> {_label(r['identified']):40s} gap {r['gap_before']:.3f} -> "
                  f"{r['gap_after']:.3f}", flush=True)
    wall = time.perf_counter() - t0
    confusion: dict[str, Counter] = defaultdict(Counter)
    per = {}
    for label, g, _ in groups:
        sel = [r for r in rows if r["group"] == label]
        for r in sel:
            confusion[label][_label(r["identified"])] += 1
        named = [sorted(r["identified"]) == sorted(g) for r in sel]
        shrink = [1.0 - r["gap_after"] / r["gap_before"] if r["gap_before"] > 0 else 0.0
                  for r in sel]
        per[label] = {
            "cases": len(sel), "named_share": float(np.mean(named)),
            "shrink_ge_50_share": float(np.mean([n and s >= 0.5 for n, s in zip(named, shrink)])),
            "median_shrink": float(np.median(shrink)), "min_shrink": float(np.min(shrink)),
            "median_elapsed_s": float(np.median([r["elapsed_s"] for r in sel])),
            "nothing_recalibrated_share": float(np.mean([not r.get("recalibrated")
                                                         for r in sel])),
            "explained_share": float(np.mean([bool(r.get("explained", True)) for r in sel]))}
    out = {"machine": machine(), "seeds": args.seeds, "first_seed": args.first_seed,
           "duration_s": args.duration, "wall_s": wall, "per_group": per,
           "confusion": {k: dict(v) for k, v in confusion.items()}, "cases": rows}
    RESULTS.mkdir(exist_ok=True)
    (RESULTS / f"{args.name}.json").write_text(json.dumps(out, indent=1) + "\n")
    cols = sorted({c for v in confusion.values() for c in v})
    lines = [f"Diagnosis study: {args.seeds} cases per group, {args.duration:.0f} s dual-lift "
             "bags (free hanging; quay lift for nonlinear_wire_stiffness and none_quay, "
             "winch operations for none_ops and wire_damping_ops), "
             f"seeds {args.first_seed}-{args.first_seed + args.seeds - 1}; "
             f"{machine()['cpu_model']}, {args.jobs} jobs, {wall / 60:.1f} min.", "",
             "| hidden | cases | named | named and gap -50 % | median shrink | min shrink | "
             "median time [s] | nothing recalibrated | explained |",
             "|---|---|---|---|---|---|---|---|---|"]
    for g, p in per.items():
        if g.startswith("none"):  # a control has nothing to shrink: "named" means identified == []
            lines.append(f"| {g} | {p['cases']} | {100 * p['named_share']:.0f} % | - | - | - | "
                         f"{p['median_elapsed_s']:.0f} | "
                         f"{100 * p['nothing_recalibrated_share']:.0f} % | "
                         f"{100 * p['explained_share']:.0f} % |")
            continue
        lines.append(f"| {g} | {p['cases']} | {100 * p['named_share']:.0f} % | "
                     f"{100 * p['shrink_ge_50_share']:.0f} % | {100 * p['median_shrink']:.0f} % |"
                     f" {100 * p['min_shrink']:.0f} % | {p['median_elapsed_s']:.0f} | "
                     f"{100 * p['nothing_recalibrated_share']:.0f} % | "
                     f"{100 * p['explained_share']:.0f} % |")
    lines += ["", "Confusion (rows hidden, columns identified):", "",
              "| hidden \\ identified | " + " | ".join(cols) + " |",
              "|---" * (len(cols) + 1) + "|"]
    for g in per:
        lines.append(f"| {g} | " + " | ".join(str(confusion[g].get(c, 0)) for c in cols) + " |")
    (RESULTS / f"{args.name}.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    sys.exit(main())
