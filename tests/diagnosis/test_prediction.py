"""The model run on a bag's measured inputs predicts its pin readings.

Physics checks: with the truth's effects in the prediction the residual is the pin noise; a
missing ``sensor_dynamics`` leaves the first-order low-pass and delay in the residual with
their analytic gain and phase; the sensor post-processing has the analytic step response; a
bag round trip changes nothing; bad recordings give one-line errors; the floor (twin runs
whose load mass differs by 1e-4) is the linear response without friction and far larger with
the stick-slip.
"""
from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from hoist_estimator.diagnosis.prediction import (DEFAULT_SETTLE_S, _lowpass,
                                                  apply_sensor_effects, predict_pins,
                                                  vessel_path, winch_payout_path)
from hoist_estimator.diagnosis.residual_tests import psd_bands, whiteness
from hoist_estimator.diagnosis.workflow import FLOOR_MASS_CHANGE, floor_gap
from hoist_estimator.errors import InputError
from hoist_estimator.io.config import load_config, replace_effects
from hoist_estimator.io.recording_bag import read_recording, write_recording
from hoist_estimator.simulation.recording import MruStream, PinStream, Recording
from hoist_estimator.simulation.scenarios import LiftScenario, SeaState, simulate_lift
from hoist_estimator.simulation.sensors import first_order_lowpass

NOISE_N = 2000.0      # config pins.noise_std_N of both cranes

#: crane_ops, 120 s, Hs 2 m Tp 10 s: a hoist at 30 s, lowers at 60 s and 90 s (1 m, 0.1 m/s)
OPS = LiftScenario("crane_ops", 120.0, SeaState(2.0, 10.0), seed=3, operation_interval_s=30.0)


def _rms(x: np.ndarray) -> float:
    return float(np.sqrt(np.mean(np.square(x))))


@pytest.fixture(scope="module")
def base():
    return load_config()


@pytest.fixture(scope="module")
def frictionless(base):
    """Truth and prediction without effects: the pins see the whole lift dynamics."""
    cfg = replace_effects(base, [])
    rec, _ = simulate_lift(cfg, OPS)
    return cfg, rec, predict_pins(cfg, rec, settle_s=0.0)


@pytest.fixture(scope="module")
def with_friction(base):
    """Truth and prediction with the config's own effects (sheave_friction)."""
    assert base.effects.enabled == ("sheave_friction",)
    rec, _ = simulate_lift(base, OPS)
    return base, rec, predict_pins(base, rec, settle_s=0.0)


# --- same effects in truth and prediction: the residual is the pin noise ---------------------


def test_same_effects_without_friction_leave_white_pin_noise(frictionless):
    """Measured 1.007, 1.003, 0.986, 0.990 x the noise std (seed 3); for 1200 samples the
    RMS of pure noise is within +-0.07 (3.5 sigma); the residual passes Ljung-Box (p 0.51,
    0.95, 0.48, 0.023 for the four pins)."""
    _, rec, pred = frictionless
    assert pred.pins == [("ps", 1), ("ps", 2), ("sb", 1), ("sb", 2)]
    for tr in pred.traces:
        assert tr.t_s.size == 1201
        # the pins see the lift's dynamics: 4.3-8.0 kN std, 22-45 kN peak to peak
        assert np.std(tr.model_pin_force_N) > 2.0 * NOISE_N
        assert np.ptp(tr.model_pin_force_N) > 10.0 * NOISE_N
        assert _rms(tr.residual_N) / NOISE_N == pytest.approx(1.0, abs=0.07)
        assert abs(np.mean(tr.residual_N)) < 4.0 * NOISE_N / math.sqrt(tr.t_s.size)
        assert whiteness(tr.residual_N, 30).p_value > 0.01      # 4 pins: Bonferroni 0.05/4


def test_same_effects_with_sheave_friction_match_to_about_the_noise(with_friction):
    """With stick-slip friction and winch operations the model and the simulator diverge
    slowly after each operation: the reeving's slip pattern is sensitive to the winch path at
    the ~30 um level (the 10 Hz crane-state samples of the payout cannot pin it down), so the
    residual is the noise plus ~1-2 kN that grows through the operations and is not white.
    Measured (seeds 3, 4, 5): 1.09-1.40 x the noise std (a 30 min bag: 1.37-1.51); before the
    first operation exactly the noise."""
    _, rec, pred = with_friction
    for tr in pred.traces:
        ratio = _rms(tr.residual_N) / NOISE_N
        assert 0.9 < ratio < 1.6, (tr.crane, tr.sensor_id, ratio)
        before = tr.t_s < 30.0
        assert _rms(tr.residual_N[before]) / NOISE_N == pytest.approx(1.0, abs=0.15)
        # the friction steps of the operations are in the prediction: without the model's
        # pin the residual would be the whole +-5 % step (~40 kN)
        assert np.ptp(tr.pin_force_N) > 20.0 * NOISE_N


