"""The view on the real estimator node fed by the bundled bag (``data/sample_lift``, two
cranes, played onto DDS at 2x): every process its own (node, player, view, a watching rclpy
subscriber, chromium). The page shows what the node publishes (within 0.05 t of an estimate
received in the second before); the stale banner within 2 s of the node's last estimate when
the node stops, and no banner once a new node publishes; the node's own SENSOR_STALE alarm
within 1 s of its message when the player stops."""
from __future__ import annotations

import json
import subprocess
import sys
import time


from hoist_estimator.io.config import load_config

from .browser import Browser
from .conftest import CLI, HERE, REPO, Lines, require_chromium, stop

T_PER_N = 1.0 / (1000.0 * load_config().gravity_m_per_s2)
BAG = REPO / "data" / "sample_lift"


def _popen(cmd, env):
    return subprocess.Popen(cmd, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True)


def test_view_of_the_live_node_fed_by_a_bag(view_env, tmp_path):
    require_chromium()
    # every process starts at once (the player waits for the node's subscriptions)
    node = _popen(CLI + ["node", "--ros-args", "-p", "cranes:=[ps]"], view_env)
    view = _popen(CLI + ["view", "--port", "0", "--cranes", "ps"], view_env)
    watch = _popen([sys.executable, str(HERE / "scripts" / "watch.py"), "ps", "120"], view_env)
    play = _popen(CLI + ["play", str(BAG), "--rate", "2", "--topics", "/mru/motion",
                         "/crane/ps/*", "--wait-subscribers", "60"], view_env)
    procs = [node, view, watch, play]
    browser = None
    try:
        watched = Lines(watch)
        first = Lines(view).next(60)
        assert first.startswith("view: http://127.0.0.1:"), first
        url = first.split()[1]
        browser = Browser(tmp_path / "profile")
        browser.navigate(url)
        assert json.loads(watched.next(60))["kind"] == "ready"
        browser.wait_for("document.getElementById('hook-ps') !== null && "
                         "document.getElementById('hook-ps').dataset.value !== ''", 90)
        estimates: list[dict] = []
        matched = gaps = late = 0
        # the page against what the watcher received in the last second, five times; a look
        # with nothing received in that second (a process of the five starved on a loaded
        # 2-core machine) compares nothing and is taken again, up to 15 such; a look that
        # shows an estimate of the second before that one (the browser's page a second
        # behind on such a machine: 3072.85 t shown, 3074.5-3076.0 t received) is taken
        # again, up to 5 such, and one that matches nothing of the last 2 s fails
        while matched < 5:
            time.sleep(0.3)
            shown = float(browser.evaluate("document.getElementById('hook-ps').textContent"))
            t_page = time.monotonic()
            estimates += [x for x in map(json.loads, watched.drain()) if x["kind"] == "est"]
            recent = [x["hook"] * T_PER_N for x in estimates if t_page - 1.0 <= x["t"] <= t_page]
            if not recent:
                gaps += 1
                assert gaps <= 15, f"no estimate received in the last second, {gaps} times"
                continue
            if min(abs(h - shown) for h in recent) > 0.05:
                before = [x["hook"] * T_PER_N for x in estimates
                          if t_page - 2.0 <= x["t"] < t_page - 1.0]
                assert before and min(abs(h - shown) for h in before) <= 0.05, (
                    shown, recent[-5:], before[-5:])
                late += 1
                assert late <= 5, f"the page a second behind the node {late} times"
                continue
            matched += 1
        # the node stops while the bag plays on: the stale banner within 2 s of its last
        # estimate
        assert browser.evaluate("document.getElementById('stale-banner').hidden")
        stop(node, 60)
        last = [x for x in map(json.loads, watched.drain()) if x["kind"] == "est"]
        t_last = last[-1]["t"] if last else time.monotonic()
        _, t_banner = browser.wait_for("!document.getElementById('stale-banner').hidden", 4.0)
        assert t_banner - t_last < 2.0, t_banner - t_last
        # a new node takes over the stream: the banner goes
        node = _popen(CLI + ["node", "--ros-args", "-p", "cranes:=[ps]"], view_env)
        procs.append(node)
        browser.wait_for("document.getElementById('stale-banner').hidden", 60)
        # the player stops: the node raises SENSOR_STALE; the page shows it within 1 s
        play.terminate()
        play.wait(30)
        t_alarm = None
        end = time.monotonic() + 20
        while t_alarm is None and time.monotonic() < end:
            x = json.loads(watched.next(20))
            if x["kind"] == "alarm" and x["code"] == "SENSOR_STALE" and x["level"] > 0:
                t_alarm = x["t"]
        assert t_alarm is not None, "the node raised no SENSOR_STALE after the player stopped"
        _, t_row = browser.wait_for("document.querySelector('#alarms tr[data-code=SENSOR_STALE]"
                                    "[data-crane=ps]') !== null", 3.0)
        assert t_row - t_alarm < 1.0, t_row - t_alarm
        browser.screenshot(tmp_path / "view_node.png")
        print(f"node: page matched 5 times ({gaps} looks with no estimate in the second "
              f"before, {late} a second behind); stale banner {1000 * (t_banner - t_last):.0f} ms after its last "
              f"estimate; SENSOR_STALE on the page {1000 * (t_row - t_alarm):.0f} ms after its "
              f"message")
    finally:
        if browser is not None:
            browser.close()
        for p in reversed(procs):
            if p.poll() is None:
                stop(p, 30)
