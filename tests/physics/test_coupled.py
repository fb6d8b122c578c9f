"""Coupled lift (thesis 5.4): the reeving as the hoist-wire force pair of the multibody model.

Issue #4, show 4: friction off, the coupled hoist-wire force equals the linear spring-element
version within 1 % RMS in the same sea state; friction on, the measuring-sheave fluctuation is
lower (thesis 6.4). Also: statics (hook loads carry the suspended weight, split by the CoG),
the steady harmonic response equals the linear model's frequency response (thesis 5.3), the
numba kernel equals the slow Python loop of the same equations, the per-tick stepping equals
the batch run, bad input is refused.
"""
from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from hoist_estimator.io.config import load_config, replace_effects
from hoist_estimator.models import coupled_lift
from hoist_estimator.physics.coupled import (LANDING_STIFFNESS_N_PER_M, CoupledLift,
                                              quasi_static_free)
from hoist_estimator.physics.lift import vessel_motion_series
from hoist_estimator.physics.multibody import frequency_response
from hoist_estimator.simulation.scenarios import SeaState, vessel_motion

G = 9.81


def _cfg(effects, **load):
    cfg = replace_effects(load_config(), effects)
    if load:
        cfg = dataclasses.replace(cfg, load=dataclasses.replace(cfg.load, **load))
    return cfg


@pytest.fixture(scope="module")
def sea_motion():
    """Hs 2 m, Tp 10 s, gamma 1, bow-quartering seas, 240 s (30 s fade-in), dt 10 ms."""
    return vessel_motion(SeaState(2.0, 10.0, 1.0, math.radians(150.0)), 240.0, 0.01,
                         np.random.default_rng(11), ramp_s=30.0)


# --- statics ---------------------------------------------------------------------------------


@pytest.mark.parametrize("effects", [["sheave_friction"],
                                     ["sheave_friction", "block_rotation", "boom_flexibility"]])
def test_statics_weight_and_lever_rule(effects):
    offset = 4.0  # CoG 4 m from the midpoint towards PS along the hook line
    cfg = _cfg(effects, cog_offset_m=offset)
    cl = coupled_lift(cfg)
    w_load = (cfg.load.mass_t + cfg.load.rigging_mass_t) * 1000.0 * G
    ps, sb = cl.lift.geometry.cranes
    span = np.linalg.norm(ps.tip_m[:2] - sb.tip_m[:2])
    share_ps = (0.5 * span + offset) / span
    # a still vessel for 20 s: nothing moves, the statics hold
    run = cl.run(np.zeros((2001, 9)))
    for k in (0, -1):
        hook = run.hook_load_N[k]
        assert hook.sum() == pytest.approx(w_load, rel=1e-9)
        assert hook[0] == pytest.approx(share_ps * w_load, rel=1e-6)
        hoist = run.hoist_force_N[k].sum(axis=1)
        blocks = np.array([c.block_mass_kg for c in (ps, sb)]) * G
        np.testing.assert_allclose(hoist, hook + blocks, rtol=1e-9)
        # the load pins read the frictionless static wire force: hoist force / falls
        np.testing.assert_allclose(run.measuring_wire_force_N[k],
                                   np.repeat((hoist / 80.0)[:, None], 2, axis=1), rtol=1e-6)
    assert np.abs(run.free_displacement).max() < 1e-9
    assert (run.n_stuck == 102).all()  # every sheave stuck, as settled


def test_single_crane_carries_everything():
    cfg = _cfg([])
    cl = coupled_lift(cfg, ["ps"])
    run = cl.run(np.zeros((101, 9)))
    w_load = (cfg.load.mass_t + cfg.load.rigging_mass_t) * 1000.0 * G
    assert run.hook_load_N[-1, 0] == pytest.approx(w_load, rel=1e-9)
    assert cl.support_response()[0] == pytest.approx(-1.0, rel=1e-9)


# --- dynamics against the linear model ----------------------------------------------------------


