"""The numba step kernel against a slow, dense numpy reference of the same equations.

The reference assembles the step system of :mod:`hoist_estimator.physics.sheave_chain` densely
from the segment incidence vectors (``de_j/dt = b_j . [v; w_1 .. w_nc]``, one block coordinate
per circuit, forces ``F = -B^T T``, ``K = sum k_j b_j b_j^T``, ``C = sum c_j b_j b_j^T``); the
free block is the one coordinate ``w_c = w`` for all circuits (``T^T A T``), a prescribed block
fixes each circuit's coordinate.  It solves with ``numpy.linalg.solve`` and runs the same
stick/slip active set; the kernel uses per-circuit Thomas sweeps, a Schur complement for the
block and fused loops.  They must agree to round-off.
"""
from __future__ import annotations

import numpy as np
import pytest

from hoist_estimator.physics.friction import FrictionParameters
from hoist_estimator.physics.reeving import ReevingGeometry, build_chain, build_reeving
from hoist_estimator.physics.sheave_chain import (ReevingModel, SheaveProperties,
                                                  SolverSettings)
from hoist_estimator.physics.wire import WireProperties, ea_of_strain, tangent_ea


class DenseReference:
    """Pure-numpy re-implementation of one ReevingModel step (dense matrices, no numba)."""

    def __init__(self, model: ReevingModel) -> None:
        t = model.topology
        self.t = t
        self.n = t.n_sheaves
        self.geo = model._geo.copy()
        self.wire = model._wire.copy()
        self.a = model._afall.copy()
        self.m_sh = np.full(self.n, model.sheave.inertia_kg_m2 / model.sheave.radius_m ** 2)
        self.rho = model.sheave.friction_radius_m / model.sheave.radius_m
        self.cwrap = np.cos(t.sheave_wrap_rad)
        self.mz = model.suspended_mass_kg
        self.nc = t.n_circuits
        self.g = model.gravity_m_per_s2
        self.beta = model.damping_beta_s
        self.theta = model.solver.theta
        self.fric = model.sheave_friction
        self.nonlin = model.nonlinear_wire_stiffness
        self.ea = model.wire.ea_N
        self.poly = model.wire.ea_poly_N
        self.fp = model.friction
        self.max_it = model.solver.max_active_set_iterations
        self.tol = model.solver.stick_tolerance
        # node indices of each segment: sheave index, or -1 (left boundary) / -2 (right)
        self.left = np.zeros(t.n_segments, dtype=int)
        self.right = np.zeros(t.n_segments, dtype=int)
        self.circ = np.zeros(t.n_segments, dtype=int)
        for c in range(t.n_circuits):
            o, n = t.sheave_offset[c], t.sheave_offset[c + 1] - t.sheave_offset[c]
            for jl in range(n + 1):
                j = t.segment_offset[c] + jl
                self.left[j] = -1 if jl == 0 else o + jl - 1
                self.right[j] = -2 if jl == n else o + jl
                self.circ[j] = c
        # incidence: de_j/dt = B[j] . [v; w_1 .. w_nc] (block velocity seen by each circuit)
        self.B = np.zeros((t.n_segments, self.n + self.nc))
        for j in range(t.n_segments):
            if self.left[j] >= 0:
                self.B[j, self.left[j]] -= 1.0
            if self.right[j] >= 0:
                self.B[j, self.right[j]] += 1.0
            self.B[j, self.n + self.circ[j]] = -self.a[j]
        # free block: [v; w_1 .. w_nc] = T [v; w]
        self.T = np.zeros((self.n + self.nc, self.n + 1))
        self.T[:self.n, :self.n] = np.eye(self.n)
        self.T[self.n:, self.n] = 1.0
        # state (block height and velocity per circuit)
        self.u = model._u.copy()
        self.v = model._v.copy()
        self.z = model._zw[0].copy()
        self.w = model._zw[1].copy()
        self.stuck = model._stuck.astype(bool).copy()
        self.sgn = model._sgn.astype(int).copy()
        self.bvel = model._bvel.copy()
        self.hook = model.hook_force_N

    def _tel_kt(self, eps):
        if not self.nonlin:
            return self.ea * eps, np.full_like(eps, self.ea)
        tel = np.where(eps > 0, ea_of_strain(eps, self.poly) * eps, self.poly[0] * eps)
        kt = np.where(eps > 0, tangent_ea(eps, self.poly), self.poly[0])
        return tel, kt

    def _node(self, j, side, u, pl, pr):
        idx = self.left[j] if side == 0 else self.right[j]
        if idx == -1:
            return pl[self.circ[j]]
        if idx == -2:
            return pr[self.circ[j]]
        return u[idx]

    def _elong(self, u, z, pl, pr):
        ua = np.array([self._node(j, 0, u, pl, pr) for j in range(self.t.n_segments)])
        ub = np.array([self._node(j, 1, u, pl, pr) for j in range(self.t.n_segments)])
        return self.geo - self.wire - (ua - ub) - self.a * z[self.circ], self.wire + (ua - ub)

    def tensions(self, pl, pr):
        e, length = self._elong(self.u, self.z, pl, pr)
        tel, kt = self._tel_kt(e / length)
        va = np.array([self.bvel[0, self.circ[j]] if self.left[j] == -1 else self.v[self.left[j]]
                       for j in range(self.t.n_segments)])
        vb = np.array([self.bvel[1, self.circ[j]] if self.right[j] == -2
                       else self.v[self.right[j]] for j in range(self.t.n_segments)])
        trial = tel + self.beta * kt / length * (-(va - vb) - self.a * self.w[self.circ])
        return trial, np.maximum(trial, 0.0)

    def step(self, h, pl0, pl1, pr0, pr1, z_target=np.nan, f_hook=None, w_state=None):
        """One step; z_target: NaN (free block), or the block height per circuit (scalar or
        (n_c,)); w_state: block velocity per circuit after a prescribed step (None: the
        theta-method's own)."""
        th = self.theta
        nc = self.nc
        z_target = np.broadcast_to(np.asarray(z_target, dtype=float), (nc,))
        f_new = self.hook if f_hook is None else f_hook
        f_hook = self.hook + th * (f_new - self.hook)    # external force at the theta point
        self.hook = f_new
        n = self.n
        trial, tension = self.tensions(pl0, pr0)
        e, length = self._elong(self.u, self.z, pl0, pr0)
        tel, kt = self._tel_kt(e / length)
        active = trial >= 0.0
        k = np.where(active, kt / length, 0.0)
        c = self.beta * k
        # predictor state (sheaves, block) and theta-point boundary values
        up = self.u + th * h * (1 - th) * self.v
        vp = (1 - th) * self.v
        zp = self.z + th * h * (1 - th) * self.w
        wp = (1 - th) * self.w
        plt = pl0 + th * (pl1 - pl0)
        prt = pr0 + th * (pr1 - pr0)
        es, _ = self._elong(up, zp, plt, prt)
        xs = np.concatenate([vp, wp])
        bv = np.array([[(pl1[cc] - pl0[cc]) / h, (pr1[cc] - pr0[cc]) / h]
                       for cc in range(self.t.n_circuits)])
        edot_s = self.B @ xs
        for j in range(self.t.n_segments):     # boundary velocities at the theta point
            if self.left[j] == -1:
                edot_s[j] -= bv[self.circ[j], 0]
            if self.right[j] == -2:
                edot_s[j] += bv[self.circ[j], 1]
        ts = np.where(active, tel + k * (es - e) + c * edot_s, 0.0)
        z_free = bool(np.isnan(z_target[0]))
        K = (self.B.T * k) @ self.B
        C = (self.B.T * c) @ self.B
        f_star = -self.B.T @ ts
        if z_free:       # one block coordinate: reduce with T, block mass and weight on it
            K = self.T.T @ K @ self.T
            C = self.T.T @ C @ self.T
            f_star = self.T.T @ f_star
            f_star[n] += -self.mz * self.g + f_hook
            mass = np.concatenate([self.m_sh, [self.mz]])
            x0 = np.concatenate([self.v, [self.w[0]]])
        else:            # one prescribed coordinate per circuit (its mass is irrelevant)
            mass = np.concatenate([self.m_sh, np.ones(nc)])
            x0 = np.concatenate([self.v, self.w])
        A = np.diag(mass) + h * th * C + (h * th) ** 2 * K
        rhs = mass * x0 + h * f_star
        nb = A.shape[0] - n
        # friction limits from the tensions of the state
        tin = tension[[self.t.sheave_segments(i)[0] for i in range(n)]]
        tout = tension[[self.t.sheave_segments(i)[1] for i in range(n)]]
        fnr = np.sqrt(np.maximum(tin ** 2 + tout ** 2 - 2 * tin * tout * self.cwrap, 0)) * self.rho
        fs = self.fp.mu_stat * fnr
        mu = self.fp.mu_kin + (self.fp.mu_stat - self.fp.mu_kin) * np.exp(
            -self.fp.stribeck_lambda_s_per_m * np.abs(self.v))
        fkh = np.zeros(n)
        stuck = self.stuck.copy()
        sgn = self.sgn.copy()
        if self.fric:
            for i in range(n):
                if not stuck[i] and self.v[i] != 0.0:
                    sgn[i] = 1 if self.v[i] > 0 else -1
                    fkh[i] = h * sgn[i] * mu[i] * fnr[i]
                else:
                    stuck[i] = True
        else:
            stuck[:] = False
        w_fixed = ((z_target - self.z) / h - (1 - th) * self.w) / th
        x = None
        for it in range(1, self.max_it + 1):
            Am = A.copy()
            bm = rhs.copy()
            bm[:n] -= fkh
            for i in range(n):
                if stuck[i]:
                    Am[i, :] = 0.0
                    Am[i, i] = 1.0
                    bm[i] = 0.0
            if not z_free:
                for b in range(nb):
                    Am[n + b, :] = 0.0
                    Am[n + b, n + b] = 1.0
                    bm[n + b] = w_fixed[b]
            x = np.linalg.solve(Am, bm)
            if not self.fric:
                break
            changed = 0
            for i in range(n):
                if stuck[i]:
                    r = (A[i] @ x - A[i, i] * x[i] - rhs[i]) / h
                    if abs(r) > fs[i] * (1 + self.tol) + 1e-12:
                        stuck[i] = False
                        sgn[i] = -1 if r > 0 else 1
                        fkh[i] = h * sgn[i] * self.fp.mu_kin * fnr[i]
                        changed += 1
                elif sgn[i] * x[i] < 0:
                    stuck[i] = True
                    changed += 1
                if it > 20 and changed:
                    break
            if changed == 0:
                break
        v1 = np.where(stuck, 0.0, x[:n])
        w1 = np.broadcast_to(x[n:], (nc,))
        self.u = self.u + h * (th * v1 + (1 - th) * self.v)
        self.v = v1
        self.z = self.z + h * (th * w1 + (1 - th) * self.w) if z_free else z_target.copy()
        self.w = w1.copy() if (z_free or w_state is None) else np.array(w_state, dtype=float)
        self.stuck = stuck
        self.sgn = sgn
        self.bvel = bv.T.copy()


