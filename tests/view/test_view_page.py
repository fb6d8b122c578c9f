"""``hoist-estimator view`` in its own process, fed by real HookLoadEstimate / HookLoadAlarm /
DiagnosticArray messages from another (``scripts/feed.py``, two cranes at 10 Hz), its page in
a real headless chromium: the published hook load within 0.05 t and 1 s, an alarm within 1 s
of its message and gone within 1 s of its clearing, the stale banner within 2 s of the
publisher stopping; the publisher's CPU with and without the view; a screenshot; the
Foxglove WebSocket channel with its schema."""
from __future__ import annotations

import asyncio
import json
import os
import shutil
import struct
import time
from pathlib import Path

import aiohttp
import pytest

from hoist_estimator.io.config import load_config

from .browser import Browser
from .conftest import Feed, cpu_share, require_chromium, start_view, stop

CFG = load_config()
T_PER_N = 1.0 / (1000.0 * CFG.gravity_m_per_s2)
CPU_WINDOW_S = 3.0


class Live:
    """The processes of one module: publisher, view, browser; and what was measured."""

    feed: Feed
    browser: Browser
    url: str
    foxglove: str
    view_pid: int
    cpu_without: float


@pytest.fixture(scope="module")
def live(view_env, tmp_path_factory):
    require_chromium()
    tmp = tmp_path_factory.mktemp("view")
    live = Live()
    live.tmp = tmp
    live.feed = Feed(view_env, "ps,sb", 10.0)
    view = browser = None
    try:
        time.sleep(1.0)  # publisher settled (its own DDS start-up is not its steady cost)
        live.cpu_without = cpu_share(live.feed.proc.pid, CPU_WINDOW_S)
        view, lines, live.url = start_view(view_env, "--foxglove", "0")
        live.foxglove = lines.next(30).split()[1]
        live.view_pid = view.pid
        browser = Browser(tmp / "profile")
        live.browser = browser
        browser.navigate(live.url)
        browser.wait_for("document.getElementById('hook-ps') !== null && "
                         "document.getElementById('hook-ps').dataset.value !== ''", 30)
        yield live
    finally:
        if browser is not None:
            browser.close()
        live.feed.close()
        if view is not None:
            code, err = stop(view)
            assert code == 0, err[-2000:]


def _shown_t(browser, crane: str) -> float | None:
    text = browser.evaluate(f"document.getElementById('hook-{crane}').textContent")
    try:
        return float(text)
    except (TypeError, ValueError):
        return None


def test_page_shows_the_published_hook_load(live):
    b = live.browser
    latencies = []
    for k, (crane, tonnes) in enumerate([("ps", 3076.43), ("sb", 5123.07), ("ps", 2999.96),
                                         ("sb", 4100.5)]):
        newton = tonnes / T_PER_N
        t_pub = live.feed.send(cmd="load", crane=crane, hook_load_N=newton)["t"]
        expr = (f"Math.abs(parseFloat(document.getElementById('hook-{crane}').textContent)"
                f" - {tonnes}) <= 0.05")
        _, t_seen = b.wait_for(expr, timeout=3.0)
        latencies.append(t_seen - t_pub)
        assert abs(_shown_t(b, crane) - tonnes) <= 0.05
    print(f"hook load on the page {1000 * min(latencies):.0f}-{1000 * max(latencies):.0f} ms "
          f"after its message")
    assert max(latencies) < 1.0, latencies
    # the rest of the card: share of the rated capacity, PLC-style reading, C_f, winch mode
    card = b.evaluate("(() => { const e = document.getElementById('crane-sb'); return {"
                      "share: e.querySelector('.share').textContent,"
                      "cf: e.querySelector('.cf').textContent,"
                      "plc: e.querySelector('.plc').textContent,"
                      "winch: e.querySelector('.winch').textContent,"
                      "stuck: !e.querySelector('.stuck').hidden}; })()")
    rated = CFG.cranes["sb"].rated_capacity_t
    assert card["share"].startswith(f"{100 * 4100.5 / rated:.1f} %"), card
    assert card["cf"] == f"{1 / 0.952:.4f}" and card["plc"] == f"{4100.5 * 0.952:.1f} t"
    assert card["winch"] == "winch idle" and card["stuck"]
    # sensor health from /diagnostics
    rows = b.wait_for("Array.from(document.querySelectorAll('#diagnostics tbody tr'))"
                      ".map(r => r.textContent)", 3.0)[0]
    assert any("load_pin/2" in r and r.startswith("WARN") for r in rows), rows


