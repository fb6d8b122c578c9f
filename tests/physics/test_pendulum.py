"""3D spring pendulum with imposed suspension motion (thesis App. I): the nonlinear reference.

Analytic periods, energy conservation, the spherical equations I.12-I.14 against the Cartesian
form of the same Lagrangian, and agreement with the linear multibody model at small amplitude.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from hoist_estimator.physics.connectors import Connector
from hoist_estimator.physics.multibody import MultibodyModel, NewmarkIntegrator
from hoist_estimator.physics.pendulum import (
    HarmonicSuspension,
    SpringPendulum,
    cartesian_rhs,
    pendulum_energy,
    simulate_pendulum,
    smooth_ramp,
    spherical_rhs,
    vessel_tip_suspension,
)
from hoist_estimator.physics.rigid_body import RigidBody

G = 9.81
# single lift: load + rigging + block on the hoist wire (chosen defaults of physics/lift.py)
MASS = 3.311e6
STIFFNESS = 2.415e8
LENGTH = 60.0
TIP = np.array([-145.0, 30.0, 142.58])


def _pendulum(**kw):
    return SpringPendulum.from_static_length(MASS, STIFFNESS, LENGTH, G, **kw)


def _period_from_crossings(t, x):
    s = np.sign(x - x.mean())
    idx = np.where((s[:-1] < 0) & (s[1:] >= 0))[0]
    # linear interpolation of the upward zero crossings
    tc = t[idx] - (x[idx] - x.mean()) * (t[idx + 1] - t[idx]) / (x[idx + 1] - x[idx])
    return np.diff(tc).mean()


def test_small_amplitude_pendulum_period():
    p = _pendulum()
    theta0 = 0.005
    x0 = LENGTH * np.array([math.sin(theta0), 0.0, -math.cos(theta0)])
    t = np.arange(0.0, 6 * p.pendulum_period_s, 0.02)
    res = simulate_pendulum(p, t, x0, np.zeros(3))
    period = _period_from_crossings(t, res.rel_position_m[:, 0])
    assert period == pytest.approx(2 * math.pi * math.sqrt(LENGTH / G), rel=5e-3)
    assert p.pendulum_period_s == pytest.approx(2 * math.pi * math.sqrt(LENGTH / G))


def test_spring_period():
    p = _pendulum()
    t = np.arange(0.0, 20 * p.spring_period_s, 0.002)
    res = simulate_pendulum(p, t, [0.0, 0.0, -LENGTH - 0.01], np.zeros(3))
    period = _period_from_crossings(t, res.rel_position_m[:, 2])
    assert period == pytest.approx(2 * math.pi * math.sqrt(MASS / STIFFNESS), rel=5e-3)
    # the spring force oscillates about the weight
    assert res.tension_N.mean() == pytest.approx(MASS * G, rel=1e-3)


def test_energy_conserved_without_damping():
    p = _pendulum()
    # a 3D (elliptic) swing of 0.05 rad with a little bounce
    x0 = np.array([LENGTH * 0.05, 0.0, -LENGTH * math.cos(0.05) - 0.005])
    v0 = np.array([0.0, 0.03 * math.sqrt(G * LENGTH), 0.0])
    t = np.linspace(0.0, 1000.0, 2001)
    res = simulate_pendulum(p, t, x0, v0)
    e = pendulum_energy(p, res.rel_position_m, res.rel_velocity_m_per_s)
    assert e[0] > 0
    assert np.abs(e - e[0]).max() / e[0] < 1e-3
    # it is a real 3D motion: the swing plane turns (phi changes)
    phi = np.unwrap(np.arctan2(res.rel_position_m[:, 1], res.rel_position_m[:, 0]))
    assert np.ptp(phi) > math.pi


def test_energy_decays_with_damping():
    p = _pendulum(radial_damping_Ns_per_m=1e6, lateral_damping_Ns_per_m=2e4)
    x0 = np.array([LENGTH * 0.05, 0.0, -LENGTH - 0.01])
    t = np.linspace(0.0, 200.0, 401)
    res = simulate_pendulum(p, t, x0, np.zeros(3))
    e = pendulum_energy(p, res.rel_position_m, res.rel_velocity_m_per_s)
    assert e[-1] < 0.5 * e[0]
    assert (np.diff(e) <= 1e-6 * e[0]).all()  # dissipation only


def test_spherical_equations_match_cartesian_form():
    """Eq. I.12-I.14 (I.14's x'' term as derived) against the Cartesian Lagrangian form."""
    p = _pendulum(radial_damping_Ns_per_m=3e5, lateral_damping_Ns_per_m=1e4)
    susp = HarmonicSuspension([[0.3, -0.2, 0.5]], [0.8], [0.4])
    rng = np.random.default_rng(7)
    for _ in range(5):
        r, th, ph = LENGTH + rng.normal() * 0.1, 0.2 + 0.5 * rng.random(), rng.random() * 6
        rd, thd, phd = rng.normal(size=3) * [0.1, 0.05, 0.05]
        t = rng.random() * 10
        dsph = spherical_rhs(t, np.array([r, th, ph, rd, thd, phd]), p, susp)
        # Cartesian state of the same motion
        s, c, sp, cp = math.sin(th), math.cos(th), math.sin(ph), math.cos(ph)
        er = np.array([s * cp, s * sp, -c])
        et = np.array([c * cp, c * sp, s])
        ep = np.array([-sp, cp, 0.0])
        pos = r * er
        vel = rd * er + r * thd * et + r * s * phd * ep
        acc = cartesian_rhs(t, np.concatenate([pos, vel]), p, susp)[3:]
        # acceleration from the spherical second derivatives
        rdd, thdd, phdd = dsph[3:]
        acc_sph = ((rdd - r * thd**2 - r * s**2 * phd**2) * er
                   + (r * thdd + 2 * rd * thd - r * s * c * phd**2) * et
                   + (r * s * phdd + 2 * rd * s * phd + 2 * r * c * thd * phd) * ep)
        np.testing.assert_allclose(acc_sph, acc, atol=1e-9 * np.abs(acc).max() + 1e-12)
        # eq. I.14 as printed (-x'' cos(phi) instead of +x'' sin(phi)) does not satisfy it
        ax, ay, _ = susp.acceleration(t)
        printed = phdd + (-ax * cp - ay * cp) / (r * s) - (ax * sp - ay * cp) / (r * s)
        assert abs(printed - phdd) > 1e-6 * abs(ax) / r


def test_smooth_ramp_derivatives():
    t = np.linspace(-1.0, 12.0, 13001)
    w, wd, wdd = smooth_ramp(t, 10.0)
    assert w[0] == 0.0 and w[-1] == 1.0
    np.testing.assert_allclose(np.gradient(w, t), wd, atol=2e-6)
    np.testing.assert_allclose(np.gradient(wd, t), wdd, atol=2e-5)


def _linear_single_lift():
    mb = MultibodyModel(G)
    mb.add_body(RigidBody("vessel", 1.4e8, [1e11] * 3, np.zeros(3)), dofs=("z", "rx", "ry"),
                prescribed=("z", "rx", "ry"))
    mb.add_body(RigidBody("mass", MASS, [1.0] * 3, TIP - [0, 0, LENGTH]), dofs=("x", "y", "z"))
    mb.add_connector(Connector("hoist", "vessel", TIP, "mass", TIP - [0, 0, LENGTH], STIFFNESS))
    return mb.linearise()


def test_linear_multibody_agrees_with_pendulum_at_small_amplitude():
    """Same mass, length, stiffness and imposed vessel motion: the linear model (Newmark, eq.
    5.5) and the nonlinear pendulum (DOP853) agree; the difference is the geometric
    nonlinearity, so it halves with the amplitude. Stated tolerance: 2 % of the response
    amplitude (displacements and dynamic wire force) at 0.05 m heave / 0.02 deg roll /
    0.01 deg pitch; measured ~1 %."""
    p = _pendulum()
    lin = _linear_single_lift()
    assert lin.static_tension_N[0] == pytest.approx(MASS * G, rel=1e-12)
    w = 2 * math.pi / np.array([9.0, 11.0, 8.0])
    ph = np.array([0.3, 1.0, 2.0])
    heave, roll, pitch = np.diag([0.05, 0.02 * math.pi / 180, 0.01 * math.pi / 180])
    dt = 0.002
    t = np.arange(0.0, 300.0 + dt / 2, dt)
    integ = NewmarkIntegrator(lin, dt)
    rel = []
    for scale in (1.0, 0.5):
        args = (scale * heave, scale * roll, scale * pitch, w, ph)
        susp = vessel_tip_suspension(TIP, np.zeros(3), *args, ramp_s=30.0)
        vessel = HarmonicSuspension(scale * np.column_stack([heave, roll, pitch]).T, w, ph, 30.0)
        res = simulate_pendulum(p, t[::5], suspension=susp)
        pr = np.hstack([vessel.position(t), vessel.velocity(t), vessel.acceleration(t)])
        integ.reset(None, None, pr[0])
        _, _, xh = integ.run(pr, record_state=True)
        x_nl = res.position_m + [0.0, 0.0, LENGTH]  # displacement from the static position
        x_lin = xh[::5]
        t_lin = lin.connector_tensions(lin.assemble_q(pr[::5, :3], x_lin))[:, 0]
        d_pos = np.abs(x_nl - x_lin).max(axis=0) / np.abs(x_lin).max(axis=0)
        d_ten = np.abs(res.tension_N - t_lin).max() / np.abs(t_lin - MASS * G).max()
        rel.append(np.concatenate([d_pos, [d_ten]]))
    assert (rel[0] < 0.02).all(), rel[0]
    np.testing.assert_allclose(rel[0] / rel[1], 2.0, rtol=0.15)
