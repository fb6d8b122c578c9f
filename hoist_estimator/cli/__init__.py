"""The ``hoist-estimator`` command line: one entry point, one module per subcommand.

Each subcommand module in this package defines

- ``NAME`` (the subcommand word) and ``HELP`` (one line for the overview),
- ``DESCRIPTION`` (the long ``--help`` text; optional),
- ``add_arguments(parser)`` to declare its options,
- ``run(args) -> int`` returning the exit code.

Exit codes: 0 success, 1 bad input (a one-line reason on stderr, nothing half-written),
2 usage error (argparse).
"""
from __future__ import annotations

import argparse
import importlib
import sys
from typing import Sequence

from hoist_estimator import __version__
from hoist_estimator.errors import HoistEstimatorError

#: Subcommand modules, in the order ``--help`` lists them.
SUBCOMMANDS = (
    "reeving",
    "calibrate",
    "node",
    "replay",
    "echo",
    "play",
    "simulate",
    "modes",
    "diagnose",
    "view",
    "batch",
)

PROG = "hoist-estimator"


def build_parser() -> argparse.ArgumentParser:
    """Return the top-level parser with every subcommand registered."""
    parser = argparse.ArgumentParser(
        prog=PROG,
        description=(
            "Live hook-load estimation for offshore heavy-lift crane vessels: sheave-friction "
            "reeving model, vessel-motion coupling, bag replay, calibration and diagnosis. "
            "SI units inside; tonnes only where an option says so."
        ),
        epilog=f"Run '{PROG} COMMAND --help' for the options of one command.",
    )
    parser.add_argument("--version", action="version", version=f"{PROG} {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True
    for name in SUBCOMMANDS:
        module = importlib.import_module(f"hoist_estimator.cli.{name}")
        p = sub.add_parser(
            module.NAME,
            help=module.HELP,
            description=getattr(module, "DESCRIPTION", module.HELP),
            formatter_class=argparse.RawDescriptionHelpFormatter,
        )
        module.add_arguments(p)
        p.set_defaults(_run=module.run)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; return the exit code (0 ok, 1 bad input, 2 usage)."""
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args._run(args) or 0)
    except HoistEstimatorError as err:
        print(f"{PROG} {args.command}: error: {err}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print(f"{PROG} {args.command}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
