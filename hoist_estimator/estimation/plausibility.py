"""The plausibility gate of a crane's load pins: readings the physics cannot explain are held out.

A pin reading that passes the input validator (finite, in the sensor's range, stamped in
order) can still be wrong: a glitch of a few MN for a second, a stuck amplifier, a ramp from
a loose connector. Fed to the static filter, such a burst moves the static load (and with it
the model's carried load and the friction state) far from the truth for long after it ends.
The gate tests each reading against what the physics allows before the filter sees it:

* **level**: the static mean fall force the reading implies, ``r = z / (c b)`` (``z`` the
  pin's static wire force, ``c`` the model's correction ratio, ``b`` the pin factor), may
  differ from the filter's level ``f`` by the noise and the model's dynamic uncertainty
  (``gate_sigma`` sigmas) or by ``level_tolerance`` (the friction and load changes the
  filter is still catching up with), or, while the winches stand still, by a share of the
  friction step at the pin (``idle_step_share``: the crane's stuck sheaves can slip in the
  waves where the model's hold), plus, while the winches move, what they can do to the
  load in the time since the last accepted reading (``operating_rate_per_s``);
* **pair**: while the winches stand still, the two pins' implied levels agree to
  ``pair_tolerance`` or ``gate_sigma`` sigmas of their difference, whichever is wider (the
  model carries their friction ratio; in waves their sheaves slip at different moments too,
  as the dynamic uncertainty in the sigma says); the one further from ``f`` is
  the odd one out (while they move, the pins' sheaves slip at different moments, up to a
  whole friction step apart, and only the level test applies). Pins read at one stamp are
  compared at it (:meth:`PinGate.preview`), not with the other's reading a sample before;
* **stuck**: a reading bit-identical to the last ``stuck_samples`` of its pin is a frozen
  channel (real pins always carry noise).

A reading that fails is *quarantined*: not fused, reported as an input issue (INPUT_INVALID)
with its reason. If every pin of the crane is quarantined, the estimate is model-only (the
last static level, the model's dynamics). A deviation that lasts longer than
``accept_after_s`` on every pin of the crane, with the pins agreeing and not stuck, is a
real load change the filter could not follow (a set-down, a dropped part): the gate accepts
it and the estimator re-seeds the level from the pins. Bursts up to ``accept_after_s``
therefore leave the static load and the friction state as they were.

Forces in N, times in s.
"""
from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass, field

__all__ = ["PlausibilitySettings", "PinVerdict", "PinGate"]


@dataclass(frozen=True)
class PlausibilitySettings:
    """Tuning of :class:`PinGate`.

    Attributes
    ----------
    enabled : bool
    gate_sigma : float
        Innovations within this many standard deviations always pass [-].
    level_tolerance : float
        Relative deviation of the implied level from the filter's that always passes while
        the winches stand still [-] (the filter follows the pins; what is left is the wave
        dynamics the model misses and slow real changes, ballast, that the filter follows).
    operating_level_tolerance : float
        The same while the winches move [-] (the model's sheaves pass from one stick-slip
        state to the other out of step with the real ones: up to a few percent).
    pair_tolerance : float
        Relative difference of the two pins' implied levels that always passes [-]; in waves
        the limit is ``gate_sigma`` times the sigma of two readings' difference (the
        reading's times sqrt 2) where that is wider (a crane whose static friction is far
        from the config's ratio to the kinetic has pins 2.0-2.2 % apart at wave peaks, a
        light load in Hs 2 m: a fixed 2 % held them out).
    idle_step_share : float
        While the winches stand still, a reading within this share of the friction step at
        its pin (``|c - 1|``, the model's) of the level always passes the level test [-]:
        the crane's sheaves hold a friction step and can let part of it go in a wave group
        where the model's hold (a crane at 1.2 x the config's mu_kin and 2.4 x its mu_stat
        in Hs 1.7 m: both pins 2.5 % up within a second, 1.4 % after; the 2 % limit held
        them out and then took them for a load change), and the model's let part of theirs
        go where the crane's hold (the same crane, the model at the friction its previous
        lift had learned: a pin 2.7 % under the level 30 s after a lower that had left a
        5.1 % step, 0.53 of it). A single pin that moves alone is still held out by the pair
        test.
    operating_rate_per_s : float
        Relative change of the load per second the winches can make while they move [1/s]
        (a lift-off transfers the load in tens of seconds; 0.2/s is five times that).
    stuck_samples : int
        Identical consecutive readings that mark a frozen channel.
    accept_after_s : float
        A deviation on every pin that lasts this long, with the pins agreeing, is accepted
        as a real load change [s] (longer than the 10 s bursts the gate must hold out).
    """

    enabled: bool = True
    gate_sigma: float = 6.0
    level_tolerance: float = 0.02
    operating_level_tolerance: float = 0.05
    pair_tolerance: float = 0.02
    idle_step_share: float = 0.6
    operating_rate_per_s: float = 0.2
    stuck_samples: int = 10
    accept_after_s: float = 12.0


