"""The live hook-load estimator (ROS-free): the model runs beside the crane, the pins correct it.

Fusion (why a per-pin Kalman filter on the static level, with the dynamics from the model)
------------------------------------------------------------------------------------------
The pins see the true load through two distortions: sheave friction scales each pin's wire
force away from the mean fall force by a factor that changes at every winch operation and
then stays (stick-slip, ~ +-5 %), and while the sheaves stick the pins under-read fast load
fluctuations. Both are what the reeving model computes. So:

1. The plant (the coupled model, driven by the measured vessel motion and winch payouts)
   predicts, for its current load, the wire force at each measuring sheave p_i, the mean
   fall force f = F_falls / falls and the true hook load H.
2. Each pin reading w_i (eq. 3.1) is corrected by the live friction factor c_i = p_i / f
   (w_i / c_i is the mean fall force the pin implies), and the model's dynamic part
   f - f_static is removed. What is left measures the static mean fall force; a scalar
   Kalman filter per pin (random walk, :mod:`static_filter`) averages the pin noise away.
   Its variance is the pin noise plus a fraction of the predicted dynamics (the model's
   dynamic uncertainty).
3. The static hook load is W = falls * mean_i(f_i) - block weight; the hook load is
   H = W + s (H_model - H_model,static) with s = W / H_model,static: the static part from the
   pins, the dynamic part from the model, which the friction does not attenuate.

A complementary filter with a fixed crossover would do step 3 too; the Kalman form gives the
crossover from the noise levels and a 1-sigma for free, and a pin that drops out simply stops
updating its filter (the estimate degrades to model-only with the last static level).

Inputs arrive in any order: they are checked on arrival (:class:`InputValidator`), held in a
reorder buffer and applied in stamp order, so a live run and an offline replay of the same
messages compute the same estimates. Each accepted MRU sample is a tick; without MRU the
ticks follow the pins at ``tick_hz``.

Times are float seconds (the node converts ROS time at its boundary); forces in N.
"""
from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass, field

import numpy as np

from hoist_estimator.estimation.alarms import AlarmManager
from hoist_estimator.estimation.crane_parameters import CraneParameters, LearnedFriction
from hoist_estimator.estimation.friction_learning import (CONVERGED, FrictionLearner,
                                                          FrictionLearningSettings)
from hoist_estimator.estimation.inputs import InputValidator
from hoist_estimator.estimation.plant import Plant, PlantOutput
from hoist_estimator.estimation.plausibility import PinGate, PlausibilitySettings
from hoist_estimator.estimation.records import (AlarmEvent, CraneStateSample, DiagnosticRecord,
                                                InputIssue, Level, MruSample, PinSample, Source)
from hoist_estimator.estimation.reorder import ReorderBuffer
from hoist_estimator.estimation.static_filter import CraneLoadFilter, LevelFilterSettings
from hoist_estimator.io.config import Config

__all__ = ["EstimatorSettings", "HookLoadEstimateRecord", "EstimatorOutput", "Estimator",
           "WINCH_IDLE", "WINCH_HOISTING", "WINCH_LOWERING", "STATUS_OK", "STATUS_LEARNING",
           "STATUS_REINITIALIZING", "STATUS_MODEL_ONLY", "SNAPSHOT_FORMAT"]

#: Version tag of :meth:`Estimator.snapshot`.
SNAPSHOT_FORMAT = "hoist_estimator/estimator_state/1"

WINCH_IDLE, WINCH_HOISTING, WINCH_LOWERING = 0, 1, 2

#: ``HookLoadEstimateRecord.status`` (``HookLoadEstimate.msg``): estimating with a converged
#: friction; the friction is still being learned (the sigma carries its uncertainty);
#: resumed from a state file, the model re-settling (``resume_settle_s``); no plausible pin
#: reading fused (the static load held, the dynamics from the model).
STATUS_OK, STATUS_LEARNING, STATUS_REINITIALIZING, STATUS_MODEL_ONLY = 0, 1, 2, 3


def _short_sum(values) -> float:
    """``float(np.sum(values))`` of a short sequence of floats, without numpy's per-call cost:
    below 8 elements numpy adds them one after the other, as here (same bits)."""
    n = len(values)
    if n == 2:
        return float(values[0]) + float(values[1])
    if n >= 8:
        return float(np.sum(values))
    total = 0.0
    for k in range(n):
        total = float(values[k]) if k == 0 else total + float(values[k])
    return total


def _short_mean(values) -> float:
    """``float(np.mean(values))`` of a short non-empty sequence of floats (same bits, see
    :func:`_short_sum`)."""
    n = len(values)
    return _short_sum(values) / n if n < 8 else float(np.mean(values))


