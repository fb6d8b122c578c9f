"""Predicted load-pin readings: the model run on a bag's measured inputs.

The diagnosis compares what the pins measured with what the model says they should have
measured. :func:`predict_pins` gives the model exactly what a vessel records and nothing
else (never ``/truth`` topics, never the bag's metadata):

* the vessel motion of the MRU (heave, roll, pitch and their rates; accelerations where the
  MRU gives them, else the central differences of the measured rates), between samples along
  a quintic Hermite path through the measured displacements, rates and accelerations (cubic
  through displacements and rates where the MRU gives no accelerations; :func:`vessel_path`).
  A linear ramp kinks the forcing at every sample and the stiff hoist system answers the
  kinks; the quintic path keeps the sheaves' stick-slip in step with the real one. The coupled
  model takes the vessel through stiffness and damping only (its M_fp is 0): the measured
  accelerations shape the path between samples, not the forcing at them;
* the winch payouts of the crane-state stream, along a cubic Hermite path through the
  measured payouts and winch speeds (:func:`winch_payout_path`), relative to their value at
  the model's start (the model's reference geometry is the config's hoist length);
* the load mass of the config (``load.mass_t``: the lift plan, an engineer's input).

The model is the coupled lift of the config (:func:`~hoist_estimator.models.coupled_lift`,
thesis 5.4, eq. 5.13-5.15) with the config's enabled effects. It starts at the first usable
MRU sample in static equilibrium with the vessel displacement of that sample
(:meth:`~hoist_estimator.physics.coupled.CoupledLift.reset`) and runs once to the end. The
sensor effects ``sensor_dynamics`` and ``pin_calibration`` are applied to the model's pin
forces the way the simulator applies them (:func:`apply_sensor_effects`, the noise-free part
of :func:`~hoist_estimator.simulation.sensors.pin_measurement`), and the result is sampled at
the measured pin times.

Settling
--------
The first ``settle_s`` seconds after the model's start are dropped: the model starts at rest
while the real lift was already moving, and that start transient decays with the damping of
the lift's modes. The fast ones (heave and roll of the load on the hoist wires, the blocks on
the slings; periods below 4 s) settle within ~30 s; the load's pendulum modes (15-20 s at
1-3 % of critical, ``hoist-estimator modes``: amplitude time constants 70-310 s) take
minutes. Measured (``tests/diagnosis/test_prediction.py``; free-hanging lift without friction,
bags cut in the middle of the sea state, residual RMS / pin noise std in 30 s windows):
Hs 2 m Tp 10 s (6 seeds) 1.15-1.48 at 60-90 s, 1.04-1.15 at 120-150 s, ~1.0 after 300 s;
Hs 3 m Tp 12 s 1.2 at 360 s; Hs 2.5 m Tp 14 s 1.7 at 360 s, 1.1 at 500 s (the test checks
one Hs 2 m case, the rest are study runs).
:data:`DEFAULT_SETTLE_S` = 120 s; a bag that starts with the vessel at rest (the simulator's
fade-in) needs none, a long-period swell more.

Limits (what the model cannot know from the sensor streams)
-----------------------------------------------------------
* The friction state of the sheaves at the model's start: the model starts with the sheaves
  as settled under the static load. A bag that starts after a winch operation carries that
  operation's friction bias in the pins (~ +-5 %) until the next operation moves the sheaves;
  the residual shows it as a constant offset in that first idle stretch (measured: -4.8 %
  after a hoist, then 0.0-0.5 % after the following operations).
* With ``sheave_friction`` the slip pattern an operation leaves is sensitive to the winch
  path at the ~30 um level, which 10 Hz crane-state samples cannot pin down: even with the
  truth's effects the model's friction step after each operation differs from the
  measured one by a random ~0.1-0.5 % of the pin force (measured, 600 s bags, 19 idle
  stretches: up to 0.55 %; the per-stretch means differ significantly, p < 1e-20), and the
  residual is the pin noise plus ~1-2 kN that is not white (RMS 1.1-1.5 x the noise std
  instead of 1.0). Without friction or without operations the residual is the noise.
* A barge's support force on the load (load transfer and set down, ``full_lift``) is not
  measured: the model assumes the load hangs free (support 0) unless the pins start far below
  the free-hanging load: then the load rests on a fixed support (a quay, ``quay_lift``) that
  carries what the hooks do not (:func:`landed_support_N`), landed in the model with
  :meth:`~hoist_estimator.physics.coupled.CoupledLift.land`; the winch payouts then lift it
  off and set it down through the rope's stiffness.
"""
from __future__ import annotations

import dataclasses
import hashlib
import math
from collections import OrderedDict
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass

import numpy as np
from scipy.interpolate import BPoly, CubicHermiteSpline, PchipInterpolator
from scipy.signal import lfilter

from hoist_estimator.errors import InputError
from hoist_estimator.io.config import Config
from hoist_estimator.models import coupled_lift
from hoist_estimator.simulation.recording import MruStream, Recording
from hoist_estimator.simulation.schedule import winch_mode
from hoist_estimator.simulation.sensors import delay