def _fit(t, y, w):
    a = np.column_stack([np.cos(w * t), -np.sin(w * t), np.ones_like(t)])
    c = np.linalg.lstsq(a, y, rcond=None)[0]
    return c[0] + 1j * c[1]          # y ~ Re(c exp(i w t))


@pytest.mark.parametrize("period_s,motion", [(9.0, [0.5, 0.0, 0.0]), (12.0, [0.0, 0.0, 0.004])],
                         ids=["heave", "pitch"])
def test_harmonic_response_equals_frequency_response(period_s, motion):
    """Frictionless coupled model in steady harmonic vessel motion: the hoist-wire force's
    complex amplitude equals the linear frequency response of the same lift (eq. 5.5) to 1 %."""
    cfg = _cfg([])
    cl = coupled_lift(cfg)
    w = 2 * math.pi / period_s
    dt = cl.dt_s
    t = np.arange(int(round(300.0 / dt)) + 1) * dt
    ramp = 0.5 - 0.5 * np.cos(math.pi * np.clip(t / 60.0, 0, 1))
    amp = np.asarray(motion)
    x = ramp[:, None] * amp[None] * np.sin(w * t)[:, None]
    pr = vessel_motion_series(dt, x[:, 0], x[:, 1], x[:, 2])
    run = cl.run(pr)
    lift = cl.lift
    lin = lift.linear
    rows = lift.hoist_rows.reshape(lift.n_hoist, -1)
    k = lift.hoist_group_stiffness_N_per_m.reshape(-1)
    c = lift.hoist_group_damping_Ns_per_m.reshape(-1)
    # x_p = Im(amp e^{iwt}) = Re(-i amp e^{iwt})
    h = frequency_response(lin, [w], prescribed_amplitude=-1j * amp,
                           output_rows=k[:, None] * rows, output_rate_rows=c[:, None] * rows)[0]
    sl = t > 180.0
    for ci in range(2):
        got = _fit(t[sl], run.hoist_force_N[sl, ci].sum(axis=1), w)
        ref = h[2 * ci] + h[2 * ci + 1]
        assert abs(got - ref) < 0.01 * abs(ref), (ci, got, ref)


def test_reeving_without_friction_equals_spring_element(sea_motion):
    """Issue #4 show 4a: friction off, coupled = spring element within 1 % RMS (sea state)."""
    cfg = _cfg([])
    reev = coupled_lift(cfg).run(sea_motion, record_every=5)
    spring = coupled_lift(cfg, spring_element=True).run(sea_motion, record_every=5)
    sl = reev.t_s > 40.0
    for field in ("hoist_force_N", "measuring_wire_force_N", "hook_load_N"):
        a = getattr(reev, field)[sl]
        b = getattr(spring, field)[sl]
        dyn = np.sqrt(((b - b.mean(axis=0)) ** 2).mean(axis=0))
        err = np.sqrt(((a - b) ** 2).mean(axis=0))
        assert (err < 0.01 * dyn).all(), (field, err / dyn)
    assert (spring.n_stuck == 0).all() and (reev.n_stuck == 0).all()


def test_friction_lowers_the_measuring_sheave_fluctuation(sea_motion):
    """Issue #4 show 4b (thesis 6.4): stuck sheaves next to the measuring sheave hold part of
    the fluctuation, so the pin wire force varies less than without friction, while the true
    hook load is the same."""
    runs = {}
    for name, effects in (("off", []), ("on", ["sheave_friction"])):
        runs[name] = coupled_lift(_cfg(effects)).run(sea_motion, record_every=5)
    sl = runs["on"].t_s > 40.0
    std = {k: r.measuring_wire_force_N[sl].std(axis=0) for k, r in runs.items()}
    assert (std["on"] < 0.9 * std["off"]).all(), std["on"] / std["off"]
    hook = {k: r.hook_load_N[sl].std(axis=0) for k, r in runs.items()}
    np.testing.assert_allclose(hook["on"], hook["off"], rtol=0.02)
    assert runs["on"].n_stuck[sl].max() > 0


# --- kernels against the slow reference ----------------------------------------------------------