def test_inputs_on_the_pin_grid(with_friction):
    """Winch mode and speed from the crane state, the model's stuck sheaves: slipping while
    the winches run, stuck again between operations."""
    _, rec, pred = with_friction
    tr = pred.pin("ps", 1)
    at = {t: int(np.searchsorted(tr.t_s, t)) for t in (20.0, 35.0, 50.0, 65.0, 110.0)}
    assert [int(tr.winch_mode[at[t]]) for t in at] == [0, 1, 0, 2, 0]
    assert tr.winch_speed_m_s[at[35.0]] == pytest.approx(-0.1, abs=1e-6)
    assert [bool(tr.model_stuck[at[t]]) for t in at] == [True, False, True, False, True]
    np.testing.assert_allclose(tr.heave_m, np.interp(tr.t_s, rec.mru.t_s, rec.mru.heave_m),
                               atol=1e-12)        # pins and MRU share the 10 Hz grid here
    assert set(tr.inputs()) == {"winch_speed_m_s", "heave_m", "roll_rad", "pitch_rad",
                                "heave_rate", "roll_rate", "pitch_rate"}
    # the model's hook load is the static load plus the dynamics
    assert np.mean(tr.model_hook_load_N) == pytest.approx(pred.static_hook_load_N[0],
                                                          rel=0.01)


def test_segment_and_residual(with_friction):
    _, _, pred = with_friction
    seg = pred.segment(40.0, 60.0)
    tr = seg.pin("sb", 2)
    assert tr.t_s[0] >= 40.0 and tr.t_s[-1] < 60.0 and tr.t_s.size == 200
    np.testing.assert_array_equal(seg.residual("sb", 2), tr.pin_force_N - tr.model_pin_force_N)
    full = pred.pin("sb", 2)
    k = np.searchsorted(full.t_s, 40.0)
    np.testing.assert_array_equal(tr.model_pin_force_N, full.model_pin_force_N[k:k + 200])
    assert seg.model_t_s.size == pred.model_t_s.size       # the model record stays whole
    with pytest.raises(KeyError, match="sb/3"):
        pred.pin("sb", 3)


# --- a missing sensor_dynamics ---------------------------------------------------------------


@pytest.fixture(scope="module")
def lowpass_bag(base):
    """Truth with sensor_dynamics (tau 0.5 s, latency 0.2 s), no friction, Hs 2.5 Tp 8."""
    cfg_t = replace_effects(base, ["sensor_dynamics"])
    sc = LiftScenario("crane_ops", 180.0, SeaState(2.5, 8.0), seed=11,
                      operation_interval_s=40.0)
    rec, _ = simulate_lift(cfg_t, sc)
    return cfg_t, rec


