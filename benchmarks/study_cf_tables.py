"""Study: can symmetric sheave friction and the lifts' sequences of operations give the
thesis's asymmetric correction factors (Tables 3.2/3.3)?

The tables average, per project, sensor and direction, eq. 3.3 over the free-hanging phase:
each step against the level before the operation. Their means are asymmetric (lowering
0.90-0.92, hoisting 1.04-1.05; spread 0.81-0.96 and 1.02-1.09), while the model's friction is
symmetric: a hoist from neutral gives 1.05, a lower that reverses a hoist 0.91, a hoist
that reverses a lower 1.10, a repeat of the same direction 1.00.

Explanation (a), history: a lift starts its free-hanging phase after the lift-off's long
hoist; if lowers mostly reverse a hoist while hoists often repeat one, the means come out
asymmetric with symmetric friction. This study simulates free-hanging phases with the reeving
model (thesis friction times k, calm water, 10 Hz pins with their noise): the lift-off hoist
from neutral (4 m per winch), then 12 operations of 0.3-2 m per winch, each a hoist with
probability p_hoist, applies eq. 3.3 the way the thesis did (``calibrate``'s step
measurement, per sensor and direction, the lift-off not counted: it is not in the
free-hanging phase), and reports the mean C_f per direction over 10 lifts per (k, p_hoist).

    .venv/bin/python benchmarks/study_cf_tables.py

Writes ``benchmarks/results/cf_tables.json`` and ``.md``, and ``cf_tables.png``: per
project and direction the tables' C_f beside the simulated lifts' (like thesis Figs.
3.6-3.9), at the friction and p_hoist that reproduce the means.
"""
from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np

from hoist_estimator.estimation.calibration import correction_factors, find_operations, measure_steps
from hoist_estimator.io.config import load_config
from hoist_estimator.models import friction_parameters
from hoist_estimator.physics.loadpin import wire_force_from_pin
from hoist_estimator.simulation.crane_ops import CraneOpsScenario, simulate_crane_ops
from hoist_estimator.simulation.schedule import WinchOperation

RESULTS = Path(__file__).resolve().parent / "results"
#: Tables 3.2/3.3: per project the mean C_f of both sensors, (lowering, hoisting); 4x20 only.
TABLES = {
    "PS": [(0.905, 1.06), (0.96, 1.05), (0.91, 1.025), (0.91, 1.05), (0.915, 1.045),
           (0.865, 1.035), (0.90, 1.03), (0.905, 1.035), (0.83, 1.025)],
    "SB": [(0.90, 1.035), (0.92, 1.075), (0.94, 1.065), (0.93, 1.055), (0.92, 1.05),
           (0.925, 1.065), (0.92, 1.045), (0.895, 1.025), (0.91, 1.035)],
}


def lift(cfg, k: float, p_hoist: float, seed: int) -> tuple[float, float]:
    rng = np.random.default_rng(seed)
    f = cfg.effects.sheave_friction
    ops = [WinchOperation(20.0, -4.0, 0.1)]
    t = ops[0].t_end_s + 60.0
    for _ in range(12):
        pay = float(rng.uniform(0.3, 2.0)) * (-1.0 if rng.random() < p_hoist else 1.0)
        ops.append(WinchOperation(t, pay, 0.1))
        t += abs(pay) / 0.1 + 60.0
    sc = CraneOpsScenario(t + 10.0, {"ps": ops}, {"ps": 3000e3}, seed=seed,
                          friction=friction_parameters(cfg, mu_kin=k * f.mu_kin,
                                                       mu_stat=k * f.mu_stat))
    rec = simulate_crane_ops(cfg, sc)
    st = rec.state("ps")
    found = find_operations(st.t_s, st.winch_speed_m_s)[1:]     # the lift-off not counted
    beta = cfg.cranes["ps"].pins.beta_rad
    steps = []
    for p in rec.pins:
        steps += measure_steps(p.t_s, wire_force_from_pin(p.pin_force_N, beta), p.sensor_id,
                               found)
    by = {(cf.kind, cf.sensor_id): cf.value for cf in correction_factors(steps)}
    low = [v for (kind, _), v in by.items() if kind == "lower"]
    high = [v for (kind, _), v in by.items() if kind == "hoist"]
    # a lift that happened to draw no lower (or hoist) has no such factor
    return (float(np.mean(low)) if low else float("nan"),
            float(np.mean(high)) if high else float("nan"))


