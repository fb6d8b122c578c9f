"""The functional core never imports ROS or the bag library (DESIGN.md layers, STYLE.md 1)."""
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
CORE = ("physics", "waves", "estimation", "diagnosis", "simulation", "fleet")


@pytest.mark.parametrize("package", CORE)
def test_core_package_imports_neither_rclpy_nor_rosbags(package):
    modules = sorted(p.stem for p in (REPO / "hoist_estimator" / package).glob("*.py")
                     if p.stem != "__init__")
    probe = (
        "import importlib, sys\n"
        f"for m in {modules!r}:\n"
        f"    importlib.import_module('hoist_estimator.{package}.' + m)\n"
        "bad = sorted(m for m in sys.modules if m.split('.')[0] in ('rclpy', 'rosbags', 'mcap'))\n"
        "print(','.join(bad))\n"
    )
    out = subprocess.run([sys.executable, "-c", probe], cwd=REPO, capture_output=True,
                         text=True, timeout=300)
    assert out.returncode == 0, out.stderr[-2000:]
    assert out.stdout.strip() == "", f"{package} pulls in {out.stdout.strip()}"
