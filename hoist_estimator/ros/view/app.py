"""``hoist-estimator view``: the subscriber, the web server and the Foxglove bridge together.

The rclpy executor spins in a thread of its own and feeds :class:`ViewState`; the web server
runs on asyncio in the main thread and only reads it. Ctrl-C or SIGTERM stops the server,
then the executor, then the node.
"""
from __future__ import annotations

import asyncio
import os
import signal
import sys
import threading
from dataclasses import dataclass

from hoist_estimator.errors import InputError

__all__ = ["ViewSettings", "run_view"]


@dataclass(frozen=True)
class ViewSettings:
    """What ``hoist-estimator view`` was asked for (see its ``--help``)."""

    config_file: str | None = None
    cranes: tuple[str, ...] = ()
    bind: str = "127.0.0.1"
    port: int = 8088
    update_hz: float = 4.0
    stale_after_s: float = 1.0
    trend_window_s: float = 600.0
    foxglove_port: int | None = None
    ros_args: tuple[str, ...] = ()


def _url(host: str, port: int, scheme: str) -> str:
    shown = f"[{host}]" if ":" in host else host
    return f"{scheme}://{shown}:{port}/"


async def _serve(app, settings: ViewSettings, stop: asyncio.Event, on_ready) -> None:
    from aiohttp import web

    runner = web.AppRunner(app, handle_signals=False, shutdown_timeout=1.0)
    await runner.setup()
    site = web.TCPSite(runner, settings.bind, settings.port)
    try:
        await site.start()
    except OSError as err:
        await runner.cleanup()
        raise InputError(f"cannot listen on {settings.bind}:{settings.port}: "
                         f"{err.strerror or err}") from None
    port = runner.addresses[0][1]
    on_ready(port)
    try:
        await stop.wait()
    finally:
        await runner.cleanup()


def run_view(settings: ViewSettings) -> int:
    """Run the view until Ctrl-C / SIGTERM; return 0.

    Raises
    ------
    InputError
        Bad configuration, unknown crane, bad ROS arguments, or a port that cannot be bound.
    """
    import rclpy.executors

    from hoist_estimator.io.config import load_config
    from hoist_estimator.ros.session import own_node
    from hoist_estimator.ros.view.server import make_app
    from hoist_estimator.ros.view.state import ViewState, limits_from_config
    from hoist_estimator.ros.view.subscriber import ViewSubscriber, topics

    cfg = load_config(settings.config_file)
    cranes = list(settings.cranes) or list(cfg.cranes)
    unknown = [c for c in cranes if c not in cfg.cranes]
    if unknown:
        raise InputError(f"--cranes: {', '.join(unknown)} not in the configuration "
                         f"(cranes: {', '.join(cfg.cranes)})")
    state = ViewState(limits_from_config(cfg, cranes), cfg.gravity_m_per_s2,
                      stale_after_s=settings.stale_after_s,
                      trend_window_s=settings.trend_window_s)
    app = make_app(state, 1.0 / settings.update_hz)

    with own_node(f"hoist_view_{os.getpid()}", ros_args=list(settings.ros_args) or None) as node:
        bridge = None
        if settings.foxglove_port is not None:
            from hoist_estimator.ros.view.foxglove_bridge import FoxgloveBridge

            bridge = FoxgloveBridge(settings.bind, settings.foxglove_port,
                                    [(node.resolve_topic_name(t), ty) for t, ty in topics(cranes)])
        try:
            sub = ViewSubscriber(node, state, forward=bridge.log if bridge else None)
            executor = rclpy.executors.SingleThreadedExecutor(context=node.context)
            executor.add_node(node)
            spinning = threading.Event()
            spinning.set()

            def spin() -> None:
                while spinning.is_set() and node.context.ok():
                    executor.spin_once(timeout_sec=0.1)

            thread = threading.Thread(target=spin, name="view-ros", daemon=True)
            thread.start()

            def ready(port: int) -> None:
                print(f"view: {_url(settings.bind, port, 'http')} (cranes "
                      f"{', '.join(cranes)}; topics "
                      f"{', '.join(sub.full_names[t] for t, _ in topics(cranes))})", flush=True)
                if bridge is not None:
                    print(f"foxglove: {_url(settings.bind, bridge.port, 'ws')}", flush=True)

            async def main() -> None:
                stop = asyncio.Event()
                loop = asyncio.get_running_loop()
                for sig in (signal.SIGINT, signal.SIGTERM):
                    loop.add_signal_handler(sig, stop.set)
                await _serve(app, settings, stop, ready)

            try:
                asyncio.run(main())
            finally:
                spinning.clear()
                thread.join(timeout=5.0)
                executor.shutdown(timeout_sec=0)
            print(f"view: received {sub.received} messages ({sub.errors} bad)", file=sys.stderr)
        finally:
            if bridge is not None:
                bridge.close()
    return 0
