"""One sheave between two pretensioned wires to fixed points, with Coulomb friction (thesis 2.4.2).

Analytic solution (no wire damping): J phi'' = -k_rot phi - M_f sign(phi'), k_rot = k R^2 with k
the sum of the two wire stiffnesses, M_f = mu_kin F_pin r and F_pin = T_a + T_b (constant for
equal wires).  Each half cycle ends at a turning point 2 M_f / k_rot closer to zero, i.e. the
amplitude drops by 4 M_f / k_rot per cycle, and the sheave stops at the first turning point inside
the stick band |phi| <= M_stat / k_rot (M_stat = mu_stat F_pin r).
"""
from __future__ import annotations

import numpy as np
import pytest

from hoist_estimator.physics.friction import FrictionParameters
from hoist_estimator.physics.reeving import build_chain
from hoist_estimator.physics.sheave_chain import ReevingModel, SheaveProperties, SolverSettings
from hoist_estimator.physics.wire import WireProperties

EA = 2.0e8
L = 20.0
EPS0 = 1.0e-3
SHEAVE = SheaveProperties()           # R 0.85 m, J 400 kg m^2, default friction radius
FRICTION = FrictionParameters()       # mu_kin 0.261, mu_stat 0.524, lambda 1000 s/m


def _model(strains, h):
    topo = build_chain([L, L], pretension_strain=strains)
    model = ReevingModel(topo, WireProperties(ea_N=EA), SHEAVE, FRICTION,
                         solver=SolverSettings(time_step_s=h))
    model.set_damping_beta(0.0)
    return model


def _analytic():
    # with the unstretched lengths tracking the wire passed over the sheave, the two segments
    # give T_b - T_a = -2 EA u (L + e0) / (L^2 - u^2) ~ -k u with k = 2 EA (L + e0) / L^2
    e0 = EPS0 * L
    k = 2.0 * EA * (L + e0) / L ** 2
    f_pin = 2.0 * EA * e0 / L
    rho = SHEAVE.friction_radius_m / SHEAVE.radius_m
    f_kin = FRICTION.mu_kin * f_pin * rho          # M_f / R [N]
    f_stat = FRICTION.mu_stat * f_pin * rho
    return k, f_kin, f_stat


def _turning_points(u):
    d = np.diff(u)
    idx = np.flatnonzero((d[:-1] > 0) & (d[1:] <= 0) | (d[:-1] < 0) & (d[1:] >= 0)) + 1
    return u[idx]


def test_coulomb_decay_per_cycle_and_stop_band():
    k, f_kin, f_stat = _analytic()
    R = SHEAVE.radius_m
    loss_cycle_rad = 4.0 * f_kin / k / R             # = 4 M_f / (k R^2)
    # start so that the analytic motion ends half-way inside the stick band
    a0 = 12 * 2.0 * f_kin / k + 0.5 * f_stat / k
    model = _model(EPS0, 1e-5)
    model.set_state(sheave_displacement_m=[a0], stuck=[True])
    t = np.arange(0.0, 0.6 + 1e-12, 1e-4)
    run = model.run(t, np.zeros((t.size, 0)), record_sheaves=True)
    u = run.sheave_displacement_m[:, 0]
    tp = np.abs(_turning_points(u))
    moving = tp > f_stat / k                          # turning points before the stop
    loss_half = -np.diff(tp[: np.count_nonzero(moving) + 1])
    assert loss_half.size >= 10
    # amplitude loss per cycle (two half cycles) in rotation
    per_cycle_rad = 2.0 * loss_half.mean() / R
    assert per_cycle_rad == pytest.approx(loss_cycle_rad, rel=0.02)
    np.testing.assert_allclose(loss_half, 2.0 * f_kin / k, rtol=0.02)
    # analytic rest position: first turning point inside the band
    n = int(np.ceil((a0 - f_stat / k) / (2.0 * f_kin / k)))
    a_stop = (a0 - n * 2.0 * f_kin / k) * (-1.0) ** n
    assert abs(a_stop) <= f_stat / k
    assert model.stuck()[0]
    assert u[-1] == pytest.approx(a_stop, abs=0.02 * 2.0 * f_kin / k)
    assert np.all(u[t > t[-1] - 0.2] == u[-1])        # at rest: not a single bit of drift


def test_start_inside_stick_band_never_moves():
    k, _, f_stat = _analytic()
    model = _model(EPS0, 1e-4)
    model.set_state(sheave_displacement_m=[0.9 * f_stat / k], stuck=[True])
    u0 = model.sheave_displacement_m()[0]
    t = np.linspace(0.0, 1.0, 11)
    model.run(t, np.zeros((t.size, 0)))
    assert model.sheave_displacement_m()[0] == u0


def test_no_creep_under_sub_static_moment_for_600_s():
    """Unequal pretension: driving force 0.8 x static limit; stuck for 600 s, no drift."""
    rho = SHEAVE.friction_radius_m / SHEAVE.radius_m
    t_a = EA * EPS0
    # (T_a - T_b) = 0.8 mu_s (T_a + T_b) rho
    x = 0.8 * FRICTION.mu_stat * rho
    t_b = t_a * (1.0 - x) / (1.0 + x)
    model = _model([EPS0, t_b / EA], 0.002)
    model.set_state(stuck=[True])
    tens = model.segment_tensions_N()
    drive = abs(tens[1] - tens[0])
    limit = FRICTION.mu_stat * tens.sum() * rho
    assert drive == pytest.approx(0.8 * limit, rel=1e-3)
    phi0 = model.sheave_rotation_rad()[0]
    t = np.linspace(0.0, 600.0, 61)
    model.run(t, np.zeros((t.size, 0)))
    assert abs(model.sheave_rotation_rad()[0] - phi0) < 1e-6
    assert model.stuck()[0]
    # the same wire with a 1.2 x static driving force does slip
    x = 1.2 * FRICTION.mu_stat * rho
    model = _model([EPS0, EA * EPS0 * (1.0 - x) / (1.0 + x) / EA], 0.002)
    model.set_state(stuck=[True])
    model.run(np.array([0.0, 0.1]), np.zeros((2, 0)))
    assert abs(model.sheave_rotation_rad()[0]) > 1e-5
