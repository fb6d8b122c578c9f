"""Static equilibrium, equivalent stiffness and block travel (thesis 4.5, 4.6, eq. 4.24).

Block weight: the check "every fall = suspended weight / 80" uses the weight that hangs on the
reeving.  The thesis's 367.9 kN (eq. 4.24) is 3000 t x 9.81 / 80, the load alone, so it is
checked with a massless block; with the 236 t block counted in the suspended weight every fall
carries (load + block) g / 80.
"""
from __future__ import annotations

import numpy as np
import pytest

from hoist_estimator.physics.reeving import ReevingGeometry, boom_segment_length_m, build_reeving
from hoist_estimator.physics.sheave_chain import ReevingModel, SolverSettings, payout_ramp_m
from hoist_estimator.physics.statics import (equivalent_stiffness_N_per_m,
                                             equivalent_stiffness_from_lengths_N_per_m,
                                             static_deflection_m, thesis_eq_4_21_N_per_m,
                                             thesis_eq_4_22_c_m)
from hoist_estimator.physics.wire import WireProperties, ea_of_strain

G = 9.81
TOPO = build_reeving(ReevingGeometry())


def test_every_fall_carries_thesis_367_9_kN_with_massless_block():
    model = ReevingModel(TOPO, block_mass_kg=0.0, sheave_friction=False)
    model.settle_static(3000e3)
    falls = model.fall_tensions_N()
    assert falls.shape == (4, 20)
    assert 3000e3 * G / 80 == pytest.approx(367.9e3, rel=1e-4)          # eq. 4.24
    np.testing.assert_allclose(falls, 367.9e3, rtol=1e-3)
    np.testing.assert_allclose(falls, 3000e3 * G / 80, rtol=1e-9)
    # frictionless: one tension in every segment, measuring sheaves read it exactly
    np.testing.assert_allclose(model.segment_tensions_N(), 3000e3 * G / 80, rtol=1e-9)
    np.testing.assert_allclose(model.measuring_wire_force_N(), 3000e3 * G / 80, rtol=1e-9)


def test_every_fall_carries_suspended_weight_over_80_with_block():
    model = ReevingModel(TOPO, block_mass_kg=236e3, sheave_friction=True)
    model.settle_static(3000e3)
    np.testing.assert_allclose(model.fall_tensions_N(), (3000e3 + 236e3) * G / 80, rtol=1e-3)
    assert model.fall_force_sum_N() == pytest.approx(3236e3 * G, rel=1e-9)


def test_static_deflection_equals_force_over_k_eq():
    """Full model (102 sheaves, length tracking on) vs k_eq = n^2 EA / sum L (statics.py)."""
    k_eq = equivalent_stiffness_N_per_m(TOPO, 2.0e8)
    lengths = TOPO.segment_wire_m
    other = float(np.sum(lengths[TOPO.segment_is_fall == 0]))
    assert other == pytest.approx(2 * (27.5 + 28.8 + 20.5) + 2 * (31 + 6 + 4 + 20 + 20.5)
                                  + 4 * boom_segment_length_m(1.0472) + 4 * 12.8)
    assert k_eq == pytest.approx(equivalent_stiffness_from_lengths_N_per_m(80, 60.0, other, 2e8))
    for load in (1000e3, 3000e3, 7100e3):
        model = ReevingModel(TOPO, block_mass_kg=0.0, sheave_friction=False)
        model.settle_static(load)
        dz = -model.block_z_m
        assert dz == pytest.approx(static_deflection_m(load * G, k_eq), rel=1e-2)
        assert model.heave_stiffness_N_per_m == pytest.approx(k_eq, rel=1e-2)


def test_thesis_eq_4_21_is_n_times_too_small():
    """eq. 4.22's c is all the wire outside the falls (358.4 + 4 L2); eq. 4.21 as printed
    gives about one fall's stiffness, n times less than the series/parallel result."""
    a = 1.0472
    assert thesis_eq_4_22_c_m(a) == pytest.approx(358.4 + 4 * boom_segment_length_m(a), abs=0.2)
    k_eq = equivalent_stiffness_from_lengths_N_per_m(80, 60.0, thesis_eq_4_22_c_m(a), 2e8)
    assert k_eq / thesis_eq_4_21_N_per_m(80, 60.0, a, 2e8) == pytest.approx(80.0, rel=1e-9)


def test_nonlinear_static_strain_follows_secant_law():
    """With EA(eps) (eq. 2.5-2.6) each fall's strain solves EA(eps) eps = T (secant law)."""
    wire = WireProperties()
    model = ReevingModel(TOPO, wire, block_mass_kg=0.0, sheave_friction=False,
                         nonlinear_wire_stiffness=True)
    model.settle_static(3000e3)
    t_fall = 3000e3 * G / 80
    np.testing.assert_allclose(model.fall_tensions_N(), t_fall, rtol=1e-9)
    eps = np.linspace(1e-4, 6e-3, 200001)
    force = ea_of_strain(eps, wire.ea_poly_N) * eps
    eps_expected = np.interp(t_fall, force, eps)
    u = model.sheave_displacement_m()
    j = int(TOPO.fall_segments[0, 5])
    i_l, i_r = j - 1, j                      # circuit 0: segment j joins sheaves j-1 and j
    du = u[i_l] - u[i_r]
    eps_model = (-du - model.block_z_m) / (60.0 + du)     # e / L of reeving.py
    assert eps_model == pytest.approx(eps_expected, rel=1e-4)


