"""Thesis 6.1-6.2 with our coupled model: sheave friction and the measured load fluctuation.

For Hs 1/2/3 m x Tp 8/12/18 s (JONSWAP gamma 1, heading 150 deg, the default dual lift of the
config, free hanging) the lift is simulated without and with the thesis friction
(mu_kin 0.261, mu_stat 0.524). Per crane (see :mod:`hoist_estimator.simulation.friction_study`):

1. the force RAO measured (pin-derived hook load) / applied (true hook load), band-averaged:
   claim: 1 within 2 % without friction, below 1 with it;
2. the relative error of eq. 6.2 of the measured fluctuation against the applied 4 sigma:
   claim: it falls monotonically with 4 sigma towards 0;
3. sensitivity (thesis 6.2, at its condition Hs 2 m / Tp 12 s): mu_kin and mu_stat each
   scaled by 0.6 ... 1.4 with the other kept (mu_kin <= mu_stat throughout): claim: the kinetic
   friction factor moves the error more than the static one (slope of the error over the
   factor's scale). For context also +-20 % at Hs 1 m / Tp 8 s and Hs 3 m / Tp 18 s.

Writes under ``benchmarks/results/``: ``friction_rao.png``, ``friction_error_vs_4sigma.png``,
``friction_sensitivity.png``, ``friction_raos.md`` (tables and the checks) and
``friction_raos.json``.

Run: ``.venv/bin/python benchmarks/study_friction_raos.py [--quick]`` (quick: 300 s records).
"""
from __future__ import annotations

import argparse
import json
import math
import platform
import sys
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import matplotlib  # noqa: E402

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from hoist_estimator.io.config import load_config  # noqa: E402
from hoist_estimator.models import friction_parameters  # noqa: E402
from hoist_estimator.simulation.friction_study import relative_errors, run_case  # noqa: E402
from hoist_estimator.simulation.scenarios import SeaState  # noqa: E402

RESULTS = Path(__file__).resolve().parent / "results"
HS = (1.0, 2.0, 3.0)
TP = (8.0, 12.0, 18.0)
SENSITIVITY_SEAS = ((1.0, 8.0), (2.0, 12.0), (3.0, 18.0))
THESIS_SEA = (2.0, 12.0)            # thesis 6.2: the sensitivity's constant condition
SCALES = (0.6, 0.8, 1.2, 1.4)       # factor scales at THESIS_SEA (+-20 % elsewhere)
HEADING_DEG = 150.0
T_PER_N = 1.0 / 9810.0