@dataclass(frozen=True)
class PinVerdict:
    """The gate's decision on one reading.

    Attributes
    ----------
    accept : bool
        Fuse it.
    reason : str
        Empty when accepted; else one line (``level``, ``pair`` or ``stuck`` and numbers).
    deviation : float
        Relative deviation of the implied level from the filter's [-].
    limit : float
        The limit it was held against [-].
    """

    accept: bool
    reason: str = ""
    deviation: float = 0.0
    limit: float = 0.0


@dataclass
class _PinState:
    recent: deque = field(default_factory=deque)
    bad_since: float | None = None
    pair_only: bool = False
    held_sum_N: float = 0.0      # implied levels of the held-out readings, summed [N]
    held_n: int = 0
    last_ok_s: float = -math.inf
    last_implied: float = math.nan


class PinGate:
    """The plausibility gate of one crane's pins (see module docstring)."""

    def __init__(self, n_sensors: int, settings: PlausibilitySettings = PlausibilitySettings()
                 ) -> None:
        self.s = settings
        self._pins = {sid: _PinState() for sid in range(1, n_sensors + 1)}
        self._accepted_level = math.nan

    def _state(self, sensor_id: int) -> _PinState:
        return self._pins.setdefault(sensor_id, _PinState())

    def check(self, t_s: float, sensor_id: int, raw_N: float, implied_N: float, level_N: float,
              sigma_rel: float, operating: bool, step_rel: float = 0.0) -> PinVerdict:
        """Test one reading.

        Parameters
        ----------
        t_s : float
            Its stamp [s].
        sensor_id : int
        raw_N : float
            The reading as received (for the stuck test) [N].
        implied_N : float
            The static mean fall force it implies, ``z / (c b)`` [N].
        level_N : float
            The filter's static mean fall force [N].
        sigma_rel : float
            1-sigma of the reading's innovation relative to ``level_N`` [-].
        operating : bool
            The winches move.
        step_rel : float
            The friction step at the pin, ``|c - 1|`` of the model's correction ratio [-]
            (``idle_step_share``).
        """
        st = self._state(sensor_id)
        st.recent.append(raw_N)
        while len(st.recent) > self.s.stuck_samples:
            st.recent.popleft()
        st.last_implied = implied_N
        if not self.s.enabled or not (level_N > 0 and math.isfinite(implied_N)):
            return self._ok(st, t_s)
        dev = implied_N / level_N - 1.0
        if (len(st.recent) == self.s.stuck_samples
                and all(x == st.recent[0] for x in st.recent)):
            return self._bad(st, t_s, f"pin {sensor_id} frozen at {raw_N / 1e3:.1f} kN for "
                             f"{self.s.stuck_samples} readings", dev, 0.0)
        tol = (self.s.operating_level_tolerance if operating
               else max(self.s.level_tolerance, self.s.idle_step_share * step_rel))
        limit = max(self.s.gate_sigma * sigma_rel, tol)
        if operating:
            # the winches change the load as fast as this
            since = t_s - st.last_ok_s if math.isfinite(st.last_ok_s) else 0.0
            limit += self.s.operating_rate_per_s * max(since, 0.0)
        if abs(dev) > limit:
            return self._bad(st, t_s, f"pin {sensor_id} implies a static load {100 * dev:+.1f} % "
                             f"from the estimate (limit {100 * limit:.1f} %)", dev, limit)
        # while the winches move (and until the filter has reconciled the pins after it), the
        # two pins' sheaves pass from one stick-slip state to the other at different moments,
        # up to a whole friction step apart: no pair test. A pin the pair test alone has held
        # out for longer than any glitch differs for real (its friction): it is taken again.
        persistent = (st.pair_only and st.bad_since is not None
                      and t_s - st.bad_since >= self.s.accept_after_s)
        others = [] if operating or persistent else [
            p.last_implied for sid, p in self._pins.items()
            if sid != sensor_id and math.isfinite(p.last_implied) and p.bad_since is None]
        # the difference of two readings: both carry the noise and the model's dynamic error
        pair_limit = max(self.s.pair_tolerance, self.s.gate_sigma * sigma_rel * math.sqrt(2.0))
        for other in others:
            pair = implied_N / other - 1.0
            if abs(pair) > pair_limit and abs(dev) > abs(other / level_N - 1.0):
                return self._bad(st, t_s, f"pin {sensor_id} disagrees with the other pin by "
                                 f"{100 * pair:+.1f} % (limit {100 * pair_limit:.1f} %)",
                                 dev, pair_limit, pair=True)
        return self._ok(st, t_s)

    def preview(self, sensor_id: int, implied_N: float) -> None:
        """The implied level [N] of a reading of ``sensor_id`` that will be checked next, at
        the stamp of the one being checked now: the pair test compares readings of the same
        instant where the pins are read together."""
        self._state(sensor_id).last_implied = implied_N

    def _ok(self, st: _PinState, t_s: float) -> PinVerdict:
        st.bad_since = None
        st.pair_only = False
        st.held_sum_N, st.held_n = 0.0, 0
        st.last_ok_s = t_s
        return PinVerdict(True)

    def _bad(self, st: _PinState, t_s: float, reason: str, dev: float, limit: float,
             pair: bool = False) -> PinVerdict:
        if st.bad_since is None:
            st.bad_since = t_s
            st.pair_only = pair
            st.held_sum_N, st.held_n = 0.0, 0
        elif not pair:
            st.pair_only = False
        if math.isfinite(st.last_implied):
            st.held_sum_N += st.last_implied
            st.held_n += 1
        return PinVerdict(False, reason, dev, limit)

    def persistent_change(self, t_s: float) -> bool:
        """Every pin has been quarantined for ``accept_after_s`` with levels that agree and
        move (not frozen): a real load change. Resets the pins' quarantine when True."""
        pins = list(self._pins.values())
        if not pins or any(p.bad_since is None or t_s - p.bad_since < self.s.accept_after_s
                           for p in pins):
            return False
        levels = [p.held_sum_N / p.held_n if p.held_n else math.nan for p in pins]
        if not all(math.isfinite(x) and x > 0 for x in levels):
            return False
        if max(levels) / min(levels) - 1.0 > self.s.pair_tolerance:
            return False
        if any(len(p.recent) == self.s.stuck_samples and all(x == p.recent[0] for x in p.recent)
               for p in pins):
            return False
        self._accepted_level = sum(levels) / len(levels)
        for p in pins:
            p.bad_since = None
            p.held_sum_N, p.held_n = 0.0, 0
            p.last_ok_s = t_s
        return True

    def accepted_level(self) -> float:
        """The static mean fall force [N] the pins held at over the quarantine that
        :meth:`persistent_change` accepted (their mean over it: the wave dynamics average
        out); NaN before."""
        return self._accepted_level

    def held_out(self, sensor_id: int) -> bool:
        """The pin's latest reading was held out (it stays so until one is accepted)."""
        return self._state(sensor_id).bad_since is not None
