"""``hoist-estimator replay``: a bag through the estimator, offline or live onto DDS."""
from __future__ import annotations

import argparse
import json
import math
import sys
from dataclasses import dataclass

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
    from hoist_estimator.cli._checks import lift_cranes
    from hoist_estimator.io.config import load_config
    from hoist_estimator.io.outputs import check_bag_output, check_file_output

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
    run = _replay_bag(args, cfg, cranes, topic_map(args.topics, cfg), learned)
    est, sums, duration, wall, meta = run.est, run.sums, run.duration_s, run.wall_s, run.meta
    errors = sums.errors()
    g = cfg.gravity_m_per_s2
    summary = {"bag": str(args.bag), "duration_s": float(duration), "ticks": est.ticks,
               "wall_s": wall, "real_time_factor": duration / wall if wall > 0 else None,
               "alarms": [{"t_s": a.t_s, "crane": a.crane, "level": int(a.level),
                           "code": a.code, "message": a.message} for a in run.alarms],
               "cranes": {}}
    for crane in sums.cranes:
        c = sums.crane_summary(crane)
        if c is None:
            continue
        summary["cranes"][crane] = {
            "static_load_t": float(c["static_load_N"] / g / 1000.0),
            "hook_load_mean_t": float(c["hook_load_mean_N"] / g / 1000.0),
            "plc_load_mean_t": float(c["plc_load_mean_N"] / g / 1000.0),
            "errors": errors.get(crane, {}),
        }
        fl = est.friction(crane)
        summary["cranes"][crane]["friction"] = {
            "mu_kin": fl.mu_kin, "mu_stat": fl.mu_stat, "scale": fl.scale,
            "scale_sigma_percent": 100.0 * fl.log_sigma, "state": fl.state,
            "operations": fl.operations, "load_changes": fl.load_changes}
    if "receive_time_stamped" in meta:  # read through the adapters (--topics)
        summary["inputs"] = {"receive_time_stamped": meta["receive_time_stamped"],
                             "adapter_issues": {t: {"count": n, "last": text} for t, (n, text)
                                                in meta["adapter_issues"].items()}}
    if args.params_out is not None:
        from hoist_estimator.estimation.crane_parameters import save_parameters

        save_parameters(args.params_out, est.learned_parameters("replay"))
        summary["params_out"] = str(args.params_out)
    if args.json:
        json.dump(summary, sys.stdout, indent=2)
        print()
    else:
        _print(summary)
    return 0


@dataclass
class _Run:
    """What :func:`_replay_bag` ran: the estimator after it, the summary
    (:class:`~hoist_estimator.estimation.replay.StreamSummary`), the bag's duration (its last
    pin stamp) and the wall time [s], the sample stream's ``meta`` and the alarms."""

    est: object
    sums: object
    duration_s: float
    wall_s: float
    meta: dict
    alarms: list


#: Points of the --plot figure's series (at least; decimated by halves above twice this).
PLOT_POINTS = 20000


def _replay_bag(args: argparse.Namespace, cfg, cranes, tmap, learned) -> _Run:
    """The bag through the estimator as it is read, the outputs written as they come.

    Memory does not grow with the bag: the samples are read in stamp order as they are
    needed (:class:`~hoist_estimator.io.recording_bag.SampleStream`), the estimates and alarms
    go to the --out bag in time order as they are made (:class:`_EstimatesOut`), and the
    summary, the errors against the truth and the figure's decimated series are summed up
    as they come (:class:`~hoist_estimator.estimation.replay.StreamSummary`). The checks of
    :mod:`~hoist_estimator.cli._checks` run on running counts and decide at the end, before
    any output is in place: the figure into a marked temporary file, the bag (built in its
    own staging folder, :class:`~hoist_estimator.io.bags.BagWriter`) closed, then the figure
    renamed into place; a failure anywhere leaves neither written.
    """
    import contextlib
    import os
    import time
    from pathlib import Path

    from hoist_estimator.cli._checks import RunningChecks
    from hoist_estimator.errors import InputError
    from hoist_estimator.estimation.coupled_plant import make_plant
    from hoist_estimator.estimation.records import PinSample
    from hoist_estimator.estimation.replay import StreamSummary, replay_stream
    from hoist_estimator.io.bags import open_bag
    from hoist_estimator.io.outputs import make_staging, remove_staging
    from hoist_estimator.io.recording_bag import SampleStream, TruthPoint

    stream = SampleStream(args.bag, include_truth=True, topics=tmap)
    checks = RunningChecks()
    model_cranes = [c for c in cfg.cranes if c in cranes]  # the model's order is the config's
    sums = StreamSummary(model_cranes, series_cap=PLOT_POINTS if args.plot else None,
                         truth_cranes=stream.truth_cranes)
    alarms: list = []
    last_pin = [0.0]
    tty = sys.stderr.isatty() and not args.json
    span = max(open_bag(args.bag, verify=False).duration_s, 1e-9) if tty else 1.0

    def samples():
        for x in stream:
            if isinstance(x, TruthPoint):   # the estimator never sees /truth
                sums.add_truth(*x)
                continue
            checks.observe(x)
            if isinstance(x, PinSample) and x.t_s > last_pin[0]:
                last_pin[0] = x.t_s
            yield x

    def progress(t_s: float) -> None:
        if tty:
            print(f"\r  replaying {100 * min(t_s / span, 1.0):5.1f} %", end="",
                  file=sys.stderr, flush=True)

    staging = None
    if args.plot:   # its folder first: a figure that cannot be written stops the run at once
        target = Path(args.plot)
        try:
            staging = make_staging(target.parent, target.name, ".plot")
        except OSError as err:
            raise InputError(f"--plot {args.plot}: cannot write it "
                             f"({err.strerror or err})") from None
    try:
        with contextlib.ExitStack() as stack:
            out = None
            if args.out:
                out = stack.enter_context(_EstimatesOut(args.out, model_cranes, args.overwrite))

            def on_output(o) -> None:
                sums.add_output(o)
                alarms.extend(o.alarms)
                if out is not None:
                    out.add(o, stream.t0_ns)

            t0 = time.perf_counter()
            try:
                plant = make_plant(cfg, model_cranes, args.plant)
                est = replay_stream(cfg, samples(), plant=plant, learned=learned,
                                    on_output=on_output, progress=progress)
            except InputError:
                raise
            except Exception:
                # a bag the checks refuse is reported as such, not by what it did to the model
                checks.finish(cfg, cranes, args.bag, args.cranes is not None)
                raise
            wall = time.perf_counter() - t0
            if tty:
                print(file=sys.stderr)
            checks.finish(cfg, cranes, args.bag, args.cranes is not None)
            sums.finish()
            if out is not None:
                out.flush(stream.t0_ns)
            if args.plot:
                try:
                    _plot(staging / Path(args.plot).name, sums, cfg.gravity_m_per_s2)
                except OSError as err:
                    raise InputError(f"--plot {args.plot}: cannot write it "
                                     f"({err.strerror or err})") from None
    except BaseException:
        remove_staging(staging)
        raise
    try:
        if staging is not None:
            os.replace(staging / Path(args.plot).name, args.plot)
    finally:
        remove_staging(staging)
    return _Run(est, sums, last_pin[0], wall, stream.meta, alarms)


