"""Validation of the live inputs: finite, in physical range, known, in time order, fresh.

:class:`InputValidator` checks each MRU, load-pin and crane-state sample before the estimator
uses it and keeps, per source, the stamp of the last accepted sample. A check returns an
:class:`InputCheck`: whether the sample is accepted and, if not, the INPUT_INVALID reasons
(:class:`~hoist_estimator.estimation.records.InputIssue`) the alarm manager turns into alarms.

Rules (limits in :class:`InputLimits`):

- required fields must be finite; the MRU accelerations may be NaN (not provided), not inf;
- physical ranges: |heave| <= 20 m, |roll|, |pitch| <= 0.35 rad, pin force in
  [0, 2.5 x rated per-pin force] (:func:`rated_pin_force_N`), boom angle in (0, pi/2),
  hoist length in (0, 500] m, one payout and one speed per winch, |winch speed| <= 2 m/s;
- the crane name and the pin's sensor id must be configured;
- a stamp older than the last accepted one of the same source is rejected (INPUT_INVALID,
  value = the step back [s]); an equal stamp is a duplicate, rejected silently and counted;
- a stamp older than the newest accepted stamp of *any* source by more than
  ``late_tolerance_s`` is accepted but flagged ``late`` (the estimator decides what to do);
- a stamp that runs ahead of the inputs' time by more than ``max_lead_s`` is held, not
  accepted (see "Stamps that run ahead" below);
- a source is stale (:meth:`InputValidator.stale_sources`) when its last accepted stamp is
  older than ``stale_timeout_s`` (``alarms.sensor_stale_timeout_s``);
- each source's rate (accepted samples per second of stamp time over the last
  ``rate_window_s``) is reported against its configured rate; outside
  ``[rate_low, rate_high]`` times the expected rate its diagnostic is WARN.

Stamps that run ahead
---------------------
The inputs' time is the newest accepted stamp of any source, run on by the receiver's clock
(:attr:`InputValidator.clock`, e.g. the node's ROS clock) since that sample was accepted;
before anything was accepted it is the clock itself (nothing without a clock). A sample
stamped more than ``max_lead_s`` ahead of it (one LoadPin stamped an hour ahead) is *held*:
not accepted, so it advances neither the source's stamp, nor the inputs' time, nor the
estimator's model time. It is then decided by the next samples:

- an accepted sample of any source while it is still more than ``max_lead_s`` ahead
  rejects it: INPUT_INVALID (field ``t_s``, value = the lead [s], limit = ``max_lead_s``),
  counted in ``ahead``. A single bad stamp is rejected within one sample period of the
  other inputs, and the next good sample of its source is accepted as usual;
- a sample of another group (the MRU and each crane are groups: the pins and the state of
  one crane may share one clock) that is itself ahead and within ``max_lead_s`` of it
  confirms a jump of the inputs' time (every input resumed after a pause longer than the
  clock saw, e.g. a bag played faster than real time, or a receiver without a clock): that
  sample is accepted and becomes the new time; the held samples are dropped without an
  alarm (counted in ``held``).

A source whose clock runs ahead on its own is rejected for as long as it does. Without a
clock, the very first sample has nothing to be compared with and is accepted.

Time is float seconds; the validator holds only its own state (no globals).
"""
from __future__ import annotations

import math
from collections import deque
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field

from hoist_estimator.estimation.records import (
    CraneStateSample,
    DiagnosticRecord,
    InputIssue,
    Level,
    MruSample,
    PinSample,
    Source,
)

__all__ = [
    "InputLimits",
    "CraneInputSpec",
    "InputCheck",
    "SourceCounts",
    "InputValidator",
    "rated_pin_force_N",
    "MRU_SOURCE",
]

#: The single MRU source.
MRU_SOURCE = Source("mru")

#: Absolute tolerance for comparing stamps [s] (float seconds from integer nanoseconds).
_TIME_EPS_S = 1e-9


def rated_pin_force_N(rated_capacity_N: float, falls: int, beta_rad: float) -> float:
    """Force on one load pin when the crane carries its rated capacity [N].

    The load is shared equally by the ``falls`` parallel falls (thesis 3.1.2), so each wire
    carries ``F_wire = rated / falls``; the pin sees both wires over its sheave,
    ``F_pin = 2 cos(beta) F_wire`` (thesis eq. 3.1 inverted).

    Parameters
    ----------
    rated_capacity_N : float
        Rated hook load of the crane [N] (``rated_capacity_t x 1000 x g``).
    falls : int
        Parallel falls between main fall axle and block (80 for 4x20).
    beta_rad : float
        Half-angle between the wire and the pin's measuring direction [rad].

    Returns
    -------
    float
        Pin force at rated load [N] (7100 t, 80 falls, beta 0: 1.741e6 N).
    """
    if falls <= 0:
        raise ValueError(f"falls must be > 0, got {falls!r}")
    return 2.0 * math.cos(beta_rad) * rated_capacity_N / falls


