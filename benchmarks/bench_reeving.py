"""Benchmark of the sheave-chain reeving model (one 4x20 Thialf crane, friction on).

Measures, in one run on one core:

1. Real-time factor of :class:`hoist_estimator.physics.sheave_chain.ReevingModel` at its default
   step (2 ms): simulated seconds per wall-clock second over a sequence of hoist/lower/hold
   operations with 3000 t, thesis friction (mu_kin 0.261, mu_stat 0.524), and with Coulomb
   friction.
2. The same equations integrated by ``scipy.integrate.solve_ivp`` (Radau, sparse finite-difference
   Jacobian from the known sparsity), which cannot do set-valued friction: the friction force is
   regularised as ``-mu(v) F_pin (r/R) tanh(v / v_eps)``.  Accuracy is matched on the force at
   the measuring sheaves: each method's error is measured against a fine solution *of its own
   equations* (ours at h/16, solve_ivp at rtol 1e-8), as the maximum over the 10 Hz outputs of
   |S - S_ref| in percent of the static reading, and the speed-up is taken between the ours and
   the solve_ivp run that reach (at least) the same error.  The accuracy comparison uses Coulomb
   friction (mu_stat = mu_kin): with mu_stat = 2 mu_kin the slowly moving sheaves stick and slip
   in a self-excited limit cycle whose phase is not a converging quantity for either method.
   The difference between the two models (set-valued vs regularised friction) is reported
   separately, and for the thesis friction only the cost at rtol 1e-3 is compared.

Both run on one core: the process is pinned to one (``os.sched_setaffinity``) and the
BLAS/OpenMP thread pools are limited to one thread before numpy is imported (solve_ivp's linear
algebra would otherwise spread over the cores, and CPU time counts every thread).  Costs are CPU
times of this process (``time.process_time``); the speed-up at the production step
``SolverSettings().time_step_s`` is reported separately.  The real-time factors are also
measured, in the same run, with every sub-step taken in full
(``SolverSettings.hold_stuck_circuits`` off, the same results to the last bit, asserted), and
the 1-minute load average is recorded before and after (the VM's two cores are shared).

Run: ``.venv/bin/python benchmarks/bench_reeving.py [--quick]``; writes
``benchmarks/results/reeving.json``.
"""
from __future__ import annotations

import os

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import json  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402
from scipy.integrate import solve_ivp  # noqa: E402
from scipy.sparse import lil_matrix  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from hoist_estimator.physics.friction import FrictionParameters  # noqa: E402
from hoist_estimator.physics.reeving import ReevingGeometry, build_reeving  # noqa: E402
from hoist_estimator.physics.sheave_chain import (ReevingModel, SolverSettings,  # noqa: E402
                                                  payout_ramp_m)
from machine import machine, pin_one_core  # noqa: E402  (benchmarks/machine.py)

G = 9.81
LOAD_KG = 3000e3
COULOMB = FrictionParameters(mu_kin=0.261, mu_stat=0.261)
THESIS = FrictionParameters()