__all__ = [
    "DEFAULT_SETTLE_S",
    "DEFAULT_RECORD_RATE_HZ",
    "PinPostprocess",
    "PinTrace",
    "PinPrediction",
    "apply_sensor_effects",
    "vessel_path",
    "winch_payout_path",
    "predict_pins",
    "landed_support_N",
    "LANDED_PIN_FRACTION",
]

#: Settling time dropped after the model's start [s] (see the module docstring).
DEFAULT_SETTLE_S = 120.0

#: Rate of the model record the pins are sampled from [Hz] (the simulator's default
#: ``LiftScenario.record_rate_hz``, so the sensor low-pass is discretised identically).
DEFAULT_RECORD_RATE_HZ = 50.0

#: ``f(t_s, pin_force_N, crane, sensor_id) -> reading_N``: what the sensor makes of the model's
#: pin force on the uniform model record grid (arrays of shape (n,)).
PinPostprocess = Callable[[np.ndarray, np.ndarray, str, int], np.ndarray]


# ---------------------------------------------------------------------------------------------
# sensor effects
# ---------------------------------------------------------------------------------------------


def _lowpass(t_s: np.ndarray, x: np.ndarray, time_constant_s: float) -> np.ndarray:
    """First-order low-pass ``tau y' + y = x`` in the discretisation of
    :func:`~hoist_estimator.simulation.sensors.first_order_lowpass` (exact for a piecewise-
    linear input, y[0] = x[0]), as one :func:`scipy.signal.lfilter` call instead of a Python
    loop (the fits of the diagnosis call it many times; tested equal to the simulator's).

    ``y[k] = a y[k-1] + (1 - b) x[k] + (b - a) x[k-1]``, ``a = exp(-dt/tau)``,
    ``b = tau/dt (1 - a)``; the initial filter state ``b x[0]`` gives ``y[0] = x[0]``.
    """
    if time_constant_s == 0.0 or x.size < 2:
        return x.copy()
    dt = float(t_s[1] - t_s[0])
    a = math.exp(-dt / time_constant_s)
    b = time_constant_s / dt * (1.0 - a)
    y, _ = lfilter([1.0 - b, b - a], [1.0, -a], x, zi=[b * x[0]])
    return y


def apply_sensor_effects(t_s: np.ndarray, pin_force_N: np.ndarray, cfg: Config,
                         sensor_id: int) -> np.ndarray:
    """What a load pin makes of a pin force, noise-free: the config's sensor effects.

    With ``sensor_dynamics`` enabled: the amplifier's first-order low-pass
    ``tau y' + y = F`` (``effects.sensor_dynamics.time_constant_s``), then the transport delay
    ``y(t - latency_s)`` (held at its first value before the start); with ``pin_calibration``
    enabled and ``effects.pin_calibration.sensor_id == sensor_id``: ``scale y + offset_N``.
    The same operations in the same order and discretisation as
    :func:`~hoist_estimator.simulation.sensors.pin_measurement` (without sampling and noise).

    Parameters
    ----------
    t_s : ndarray, shape (n,)
        Uniform sample times [s] (the model record grid; finer than the pin rate).
    pin_force_N : ndarray, shape (n,)
        Pin force [N].
    cfg : Config
        Its ``effects.enabled`` and effect parameters are used.
    sensor_id : int
        ``LoadPin.sensor_id`` (1 or 2) of the pin.

    Returns
    -------
    ndarray, shape (n,)
        The pin's reading [N]; the low-pass starts settled (y[0] = F[0]).

    Raises
    ------
    InputError
        Non-uniform or mismatched time grid.
    """
    t = np.asarray(t_s, dtype=float)
    y = np.asarray(pin_force_N, dtype=float)
    if t.ndim != 1 or y.shape != t.shape:
        raise InputError(f"apply_sensor_effects: t_s and pin_force_N need the same shape (n,), "
                         f"got {t.shape} and {y.shape}")
    if t.size > 2:
        d = np.diff(t)
        if not np.all(np.abs(d - d[0]) <= 1e-6 * abs(d[0])) or d[0] <= 0:
            raise InputError("apply_sensor_effects: t_s must be uniform and increasing")
    eff = cfg.effects
    if eff.is_enabled("sensor_dynamics"):
        sd = eff.sensor_dynamics
        y = _lowpass(t, y, float(sd.time_constant_s))
        y = delay(t, y, float(sd.latency_s))
    else:
        y = y.copy()
    pc = eff.pin_calibration
    if eff.is_enabled("pin_calibration") and int(pc.sensor_id) == int(sensor_id):
        y = pc.scale * y + pc.offset_N
    return y


# ---------------------------------------------------------------------------------------------
# vessel motion between MRU samples
# ---------------------------------------------------------------------------------------------


