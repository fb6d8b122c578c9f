"""The static level through operations: held while the winches move, corrected by the hoists
and lowers that follow a load change, and a load that rests on its support at the start.

The learner's joint estimate is checked on levels made by eq. (1) of
:mod:`hoist_estimator.estimation.friction_learning` with a known friction scale and a known
error of the level (the analytic model of what the pins show); the held level on the static
filter with pins whose level steps by a friction step or by a load change; the supported
start and a whole ``full_lift`` (lift-off from a barge, operations, set-down) on the coupled
model with friction and load other than the estimator's config.
"""
from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from hoist_estimator.estimation.coupled_plant import CoupledPlant, make_plant
from hoist_estimator.estimation.friction_learning import (FrictionLearner,
                                                          FrictionLearningSettings)
from hoist_estimator.estimation.replay import replay, static_errors_after_operations
from hoist_estimator.estimation.static_filter import CraneLoadFilter, LevelFilterSettings
from hoist_estimator.io.config import load_config
from hoist_estimator.models import friction_parameters
from hoist_estimator.simulation.scenarios import LiftScenario, SeaState, simulate_lift

CFG = load_config()
G = CFG.gravity_m_per_s2
MU_K = CFG.effects.sheave_friction.mu_kin
MU_S = CFG.effects.sheave_friction.mu_stat


def _levels(fl: FrictionLearner, k_true: float, eps0: float, level_sigma0: float, n: int,
            seed: int = 4):
    """Alternate hoists and lowers; the pins show ``(1 + (c_m - 1)(k / k_m)^alpha) / (1 +
    eps)`` with 0.2 % noise, the level's error eps corrected by each decision as the static
    filter does. Returns the remaining eps after each operation."""
    rng = np.random.default_rng(seed)
    fl.level_learning = True            # as after the lift-off, a load change
    a = fl.settings.sensitivity
    eps, var = eps0, level_sigma0 ** 2
    left = []
    for i in range(n):
        k_m = fl.scale
        dev_m = 0.05 * k_m ** a * (1 if i % 2 else -1)
        crane = (1 + dev_m * (k_true / k_m) ** a) / (1 + eps) + rng.normal(0, 0.002)
        d = fl.decide(crane / (1 + dev_m) - 1, 1 + dev_m, crane, k_m, var)
        assert d.friction, d.reason
        eps = (1 + eps) / d.level_factor - 1
        var = d.level_var if np.isfinite(d.level_var) else var
        left.append(eps)
    return left


@pytest.mark.parametrize("k_true,eps0", [(0.6, 0.036), (2.3, -0.03), (1.0, 0.01)])
def test_joint_learner_finds_the_friction_and_the_levels_error(k_true, eps0):
    """A level 1-3.6 % off after a lift-off (the sheaves' slip read with the config's
    friction): hoists and lowers leave levels on both sides of neutral, shifted the same way
    by the level's error, so both come out: within 0.5 % after ten operations (measured:
    0.04-0.33 %, the largest at 2.3 x friction, where the first hoist's level, far below the
    model's, is shared between k and the level by their priors and the lower after it takes
    most of that back)."""
    fl = FrictionLearner.from_prior(MU_K, MU_S)
    left = _levels(fl, k_true, eps0, 0.04, 10)
    assert abs(left[-1]) <= 0.005, left
    assert fl.scale == pytest.approx(k_true, rel=0.06)


def test_joint_learner_with_a_known_level_learns_as_the_scalar_one():
    """With the level's variance next to nothing the joint update is the scalar one of
    eq. (1) (same k within 1 %), and the level is not moved."""
    joint, scalar = FrictionLearner.from_prior(MU_K, MU_S), FrictionLearner.from_prior(MU_K,
                                                                                     MU_S)
    joint.level_learning = True
    rng = np.random.default_rng(8)
    for i in range(8):
        dev_m = 0.05 * (1 if i % 2 else -1)
        crane = 1 + dev_m * 1.6 ** 1.05 + rng.normal(0, 0.002)
        dj = joint.decide(crane / (1 + dev_m) - 1, 1 + dev_m, crane, 1.0, 1e-12)
        scalar.decide(crane / (1 + dev_m) - 1, 1 + dev_m, crane, 1.0)
        assert abs(dj.level_factor - 1) < 1e-5
    assert joint.scale == pytest.approx(scalar.scale, rel=0.01)


