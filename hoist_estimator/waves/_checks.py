"""Input validation shared by the ``waves`` modules (private).

Every check raises :class:`hoist_estimator.errors.InputError` with a one-line message naming
the argument, so a bad sea state or a corrupt signal is reported, not propagated as NaN.
"""

from __future__ import annotations

import math

import numpy as np

from hoist_estimator.errors import InputError

__all__: list[str] = []


def finite_scalar(name: str, value: object) -> float:
    """Return ``value`` as a finite float, or raise InputError."""
    try:
        v = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise InputError(f"{name} must be a real number, got {value!r}") from None
    if not math.isfinite(v):
        raise InputError(f"{name} must be finite, got {v!r}")
    return v


def positive(name: str, value: object) -> float:
    """Return ``value`` as a finite float > 0, or raise InputError."""
    v = finite_scalar(name, value)
    if v <= 0.0:
        raise InputError(f"{name} must be > 0, got {v!r}")
    return v


def nonnegative(name: str, value: object) -> float:
    """Return ``value`` as a finite float >= 0, or raise InputError."""
    v = finite_scalar(name, value)
    if v < 0.0:
        raise InputError(f"{name} must be >= 0, got {v!r}")
    return v


def positive_int(name: str, value: object, minimum: int = 1) -> int:
    """Return ``value`` as an int >= ``minimum``, or raise InputError."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise InputError(f"{name} must be an integer, got {value!r}")
    if int(value) < minimum:
        raise InputError(f"{name} must be >= {minimum}, got {int(value)}")
    return int(value)


def finite_array(name: str, value: object, ndim: int = 1, min_size: int = 1) -> np.ndarray:
    """Return ``value`` as a float64 array of ``ndim`` dimensions with finite entries."""
    try:
        a = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise InputError(f"{name} must be a real {ndim}-D array") from None
    if a.ndim != ndim:
        raise InputError(f"{name} must be {ndim}-D, got shape {a.shape}")
    if a.size < min_size:
        raise InputError(f"{name} must have at least {min_size} entries, got {a.size}")
    if not np.all(np.isfinite(a)):
        bad = int(np.flatnonzero(~np.isfinite(a.ravel()))[0])
        raise InputError(f"{name} has a non-finite entry at flat index {bad}")
    return a


def increasing(name: str, a: np.ndarray) -> None:
    """Raise InputError unless the 1-D array ``a`` is strictly increasing."""
    if a.size > 1 and not np.all(np.diff(a) > 0.0):
        raise InputError(f"{name} must be strictly increasing")


def same_shape(name_a: str, a: np.ndarray, name_b: str, b: np.ndarray) -> None:
    """Raise InputError unless ``a`` and ``b`` have the same shape."""
    if a.shape != b.shape:
        raise InputError(
            f"{name_a} and {name_b} must have the same shape, got {a.shape} and {b.shape}"
        )


def generator(name: str, rng: object) -> np.random.Generator:
    """Return ``rng`` if it is a numpy Generator, else raise InputError (no global RNG)."""
    if not isinstance(rng, np.random.Generator):
        raise InputError(
            f"{name} must be a numpy.random.Generator (e.g. numpy.random.default_rng(seed)), "
            f"got {type(rng).__name__}"
        )
    return rng
