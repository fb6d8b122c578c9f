"""The gap and the spectral gap of a prediction against analytic cases.

Readings built from a known random process (a lightly damped 0.1 Hz response to white noise,
the wave band's shape) plus the pins' white noise: a model that is the truth gives gap ~0 and
spectral gap ~0; a model that is another realisation of the truth's process (the same
spectrum, unrelated phases: what the stick-slip's unpredictable part is) gives a gap of
sqrt(2) (two independent signals of one variance) and a spectral gap at the Welch scatter; a
model ``a`` times the truth gives a gap of ``|1 - a|`` and a spectral gap of ``|1 - a^2|``.
"""
from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import signal

from hoist_estimator.diagnosis.gap import gap, spectral_gap
from hoist_estimator.diagnosis.prediction import PinPrediction, PinTrace
from hoist_estimator.io.config import load_config

FS_HZ = 10.0
SIGNAL_STD_N = 7000.0           # about a free-hanging pin's std (6000 t, Hs 2-3 m)


@pytest.fixture(scope="module")
def cfg():
    return load_config()


def _prediction(t: np.ndarray, measured: list[np.ndarray], model: list[np.ndarray]
                ) -> PinPrediction:
    """A prediction of crane ``ps``'s two pins with the given readings [N] on ``t`` [s]."""
    zeros = np.zeros_like(t)
    traces = tuple(PinTrace(
        crane="ps", sensor_id=k + 1, t_s=t, pin_force_N=y, model_pin_force_N=m,
        model_pin_force_raw_N=m, model_hook_load_N=m, model_stuck=zeros.astype(bool),
        winch_speed_m_s=zeros, winch_mode=zeros.astype(np.uint8), heave_m=zeros,
        roll_rad=zeros, pitch_rad=zeros, heave_rate=zeros, roll_rate=zeros, pitch_rate=zeros)
        for k, (y, m) in enumerate(zip(measured, model)))
    return PinPrediction(
        cranes=("ps",), traces=traces, model_t_s=t, model_pin_force_N=np.zeros((t.size, 1, 2)),
        model_hook_load_N=np.zeros((t.size, 1)), model_n_stuck=np.zeros((t.size, 1), int),
        n_sheaves=(1,), static_hook_load_N=np.zeros(1), landed_support_N=0.0,
        model_start_s=0.0, settle_s=0.0, t_start_s=float(t[0]), t_end_s=float(t[-1]))


def _process(rng: np.random.Generator, n: int) -> np.ndarray:
    """A 0.1 Hz resonance (damping 0.1) driven by white noise, scaled to SIGNAL_STD_N [N]."""
    w = 2 * math.pi * 0.1
    b, a = signal.bilinear([w * w], [1.0, 2 * 0.1 * w, w * w], fs=FS_HZ)
    x = signal.lfilter(b, a, rng.standard_normal(n + 2000))[2000:]
    return x * SIGNAL_STD_N / np.std(x)


@pytest.fixture(scope="module")
def case(cfg):
    """One hour at 10 Hz (140 Welch segments): the truth, and the measured readings with the
    config's pin noise (2 kN)."""
    rng = np.random.default_rng(6)
    n = 36000
    t = np.arange(n) / FS_HZ
    noise = float(cfg.cranes["ps"].pins.noise_std_N)
    truth = [_process(rng, n) for _ in range(2)]
    measured = [s + noise * rng.standard_normal(n) for s in truth]
    return rng, t, truth, measured


def test_the_truth_has_gap_and_spectral_gap_near_zero(cfg, case):
    """Measured: gap 0 (the noise taken out: the drawn noise is a little below its std),
    spectral gap 0.003."""
    _, t, truth, measured = case
    pred = _prediction(t, measured, truth)
    assert gap(cfg, pred).gap < 0.05
    assert spectral_gap(cfg, pred) < 0.05


def test_another_realisation_parts_the_readings_but_not_the_spectra(cfg, case):
    """Measured: gap 1.36-1.39 (sqrt(2) x the signal's share of the deviation, 0.96), spectral
    gap 0.03-0.08 in five draws (0.25-0.36 for 144 s, 10 Welch segments)."""
    rng, t, truth, measured = case
    pred = _prediction(t, measured, [_process(rng, t.size) for _ in truth])
    share = SIGNAL_STD_N / math.hypot(SIGNAL_STD_N, float(cfg.cranes["ps"].pins.noise_std_N))
    assert gap(cfg, pred).gap == pytest.approx(math.sqrt(2.0) * share, rel=0.05)
    assert spectral_gap(cfg, pred) < 0.15


@pytest.mark.parametrize("a", [0.7, 1.2])
def test_a_scaled_model_has_spectral_gap_one_minus_a_squared(cfg, case, a):
    """Measured: a = 0.7: gap 0.288 (|1 - a| x 0.96 = 0.288), spectral gap 0.509 (|1 - a^2| =
    0.51); a = 1.2: 0.192 (0.192) and 0.439 (0.44)."""
    _, t, truth, measured = case
    pred = _prediction(t, measured, [a * s for s in truth])
    share = SIGNAL_STD_N / math.hypot(SIGNAL_STD_N, float(cfg.cranes["ps"].pins.noise_std_N))
    assert gap(cfg, pred).gap == pytest.approx(abs(1.0 - a) * share, rel=0.05)
    assert spectral_gap(cfg, pred) == pytest.approx(abs(1.0 - a * a), rel=0.10)


def test_spectral_gap_of_a_short_or_empty_segment(cfg, case):
    """A segment shorter than the Welch segment uses its whole length; fewer than 8 samples
    give NaN, as the gap does."""
    _, t, truth, measured = case
    short = _prediction(t[:100], [y[:100] for y in measured], [s[:100] for s in truth])
    assert 0.0 <= spectral_gap(cfg, short) < 0.5
    empty = _prediction(t[:5], [y[:5] for y in measured], [s[:5] for s in truth])
    assert math.isnan(spectral_gap(cfg, empty))
