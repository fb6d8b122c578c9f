"""Load-correction factors from crane operations (thesis 3.2, eq. 3.3, Tables 3.2-3.3).

During the free-hanging phase every hoist or lower leaves a step in each load pin's reading
that stays after the winches stop (sheave stick-slip). This module finds the operations from
the winch speeds, measures the step of every sensor across every operation, and turns the
steps into the correction factors the thesis tabulates:

    C_f = Load / (Load + dLoad)                                  (eq. 3.3)

with ``Load`` the sensor's level before the operation and ``dLoad`` the change across it.
A hoist (winches paying in) lowers the reading at a dead-end sensor (C_f > 1), a lower raises
it (C_f < 1).

Everything here works on plain arrays (time in s, forces in N) and is ROS-free; the
``calibrate`` command reads the bag and, to fit the friction factors, runs the reeving model
through the recorded winch history (:func:`fit_friction`).
"""
from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np

from hoist_estimator.errors import InputError

__all__ = [
    "Operation",
    "Step",
    "CorrectionFactor",
    "find_operations",
    "free_hanging_mask",
    "measure_steps",
    "correction_factors",
    "fit_friction",
]

HOISTING = "hoist"
LOWERING = "lower"


@dataclass(frozen=True)
class Operation:
    """One crane operation: all winches moving the same way.

    Attributes
    ----------
    kind : str
        ``"hoist"`` (winches paying in, mean speed < 0) or ``"lower"`` (paying out).
    t_start_s, t_end_s : float
        First and last sample time [s] with the winches moving.
    payout_m : float
        Mean payout per winch over the operation [m], + paying out.
    """

    kind: str
    t_start_s: float
    t_end_s: float
    payout_m: float


@dataclass(frozen=True)
class Step:
    """The change of one sensor's reading across one operation.

    Attributes
    ----------
    sensor_id : int
        Load-pin number.
    operation : Operation
        The operation that caused it.
    before_N, after_N : float
        Median reading [N] in the quiet windows before and after the operation.
    """

    sensor_id: int
    operation: Operation
    before_N: float
    after_N: float

    @property
    def delta_N(self) -> float:
        """dLoad [N]: after minus before."""
        return self.after_N - self.before_N

    @property
    def percent(self) -> float:
        """Step in percent of the level before: 100 (after - before) / before."""
        return 100.0 * self.delta_N / self.before_N

    @property
    def correction_factor(self) -> float:
        """C_f = Load / (Load + dLoad) (eq. 3.3) with Load = the level before."""
        return self.before_N / (self.before_N + self.delta_N)


@dataclass(frozen=True)
class CorrectionFactor:
    """Mean correction factor of one sensor for one kind of operation (a cell of Table 3.2).

    Attributes
    ----------
    sensor_id : int
    kind : str
        ``"hoist"`` or ``"lower"``.
    value : float
        Mean C_f over the operations [-].
    std : float
        Sample standard deviation of C_f over the operations (0 for one operation) [-].
    count : int
        Number of operations averaged.
    step_percent : float
        Mean step [%].
    """

    sensor_id: int
    kind: str
    value: float
    std: float
    count: int
    step_percent: float
    steps: tuple[Step, ...] = field(default=(), repr=False)


def _check_series(t: np.ndarray, name: str) -> np.ndarray:
    t = np.asarray(t, dtype=float)
    if t.ndim != 1 or t.size < 2:
        raise InputError(f"{name}: need a 1-D series of at least 2 samples, got shape {t.shape}")
    if not np.all(np.isfinite(t)):
        raise InputError(f"{name}: contains NaN or inf")
    if np.any(np.diff(t) < 0):
        raise InputError(f"{name}: time stamps are not increasing")
    return t


