"""The learned parameters file: what the estimator (or ``calibrate``) knows of a crane.

A small YAML file, written atomically (a temporary file in the same folder, flushed, then
renamed over the old one), so a crash never leaves half a file::

    # hoist_estimator learned crane parameters
    format: hoist_estimator/crane_parameters/1
    source: node            # node | replay | calibrate
    written_utc: "2026-12-18T11:20:00Z"
    cranes:
      ps:
        sheave_friction:
          mu_kin: 0.0321      # [-] learned kinetic friction factor
          mu_stat: 0.0644     # [-] static friction factor (scaled with mu_kin)
          log_sigma: 0.031    # [-] 1-sigma of ln(mu_kin): about its relative uncertainty
          operations: 7       # winch operations it was learned from

``replay --params FILE`` and the node's ``params_file`` start from it. The node's state file
(its ``state_file`` parameter) is the same document with a ``state:`` section added (the
estimator's :meth:`~hoist_estimator.estimation.estimator.Estimator.snapshot`), so it is a
parameters file too. Only the friction is learned so far; the format leaves room for other
groups.
"""
from __future__ import annotations

import datetime
import math
import os
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

import yaml

from hoist_estimator.errors import InputError

__all__ = ["FORMAT", "LearnedFriction", "CraneParameters", "load_parameters",
           "save_parameters", "load_state"]

FORMAT = "hoist_estimator/crane_parameters/1"


@dataclass(frozen=True)
class LearnedFriction:
    """One crane's learned sheave friction.

    Attributes
    ----------
    mu_kin, mu_stat : float
        Friction factors [-], ``0 < mu_kin <= mu_stat``.
    log_sigma : float
        1-sigma of ln(mu_kin) [-].
    operations : int
        Operations it was learned from.
    """

    mu_kin: float
    mu_stat: float
    log_sigma: float
    operations: int = 0


@dataclass(frozen=True)
class CraneParameters:
    """The contents of a parameters file: per crane, what was learned."""

    friction: dict[str, LearnedFriction] = field(default_factory=dict)
    source: str = ""
    written_utc: str = ""


def _number(value, where: str, *, positive: bool = True) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise InputError(f"{where}: must be a number, got {value!r}")
    x = float(value)
    if not math.isfinite(x) or (positive and x <= 0):
        raise InputError(f"{where}: must be a finite number > 0, got {value!r}")
    return x


def _read(p: Path) -> dict:
    try:
        doc = yaml.safe_load(p.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise InputError(f"{p}: no such parameters file") from None
    except (OSError, UnicodeDecodeError, yaml.YAMLError) as err:
        raise InputError(f"{p}: not a readable parameters file ({type(err).__name__})") from None
    return doc


def load_state(path: str | os.PathLike) -> tuple[CraneParameters, dict | None, float]:
    """Read a node's state file: (learned parameters, the estimator's snapshot or None,
    the time it was written [s, Unix]); errors as :func:`load_parameters`."""
    p = Path(path)
    params = load_parameters(p)
    doc = _read(p)
    state = doc.get("state")
    written = doc.get("written_unix_s", 0.0)
    return (params, state if isinstance(state, dict) else None,
            float(written) if isinstance(written, (int, float)) else 0.0)


def load_parameters(path: str | os.PathLike) -> CraneParameters:
    """Read a parameters file; a missing, foreign or malformed file raises
    :class:`~hoist_estimator.errors.InputError` with one line naming the key."""
    p = Path(path)
    doc = _read(p)
    if not isinstance(doc, dict) or doc.get("format") != FORMAT:
        raise InputError(f"{p}: not a hoist_estimator parameters file (format: {FORMAT} "
                         f"expected)")
    cranes = doc.get("cranes")
    if not isinstance(cranes, dict):
        raise InputError(f"{p}: cranes: must be a mapping of crane names")
    out = {}
    for name, groups in cranes.items():
        if not isinstance(groups, dict):
            raise InputError(f"{p}: cranes.{name}: must be a mapping")
        fr = groups.get("sheave_friction")
        if fr is None:
            continue
        where = f"{p}: cranes.{name}.sheave_friction"
        if not isinstance(fr, dict):
            raise InputError(f"{where}: must be a mapping")
        mk = _number(fr.get("mu_kin"), f"{where}.mu_kin")
        ms = _number(fr.get("mu_stat"), f"{where}.mu_stat")
        if ms < mk:
            raise InputError(f"{where}: mu_stat {ms} below mu_kin {mk}")
        ls = _number(fr.get("log_sigma"), f"{where}.log_sigma")
        ops = fr.get("operations", 0)
        if isinstance(ops, bool) or not isinstance(ops, int) or ops < 0:
            raise InputError(f"{where}.operations: must be a whole number >= 0, got {ops!r}")
        out[str(name)] = LearnedFriction(mk, ms, ls, ops)
    return CraneParameters(out, str(doc.get("source", "")), str(doc.get("written_utc", "")))


def save_parameters(path: str | os.PathLike, params: CraneParameters,
                    state: dict | None = None) -> None:
    """Write ``params`` (and a node's ``state``) to ``path`` atomically (see module
    docstring)."""
    import time

    p = Path(path)
    doc = {"format": FORMAT, "source": params.source, "written_unix_s": time.time(),
           "written_utc": params.written_utc or datetime.datetime.now(
               datetime.timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ"),
           "cranes": {name: {"sheave_friction": {
               "mu_kin": float(f.mu_kin), "mu_stat": float(f.mu_stat),
               "log_sigma": float(f.log_sigma), "operations": int(f.operations)}}
               for name, f in params.friction.items()}}
    if state is not None:
        doc["state"] = state
    text = "# hoist_estimator learned crane parameters\n" + yaml.safe_dump(doc, sort_keys=False)
    fd, tmp = tempfile.mkstemp(prefix=f".{p.name}.", suffix=".tmp", dir=p.parent or ".")
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as fh:
            fh.write(text)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, p)
    except BaseException:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        raise
