"""``hoist-estimator replay``: a bag through the estimator, offline or live onto DDS."""
from __future__ import annotations

import argparse
import json
import math
import sys

NAME = "replay"
HELP = "run the estimator over a bag (offline, deterministic) or play it live onto DDS"
DESCRIPTION = """\
Offline (default): read the sensor topics of BAG (/mru/motion, /crane/<c>/load_pin,
/crane/<c>/state), run them in stamp order through the same Estimator the live node uses,
write the estimates (/crane/<c>/hook_load) and alarms (/crane/<c>/alarm) into --out, and
print a summary. When the bag holds simulator truth (/truth/crane/<c>/hook_load), the summary
adds the errors of the estimate and of the PLC-style reading against it (the estimator never
reads the truth). Deterministic: the same bag gives the same estimates.

The bag must hold the lift's cranes and no others: the config's first two (a dual lift), or
those given with --cranes (e.g. --cranes ps for a single lift of the config's load on ps).
--out must not be the input bag nor lie inside it; with --overwrite an existing --out is
replaced only if it is a bag folder, an existing --plot only if it is a PNG. Every check runs
before the replay; the figure and the bag are written together or not at all.

The estimator learns each crane's sheave friction from its operations (the summary shows it).
--params starts it from a learned-parameters file (from `calibrate --params-out`, an earlier
`replay --params-out`, or a node's state file); --params-out writes what it learned.

--topics FILE: where the inputs are in the bag and in which message types (a topic map, e.g.
the node's parameters file for a vessel whose sensors publish sensor_msgs/Imu,
WrenchStamped, JointState: config/hook_load_estimator.standard_messages.params.yaml); the same
adapters as the node's. A message without a header stamp is stamped with its log time (the
summary counts them).

--live: publish the bag's sensor topics onto DDS at their recorded timing (x --rate) for a
running node (`hoist-estimator node`), like `hoist-estimator play`.

examples:
  hoist-estimator replay lift_bag --out lift_estimates
  hoist-estimator replay ps_bag --cranes ps --out ps_estimates --overwrite
  hoist-estimator replay lift_bag --json
  hoist-estimator replay lift_bag --plot lift.png
  hoist-estimator replay lift_bag --params ps.yaml --params-out ps.yaml --overwrite
  hoist-estimator replay lift_bag --live --rate 2
  hoist-estimator replay std_bag --topics config/hook_load_estimator.standard_messages.params.yaml

JSON: {"bag", "duration_s", "ticks", "wall_s", "real_time_factor", "alarms": [...],
"cranes": {<crane>: {"static_load_t" (final), "hook_load_mean_t", "plc_load_mean_t",
"errors": {hook_load_rms_percent, plc_load_rms_percent, static_load_rms_N, ...} (with truth),
"friction": {mu_kin, mu_stat, scale (x the config's), scale_sigma_percent, state, operations,
load_changes}}}, "inputs" (with --topics): {"receive_time_stamped": {topic: count},
"adapter_issues": {topic: {"count", "last"}}}}
"""

#: First line of a learned-parameters file (what --overwrite may replace).
PARAMS_MAGIC = b"# hoist_estimator learned crane parameters"


def check_params_out(path: str, overwrite: bool, inputs) -> None:
    """Check a --params-out before anything runs: not an input, a file name in a writable
    place; an existing file is replaced only with ``overwrite`` and only if it is a
    parameters file. (Writing it over the --params it started from is allowed: that is how
    a crane's file is kept up to date.)"""
    from hoist_estimator.io.outputs import check_file_output

    check_file_output(path, overwrite=overwrite, inputs=inputs, option="--params-out",
                      magic=PARAMS_MAGIC, kind="learned-parameters file")


