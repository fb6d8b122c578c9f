"""Run the ``hoist-estimator`` command line with the ``echo`` and ``play`` subcommands
registered (until the lead adds them to ``SUBCOMMANDS``, they are added here; the entry point,
its error handling and exit codes are the real ``hoist_estimator.cli.main``)."""
import sys

import hoist_estimator.cli as cli

_MINE = ("echo", "play")

if not all(name in cli.SUBCOMMANDS for name in _MINE):
    # Only the subcommands under test: the other modules may not exist yet in this tree.
    cli.SUBCOMMANDS = _MINE

if __name__ == "__main__":
    sys.exit(cli.main(sys.argv[1:]))
