"""Study: one free-hanging hour of a dual lift in Hs 2 m, with hoists and
lowers, friction in the truth; the estimator (coupled plant) against the PLC-style reading.

Reports per crane: RMS error of the hook-load estimate and of the PLC reading against the true
hook load, their ratio, the std of the estimated dynamic hook load over the truth's, the
static-load error 40 s after each operation, and the alarms raised. Writes
``benchmarks/results/estimator_hour.json``.

    .venv/bin/python benchmarks/study_estimator_hour.py [--minutes 60] [--seed 1]
"""
from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

from hoist_estimator.estimation.estimator import EstimatorSettings
from hoist_estimator.estimation.replay import (replay, static_errors_after_operations,
                                               truth_errors)
from hoist_estimator.io.config import load_config
from hoist_estimator.simulation.scenarios import LiftScenario, SeaState, simulate_lift

RESULTS = Path(__file__).resolve().parent / "results"


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--minutes", type=float, default=60.0)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--follow-tau", type=float, default=EstimatorSettings().load_follow_tau_s,
                    help="EstimatorSettings.load_follow_tau_s [s] (0: the model keeps its load)")
    ap.add_argument("--out", default=str(RESULTS / "estimator_hour.json"))
    args = ap.parse_args()
    cfg = load_config()
    duration = 60.0 * args.minutes
    sc = LiftScenario(name="crane_ops", duration_s=duration, seed=args.seed,
                      operation_interval_s=300.0,
                      sea=SeaState(hs_m=2.0, tp_s=10.0, gamma=3.3, heading_rad=np.deg2rad(150)))
    t0 = time.perf_counter()
    rec, _ = simulate_lift(cfg, sc)
    t_sim = time.perf_counter() - t0
    sensors = rec.without_truth()
    t0 = time.perf_counter()
    res = replay(cfg, sensors, settings=EstimatorSettings(load_follow_tau_s=args.follow_tau))
    t_rep = time.perf_counter() - t0
    err = truth_errors(res, rec)
    out = {"minutes": args.minutes, "seed": args.seed, "simulate_s": t_sim, "replay_s": t_rep,
           "replay_real_time_factor": duration / t_rep, "alarms": [
               {"t_s": a.t_s, "crane": a.crane, "code": a.code, "level": int(a.level)}
               for a in res.alarms], "cranes": {}}
    for crane, e in err.items():
        static_err = [100.0 * e_ for _, e_ in static_errors_after_operations(res, rec, crane)]
        out["cranes"][crane] = dict(e, rms_ratio_plc_over_estimate=e["plc_load_rms_N"]
                                    / e["hook_load_rms_N"],
                                    static_error_after_ops_percent=static_err)
    RESULTS.mkdir(exist_ok=True)
    Path(args.out).write_text(json.dumps(out, indent=2) + "\n")
    print(f"{args.minutes:.0f} min dual lift, Hs 2 m Tp 10 s, friction in the truth; replay "
          f"{out['replay_real_time_factor']:.0f}x real time")
    for crane, c in out["cranes"].items():
        se = np.abs(c["static_error_after_ops_percent"])
        print(f"  {crane}: estimate RMS {c['hook_load_rms_percent']:.2f} %, PLC RMS "
              f"{c['plc_load_rms_percent']:.2f} % (ratio {c['rms_ratio_plc_over_estimate']:.1f}),"
              f" dynamic std ratio {c['dynamic_std_ratio']:.3f}, static error 40 s after "
              f"{se.size} operations: max {se.max() if se.size else float('nan'):.2f} %")
    print(f"  alarms: {len(out['alarms'])} {[a['code'] for a in out['alarms']][:10]}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