def add_arguments(p: argparse.ArgumentParser) -> None:
    from hoist_estimator.cli._checks import add_cranes_argument

    p.add_argument("bag", metavar="BAG", help="rosbag2 folder, .mcap or .db3 file")
    p.add_argument("--out", default=None, metavar="OUT",
                   help="write estimates and alarms to this bag (mcap; a folder; not the "
                        "input bag nor inside it)")
    p.add_argument("--overwrite", action="store_true",
                   help="replace an existing --out (only if it is a bag) and --plot (only if "
                        "it is a PNG)")
    p.add_argument("--config", default=None, metavar="YAML",
                   help="configuration file (default: config/thialf_dual_4x20.yaml)")
    p.add_argument("--plant", choices=("coupled", "reeving"), default="coupled",
                   help="model run beside the crane: coupled (vessel motion imposed, default) "
                        "or reeving (each crane's reeving alone, vessel at rest)")
    p.add_argument("--plot", default=None, metavar="PNG",
                   help="write a figure of the lift (truth, PLC reading, estimate) as a PNG "
                        "file")
    p.add_argument("--params", default=None, metavar="YAML",
                   help="start the friction learner from this learned-parameters file "
                        "(calibrate --params-out, replay --params-out, a node's state file)")
    p.add_argument("--params-out", default=None, metavar="YAML",
                   help="write what the estimator learned (its friction) as a parameters file")
    add_cranes_argument(p)
    from hoist_estimator.cli._topics import add_topics_argument

    add_topics_argument(p)
    p.add_argument("--live", action="store_true",
                   help="publish the sensor topics onto DDS instead (for a running node)")
    p.add_argument("--rate", type=float, default=1.0, metavar="R",
                   help="with --live: playback speed factor (default 1)")
    p.add_argument("--json", action="store_true", help="print the summary as JSON")


def run(args: argparse.Namespace) -> int:
    from hoist_estimator.errors import InputError

    if args.live:
        if not (math.isfinite(args.rate) and 0.01 <= args.rate <= 1000.0):
            raise InputError(f"--rate must be a finite number in [0.01, 1000], got {args.rate}")
        for option, value in (("--out", args.out), ("--plot", args.plot),
                              ("--cranes", args.cranes), ("--params", args.params),
                              ("--params-out", args.params_out)):
            if value is not None:
                raise InputError(f"{option} applies to the offline replay, not to --live")
        from hoist_estimator.cli.play import run as play_run
        played = None
        if args.topics is not None:  # the map's input topics, as they are named in a bag
            from hoist_estimator.cli._topics import topic_map
            from hoist_estimator.io.config import load_config
            from hoist_estimator.io.topic_map import bag_topic

            from hoist_estimator.io.bags import open_bag

            tmap = topic_map(args.topics, load_config(args.config))
            cfg_cranes = load_config(args.config).cranes
            wanted = ({bag_topic(a.topic) for a in tmap.adapters()}
                      | {bag_topic(t) for t in [tmap.own_mru_topic()] if t}
                      | {bag_topic(t) for c in cfg_cranes
                         for t in (tmap.own_pin_topic(c), tmap.own_state_topic(c)) if t})
            played = sorted(t for t in open_bag(args.bag, verify=False).topics if t in wanted)
            if not played:
                raise InputError(f"{args.bag}: none of the topics of {args.topics} "
                                 f"({', '.join(sorted(wanted))}) is in the bag")
        ns = argparse.Namespace(bag=args.bag, rate=args.rate, topics=played, clock=False,
                                loop=False, delay=0.0, wait_subscribers=5.0, json=args.json)
        return play_run(ns)
    import time

    from hoist_estimator.cli._checks import check_lift_matches_bag, check_pins, lift_cranes
    from hoist_estimator.estimation.coupled_plant import make_plant
    from hoist_estimator.estimation.replay import replay, truth_errors
    from hoist_estimator.io.config import load_config
    from hoist_estimator.io.outputs import check_bag_output, check_file_output
    from hoist_estimator.io.recording_bag import read_recording

    # every check before anything runs or is written
    if args.out is not None:
        check_bag_output(args.out, overwrite=args.overwrite, inputs=[args.bag, args.config])
    if args.plot is not None:
        check_file_output(args.plot, overwrite=args.overwrite,
                          inputs=[args.bag, args.config, args.out])
    if args.params_out is not None:
        check_params_out(args.params_out, args.overwrite,
                         [args.bag, args.config, args.out, args.plot])
    learned = None
    if args.params is not None:
        from hoist_estimator.estimation.crane_parameters import load_parameters

        learned = load_parameters(args.params)
    from hoist_estimator.cli._topics import topic_map

    cfg = load_config(args.config)
    cranes = lift_cranes(cfg, args.cranes)
    full = read_recording(args.bag, include_truth=True, topics=topic_map(args.topics, cfg))
    rec = full.without_truth()  # the estimator never sees /truth
    check_lift_matches_bag(rec, cfg, cranes, args.bag, args.cranes is not None)
    check_pins(rec, cfg, cranes, args.bag)
    tty = sys.stderr.isatty() and not args.json

    def progress(frac: float) -> None:
        if tty:
            print(f"\r  replaying {100 * frac:5.1f} %", end="", file=sys.stderr, flush=True)

    t0 = time.perf_counter()
    cranes = [c for c in cfg.cranes if c in cranes]  # the model's order is the config's
    result = replay(cfg, rec, plant=make_plant(cfg, cranes, args.plant), progress=progress,
                    learned=learned)
    wall = time.perf_counter() - t0
    if tty:
        print(file=sys.stderr)
    truth = full if full.truth else None
    errors = truth_errors(result, truth) if truth is not None else {}
    duration = max((p.t_s[-1] for p in rec.pins if p.t_s.size), default=0.0)
    g = cfg.gravity_m_per_s2
    summary = {"bag": str(args.bag), "duration_s": float(duration), "ticks": result.ticks,
               "wall_s": wall, "real_time_factor": duration / wall if wall > 0 else None,
               "alarms": [{"t_s": a.t_s, "crane": a.crane, "level": int(a.level),
                           "code": a.code, "message": a.message} for a in result.alarms],
               "cranes": {}}
    for crane, est in result.estimates.items():
        if not est["t_s"].size:
            continue
        summary["cranes"][crane] = {
            "static_load_t": float(est["static_load_N"][-1] / g / 1000.0),
            "hook_load_mean_t": float(est["hook_load_N"].mean() / g / 1000.0),
            "plc_load_mean_t": float(_nanmean(est["plc_load_N"]) / g / 1000.0),
            "errors": errors.get(crane, {}),
        }
        fl = result.estimator.friction(crane)
        summary["cranes"][crane]["friction"] = {
            "mu_kin": fl.mu_kin, "mu_stat": fl.mu_stat, "scale": fl.scale,
            "scale_sigma_percent": 100.0 * fl.log_sigma, "state": fl.state,
            "operations": fl.operations, "load_changes": fl.load_changes}
    if "receive_time_stamped" in full.meta:  # read through the adapters (--topics)
        summary["inputs"] = {"receive_time_stamped": full.meta["receive_time_stamped"],
                             "adapter_issues": {t: {"count": n, "last": text} for t, (n, text)
                                                in full.meta["adapter_issues"].items()}}
    _write_outputs(args, result, rec.t0_ns, truth, g)
    if args.params_out is not None:
        from hoist_estimator.estimation.crane_parameters import save_parameters

        save_parameters(args.params_out, result.estimator.learned_parameters("replay"))
        summary["params_out"] = str(args.params_out)
    if args.json:
        json.dump(summary, sys.stdout, indent=2)
        print()
    else:
        _print(summary)
    return 0


