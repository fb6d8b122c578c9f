"""Errors of hoist_estimator that the command line reports as one line and exit code 1.

Every error meant for a user (bad config, unreadable bag, bad argument value) derives from
:class:`HoistEstimatorError`; anything else is a bug and keeps its traceback.
"""

__all__ = ["HoistEstimatorError", "ConfigError", "BagError", "InputError"]


class HoistEstimatorError(Exception):
    """Base class of the user-facing errors (one-line message, CLI exit code 1)."""


class ConfigError(HoistEstimatorError):
    """A configuration file or value is invalid; the message names the key path."""


class BagError(HoistEstimatorError):
    """A bag cannot be read or written (missing, truncated, foreign, wrong topics)."""


class InputError(HoistEstimatorError):
    """An input value (CLI argument, measurement) is out of its physical range."""
