"""The numba step kernel against a slow, dense numpy reference of the same equations.

The reference assembles the step system of :mod:`hoist_estimator.physics.sheave_chain` densely
from the segment incidence vectors (``de_j/dt = b_j . [v; w]``, forces ``F = -B^T T``,
``K = sum k_j b_j b_j^T``, ``C = sum c_j b_j b_j^T``), solves it with ``numpy.linalg.solve`` and
runs the same stick/slip active set; the kernel uses per-circuit Thomas sweeps, a Schur
complement for the block and fused loops.  They must agree to round-off.
"""
from __future__ import annotations

import numpy as np
import pytest

from hoist_estimator.physics.friction import FrictionParameters
from hoist_estimator.physics.reeving import ReevingGeometry, build_reeving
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
        # incidence: de_j/dt = B[j] . [v; w]
        self.B = np.zeros((t.n_segments, self.n + 1))
        for j in range(t.n_segments):
            if self.left[j] >= 0:
                self.B[j, self.left[j]] -= 1.0
            if self.right[j] >= 0:
                self.B[j, self.right[j]] += 1.0
            self.B[j, self.n] = -self.a[j]
        # state
        self.u = model._u.copy()
        self.v = model._v.copy()
        self.z, self.w = model._zw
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
        return self.geo - self.wire - (ua - ub) - self.a * z, self.wire + (ua - ub)

    def tensions(self, pl, pr):
        e, length = self._elong(self.u, self.z, pl, pr)
        tel, kt = self._tel_kt(e / length)
        va = np.array([self.bvel[0, self.circ[j]] if self.left[j] == -1 else self.v[self.left[j]]
                       for j in range(self.t.n_segments)])
        vb = np.array([self.bvel[1, self.circ[j]] if self.right[j] == -2
                       else self.v[self.right[j]] for j in range(self.t.n_segments)])
        trial = tel + self.beta * kt / length * (-(va - vb) - self.a * self.w)
        return trial, np.maximum(trial, 0.0)

    def step(self, h, pl0, pl1, pr0, pr1, z_target=np.nan, f_hook=None):
        th = self.theta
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
        xs = np.concatenate([vp, [wp]])
        bv = np.array([[(pl1[cc] - pl0[cc]) / h, (pr1[cc] - pr0[cc]) / h]
                       for cc in range(self.t.n_circuits)])
        edot_s = self.B @ xs
        for j in range(self.t.n_segments):     # boundary velocities at the theta point
            if self.left[j] == -1:
                edot_s[j] -= bv[self.circ[j], 0]
            if self.right[j] == -2:
                edot_s[j] += bv[self.circ[j], 1]
        ts = np.where(active, tel + k * (es - e) + c * edot_s, 0.0)
        mass = np.concatenate([self.m_sh, [self.mz]])
        K = (self.B.T * k) @ self.B
        C = (self.B.T * c) @ self.B
        A = np.diag(mass) + h * th * C + (h * th) ** 2 * K
        f_star = -self.B.T @ ts
        f_star[n] += -self.mz * self.g + f_hook
        rhs = mass * np.concatenate([self.v, [self.w]]) + h * f_star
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
        z_free = np.isnan(z_target)
        w_fixed = 0.0 if z_free else ((z_target - self.z) / h - (1 - th) * self.w) / th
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
                Am[n, :] = 0.0
                Am[n, n] = 1.0
                bm[n] = w_fixed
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
        w1 = x[n]
        self.u = self.u + h * (th * v1 + (1 - th) * self.v)
        self.v = v1
        self.z = self.z + h * (th * w1 + (1 - th) * self.w) if z_free else z_target
        self.w = w1
        self.stuck = stuck
        self.sgn = sgn
        self.bvel = bv.T.copy()


def _boundaries(topo, payout):
    pl = np.array([payout[w] if w >= 0 else 0.0 for w in topo.left_winch])
    pr = np.array([-payout[w] if w >= 0 else 0.0 for w in topo.right_winch])
    return pl, pr


def _compare(model: ReevingModel, ref: DenseReference, topo, payouts, h, z_targets=None,
             hooks=None):
    scale_u = 1e-3
    n_stuck = []
    for k in range(1, len(payouts)):
        pl0, pr0 = _boundaries(topo, payouts[k - 1])
        pl1, pr1 = _boundaries(topo, payouts[k])
        zt = np.nan if z_targets is None else z_targets[k]
        fh = None if hooks is None else hooks[k]
        ref.step(h, pl0, pl1, pr0, pr1, zt, fh)
        model.step(h, payouts[k], block_z_m=None if z_targets is None else zt,
                   hook_force_N=None if hooks is None else fh)
        np.testing.assert_array_equal(model.stuck(), ref.stuck, err_msg=f"step {k}")
        np.testing.assert_allclose(model.sheave_displacement_m(), ref.u, rtol=0,
                                   atol=1e-9 * scale_u + 1e-12 * np.abs(ref.u).max())
        np.testing.assert_allclose(model.sheave_velocity_m_per_s(), ref.v, rtol=1e-9,
                                   atol=1e-12)
        assert model.block_z_m == pytest.approx(ref.z, rel=1e-10, abs=1e-13)
        assert model.block_velocity_m_per_s == pytest.approx(ref.w, rel=1e-8, abs=1e-12)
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
    for arrangement, falls in (("thialf", 16), ("balder", 8)):
        topo, model = _small_model(True, nonlinear=True, falls=falls, arrangement=arrangement)
        ref = DenseReference(model)
        h = 0.002
        t = np.arange(151) * h
        speed = 0.1 * np.where(t < 0.1, -1.0, np.where(t < 0.16, 0.0, 1.0))
        pay = np.repeat(np.concatenate([[0.0], np.cumsum(speed[1:] * h)])[:, None],
                        topo.n_winches, axis=1)
        n_stuck = _compare(model, ref, topo, pay, h)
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