def _nanmean(x):
    import numpy as np
    x = x[np.isfinite(x)]
    return float(x.mean()) if x.size else float("nan")


def _write_outputs(args: argparse.Namespace, result, t0_ns: int, truth, g: float) -> None:
    """The figure into a marked temporary file first, then the bag (atomic), then the figure
    renamed into place: a failure of either leaves neither written."""
    import os
    from pathlib import Path

    from hoist_estimator.io.outputs import make_staging, remove_staging

    from hoist_estimator.errors import InputError

    staging = None
    try:
        if args.plot:
            target = Path(args.plot)
            try:
                staging = make_staging(target.parent, target.name, ".plot")
                _plot(staging / target.name, result, truth, g)
            except OSError as err:
                raise InputError(f"--plot {args.plot}: cannot write it "
                                 f"({err.strerror or err})") from None
        if args.out:
            _write_estimates(args.out, result, t0_ns, args.overwrite)
        if staging is not None:
            os.replace(staging / Path(args.plot).name, args.plot)
    finally:
        remove_staging(staging)


def _write_estimates(path: str, result, t0_ns: int, overwrite: bool) -> None:
    from hoist_estimator.io.bags import BagWriter
    from hoist_estimator.io.typestore import build_typestore, make_message

    ts = build_typestore()
    items = []
    for crane, recs in result.records.items():
        for e in recs:
            items.append((e.t_s, 0, crane, e))
    for a in result.alarms:
        items.append((a.t_s, 1, a.crane, a))
    items.sort(key=lambda x: (x[0], x[1]))
    with BagWriter(path, storage="mcap", typestore=ts, overwrite=overwrite) as bag:
        for crane in result.records:
            bag.add_topic(f"/crane/{crane}/hook_load", "HookLoadEstimate", qos="reliable")
            bag.add_topic(f"/crane/{crane}/alarm", "HookLoadAlarm", qos="transient_local")
        last = {}
        for t, kind, crane, item in items:
            ns = t0_ns + int(round(t * 1e9))
            key = (kind, crane)
            ns = max(ns, last.get(key, ns - 1) + 1)
            last[key] = ns
            if kind == 0:
                msg = make_message(
                    ts, "HookLoadEstimate", ns, crane, crane=crane, hook_load=item.hook_load_N,
                    hook_load_sigma=item.hook_load_sigma_N, static_load=item.static_load_N,
                    dynamic_amplification=item.dynamic_amplification, plc_load=item.plc_load_N,
                    corrected_load=item.corrected_load_N,
                    pin_wire_force_corrected=list(item.pin_wire_force_corrected_N),
                    correction_factor=item.correction_factor, winch_mode=int(item.winch_mode),
                    sheaves_stuck=bool(item.sheaves_stuck), model_residual=item.model_residual_N,
                    status=int(item.status))
                bag.write(f"/crane/{crane}/hook_load", ns, msg)
            else:
                msg = make_message(ts, "HookLoadAlarm", ns, crane, crane=crane,
                                   level=int(item.level), code=item.code, message=item.message,
                                   value=float(item.value), limit=float(item.limit))
                bag.write(f"/crane/{crane}/alarm", ns, msg)


