"""``hoist-estimator batch``: replay, calibrate or diagnose many bags on dask.distributed."""
from __future__ import annotations

import argparse
import importlib
import json
import os
import sys
import time
from pathlib import Path

NAME = "batch"
HELP = "replay, calibrate or diagnose many bags at once on dask.distributed"
DESCRIPTION = """\
Run one command (replay, calibrate, diagnose) over every bag named, each bag a task on a
dask.distributed cluster, and collect one results table. A BAG_OR_DIR is a bag (a rosbag2
folder, a .mcap or .db3 file) or a folder searched for bags. Each task calls the serial
command itself with the options given (every option of `hoist-estimator COMMAND` except its
output paths works here, e.g. --config, --cranes, --plant, --params), so each bag's results
are what the serial command gives for it.

Cluster: a LocalCluster of --workers processes (default: one per core) with one thread each,
or --scheduler ADDRESS (tcp://host:8786) for a running cluster (its workers need this package
installed, one thread each (`dask worker ADDRESS --nthreads 1`), and the bags and --out-dir on
a file system they see). dask's progress bar goes to stderr on a terminal, else one line per
bag as it ends.

Outputs, in --out-dir (new, empty, or a batch folder written before, which --overwrite
replaces once the new one is complete; anything else is refused):
  results.csv            one row per bag and crane (diagnose: per bag): name, bag, status
                         (ok/failed), reason, lift_start_utc (the bag's first message), wall_s,
                         crane and the command's numbers (results.parquet too with --parquet)
  bags/<name>/           per bag: summary.json (the command's --json output), log.txt (its
                         stderr), and replay: estimates/ (the --out bag), params.yaml (what it
                         learned), lift.png (--plots); calibrate: params.yaml (the fitted
                         friction); diagnose: report/ (--reports)
  friction_trend.csv     calibrate: per crane, the fitted mu_kin (1-sigma mu_kin_sigma from the
  friction_trend.png     calibration) against the lift date, and the change since the first lift
  batch.json             the command, the bags, counts, the trend's slope per crane

A bag that fails (unreadable, wrong cranes, a fit that fails) is a row with status failed and
its one-line reason; the other bags go on. Exit status: 0 every bag ok, 1 a bag failed or bad
input (one line on stderr), 2 usage.

examples:
  hoist-estimator batch replay season/ --out-dir season_replay
  hoist-estimator batch calibrate season/ --out-dir season_friction --workers 2
  hoist-estimator batch calibrate a.mcap b.mcap --crane ps --out-dir ps_friction --overwrite
  hoist-estimator batch diagnose season/ --out-dir diag --reports --scheduler tcp://10.0.0.5:8786
"""

#: File marking a folder as a batch's output (what --overwrite may replace).
BATCH_MARKER = ".hoist_estimator_batch"

#: Options of the serial commands that batch does not take (it runs offline, on many bags).
_REFUSED = {"replay": ("live", "rate")}

#: Options batch adds to the serial command's (not passed on to it).
_BATCH_DESTS = ("out_dir", "workers", "scheduler", "parquet", "plots", "reports")


def add_arguments(p: argparse.ArgumentParser) -> None:
    from hoist_estimator.fleet.tasks import COMMANDS, OUTPUT_OPTIONS

    sub = p.add_subparsers(dest="batch_command", metavar="COMMAND")
    sub.required = True
    for name in COMMANDS:
        module = importlib.import_module(f"hoist_estimator.cli.{name}")
        sp = sub.add_parser(name, help=f"{module.HELP}, for each bag",
                            description=f"`{name}` for each bag (options as `hoist-estimator "
                                        f"{name}`; see `hoist-estimator batch --help`)",
                            formatter_class=argparse.RawDescriptionHelpFormatter)
        module.add_arguments(sp)
        have = set()
        for action in sp._actions:
            have.update(action.option_strings)
            if action.dest == "bag":
                action.nargs = "+"
                action.metavar = "BAG_OR_DIR"
                action.help = "bags (rosbag2 folders, .mcap or .db3 files) or folders of bags"
            elif action.dest in OUTPUT_OPTIONS[name] or action.dest in _REFUSED.get(name, ()):
                action.help = argparse.SUPPRESS  # set per bag by batch, or not for batch
            elif action.dest == "json":
                action.help = "print the results table as JSON (one document)"
            elif action.dest == "overwrite":
                action.help = "replace an existing --out-dir (only a batch output folder)"
        sp.add_argument("--out-dir", required=True, metavar="DIR",
                        help="folder for the results table and each bag's outputs")
        sp.add_argument("--workers", type=int, default=None, metavar="N",
                        help="worker processes of the LocalCluster (default: one per core)")
        sp.add_argument("--scheduler", default=None, metavar="ADDRESS",
                        help="run on this dask scheduler (e.g. tcp://host:8786) instead of a "
                             "LocalCluster")
        sp.add_argument("--parquet", action="store_true",
                        help="also write results.parquet (needs pyarrow)")
        if "--overwrite" not in have:
            sp.add_argument("--overwrite", action="store_true",
                            help="replace an existing --out-dir (only a batch output folder)")
        if name == "replay":
            sp.add_argument("--plots", action="store_true", help="a lift.png per bag")
        if name == "diagnose":
            sp.add_argument("--reports", action="store_true",
                            help="a Markdown report with figures per bag (bags/<name>/report)")


