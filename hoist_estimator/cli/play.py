"""``hoist-estimator play``: publish a bag's sensor topics onto DDS at their recorded timing."""
from __future__ import annotations

import argparse
import json
import sys

NAME = "play"
HELP = "publish a bag's sensor topics onto DDS at their recorded timing"
DESCRIPTION = """\
Publish the sensor topics of BAG (/mru/motion, /crane/*/load_pin, /crane/*/state; never
/truth/...) with rclpy, at the recorded timing scaled by --rate, each with the QoS recorded in
the bag (sensor data: best effort, keep last 5). Header stamps are published as recorded.
A summary (messages per topic, lag behind the schedule) goes to stderr, or as JSON to stdout
with --json; a progress line is shown while stderr is a terminal. Ctrl-C stops cleanly
(exit 130 after the summary).

examples:
  hoist-estimator play runs/lift1 --rate 2
  hoist-estimator play runs/lift1 --topics /mru/motion '/crane/*/load_pin' --clock --loop
"""


def _positive_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if not (value > 0 and value < float("inf")):
        raise argparse.ArgumentTypeError(f"must be a positive number, got {text}")
    return value


def _nonnegative_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if not (value >= 0 and value < float("inf")):
        raise argparse.ArgumentTypeError(f"must be >= 0, got {text}")
    return value


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Declare the options of ``play``."""
    parser.add_argument("bag", metavar="BAG", help="rosbag2 directory, .mcap or .db3 file")
    parser.add_argument(
        "--rate", "-r", type=_positive_float, default=1.0, metavar="R",
        help="playback speed factor [-] (default: 1, as recorded)",
    )
    parser.add_argument(
        "--topics", nargs="+", metavar="TOPIC",
        help="topics to play ('*' matches one name segment; default: the sensor topics)",
    )
    parser.add_argument(
        "--clock", action="store_true",
        help="also publish rosgraph_msgs/Clock on /clock (bag time, for use_sim_time)",
    )
    parser.add_argument("--loop", "-l", action="store_true", help="replay until Ctrl-C")
    parser.add_argument(
        "--delay", type=_nonnegative_float, default=0.0, metavar="S",
        help="wait S seconds [s] after creating the publishers (default: 0)",
    )
    parser.add_argument(
        "--wait-subscribers", type=_nonnegative_float, default=0.0, metavar="S",
        help="wait up to S seconds [s] for a subscriber on every played topic (default: 0)",
    )
    parser.add_argument(
        "--json", action="store_true", help="print the summary as JSON on stdout"
    )


def _summary(stats, rate: float) -> str:
    topics = ", ".join(f"{topic} {count}" for topic, count in stats.counts.items())
    end = "interrupted" if stats.interrupted else "done"
    return (
        f"{end}: {stats.total} messages ({topics}) in {stats.wall_s:.2f} s at rate {rate:g}, "
        f"lag mean {1e3 * stats.mean_lag_s:.1f} ms, max {1e3 * stats.max_lag_s:.1f} ms"
    )


def run(args: argparse.Namespace) -> int:
    """Run ``play``; 0 when the bag was played to the end, 130 after Ctrl-C."""
    from hoist_estimator.errors import InputError

    if not 0.01 <= args.rate <= 1000.0:
        raise InputError(f"--rate must lie in [0.01, 1000], got {args.rate:g}")
    for option, value in (("--delay", args.delay), ("--wait-subscribers", args.wait_subscribers)):
        if value > 3600.0:
            raise InputError(f"{option} must be at most 3600 s, got {value:g}")
    from hoist_estimator.ros.bag_player import BagPlayer  # rclpy only when the command runs

    player = BagPlayer(
        args.bag,
        topics=args.topics,
        rate=args.rate,
        publish_clock=args.clock,
        loop=args.loop,
        delay=args.delay,
        wait_for_subscribers=args.wait_subscribers,
    )
    # Ctrl-C (and SIGTERM) ask the player to stop at its next message instead of raising
    # KeyboardInterrupt wherever the main thread is (possibly inside rclpy's C code, where it
    # was seen to hang the process); the player then reports and returns interrupted.
    import signal

    def _request_stop(signum, frame):
        player.stop()

    previous = {sig: signal.signal(sig, _request_stop) for sig in (signal.SIGINT, signal.SIGTERM)}
    try:
        stats = player.play()
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)
    if args.wait_subscribers and stats.subscribers_matched is False:
        print(
            f"hoist-estimator play: warning: not every topic had a subscriber after "
            f"{args.wait_subscribers:g} s; played anyway",
            file=sys.stderr,
        )
    if args.json:
        print(json.dumps(dict(stats.as_dict(), rate=args.rate), indent=2))
    else:
        print(f"hoist-estimator play: {_summary(stats, args.rate)}", file=sys.stderr)
    return 130 if stats.interrupted else 0
