"""``hoist-estimator reeving``: a hoist or lower on the sheave-friction reeving model."""
from __future__ import annotations

import argparse
import json
import math
import sys

import numpy as np

from hoist_estimator.errors import InputError

#: Longest run of the model [s] (at the default 2 ms step: 1.8 million steps).
MAX_MODEL_TIME_S = 3600.0

NAME = "reeving"
HELP = "hoist or lower a static load on the reeving model; fall forces and the pin step"
DESCRIPTION = """\
Hang a load on one crane's reeving (every sheave with stick-slip friction, thesis ch. 4),
let the winches pay in (hoist) or out (lower) by --payout metres each at --speed, hold for
--hold seconds, and report the fall forces, the wire force at each measuring sheave and its
step against the static value before the operation (thesis 4.6-4.7, Fig. 4.22-4.25).

examples:
  hoist-estimator reeving --load-t 3000 --operation hoist --payout 1.0 --json
  hoist-estimator reeving --load-t 3000 --operation lower --payout 1.0 --mu-kin 0.261 --mu-stat 0.524
  hoist-estimator reeving --load-t 3000 --operation hoist --payout 1.0 --reeving balder
  hoist-estimator reeving --load-t 5000 --operation hoist --payout 1.0 --reeving 4x14 --plot hoist.png

JSON keys: fall_forces_N (per part, in reeving order from the measuring sheave towards the
winch; parts named in "parts"), fall_force_mean_N, fall_force_sum_N, measuring_force_N
(per sensor, after the operation and the hold), measuring_force_before_N, step_percent
(per sensor, 100 (after - before) / before), block_displacement_m (caused by the
operation, up +), static_block_deflection_m (block sag under the suspended weight, down +),
k_eq_N_per_m (equivalent stiffness of the reeving from the series/parallel rules),
suspended_weight_N, stuck_sheaves, n_sheaves.
"""


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--load-t", type=float, required=True, metavar="T",
                   help="load hanging on the block [t] (the block's own mass comes from config)")
    p.add_argument("--operation", choices=("none", "hoist", "lower"), default="none",
                   help="winch operation (default: none, static only)")
    p.add_argument("--payout", type=float, default=1.0, metavar="M",
                   help="wire paid in (hoist) or out (lower) by EACH winch [m] (default 1.0)")
    p.add_argument("--speed", type=float, default=0.1, metavar="V",
                   help="winch speed [m/s] (default 0.1: 1 m in 10 s as thesis 4.6, with 1 s "
                        "cosine speed ramps at start and stop)")
    p.add_argument("--hold", type=float, default=60.0, metavar="S",
                   help="rest after the operation before reading [s] (default 60)")
    p.add_argument("--mu-kin", type=float, default=None, metavar="X",
                   help="kinetic friction factor (default: config effects.sheave_friction)")
    p.add_argument("--mu-stat", type=float, default=None, metavar="Y",
                   help="static friction factor (default: config)")
    p.add_argument("--no-friction", action="store_true", help="frictionless sheaves")
    p.add_argument("--reeving", default=None, metavar="NAME",
                   help="thialf (pins at the dead end), balder (pins at the winches), 4xN "
                        "(Thialf with 4 x N falls, e.g. 4x16) or balder-2xN; default: config")
    p.add_argument("--hoist-length", type=float, default=None, metavar="M",
                   help="boom tip to block [m] (default: config)")
    p.add_argument("--config", default=None, metavar="YAML",
                   help="configuration file (default: config/thialf_dual_4x20.yaml)")
    p.add_argument("--crane", default=None, help="crane of the config (default: the first)")
    p.add_argument("--time-step", type=float, default=0.002, metavar="S",
                   help="model time step [s] (default 0.002)")
    p.add_argument("--plot", default=None, metavar="PNG",
                   help="write a figure of the run (a PNG file)")
    p.add_argument("--overwrite", action="store_true",
                   help="replace an existing --plot (only if it is a PNG)")
    p.add_argument("--json", action="store_true", help="print the results as JSON")