def operations(t: np.ndarray) -> np.ndarray:
    """Payout of a repeating 60 s cycle: hoist 1 m, rest, lower 1 m, rest (0.1 m/s, 1 s ramps)."""
    p = np.zeros_like(t)
    for k in range(int(t[-1] // 60.0) + 1):
        p += payout_ramp_m(t, 60.0 * k + 1.0, -1.0, 0.1, 1.0)
        p += payout_ramp_m(t, 60.0 * k + 31.0, 1.0, 0.1, 1.0)
    return p


def real_time_factor(topo, friction, duration_s: float, repeats: int,
                     hold: bool = True) -> tuple[dict, object]:
    t = np.arange(0.0, duration_s + 1e-9, 0.1)
    pay = np.repeat(operations(t)[:, None], topo.n_winches, axis=1)
    best = np.inf
    model = run = None
    for _ in range(repeats):
        model = ReevingModel(topo, friction=friction,
                             solver=SolverSettings(hold_stuck_circuits=hold))
        model.settle_static(LOAD_KG)
        t0 = time.process_time()
        run = model.run(t, pay)
        best = min(best, time.process_time() - t0)
    c = model.solver_counters
    return {"simulated_s": duration_s, "cpu_s": best, "real_time_factor": duration_s / best,
            "hold_stuck_circuits": hold,
            "steps": c["steps"], "us_per_step": best / c["steps"] * 1e6,
            "iterations_per_step": c["iterations"] / c["steps"],
            "held_step_fraction": c["held_steps"] / c["steps"],
            "nonconverged_steps": c["nonconverged_steps"]}, run


def real_time_pair(topo, friction, duration_s: float, repeats: int) -> dict:
    """The real-time factor with the held path (default) and with every sub-step in full,
    alternating, in this run; the runs must give the same results."""
    on, run_on = real_time_factor(topo, friction, duration_s, repeats)
    off, run_off = real_time_factor(topo, friction, duration_s, repeats, hold=False)
    for f in ("block_z_m", "fall_force_sum_N", "n_stuck", "pin_force_N"):
        assert np.array_equal(getattr(run_on, f), getattr(run_off, f)), f
    on["full_substeps"] = off
    on["speedup_vs_full_substeps"] = off["cpu_s"] / on["cpu_s"]
    return on


# ---------------------------------------------------------------- accuracy scenario
T_END = 12.0
T_OUT = np.arange(0.0, T_END + 1e-9, 0.1)


T_START, DIST, SPEED, RAMP = 0.5, -1.0, 0.1, 1.0


def scenario_payout(t):
    """Payout [m] of the accuracy scenario (every winch the same), vectorised."""
    return payout_ramp_m(t, T_START, DIST, SPEED, RAMP)


def scenario_payout_scalar(t: float) -> tuple[float, float]:
    """Payout [m] and winch speed [m/s] at one time (closed form of ``payout_ramp_m``)."""
    total = abs(DIST) / SPEED + RAMP
    s = min(max(t - T_START, 0.0), total)
    sign = 1.0 if DIST > 0 else -1.0

    def ramp(q):
        return 0.5 * SPEED * (q - RAMP / np.pi * np.sin(np.pi * q / RAMP)), \
            0.5 * SPEED * (1.0 - np.cos(np.pi * q / RAMP))
    if s <= 0.0 or s >= total:
        x, v = (0.0 if s <= 0.0 else abs(DIST)), 0.0
    elif s < RAMP:
        x, v = ramp(s)
    elif s > total - RAMP:
        xr, v = ramp(total - s)
        x = abs(DIST) - xr
    else:
        x, v = 0.5 * SPEED * RAMP + SPEED * (s - RAMP), SPEED
    return sign * x, sign * v


def ours(topo, h: float, friction=COULOMB):
    model = ReevingModel(topo, friction=friction, solver=SolverSettings(time_step_s=h))
    model.settle_static(LOAD_KG)
    pay = np.repeat(scenario_payout(T_OUT)[:, None], topo.n_winches, axis=1)
    t0 = time.process_time()
    run = model.run(T_OUT, pay)
    cpu = time.process_time() - t0
    s = run.measuring_wire_force_N.sum(axis=1)
    return s, cpu, model


class RegularisedOde:
    """The model's equations as a first-order ODE with tanh-regularised friction (numpy)."""

    def __init__(self, model: ReevingModel, v_eps: float):
        t = model.topology
        self.n = n = t.n_sheaves
        self.nc = t.n_circuits
        self.geo = model._geo.copy()
        self.wire = model._wire.copy()
        self.a = model._afall.copy()
        self.ea = model.wire.ea_N
        self.beta = model.damping_beta_s
        self.m = np.full(n, model.sheave.inertia_kg_m2 / model.sheave.radius_m ** 2)
        self.mz = model.suspended_mass_kg
        self.rho = model.sheave.friction_radius_m / model.sheave.radius_m
        self.cw = np.cos(t.sheave_wrap_rad)
        self.fp = model.friction
        self.v_eps = v_eps
        self.meas = t.measuring_sheave
        self.lw = t.left_winch
        self.rw = t.right_winch
        nseg = t.n_segments
        # extended node vector: [sheaves (n), left boundary per circuit, right boundary]
        self.li = np.zeros(nseg, dtype=int)
        self.ri = np.zeros(nseg, dtype=int)
        for c in range(self.nc):
            o, k = t.sheave_offset[c], t.sheave_offset[c + 1] - t.sheave_offset[c]
            for jl in range(k + 1):
                j = t.segment_offset[c] + jl
                self.li[j] = n + c if jl == 0 else o + jl - 1
                self.ri[j] = n + self.nc + c if jl == k else o + jl
        self.jin = np.array([t.sheave_segments(i)[0] for i in range(n)])
        self.jout = self.jin + 1
        self.nw = t.n_winches
        self.bsign = np.concatenate([np.where(self.lw >= 0, 1.0, 0.0),
                                     np.where(self.rw >= 0, -1.0, 0.0)])

    def boundary(self, t):
        """Boundary displacements/velocities [m, m/s] (all winches pay out the same)."""
        p, pv = scenario_payout_scalar(t)
        return self.bsign * p, self.bsign * pv

    def tensions(self, t, y):
        n = self.n
        ub, vb = self.boundary(t)
        u_ext = np.concatenate([y[:n], ub])
        v_ext = np.concatenate([y[n + 1: 2 * n + 1], vb])
        z, w = y[n], y[2 * n + 1]
        du = u_ext[self.li] - u_ext[self.ri]
        length = self.wire + du
        e = self.geo - self.wire - du - self.a * z
        edot = -(v_ext[self.li] - v_ext[self.ri]) - self.a * w
        k = self.ea / length
        return np.maximum(k * e + self.beta * k * edot, 0.0)

    def rhs(self, t, y):
        n = self.n
        ten = self.tensions(t, y)
        v = y[n + 1: 2 * n + 1]
        w = y[2 * n + 1]
        ta, tb = ten[self.jin], ten[self.jout]
        fn = np.sqrt(np.maximum(ta * ta + tb * tb - 2 * ta * tb * self.cw, 0.0)) * self.rho
        fp = self.fp
        mu = fp.mu_kin + (fp.mu_stat - fp.mu_kin) * np.exp(-fp.stribeck_lambda_s_per_m * np.abs(v))
        fr = -mu * fn * np.tanh(v / self.v_eps)
        acc = (tb - ta + fr) / self.m
        accz = (np.dot(self.a, ten) - self.mz * G) / self.mz
        return np.concatenate([v, [w], acc, [accz]])

    def sparsity(self):
        n = self.n
        s = lil_matrix((2 * n + 2, 2 * n + 2), dtype=int)
        for i in range(n + 1):
            s[i, n + 1 + i] = 1                            # d(u, z)/dt = (v, w)
        for i in range(n):
            nodes = {self.li[self.jin[i]], self.ri[self.jin[i]], self.li[self.jout[i]],
                     self.ri[self.jout[i]]}
            for q in nodes:
                if q < n:
                    s[n + 1 + i, q] = 1
                    s[n + 1 + i, n + 1 + q] = 1
            if self.a[self.jin[i]] or self.a[self.jout[i]]:
                s[n + 1 + i, n] = 1
                s[n + 1 + i, 2 * n + 1] = 1
        for j in np.flatnonzero(self.a):
            for q in (self.li[j], self.ri[j]):
                if q < n:
                    s[2 * n + 1, q] = 1
                    s[2 * n + 1, n + 1 + q] = 1
        s[2 * n + 1, n] = 1
        s[2 * n + 1, 2 * n + 1] = 1
        return s.tocsr()

    def measuring(self, t, y):
        """Sum over the sensors of the measuring-sheave wire force [N] (as ReevingRun)."""
        ten = self.tensions(t, y)
        return sum(ten[self.jin[i]] + ten[self.jout[i]] for i in self.meas) * 0.5


def regularised(topo, rtol: float, v_eps: float, friction=COULOMB):
    model = ReevingModel(topo, friction=friction)
    model.settle_static(LOAD_KG)
    ode = RegularisedOde(model, v_eps)
    n = ode.n
    y0 = np.concatenate([model.sheave_displacement_m(), [model.block_z_m], np.zeros(n + 1)])
    atol = np.concatenate([np.full(n + 1, rtol * 1e-3), np.full(n + 1, rtol * 1e-2)])
    t0 = time.process_time()
    sol = solve_ivp(ode.rhs, (0.0, T_END), y0, method="Radau", t_eval=T_OUT, rtol=rtol,
                    atol=atol, jac_sparsity=ode.sparsity())
    cpu = time.process_time() - t0
    if not sol.success:
        raise RuntimeError(f"solve_ivp failed: {sol.message}")
    s = np.array([ode.measuring(tt, sol.y[:, k]) for k, tt in enumerate(sol.t)])
    return s, cpu, sol.nfev


def err_pct(s, ref, static):
    return float(np.max(np.abs(s - ref)) / static * 100.0)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="shorter run (~30 s)")
    args = ap.parse_args(argv)
    core = pin_one_core()
    topo = build_reeving(ReevingGeometry())
    out = {"machine": machine(), "pinned_core": core,
           "model": "4x20 Thialf, 102 sheaves + block, 3000 t",
           "default_time_step_s": SolverSettings().time_step_s}
    # warm-up (numba compile / cache load)
    ours(topo, 0.002)

    duration = 120.0 if args.quick else 600.0
    reps = 2 if args.quick else 3
    out["real_time_thesis_friction"] = real_time_pair(topo, THESIS, duration, reps)
    out["real_time_coulomb_friction"] = real_time_pair(topo, COULOMB, duration, reps)

    # accuracy-matched comparison (Coulomb friction)
    s_ref, _, m_ref = ours(topo, 0.002 / 16)
    static = m_ref.suspended_mass_kg * G / 80 * 2
    rows_ours = []
    h_prod = SolverSettings().time_step_s
    hs = sorted({0.008, 0.004, 0.002, h_prod} if not args.quick else {0.004, 0.002, h_prod},
                reverse=True)
    for h in hs:
        s, cpu, _ = ours(topo, h)
        best = min(cpu, min(ours(topo, h)[1] for _ in range(2)))
        rows_ours.append({"h_s": h, "cpu_s": best, "error_pct": err_pct(s, s_ref, static)})
    v_eps = 1e-3
    s_ivp_ref, cpu_ref, _ = regularised(topo, 1e-8 if not args.quick else 1e-7, v_eps)
    rows_ivp = []
    for rtol in ((1e-3, 3e-4, 1e-4, 3e-5, 1e-5, 1e-6) if not args.quick
                 else (1e-3, 3e-4, 1e-4)):
        s, cpu, nfev = regularised(topo, rtol, v_eps)
        rows_ivp.append({"rtol": rtol, "cpu_s": cpu, "nfev": int(nfev),
                         "error_pct": err_pct(s, s_ivp_ref, static)})
    model_diff = err_pct(s_ivp_ref, s_ref, static)
    # speed-up at matched accuracy: for each of our rows, (a) the cheapest solve_ivp row that is
    # at least as accurate, (b) the solve_ivp cost interpolated (log-log) to exactly our error
    matched = []
    errs = np.array([q["error_pct"] for q in rows_ivp])
    cpus = np.array([q["cpu_s"] for q in rows_ivp])
    order = np.argsort(errs)
    for r in rows_ours:
        ok = [q for q in rows_ivp if q["error_pct"] <= r["error_pct"]]
        q = min(ok, key=lambda q: q["cpu_s"]) if ok else min(rows_ivp,
                                                             key=lambda q: q["error_pct"])
        if errs.min() <= r["error_pct"] <= errs.max():
            cpu_i = float(np.exp(np.interp(np.log(r["error_pct"]), np.log(errs[order]),
                                           np.log(cpus[order]))))
        else:
            cpu_i = float("nan")
        matched.append({"ours_h_s": r["h_s"], "ours_error_pct": r["error_pct"],
                        "ivp_rtol": q["rtol"], "ivp_error_pct": q["error_pct"],
                        "ivp_as_accurate": bool(ok), "speedup": q["cpu_s"] / r["cpu_s"],
                        "speedup_interpolated": cpu_i / r["cpu_s"]})
    out["accuracy_scenario"] = {
        "description": "hoist 1.0 m per winch at 0.1 m/s (1 s ramps) from t = 0.5 s, 12 s, "
                       "Coulomb friction mu 0.261; error = max |S - S_ref| over 10 Hz outputs, "
                       "% of the static measuring-sheave reading",
        "ours_reference_h_s": 0.002 / 16, "ivp_reference_rtol": 1e-8 if not args.quick else 1e-7,
        "ivp_reference_cpu_s": cpu_ref, "ivp_v_eps_m_per_s": v_eps, "ours": rows_ours,
        "solve_ivp_radau": rows_ivp, "matched": matched,
        "model_difference_pct": model_diff}

    # thesis friction: cost only (no converging accuracy measure, see the module docstring)
    _, c_ours, _ = ours(topo, 0.002, friction=THESIS)
    c_ours = min(c_ours, ours(topo, 0.002, friction=THESIS)[1])
    _, c_ivp, _ = regularised(topo, 1e-3, v_eps, friction=THESIS)
    out["thesis_friction_cost_only"] = {"ours_h_s": 0.002, "ours_cpu_s": c_ours,
                                        "ivp_rtol": 1e-3, "ivp_cpu_s": c_ivp,
                                        "ratio": c_ivp / c_ours}

    prod = next(mt for mt in matched if mt["ours_h_s"] == h_prod)
    out["production"] = {
        "time_step_s": h_prod,
        "real_time_factor_thesis_friction": out["real_time_thesis_friction"]["real_time_factor"],
        "us_per_step_thesis_friction": out["real_time_thesis_friction"]["us_per_step"],
        "speedup_vs_radau_matched": prod["speedup"],
        "speedup_vs_radau_interpolated": prod["speedup_interpolated"],
        "targets": {"real_time_factor_min": 3000.0, "speedup_vs_solve_ivp_min": 100.0},
    }
    rt = out["real_time_thesis_friction"]
    rc = out["real_time_coulomb_friction"]
    print(f"machine: {out['machine']['cpu_model']}, {out['machine']['cpu_count']} cpus, "
          f"{out['machine']['platform']}")
    out["load_average_1min_after"] = os.getloadavg()[0]
    print(f"pinned to core {core}, load average {out['machine']['load_average_1min']:.2f} "
          f"before, {out['load_average_1min_after']:.2f} after")
    print(f"real-time factor (h = 2 ms, {duration:.0f} s of operations, 3000 t): "
          f"thesis friction {rt['real_time_factor']:.0f}x ({rt['us_per_step']:.2f} us/step, "
          f"{rt['iterations_per_step']:.2f} active-set solves/step, "
          f"{100 * rt['held_step_fraction']:.0f} % of the steps held), "
          f"Coulomb {rc['real_time_factor']:.0f}x")
    print(f"  every sub-step in full, same run: thesis friction "
          f"{rt['full_substeps']['real_time_factor']:.0f}x, Coulomb "
          f"{rc['full_substeps']['real_time_factor']:.0f}x (held path "
          f"{rt['speedup_vs_full_substeps']:.2f}x / {rc['speedup_vs_full_substeps']:.2f}x, "
          f"same results)")
    print("accuracy-matched vs solve_ivp Radau (Coulomb friction, 12 s):")
    print(f"  {'ours h [ms]':>12} {'err [%]':>9} {'cpu [s]':>9} | {'ivp rtol':>9} "
          f"{'err [%]':>9} {'cpu [s]':>9} | speed-up (interpolated to equal error)")
    for r, mt in zip(rows_ours, matched):
        q = next(q for q in rows_ivp if q["rtol"] == mt["ivp_rtol"])
        flag = "" if mt["ivp_as_accurate"] else " (ivp less accurate)"
        print(f"  {r['h_s'] * 1e3:12.1f} {r['error_pct']:9.2e} {r['cpu_s']:9.4f} | "
              f"{q['rtol']:9.0e} {q['error_pct']:9.2e} {q['cpu_s']:9.3f} | "
              f"{mt['speedup']:8.0f}x ({mt['speedup_interpolated']:.0f}x){flag}")
    print("  solve_ivp rows: " + ", ".join(f"rtol {q['rtol']:.0e}: err {q['error_pct']:.2e} %, "
                                          f"{q['cpu_s']:.2f} s" for q in rows_ivp))
    print(f"  model difference (regularised v_eps {v_eps} m/s vs set-valued): "
          f"{model_diff:.3f} % of the static reading")
    tf = out["thesis_friction_cost_only"]
    print(f"thesis friction, cost only (12 s scenario): ours h = 2 ms {tf['ours_cpu_s']:.4f} s, "
          f"solve_ivp rtol 1e-3 {tf['ivp_cpu_s']:.2f} s: {tf['ratio']:.0f}x")
    res = Path(__file__).resolve().parent / "results"
    res.mkdir(exist_ok=True)
    (res / "reeving.json").write_text(json.dumps(out, indent=2))
    pr = out["production"]
    print(f"production h = {pr['time_step_s'] * 1e3:g} ms: "
          f"{pr['real_time_factor_thesis_friction']:.0f}x real time (target >= 3000x), "
          f"{pr['speedup_vs_radau_matched']:.0f}x vs Radau at matched accuracy "
          f"({pr['speedup_vs_radau_interpolated']:.0f}x interpolated; target >= 100x)")
    print(f"wrote {res / 'reeving.json'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