def _boundaries(topo, payout):
    pl = np.array([payout[w] if w >= 0 else 0.0 for w in topo.left_winch])
    pr = np.array([-payout[w] if w >= 0 else 0.0 for w in topo.right_winch])
    return pl, pr


def _compare(model: ReevingModel, ref: DenseReference, topo, payouts, h, z_targets=None,
             hooks=None, sub=1):
    """Step the model over intervals of ``sub`` steps h (payout ramped linearly within an
    interval) and the reference over the same steps; compare after each interval."""
    scale_u = 1e-3
    n_stuck = []
    for k in range(1, len(payouts)):
        zt = np.nan if z_targets is None else z_targets[k]
        fh = None if hooks is None else hooks[k]
        for q in range(sub):
            p0 = payouts[k - 1] + (payouts[k] - payouts[k - 1]) * q / sub
            p1 = payouts[k - 1] + (payouts[k] - payouts[k - 1]) * (q + 1) / sub
            pl0, pr0 = _boundaries(topo, p0)
            pl1, pr1 = _boundaries(topo, p1)
            ref.step(h, pl0, pl1, pr0, pr1, zt, fh)
        model.step(sub * h, payouts[k], block_z_m=None if z_targets is None else zt,
                   hook_force_N=None if hooks is None else fh)
        np.testing.assert_array_equal(model.stuck(), ref.stuck, err_msg=f"step {k}")
        np.testing.assert_allclose(model.sheave_displacement_m(), ref.u, rtol=0,
                                   atol=1e-9 * scale_u + 1e-12 * np.abs(ref.u).max())
        np.testing.assert_allclose(model.sheave_velocity_m_per_s(), ref.v, rtol=1e-9,
                                   atol=1e-12)
        np.testing.assert_allclose(model.circuit_block_z_m(), ref.z, rtol=1e-10, atol=1e-13)
        np.testing.assert_allclose(model._zw[1], ref.w, rtol=1e-8, atol=1e-12)
        pl, pr = _boundaries(topo, payouts[k])
        _, t_ref = ref.tensions(pl, pr)
        np.testing.assert_allclose(model.segment_tensions_N(), t_ref, rtol=1e-9, atol=1e-6)
        n_stuck.append(int(ref.stuck.sum()))
    return np.array(n_stuck)


