"""``hoist-estimator view``: the live, read-only web page of the estimator's outputs."""
from __future__ import annotations

import argparse

NAME = "view"
HELP = "serve a live web page of the hook loads, alarms and sensor health (read-only)"
DESCRIPTION = """\
Subscribe to the estimator's outputs (crane/<c>/hook_load, crane/<c>/alarm, /diagnostics)
and serve a live page for the bridge and the crane cabin: per crane the true hook load in
tonnes, its 1-sigma, the static load, the DAF, the share of the rated capacity as a gauge with
the warning (95 %) and overload lines (rated capacities and overload fraction from --config),
the PLC-style reading beside the live correction factor, the winch mode and a trend of the
last 10 minutes (estimate with its sigma band, PLC-style reading); the active alarms with
their text and time; the status of every /diagnostics entry. The page updates --update-hz
times a second through server-sent events, and shows a STALE banner when a crane's estimate
is older than --stale-after seconds (or the page has lost the server).

Everything is served from the package (no internet needed); the page is read-only: it
cannot change anything in the node. The server binds to 127.0.0.1 unless --bind says
otherwise (--bind 0.0.0.0 puts it on the vessel network). --foxglove PORT also starts a
Foxglove WebSocket server with the same topics (CDR messages with ros2msg schemas; open it
in Foxglove with config/foxglove_layout.json). Ctrl-C stops it.

examples:
  hoist-estimator view                          # http://127.0.0.1:8088/
  hoist-estimator view --bind 0.0.0.0 --port 80 --cranes ps
  hoist-estimator view --foxglove 8765          # and ws://127.0.0.1:8765/ for Foxglove
  hoist-estimator view --ros-args -r __ns:=/vessel1
"""


def _number(kind, low, high, what):
    def parse(text: str):
        try:
            value = kind(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"not {what}: {text!r}") from None
        if not low <= value <= high:
            raise argparse.ArgumentTypeError(f"must be in [{low:g}, {high:g}], got {text}")
        return value
    return parse


def _cranes(text: str) -> tuple[str, ...]:
    names = tuple(x.strip() for x in text.split(",") if x.strip())
    if not names:
        raise argparse.ArgumentTypeError("give at least one crane name, e.g. ps,sb")
    return names


def add_arguments(p: argparse.ArgumentParser) -> None:
    """Declare the options of ``view``."""
    p.add_argument("--config", default=None, metavar="YAML",
                   help="configuration with the cranes' rated capacities and the alarm limits "
                        "(default: the package's config/thialf_dual_4x20.yaml)")
    p.add_argument("--cranes", type=_cranes, default=(), metavar="C[,C...]",
                   help="cranes to show (default: every crane of the configuration)")
    p.add_argument("--bind", default="127.0.0.1", metavar="ADDR",
                   help="address to listen on (default 127.0.0.1: this machine only)")
    p.add_argument("--port", type=_number(int, 0, 65535, "a port"), default=8088,
                   help="TCP port of the page (default 8088; 0 picks a free one)")
    p.add_argument("--update-hz", type=_number(float, 0.5, 20.0, "a number"), default=4.0,
                   metavar="HZ", help="page updates per second [Hz] (default 4)")
    p.add_argument("--stale-after", type=_number(float, 0.2, 60.0, "a number"), default=1.0,
                   metavar="S", help="a crane without an estimate for this long [s] is shown "
                                     "STALE (default 1.0)")
    p.add_argument("--foxglove", type=_number(int, 0, 65535, "a port"), default=None,
                   metavar="PORT", help="also serve the topics to Foxglove on this WebSocket "
                                        "port (e.g. 8765; 0 picks a free one)")
    p.add_argument("--ros-args", nargs=argparse.REMAINDER, default=None, dest="ros_args",
                   help="everything after this goes to ROS (namespace, remapping)")


def run(args: argparse.Namespace) -> int:
    """Run ``view`` until Ctrl-C; 0 on a normal stop."""
    from hoist_estimator.ros.view.app import ViewSettings, run_view  # rclpy only here

    return run_view(ViewSettings(
        config_file=args.config, cranes=tuple(args.cranes), bind=args.bind, port=args.port,
        update_hz=args.update_hz, stale_after_s=args.stale_after,
        foxglove_port=args.foxglove, ros_args=tuple(args.ros_args or ())))