def _inputs(cl, nt, seed=5):
    rng = np.random.default_rng(seed)
    dt = cl.dt_s
    t = np.arange(nt) * dt
    ramp = np.clip(t / 0.5, 0, 1) ** 2
    x = ramp[:, None] * np.column_stack([0.3 * np.sin(2 * math.pi / 3 * t),
                                         0.004 * np.sin(2 * math.pi / 2.5 * t + 1),
                                         0.003 * np.sin(2 * math.pi / 2 * t + 2)])
    pr = vessel_motion_series(dt, x[:, 0], x[:, 1], x[:, 2])
    pr[0] = 0.0                        # start at rest (the state after reset)
    n_w = cl.reevings[0].topology.n_winches
    pay = np.zeros((nt, cl.n_cranes, n_w))
    pay[:, 0, :] = -0.1 * np.clip(t - 1.0, 0, None)[:, None]      # crane 0 hoists at 0.1 m/s
    sup = 1.0e6 * np.clip(t - 2.0, 0, None) * (1 + 0.1 * rng.standard_normal())
    return pr, pay, sup


@pytest.mark.parametrize("spring", [False, True], ids=["reeving", "spring"])
def test_kernel_equals_python_reference(spring):
    cfg = _cfg(["sheave_friction", "block_rotation", "boom_flexibility"])
    cl = coupled_lift(cfg, spring_element=spring)
    pr, pay, sup = _inputs(cl, 401)
    fast = cl.run(pr, pay, sup)
    cl.reset()
    slow = cl.run_reference(pr, pay, sup)
    for field in ("hook_load_N", "hoist_force_N", "measuring_wire_force_N", "pin_force_N",
                  "min_fall_tension_N"):
        a, b = getattr(fast, field), getattr(slow, field)
        scale = np.abs(b - b[0]).max()
        assert scale > 0
        np.testing.assert_allclose(a, b, rtol=0, atol=1e-7 * scale + 1e-6, err_msg=field)
    np.testing.assert_array_equal(fast.n_stuck, slow.n_stuck)
    np.testing.assert_allclose(fast.free_displacement, slow.free_displacement, rtol=0,
                               atol=1e-9 * np.abs(slow.free_displacement).max())
    if not spring:
        assert fast.n_stuck.max() == 102 and fast.n_stuck.min() < 51  # stick and slip


def test_tick_advance_equals_batch_run():
    """The live estimator's 0.1 s ticks (inputs ramped linearly between 10 Hz samples) give
    the same state as the batch run on the same linearly interpolated inputs."""
    cfg = _cfg(["sheave_friction", "block_rotation"])
    cl = coupled_lift(cfg)
    pr10, pay10, sup10 = _inputs(cl, 31)           # 10 Hz samples, 3 s
    pr10 = pr10[::1]
    # the batch run on the 10 ms grid, linear between the 10 Hz samples
    n = 10
    f = np.arange(1, n + 1) / n
    rows_p, rows_pay, rows_s = [pr10[0]], [pay10[0]], [sup10[0]]
    for k in range(pr10.shape[0] - 1):
        rows_p += list(pr10[k] + (pr10[k + 1] - pr10[k]) * f[:, None])
        rows_pay += list(pay10[k] + (pay10[k + 1] - pay10[k]) * f[:, None, None])
        rows_s += list(sup10[k] + (sup10[k + 1] - sup10[k]) * f)
    batch = cl.run(np.array(rows_p), np.array(rows_pay), np.array(rows_s))
    cl.reset()
    for k in range(1, pr10.shape[0]):
        s = cl.advance(0.1, pr10[k], pay10[k], sup10[k])
    assert s.t_s == pytest.approx(3.0)
    np.testing.assert_allclose(s.hook_load_N, batch.hook_load_N[-1], rtol=1e-12)
    np.testing.assert_allclose(s.pin_force_N, batch.pin_force_N[-1], rtol=1e-12)
    np.testing.assert_allclose(s.free_displacement, batch.free_displacement[-1], rtol=1e-9,
                               atol=1e-12)


