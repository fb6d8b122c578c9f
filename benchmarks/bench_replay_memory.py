"""Benchmark: the ``replay`` command's peak memory against the bag's length.

Bags of a dual lift with winch operations (the soak's chunks: one coupled model run chunk
after chunk, each with its own sea state and operations, ``soak.produce``; the shorter bags
are the first chunks of the longer) of ``--minutes`` each (default 10, 60 and 240), written
chunk by chunk. Each is replayed by ``hoist-estimator replay BAG --json --out OUT`` in a
process of its own; its peak resident memory (``ru_maxrss`` of the child, as ``/usr/bin/time
-v`` reports it) and wall time are measured. With ``--baseline PATH`` the same bags are also
replayed by the package found at ``PATH`` (e.g. a checkout of an earlier commit), in the same
run. With ``--bags DIR`` the bags are kept in ``DIR`` (``lift_<minutes>min_seed<seed>``) and
a bag already there is reused (written first under a temporary name, so a bag there is
complete).

The numba kernels are compiled and cached before the first measured replay (one unmeasured
replay of the first bag per package), and each row lists the kernels' files a measured
replay compiled (``numba_compiled``: the cache files it wrote; a warning is printed). A source
file changed while the benchmark runs makes its kernels compile again, and the compiler's
memory (tens of MB: 404 MB instead of 246 MB for all of them) then shows in that row's peak.

Writes ``benchmarks/results/replay_memory.json`` and prints a table; names the machine.

    .venv/bin/python benchmarks/bench_replay_memory.py [--minutes 10 60 240] [--baseline DIR]
        [--bags DIR]
"""
from __future__ import annotations

import argparse
import contextlib
import heapq
import json
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

try:
    from benchmarks.machine import machine
    from benchmarks.soak import chunk_plan, produce
except ImportError:  # run as a script from benchmarks/
    from machine import machine
    from soak import chunk_plan, produce

RESULTS = Path(__file__).resolve().parent / "results"
CHUNK_MIN = 10.0


class _Writer:
    """A queue for ``soak.produce`` that writes each chunk's recording into one bag."""

    def __init__(self, bag) -> None:
        from hoist_estimator.io.typestore import build_typestore

        self.bag = bag
        self.ts = build_typestore()
        self.topics = False
        self.error = None

    def put(self, item) -> None:
        from hoist_estimator.io.recording_bag import _streams, pin_topic, state_topic, \
            truth_topic, MRU_TOPIC

        if item is None:
            return
        if "error" in item:
            self.error = item["error"]
            return
        rec = item["recording"]
        if not self.topics:
            self.bag.add_topic(MRU_TOPIC, "VesselMotion", qos="sensor")
            for crane in rec.cranes:
                self.bag.add_topic(pin_topic(crane), "LoadPin", qos="sensor")
                self.bag.add_topic(state_topic(crane), "CraneState", qos="sensor")
                self.bag.add_topic(truth_topic(crane), "HookLoadEstimate", qos="reliable")
            self.topics = True
        for tn, _, topic, msg in heapq.merge(*_streams(rec, self.ts),
                                             key=lambda x: (x[0], x[1])):
            self.bag.write(topic, tn, msg)


def make_bag(path: Path, minutes: float, seed: int) -> float:
    """Write the lift bag of ``minutes``; returns the wall time [s]."""
    from hoist_estimator.io.bags import BagWriter

    t0 = time.perf_counter()
    plan = chunk_plan(minutes / 60.0, min(CHUNK_MIN, minutes), seed)
    with BagWriter(path, storage="mcap") as bag:
        w = _Writer(bag)
        produce(plan, w)
        if w.error:
            raise RuntimeError(w.error)
    return time.perf_counter() - t0


def cached_bag(bags: Path, minutes: float, seed: int) -> tuple[Path, float]:
    """The bag of ``minutes`` in the folder ``bags``, written if it is not there yet; the bag
    and the wall time of writing it [s] (0 when reused)."""
    bag = bags / f"lift_{minutes:g}min_seed{seed}"
    if bag.exists():
        return bag, 0.0
    bags.mkdir(parents=True, exist_ok=True)
    part = bags / (bag.name + ".writing")
    subprocess.run(["rm", "-rf", str(part)], check=False)
    part.mkdir()
    t_make = make_bag(part / bag.name, minutes, seed)
    os.replace(part / bag.name, bag)
    part.rmdir()
    return bag, t_make


def replay_peak(bag: Path, out: Path, pythonpath: str | None) -> dict:
    """Run ``replay BAG --json --out OUT`` in a child; its peak RSS [MB] and wall [s]."""
    env = dict(os.environ)
    if pythonpath:
        env["PYTHONPATH"] = pythonpath + os.pathsep + env.get("PYTHONPATH", "")
    t0 = time.perf_counter()
    bag, out = Path(bag).resolve(), Path(out).resolve()
    proc = subprocess.Popen([sys.executable, "-m", "hoist_estimator.cli", "replay", str(bag),
                             "--json", "--out", str(out), "--overwrite"], env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            # not the caller's folder: ``-m`` puts it first on sys.path, before
                            # PYTHONPATH (a baseline run from a checkout would import the
                            # checkout's package)
                            cwd=str(out.parent))
    stdout, stderr = proc.communicate()
    wall = time.perf_counter() - t0
    if proc.returncode != 0:
        raise RuntimeError(f"replay failed: {stderr.decode()[-2000:]}")
    summary = json.loads(stdout)
    # the largest peak of the terminated children: this helper process has only this one
    # (see measure)
    peak = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024.0
    return {"wall_s": wall, "peak_rss_mb": peak,
            "real_time_factor": summary["real_time_factor"],
            "duration_s": summary["duration_s"], "ticks": summary["ticks"]}


