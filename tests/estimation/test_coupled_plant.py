"""The coupled plant as the estimator drives it: equilibrium on (re)set, carrying a changed load."""
from __future__ import annotations

import numpy as np

from hoist_estimator.estimation.coupled_plant import CoupledPlant
from hoist_estimator.io.config import load_config

CFG = load_config()
G = CFG.gravity_m_per_s2


def _hold(plant, pay, t0, seconds, dt=0.1):
    out = []
    for k in range(1, int(round(seconds / dt)) + 1):
        plant.advance(t0 + k * dt, None, pay)
        out.append(plant.output("ps").hook_load_N)
    return np.array(out)


def test_reset_after_a_hoist_is_an_equilibrium():
    """Re-hung with the winches 1.2 m in (after a hoist) and nothing moving, the model must stay
    at its static hook load: the measured payout is the new model's reference. (Handing the
    settled model the absolute payout pulled 1.2 m of wire in one step: +-10 % ringing.)"""
    plant = CoupledPlant(CFG, ["ps"])
    hook = 5800e3 * G
    pay = {"ps": np.full(len(CFG.cranes["ps"].reeving.winches), -1.2)}
    plant.reset(0.0, {"ps": hook}, pay)
    h = _hold(plant, pay, 0.0, 5.0)
    static = plant.output("ps").hook_static_N
    assert np.max(np.abs(h - static)) / static < 1e-3


def test_carried_load_reaches_the_hook_quasi_statically():
    """``carry`` adds the difference to the hung load as an external force on the load: after a
    slow ramp the model's static and dynamic hook load both equal the carried load (static
    equilibrium of the load: hook load = weight - support)."""
    plant = CoupledPlant(CFG, ["ps"])
    hook = 5800e3 * G
    pay = {"ps": np.zeros(len(CFG.cranes["ps"].reeving.winches))}
    plant.reset(0.0, {"ps": hook}, pay)
    t = 0.0
    for k in range(100):  # +2 % over 10 s
        t += 0.1
        plant.carry({"ps": hook * (1.0 + 0.02 * (k + 1) / 100)})
        plant.advance(t, None, pay)
    h = _hold(plant, pay, t, 20.0)
    out = plant.output("ps")
    assert abs(out.hook_static_N / (1.02 * hook) - 1.0) < 1e-9
    assert abs(np.mean(h[-50:]) / (1.02 * hook) - 1.0) < 2e-3


def test_input_paths_kernel_is_the_numpy_reference_to_the_bit():
    """The tick's vessel, payout and support paths: the numba kernel against the numpy
    expressions it replaces (cubic and quintic Hermite paths, one and two cranes, zeros and
    NaN-free random inputs; bit-identical, as the live = offline equality needs)."""
    from hoist_estimator.estimation.coupled_plant import _input_paths, _input_paths_reference

    plant = CoupledPlant(CFG, ["ps", "sb"])
    rng = np.random.default_rng(11)
    for trial in range(40):
        n = int(rng.integers(1, 80))
        quintic = bool(trial % 2)
        sgrid, basis = plant._basis(n, quintic)
        dt = float(rng.uniform(0.01, 0.3))
        v0, v1 = rng.normal(size=9) * 10.0 ** rng.uniform(-4, 1, 9), rng.normal(size=9)
        if trial % 5 == 0:
            v0[:] = 0.0
        n_cranes = 1 + trial % 2
        pay0, pay1, ref = (rng.normal(size=(n_cranes, 4)) for _ in range(3))
        sup0, sup1 = float(rng.normal() * 1e6), float(rng.normal() * 1e6)
        want = _input_paths_reference(dt, v0, v1, quintic, sgrid, basis, pay0, pay1, ref,
                                      sup0, sup1)
        got = (np.empty((n + 1, 9)), np.empty((n + 1, n_cranes, 4)), np.empty(n + 1))
        _input_paths(dt, v0, v1, quintic, sgrid, basis[0], basis[1],
                     basis[2] if quintic else basis[1], pay0, pay1, ref, sup0, sup1, *got)
        for g, w in zip(got, want):
            assert np.array_equal(g, w), (trial, np.max(np.abs(g - w)))
