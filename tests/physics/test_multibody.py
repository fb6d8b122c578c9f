"""Multibody core: T_motion (eq. 5.7), connectors (eq. 5.9-5.12), assembly, Newmark kernel.

Physics against physics: exact rotations, the Hessian of the exact potential energy, analytic
double-pendulum and base-excitation results, the exact modal solution, energy conservation.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from hoist_estimator.physics.connectors import (
    Connector,
    elongation_row,
    linear_force_on_b,
    nonlinear_elongation,
    nonlinear_force_on_b,
)
from hoist_estimator.physics.lift import build_lift, dual_lift_geometry, single_lift_geometry
from hoist_estimator.physics.multibody import (
    MultibodyModel,
    NewmarkIntegrator,
    _newmark_step,
    frequency_response,
    modes_report,
    newmark_operator,
)
from hoist_estimator.physics.rigid_body import (
    RigidBody,
    exact_point_position,
    motion_transformation,
    point_motion,
    rotation_matrix,
)

G = 9.81


# --- eq. 5.7-5.8 -----------------------------------------------------------------------------


def test_motion_transformation_entries_as_printed():
    a = np.array([1.0, -2.0, 3.0])
    b = np.array([4.0, 5.0, -6.0])
    t = motion_transformation(a, b)
    dx, dy, dz = b - a
    expected = np.array([
        [1, 0, 0, 0, dz, -dy],
        [0, 1, 0, -dz, 0, dx],
        [0, 0, 1, dy, -dx, 0],
        [0, 0, 0, 1, 0, 0],
        [0, 0, 0, 0, 1, 0],
        [0, 0, 0, 0, 0, 1],
    ], dtype=float)
    np.testing.assert_array_equal(t, expected)


def test_motion_transformation_is_exact_rotation_to_second_order():
    rng = np.random.default_rng(1)
    a = rng.normal(size=3) * 10
    b = a + np.array([30.0, -20.0, 60.0])
    axis = rng.normal(size=3)
    axis /= np.linalg.norm(axis)
    errors = []
    for angle in (1e-2, 5e-3, 2.5e-3):
        x = np.concatenate([[0.1, -0.2, 0.3], angle * axis])
        linear = b + point_motion(x, a, b)[:3]
        exact = exact_point_position(x, a, b)
        # independent exact rotation
        exact2 = a + x[:3] + Rotation.from_rotvec(x[3:]).apply(b - a)
        np.testing.assert_allclose(exact, exact2, atol=1e-12)
        err = np.linalg.norm(linear - exact)
        # the neglected term is 1/2 theta x (theta x r): |.| <= theta^2 |r| / 2
        assert err <= 0.5 * angle**2 * np.linalg.norm(b - a) * (1 + 1e-6)
        errors.append(err)
    # second order: halving the angle quarters the error
    assert errors[0] / errors[1] == pytest.approx(4.0, rel=0.02)
    assert errors[1] / errors[2] == pytest.approx(4.0, rel=0.02)


def test_rotation_matrix_matches_scipy():
    rng = np.random.default_rng(2)
    for v in [rng.normal(size=3), 1e-10 * rng.normal(size=3), np.zeros(3)]:
        np.testing.assert_allclose(rotation_matrix(v), Rotation.from_rotvec(v).as_matrix(),
                                   atol=1e-14)


# --- connectors: linearised vs eq. 5.9-5.12 ------------------------------------------------


def _random_connector(rng):
    cog_a = rng.normal(size=3) * 5
    cog_b = cog_a + np.array([3.0, -4.0, -40.0])
    pa = cog_a + rng.normal(size=3) * 3
    pb = cog_b + rng.normal(size=3) * 3
    c = Connector("c", "a", pa, "b", pb, 2.0e8, tension_only=True)
    return c, cog_a, cog_b


def test_connector_force_linearisation_is_first_order_exact():
    rng = np.random.default_rng(3)
    c, ca, cb = _random_connector(rng)
    t0 = 3.0e7
    direction = rng.normal(size=12)
    direction[3:6] *= 0.02
    direction[9:12] *= 0.02
    direction[6:9] += 2.0 * c.direction  # a clear stretch besides the random motion
    errs = []
    for eps in (4e-3, 2e-3, 1e-3):
        x = eps * direction
        f_lin = linear_force_on_b(c, ca, cb, x[:6], x[6:], t0)
        f_nl = nonlinear_force_on_b(c, ca, cb, x[:6], x[6:], t0)
        df = f_nl + t0 * c.direction  # dynamic part of the exact force
        err = np.linalg.norm(f_nl - f_lin)
        assert err < 1e-2 * np.linalg.norm(df)
        errs.append(err)
    assert errs[0] / errs[1] == pytest.approx(4.0, rel=0.05)
    assert errs[1] / errs[2] == pytest.approx(4.0, rel=0.05)


def test_connector_elongation_row_matches_geometric_elongation():
    rng = np.random.default_rng(4)
    c, ca, cb = _random_connector(rng)
    row = elongation_row(c, ca, cb)
    d = rng.normal(size=12)
    d[3:6] *= 0.02
    d[9:12] *= 0.02
    d[6:9] += 2.0 * c.direction
    errs = []
    for eps in (2e-3, 1e-3):
        x = eps * d
        dl_nl, rate = nonlinear_elongation(c, ca, cb, x[:6], x[6:], d[:6], d[6:])
        errs.append(abs(dl_nl - row @ x))
        assert rate == pytest.approx(row @ d, rel=1e-2)
        # thesis variant (points moved with T_motion) agrees to the same order
        dl_t, _ = nonlinear_elongation(c, ca, cb, x[:6], x[6:], exact_rotation=False)
        assert dl_t == pytest.approx(dl_nl, abs=10 * errs[-1] + 1e-12)
    assert errs[0] / errs[1] == pytest.approx(4.0, rel=0.05)


# --- assembly: K is the Hessian of the exact potential energy --------------------------------


def _exact_potential(lin, q_free, k_rot_by_body):
    """V(q_f) with exact rotations and exact connector lengths; vessel fixed at 0."""
    q = np.zeros(len(lin.q_names))
    q[lin.free] = q_free
    hinges = dict(lin.hinges)
    poses = {}
    for bi, body in enumerate(lin.bodies):
        rows = lin.joint_matrix[6 * bi : 6 * bi + 6]
        if body.name in hinges:
            h = hinges[body.name]
            alpha = q[lin.q_names.index(f"{body.name}.{h.dof}")]
            rot = Rotation.from_rotvec(alpha * h.axis).as_matrix()
            cog = h.point_m + rot @ (body.cog_m - h.point_m)
        else:
            # own coordinates: translation and rotation vector linear in q (the model's
            # parameterisation); at the equilibrium any first-order-equal one gives the same K
            x = rows @ q
            rot = Rotation.from_rotvec(x[3:]).as_matrix()
            cog = body.cog_m + x[:3]
        poses[body.name] = (cog, rot, body)
    v = 0.0
    for cog, _, body in poses.values():
        v += body.mass_kg * G * cog[2]
    for i, c in enumerate(lin.connectors):
        ca, ra, ba = poses[c.body_a]
        cb, rb, bb = poses[c.body_b]
        pa = ca + ra @ (c.point_a_m - ba.cog_m)
        pb = cb + rb @ (c.point_b_m - bb.cog_m)
        dl = np.linalg.norm(pb - pa) - c.length0_m
        v += lin.static_tension_N[i] * dl + 0.5 * c.stiffness_N_per_m * dl**2
    for name, k in k_rot_by_body.items():
        alpha = q[lin.q_names.index(f"{name}.alpha")]
        v += 0.5 * k * alpha**2  # + M0 alpha: linear, no Hessian
    return v


@pytest.mark.parametrize("single", [True, False])
def test_stiffness_matrix_is_hessian_of_exact_potential(single):
    geom = (single_lift_geometry if single else dual_lift_geometry)(
        block_rotation=True, boom_flexibility=True)
    model = build_lift(geom)
    lin = model.linear
    k_rot = {f"boom_{c.name}": c.boom_rotation_stiffness_N_m_per_rad for c in geom.cranes}
    _, _, kff = lin.matrices_ff()
    n = lin.n_free
    steps = np.array([1e-3 if lin.free_names[i].split(".")[1] in ("x", "y", "z") else 1e-5
                      for i in range(n)])
    hess = np.zeros((n, n))
    for i in range(n):
        for j in range(i, n):
            ei = np.zeros(n)
            ej = np.zeros(n)
            ei[i] = steps[i]
            ej[j] = steps[j]
            f = lambda d: _exact_potential(lin, d, k_rot)  # noqa: E731
            hess[i, j] = (f(ei + ej) - f(ei - ej) - f(-ei + ej) + f(-ei - ej)) / (
                4 * steps[i] * steps[j])
            hess[j, i] = hess[i, j]
    # compare in a scale-free way: D^-1/2 (K - H) D^-1/2 with D = diag(K)
    # (a floor for the load yaw of the single lift, a mechanism with K = 0)
    d = np.sqrt(np.maximum(np.abs(np.diag(kff)), 1e-6 * np.abs(np.diag(kff)).max()))
    rel = np.abs(kff - hess) / np.outer(d, d)
    assert rel.max() < 1e-5, (rel.max(), np.unravel_index(rel.argmax(), rel.shape))
    # the geometric terms matter: without them K would differ from H at the 1e-2 level
    assert np.abs(np.diag(kff)[lin.free_names.index("load.x")]) > 0


# --- analytic cases --------------------------------------------------------------------------


def _vessel(mb):
    mb.add_body(RigidBody("vessel", 1e8, [1e10] * 3, np.zeros(3)), dofs=("z", "rx", "ry"),
                prescribed=("z", "rx", "ry"))


def test_double_pendulum_periods_analytic():
    m1, m2, l1, l2 = 2.0e5, 3.0e6, 60.0, 35.0
    top = np.array([-100.0, 20.0, 150.0])
    mb = MultibodyModel(G)
    _vessel(mb)
    mb.add_body(RigidBody("m1", m1, [1.0] * 3, top - [0, 0, l1]), dofs=("x", "y", "z"))
    mb.add_body(RigidBody("m2", m2, [1.0] * 3, top - [0, 0, l1 + l2]), dofs=("x", "y", "z"))
    k1, k2 = 2.4e8, 4.0e8
    mb.add_connector(Connector("w1", "vessel", top, "m1", top - [0, 0, l1], k1))
    mb.add_connector(Connector("w2", "m1", top - [0, 0, l1], "m2", top - [0, 0, l1 + l2], k2))
    lin = mb.linearise()
    np.testing.assert_allclose(lin.static_tension_N, [(m1 + m2) * G, m2 * G], rtol=1e-10)
    periods, _, _ = lin.modes()
    # lateral: classic double pendulum (each twice: x and y)
    mu = m1 + m2
    s = l1 + l2
    disc = math.sqrt(s**2 - 4 * m1 * l1 * l2 / mu)
    w2 = [G * mu / (2 * m1 * l1 * l2) * (s - disc), G * mu / (2 * m1 * l1 * l2) * (s + disc)]
    lateral = sorted([2 * math.pi / math.sqrt(w) for w in w2] * 2, reverse=True)
    # axial: two masses on two springs in series
    kk = np.array([[k1 + k2, -k2], [-k2, k2]])
    mm = np.diag([m1, m2])
    wa = np.sqrt(np.linalg.eigvals(np.linalg.solve(mm, kk)).real)
    axial = sorted(2 * math.pi / wa, reverse=True)
    expected = sorted(lateral + axial, reverse=True)
    np.testing.assert_allclose(periods, expected, rtol=1e-9)


@pytest.mark.parametrize("dof", [0, 1, 2])
def test_base_excitation_transmissibility(dof):
    """A mass on a damped spring under the tip of a heaving/rolling/pitching vessel."""
    m, k, c = 3.0e6, 2.4e8, 2.0e6
    tip = np.array([-145.0, 20.0, 142.0])
    mb = MultibodyModel(G)
    _vessel(mb)
    mb.add_body(RigidBody("mass", m, [1.0] * 3, tip - [0, 0, 60.0]), dofs=("z",))
    mb.add_connector(Connector("w", "vessel", tip, "mass", tip - [0, 0, 60.0], k, c))
    lin = mb.linearise()
    lever = [1.0, tip[1], -tip[0]][dof]  # tip heave per unit heave / roll / pitch (eq. 5.7)
    amp = np.zeros(3)
    amp[dof] = 1.0
    w = np.linspace(2.0, 15.0, 27)
    h = frequency_response(lin, w, prescribed_amplitude=amp,
                           output_rows=np.eye(len(lin.q_names))[lin.free])
    analytic = lever * (k + 1j * w * c) / (k - m * w**2 + 1j * w * c)
    np.testing.assert_allclose(h[:, 0], analytic, rtol=1e-10)
    # time domain at resonance: steady-state amplitude of the Newmark solution
    wn = math.sqrt(k / m)
    dt = 2 * math.pi / wn / 200
    t = np.arange(0, 120.0, dt)
    a0 = 0.1 if dof == 0 else 0.1 / lever
    pr = np.zeros((t.size, 9))
    pr[:, dof] = a0 * np.sin(wn * t)
    pr[:, 3 + dof] = a0 * wn * np.cos(wn * t)
    pr[:, 6 + dof] = -a0 * wn**2 * np.sin(wn * t)
    integ = NewmarkIntegrator(lin, dt)
    integ.reset(None, None, pr[0])
    _, _, xh = integ.run(pr, record_state=True)
    tail = t > 100.0
    fit = np.linalg.lstsq(np.column_stack([np.sin(wn * t[tail]), np.cos(wn * t[tail])]),
                          xh[tail, 0], rcond=None)[0]
    expected = abs(lever * a0 * (k + 1j * wn * c) / (1j * wn * c))
    assert math.hypot(*fit) == pytest.approx(expected, rel=5e-3)


def test_geometry_not_in_equilibrium_is_rejected():
    top = np.array([0.0, 0.0, 100.0])
    mb = MultibodyModel(G)
    _vessel(mb)
    # load CoG 5 m off the vertical under its single suspension point: gravity works on the swing
    mb.add_body(RigidBody("load", 1e6, [1e8] * 3, [5.0, 0.0, 40.0]),
                dofs=("x", "y", "z", "rx", "ry", "rz"))
    mb.add_connector(Connector("w", "vessel", top, "load", [0.0, 0.0, 50.0], 1e8))
    with pytest.raises(ValueError, match="not a static equilibrium"):
        mb.linearise()


# --- Newmark kernel ---------------------------------------------------------------------------


def _reference_newmark(lin, dt, x0, v0, pr, f, beta=0.25, gamma=0.5):
    """Textbook Newmark (np.linalg.solve every step) on eq. 5.5."""
    m, b, k = lin.matrices_ff()
    n_p = lin.n_prescribed

    def rhs(i):
        return f[i] + lin.prescribed_force(pr[i, :n_p], pr[i, n_p:2 * n_p], pr[i, 2 * n_p:])

    x, v = x0.copy(), v0.copy()
    a = np.linalg.solve(m, rhs(0) - b @ v - k @ x)
    out = [x.copy()]
    for i in range(1, pr.shape[0]):
        xp = x + dt * v + dt**2 * (0.5 - beta) * a
        vp = v + dt * (1 - gamma) * a
        a = np.linalg.solve(m + gamma * dt * b + beta * dt**2 * k, rhs(i) - b @ vp - k @ xp)
        x = xp + beta * dt**2 * a
        v = vp + gamma * dt * a
        out.append(x.copy())
    return np.array(out)


def test_newmark_kernel_matches_reference():
    model = build_lift(dual_lift_geometry(block_rotation=True, boom_flexibility=True))
    lin = model.linear
    rng = np.random.default_rng(5)
    dt = 0.01
    nt = 400
    t = np.arange(nt) * dt
    pr = np.zeros((nt, 9))
    for j, (amp, w) in enumerate([(0.5, 0.7), (0.01, 0.5), (0.005, 0.9)]):
        pr[:, j] = amp * np.sin(w * t)
        pr[:, 3 + j] = amp * w * np.cos(w * t)
        pr[:, 6 + j] = -amp * w**2 * np.sin(w * t)
    f = rng.normal(size=(nt, lin.n_free)) * 1e5
    x0 = rng.normal(size=lin.n_free) * 1e-3
    v0 = rng.normal(size=lin.n_free) * 1e-3
    ref = _reference_newmark(lin, dt, x0, v0, pr, f)
    integ = NewmarkIntegrator(lin, dt)
    integ.reset(x0, v0, pr[0], f[0])
    _, _, xh = integ.run(pr, f, record_state=True)
    np.testing.assert_allclose(xh, ref, rtol=0, atol=1e-10 * np.abs(ref).max())
    # single-step kernel = batch kernel
    integ.reset(x0, v0, pr[0], f[0])
    for i in range(1, nt):
        integ.step(pr[i], f[i])
    np.testing.assert_allclose(integ.state[0], ref[-1], rtol=0, atol=1e-10 * np.abs(ref).max())
    # NaN in the input shows up in the state at that step (no fastmath)
    op = newmark_operator(lin, dt)
    state = np.zeros((3, lin.n_free))
    bad = pr[1].copy()
    bad[0] = np.nan
    _newmark_step(op.propagator, op.coeffs, state, bad, np.zeros(lin.n_free),
                  np.zeros(lin.n_free))
    assert np.isnan(state).any()


def _free_vibration_setup():
    model = build_lift(dual_lift_geometry(block_rotation=True, boom_flexibility=True).undamped())
    lin = model.linear
    m, b, k = lin.matrices_ff()
    assert np.abs(b).max() == 0.0
    periods, omega, phi = lin.modes()
    rng = np.random.default_rng(6)
    # excite all modes with comparable energy
    eta0 = rng.normal(size=lin.n_free) / np.maximum(omega, 1e-9)
    x0 = phi @ eta0
    return lin, m, k, periods, omega, phi, x0


def test_newmark_conserves_energy_undamped():
    lin, m, k, periods, omega, phi, x0 = _free_vibration_setup()
    dt = 0.01
    nt = int(20 * periods[0] / dt)  # 20 periods of the slowest mode, ~1600 of the fastest
    integ = NewmarkIntegrator(lin, dt)
    integ.reset(x0)
    pr = np.zeros((nt, 9))
    _, _, xh = integ.run(pr, record_state=True)
    e0 = 0.5 * x0 @ k @ x0
    # velocity from the kernel state at the end; energy at the end and along the way
    v_end = integ.state[1]
    e_end = 0.5 * v_end @ m @ v_end + 0.5 * xh[-1] @ k @ xh[-1]
    assert abs(e_end - e0) / e0 < 1e-3
    assert abs(e_end - e0) / e0 < 1e-9  # in fact exact for the trapezoidal rule


def test_newmark_second_order_convergence():
    lin, m, k, periods, omega, phi, x0 = _free_vibration_setup()
    # exact modal solution of the undamped free vibration from rest
    t_end = 3.0
    eta0 = phi.T @ m @ x0
    exact = phi @ (eta0 * np.cos(omega * t_end))
    errs = []
    for dt in (0.002, 0.001, 0.0005):
        integ = NewmarkIntegrator(lin, dt)
        integ.reset(x0)
        nt = int(round(t_end / dt)) + 1
        integ.run(np.zeros((nt, 9)))
        errs.append(np.linalg.norm(integ.state[0] - exact))
    assert errs[0] / errs[1] == pytest.approx(4.0, rel=0.1)
    assert errs[1] / errs[2] == pytest.approx(4.0, rel=0.1)


# --- modes report ----------------------------------------------------------------------------


def test_modes_report_descriptions():
    rep = modes_report(build_lift(single_lift_geometry()))
    periods = [r["period_s"] for r in rep]
    assert periods == sorted(periods, reverse=True)
    heave = max(rep, key=lambda r: next((d["fraction"] for d in r["dominant_dofs"]
                                         if d["dof"] == "load.z"), 0.0))
    assert heave["description"] == "heave of load on hoist wires"
    sway = max(rep, key=lambda r: next((d["fraction"] for d in r["dominant_dofs"]
                                        if d["dof"] == "load.y"), 0.0))
    assert sway["description"].startswith("sway") and sway["description"].endswith("(pendulum)")
    # a single hook gives the load no yaw restoring
    assert any(r["period_s"] == math.inf and "mechanism" in r["description"] for r in rep)
    rep_b = modes_report(build_lift(single_lift_geometry(boom_flexibility=True)))
    assert any("rotation of boom_ps" in r["description"] for r in rep_b)
    for r in rep + rep_b:
        assert set(r) == {"period_s", "description", "dominant_dofs", "damping_ratio"}