def test_joint_learner_still_calls_a_load_change_one():
    """Once friction and level are known, a level 8 % off is no friction."""
    fl = FrictionLearner.from_prior(MU_K, MU_S)
    _levels(fl, 1.2, 0.0, 0.005, 8)
    d = fl.decide(0.08, 0.95, 0.95 * 1.08, fl.scale, 0.002 ** 2)
    assert not d.friction and "load change" in d.reason
    # and the level after it is as uncertain as the friction leaves the pins' level, and at
    # least a share of the model's step (mu_stat / mu_kin may not be the config's)
    share = fl.settings.load_change_step_sigma_rel
    assert fl.level_sigma(0.95) < share * 0.05
    assert d.level_var == pytest.approx((share * 0.05) ** 2)


def test_friction_the_model_cannot_explain_widens_the_level():
    """An operation taken for friction whose step eq. (1) cannot reach (the crane's level
    on the other side of neutral from the model's) is not learned, and leaves the published
    level as uncertain as half the gap between the two, until a load change."""
    fl = FrictionLearner.from_prior(MU_K, MU_S)
    _levels(fl, 1.2, 0.0, 0.005, 8)
    assert fl.unexplained_var == 0.0
    d = fl.decide(1.005 / 0.95 - 1, 0.95, 1.005, fl.scale, 0.0)
    assert d.friction and not d.learned, d.reason
    assert not np.isfinite(d.level_var)           # the level's own estimate is not touched
    assert fl.unexplained_var == pytest.approx((0.5 * (1.005 - 0.95)) ** 2)
    fl.decide(0.08, 0.95, 0.95 * 1.08, fl.scale, 0.0)
    assert fl.unexplained_var == 0.0


def _filter_through_an_operation(step: float, judge=None):
    """Pins at f (c = 1) idle for 20 s, then an operation of 10 s in which the pins step by
    ``step`` [-] in 1 s and stay; returns (t, published level, f) at each pin sample."""
    f0 = 1.0e5
    filt = CraneLoadFilter(f0, 0.001 * f0, 2, LevelFilterSettings())
    out = []
    for k in range(300):
        t = 0.1 * k
        op = 20.0 <= t < 30.0
        z = f0 * (1 + step * min(max(t - 20.0, 0.0), 1.0))
        filt.predict(t, op, 1.0)
        for sid in (1, 2):
            filt.update(t, sid, 1.0, z, 250.0 ** 2, op)
        out.append((t, filt.published_level(t, judge), filt.f))
    return np.array(out)


def test_published_level_holds_through_a_friction_step():
    """A 1 % step of the pins while the winches move (the crane's stick-slip against the
    model's) moves f, not the published level: it stays at the level before."""
    r = _filter_through_an_operation(0.01)
    during = (r[:, 0] >= 20.0) & (r[:, 0] < 30.0)
    assert np.max(np.abs(r[during, 2] / 1.0e5 - 1)) > 0.008      # f followed the pins
    assert np.allclose(r[during, 1], r[during, 1][0])              # the level did not
    assert r[during, 1][0] == pytest.approx(1.0e5, rel=2e-4)


def test_published_level_follows_a_load_change_after_its_persistence():
    """A 10 % step (a load picked up during the hoist): the published level follows f from
    ``load_change_persist_s`` after it went beyond the friction's reach, and stays with it."""
    r = _filter_through_an_operation(0.10)
    persist = LevelFilterSettings().load_change_persist_s
    t, pub, f = r.T
    op = (t >= 20.0) & (t < 30.0)
    first = t[np.argmax(op & (np.abs(pub / 1.0e5 - 1) > 0.015))]   # the level moves
    beyond = t[np.argmax(op & (np.abs(f / 1.0e5 - 1) >= 0.015))]    # f beyond friction
    assert first == pytest.approx(beyond + persist, abs=0.15)
    assert np.all(pub[op & (t >= first)] == f[op & (t >= first)])
    assert np.all(pub[op & (t < first)] == pytest.approx(1.0e5, rel=2e-4))


