"""Debian's chromium, headless, driven over the Chrome DevTools Protocol (CDP).

The protocol is JSON over a WebSocket (aiohttp's client, the library the view's server uses);
only four calls are needed: ``Page.navigate``, ``Runtime.evaluate``,
``Emulation.setDeviceMetricsOverride`` and ``Page.captureScreenshot``. Chromium runs with a
fresh profile in the test's temporary folder, listens for DevTools on 127.0.0.1 only (a free
port it writes to ``DevToolsActivePort``), and is killed at the end with its process group.
"""
from __future__ import annotations

import asyncio
import base64
import itertools
import json
import os
import shutil
import signal
import subprocess
import time
from pathlib import Path
from typing import Any

import aiohttp

CHROMIUM_FLAGS = (
    "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
    "--disable-background-networking", "--disable-component-update", "--disable-sync",
    "--remote-debugging-address=127.0.0.1", "--remote-debugging-port=0",
    "--hide-scrollbars", "--mute-audio", "--disable-breakpad", "--disable-crash-reporter",
)


def find_chromium() -> str | None:
    """Path of Debian's chromium (``make browser`` installs it), or None."""
    for name in ("chromium", "chromium-browser"):
        path = shutil.which(name)
        if path:
            return path
    return "/usr/bin/chromium" if os.access("/usr/bin/chromium", os.X_OK) else None


class Browser:
    """One headless chromium with one page, driven synchronously.

    Parameters
    ----------
    profile_dir : Path
        A fresh, empty folder for ``--user-data-dir``.
    width, height : int
        Viewport [px].
    """

    def __init__(self, profile_dir: Path, width: int = 1400, height: int = 1100) -> None:
        exe = find_chromium()
        if exe is None:
            raise RuntimeError("chromium not found (make browser installs it)")
        self._loop = asyncio.new_event_loop()
        self._ids = itertools.count(1)
        self.proc = subprocess.Popen(
            [exe, *CHROMIUM_FLAGS, f"--user-data-dir={profile_dir}",
             f"--window-size={width},{height}", "about:blank"],
            stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
            start_new_session=True)  # its own process group: close() ends every helper
        try:
            port = self._devtools_port(Path(profile_dir) / "DevToolsActivePort", 30.0)
            self._loop.run_until_complete(self._connect(port))
            self.call("Emulation.setDeviceMetricsOverride", width=width, height=height,
                      deviceScaleFactor=1, mobile=False)
        except BaseException:
            self.close()
            raise

    def _devtools_port(self, path: Path, timeout: float) -> int:
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            if self.proc.poll() is not None:
                err = self.proc.stderr.read().decode(errors="replace")[-2000:]
                raise RuntimeError(f"chromium exited with {self.proc.returncode}: {err}")
            try:
                return int(path.read_text().split()[0])
            except (FileNotFoundError, IndexError, ValueError):
                time.sleep(0.05)
        raise RuntimeError(f"chromium wrote no {path.name} within {timeout:g} s")

    async def _connect(self, port: int) -> None:
        self._session = aiohttp.ClientSession()
        async with self._session.get(f"http://127.0.0.1:{port}/json/list") as r:
            targets = await r.json()
        page = next(t for t in targets if t.get("type") == "page")
        self._ws = await self._session.ws_connect(page["webSocketDebuggerUrl"], max_msg_size=0)

    async def _call(self, method: str, params: dict) -> dict:
        i = next(self._ids)
        await self._ws.send_str(json.dumps({"id": i, "method": method, "params": params}))
        while True:
            msg = await self._ws.receive(timeout=30)
            if msg.type != aiohttp.WSMsgType.TEXT:
                raise RuntimeError(f"DevTools connection closed ({msg.type})")
            data = json.loads(msg.data)
            if data.get("id") == i:
                if "error" in data:
                    raise RuntimeError(f"{method}: {data['error']}")
                return data["result"]

    def call(self, method: str, **params: Any) -> dict:
        """One CDP command; its result."""
        return self._loop.run_until_complete(self._call(method, params))

    def evaluate(self, expression: str) -> Any:
        """The value of a JavaScript expression in the page."""
        res = self.call("Runtime.evaluate", expression=expression, returnByValue=True)
        if "exceptionDetails" in res:
            raise RuntimeError(f"{expression}: {res['exceptionDetails'].get('text')}")
        return res["result"].get("value")

    def wait_for(self, expression: str, timeout: float, poll_s: float = 0.02) -> tuple[Any, float]:
        """Poll ``expression`` until it is truthy; (its value, time.monotonic() then).

        Raises AssertionError after ``timeout`` [s] with the expression's last value.
        """
        end = time.monotonic() + timeout
        value = None
        while True:
            value = self.evaluate(expression)
            now = time.monotonic()
            if value:
                return value, now
            if now > end:
                raise AssertionError(f"not true within {timeout:g} s: {expression} "
                                     f"(last value {value!r})")
            time.sleep(poll_s)

    def navigate(self, url: str) -> None:
        self.call("Page.navigate", url=url)

    def screenshot(self, path: Path) -> Path:
        """Save a PNG of the viewport."""
        data = self.call("Page.captureScreenshot", format="png")["data"]
        Path(path).write_bytes(base64.b64decode(data))
        return Path(path)

    def close(self) -> None:
        async def _close() -> None:
            if getattr(self, "_ws", None) is not None:
                await self._ws.close()
            if getattr(self, "_session", None) is not None:
                await self._session.close()
        try:
            self._loop.run_until_complete(_close())
        finally:
            self._loop.close()
            try:
                os.killpg(self.proc.pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
            self.proc.wait(10)
            if self.proc.stderr:
                self.proc.stderr.close()