@pytest.mark.parametrize("sign", [+1.0, -1.0])
def test_paying_out_one_metre_per_winch_moves_block_4_over_80(sign):
    """Thesis 4.6.2/4.6.3: 4 x 1.0 m over 80 falls moves the block -/+ 0.050 m (no friction)."""
    model = ReevingModel(TOPO, sheave_friction=False, solver=SolverSettings(time_step_s=0.002))
    model.settle_static(3000e3)
    z0 = model.block_z_m
    hoist0 = model.hoist_length_m
    t = np.arange(0.0, 40.0 + 1e-9, 0.1)
    pay = np.repeat(payout_ramp_m(t, 1.0, sign * 1.0, 0.1, 0.0)[:, None], 4, axis=1)
    run = model.run(t, pay)
    rest = t > 30.0
    dz = run.block_z_m[rest].mean() - z0
    assert dz == pytest.approx(-sign * 0.050, abs=1e-3)
    assert model.hoist_length_m - hoist0 == pytest.approx(z0 - model.block_z_m, abs=1e-12)


@pytest.mark.parametrize("operation", ["hoist", "lower", "hold"])
def test_fall_forces_sum_to_suspended_weight_at_rest_with_friction(operation):
    model = ReevingModel(TOPO)
    model.settle_static(3000e3)
    weight = model.suspended_mass_kg * G
    t = np.arange(0.0, 75.0 + 1e-9, 0.1)
    d = {"hoist": -1.0, "lower": 1.0, "hold": 0.0}[operation]
    pay = np.repeat((payout_ramp_m(t, 1.0, d, 0.1, 0.0) if d else 0 * t)[:, None], 4, axis=1)
    run = model.run(t, pay)
    rest = t > 71.0
    assert np.abs(run.block_velocity_m_per_s[rest]).max() < 1e-4
    np.testing.assert_allclose(run.fall_force_sum_N[rest], weight, rtol=1e-3)
    # the friction leaves the falls unequal, but their sum is the weight
    if d:
        assert np.ptp(model.fall_tensions_N()) > 0.05 * weight / 80
    assert model.nonconverged_steps == 0


def test_boom_luffing_moves_block_by_four_boom_segments_over_80():
    """Luffing changes the fleeting -> boom guide segment (eq. 4.17) of all 4 winch wires; the
    wire in the reeving is the same, so frictionless the block rises by 4 dL2 / 80."""
    model = ReevingModel(TOPO, sheave_friction=False)
    model.settle_static(3000e3)
    z0 = model.block_z_m
    a0 = model.boom_angle_rad
    a1 = np.radians(50.0)
    dl = boom_segment_length_m(a1) - boom_segment_length_m(a0)
    model.set_boom_angle(a1)
    model.settle_static(3000e3)
    assert model.block_z_m - z0 == pytest.approx(4 * dl / 80, rel=1e-3)
    assert model.boom_angle_rad == a1


def test_set_hoist_length_keeps_tensions_and_changes_stiffness():
    model = ReevingModel(TOPO, sheave_friction=False, block_mass_kg=0.0)
    model.settle_static(3000e3)
    t0 = model.segment_tensions_N()
    model.set_hoist_length(100.0)
    assert model.hoist_length_m == pytest.approx(100.0)
    np.testing.assert_allclose(model.segment_tensions_N(), t0, rtol=1e-12)
    geom = ReevingGeometry(hoist_length_m=100.0)
    k_eq = equivalent_stiffness_N_per_m(build_reeving(geom), 2e8)
    model.settle_static(3000e3)                       # recomputes the heave stiffness
    assert model.heave_stiffness_N_per_m == pytest.approx(k_eq, rel=2e-3)


def test_step_calls_equal_one_run():
    a = ReevingModel(TOPO)
    b = ReevingModel(TOPO)
    for m in (a, b):
        m.settle_static(3000e3)
    t = np.arange(25) * 0.125                        # exact binary steps: same sub-steps
    pay = np.repeat(payout_ramp_m(t, 0.5, -1.0, 0.1, 1.0)[:, None], 4, axis=1)
    a.run(t, pay)
    for k in range(1, t.size):
        b.step(0.125, pay[k])
    assert b.time_s == pytest.approx(a.time_s)
    np.testing.assert_array_equal(a.sheave_displacement_m(), b.sheave_displacement_m())
    np.testing.assert_array_equal(a.segment_tensions_N(), b.segment_tensions_N())
    np.testing.assert_array_equal(a.stuck(), b.stuck())


def test_load_as_hook_force_and_prescribed_block_motion():
    """Case (c): block mass only, the load as an external force; case (b): prescribed z."""
    a = ReevingModel(TOPO, sheave_friction=False)
    a.settle_static(3000e3)
    c = ReevingModel(TOPO, sheave_friction=False)
    c.settle_static(0.0, hook_force_N=-3000e3 * G)
    np.testing.assert_allclose(c.segment_tensions_N(), a.segment_tensions_N(), rtol=1e-12)
    assert c.block_z_m == pytest.approx(a.block_z_m, rel=1e-12)
    # prescribed: lift the block 10 mm slowly with the drums fixed; the falls lose k_eq dz
    z0 = a.block_z_m
    t = np.linspace(0.0, 20.0, 201)
    zt = z0 + 0.010 * np.clip(t / 10.0, 0.0, 1.0)
    run = a.run(t, np.zeros((t.size, 4)), block_z_m=zt)
    assert a.block_z_m == pytest.approx(z0 + 0.010, abs=1e-15)
    k_eq = equivalent_stiffness_N_per_m(TOPO, 2e8)
    assert run.fall_force_sum_N[-1] == pytest.approx(3236e3 * G - k_eq * 0.010, rel=2e-4)
