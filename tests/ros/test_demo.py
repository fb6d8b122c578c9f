"""``make demo`` (``python -m hoist_estimator.ros.demo``) on the bundled bag while two other
processes keep both cores busy: it waits for the node's readiness line, shows the player's
summary, and ends with estimates close to the truth; a node that is not ready in time is one
clear error."""
from __future__ import annotations

import re
import subprocess
import sys
import time

from .conftest import REPO

DEMO = [sys.executable, "-m", "hoist_estimator.ros.demo", str(REPO / "data" / "sample_lift")]
BUSY = [sys.executable, "-S", "-c", "while True: pass"]


def test_demo_on_a_busy_machine(ros_env, tmp_path):
    busy = [subprocess.Popen(BUSY) for _ in range(2)]
    try:
        t0 = time.monotonic()
        r = subprocess.run(DEMO + ["--rate", "4", "--out", str(tmp_path / "out")], env=ros_env,
                           capture_output=True, text=True, timeout=600, cwd=tmp_path)
        wall = time.monotonic() - t0
    finally:
        for p in busy:
            p.kill()
            p.wait()
    assert r.returncode == 0, (r.stdout[-3000:], r.stderr[-3000:])
    ready = re.search(r"node ready after ([\d.]+) s", r.stdout)
    assert ready, r.stdout[:2000]
    # the player's summary (its stderr) is shown
    assert "hoist-estimator play: done:" in r.stderr, r.stderr[-2000:]
    rows = re.findall(r"^  (ps|sb) +[\d.]+ t +[\d.]+ % +[\d.]+ % +([\d.]+) % +([\d.]+) % +(\d+)$",
                      r.stdout, re.M)
    assert {c for c, *_ in rows} == {"ps", "sb"}, r.stdout[-2000:]
    for crane, rms, worst, n in rows:
        assert float(rms) < 1.0 and int(n) > 1000, (crane, rms, worst, n)
    assert (tmp_path / "out" / "lift.png").stat().st_size > 10_000
    print(f"demo with two busy processes: node ready after {ready.group(1)} s, "
          f"{wall:.1f} s in all; {rows}")


def test_demo_says_when_the_node_is_not_ready(ros_env, tmp_path):
    r = subprocess.run(DEMO + ["--ready-timeout", "0.5", "--out", str(tmp_path / "out")],
                       env=ros_env, capture_output=True, text=True, timeout=120, cwd=tmp_path)
    assert r.returncode == 1, (r.stdout, r.stderr)
    assert "demo: the node was not ready after 0.5 s" in r.stderr, r.stderr
    assert not (tmp_path / "out").exists()
