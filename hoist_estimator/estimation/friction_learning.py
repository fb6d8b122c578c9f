"""Online identification of a crane's sheave friction from its winch operations.

Why the levels after operations carry the friction
--------------------------------------------------
While the load hangs free, every hoist or lower leaves each dead-end pin at a level that stays
once the winches stop (thesis 3.2, eq. 3.3): the sheaves stick with the fall tensions graded by
the kinetic friction of the operation. With ``c`` the correction ratio (measuring-sheave force
over the mean fall force; 1 with the sheaves neutral), ``c - 1`` after an operation is about
-5 % after a hoist and +5 % after a lower for the thesis's mu_kin (``reeving``), whatever came
before (a hoist after a lower steps by 10 %), and it grows with mu_kin. The model beside the
crane ends the operation at its own ``c_m`` with the friction it runs (scale ``k_m``), so

    c - 1 = (c_m - 1) (k / k_m) ** alpha                                         (1)

with ``k`` the crane's friction scale (mu_kin / the config's mu_kin). ``alpha``
(``FrictionLearningSettings.sensitivity``) is the logarithmic sensitivity of the level to
mu_kin: 0.98-1.13 for the Thialf reeving between 0.4 and 2.5 times the thesis friction (the
model's own levels after a hoist from neutral); 1.05 is used, and since the plant runs with the
learned k, the ratio in (1) tends to 1 where alpha no longer matters.

The crane's ``c`` after the operation is what the pins show if the load did not change: the
static filter (:mod:`static_filter`) holds ``w_i = c_i b_i f``, so with ``change`` the net
change of its level f across the operation and ``b`` its mean pin factor before it,
``c = b c_m (1 + change)``.

Estimation and the load-change test
-----------------------------------
The state is ``theta = ln k`` with its variance (a scalar Kalman filter, prior from the config
or a parameters file, a small random walk per operation). An operation gives the observation
``theta_obs = ln k_m + ln((c - 1) / (c_m - 1)) / alpha`` with variance ``R / (alpha (c_m -
1))^2``, ``R`` the variance of a measured level (stick-slip scatter, pin noise). Before it is
used it is tested. A real load change (a load picked up during a hoist, ballast, a set-down)
does not follow (1): it has the same sign whichever way the winches ran, so it gives ``c - 1``
of the wrong sign, or a ratio the friction cannot make (outside ``scale_bounds``), or one more
than ``gate_sigma`` standard deviations from what is known of k. Nothing is learned from such
an operation, and if the crane's level also lies further from the model's than the model's
own friction step (``mismatch_steps``), it is a load change: the static level keeps the
change. (Within a step it is taken as friction the model did not reproduce: with mu_stat far
from the config's ratio to mu_kin, or after a short operation, the stuck sheaves keep part of
the history and the level is not the power law's.) Otherwise the change is the model's
friction error: the level returns to its value before the operation (the filter moves
the change into its pin factors) and k is updated. The plant runs with the new k from the start
of the next operation (changed while the sheaves stick, the model's sheaves would slip to the
new friction and move the pins' level with nothing to explain it).

Early on, with k uncertain, a load change the size of a friction step is not told apart from
a friction error (a 10 % load drop during a hoist looks like friction x 3 to the first
operation); as k converges the test tightens to a few tenths of a percent. An operation that
leaves the model near neutral (``|c_m - 1|`` below ``min_model_level``) teaches nothing of k
and is only tested.

The level's own error
---------------------
The crane's c is computed from the static filter's level, and that level can be wrong: after
a load change during an operation (a lift-off under a long hoist, a set-down) it is what the
pins showed while the sheaves slipped, read with the model's friction state, which is the
config's until the friction is learned (3.7 % off after a lift-off at 0.6 x the config's
friction). A level too high by a factor ``1 + eps`` shows every c as ``c / (1 + eps)``: the
levels after hoists and after lowers move the same way, while a friction error moves them
apart. So where the filter hands over the level's variance, k and eps are estimated together
(:meth:`FrictionLearner.decide` with ``level_var``; an iterated two-state Kalman update on
``c = (1 + (c_m - 1)(k / k_m)^alpha) / (1 + eps)``, the test of a load change on the same
model) and the decision says by which factor the level is too high; the filter corrects it
with the pins' factors, ``w_i`` unchanged. After a load change the level is given the
variance of the friction's share of it (:meth:`level_sigma`), so that the operations after
it correct it (within 0.2 % after six free-hanging operations where the lift-off left it
3.7 % off). A load hung free from the start is read at neutral, where the model and the crane
agree, and the update is the scalar one; after a load change the joint one runs until the
level is known to ``level_sigma_exact`` (:attr:`FrictionLearner.level_learning`).

The sheaves are taken to start neutral (as the model does): a crane whose sheaves were left
stuck by an operation before the estimator started carries that step in its first level.
mu_stat is scaled with mu_kin (their ratio as in the config), as the ``calibrate`` fit does:
the levels depend on mu_kin; mu_stat sets when the stuck sheaves slip under the waves' load.

All quantities are dimensionless.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

__all__ = ["FrictionLearningSettings", "FrictionDecision", "FrictionLearner",
           "LEARNING", "CONVERGED", "FIXED"]

#: ``FrictionLearner.state``: fewer than ``min_operations`` informative operations, or the
#: uncertainty above ``converged_log_sigma``.
LEARNING = "learning"
#: Enough operations and the uncertainty below ``converged_log_sigma``.
CONVERGED = "converged"
#: Learning is switched off: the prior is used as it is.
FIXED = "fixed"


@dataclass(frozen=True)
class FrictionLearningSettings:
    """Tuning of :class:`FrictionLearner` (defaults for the Thialf 4x20 reeving, 10 Hz pins).

    Attributes
    ----------
    enabled : bool
        Learn from the operations (off: the prior is kept and the fixed attribution threshold
        of :class:`~hoist_estimator.estimation.static_filter.LevelFilterSettings` decides).
    prior_log_sigma : float
        1-sigma of ln k without a parameters file [-]: 0.5 puts the factors 0.4 and 2.5 at
        1.8 sigma.
    sensitivity : float
        alpha of eq. (1), d ln(c - 1) / d ln(mu_kin) [-].
    level_sigma : float
        1-sigma of a measured level c after an operation [-] (the stick-slip scatter, a few
        tenths of a percent, and the pin noise averaged over the settling).
    level_sigma_rel : float
        Added 1-sigma as a fraction of the model's ``c_m - 1`` [-]: eq. (1) is a power law,
        and a short operation leaves some of the history before it.
    gate_sigma : float
        An operation whose step lies more than this many sigma from eq. (1) is a load change.
    min_model_level : float
        Operations that leave the model's ``|c_m - 1|`` smaller teach nothing about k; they
        are only tested [-].
    supported_step_limit : float
        While the load rests on its support, an operation's change of the static level
        below this is friction, not learned from (:meth:`FrictionLearner.decide_supported`;
        the hooks' block and rigging swing by tens of percent in waves, and their level
        after an operation depends on the static friction as much as on mu_kin); beyond it
        the load itself changed (a lift-off multiplies the level ten times) [-].
    start_state_stat_factor : float
        At a start off neutral (a load resting on its support), the static friction the
        crane's stuck sheaves may have, in units of the config's mu_stat [-]: the model's
        step (at a friction 2 sigma above the learner's) is widened by this over the learned
        friction scale (at least 1), on either side of neutral. mu_stat is not learned, the
        model runs it at the config's ratio to the learned mu_kin, and the crane's may be up
        to 2.5 x the config's (the range the studies draw), which lets its sheaves hold a
        steeper grading of the fall tensions (``Estimator._off_neutral_var``).
    scale_bounds : (float, float)
        Friction scales a crane can have [-]: a level that needs k outside is not learned.
    mismatch_steps : float
        A level that eq. (1) does not explain is still the friction's (attributed, not
        learned) while it lies within this many of the model's friction steps ``|c_m - 1|``
        of the model's level (plus ``gate_sigma`` level sigmas); beyond, a load change [-].
    drift_log_sigma : float
        Random walk of ln k per operation [-] (wear, lubrication, temperature).
    min_operations : int
        Informative operations before the state can be ``converged``.
    converged_log_sigma : float
        1-sigma of ln k below which the state is ``converged`` [-].
    alarm_bounds : (float, float)
        A converged k outside raises FRICTION_ABNORMAL [-] (a seized sheave or lost
        lubrication: a maintenance finding).
    learn_level : bool
        Estimate the static level's error together with k (see "The level's own error"
        in the module docstring); off: the level is taken as exact.
    load_change_step_sigma_rel : float
        1-sigma of the level after a load change as a fraction of the model's step
        ``|c_m - 1|`` at its end [-], at least: with k learned, the model's level after a
        load change still differs from the crane's where mu_stat / mu_kin is not the
        config's (the learned k is an effective one), the more so the more the wire's tension
        changed: a set-down at 1.4 x the config's mu_kin and 1.2 x its mu_stat left the model
        at c 1.045 and the crane at 1.08.
    unexplained_level_share : float
        After an operation taken for friction that eq. (1) does not explain (not learned),
        the published level's relative 1-sigma is at least this share of the gap between the
        crane's level and the model's [-] (:attr:`FrictionLearner.unexplained_var`, until the
        next load change; 0: off): a model whose steps miss the crane's by a few percent
        (mu_stat / mu_kin far from the config's) reads the level with an error of that
        order. It widens the sigma only: fed to the level's estimate, it let the next
        operations move a level that was 1.2 % off by 4-6 % in the friction-learning study.
    level_sigma_exact : float
        The level's error is estimated from a load change on (:attr:`FrictionLearner.
        level_learning`) until its relative 1-sigma is below this [-]. A load hung free from
        the start is read at neutral, where the model and the crane agree, and estimating
        its error from every operation's level only adds their scatter to it (in the
        friction-learning study the largest static error after an operation went from
        0.20 % to 0.29 % and the 2-sigma coverage from 0.98 to 0.93 where it did).
    widen_on_gate : bool
        The second operation in a row taken for friction (within a friction step of the
        model) but beyond ``gate_sigma`` of what is known of k, on the same side, widens k's
        variance by what puts it at 1 sigma, so that the next operation that lies as far is
        learned from. Off, a k learned too sure (the first operations after a lift-off, read
        through a model whose sheaves went through it with the config's friction) stayed
        30 % off for the rest of a lift.
    correlate_load_change : bool
        After a load change the level's error and k's are correlated as eq. (1) makes them
        (:meth:`FrictionLearner._load_change_cov`); off: taken as independent.
    load_change_history_share : float
        The first ``load_change_history_operations`` operations learned from after a load
        change take the crane's c as less exact, by this share of the friction's part of
        the level's uncertainty at the load change (``exp(alpha sigma) - 1`` of the model's
        ``c_m - 1``, ``sigma`` ln k's 1-sigma then) [-]: the model's sheaves went through
        the load change (a lift-off's long hoist under a growing load) at the friction known
        then, and a 1 m operation moves the sheaves far from the winch too little to undo
        it, so the model's level after the next operations still carries that history,
        which eq. (1) does not. From the config (sigma 0.5) that is 0.35 of the step; from a
        parameters file a few percent. Without it, at 1.9 x the config's friction, the first
        lower after a lift-off put the learned k at 2.5 x, 3 % sure of it, and the level
        1 % off at a 1-sigma of 0.3 %.
    load_change_history_operations : int
        How many operations learned from after a load change get that sigma (two: where the
        operations alternate, one of them reverses the load change's direction).
    """

    enabled: bool = True
    prior_log_sigma: float = 0.5
    sensitivity: float = 1.05
    level_sigma: float = 0.002
    level_sigma_rel: float = 0.05
    gate_sigma: float = 3.5
    min_model_level: float = 0.01
    supported_step_limit: float = 0.5
    start_state_stat_factor: float = 2.5
    scale_bounds: tuple[float, float] = (0.2, 5.0)
    mismatch_steps: float = 1.0
    drift_log_sigma: float = 0.01
    min_operations: int = 2
    converged_log_sigma: float = 0.06
    alarm_bounds: tuple[float, float] = (0.25, 4.0)
    learn_level: bool = True
    load_change_step_sigma_rel: float = 0.75
    unexplained_level_share: float = 0.5
    level_sigma_exact: float = 0.001
    widen_on_gate: bool = True
    correlate_load_change: bool = True
    load_change_history_share: float = 0.5
    load_change_history_operations: int = 2

    def __post_init__(self) -> None:
        lo, hi = self.scale_bounds
        if not (0 < lo < 1 < hi and self.prior_log_sigma > 0 and self.sensitivity > 0
                and self.level_sigma > 0 and self.gate_sigma > 0):
            raise ValueError("FrictionLearningSettings: need 0 < scale_bounds[0] < 1 < "
                             "scale_bounds[1] and positive sigmas and sensitivity")


@dataclass(frozen=True)
class FrictionDecision:
    """What one operation was taken for.

    Attributes
    ----------
    friction : bool
        True: the change across the operation is the model's friction error; False: a real
        load change.
    change : float
        Net relative change of the static level across it (with the model's c) [-].
    model_level, crane_level : float
        The model's correction ratio c_m after it, and the crane's c as the pins show it if
        the load did not change [-].
    learned : bool
        k was updated from it.
    scale_before, scale_after : float
        The friction scale k before and after [-].
    reason : str
        One line for logs and diagnostics.
    level_factor : float
        The static level is this factor too high [-] (1: no correction; see
        :meth:`FrictionLearner.decide`'s ``level_var``).
    level_var : float
        Relative variance of the static level after the correction [-] (NaN: not updated).
    """

    friction: bool
    change: float
    model_level: float
    crane_level: float
    learned: bool
    scale_before: float
    scale_after: float
    reason: str
    level_factor: float = 1.0
    level_var: float = float("nan")


@dataclass
class FrictionLearner:
    """The friction scale ``k`` of one crane (mu = k x the config's mu), learned online.

    Parameters
    ----------
    mu_kin_config, mu_stat_config : float
        The config's friction factors [-] (k = 1).
    log_scale : float
        Prior ln k [-] (0: the config's friction).
    log_var : float
        Prior variance of ln k [-].
    settings : FrictionLearningSettings
    operations : int
        Informative operations learned from so far (a parameters file carries it).
    """

    mu_kin_config: float
    mu_stat_config: float
    log_scale: float = 0.0
    log_var: float = 0.25
    settings: FrictionLearningSettings = field(default_factory=FrictionLearningSettings)
    operations: int = 0
    load_changes: int = 0
    decisions: list[FrictionDecision] = field(default_factory=list)
    #: covariance of ln k with the static level's relative error, carried between operations
    #: (after a load change, the one eq. (1) gives: the level was read through the model's
    #: friction state)
    level_cov: float = 0.0
    #: the level's error is being estimated (set by a load change, cleared once its 1-sigma
    #: is below ``settings.level_sigma_exact``)
    level_learning: bool = False
    #: relative variance of the level that the operations since the last load change left
    #: unexplained (``settings.unexplained_level_share``) [-]
    unexplained_var: float = 0.0
    #: the side (+1 more, -1 less friction) the last operation beyond the gate pointed to,
    #: if no operation was learned from since (0: none)
    gate_side: int = 0
    #: operations still to be learned from with the last load change's history
    #: (``settings.load_change_history_operations`` after it, counting down)
    history_operations_left: int = 0
    #: added 1-sigma of eq. (1)'s level for them, a share of the model's step
    #: (``settings.load_change_history_share``) [-]
    history_sigma_rel: float = 0.0

    @classmethod
    def from_prior(cls, mu_kin_config: float, mu_stat_config: float,
                   settings: FrictionLearningSettings = FrictionLearningSettings(), *,
                   mu_kin: float | None = None, log_sigma: float | None = None,
                   operations: int = 0) -> "FrictionLearner":
        """A learner starting from the config (``mu_kin`` None) or from a learned mu_kin
        with its 1-sigma of ln k (``log_sigma``; default the settings' prior)."""
        theta = 0.0 if mu_kin is None else math.log(mu_kin / mu_kin_config)
        sig = settings.prior_log_sigma if log_sigma is None else float(log_sigma)
        return cls(mu_kin_config, mu_stat_config, theta, sig * sig, settings, int(operations))

    # ------------------------------------------------------------------ state
    @property
    def scale(self) -> float:
        """k = mu_kin / the config's mu_kin [-]."""
        return math.exp(self.log_scale)

    @property
    def log_sigma(self) -> float:
        """1-sigma of ln k [-] (about the relative 1-sigma of mu_kin)."""
        return math.sqrt(self.log_var)

    @property
    def mu_kin(self) -> float:
        """Learned kinetic friction factor [-]."""
        return self.mu_kin_config * self.scale

    @property
    def mu_stat(self) -> float:
        """Static friction factor [-] (scaled with mu_kin)."""
        return self.mu_stat_config * self.scale

    @property
    def state(self) -> str:
        """``learning``, ``converged`` or ``fixed`` (see the module constants)."""
        s = self.settings
        if not s.enabled:
            return FIXED
        if self.operations >= s.min_operations and self.log_sigma <= s.converged_log_sigma:
            return CONVERGED
        return LEARNING

    @property
    def abnormal(self) -> bool:
        """A converged friction scale outside ``alarm_bounds``."""
        lo, hi = self.settings.alarm_bounds
        return self.state == CONVERGED and not lo <= self.scale <= hi

    def level_sigma(self, model_level: float) -> float:
        """1-sigma [-] of the crane's c where the model's is ``model_level``, from what is
        known of k (the friction part of the static level's uncertainty until an operation
        is attributed)."""
        s = self.settings
        dev = model_level - 1.0
        # exp(alpha sigma) - 1, not alpha sigma: a friction twice the prior's is as likely
        # as half of it, and its error is the larger
        return math.hypot(dev * math.expm1(s.sensitivity * self.log_sigma),
                          math.hypot(s.level_sigma, s.level_sigma_rel * dev))

    # ------------------------------------------------------------------ learning
    def decide(self, change: float, model_level: float, crane_level: float,
               model_scale: float = 1.0, level_var: float = 0.0) -> FrictionDecision:
        """Take an operation: friction error (learn) or load change (see module docstring).

        Parameters
        ----------
        change : float
            f_after / f_before - 1 of the static filter [-].
        model_level : float
            The model's c after the operation [-].
        crane_level : float
            The crane's c after it, if the load did not change [-].
        model_scale : float
            The friction scale the model ran the operation with [-].
        level_var : float
            Relative variance of the static level the crane's c was computed with [-]. After
            a load change (:attr:`level_learning`) and while it is above
            ``settings.level_sigma_exact`` squared, k and the level's error are estimated
            together (see "The level's own error" in the module docstring) and the decision
            says by which factor the level is too high (``level_factor``); otherwise the
            level is taken as exact.
        """
        k0 = self.scale
        if not self.level_learning or level_var <= self.settings.level_sigma_exact ** 2:
            level_var = 0.0
        if level_var > 0.0:
            friction, learnable, reason, inflate = self._judge_joint(
                change, model_level, crane_level, model_scale, level_var)
        else:
            friction, learnable, reason, inflate = self._judge(change, model_level,
                                                               crane_level, model_scale)
        factor, var_after = 1.0, float("nan")
        if learnable:
            if level_var > 0.0:
                factor, var_after = self._joint_update(model_level, crane_level, model_scale,
                                                       level_var)
            else:
                self._scalar_update(model_level, crane_level, model_scale)
            self.operations += 1
            self.history_operations_left = max(self.history_operations_left - 1, 0)
            reason = (f"{reason}: friction x{self.scale:.3f} +- "
                      f"{100 * self.log_sigma:.1f} %")
            if factor != 1.0:
                reason += f", level {100 * (factor - 1.0):+.2f} %"
        if learnable or not friction:
            self.gate_side = 0
        elif inflate != 0.0 and self.settings.widen_on_gate:
            # friction, but further from what is known of k than the gate. Twice in a row
            # on the same side, what is known is too sure (an operation's level read through
            # a model whose sheaves went through a lift-off with another friction); widen it
            # so that the next such operation is learned from (at 1 sigma where this one
            # lies). Scatter either side (eq. (1) inexact: mu_stat far from the config's
            # ratio to mu_kin) is not taken for it.
            side = 1 if inflate > 0.0 else -1
            if side == self.gate_side:
                self.log_var += abs(inflate)
                reason += f", friction's 1-sigma widened to {100 * self.log_sigma:.1f} %"
                self.gate_side = 0
            else:
                self.gate_side = side
        if friction and not learnable and abs(model_level - 1.0) >= self.settings.min_model_level:
            # friction the model does not explain (eq. (1) cannot reach it): the model's
            # friction state is off by that much, and what is read through it with it
            self.unexplained_var = max(self.unexplained_var, (
                self.settings.unexplained_level_share * (crane_level - model_level)) ** 2)
        if learnable and level_var > 0.0 and var_after <= self.settings.level_sigma_exact ** 2:
            self.level_learning = False
        if not friction:
            self.load_changes += 1
            self.history_operations_left = self.settings.load_change_history_operations
            self.history_sigma_rel = (self.settings.load_change_history_share
                                      * math.expm1(self.settings.sensitivity * self.log_sigma))
            self.unexplained_var = 0.0
            self.level_learning = self.settings.learn_level
            # the level the pins showed at the end of it carries the crane's friction state
            # against the model's: as uncertain as what is known of k makes it
            var_after = max(self.level_sigma(model_level),
                            self.settings.load_change_step_sigma_rel
                            * abs(model_level - 1.0)) ** 2
            self.level_cov = self._load_change_cov(model_level, model_scale, var_after)
        d = FrictionDecision(friction, change, model_level, crane_level, learnable,
                             k0, self.scale, reason, factor, var_after)
        self.decisions.append(d)
        return d

    def _load_change_cov(self, model_level: float, model_scale: float,
                         level_var: float) -> float:
        """Covariance of ln k with the level's relative error eps after a load change [-].

        The level after it was read through the model's c at its end, ``c_m``; the crane's
        is ``1 + (c_m - 1)(k / k_m)^alpha`` (eq. (1)), so the level is too high by
        ``eps = c / c_m - 1``: a crane with more friction than known (after a hoist) was
        read too low. To first order ``eps = (c_m - 1) alpha g / c_m d(ln k)`` (``g`` the
        factor eq. (1) gives for the k known now), and the covariance is that slope times
        k's variance: what the operations after it learn of k corrects the level with it
        (a lift-off at 1.9 x the config's friction left the level 6-8 % low, until then
        corrected only as far as the operations could tell it from k). Bounded to a
        correlation of 0.99 with the level's variance ``level_var``."""
        s = self.settings
        if not s.correlate_load_change:
            return 0.0
        dev_m = model_level - 1.0
        g = math.exp(s.sensitivity * (self.log_scale - math.log(model_scale)))
        p00 = self.log_var + s.drift_log_sigma ** 2
        cov = dev_m * s.sensitivity * g / model_level * p00
        lim = 0.99 * math.sqrt(p00 * level_var)
        return min(max(cov, -lim), lim)

    def _level_obs_var(self, dev_m: float) -> float:
        """Variance of the crane's c about eq. (1)'s [-] where the model's is ``1 + dev_m``:
        the stick-slip scatter and the pin noise, a short operation's history, and for the
        first operations after a load change that load change's (``history_sigma_rel``)."""
        s = self.settings
        r = s.level_sigma ** 2 + (s.level_sigma_rel * dev_m) ** 2
        if self.history_operations_left > 0:
            r += (self.history_sigma_rel * dev_m) ** 2
        return r

    def _scalar_update(self, model_level: float, crane_level: float,
                       model_scale: float) -> None:
        """ln k from the ratio of the levels, eq. (1) (the level taken as exact)."""
        s = self.settings
        dev_m = model_level - 1.0
        r_var = self._level_obs_var(dev_m)
        prior_var = self.log_var + s.drift_log_sigma ** 2
        theta_obs = (math.log(model_scale)
                     + math.log((crane_level - 1.0) / dev_m) / s.sensitivity)
        obs_var = r_var / (s.sensitivity * dev_m) ** 2
        gain = prior_var / (prior_var + obs_var)
        self.log_scale += gain * (theta_obs - self.log_scale)
        self.log_var = (1.0 - gain) * prior_var

    def _joint_update(self, model_level: float, crane_level: float, model_scale: float,
                      level_var: float, iterations: int = 8) -> tuple[float, float]:
        """ln k and the level's relative error eps together: the crane's c as the pins show
        it is ``h(theta, eps) = (1 + (c_m - 1)(k / k_m)^alpha) / (1 + eps)``; an iterated
        extended Kalman update (Gauss-Newton on the prior and this operation, so that a k
        far from the prior's is reached as eq. (1) gives it, and a level near neutral does
        not blow up). Returns (1 + eps after, eps's variance after); eps's mean is handed to
        the static filter, so it starts each operation at 0."""
        s = self.settings
        al = s.sensitivity
        dev_m = model_level - 1.0
        r = self._level_obs_var(dev_m)
        p00 = self.log_var + s.drift_log_sigma ** 2
        p11 = float(level_var)
        lim = 0.99 * math.sqrt(p00 * p11)
        p01 = min(max(self.level_cov, -lim), lim)
        th0, lk_m = self.log_scale, math.log(model_scale)
        th, ep = th0, 0.0
        for _ in range(iterations):
            g = math.exp(al * (th - lk_m))
            num = 1.0 + dev_m * g
            pred = num / (1.0 + ep)
            h0, h1 = al * dev_m * g / (1.0 + ep), -pred / (1.0 + ep)
            nu = crane_level - pred - h0 * (th0 - th) - h1 * (0.0 - ep)
            ph0 = p00 * h0 + p01 * h1
            ph1 = p01 * h0 + p11 * h1
            var_s = h0 * ph0 + h1 * ph1 + r
            k0, k1 = ph0 / var_s, ph1 / var_s
            th_new, ep_new = th0 + k0 * nu, k1 * nu
            done = abs(th_new - th) < 1e-9 and abs(ep_new - ep) < 1e-12
            th, ep = th_new, ep_new
            if done:
                break
        self.log_scale = th
        self.log_var = p00 - k0 * ph0
        self.level_cov = p01 - k0 * ph1
        return 1.0 + ep, max(p11 - k1 * ph1, 0.0)

    def _judge_joint(self, change: float, model_level: float, crane_level: float,
                     model_scale: float, level_var: float) -> tuple[bool, bool, str, float]:
        """:meth:`_judge` where the level has an error of relative variance ``level_var``:
        one test of the crane's c against what is known of k and of the level (a wrong level
        moves the levels after hoists and lowers the same way, so the sign and bounds tests
        of eq. (1) do not apply). k's part of the spread is taken as in :meth:`level_sigma`
        (a friction twice the prior's is as likely as half of it)."""
        s = self.settings
        dev_m = model_level - 1.0
        r_var = self._level_obs_var(dev_m)
        p00 = self.log_var + s.drift_log_sigma ** 2
        prior_sig = math.sqrt(p00)
        g = math.exp(s.sensitivity * (self.log_scale - math.log(model_scale)))
        pred = 1.0 + dev_m * g
        # k's part at its 1-sigma, as an effective slope, and the level's; with their
        # covariance: after one operation the two are known together better than apart
        h0 = dev_m * g * math.expm1(s.sensitivity * prior_sig) / prior_sig
        h1 = -pred
        lim = 0.99 * math.sqrt(p00 * level_var)
        p01 = min(max(self.level_cov, -lim), lim)
        var = h0 * h0 * p00 + h1 * h1 * level_var + 2.0 * h0 * h1 * p01 + r_var
        z = abs(crane_level - pred) / math.sqrt(max(var, r_var))
        what = (f"pins at c {crane_level:.4f}, the model at {model_level:.4f} (change "
                f"{100 * change:+.2f} %)")
        if z <= s.gate_sigma:
            return True, abs(dev_m) >= s.min_model_level, what, 0.0
        within_step = (abs(crane_level - model_level)
                       <= s.mismatch_steps * abs(dev_m) + s.gate_sigma * math.sqrt(r_var))
        # k's variance that puts it at 1 sigma, signed as the k it points to
        inflate = (math.copysign(((crane_level - pred) ** 2 - var) / (h0 * h0),
                                 (crane_level - pred) * dev_m)
                   if abs(dev_m) >= s.min_model_level else 0.0)
        return self._unexplained(within_step, f"{what}: {z:.1f} sigma from what is known",
                                 inflate)

    def decide_supported(self, change: float, model_level: float,
                         crane_level: float) -> FrictionDecision | None:
        """Take an operation that ran while the load rested on its support (a barge, a
        quay): the hooks carry block and rigging, a light load that the waves swing by tens of
        percent, so its level after an operation is set by the static friction and the sea
        as much as by mu_kin, and eq. (1) does not hold. A change below
        ``settings.supported_step_limit`` is the friction's, not learned from (None above it:
        the load itself, for :meth:`decide` to judge)."""
        if not abs(change) < self.settings.supported_step_limit:
            return None
        d = FrictionDecision(True, change, model_level, crane_level, False, self.scale,
                             self.scale, f"the load rests on its support (change "
                             f"{100 * change:+.2f} %): friction, not learned")
        self.decisions.append(d)
        return d

    def is_friction(self, change: float, model_level: float, crane_level: float,
                    model_scale: float = 1.0, level_var: float = 0.0) -> bool:
        """What :meth:`decide` would take the change for, with nothing learned or recorded
        (the verdict on an operation still under way; arguments as for :meth:`decide`)."""
        if self.level_learning and level_var > self.settings.level_sigma_exact ** 2:
            return self._judge_joint(change, model_level, crane_level, model_scale,
                                     level_var)[0]
        return self._judge(change, model_level, crane_level, model_scale)[0]

    def _judge(self, change: float, model_level: float, crane_level: float,
               model_scale: float) -> tuple[bool, bool, str, float]:
        """(friction, whether k is learned from it, reason, variance of ln k to add: see
        :meth:`_unexplained`)."""
        s = self.settings
        k0 = self.scale
        dev_m, dev_y = model_level - 1.0, crane_level - 1.0
        r_var = self._level_obs_var(dev_m)
        prior_var = self.log_var + s.drift_log_sigma ** 2
        # what is known of k, as seen from the model the operation ran with
        d_prior = self.log_scale - math.log(model_scale)
        if abs(dev_m) < s.min_model_level:
            expect = dev_m * (math.exp(s.sensitivity * d_prior) - 1.0)
            sig = math.sqrt(r_var + (s.sensitivity * dev_m) ** 2 * prior_var)
            friction = abs(crane_level - model_level - expect) <= s.gate_sigma * sig
            reason = (f"model near neutral (c {model_level:.4f}): change {100 * change:+.2f} %"
                      f" {'within' if friction else 'beyond'} {s.gate_sigma:g} sigma")
            return friction, False, reason, 0.0
        ratio = dev_y / dev_m
        lo, hi = s.scale_bounds
        # a level eq. (1) does not explain but no further from the model's than its own
        # friction step: the stick-slip left the sheaves elsewhere (a short operation, a
        # static friction far from the config's ratio); friction, not learned from
        within_step = (abs(crane_level - model_level)
                       <= s.mismatch_steps * abs(dev_m) + s.gate_sigma * math.sqrt(r_var))
        if ratio <= 0.0:
            why = (f"pins at c {crane_level:.4f}, the model at {model_level:.4f} (change "
                   f"{100 * change:+.2f} %)")
            return self._unexplained(within_step, why)
        theta_obs = math.log(model_scale) + math.log(ratio) / s.sensitivity
        if not math.log(lo) <= theta_obs <= math.log(hi):
            why = (f"friction x{math.exp(theta_obs):.2f} would be needed (possible "
                   f"{lo:g}-{hi:g}; change {100 * change:+.2f} %)")
            return self._unexplained(within_step, why)
        obs_var = r_var / (s.sensitivity * dev_m) ** 2
        d_theta = theta_obs - self.log_scale
        z = abs(d_theta) / math.sqrt(prior_var + obs_var)
        if z > s.gate_sigma:
            why = (f"friction x{math.exp(theta_obs):.2f} is {z:.1f} sigma from x{k0:.3f} "
                   f"(change {100 * change:+.2f} %)")
            inflate = math.copysign(d_theta ** 2 - prior_var - obs_var, d_theta)
            return self._unexplained(within_step, why, inflate)
        return True, True, f"pins at c {crane_level:.4f}, the model at {model_level:.4f}", 0.0

    @staticmethod
    def _unexplained(within_step: bool, why: str,
                     inflate: float = 0.0) -> tuple[bool, bool, str, float]:
        """(friction, learnable, reason, widening): a change eq. (1) does not explain is
        friction, not learned from, within a friction step of the model, a load change
        beyond. ``inflate``: the variance of ln k that would put the operation at 1 sigma,
        signed as the change of k it points to (0: none; see :meth:`decide`)."""
        if within_step:
            return True, False, f"{why}: within a friction step of the model, not learned", inflate
        return False, False, f"{why}: a load change", 0.0