def run(args: argparse.Namespace) -> int:
    from hoist_estimator.io.config import MAX_FALLS, MAX_LENGTH_M, MAX_MASS_T, load_config
    from hoist_estimator.io.outputs import check_file_output
    from hoist_estimator.models import (crane_config, friction_parameters,
                                        parse_reeving_name, reeving_geometry, reeving_model)
    from hoist_estimator.physics.sheave_chain import SolverSettings, payout_ramp_m
    from hoist_estimator.physics.statics import equivalent_stiffness_N_per_m

    for name, value, lo, hi in (("--load-t", args.load_t, 0.0, MAX_MASS_T),
                                ("--payout", args.payout, 0.0, MAX_LENGTH_M),
                                ("--hold", args.hold, 0.0, MAX_MODEL_TIME_S)):
        if not (math.isfinite(value) and lo <= value <= hi):
            raise InputError(f"{name} must be a finite number in [{lo:g}, {hi:g}], got {value}")
    if not (math.isfinite(args.speed) and 0 < args.speed <= 5.0):
        raise InputError(f"--speed must lie in (0, 5] m/s, got {args.speed}")
    if not (math.isfinite(args.time_step) and 1e-5 <= args.time_step <= 0.05):
        raise InputError(f"--time-step must lie in [1e-05, 0.05] s, got {args.time_step}")
    if args.hoist_length is not None and not (
            math.isfinite(args.hoist_length) and 0 < args.hoist_length <= MAX_LENGTH_M):
        raise InputError(f"--hoist-length must lie in (0, {MAX_LENGTH_M:g}] m, "
                         f"got {args.hoist_length}")
    model_time_s = 1.0 + args.hold + (args.payout / args.speed if args.operation != "none"
                                      else 0.0)
    if model_time_s > MAX_MODEL_TIME_S:
        raise InputError(f"the run would last {model_time_s:.0f} s of model time (at most "
                         f"{MAX_MODEL_TIME_S:g} s): shorten --payout / --speed or --hold")
    if args.plot is not None:
        check_file_output(args.plot, overwrite=args.overwrite, inputs=[args.config])

    cfg = load_config(args.config)
    crane_name, crane = crane_config(cfg, args.crane)
    arrangement, falls = (parse_reeving_name(args.reeving, crane.reeving.falls)
                          if args.reeving else (crane.reeving.arrangement, crane.reeving.falls))
    if falls > MAX_FALLS:
        raise InputError(f"--reeving {args.reeving}: at most {MAX_FALLS} falls, got {falls}")
    try:
        geom = reeving_geometry(crane, arrangement=arrangement, falls=falls,
                                hoist_length_m=args.hoist_length)
        friction = friction_parameters(cfg, mu_kin=args.mu_kin, mu_stat=args.mu_stat)
        model, topo = reeving_model(cfg, crane_name, geometry=geom, friction=friction,
                                    sheave_friction=not args.no_friction,
                                    solver=SolverSettings(time_step_s=args.time_step))
    except ValueError as err:
        raise InputError(str(err)) from err

    load_kg = args.load_t * 1000.0
    try:
        model.settle_static(load_kg)
    except RuntimeError as err:  # the static Newton iteration found no equilibrium
        raise InputError(f"no static equilibrium of {args.load_t:g} t on this reeving "
                         f"({err})") from None
    weight = model.suspended_mass_kg * cfg.gravity_m_per_s2
    k_eq = equivalent_stiffness_N_per_m(topo, cfg.wire.ea_N)
    z0 = model.block_z_m
    before = model.measuring_wire_force_N()

    sign = {"none": 0.0, "hoist": -1.0, "lower": 1.0}[args.operation]
    ramp_s = min(1.0, args.payout / args.speed) if sign else 0.0
    t_op = args.payout / args.speed + ramp_s if sign else 0.0
    dt_out = 0.05
    t = np.arange(0.0, 1.0 + t_op + args.hold + 1e-9, dt_out)
    if t.size < 2:
        t = np.array([0.0, dt_out])
    one = (payout_ramp_m(t, 1.0, sign * args.payout, args.speed, ramp_s) if sign
           else np.zeros_like(t))
    payout = one[:, None] * np.ones((1, topo.n_winches))
    show = sys.stderr.isatty() and not args.json
    if show:
        print(f"simulating {t[-1]:.0f} s of {topo.n_sheaves} sheaves ...", file=sys.stderr)
    result = model.run(t, payout)

    seg = model.segment_tensions_N()
    per_part = [[float(seg[j]) for j in row] for row in topo.fall_segments]
    all_falls = np.array(per_part).ravel()
    after = model.measuring_wire_force_N()
    out = {
        "crane": crane_name,
        "reeving": f"{topo.arrangement} {topo.falls} falls",
        "operation": args.operation,
        "payout_per_winch_m": sign * args.payout,
        "hold_s": args.hold,
        "mu_kin": friction.mu_kin if not args.no_friction else 0.0,
        "mu_stat": friction.mu_stat if not args.no_friction else 0.0,
        "parts": list(topo.winch_names),
        "fall_forces_N": per_part,
        "fall_force_mean_N": float(all_falls.mean()),
        "fall_force_sum_N": float(all_falls.sum()),
        "suspended_weight_N": float(weight),
        "measuring_force_before_N": [float(x) for x in before],
        "measuring_force_N": [float(x) for x in after],
        "step_percent": [float(100.0 * (a - b) / b) for a, b in zip(after, before)],
        "block_displacement_m": float(model.block_z_m - z0),
        "static_block_deflection_m": float(-z0),
        "k_eq_N_per_m": float(k_eq),
        "stuck_sheaves": int(np.sum(model.stuck())),
        "n_sheaves": int(topo.n_sheaves),
    }
    if args.plot:
        _plot(args.plot, result, out, topo)
    if args.json:
        json.dump(out, sys.stdout, indent=2)
        print()
    else:
        _print_table(out)
    return 0