def _measure_one(bag: str, out: str, pythonpath: str | None) -> None:
    """(In a fresh helper process, so that RUSAGE_CHILDREN is this replay's alone.)"""
    print(json.dumps(replay_peak(Path(bag), Path(out), pythonpath)))


def _numba_cache(pythonpath: str | None) -> dict[str, tuple[int, int]]:
    """The numba cache files (``*.nbi``, ``*.nbc``) of the package replayed (the one in
    ``pythonpath``, else the installed one) with their (mtime [ns], size)."""
    if os.environ.get("NUMBA_CACHE_DIR"):
        root = Path(os.environ["NUMBA_CACHE_DIR"])
    elif pythonpath:
        root = Path(pythonpath) / "hoist_estimator"
    else:
        import importlib.util

        root = Path(importlib.util.find_spec("hoist_estimator").origin).parent
    files = {}
    for ext in ("nbi", "nbc"):
        for f in root.rglob(f"*.{ext}"):
            with contextlib.suppress(OSError):
                st = f.stat()
                files[str(f)] = (st.st_mtime_ns, st.st_size)
    return files


def measure(bag: Path, out: Path, pythonpath: str | None) -> dict:
    """One replay in a fresh helper process (:func:`replay_peak`); ``numba_compiled`` lists
    the numba cache files it wrote: kernels compiled instead of loaded (a source file changed
    since the cache was written), which adds the compiler's memory (tens of MB) to the peak."""
    before = _numba_cache(pythonpath)
    res = subprocess.run([sys.executable, __file__, "--measure-one", str(bag), str(out),
                          pythonpath or ""], capture_output=True, text=True, check=False)
    if res.returncode != 0:
        raise RuntimeError(res.stderr[-2000:])
    row = json.loads(res.stdout.strip().splitlines()[-1])
    after = _numba_cache(pythonpath)
    row["numba_compiled"] = sorted({Path(f).name.split(".")[0] for f, st in after.items()
                                    if before.get(f) != st})
    return row


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--minutes", type=float, nargs="+", default=[10.0, 60.0, 240.0])
    ap.add_argument("--seed", type=int, default=7)
    ap.add_argument("--baseline", default=None, metavar="DIR",
                    help="also replay with the package in DIR (put first on PYTHONPATH)")
    ap.add_argument("--bags", default=None, metavar="DIR",
                    help="keep the bags in DIR and reuse those already there")
    ap.add_argument("--measure-one", nargs=3, metavar=("BAG", "OUT", "PYTHONPATH"),
                    help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.measure_one:
        bag, out, pp = args.measure_one
        _measure_one(bag, out, pp or None)
        return 0
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for minutes in args.minutes:
            if args.bags:
                bag, t_make = cached_bag(Path(args.bags), minutes, args.seed)
            else:
                bag = Path(tmp) / f"lift_{minutes:g}min"
                t_make = make_bag(bag, minutes, args.seed)
            row = {"minutes": minutes, "make_bag_s": t_make,
                   "load_before": os.getloadavg()[0]}
            if not rows:   # unmeasured: the numba kernels cached before the first measure
                measure(bag, Path(tmp) / "est", None)
                if args.baseline:
                    measure(bag, Path(tmp) / "est_base", args.baseline)
            row["replay"] = measure(bag, Path(tmp) / "est", None)
            if args.baseline:
                row["baseline"] = measure(bag, Path(tmp) / "est_base", args.baseline)
            for key in ("replay", "baseline"):
                if row.get(key, {}).get("numba_compiled"):
                    print(f"warning: {minutes:g} min {key}: numba kernels compiled during the "
                          f"run ({', '.join(row[key]['numba_compiled'])}): its peak includes "
                          "the compiler's memory", file=sys.stderr)
            row["load_after"] = os.getloadavg()[0]
            rows.append(row)
            print(json.dumps(row), flush=True)
            if not args.bags:
                for p in bag.parent.glob(bag.name + "*"):
                    subprocess.run(["rm", "-rf", str(p)], check=False)
    first = rows[0]["replay"]["peak_rss_mb"]
    out = {"machine": machine(), "rows": rows,
           "peak_rss_growth_percent": {f"{r['minutes']:g}": 100.0 * (
               r["replay"]["peak_rss_mb"] / first - 1.0) for r in rows}}
    if args.baseline:
        b0 = rows[0]["baseline"]["peak_rss_mb"]
        out["baseline_peak_rss_growth_percent"] = {f"{r['minutes']:g}": 100.0 * (
            r["baseline"]["peak_rss_mb"] / b0 - 1.0) for r in rows}
    RESULTS.mkdir(exist_ok=True)
    (RESULTS / "replay_memory.json").write_text(json.dumps(out, indent=2) + "\n")
    m = out["machine"]
    print(f"machine: {m['cpu_model']}, {m['cpu_count']} cpus, {m['platform']}")
    print("minutes | peak RSS MB (growth) | replay x real time"
          + (" | baseline peak RSS MB (growth) | baseline x" if args.baseline else ""))
    for r in rows:
        k = f"{r['minutes']:g}"
        line = (f"{k:>7} | {r['replay']['peak_rss_mb']:.0f} "
                f"({out['peak_rss_growth_percent'][k]:+.1f} %) | "
                f"{r['replay']['real_time_factor']:.0f}")
        if args.baseline:
            line += (f" | {r['baseline']['peak_rss_mb']:.0f} "
                     f"({out['baseline_peak_rss_growth_percent'][k]:+.1f} %) | "
                     f"{r['baseline']['real_time_factor']:.0f}")
        print(line)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
