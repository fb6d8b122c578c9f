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
def own_node(name: str, ros_args: list[str] | None = None, **node_kwargs: Any) -> Iterator[Any]:
    """An rclpy node in a context of its own, without rclpy's signal handlers (so Ctrl-C
    raises KeyboardInterrupt as usual in the caller's loop); destroyed on exit.

    ``ros_args`` are what followed ``--ros-args`` on a command line (``-r __ns:=/vessel1``,
    remapping); ``node_kwargs`` go to ``rclpy.create_node`` (default: no parameter services,
    no rosout).

    Raises
    ------
    InputError
        ``ros_args`` that rcl does not accept (one line).
    """
    context = Context()
    args = [name, "--ros-args", *ros_args] if ros_args else None
    try:
        rclpy.init(args=args, context=context, signal_handler_options=SignalHandlerOptions.NO)
    except Exception as err:  # noqa: BLE001 - rcl reports bad arguments as several types
        from hoist_estimator.errors import InputError

        raise InputError(f"bad ROS arguments {' '.join(ros_args or [])!r}: "
                         f"{' '.join(str(err).split())[:300]}") from None
    node = None
    kwargs = {"start_parameter_services": False, "enable_rosout": False, **node_kwargs}
    try:
        node = rclpy.create_node(name, context=context, **kwargs)
        yield node
    finally:
        if node is not None:
            node.destroy_node()
        context.try_shutdown()
