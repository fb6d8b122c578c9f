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
- a source is stale (:meth:`InputValidator.stale_sources`) when its last accepted stamp is
  older than ``stale_timeout_s`` (``alarms.sensor_stale_timeout_s``).

Time is float seconds; the validator holds only its own state (no globals).
"""
from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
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
    """

    sensor_ids: tuple[int, ...]
    n_winches: int
    rated_pin_force_N: float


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
    """

    accepted: bool
    source: Source
    issues: tuple[InputIssue, ...] = ()
    duplicate: bool = False
    late: bool = False
    lateness_s: float = 0.0
    not_provided: tuple[str, ...] = ()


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


@dataclass(slots=True)
class _Track:
    last_s: float | None = None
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
    """

    def __init__(
        self,
        cranes: Mapping[str, CraneInputSpec],
        stale_timeout_s: float,
        limits: InputLimits | None = None,
        start_s: float | None = None,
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
        self.unattributed_rejected = 0
        """Samples rejected for an unknown crane or sensor id [-]."""
        sources = [MRU_SOURCE]
        for name, spec in self._cranes.items():
            sources.append(Source("state", name))
            sources.extend(Source("pin", name, sid) for sid in spec.sensor_ids)
        self._tracks: dict[Source, _Track] = {s: _Track() for s in sources}

    # ----------------------------------------------------------------------------------------

    @classmethod
    def from_config(cls, cfg, limits: InputLimits | None = None, start_s: float | None = None,
                    cranes=None):
        """Build the validator of a :class:`~hoist_estimator.io.config.Config` (for the
        cranes named in ``cranes``, default all; others count as unknown cranes).

        Sensor ids are ``(1, 2)`` (two pins per crane, thesis 3.1.2); the winch count follows
        the reeving arrangement; the rated pin force is
        ``rated_pin_force_N(rated_capacity_t x 1000 x g, falls, pins.beta_rad)``.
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
            )
            for name, c in cfg.cranes.items() if cranes is None or name in cranes
        }
        return cls(specs, cfg.alarms.sensor_stale_timeout_s, limits, start_s)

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
        return SourceCounts(c.accepted, c.rejected, c.duplicates, c.late)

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
        issues: list[InputIssue] = []
        t = sample.t_s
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
        """One record per expected source: STALE when stale, else OK; counters as values."""
        stale = dict(self.stale_sources(now_s))
        records = []
        for src, track in self._tracks.items():
            c = track.counts
            age = now_s - track.last_s if track.last_s is not None else math.nan
            if src in stale:
                level = Level.STALE
                what = "no data yet" if track.last_s is None else "no data"
                message = f"{what} for {stale[src]:.1f} s (timeout {self._stale_timeout_s:g} s)"
            else:
                level, message = Level.OK, "receiving"
            records.append(
                DiagnosticRecord(
                    level,
                    f"hoist_estimator/input/{src}",
                    message,
                    {
                        "age_s": f"{age:.3f}",
                        "accepted": str(c.accepted),
                        "rejected": str(c.rejected),
                        "duplicates": str(c.duplicates),
                        "late": str(c.late),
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
        self, src: Source, t: float, issues: list[InputIssue], not_provided: tuple[str, ...]
    ) -> InputCheck:
        """Apply the time-order rules, then accept or reject."""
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
        # accepted
        if self._start_s is None:
            self._start_s = t
        lateness = 0.0 if self._newest_s is None else max(self._newest_s - t, 0.0)
        late = lateness > self.limits.late_tolerance_s
        track.last_s = t
        track.counts.accepted += 1
        if late:
            track.counts.late += 1
        if self._newest_s is None or t > self._newest_s:
            self._newest_s = t
        return InputCheck(True, src, (), late=late, lateness_s=lateness,
                          not_provided=not_provided)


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


def _is_finite(value: object) -> bool:
    """True for a finite real number (int, float, numpy scalar); False for bool, str, None."""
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
