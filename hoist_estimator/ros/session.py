"""rclpy nodes in a context of their own, for the command-line tools (echo, play, node)."""
from __future__ import annotations

import contextlib
from collections.abc import Iterator
from typing import Any

import rclpy
from rclpy.context import Context
from rclpy.signals import SignalHandlerOptions

__all__ = ["own_node"]


@contextlib.contextmanager
def own_node(name: str, **node_kwargs: Any) -> Iterator[Any]:
    """An rclpy node in a context of its own, without rclpy's signal handlers (so Ctrl-C
    raises KeyboardInterrupt as usual in the caller's loop); destroyed on exit.

    ``node_kwargs`` go to ``rclpy.create_node`` (default: no parameter services, no rosout).
    """
    context = Context()
    rclpy.init(context=context, signal_handler_options=SignalHandlerOptions.NO)
    node = None
    kwargs = {"start_parameter_services": False, "enable_rosout": False, **node_kwargs}
    try:
        node = rclpy.create_node(name, context=context, **kwargs)
        yield node
    finally:
        if node is not None:
            node.destroy_node()
        context.try_shutdown()