@dataclass(frozen=True, slots=True)
class InputLimits:
    """Physical bounds of the inputs (defaults documented per field).

    Attributes
    ----------
    heave_max_m : float
        Largest accepted |heave| [m]; default 20 m (well beyond any workable sea state).
    roll_max_rad, pitch_max_rad : float
        Largest accepted |roll|, |pitch| [rad]; default 0.35 rad (20 deg).
    pin_force_min_N : float
        Smallest accepted pin force [N]; default 0 (a pin only measures tension, thesis 3.1.2).
    pin_force_max_factor : float
        Largest accepted pin force as a multiple of the crane's rated per-pin force
        (:attr:`CraneInputSpec.rated_pin_force_N`) [-]; default 2.5.
    boom_angle_min_rad, boom_angle_max_rad : float
        Open interval of the boom angle [rad]; default (0, pi/2).
    hoist_length_max_m : float
        Largest hoist length [m]; default 500 m (interval (0, 500]).
    winch_speed_max_m_s : float
        Largest |winch speed| [m/s]; default 2 m/s.
    late_tolerance_s : float
        A sample older than the newest accepted stamp of any source by more than this is
        flagged late [s]; default 0.5 s (5 periods at 10 Hz; covers the 0.2 s pin latency).
    max_lead_s : float
        A stamp more than this ahead of the inputs' time is held and, unless another group
        confirms it, rejected (module docstring) [s]; default 1.0 s (10 periods at 10 Hz,
        far beyond the clock offsets of synchronised sensors and the network's reordering).
    rate_window_s : float
        Stamp-time window over which each source's rate is measured [s]; default 5 s.
    rate_low, rate_high : float
        A measured rate below ``rate_low`` or above ``rate_high`` times the expected rate
        makes the source's diagnostic WARN [-]; default 0.8 and 1.25.
    """

    heave_max_m: float = 20.0
    roll_max_rad: float = 0.35
    pitch_max_rad: float = 0.35
    pin_force_min_N: float = 0.0
    pin_force_max_factor: float = 2.5
    boom_angle_min_rad: float = 0.0
    boom_angle_max_rad: float = math.pi / 2
    hoist_length_max_m: float = 500.0
    winch_speed_max_m_s: float = 2.0
    late_tolerance_s: float = 0.5
    max_lead_s: float = 1.0
    rate_window_s: float = 5.0
    rate_low: float = 0.8
    rate_high: float = 1.25


@dataclass(frozen=True, slots=True)
class CraneInputSpec:
    """What the validator expects of one crane's inputs.

    Attributes
    ----------
    sensor_ids : tuple of int
        Configured load-pin sensor ids, e.g. ``(1, 2)``.
    n_winches : int
        Hoist winches, i.e. the length of ``winch_payout`` / ``winch_speed`` (4 for thialf).
    rated_pin_force_N : float
        Pin force at rated load [N] (:func:`rated_pin_force_N`); the pin upper bound is
        ``InputLimits.pin_force_max_factor`` times this.
    pin_rate_hz, state_rate_hz : float, optional
        Expected rate of each pin and of the crane state [Hz]; None: not checked.
    """

    sensor_ids: tuple[int, ...]
    n_winches: int
    rated_pin_force_N: float
    pin_rate_hz: float | None = None
    state_rate_hz: float | None = None


