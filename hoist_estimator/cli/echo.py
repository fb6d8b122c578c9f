"""``hoist-estimator echo``: print a topic's messages as YAML, like ``ros2 topic echo``."""
from __future__ import annotations

import argparse
import os
import sys

NAME = "echo"
HELP = "print a topic's messages as YAML, like 'ros2 topic echo'"
DESCRIPTION = """\
Subscribe to TOPIC and print each message as YAML followed by a '---' line, the layout of
'ros2 topic echo' (for machines without ros2cli). The message type comes from the ROS graph;
the subscription's QoS follows the publishers (reliable / transient local only if every
publisher offers it), so sensor topics (best effort) and latched alarms both connect.

Like ros2 topic echo it waits for a publisher for as long as it takes (saying so once on
stderr after 2 s); with --timeout the topic must have a publisher within that many seconds,
else the command exits 1 with a one-line reason, and with --count/--once it exits 1 if
fewer messages arrived within --timeout. A relative TOPIC is taken in the namespace set by
--ros-args (-r __ns:=/vessel1), else in the root namespace.

Differences from ros2 topic echo: arrays are never truncated; a 'byte' field prints as an
integer; --field of a scalar prints it as a YAML scalar ('.nan' for NaN).

examples:
  hoist-estimator echo /crane/ps/hook_load
  hoist-estimator echo /crane/ps/load_pin --count 10 --field pin_force
  hoist-estimator echo /crane/ps/alarm --once --timeout 5
  hoist-estimator echo crane/ps/hook_load --ros-args -r __ns:=/vessel1
"""


def _positive_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if not value > 0:
        raise argparse.ArgumentTypeError(f"must be positive, got {text}")
    return value


def _positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not an integer: {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be at least 1, got {text}")
    return value


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Declare the options of ``echo``."""
    parser.add_argument("topic", metavar="TOPIC", help="topic name, e.g. /crane/ps/hook_load")
    group = parser.add_mutually_exclusive_group()
    group.add_argument(
        "--count", "-n", type=_positive_int, metavar="N", help="exit after N messages"
    )
    group.add_argument(
        "--once", action="store_true", help="print the first message and exit (= --count 1)"
    )
    parser.add_argument(
        "--timeout",
        type=_positive_float,
        metavar="S",
        help="give up after S seconds [s] (waiting for a publisher, and --count); "
        "default: wait for ever",
    )
    parser.add_argument(
        "--field",
        metavar="F",
        help="print only this field; '.' selects sub-fields, e.g. header.stamp",
    )
    parser.add_argument("--ros-args", nargs=argparse.REMAINDER, default=None, dest="ros_args",
                        help="everything after this goes to ROS (namespace, remapping)")


def run(args: argparse.Namespace) -> int:
    """Run ``echo``; 0 on success (errors are raised as HoistEstimatorError)."""
    from hoist_estimator.ros.echo import echo  # rclpy only when the command runs

    count = 1 if args.once else args.count
    try:
        echo(args.topic, count=count, timeout=args.timeout, field=args.field,
             ros_args=args.ros_args)
    except BrokenPipeError:
        # Reader went away (e.g. '| head'): stop quietly, like other Unix tools.
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return 0
    return 0