def test_run_inputs_ends_where_run_ends():
    """The live plant's unrecorded run (:meth:`CoupledLift.run_inputs`, 0.1 s at a time)
    ends in the state and outputs of :meth:`run` over the same inputs, bit for bit, with
    the winches moving and the support changing."""
    cfg = _cfg(["sheave_friction", "block_rotation"])
    pr10, pay10, sup10 = _inputs(coupled_lift(cfg), 31)
    n = 10
    f = np.arange(0, n + 1) / n
    paths = [(pr10[k] + (pr10[k + 1] - pr10[k]) * f[:, None],
              pay10[k] + (pay10[k + 1] - pay10[k]) * f[:, None, None],
              sup10[k] + (sup10[k + 1] - sup10[k]) * f) for k in range(pr10.shape[0] - 1)]
    ran, lean = coupled_lift(cfg), coupled_lift(cfg)
    for p, q, r in paths:
        ran.run(p, q, r, record_every=n)
        lean.run_inputs(np.ascontiguousarray(p), np.ascontiguousarray(q),
                        np.ascontiguousarray(r))
    a, b = ran.sample(), lean.sample()
    assert b.t_s == a.t_s == pytest.approx(3.0)
    for name in ("hook_load_N", "hoist_force_N", "hoist_elongation_m",
                 "measuring_wire_force_N", "pin_force_N", "n_stuck", "free_displacement"):
        assert np.array_equal(getattr(a, name), getattr(b, name)), name


# --- bad input ---------------------------------------------------------------------------------


def test_bad_input_is_refused():
    cfg = _cfg(["sheave_friction"])
    cl = coupled_lift(cfg)
    pr = np.zeros((11, 9))
    pr[5, 0] = np.nan
    with pytest.raises(ValueError, match="finite"):
        cl.run(pr)
    with pytest.raises(ValueError, match="shape"):
        cl.run(np.zeros((11, 6)))
    with pytest.raises(ValueError, match="payout"):
        cl.run(np.zeros((11, 9)), np.zeros((11, 2, 3)))
    # a reeving that does not carry the lift's static tension is refused
    other = coupled_lift(cfg)
    other.reevings[0].settle_static(1000e3)
    with pytest.raises(ValueError, match="settle_static"):
        CoupledLift(other.lift, other.reevings, 0.01)
    # an overflowing state is caught at the step it appears, not carried on
    huge = np.zeros((11, 9))
    huge[1:, 0] = 1e300
    with pytest.raises(FloatingPointError, match="non-finite"):
        cl.run(huge)
    with pytest.raises(ValueError, match="true hoist stiffness"):
        frac = dataclasses.replace(cfg.dynamics, hoist_tangent_fraction=0.8)
        c2 = coupled_lift(dataclasses.replace(cfg, dynamics=frac))
        CoupledLift(c2.lift, c2.reevings, 0.01, spring_element=True)


# --- thesis 6.1-6.2, a fast subset of benchmarks/study_friction_raos.py -------------------------


def test_thesis_6_1_force_rao_and_error_trend():
    """Force RAO pin-derived/true hook load: 1 within 2 % without friction, below 1 with it;
    the relative error of eq. 6.2 is smaller for the larger fluctuation (Hs 3 vs 1 m)."""
    from hoist_estimator.models import friction_parameters
    from hoist_estimator.simulation.friction_study import relative_errors, run_case

    cfg = load_config()
    fr = friction_parameters(cfg)
    errors = {}
    for hs in (1.0, 3.0):
        sea = SeaState(hs, 12.0, 1.0, math.radians(150.0))
        off = run_case(cfg, sea, friction=None, duration_s=240.0, seed=1)
        on = run_case(cfg, sea, friction=fr, duration_s=240.0, seed=1)
        for a, b in zip(off.cranes, on.cranes):
            assert abs(a.rao - 1.0) < 0.02, (hs, a.crane, a.rao)
            assert b.rao < 0.95, (hs, b.crane, b.rao)
            assert b.measured_4sigma_N < a.measured_4sigma_N
        errors[hs] = np.array(relative_errors(off, on))
        assert ((errors[hs] > 0) & (errors[hs] < 100)).all()
    assert (errors[3.0] < errors[1.0]).all(), errors