def test_missing_sensor_dynamics_leave_the_lowpass_and_delay_in_the_residual(base, lowpass_bag):
    """Without sensor_dynamics in the prediction the residual is 2.9 x the noise; per band
    (where the model's signal is >= 100 x the noise) the measured/predicted power ratio is
    the power-weighted |H|^2 of H = exp(-i w L) / (1 + i w tau), the coherent gain |H| and
    the phase arg H, and the relative residual power |1 - H|^2 grows with frequency."""
    cfg_t, rec = lowpass_bag
    sd = cfg_t.effects.sensor_dynamics
    tau, lat = sd.time_constant_s, sd.latency_s
    pred = predict_pins(replace_effects(base, []), rec, settle_s=10.0)
    tr = pred.pin("ps", 1)
    assert _rms(tr.residual_N) / NOISE_N > 2.5
    r = psd_bands(tr.pin_force_N, tr.model_pin_force_N, tr.rate_hz, noise_std=NOISE_N)
    strong = np.flatnonzero(r.snr > 100.0)
    assert strong.size >= 2
    rel_res = []
    for i in strong:
        lo, hi = r.bands_hz[i]
        m = (r.f_hz >= lo) & (r.f_hz <= hi)
        w = r.psd_predicted[m] / r.psd_predicted[m].sum()
        h = np.exp(-2j * np.pi * r.f_hz[m] * lat) / (1.0 + 2j * np.pi * r.f_hz[m] * tau)
        hb = np.sum(w * h)
        assert r.ratio[i] == pytest.approx(np.sum(w * np.abs(h) ** 2), rel=0.03), (lo, hi)
        assert r.gain[i] == pytest.approx(abs(hb), rel=0.02), (lo, hi)
        assert r.phase_deg[i] == pytest.approx(math.degrees(np.angle(hb)), abs=2.0), (lo, hi)
        assert r.significant_bands[i]
        rel_res.append(r.power_residual[i] / r.power_predicted[i])
    assert np.all(np.diff(rel_res) > 0)                      # worse with frequency
    # with sensor_dynamics in the prediction: back to the noise, no band stands out
    pred2 = predict_pins(replace_effects(base, ["sensor_dynamics"]), rec, settle_s=10.0)
    tr2 = pred2.pin("ps", 1)
    assert _rms(tr2.residual_N) / NOISE_N == pytest.approx(1.0, abs=0.07)
    assert not psd_bands(tr2.pin_force_N, tr2.model_pin_force_N, tr2.rate_hz,
                         noise_std=NOISE_N).significant
    # the post-processing alone, without re-running the model, gives the same
    again = pred.with_sensor_effects(cfg_t).pin("ps", 1)
    np.testing.assert_allclose(again.model_pin_force_N, tr2.model_pin_force_N, rtol=0,
                               atol=1e-6)


# --- the sensor post-processing --------------------------------------------------------------


def test_sensor_effects_step_response(base):
    """A step at t = 1 s through tau y' + y = F and a latency L: 0 until 1 + L, 1 - 1/e = 63.2 %
    at 1 + L + tau; pin_calibration scales and offsets only its own pin."""
    cfg = replace_effects(base, ["sensor_dynamics", "pin_calibration"])
    cfg = dataclasses.replace(cfg, effects=dataclasses.replace(
        cfg.effects, pin_calibration=dataclasses.replace(cfg.effects.pin_calibration,
                                                         sensor_id=2, scale=1.02,
                                                         offset_N=500.0)))
    tau = cfg.effects.sensor_dynamics.time_constant_s
    lat = cfg.effects.sensor_dynamics.latency_s
    dt = 1e-4
    t = np.arange(0.0, 5.0, dt)
    step = 1e6 * (t >= 1.0)
    y1 = apply_sensor_effects(t, step, cfg, 1)
    assert np.abs(y1[t < 1.0 + lat - dt]).max() == 0.0
    k = int(round((1.0 + lat + tau) / dt))
    assert y1[k] / 1e6 == pytest.approx(1.0 - math.exp(-1.0), abs=5e-4)
    k2 = int(round((1.0 + lat + 3 * tau) / dt))
    assert y1[k2] / 1e6 == pytest.approx(1.0 - math.exp(-3.0), abs=5e-4)
    y2 = apply_sensor_effects(t, step, cfg, 2)
    np.testing.assert_allclose(y2, 1.02 * y1 + 500.0, rtol=1e-12)
    # disabled effects: the force itself
    np.testing.assert_array_equal(apply_sensor_effects(t, step, replace_effects(base, []), 1),
                                  step)
    with pytest.raises(InputError, match="uniform"):
        apply_sensor_effects(np.array([0.0, 0.1, 0.3]), np.zeros(3), cfg, 1)


def test_lowpass_equals_the_simulators():
    """The lfilter form is the simulator's piecewise-linear-exact recursion."""
    rng = np.random.default_rng(0)
    t = np.arange(0.0, 30.0, 0.02)
    x = 7e5 + 2e4 * rng.normal(size=t.size)
    for tau in (0.05, 0.5, 3.0):
        np.testing.assert_allclose(_lowpass(t, x, tau), first_order_lowpass(t, x, tau),
                                   rtol=1e-12)


# --- inputs between samples -------------------------------------------------------------------


