"""The view's web server (aiohttp): the page, its files, and a server-sent event stream.

Routes (all GET; any other method is answered 405, so the page cannot change anything):

=================  ==============================================================
``/``              the page (``static/index.html``)
``/static/...``    its script and style sheet, served from the package (no CDN)
``/events``        ``text/event-stream``: one ``info`` event (cranes, rated capacities,
                   gauge lines), then a state message every update period: the latest
                   estimate per crane, the trend points since the previous message,
                   staleness, active alarms, ``/diagnostics`` statuses
``/api/state``     the same state as one JSON document (the whole trend), for scripts
=================  ==============================================================

Every response carries ``Content-Security-Policy: default-src 'self'``: the page loads
nothing from anywhere but this server.
"""
from __future__ import annotations

import asyncio
import json
from pathlib import Path

from aiohttp import web

from hoist_estimator.ros.view.state import ViewState

__all__ = ["STATIC_DIR", "make_app"]

STATIC_DIR = Path(__file__).resolve().parent / "static"

_SECURITY_HEADERS = {
    "Content-Security-Policy": "default-src 'self'; img-src 'self' data:",
    "X-Content-Type-Options": "nosniff",
    "Referrer-Policy": "no-referrer",
}


def _dumps(obj) -> str:
    return json.dumps(obj, separators=(",", ":"), allow_nan=False)


def make_app(state: ViewState, update_period_s: float = 0.25) -> web.Application:
    """The aiohttp application serving ``state``.

    Parameters
    ----------
    state : ViewState
    update_period_s : float
        Period [s] of the state messages on ``/events``.
    """
    period = float(update_period_s)

    @web.middleware
    async def headers(request: web.Request, handler):
        response = await handler(request)
        response.headers.update(_SECURITY_HEADERS)
        return response

    async def index(request: web.Request) -> web.StreamResponse:
        return web.FileResponse(STATIC_DIR / "index.html",
                                headers={"Cache-Control": "no-cache"})

    async def api_state(request: web.Request) -> web.Response:
        snap, _ = state.snapshot()
        return web.json_response({"info": state.info(), **snap}, dumps=_dumps)

    async def events(request: web.Request) -> web.StreamResponse:
        response = web.StreamResponse(headers={
            "Content-Type": "text/event-stream",
            "Cache-Control": "no-cache",
            "X-Accel-Buffering": "no",
            **_SECURITY_HEADERS,
        })
        await response.prepare(request)
        cursor = None
        try:
            await response.write(f"event: info\ndata: {_dumps(state.info())}\n\n".encode())
            while True:
                snap, cursor = state.snapshot(cursor)
                await response.write(f"data: {_dumps(snap)}\n\n".encode())
                await asyncio.sleep(period)
        except (ConnectionResetError, asyncio.CancelledError):
            pass  # the page went away, or the server stops
        return response

    app = web.Application(middlewares=[headers])
    app.router.add_get("/", index)
    app.router.add_get("/api/state", api_state)
    app.router.add_get("/events", events)
    app.router.add_static("/static/", STATIC_DIR, show_index=False, follow_symlinks=False)
    return app
