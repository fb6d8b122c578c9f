"""The held path of the sheave-chain kernel: circuits at rest whose sheaves stay stuck.

With ``SolverSettings.hold_stuck_circuits`` (the default) a circuit at rest (every sheave stuck
with v = 0, its payout held) is tested once per interval (``_stays_stuck``: its stick reactions
are affine in the block motion, bounded over the interval's range of it) and its sub-steps are
skipped when it provably stays stuck; a free block at rest takes chunks of sub-steps with the
sheaves held and takes them again in full when the test fails afterwards.  The full algorithm
(``hold_stuck_circuits=False``) is the reference: the results must be the same to the last bit,
and both must agree with the dense numpy reference of ``test_kernel_reference``.  The cases
have waves on the block, so that some intervals are held and some stick-slip (self-excited or
forced) makes others run in full.
"""
from __future__ import annotations

import dataclasses

import numpy as np

from hoist_estimator.physics.friction import FrictionParameters
from hoist_estimator.physics.reeving import ReevingGeometry, build_reeving
from hoist_estimator.physics.sheave_chain import ReevingModel, SheaveProperties, SolverSettings
from hoist_estimator.physics.wire import WireProperties

from .test_kernel_reference import DenseReference, _boundaries, _hermite


def _pair(topo, load_kg, **kw):
    models = []
    for hold in (True, False):
        m = ReevingModel(topo, solver=SolverSettings(hold_stuck_circuits=hold), **kw)
        m.settle_static(load_kg)
        models.append(m)
    return models


def _same_state(a: ReevingModel, b: ReevingModel, k) -> None:
    np.testing.assert_array_equal(a.sheave_displacement_m(), b.sheave_displacement_m(),
                                  err_msg=f"interval {k}")
    np.testing.assert_array_equal(a.sheave_velocity_m_per_s(), b.sheave_velocity_m_per_s())
    np.testing.assert_array_equal(a.stuck(), b.stuck())
    np.testing.assert_array_equal(a._sgn, b._sgn)
    np.testing.assert_array_equal(a._zw, b._zw)
    np.testing.assert_array_equal(a._bvel, b._bvel)
    np.testing.assert_array_equal(a.segment_tensions_N(), b.segment_tensions_N())
    np.testing.assert_array_equal(a.winch_payout_m, b.winch_payout_m)


def _counters_equal_but_held(a: ReevingModel, b: ReevingModel) -> None:
    ca, cb = a.solver_counters, b.solver_counters
    assert cb["held_steps"] == 0
    assert {k: v for k, v in ca.items() if k != "held_steps"} == \
        {k: v for k, v in cb.items() if k != "held_steps"}


def _waves(t, amp=0.05):
    """Block height offsets [m] and rates per circuit: two wave components, the block tilting."""
    z = amp * np.sin(2 * np.pi * t / 9.0) + 0.3 * amp * np.sin(2 * np.pi * t / 4.3 + 1.0)
    w = amp * 2 * np.pi / 9.0 * np.cos(2 * np.pi * t / 9.0) \
        + 0.3 * amp * 2 * np.pi / 4.3 * np.cos(2 * np.pi * t / 4.3 + 1.0)
    tilt = np.array([1.0, 0.9])
    return np.outer(z, tilt), np.outer(w, tilt)


def test_prescribed_held_circuits_equal_the_full_algorithm():
    """The coupled model's use: 4x20 Thialf, 3000 t, block heights on Hermite paths of waves
    (10 ms intervals of five 2 ms steps), a hoist and a lower in between: to the last bit."""
    topo = build_reeving(ReevingGeometry())
    held, full = _pair(topo, 3000e3)
    z0 = held.circuit_block_z_m()
    dt = 0.01
    n = 3000
    t = np.arange(1, n + 1) * dt
    dz, dw = _waves(t, amp=0.002)
    # a hoist of 0.2 m at 5-7 s and a lower at 16-18 s (all winches), held otherwise
    p = -0.1 * (np.clip(t - 5.0, 0.0, 2.0) - np.clip(t - 16.0, 0.0, 2.0))
    pay = np.repeat(p[:, None], topo.n_winches, axis=1)
    n_stuck = []
    for k in range(n):
        ra = held.step_prescribed(dt, pay[k], z0 + dz[k], dw[k])
        rb = full.step_prescribed(dt, pay[k], z0 + dz[k], dw[k])
        for f in dataclasses.fields(ra):
            np.testing.assert_array_equal(getattr(ra, f.name), getattr(rb, f.name),
                                          err_msg=f"{f.name}, interval {k}")
        if k % 50 == 0 or ra.n_stuck < topo.n_sheaves:
            _same_state(held, full, k)
        n_stuck.append(ra.n_stuck)
    _same_state(held, full, n)
    _counters_equal_but_held(held, full)
    c = held.solver_counters
    n_stuck = np.array(n_stuck)
    # most steps held, yet the waves made sheaves slip at rest (the held test failed there)
    assert c["held_steps"] > 0.5 * c["steps"]
    rest = (t < 5.0) | ((t > 7.5) & (t < 16.0)) | (t > 18.5)
    assert np.any(n_stuck[rest] < topo.n_sheaves)
    assert n_stuck.min() < topo.n_sheaves // 2                     # the operations slipped


