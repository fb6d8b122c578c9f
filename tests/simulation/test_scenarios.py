"""Lift scenarios on the coupled model: sea state -> vessel motion, the phases of a
full lift, crane operations, sensor streams and truth, determinism."""
from __future__ import annotations

import math

import numpy as np
import pytest

from hoist_estimator.errors import InputError
from hoist_estimator.io.config import load_config, replace_effects
from hoist_estimator.simulation.scenarios import (LiftScenario, SeaState, full_lift_phases,
                                                  simulate_lift, vessel_motion)
from hoist_estimator.waves.rao import SemiSubRAO
from hoist_estimator.waves.spectrum import jonswap

G = 9.81


# --- vessel motion -------------------------------------------------------------------------------


def test_vessel_motion_variance_and_derivatives():
    """Heave/roll/pitch variances equal the response spectra's m0 = int S |RAO|^2 (thesis 6.1)
    over a record of the grid's return period; rates and accelerations are the derivatives."""
    sea = SeaState(2.5, 11.0, 2.0, math.radians(120.0))
    dt, duration = 0.1, 1800.0
    x = vessel_motion(sea, duration, dt, np.random.default_rng(3), ramp_s=0.0)
    w = np.linspace(0.2, 3.0, 20001)
    s = jonswap(w, sea.hs_m, sea.tp_s, sea.gamma)
    rao = SemiSubRAO()
    for j, h in enumerate([rao.heave(w), rao.roll(w, sea.heading_rad),
                           rao.pitch(w, sea.heading_rad)]):
        m0 = np.trapezoid(s * np.abs(h) ** 2, w)
        assert x[:-1, j].var() == pytest.approx(m0, rel=0.05), j
        # rate and acceleration: central differences of the series
        rate = np.gradient(x[:, j], dt)
        acc = np.gradient(x[:, 3 + j], dt)
        inner = slice(5, -5)
        assert np.abs(rate - x[:, 3 + j])[inner].max() < 0.02 * np.abs(x[:, 3 + j]).max()
        assert np.abs(acc - x[:, 6 + j])[inner].max() < 0.03 * np.abs(x[:, 6 + j]).max()


def test_vessel_motion_fade_in_and_seed():
    sea = SeaState(2.0, 10.0)
    a = vessel_motion(sea, 120.0, 0.01, np.random.default_rng(1), ramp_s=30.0)
    b = vessel_motion(sea, 120.0, 0.01, np.random.default_rng(1), ramp_s=30.0)
    c = vessel_motion(sea, 120.0, 0.01, np.random.default_rng(2), ramp_s=30.0)
    np.testing.assert_array_equal(a, b)
    assert not np.allclose(a, c)
    np.testing.assert_array_equal(a[0], 0.0)          # starts at rest
    # the windowed displacement, rate and acceleration stay consistent through the fade-in
    rate = np.gradient(a[:, 0], 0.01)
    assert np.abs(rate - a[:, 3])[5:3500].max() < 1e-3 * np.abs(a[:, 3]).max() + 1e-9
    assert np.abs(vessel_motion(SeaState(0.0, 10.0), 10.0, 0.01, None)).max() == 0.0


def test_bad_scenarios_are_refused():
    with pytest.raises(InputError, match="Hs"):
        SeaState(-1.0, 10.0)
    with pytest.raises(InputError, match="Tp"):
        SeaState(2.0, 0.5)
    with pytest.raises(InputError, match="unknown scenario"):
        LiftScenario(name="lift_off")
    with pytest.raises(InputError, match="at least 120 s"):
        LiftScenario(name="full_lift", duration_s=60.0)


# --- scenarios -----------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def calm_full_lift():
    """Calm water, friction on: the phases of a full lift stand out cleanly."""
    cfg = replace_effects(load_config(), ["sheave_friction"])
    sc = LiftScenario("full_lift", 300.0, SeaState(0.0, 10.0), seed=4)
    return cfg, sc, *simulate_lift(cfg, sc)


