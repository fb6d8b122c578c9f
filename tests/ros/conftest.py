"""Fixtures for tests that run real rclpy nodes in separate processes (real DDS, no mocks).

Each test gets its own ROS_DOMAIN_ID so that parallel or leftover processes cannot cross-talk,
and discovery is kept on this machine (ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST).
"""
from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

HERE = Path(__file__).resolve().parent
REPO = HERE.parent.parent

pytest.importorskip("rclpy", reason="rclpy (ROS 2 Kilted wheels) is installed by `make setup`")


@pytest.fixture
def ros_env(worker_domain_id):
    """Environment for a child process: isolated ROS domain, localhost discovery."""
    env = dict(os.environ)
    env["ROS_DOMAIN_ID"] = str(worker_domain_id)
    env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    env["RMW_IMPLEMENTATION"] = "rmw_fastrtps_cpp"
    env["PYTHONPATH"] = str(REPO) + os.pathsep + env.get("PYTHONPATH", "")
    env["PYTHONUNBUFFERED"] = "1"
    return env


_domain_counter = iter(range(0, 10_000))


@pytest.fixture
def worker_domain_id():
    """A ROS domain id (1..100) unique within this test session."""
    return 1 + (os.getpid() * 7 + next(_domain_counter)) % 100


#: Reorder window [s of stamp time] for live runs compared with the offline replay to 1e-9.
#: The comparison holds only if no sample is dropped as late; on a loaded 2-core machine DDS
#: has delivered a pin sample over 100 ms after newer ones (0.35 s of stamp time behind at 3x,
#: beyond the default 0.25 s). Inputs are applied in stamp order either way, so the window
#: delays the estimates without changing them.
LIVE_REORDER_S = 1.0


def reorder_args(reorder_s: float) -> tuple[str, ...]:
    """The node's ROS arguments for a reorder window of ``reorder_s`` [s]."""
    return ("-p", f"reorder_latency_s:={reorder_s}")


def settle_s(reorder_s: float = 0.25) -> float:
    """Wall time [s] after a bag's last message until a node with reorder window ``reorder_s``
    [s] has released it: its idle grace (1 s), then the window on its clock, and 0.25 s."""
    return 1.25 + reorder_s


def spawn(script: str, *args: str, env: dict) -> subprocess.Popen:
    """Start ``tests/ros/scripts/<script>`` with the venv's interpreter in its own process."""
    return subprocess.Popen(
        [sys.executable, str(HERE / "scripts" / script), *args],
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )


@pytest.fixture
def scripts_env(ros_env):
    """``ros_env`` with ``tests/ros/scripts`` on PYTHONPATH (for the helper modules there)."""
    return dict(ros_env, PYTHONPATH=str(HERE / "scripts") + os.pathsep + ros_env["PYTHONPATH"])


def run_cli(*args: str, env: dict, timeout: float = 60) -> subprocess.CompletedProcess:
    """Run ``hoist-estimator ARGS...`` to the end (``scripts/hoist_cli.py``: the real main)."""
    return subprocess.run(
        [sys.executable, str(HERE / "scripts" / "hoist_cli.py"), *args],
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        timeout=timeout,
    )
