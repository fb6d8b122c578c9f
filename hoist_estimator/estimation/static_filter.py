"""Kalman filter of a crane's static load, with the friction-step attribution rule.

State (per crane): ``x = [f, b_1, ..., b_n]`` with ``f`` [N] the static mean fall force and
``b_i`` [-] the factor by which pin i's friction correction deviates from the model's: pin i's
static wire force is ``w_i = c_i b_i f`` with ``c_i`` the model's live correction ratio
(measuring-sheave force over mean fall force). Measurements are scalar (one pin sample at a
time), linearised about the current state (extended Kalman filter; bilinear in f and b_i).

Why the b_i and the attribution rule: the sheave-friction model predicts *that* a hoist lowers
a dead-end pin by about 5 % and a lower raises it, but stick-slip makes the exact level
sensitive to details (readings sit on levels a few tenths of a percent apart), so after an
operation the model's c_i is off by a few tenths of a percent. From the pins alone a friction
error and a load change look the same. What separates them is physics and size:

* while the winches move, f follows the pins quickly (``q_operating``): a load picked up
  during a hoist (load transfer) or an overload shows at once; b_i are held. The level
  published meanwhile is the one before the operation for as long as the change is one the
  attribution would take for friction (``hold_during_operation``): the crane's stick-slip,
  never quite the model's, moves f by up to a friction step on its way;
* ``settle_s`` after the operation, the net change of f across it is compared with
  ``attribution_threshold``: smaller, it is the model's friction error (in the free-hanging
  phase the load does not change across a hoist or lower), so f returns to its value before
  the operation and the change goes into the b_i (w_i unchanged); larger, it is a real load
  change and stays in f, with the uncertainty of the friction's share of the pins' level
  (``load_change_sigma_rel``, or the rule's), which the operations after it narrow (a rule
  that estimates the level's error corrects it);
* while idle, before the first operation f moves slowly (``q_rel``); after it, f is held
  and the pins' drift goes into the b_i (``hold_f_idle``), unless the innovations say the
  load moves (``inflate_sigma`` for ``inflate_after_s`` switches to ``q_fast``) or the b_i
  change together beyond ``b_common_limit`` (a load change). While every sheave
  sticks a slowly growing load barely reaches a dead-end pin at all (only the falls
  stretch); that is a limit of the sensors, not of the filter.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["LevelFilterSettings", "CraneLoadFilter"]


@dataclass(frozen=True)
class LevelFilterSettings:
    """Tuning of :class:`CraneLoadFilter` (defaults chosen for 10 Hz pins, 0.25 % noise).

    Attributes
    ----------
    q_rel_per_sqrt_s : float
        Random walk of f while idle and steady, relative to f [1/sqrt(s)] (0.02 % in 100 s:
        a free-hanging load does not change; a real change shows as persistent innovations,
        see ``inflate_sigma``).
    q_b_per_sqrt_s : float
        Random walk of each b_i while idle [1/sqrt(s)] (0.3 % in 100 s): the friction state
        drifts as sheaves slip under the waves' dynamic load, and the model's stick-slip is
        not in step with the real one to a tenth of a percent. Measured (one hour, Hs 2 m, 11
        operations): with f wandering instead (q_rel 1e-4, q_b 0) the static error 40 s after
        the operations reached 0.8 %; with these values it stays within 0.15 %.
    q_fast_rel_per_sqrt_s : float
        Random walk of f while the innovations show the load moving [1/sqrt(s)].
    q_operating_rel_per_sqrt_s : float
        Random walk of f while the winches move [1/sqrt(s)].
    inflate_sigma : float
        Normalised innovation that counts as "the load moves".
    inflate_after_s : float
        How long the innovation must stay beyond ``inflate_sigma`` [s].
    b_sigma0 : float
        Initial 1-sigma of each b_i [-].
    settle_s : float
        Time after an operation before the attribution decision [s].
    attribution_threshold : float
        Relative change of f across an operation below which it counts as the model's
        friction error (moved into the b_i) [-].
    b_common_limit : float
        While idle, the pin factors' common change since the last operation (their mean
        against its value then) beyond this is a load change, not friction: a load that
        grows slowly (ballast, water in a module) moves both pins together and the random
        walk of the b_i would otherwise take it [-]. The friction state's own drift under the
        waves reaches 1-2 % where the crane's static friction is far from the config's
        ratio to the kinetic (a 1 % limit moved such drift into the load in 41 of 346
        operations of the friction-learning study; 2.5 % in none).
    b_common_track, b_common_track_s : float
        Once a load change has been detected, further common changes beyond
        ``b_common_track`` [-] follow it into the load for ``b_common_track_s`` [s] (the rest
        of a ramp).
    hold_f_idle : bool
        After the first attributed operation, hold f while idle and steady: the pins' drift
        then goes into the b_i alone. While every pin reads ``c_i b_i f`` the common part of
        the b_i and f cannot be told apart, and the drift of the crane's friction state under
        the waves against the model's is friction, not load; shared with f it made f walk
        one way (+0.35 % in 30 min where the crane's friction was 0.44 x the config's,
        +0.12 %/h over a simulated day). f still moves while the winches move, when the
        innovations say the load moves (``inflate_sigma``), through the common-change test
        (``b_common_limit``) and before the first operation (the neutral level, where the
        model and the crane agree).
    hold_during_operation : bool
        Publish the level before an operation until its attribution, as long as the change
        so far is one the attribution would take for the model's friction error
        (:meth:`CraneLoadFilter.published_level`). While the winches move f follows the
        pins, and the crane's stick-slip, never quite the model's, moves it by up to a
        friction step (0.5-1 % RMS in the 30 s from the start of an operation to its
        attribution, where the crane's friction was 0.47-0.63 x the config's) before the
        attribution takes it back.
    load_change_persist_s : float
        How long the change must stay beyond what the friction can make before the published
        level follows f (for the rest of the operation) [s]: a load picked up during a hoist
        shows this late, a stick-slip transient not at all.
    load_change_sigma_rel : float
        Smallest 1-sigma of the level after an operation that changed the load, relative
        [-]: the pins' level after it carries the crane's friction state against the
        model's (a rule gives its own, from what is known of the friction). The operations
        that follow narrow it where the rule estimates the level's error
        (:attr:`CraneLoadFilter.rule`): hoists and lowers leave levels on either side of
        neutral, and an error of the level shifts both the same way.
    """

    q_rel_per_sqrt_s: float = 0.00002
    q_b_per_sqrt_s: float = 0.0003
    q_fast_rel_per_sqrt_s: float = 0.02
    q_operating_rel_per_sqrt_s: float = 0.02
    inflate_sigma: float = 4.0
    inflate_after_s: float = 2.0
    b_sigma0: float = 0.003
    settle_s: float = 12.0
    attribution_threshold: float = 0.015
    b_common_limit: float = 0.025
    b_common_track: float = 0.005
    b_common_track_s: float = 30.0
    hold_f_idle: bool = True
    hold_during_operation: bool = True
    load_change_persist_s: float = 1.0
    load_change_sigma_rel: float = 0.005


def _mean_b(x: np.ndarray) -> float:
    """``float(np.mean(x[1:]))`` (the pin factors' mean) with numpy's summation order for
    a few pins (one after the other below 8), without its per-call cost."""
    n = x.size - 1
    if n >= 8 or n < 1:
        return float(np.mean(x[1:]))
    b = x.tolist()
    total = b[1]
    for k in range(2, n + 1):
        total += b[k]
    return total / n


class CraneLoadFilter:
    """Extended Kalman filter of ``[f, b_1 .. b_n]`` (see module docstring).

    Parameters
    ----------
    f0 : float
        Initial static mean fall force [N].
    f_sigma0 : float
        Its 1-sigma [N].
    n_sensors : int
    settings : LevelFilterSettings
    """

    def __init__(self, f0: float, f_sigma0: float, n_sensors: int,
                 settings: LevelFilterSettings = LevelFilterSettings()) -> None:
        self.s = settings
        self.n = int(n_sensors)
        self.x = np.ones(1 + self.n)
        self.x[0] = float(f0)
        self.P = np.diag([f_sigma0 ** 2] + [settings.b_sigma0 ** 2] * self.n)
        self._t: float | None = None
        self._beyond_since: float | None = None
        self._operating = False
        self._op_end: float | None = None
        self._f_pre: float | None = None
        self._p_pre: float | None = None
        self.fast = False
        self.attributions: list[tuple[float, float, bool]] = []
        #: Optional attribution rule ``rule(change, model_level, crane_level, level_var)``
        #: returning True where the change is the model's friction error, or a tuple
        #: ``(friction, level_factor, level_var_after)`` that also corrects the level (it was
        #: ``level_factor`` too high; NaN variance: unchanged), replacing the fixed
        #: ``attribution_threshold``; the estimator's friction learner decides (and learns)
        #: here. ``model_level`` is the model's correction ratio c after the operation,
        #: ``crane_level`` the crane's own as the pins show it if the load did not change
        #: (``b_before c_after (1 + change)``), ``level_var`` the relative variance of the
        #: level before the operation.
        self.rule = None
        self._b_pre = 1.0
        self._b_anchor = 1.0
        self.load_moved_s = -math.inf
        self._c_now = float("nan")
        self._attributed = False
        self._beyond_friction_since: float | None = None
        self._load_seen = False

    @property
    def level_before_operation(self) -> float | None:
        """f before the operation that awaits its attribution [N] (None when none awaits)."""
        return self._f_pre

    @property
    def attributed(self) -> bool:
        """An operation has been attributed (to friction or to a load change) since the
        start."""
        return self._attributed

    @property
    def awaiting_attribution(self) -> bool:
        """An operation has started and its attribution is not yet decided."""
        return self._f_pre is not None

    def reseed(self, f_N: float, sigma_rel: float) -> None:
        """Restart the level at ``f_N`` [N] with a relative 1-sigma ``sigma_rel`` [-], the pin
        factors kept (a real load change the filter did not follow); an operation awaiting
        its attribution is dropped."""
        if not (math.isfinite(f_N) and f_N > 0):
            return
        self.x[0] = float(f_N)
        self.P[0, :] = 0.0
        self.P[:, 0] = 0.0
        self.P[0, 0] = (sigma_rel * f_N) ** 2
        self._f_pre = self._p_pre = self._op_end = None
        self._b_anchor = float(np.mean(self.x[1:]))
        self._beyond_since = None
        self.fast = False

    def set_pin_factors(self, b) -> None:
        """Set the pin factors b_i [-] (a resume from a snapshot); they are the reference of
        the common-change test from now on."""
        b = np.asarray(b, dtype=float)
        self.x[1:1 + b.size] = b
        self._b_anchor = float(np.mean(self.x[1:]))

    def rescale_pins(self, factor: float) -> None:
        """Multiply every pin factor b_i by ``factor`` (and their uncertainty with them): the
        model's correction ratio changed by ``1 / factor`` with nothing changing on the crane
        (a change of the model's friction), so ``w_i = c_i b_i f`` stays as it was."""
        if not (math.isfinite(factor) and factor > 0):
            return
        self.x[1:] *= factor
        self.P[1:, :] *= factor
        self.P[:, 1:] *= factor
        self._b_pre *= factor
        self._b_anchor *= factor

    def published_level(self, t_s: float, judge=None) -> float:
        """The static mean fall force to publish at ``t_s`` [s] [N].

        While an operation awaits its attribution: the level before it, as long as the
        change so far is one the attribution would take for the model's friction error
        (``judge(change, model_level, crane_level, level_var)`` with the arguments of
        :attr:`rule`, or within ``attribution_threshold`` without one); once the change has
        stayed beyond it for ``load_change_persist_s``, a real load change, f for the rest of
        the operation.
        Otherwise f. See ``LevelFilterSettings.hold_during_operation``.
        """
        if (not self.s.hold_during_operation or self._f_pre is None or self._load_seen
                or not math.isfinite(self._c_now) or self._f_pre <= 0):
            return self.f
        change = (self.f - self._f_pre) / self._f_pre
        if judge is not None:
            friction = judge(change, self._c_now, self._b_pre * self._c_now * (1.0 + change),
                             self._p_pre / self._f_pre ** 2)
        else:
            friction = abs(change) < self.s.attribution_threshold
        if friction:
            self._beyond_friction_since = None
            return self._f_pre
        if self._beyond_friction_since is None:
            self._beyond_friction_since = t_s
        if t_s - self._beyond_friction_since >= self.s.load_change_persist_s:
            self._load_seen = True
            return self.f
        return self._f_pre

    @property
    def model_level(self) -> float:
        """The model's mean correction ratio c at the last :meth:`predict` [-] (NaN before)."""
        return self._c_now

    @property
    def f(self) -> float:
        """Static mean fall force [N]."""
        return float(self.x[0])

    @property
    def f_var(self) -> float:
        """Variance of f [N^2]."""
        return float(self.P[0, 0])

    def b(self, sensor_id: int) -> float:
        """Friction-correction factor of pin ``sensor_id`` [-]."""
        return float(self.x[sensor_id])

    def predict(self, t_s: float, operating: bool, c_model: float | None = None) -> None:
        """Propagate to ``t_s`` [s]; ``operating``: the winches move now; ``c_model``: the
        model's mean correction ratio (measuring-sheave force / mean fall force) now [-], for
        the model's step across an operation (see :attr:`rule`)."""
        if c_model is not None and math.isfinite(c_model):
            self._c_now = float(c_model)
        if operating and not self._operating:
            if self._f_pre is None:  # a new operation (not one resumed before the decision)
                self._f_pre, self._p_pre = self.f, self.f_var
                self._b_pre = float(np.mean(self.x[1:]))
                self._beyond_friction_since, self._load_seen = None, False
            self._op_end = None
        if not operating and self._operating:
            self._op_end = t_s
        self._operating = operating
        if self._t is not None and t_s > self._t:
            dt = t_s - self._t
            if operating:
                q = self.s.q_operating_rel_per_sqrt_s
            else:
                q = self.s.q_fast_rel_per_sqrt_s if self.fast else self.s.q_rel_per_sqrt_s
            self.P[0, 0] += (q * abs(self.x[0])) ** 2 * dt
            if not operating and self.s.q_b_per_sqrt_s > 0:
                for i in range(1, self.n + 1):
                    self.P[i, i] += self.s.q_b_per_sqrt_s ** 2 * dt
        self._t = t_s if self._t is None else max(self._t, t_s)
        if (self._op_end is not None and self._f_pre is not None
                and t_s - self._op_end >= self.s.settle_s):
            self._attribute(t_s)

    def _attribute(self, t_s: float) -> None:
        change = (self.f - self._f_pre) / self._f_pre
        factor, level_var = 1.0, float("nan")
        if self.rule is not None and math.isfinite(self._c_now):
            verdict = self.rule(change, self._c_now, self._b_pre * self._c_now * (1.0 + change),
                                self._p_pre / self._f_pre ** 2)
            if isinstance(verdict, tuple):
                friction, factor, level_var = bool(verdict[0]), float(verdict[1]), verdict[2]
            else:
                friction = bool(verdict)
        else:
            friction = abs(change) < self.s.attribution_threshold
        if friction:
            ratio = self.f / self._f_pre
            self.x[1:] *= ratio          # w_i = c_i b_i f unchanged
            self.x[0] = self._f_pre
            var_b = self.P[1:, 1:].diagonal().copy()
            self.P[:] = 0.0
            self.P[0, 0] = self._p_pre
            for i in range(1, self.n + 1):
                self.P[i, i] = var_b[i - 1] + self.s.b_sigma0 ** 2
            if math.isfinite(factor) and factor > 0 and factor != 1.0:
                # the level was this much too high: the rule's joint estimate (w_i unchanged)
                self.x[0] /= factor
                self.x[1:] *= factor
            if math.isfinite(level_var):
                self.P[0, 0] = level_var * self.x[0] ** 2
        else:
            # the sheaves slipped through the operation, the crane's as the model's: their
            # common mismatch before it (what the pin factors held in common) is gone, so the
            # level is read through the model's friction state, not through it (a lift-off
            # after hoists and lowers of the hooks' light load on the barge, whose levels
            # leave the factors tens of percent off); the pins' differences stay
            m = _mean_b(self.x)
            if m > 0.0:
                self._fold_into_level(m)
            # the level after a load change is the one the pins showed while the sheaves
            # slipped: as uncertain as the crane's friction state against the model's
            rel = max(self.s.load_change_sigma_rel ** 2,
                      level_var if math.isfinite(level_var) else 0.0)
            self.P[0, 0] = max(self.P[0, 0], rel * self.x[0] ** 2)
        self._b_anchor = float(np.mean(self.x[1:]))
        self.attributions.append((t_s, change, friction))
        self._attributed = True
        self._f_pre = self._p_pre = self._op_end = None

    def _fold_into_level(self, m: float) -> None:
        """Move a common factor ``m`` [-] of the pin factors into f (each ``w_i = c_i b_i f``
        kept)."""
        self.x[1:] /= m
        self.x[0] *= m

    def _common_change(self, t_s: float) -> None:
        """Once the pin factors' common change passes ``b_common_limit``, move all of it
        into f (a load change)."""
        m = _mean_b(self.x) / self._b_anchor
        tracking = t_s - self.load_moved_s < self.s.b_common_track_s
        if abs(m - 1.0) <= (self.s.b_common_track if tracking else self.s.b_common_limit):
            return
        self._fold_into_level(m)
        self.load_moved_s = t_s

    def update(self, t_s: float, sensor_id: int, c: float, z: float, r: float,
               operating: bool = False) -> float:
        """Fuse pin ``sensor_id``'s static wire force ``z`` [N] (variance ``r`` [N^2]),
        with the model's correction ratio ``c`` at the sample's time; returns the
        normalised innovation."""
        self.predict(t_s, operating)
        i = int(sensor_id)
        h = c * self.x[i] * self.x[0]
        H = np.zeros(1 + self.n)
        if (operating or self.fast or self._f_pre is not None or not self._attributed
                or not self.s.hold_f_idle):
            H[0] = c * self.x[i]
        if not operating:
            H[i] = c * self.x[0]     # b_i are held while the winches move
        PH = self.P @ H
        S = float(H @ PH) + r
        nu = z - h
        k = PH / S
        self.x += k * nu
        self.P -= np.outer(k, PH)
        self.P = 0.5 * (self.P + self.P.T)
        norm = nu / math.sqrt(S)
        if not operating and self._f_pre is None and self.s.b_common_limit > 0:
            self._common_change(t_s)
        if abs(norm) > self.s.inflate_sigma:
            if self._beyond_since is None:
                self._beyond_since = t_s
            self.fast = t_s - self._beyond_since >= self.s.inflate_after_s
        else:
            self._beyond_since = None
            self.fast = False
        return norm