def test_full_lift_phases_in_the_truth(calm_full_lift):
    cfg, sc, rec, run = calm_full_lift
    ph = full_lift_phases(sc.duration_s)
    w_rig = cfg.load.rigging_mass_t * 1000.0 * G / 2
    w_hang = (cfg.load.mass_t + cfg.load.rigging_mass_t) * 1000.0 * G / 2
    for tr in rec.truth:
        t, h = tr.t_s, tr.hook_load_N
        floating = t < ph.transfer_start_s
        hanging = (t > ph.transfer_end_s + 5) & (t < ph.set_down_start_s)
        # free floating: the hook carries the rigging only (the barge holds the load)
        np.testing.assert_allclose(h[floating], w_rig, rtol=0.02)
        np.testing.assert_allclose(h[t > ph.set_down_end_s + 5], w_rig, rtol=0.02)
        # load transfer: the hook load rises steadily to the whole share ...
        rising = (t > ph.transfer_start_s + 2) & (t < ph.transfer_end_s - 2)
        assert np.all(np.diff(h[rising]) > 0)
        np.testing.assert_allclose(h[hanging], w_hang, rtol=0.01)
        # ... and falls during set down
        falling = (t > ph.set_down_start_s + 2) & (t < ph.set_down_end_s - 2)
        assert np.all(np.diff(h[falling]) < 0)
        # the static load of the truth follows the support ramp
        np.testing.assert_allclose(tr.static_load_N[hanging], w_hang, rtol=1e-6)
        np.testing.assert_allclose(tr.static_load_N[floating], w_rig, rtol=1e-6)
        # winch mode: hoisting during the transfer, lowering during set down
        assert (tr.winch_mode[rising] == 1).all() and (tr.winch_mode[falling] == 2).all()


def test_full_lift_load_stays_on_the_barge_during_transfer(calm_full_lift):
    """The payout that goes with the support keeps the load in place while the weight is
    transferred (a load resting on a barge does not move): < 5 mm in calm water."""
    _, sc, _, run = calm_full_lift
    ph = full_lift_phases(sc.duration_s)
    sl = run.t_s <= ph.transfer_end_s
    assert np.abs(run.motion("load.z")[sl]).max() < 5e-3
    # while the hook and block rise by the stretch the load's weight takes
    assert run.motion("block_ps.z")[0] < -0.02


def test_full_lift_pins_show_the_friction_steps(calm_full_lift):
    """After a lower the dead-end pins read more than after a hoist (thesis 3.2, 4.7)."""
    _, sc, rec, _ = calm_full_lift
    ops = rec.meta["operations"]
    assert len(ops) >= 2
    for crane in ("ps", "sb"):
        for sid in (1, 2):
            p = rec.pin(crane, sid)
            level = []
            for start, payout, speed in ops:
                end = start + abs(payout) / speed
                sl = (p.t_s > end + 5) & (p.t_s < end + 15)
                level.append((payout, p.pin_force_N[sl].mean()))
            after_lower = [v for d, v in level if d > 0]
            after_hoist = [v for d, v in level if d < 0]
            assert min(after_lower) > max(after_hoist) * 1.03, level


def test_crane_ops_operations_and_states():
    cfg = replace_effects(load_config(), [])
    sc = LiftScenario("crane_ops", 200.0, SeaState(1.0, 8.0), cranes=("ps",), seed=2)
    rec, run = simulate_lift(cfg, sc)
    st = rec.state("ps")
    assert rec.cranes == ["ps"]
    speeds = np.unique(st.winch_speed_m_s.round(6))
    assert speeds.min() == -0.1 and speeds.max() == 0.1 and 0.0 in speeds   # 0.1 m/s hoist/lower
    n_ops = len(rec.meta["operations"])
    assert n_ops >= 2
    # hoist length: + payout x winches / falls (1 m per winch -> 5 cm)
    span = st.hoist_length_m.max() - st.hoist_length_m.min()
    pay = st.winch_payout_m[:, 0]
    assert span == pytest.approx((pay.max() - pay.min()) * 4 / 80, rel=1e-6)
    assert pay.max() - pay.min() == pytest.approx(2.0)    # hoist, lower, lower (, hoist)
    # statics: single lift, the crane carries load and rigging
    w = (cfg.load.mass_t + cfg.load.rigging_mass_t) * 1000.0 * G
    tr = rec.truth_of("ps")
    np.testing.assert_allclose(tr.static_load_N, w, rtol=1e-9)
    assert abs(tr.hook_load_N.mean() / w - 1) < 0.005