def test_a_load_resting_on_its_support_is_modelled_with_the_planned_mass():
    """Hooks carrying the rigging only (the load on the barge): the model is the planned
    lift with a support force taking the load's weight, in equilibrium at the measured hook
    loads (it stays there for 10 s at rest)."""
    plant = make_plant(CFG, ["ps", "sb"])
    assert isinstance(plant, CoupledPlant)
    rigging = 0.5 * CFG.load.rigging_mass_t * 1e3 * G
    plant.reset(0.0, {"ps": rigging, "sb": rigging},
                {"ps": np.zeros(4), "sb": np.zeros(4)})
    assert plant.supported
    assert plant.load_mass_kg == pytest.approx(CFG.load.mass_t * 1e3)
    for c in ("ps", "sb"):
        assert plant.output(c).hook_static_N == pytest.approx(rigging, rel=0.02)
    for k in range(1, 101):
        plant.advance(0.1 * k, None, {"ps": np.zeros(4), "sb": np.zeros(4)})
    for c in ("ps", "sb"):
        assert plant.output(c).hook_load_N == pytest.approx(rigging, rel=0.03)


def test_a_free_hanging_load_lighter_than_planned_is_modelled_as_measured():
    plant = make_plant(CFG, ["ps", "sb"])
    half = 0.5 * 0.6 * (CFG.load.mass_t + CFG.load.rigging_mass_t) * 1e3 * G
    plant.reset(0.0, {"ps": half, "sb": half}, {"ps": np.zeros(4), "sb": np.zeros(4)})
    assert not plant.supported
    assert plant.load_mass_kg == pytest.approx(
        0.6 * (CFG.load.mass_t + CFG.load.rigging_mass_t) * 1e3 - CFG.load.rigging_mass_t * 1e3,
        rel=1e-6)


def test_a_load_change_reads_the_level_through_the_models_friction_state():
    """Pin factors 20 % and 10 % high (the common mismatch light hooks on a barge leave) and
    an operation whose change is a load change (a lift-off): the factors' common part goes
    into the level, their difference stays, and every pin's static wire force c b f is kept."""
    f0 = 1.0e5
    filt = CraneLoadFilter(f0, 0.001 * f0, 2, LevelFilterSettings())
    filt.set_pin_factors([1.2, 1.1])
    filt.rule = lambda change, model_level, crane_level, level_var=0.0: (False, 1.0,
                                                                         float("nan"))
    settle = LevelFilterSettings().settle_s
    for k in range(int((32.0 + settle) / 0.1)):
        t = 0.1 * k
        op = 10.0 <= t < 30.0
        scale = 1.0 + 9.0 * min(max(t - 10.0, 0.0) / 20.0, 1.0)       # the load taken
        filt.predict(t, op, 1.0)
        for sid, b in ((1, 1.2), (2, 1.1)):
            filt.update(t, sid, 1.0, b * f0 * scale, 250.0 ** 2, op)
    assert filt.attributions and not filt.attributions[-1][2]       # a load change
    assert filt.b(1) / filt.b(2) == pytest.approx(1.2 / 1.1, rel=1e-3)
    assert 0.5 * (filt.b(1) + filt.b(2)) == pytest.approx(1.0, abs=1e-9)
    assert filt.f == pytest.approx(1.15 * 10.0 * f0, rel=5e-3)


def test_operations_while_the_load_rests_on_its_support_are_not_learned():
    """A friction-sized change in an operation of the hooks on a barge is friction, not
    learned (k and its sigma kept); a lift-off's change is left to the learner."""
    fl = FrictionLearner.from_prior(MU_K, MU_S)
    k0, s0 = fl.scale, fl.log_sigma
    d = fl.decide_supported(0.16, 1.04, 1.2)
    assert d is not None and d.friction and not d.learned
    assert (fl.scale, fl.log_sigma, fl.operations) == (k0, s0, 0)
    assert fl.decide_supported(9.0, 0.95, 10.0) is None


def test_a_start_on_the_barge_covers_sheaves_on_the_other_side_of_neutral():
    """The load on the barge at 2 x the config's mu_kin and 2.3 x its mu_stat: the
    set-down's unloading left the crane's sheaves on the other side of neutral from the
    model's (the hooks' 75 t each read about 25 t light). Before the lift-off the hook load is
    within 2 sigma in >= 95 % of the samples, with a sigma of at most half the hooks' load."""
    f = CFG.effects.sheave_friction
    sc = LiftScenario("full_lift", 600.0, SeaState(1.75, 9.5), seed=7,
                      friction=friction_parameters(CFG, mu_kin=2.0 * f.mu_kin,
                                                   mu_stat=2.3 * f.mu_stat))
    rec, _ = simulate_lift(CFG, sc)
    res = replay(CFG, rec.without_truth())
    rigging = 0.5 * CFG.load.rigging_mass_t * 1e3 * G
    for c in ("ps", "sb"):
        est, tr = res.estimates[c], rec.truth_of(c)
        before = est["t_s"] < rec.meta["phases_s"]["transfer"][0] - 5.0
        h = np.interp(est["t_s"], tr.t_s, tr.hook_load_N)
        err, sig = est["hook_load_N"][before] - h[before], est["hook_load_sigma_N"][before]
        assert np.mean(err) < -0.2 * rigging                  # the other side of neutral
        assert np.mean(np.abs(err) <= 2.0 * sig) >= 0.95
        assert np.max(sig) <= 0.5 * rigging


