"""Friction steps at the measuring sheaves (thesis 3.2, 4.7) and the friction series.

Scenario (thesis 4.6-4.7): 3000 t hanging in the 4x20 Thialf reeving, each winch hoists (or
lowers) 1.0 m at 0.1 m/s from t = 1 s, then 60 s rest.  The winch speed ramps up and down over
1 s (a real drive does; an instant speed step excites the lightly damped heave mode, whose phase
at the stop then decides the last stick-slip events next to the measuring sheave and scatters
the final reading by about +-0.7 percentage points with the hoisted distance).

The reading after the operation sits on discrete levels about 0.3 pp apart (set by the last
stick-slip events of the sheaves next to the measuring sheave), which is why the thesis target
is checked with +-0.5 pp.
"""
from __future__ import annotations

import numpy as np
import pytest

from hoist_estimator.physics.friction import FrictionParameters, sheave_efficiency
from hoist_estimator.physics.loadpin import correction_factor, plc_load
from hoist_estimator.physics.reeving import ReevingGeometry, build_reeving
from hoist_estimator.physics.sheave_chain import ReevingModel, payout_ramp_m
from hoist_estimator.physics.statics import geometric_fall_tensions_N

G = 9.81
THIALF = build_reeving(ReevingGeometry())
BALDER = build_reeving(ReevingGeometry(arrangement="balder"))
T_OUT = np.arange(0.0, 72.0 + 1e-9, 0.1)
_cache: dict = {}


def operation(direction: float, load_kg: float = 3000e3, topo=THIALF,
              friction: FrictionParameters = FrictionParameters()):
    """Run the thesis operation.

    Returns (model after the rest, mean fall tensions of the constant-speed phase
    (n_winches, falls_per_winch) far end first, measuring wire forces (n_t, n_sensors),
    step [%] of their sum relative to t = 0).
    """
    key = (direction, load_kg, topo.arrangement, friction)
    if key in _cache:
        return _cache[key]
    model = ReevingModel(topo, friction=friction)
    model.settle_static(load_kg)
    pay = np.repeat(payout_ramp_m(T_OUT, 1.0, direction * 1.0, 0.1, 1.0)[:, None],
                    topo.n_winches, axis=1)
    run = model.run(T_OUT, pay, record_tensions=True)
    # fall forces averaged over the constant-speed phase (single sheaves near the far end,
    # where the wire moves slowest, stick-slip: a snapshot can catch one stuck)
    steady = (T_OUT >= 5.0) & (T_OUT <= 11.0)
    falls_mid = run.segment_tension_N[steady][:, topo.fall_segments].mean(axis=0)
    wire = run.measuring_wire_force_N
    total = wire.sum(axis=1)
    step = (total / total[0] - 1.0) * 100.0
    assert model.nonconverged_steps == 0
    _cache[key] = (model, falls_mid, wire, step)
    return _cache[key]


def test_hoisting_gives_minus_5_percent_step_still_there_after_60_s():
    model, _, wire, step = operation(-1.0)
    assert step[-1] == pytest.approx(-5.0, abs=0.5)
    # the step is there right after the operation (ends at t = 12 s) and does not creep back
    after = T_OUT >= 13.0
    assert np.ptp(step[after]) < 1e-6
    # PLC view (eq. 3.2, 3.3): reading x C_f must give the true load; hoisting needs C_f > 1
    true = model.suspended_mass_kg * G
    reading = plc_load(wire[-1], falls=80)
    assert reading == pytest.approx(true * (1 + step[-1] / 100), rel=1e-9)
    cf = correction_factor(true, reading - true)
    assert cf == pytest.approx(1.05, abs=0.006)


def test_lowering_gives_plus_5_percent_step_still_there_after_60_s():
    _, _, _, step = operation(+1.0)
    assert step[-1] == pytest.approx(+5.0, abs=0.5)
    assert np.ptp(step[T_OUT >= 13.0]) < 1e-6


@pytest.mark.parametrize("direction", [-1.0, 1.0])
def test_fall_forces_monotonic_from_measuring_sheave_to_winch(direction):
    _, falls, _, _ = operation(direction)
    d = np.diff(falls, axis=1)           # rows: winch, far end (measuring sheave) first
    if direction < 0:                    # hoisting: rising towards the winch
        assert np.all(d > 0.0)
    else:                                # lowering: falling towards the winch
        assert np.all(d < 0.0)


def test_balder_like_arrangement_gives_opposite_steps():
    _, falls_h, _, step_h = operation(-1.0, topo=BALDER)
    _, falls_l, _, step_l = operation(+1.0, topo=BALDER)
    assert step_h[-1] > 2.0 and step_l[-1] < -2.0        # thesis 4.7: Balder sees the opposite
    assert np.all(np.diff(falls_h, axis=1) > 0) and np.all(np.diff(falls_l, axis=1) < 0)


@pytest.mark.parametrize("direction", [-1.0, 1.0])
def test_step_in_percent_independent_of_load(direction):
    steps = [operation(direction, load)[3][-1] for load in (1000e3, 3000e3, 7000e3)]
    assert np.ptp(steps) < 0.5
    for s in steps:
        assert s == pytest.approx(5.0 * direction, abs=0.5)


@pytest.mark.parametrize("direction", [-1.0, 1.0])
def test_fall_tensions_follow_geometric_series_of_sheave_efficiency(direction):
    """While hoisting/lowering every axle sheave slips: T_(k+1) = T_k / eta (hoisting) with
    eta = (1 - mu r/R) / (1 + mu r/R).  Mean over the constant-speed phase, thesis friction,
    within 1 %; with mu_stat = mu_kin (no stick-slip) the ratio holds to 1e-4 per sheave."""
    model = ReevingModel(THIALF)
    model.settle_static(3000e3)
    weight = model.suspended_mass_kg * G
    t = np.arange(0.0, 11.0 + 1e-9, 0.1)
    pay = np.repeat(payout_ramp_m(t, 1.0, direction, 0.1, 1.0)[:, None], 4, axis=1)
    run = model.run(t, pay, record_tensions=True)
    steady = (t >= 5.0) & (t <= 11.0)
    falls = run.segment_tension_N[steady][:, THIALF.fall_segments].mean(axis=0)
    eta = sheave_efficiency(model.friction.mu_kin, model.sheave.friction_radius_m,
                            model.sheave.radius_m)
    expected = geometric_fall_tensions_N(weight, 20, 4, eta, hoisting=direction < 0)
    np.testing.assert_allclose(falls, expected, rtol=0.01)
    # Coulomb friction without the static peak: the series holds sheave by sheave
    coulomb = ReevingModel(THIALF, friction=FrictionParameters(mu_kin=0.261, mu_stat=0.261))
    coulomb.settle_static(3000e3)
    run = coulomb.run(t, pay, record_tensions=True)
    falls = run.segment_tension_N[steady][:, THIALF.fall_segments].mean(axis=0)
    ratio = falls[:, 1:] / falls[:, :-1]
    np.testing.assert_allclose(ratio, 1.0 / eta if direction < 0 else eta, rtol=1e-4)
    np.testing.assert_allclose(falls, expected, rtol=2e-3)
