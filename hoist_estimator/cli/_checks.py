"""Checks the bag-reading subcommands share: does the bag fit the config, are its pins usable.

Everything here runs after the bag is read and before any model runs or anything is written;
each problem is one :class:`~hoist_estimator.errors.InputError` line naming the bag.
"""
from __future__ import annotations

import argparse

import numpy as np

from hoist_estimator.errors import ConfigError, InputError
from hoist_estimator.estimation.records import CraneStateSample, PinSample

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
    _check_lift_cranes(bag_cranes(rec), cfg, cranes, bag, option_given)


def _check_lift_cranes(have: list[str], cfg, cranes: tuple[str, ...], bag: str,
                       option_given: bool) -> None:
    """:func:`check_lift_matches_bag` on the bag's cranes ``have`` (:func:`bag_cranes`)."""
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
        t = np.sort(np.asarray(p.t_s, dtype=float))
        force = np.asarray(p.pin_force_N, dtype=float)
        _check_pin_stream(bag, p.crane, p.sensor_id, t.size,
                          int(np.count_nonzero(np.diff(t) <= 0.0)), force.size,
                          bool(np.isfinite(force).any()))
    for s in rec.states:
        if s.crane not in cranes or not np.asarray(s.t_s).size:
            continue
        payout = np.asarray(s.winch_payout_m)
        _check_state_stream(bag, cfg, s.crane, payout.shape[1] if payout.ndim == 2 else 0)


def _check_pin_stream(bag: str, crane: str, sensor_id: int, n: int, repeated: int,
                      n_force: int, any_finite: bool) -> None:
    """:func:`check_pins` on one pin's counts: ``n`` samples, ``repeated`` of them with the
    stamp of another (in stamp order), ``any_finite`` a finite reading among ``n_force``."""
    where = f"{bag}: crane {crane}, load pin sensor_id {sensor_id}"
    if sensor_id not in PIN_SENSOR_IDS:
        raise InputError(f"{where}: a crane's pins are sensor_id "
                         f"{' and '.join(map(str, PIN_SENSOR_IDS))}")
    if repeated > REPEATED_STAMP_SHARE * n:
        raise InputError(f"{where}: {repeated} of {n} samples repeat another's stamp "
                         "(two pins publishing one sensor_id? each pin needs its own)")
    if not any_finite:
        raise InputError(f"{where}: no finite reading in {n_force} samples")


def _check_state_stream(bag: str, cfg, crane: str, n: int) -> None:
    """:func:`check_pins` on one crane state stream with ``n`` winch payouts (its longest)."""
    winches = cfg.cranes[crane].reeving.winches
    if n != len(winches):
        raise InputError(f"{bag}: crane {crane}: the crane state has {n} winch payouts, "
                         f"the config's reeving has {len(winches)} winches "
                         f"({', '.join(winches)})")


class RunningChecks:
    """:func:`check_lift_matches_bag` and :func:`check_pins` on samples as they stream by
    (in stamp order per stream, as :class:`~hoist_estimator.io.recording_bag.SampleStream`
    yields them): running counts per stream, the same verdicts and messages at
    :meth:`finish`."""

    def __init__(self) -> None:
        self._pins: dict[tuple[str, int], list] = {}   # [n, repeated, last t, any finite]
        self._states: dict[str, int] = {}              # longest payout

    def observe(self, sample) -> None:
        """Count one sample (MruSample, PinSample or CraneStateSample; others are ignored)."""
        if isinstance(sample, PinSample):
            st = self._pins.get((sample.crane, sample.sensor_id))
            if st is None:
                st = self._pins[(sample.crane, sample.sensor_id)] = [0, 0, None, False]
            st[0] += 1
            if st[2] is not None and sample.t_s <= st[2]:
                st[1] += 1
            st[2] = sample.t_s
            if not st[3] and np.isfinite(float(sample.pin_force_N)):
                st[3] = True
        elif isinstance(sample, CraneStateSample):
            n = len(sample.winch_payout_m)
            self._states[sample.crane] = max(self._states.get(sample.crane, n), n)

    def bag_cranes(self) -> list[str]:
        """As :func:`bag_cranes` of the recording of the samples seen."""
        names: list[str] = []
        for crane in [*sorted(self._states), *(c for c, _ in sorted(self._pins))]:
            if crane not in names:
                names.append(crane)
        return names

    def finish(self, cfg, cranes: tuple[str, ...], bag: str, option_given: bool) -> None:
        """Raise the first problem as :func:`check_lift_matches_bag` then :func:`check_pins`
        would over the whole bag."""
        _check_lift_cranes(self.bag_cranes(), cfg, cranes, bag, option_given)
        for (crane, sid), (n, repeated, _, finite) in sorted(self._pins.items()):
            if crane in cranes:
                _check_pin_stream(bag, crane, sid, n, repeated, n, finite)
        for crane, n in sorted(self._states.items()):
            if crane in cranes:
                _check_state_stream(bag, cfg, crane, n)
