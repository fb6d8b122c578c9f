"""CPU of the estimator node's process with and without the view attached (run by hand).

usage: .venv/bin/python -m tests.view.measure_node_cpu [BAG] [--window S]

The node (both cranes, coupled plant) runs in its own process, fed by ``hoist-estimator play``
with BAG (default data/sample_lift, 150 s, two cranes, pins and crane state at 10 Hz) at its
recorded rate. Its CPU (user + system, all threads, /proc/PID/stat) is measured over windows
of S seconds (default 20), alternating: without the view, with ``hoist-estimator view`` (own
process) and a headless chromium showing its page, without, with, without. Prints one JSON
line per window and a summary line; nothing is asserted (the added share is the number).
"""
from __future__ import annotations

import argparse
import json
import os
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from tests.view.browser import Browser
from tests.view.conftest import CLI, REPO, Lines, cpu_seconds, start_view, stop

SETTLE_S = 3.0


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("bag", nargs="?", default=str(REPO / "data" / "sample_lift"))
    ap.add_argument("--window", type=float, default=20.0)
    a = ap.parse_args()
    env = dict(os.environ, ROS_DOMAIN_ID=str(201 + os.getpid() % 30),
               ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST", RMW_IMPLEMENTATION="rmw_fastrtps_cpp",
               PYTHONPATH=str(REPO) + os.pathsep + os.environ.get("PYTHONPATH", ""),
               PYTHONUNBUFFERED="1")
    node = subprocess.Popen(CLI + ["node"], env=env, stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True)
    node_lines = Lines(node)
    while "hook_load_estimator: cranes" not in node_lines.next(120):
        pass
    play = subprocess.Popen(CLI + ["play", a.bag, "--wait-subscribers", "30"], env=env,
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    results = []
    view = browser = None
    tmp = tempfile.TemporaryDirectory()
    try:
        time.sleep(5.0)  # player connected, model running
        for k, attached in enumerate([False, True, False, True, False]):
            if attached:
                view, _, url = start_view(env)
                browser = Browser(Path(tmp.name) / f"profile{k}")
                browser.navigate(url)
                browser.wait_for("document.getElementById('hook-ps') && "
                                 "document.getElementById('hook-ps').dataset.value", 30)
            time.sleep(SETTLE_S)
            if play.poll() is not None:
                print("the bag ended before the last window; use a longer bag or --window",
                      file=sys.stderr)
                break
            c0, t0 = cpu_seconds(node.pid), time.monotonic()
            v0 = cpu_seconds(view.pid) if attached else 0.0
            time.sleep(a.window)
            share = (cpu_seconds(node.pid) - c0) / (time.monotonic() - t0)
            row = {"window": k, "view": attached, "node_cpu_percent": round(100 * share, 2)}
            if attached:
                row["view_cpu_percent"] = round(
                    100 * (cpu_seconds(view.pid) - v0) / (time.monotonic() - t0), 2)
                shown = browser.evaluate("document.getElementById('hook-ps').textContent")
                row["page_ps_hook_load_t"] = shown
                browser.close()
                browser = None
                stop(view)
                view = None
            print(json.dumps(row), flush=True)
            results.append(row)
    finally:
        if browser is not None:
            browser.close()
        if view is not None:
            stop(view)
        if play.poll() is None:
            play.send_signal(signal.SIGINT)
            play.wait(30)
        stop(node, 60)
        tmp.cleanup()
    without = [r["node_cpu_percent"] for r in results if not r["view"]]
    with_view = [r["node_cpu_percent"] for r in results if r["view"]]
    if without and with_view:
        mean = lambda xs: sum(xs) / len(xs)  # noqa: E731
        print(json.dumps({"node_cpu_without_view_percent": round(mean(without), 2),
                          "node_cpu_with_view_percent": round(mean(with_view), 2),
                          "added_percent": round(mean(with_view) - mean(without), 2)}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