class _EstimatesOut:
    """The --out bag: each crane's estimates (``/crane/<c>/hook_load``) and the alarms
    (``/crane/<c>/alarm``) written as they come, in time order (estimates before alarms at
    one time, the cranes in the model's order, the alarms in theirs), each topic's stamps
    strictly increasing. Items wait until no later output can come before them: a tick's
    estimates and alarms are never earlier than the last estimate."""

    def __init__(self, path: str, cranes, overwrite: bool) -> None:
        from hoist_estimator.io.bags import BagWriter
        from hoist_estimator.io.typestore import build_typestore

        self._ts = build_typestore()
        self._bag = BagWriter(path, storage="mcap", typestore=self._ts, overwrite=overwrite)
        self._cranes = {c: i for i, c in enumerate(cranes)}
        self._heap: list = []
        self._seq = 0
        self._last: dict = {}
        self._newest = float("-inf")

    def __enter__(self) -> _EstimatesOut:
        bag = self._bag.__enter__()
        for crane in self._cranes:
            bag.add_topic(f"/crane/{crane}/hook_load", "HookLoadEstimate", qos="reliable")
            bag.add_topic(f"/crane/{crane}/alarm", "HookLoadAlarm", qos="transient_local")
        return self

    def __exit__(self, *exc) -> bool:
        return self._bag.__exit__(*exc)

    def add(self, out, t0_ns: int) -> None:
        """Queue one process() output; write what can no longer be preceded."""
        import heapq

        for e in out.estimates:
            heapq.heappush(self._heap, (e.t_s, 0, self._cranes.get(e.crane, 0), self._seq,
                                        e.crane, e))
            self._seq += 1
            self._newest = max(self._newest, e.t_s)
        for a in out.alarms:
            heapq.heappush(self._heap, (a.t_s, 1, 0, self._seq, a.crane, a))
            self._seq += 1
        self._write(t0_ns, self._newest)

    def flush(self, t0_ns: int) -> None:
        """Write everything queued (after the replay)."""
        self._write(t0_ns, float("inf"))

    def _write(self, t0_ns: int, before: float) -> None:
        import heapq

        from hoist_estimator.io.typestore import make_message

        ts, bag, last = self._ts, self._bag, self._last
        while self._heap and (self._heap[0][0] < before or before == float("inf")):
            t, kind, _, _, crane, item = heapq.heappop(self._heap)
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


def _plot(path: str, sums, g: float) -> None:
    """The figure of the lift from the summary's decimated series (``PLOT_POINTS``)."""
    from hoist_estimator.io.figures import pyplot, save_figure

    plt = pyplot()

    cranes = list(sums.cranes)
    fig, axes = plt.subplots(len(cranes), 1, figsize=(12, 3.6 * len(cranes)), squeeze=False)
    for ax, crane in zip(axes[:, 0], cranes):
        e, truth = sums.series(crane)
        t = e["t_s"]
        if truth is not None:
            ax.plot(truth[0], truth[1] / g / 1e3, color="k", lw=1.2, label="true hook load")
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
