"""``python -m hoist_estimator.cli``: the same as the ``hoist-estimator`` command."""
import sys

from hoist_estimator.cli import main

sys.exit(main())
