"""``hoist-estimator calibrate``: correction factors and friction factors from a lift bag."""
from __future__ import annotations

import argparse
import json
import math
import sys

NAME = "calibrate"
HELP = "load-correction factors C_f and sheave friction factors from crane operations in a bag"
DESCRIPTION = """\
Find the crane operations in a bag (the sign of the winch speeds in /crane/<c>/state), measure
the step each load pin shows across each operation in the free-hanging phase, and report the
correction factors C_f = Load / (Load + dLoad) (thesis eq. 3.3) per crane, sensor and
direction, as in the thesis's Tables 3.2-3.3. Then replay the operations through the reeving
model and fit the sheave friction factors (mu_kin, with mu_stat / mu_kin kept at the
config's ratio) that reproduce the measured steps.

--waves fits mu_kin again with the waves the crane saw: the coupled lift (every crane of the
bag) run on the bag's measured vessel motion and winch payouts (the model `diagnose` runs),
each crane's misfit taken on a grid over 0.6-1.7 x its still-water fit. In waves the sheaves
that stick after an operation slip in part with the wave groups, as far as mu_stat / mu_kin
lets them. Measured on 36 cranes of 20 min lifts with mu_kin and mu_stat each 0.4-2.5 x the
config's: the median error of mu_kin 1.7-2.7 % in three draws (still water 4.3-5.3 %),
within 10 % in 31 of 36 (30); the 5 misses (11-39 %) are cranes at 0.40-0.57 x the config's
mu_kin with mu_stat / mu_kin 2.1-3.7 x the config's, which still water misses too
(18-43 %). With the config's own friction: -1 / -2 % (still water -7 / -8 %); on a 400 s bag
of 6 operations +1 / +0.4 %. About 12 model runs of the whole bag per crane (40 s for a
20 min bag of two cranes).

Only what a vessel records is used (never /truth topics). --params-out writes the fitted
friction as a learned-parameters file (YAML) that `replay --params` and the node's
params_file start from.

examples:
  hoist-estimator calibrate lift.mcap
  hoist-estimator calibrate lift_bag/ --crane ps --json
  hoist-estimator calibrate lift_bag/ --no-fit          # correction factors only (fast)
  hoist-estimator calibrate lift_bag/ --params-out crane.params.yaml
  hoist-estimator calibrate lift_bag/ --waves --params-out crane.params.yaml

JSON: {"bag", "friction_fit" ("still water", "waves" or null), "cranes": {<crane>:
{"operations": [{kind, t_start_s, t_end_s, payout_m}],
"correction_factors": [{sensor_id, direction, C_f, std, count, step_percent}],
"suspended_weight_t" (block + load, from the pins before the first operation), "hook_load_t",
"mu_kin", "mu_stat", "rms_step_misfit_percent"}}}
"""


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("bag", metavar="BAG", help="rosbag2 folder, .mcap or .db3 file")
    p.add_argument("--config", default=None, metavar="YAML",
                   help="configuration file (default: config/thialf_dual_4x20.yaml)")
    p.add_argument("--crane", action="append", default=None, metavar="NAME",
                   help="calibrate only this crane (repeatable; default: every crane in the bag)")
    p.add_argument("--no-fit", action="store_true",
                   help="skip the friction fit (correction factors only)")
    p.add_argument("--waves", action="store_true",
                   help="fit the friction again in the waves the crane saw (the coupled model "
                        "on the bag's vessel motion; slower, better where mu_stat / mu_kin is "
                        "not the config's)")
    p.add_argument("--params-out", default=None, metavar="YAML",
                   help="write the fitted friction as a learned-parameters file (for replay "
                        "--params and the node's params_file)")
    p.add_argument("--overwrite", action="store_true",
                   help="replace an existing --params-out (only a parameters file)")
    from hoist_estimator.cli._topics import add_topics_argument

    add_topics_argument(p)
    p.add_argument("--json", action="store_true", help="print the results as JSON")