def _usable_mru(mru: MruStream, t_start_s: float, t_end_s: float) -> np.ndarray:
    """Indices of the MRU samples with finite time, displacements and rates inside
    [t_start_s, t_end_s], strictly increasing in time (a repeated stamp keeps its first)."""
    t = np.asarray(mru.t_s, dtype=float)
    cols = [np.asarray(getattr(mru, f), dtype=float) for f in MruStream.FIELDS[:6]]
    ok = np.isfinite(t) & (t >= t_start_s) & (t <= t_end_s)
    for c in cols:
        ok &= np.isfinite(c)
    idx = np.flatnonzero(ok)
    idx = idx[np.argsort(t[idx], kind="stable")]
    if idx.size > 1:
        keep = np.concatenate([[True], np.diff(t[idx]) > 0.0])
        idx = idx[keep]
    return idx


class _VesselPath:
    """Hermite splines of heave/roll/pitch through the MRU samples (see :func:`vessel_path`):
    quintic through displacement, rate and acceleration where the MRU measures all three,
    cubic through displacement and rate otherwise."""

    def __init__(self, mru: MruStream, idx: np.ndarray) -> None:
        t = np.asarray(mru.t_s, dtype=float)[idx]
        self.t_first_s, self.t_last_s = float(t[0]), float(t[-1])
        x = np.column_stack([np.asarray(getattr(mru, f), float)[idx]
                             for f in ("heave_m", "roll_rad", "pitch_rad")])
        v = np.column_stack([np.asarray(getattr(mru, f), float)[idx]
                             for f in ("heave_rate", "roll_rate", "pitch_rate")])
        a = np.column_stack([np.asarray(getattr(mru, f), float)[idx]
                             for f in ("heave_accel", "roll_accel", "pitch_accel")])
        self.quintic = bool(t.size > 1 and np.all(np.isfinite(a)))
        if not self.quintic:
            # not measured: central differences of the measured rates (second order)
            dv = np.gradient(v, t, axis=0) if t.size > 1 else np.zeros_like(v)
            a = np.where(np.isfinite(a), a, dv)
        self._t = t
        self._a = a
        if self.quintic:
            self._poly = [BPoly.from_derivatives(t, np.column_stack([x[:, j], v[:, j], a[:, j]]),
                                                 extrapolate=False) for j in range(3)]
            self._rate = [p.derivative() for p in self._poly]
            self._accel = [p.derivative(2) for p in self._poly]
        else:
            self._spline = CubicHermiteSpline(t, x, v, axis=0, extrapolate=False)
            self._dspline = self._spline.derivative()

    def __call__(self, t_s: np.ndarray) -> np.ndarray:
        tq = np.clip(np.asarray(t_s, dtype=float), self.t_first_s, self.t_last_s)
        out = np.empty((tq.size, 9))
        if self.quintic:
            for j in range(3):
                out[:, j] = self._poly[j](tq)
                out[:, 3 + j] = self._rate[j](tq)
                out[:, 6 + j] = self._accel[j](tq)
            return out
        out[:, 0:3] = self._spline(tq)
        out[:, 3:6] = self._dspline(tq)
        for j in range(3):
            out[:, 6 + j] = np.interp(tq, self._t, self._a[:, j])
        return out


class _PathCache:
    """The vessel paths of the recent recordings, each with its values on the model grid.

    A diagnosis runs the model some sixty times on one bag, over the whole bag or a fit
    window that starts where the bag does; building the quintic path (``BPoly.
    from_derivatives`` loops over the MRU samples in Python) took more time than the model
    run itself (profiled, the diagnosis of a 30 min bag: 1.6 s per run against the kernel's
    1.2 s). A path is kept by the content of the MRU samples it is built from (a hash of
    their times and values, from the window's first usable sample to the bag's last), so an
    edited or another stream never meets a stale path, and a window that ends earlier gets
    the same polynomials (each interval's depends only on its two samples) and a prefix of
    the same grid values, bit for bit. The grid values are 9 floats per model step (13 MB
    for 30 min at 10 ms), so only the last ``size`` paths are kept.
    """

    def __init__(self, size: int = 2) -> None:
        self.size = size
        self._paths: OrderedDict[tuple, tuple[_VesselPath, dict]] = OrderedDict()

    @staticmethod
    def _key(mru: MruStream, idx: np.ndarray) -> tuple:
        h = hashlib.blake2b(digest_size=16)
        for f in ("t_s",) + MruStream.FIELDS:
            h.update(np.ascontiguousarray(np.asarray(getattr(mru, f), dtype=float)[idx])
                     .tobytes())
            h.update(b"|")
        return (int(idx.size), h.hexdigest())

    def path(self, mru: MruStream, lo: float) -> _VesselPath:
        """The path through the usable samples from ``lo`` [s] to the end of the stream (at
        least two: the caller checked its window)."""
        idx = _usable_mru(mru, lo, np.inf)
        key = self._key(mru, idx)
        hit = self._paths.get(key)
        if hit is None:
            hit = (_VesselPath(mru, idx), {})
            self._paths[key] = hit
            while len(self._paths) > self.size:
                self._paths.popitem(last=False)
        else:
            self._paths.move_to_end(key)
        return hit[0]

    def on_grid(self, path: _VesselPath, dt_s: float, nt: int) -> np.ndarray:
        """``path`` at ``t_first_s + k dt_s``, k < nt (a prefix of the longest grid)."""
        grids = next((g for p, g in self._paths.values() if p is path), None)
        if grids is None:
            return path(path.t_first_s + np.arange(nt) * dt_s)
        key = float(dt_s)
        full = grids.get(key)
        if full is None:
            n_all = int(math.floor((path.t_last_s - path.t_first_s) / dt_s + 1e-9)) + 1
            full = path(path.t_first_s + np.arange(max(n_all, nt)) * dt_s)
            grids[key] = full
        return full[:nt]


