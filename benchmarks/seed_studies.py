"""The loop of a study over seeded random cases: run them on a process pool with progress, and
write the results (``results/<name>.json``) and their table (``results/<name>.md``)."""
from __future__ import annotations

import argparse
import json
import sys
import time
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

RESULTS = Path(__file__).resolve().parent / "results"


def study_arguments(doc: str, first_seed: int, cases: int) -> argparse.ArgumentParser:
    """The parser every seeded study starts from: --cases, --first-seed, --jobs."""
    ap = argparse.ArgumentParser(description=doc.split("\n\n")[0])
    ap.add_argument("--cases", type=int, default=cases)
    ap.add_argument("--first-seed", type=int, default=first_seed)
    ap.add_argument("--jobs", type=int, default=2)
    return ap


def run_cases(run_case: Callable[..., dict], cases: Sequence[dict], jobs: int,
              *args: Sequence) -> tuple[list[dict], float]:
    """``run_case(case, *per-case args)`` for every case on ``jobs`` processes, in order, a
    progress line per case on stderr; the results and the wall time [s]."""
    results = []
    t0 = time.perf_counter()
    with ProcessPoolExecutor(jobs) as pool:
        for r in pool.map(run_case, cases, *args):
            results.append(r)
            print(f"[{len(results)}/{len(cases)}] seed {r['seed']} "
                  f"({time.perf_counter() - t0:.0f} s)", file=sys.stderr, flush=True)
    return results, time.perf_counter() - t0


def write_study(name: str, title: str, results: list[dict], table: str, first_seed: int,
                seconds: float) -> None:
    """``results/<name>.json`` and ``results/<name>.md`` (``# title (n cases, seeds a-b, t s)``
    over the table), and the table on stdout."""
    RESULTS.mkdir(exist_ok=True)
    (RESULTS / f"{name}.json").write_text(json.dumps(results, indent=1))
    n = len(results)
    (RESULTS / f"{name}.md").write_text(
        f"# {title} ({n} cases, seeds {first_seed}-{first_seed + n - 1}, {seconds:.0f} s)\n\n"
        f"{table}")
    print(table)