def find_operations(t_s: np.ndarray, winch_speed_m_s: np.ndarray, *,
                    speed_threshold_m_s: float = 0.01, min_duration_s: float = 1.0,
                    merge_gap_s: float = 2.0) -> list[Operation]:
    """Find hoisting and lowering operations from the winch speeds.

    Parameters
    ----------
    t_s : ndarray, shape (n,)
        Sample times [s], increasing.
    winch_speed_m_s : ndarray, shape (n, n_winch) or (n,)
        Winch speeds [m/s], + paying out.
    speed_threshold_m_s : float
        |mean winch speed| above which the crane counts as operating [m/s].
    min_duration_s : float
        Shorter movements (jogging) are ignored [s].
    merge_gap_s : float
        Two movements of the same kind closer than this are one operation [s].

    Returns
    -------
    list of Operation, in time order.
    """
    t = _check_series(t_s, "winch speed time")
    v = np.asarray(winch_speed_m_s, dtype=float)
    if v.ndim == 1:
        v = v[:, None]
    if v.shape[0] != t.size:
        raise InputError(f"winch speed: {v.shape[0]} samples for {t.size} time stamps")
    mean_v = np.nanmean(v, axis=1)
    mode = np.where(mean_v < -speed_threshold_m_s, -1, np.where(mean_v > speed_threshold_m_s, 1, 0))
    # Runs of equal non-zero mode.
    runs: list[list[float]] = []  # [sign, i_start, i_end]
    i = 0
    n = t.size
    while i < n:
        if mode[i] == 0:
            i += 1
            continue
        j = i
        while j + 1 < n and mode[j + 1] == mode[i]:
            j += 1
        if runs and runs[-1][0] == mode[i] and t[i] - t[int(runs[-1][2])] <= merge_gap_s:
            runs[-1][2] = j
        else:
            runs.append([mode[i], i, j])
        i = j + 1
    ops = []
    for sign, i0, i1 in runs:
        i0, i1 = int(i0), int(i1)
        if t[i1] - t[i0] < min_duration_s:
            continue
        dt = np.diff(t[i0:i1 + 2]) if i1 + 1 < n else np.diff(t[i0:i1 + 1])
        seg = mean_v[i0:i0 + dt.size]
        payout = float(np.sum(seg * dt))
        ops.append(Operation(HOISTING if sign < 0 else LOWERING, float(t[i0]), float(t[i1]),
                             payout))
    return ops


def free_hanging_mask(t_s: np.ndarray, total_load_N: np.ndarray, *,
                      plateau_fraction: float = 0.7, window_s: float = 30.0) -> np.ndarray:
    """Mark the free-hanging phase: the load carried at close to its plateau (thesis 3.1.3).

    Parameters
    ----------
    t_s : ndarray, shape (n,)
        Sample times [s].
    total_load_N : ndarray, shape (n,)
        Sum of the sensors' readings [N].
    plateau_fraction : float
        A sample is free hanging when the running median of the load is at least this
        fraction of the plateau (the 95th percentile of the running median). The friction
        steps themselves move the pins' level: after a lower a dead-end pin reads k 5 %
        high, after a hoist k 5 % low (k the friction relative to the thesis's), so the
        plateau after hoists lies at (1 - 0.05 k) / (1 + 0.05 k) of the one after lowers:
        0.78 at k = 2.5. 0.7 keeps them all and still drops a load resting on a barge or
        quay (the pins then carry the block and rigging, a few percent).
    window_s : float
        Length of the running median [s].

    Returns
    -------
    ndarray of bool, shape (n,)
    """
    t = _check_series(t_s, "load time")
    x = np.asarray(total_load_N, dtype=float)
    dt = float(np.median(np.diff(t))) if t.size > 1 else 1.0
    half = max(1, int(round(0.5 * window_s / max(dt, 1e-9))))
    # Running median by strided windows (n is at most a few 1e5 samples here).
    pad = np.pad(x, half, mode="edge")
    windows = np.lib.stride_tricks.sliding_window_view(pad, 2 * half + 1)
    med = np.median(windows, axis=1)
    plateau = np.percentile(med, 95)
    return med >= plateau_fraction * plateau


