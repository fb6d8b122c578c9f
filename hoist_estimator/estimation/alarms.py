"""Alarm logic of the live estimator: thresholds, hysteresis, latching, diagnostics.

:class:`AlarmManager` is a deterministic state machine per crane and per alarm code. It is
driven by :meth:`AlarmManager.update` (the estimator's outputs, plain floats in SI units) and
:meth:`AlarmManager.update_inputs` (the input validator's issues and stale list), and returns
an :class:`~hoist_estimator.estimation.records.AlarmEvent` only on a transition: a raise
(level WARN / ERROR / STALE) or a clear (level OK). The current state stays queryable
(:meth:`~AlarmManager.active`, :meth:`~AlarmManager.level`) and is summarised per crane as a
:class:`~hoist_estimator.estimation.records.DiagnosticRecord` for ``/diagnostics``.

Codes (``HookLoadAlarm.msg``) and their rules, with ``cfg`` the ``alarms:`` section:

- ``OVERLOAD`` (ERROR): hook load > overload_fraction x rated capacity; clears below
  overload_clear_fraction x rated (hysteresis).
- ``DAF_EXCEEDED`` (WARN): DAF > daf_design; clears below daf_design - DAF_CLEAR_MARGIN (0.02).
- ``SLACK_WIRE`` (ERROR): smallest fall/sling tension < slack_min_tension_N; clears at or
  above it. The estimator gives the model's smallest fall tension scaled to the estimated
  static load on the falls (hook load and block).
- ``SENSOR_DISAGREE`` (WARN): |measured - model-predicted pin1 - pin2 difference| >
  sensor_disagree_fraction x the per-pin static force ((static load + block weight) x
  2 cos(beta) / falls),
  floored at ``CraneAlarmLimits.pin_difference_floor_N``, plus ``PREDICTED_DIFFERENCE_SHARE``
  of the predicted difference's size, at every evaluation for ``DISAGREE_RAISE_DELAY_S``;
  clears at or below it.
- ``SENSOR_STALE`` (STALE): the MRU or one of the crane's own inputs (state, pins) is stale;
  clears when all are fresh.
- ``INPUT_INVALID`` (WARN): an invalid input concerning the crane; clears once
  ``latch_time_s`` has passed since the last one.
- ``MODEL_DIVERGENCE`` (WARN): |residual| > divergence_sigma x sigma at every evaluation for
  divergence_time_s; clears when back under for divergence_time_s / 2.
- ``FRICTION_ABNORMAL`` (WARN): the friction the estimator has learned (converged) lies
  outside the given bounds, as a multiple of the config's (a seized sheave or lost
  lubrication: a maintenance finding); clears when back inside.

Latching (no chatter): a raised alarm clears only after its hold condition (the clear side of
the hysteresis) has been false at every evaluation for ``latch_time_s`` (for
MODEL_DIVERGENCE: ``max(latch_time_s, divergence_time_s / 2)``). A condition that flickers
around a threshold keeps restarting that timer, so it gives one raise and, once it settles,
one clear. A code is evaluated only at an update that provides its measurement(s) finite;
INPUT_INVALID is evaluated at every update of its crane (so it can clear with time).

Time is float seconds. Updates for one crane are expected in non-decreasing time; an earlier
``t_s`` is treated as the latest time seen for that crane (timers never run backwards).
"""
from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass, field, replace

from hoist_estimator.estimation.records import (
    ALARM_CODES,
    AlarmEvent,
    DiagnosticRecord,
    InputIssue,
    Level,
    Source,
)

__all__ = [
    "DAF_CLEAR_MARGIN",
    "DISAGREE_FLOOR_SIGMAS",
    "CraneAlarmLimits",
    "crane_alarm_limits",
    "AlarmManager",
]

#: DAF_EXCEEDED clears below ``daf_design - DAF_CLEAR_MARGIN`` [-]. 0.02 is a fifth of the
#: 0.10 design allowance above static and several times the sampling scatter of a 60 s
#: window maximum, so a DAF hovering at the design value does not chatter.
DAF_CLEAR_MARGIN = 0.02

