"""Sensor models: what a load pin, the crane PLC and the MRU make of the true signals.

The effects ``sensor_dynamics`` (the pin amplifier's first-order low-pass and a transport
delay) and ``pin_calibration`` (scale and offset error of one pin) live here: the simulator
puts them into the "truth" of a bag, the diagnosis fits them.
"""
from __future__ import annotations

import numpy as np

from hoist_estimator.errors import InputError

__all__ = ["first_order_lowpass", "delay", "sample", "pin_measurement"]


def first_order_lowpass(t_s: np.ndarray, x: np.ndarray, time_constant_s: float) -> np.ndarray:
    """First-order low-pass ``tau y' + y = x`` on a uniformly sampled signal (exact
    discretisation for a piecewise-linear input).

    Parameters
    ----------
    t_s : ndarray, shape (n,), uniform sample times [s]
    x : ndarray, shape (n, ...), input (any unit)
    time_constant_s : float, tau [s] (0: no filtering)

    Returns
    -------
    ndarray, shape of x, same unit; y[0] = x[0] (filter settled at the start).
    """
    x = np.asarray(x, dtype=float)
    if time_constant_s < 0 or not np.isfinite(time_constant_s):
        raise InputError(f"time constant must be >= 0 s, got {time_constant_s}")
    if time_constant_s == 0 or x.shape[0] < 2:
        return x.copy()
    dt = float(t_s[1] - t_s[0])
    a = np.exp(-dt / time_constant_s)
    # Piecewise-linear-input exact update: y1 = a y0 + (1 - b) x1 + (b - a) x0,
    # b = tau/dt (1 - a).
    b = time_constant_s / dt * (1.0 - a)
    y = np.empty_like(x)
    y[0] = x[0]
    for k in range(1, x.shape[0]):
        y[k] = a * y[k - 1] + (1.0 - b) * x[k] + (b - a) * x[k - 1]
    return y


def delay(t_s: np.ndarray, x: np.ndarray, latency_s: float) -> np.ndarray:
    """The signal delayed by ``latency_s`` [s] (linear interpolation; held at the start)."""
    if latency_s < 0 or not np.isfinite(latency_s):
        raise InputError(f"latency must be >= 0 s, got {latency_s}")
    if latency_s == 0:
        return np.asarray(x, dtype=float).copy()
    return np.interp(np.asarray(t_s) - latency_s, t_s, x)


def sample(t_s: np.ndarray, x: np.ndarray, rate_hz: float, t_start_s: float | None = None,
           ) -> tuple[np.ndarray, np.ndarray]:
    """Sample a finely resolved signal at ``rate_hz`` (linear interpolation).

    Returns
    -------
    (t_sample, x_sample) : ndarrays of shape (m,) and (m, ...)
    """
    if not rate_hz > 0:
        raise InputError(f"sample rate must be > 0 Hz, got {rate_hz}")
    t0 = t_s[0] if t_start_s is None else t_start_s
    ts = np.arange(t0, t_s[-1] + 1e-9, 1.0 / rate_hz)
    x = np.asarray(x, dtype=float)
    if x.ndim == 1:
        return ts, np.interp(ts, t_s, x)
    return ts, np.stack([np.interp(ts, t_s, x[:, j]) for j in range(x.shape[1])], axis=1)


def pin_measurement(t_s: np.ndarray, pin_force_N: np.ndarray, *, rate_hz: float,
                    noise_std_N: float, rng: np.random.Generator,
                    time_constant_s: float = 0.0, latency_s: float = 0.0,
                    scale: float = 1.0, offset_N: float = 0.0,
                    ) -> tuple[np.ndarray, np.ndarray]:
    """What one load pin reports: filtered, delayed, miscalibrated, sampled, noisy.

    Parameters
    ----------
    t_s : ndarray, shape (n,), uniform fine time grid [s]
    pin_force_N : ndarray, shape (n,), true pin force [N]
    rate_hz : float, sampling rate [Hz]
    noise_std_N : float, white noise standard deviation [N]
    rng : numpy Generator (seeded by the caller)
    time_constant_s, latency_s : effect ``sensor_dynamics`` (0: off)
    scale, offset_N : effect ``pin_calibration`` (1, 0: off)

    Returns
    -------
    (t_sample [s], reading [N])
    """
    y = first_order_lowpass(t_s, pin_force_N, time_constant_s)
    y = delay(t_s, y, latency_s)
    y = scale * y + offset_N
    ts, ys = sample(t_s, y, rate_hz)
    if noise_std_N > 0:
        ys = ys + rng.normal(0.0, noise_std_N, ys.shape)
    return ts, ys