@dataclass(frozen=True, slots=True)
class InputCheck:
    """Outcome of checking one sample.

    Attributes
    ----------
    accepted : bool
        True when the estimator may use the sample.
    source : Source
        Stream the sample came on.
    issues : tuple of InputIssue
        INPUT_INVALID reasons (empty when accepted; empty for a silent duplicate).
    duplicate : bool
        True for a repeat of the last accepted stamp of this source (rejected, counted).
    late : bool
        True when accepted but older than the newest accepted stamp of any source by more
        than ``late_tolerance_s``.
    lateness_s : float
        Newest accepted stamp of any source minus this stamp [s] (0 when it is the newest).
    not_provided : tuple of str
        Optional fields that are NaN (MRU accelerations), e.g. ``("heave_accel",)``.
    held : bool
        True when the stamp runs ahead of the inputs' time: not accepted, decided by later
        samples (module docstring); no issue yet.
    lead_s : float
        How far the stamp is ahead of the inputs' time [s] (0 when not ahead).

    An accepted sample may carry issues: those of held samples of other sources that it
    rejected (their ``source`` names them).
    """

    accepted: bool
    source: Source
    issues: tuple[InputIssue, ...] = ()
    duplicate: bool = False
    late: bool = False
    lateness_s: float = 0.0
    not_provided: tuple[str, ...] = ()
    held: bool = False
    lead_s: float = 0.0


@dataclass(slots=True)
class SourceCounts:
    """Counters of one source (for diagnostics)."""

    accepted: int = 0
    """Samples accepted [-]."""
    rejected: int = 0
    """Samples rejected as invalid (not counting duplicates) [-]."""
    duplicates: int = 0
    """Samples rejected silently as duplicate stamps [-]."""
    late: int = 0
    """Accepted samples flagged late [-]."""
    ahead: int = 0
    """Samples rejected because their stamp ran ahead of the inputs' time (also counted in
    ``rejected``) [-]."""
    held: int = 0
    """Run-ahead samples dropped without an alarm (superseded by a newer one of the same
    source, or the first samples of a confirmed jump of the inputs' time) [-]."""


@dataclass(slots=True)
class _Track:
    group: str = ""
    expected_rate_hz: float | None = None
    last_s: float | None = None
    first_s: float | None = None
    held_s: float | None = None
    recent: deque = field(default_factory=deque)
    counts: SourceCounts = field(default_factory=SourceCounts)