#: :meth:`CraneAlarmLimits.from_crane_config` floors the SENSOR_DISAGREE limit at this many
#: standard deviations of the difference of two pins' white noise (sqrt(2) x noise_std_N) [-],
#: so an unloaded crane (static share ~ 0) does not alarm on noise.
DISAGREE_FLOOR_SIGMAS = 5.0

#: Share of the model-predicted pin difference's size added to the SENSOR_DISAGREE limit [-]:
#: the split between the two pins comes from the friction of the sheaves between them, and
#: where the crane's mu_stat / mu_kin is not the config's the model's split is off by up to
#: half of itself while the winches move and after (a set-down at twice the config's friction
#: and 0.6 of its ratio in the friction-learning study), with both pins sound.
PREDICTED_DIFFERENCE_SHARE = 0.5

#: SENSOR_DISAGREE is raised only when the pins' difference has stayed beyond its limit this
#: long [s]: a failed or drifting pin disagrees for as long as it is faulty, while the sheaves
#: between the two pins slipping at once swing their difference by tens of kN for a fraction
#: of a second (a set-down at 1.9 x the config's friction: -15 to +30 kN within 0.6 s, one
#: 10 Hz sample beyond the 26.5 kN limit, with both pins sound). A pin that is wrong at
#: single readings only is an invalid input (INPUT_INVALID, the plausibility gate).
DISAGREE_RAISE_DELAY_S = 1.0

#: Absolute tolerance on time comparisons [s].
_TIME_EPS_S = 1e-9


@dataclass(frozen=True, slots=True)
class CraneAlarmLimits:
    """Per-crane constants of the alarm rules.

    Attributes
    ----------
    rated_capacity_N : float
        Rated hook load [N] (``rated_capacity_t x 1000 x g``).
    pin_force_per_hook_load : float
        Pin force per newton of hook load when the falls share the load equally [-]:
        ``2 cos(beta) / falls`` (thesis eq. 3.1 and 3.1.2). Times the static load and the
        block's weight it gives the per-pin static force, the reference of SENSOR_DISAGREE.
    pin_difference_floor_N : float
        Smallest SENSOR_DISAGREE limit [N] (noise floor; 0 for none).
    block_weight_N : float
        Weight of the main block [N]: the falls carry it with the hook load.
    """

    rated_capacity_N: float
    pin_force_per_hook_load: float
    pin_difference_floor_N: float = 0.0
    block_weight_N: float = 0.0

    @classmethod
    def from_crane_config(cls, crane, gravity_m_per_s2: float) -> "CraneAlarmLimits":
        """Limits of one :class:`~hoist_estimator.io.config.CraneConfig`.

        The floor is ``DISAGREE_FLOOR_SIGMAS x sqrt(2) x pins.noise_std_N`` (14.1 kN for the
        default 2 kN noise: 5 x 1.414 x 2 kN).
        """
        return cls(
            rated_capacity_N=crane.rated_capacity_t * 1000.0 * gravity_m_per_s2,
            pin_force_per_hook_load=2.0 * math.cos(crane.pins.beta_rad) / crane.reeving.falls,
            pin_difference_floor_N=DISAGREE_FLOOR_SIGMAS * math.sqrt(2.0) * crane.pins.noise_std_N,
            block_weight_N=crane.block_mass_kg * gravity_m_per_s2,
        )


def crane_alarm_limits(cfg) -> dict[str, CraneAlarmLimits]:
    """:class:`CraneAlarmLimits` of every crane of a :class:`~hoist_estimator.io.config.Config`."""
    g = cfg.gravity_m_per_s2
    return {name: CraneAlarmLimits.from_crane_config(c, g) for name, c in cfg.cranes.items()}


