"""Study: two candidate signatures of a crane's static friction, and what they tell.

The estimator learns mu_kin from the levels its operations leave and keeps mu_stat at the
config's ratio to it. Two more places where mu_stat could show, measured on the truth's own
noise-free wire forces at the dead-end pins (dual lift, coupled model, the config's load):

1. **The hooks' operations on the barge** (``full_lift`` with ``barge_operations``: a lower
   and a hoist of 1 m per winch while the load still rests on the barge and the hooks carry
   block and rigging): the ratio of the pins' level after the hoist to their level after the
   lower, for mu_kin 0.5 / 1 / 2 x the config's and mu_stat 1 / 2 x its ratio to it, Hs 0.5,
   1.5, 2.5 m, two seeds. If it moved with mu_kin alone, the phase on the barge would tell the
   friction before the lift-off.
2. **The pins' lag behind an operation's start** (``crane_ops``, the config's mu_kin, mu_stat
   1 / 2 / 3 x the config's): the time from a reversing operation's start (a hoist after a
   lower or the reverse) to 30 % of its step at the pins. Stuck sheaves must be loaded past
   their static friction before they slip, so the lag could grow with mu_stat.

    .venv/bin/python benchmarks/study_static_friction_signals.py [--jobs 2]

Writes ``benchmarks/results/static_friction_signals.json`` and ``.md``.
"""
from __future__ import annotations

import argparse
import json
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

RESULTS = Path(__file__).resolve().parent / "results"


def _friction(cfg, k_kin: float, k_ratio: float):
    from hoist_estimator.models import friction_parameters
    f = cfg.effects.sheave_friction
    mk = f.mu_kin * k_kin
    return friction_parameters(cfg, mu_kin=mk, mu_stat=max(f.mu_stat * k_kin * k_ratio, mk))


def barge_case(case: dict) -> dict:
    """Level after the barge hoist over the level after the barge lower, per crane (mean of
    its pins' noise-free wire forces, 35-40 s windows after each operation)."""
    from hoist_estimator.io.config import load_config
    from hoist_estimator.simulation.scenarios import (LiftScenario, SeaState,
                                                      barge_operations, full_lift_phases,
                                                      simulate_lift)
    cfg = load_config()
    sc = LiftScenario("full_lift", 1200.0, SeaState(case["hs_m"], 10.0), seed=case["seed"],
                      friction=_friction(cfg, case["k_kin"], case["k_ratio"]),
                      barge_operations=True)
    lower, hoist = barge_operations(sc)
    lift_off = full_lift_phases(sc.duration_s).transfer_start_s
    rec, _ = simulate_lift(cfg, sc)
    out = dict(case)
    for tr in rec.truth:
        t, w = tr.t_s, tr.pin_wire_force_N.mean(axis=1)
        after_lower = w[(t > lower.t_end_s + 4.0) & (t < hoist.t_start_s)].mean()
        after_hoist = w[(t > hoist.t_end_s + 4.0) & (t < lift_off)].mean()
        out[tr.crane] = float(after_hoist / after_lower)
    return out


def lag_case(case: dict) -> dict:
    """Per reversing operation, the time from its start to 30 % of its step [s] (crane ps)."""
    from hoist_estimator.io.config import load_config
    from hoist_estimator.simulation.scenarios import LiftScenario, SeaState, simulate_lift
    cfg = load_config()
    sc = LiftScenario("crane_ops", 600.0, SeaState(case["hs_m"], 10.0), seed=case["seed"],
                      friction=_friction(cfg, 1.0, case["k_ratio"]))
    rec, _ = simulate_lift(cfg, sc)
    tr = rec.truth_of("ps")
    t, w = tr.t_s, tr.pin_wire_force_N.mean(axis=1)
    ops = rec.meta["operations"]
    lags = []
    for i, (t0, pay, v) in enumerate(ops):
        if i == 0 or np.sign(pay) == np.sign(ops[i - 1][1]):
            continue                                  # only operations that reverse
        dur = abs(pay) / v + 1.0
        pre = w[(t > t0 - 10.0) & (t < t0)].mean()
        post = w[(t > t0 + dur + 5.0) & (t < t0 + dur + 15.0)].mean()
        m = (t >= t0) & (t <= t0 + dur)
        k30 = int(np.argmax(np.abs(w[m] - pre) >= 0.3 * abs(post - pre)))
        lags.append(float(t[m][k30] - t0))
    return dict(case, lags_s=lags)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--jobs", type=int, default=2, help="processes (default 2)")
    a = ap.parse_args(argv)
    barge = [dict(hs_m=hs, seed=s, k_kin=k, k_ratio=r) for hs in (0.5, 1.5, 2.5)
             for s in (1, 2) for k in (0.5, 1.0, 2.0) for r in (1.0, 2.0)]
    lag = [dict(hs_m=hs, seed=s, k_ratio=r) for hs in (0.5, 2.0) for s in (1, 2)
           for r in (1.0, 2.0, 3.0)]
    t0 = time.perf_counter()
    with ProcessPoolExecutor(a.jobs) as pool:
        b = list(pool.map(barge_case, barge))
        print(f"barge cases done ({time.perf_counter() - t0:.0f} s)", file=sys.stderr)
        g = list(pool.map(lag_case, lag))
    seconds = time.perf_counter() - t0
    RESULTS.mkdir(exist_ok=True)
    (RESULTS / "static_friction_signals.json").write_text(json.dumps(
        {"barge": b, "lag": g}, indent=1))
    lines = [f"# Static friction signals ({len(b)} barge cases, {len(g)} lag cases, "
             f"{seconds:.0f} s)", "",
             "## Level after the barge hoist / after the barge lower (ps, sb; range over "
             "two seeds)", "", "| Hs [m] | mu_kin x | mu_stat / mu_kin x config | ratio |",
             "|---|---|---|---|"]
    for hs in (0.5, 1.5, 2.5):
        for k in (0.5, 1.0, 2.0):
            for r in (1.0, 2.0):
                v = [x[c] for x in b if (x["hs_m"], x["k_kin"], x["k_ratio"]) == (hs, k, r)
                     for c in ("ps", "sb")]
                lines.append(f"| {hs:g} | {k:g} | {r:g} | {min(v):.3f}-{max(v):.3f} |")
    lines += ["", "## Time to 30 % of a reversing operation's step at the pins [s] (ps)", "",
              "| Hs [m] | mu_stat x config | lags |", "|---|---|---|"]
    for hs in (0.5, 2.0):
        for r in (1.0, 2.0, 3.0):
            v = [x for c in g if (c["hs_m"], c["k_ratio"]) == (hs, r) for x in c["lags_s"]]
            lines.append(f"| {hs:g} | {r:g} | {min(v):.2f}-{max(v):.2f} (mean "
                         f"{np.mean(v):.2f}) |")
    text = "\n".join(lines) + "\n"
    (RESULTS / "static_friction_signals.md").write_text(text)
    print(text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