def _check_options(args: argparse.Namespace, command: str) -> None:
    from hoist_estimator.errors import InputError
    from hoist_estimator.fleet.tasks import OUTPUT_OPTIONS

    for dest, rel in OUTPUT_OPTIONS[command].items():
        if getattr(args, dest, None) is not None:
            raise InputError(f"--{dest.replace('_', '-')}: batch writes each bag's outputs "
                             f"itself (into --out-dir, bags/<name>/{rel})")
    for dest in _REFUSED.get(command, ()):
        if dest == "live" and getattr(args, "live", False):
            raise InputError("--live: batch runs offline; play one bag live with "
                             "`hoist-estimator replay BAG --live`")
    if args.workers is not None and args.scheduler is not None:
        raise InputError("--workers is for the LocalCluster; a --scheduler's cluster has its "
                         "own workers")
    if args.workers is not None and not 1 <= args.workers <= 256:
        raise InputError(f"--workers must be in [1, 256], got {args.workers}")
    if args.parquet:
        from hoist_estimator.fleet.table import parquet_available

        if not parquet_available():
            raise InputError("--parquet needs pyarrow (pip install pyarrow); results.csv is "
                             "written without it")


def _check_out_dir(path: str, overwrite: bool, inputs) -> None:
    """New, an empty folder, or (with --overwrite) a batch folder written before."""
    from hoist_estimator.errors import InputError
    from hoist_estimator.io.outputs import check_not_an_input, check_writable_parent

    check_not_an_input(path, inputs, "--out-dir")
    p = Path(path)
    if p.is_symlink() or (p.exists() and not p.is_dir()):
        raise InputError(f"--out-dir {path} is not a folder; not replacing it")
    if p.is_dir() and any(p.iterdir()):
        if not (p / BATCH_MARKER).is_file():
            raise InputError(f"--out-dir {path} holds files and is not a batch output folder; "
                             "choose a new or empty folder")
        if not overwrite:
            raise InputError(f"--out-dir {path} exists already (use --overwrite to replace it)")
    check_writable_parent(path, "--out-dir")