@dataclass(slots=True)
class _Latch:
    """Raise/clear state of one (crane, code)."""

    active: bool = False
    true_since: float | None = None
    """Start of the current run of evaluations with the raise condition true [s]."""
    false_since: float | None = None
    """While active: start of the current run with the hold condition false [s]."""
    event: AlarmEvent | None = None
    """While active: the raise event, value and message refreshed to the latest violation."""
    last_true_s: float = -math.inf
    """Last evaluation with the raise condition true [s] (INPUT_INVALID's latch)."""

    def step(self, t: float, raise_now: bool, hold_now: bool, raise_delay: float,
             clear_delay: float) -> str | None:
        """Advance to time ``t``; return ``"raise"``, ``"clear"`` or None."""
        if raise_now:
            if self.true_since is None:
                self.true_since = t
        else:
            self.true_since = None
        if not self.active:
            if raise_now and t - self.true_since >= raise_delay - _TIME_EPS_S:
                self.active = True
                self.false_since = None
                return "raise"
            return None
        if hold_now:
            self.false_since = None
            return None
        if self.false_since is None:
            self.false_since = t
        if t - self.false_since >= clear_delay - _TIME_EPS_S:
            self.active = False
            self.false_since = None
            self.true_since = None
            self.event = None
            return "clear"
        return None

    def true_since_or(self, t: float, raise_now: bool) -> float:
        """Start of the current run with the raise condition true, ``t`` if this evaluation
        starts one (for messages saying how long it has held) [s]."""
        return self.true_since if (raise_now and self.true_since is not None) else t

    def quiet(self, raise_now: bool) -> bool:
        """Neither raised nor to be raised: restart the raise timer (all :meth:`step`
        would do) and return True, so the caller need not evaluate the code in full (nor
        build its messages); False otherwise."""
        if raise_now or self.active:
            return False
        self.true_since = None
        return True


@dataclass(slots=True)
class _CraneState:
    limits: CraneAlarmLimits
    t_s: float = -math.inf
    latches: dict[str, _Latch] = field(default_factory=lambda: {c: _Latch() for c in ALARM_CODES})


