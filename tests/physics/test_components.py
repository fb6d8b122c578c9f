"""Wire, friction, load-pin formulas and the reeving topology (thesis 2.2-2.4, 3.1-3.2, 4.2)."""
from __future__ import annotations

import numpy as np
import pytest

from hoist_estimator.physics.friction import (friction_coefficient, pin_normal_force,
                                              sheave_efficiency)
from hoist_estimator.physics.loadpin import (correction_factor, falls_factor,
                                             pin_force_from_tensions, plc_load,
                                             wire_force_from_pin)
from hoist_estimator.physics.reeving import (ReevingGeometry, SheaveKind, boom_segment_length_m,
                                             build_chain, build_reeving)
from hoist_estimator.physics.wire import (WireProperties, _tension_tangent,
                                          damping_ratio_from_log_decrement, ea_of_strain,
                                          elastic_tension, tangent_ea)


def test_damping_ratio_of_log_decrement_0_1_is_1_6_percent():
    assert damping_ratio_from_log_decrement(0.1) == pytest.approx(0.0159, abs=1e-4)   # 4.4
    # inverse of the log decrement of an underdamped oscillator: delta = 2 pi zeta / sqrt(1-z^2)
    z = damping_ratio_from_log_decrement(0.2)
    assert 2 * np.pi * z / np.sqrt(1 - z * z) == pytest.approx(0.2, rel=1e-12)
    assert WireProperties().damping_ratio == damping_ratio_from_log_decrement(0.1)


def test_strain_dependent_stiffness_holds_at_vertex_and_is_smooth():
    poly = (1.2e8, 3.2e10, -3.2e12)
    ev = 0.005                                         # -c2 / (2 c3)
    assert ea_of_strain(ev, poly) == pytest.approx(2.0e8)
    assert ea_of_strain(0.01, poly) == pytest.approx(2.0e8)      # held above the vertex
    assert ea_of_strain(0.0, poly) == pytest.approx(1.2e8)
    eps = np.linspace(1e-5, 0.009, 2001)
    t = elastic_tension(eps, ea_poly_N=poly)
    np.testing.assert_allclose(t, ea_of_strain(eps, poly) * eps)            # eq. 2.6
    # tangent = numerical derivative of T(eps); continuous through the vertex
    num = np.gradient(t, eps)
    np.testing.assert_allclose(tangent_ea(eps, poly)[5:-5], num[5:-5], rtol=2e-3)
    assert tangent_ea(ev - 1e-9, poly) == pytest.approx(tangent_ea(ev + 1e-9, poly), rel=1e-6)
    # the kernel helper agrees with the numpy functions
    for e in (-1e-3, 0.0, 1e-3, 0.004, 0.006):
        tel, kt = _tension_tangent(e, True, 2e8, *poly)
        if e > 0:
            assert tel == pytest.approx(float(ea_of_strain(e, poly)) * e)
            assert kt == pytest.approx(float(tangent_ea(e, poly)))
        else:
            assert tel == pytest.approx(1.2e8 * e) and kt == 1.2e8
    assert elastic_tension(-1e-3, ea_N=2e8) == 0.0


def test_friction_coefficient_and_efficiency():
    mu = friction_coefficient([0.0, 1e-3, 1.0], 0.261, 0.524, 1000.0)         # eq. 2.20
    np.testing.assert_allclose(mu, [0.524, 0.261 + 0.263 * np.exp(-1.0), 0.261])
    eta = sheave_efficiency(0.261, 0.0087, 0.85)
    x = 0.261 * 0.0087 / 0.85
    # moment balance (T_hi - T_lo) R = mu (T_hi + T_lo) r  with T_lo = eta T_hi
    assert (1 - eta) * 0.85 == pytest.approx(0.261 * (1 + eta) * 0.0087, rel=1e-12)
    assert eta == pytest.approx((1 - x) / (1 + x))
    assert pin_normal_force(3.0, 4.0) == pytest.approx(7.0)                    # 180 deg wrap
    assert pin_normal_force(3.0, 4.0, np.pi / 2) == pytest.approx(5.0)         # 90 deg wrap