def run(args: argparse.Namespace) -> int:
    from hoist_estimator.errors import InputError
    from hoist_estimator.fleet.bags import bag_names, find_bags
    from hoist_estimator.fleet.schedule import cluster_client, run_tasks
    from hoist_estimator.fleet.tasks import BagTask, bag_options
    from hoist_estimator.io.outputs import make_staging, remove_staging

    command = args.batch_command
    _check_options(args, command)
    bags = find_bags(args.bag)
    names = bag_names(bags)
    target = Path(args.out_dir)
    _check_out_dir(args.out_dir, args.overwrite,
                   [*bags, getattr(args, "config", None), getattr(args, "params", None)])
    outputs = bag_options(command, plots=getattr(args, "plots", False),
                          reports=getattr(args, "reports", False),
                          no_fit=getattr(args, "no_fit", False))
    options = {k: v for k, v in vars(args).items()
               if k not in ("_run", "command", "batch_command", "bag", "json", *_BATCH_DESTS)}
    t0 = time.perf_counter()
    staging = make_staging(target.parent if str(target.parent) else ".", target.name, ".batch")
    try:
        built = staging / target.name
        built.mkdir()
        tasks = [BagTask(command, str(b), n, str((built / "bags" / n).resolve()), options,
                         outputs) for b, n in zip(bags, names)]
        tty = sys.stderr.isatty()

        def done(i: int, o) -> None:
            if tty:
                return
            what = "ok" if o.status == "ok" else f"failed: {o.reason}"
            print(f"  [{i + 1}/{len(tasks)}] {o.name}: {what} ({o.wall_s:.1f} s)",
                  file=sys.stderr, flush=True)

        where = args.scheduler or f"a LocalCluster of {args.workers or os.cpu_count()} workers"
        print(f"batch {command}: {len(tasks)} bags on {where}", file=sys.stderr, flush=True)
        with cluster_client(args.workers, args.scheduler) as client:
            n_workers = len(client.scheduler_info().get("workers", {}))
            outcomes = run_tasks(client, tasks, bar=tty, on_done=done)
        summary = _write_results(built, command, outcomes, args.parquet)
        summary.update({"workers": n_workers, "scheduler": args.scheduler,
                        "wall_s": time.perf_counter() - t0})
        (built / "batch.json").write_text(json.dumps(summary, indent=2, allow_nan=False) + "\n",
                                          encoding="utf-8")
        (built / BATCH_MARKER).write_text(json.dumps({"command": command}) + "\n",
                                          encoding="utf-8")
        _install(built, target, staging)
    finally:
        remove_staging(staging)
    failed = [o for o in outcomes if o.status != "ok"]
    if args.json:
        json.dump(_json_ready(summary["rows"]), sys.stdout, indent=2, allow_nan=False)
        print()
    else:
        _print(summary, target)
    if failed:
        print(f"hoist-estimator batch {command}: {len(failed)} of {len(outcomes)} bags failed "
              f"(first: {failed[0].name}: {failed[0].reason})", file=sys.stderr)
        return 1
    if not outcomes:
        raise InputError("no bag given")
    return 0


def _json_ready(x):
    import math

    if isinstance(x, dict):
        return {k: _json_ready(v) for k, v in x.items()}
    if isinstance(x, list):
        return [_json_ready(v) for v in x]
    if isinstance(x, float) and not math.isfinite(x):
        return None
    return x


def _write_results(folder: Path, command: str, outcomes, parquet: bool) -> dict:
    from hoist_estimator.fleet.table import BAG_COLUMNS, COLUMNS, result_rows, write_table

    rows = result_rows(command, outcomes)
    write_table(rows, BAG_COLUMNS + COLUMNS[command], folder / "results.csv", parquet=parquet)
    summary = {"command": command, "bags": len(outcomes),
               "ok": sum(o.status == "ok" for o in outcomes),
               "failed": [{"name": o.name, "bag": o.bag, "reason": o.reason}
                          for o in outcomes if o.status != "ok"],
               "rows": rows}
    if command == "calibrate":
        from hoist_estimator.fleet.trend import (friction_trend, plot_trend, trend_summary,
                                                 write_trend)

        trend = friction_trend(rows)
        write_trend(trend, folder / "friction_trend.csv", parquet=parquet)
        plot_trend(trend, folder / "friction_trend.png")
        summary["friction_trend"] = trend_summary(trend)
    return _json_ready(summary)


def _install(built: Path, target: Path, staging: Path) -> None:
    """Rename the finished folder into place; an old batch folder (or an empty one) goes into
    the staging folder, removed with it."""
    if target.exists():
        os.replace(target, staging / f"{target.name}.old")
    os.replace(built, target)


def _print(summary: dict, target: Path) -> None:
    print(f"batch {summary['command']}: {summary['ok']} of {summary['bags']} bags ok, "
          f"{summary['wall_s']:.1f} s on {summary['workers']} workers; results in "
          f"{target / 'results.csv'}")
    for f in summary["failed"]:
        print(f"  failed: {f['name']} ({f['bag']}): {f['reason']}")
    for crane, t in (summary.get("friction_trend") or {}).items():
        slope = t["slope_percent_per_30_days"]
        print(f"  friction trend {crane}: {t['lifts']} lifts, mu_kin {t['first_mu_kin']:.4f} -> "
              f"{t['last_mu_kin']:.4f}" + ("" if slope is None else
                                          f" ({slope:+.1f} % per 30 days)"))
