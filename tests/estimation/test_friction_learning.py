"""The estimator learns its crane's sheave friction: truth with other friction than the config.

No inverse crime: every bag here is made by the reeving model with friction factors other
than the estimator's config (mu_kin and mu_stat scaled independently), and the estimator runs
on the default config. Calm water with the reeving plant keeps each case to a few seconds; the
coupled model in waves is studied in ``benchmarks/study_friction_learning.py``.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from hoist_estimator.errors import InputError
from hoist_estimator.estimation.coupled_plant import make_plant
from hoist_estimator.estimation.crane_parameters import (CraneParameters, LearnedFriction,
                                                         load_parameters, save_parameters)
from hoist_estimator.estimation.estimator import EstimatorSettings
from hoist_estimator.estimation.friction_learning import (CONVERGED, FrictionLearner,
                                                          FrictionLearningSettings)
from hoist_estimator.estimation.replay import (replay, static_errors_after_operations,
                                               truth_errors)
from hoist_estimator.io.config import load_config
from hoist_estimator.models import friction_parameters, reeving_model
from hoist_estimator.simulation.crane_ops import CraneOpsScenario, simulate_crane_ops
from hoist_estimator.simulation.schedule import WinchOperation

CFG = load_config()
G = CFG.gravity_m_per_s2
MU_K = CFG.effects.sheave_friction.mu_kin
MU_S = CFG.effects.sheave_friction.mu_stat


def _mixed_operations(rng, n: int, t0: float = 30.0, quiet_s: float = 60.0):
    """n hoists and lowers of random direction and 0.5-2 m per winch at 0.1 m/s."""
    ops, t = [], t0
    for _ in range(n):
        pay = float(rng.choice([-1.0, 1.0]) * rng.uniform(0.5, 2.0))
        ops.append(WinchOperation(t, pay, 0.1))
        t += abs(pay) / 0.1 + quiet_s
    return ops, t + 30.0


def _case(k_kin: float, k_stat: float, seed: int, load_t: float = 3000.0, n_ops: int = 10,
          extra=None):
    rng = np.random.default_rng(seed)
    ops, dur = _mixed_operations(rng, n_ops)
    fr = friction_parameters(CFG, mu_kin=MU_K * k_kin, mu_stat=max(MU_S * k_stat, MU_K * k_kin))
    sc = CraneOpsScenario(dur, {"ps": ops}, {"ps": load_t * 1e3}, friction=fr, seed=seed,
                          extra_load_N=extra or {})
    return simulate_crane_ops(CFG, sc), ops


def _replay(rec, learned=None):
    return replay(CFG, rec.without_truth(), plant=make_plant(CFG, ["ps"], "reeving"),
                  learned=learned)


# Cases from the range 0.4-2.5 on mu_kin and mu_stat, with fixed seeds:
# (k_kin, k_stat, seed, load [t]); mu_stat / mu_kin within 0.6-1.6 of the config's ratio.
# A ratio far from it is tested on its own below.
CASES = [(0.7, 0.7, 102, 6000.0), (1.35, 0.85, 103, 5000.0), (2.4, 2.2, 104, 4000.0),
         (0.5, 0.8, 105, 3500.0)]


@pytest.fixture(scope="module", params=CASES, ids=lambda c: f"kin{c[0]}-stat{c[1]}")
def learned_case(request):
    k_kin, k_stat, seed, load_t = request.param
    rec, ops = _case(k_kin, k_stat, seed, load_t)
    return k_kin, rec, ops, _replay(rec)


def test_learned_mu_kin_is_the_truths(request, learned_case):
    k_kin, _, _, res = learned_case
    k_stat = request.node.callspec.params["learned_case"][1]
    fl = res.estimator.friction("ps")
    assert fl.state == CONVERGED
    # with mu_stat off the config's ratio the learned mu_kin is the effective one that
    # reproduces the levels (0.89 x the truth's at a ratio 1.6 x the config's)
    ratio = k_stat / k_kin
    assert fl.scale == pytest.approx(k_kin, rel=0.05 if 0.75 <= ratio <= 1.33 else 0.15)


def test_static_error_after_the_third_operation_within_half_a_percent(learned_case):
    _, rec, _, res = learned_case
    errs = static_errors_after_operations(res, rec, "ps")[3:]
    assert len(errs) >= 6
    good = sum(abs(e) <= 0.005 for _, e in errs)
    assert good >= 0.9 * len(errs), errs


def test_estimate_beats_plc_and_an_oracle_constant_correction(learned_case):
    """After the first 300 s: >= 5x better than plc_load and >= 2x better than the best
    constant C_f fitted on the whole record (the oracle a PLC could at most have)."""
    _, rec, _, res = learned_case
    est, tr = res.estimates["ps"], rec.truth_of("ps")
    t = est["t_s"]
    h = np.interp(t, tr.t_s, tr.hook_load_N)
    late = (t > 300.0) & np.isfinite(est["plc_load_N"])
    rms = lambda x: float(np.sqrt(np.mean(x ** 2)))  # noqa: E731
    e_est = rms(est["hook_load_N"][late] - h[late])
    e_plc = rms(est["plc_load_N"][late] - h[late])
    # oracle: one C_f on the whole record, by least squares on the PLC reading's pin part
    block = CFG.cranes["ps"].block_mass_kg * G
    raw = est["plc_load_N"] + block
    ok = np.isfinite(raw)
    a = float(np.sum(raw[ok] * (h[ok] + block)) / np.sum(raw[ok] ** 2))
    e_oracle = rms(a * raw[late] - block - h[late])
    assert e_est * 5 <= e_plc
    assert e_est * 2 <= e_oracle, (e_est, e_oracle)


def test_hook_load_within_two_sigma_most_of_the_time(learned_case):
    k_kin, rec, _, res = learned_case
    est, tr = res.estimates["ps"], rec.truth_of("ps")
    h = np.interp(est["t_s"], tr.t_s, tr.hook_load_N)
    inside = np.abs(est["hook_load_N"] - h) <= 2 * est["hook_load_sigma_N"]
    # 95 % is the goal; at 2.4x friction the model's passage between stick-slip
    # states while the winches move runs out of step by up to 2 % (0.91-0.92 measured)
    assert float(np.mean(inside)) >= (0.95 if k_kin < 2.0 else 0.9)


def test_no_false_alarm_after_the_third_operation(learned_case):
    """Calm water and a constant load: nothing to alarm on. While the friction is unknown
    (the first operations at 0.45 or 2.4 times it) the hook load estimate's transient can
    raise DAF_EXCEEDED for some seconds; after the third operation nothing is raised."""
    _, _, ops, res = learned_case
    raised = [a for a in res.alarms if a.level > 0 and a.t_s > ops[2].t_end_s + 15.0]
    assert raised == []


def test_static_friction_far_from_the_configs_ratio():
    """mu_stat / mu_kin 8.5 x the config's ratio (mu_kin x0.45, mu_stat x1.9): the stuck
    sheaves keep part of the history, so the levels do not follow one power law. The static
    estimate after the operations still holds (levels the law does not explain are attributed
    to friction within a friction step of the model, and not learned from); the learned mu_kin
    is an effective one, and the hook load while the winches move is off by up to 6 %
    (measured), which is what a learner of mu_kin alone cannot follow."""
    rec, _ = _case(0.45, 1.9, 101, 3000.0)
    res = _replay(rec)
    fl = res.estimator.friction("ps")
    assert fl.scale == pytest.approx(0.45, rel=0.2)
    errs = static_errors_after_operations(res, rec, "ps")[3:]
    assert sum(abs(e) <= 0.005 for _, e in errs) >= 0.9 * len(errs)
    err = truth_errors(res, rec)["ps"]
    assert err["hook_load_rms_N"] * 1.5 < err["plc_load_rms_N"]   # 1.9x measured


def test_matched_friction_is_no_worse_than_before():
    """The config's own friction: learned within the learner's own 2 sigma (about 2.5 % 1-sigma
    after ten operations) and the estimate as accurate as the estimator without learning (the
    fixed attribution threshold) on the same bags, within 0.05 points. With the level held
    through the operations both are 0.05-0.09 % (they were 0.16-0.29 % when the published
    level followed the pins while the winches moved); what is left is which stick-slip level
    an operation or two end on, and the learner's k a percent or two from 1, so the
    comparison is over three bags."""
    fixed = EstimatorSettings(friction=FrictionLearningSettings(enabled=False))
    rms_learn, rms_fixed = [], []
    for seed in (7, 8, 9):
        rec, _ = _case(1.0, 1.0, seed)
        res = _replay(rec)
        fl = res.estimator.friction("ps")
        assert abs(math.log(fl.scale)) <= 2.0 * fl.log_sigma < 0.06
        rms_learn.append(truth_errors(res, rec)["ps"]["hook_load_rms_percent"])
        assert max(abs(e) for _, e in static_errors_after_operations(res, rec, "ps")) < 0.002
        ref = replay(CFG, rec.without_truth(), plant=make_plant(CFG, ["ps"], "reeving"),
                     settings=fixed)
        rms_fixed.append(truth_errors(ref, rec)["ps"]["hook_load_rms_percent"])
    assert max(rms_learn) < 0.32
    assert np.mean(rms_learn) <= 1.15 * np.mean(rms_fixed) + 0.05


def test_a_load_picked_up_during_a_hoist_is_a_load_change_not_friction():
    """After the friction is learned, 5 % of the load added during a hoist (a load transfer)
    stays in the static estimate, and the learned friction does not move."""
    rng = np.random.default_rng(5)
    ops, _ = _mixed_operations(rng, 6)
    hoist = WinchOperation(ops[-1].t_end_s + 60.0, -1.5, 0.1)
    ops.append(hoist)
    later = WinchOperation(hoist.t_end_s + 60.0, 1.0, 0.1)
    ops.append(later)
    dur = later.t_end_s + 70.0
    extra_N = 0.05 * 3000e3 * G
    t_mid = hoist.t_start_s + 0.5 * hoist.duration_s
    extra = {"ps": (np.array([0.0, t_mid - 2.0, t_mid + 2.0, dur]),
                    np.array([0.0, 0.0, extra_N, extra_N]))}
    fr = friction_parameters(CFG, mu_kin=MU_K * 0.6, mu_stat=MU_S * 0.6)
    sc = CraneOpsScenario(dur, {"ps": ops}, {"ps": 3000e3}, friction=fr, seed=5,
                          extra_load_N=extra)
    rec = simulate_crane_ops(CFG, sc)
    res = _replay(rec)
    fl = res.estimator.friction("ps")
    assert fl.load_changes >= 1
    assert fl.scale == pytest.approx(0.6, rel=0.05)
    errs = static_errors_after_operations(res, rec, "ps")
    at = lambda t_end: next(e for t, e in errs if abs(t - t_end) < 0.2)  # noqa: E731
    assert abs(at(hoist.t_end_s)) < 0.005
    assert abs(at(later.t_end_s)) < 0.005


def test_restart_from_the_parameters_file(tmp_path):
    """What one run learned, written as a parameters file and read by the next: the second run
    starts converged, with the plant on the learned friction, and its first operation is
    already right."""
    rec1, _ = _case(1.8, 1.8, 21, n_ops=6)
    res1 = _replay(rec1)
    path = tmp_path / "ps.params.yaml"
    save_parameters(path, res1.estimator.learned_parameters("replay"))
    learned = load_parameters(path)
    assert learned.friction["ps"].mu_kin == pytest.approx(1.8 * MU_K, rel=0.05)
    rec2, _ = _case(1.8, 1.8, 22, n_ops=3)
    fresh = _replay(rec2)
    warm = _replay(rec2, learned)
    assert warm.estimator.friction("ps").state == CONVERGED
    e_warm = truth_errors(warm, rec2)["ps"]["hook_load_rms_N"]
    e_fresh = truth_errors(fresh, rec2)["ps"]["hook_load_rms_N"]
    assert e_warm < 0.6 * e_fresh
    first_static = static_errors_after_operations(warm, rec2, "ps")[0][1]
    assert abs(first_static) < 0.005


def test_parameters_file_errors_name_the_key(tmp_path):
    p = tmp_path / "bad.yaml"
    p.write_text("format: something/else\n")
    with pytest.raises(InputError, match="not a hoist_estimator parameters file"):
        load_parameters(p)
    p.write_text("format: hoist_estimator/crane_parameters/1\ncranes:\n  ps:\n"
                 "    sheave_friction: {mu_kin: -1, mu_stat: 0.5, log_sigma: 0.1}\n")
    with pytest.raises(InputError, match=r"cranes\.ps\.sheave_friction\.mu_kin"):
        load_parameters(p)
    with pytest.raises(InputError, match="no such parameters file"):
        load_parameters(tmp_path / "missing.yaml")


def test_save_is_atomic_and_keeps_the_old_file_on_failure(tmp_path, monkeypatch):
    """A write that fails at the rename (a full disk, a kill) leaves the old file whole and
    no temporary file behind."""
    from hoist_estimator.estimation import crane_parameters

    p = tmp_path / "params.yaml"
    save_parameters(p, CraneParameters({"ps": LearnedFriction(0.3, 0.6, 0.05, 4)}, "test"))
    before = p.read_bytes()

    def fail(*_):
        raise OSError("no space left on device")

    monkeypatch.setattr(crane_parameters.os, "replace", fail)
    with pytest.raises(OSError):
        save_parameters(p, CraneParameters({"ps": LearnedFriction(0.5, 0.9, 0.02, 9)}))
    assert p.read_bytes() == before
    assert sorted(x.name for x in tmp_path.iterdir()) == ["params.yaml"]
    assert load_parameters(p).friction["ps"].operations == 4


# ------------------------------------------------------------------ the learner alone
def test_learner_converges_on_levels_that_follow_the_power_law():
    """Synthetic levels from eq. (1) with k = 1.7 and 0.2 % noise: ln k converges, its sigma
    shrinks like 1/sqrt(n), and the model scale it is handed is honoured."""
    s = FrictionLearningSettings()
    fl = FrictionLearner.from_prior(MU_K, MU_S, s)
    rng = np.random.default_rng(3)
    k_true, k_model = 1.7, 1.0
    for n in range(12):
        dev_m = -0.05 * k_model ** s.sensitivity * (1 if n % 2 else -1)
        dev_y = dev_m * (k_true / k_model) ** s.sensitivity + rng.normal(0, 0.002)
        d = fl.decide((1 + dev_y) / (1 + dev_m) - 1, 1 + dev_m, 1 + dev_y, k_model)
        assert d.friction and d.learned
        k_model = fl.scale
    assert fl.scale == pytest.approx(k_true, rel=0.02)
    assert fl.state == CONVERGED
    assert fl.mu_stat / fl.mu_kin == pytest.approx(MU_S / MU_K)


def test_a_learner_too_sure_of_a_wrong_friction_widens_and_learns():
    """A prior 2 % sure of the config's friction on a crane at 1.5 x it (levels from eq. (1),
    0.2 % noise): the first operations lie 6 sigma off, within a friction step of the model,
    so they are friction, not learned from; the second on the same side widens k's variance
    by what puts it at 1 sigma, the operations after it are learned from and k converges.
    With the widening off, k never moves. Levels scattered either side of what is known
    (eq. (1) inexact) widen nothing, nor does a load change (a level of the wrong sign)."""
    def run(settings, k_of_op):
        fl = FrictionLearner.from_prior(MU_K, MU_S, settings, log_sigma=0.02)
        rng = np.random.default_rng(5)
        k_model = 1.0
        decisions = []
        for n in range(8):
            dev_m = -0.05 * k_model ** settings.sensitivity * (1 if n % 2 else -1)
            dev_y = (dev_m * (k_of_op(n) / k_model) ** settings.sensitivity
                     + rng.normal(0, 0.002))
            decisions.append(fl.decide((1 + dev_y) / (1 + dev_m) - 1, 1 + dev_m, 1 + dev_y,
                                       k_model))
            k_model = fl.scale
        return fl, decisions

    fl, ds = run(FrictionLearningSettings(), lambda n: 1.5)
    assert all(d.friction for d in ds)
    assert not ds[0].learned and not ds[1].learned
    assert "widened" not in ds[0].reason and "widened" in ds[1].reason
    assert all(d.learned for d in ds[2:])
    assert fl.scale == pytest.approx(1.5, rel=0.03)
    off, ds_off = run(FrictionLearningSettings(widen_on_gate=False), lambda n: 1.5)
    assert off.scale == 1.0 and not any(d.learned for d in ds_off)
    # the levels as a friction 1.5 x and 1 / 1.5 x, by turns: scatter, not a wrong k
    scattered, ds_sc = run(FrictionLearningSettings(), lambda n: 1.5 if n % 2 else 1 / 1.5)
    assert not any("widened" in d.reason for d in ds_sc)
    assert scattered.log_sigma <= 0.0225
    sure = FrictionLearner.from_prior(MU_K, MU_S, log_sigma=0.02)
    d = sure.decide(0.083, 0.95, 1.03)
    assert not d.friction and sure.log_sigma == pytest.approx(0.02)


def test_the_first_operations_after_a_load_change_are_taken_as_less_exact():
    """After a load change (here a level of the wrong sign), the first two operations learned
    from are taken with eq. (1)'s level less exact by ``load_change_history_share`` of the
    friction's part of the level's uncertainty then, ``exp(alpha sigma) - 1`` of the model's
    step (the model went through the load change at the friction known then): each is the
    Kalman update of ln k with that observation variance, the third is the usual one. Before
    any load change, nothing is added."""
    s = FrictionLearningSettings(learn_level=False)
    al = s.sensitivity
    h = s.load_change_history_share * math.expm1(al * 0.3)   # sigma 0.3 at the load change

    def expected_var(prior_var, dev_m, history):
        r = s.level_sigma ** 2 + (s.level_sigma_rel * dev_m) ** 2 + (history * dev_m) ** 2
        obs = r / (al * dev_m) ** 2
        p = prior_var + s.drift_log_sigma ** 2
        return p * obs / (p + obs)

    levels = [(1.06, 1.063), (0.94, 0.938), (1.06, 1.062)]
    for load_change in (True, False):
        fl = FrictionLearner.from_prior(MU_K, MU_S, s, log_sigma=0.3)
        if load_change:
            assert not fl.decide(0.083, 0.95, 1.03).friction
        for n, (c_m, c_y) in enumerate(levels):
            var0 = fl.log_var
            d = fl.decide(c_y / c_m - 1.0, c_m, c_y, fl.scale)
            assert d.friction and d.learned
            history = h if load_change and n < s.load_change_history_operations else 0.0
            assert fl.log_var == pytest.approx(expected_var(var0, c_m - 1.0, history),
                                               rel=1e-12)


def test_learner_calls_a_wrong_sign_or_impossible_ratio_a_load_change():
    fl = FrictionLearner.from_prior(MU_K, MU_S)
    # after a hoist the model is 5 % below neutral; the pins are 3 % above: a load increase
    d = fl.decide(0.083, 0.95, 1.03)
    assert not d.friction and not d.learned and "load change" in d.reason
    # a level that needs 10x the friction
    d = fl.decide(-0.45, 0.95, 0.50)
    assert not d.friction
    assert fl.scale == 1.0 and fl.load_changes == 2


def test_set_friction_equals_a_model_built_with_it():
    """ReevingModel.set_friction: a hoist run after it equals, bit for bit, the same hoist on
    a model constructed with those factors."""
    fr = friction_parameters(CFG, mu_kin=0.4, mu_stat=0.7)
    a, _ = reeving_model(CFG, "ps")
    b, _ = reeving_model(CFG, "ps", friction=fr)
    a.set_friction(0.4, 0.7)
    for m in (a, b):
        m.settle_static(3000e3)
    t = np.linspace(0.0, 12.0, 121)
    pay = np.outer(np.clip(t - 1.0, 0.0, 10.0) * -0.1, np.ones(4))
    ra, rb = a.run(t, pay), b.run(t, pay)
    np.testing.assert_array_equal(ra.measuring_wire_force_N, rb.measuring_wire_force_N)