def test_load_pin_and_plc_reading():
    ta, tb, beta = 380e3, 360e3, np.radians(10.0)
    f_pin = pin_force_from_tensions(ta, tb, beta)
    assert wire_force_from_pin(f_pin, beta) == pytest.approx(370e3)            # eq. 3.1
    assert falls_factor(80) == 40 and falls_factor(56) == 28                   # 3.1.2
    s = np.array([[367875.0, 367875.0]])
    assert plc_load(s, 80)[0] == pytest.approx(3000e3 * 9.81)                  # eq. 3.2
    assert plc_load(s, 80, 1.05, tare_N=1e5)[0] == pytest.approx(1.05 * (3000e3 * 9.81 - 1e5))
    assert correction_factor(100.0, -5.0) == pytest.approx(100 / 95)          # eq. 3.3
    with pytest.raises(ValueError):
        falls_factor(81)


def test_boom_segment_length_eq_4_17():
    a = np.radians(60.0)
    assert boom_segment_length_m(a) == pytest.approx(np.hypot(10.8 + 42.2 * np.cos(a),
                                                              -18 + 42.2 * np.sin(a)))
    assert boom_segment_length_m(np.radians(20)) > boom_segment_length_m(np.radians(80))


@pytest.mark.parametrize("falls", [56, 64, 72, 80])
def test_thialf_topology_counts(falls):
    topo = build_reeving(ReevingGeometry(falls=falls))
    parts = falls // 4
    assert topo.n_circuits == 2 and topo.n_sensors == 2 and topo.n_winches == 4
    assert int(topo.segment_is_fall.sum()) == falls
    assert topo.n_sheaves == 4 + 6 + 6 + 4 + 2 + 4 * parts        # 102 for 4x20
    assert np.count_nonzero(topo.sheave_kind == SheaveKind.BLOCK) == falls // 2
    assert np.count_nonzero(topo.sheave_kind == SheaveKind.TOP) == falls // 2
    assert topo.fall_segments.shape == (4, parts)
    # far end first: the first fall of every winch touches the measuring segment's sheave
    for w in range(4):
        j = int(topo.fall_segments[w, 0])
        neighbours = {j - 1, j + 1}
        ms = {s for i in topo.measuring_sheave for s in topo.sheave_segments(int(i))}
        assert neighbours & ms
    labels = topo.sheave_labels
    for name in ("LF1", "LF4", "RF6", "LR6", "RR4", "M1", "M2", "LF.B1", f"RR.T{parts // 2}"):
        assert name in labels
    assert np.isclose(np.sum(topo.segment_is_boom), 4)


def test_balder_topology_and_bad_geometry():
    topo = build_reeving(ReevingGeometry(arrangement="balder"))
    assert topo.n_circuits == 2 and topo.n_winches == 2
    assert list(topo.right_winch) == [-1, -1]                     # dead ends
    assert topo.sheave_labels[int(topo.measuring_sheave[0])] == "M1"
    assert int(topo.measuring_sheave[0]) == 0                      # next to the drum
    assert int(topo.segment_is_fall.sum()) == 80
    with pytest.raises(ValueError):
        build_reeving(ReevingGeometry(falls=60))                  # 15 parts: odd
    with pytest.raises(ValueError):
        build_reeving(ReevingGeometry(arrangement="other"))
    chain = build_chain([10.0, 20.0, 30.0], fall=[False, True, False])
    assert chain.n_sheaves == 2 and chain.falls == 1


def test_non_finite_state_is_reported_in_the_first_interval():
    from hoist_estimator.physics.sheave_chain import ReevingModel
    topo = build_reeving(ReevingGeometry(falls=16))
    for prescribed in (False, True):
        model = ReevingModel(topo)
        model.settle_static(1000e3)
        u = model.sheave_displacement_m()
        u[7] = np.nan
        model.set_state(sheave_displacement_m=u)
        t = np.linspace(0.0, 1.0, 11)
        zt = np.full(t.size, model.block_z_m) if prescribed else None
        with pytest.raises(FloatingPointError, match=r"t = 0 \.\. 0\.1 s"):
            model.run(t, np.zeros((t.size, 4)), block_z_m=zt)
    with pytest.raises(ValueError):
        model.run(t, np.full((t.size, 4), np.inf))
