"""`calibrate --waves` on a crane whose mu_stat / mu_kin is twice the config's.

The bag: a 20 min dual-lift ``crane_ops`` lift in waves (Hs 1.7 m, Tp 9.2 s), made by the
coupled model with the friction factors mu_kin 1.24 x and mu_stat 2.4 x the config's, written
as a real bag and read back. `calibrate` sees the estimator's default config (the config's
ratio), never the truth. With the waves in the model both cranes' mu_kin are within 10 %.
(The still-water fit of this bag is within 3 %; in the study's bag of the same draw, whose
numbers differ in the third digit, it missed one crane by 10.7 %, the fit in waves by 4.6 %:
``benchmarks/results/calibrate_range*.md``.)
"""
from __future__ import annotations

import dataclasses
import json

import pytest

from hoist_estimator.cli import main
from hoist_estimator.estimation.crane_parameters import load_parameters
from hoist_estimator.io.config import load_config
from hoist_estimator.io.recording_bag import write_recording
from hoist_estimator.models import friction_parameters
from hoist_estimator.simulation.scenarios import LiftScenario, SeaState, simulate_lift

CFG = load_config()
MU_KIN = 1.24 * CFG.effects.sheave_friction.mu_kin
MU_STAT = 2.42 * CFG.effects.sheave_friction.mu_stat


@pytest.fixture(scope="module")
def wave_bag(tmp_path_factory):
    truth_cfg = dataclasses.replace(CFG, load=dataclasses.replace(
        CFG.load, mass_t=5173.0 - CFG.load.rigging_mass_t))
    sc = LiftScenario("crane_ops", 1200.0, SeaState(1.70, 9.24), seed=6000,
                      friction=friction_parameters(CFG, mu_kin=MU_KIN, mu_stat=MU_STAT))
    path = tmp_path_factory.mktemp("wave_fit") / "lift"
    write_recording(simulate_lift(truth_cfg, sc)[0], path)
    return path


def _fit(bag, *extra):
    return main(["calibrate", str(bag), "--json", *extra])


def test_the_fit_in_waves_finds_mu_kin_within_10_percent(wave_bag, tmp_path, capsys):
    assert _fit(wave_bag) == 0
    still = json.loads(capsys.readouterr().out)
    params = tmp_path / "crane.params.yaml"
    assert _fit(wave_bag, "--waves", "--params-out", str(params)) == 0
    waves = json.loads(capsys.readouterr().out)
    assert still["friction_fit"] == "still water" and waves["friction_fit"] == "waves"
    err_still = {c: v["mu_kin"] / MU_KIN - 1.0 for c, v in still["cranes"].items()}
    err_waves = {c: v["mu_kin"] / MU_KIN - 1.0 for c, v in waves["cranes"].items()}
    print(f"mu_kin error, still water {err_still}, in waves {err_waves}")
    assert set(err_waves) == set(err_still) == {"ps", "sb"}
    assert max(abs(e) for e in err_waves.values()) <= 0.10
    # mu_stat at the config's ratio; the parameters file holds the fit in waves
    ratio = CFG.effects.sheave_friction.mu_stat / CFG.effects.sheave_friction.mu_kin
    learned = load_parameters(params).friction
    for c, v in waves["cranes"].items():
        assert v["mu_stat"] == pytest.approx(ratio * v["mu_kin"], rel=1e-9)
        assert learned[c].mu_kin == pytest.approx(v["mu_kin"], rel=1e-9)


def test_waves_without_a_fit_is_one_line_exit_1(wave_bag, capsys):
    assert _fit(wave_bag, "--waves", "--no-fit") == 1
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "--no-fit" in err