_PATHS = _PathCache()


def vessel_path(mru: MruStream, t_s: np.ndarray) -> np.ndarray:
    """The vessel motion at times ``t_s`` from the MRU samples, as the model's prescribed input.

    Where the MRU measures the accelerations: the quintic Hermite polynomials through the
    measured displacements, rates and accelerations (C2; scipy's ``BPoly.from_derivatives``),
    rates and accelerations their derivatives. Otherwise the cubic Hermite spline through the
    displacements with the rates as its slopes (C1), rates its derivative, accelerations the
    central differences of the measured rates (:func:`numpy.gradient`), linear between samples.
    Why quintic: the sheaves' stick-slip is sensitive to micrometres (a 30 um payout change
    moves a pin by ~1 kN), and the cubic path's error of tens of micrometres in a Hs 2.5 m sea
    left a same-effects residual of up to 1.045 x the pin noise; the quintic path brings it to
    0.99-1.005 (measured over six seeds, friction on).
    Samples with a non-finite displacement or rate are skipped; outside the samples' span the
    first/last values are held.

    Parameters
    ----------
    mru : MruStream
    t_s : ndarray, shape (n,)
        Query times [s].

    Returns
    -------
    ndarray, shape (n, 9)
        ``[heave, roll, pitch, rates, accelerations]`` [m, rad, m/s, rad/s, m/s^2, rad/s^2].

    Raises
    ------
    InputError
        Fewer than two usable MRU samples.
    """
    idx = _usable_mru(mru, -np.inf, np.inf)
    if idx.size < 2:
        raise InputError("the recording has fewer than 2 usable MRU samples (/mru/motion)")
    return _VesselPath(mru, idx)(t_s)


def winch_payout_path(t_s: np.ndarray, payout_m: np.ndarray, speed_m_s: np.ndarray | None,
                      t_query_s: np.ndarray) -> np.ndarray:
    """Winch payouts at ``t_query_s`` from the crane-state samples.

    A cubic Hermite spline through the measured payouts with the measured winch speeds as its
    slopes; where a speed is not finite, the slope of the shape-preserving PCHIP through the
    payouts (:class:`scipy.interpolate.PchipInterpolator`) replaces it. Outside the samples'
    span the first/last payout is held.

    Why not linear: a linear ramp between the 10 Hz samples has a speed step at every
    sample, and misses the simulator's cosine speed ramps by up to 0.2 mm (this path: 0.4 um,
    PCHIP without speeds: 15 um). With sheave friction the reeving's slip pattern after an
    operation is sensitive to the payout at the ~30 um level (measured: scaling the exact
    payout by 1 + 1e-5 changes the later pin forces by 0.1 N, by 1 + 3e-5 already by ~1 kN),
    so even this path does not remove the divergence (see ``tests/diagnosis``), but it does
    not add kinks the real winch does not have.

    Parameters
    ----------
    t_s : ndarray, shape (m,)
        Strictly increasing sample times [s].
    payout_m : ndarray, shape (m, n_winches)
        Measured payouts [m, + paying out].
    speed_m_s : ndarray, shape (m, n_winches), or None
        Measured winch speeds [m/s] (None or NaN: not measured).
    t_query_s : ndarray, shape (n,)

    Returns
    -------
    ndarray, shape (n, n_winches) [m]
    """
    t = np.asarray(t_s, dtype=float)
    p = np.asarray(payout_m, dtype=float).reshape(t.size, -1)
    tq = np.clip(np.asarray(t_query_s, dtype=float), t[0], t[-1])
    if t.size < 2:
        return np.repeat(p[:1], tq.size, axis=0)
    slope = PchipInterpolator(t, p, axis=0).derivative()(t)
    if speed_m_s is not None:
        v = np.asarray(speed_m_s, dtype=float).reshape(p.shape)
        slope = np.where(np.isfinite(v), v, slope)
    return CubicHermiteSpline(t, p, slope, axis=0)(tq)


