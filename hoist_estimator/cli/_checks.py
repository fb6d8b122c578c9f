"""Checks the bag-reading subcommands share: does the bag fit the config, are its pins usable.

Everything here runs after the bag is read and before any model runs or anything is written;
each problem is one :class:`~hoist_estimator.errors.InputError` line naming the bag.
"""
from __future__ import annotations

import argparse

import numpy as np

from hoist_estimator.errors import ConfigError, InputError

#: Sensor ids of a crane's two load pins (``LoadPin.sensor_id``; the two measuring sheaves).
PIN_SENSOR_IDS = (1, 2)

#: Share of a pin's samples that may repeat a stamp (a resent message) before the bag is taken
#: to hold two pins under one sensor id.
REPEATED_STAMP_SHARE = 0.01


def add_cranes_argument(p: argparse.ArgumentParser) -> None:
    """``--cranes LIST``: the lift's cranes, as ``simulate --cranes`` takes them."""
    p.add_argument("--cranes", default=None, metavar="LIST",
                   help="the lift's cranes: one (single lift) or two, comma-separated (default: "
                        "the config's first two, a dual lift, e.g. ps,sb); the bag must hold "
                        "exactly these cranes")


def lift_cranes(cfg, text: str | None) -> tuple[str, ...]:
    """The lift's cranes from ``--cranes`` (default: the config's first two)."""
    from hoist_estimator.models import parse_cranes

    try:
        return parse_cranes(cfg, text)
    except ConfigError as err:
        raise InputError(f"--cranes: {err}") from None


def bag_cranes(rec) -> list[str]:
    """Cranes that have load-pin or crane-state samples in the recording, in bag order."""
    names: list[str] = []
    for s in [*rec.states, *rec.pins]:
        if np.asarray(s.t_s).size and s.crane not in names:
            names.append(s.crane)
    return names


def check_lift_matches_bag(rec, cfg, cranes: tuple[str, ...], bag: str,
                           option_given: bool) -> None:
    """The bag's cranes must be the lift's: a crane of the bag that is not in the config, or
    a lift crane the bag lacks, or a bag crane outside the lift is refused."""
    have = bag_cranes(rec)
    for crane in have:
        if crane not in cfg.cranes:
            raise InputError(f"{bag}: crane {crane!r} of the bag is not in the config (it has "
                             f"{', '.join(cfg.cranes)})")
    if not have:
        raise InputError(f"{bag}: no crane has load-pin or crane-state samples in the bag")
    if set(have) == set(cranes):
        return
    kind = "a dual lift" if len(cranes) == 2 else "a single lift"
    source = "--cranes" if option_given else "the config's lift"
    hint = "" if option_given else (
        f"; for a lift of the config's load on {', '.join(have)} alone give --cranes "
        f"{','.join(have)}" if len(have) <= 2 else "")
    raise InputError(f"{bag}: the bag has crane{'s' if len(have) > 1 else ''} "
                     f"{', '.join(have)}, {source} is {', '.join(cranes)} ({kind}){hint}")


def check_pins(rec, cfg, cranes, bag: str) -> None:
    """Each crane's pins: sensor ids 1 and 2 only, one pin per id (no stamp repeated by more
    than :data:`REPEATED_STAMP_SHARE` of the samples), a finite reading; each crane's state
    with the reeving's winches."""
    for p in rec.pins:
        if p.crane not in cranes or not np.asarray(p.t_s).size:
            continue
        where = f"{bag}: crane {p.crane}, load pin sensor_id {p.sensor_id}"
        if p.sensor_id not in PIN_SENSOR_IDS:
            raise InputError(f"{where}: a crane's pins are sensor_id "
                             f"{' and '.join(map(str, PIN_SENSOR_IDS))}")
        t = np.sort(np.asarray(p.t_s, dtype=float))
        repeated = int(np.count_nonzero(np.diff(t) <= 0.0))
        if repeated > REPEATED_STAMP_SHARE * t.size:
            raise InputError(f"{where}: {repeated} of {t.size} samples repeat another's stamp "
                             "(two pins publishing one sensor_id? each pin needs its own)")
        force = np.asarray(p.pin_force_N, dtype=float)
        if not np.isfinite(force).any():
            raise InputError(f"{where}: no finite reading in {force.size} samples")
    for s in rec.states:
        if s.crane not in cranes or not np.asarray(s.t_s).size:
            continue
        winches = cfg.cranes[s.crane].reeving.winches
        payout = np.asarray(s.winch_payout_m)
        n = payout.shape[1] if payout.ndim == 2 else 0
        if n != len(winches):
            raise InputError(f"{bag}: crane {s.crane}: the crane state has {n} winch payouts, "
                             f"the config's reeving has {len(winches)} winches "
                             f"({', '.join(winches)})")