def _print_table(out: dict) -> None:
    print(f"{out['reeving']}, crane {out['crane']}: {out['operation']} "
          f"{abs(out['payout_per_winch_m']):.2f} m per winch, hold {out['hold_s']:.0f} s, "
          f"mu_kin {out['mu_kin']:.3f}, mu_stat {out['mu_stat']:.3f}")
    print(f"  suspended weight       {out['suspended_weight_N'] / 1e3:12.1f} kN")
    print(f"  sum of fall forces     {out['fall_force_sum_N'] / 1e3:12.1f} kN")
    print(f"  mean fall force        {out['fall_force_mean_N'] / 1e3:12.2f} kN")
    for i, (b, a, s) in enumerate(zip(out["measuring_force_before_N"], out["measuring_force_N"],
                                      out["step_percent"]), start=1):
        print(f"  measuring sheave {i}: {b / 1e3:9.2f} kN -> {a / 1e3:9.2f} kN  step {s:+6.2f} %")
    print(f"  block displacement     {out['block_displacement_m']:+12.4f} m")
    print(f"  static deflection      {out['static_block_deflection_m']:12.4f} m "
          f"(k_eq {out['k_eq_N_per_m'] / 1e6:.1f} MN/m)")
    for name, row in zip(out["parts"], out["fall_forces_N"]):
        print(f"  falls {name} (measuring sheave -> winch) [kN]: "
              + " ".join(f"{x / 1e3:.1f}" for x in row))


def _plot(path: str, result, out: dict, topo) -> None:
    from hoist_estimator.io.figures import pyplot, save_figure

    plt = pyplot()

    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(12, 4.5))
    for i in range(result.measuring_wire_force_N.shape[1]):
        ax1.plot(result.t_s, result.measuring_wire_force_N[:, i] / 1e3, label=f"sensor {i + 1}")
    ax1.axhline(out["fall_force_mean_N"] / 1e3, color="k", ls="--", lw=0.8,
                label="mean fall force")
    ax1.set_xlabel("time [s]")
    ax1.set_ylabel("wire force at measuring sheave [kN]")
    ax1.set_title(f"{out['operation']} {abs(out['payout_per_winch_m']):.1f} m per winch")
    ax1.legend()
    ax1.grid(alpha=0.3)
    for name, row in zip(out["parts"], out["fall_forces_N"]):
        ax2.plot(np.arange(1, len(row) + 1), np.array(row) / 1e3, "o-", ms=3, label=name)
    ax2.set_xlabel("fall (1 = next to the measuring sheave)")
    ax2.set_ylabel("fall force after the hold [kN]")
    ax2.set_title(out["reeving"])
    ax2.legend()
    ax2.grid(alpha=0.3)
    fig.tight_layout()
    save_figure(fig, path, dpi=110)