def _print(summary: dict) -> None:
    rtf = summary["real_time_factor"]
    print(f"{summary['bag']}: {summary['duration_s']:.0f} s replayed in {summary['wall_s']:.1f} s"
          + (f" ({rtf:.0f}x real time)" if rtf else "") + f", {summary['ticks']} ticks")
    for crane, c in summary["cranes"].items():
        line = (f"  {crane}: static load {c['static_load_t']:.1f} t, mean hook load "
                f"{c['hook_load_mean_t']:.1f} t, mean PLC reading {c['plc_load_mean_t']:.1f} t")
        print(line)
        e = c["errors"]
        if e:
            print(f"      vs truth: estimate RMS error {e['hook_load_rms_percent']:.2f} %, "
                  f"PLC reading RMS error {e['plc_load_rms_percent']:.2f} %, dynamic std ratio "
                  f"{e['dynamic_std_ratio']:.2f}")
        fr = c.get("friction")
        if fr:
            print(f"      sheave friction {fr['state']}: mu_kin {fr['mu_kin']:.4f} "
                  f"(x{fr['scale']:.3f} of the config's, +-{fr['scale_sigma_percent']:.1f} %) "
                  f"from {fr['operations']} operations, {fr['load_changes']} load changes")
    if summary.get("params_out"):
        print(f"  learned parameters written to {summary['params_out']}")
    inputs = summary.get("inputs", {})
    for topic, n in inputs.get("receive_time_stamped", {}).items():
        print(f"  {topic}: {n} messages without a header stamp, stamped with their log time")
    for topic, issue in inputs.get("adapter_issues", {}).items():
        print(f"  {topic}: {issue['count']} messages with a problem, the last: {issue['last']}")
    print(f"  alarms: {len(summary['alarms'])}")
    for a in summary["alarms"][:20]:
        print(f"    t={a['t_s']:8.1f} s {a['crane']} {a['code']} level {a['level']}: {a['message']}")


def _plot(path: str, result, truth, g: float) -> None:
    from hoist_estimator.io.figures import pyplot, save_figure

    plt = pyplot()

    cranes = list(result.estimates)
    fig, axes = plt.subplots(len(cranes), 1, figsize=(12, 3.6 * len(cranes)), squeeze=False)
    for ax, crane in zip(axes[:, 0], cranes):
        e = result.estimates[crane]
        t = e["t_s"]
        if truth is not None:
            try:
                tr = truth.truth_of(crane)
                ax.plot(tr.t_s, tr.hook_load_N / g / 1e3, color="k", lw=1.2, label="true hook load")
            except KeyError:
                pass
        ax.plot(t, e["plc_load_N"] / g / 1e3, color="tab:red", lw=0.8, alpha=0.8,
                label="PLC reading (constant C_f)")
        ax.plot(t, e["hook_load_N"] / g / 1e3, color="tab:blue", lw=0.9, label="estimate")
        ax.plot(t, e["static_load_N"] / g / 1e3, color="tab:green", lw=1.2, ls="--",
                label="estimated static load")
        ax.set_ylabel("hook load [t]")
        ax.set_title(f"crane {crane}")
        ax.grid(alpha=0.3)
        ax.legend(loc="lower right", fontsize=8)
    axes[-1, 0].set_xlabel("time [s]")
    fig.tight_layout()
    save_figure(fig, path, dpi=100)