class InputValidator:
    """Checks input samples and tracks per-source stamps and ages.

    Parameters
    ----------
    cranes : mapping of str to CraneInputSpec
        The configured cranes by name (order kept in every listing).
    stale_timeout_s : float
        A source is stale when its last accepted stamp is older than this [s]
        (``alarms.sensor_stale_timeout_s``).
    limits : InputLimits, optional
        Physical bounds; defaults as documented in :class:`InputLimits`.
    start_s : float, optional
        Time the inputs are expected from [s]; a source never heard from has age
        ``now - start_s``. When omitted, the first sample or the first
        :meth:`stale_sources` call sets it.
    mru_rate_hz : float, optional
        Expected MRU rate [Hz]; None: not checked.
    clock : callable, optional
        The receiver's clock in the stamps' time base [s] (or None while it has none), see
        :attr:`clock`.
    """

    def __init__(
        self,
        cranes: Mapping[str, CraneInputSpec],
        stale_timeout_s: float,
        limits: InputLimits | None = None,
        start_s: float | None = None,
        mru_rate_hz: float | None = None,
        clock: Callable[[], float | None] | None = None,
    ) -> None:
        if not cranes:
            raise ValueError("InputValidator needs at least one crane")
        if not stale_timeout_s > 0:
            raise ValueError(f"stale_timeout_s must be > 0, got {stale_timeout_s!r}")
        self._cranes: dict[str, CraneInputSpec] = dict(cranes)
        self._stale_timeout_s = float(stale_timeout_s)
        self.limits = limits if limits is not None else InputLimits()
        self._start_s = start_s
        self._newest_s: float | None = None
        self._newest_clock_s: float | None = None
        self.clock = clock
        """The receiver's clock [s, the stamps' time base], a callable returning a float or
        None (no clock yet, e.g. simulated time before the first /clock). The inputs' time
        runs on with it while no sample is accepted (module docstring); None: no clock."""
        self.unattributed_rejected = 0
        """Samples rejected for an unknown crane or sensor id [-]."""
        self.accepted_total = 0
        """Samples accepted, all sources [-]."""
        self._tracks: dict[Source, _Track] = {MRU_SOURCE: _Track("", mru_rate_hz)}
        for name, spec in self._cranes.items():
            self._tracks[Source("state", name)] = _Track(name, spec.state_rate_hz)
            for sid in spec.sensor_ids:
                self._tracks[Source("pin", name, sid)] = _Track(name, spec.pin_rate_hz)
        # the configured sources by (crane, sensor id) and crane (str and int keys only), and
        # the run-ahead stamps held now: a sample's usual checks without per-sample objects
        self._pin_src = {(src.crane, src.sensor_id): (src, track)
                         for src, track in self._tracks.items()
                         if src.kind == "pin" and type(src.crane) is str
                         and type(src.sensor_id) is int}
        self._state_src = {src.crane: (src, track) for src, track in self._tracks.items()
                           if src.kind == "state" and type(src.crane) is str}
        self._mru_track = self._tracks[MRU_SOURCE]
        self._n_held = 0

    # ----------------------------------------------------------------------------------------

    @classmethod
    def from_config(cls, cfg, limits: InputLimits | None = None, start_s: float | None = None,
                    cranes=None, clock: Callable[[], float | None] | None = None):
        """Build the validator of a :class:`~hoist_estimator.io.config.Config` (for the
        cranes named in ``cranes``, default all; others count as unknown cranes).

        Sensor ids are ``(1, 2)`` (two pins per crane, thesis 3.1.2); the winch count follows
        the reeving arrangement; the rated pin force is
        ``rated_pin_force_N(rated_capacity_t x 1000 x g, falls, pins.beta_rad)``; the
        expected rates are ``mru.rate_hz``, ``pins.rate_hz`` and ``state_rate_hz``.
        """
        from hoist_estimator.io.config import ARRANGEMENT_WINCHES

        g = cfg.gravity_m_per_s2
        specs = {
            name: CraneInputSpec(
                sensor_ids=(1, 2),
                n_winches=len(ARRANGEMENT_WINCHES[c.reeving.arrangement]),
                rated_pin_force_N=rated_pin_force_N(
                    c.rated_capacity_t * 1000.0 * g, c.reeving.falls, c.pins.beta_rad
                ),
                pin_rate_hz=c.pins.rate_hz,
                state_rate_hz=c.state_rate_hz,
            )
            for name, c in cfg.cranes.items() if cranes is None or name in cranes
        }
        return cls(specs, cfg.alarms.sensor_stale_timeout_s, limits, start_s,
                   mru_rate_hz=cfg.mru.rate_hz, clock=clock)

    @property
    def sources(self) -> tuple[Source, ...]:
        """Every expected source: the MRU, then per crane its state and its pins."""
        return tuple(self._tracks)

    @property
    def stale_timeout_s(self) -> float:
        """Staleness timeout [s]."""
        return self._stale_timeout_s

    def crane_spec(self, crane: str) -> CraneInputSpec:
        """What the validator expects of ``crane`` (KeyError if not configured)."""
        return self._cranes[crane]

    def last_stamp(self, source: Source) -> float | None:
        """Stamp of the last accepted sample of ``source`` [s], None if none yet."""
        return self._tracks[source].last_s

    def counts(self, source: Source) -> SourceCounts:
        """Counters of ``source`` (a copy)."""
        c = self._tracks[source].counts
        return SourceCounts(c.accepted, c.rejected, c.duplicates, c.late, c.ahead, c.held)

    @property
    def newest_s(self) -> float | None:
        """Newest accepted stamp of any source [s], None before the first."""
        return self._newest_s

    def input_time_s(self) -> float | None:
        """The inputs' time now [s]: the newest accepted stamp, run on by :attr:`clock`
        since it was accepted; before any, the clock (None without one)."""
        clock = self._clock_now()
        if self._newest_s is None:
            return clock
        if clock is None or self._newest_clock_s is None:
            return self._newest_s
        return self._newest_s + max(0.0, clock - self._newest_clock_s)

    def held(self) -> dict[Source, float]:
        """Run-ahead stamps held now, by source [s]."""
        return {s: t.held_s for s, t in self._tracks.items() if t.held_s is not None}

    def rate_hz(self, source: Source, now_s: float) -> float:
        """Accepted samples of ``source`` per second of stamp time over the last
        ``rate_window_s`` before ``now_s`` [Hz]; NaN until its first sample is that old."""
        track = self._tracks[source]
        span = self.limits.rate_window_s
        if track.first_s is None or now_s - track.first_s < span - _TIME_EPS_S:
            return math.nan
        lo = now_s - span + _TIME_EPS_S
        n = sum(1 for t in track.recent if lo < t <= now_s + _TIME_EPS_S)
        return n / span

    @property
    def duplicates(self) -> int:
        """Duplicate stamps rejected, all sources [-]."""
        return sum(t.counts.duplicates for t in self._tracks.values())

    # ----------------------------------------------------------------------------------------

    def check_mru(self, sample: MruSample) -> InputCheck:
        """Check one MRU sample.

        Heave, roll, pitch and their rates must be finite; accelerations may be NaN (listed in
        ``not_provided``) but not infinite. Range: ``|heave| <= heave_max_m``,
        ``|roll| <= roll_max_rad``, ``|pitch| <= pitch_max_rad``.
        """
        lim = self.limits
        src = MRU_SOURCE
        t = sample.t_s
        # the usual sample (plain finite floats in range): no issue to collect
        heave, roll, pitch = sample.heave_m, sample.roll_rad, sample.pitch_rad
        v3, v4, v5 = sample.heave_rate, sample.roll_rate, sample.pitch_rate
        a0, a1, a2 = sample.heave_accel, sample.roll_accel, sample.pitch_accel
        if (type(heave) is float and type(roll) is float and type(pitch) is float
                and type(v3) is float and type(v4) is float and type(v5) is float
                and type(a0) is float and type(a1) is float and type(a2) is float
                and _isfinite(heave) and _isfinite(roll) and _isfinite(pitch)
                and _isfinite(v3) and _isfinite(v4) and _isfinite(v5)
                and (_isnan(a0) or _isfinite(a0)) and (_isnan(a1) or _isfinite(a1))
                and (_isnan(a2) or _isfinite(a2))
                and not abs(heave) > lim.heave_max_m and not abs(roll) > lim.roll_max_rad
                and not abs(pitch) > lim.pitch_max_rad):
            if not (_isnan(a0) or _isnan(a1) or _isnan(a2)):
                return self._finish(src, t, [], (), self._mru_track)
            return self._finish(src, t, [], tuple(
                name for name, a in (("heave_accel", a0), ("roll_accel", a1),
                                     ("pitch_accel", a2)) if _isnan(a)))
        issues: list[InputIssue] = []
        add = _Collector(issues, t, src, None)
        for name, unit in (
            ("heave_m", "m"),
            ("roll_rad", "rad"),
            ("pitch_rad", "rad"),
            ("heave_rate", "m/s"),
            ("roll_rate", "rad/s"),
            ("pitch_rate", "rad/s"),
        ):
            add.finite(name, getattr(sample, name), unit)
        not_provided = []
        for name, unit in (
            ("heave_accel", "m/s^2"),
            ("roll_accel", "rad/s^2"),
            ("pitch_accel", "rad/s^2"),
        ):
            value = getattr(sample, name)
            if _is_nan(value):
                not_provided.append(name)
            else:
                add.finite(name, value, unit)
        add.abs_max("heave_m", sample.heave_m, lim.heave_max_m, "m")
        add.abs_max("roll_rad", sample.roll_rad, lim.roll_max_rad, "rad")
        add.abs_max("pitch_rad", sample.pitch_rad, lim.pitch_max_rad, "rad")
        return self._finish(src, t, issues, tuple(not_provided))

    def check_pin(self, sample: PinSample) -> InputCheck:
        """Check one load-pin sample.

        The crane and sensor id must be configured; the force must be finite and in
        ``[pin_force_min_N, pin_force_max_factor x rated_pin_force_N]``.
        """
        lim = self.limits
        crane, sid, force = sample.crane, sample.sensor_id, sample.pin_force_N
        if type(crane) is str and type(sid) is int and type(force) is float:
            # the usual sample: a configured pin, a finite force in range
            known = self._pin_src.get((crane, sid))
            if (known is not None and _isfinite(force) and not force < lim.pin_force_min_N
                    and not force > lim.pin_force_max_factor
                    * self._cranes[crane].rated_pin_force_N):
                return self._finish(known[0], sample.t_s, [], (), known[1])
        src = Source("pin", sample.crane, sample.sensor_id)
        t = sample.t_s
        spec = self._cranes.get(sample.crane)
        issues: list[InputIssue] = []
        add = _Collector(issues, t, src, sample.crane if spec is not None else None)
        if spec is None:
            add.unknown_crane(sample.crane, self._cranes)
            return self._reject(src, t, issues)
        if sample.sensor_id not in spec.sensor_ids:
            known = ", ".join(map(str, spec.sensor_ids))
            add.issue(
                "sensor_id",
                f"unknown load-pin sensor id {sample.sensor_id!r} on crane {sample.crane!r} "
                f"(configured: {known})",
                _as_float(sample.sensor_id),
            )
            return self._reject(src, t, issues)
        force = sample.pin_force_N
        if add.finite("pin_force_N", force, "N"):
            top = lim.pin_force_max_factor * spec.rated_pin_force_N
            if force < lim.pin_force_min_N:
                add.issue(
                    "pin_force_N",
                    f"pin force {force / 1e3:.1f} kN below the minimum "
                    f"{lim.pin_force_min_N / 1e3:.1f} kN",
                    force,
                    lim.pin_force_min_N,
                )
            elif force > top:
                add.issue(
                    "pin_force_N",
                    f"pin force {force / 1e3:.0f} kN above {lim.pin_force_max_factor:g} x the "
                    f"rated pin force {spec.rated_pin_force_N / 1e3:.0f} kN "
                    f"({top / 1e3:.0f} kN)",
                    force,
                    top,
                )
        return self._finish(src, t, issues, ())

    def check_crane_state(self, sample: CraneStateSample) -> InputCheck:
        """Check one crane-state sample.

        The crane must be configured; boom angle in (boom_angle_min_rad, boom_angle_max_rad),
        slew angle finite, hoist length in (0, hoist_length_max_m], one finite payout and one
        finite speed per winch with ``|speed| <= winch_speed_max_m_s``.
        """
        lim = self.limits
        crane = sample.crane
        if type(crane) is str and (known := self._state_src.get(crane)) is not None:
            # the usual sample: plain finite floats in range, one payout and speed per winch
            boom, slew = sample.boom_angle_rad, sample.slew_angle_rad
            length = sample.hoist_length_m
            pay, speed = sample.winch_payout_m, sample.winch_speed_m_s
            n = self._cranes[crane].n_winches
            v_max = lim.winch_speed_max_m_s
            if (type(boom) is float and type(slew) is float and type(length) is float
                    and type(pay) is tuple and type(speed) is tuple
                    and len(pay) == n and len(speed) == n
                    and _isfinite(boom) and lim.boom_angle_min_rad < boom < lim.boom_angle_max_rad
                    and _isfinite(slew) and _isfinite(length)
                    and 0.0 < length <= lim.hoist_length_max_m
                    and all(type(x) is float and _isfinite(x) for x in pay)
                    and all(type(x) is float and _isfinite(x) and not abs(x) > v_max
                            for x in speed)):
                return self._finish(known[0], sample.t_s, [], (), known[1])
        src = Source("state", sample.crane)
        t = sample.t_s
        spec = self._cranes.get(sample.crane)
        issues: list[InputIssue] = []
        add = _Collector(issues, t, src, sample.crane if spec is not None else None)
        if spec is None:
            add.unknown_crane(sample.crane, self._cranes)
            return self._reject(src, t, issues)
        boom = sample.boom_angle_rad
        boom_hi = lim.boom_angle_max_rad
        if add.finite("boom_angle_rad", boom, "rad") and not (
            lim.boom_angle_min_rad < boom < lim.boom_angle_max_rad
        ):
            add.issue(
                "boom_angle_rad",
                f"boom angle {boom:.4f} rad ({math.degrees(boom):.1f} deg) outside "
                f"({lim.boom_angle_min_rad:.4g}, {lim.boom_angle_max_rad:.4f}) rad",
                boom,
                boom_hi if boom >= boom_hi else lim.boom_angle_min_rad,
            )
        add.finite("slew_angle_rad", sample.slew_angle_rad, "rad")
        length = sample.hoist_length_m
        if add.finite("hoist_length_m", length, "m") and not (
            0.0 < length <= lim.hoist_length_max_m
        ):
            add.issue(
                "hoist_length_m",
                f"hoist length {length:.2f} m outside (0, {lim.hoist_length_max_m:g}] m",
                length,
                lim.hoist_length_max_m if length > 0 else 0.0,
            )
        for name, values, unit in (
            ("winch_payout_m", sample.winch_payout_m, "m"),
            ("winch_speed_m_s", sample.winch_speed_m_s, "m/s"),
        ):
            n = _length(values)
            if n != spec.n_winches:
                add.issue(
                    name,
                    f"{name} has {n} entries, expected {spec.n_winches} (one per winch)",
                    float(n),
                    float(spec.n_winches),
                )
                continue
            for i, value in enumerate(values):
                label = f"{name}[{i}]"
                if add.finite(label, value, unit) and name == "winch_speed_m_s":
                    add.abs_max(label, value, lim.winch_speed_max_m_s, unit)
        return self._finish(src, t, issues, ())

    # ----------------------------------------------------------------------------------------

    def stale_sources(self, now_s: float) -> list[tuple[Source, float]]:
        """Sources whose last accepted sample is older than the stale timeout.

        Parameters
        ----------
        now_s : float
            Current time [s] (wall/ROS clock live, the newest stamp in a replay).

        Returns
        -------
        list of (Source, float)
            ``(source, age_s)`` for each stale expected source, in :attr:`sources` order;
            age in s. A source never heard from has age ``now_s - start_s``.
        """
        if self._start_s is None:
            self._start_s = now_s
        out = []
        for src, track in self._tracks.items():
            ref = track.last_s if track.last_s is not None else self._start_s
            age = now_s - ref
            if age > self._stale_timeout_s + _TIME_EPS_S:
                out.append((src, age))
        return out

    def diagnostics(self, now_s: float) -> list[DiagnosticRecord]:
        """One record per expected source: STALE when stale, WARN when its rate is outside
        the band around the expected one, else OK; age, measured and expected rate
        (``rate_hz``, ``expected_rate_hz``; NaN / empty when not known) and the counters as
        values."""
        stale = dict(self.stale_sources(now_s))
        lim = self.limits
        records = []
        for src, track in self._tracks.items():
            c = track.counts
            age = now_s - track.last_s if track.last_s is not None else math.nan
            rate = self.rate_hz(src, now_s)
            expected = track.expected_rate_hz
            if src in stale:
                level = Level.STALE
                what = "no data yet" if track.last_s is None else "no data"
                message = f"{what} for {stale[src]:.1f} s (timeout {self._stale_timeout_s:g} s)"
            elif (expected is not None and math.isfinite(rate)
                  and not lim.rate_low * expected <= rate <= lim.rate_high * expected):
                level = Level.WARN
                message = (f"rate {rate:.1f} Hz, expected {expected:g} Hz "
                           f"({lim.rate_low:g}-{lim.rate_high:g} x)")
            else:
                level, message = Level.OK, "receiving"
            records.append(
                DiagnosticRecord(
                    level,
                    f"hoist_estimator/input/{src}",
                    message,
                    {
                        "age_s": f"{age:.3f}",
                        "rate_hz": f"{rate:.2f}",
                        "expected_rate_hz": "" if expected is None else f"{expected:g}",
                        "accepted": str(c.accepted),
                        "rejected": str(c.rejected),
                        "duplicates": str(c.duplicates),
                        "late": str(c.late),
                        "ahead": str(c.ahead),
                        "held": str(c.held),
                    },
                )
            )
        return records

    # ----------------------------------------------------------------------------------------

    def _reject(self, src: Source, t: float, issues: list[InputIssue]) -> InputCheck:
        track = self._tracks.get(src)
        if track is not None:
            track.counts.rejected += 1
        else:
            self.unattributed_rejected += 1
        return InputCheck(False, src, tuple(issues))

    def _finish(
        self, src: Source, t: float, issues: list[InputIssue], not_provided: tuple[str, ...],
        track: _Track | None = None,
    ) -> InputCheck:
        """Apply the time-order rules, then accept or reject (``track``: ``src``'s)."""
        if track is None:
            track = self._tracks[src]
        stamp_ok = _is_finite(t)
        if not stamp_ok:
            issues.insert(
                0,
                InputIssue(math.nan, src, src.crane, "t_s", f"{src} stamp is not finite ({t!r})",
                           _as_float(t)),
            )
        elif track.last_s is not None:
            step_back = track.last_s - t
            if abs(step_back) <= _TIME_EPS_S and not issues:
                track.counts.duplicates += 1
                return InputCheck(False, src, (), duplicate=True)
            if step_back > _TIME_EPS_S:
                issues.insert(
                    0,
                    InputIssue(
                        t,
                        src,
                        src.crane,
                        "t_s",
                        f"{src} stamp went back {step_back:.3f} s "
                        f"(from {track.last_s:.3f} s to {t:.3f} s)",
                        step_back,
                        0.0,
                    ),
                )
        if issues:
            track.counts.rejected += 1
            return InputCheck(False, src, tuple(issues), not_provided=not_provided)
        ref = self.input_time_s()
        lead = 0.0 if ref is None else t - ref
        if lead > self.limits.max_lead_s + _TIME_EPS_S:
            confirmed = any(
                other.held_s is not None and other.group != track.group
                and abs(other.held_s - t) <= self.limits.max_lead_s + _TIME_EPS_S
                for other in self._tracks.values()
            )
            if not confirmed:
                if track.held_s is not None:
                    track.counts.held += 1  # superseded by this one
                else:
                    self._n_held += 1
                track.held_s = t
                return InputCheck(False, src, (), held=True, lead_s=lead,
                                  not_provided=not_provided)
        else:
            lead = max(lead, 0.0)
        # accepted
        if self._start_s is None:
            self._start_s = t
        lateness = 0.0 if self._newest_s is None else max(self._newest_s - t, 0.0)
        late = lateness > self.limits.late_tolerance_s
        track.last_s = t
        if track.first_s is None:
            track.first_s = t
        recent = track.recent
        recent.append(t)
        span = 2.0 * self.limits.rate_window_s
        while recent and t - recent[0] > span:
            recent.popleft()
        counts = track.counts
        counts.accepted += 1
        self.accepted_total += 1
        if late:
            counts.late += 1
        if self._newest_s is None or t > self._newest_s:
            self._newest_s = t
            self._newest_clock_s = self._clock_now()
        return InputCheck(True, src, self._decide_held(t), late=late, lateness_s=lateness,
                          not_provided=not_provided, lead_s=lead)

    def _decide_held(self, t: float) -> tuple[InputIssue, ...]:
        """After a sample stamped ``t`` was accepted: reject the held stamps still more than
        ``max_lead_s`` ahead of the inputs' time, drop those that are not any more."""
        ref = self.input_time_s()
        if not self._n_held:
            return ()
        issues = []
        bound = self.limits.max_lead_s
        for src, track in self._tracks.items():
            th = track.held_s
            if th is None:
                continue
            track.held_s = None
            self._n_held -= 1
            lead = th - ref
            if lead > bound + _TIME_EPS_S:
                track.counts.rejected += 1
                track.counts.ahead += 1
                issues.append(InputIssue(
                    th, src, src.crane, "t_s",
                    f"{src} stamp {th:.3f} s is {lead:.1f} s ahead of the other inputs and "
                    f"the clock ({ref:.3f} s; bound {bound:g} s): rejected",
                    lead, bound))
            else:
                track.counts.held += 1
        return tuple(issues)

    def _clock_now(self) -> float | None:
        if self.clock is None:
            return None
        now = self.clock()
        return None if now is None or not math.isfinite(now) else float(now)


