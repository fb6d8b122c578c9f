"""``hoist-estimator diagnose``: where the model and a bag disagree, which effect is missing."""
from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time

NAME = "diagnose"
HELP = "find the physical effect the model misses in a bag, fit it, show the gap shrink"
DESCRIPTION = """\
Run the baseline model (the config and its enabled effects) on the measured inputs of BAG
(vessel motion /mru/motion, winch payouts /crane/<c>/state) and compare its predicted load-pin
readings with the measured ones (/crane/<c>/load_pin). The bag is split in time: the first
part fits, the last --holdout share judges. Each catalogue effect the baseline lacks
(sheave_friction, nonlinear_wire_stiffness, block_rotation, sensor_dynamics, pin_calibration,
wire_damping, boom_flexibility) is tested for its signature in the residual; those that fire
are fitted on the fit part and judged on the held-out part (BIC change after the penalty for
their parameters). The best one is added and the search repeats, until nothing fires or helps
enough, the residual is white and uncorrelated with the inputs, or --max-effects were added.
Only what a vessel records is used: never /truth topics or bag metadata. A bag whose pins
start below 60 % of the free-hanging load starts with the load landed on a fixed support (a
quay lift: the winches lift it off); the model sets it down with what the pins say the hooks
carry. The wire's nonlinear stiffness is only tested in a bag whose hook load changes by 25 %
or more (a lift-off or set-down): with the load hanging free it does not reach the pins.

Gap: sqrt(max(sum r^2 - n sigma_pin^2, 0) / sum (y - mean y)^2) over the pins on the held-out
part (r = measured - predicted reading, y = measured reading, sigma_pin = the config's pin
noise); 0 = the model explains everything but the noise.

--baseline-effects takes effect names separated by commas; an empty string means none;
without the option the config's effects.enabled are the baseline. Progress goes to stderr,
each line prefixed with the elapsed seconds.

examples:
  hoist-estimator diagnose lift_bag
  hoist-estimator diagnose lift_bag --baseline-effects "" --report lift_diagnosis
  hoist-estimator diagnose lift_bag --baseline-effects sheave_friction --holdout 0.3 --json

--report DIR writes DIR/report.md (summary, added effects, every round's candidates, the
regions of disagreement) with PNG figures (time traces and PSDs before and after, residual
tests, the gap effect by effect) and DIR/diagnosis.json. DIR must be new, empty, or a report
folder written before (it carries a marker file, .hoist_estimator_report, listing its files);
that one is replaced once the new report is complete. A folder with other files is refused
before the diagnosis runs, never emptied.

The bag must hold the lift's cranes and no others: the config's first two (a dual lift), or
those given with --cranes (e.g. --cranes ps for a single lift of the config's load on ps).

JSON (stdout, one document): {"identified": [effect names in the order added, [] when nothing
is missing], "gap_before", "gap_after" (held-out gap), "steps": [{"name", "params",
"gap_before", "gap_after", "evidence"}], "where": [{"kind": time|frequency|sensors|residual,
"pin", ...}], "baseline_effects", "landed_support_N" (0: the load hangs free at the start),
"fit_part_s", "heldout_part_s", "rounds": [[{"name", "score_t", "explained", "note", "fired",
"params", "fit_gap", "heldout_gap", "delta_bic", ...}]],
"stop_reason", "floor_gap" (the held-out gap between the final model and itself with the load
mass 1e-4 off: what the sheaves' stick-slip alone leaves), "spectral_gap_before",
"spectral_gap_after" (evidence: the held-out gap of the pins' PSDs, blind to the stick-slip's
phase), "elapsed_s", "model_runs", "report" (the report.md path, with --report)}
"""


def add_arguments(p: argparse.ArgumentParser) -> None:
    from hoist_estimator.cli._checks import add_cranes_argument

    p.add_argument("bag", metavar="BAG", help="rosbag2 folder, .mcap or .db3 file")
    p.add_argument("--config", default=None, metavar="YAML",
                   help="configuration file (default: config/thialf_dual_4x20.yaml)")
    p.add_argument("--baseline-effects", default=None, metavar="LIST",
                   help="effects of the baseline model, comma-separated ('' = none; default: "
                        "the config's effects.enabled)")
    p.add_argument("--report", default=None, metavar="DIR",
                   help="write a Markdown report with PNG figures into this folder (a new or "
                        "empty one, or a report folder written before, which is replaced)")
    add_cranes_argument(p)
    p.add_argument("--json", action="store_true", help="print the result as one JSON document")
    p.add_argument("--holdout", type=float, default=0.4, metavar="F",
                   help="share of the bag (its end) held out for judging [-] (0.1-0.7, "
                        "default 0.4)")
    p.add_argument("--max-effects", type=int, default=3, metavar="N",
                   help="most effects added (default 3)")
    p.add_argument("--settle", type=float, default=None, metavar="S",
                   help="model settling time dropped at the start [s] (default: 0 when the bag "
                        "starts with the vessel at rest, else 120)")
    from hoist_estimator.cli._topics import add_topics_argument

    add_topics_argument(p)


def _settings(args: argparse.Namespace):
    from hoist_estimator.diagnosis.workflow import DiagnoseSettings
    from hoist_estimator.errors import InputError

    if not math.isfinite(args.holdout):
        raise InputError(f"--holdout must be a finite number in [0.1, 0.7], got {args.holdout}")
    if args.settle is not None and not (math.isfinite(args.settle) and args.settle >= 0.0):
        raise InputError(f"--settle must be a finite number >= 0 s, got {args.settle}")
    if args.max_effects < 0:
        raise InputError(f"--max-effects must be >= 0, got {args.max_effects}")
    try:
        return DiagnoseSettings(holdout_fraction=args.holdout, settle_s=args.settle,
                                max_effects=args.max_effects)
    except InputError as err:
        raise InputError(f"--holdout: {err}") from None


