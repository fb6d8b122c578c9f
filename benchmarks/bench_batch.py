"""Benchmark: ``hoist-estimator batch replay`` throughput with 1 and 2 workers, same run.

Simulates ``--bags`` dual-lift bags of ``--duration`` s (crane operations, Hs 1-2 m, made once
into a temporary folder), then runs the command as a user does (``batch replay DIR --out-dir
... --workers N``, a fresh LocalCluster each time, its start included) for each worker count,
and reports the wall time, the bags per minute and the simulated seconds replayed per wall
second, and the speed-up of each count over one worker. The machine's load is recorded
beside them (other work on a shared machine takes cores from the workers). Writes
``benchmarks/results/batch.json``.

    .venv/bin/python benchmarks/bench_batch.py [--bags 6] [--duration 120] [--workers 1,2]
"""
from __future__ import annotations

import argparse
import contextlib
import io
import json
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from machine import machine  # noqa: E402  (benchmarks/machine.py)

RESULTS = Path(__file__).resolve().parent / "results"


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--bags", type=int, default=6)
    ap.add_argument("--duration", type=float, default=120.0, help="length of each bag [s]")
    ap.add_argument("--workers", default="1,2", help="worker counts, comma-separated")
    ap.add_argument("--out", default=str(RESULTS / "batch.json"))
    args = ap.parse_args()

    from hoist_estimator.cli import main as cli
    from hoist_estimator.io.config import load_config
    from hoist_estimator.io.recording_bag import write_recording
    from hoist_estimator.simulation.scenarios import LiftScenario, SeaState, simulate_lift

    cfg = load_config()
    counts = [int(x) for x in args.workers.split(",")]
    out = {"bags": args.bags, "bag_duration_s": args.duration, "machine_before": machine(),
           "runs": []}
    with tempfile.TemporaryDirectory(prefix="bench_batch.") as tmp:
        season = Path(tmp) / "season"
        t0 = time.perf_counter()
        for k in range(args.bags):
            sc = LiftScenario(name="crane_ops", duration_s=args.duration, seed=500 + k,
                              sea=SeaState(hs_m=1.0 + k % 3 * 0.5, tp_s=9.0),
                              t0_ns=1_777_000_000_000_000_000 + k * 86_400_000_000_000)
            rec, _ = simulate_lift(cfg, sc)
            write_recording(rec, season / f"lift_{k:02d}")
        out["simulate_s"] = time.perf_counter() - t0
        for n in counts:
            dest = Path(tmp) / f"out_{n}"
            err = io.StringIO()
            t0 = time.perf_counter()
            with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
                code = cli(["batch", "replay", str(season), "--out-dir", str(dest),
                            "--workers", str(n)])
            wall = time.perf_counter() - t0
            if code != 0:
                print(err.getvalue(), file=sys.stderr)
                return 1
            per_bag = [json.loads((dest / "bags" / f"lift_{k:02d}" / "summary.json")
                                  .read_text())["wall_s"] for k in range(args.bags)]
            run = {"workers": n, "wall_s": wall, "bags_per_min": 60.0 * args.bags / wall,
                   "replayed_s_per_wall_s": args.bags * args.duration / wall,
                   "replay_wall_s_per_bag": per_bag,
                   "load_average_1min": machine()["load_average_1min"]}
            out["runs"].append(run)
            print(f"{n} worker(s): {wall:.1f} s for {args.bags} bags of {args.duration:.0f} s "
                  f"({run['bags_per_min']:.1f} bags/min, {run['replayed_s_per_wall_s']:.0f} s of "
                  f"lift per s), load {run['load_average_1min']:.1f}", flush=True)
    base = out["runs"][0]["wall_s"]
    for run in out["runs"]:
        run["speedup_over_first"] = base / run["wall_s"]
    out["machine_after"] = machine()
    RESULTS.mkdir(exist_ok=True)
    Path(args.out).write_text(json.dumps(out, indent=2) + "\n")
    print("speed-up: " + ", ".join(f"{r['workers']} workers {r['speedup_over_first']:.2f}x"
                                   for r in out["runs"]))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