class _Collector:
    """Builds InputIssues for one sample."""

    __slots__ = ("issues", "t", "src", "crane")

    def __init__(self, issues: list[InputIssue], t: float, src: Source, crane: str | None):
        self.issues = issues
        self.t = t if _is_finite(t) else math.nan
        self.src = src
        self.crane = crane

    def issue(self, name: str, message: str, value: float = math.nan,
              limit: float = math.nan) -> None:
        self.issues.append(
            InputIssue(self.t, self.src, self.crane, name, f"{self.src}: {message}", value, limit)
        )

    def finite(self, name: str, value: object, unit: str) -> bool:
        """Record an issue unless ``value`` is a finite real number; return True when finite."""
        if _is_finite(value):
            return True
        self.issue(name, f"{name} is not a finite number ({value!r} {unit})", _as_float(value))
        return False

    def abs_max(self, name: str, value: float, limit: float, unit: str) -> None:
        if _is_finite(value) and abs(value) > limit:
            self.issue(name, f"|{name}| {abs(value):.4g} {unit} above {limit:g} {unit}",
                       float(value), limit)

    def unknown_crane(self, crane: object, cranes: Iterable[str]) -> None:
        known = ", ".join(repr(c) for c in cranes)
        self.issue("crane", f"unknown crane {crane!r} (configured: {known})")


_isfinite = math.isfinite
_isnan = math.isnan


def _is_finite(value: object) -> bool:
    """True for a finite real number (int, float, numpy scalar); False for bool, str, None."""
    if type(value) is float:   # the usual case, first
        return math.isfinite(value)
    if value is None or isinstance(value, (bool, str, bytes)):
        return False
    try:
        return math.isfinite(float(value))  # type: ignore[arg-type]
    except (TypeError, ValueError, OverflowError):
        return False


def _is_nan(value: object) -> bool:
    try:
        return math.isnan(float(value))  # type: ignore[arg-type]
    except (TypeError, ValueError):
        return False


def _as_float(value: object) -> float:
    try:
        return float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError, OverflowError):
        return math.nan


def _length(values: Sequence[float] | object) -> int:
    try:
        return len(values)  # type: ignore[arg-type]
    except TypeError:
        return -1