def test_alarm_appears_and_clears(live):
    b = live.browser
    sel = "document.querySelector('#alarms tr[data-crane=ps][data-code=OVERLOAD]')"
    assert b.evaluate(f"{sel} === null")
    text = "hook load 7250.0 t above 100 % of the rated 7100 t"
    t_raise = live.feed.send(cmd="alarm", crane="ps", level=2, code="OVERLOAD", message=text,
                             value=7.11e7, limit=6.97e7)["t"]
    row, t_seen = b.wait_for(f"{sel} && {sel}.textContent", timeout=3.0)
    assert t_seen - t_raise < 1.0, t_seen - t_raise
    assert row.startswith("ERRORpsOVERLOAD" + text) and "UTC" in row, row
    assert b.evaluate("document.getElementById('no-alarms').hidden")
    live.screenshot = b.screenshot(live.tmp / "view.png")  # an alarm, both cranes, a trend
    t_clear = live.feed.send(cmd="alarm", crane="ps", level=0, code="OVERLOAD",
                             message="hook load back below 98 %")["t"]
    _, t_gone = b.wait_for(f"{sel} === null", timeout=3.0)
    assert t_gone - t_clear < 1.0, t_gone - t_clear
    print(f"alarm shown {1000 * (t_seen - t_raise):.0f} ms after its message, gone "
          f"{1000 * (t_gone - t_clear):.0f} ms after its clearing")


def test_screenshot_is_saved(live):
    shot = getattr(live, "screenshot", None) or live.browser.screenshot(live.tmp / "view.png")
    data = Path(shot).read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 20_000
    if os.environ.get("HOIST_VIEW_SCREENSHOT"):  # to refresh the README's picture
        shutil.copy(shot, os.environ["HOIST_VIEW_SCREENSHOT"])


def test_view_adds_little_cpu_to_the_publisher(live):
    with_view = cpu_share(live.feed.proc.pid, CPU_WINDOW_S)
    view_cpu = cpu_share(live.view_pid, 2.0)
    print(f"publisher (2 cranes x 10 Hz + /diagnostics): {100 * live.cpu_without:.1f} % of a "
          f"core without the view, {100 * with_view:.1f} % with it; the view itself "
          f"{100 * view_cpu:.1f} %")
    assert with_view - live.cpu_without < 0.05, (live.cpu_without, with_view)


def test_foxglove_client_receives_the_hook_load_channel(live):
    from rclpy.serialization import deserialize_message

    from hoist_estimator.msg import HookLoadEstimate

    async def client():
        async with aiohttp.ClientSession() as session:
            async with session.ws_connect(live.foxglove, protocols=("foxglove.sdk.v1",
                                                                    "foxglove.websocket.v1"),
                                          max_msg_size=0) as ws:
                channels = {}
                while "/crane/ps/hook_load" not in channels:
                    msg = await ws.receive(timeout=10)
                    assert msg.type == aiohttp.WSMsgType.TEXT, msg
                    data = json.loads(msg.data)
                    if data["op"] == "advertise":
                        channels.update({c["topic"]: c for c in data["channels"]})
                ch = channels["/crane/ps/hook_load"]
                await ws.send_str(json.dumps({"op": "subscribe", "subscriptions": [
                    {"id": 7, "channelId": ch["id"]}]}))
                while True:
                    msg = await ws.receive(timeout=10)
                    if msg.type == aiohttp.WSMsgType.BINARY and msg.data[0] == 1:
                        sub_id, _log_time = struct.unpack_from("<IQ", msg.data, 1)
                        return channels, sub_id, bytes(msg.data[13:])

    channels, sub_id, payload = asyncio.run(asyncio.wait_for(client(), 30))
    ch = channels["/crane/ps/hook_load"]
    assert ch["encoding"] == "cdr" and ch["schemaEncoding"] == "ros2msg"
    assert ch["schemaName"] == "hoist_estimator/msg/HookLoadEstimate"
    assert "float64 hook_load\n" in ch["schema"] and "MSG: std_msgs/Header" in ch["schema"]
    assert {"/crane/sb/alarm", "/diagnostics"} <= set(channels)
    msg = deserialize_message(payload, HookLoadEstimate)
    assert sub_id == 7 and msg.crane == "ps" and msg.hook_load > 2.5e7


def test_stale_banner_within_2_s_of_the_publisher_stopping(live):
    b = live.browser
    assert b.evaluate("document.getElementById('stale-banner').hidden")
    t_last = live.feed.send(cmd="stop")["t"]
    banner, t_seen = b.wait_for("!document.getElementById('stale-banner').hidden && "
                                "document.getElementById('stale-banner').textContent", 4.0)
    print(f"stale banner {1000 * (t_seen - t_last):.0f} ms after the last estimate")
    assert t_seen - t_last < 2.0
    assert banner.startswith("STALE") and "ps: last estimate" in banner, banner
    assert b.evaluate("document.getElementById('crane-ps').classList.contains('stale')")
    # the last number is not shown as if it were live
    assert b.evaluate("document.getElementById('hook-ps').textContent") == "---"
    assert b.evaluate("document.querySelector('#crane-ps .sigma').textContent").startswith(
        "last estimate 2999.96 t, ")
    b.screenshot(live.tmp / "view_stale.png")
    t_resume = live.feed.send(cmd="resume")["t"]
    _, t_back = b.wait_for("document.getElementById('stale-banner').hidden", 3.0)
    assert t_back - t_resume < 1.0
