"""Benchmark of the coupled lift: real-time factor on one core.

Measured in one run, on one core (``os.sched_setaffinity``; numba kernels are single-threaded),
CPU time (``time.process_time``) of the numba batch loop after a warm-up (compilation excluded),
best of ``--repeats``:

1. ``coupled_dual_friction``: the dual-crane coupled model (default config: 4x20 reevings with
   the thesis friction, 102 sheaves per crane, 2 ms reeving sub-steps, 10 ms coupling steps),
   free hanging in Hs 2 m / Tp 10 s (gamma 3.3, bow-quartering seas);
2. ``coupled_dual_friction_ops``: the same with hoists and lowers every 60 s (sheaves slipping),
   target >= 1000x;
3. baselines in the same run: each of those with every reeving sub-step taken in full
   (``SolverSettings.hold_stuck_circuits`` off: the same results to the last bit, asserted
   here), the spring-element model (thesis 6.4, multibody only), the two reevings alone
   driven by the same prescribed block motion (the reeving's share of the coupled cost), the
   single-crane coupled model, and the live estimator's per-tick ``advance(0.1 s)``.

The machine's 1-minute load average is recorded before and after (the VM's two cores are
shared: CPU time on one pinned core still grows when the other core is busy).

Run: ``.venv/bin/python benchmarks/bench_coupled.py [--quick]``; writes
``benchmarks/results/coupled.json``.
"""
from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time
from pathlib import Path

import numpy as np
from numba import njit

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from hoist_estimator.io.config import load_config  # noqa: E402
from hoist_estimator.models import coupled_lift  # noqa: E402
from hoist_estimator.physics.sheave_chain import _advance_prescribed  # noqa: E402
from hoist_estimator.simulation.schedule import alternating_operations, payout_history  # noqa
from hoist_estimator.simulation.scenarios import SeaState, vessel_motion  # noqa: E402
from machine import machine, pin_one_core  # noqa: E402  (benchmarks/machine.py)

RESULTS = Path(__file__).resolve().parent / "results" / "coupled.json"



def _best(fn, repeats: int) -> tuple[float, object]:
    best, out = math.inf, None
    for _ in range(repeats):
        t0 = time.process_time()
        out = fn()
        best = min(best, time.process_time() - t0)
    return best, out


def bench_coupled(cfg, presc, payout, repeats, *, cranes=None, spring=False, label="",
                  hold=True):
    cl = coupled_lift(cfg, cranes, spring_element=spring)
    for r in cl.reevings:
        r.set_hold_stuck_circuits(hold)
    n_c = cl.n_cranes
    pay = None if payout is None else np.ascontiguousarray(
        np.repeat(payout[:, None, :], n_c, axis=1))
    cl.run(presc[:50], None if pay is None else pay[:50])      # compile / warm up
    simulated = (presc.shape[0] - 1) * cl.dt_s

    def go():
        cl.reset()                      # (restores the reevings' parameters too)
        for r in cl.reevings:
            r.set_hold_stuck_circuits(hold)
            r._cnt[:] = 0
        return cl.run(presc, pay, record_every=10, chunk_steps=presc.shape[0])

    cpu, run = _best(go, repeats)
    counters = [r.solver_counters for r in cl.reevings]
    assert spring or all((c["held_steps"] > 0) == hold for c in counters)
    return {"label": label, "cranes": list(cl.crane_names), "spring_element": spring,
            "hold_stuck_circuits": hold,
            "simulated_s": simulated, "cpu_s": cpu, "real_time_factor": simulated / cpu,
            "us_per_coupling_step": 1e6 * cpu / (presc.shape[0] - 1),
            "mean_stuck_sheaves": run.n_stuck.mean(axis=0).tolist() if not spring else None,
            "reeving_iterations_per_substep": (
                None if spring else [c["iterations"] / max(c["steps"], 1) for c in counters]),
            "nonconverged_substeps": None if spring else [c["nonconverged_steps"]
                                                          for c in counters],
            "held_substep_fraction": (None if spring else
                                      [c["held_steps"] / max(c["steps"], 1) for c in counters])
            }, run


@njit  # not cached: it compiles the sheave-chain kernels of another module into itself
def _reeving_only(ka, kb, dt, z, w, pay, f, k, s, p):  # pragma: no cover - numba
    n = z.shape[0]
    zb = np.empty(2)
    wb = np.empty(2)
    for i in range(1, n):
        for c in range(2):
            for g in range(2):
                zb[g] = z[i, c, g]
                wb[g] = w[i, c, g]
            if c == 0:
                _advance_prescribed(ka, dt, pay[i], zb, wb, f[c], k[c], s[c], p[c])
            else:
                _advance_prescribed(kb, dt, pay[i], zb, wb, f[c], k[c], s[c], p[c])