# ---------------------------------------------------------------------------------------------
# the result
# ---------------------------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class PinTrace:
    """One load pin's measured and predicted readings, with its crane's inputs on its grid.

    All arrays have shape (n,) on the pin's own measured sample times.

    Attributes
    ----------
    crane : str
    sensor_id : int
        ``LoadPin.sensor_id`` (1, 2).
    t_s : ndarray
        Measured sample times [s since the recording's ``t0_ns``].
    pin_force_N : ndarray
        Measured pin force [N].
    model_pin_force_N : ndarray
        Predicted reading [N]: the model's pin force with the sensor post-processing
        (:func:`apply_sensor_effects` by default), linearly interpolated from the model record.
    model_pin_force_raw_N : ndarray
        The model's pin force before the sensor post-processing [N].
    model_hook_load_N : ndarray
        The model's true hook load of this crane [N] (linear in the record).
    model_stuck : ndarray of bool
        All sheaves of the crane's reeving stuck in the model (the record row at or before t).
    winch_speed_m_s : ndarray
        Mean winch speed of the crane [m/s, + paying out], zero-order hold of the state stream.
    winch_mode : ndarray of uint8
        0 idle, 1 hoisting, 2 lowering
        (:func:`~hoist_estimator.simulation.schedule.winch_mode` of ``winch_speed_m_s``).
    heave_m, roll_rad, pitch_rad : ndarray
        Vessel motion [m, rad] (:func:`vessel_path`).
    heave_rate, roll_rate, pitch_rate : ndarray
        Its rates [m/s, rad/s].
    """

    crane: str
    sensor_id: int
    t_s: np.ndarray
    pin_force_N: np.ndarray
    model_pin_force_N: np.ndarray
    model_pin_force_raw_N: np.ndarray
    model_hook_load_N: np.ndarray
    model_stuck: np.ndarray
    winch_speed_m_s: np.ndarray
    winch_mode: np.ndarray
    heave_m: np.ndarray
    roll_rad: np.ndarray
    pitch_rad: np.ndarray
    heave_rate: np.ndarray
    roll_rate: np.ndarray
    pitch_rate: np.ndarray

    #: Names of the input signals of :meth:`inputs` (the issue's list).
    INPUTS = ("winch_speed_m_s", "heave_m", "roll_rad", "pitch_rad", "heave_rate", "roll_rate",
              "pitch_rate")

    @property
    def residual_N(self) -> np.ndarray:
        """Measured - predicted reading [N], shape (n,)."""
        return self.pin_force_N - self.model_pin_force_N

    @property
    def rate_hz(self) -> float:
        """Sample rate [Hz] (1 / median sample interval; nan with fewer than 2 samples)."""
        if self.t_s.size < 2:
            return float("nan")
        return float(1.0 / np.median(np.diff(self.t_s)))

    def inputs(self) -> dict[str, np.ndarray]:
        """The measured inputs on the pin grid, ``{name: (n,) array}`` (:data:`INPUTS`), for
        :func:`~hoist_estimator.diagnosis.residual_tests.input_cross_correlation`."""
        return {name: getattr(self, name) for name in self.INPUTS}

    def cut(self, mask: np.ndarray) -> PinTrace:
        """The trace at the samples where ``mask`` (shape (n,), bool) is True."""
        kw = {f.name: (getattr(self, f.name)[mask] if isinstance(getattr(self, f.name),
                                                                   np.ndarray)
                       else getattr(self, f.name)) for f in dataclasses.fields(self)}
        return PinTrace(**kw)