def _small_model(friction: bool, nonlinear: bool = False, falls: int = 16,
                 arrangement: str = "thialf"):
    topo = build_reeving(ReevingGeometry(falls=falls, arrangement=arrangement))
    model = ReevingModel(topo, WireProperties(), SheaveProperties(friction_radius_m=0.02),
                         FrictionParameters(), block_mass_kg=236000.0, sheave_friction=friction,
                         nonlinear_wire_stiffness=nonlinear,
                         solver=SolverSettings(time_step_s=0.002))
    model.settle_static(800e3)
    return topo, model


def _hoist_payouts(topo, n_steps, h, speed):
    t = np.arange(n_steps + 1) * h
    # winches start one after the other so that stick, slip and breakaway all occur
    start = 0.004 * np.arange(topo.n_winches)
    return -speed * np.clip(t[:, None] - start[None, :], 0.0, None)


@pytest.mark.parametrize("friction", [False, True])
def test_kernel_matches_dense_reference_4x4(friction):
    topo, model = _small_model(friction)
    ref = DenseReference(model)
    h = 0.002
    pay = _hoist_payouts(topo, 120, h, 0.1)
    n_stuck = _compare(model, ref, topo, pay, h)
    if friction:   # the scenario exercised stick, slip and the transitions between them
        assert n_stuck.max() == topo.n_sheaves and n_stuck.min() < topo.n_sheaves // 2
        assert np.count_nonzero(np.diff(n_stuck)) >= 3


