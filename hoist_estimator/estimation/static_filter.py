"""Kalman filter of a crane's static load and of the model's friction-correction error.

State (per crane): ``x = [f, b_1, ..., b_n]`` with ``f`` [N] the static mean fall force and
``b_i`` [-] the factor by which pin i's friction correction deviates from the model's:
pin i's static wire force is ``w_i = c_i b_i f`` with ``c_i`` the model's live correction
ratio (measuring-sheave force over mean fall force).

Why the b_i: the sheave-friction model predicts *that* a hoist lowers a dead-end pin by about
5 % and a lower raises it, but stick-slip makes the exact level sensitive to details (the
thesis's readings sit on levels a few tenths of a percent apart). In the free-hanging phase
the load does not change across an operation, so a step the model mispredicts is a friction
error, not a load change. The filter therefore lets b_i move (process noise) only while the
winches move and shortly after, and f only slowly — unless the innovations show the load
itself moving (load transfer, set down: ``inflate_sigma`` for ``inflate_after_s`` switches f
to ``q_fast``). Measurements are scalar (one pin sample at a time), linearised about the
current state (an extended Kalman filter; the model is bilinear in f and b_i).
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
        Random walk of f while steady, relative to f [1/sqrt(s)] (0.1 % over 100 s).
    q_fast_rel_per_sqrt_s : float
        Random walk of f while the load moves [1/sqrt(s)].
    inflate_sigma : float
        Normalised innovation that counts as "the load moves".
    inflate_after_s : float
        How long the innovation must stay beyond ``inflate_sigma`` [s].
    b_sigma0 : float
        Initial 1-sigma of each b_i [-].
    q_b_operating_per_sqrt_s : float
        Random walk of b_i while the winches move and for ``b_release_s`` after [1/sqrt(s)].
    q_b_idle_per_sqrt_s : float
        Random walk of b_i otherwise (slow slip in waves) [1/sqrt(s)].
    b_release_s : float
        Time after an operation during which b_i stays free [s].
    b_sigma_max : float
        Cap on the 1-sigma of each b_i [-]: the model predicts the friction step (~5 %); b_i
        only absorbs the model's error in it, so a larger change must be the load.
    """

    q_rel_per_sqrt_s: float = 0.0001
    q_fast_rel_per_sqrt_s: float = 0.02
    inflate_sigma: float = 4.0
    inflate_after_s: float = 2.0
    b_sigma0: float = 0.003
    q_b_operating_per_sqrt_s: float = 0.005
    q_b_idle_per_sqrt_s: float = 0.0001
    b_release_s: float = 15.0
    b_sigma_max: float = 0.01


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
        self._last_operating = -math.inf
        self.fast = False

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

    def predict(self, t_s: float, operating: bool) -> None:
        """Propagate to ``t_s`` [s]; ``operating``: the winches move now."""
        if operating:
            self._last_operating = t_s
        if self._t is not None and t_s > self._t:
            dt = t_s - self._t
            q = self.s.q_fast_rel_per_sqrt_s if self.fast else self.s.q_rel_per_sqrt_s
            self.P[0, 0] += (q * abs(self.x[0])) ** 2 * dt
            qb = (self.s.q_b_operating_per_sqrt_s
                  if t_s - self._last_operating <= self.s.b_release_s
                  else self.s.q_b_idle_per_sqrt_s)
            cap = self.s.b_sigma_max ** 2
            for i in range(1, self.n + 1):
                self.P[i, i] = min(self.P[i, i] + qb ** 2 * dt, max(self.P[i, i], cap))
        self._t = t_s if self._t is None else max(self._t, t_s)

    def update(self, t_s: float, sensor_id: int, c: float, z: float, r: float,
               operating: bool = False) -> float:
        """Fuse pin ``sensor_id``'s static wire force ``z`` [N] (variance ``r`` [N^2]),
        with the model's correction ratio ``c`` at the sample's time; returns the
        normalised innovation."""
        self.predict(t_s, operating)
        i = int(sensor_id)
        h = c * self.x[i] * self.x[0]
        H = np.zeros(1 + self.n)
        H[0] = c * self.x[i]
        H[i] = c * self.x[0]
        PH = self.P @ H
        S = float(H @ PH) + r
        nu = z - h
        k = PH / S
        self.x += k * nu
        self.P -= np.outer(k, PH)
        self.P = 0.5 * (self.P + self.P.T)
        norm = nu / math.sqrt(S)
        if abs(norm) > self.s.inflate_sigma:
            if self._beyond_since is None:
                self._beyond_since = t_s
            self.fast = t_s - self._beyond_since >= self.s.inflate_after_s
        else:
            self._beyond_since = None
            self.fast = False
        return norm