@dataclass(frozen=True, eq=False)
class PinPrediction:
    """The model's predicted pin readings beside the measured ones (:func:`predict_pins`).

    Attributes
    ----------
    cranes : tuple of str
        The lift's cranes, in the model's order.
    traces : tuple of PinTrace
        One per pin, ordered by crane then sensor id.
    model_t_s : ndarray, shape (n_r,)
        Times of the model record [s since the recording's ``t0_ns``] (uniform).
    model_pin_force_N : ndarray, shape (n_r, n_cranes, n_sensors)
        The model's pin forces before the sensor post-processing [N] (column i: sensor i + 1).
    model_hook_load_N : ndarray, shape (n_r, n_cranes)
        The model's true hook loads [N].
    model_n_stuck : ndarray of int, shape (n_r, n_cranes)
        Stuck sheaves per crane in the model.
    n_sheaves : tuple of int
        Sheaves per crane's reeving.
    static_hook_load_N : ndarray, shape (n_cranes,)
        The model's static hook loads [N] (config load mass).
    landed_support_N : float
        Support force under the load at the model's start [N] (:func:`landed_support_N`; 0:
        the load hangs free).
    model_start_s : float
        Start of the model run [s] (the first usable MRU sample in the window).
    settle_s : float
        Settling time dropped after ``model_start_s`` [s].
    t_start_s, t_end_s : float
        The span the traces cover [s] (``segment`` narrows it).
    """

    cranes: tuple[str, ...]
    traces: tuple[PinTrace, ...]
    model_t_s: np.ndarray
    model_pin_force_N: np.ndarray
    model_hook_load_N: np.ndarray
    model_n_stuck: np.ndarray
    n_sheaves: tuple[int, ...]
    static_hook_load_N: np.ndarray
    landed_support_N: float
    model_start_s: float
    settle_s: float
    t_start_s: float
    t_end_s: float

    @property
    def pins(self) -> list[tuple[str, int]]:
        """``(crane, sensor_id)`` of every trace."""
        return [(tr.crane, tr.sensor_id) for tr in self.traces]

    def pin(self, crane: str, sensor_id: int) -> PinTrace:
        """The trace of one pin (KeyError if absent)."""
        for tr in self.traces:
            if tr.crane == crane and tr.sensor_id == int(sensor_id):
                return tr
        raise KeyError(f"no pin {crane}/{sensor_id} in the prediction; it has "
                       f"{', '.join(f'{c}/{s}' for c, s in self.pins)}")

    def residual(self, crane: str, sensor_id: int) -> np.ndarray:
        """Measured - predicted reading of one pin [N], shape (n,)."""
        return self.pin(crane, sensor_id).residual_N

    def segment(self, t_start_s: float | None = None, t_end_s: float | None = None,
                ) -> PinPrediction:
        """The same prediction with the traces cut to ``t_start_s <= t < t_end_s`` [s] (None:
        open). The model record is kept whole, so :meth:`with_pin_postprocess` on a segment
        filters from the model's start, not from the segment's."""
        a = self.t_start_s if t_start_s is None else max(float(t_start_s), self.t_start_s)
        b = self.t_end_s if t_end_s is None else min(float(t_end_s), self.t_end_s)
        traces = tuple(tr.cut((tr.t_s >= a) & ((tr.t_s < float(t_end_s)) if t_end_s is not None
                                                else (tr.t_s <= b)))
                       for tr in self.traces)
        return dataclasses.replace(self, traces=traces, t_start_s=a, t_end_s=b)

    def with_pin_postprocess(self, pin_postprocess: PinPostprocess) -> PinPrediction:
        """The prediction with another sensor post-processing of the model's pin forces,
        without re-running the model (``pin_postprocess(t_s, pin_force_N, crane, sensor_id)``
        on the model record grid, see :data:`PinPostprocess`)."""
        traces = []
        for tr in self.traces:
            c = self.cranes.index(tr.crane)
            y = np.asarray(pin_postprocess(self.model_t_s,
                                           self.model_pin_force_N[:, c, tr.sensor_id - 1],
                                           tr.crane, tr.sensor_id), dtype=float)
            if y.shape != self.model_t_s.shape:
                raise InputError(f"pin_postprocess returned shape {y.shape}, expected "
                                 f"{self.model_t_s.shape}")
            traces.append(dataclasses.replace(
                tr, model_pin_force_N=np.interp(tr.t_s, self.model_t_s, y)))
        return dataclasses.replace(self, traces=tuple(traces))

    def with_sensor_effects(self, cfg: Config) -> PinPrediction:
        """The prediction with the sensor effects of ``cfg`` (:func:`apply_sensor_effects`):
        e.g. another ``sensor_dynamics`` time constant or ``pin_calibration`` scale."""
        return self.with_pin_postprocess(
            lambda t, f, crane, sid: apply_sensor_effects(t, f, cfg, sid))


# ---------------------------------------------------------------------------------------------
# the prediction
# ---------------------------------------------------------------------------------------------


def _select_cranes(cfg: Config, rec: Recording, cranes: Sequence[str] | None) -> tuple[str, ...]:
    pin_cranes = []
    for p in rec.pins:
        if p.crane not in pin_cranes:
            pin_cranes.append(p.crane)
    if cranes is None:
        for c in pin_cranes:
            if c not in cfg.cranes:
                raise InputError(f"crane {c!r} of the recording is not in the config (it has "
                                 f"{', '.join(cfg.cranes)})")
        # the config's order: the lift geometry (load CoG offset) is defined along it
        names = [c for c in cfg.cranes if c in pin_cranes]
    else:
        names = [str(c) for c in cranes]
        for c in names:
            if c not in cfg.cranes:
                raise InputError(f"crane {c!r} is not in the config (it has "
                                 f"{', '.join(cfg.cranes)})")
            if c not in pin_cranes:
                raise InputError(f"crane {c!r} has no load-pin samples in the recording")
    if not 1 <= len(names) <= 2 or len(set(names)) != len(names):
        raise InputError(f"a lift has one or two distinct cranes, got {', '.join(names)}; "
                         "choose them with cranes=")
    return tuple(names)


def _zoh_index(t_src: np.ndarray, t_query: np.ndarray) -> np.ndarray:
    """Index of the last source sample at or before each query time (the first one before
    the source starts)."""
    return np.clip(np.searchsorted(t_src, t_query + 1e-9, side="right") - 1, 0, t_src.size - 1)


#: A bag whose pins start below this fraction of the model's free-hanging static pins starts
#: with the load landed (:func:`landed_support_N`).
LANDED_PIN_FRACTION = 0.6
_LANDED_WINDOW_S = 2.0