def test_kernel_matches_reference_with_stops_nonlinear_and_balder():
    # hoist, stop, lower: every stick/slip transition; strain-dependent EA; balder topology
    # (balder: intervals of three steps, as run() takes them between output times)
    for arrangement, falls, sub in (("thialf", 16, 1), ("balder", 8, 3)):
        topo, model = _small_model(True, nonlinear=True, falls=falls, arrangement=arrangement)
        ref = DenseReference(model)
        h = 0.002
        t = np.arange(0, 151, sub) * h
        speed = 0.1 * np.where(t < 0.1, -1.0, np.where(t < 0.16, 0.0, 1.0))
        pay = np.repeat(np.concatenate([[0.0], np.cumsum(speed[1:] * sub * h)])[:, None],
                        topo.n_winches, axis=1)
        n_stuck = _compare(model, ref, topo, pay, h, sub=sub)
        assert np.count_nonzero(np.diff(n_stuck) > 0) >= 1     # sheaves stuck again


def test_kernel_matches_reference_prescribed_block_and_hook_force():
    topo, model = _small_model(True)
    ref = DenseReference(model)
    h = 0.002
    n = 60
    pay = np.zeros((n + 1, topo.n_winches))
    z0 = model.block_z_m
    zt = z0 + 0.002 * np.sin(2 * np.pi * 1.5 * np.arange(n + 1) * h)
    _compare(model, ref, topo, pay[:31], h, z_targets=zt[:31])
    hooks = -2e5 * np.sin(np.pi * np.arange(n + 1) * h / (n * h))
    _compare(model, ref, topo, pay[30:], h, hooks=hooks[30:])