@dataclass(frozen=True)
class EstimatorSettings:
    """Tuning of the estimator (all have documented defaults; the node exposes them).

    Attributes
    ----------
    reorder_latency_s : float
        Inputs are applied in stamp order once the newest stamp is this far ahead [s].
    tick_hz : float
        Tick rate when no MRU arrives [Hz].
    pin_max_age_s : float
        A pin reading older than this is not used in the corrected readings [s].
    history_s : float
        Model history kept to evaluate the model at a pin's stamp [s].
    dynamic_uncertainty : float
        1-sigma uncertainty of the model's dynamic part, as a fraction of it [-].
    reset_band : (float, float)
        The model is re-hung with the estimated load when W / (model static load) leaves it
        while idle (not while a support carries part of the model's load: the load's changes
        then go through the support, see ``load_follow_tau_s``).
    winch_speed_threshold_m_s : float
        |mean winch speed| above which the winches count as moving [m/s].
    load_follow_tau_s : float
        Time constant [s] with which the model's carried static load follows the estimated
        one while the winches move and until the operation is attributed (plants with
        ``carry``; 0: the model keeps its hung load). A load picked up during a hoist then
        loads the model's sheaves as the real ones. The model carries the filter's level, not
        the one published while it is held (``LevelFilterSettings.hold_during_operation``).
    idle_follow_s : float
        After the static filter moved a common change of the pins into the load while idle
        (``LevelFilterSettings.b_common_limit``), the model carries the estimated load for
        this long [s] (0: only while the winches move).
    operating_sigma_rel : float
        1-sigma of the static level while the winches move and until the operation is
        attributed, as a fraction of the model's
        friction step ``|c - 1|`` [-]: the model's sheaves pass from one stick-slip state to
        the other a little out of step with the real ones (measured in calm water: up to 0.2
        of the step, 1 % at the thesis friction, 2 % at 2.5 times it).
    operating_step_floor : float
        Smallest friction step ``|c - 1|`` the above is taken of [-]: mu_stat is not learned
        (only mu_kin, with mu_stat at the config's ratio), and a crane whose static friction
        is off that ratio passes between the states out of step by up to a few percent even
        where its kinetic friction (and so its step) is small; 0.05 is the config's step.
    innovation_window_s : float
        Time constant of the running mean of the squared normalised pin innovations [s];
        ``hook_load_sigma`` is widened by its square root where it exceeds 1 (the pins
        disagree with the model more than the filter's noise model says).
    resume_settle_s : float
        After a resume from a snapshot, estimates are flagged ``STATUS_REINITIALIZING`` for
        this long [s] (the model re-settles under the resumed load).
    init_settle_s : float
        After the estimator (re)starts, the model settles into the measured vessel motion
        from rest: the dynamic amplification (and DAF_EXCEEDED) is not evaluated for this
        long [s].
    level : LevelFilterSettings
    plausibility : PlausibilitySettings
        The gate that holds out pin readings the physics cannot explain
        (:mod:`plausibility`).
    friction : FrictionLearningSettings
        Online identification of each crane's sheave friction (:mod:`friction_learning`).
    """

    reorder_latency_s: float = 0.25
    tick_hz: float = 10.0
    pin_max_age_s: float = 0.5
    history_s: float = 2.0
    dynamic_uncertainty: float = 0.1
    reset_band: tuple[float, float] = (0.8, 1.25)
    winch_speed_threshold_m_s: float = 0.01
    load_follow_tau_s: float = 4.0
    idle_follow_s: float = 30.0
    operating_sigma_rel: float = 0.2
    operating_step_floor: float = 0.05
    innovation_window_s: float = 20.0
    resume_settle_s: float = 5.0
    init_settle_s: float = 10.0
    level: LevelFilterSettings = LevelFilterSettings()
    plausibility: PlausibilitySettings = PlausibilitySettings()
    friction: FrictionLearningSettings = FrictionLearningSettings()


@dataclass(frozen=True)
class HookLoadEstimateRecord:
    """One estimate of one crane (the fields of ``HookLoadEstimate.msg``, SI units).

    Attributes
    ----------
    t_s : float, time of the tick [s]
    crane : str
    hook_load_N, hook_load_sigma_N, static_load_N : [N]
    dynamic_amplification : [-] max over the DAF window of hook load / static load
    plc_load_N : [N] constant-C_f PLC reading (eq. 3.2) minus the block's weight (tare)
    corrected_load_N : [N] pins corrected by the live friction model (instantaneous)
    pin_wire_force_corrected_N : tuple [N] per sensor, in sensor-id order
    correction_factor : [-] live C_f = mean fall force / mean measuring-sheave force (eq. 3.3)
    winch_mode : int, 0 idle, 1 hoisting, 2 lowering
    sheaves_stuck : bool
    model_residual_N : [N] measured minus predicted pins, in hook-load units
    model_only : bool, no fresh pin reading was used (degraded)
    status : int, one of the ``STATUS_*`` constants
    """

    t_s: float
    crane: str
    hook_load_N: float
    hook_load_sigma_N: float
    static_load_N: float
    dynamic_amplification: float
    plc_load_N: float
    corrected_load_N: float
    pin_wire_force_corrected_N: tuple[float, ...]
    correction_factor: float
    winch_mode: int
    sheaves_stuck: bool
    model_residual_N: float
    model_only: bool = False
    status: int = STATUS_OK


@dataclass
class EstimatorOutput:
    """What one call of :meth:`Estimator.process` produced."""

    estimates: list[HookLoadEstimateRecord] = field(default_factory=list)
    alarms: list[AlarmEvent] = field(default_factory=list)
    issues: list[InputIssue] = field(default_factory=list)

    def extend(self, other: EstimatorOutput) -> None:
        self.estimates += other.estimates
        self.alarms += other.alarms
        self.issues += other.issues


@dataclass
class _Crane:
    name: str
    falls: int
    n_sensors: int
    cos_beta: float
    block_weight_N: float
    plc_cf: float
    noise_wire_N: float
    state: CraneStateSample | None = None
    pins: dict[int, PinSample] = field(default_factory=dict)
    pending: list[PinSample] = field(default_factory=list)
    filter: CraneLoadFilter | None = None
    history: deque = field(default_factory=deque)
    # the DAF window's running maximum: (t, ratio) of the finite ratios that can still be
    # the window's largest, ratios decreasing from the front (a monotone deque)
    daf_window: deque = field(default_factory=deque)
    last_residual_sigma_N: float = float("nan")
    nis: float = 1.0                # running mean of the squared normalised innovations [-]
    nis_t: float = -math.inf
    friction: FrictionLearner | None = None
    model_scale: float = 1.0        # friction scale the plant runs with [-]
    was_operating: bool = False
    fold_from: float | None = None  # the model's c before a friction change [-]
    gate: PinGate | None = None
    mode_of: CraneStateSample | None = None   # the crane state ``mode`` was computed for
    mode: int = 0
    judge: object = None            # the attribution's verdict on an operation under way
    carry_static_N: float = float("nan")  # the static load the model carries [N]
    # relative variance of a level read off neutral at a start, while the sheaves stick and
    # while they slip (Estimator._off_neutral_var) [-]
    start_level_var: float = 0.0
    start_level_var_slip: float = 0.0
    # no operation judged since a start with nothing saved, or since a set-down
    start_unknown: bool = False