class AlarmManager:
    """Raises and clears the hook-load alarms of every crane.

    Parameters
    ----------
    cfg : AlarmsConfig
        The ``alarms:`` section of the configuration.
    cranes : mapping of str to CraneAlarmLimits
        The configured cranes by name (:func:`crane_alarm_limits`); order kept in listings.
    gravity_m_per_s2 : float, optional
        g [m/s^2], only to write loads in tonnes in messages.
    daf_clear_margin : float, optional
        DAF_EXCEEDED hysteresis [-] (:data:`DAF_CLEAR_MARGIN`).
    """

    def __init__(
        self,
        cfg,
        cranes: Mapping[str, CraneAlarmLimits],
        *,
        gravity_m_per_s2: float = 9.81,
        daf_clear_margin: float = DAF_CLEAR_MARGIN,
    ) -> None:
        if not cranes:
            raise ValueError("AlarmManager needs at least one crane")
        self.cfg = cfg
        self._g = float(gravity_m_per_s2)
        self.daf_clear_margin = float(daf_clear_margin)
        self._cranes: dict[str, _CraneState] = {
            name: _CraneState(limits) for name, limits in cranes.items()
        }

    @classmethod
    def from_config(cls, cfg, cranes=None) -> "AlarmManager":
        """The manager of a :class:`~hoist_estimator.io.config.Config` (the cranes named in
        ``cranes``, default all)."""
        limits = {k: v for k, v in crane_alarm_limits(cfg).items()
                  if cranes is None or k in cranes}
        return cls(cfg.alarms, limits, gravity_m_per_s2=cfg.gravity_m_per_s2)

    @property
    def cranes(self) -> tuple[str, ...]:
        """Crane names in configuration order."""
        return tuple(self._cranes)

    # ----------------------------------------------------------------------------------------
    # Driving
    # ----------------------------------------------------------------------------------------

    def update(
        self,
        t_s: float,
        crane: str,
        *,
        hook_load_N: float | None = None,
        daf: float | None = None,
        min_tension_N: float | None = None,
        pin_difference_N: float | None = None,
        predicted_pin_difference_N: float | None = None,
        static_load_N: float | None = None,
        residual_N: float | None = None,
        residual_sigma_N: float | None = None,
        friction_scale: float | None = None,
        friction_bounds: tuple[float, float] | None = None,
    ) -> list[AlarmEvent]:
        """Evaluate the measurement alarms of one crane at time ``t_s``.

        A code is evaluated only when all its inputs are given and finite; others keep their
        state. INPUT_INVALID is advanced (it may clear) at every call.

        Parameters
        ----------
        t_s : float
            Time of the newest input used [s].
        crane : str
            Configured crane name.
        hook_load_N : float, optional
            Estimated true hook load [N] (OVERLOAD).
        daf : float, optional
            Dynamic amplification factor over the DAF window [-] (DAF_EXCEEDED).
        min_tension_N : float, optional
            Smallest fall/sling tension [N] (SLACK_WIRE).
        pin_difference_N, predicted_pin_difference_N, static_load_N : float, optional
            Measured and model-predicted pin1 - pin2 difference [N, raw pin force] and the
            static hook load [N] (SENSOR_DISAGREE; all three needed).
        residual_N, residual_sigma_N : float, optional
            Model residual (innovation) and its 1-sigma [N] (MODEL_DIVERGENCE; sigma > 0).
        friction_scale, friction_bounds : float, (float, float), optional
            Learned friction as a multiple of the config's [-], given once it has converged,
            and the range it should lie in (FRICTION_ABNORMAL; both needed).

        Returns
        -------
        list of AlarmEvent
            The raises and clears of this call, in :data:`ALARM_CODES` order.
        """
        state = self._state(crane)
        t = self._advance(state, t_s)
        cfg = self.cfg
        lim = state.limits
        latches = state.latches
        events: list[AlarmEvent] = []
        # (a code neither raised nor to be raised is not evaluated in full: _Latch.quiet)

        if _finite(hook_load_N):
            rated = lim.rated_capacity_N
            high = cfg.overload_fraction * rated
            low = cfg.overload_clear_fraction * rated
            load = float(hook_load_N)
            if not latches["OVERLOAD"].quiet(load > high):
                self._evaluate(
                    events, state, crane, "OVERLOAD", t, Level.ERROR,
                    raise_now=load > high, hold_now=load >= low, value=load,
                    limit=high, clear_limit=low,
                    raise_msg=lambda: (
                        f"hook load {self._t(load):.0f} t above "
                        f"{100 * cfg.overload_fraction:.0f} % of rated {self._t(rated):.0f} t"
                    ),
                    clear_msg=lambda: (
                        f"hook load {self._t(load):.0f} t back below "
                        f"{100 * cfg.overload_clear_fraction:.0f} % of rated "
                        f"{self._t(rated):.0f} t ({self._t(low):.0f} t)"
                    ),
                )
        if _finite(daf):
            value = float(daf)
            design = cfg.daf_design
            low = design - self.daf_clear_margin
            if not latches["DAF_EXCEEDED"].quiet(value > design):
                self._evaluate(
                    events, state, crane, "DAF_EXCEEDED", t, Level.WARN,
                    raise_now=value > design, hold_now=value >= low, value=value,
                    limit=design, clear_limit=low,
                    raise_msg=lambda: (
                        f"dynamic amplification factor {value:.3f} above the design value "
                        f"{design:.2f} (window {cfg.daf_window_s:g} s)"
                    ),
                    clear_msg=lambda: (
                        f"dynamic amplification factor {value:.3f} back below {low:.2f} "
                        f"(design {design:.2f} - margin {self.daf_clear_margin:g})"
                    ),
                )
        if _finite(min_tension_N):
            tension = float(min_tension_N)
            slack = cfg.slack_min_tension_N
            if not latches["SLACK_WIRE"].quiet(tension < slack):
                self._evaluate(
                    events, state, crane, "SLACK_WIRE", t, Level.ERROR,
                    raise_now=tension < slack, hold_now=tension < slack, value=tension,
                    limit=slack, clear_limit=slack,
                    raise_msg=lambda: (
                        f"minimum fall tension {tension / 1e3:.1f} kN below the slack limit "
                        f"{slack / 1e3:.1f} kN"
                    ),
                    clear_msg=lambda: (
                        f"minimum fall tension {tension / 1e3:.1f} kN back above the slack limit "
                        f"{slack / 1e3:.1f} kN"
                    ),
                )
        if _finite(pin_difference_N) and _finite(predicted_pin_difference_N) and _finite(
            static_load_N
        ):
            measured = float(pin_difference_N)
            predicted = float(predicted_pin_difference_N)
            deviation = abs(measured - predicted)
            share = (abs(float(static_load_N)) + lim.block_weight_N) * lim.pin_force_per_hook_load
            by_share = cfg.sensor_disagree_fraction * share
            model_part = PREDICTED_DIFFERENCE_SHARE * abs(predicted)
            limit = max(by_share, lim.pin_difference_floor_N) + model_part
            latch = latches["SENSOR_DISAGREE"]
            over = deviation > limit
            if not latch.quiet(over):
                if by_share >= lim.pin_difference_floor_N:
                    why = (f"{100 * cfg.sensor_disagree_fraction:g} % of the per-pin static "
                           f"force {share / 1e3:.1f} kN")
                else:
                    why = "pin noise floor"
                if model_part > 0.0:
                    why += (f" + {100 * PREDICTED_DIFFERENCE_SHARE:g} % of the modelled "
                            f"{abs(predicted) / 1e3:.1f} kN")
                since = latch.true_since_or(t, over)
                self._evaluate(
                    events, state, crane, "SENSOR_DISAGREE", t, Level.WARN,
                    raise_now=over, hold_now=over, value=deviation,
                    limit=limit, clear_limit=limit, raise_delay=DISAGREE_RAISE_DELAY_S,
                    raise_msg=lambda: (
                        f"load pins differ by {measured / 1e3:.1f} kN, {deviation / 1e3:.1f} kN "
                        f"more than the modelled {predicted / 1e3:.1f} kN "
                        f"(limit {limit / 1e3:.1f} kN = {why}) for {t - since:.1f} s"
                    ),
                    clear_msg=lambda: (
                        f"load pins agree again: {deviation / 1e3:.1f} kN from the modelled "
                        f"difference (limit {limit / 1e3:.1f} kN)"
                    ),
                )
        if _finite(residual_N) and _finite(residual_sigma_N) and residual_sigma_N > 0:
            residual = float(residual_N)
            limit = cfg.divergence_sigma * float(residual_sigma_N)
            latch = latches["MODEL_DIVERGENCE"]
            over = abs(residual) > limit
            if not latch.quiet(over):
                clear_delay = max(cfg.latch_time_s, 0.5 * cfg.divergence_time_s)
                since = latch.true_since_or(t, over)
                self._evaluate(
                    events, state, crane, "MODEL_DIVERGENCE", t, Level.WARN,
                    raise_now=over, hold_now=over, value=abs(residual),
                    limit=limit, clear_limit=limit,
                    raise_delay=cfg.divergence_time_s, clear_delay=clear_delay,
                    raise_msg=lambda: (
                        f"model residual {residual / 1e3:.1f} kN beyond {cfg.divergence_sigma:g} "
                        f"sigma ({limit / 1e3:.1f} kN) for {t - since:.1f} s"
                    ),
                    clear_msg=lambda: (
                        f"model residual {residual / 1e3:.1f} kN within {cfg.divergence_sigma:g} "
                        f"sigma ({limit / 1e3:.1f} kN) for {clear_delay:.1f} s"
                    ),
                )
        if _finite(friction_scale) and friction_bounds is not None:
            scale = float(friction_scale)
            lo, hi = friction_bounds
            out = not lo <= scale <= hi
            if not latches["FRICTION_ABNORMAL"].quiet(out):
                limit = hi if scale > hi else lo
                self._evaluate(
                    events, state, crane, "FRICTION_ABNORMAL", t, Level.WARN,
                    raise_now=out, hold_now=out, value=scale, limit=limit, clear_limit=limit,
                    raise_msg=lambda: (
                        f"learned sheave friction x{scale:.2f} of the config's, outside "
                        f"{lo:g}-{hi:g}: inspect the sheaves (seized sheave, lubrication)"
                    ),
                    clear_msg=lambda: (
                        f"learned sheave friction x{scale:.2f} of the config's, back inside "
                        f"{lo:g}-{hi:g}"
                    ),
                )
        self._step_invalid(events, state, crane, t, ())
        if len(events) > 1:
            events.sort(key=lambda e: ALARM_CODES.index(e.code))
        return events

    def update_inputs(
        self,
        t_s: float,
        issues: Iterable[InputIssue] = (),
        stale: Iterable[tuple[Source, float]] | None = None,
    ) -> list[AlarmEvent]:
        """Evaluate INPUT_INVALID and SENSOR_STALE of every crane at time ``t_s``.

        Parameters
        ----------
        t_s : float
            Current time [s].
        issues : iterable of InputIssue
            Invalid-input reasons from the validator since the last call. An issue whose
            ``crane`` is None or not configured concerns every crane.
        stale : list of (Source, float), optional
            :meth:`InputValidator.stale_sources` at ``t_s``; SENSOR_STALE is evaluated only when
            given. The MRU concerns every crane; a crane's state and pins concern that crane.

        Returns
        -------
        list of AlarmEvent
            Raises and clears, by crane then code.
        """
        by_crane: dict[str, list[InputIssue]] = {name: [] for name in self._cranes}
        for issue in issues:
            targets = [issue.crane] if issue.crane in by_crane else list(by_crane)
            for name in targets:
                by_crane[name].append(issue)
        stale_list = None if stale is None else list(stale)
        events: list[AlarmEvent] = []
        timeout = self.cfg.sensor_stale_timeout_s
        for name, state in self._cranes.items():
            t = self._advance(state, t_s)
            crane_events: list[AlarmEvent] = []
            if stale_list is not None and not state.latches["SENSOR_STALE"].quiet(
                    bool(stale_list)):
                mine = [(s, age) for s, age in stale_list if s.crane is None or s.crane == name]
                worst = max((age for _, age in mine), default=0.0)
                names = ", ".join(str(s) for s, _ in mine)
                self._evaluate(
                    crane_events, state, name, "SENSOR_STALE", t, Level.STALE,
                    raise_now=bool(mine), hold_now=bool(mine), value=worst,
                    limit=timeout, clear_limit=timeout,
                    raise_msg=lambda: (
                        f"no data from {names} for {worst:.1f} s (timeout {timeout:g} s)"
                    ),
                    clear_msg=lambda n=name: (
                        f"all inputs of crane {n} fresh again (timeout {timeout:g} s)"
                    ),
                )
            self._step_invalid(crane_events, state, name, t, by_crane[name])
            if len(crane_events) > 1:
                crane_events.sort(key=lambda e: ALARM_CODES.index(e.code))
            events.extend(crane_events)
        return events

    # ----------------------------------------------------------------------------------------
    # Queries
    # ----------------------------------------------------------------------------------------

    def active(self) -> list[AlarmEvent]:
        """The raised alarms, by crane then code: each is its raise event (``t_s`` of the raise)
        with value and message refreshed to the latest violation."""
        return [
            latch.event
            for state in self._cranes.values()
            for latch in state.latches.values()
            if latch.active and latch.event is not None
        ]

    def is_active(self, crane: str, code: str) -> bool:
        """True while ``code`` is raised on ``crane``."""
        return self._state(crane).latches[code].active

    def level(self, crane: str) -> Level:
        """Most severe active level of ``crane`` (ERROR > STALE > WARN > OK)."""
        state = self._state(crane)
        return Level.worst(
            [latch.event.level for latch in state.latches.values()
             if latch.active and latch.event is not None]
        )

    def restore(self, events: Iterable[AlarmEvent]) -> list[AlarmEvent]:
        """Mark these alarms active again (their raise events, e.g. from a state file written
        before a restart); returns those restored, for publishing. Each then clears by its
        own rule once its condition has been false for its hold time."""
        out = []
        for e in events:
            if e.crane not in self._cranes or e.code not in ALARM_CODES or not e.level:
                continue
            latch = self._cranes[e.crane].latches[e.code]
            latch.active = True
            latch.event = e
            latch.true_since = latch.false_since = None
            latch.last_true_s = e.t_s
            out.append(e)
        return out

    def diagnostics(self) -> list[DiagnosticRecord]:
        """One record per crane, ``hoist_estimator/<crane>/alarms``: level, the active codes
        as message (``"OK"`` when none), and every code as a value (``"OK"`` or
        ``"<LEVEL>: <message>"``)."""
        records = []
        for name, state in self._cranes.items():
            values: dict[str, str] = {}
            raised = []
            for code in ALARM_CODES:
                latch = state.latches[code]
                if latch.active and latch.event is not None:
                    values[code] = f"{latch.event.level.name}: {latch.event.message}"
                    raised.append(code)
                else:
                    values[code] = "OK"
            message = ", ".join(raised) if raised else "OK"
            records.append(
                DiagnosticRecord(self.level(name), f"hoist_estimator/{name}/alarms", message,
                                 values)
            )
        return records

    # ----------------------------------------------------------------------------------------
    # Internals
    # ----------------------------------------------------------------------------------------

    def _state(self, crane: str) -> _CraneState:
        try:
            return self._cranes[crane]
        except KeyError:
            known = ", ".join(map(repr, self._cranes))
            raise ValueError(f"unknown crane {crane!r} (configured: {known})") from None

    @staticmethod
    def _advance(state: _CraneState, t_s: float) -> float:
        if not math.isfinite(t_s):
            raise ValueError(f"alarm update time must be finite, got {t_s!r}")
        if t_s > state.t_s:
            state.t_s = float(t_s)
        return state.t_s

    def _t(self, force_N: float) -> float:
        """Force [N] as mass [t] for messages."""
        return force_N / self._g / 1000.0

    def _evaluate(
        self,
        events: list[AlarmEvent],
        state: _CraneState,
        crane: str,
        code: str,
        t: float,
        level: Level,
        *,
        raise_now: bool,
        hold_now: bool,
        value: float,
        limit: float,
        clear_limit: float,
        raise_msg: Callable[[], str],
        clear_msg: Callable[[], str],
        raise_delay: float = 0.0,
        clear_delay: float | None = None,
    ) -> None:
        latch = state.latches[code]
        delay = self.cfg.latch_time_s if clear_delay is None else clear_delay
        transition = latch.step(t, raise_now, hold_now, raise_delay, delay)
        if transition == "raise":
            latch.event = AlarmEvent(t, crane, level, code, raise_msg(), value, limit)
            events.append(latch.event)
        elif transition == "clear":
            events.append(AlarmEvent(t, crane, Level.OK, code, clear_msg(), value, clear_limit))
        elif latch.active and raise_now and latch.event is not None:
            latch.event = replace(latch.event, message=raise_msg(), value=value, limit=limit)

    def _step_invalid(self, events: list[AlarmEvent], state: _CraneState, crane: str, t: float,
                      issues: list[InputIssue] | tuple[()]) -> None:
        """INPUT_INVALID: raised by any issue, held until ``latch_time_s`` without a new one."""
        latch = state.latches["INPUT_INVALID"]
        latch_s = self.cfg.latch_time_s
        if issues:
            latch.last_true_s = t
        elif not latch.active:
            return
        if issues:
            first = issues[0]
            more = f" (and {len(issues) - 1} more)" if len(issues) > 1 else ""
            message = first.message + more
            value, limit = first.value, first.limit
            hold = True
        else:
            quiet_s = t - latch.last_true_s
            hold = quiet_s < latch_s - _TIME_EPS_S
            message = f"no invalid input on crane {crane} for {quiet_s:.1f} s (latch {latch_s:g} s)"
            value, limit = quiet_s, latch_s
        self._evaluate(
            events, state, crane, "INPUT_INVALID", t, Level.WARN,
            raise_now=bool(issues), hold_now=hold, value=value, limit=limit,
            clear_limit=latch_s, clear_delay=0.0,
            raise_msg=lambda: message,
            clear_msg=lambda: message,
        )


def _finite(value: float | None) -> bool:
    return value is not None and math.isfinite(value)