def _sea(hs: float, tp: float) -> SeaState:
    return SeaState(hs, tp, 1.0, math.radians(HEADING_DEG))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="300 s records instead of 1200 s")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--out", default=str(RESULTS))
    args = ap.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    duration = 300.0 if args.quick else 1200.0
    sens_duration = 300.0 if args.quick else 600.0
    cfg = load_config()
    fr = friction_parameters(cfg)
    t0 = time.time()

    # --- 3 x 3 sea states ---------------------------------------------------------------------
    rows = []
    cases = {}
    for hs in HS:
        for tp in TP:
            off = run_case(cfg, _sea(hs, tp), friction=None, duration_s=duration,
                           seed=args.seed)
            on = run_case(cfg, _sea(hs, tp), friction=fr, duration_s=duration, seed=args.seed)
            cases[(hs, tp)] = (off, on)
            err = relative_errors(off, on)
            for a, b, e in zip(off.cranes, on.cranes, err):
                rows.append({"hs_m": hs, "tp_s": tp, "crane": a.crane,
                             "applied_4sigma_t": a.applied_4sigma_N * T_PER_N,
                             "measured_4sigma_no_friction_t": a.measured_4sigma_N * T_PER_N,
                             "measured_4sigma_friction_t": b.measured_4sigma_N * T_PER_N,
                             "rao_no_friction": a.rao, "rao_friction": b.rao,
                             "relative_error_percent": e})
            print(f"  Hs {hs:g} m Tp {tp:g} s done ({time.time() - t0:.0f} s)", file=sys.stderr)

    # --- sensitivity --------------------------------------------------------------------------
    sens = []
    for hs, tp in SENSITIVITY_SEAS:
        off = run_case(cfg, _sea(hs, tp), friction=None, duration_s=sens_duration,
                       seed=args.seed)
        scales = SCALES if (hs, tp) == THESIS_SEA else (0.8, 1.2)
        entry = {"hs_m": hs, "tp_s": tp, "scales": list(scales), "errors_percent": {}}
        variants = {"base": fr}
        for f in scales:
            variants[f"mu_kin x{f:g}"] = replace(fr, mu_kin=fr.mu_kin * f)
            variants[f"mu_stat x{f:g}"] = replace(fr, mu_stat=fr.mu_stat * f)
        for label, law in variants.items():
            on = run_case(cfg, _sea(hs, tp), friction=law, duration_s=sens_duration,
                          seed=args.seed)
            entry["errors_percent"][label] = relative_errors(off, on)
        e = {k: np.array(v) for k, v in entry["errors_percent"].items()}
        x = np.array([1.0, *scales])
        for kind in ("mu_kin", "mu_stat"):
            y = np.array([e["base"], *(e[f"{kind} x{f:g}"] for f in scales)])  # (n, cranes)
            # least-squares slope of the error over the factor's scale [pp per 100 %]
            entry[f"{kind}_slope_pp"] = np.polyfit(x, y, 1)[0].tolist()
        sens.append(entry)
        print(f"  sensitivity Hs {hs:g} Tp {tp:g} done ({time.time() - t0:.0f} s)",
              file=sys.stderr)

    # --- checks -------------------------------------------------------------------------------
    checks = {}
    r0 = np.array([r["rao_no_friction"] for r in rows])
    r1 = np.array([r["rao_friction"] for r in rows])
    checks["rao_no_friction_within_2_percent"] = bool(np.all(np.abs(r0 - 1) < 0.02))
    checks["rao_friction_below_1"] = bool(np.all(r1 < 1.0))
    per_tp = []
    for crane in ("ps", "sb"):
        for tp in TP:
            sel = [r for r in rows if r["crane"] == crane and r["tp_s"] == tp]
            sel.sort(key=lambda r: r["applied_4sigma_t"])
            err = [r["relative_error_percent"] for r in sel]
            per_tp.append(all(b < a for a, b in zip(err, err[1:])))
    checks["error_falls_with_4sigma_at_each_tp"] = bool(all(per_tp))
    inversions = 0
    pairs = 0
    for crane in ("ps", "sb"):
        sel = sorted((r for r in rows if r["crane"] == crane), key=lambda r: r["applied_4sigma_t"])
        err = [r["relative_error_percent"] for r in sel]
        pairs += len(err) - 1
        inversions += sum(b >= a for a, b in zip(err, err[1:]))
    checks["error_falls_with_4sigma_all_9_sea_states"] = inversions == 0
    checks["error_rank_inversions_over_all_9"] = f"{inversions} of {pairs} neighbour pairs"
    from scipy.stats import spearmanr
    for crane in ("ps", "sb"):
        sel = [r for r in rows if r["crane"] == crane]
        rho = spearmanr([r["applied_4sigma_t"] for r in sel],
                        [r["relative_error_percent"] for r in sel]).statistic
        checks[f"error_vs_4sigma_spearman_{crane}"] = round(float(rho), 3)
    for s in sens:
        kin = np.abs(s["mu_kin_slope_pp"])
        sta = np.abs(s["mu_stat_slope_pp"])
        key = f"kinetic_moves_error_more_Hs{s['hs_m']:g}_Tp{s['tp_s']:g}"
        checks[key] = (f"{bool(kin.mean() > sta.mean())} (|slope| mu_kin "
                       f"{', '.join(f'{v:.1f}' for v in kin)} vs mu_stat "
                       f"{', '.join(f'{v:.1f}' for v in sta)} pp per 100 % (ps, sb))")
    thesis = next(s for s in sens if (s["hs_m"], s["tp_s"]) == THESIS_SEA)
    checks["kinetic_moves_error_more_at_thesis_condition"] = bool(
        np.abs(thesis["mu_kin_slope_pp"]).mean() > np.abs(thesis["mu_stat_slope_pp"]).mean())

    # --- figures ------------------------------------------------------------------------------
    fig, axes = plt.subplots(3, 3, figsize=(11, 9), sharex=True, sharey=True)
    for i, hs in enumerate(HS):
        for j, tp in enumerate(TP):
            ax = axes[i, j]
            off, on = cases[(hs, tp)]
            for k, (a, b) in enumerate(zip(off.cranes, on.cranes)):
                period = 2 * math.pi / np.maximum(a.omega_rad_s, 1e-9)
                good = (a.coherence > 0.5) & (period > 4) & (period < 30)
                color = f"C{k}"
                ax.plot(period[good], a.rao_abs[good], "--", color=color,
                        label=f"{a.crane} no friction")
                good = (b.coherence > 0.3) & (period > 4) & (period < 30)
                ax.plot(period[good], b.rao_abs[good], "-", color=color,
                        label=f"{b.crane} friction")
            ax.set_title(f"Hs {hs:g} m, Tp {tp:g} s", fontsize=9)
            ax.set_ylim(0, 1.2)
            ax.grid(alpha=0.3)
            if i == 2:
                ax.set_xlabel("period [s]")
            if j == 0:
                ax.set_ylabel("|measured / applied|")
    axes[0, 0].legend(fontsize=7)
    fig.suptitle("Force RAO pin-derived / true hook load (thesis 6.1), JONSWAP gamma 1")
    fig.tight_layout()
    fig.savefig(out / "friction_rao.png", dpi=110)
    plt.close(fig)

    fig, ax = plt.subplots(figsize=(7, 5))
    for k, crane in enumerate(("ps", "sb")):
        for m, tp in zip("osD", TP):
            sel = sorted((r for r in rows if r["crane"] == crane and r["tp_s"] == tp),
                         key=lambda r: r["applied_4sigma_t"])
            ax.plot([r["applied_4sigma_t"] for r in sel],
                    [r["relative_error_percent"] for r in sel], f"{m}-", color=f"C{k}",
                    label=f"{crane}, Tp {tp:g} s")
    ax.set_xlabel("4 sigma of the applied (true) hook load [t]")
    ax.set_ylabel("relative error eq. 6.2 [%]")
    ax.set_ylim(0, 100)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title("Friction hides the load fluctuation less as it grows (thesis 6.2)")
    fig.tight_layout()
    fig.savefig(out / "friction_error_vs_4sigma.png", dpi=110)
    plt.close(fig)

    fig, axes = plt.subplots(1, len(sens), figsize=(12, 4), sharey=True)
    for ax, s in zip(axes, sens):
        x = np.array([1.0, *s["scales"]])
        order = np.argsort(x)
        for kind, style in (("mu_kin", "o-"), ("mu_stat", "s--")):
            y = np.array([s["errors_percent"]["base"],
                          *(s["errors_percent"][f"{kind} x{f:g}"] for f in s["scales"])])
            for k, crane in enumerate(("ps", "sb")):
                ax.plot(x[order], y[order, k], style, color=f"C{k}",
                        label=f"{kind}, {crane}")
        ax.set_title(f"Hs {s['hs_m']:g} m, Tp {s['tp_s']:g} s", fontsize=9)
        ax.set_xlabel("friction factor / tuned value [-]")
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("relative error eq. 6.2 [%]")
    axes[0].legend(fontsize=7)
    fig.suptitle("Sensitivity to the friction factors (thesis 6.2: Hs 2 m, Tp 12 s)")
    fig.tight_layout()
    fig.savefig(out / "friction_sensitivity.png", dpi=110)
    plt.close(fig)

    # --- table --------------------------------------------------------------------------------
    lines = ["# Sheave friction and the measured load fluctuation (thesis 6.1-6.2)", "",
             f"Coupled dual lift of `config/thialf_dual_4x20.yaml` (6150 t, two 4x20 reevings), "
             f"free hanging, JONSWAP gamma 1, heading {HEADING_DEG:g} deg, records of "
             f"{duration:g} s (first 60 s dropped), seed {args.seed}; friction mu_kin "
             f"{fr.mu_kin:g}, mu_stat {fr.mu_stat:g}. Applied = true hook load; measured = "
             "hook load from the pins (falls x wire forces - block weight and inertia). "
             f"Python {platform.python_version()}, {time.time() - t0:.0f} s wall.", "",
             "| Hs [m] | Tp [s] | crane | 4 sigma applied [t] | RAO no friction | "
             "RAO friction | 4 sigma measured, friction [t] | error eq. 6.2 [%] |",
             "|---|---|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r['hs_m']:g} | {r['tp_s']:g} | {r['crane']} | "
                     f"{r['applied_4sigma_t']:.1f} | {r['rao_no_friction']:.4f} | "
                     f"{r['rao_friction']:.3f} | {r['measured_4sigma_friction_t']:.1f} | "
                     f"{r['relative_error_percent']:.1f} |")
    lines += ["", f"Sensitivity ({sens_duration:g} s records): relative error [%] per crane "
              "(ps, sb) for each friction factor scaled, the other kept", "",
              "| sea state | factor | " + " | ".join(f"x{f:g}" for f in (0.6, 0.8, 1.0, 1.2, 1.4))
              + " | slope [pp per 100 %] |", "|---|---|---|---|---|---|---|---|"]
    for s in sens:
        e = s["errors_percent"]
        for kind in ("mu_kin", "mu_stat"):
            cells = []
            for f in (0.6, 0.8, 1.0, 1.2, 1.4):
                v = e["base"] if f == 1.0 else e.get(f"{kind} x{f:g}")
                cells.append("-" if v is None else ", ".join(f"{x:.1f}" for x in v))
            slope = ", ".join(f"{x:.1f}" for x in s[f"{kind}_slope_pp"])
            lines.append(f"| Hs {s['hs_m']:g} m, Tp {s['tp_s']:g} s | {kind} | "
                         + " | ".join(cells) + f" | {slope} |")
    lines += ["", "Checks:", ""]
    for k, v in checks.items():
        lines.append(f"- {k}: {v}")
    lines += ["", "Figures: `friction_rao.png`, `friction_error_vs_4sigma.png`, "
              "`friction_sensitivity.png`."]
    (out / "friction_raos.md").write_text("\n".join(lines) + "\n")
    (out / "friction_raos.json").write_text(json.dumps(
        {"duration_s": duration, "sensitivity_duration_s": sens_duration, "seed": args.seed,
         "heading_deg": HEADING_DEG, "mu_kin": fr.mu_kin, "mu_stat": fr.mu_stat,
         "sea_states": rows, "sensitivity": sens, "checks": checks}, indent=2) + "\n")
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    sys.exit(main())