def test_thesis_6_2_kinetic_factor_moves_the_error_more():
    """At the thesis's condition (Hs 2 m, Tp 12 s) +-20 % on mu_kin changes the eq. 6.2 error
    more than +-20 % on mu_stat, and a higher friction factor hides more."""
    from hoist_estimator.models import friction_parameters
    from hoist_estimator.simulation.friction_study import relative_errors, run_case

    cfg = load_config()
    fr = friction_parameters(cfg)
    sea = SeaState(2.0, 12.0, 1.0, math.radians(150.0))
    off = run_case(cfg, sea, friction=None, duration_s=240.0, seed=1)

    def err(**kw):
        law = dataclasses.replace(fr, **kw)
        return np.array(relative_errors(off, run_case(cfg, sea, friction=law, duration_s=240.0,
                                                      seed=1)))

    kin = err(mu_kin=1.2 * fr.mu_kin) - err(mu_kin=0.8 * fr.mu_kin)
    sta = err(mu_stat=1.2 * fr.mu_stat) - err(mu_stat=0.8 * fr.mu_stat)
    assert (kin > 0).all(), kin
    assert np.abs(kin).sum() > 1.5 * np.abs(sta).sum(), (kin, sta)


def test_reset_to_a_moving_vessel_is_quasi_static():
    """Starting at a vessel displacement (the first MRU sample), the model is in equilibrium:
    with the vessel then held there nothing moves (frictionless reeving = the linear statics)."""
    cfg = _cfg([])
    cl = coupled_lift(cfg)
    pr = np.zeros(9)
    pr[:3] = [0.4, 0.003, -0.002]
    cl.reset(pr)
    start = cl.sample()
    run = cl.run(np.repeat(pr[None], 501, axis=0))
    drift = np.abs(run.free_displacement - start.free_displacement).max()
    assert drift < 1e-4 * np.abs(start.free_displacement).max()
    # the hoist forces are those of the linear spring model at that displacement
    spring = coupled_lift(cfg, spring_element=True)
    spring.reset(pr)
    np.testing.assert_allclose(start.hoist_force_N, spring.sample().hoist_force_N, rtol=1e-5)
    assert np.abs(start.hoist_force_N - cl.lift.hoist_static_group_tension_N).max() > 1e4


# --- a landed load (quay lift) ----------------------------------------------------------------


def _haul(cl, nt, speed_m_s, t_start_s=1.0):
    """Payouts from the landing's, all winches hauling in at ``speed_m_s`` from t_start_s."""
    t = np.arange(nt) * cl.dt_s
    return cl.payout_m[None] - speed_m_s * np.clip(t - t_start_s, 0.0, None)[:, None, None] \
        * np.ones((1, 1, cl.reevings[0].topology.n_winches))