def test_vessel_path_through_sampled_sinusoids():
    """Heave A sin(w t) sampled at 10 Hz with its rate: the Hermite path at 100 Hz is within
    (w h)^4 / 384 A of the sine (h = 0.1 s); the differenced accelerations (MRU without
    them) within (w h)^2 / 6 A w^2."""
    w, a = 2 * np.pi / 8.0, 0.7
    ts = np.arange(0.0, 60.0, 0.1)
    z = np.zeros_like(ts)
    nan = np.full_like(ts, np.nan)
    mru = MruStream(ts, a * np.sin(w * ts), z, z, a * w * np.cos(w * ts), z, z, nan, z, z)
    t = np.arange(1.0, 59.0, 0.01)
    p = vessel_path(mru, t)
    h = 0.1
    assert np.abs(p[:, 0] - a * np.sin(w * t)).max() < (w * h) ** 4 / 384 * a * 1.01
    assert np.abs(p[:, 3] - a * w * np.cos(w * t)).max() < (w * h) ** 3 / 72 * a * w
    acc = -a * w * w * np.sin(w * t)
    assert np.abs(p[:, 6] - acc).max() < ((w * h) ** 2 / 6 + (w * h) ** 2 / 8) * a * w * w
    np.testing.assert_array_equal(p[:, 7:], 0.0)


def test_winch_payout_path_reproduces_a_cosine_ramp():
    """A 1 m payout at 0.1 m/s with 1 s cosine ramps, sampled at 10 Hz with its speed: the
    Hermite path stays within 1 um of it (linear interpolation: 0.2 mm)."""
    from hoist_estimator.physics.sheave_chain import payout_ramp_m
    tf = np.arange(0.0, 20.0, 0.001)
    pf = payout_ramp_m(tf, 3.0, 1.0, 0.1, 1.0)
    vf = np.gradient(pf, tf)
    ts = tf[::100]
    p = winch_payout_path(ts, pf[::100, None], vf[::100, None], tf)[:, 0]
    assert np.abs(p - pf).max() < 1e-6
    lin = np.interp(tf, ts, pf[::100])
    assert np.abs(lin - pf).max() > 1e-4
    # speeds missing: the PCHIP slopes, still monotone and within 20 um
    p2 = winch_payout_path(ts, pf[::100, None], None, tf)[:, 0]
    assert np.all(np.diff(p2) >= -1e-12) and np.abs(p2 - pf).max() < 2e-5


def test_mru_without_accelerations(frictionless):
    """NaN accelerations (an MRU that does not give them): the path falls back to the cubic
    Hermite through displacements and rates, and the frictionless prediction moves by less than
    5 % of the pin noise (the coupled model takes the vessel through stiffness and damping
    only, M_fp = 0; only the path between samples changes)."""
    cfg, rec, pred = frictionless
    nan = np.full_like(rec.mru.t_s, np.nan)
    mru = dataclasses.replace(rec.mru, heave_accel=nan, roll_accel=nan, pitch_accel=nan)
    p2 = predict_pins(cfg, Recording(rec.t0_ns, mru, rec.pins, rec.states), settle_s=0.0)
    for a, b in zip(pred.traces, p2.traces):
        assert np.max(np.abs(b.model_pin_force_N - a.model_pin_force_N)) < 0.05 * NOISE_N


def test_quintic_path_keeps_the_stick_slip_in_step(base):
    """With friction, free hanging in Hs 2.5 m: the quintic path through the measured
    accelerations predicts the pins to the noise level (same effects in truth and model);
    the cubic path (accelerations not given) leaves more (measured, seed 4: 1.045 vs 1.005)."""
    rec, _ = simulate_lift(base, LiftScenario("free_hanging", 240.0, SeaState(2.5, 10.0), seed=4))
    quintic = predict_pins(base, rec, settle_s=0.0)
    nan = np.full_like(rec.mru.t_s, np.nan)
    mru = dataclasses.replace(rec.mru, heave_accel=nan, roll_accel=nan, pitch_accel=nan)
    cubic = predict_pins(base, Recording(rec.t0_ns, mru, rec.pins, rec.states), settle_s=0.0)
    q = _rms(np.concatenate([tr.residual_N for tr in quintic.traces])) / NOISE_N
    c = _rms(np.concatenate([tr.residual_N for tr in cubic.traces])) / NOISE_N
    assert q < 1.02, q
    assert q < c, (q, c)


# --- the start of the model -------------------------------------------------------------------


