"""Fixtures of the view's tests: real processes (the view, an rclpy publisher, chromium).

The ROS environment is the one of ``tests/ros/conftest.py`` (an own ROS_DOMAIN_ID,
localhost-only discovery, Fast DDS), here for a whole module so that one view, one publisher
and one browser serve several tests.

Chromium is Debian's (``make browser`` installs it; ``make test`` runs that first). Without it
the browser tests fail under CI (CI=true) and are skipped, with the reason, elsewhere.
"""
from __future__ import annotations

import json
import os
import queue
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

from .browser import find_chromium

HERE = Path(__file__).resolve().parent
REPO = HERE.parent.parent
CLI = [sys.executable, "-m", "hoist_estimator.cli"]

pytest.importorskip("rclpy", reason="rclpy (ROS 2 Kilted wheels) is installed by `make setup`")


def require_chromium() -> None:
    """Fail (under CI) or skip (elsewhere) when chromium is missing."""
    if find_chromium() is None:
        reason = "chromium is not installed: run `make browser` (apt-get install chromium)"
        if os.environ.get("CI"):
            pytest.fail(reason)
        pytest.skip(reason)


@pytest.fixture(scope="module")
def view_env():
    """Child-process environment: own ROS domain, localhost discovery (as tests/ros)."""
    env = dict(os.environ)
    env["ROS_DOMAIN_ID"] = str(101 + os.getpid() % 100)  # tests/ros use 1..100
    env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    env["RMW_IMPLEMENTATION"] = "rmw_fastrtps_cpp"
    env["PYTHONPATH"] = str(REPO) + os.pathsep + env.get("PYTHONPATH", "")
    env["PYTHONUNBUFFERED"] = "1"
    return env


class Lines:
    """A child's stdout read line by line in a thread (so reads can time out)."""

    def __init__(self, proc: subprocess.Popen) -> None:
        self.proc = proc
        self._q: queue.Queue = queue.Queue()
        threading.Thread(target=self._read, daemon=True).start()

    def _read(self) -> None:
        for line in self.proc.stdout:
            self._q.put(line)
        self._q.put(None)

    def drain(self) -> list[str]:
        """The lines read so far and not yet taken (without waiting)."""
        out = []
        while True:
            try:
                line = self._q.get_nowait()
            except queue.Empty:
                return out
            if line is None:
                self._q.put(None)
                return out
            out.append(line)

    def next(self, timeout: float = 30.0) -> str:
        try:
            line = self._q.get(timeout=timeout)
        except queue.Empty:
            raise AssertionError(f"no output from {self.proc.args[:3]} in {timeout:g} s") from None
        if line is None:
            err = self.proc.stderr.read() if self.proc.stderr else ""
            raise AssertionError(f"{self.proc.args[:3]} ended ({self.proc.poll()}): {err[-2000:]}")
        return line


class Feed:
    """``scripts/feed.py`` in its own process: the estimator's topics, under control."""

    def __init__(self, env: dict, cranes: str = "ps,sb", rate_hz: float = 10.0) -> None:
        self.proc = subprocess.Popen(
            [sys.executable, str(HERE / "scripts" / "feed.py"), cranes, str(rate_hz)],
            env=env, stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
            text=True)
        self.lines = Lines(self.proc)
        assert json.loads(self.lines.next(60))["event"] == "ready"

    def send(self, **cmd) -> dict:
        """Send one command; its answer (with ``t``, the monotonic time it took effect)."""
        self.proc.stdin.write(json.dumps(cmd) + "\n")
        self.proc.stdin.flush()
        return json.loads(self.lines.next(10))

    def close(self) -> None:
        if self.proc.poll() is None:
            try:
                self.proc.stdin.write('{"cmd": "quit"}\n')
                self.proc.stdin.flush()
                self.proc.wait(10)
            except (BrokenPipeError, subprocess.TimeoutExpired):
                self.proc.kill()
                self.proc.wait(10)


def start_view(env: dict, *args: str) -> tuple[subprocess.Popen, Lines, str]:
    """``hoist-estimator view --port 0 ARGS`` in its own process; (process, stdout, URL)."""
    proc = subprocess.Popen(CLI + ["view", "--port", "0", *args], env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    lines = Lines(proc)
    first = lines.next(60)
    assert first.startswith("view: http://127.0.0.1:"), first
    return proc, lines, first.split()[1]


def stop(proc: subprocess.Popen, timeout: float = 15.0) -> tuple[int, str]:
    """SIGINT, wait; (exit code, stderr)."""
    if proc.poll() is None:
        proc.send_signal(signal.SIGINT)
        try:
            proc.wait(timeout)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait(10)
    err = proc.stderr.read() if proc.stderr else ""
    return proc.returncode, err


def cpu_seconds(pid: int) -> float:
    """User + system CPU time [s] of a process, all its threads (``/proc/PID/stat``)."""
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def cpu_share(pid: int, seconds: float) -> float:
    """CPU used by ``pid`` over the next ``seconds`` of wall time [fraction of one core]."""
    c0, t0 = cpu_seconds(pid), time.monotonic()
    time.sleep(seconds)
    return (cpu_seconds(pid) - c0) / (time.monotonic() - t0)