def figure(rows: list[dict], path: Path, cells=((1.0, 0.67), (1.5, 0.67))) -> None:
    """C_f per project and direction, tables (filled) against simulated lifts (open), one
    panel per crane; the model's single-step values from neutral as dotted lines."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2), sharey=True)
    for ax, crane in zip(axes, ("PS", "SB")):
        tab = np.array(TABLES[crane])
        x = np.arange(1, len(tab) + 1)
        ax.plot(x, tab[:, 0], "v", color="tab:blue", label="lowering, Tables 3.2/3.3")
        ax.plot(x, tab[:, 1], "^", color="tab:red", label="hoisting, Tables 3.2/3.3")
        x0 = len(tab) + 2
        for j, (k, p) in enumerate(cells):
            r = next(r for r in rows if r["k"] == k and r["p_hoist"] == p)
            v = np.array(r["lifts"])
            xs = x0 + j * (len(v) + 1) + np.arange(len(v))
            ax.plot(xs, v[:, 0], "v", mfc="none", color="tab:blue")
            ax.plot(xs, v[:, 1], "^", mfc="none", color="tab:red")
            ax.text(xs.mean(), 1.17, f"model\nfriction x{k:g}\np_hoist {p:.2f}",
                    ha="center", va="top", fontsize=8)
        ax.axhline(0.951, ls=":", color="tab:blue", lw=1)
        ax.axhline(1.051, ls=":", color="tab:red", lw=1)
        ax.axhline(1.0, color="0.7", lw=0.8)
        ax.set_title(f"{crane} crane, 4x20 reeving")
        ax.set_xlabel("project (thesis)  |  simulated lift (model)")
        ax.set_xticks(list(x))
        ax.set_ylim(0.78, 1.19)
    axes[0].set_ylabel("correction factor C_f (eq. 3.3)")
    h = [plt.Line2D([], [], ls="none", marker=m, color=c, mfc=f) for m, c, f in
         (("v", "tab:blue", "tab:blue"), ("^", "tab:red", "tab:red"),
          ("v", "tab:blue", "none"), ("^", "tab:red", "none"))]
    fig.legend(h, ["lowering, Tables 3.2/3.3 (mean of both sensors)", "hoisting, Tables 3.2/3.3",
                   "lowering, simulated lift", "hoisting, simulated lift"],
               loc="lower center", ncol=4, fontsize=8, frameon=False)
    fig.suptitle("Correction factors per project and direction: thesis tables against "
                 "simulated lifts (dotted: one step from neutral, 0.951 / 1.051)", fontsize=10)
    fig.tight_layout(rect=(0, 0.06, 1, 1))
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main() -> int:
    cfg = load_config()
    t0 = time.perf_counter()
    rows = []
    for k in (0.5, 1.0, 1.5, 2.0):
        for p in (0.5, 0.6, 0.67, 0.75):
            vals = np.array([lift(cfg, k, p, 100 * int(10 * k) + 10 * int(100 * p) + s)
                             for s in range(10)])
            rows.append({"k": k, "p_hoist": p, "lifts": vals.tolist(),
                         "lower_mean": float(np.nanmean(vals[:, 0])),
                         "lower_min": float(np.nanmin(vals[:, 0])),
                         "lower_max": float(np.nanmax(vals[:, 0])),
                         "hoist_mean": float(np.nanmean(vals[:, 1])),
                         "hoist_min": float(np.nanmin(vals[:, 1])),
                         "hoist_max": float(np.nanmax(vals[:, 1]))})
            r = rows[-1]
            print(f"k {k:.1f} p_hoist {p:.2f}: lowering {r['lower_mean']:.3f} "
                  f"({r['lower_min']:.3f}-{r['lower_max']:.3f}), hoisting {r['hoist_mean']:.3f} "
                  f"({r['hoist_min']:.3f}-{r['hoist_max']:.3f})", flush=True)
    tab = np.array(TABLES["PS"] + TABLES["SB"])
    md = ["| k | p_hoist | lowering mean (min-max of 10 lifts) | hoisting mean (min-max) |",
          "|---|---|---|---|"]
    md += [f"| {r['k']:.1f} | {r['p_hoist']:.2f} | {r['lower_mean']:.3f} ({r['lower_min']:.3f}-"
           f"{r['lower_max']:.3f}) | {r['hoist_mean']:.3f} ({r['hoist_min']:.3f}-"
           f"{r['hoist_max']:.3f}) |" for r in rows]
    md.append(f"\nTables 3.2/3.3 (4x20 projects, mean of both sensors): lowering "
              f"{tab[:, 0].mean():.3f} ({tab[:, 0].min():.3f}-{tab[:, 0].max():.3f}), hoisting "
              f"{tab[:, 1].mean():.3f} ({tab[:, 1].min():.3f}-{tab[:, 1].max():.3f}).")
    RESULTS.mkdir(exist_ok=True)
    (RESULTS / "cf_tables.json").write_text(json.dumps({"rows": rows, "tables": TABLES},
                                                       indent=1))
    figure(rows, RESULTS / "cf_tables.png")
    (RESULTS / "cf_tables.md").write_text(
        f"# Correction factors of simulated lifts against Tables 3.2/3.3 "
        f"({time.perf_counter() - t0:.0f} s)\n\n" + "\n".join(md) + "\n")
    print("\n".join(md))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
