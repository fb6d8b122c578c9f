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
The effects the baseline has are tested too, in the same rounds and by the same rules: their
parameters (friction factors, EA0, block inertia, the pins' time constant and latency, a pin's
calibration, the wire damping, the boom wire's EA) moved off the config's values; a group that
fires, fits and helps enough on the held-out part is recalibrated (--no-recalibrate: only the
missing-effect search). In a bag with winch operations the friction fit also tries the value
that `calibrate` identifies from the operations' steps.
The verdict: the model explains the bag when the final held-out gap is at most
max(2 x floor, floor + 0.1) (after a wire-damping step, the spectral gap at most 0.15);
otherwise the summary says "explained: NO" with where the disagreement remains (the exit
status stays 0: it is a finding). --params-out FILE writes the final friction factors as a
learned-parameters file (replay --params, the node's params_file); --overwrite replaces one.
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
is missing], "recalibrated": [{"name", "params_before", "params_after", "fitted",
"gap_before", "gap_after", "evidence"}] (the baseline's own effects whose parameters were
changed), "explained" (true/false), "explained_by" ("gap" or "spectral"),
"explained_limit", "remaining": [{"kind": sensors|time, "pin", ...}] (where the final model
still disagrees, when not explained), "gap_before", "gap_after" (held-out gap), "steps":
[{"name", "params", "gap_before", "gap_after", "evidence"}], "sequence": [{"kind":
effect|recalibration, "name", "gap_before", "gap_after"}] (every step in order), "where":
[{"kind": time|frequency|sensors|residual, "pin", ...}], "baseline_effects", "landed_support_N" (0: the load hangs free at the start),
"fit_part_s", "heldout_part_s", "rounds": [[{"name", "score_t", "explained", "note", "fired",
"params", "fit_gap", "heldout_gap", "delta_bic", ...}]],
"stop_reason", "floor_gap" (the held-out gap between the final model and itself with the load
mass 1e-4 off: what the sheaves' stick-slip alone leaves), "spectral_gap_before",
"spectral_gap_after" (evidence: the held-out gap of the pins' PSDs, blind to the stick-slip's
phase), "elapsed_s", "model_runs", "report" (the report.md path, with --report),
"params_out" (with --params-out)}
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
    p.add_argument("--params-out", default=None, metavar="YAML",
                   help="write the final model's friction as a learned-parameters file (for "
                        "replay --params and the node's params_file)")
    p.add_argument("--overwrite", action="store_true",
                   help="replace an existing --params-out (only a parameters file)")
    p.add_argument("--jobs", type=int, default=2, metavar="N",
                   help="worker processes for the fits of a round and the floor's runs "
                        "(default 2; the result does not depend on it)")
    p.add_argument("--no-recalibrate", action="store_true",
                   help="do not test the parameters of the baseline's own effects (only "
                        "search for missing effects)")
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
    jobs = getattr(args, "jobs", 2)
    if jobs < 1:
        raise InputError(f"--jobs must be >= 1, got {jobs}")
    try:
        return DiagnoseSettings(holdout_fraction=args.holdout, settle_s=args.settle,
                                max_effects=args.max_effects, jobs=jobs,
                                recalibrate=not getattr(args, "no_recalibrate", False))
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


def diagnose_bag(bag: str, *, config: str | None = None, baseline_effects: str | None = None,
                 cranes: list[str] | None = None, settings=None, progress=None,
                 report: str | None = None, params_out: str | None = None,
                 overwrite: bool = False, topics: str | None = None):
    """Diagnose one bag as ``hoist-estimator diagnose`` does: read it (sensor topics only),
    check it against the config, run :func:`~hoist_estimator.diagnosis.workflow.diagnose`,
    and write the report folder and the parameters file when asked.

    Parameters
    ----------
    bag : str
        rosbag2 folder, .mcap or .db3 file.
    config : str, optional
        Config file (default: the package's).
    baseline_effects : str, optional
        Comma-separated effect names ('' = none; default: the config's).
    cranes : list of str, optional
        The lift's cranes (default: the config's first two).
    settings : DiagnoseSettings, optional
    progress : callable(str), optional
    report, params_out : str, optional
        Folder for ``report.md`` with figures; learned-parameters file to write.
    overwrite : bool
        Replace an existing ``params_out`` (only a parameters file).
    topics : str, optional
        Topic map file (``--topics``): the bag's inputs in standard message types.

    Returns
    -------
    (DiagnosisResult, dict)
        The result and its JSON-ready document (the CLI's ``--json``), with ``report`` and
        ``params_out`` when written.

    Raises
    ------
    InputError
        A bad bag, config or output path (one line), before anything is written.
    """
    from hoist_estimator.cli._checks import lift_cranes
    from hoist_estimator.cli.replay import check_params_out
    from hoist_estimator.diagnosis.report import json_ready
    from hoist_estimator.diagnosis.workflow import DiagnoseSettings, diagnose
    from hoist_estimator.io.config import load_config
    from hoist_estimator.io.recording_bag import read_recording
    from hoist_estimator.models import parse_effects

    say = progress or (lambda message: None)
    settings = settings or DiagnoseSettings()
    cfg = parse_effects(load_config(config), baseline_effects, source="--baseline-effects")
    lift = lift_cranes(cfg, cranes)
    if report is not None:
        _check_report_dir(report, [bag, config])
    if params_out is not None:
        check_params_out(params_out, overwrite, [bag, config])
    from hoist_estimator.cli._topics import topic_map

    rec = read_recording(bag, topics=topic_map(topics, cfg))  # sensors only: never the truth
    _check_recording(rec, cfg, bag, lift, cranes is not None)
    span = max(float(p.t_s[-1]) for p in rec.pins if p.t_s.size)
    say(f"read {bag}: {len(rec.pins)} pins, {span:.0f} s; baseline effects "
        f"{', '.join(cfg.effects.enabled) or 'none'}")
    result = diagnose(cfg, rec, settings=settings, progress=progress)
    out = result.to_json()
    if report is not None:
        from hoist_estimator.diagnosis.report import write_report

        say(f"writing the report into {report} ...")
        out["report"] = str(write_report(result, cfg, report, bag=str(bag)))
        say(f"wrote {out['report']}")
    if params_out is not None:
        from hoist_estimator.diagnosis.recalibration import parameters_file
        from hoist_estimator.estimation.crane_parameters import save_parameters

        save_parameters(params_out, parameters_file(result.config, lift))
        out["params_out"] = str(params_out)
        say(f"wrote the parameters file {params_out}")
    return result, json_ready(out)


def run(args: argparse.Namespace) -> int:
    t_start = time.perf_counter()
    settings = _settings(args)

    def progress(message: str) -> None:
        print(f"[{time.perf_counter() - t_start:7.1f} s] {message}", file=sys.stderr,
              flush=True)

    result, out = diagnose_bag(args.bag, config=args.config,
                               baseline_effects=args.baseline_effects, cranes=args.cranes,
                               settings=settings, progress=progress, report=args.report,
                               params_out=args.params_out, overwrite=args.overwrite,
                               topics=getattr(args, "topics", None))
    if args.json:
        json.dump(out, sys.stdout, indent=2, allow_nan=False)
        print()
    else:
        _print(result, args.bag, out.get("report"), out.get("params_out"))
    return 0


def _print(result, bag: str, report, params_out=None) -> None:
    from hoist_estimator.diagnosis.report import format_params
    from hoist_estimator.diagnosis.workflow import FLOOR_MASS_CHANGE

    def shrink(a: float, b: float) -> str:
        if not (math.isfinite(a) and math.isfinite(b)) or a <= 0:
            return ""
        return f" ({100.0 * (b - a) / a:+.0f} %)"

    base = ", ".join(result.baseline_effects) or "none"
    print(f"{bag}: baseline {base}; {result.elapsed_s:.1f} s, {result.model_runs} model runs")
    judged = "spectral gap" if result.explained_by == "spectral" else "held-out gap"
    final = result.spectral_gap_after if result.explained_by == "spectral" else result.gap_after
    if result.explained:
        print(f"  explained: yes, the final {judged} {final:.3f} is within the margin above "
              f"the floor ({result.explained_limit:.3f})")
    else:
        print(f"  explained: NO. The final {judged} {final:.3f} stays above the margin above "
              f"the floor ({result.explained_limit:.3f}): the model misses something that "
              "no catalogue effect and no recalibration explains")
        pins = [r for r in result.remaining if r.get("kind") == "sensors"]
        times = [r for r in result.remaining if r.get("kind") == "time"]
        if pins:
            print("  remaining held-out gap per pin: " + ", ".join(
                f"{r['pin']} {r['heldout_gap']:.3f}" for r in pins if r.get("heldout_gap")
                is not None))
        for r in times[:5]:
            print(f"  still off: pin {r['pin']} {r['t_start_s']:.0f}-{r['t_end_s']:.0f} s, gap "
                  f"{r['gap']:.3f}, mean residual {r['mean_residual_N'] / 1e3:+.1f} kN")
    print(f"  recalibrated: {', '.join(s.name for s in result.recalibrated) or 'none'}")
    print(f"  identified: {', '.join(result.identified) or 'none'}")
    print(f"  held-out gap {result.gap_before:.3f} -> {result.gap_after:.3f}"
          f"{shrink(result.gap_before, result.gap_after)}")
    for i, s in enumerate(result.sequence or result.steps, start=1):
        if s.kind == "recalibration":
            what = (f"{s.name} recalibrated: {format_params(s.params_before)} -> "
                    f"{format_params(s.params_after)}")
        else:
            what = f"{s.name} added: {format_params(s.params)}"
        print(f"  {i}. {what}; held-out gap {s.gap_before:.3f} -> "
              f"{s.gap_after:.3f}{shrink(s.gap_before, s.gap_after)}")
    print(f"  stop: {result.stop_reason}")
    print(f"  floor: {result.floor_gap:.3f} (the final model against itself with the load mass "
          f"{FLOOR_MASS_CHANGE:g} off)")
    print(f"  spectral gap {result.spectral_gap_before:.3f} -> {result.spectral_gap_after:.3f}"
          f"{shrink(result.spectral_gap_before, result.spectral_gap_after)} (the pins' PSDs, "
          "blind to the phase)")
    if report is not None:
        print(f"  report: {report}")
    if params_out is not None:
        print(f"  parameters file: {params_out}")
