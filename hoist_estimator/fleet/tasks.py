"""One bag's task in a batch: the serial command's own entry point, run on that bag.

A task is a plain, picklable record (what dask sends to a worker): the command, the bag, the
folder for its outputs, and the options the user gave as the command's parsed options
(``argparse`` dests and values). :func:`run_bag` builds the command's namespace from them,
sets the per-bag output paths, runs the module's ``run(args)`` with ``--json`` and keeps what
it printed: the summary (``summary.json``, exactly the serial command's JSON) and its stderr
(``log.txt``). A bag that fails is an outcome with ``status == "failed"`` and the one-line
reason; it never raises, so the other bags go on.
"""
from __future__ import annotations

import argparse
import contextlib
import importlib
import io
import json
import math
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path

__all__ = ["COMMANDS", "OUTPUT_OPTIONS", "BagTask", "BagOutcome", "bag_options", "run_bag"]

#: The commands a batch runs, each the module ``hoist_estimator.cli.<name>``.
COMMANDS = ("replay", "calibrate", "diagnose")

#: Options of each command that name an output path: a batch sets them per bag (a user's
#: value is refused; the output goes into the bag's folder under these names).
OUTPUT_OPTIONS = {
    "replay": {"out": "estimates", "params_out": "params.yaml", "plot": "lift.png"},
    "calibrate": {"params_out": "params.yaml"},
    "diagnose": {"report": "report", "params_out": "params.yaml"},
}

#: The commands print to stdout and stderr; one task at a time per process keeps each bag's
#: output its own (a worker's threads would share them). The model is CPU-bound Python and
#: numba holding the GIL, so a worker's second thread would not add speed anyway.
_ONE_AT_A_TIME = threading.Lock()


@dataclass(frozen=True)
class BagTask:
    """What a worker needs for one bag.

    Attributes
    ----------
    command : one of :data:`COMMANDS`
    bag : path of the bag (as the user named it, or as found in a folder)
    name : the bag's folder name in the batch's outputs
    out_dir : the bag's output folder (created by the task)
    options : the command's options (argparse dests -> values), without the bag and the
        output paths
    outputs : which output options to set (names of :data:`OUTPUT_OPTIONS` of the command)
    """

    command: str
    bag: str
    name: str
    out_dir: str
    options: dict = field(default_factory=dict)
    outputs: tuple[str, ...] = ()


@dataclass
class BagOutcome:
    """What came of one bag.

    Attributes
    ----------
    name, bag, command : as the task
    status : "ok" or "failed"
    reason : the one-line reason of a failure ("" when ok)
    start_ns : the lift's date (the bag's first message time [ns]), None if unreadable
    wall_s : time the task took [s]
    summary : the command's JSON summary (None when failed)
    params : per crane ``{mu_kin, mu_stat, log_sigma, operations}`` from the parameters file
        the task wrote (replay, calibrate), else {}
    outputs : the files and folders written for the bag (paths relative to its folder)
    """

    name: str
    bag: str
    command: str
    status: str
    reason: str = ""
    start_ns: int | None = None
    wall_s: float = 0.0
    summary: dict | None = None
    params: dict = field(default_factory=dict)
    outputs: list[str] = field(default_factory=list)


def bag_options(command: str, *, plots: bool = False, reports: bool = False,
                no_fit: bool = False) -> tuple[str, ...]:
    """The output options a task sets for ``command``: replay always writes its estimates and
    the friction it learned (and ``lift.png`` with ``plots``), calibrate its fitted friction
    (unless ``no_fit``), diagnose its report folder with ``reports``."""
    if command == "replay":
        return ("out", "params_out") + (("plot",) if plots else ())
    if command == "calibrate":
        return () if no_fit else ("params_out",)
    if command == "diagnose":
        return ("report",) if reports else ()
    raise ValueError(f"unknown batch command {command!r}")


def _one_line(err: BaseException) -> str:
    text = " ".join(str(err).split())
    return text or type(err).__name__


def _read_params(path: Path) -> dict:
    from hoist_estimator.estimation.crane_parameters import load_parameters

    params = load_parameters(path)
    return {c: {"mu_kin": f.mu_kin, "mu_stat": f.mu_stat, "log_sigma": f.log_sigma,
                "operations": f.operations} for c, f in params.friction.items()}


def _relative_paths(summary: dict, folder: Path) -> dict:
    """The summary's top-level paths inside the bag's folder (``params_out``, ``report``) as
    relative to it: the folder is renamed into place when the batch is complete."""
    prefix = str(folder) + "/"
    return {k: (v[len(prefix):] if isinstance(v, str) and v.startswith(prefix) else v)
            for k, v in summary.items()}


def run_bag(task: BagTask) -> BagOutcome:
    """Run ``task.command`` on ``task.bag`` as the serial command runs it; never raises.

    The command's ``run(args)`` gets the options given, ``bag``, ``json=True`` and the output
    paths inside ``task.out_dir``; its stdout (the JSON summary) is parsed and written to
    ``summary.json`` (paths of its outputs relative to the bag's folder), its stderr to
    ``log.txt``.
    """
    from hoist_estimator.errors import HoistEstimatorError

    t0 = time.perf_counter()
    out = BagOutcome(task.name, task.bag, task.command, "failed")
    folder = Path(task.out_dir)
    with _ONE_AT_A_TIME:
        stdout, stderr = io.StringIO(), io.StringIO()
        try:
            folder.mkdir(parents=True, exist_ok=True)
            try:
                from hoist_estimator.fleet.bags import lift_start_ns

                out.start_ns = lift_start_ns(task.bag)
            except HoistEstimatorError:
                out.start_ns = None  # the command says why, below
            module = importlib.import_module(f"hoist_estimator.cli.{task.command}")
            args = argparse.Namespace(**task.options)
            args.bag = str(task.bag)
            args.json = True
            for opt in task.outputs:
                setattr(args, opt, str(folder / OUTPUT_OPTIONS[task.command][opt]))
            with contextlib.redirect_stdout(stdout), contextlib.redirect_stderr(stderr):
                code = module.run(args)
            if code:
                raise RuntimeError(f"{task.command} ended with exit status {code}")
            out.summary = _relative_paths(json.loads(stdout.getvalue()), folder)
            (folder / "summary.json").write_text(
                json.dumps(out.summary, indent=2) + "\n", encoding="utf-8")
            out.outputs.append("summary.json")
            for opt in task.outputs:
                rel = OUTPUT_OPTIONS[task.command][opt]
                if (folder / rel).exists():
                    out.outputs.append(rel)
            if "params_out" in task.outputs and (folder / "params.yaml").is_file():
                out.params = _read_params(folder / "params.yaml")
            out.status = "ok"
        except HoistEstimatorError as err:
            out.reason = _one_line(err)
        except Exception as err:  # noqa: BLE001 - a bug on one bag must not stop the others
            out.reason = f"{type(err).__name__}: {_one_line(err)}"
        finally:
            log = stderr.getvalue()
            if out.status != "ok":
                log += f"{task.command} {task.bag}: error: {out.reason}\n"
            with contextlib.suppress(OSError):
                (folder / "log.txt").write_text(log, encoding="utf-8")
                out.outputs.append("log.txt")
    out.wall_s = time.perf_counter() - t0
    return out


def finite_or_none(x):
    """A finite float, else None (for tables)."""
    if isinstance(x, (int, float)) and not isinstance(x, bool):
        return float(x) if math.isfinite(x) else None
    return x