def test_free_block_held_chunks_equal_the_full_algorithm():
    """The free block (``reeving``, the single-crane benchmark): a hoist, then the block at rest
    under an oscillating hook force that makes the sheaves stick and slip now and then: chunks
    of held steps accepted and taken again in full, to the last bit."""
    topo = build_reeving(ReevingGeometry())
    held, full = _pair(topo, 3000e3)
    t = np.arange(0.0, 40.0 + 1e-9, 0.1)
    p = -0.1 * np.clip(t - 1.0, 0.0, 1.0)
    pay = np.repeat(p[:, None], topo.n_winches, axis=1)
    w0 = held.suspended_mass_kg * held.gravity_m_per_s2
    hook = 0.012 * w0 * np.sin(2 * np.pi * t / 7.0) * (t > 4.0)
    ra = held.run(t, pay, hook_force_N=hook, record_tensions=True, record_sheaves=True)
    rb = full.run(t, pay, hook_force_N=hook, record_tensions=True, record_sheaves=True)
    for f in dataclasses.fields(ra):
        np.testing.assert_array_equal(getattr(ra, f.name), getattr(rb, f.name), err_msg=f.name)
    _same_state(held, full, t.size)
    _counters_equal_but_held(held, full)
    c = held.solver_counters
    assert 0.3 * c["steps"] < c["held_steps"] < c["steps"]
    assert np.any(ra.n_stuck[t > 5.0] < topo.n_sheaves)           # slipped at rest


def test_held_circuits_match_the_dense_reference():
    """The held path against the slow dense reference (``numpy.linalg.solve`` every step and
    its own active set): the small 4x4 reeving with the reference's friction radius, block
    heights on Hermite paths of waves, five steps per interval, at rest."""
    topo = build_reeving(ReevingGeometry(falls=16))
    model = ReevingModel(topo, WireProperties(), SheaveProperties(friction_radius_m=0.02),
                         FrictionParameters(), block_mass_kg=236000.0,
                         solver=SolverSettings(time_step_s=0.002))
    model.settle_static(800e3)
    ref = DenseReference(model)
    z0 = model.circuit_block_z_m()
    h = 0.002
    dt = 5 * h
    n = 400
    t = np.arange(1, n + 1) * dt
    dz, dw = _waves(t, amp=0.02)
    pay = np.zeros(topo.n_winches)
    pl, pr = _boundaries(topo, pay)
    n_stuck = []
    for k in range(n):
        za, wa = ref.z.copy(), ref.w.copy()
        for s in range(5):
            zs, ws = _hermite(za, wa, z0 + dz[k], dw[k], dt, (s + 1) / 5)
            ref.step(h, pl, pl, pr, pr, zs, w_state=ws)
        out = model.step_prescribed(dt, pay, z0 + dz[k], dw[k])
        np.testing.assert_array_equal(model.stuck(), ref.stuck, err_msg=f"interval {k}")
        np.testing.assert_allclose(model.sheave_displacement_m(), ref.u, rtol=0,
                                   atol=1e-12 + 1e-12 * np.abs(ref.u).max())
        np.testing.assert_allclose(model.sheave_velocity_m_per_s(), ref.v, rtol=1e-9,
                                   atol=1e-12)
        np.testing.assert_allclose(model.circuit_block_z_m(), ref.z, rtol=1e-12, atol=1e-14)
        _, t_ref = ref.tensions(pl, pr)
        np.testing.assert_allclose(model.segment_tensions_N(), t_ref, rtol=1e-9, atol=1e-6)
        n_stuck.append(out.n_stuck)
    c = model.solver_counters
    assert 0 < c["held_steps"] < c["steps"]                         # both paths taken
    assert min(n_stuck) < topo.n_sheaves                            # stick-slip at rest