def test_sensor_streams_rates_noise_and_seed():
    cfg = load_config()
    sc = LiftScenario("free_hanging", 60.0, SeaState(1.5, 9.0), seed=9)
    rec, run = simulate_lift(cfg, sc)
    again, _ = simulate_lift(cfg, sc)
    other, _ = simulate_lift(cfg, LiftScenario("free_hanging", 60.0, SeaState(1.5, 9.0), seed=8))
    assert np.median(np.diff(rec.mru.t_s)) == pytest.approx(1 / cfg.mru.rate_hz)
    assert rec.mru.heave_m[0] == 0.0 and np.abs(rec.mru.heave_m).max() > 0.01
    for p, q in zip(rec.pins, again.pins):
        np.testing.assert_array_equal(p.pin_force_N, q.pin_force_N)
        assert np.median(np.diff(p.t_s)) == pytest.approx(1 / cfg.cranes[p.crane].pins.rate_hz)
    assert not np.allclose(rec.pins[0].pin_force_N, other.pins[0].pin_force_N)
    # the pins are the truth's noise-free pin forces plus the configured noise
    for p in rec.pins:
        c = rec.cranes.index(p.crane)
        clean = np.interp(p.t_s, run.t_s, run.pin_force_N[:, c, p.sensor_id - 1])
        noise = p.pin_force_N - clean
        assert noise.std() == pytest.approx(cfg.cranes[p.crane].pins.noise_std_N, rel=0.15)
    for s in rec.states:
        assert np.median(np.diff(s.t_s)) == pytest.approx(1 / cfg.cranes[s.crane].state_rate_hz)
        assert s.winch_payout_m.shape[1] == 4


def test_pin_calibration_and_sensor_dynamics_in_the_truth():
    cfg = replace_effects(load_config(), ["pin_calibration", "sensor_dynamics"])
    import dataclasses
    pc = dataclasses.replace(cfg.effects.pin_calibration, sensor_id=2, scale=1.05,
                             offset_N=1.0e4)
    cfg = dataclasses.replace(cfg, effects=dataclasses.replace(cfg.effects, pin_calibration=pc))
    sc = LiftScenario("free_hanging", 40.0, SeaState(0.0, 10.0), cranes=("ps",), seed=1)
    rec, run = simulate_lift(cfg, sc)
    p1, p2 = rec.pin("ps", 1), rec.pin("ps", 2)
    true = run.pin_force_N[0, 0, 0]
    assert p1.pin_force_N.mean() == pytest.approx(true, rel=1e-3)
    assert p2.pin_force_N.mean() == pytest.approx(1.05 * true + 1.0e4, rel=1e-3)


# --- quay lift ---------------------------------------------------------------------------------


@pytest.mark.parametrize("effects", [[], ["sheave_friction", "nonlinear_wire_stiffness"]],
                         ids=["linear", "friction+nonlinear"])
def test_quay_lift_lifts_off_holds_and_lands(effects):
    """Landed, the hooks carry the rigging and 10 % of the load; hauling in, the hook load
    rises until the load lifts off and then carries it all; paying out lands it again. The
    truth's static load is the weight less the support throughout (force balance)."""
    cfg = replace_effects(load_config(), effects)
    sc = LiftScenario(name="quay_lift", duration_s=240.0, sea=SeaState(0.08, 5.0), seed=4)
    rec, run = simulate_lift(cfg, sc)
    ph = rec.meta["phases_s"]
    w_load = cfg.load.mass_t * 1000.0 * G
    w_hang = (cfg.load.mass_t + cfg.load.rigging_mass_t) * 1000.0 * G
    t = run.t_s
    landed = t < ph["haul_in"][0]
    hanging = (t > ph["haul_in"][1] + 5) & (t < ph["pay_out"][0])
    hooks = run.hook_load_N.sum(axis=1)
    # (landed, the boom tips' heave against the fixed quay moves the hook load: 2 % here)
    np.testing.assert_allclose(hooks[landed], w_hang - 0.9 * w_load, rtol=0.04)
    np.testing.assert_allclose(run.support_contact_N[landed], 0.9 * w_load, rtol=0.005)
    np.testing.assert_allclose(hooks[hanging], w_hang, rtol=0.005)
    assert (run.support_contact_N[hanging] == 0.0).all()
    # landed again: the same share on average (the tips' heave against the quay moves it
    # by +-0.5 MN at Hs 0.08 m once the waves are in full; without waves it is exact)
    assert hooks[t > ph["pay_out"][1] + 5].mean() == pytest.approx(w_hang - 0.9 * w_load,
                                                                  rel=0.03)
    # the lift-off comes inside the haul-in, after most of it (the rope's stretch)
    off = t[np.argmax(run.support_contact_N == 0.0)]
    assert ph["haul_in"][0] + 0.5 * (ph["haul_in"][1] - ph["haul_in"][0]) < off \
        < ph["haul_in"][1]
    # truth: static load = weight share less the support share, and the hook load follows it
    static = sum(tr.static_load_N for tr in rec.truth)
    np.testing.assert_allclose(static, w_hang - run.support_contact_N, rtol=1e-9)
    for tr in rec.truth:
        np.testing.assert_allclose(tr.hook_load_N, tr.static_load_N, atol=0.01 * w_hang)


def test_quay_lift_too_short_is_refused():
    with pytest.raises(InputError, match="at least 159 s"):
        simulate_lift(load_config(), LiftScenario(name="quay_lift", duration_s=100.0))
