"""Sensor models against their analytic responses."""
import numpy as np
import pytest

from hoist_estimator.errors import InputError
from hoist_estimator.simulation.sensors import delay, first_order_lowpass, pin_measurement, sample


def test_first_order_lowpass_step_and_ramp_are_exact():
    t = np.arange(0.0, 5.0, 0.01)
    tau = 0.5
    step = (np.arange(t.size) >= 100).astype(float)
    # a step between samples is a ramp over one sample (t_a -> t_a + dt) in the
    # piecewise-linear input model; for t >= t_a + dt the exact response is
    # y = 1 - (tau/dt) (exp(dt/tau) - 1) exp(-(t - t_a)/tau)
    y = first_order_lowpass(t, step, tau)
    t_a, dt = t[99], t[1] - t[0]
    ts = t[100:]
    expected = 1.0 - (tau / dt) * (np.exp(dt / tau) - 1.0) * np.exp(-(ts - t_a) / tau)
    np.testing.assert_allclose(y[100:], expected, atol=1e-12)
    t = np.arange(0.0, 20.0, 0.01)  # the start transient decays as exp(-t / tau)
    ramp = 2.0 * t
    y = first_order_lowpass(t, ramp, tau)
    # steady-state lag of a ramp through tau y' + y = x is 2 * tau
    np.testing.assert_allclose(ramp[-100:] - y[-100:], 2.0 * tau, rtol=1e-9)


def test_first_order_lowpass_gain_at_corner_frequency():
    t = np.arange(0.0, 60.0, 0.005)
    tau = 0.5
    w = 1.0 / tau
    y = first_order_lowpass(t, np.sin(w * t), tau)
    amp = 0.5 * (y[t > 30].max() - y[t > 30].min())
    assert amp == pytest.approx(1.0 / np.sqrt(2.0), rel=2e-3)


def test_delay_and_sampling():
    t = np.arange(0.0, 10.0, 0.01)
    x = np.sin(t)
    np.testing.assert_allclose(delay(t, x, 0.2)[100:], np.sin(t[100:] - 0.2), atol=2e-5)
    ts, xs = sample(t, x, 10.0)
    assert ts[1] - ts[0] == pytest.approx(0.1)
    np.testing.assert_allclose(xs, np.sin(ts), atol=1e-4)


def test_pin_measurement_noise_scale_offset():
    t = np.arange(0.0, 600.0, 0.01)
    x = np.full_like(t, 7.5e5)
    rng = np.random.default_rng(3)
    ts, y = pin_measurement(t, x, rate_hz=10.0, noise_std_N=2000.0, rng=rng, scale=1.02,
                            offset_N=-5000.0)
    assert ts.size == 6000
    assert np.mean(y) == pytest.approx(1.02 * 7.5e5 - 5000.0, abs=3 * 2000.0 / np.sqrt(6000))
    assert np.std(y) == pytest.approx(2000.0, rel=0.05)


def test_bad_sensor_parameters():
    t = np.arange(0.0, 1.0, 0.01)
    with pytest.raises(InputError):
        first_order_lowpass(t, t, -1.0)
    with pytest.raises(InputError):
        sample(t, t, 0.0)