def landed_support_N(cl, rec: Recording, names: Sequence[str], t_start_s: float) -> float:
    """Support force [N] under the load at ``t_start_s`` read from the pins, 0 if it hangs free.

    The mean pin reading of each crane over the first 2 s, as a fraction rho_c of the model's
    free-hanging static pin force (``cl`` just reset): the hoist tension is ``rho_c T_c`` of
    the free-hanging ``T_c``. Below :data:`LANDED_PIN_FRACTION` (on average over the cranes)
    the load rests on a support that carries ``sum_c T_c (1 - rho_c)`` (each crane's hook
    gives up its share of the support; clipped to the load's weight). The pins' friction bias
    (+-5 % of their reading) enters the landed hook load as it enters every reading.
    """
    t_full = cl.lift.static_hoist_tension_N()
    rho = []
    for c, name in enumerate(names):
        model = cl.reevings[c].pin_force_N()
        vals = []
        for p in rec.pins:
            if p.crane != name or not 1 <= int(p.sensor_id) <= model.size:
                continue
            tp = np.asarray(p.t_s, dtype=float)
            fp = np.asarray(p.pin_force_N, dtype=float)
            m = np.isfinite(tp) & np.isfinite(fp) & (tp >= t_start_s) \
                & (tp < t_start_s + _LANDED_WINDOW_S)
            if m.any():
                vals.append(float(np.mean(fp[m])) / float(model[int(p.sensor_id) - 1]))
        rho.append(float(np.mean(vals)) if vals else 1.0)
    rho = np.asarray(rho)
    if not rho.mean() < LANDED_PIN_FRACTION:
        return 0.0
    w = cl.lift.geometry.load_mass_kg * cl.lift.linear.gravity_m_per_s2
    return float(np.clip(np.sum(t_full * (1.0 - rho)), 0.0, w))