def bench_reevings_alone(cfg, presc, payout, repeats):
    """The two reevings driven by the block motion of a coupled run (no multibody)."""
    cl = coupled_lift(cfg)
    run = cl.run(presc, None if payout is None else np.repeat(payout[:, None], 2, axis=1))
    dl = run.hoist_elongation_m                     # (nt, 2, 2) at every step
    dt = cl.dt_s
    dld = np.gradient(dl, dt, axis=0)
    z = np.ascontiguousarray(cl._z_ref[None] - dl)
    w = np.ascontiguousarray(-dld)
    pay = np.zeros((presc.shape[0], 4)) if payout is None else np.ascontiguousarray(payout)
    bufs = [np.zeros((2, 2)) for _ in range(4)]
    cl.reset()
    _reeving_only(cl.reevings[0].kernel_args(), cl.reevings[1].kernel_args(), dt, z[:50],
                  w[:50], pay[:50], *bufs)

    def go():
        cl.reset()
        _reeving_only(cl.reevings[0].kernel_args(), cl.reevings[1].kernel_args(), dt, z, w,
                      pay, *bufs)

    cpu, _ = _best(go, repeats)
    simulated = (presc.shape[0] - 1) * dt
    return {"label": "two reevings alone, prescribed block motion of the coupled run",
            "simulated_s": simulated, "cpu_s": cpu, "real_time_factor": simulated / cpu}


def bench_ticks(cfg, presc, repeats):
    """Per-tick stepping of the live estimator: advance(0.1 s) per 10 Hz MRU sample."""
    cl = coupled_lift(cfg)
    samples = presc[::10]
    cl.advance(0.1, samples[1])

    def go():
        cl.reset()
        for k in range(1, samples.shape[0]):
            cl.advance(0.1, samples[k])

    cpu, _ = _best(go, repeats)
    simulated = 0.1 * (samples.shape[0] - 1)
    return {"label": "dual coupled, friction, advance(0.1 s) per call", "calls":
            samples.shape[0] - 1, "us_per_call": 1e6 * cpu / (samples.shape[0] - 1),
            "real_time_factor": simulated / cpu}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="120 s runs, 1 repeat")
    ap.add_argument("--out", default=str(RESULTS))
    args = ap.parse_args(argv)
    core = pin_one_core()
    duration = 120.0 if args.quick else 600.0
    repeats = 1 if args.quick else 3
    cfg = load_config()
    assert cfg.effects.enabled == ("sheave_friction",), cfg.effects.enabled
    dt = cfg.dynamics.time_step_s
    sea = SeaState(2.0, 10.0, 3.3, math.radians(150.0))
    presc = vessel_motion(sea, duration, dt, np.random.default_rng(1), ramp_s=30.0)
    t = np.arange(presc.shape[0]) * dt
    ops = alternating_operations(40.0, 60.0, duration, payout_m=1.0, speed_m_s=0.1)
    payout, _ = payout_history(t, ops, 4)

    results: dict = {"machine": machine(), "pinned_core": core,
                     "model": "dual-crane lift, 6150 t, two 4x20 Thialf reevings (102 sheaves "
                              "each), thesis friction mu_kin 0.261 / mu_stat 0.524",
                     "sea_state": {"hs_m": 2.0, "tp_s": 10.0, "gamma": 3.3,
                                   "heading_deg": 150.0},
                     "coupling_time_step_s": dt,
                     "reeving_time_step_s": cfg.dynamics.reeving_time_step_s,
                     "target_real_time_factor": {"coupled_dual_friction_ops": 1000.0}}
    cases = {}
    speedup = {}
    for key, pay, label in (("coupled_dual_friction", None, "free hanging"),
                            ("coupled_dual_friction_ops", payout, "hoists/lowers every 60 s")):
        cases[key], run = bench_coupled(cfg, presc, pay, repeats,
                                        label=f"dual coupled, friction, {label}")
        cases[key + "_full_substeps"], run_full = bench_coupled(
            cfg, presc, pay, repeats, hold=False,
            label=f"dual coupled, friction, {label}, every reeving sub-step in full")
        for f in ("hook_load_N", "hoist_force_N", "pin_force_N", "n_stuck",
                  "free_displacement"):
            assert np.array_equal(getattr(run, f), getattr(run_full, f)), (key, f)
        speedup[key] = (cases[key]["real_time_factor"]
                        / cases[key + "_full_substeps"]["real_time_factor"])
    cases["coupled_single_friction"], _ = bench_coupled(
        cfg, presc, None, repeats, cranes=["ps"], label="single crane coupled, friction")
    cases["spring_element_dual"], _ = bench_coupled(
        cfg, presc, None, repeats, spring=True, label="dual spring element (multibody only)")
    cases["reevings_alone_dual"] = bench_reevings_alone(cfg, presc, None, repeats)
    cases["live_ticks_dual"] = bench_ticks(cfg, presc, repeats)
    results["cases"] = cases
    results["speedup_vs_full_substeps_same_run"] = speedup
    results["results_equal_to_full_substeps"] = True        # asserted above, every output
    rtf = cases["coupled_dual_friction_ops"]["real_time_factor"]
    results["meets_target"] = bool(rtf >= 1000.0)
    results["load_average_1min_after"] = os.getloadavg()[0]
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out).write_text(json.dumps(results, indent=2) + "\n")
    print(f"machine: {results['machine']['cpu_model']} ({results['machine']['cpu_count']} "
          f"cores, pinned to {core}), load {results['machine']['load_average_1min']:.2f} "
          f"before, {results['load_average_1min_after']:.2f} after")
    for key, c in cases.items():
        print(f"  {key:42s} {c['real_time_factor']:8.0f} x real time   {c['label']}")
    for key, v in speedup.items():
        print(f"  {key}: {v:.2f} x the full sub-steps in the same run (same results)")
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