@pytest.fixture(scope="module", params=[False, True], ids=["", "barge_operations"])
def full_lift(request):
    """A full lift in waves: the load 3 % heavier than planned, friction 1.4 x the config's
    (mu_stat 1.2 x), lift-off under a long hoist, free hanging with operations, set-down;
    and the same with the hooks lowered and hoisted on the barge before the lift-off."""
    f = CFG.effects.sheave_friction
    truth = dataclasses.replace(CFG, load=dataclasses.replace(
        CFG.load, mass_t=1.03 * (CFG.load.mass_t + CFG.load.rigging_mass_t)
        - CFG.load.rigging_mass_t))
    sc = LiftScenario("full_lift", 900.0, SeaState(1.5, 9.0), seed=21,
                      friction=friction_parameters(CFG, mu_kin=1.4 * f.mu_kin,
                                                   mu_stat=1.2 * f.mu_stat),
                      barge_operations=request.param)
    rec, _ = simulate_lift(truth, sc)
    return rec, replay(CFG, rec.without_truth())


def test_full_lift_operations_on_the_barge_teach_no_friction(full_lift):
    """The hooks' lower and hoist on the barge (block and rigging, swung by the waves) leave
    the learner where it was; the lift-off is a load change, learned from the operations
    after it to within 10 % of the crane's mu_kin."""
    rec, res = full_lift
    n_barge = 2 if len(rec.meta["operations"]) and rec.meta["operations"][0][0] < 10.0 else 0
    for c in ("ps", "sb"):
        fl = res.estimator.friction(c)
        for d in fl.decisions[:n_barge]:
            assert d.friction and not d.learned and "support" in d.reason, d.reason
            assert d.scale_after == 1.0
        assert not fl.decisions[n_barge].friction                    # the lift-off
        assert fl.scale == pytest.approx(1.4, rel=0.10)


def test_full_lift_static_level_after_the_operations(full_lift):
    """After the lift-off the level is the one read through the config's friction; the
    free-hanging operations correct it: within 0.5 % 40 s after the free-hanging operations
    from the third on."""
    rec, res = full_lift
    for c in ("ps", "sb"):
        errs = [e for t, e in static_errors_after_operations(res, rec, c)
                if 230.0 < t < 660.0]
        assert len(errs) >= 5
        assert all(abs(e) <= 0.005 for e in errs[2:]), (c, errs)


def test_full_lift_sigma_covers_the_error_from_the_start(full_lift):
    """|hook load - truth| <= 2 sigma for >= 95 % of the samples, the load on the barge
    before the lift-off (read through the model's guess of the sheaves' state) and after the
    set-down included."""
    rec, res = full_lift
    for c in ("ps", "sb"):
        est, tr = res.estimates[c], rec.truth_of(c)
        ok = np.isfinite(est["plc_load_N"])
        h = np.interp(est["t_s"], tr.t_s, tr.hook_load_N)
        inside = np.abs(est["hook_load_N"] - h) <= 2.0 * est["hook_load_sigma_N"]
        assert np.mean(inside[ok]) >= 0.95, (c, float(np.mean(inside[ok])))


def test_full_lift_raises_no_alarm_the_truth_does_not_call_for(full_lift):
    """No INPUT_INVALID, SENSOR_DISAGREE, MODEL_DIVERGENCE, SLACK_WIRE or OVERLOAD: the pins
    are sound and the load is within the crane's capacity, at the set-down's end too (the
    hooks carry the rigging only)."""
    _, res = full_lift
    raised = {a.code for a in res.alarms if a.level > 0} - {"DAF_EXCEEDED"}
    assert raised == set(), raised