def test_settling_after_a_start_in_the_middle_of_a_sea_state(base):
    """A bag cut 150 s into a free-hanging lift in Hs 2 m: the model starts at rest while the
    load moves. Its start transient is ~15 x the noise in the first 10 s; the load's lightly
    damped pendulum modes (15-20 s, 1-3 %) keep it above the noise for minutes (measured,
    6 seeds: 1.15-1.48 x noise at 60-90 s, 1.04-1.15 at 120-150 s); after
    :data:`DEFAULT_SETTLE_S` it is within 20 % of the noise here."""
    cfg = replace_effects(base, [])
    rec, _ = simulate_lift(cfg, LiftScenario("free_hanging", 400.0, SeaState(2.0, 10.0), seed=1))
    cut = predict_pins(cfg, rec, t_start_s=150.0, settle_s=0.0)
    tr = cut.pin("ps", 1)
    since = tr.t_s - cut.model_start_s
    assert cut.model_start_s == pytest.approx(150.0)
    assert _rms(tr.residual_N[since < 10.0]) / NOISE_N > 5.0
    assert _rms(tr.residual_N[(since >= 30.0) & (since < 60.0)]) / NOISE_N > 1.3
    assert _rms(tr.residual_N[since >= DEFAULT_SETTLE_S]) / NOISE_N < 1.2
    settled = predict_pins(cfg, rec, t_start_s=150.0)
    assert settled.pin("ps", 1).t_s[0] == pytest.approx(150.0 + DEFAULT_SETTLE_S)
    assert settled.t_start_s == pytest.approx(150.0 + DEFAULT_SETTLE_S)


# --- bags ----------------------------------------------------------------------------------------


def test_bag_round_trip_gives_the_same_prediction(with_friction, tmp_path):
    cfg, rec, pred = with_friction
    write_recording(rec, tmp_path / "lift")
    back = predict_pins(cfg, read_recording(tmp_path / "lift"), settle_s=0.0)
    assert back.pins == pred.pins
    for a, b in zip(pred.traces, back.traces):
        np.testing.assert_allclose(b.t_s, a.t_s, atol=1e-9)           # stamps are integer ns
        np.testing.assert_array_equal(b.pin_force_N, a.pin_force_N)
        np.testing.assert_allclose(b.model_pin_force_N, a.model_pin_force_N, atol=1.0)


def test_a_window_that_ends_earlier_is_the_prefix_of_the_whole_run(frictionless):
    """The model is causal and the vessel path local: a run to 60 s is the first part of the
    run over the whole bag, to the bit (the diagnosis's fit-window runs rely on it)."""
    cfg, rec, pred = frictionless
    part = predict_pins(cfg, rec, settle_s=0.0, t_end_s=60.0)
    n = part.model_t_s.size
    assert 0 < n < pred.model_t_s.size
    np.testing.assert_array_equal(part.model_t_s, pred.model_t_s[:n])
    np.testing.assert_array_equal(part.model_pin_force_N, pred.model_pin_force_N[:n])


def test_an_edited_motion_stream_is_not_served_a_kept_path(frictionless, monkeypatch):
    """The vessel path is kept by the content of the MRU samples: the same bag with 1 cm more
    heave from 60 s on predicts what a process that never saw the first bag predicts."""
    from hoist_estimator.diagnosis import prediction

    cfg, rec, pred = frictionless
    m = rec.mru
    heave = np.asarray(m.heave_m, float).copy()
    heave[np.asarray(m.t_s) > 60.0] += 0.01
    edited = dataclasses.replace(rec, mru=dataclasses.replace(m, heave_m=heave))
    kept = predict_pins(cfg, edited, settle_s=0.0)
    monkeypatch.setattr(prediction, "_PATHS", prediction._PathCache())
    fresh = predict_pins(cfg, edited, settle_s=0.0)
    np.testing.assert_array_equal(kept.model_pin_force_N, fresh.model_pin_force_N)
    late = pred.model_t_s > 61.0
    assert np.max(np.abs(kept.model_pin_force_N[late] - pred.model_pin_force_N[late])) > 100.0


def test_blas_runs_on_one_thread_inside_and_as_before_after():
    from hoist_estimator.diagnosis.threads import _openblas_libraries, blas_threads

    libs = _openblas_libraries()
    if not libs:
        pytest.skip("no OpenBLAS library found in this process")
    before = [get() for _, get in libs]
    with blas_threads(1) as limited:
        assert limited == len(libs)
        assert [get() for _, get in libs] == [1] * len(libs)
    assert [get() for _, get in libs] == before


# --- errors ------------------------------------------------------------------------------------