# ------------------------------------------------------------------ per-circuit prescribed block
def _hermite(z0, w0, z1, w1, dt, f):
    """Cubic Hermite position and slope at the fraction f of an interval of length dt."""
    h00, h10, h01, h11 = 2 * f**3 - 3 * f**2 + 1, f**3 - 2 * f**2 + f, 3 * f**2 - 2 * f**3, \
        f**3 - f**2
    d00, d10, d01, d11 = 6 * f**2 - 6 * f, 3 * f**2 - 4 * f + 1, 6 * f - 6 * f**2, 3 * f**2 - 2 * f
    z = h00 * z0 + h10 * dt * w0 + h01 * z1 + h11 * dt * w1
    w = (d00 * z0 + d10 * dt * w0 + d01 * z1 + d11 * dt * w1) / dt
    return z, w


def _check_state(model, ref, topo, payout, k):
    np.testing.assert_array_equal(model.stuck(), ref.stuck, err_msg=f"step {k}")
    np.testing.assert_allclose(model.sheave_displacement_m(), ref.u, rtol=0,
                               atol=1e-12 + 1e-12 * np.abs(ref.u).max())
    np.testing.assert_allclose(model.sheave_velocity_m_per_s(), ref.v, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(model.circuit_block_z_m(), ref.z, rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(model._zw[1], ref.w, rtol=1e-9, atol=1e-12)
    pl, pr = _boundaries(topo, payout)
    _, t_ref = ref.tensions(pl, pr)
    np.testing.assert_allclose(model.segment_tensions_N(), t_ref, rtol=1e-9, atol=1e-6)
    return t_ref


def test_prescribed_per_circuit_matches_dense_reference():
    """Each circuit's falls follow their own block height (block tilt), with friction and
    hoisting: linear ramps with one sub-step per interval, then Hermite paths (rates given)
    with three sub-steps per interval; the reference gets the sub-step heights computed here."""
    topo, model = _small_model(True)
    assert topo.n_circuits == 2
    ref = DenseReference(model)
    h = 0.002
    n = 90
    z0 = model.circuit_block_z_m()
    sign = np.array([1.0, -1.0])
    pay = _hoist_payouts(topo, 3 * n, h, 0.1)
    n_stuck = []
    # phase 1: linear ramps, dt = h
    for k in range(1, n + 1):
        zc = z0 + 0.003 * sign * np.sin(2 * np.pi * 1.5 * k * h) + 0.001 * k * h
        pl0, pr0 = _boundaries(topo, pay[k - 1])
        pl1, pr1 = _boundaries(topo, pay[k])
        ref.step(h, pl0, pl1, pr0, pr1, zc)
        out = model.step_prescribed(h, pay[k], zc)
        t_ref = _check_state(model, ref, topo, pay[k], k)
        n_stuck.append(out.n_stuck)
        assert out.n_stuck == int(ref.stuck.sum())
        for c in range(2):
            seg = slice(topo.segment_offset[c], topo.segment_offset[c + 1])
            assert out.fall_force_N[c] == pytest.approx(np.dot(ref.a[seg], t_ref[seg]),
                                                        rel=1e-9)
        for s, i in enumerate(topo.measuring_sheave):
            j_in, j_out = topo.sheave_segments(int(i))
            assert out.measuring_wire_force_N[s] == pytest.approx(
                0.5 * (t_ref[j_in] + t_ref[j_out]), rel=1e-9)
    # phase 2: Hermite paths, dt = 3 h (three sub-steps each)
    dt = 3 * h
    for k in range(1, n // 3 + 1):
        tk = k * dt
        z1 = z0 + 0.002 * sign * np.sin(2 * np.pi * 0.8 * tk)
        w1 = 0.002 * sign * 2 * np.pi * 0.8 * np.cos(2 * np.pi * 0.8 * tk)
        za, wa = ref.z.copy(), ref.w.copy()
        p_start = pay[n + 3 * (k - 1)]
        p_end = pay[n + 3 * k]
        for s in range(3):
            zs, ws = _hermite(za, wa, z1, w1, dt, (s + 1) / 3)
            pl0, pr0 = _boundaries(topo, p_start + (p_end - p_start) * s / 3)
            pl1, pr1 = _boundaries(topo, p_start + (p_end - p_start) * (s + 1) / 3)
            ref.step(h, pl0, pl1, pr0, pr1, zs, w_state=ws)
        out = model.step_prescribed(dt, p_end, z1, w1)
        _check_state(model, ref, topo, p_end, n + k)
        np.testing.assert_allclose(model.circuit_block_z_m(), z1, rtol=0, atol=1e-15)
        np.testing.assert_allclose(model._zw[1], w1, rtol=1e-15)
        n_stuck.append(out.n_stuck)
    n_stuck = np.array(n_stuck)
    # the scenario exercised stick, slip and the transitions between them
    assert n_stuck.max() == topo.n_sheaves and n_stuck.min() < topo.n_sheaves // 2
    assert np.count_nonzero(np.diff(n_stuck)) >= 3


def test_prescribed_same_height_for_all_circuits_matches_run():
    """``step_prescribed`` with one height for every circuit is ``run(block_z_m=...)``."""
    topo = build_reeving(ReevingGeometry())
    a = ReevingModel(topo)
    a.settle_static(3000e3)
    b = ReevingModel(topo)
    b.settle_static(3000e3)
    t = np.arange(0.0, 4.0 + 1e-9, 0.1)
    z = a.block_z_m + 0.02 * np.sin(2 * np.pi * t / 3.0)
    pay = np.repeat((-0.05 * np.clip(t - 0.5, 0.0, None))[:, None], 4, axis=1)
    run = a.run(t, pay, block_z_m=z)
    for k in range(1, t.size):
        out = b.step_prescribed(0.1, pay[k], z[k])
        assert out.fall_force_N.sum() == pytest.approx(run.fall_force_sum_N[k], rel=1e-12)
        np.testing.assert_allclose(out.measuring_wire_force_N, run.measuring_wire_force_N[k],
                                   rtol=1e-12)
        np.testing.assert_allclose(out.pin_force_N, run.pin_force_N[k], rtol=1e-12)
        assert out.n_stuck == run.n_stuck[k]
    np.testing.assert_allclose(b.segment_tensions_N(), a.segment_tensions_N(), rtol=1e-12)
    assert b.time_s == pytest.approx(a.time_s)
    assert a.solver_counters == b.solver_counters


def test_prescribed_circuit_forces_split_as_the_statics_demand():
    """Frictionless: each circuit is one wire between its two drums, so its n_f falls share one
    tension and its fall force changes by -k_c dz_c, k_c = n_f^2 EA / (circuit's wire length),
    independently of the other circuit's height (the block is prescribed).  The heights ramp
    over 8 s (Hermite paths from given rates), then hold 12 s for the sliding modes to decay."""
    topo = build_reeving(ReevingGeometry())
    model = ReevingModel(topo, sheave_friction=False)
    model.settle_static(3000e3)
    ea = model.wire.ea_N
    n_f = np.array([topo.segment_is_fall[topo.segment_offset[c]:topo.segment_offset[c + 1]].sum()
                    for c in range(2)])
    length = np.array([topo.segment_wire_m[topo.segment_offset[c]:topo.segment_offset[c + 1]].sum()
                       for c in range(2)])
    k_c = n_f**2 * ea / length
    np.testing.assert_allclose(model.circuit_stiffness_N_per_m(), k_c, rtol=1e-12)
    np.testing.assert_allclose(k_c.sum(), model.heave_stiffness_N_per_m, rtol=1e-9)
    z0 = model.circuit_block_z_m()
    f0 = model.circuit_fall_force_N()
    dz = np.array([0.004, -0.006])
    dt = 0.1
    ramp = 8.0
    out = None
    for k in range(1, 201):
        s = min(k * dt / ramp, 1.0)
        z = z0 + dz * 0.5 * (1.0 - np.cos(np.pi * s))
        w = dz * 0.5 * np.pi / ramp * np.sin(np.pi * s) if s < 1.0 else np.zeros(2)
        out = model.step_prescribed(dt, np.zeros(4), z, w)
    df = out.fall_force_N - f0
    np.testing.assert_allclose(df, -k_c * dz, rtol=1e-5)
    # all tensions of a circuit equal: the measuring sheave sees the fall tension
    np.testing.assert_allclose(out.measuring_wire_force_N, out.fall_force_N / n_f, rtol=1e-5)
    # the circuit's wire length, so its stiffness, does not change without payout
    np.testing.assert_allclose(out.stiffness_N_per_m, k_c, rtol=1e-12)


def test_prescribed_kernel_callable_from_a_numba_loop():
    """Two models advanced in one njit loop equal the same models advanced from Python."""
    from numba import njit

    from hoist_estimator.physics.sheave_chain import _advance_prescribed

    @njit
    def loop(ka, kb, n, dt, z0, out_f, out_k, out_s, out_p):
        z = np.empty(z0.size)
        w = np.full(z0.size, np.nan)
        pay = np.zeros(4)
        for k in range(n):
            for c in range(z0.size):
                z[c] = z0[c] + 0.01 * np.sin((k + 1) * dt) * (1.0 if c == 0 else -1.0)
            for q in range(4):
                pay[q] = -0.1 * (k + 1) * dt
            if _advance_prescribed(ka, dt, pay, z, w, out_f[0], out_k[0], out_s[0],
                                   out_p[0]) < 0:
                return -1
            if _advance_prescribed(kb, dt, pay, z, w, out_f[1], out_k[1], out_s[1],
                                   out_p[1]) < 0:
                return -1
        return 0

    topo = build_reeving(ReevingGeometry(falls=16))
    models = []
    for _ in range(3):
        m = ReevingModel(topo)
        m.settle_static(800e3)
        models.append(m)
    z0 = models[0].circuit_block_z_m()
    f, k, s, p = (np.zeros((2, 2)) for _ in range(4))
    assert loop(models[0].kernel_args(), models[1].kernel_args(), 40, 0.01, z0, f, k, s, p) == 0
    for n in range(40):
        out = models[2].step_prescribed(
            0.01, np.full(4, -0.1 * (n + 1) * 0.01),
            z0 + 0.01 * np.sin((n + 1) * 0.01) * np.array([1.0, -1.0]))
    for row in range(2):
        np.testing.assert_array_equal(f[row], out.fall_force_N)
        np.testing.assert_array_equal(k[row], out.stiffness_N_per_m)
        np.testing.assert_array_equal(s[row], out.measuring_wire_force_N)
        np.testing.assert_array_equal(p[row], out.pin_force_N)
    np.testing.assert_array_equal(models[0].segment_tensions_N(), models[2].segment_tensions_N())
    assert models[0].solver_counters == models[2].solver_counters


def test_kernel_matches_reference_on_short_chains_and_oblique_wraps():
    """Circuits of 1-4 sheaves (the two-ended elimination of the step solve with an empty,
    even or odd half), a measuring sheave with wrap pi - 2 beta (|F_pin| by the law of
    cosines), friction, a winch and a free block."""
    cases = []
    for lengths, fall in (([30.0, 40.0], [False, True]),
                          ([30.0, 40.0, 40.0], [False, True, True]),
                          ([30.0, 40.0, 40.0, 15.0], [False, True, True, False]),
                          ([30.0, 40.0, 40.0, 40.0, 15.0], [False, True, True, True, False])):
        topo = build_chain(lengths, fall=fall, left_winch=0, n_winches=1,
                           pretension_strain=1e-4, wrap_rad=2.6)
        cases.append((topo, 40e3))
    cases.append((build_reeving(ReevingGeometry(falls=16, measuring_beta_rad=0.3)), 800e3))
    for topo, load in cases:
        model = ReevingModel(topo, WireProperties(), SheaveProperties(friction_radius_m=0.02),
                             FrictionParameters(), block_mass_kg=20e3,
                             solver=SolverSettings(time_step_s=0.002))
        model.settle_static(load)
        ref = DenseReference(model)
        pay = _hoist_payouts(topo, 80, 0.002, 0.1)
        n_stuck = _compare(model, ref, topo, pay, 0.002)
        assert n_stuck.min() < topo.n_sheaves      # some sheaves slipped
