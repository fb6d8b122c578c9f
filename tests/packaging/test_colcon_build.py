"""colcon builds the package as on a ROS 2 install: messages and Python code in one install
space, `ros2 run` executables in lib/hoist_estimator, config and launch in share/."""
from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
VENV = Path(sys.prefix)


def _tracked_files() -> list[str]:
    out = subprocess.run(["git", "ls-files", "-co", "--exclude-standard"], cwd=REPO,
                         capture_output=True, text=True, check=True).stdout
    return [line for line in out.splitlines() if (REPO / line).is_file()]


@pytest.mark.skipif(shutil.which("colcon", path=str(VENV / "bin")) is None,
                    reason="colcon is installed by `make setup`")
def test_colcon_build_installs_messages_and_code_together(tmp_path):
    src = tmp_path / "src" / "hoist_estimator"
    for rel in _tracked_files():
        (src / rel).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(REPO / rel, src / rel)
    env = dict(os.environ, AMENT_PREFIX_PATH=str(VENV), CMAKE_PREFIX_PATH=str(VENV))
    build = subprocess.run(
        [str(VENV / "bin" / "colcon"), "build", "--cmake-args",
         f"-DPython3_EXECUTABLE={sys.executable}", "-DBUILD_TESTING=OFF"],
        cwd=tmp_path, env=env, capture_output=True, text=True, timeout=600)
    assert build.returncode == 0, build.stdout[-3000:] + build.stderr[-3000:]

    install = tmp_path / "install" / "hoist_estimator"
    site = install / "lib" / "python3.11" / "site-packages"
    assert (install / "lib" / "hoist_estimator" / "hook_load_estimator").is_file()
    assert os.access(install / "lib" / "hoist_estimator" / "hook_load_estimator", os.X_OK)
    assert (install / "share" / "hoist_estimator" / "config" / "thialf_dual_4x20.yaml").is_file()
    assert (install / "share" / "hoist_estimator" / "msg" / "HookLoadEstimate.msg").is_file()

    # Import from the install space only: drop the source tree and the venv's own message build.
    probe = (
        "import sys\n"
        f"sys.path[:] = [p for p in sys.path if p != {str(REPO)!r} and p != '' "
        "and 'hoist_estimator_msgs' not in p]\n"
        f"sys.path.insert(0, {str(site)!r})\n"
        "import hoist_estimator, hoist_estimator.errors\n"
        "from hoist_estimator.msg import HookLoadEstimate, LoadPin\n"
        f"assert hoist_estimator.__file__.startswith({str(install)!r}), hoist_estimator.__file__\n"
        "import hoist_estimator.msg as m\n"
        f"assert m.__file__.startswith({str(install)!r}), m.__file__\n"
        "print(HookLoadEstimate().correction_factor, LoadPin().sensor_id)\n"
    )
    env_run = dict(os.environ, AMENT_PREFIX_PATH=f"{install}:{VENV}",
                   LD_LIBRARY_PATH=f"{install / 'lib'}:{os.environ.get('LD_LIBRARY_PATH', '')}")
    env_run.pop("_ROS_WHEELS_BOOTSTRAP_COMPLETE", None)
    run = subprocess.run([sys.executable, "-c", probe], cwd=tmp_path, env=env_run,
                         capture_output=True, text=True, timeout=120)
    assert run.returncode == 0, run.stderr[-3000:]
    assert run.stdout.split() == ["0.0", "0"]
