"""Benchmark: diagnose a 30 min bag, two hidden effects, with progress.

Simulates a 30 min free-hanging dual lift (case seed 13 of
:func:`~hoist_estimator.diagnosis.cases.draw_case`, ``sheave_friction`` + ``sensor_dynamics``
hidden), writes it as an mcap bag, and runs ``hoist-estimator diagnose`` on it as a user would
(a subprocess, progress on stderr passed through). Baseline measured in the same run: one model
run over the whole bag (``predict_pins``, the second of two in one process: the first also
builds the vessel path and loads the kernels), so the total reads as "model runs' worth". Writes
``benchmarks/results/diagnose_30min.json``, with the machine's load average before and after
(the machine is shared: the wall time depends on it). Target: under 2 minutes on 2 cores
(``--jobs 2``, the CLI's default).

    .venv/bin/python benchmarks/bench_diagnose.py [--minutes 30] [--jobs 2]
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from machine import machine  # noqa: E402

from hoist_estimator.diagnosis.cases import draw_case, simulate_case  # noqa: E402
from hoist_estimator.diagnosis.prediction import predict_pins  # noqa: E402
from hoist_estimator.io.config import load_config  # noqa: E402
from hoist_estimator.io.recording_bag import read_recording, write_recording  # noqa: E402

RESULTS = Path(__file__).resolve().parent / "results"


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--minutes", type=float, default=30.0)
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--name", default="diagnose_30min")
    args = ap.parse_args()
    cfg = load_config()
    case = draw_case(cfg, ("sheave_friction", "sensor_dynamics"), 13,
                     duration_s=60.0 * args.minutes)
    print(case.describe(), flush=True)
    rec, base = simulate_case(cfg, case)
    with tempfile.TemporaryDirectory() as tmp:
        bag = Path(tmp) / "lift"
        write_recording(rec, bag)
        # one model run over the whole bag, as the diagnosis's runs are: the first in a
        # process also builds the vessel path (kept for the next) and loads the kernels
        rec_read = read_recording(bag)
        t0 = time.perf_counter()
        predict_pins(base, rec_read, settle_s=0.0)
        first_run = time.perf_counter() - t0
        t0 = time.perf_counter()
        predict_pins(base, rec_read, settle_s=0.0)
        one_run = time.perf_counter() - t0
        load_before = os.getloadavg()
        t0 = time.perf_counter()
        proc = subprocess.run([sys.executable, "-m", "hoist_estimator.cli", "diagnose", str(bag),
                               "--baseline-effects", ",".join(case.baseline), "--json",
                               "--jobs", str(args.jobs)],
                              stdout=subprocess.PIPE, stderr=None, text=True)
        total = time.perf_counter() - t0
        load_after = os.getloadavg()
    if proc.returncode != 0:
        print(f"diagnose failed with exit {proc.returncode}", file=sys.stderr)
        return 1
    res = json.loads(proc.stdout)
    out = {"machine": machine(), "minutes": args.minutes, "case": case.describe(),
           "hidden": list(case.hidden), "identified": res["identified"],
           "gap_before": res["gap_before"], "gap_after": res["gap_after"],
           "wall_s": total, "engine_s": res["elapsed_s"], "model_runs": res["model_runs"],
           "one_model_run_s": one_run, "first_model_run_s": first_run,
           "wall_in_model_runs": total / one_run,
           "jobs": args.jobs, "recalibrated": [s["name"] for s in res.get("recalibrated", [])],
           "params": {s["name"]: s["params"] for s in res["steps"]},
           "truth": {n: case.values[n] for n in case.hidden},
           "explained": res.get("explained"), "floor_gap": res.get("floor_gap"),
           "load_average_before": list(load_before), "load_average_after": list(load_after),
           "target_s": 120.0}
    RESULTS.mkdir(exist_ok=True)
    (RESULTS / f"{args.name}.json").write_text(json.dumps(out, indent=1) + "\n")
    print(f"{args.minutes:.0f} min bag: identified {res['identified']} (hidden "
          f"{list(case.hidden)}), gap {res['gap_before']:.3f} -> {res['gap_after']:.3f}; "
          f"{total:.0f} s wall ({res['model_runs']} model runs; one whole-bag run "
          f"{one_run:.1f} s = {total / one_run:.0f} of those; load average "
          f"{load_before[0]:.1f} before, {load_after[0]:.1f} after), target 120 s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
