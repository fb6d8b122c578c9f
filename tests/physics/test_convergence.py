"""Time-step convergence, exact equilibrium and the heave damping of the reeving model.

Convergence is checked where the solution is well-conditioned: frictionless, Coulomb friction
(mu_stat = mu_kin) and a constant friction factor (lambda = 0, stick at mu_stat).  With the
thesis's mu_stat = 2 mu_kin the sheaves where the wire moves slowly stick and slip in a
self-excited limit cycle; its phase, and so the instantaneous force at the measuring sheave, is
not a converging quantity, but the force averaged over the operation and the thesis step check
are bounded across time steps.
"""
from __future__ import annotations

import numpy as np
import pytest

from hoist_estimator.physics.friction import FrictionParameters
from hoist_estimator.physics.reeving import ReevingGeometry, build_reeving
from hoist_estimator.physics.sheave_chain import ReevingModel, SolverSettings, payout_ramp_m

TOPO = build_reeving(ReevingGeometry())
T = np.arange(0.0, 25.0 + 1e-9, 0.02)
PAY = np.repeat(payout_ramp_m(T, 1.0, -1.0, 0.1, 1.0)[:, None], 4, axis=1)
STEPS = (0.004, 0.002, 0.001)


def _hoist(dt, **kw):
    model = ReevingModel(TOPO, solver=SolverSettings(time_step_s=dt), **kw)
    model.settle_static(3000e3)
    z0 = model.block_z_m
    run = model.run(T, PAY)
    total = run.measuring_wire_force_N.sum(axis=1)
    return run.block_z_m - z0, (total / total[0] - 1.0) * 100.0


@pytest.mark.parametrize("case, kw, tol_z_m, tol_step_pp", [
    ("frictionless", dict(sheave_friction=False), 1e-6, 1e-3),
    ("coulomb", dict(friction=FrictionParameters(mu_kin=0.261, mu_stat=0.261)), 2e-6, 1e-3),
    ("constant_mu", dict(friction=FrictionParameters(stribeck_lambda_s_per_m=0.0)), 5e-5, 0.2),
])
def test_histories_converge_when_the_step_is_halved(case, kw, tol_z_m, tol_step_pp):
    """Block displacement and measuring-sheave step histories at dt = 4, 2, 1 ms: the
    differences shrink (first order: theta = 0.52, stick transitions) and are small."""
    runs = [_hoist(dt, **kw) for dt in STEPS]
    dz = [np.abs(runs[k][0] - runs[k + 1][0]).max() for k in range(2)]
    ds = [np.abs(runs[k][1] - runs[k + 1][1]).max() for k in range(2)]
    assert dz[1] < 0.7 * dz[0] and dz[1] < tol_z_m
    assert ds[1] < 0.7 * ds[0] + 1e-9 and ds[1] < tol_step_pp
    # and the block went up the 4 x 1 m / 80 = 0.05 m less what the friction holds
    assert runs[-1][0][-1] == pytest.approx(0.050, abs=2e-3)


def test_thesis_friction_bounded_across_time_steps():
    runs = [_hoist(dt) for dt in STEPS]
    hoisting = (T >= 4.0) & (T <= 11.0)
    means = [r[1][hoisting].mean() for r in runs]
    assert np.ptp(means) < 0.15
    for _, step in runs:
        assert step[-1] == pytest.approx(-5.0, abs=0.5)


@pytest.mark.parametrize("friction, nonlinear", [(False, False), (True, False), (True, True)])
def test_settled_state_is_an_equilibrium_of_the_stepping(friction, nonlinear):
    model = ReevingModel(TOPO, sheave_friction=friction, nonlinear_wire_stiffness=nonlinear)
    model.settle_static(3000e3)
    z0 = model.block_z_m
    t0 = model.segment_tensions_N()
    t = np.linspace(0.0, 10.0, 11)
    run = model.run(t, np.zeros((t.size, 4)))
    assert np.abs(run.block_z_m - z0).max() < 1e-12
    np.testing.assert_allclose(model.segment_tensions_N(), t0, rtol=1e-10)


def test_heave_mode_has_the_log_decrement_of_the_wire():
    """Free heave decay after a step in the hook force (frictionless): successive peaks give
    delta = 0.1 (eq. 2.17-2.18, thesis 4.4); theta = 0.52 at 2 ms adds ~2 % numerical damping."""
    model = ReevingModel(TOPO, sheave_friction=False, solver=SolverSettings(time_step_s=0.002))
    model.settle_static(3000e3)
    z_new = model.block_z_m - 1e5 / model.heave_stiffness_N_per_m
    t = np.arange(0.0, 12.0 + 1e-9, 0.002)
    hook = np.full(t.size, -1e5)
    hook[0] = 0.0
    run = model.run(t, np.zeros((t.size, 4)), hook_force_N=hook)
    x = run.block_z_m - z_new
    peaks = np.flatnonzero((x[1:-1] > x[:-2]) & (x[1:-1] >= x[2:])) + 1
    delta = np.log(x[peaks[:-1]] / x[peaks[1:]])[:12]
    assert delta.mean() == pytest.approx(0.1, rel=0.03)
    period = np.diff(t[peaks]).mean()
    assert period == pytest.approx(model.heave_period_s, rel=5e-3)
