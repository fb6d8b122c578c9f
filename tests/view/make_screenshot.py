"""The README's picture of the view (run by hand): docs/view.png.

usage: .venv/bin/python -m tests.view.make_screenshot [OUT] [--after S]

The node (both cranes) fed by data/sample_lift at 4x (the bag's hoist and lower show in the
trend), the view and a headless chromium in processes of their own, as in the tests; the
page is captured S seconds (default 34) after the first estimate.
"""
from __future__ import annotations

import argparse
import os
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from tests.view.browser import Browser
from tests.view.conftest import CLI, REPO, start_view, stop


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("out", nargs="?", default=str(REPO / "docs" / "view.png"))
    ap.add_argument("--after", type=float, default=34.0)
    a = ap.parse_args()
    env = dict(os.environ, ROS_DOMAIN_ID=str(211 + os.getpid() % 20),
               ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST", RMW_IMPLEMENTATION="rmw_fastrtps_cpp",
               PYTHONPATH=str(REPO) + os.pathsep + os.environ.get("PYTHONPATH", ""),
               PYTHONUNBUFFERED="1")
    node = subprocess.Popen(CLI + ["node"], env=env, stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL)
    view = play = browser = None
    with tempfile.TemporaryDirectory() as tmp:
        try:
            view, _, url = start_view(env)
            browser = Browser(Path(tmp) / "profile", 1400, 1100)
            browser.navigate(url)
            play = subprocess.Popen(CLI + ["play", str(REPO / "data" / "sample_lift"), "--rate",
                                           "4", "--wait-subscribers", "60"], env=env,
                                    stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
            browser.wait_for("document.getElementById('hook-ps') && "
                             "document.getElementById('hook-ps').dataset.value !== ''", 90)
            time.sleep(a.after)
            Path(a.out).parent.mkdir(parents=True, exist_ok=True)
            browser.screenshot(Path(a.out))
            print(a.out)
        finally:
            if browser is not None:
                browser.close()
            if play is not None and play.poll() is None:
                play.send_signal(signal.SIGINT)
                play.wait(30)
            stop(node, 60)
            if view is not None:
                stop(view)
    return 0


if __name__ == "__main__":
    sys.exit(main())
