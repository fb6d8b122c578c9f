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
    """

    enabled: bool = True
    prior_log_sigma: float = 0.5
    sensitivity: float = 1.05
    level_sigma: float = 0.002
    level_sigma_rel: float = 0.05
    gate_sigma: float = 3.5
    min_model_level: float = 0.01
    scale_bounds: tuple[float, float] = (0.2, 5.0)
    mismatch_steps: float = 1.0
    drift_log_sigma: float = 0.01
    min_operations: int = 2
    converged_log_sigma: float = 0.06
    alarm_bounds: tuple[float, float] = (0.25, 4.0)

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
    """

    friction: bool
    change: float
    model_level: float
    crane_level: float
    learned: bool
    scale_before: float
    scale_after: float
    reason: str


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
               model_scale: float = 1.0) -> FrictionDecision:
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
        """
        s = self.settings
        k0 = self.scale
        dev_m, dev_y = model_level - 1.0, crane_level - 1.0
        r_var = s.level_sigma ** 2 + (s.level_sigma_rel * dev_m) ** 2
        prior_var = self.log_var + s.drift_log_sigma ** 2
        # what is known of k, as seen from the model the operation ran with
        d_prior = self.log_scale - math.log(model_scale)
        if abs(dev_m) < s.min_model_level:
            expect = dev_m * (math.exp(s.sensitivity * d_prior) - 1.0)
            sig = math.sqrt(r_var + (s.sensitivity * dev_m) ** 2 * prior_var)
            friction = abs(crane_level - model_level - expect) <= s.gate_sigma * sig
            reason = (f"model near neutral (c {model_level:.4f}): change {100 * change:+.2f} %"
                      f" {'within' if friction else 'beyond'} {s.gate_sigma:g} sigma")
            return self._record(friction, change, model_level, crane_level, False, k0, reason)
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
            return self._unexplained(within_step, change, model_level, crane_level, k0, why)
        theta_obs = math.log(model_scale) + math.log(ratio) / s.sensitivity
        if not math.log(lo) <= theta_obs <= math.log(hi):
            why = (f"friction x{math.exp(theta_obs):.2f} would be needed (possible "
                   f"{lo:g}-{hi:g}; change {100 * change:+.2f} %)")
            return self._unexplained(within_step, change, model_level, crane_level, k0, why)
        obs_var = r_var / (s.sensitivity * dev_m) ** 2
        d_theta = theta_obs - self.log_scale
        z = abs(d_theta) / math.sqrt(prior_var + obs_var)
        if z > s.gate_sigma:
            why = (f"friction x{math.exp(theta_obs):.2f} is {z:.1f} sigma from x{k0:.3f} "
                   f"(change {100 * change:+.2f} %)")
            return self._unexplained(within_step, change, model_level, crane_level, k0, why)
        gain = prior_var / (prior_var + obs_var)
        self.log_scale += gain * d_theta
        self.log_var = (1.0 - gain) * prior_var
        self.operations += 1
        return self._record(True, change, model_level, crane_level, True, k0,
                            f"pins at c {crane_level:.4f}, the model at {model_level:.4f}: "
                            f"friction x{self.scale:.3f} +- {100 * self.log_sigma:.1f} %")

    def _unexplained(self, within_step: bool, change: float, model_level: float,
                     crane_level: float, k0: float, why: str) -> FrictionDecision:
        if within_step:
            return self._record(True, change, model_level, crane_level, False, k0,
                                f"{why}: within a friction step of the model, not learned")
        return self._record(False, change, model_level, crane_level, False, k0,
                            f"{why}: a load change")

    def _record(self, friction: bool, change: float, model_level: float, crane_level: float,
                learned: bool, k0: float, reason: str) -> FrictionDecision:
        if not friction:
            self.load_changes += 1
        d = FrictionDecision(friction, change, model_level, crane_level, learned, k0,
                             self.scale, reason)
        self.decisions.append(d)
        return d