def test_bad_recordings_give_one_line_errors(base, frictionless):
    _, rec, _ = frictionless
    with pytest.raises(InputError, match="no load-pin samples") as e:
        predict_pins(base, Recording(rec.t0_ns, rec.mru, [], rec.states))
    assert "\n" not in str(e.value)
    with pytest.raises(InputError, match="no vessel motion"):
        predict_pins(base, Recording(rec.t0_ns, None, rec.pins, rec.states))
    foreign = [PinStream("mc", p.sensor_id, p.t_s, p.pin_force_N) for p in rec.pins[:2]]
    with pytest.raises(InputError, match="crane 'mc' of the recording is not in the config"):
        predict_pins(base, Recording(rec.t0_ns, rec.mru, foreign, rec.states))
    with pytest.raises(InputError, match="crane 'xx' is not in the config"):
        predict_pins(base, rec, cranes=["xx"])
    with pytest.raises(InputError, match="no crane state"):
        predict_pins(base, Recording(rec.t0_ns, rec.mru, rec.pins, rec.states[:1]))
    with pytest.raises(InputError, match="settling"):
        predict_pins(base, rec, settle_s=500.0)


# --- a bag that starts with the load landed (quay lift) ----------------------------------------


@pytest.mark.parametrize("effects", [[], ["sheave_friction"]], ids=["frictionless", "friction"])
def test_landed_start_is_read_from_the_pins_and_the_lift_off_predicted(base, effects):
    """The pins start at ~18 % of the free-hanging load: the model lands the load with the
    support the pins imply (truth: 90 % of the weight) and predicts the lift-off and set-down
    from the payouts. Frictionless the residual is the pin noise; with friction it is the
    noise plus the stick-slip floor of the two long winch runs. A free-hanging bag is not
    taken for landed."""
    cfg = replace_effects(base, effects)
    sc = LiftScenario(name="quay_lift", duration_s=240.0, sea=SeaState(0.08, 5.0), seed=6)
    rec, _ = simulate_lift(cfg, sc)
    pred = predict_pins(cfg, rec, settle_s=0.0)
    w = cfg.load.mass_t * 1000.0 * 9.81
    assert pred.landed_support_N == pytest.approx(0.9 * w, rel=0.01 if effects else 1e-3)
    for tr in pred.traces:
        assert np.ptp(tr.pin_force_N) > 200.0 * NOISE_N          # 0.15 -> 0.8 MN and back
        ratio = _rms(tr.residual_N) / NOISE_N
        if effects:
            assert ratio < 2.0, (tr.crane, tr.sensor_id, ratio)
        else:
            assert ratio == pytest.approx(1.0, abs=0.08), (tr.crane, tr.sensor_id, ratio)


def test_free_hanging_bag_is_not_landed(with_friction):
    _, _, pred = with_friction
    assert pred.landed_support_N == 0.0


# --- the floor: twin runs whose load mass differs by a part in 10^4 ---------------------------


def _linear_floor(cfg, pred, split_s):
    """The floor a linear model would have: every pin force scaled by the load's share of the
    hanging weight times FLOOR_MASS_CHANGE (the blocks and the rigging do not change)."""
    h = pred.segment(split_s, None)
    mm = sum(float(np.nansum(tr.model_pin_force_N ** 2)) for tr in h.traces)
    yy = sum(float(np.nansum((tr.pin_force_N - np.nanmean(tr.pin_force_N)) ** 2))
             for tr in h.traces)
    hanging_t = cfg.load.mass_t + cfg.load.rigging_mass_t + sum(
        cfg.cranes[c].block_mass_kg / 1000.0 for c in pred.cranes)
    return FLOOR_MASS_CHANGE * cfg.load.mass_t / hanging_t * math.sqrt(mm / yy)


def test_floor_is_the_linear_response_without_friction_and_far_more_with_stick_slip(
        frictionless, with_friction):
    """Without friction the twins differ by the weight change itself (the pins scale with the
    hanging weight, 0.906 of which is the load): the floor is that linear response within 3 %.
    With the thesis's stick-slip the same part in 10^4 makes the twins part by more than 5x
    that (measured 25x on this crane_ops bag): the floor is the stick-slip's."""
    ratios = []
    for cfg, rec, pred in (frictionless, with_friction):
        split = pred.t_start_s + 0.5 * (pred.t_end_s - pred.t_start_s)
        ratios.append(floor_gap(cfg, rec, pred, split, settle_s=0.0)
                      / _linear_floor(cfg, pred, split))
    assert ratios[0] == pytest.approx(1.0, abs=0.03), ratios
    assert ratios[1] > 5.0, ratios