def measure_steps(t_s: np.ndarray, reading_N: np.ndarray, sensor_id: int,
                  operations: Sequence[Operation], *, settle_s: float = 10.0,
                  window_s: float = 20.0, mask: np.ndarray | None = None) -> list[Step]:
    """Measure one sensor's step across each operation.

    The level before is the median over ``[t_start - window_s, t_start)``; the level after
    the median over ``[t_end + settle_s, t_end + settle_s + window_s]``, both cut at the
    neighbouring operations. Operations without enough quiet data on either side, or outside
    ``mask`` (e.g. not free hanging), are skipped.

    Parameters
    ----------
    t_s : ndarray, shape (n,)
        Sample times of the sensor [s].
    reading_N : ndarray, shape (n,)
        The sensor's reading [N] (pin force or wire force: steps in percent and C_f do not
        depend on the scale).
    sensor_id : int
    operations : sequence of Operation
    settle_s : float
        Time after an operation before the level is read [s] (block oscillation decays).
    window_s : float
        Length of the quiet windows [s].
    mask : ndarray of bool, shape (n,), optional
        Samples allowed (free-hanging phase).

    Returns
    -------
    list of Step
    """
    t = _check_series(t_s, f"sensor {sensor_id} time")
    x = np.asarray(reading_N, dtype=float)
    if x.shape != t.shape:
        raise InputError(f"sensor {sensor_id}: {x.size} readings for {t.size} time stamps")
    ok = np.isfinite(x) if mask is None else (np.isfinite(x) & np.asarray(mask, dtype=bool))
    steps = []
    for k, op in enumerate(operations):
        prev_end = operations[k - 1].t_end_s if k > 0 else -np.inf
        next_start = operations[k + 1].t_start_s if k + 1 < len(operations) else np.inf
        b0 = max(op.t_start_s - window_s, prev_end + settle_s)
        before = ok & (t >= b0) & (t < op.t_start_s)
        a0 = op.t_end_s + settle_s
        after = ok & (t >= a0) & (t <= min(a0 + window_s, next_start))
        min_samples = 5
        if before.sum() < min_samples or after.sum() < min_samples:
            continue
        steps.append(Step(sensor_id, op, float(np.median(x[before])), float(np.median(x[after]))))
    return steps


def correction_factors(steps: Sequence[Step]) -> list[CorrectionFactor]:
    """Average the steps per sensor and kind of operation (Tables 3.2-3.3).

    Returns
    -------
    list of CorrectionFactor, sorted by sensor then kind ("lower" before "hoist", as the
    thesis's tables).
    """
    out = []
    keys = sorted({(s.sensor_id, s.operation.kind) for s in steps},
                  key=lambda k: (k[0], 0 if k[1] == LOWERING else 1))
    for sensor_id, kind in keys:
        group = tuple(s for s in steps if s.sensor_id == sensor_id and s.operation.kind == kind)
        cf = np.array([s.correction_factor for s in group])
        pct = np.array([s.percent for s in group])
        out.append(CorrectionFactor(sensor_id, kind, float(cf.mean()),
                                    float(cf.std(ddof=1)) if cf.size > 1 else 0.0,
                                    int(cf.size), float(pct.mean()), group))
    return out


def fit_friction(measured: Sequence[Step],
                 model_steps: Callable[[float], dict[tuple[Operation, int], float]], *,
                 mu_bounds: tuple[float, float] = (0.01, 1.0),
                 xtol: float = 1e-3) -> tuple[float, float]:
    """Fit the kinetic friction factor so the model reproduces the measured steps.

    Parameters
    ----------
    measured : sequence of Step
        Measured steps (sensor, operation).
    model_steps : callable
        ``model_steps(mu_kin) -> {(operation, sensor_id): step_percent}``: runs the reeving
        model through the recorded winch history with that kinetic friction factor (the
        static factor scaled with it) and returns its steps for the same operations (the
        ``Operation`` objects of ``measured``). A step the model lacks counts as 0 %.
    mu_bounds : (float, float)
        Search interval of mu_kin.
    xtol : float
        Absolute tolerance on mu_kin.

    Returns
    -------
    (mu_kin, rms_percent) : the fitted factor and the RMS step misfit [percentage points].
    """
    from scipy.optimize import minimize_scalar

    if not measured:
        raise InputError("no operation with quiet data before and after it: nothing to fit")
    target = {(s.operation, s.sensor_id): s.percent for s in measured}

    def misfit(mu: float) -> float:
        got = model_steps(mu)
        return float(np.mean([(got.get(k, 0.0) - v) ** 2 for k, v in target.items()]))

    res = minimize_scalar(misfit, bounds=mu_bounds, method="bounded",
                          options={"xatol": xtol})
    return float(res.x), float(np.sqrt(res.fun))