def test_landed_load_stays_put_and_lifts_off_after_the_transfer_payout():
    """Frictionless spring element, vessel at rest: the landing is an equilibrium; hauling in,
    the support and the hooks share the weight (force balance at every quasi-static instant)
    and the load lifts off when the haul-in equals the payout that landed it (the
    rope's stretch under the carried weight, F/k: linear statics reversed)."""
    cl = coupled_lift(_cfg([]), spring_element=True)
    w = cl.lift.geometry.load_mass_kg * G
    carried = 0.8 * w
    cl.land(carried)
    assert cl.landed
    landed_pay = cl.transfer_payout_m() * 0.8
    h0 = cl.static_hook_load_N().sum()
    speed = 0.01                                       # slow: quasi-static (0.1 % dynamic)
    t_haul = float(landed_pay.max()) / speed
    nt = int((2.0 * t_haul + 20.0) / cl.dt_s)
    run = cl.run(np.zeros((nt, 9)), _haul(cl, nt, speed), None, record_every=10)
    t = run.t_s
    before = t < 1.0
    # at rest on the support: it carries what it was given (to the few kN the 10 s hold
    # leaves of the set-down's ringing)
    np.testing.assert_allclose(run.support_contact_N[before], carried, rtol=1e-4)
    np.testing.assert_allclose(run.hook_load_N[before].sum(axis=1), h0 - carried, rtol=5e-4)
    # force balance: support + hooks = weight of load and rigging
    np.testing.assert_allclose(run.support_contact_N + run.hook_load_N.sum(axis=1), h0,
                               rtol=2e-3)
    # Series springs: the landing paid out p0 = carried / F_p with the load held in place; a
    # haul-in delta pulls F_p delta through the hoist system (compliance c_h at the load) in
    # series with the support k: the support unloads by F_p delta / (1 + 1 / (c_h k)), so
    # the load lifts off at delta = p0 (1 + 1 / (c_h k)).
    e = cl._e_sup
    c_h = float(e @ quasi_static_free(cl.lift.linear, e))
    series = 1.0 + 1.0 / (c_h * LANDING_STIFFNESS_N_PER_M)
    assert 1.1 < series < 2.0                           # the support is not rigid
    off = t[np.argmax(run.support_contact_N <= 0.0)]
    assert off > 1.0
    assert (off - 1.0) * speed == pytest.approx(float(landed_pay.max()) * series, rel=0.02)
    # the hook load rose linearly with the haul-in until then
    mid = (t > 1.0 + 0.1 * t_haul) & (t < 1.0 + 0.9 * t_haul)
    slope = np.polyfit(t[mid], run.hook_load_N[mid].sum(axis=1), 1)[0]
    assert slope * t_haul * series == pytest.approx(carried, rel=0.02)
    # after lift-off the hooks carry everything
    assert run.hook_load_N[-1].sum() == pytest.approx(h0, rel=2e-3)


def test_landed_load_kernel_equals_python_reference():
    cfg = _cfg(["sheave_friction", "nonlinear_wire_stiffness"])
    cl = coupled_lift(cfg)
    cl.land(0.9 * cl.lift.geometry.load_mass_kg * G)
    nt = 1501
    pr, _, _ = _inputs(cl, nt)
    pr *= 0.05                                         # harbour motion on the landed load
    pay = _haul(cl, nt, 0.4, t_start_s=0.5)            # fast: the support unloads in 15 s
    cl._c_prev[:] = np.nan                             # the reference starts unextrapolated
    state = [a.copy() for a in (cl._integrator.state, cl._contact, cl._tension)]
    snaps = [[a.copy() if isinstance(a, np.ndarray) else a for a in r.kernel_args()]
             for r in cl.reevings]
    fast = cl.run(pr, pay)
    # back to the landed state for the reference
    cl._integrator.state[...] = state[0]
    cl._contact[:] = state[1]
    cl._tension[:] = state[2]
    for r, snap in zip(cl.reevings, snaps):
        for a, s in zip(r.kernel_args(), snap):
            if isinstance(a, np.ndarray):
                a[...] = s
    cl._c_prev[:] = np.nan
    slow = cl.run_reference(pr, pay)
    assert slow.support_contact_N[0] > 0.5 * fast.support_contact_N.max()
    assert slow.support_contact_N.min() < 0.5 * slow.support_contact_N[0]   # it unloads
    np.testing.assert_allclose(fast.support_contact_N, slow.support_contact_N, rtol=0,
                               atol=1e-7 * slow.support_contact_N.max())
    for field in ("hook_load_N", "pin_force_N"):
        a, b = getattr(fast, field), getattr(slow, field)
        np.testing.assert_allclose(a, b, rtol=0, atol=1e-7 * np.abs(b - b[0]).max() + 1e-6,
                                   err_msg=field)


def test_land_refuses_bad_input():
    cl = coupled_lift(_cfg([]), spring_element=True)
    w = cl.lift.geometry.load_mass_kg * G
    for bad in (-1.0, 1.1 * w, float("nan")):
        with pytest.raises(ValueError, match="carried_N"):
            cl.land(bad)
    cl.land(0.5 * w)
    with pytest.raises(ValueError, match="already landed"):
        cl.land(0.5 * w)
    cl.reset()
    assert not cl.landed