def run(args: argparse.Namespace) -> int:
    from hoist_estimator.cli._checks import bag_cranes, check_pins
    from hoist_estimator.errors import InputError
    from hoist_estimator.estimation.friction_fit import calibrate_crane
    from hoist_estimator.io.config import load_config
    from hoist_estimator.io.recording_bag import read_recording

    from hoist_estimator.cli.replay import check_params_out

    if args.no_fit and args.waves:
        raise InputError("--waves is a friction fit: drop --no-fit")
    if args.params_out is not None:
        if args.no_fit:
            raise InputError("--params-out needs the friction fit: drop --no-fit")
        check_params_out(args.params_out, args.overwrite, [args.bag, args.config])
    from hoist_estimator.cli._topics import topic_map

    cfg = load_config(args.config)
    rec = read_recording(args.bag, topics=topic_map(args.topics, cfg))
    cranes = list(dict.fromkeys(args.crane)) if args.crane else [
        c for c in rec.cranes if c in cfg.cranes]
    unknown = [c for c in cranes if c not in cfg.cranes]
    if unknown:
        raise InputError(f"crane {unknown[0]!r} is not in the config "
                         f"(it has {', '.join(cfg.cranes)})")
    if not cranes:
        raise InputError(f"{args.bag}: no crane of the config in the bag "
                         f"(bag: {', '.join(rec.cranes) or 'none'})")
    for crane in rec.cranes:
        if crane not in cfg.cranes:
            raise InputError(f"{args.bag}: crane {crane!r} of the bag is not in the config (it "
                             f"has {', '.join(cfg.cranes)})")
    missing = [c for c in cranes if c not in bag_cranes(rec)]
    if missing:
        raise InputError(f"{args.bag}: no samples of crane {missing[0]!r} in the bag (it has "
                         f"{', '.join(bag_cranes(rec)) or 'none'})")
    check_pins(rec, cfg, cranes, args.bag)
    tty = sys.stderr.isatty()

    def progress(line: str) -> None:
        if tty:
            print(f"\r  fitting {line}   ", end="", file=sys.stderr, flush=True)

    out = {"bag": str(args.bag), "friction_fit": (
        None if args.no_fit else "waves" if args.waves else "still water"), "cranes": {}}
    calibrations = []
    for crane in cranes:
        calibrations.append(calibrate_crane(cfg, rec, crane, fit=not args.no_fit,
                                            progress=progress))
        if tty:
            print(file=sys.stderr)
    if args.waves:
        from hoist_estimator.diagnosis.wave_fit import fit_with_waves

        # the model is the whole lift: the cranes not asked for are fitted in still water
        others = [calibrate_crane(cfg, rec, c) for c in rec.cranes
                  if c in cfg.cranes and c not in cranes and c in bag_cranes(rec)]
        calibrations = fit_with_waves(cfg, rec, calibrations + others,
                                      progress=progress)[:len(calibrations)]
        if tty:
            print(file=sys.stderr)
    for cal in calibrations:
        crane = cal.crane
        out["cranes"][crane] = {
            "operations": [{"kind": op.kind, "t_start_s": op.t_start_s, "t_end_s": op.t_end_s,
                            "payout_m": op.payout_m} for op in cal.operations],
            "correction_factors": [
                {"sensor_id": f.sensor_id,
                 "direction": "lowering" if f.kind == "lower" else "hoisting",
                 "C_f": f.value, "std": f.std, "count": f.count,
                 "step_percent": f.step_percent} for f in cal.factors],
            "suspended_weight_t": _finite(cal.load_N / cfg.gravity_m_per_s2 / 1000.0),
            "hook_load_t": _finite((cal.load_N / cfg.gravity_m_per_s2
                                    - cfg.cranes[crane].block_mass_kg) / 1000.0),
            "mu_kin": None if math.isnan(cal.mu_kin) else cal.mu_kin,
            "mu_stat": None if math.isnan(cal.mu_stat) else cal.mu_stat,
            "rms_step_misfit_percent": (None if math.isnan(cal.rms_step_misfit_percent)
                                        else cal.rms_step_misfit_percent),
        }
    if args.params_out is not None:
        from hoist_estimator.estimation.crane_parameters import save_parameters
        from hoist_estimator.estimation.friction_fit import calibration_parameters

        params = calibration_parameters(calibrations)
        if not params.friction:
            raise InputError(f"{args.bag}: no crane's friction could be fitted; "
                             f"{args.params_out} not written")
        save_parameters(args.params_out, params)
        out["params_out"] = str(args.params_out)
    if args.json:
        json.dump(_json_ready(out), sys.stdout, indent=2, allow_nan=False)
        print()
    else:
        _print(out)
        if args.params_out is not None:
            print(f"learned parameters written to {args.params_out}")
    return 0


def _finite(x: float) -> float | None:
    return float(x) if math.isfinite(x) else None


def _json_ready(x):
    """JSON has no NaN: a number that is not finite becomes null."""
    if isinstance(x, dict):
        return {k: _json_ready(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_json_ready(v) for v in x]
    if isinstance(x, float) and not math.isfinite(x):
        return None
    return x


def _fmt(x, spec: str) -> str:
    return "-" if x is None else format(x, spec)


def _print(out: dict) -> None:
    print(f"load correction factors C_f = Load / (Load + dLoad)  (thesis eq. 3.3)  {out['bag']}")
    for crane, res in out["cranes"].items():
        cf = {(f["sensor_id"], f["direction"]): f for f in res["correction_factors"]}
        sensors = sorted({k[0] for k in cf})
        print(f"\ncrane {crane}: hook load {_fmt(res['hook_load_t'], '.0f')} t (block + load "
              f"{_fmt(res['suspended_weight_t'], '.0f')} t), {len(res['operations'])} "
              "operations")
        head = "".join(f"  sensor {s} " for s in sensors)
        print(f"  {'':10s}{head}")
        for direction in ("lowering", "hoisting"):
            cells = []
            for s in sensors:
                f = cf.get((s, direction))
                cells.append(f"  {f['C_f']:.3f} ({f['count']})" if f else "      -     ")
            print(f"  {direction:10s}" + "".join(cells))
        if res["mu_kin"] is not None:
            print(f"  fitted friction ({out['friction_fit']}): mu_kin {res['mu_kin']:.3f}, "
                  f"mu_stat {res['mu_stat']:.3f} (step misfit "
                  f"{res['rms_step_misfit_percent']:.2f} % RMS)")