def _check_report_dir(path: str, inputs) -> None:
    """Fail before the diagnosis runs if the report folder cannot be written: an input, a
    file, a folder of the user's (only an empty folder or a report this tool wrote is
    replaced), or no writable parent."""
    from hoist_estimator.diagnosis.report import report_folder_problem
    from hoist_estimator.errors import InputError
    from hoist_estimator.io.outputs import check_not_an_input, check_writable_parent

    check_not_an_input(path, inputs, "--report")
    problem = report_folder_problem(path)
    if problem is not None:
        raise InputError(f"--report {path} {problem}")
    check_writable_parent(path, "--report")


def _check_recording(rec, cfg, bag: str, cranes, cranes_given: bool) -> None:
    """What the model needs from the bag: vessel motion, load pins, crane state per crane,
    the lift's cranes and no others, usable pins."""
    import numpy as np

    from hoist_estimator.cli._checks import check_lift_matches_bag, check_pins
    from hoist_estimator.errors import InputError

    if rec.mru is None or np.asarray(rec.mru.t_s).size == 0:
        raise InputError(f"{bag}: no vessel motion (/mru/motion) in the bag: the model needs it")
    if not rec.pins or all(np.asarray(p.t_s).size == 0 for p in rec.pins):
        raise InputError(f"{bag}: no load-pin samples (/crane/<c>/load_pin) in the bag")
    pin_cranes = []
    for p in rec.pins:
        if p.crane not in pin_cranes and np.asarray(p.t_s).size:
            pin_cranes.append(p.crane)
    for crane in pin_cranes:
        if crane not in cfg.cranes:
            raise InputError(f"{bag}: crane {crane!r} of the bag is not in the config (it has "
                             f"{', '.join(cfg.cranes)})")
        if not any(s.crane == crane and np.asarray(s.t_s).size for s in rec.states):
            raise InputError(f"{bag}: no crane state (/crane/{crane}/state) for crane "
                             f"{crane!r}: the model needs the winch payouts")
    check_lift_matches_bag(rec, cfg, cranes, bag, cranes_given)
    check_pins(rec, cfg, cranes, bag)


def run(args: argparse.Namespace) -> int:
    from hoist_estimator.cli._checks import lift_cranes
    from hoist_estimator.diagnosis.report import json_ready
    from hoist_estimator.diagnosis.workflow import diagnose
    from hoist_estimator.io.config import load_config
    from hoist_estimator.io.recording_bag import read_recording
    from hoist_estimator.models import parse_effects

    t_start = time.perf_counter()
    settings = _settings(args)
    cfg = parse_effects(load_config(args.config), args.baseline_effects,
                        source="--baseline-effects")
    cranes = lift_cranes(cfg, args.cranes)
    if args.report is not None:
        _check_report_dir(args.report, [args.bag, args.config])
    from hoist_estimator.cli._topics import topic_map

    rec = read_recording(args.bag, topics=topic_map(args.topics, cfg))  # sensors only: no truth
    _check_recording(rec, cfg, args.bag, cranes, args.cranes is not None)

    def progress(message: str) -> None:
        print(f"[{time.perf_counter() - t_start:7.1f} s] {message}", file=sys.stderr,
              flush=True)

    span = max(float(p.t_s[-1]) for p in rec.pins if p.t_s.size)
    progress(f"read {args.bag}: {len(rec.pins)} pins, {span:.0f} s; baseline effects "
             f"{', '.join(cfg.effects.enabled) or 'none'}")
    result = diagnose(cfg, rec, settings=settings, progress=progress)
    report = None
    if args.report is not None:
        from hoist_estimator.diagnosis.report import write_report

        progress(f"writing the report into {args.report} ...")
        report = write_report(result, cfg, args.report, bag=str(args.bag))
        progress(f"wrote {report}")
    if args.json:
        out = result.to_json()
        if report is not None:
            out["report"] = str(report)
        json.dump(json_ready(out), sys.stdout, indent=2, allow_nan=False)
        print()
    else:
        _print(result, args.bag, report)
    return 0


def _print(result, bag: str, report) -> None:
    from hoist_estimator.diagnosis.report import format_params
    from hoist_estimator.diagnosis.workflow import FLOOR_MASS_CHANGE

    def shrink(a: float, b: float) -> str:
        if not (math.isfinite(a) and math.isfinite(b)) or a <= 0:
            return ""
        return f" ({100.0 * (b - a) / a:+.0f} %)"

    base = ", ".join(result.baseline_effects) or "none"
    print(f"{bag}: baseline {base}; {result.elapsed_s:.1f} s, {result.model_runs} model runs")
    print(f"  identified: {', '.join(result.identified) or 'none'}")
    print(f"  held-out gap {result.gap_before:.3f} -> {result.gap_after:.3f}"
          f"{shrink(result.gap_before, result.gap_after)}")
    for i, s in enumerate(result.steps, start=1):
        print(f"  {i}. {s.name}: {format_params(s.params)}; held-out gap {s.gap_before:.3f} -> "
              f"{s.gap_after:.3f}{shrink(s.gap_before, s.gap_after)}")
    print(f"  stop: {result.stop_reason}")
    print(f"  floor: {result.floor_gap:.3f} (the final model against itself with the load mass "
          f"{FLOOR_MASS_CHANGE:g} off)")
    print(f"  spectral gap {result.spectral_gap_before:.3f} -> {result.spectral_gap_after:.3f}"
          f"{shrink(result.spectral_gap_before, result.spectral_gap_after)} (the pins' PSDs, "
          "blind to the phase)")
    if report is not None:
        print(f"  report: {report}")