def predict_pins(cfg: Config, rec: Recording, *, cranes: Sequence[str] | None = None,
                 t_start_s: float | None = None, t_end_s: float | None = None,
                 settle_s: float = DEFAULT_SETTLE_S,
                 pin_postprocess: PinPostprocess | None = None,
                 record_rate_hz: float = DEFAULT_RECORD_RATE_HZ,
                 progress: Callable[[float], None] | None = None,
                 friction: Mapping[str, tuple[float, float]] | None = None) -> PinPrediction:
    """Run the config's model on a recording's measured inputs and predict its pin readings.

    One coupled run (see the module docstring for the inputs and the start): the model
    starts at the first usable MRU sample at or after ``t_start_s``, in static equilibrium
    with the vessel displacement there, and runs to the last usable MRU sample at or before
    ``t_end_s``. The pins' samples from ``model start + settle_s`` to the model's end get a
    prediction.

    Parameters
    ----------
    cfg : Config
        Model: the config's enabled effects (``sensor_dynamics`` and ``pin_calibration``
        included, applied by the default post-processing) and its load mass ``load.mass_t``.
    rec : Recording
        The bag's sensor streams (its truth and metadata are never used).
    cranes : sequence of str, optional
        One or two cranes (this order is the lift's); default: the recording's cranes with
        load pins, in the config's order.
    t_start_s, t_end_s : float, optional
        Time window [s since ``rec.t0_ns``] (default: the whole recording).
    settle_s : float
        Time dropped after the model's start [s] (:data:`DEFAULT_SETTLE_S`).
    pin_postprocess : callable, optional
        ``f(t_s, pin_force_N, crane, sensor_id) -> reading`` applied to each model pin force on
        the record grid (default: :func:`apply_sensor_effects` with ``cfg``).
    record_rate_hz : float
        Rate of the model record the pins are interpolated from [Hz].
    progress : callable, optional
        ``progress(fraction)`` while the model runs.
    friction : mapping crane -> (mu_kin, mu_stat), optional
        Friction factors [-] of a crane's sheaves from the model's start on, in place of the
        config's (the start's settled state is the config's, as in the estimator's plant).

    Returns
    -------
    PinPrediction

    Raises
    ------
    InputError
        No MRU, no pins, a crane not in the config or without crane state, a winch count
        that differs from the config's, or no pin samples left after settling.
    """
    rec = rec.without_truth()
    if rec.mru is None or np.asarray(rec.mru.t_s).size == 0:
        raise InputError("the recording has no vessel motion (/mru/motion): the model needs it")
    if not rec.pins or all(np.asarray(p.t_s).size == 0 for p in rec.pins):
        raise InputError("the recording has no load-pin samples (/crane/<c>/load_pin)")
    if not (math.isfinite(settle_s) and settle_s >= 0.0):
        raise InputError(f"settle time must be >= 0 s, got {settle_s}")
    if not (math.isfinite(record_rate_hz) and record_rate_hz > 0.0):
        raise InputError(f"record rate must be > 0 Hz, got {record_rate_hz}")
    names = _select_cranes(cfg, rec, cranes)
    lo = -np.inf if t_start_s is None else float(t_start_s)
    hi = np.inf if t_end_s is None else float(t_end_s)
    idx = _usable_mru(rec.mru, lo, hi)
    if idx.size < 2:
        raise InputError("fewer than 2 usable MRU samples (finite heave, roll, pitch and rates) "
                         "in the time window")
    # the path from the window's start to the stream's end (the same polynomials where the
    # window ends earlier), kept for the next run on this bag (:class:`_PathCache`)
    path = _PATHS.path(rec.mru, lo)
    cl = coupled_lift(cfg, names)
    dt = cl.dt_s
    t_a, t_b = path.t_first_s, float(np.asarray(rec.mru.t_s, dtype=float)[idx[-1]])
    nt = int(math.floor((t_b - t_a) / dt + 1e-9)) + 1
    if nt < 2:
        raise InputError("the MRU samples in the time window span less than one model step")
    t_grid = t_a + np.arange(nt) * dt
    presc = _PATHS.on_grid(path, dt, nt)
    n_w = cl.reevings[0].topology.n_winches
    payout = np.zeros((nt, len(names), n_w))
    states = {}
    for c, name in enumerate(names):
        try:
            st = rec.state(name)
        except KeyError:
            raise InputError(f"the recording has no crane state (/crane/{name}/state) for "
                             f"crane {name!r}: the model needs the winch payouts") from None
        ts = np.asarray(st.t_s, dtype=float)
        pay = np.asarray(st.winch_payout_m, dtype=float).reshape(ts.size, -1)
        if pay.shape[1] != n_w:
            raise InputError(f"crane {name!r}: the crane state has {pay.shape[1]} winch payouts, "
                             f"the config's reeving {n_w} winches")
        ok = np.isfinite(ts) & np.all(np.isfinite(pay), axis=1)
        if not ok.any():
            raise InputError(f"crane {name!r}: no finite winch payouts in the crane state")
        ts, pay = ts[ok], pay[ok]
        order = np.argsort(ts, kind="stable")
        ts, pay = ts[order], pay[order]
        spd = np.asarray(st.winch_speed_m_s, dtype=float).reshape(-1, n_w)[ok][order]
        payout[:, c, :] = winch_payout_path(ts, pay, spd, t_grid)
        states[name] = (ts, np.nan_to_num(spd).mean(axis=1))
    # the model's reference geometry is the config's hoist length: payout relative to the start
    payout -= payout[0:1]
    cl.reset(prescribed=presc[0])
    for name, (mu_kin, mu_stat) in (friction or {}).items():
        if name in names:
            cl.reevings[names.index(name)].set_friction(mu_kin, mu_stat)
    carried = landed_support_N(cl, rec, names, t_a)
    if carried > 0.0:
        cl.land(carried)
        payout += cl.payout_m[None]
    every = max(1, int(round(1.0 / (record_rate_hz * dt))))
    run = cl.run(presc, payout, np.zeros(nt), record_every=every, progress=progress)
    t_rec = t_a + run.t_s
    n_sheaves = tuple(int(r.topology.n_sheaves) for r in cl.reevings)
    post = pin_postprocess or (lambda t, f, crane, sid: apply_sensor_effects(t, f, cfg, sid))
    t_first = t_a + float(settle_s)
    t_last = float(t_rec[-1])
    traces = []
    for p in sorted((p for p in rec.pins if p.crane in names),
                    key=lambda p: (names.index(p.crane), p.sensor_id)):
        c = names.index(p.crane)
        sid = int(p.sensor_id)
        if not 1 <= sid <= cl.n_sensors:
            raise InputError(f"pin {p.crane}/{sid}: the config's reeving has sensors "
                             f"1..{cl.n_sensors}")
        tp = np.asarray(p.t_s, dtype=float)
        fp = np.asarray(p.pin_force_N, dtype=float)
        keep = np.isfinite(tp) & np.isfinite(fp) & (tp >= t_first) & (tp <= t_last) \
            & (tp >= lo) & (tp <= hi)
        tp, fp = tp[keep], fp[keep]
        order = np.argsort(tp, kind="stable")
        tp, fp = tp[order], fp[order]
        raw = run.pin_force_N[:, c, sid - 1]
        y = np.asarray(post(t_rec, raw, p.crane, sid), dtype=float)
        if y.shape != t_rec.shape:
            raise InputError(f"pin_postprocess returned shape {y.shape}, expected {t_rec.shape}")
        ts, spd = states[p.crane]
        v = spd[_zoh_index(ts, tp)] if tp.size else np.zeros(0)
        mru = path(tp)
        traces.append(PinTrace(
            crane=p.crane, sensor_id=sid, t_s=tp, pin_force_N=fp,
            model_pin_force_N=np.interp(tp, t_rec, y),
            model_pin_force_raw_N=np.interp(tp, t_rec, raw),
            model_hook_load_N=np.interp(tp, t_rec, run.hook_load_N[:, c]),
            model_stuck=run.n_stuck[_zoh_index(t_rec, tp), c] >= n_sheaves[c],
            winch_speed_m_s=v, winch_mode=winch_mode(v),
            heave_m=mru[:, 0], roll_rad=mru[:, 1], pitch_rad=mru[:, 2],
            heave_rate=mru[:, 3], roll_rate=mru[:, 4], pitch_rate=mru[:, 5]))
    if all(tr.t_s.size == 0 for tr in traces):
        raise InputError(f"no load-pin samples between the end of the settling time "
                         f"({t_first:.1f} s) and the end of the MRU samples ({t_last:.1f} s)")
    return PinPrediction(
        cranes=names, traces=tuple(traces), model_t_s=t_rec,
        model_pin_force_N=np.asarray(run.pin_force_N), model_hook_load_N=run.hook_load_N,
        model_n_stuck=run.n_stuck, n_sheaves=n_sheaves,
        static_hook_load_N=cl.static_hook_load_N(), landed_support_N=carried, model_start_s=t_a,
        settle_s=float(settle_s), t_start_s=max(t_first, lo), t_end_s=min(t_last, hi))