class Estimator:
    """Estimate every crane's true hook load from the measured inputs (see module docstring).

    Parameters
    ----------
    cfg : Config
    plant : Plant
        The model run beside the crane (e.g. :class:`~hoist_estimator.estimation.plant.
        ReevingPlant` or the coupled plant). Its cranes are estimated.
    settings : EstimatorSettings
    learned : CraneParameters, optional
        What is known of the cranes (a parameters file of the node, ``replay`` or
        ``calibrate``): the friction learner starts from it instead of the config.
    """

    def __init__(self, cfg: Config, plant: Plant, settings: EstimatorSettings = EstimatorSettings(),
                 learned: CraneParameters | None = None) -> None:
        self.cfg = cfg
        self.plant = plant
        self.settings = settings
        self.validator = InputValidator.from_config(cfg, cranes=plant.cranes)
        self.alarms = AlarmManager.from_config(cfg, cranes=plant.cranes)
        self._buffer = ReorderBuffer(settings.reorder_latency_s)
        self._cranes: dict[str, _Crane] = {}
        for name in plant.cranes:
            c = cfg.cranes[name]
            self._cranes[name] = _Crane(
                name=name, falls=plant.falls(name), n_sensors=2,
                cos_beta=math.cos(c.pins.beta_rad), block_weight_N=plant.block_weight_N(name),
                plc_cf=c.pins.plc_correction_factor,
                noise_wire_N=c.pins.noise_std_N * 0.5 / math.cos(c.pins.beta_rad))
            self._cranes[name].friction = self._friction_prior(name, learned)
            self._apply_friction(self._cranes[name])   # a learned prior: the plant runs it
            self._cranes[name].gate = PinGate(2, settings.plausibility)
        self._mru: MruSample | None = None
        self._last_tick = -math.inf
        self._last_follow = -math.inf
        self._initialized = False
        self._resume: dict | None = None
        self._reinit_until = -math.inf
        self._daf_from = math.inf
        self._now = -math.inf
        self._pending_issues: list[InputIssue] = []
        self._gate_issues: list[InputIssue] = []
        self.ticks = 0

    def _friction_prior(self, crane: str, learned: CraneParameters | None) -> FrictionLearner:
        fc = self.cfg.effects.sheave_friction
        prior = None if learned is None else learned.friction.get(crane)
        if prior is None:
            fl = FrictionLearner.from_prior(fc.mu_kin, fc.mu_stat, self.settings.friction)
        else:
            fl = FrictionLearner.from_prior(fc.mu_kin, fc.mu_stat, self.settings.friction,
                                            mu_kin=prior.mu_kin, log_sigma=prior.log_sigma,
                                            operations=prior.operations)
        return fl

    def _apply_friction(self, c: _Crane) -> None:
        """At the start of an operation (and for a prior from a parameters file): the plant
        runs the crane with the learned friction."""
        fl = c.friction
        set_friction = getattr(self.plant, "set_friction", None)
        if (set_friction is None or fl.scale == c.model_scale or fl.mu_kin_config <= 0
                or not self.cfg.effects.is_enabled("sheave_friction")):
            return
        set_friction(c.name, fl.mu_kin, fl.mu_stat)
        c.model_scale = fl.scale
        # the model's stuck sheaves slip to the new friction at the next step; the crane's
        # do not: that jump of the model's c is folded into the pin factors
        c.fold_from = c.filter.model_level if c.filter is not None else None

    def learned_parameters(self, source: str = "") -> CraneParameters:
        """What the estimator has learned of each crane, for a parameters file."""
        return CraneParameters({
            c.name: LearnedFriction(c.friction.mu_kin, c.friction.mu_stat,
                                    c.friction.log_sigma, c.friction.operations)
            for c in self._cranes.values()}, source)

    def friction(self, crane: str) -> FrictionLearner:
        """The friction learner of ``crane`` (its state, decisions and uncertainty)."""
        return self._cranes[crane].friction

    def _attribution_rule(self, c: _Crane):
        """The static filter's attribution rule for crane ``c``: the friction learner decides
        whether an operation's change is friction, and the plant runs with what it learned."""
        learner = c.friction
        learn = (self.settings.friction.enabled and learner.mu_kin_config > 0
                 and self.cfg.effects.is_enabled("sheave_friction"))
        if not learn:
            return None

        def rule(change: float, model_level: float, crane_level: float,
                 level_var: float = 0.0) -> tuple[bool, float, float]:
            resting = getattr(self.plant, "resting", False)
            if resting:
                d = learner.decide_supported(change, model_level, crane_level)
                if d is not None:
                    # nothing learned: the crane's sheaves may stand anywhere within the
                    # model's new step, as at a start off neutral
                    if c.start_unknown:
                        self._sheaves_unknown(c, model_level)
                    return d.friction, d.level_factor, d.level_var
            # an operation judged (the load hanging, or lifted off): how the crane's sheaves
            # stand is known from it
            c.start_level_var = c.start_level_var_slip = 0.0
            c.start_unknown = False
            d = learner.decide(change, model_level, crane_level, c.model_scale,
                               level_var if learner.settings.learn_level else 0.0)
            if not d.friction and resting:
                # a set-down: the load rests on its support again, and the crane's stuck
                # sheaves stand where its unloading left them, as at a start on the barge
                c.start_unknown = True
                self._sheaves_unknown(c, model_level)
            return d.friction, d.level_factor, d.level_var

        return rule

    def _sheaves_unknown(self, c: _Crane, model_level: float) -> None:
        """The crane's sheaves stand where the model only guesses them (its c at
        ``model_level``): the sigma's terms while they stick and while they slip."""
        c.start_level_var = self._off_neutral_var(c, model_level, True)
        c.start_level_var_slip = self._off_neutral_var(c, model_level, False)

    @staticmethod
    def _off_neutral_var(c: _Crane, model_level: float, stuck: bool) -> float:
        """Relative variance [-] of a level read through a model whose sheaves stand off
        neutral at ``model_level`` (its c) with nothing learned of how the crane's stand.

        The crane's c is taken anywhere on either side of neutral, uniformly, within the
        model's step at a friction 2 sigma above the learner's; while the sheaves stick
        (``stuck``) that step is widened by ``start_state_stat_factor`` over the learned
        friction scale (at least 1), for the static friction that is not learned. The
        variance is about the model's c, plus the friction share of the level; 0 with the
        model at neutral. While an operation runs the sheaves slip at the kinetic friction
        and the widening does not apply. A set-down's payout and its unloading grade the
        fall tensions opposite ways, so with another friction than the model's the crane's
        sheaves may stand on the other side of neutral (measured: the crane's c 0.94 where
        the model's was 1.025, at 2 x mu_kin and 2.3 x mu_stat)."""
        fs = c.friction.settings
        dev = model_level - 1.0
        if abs(dev) < 1e-9:
            return 0.0          # the model at neutral (a free-hanging start)
        # the static friction the crane may have, over the model's (which runs mu_stat at
        # the config's ratio to the learned mu_kin)
        stat = max(fs.start_state_stat_factor / c.friction.scale, 1.0) if stuck else 1.0
        wide = abs(dev) * math.exp(2.0 * fs.sensitivity * c.friction.log_sigma) * stat
        return dev ** 2 + wide ** 2 / 3.0 + c.friction.level_sigma(model_level) ** 2

    def _provisional_rule(self, c: _Crane):
        """The verdict of :meth:`_attribution_rule`'s rule on an operation still under way,
        with nothing learned (None where the fixed threshold decides)."""
        if self._attribution_rule(c) is None:
            return None
        learner = c.friction

        def judge(change: float, model_level: float, crane_level: float,
                  level_var: float = 0.0) -> bool:
            return learner.is_friction(change, model_level, crane_level, c.model_scale,
                                       level_var if learner.settings.learn_level else 0.0)

        return judge

    # ------------------------------------------------------------------ inputs
    def push(self, sample: MruSample | PinSample | CraneStateSample) -> list[InputIssue]:
        """Check a sample on arrival and queue it for :meth:`process`; returns its issues."""
        if isinstance(sample, MruSample):
            check = self.validator.check_mru(sample)
        elif isinstance(sample, PinSample):
            check = self.validator.check_pin(sample)
        elif isinstance(sample, CraneStateSample):
            check = self.validator.check_crane_state(sample)
        else:
            raise TypeError(f"not a sample: {type(sample).__name__}")
        if check.issues:
            self._pending_issues += check.issues
        if check.accepted:
            # equal stamps: crane states, then pins, then the MRU sample (the tick) last, so a
            # tick at t uses every input stamped t whatever order they arrived in
            rank = ((2,) if isinstance(sample, MruSample) else
                    (1, sample.crane, sample.sensor_id) if isinstance(sample, PinSample) else
                    (0, sample.crane))
            if not self._buffer.push(sample.t_s, sample, rank):
                self._pending_issues.append(InputIssue(
                    sample.t_s, check.source, getattr(sample, "crane", None), "stamp",
                    f"{check.source} sample {self._now - sample.t_s:.2f} s late: dropped",
                    self._now - sample.t_s, self.settings.reorder_latency_s))
        return list(check.issues)

    @property
    def late_dropped(self) -> int:
        """Samples that arrived after their stamp had been processed."""
        return self._buffer.late

    # ------------------------------------------------------------------ processing
    def process(self, *, flush: bool = False, now_s: float | None = None) -> EstimatorOutput:
        """Apply the samples that are ready (all with ``flush``; with ``now_s`` also those
        older than ``now_s`` minus the reorder latency); tick where due."""
        out = EstimatorOutput()
        issues, self._pending_issues = self._pending_issues, []
        out.issues += issues
        ready = self._buffer.flush() if flush else self._buffer.pop_ready(now_s)
        if issues and not ready:
            out.alarms += self.alarms.update_inputs(max(self._now, 0.0), issues, None)
            issues = []
        for t, sample in ready:
            self._now = max(self._now, t)
            if isinstance(sample, MruSample):
                self._mru = sample
                out.extend(self._tick(t, issues))
                issues = []
            elif isinstance(sample, PinSample):
                crane = self._cranes.get(sample.crane)
                if crane is not None:
                    crane.pins[sample.sensor_id] = sample
                    crane.pending.append(sample)
                if self._mru_stale(t) and t - self._last_tick >= 1.0 / self.settings.tick_hz:
                    out.extend(self._tick(t, issues))
                    issues = []
            else:
                crane = self._cranes.get(sample.crane)
                if crane is not None:
                    crane.state = sample
        if issues:
            out.alarms += self.alarms.update_inputs(max(self._now, 0.0), issues, None)
        return out

    def idle(self, now_s: float) -> EstimatorOutput:
        """Call periodically when inputs may have stopped: applies what is due by ``now_s``
        [s, input time] and raises SENSOR_STALE for every input older than the timeout."""
        out = self.process(now_s=now_s)
        self._now = max(self._now, now_s)
        out.alarms += self.alarms.update_inputs(now_s, (), self.validator.stale_sources(now_s))
        return out

    def _mru_stale(self, t: float) -> bool:
        return self._mru is None or t - self._mru.t_s > self.validator.stale_timeout_s

    def _payout(self, crane: _Crane, t: float) -> np.ndarray:
        """Winch payout at ``t``: the newest crane state, not extrapolated (an extrapolation
        overshoots when the winches stop and the correction would reverse the wire over the
        sheaves, which friction punishes)."""
        return np.asarray(crane.state.winch_payout_m, dtype=float)

    def _vessel(self, t: float) -> np.ndarray | None:
        m = self._mru
        if m is None or self._mru_stale(t):
            return None
        v = np.array([m.heave_m, m.roll_rad, m.pitch_rad, m.heave_rate, m.roll_rate,
                      m.pitch_rate, m.heave_accel, m.roll_accel, m.pitch_accel], dtype=float)
        return v

    def _try_initialize(self, t: float) -> bool:
        hooks, payouts = {}, {}
        resume = (self._resume or {}).get("cranes", {})
        for c in self._cranes.values():
            fresh = [p for p in c.pins.values() if t - p.t_s <= self.settings.pin_max_age_s]
            if c.state is None or len(fresh) < 1:
                return False
            if c.name in resume:
                hooks[c.name] = float(resume[c.name]["static_load_N"])
            else:
                wires = [0.5 * p.pin_force_N / c.cos_beta for p in fresh]
                f0 = float(np.mean(wires))
                hooks[c.name] = f0 * c.falls - c.block_weight_N
            payouts[c.name] = self._payout(c, t)
        self.plant.reset(t, hooks, payouts)
        for c in self._cranes.values():
            f0 = (hooks[c.name] + c.block_weight_N) / c.falls
            saved = resume.get(c.name)
            sigma = 0.05 if saved is None else float(saved.get("static_sigma_rel", 0.005))
            c.filter = CraneLoadFilter(f0, sigma * f0, c.n_sensors, self.settings.level)
            c.filter.rule = self._attribution_rule(c)
            c.judge = self._provisional_rule(c)
            c.start_level_var = c.start_level_var_slip = 0.0
            c.start_unknown = saved is None and c.filter.rule is not None
            if c.start_unknown:
                # a model started off neutral (a load resting on its support, the winches
                # having paid out) reads the pins through its own guess of the sheaves'
                # state and the config's friction: until an operation is attributed, the
                # crane's c may be anywhere within the model's step at a friction 2 sigma
                # above the learner's (uniform), plus the friction share of the level
                model = self.plant.output(c.name)
                f_model = model.fall_force_N / c.falls
                n_pins = min(c.n_sensors, model.pin_wire_force_N.size)
                if f_model > 0 and n_pins:
                    c0 = float(np.mean(model.pin_wire_force_N[:n_pins])) / f_model
                    self._sheaves_unknown(c, c0)
            if saved is not None:
                # the crane's sheaves are where they were; the re-settled model's are neutral:
                # the pin factors carry the crane's correction ratio over the model's new one
                model = self.plant.output(c.name)
                f_model = model.fall_force_N / c.falls
                b = [float(ratio) / (model.pin_wire_force_N[i] / f_model)
                     for i, ratio in enumerate(saved.get("crane_ratio", [])[:c.n_sensors])
                     if f_model > 0 and i < model.pin_wire_force_N.size]
                c.filter.set_pin_factors(b)
                self._reinit_until = t + self.settings.resume_settle_s
            c.history.clear()
            c.pending.clear()
        self._resume = None
        self._initialized = True
        self._daf_from = t + self.settings.init_settle_s
        return True

    # ------------------------------------------------------------------ restart
    def snapshot(self) -> dict:
        """What a restart needs to resume where this estimator is (plain types, for a state
        file): per crane the static load [N] and its relative 1-sigma, the crane's correction
        ratio per pin (the pin factor times the model's ratio: where the real sheaves stuck),
        the learned friction, and the active alarms; ``t_s``, the input time [s]. Empty of
        cranes before the first estimate. During an operation (and until it is attributed)
        the level before it is saved, as if the operation leaves the load as it was."""
        cranes = {}
        if self._initialized:
            for c in self._cranes.values():
                model = self.plant.output(c.name)
                f_model = model.fall_force_N / c.falls
                n = min(c.n_sensors, model.pin_wire_force_N.size)
                f = c.filter.f
                # an operation not yet attributed is taken for the friction it usually is
                # (free hanging): the level before it, the pins' step in the crane's ratio
                f_saved = c.filter.level_before_operation or f
                ratio = [float(c.filter.b(i + 1) * model.pin_wire_force_N[i] / f_model
                               * f / f_saved) if f_model > 0 else 1.0 for i in range(n)]
                f = f_saved
                cranes[c.name] = {
                    "static_load_N": float(f * c.falls - c.block_weight_N),
                    "static_sigma_rel": float(math.sqrt(c.filter.f_var) / f) if f > 0 else 1.0,
                    "crane_ratio": ratio}
        alarms = [{"t_s": float(a.t_s), "crane": a.crane, "level": int(a.level), "code": a.code,
                   "message": a.message, "value": float(a.value), "limit": float(a.limit)}
                  for a in self.alarms.active()]
        return {"format": SNAPSHOT_FORMAT, "t_s": float(max(self._now, 0.0)), "cranes": cranes,
                "alarms": alarms}

    def resume(self, snapshot: dict) -> list[AlarmEvent]:
        """Resume from :meth:`snapshot` (call before the first input): the first tick hangs
        the saved static loads instead of the pins' reading and keeps the crane's friction
        state; the saved alarms are active again. Returns the restored alarms (to publish).
        A snapshot of another format raises ValueError."""
        if not isinstance(snapshot, dict) or snapshot.get("format") != SNAPSHOT_FORMAT:
            raise ValueError(f"not an estimator state ({SNAPSHOT_FORMAT} expected)")
        self._resume = {"cranes": {k: v for k, v in snapshot.get("cranes", {}).items()
                                   if k in self._cranes}}
        events = [AlarmEvent(float(a["t_s"]), a["crane"], Level(int(a["level"])), a["code"],
                             a["message"], float(a["value"]), float(a["limit"]))
                  for a in snapshot.get("alarms", []) if a.get("crane") in self._cranes]
        return self.alarms.restore(events)

    def _tick(self, t: float, issues: list[InputIssue]) -> EstimatorOutput:
        out = EstimatorOutput()
        self._last_tick = t
        self.ticks += 1
        if not self._initialized and not self._try_initialize(t):
            out.alarms += self.alarms.update_inputs(t, issues, self.validator.stale_sources(t))
            return out
        payouts = {c.name: self._payout(c, t) for c in self._cranes.values()
                   if c.state is not None}
        # The model carries the load it was hung with (re-hung outside ``reset_band``); feeding
        # the estimate back every tick closed an unstable loop through the heave mode.
        self.plant.advance(t, self._vessel(t), payouts)
        rehang, follow = {}, {}
        for c in self._cranes.values():
            model = self.plant.output(c.name)
            c.history.append((t, model))
            while c.history and t - c.history[0][0] > self.settings.history_s:
                c.history.popleft()
            max_age = self.settings.pin_max_age_s
            fresh = {sid: p for sid, p in c.pins.items() if t - p.t_s <= max_age}
            rec = self._estimate(c, t, model, fresh)
            out.estimates.append(rec)
            follow[c.name] = (rec, model.hook_static_N)
            ratio = rec.static_load_N / model.hook_static_N if model.hook_static_N > 0 else 1.0
            lo, hi = self.settings.reset_band
            # (a model whose load rests partly on a support follows the change through it)
            if (not lo <= ratio <= hi and rec.winch_mode == WINCH_IDLE
                    and not getattr(self.plant, "supported", False)):
                rehang[c.name] = rec.static_load_N
            out.alarms += self._crane_alarms(c, t, rec, model, fresh)
        gate_issues, self._gate_issues = self._gate_issues, []
        out.issues += gate_issues
        out.alarms += self.alarms.update_inputs(t, list(issues) + gate_issues,
                                                self.validator.stale_sources(t))
        self._follow(t, follow)
        if rehang:
            hooks = {c.name: rehang.get(c.name, self.plant.output(c.name).hook_static_N)
                     for c in self._cranes.values()}
            self.plant.reset(t, hooks, payouts)
            for c in self._cranes.values():
                c.history.clear()
        return out

    def _follow(self, t: float, recs: dict[str, tuple[HookLoadEstimateRecord, float]]) -> None:
        """Let the model carry the estimated static loads (first-order lag, while operating
        and for ``idle_follow_s`` after the static filter saw the load move while idle, so
        that the model's stuck sheaves pass the change to its pins as the crane's do);
        ``recs``: per crane, this tick's estimate and the model's static hook load [N]."""
        tau = self.settings.load_follow_tau_s
        carry = getattr(self.plant, "carry", None)
        if carry is None or tau <= 0 or not recs:
            return
        moved = any(t - self._cranes[name].filter.load_moved_s < s_idle
                    for name in recs if self._cranes[name].filter is not None) \
            if (s_idle := self.settings.idle_follow_s) > 0 else False
        # and until the operation is attributed: a load that changed during it (a lift-off
        # under a hoist) has the model's carried load a time constant behind at its end
        settling = any(self._cranes[name].filter is not None
                       and self._cranes[name].filter.awaiting_attribution for name in recs)
        if not (moved or settling) and not any(r.winch_mode != WINCH_IDLE
                                               for r, _ in recs.values()):
            self._last_follow = -math.inf
            return
        dt = t - self._last_follow if math.isfinite(self._last_follow) else 0.0
        a = 1.0 - math.exp(-max(dt, 0.0) / tau)
        target = {}
        for name, (r, now) in recs.items():
            target[name] = now + a * (self._cranes[name].carry_static_N - now)
        carry(target)
        self._last_follow = t

    def _model_at(self, c: _Crane, t: float) -> PlantOutput | None:
        """The model's prediction at ``t`` (linear between ticks), None if out of the history."""
        h = c.history
        if not h or t > h[-1][0] + 1e-9 or t < h[0][0] - 1e-9:
            return None
        if len(h) == 1 or t >= h[-1][0]:
            return h[-1][1]
        for k in range(len(h) - 1, 0, -1):
            t0, m0 = h[k - 1]
            t1, m1 = h[k]
            if t0 <= t <= t1:
                a = (t - t0) / (t1 - t0) if t1 > t0 else 1.0
                return PlantOutput(t, (1 - a) * m0.fall_force_N + a * m1.fall_force_N,
                                   (1 - a) * m0.pin_wire_force_N + a * m1.pin_wire_force_N,
                                   (1 - a) * m0.hook_load_N + a * m1.hook_load_N,
                                   m1.hook_static_N, min(m0.min_tension_N, m1.min_tension_N),
                                   m1.stuck)
        return None

    def _estimate(self, c: _Crane, t: float, model: PlantOutput,
                  fresh: dict[int, PinSample]) -> HookLoadEstimateRecord:
        """One crane's estimate at tick ``t``; ``fresh``: its pins stamped within
        ``pin_max_age_s`` of ``t`` (what the PLC reading and the alarms see)."""
        s = self.settings
        falls = c.falls
        f_static_model = (model.hook_static_N + c.block_weight_N) / falls
        # 1. fuse the pin samples that arrived since the last tick, each at its own stamp
        operating = self._winch_mode(c) != WINCH_IDLE
        if operating and not c.was_operating:
            self._apply_friction(c)
        c.was_operating = operating
        filt = c.filter
        gate = c.gate
        at = {}     # the model at a pin's stamp (the history does not change in here)
        if c.pending:
            noise_var = c.noise_wire_N ** 2

            def reading(p: PinSample):
                """(ci, z, r, c_i b_i, implied level) of a pin sample, None without a model
                at its stamp: the model's correction ratio at the pin, the static wire force
                (the measured one less the model's dynamic part; the friction ratio applies
                to the dynamic part too) and its variance [-, N, N^2, -, N]."""
                m = at[p.t_s] = at.get(p.t_s) or self._model_at(c, p.t_s)
                sid = p.sensor_id
                if m is None or not 1 <= sid <= min(c.n_sensors, m.pin_wire_force_N.size):
                    return None
                f_model = m.fall_force_N / falls
                ci = m.pin_wire_force_N[sid - 1] / f_model
                dyn = f_model - f_static_model
                z = 0.5 * p.pin_force_N / c.cos_beta - ci * dyn
                r = noise_var + (s.dynamic_uncertainty * ci * dyn) ** 2 + 1.0
                cb = ci * filt.b(sid)
                return ci, z, r, cb, (z / cb if cb > 0 else float("nan"))

            pending = c.pending
            for k, p in enumerate(pending):
                ts, sid = p.t_s, p.sensor_id
                if k == 0 or pending[k - 1].t_s != ts:
                    # a new stamp: the gate's pair test sees every pin read at it, not the
                    # other pin's reading a sample before (both pins stepping together in a
                    # wave group held out the first of them as disagreeing)
                    for q in pending[k + 1:]:
                        if q.t_s != ts:
                            break
                        other = reading(q)
                        if other is not None:
                            gate.preview(q.sensor_id, other[4])
                got = reading(p)
                if got is None:
                    continue
                ci, z, r, cb, implied = got
                f = filt.f
                sig_rel = math.sqrt(r / cb ** 2 + filt.f_var) / f if cb > 0 and f > 0 else 0.0
                verdict = gate.check(ts, sid, p.pin_force_N, implied, f, sig_rel,
                                     operating or filt.awaiting_attribution, abs(ci - 1.0))
                if not verdict.accept:
                    self._gate_issues.append(InputIssue(
                        ts, Source("pin", c.name, sid), c.name, "pin_force_N",
                        f"{verdict.reason}: held out", verdict.deviation, verdict.limit))
                    continue
                norm = filt.update(ts, sid, ci, z, r, operating)
                # the innovations' own scale: where the model's dynamics or friction state
                # differ from the crane's more than the filter assumes, the sigma widens
                if math.isfinite(norm):
                    dt = ts - c.nis_t if math.isfinite(c.nis_t) else 0.0
                    a = min(max(dt, 0.0) / s.innovation_window_s, 1.0)
                    c.nis += a * (min(norm * norm, 100.0) - c.nis)
                    c.nis_t = ts
            c.pending.clear()
        if gate.persistent_change(t):
            # every pin has shown another level for longer than any glitch: a real change
            filt.reseed(gate.accepted_level(), 0.003)
        pins_model = model.pin_wire_force_N.tolist()
        n_pins = min(c.n_sensors, len(pins_model))
        f_now = model.fall_force_N / falls
        c_model = (_short_mean(pins_model[:n_pins]) / f_now
                   if f_now > 0 and n_pins else None)
        if c.fold_from is not None and c_model is not None and math.isfinite(c.fold_from):
            filt.rescale_pins(c.fold_from / c_model)
        c.fold_from = None
        filt.predict(t, operating, c_model)
        # 2. static level and hook load
        f_static = filt.published_level(t, c.judge)
        p_static = filt.f_var
        # (while an operation runs or awaits its attribution, the sheaves slip or slipped)
        p_static += (c.start_level_var_slip if operating or filt.awaiting_attribution
                     else c.start_level_var) * f_static ** 2
        # and where the model has not explained the crane's operations since
        p_static += c.friction.unexplained_var * f_static ** 2
        if f_static != filt.f:
            # the level held through an operation: until the operation is attributed, the
            # level may as well be the one the pins show now (a load change)
            p_static += (filt.f - f_static) ** 2
        if filt.rule is not None and filt.awaiting_attribution:
            # until the operation is attributed, the level carries the model's friction error,
            # as uncertain as the friction is
            p_static += (f_static * c.friction.level_sigma(filt.model_level)) ** 2
        if (operating or filt.awaiting_attribution) and c_model is not None:
            # and what the passage from one stick-slip state to the other left in it
            step = max(abs(c_model - 1.0), s.operating_step_floor)
            p_static += (f_static * s.operating_sigma_rel * step) ** 2
        static = f_static * falls - c.block_weight_N
        # the model carries the filter's level, held or not: its load follows the crane's
        c.carry_static_N = filt.f * falls - c.block_weight_N
        scale = static / model.hook_static_N if model.hook_static_N > 0 else 1.0
        dyn_hook = scale * (model.hook_load_N - model.hook_static_N)
        hook = static + dyn_hook
        sigma = (math.sqrt(p_static * falls ** 2 + (s.dynamic_uncertainty * dyn_hook) ** 2)
                 * math.sqrt(max(c.nis, 1.0)))
        # 3. readings: PLC, friction-corrected, live correction factor, residual
        f_model = f_now
        plc_pins = list(fresh.values())                 # the PLC reads what the pins say
        fresh = {sid: p for sid, p in fresh.items() if not gate.held_out(sid)}
        b = [filt.b(sid) for sid in range(1, c.n_sensors + 1)]
        corr, resid = [], []
        fs = f_static / f_static_model if f_static_model > 0 else 1.0
        n_model = len(pins_model)
        for sid in range(1, c.n_sensors + 1):
            p = fresh.get(sid)
            if p is None or sid > n_model:
                corr.append(float("nan"))
                continue
            bi = b[sid - 1]
            ci = pins_model[sid - 1] / f_model * bi
            wire = 0.5 * p.pin_force_N / c.cos_beta
            corr.append(wire / ci)
            m_at = (at[p.t_s] if p.t_s in at else self._model_at(c, p.t_s)) or model
            resid.append(wire - fs * bi * m_at.pin_wire_force_N[sid - 1])
        good = [x for x in corr if math.isfinite(x)]
        block_part = model.fall_force_N - model.hook_load_N  # block weight + inertia
        corrected = (_short_mean(good) * falls - block_part) if good else float("nan")
        wires = [0.5 * p.pin_force_N / c.cos_beta for p in plc_pins]
        plc = (c.plc_cf * _short_sum(wires) * falls / c.n_sensors - c.block_weight_N
               if len(wires) == c.n_sensors else float("nan"))
        mean_pin = (_short_mean([pins_model[i] * b[i] for i in range(n_pins)])
                    if n_pins else float("nan"))
        cf = f_model / mean_pin if mean_pin > 0 else float("nan")
        per = falls / c.n_sensors
        residual = _short_sum(resid) * per if resid else float("nan")
        c.last_residual_sigma_N = math.sqrt(
            len(resid) * (c.noise_wire_N * per) ** 2 + (s.dynamic_uncertainty * dyn_hook) ** 2
            + p_static * falls ** 2) if resid else float("nan")
        # 4. dynamic amplification over the window
        # each tick's hook load over its own static load: a change of the static estimate
        # (an operation, a load change) is not an amplification
        # (the largest finite ratio in the window, from the monotone deque: O(1) per tick)
        window = c.daf_window
        if t >= self._daf_from:      # not while the model settles after a (re)start
            ratio = hook / static if static > 0 else float("nan")
            if math.isfinite(ratio):
                while window and window[-1][1] <= ratio:
                    window.pop()
                window.append((t, ratio))
        while window and t - window[0][0] > self.cfg.alarms.daf_window_s:
            window.popleft()
        daf = window[0][1] if window else float("nan")
        mode = self._winch_mode(c)
        if not good:
            status = STATUS_MODEL_ONLY
        elif t < self._reinit_until:
            status = STATUS_REINITIALIZING
        elif c.friction.state == "learning":
            status = STATUS_LEARNING
        else:
            status = STATUS_OK
        return HookLoadEstimateRecord(
            t, c.name, hook, sigma, static, daf, plc, corrected, tuple(corr), cf, mode,
            model.stuck, residual, model_only=not good, status=status)

    def _winch_mode(self, c: _Crane) -> int:
        state = c.state
        if state is None:
            return WINCH_IDLE
        if state is not c.mode_of:      # once per crane state, not at every call
            c.mode_of, c.mode = state, self._mode_of(state)
        return c.mode

    def _mode_of(self, state: CraneStateSample) -> int:
        if not len(state.winch_speed_m_s):
            return WINCH_IDLE
        v = _short_mean(state.winch_speed_m_s)
        if v < -self.settings.winch_speed_threshold_m_s:
            return WINCH_HOISTING
        if v > self.settings.winch_speed_threshold_m_s:
            return WINCH_LOWERING
        return WINCH_IDLE

    def _operating(self, c: _Crane) -> bool:
        return self._winch_mode(c) != WINCH_IDLE

    def _crane_alarms(self, c: _Crane, t: float, rec: HookLoadEstimateRecord,
                      model: PlantOutput, fresh: dict[int, PinSample]) -> list[AlarmEvent]:
        # the model's falls scaled to the estimated static load on them: hook load and block,
        # as the model's falls carry theirs (scaled by the hook load alone, a block and
        # rigging read a third light before a lift-off took a third off the falls' tension,
        # though most of it is the block's known weight); the smallest fall tension and the
        # pins' predicted difference both follow the falls' load, as the residual does
        carried = model.hook_static_N + c.block_weight_N
        falls_scale = ((rec.static_load_N + c.block_weight_N) / carried if carried > 0
                       else 1.0)
        diff = pred = None
        if 1 in fresh and 2 in fresh and model.pin_wire_force_N.size >= 2:
            diff = fresh[1].pin_force_N - fresh[2].pin_force_N
            b1, b2 = c.filter.b(1), c.filter.b(2)
            pred = falls_scale * 2.0 * c.cos_beta * (b1 * model.pin_wire_force_N[0]
                                                     - b2 * model.pin_wire_force_N[1])
        return self.alarms.update(
            t, c.name, hook_load_N=rec.hook_load_N, daf=rec.dynamic_amplification,
            min_tension_N=model.min_tension_N * falls_scale, pin_difference_N=diff,
            predicted_pin_difference_N=pred, static_load_N=rec.static_load_N,
            residual_N=rec.model_residual_N, residual_sigma_N=c.last_residual_sigma_N,
            friction_scale=c.friction.scale if c.friction.state == CONVERGED else None,
            friction_bounds=self.settings.friction.alarm_bounds)

    # ------------------------------------------------------------------ status
    def diagnostics(self) -> list[DiagnosticRecord]:
        """Per-source input counts, alarm summaries and the estimator's own status."""
        now = max(self._now, 0.0)
        recs = self.validator.diagnostics(now) + self.alarms.diagnostics()
        level = Level.OK if self._initialized else Level.WARN
        recs.append(DiagnosticRecord(
            level, "hoist_estimator/estimator",
            "estimating" if self._initialized else "waiting for pins and crane state",
            {"ticks": str(self.ticks), "late_dropped": str(self.late_dropped),
             "queued": str(len(self._buffer))}))
        for c in self._cranes.values():
            fl = c.friction
            last = fl.decisions[-1].reason if fl.decisions else "no operation yet"
            recs.append(DiagnosticRecord(
                Level.WARN if fl.abnormal else Level.OK, f"hoist_estimator/{c.name}/friction",
                f"sheave friction {fl.state}: x{fl.scale:.3f} of the config's "
                f"(+-{100 * fl.log_sigma:.1f} %)",
                {"mu_kin": f"{fl.mu_kin:.5f}", "mu_stat": f"{fl.mu_stat:.5f}",
                 "scale": f"{fl.scale:.4f}", "scale_sigma_percent": f"{100 * fl.log_sigma:.2f}",
                 "state": fl.state, "operations_learned": str(fl.operations),
                 "load_changes": str(fl.load_changes), "last_operation": last}))
        return recs
