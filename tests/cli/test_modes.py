"""``hoist-estimator modes``: natural periods with a description of each mode (thesis 5.3)."""
from __future__ import annotations

import json
import math

import numpy as np
import pytest

from hoist_estimator.cli import main
from hoist_estimator.io.config import load_config
from hoist_estimator.models import coupled_lift

G = 9.81


def _modes(capsys, *args):
    assert main(["modes", "--json", *args]) == 0
    return json.loads(capsys.readouterr().out)


def _heave_period_two_mass(cfg, crane, load_kg, k_hoist):
    """Analytic heave period of the chain tip -k_hoist- block -4 slings- load (vertical)."""
    c = cfg.cranes[crane]
    sx, sy = c.rigging.sling_half_spread_m
    h = cfg.load.sling_height_m
    length = math.sqrt(sx * sx + sy * sy + h * h)
    cos2 = (h / length) ** 2
    tension = load_kg * G / 4 / (h / length)
    k_sling = 4 * (cfg.load.sling_ea_N / length * cos2 + tension / length * (1 - cos2))
    m = np.diag([c.block_mass_kg, load_kg])
    k = np.array([[k_hoist + k_sling, -k_sling], [-k_sling, k_sling]])
    lam = np.linalg.eigvals(np.linalg.solve(m, k)).real.min()
    return 2 * math.pi / math.sqrt(lam)


def test_dual_lift_modes(capsys):
    cfg = load_config()
    out = _modes(capsys)
    assert out["cranes"] == ["ps", "sb"]
    modes = out["modes"]
    periods = [m["period_s"] for m in modes]
    assert len(modes) == 12 and all(p > 0 for p in periods)
    assert periods == sorted(periods, reverse=True)
    assert all(0 < m["damping_ratio"] < 0.1 for m in modes)
    heave = [m for m in modes if m["description"] == "heave of load on hoist wires"]
    assert len(heave) == 1
    # symmetric dual lift: each crane carries half the load in its own two-mass chain
    load = (cfg.load.mass_t + cfg.load.rigging_mass_t) * 1000.0 / 2
    ref = _heave_period_two_mass(cfg, "ps", load, out["hoist_stiffness_N_per_m"]["ps"])
    assert heave[0]["period_s"] == pytest.approx(ref, rel=0.01)
    # the pendulum swings of a 25 m + 65 m suspension are the long periods
    assert "pendulum" in modes[0]["description"] and periods[0] > 10
    assert out["static_hoist_tension_t"]["ps"] == pytest.approx(
        load / 1000.0 + cfg.cranes["ps"].block_mass_kg / 1000.0, rel=1e-6)


def test_single_lift_and_effects(capsys):
    cfg = load_config()
    single = _modes(capsys, "--cranes", "ps", "--effects", "")
    # one hook: the load's yaw has no restoring (a mechanism)
    assert single["modes"][0]["period_s"] is None
    assert single["modes"][0]["description"].startswith("yaw of load")
    load = (cfg.load.mass_t + cfg.load.rigging_mass_t) * 1000.0
    heave = [m for m in single["modes"] if "heave of load" in m["description"]
             and "hoist wires" in m["description"]]
    ref = _heave_period_two_mass(cfg, "ps", load, single["hoist_stiffness_N_per_m"]["ps"])
    assert heave and heave[0]["period_s"] == pytest.approx(ref, rel=0.02)
    more = _modes(capsys, "--effects", "block_rotation,boom_flexibility")
    assert len(more["modes"]) == 12 + 2 + 2                   # block tilts, boom rotations
    assert any("boom" in m["description"] for m in more["modes"])
    assert sorted(more["effects"]) == ["block_rotation", "boom_flexibility"]


def test_text_output_and_errors(capsys):
    assert main(["modes"]) == 0
    text = capsys.readouterr().out
    assert "natural periods of the dual lift" in text and "heave of load on hoist wires" in text
    assert main(["modes", "--cranes", "xx"]) == 1
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "unknown crane 'xx'" in err


def test_modes_match_the_simulated_model():
    """The modes command reports the model the simulator steps (same hoist stiffness)."""
    cfg = load_config()
    cl = coupled_lift(cfg)
    k = [r.heave_stiffness_N_per_m for r in cl.reevings]
    np.testing.assert_allclose(cl.lift.hoist_group_stiffness_N_per_m.sum(axis=1), k,
                               rtol=1e-12)
