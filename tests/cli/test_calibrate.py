"""`calibrate` on a bag made from the reeving model with known friction.

The bag holds what a vessel records (noisy pins at 10 Hz, crane state); the truth's
noise-free measuring-sheave wire forces give the reference correction factors.
"""
from __future__ import annotations

import json

import numpy as np
import pytest

from hoist_estimator.cli import main
from hoist_estimator.estimation.calibration import (correction_factors, find_operations,
                                                    measure_steps)
from hoist_estimator.io.config import load_config
from hoist_estimator.io.recording_bag import read_recording, write_recording
from hoist_estimator.physics.friction import FrictionParameters
from hoist_estimator.simulation.crane_ops import CraneOpsScenario, simulate_crane_ops
from hoist_estimator.simulation.schedule import alternating_operations

MU_KIN_TRUE = 0.20
MU_STAT_TRUE = 0.40


@pytest.fixture(scope="module")
def ops_bag(tmp_path_factory):
    cfg = load_config()
    ops = alternating_operations(40.0, 70.0, 470.0, payout_m=1.0, speed_m_s=0.1)
    scenario = CraneOpsScenario(
        duration_s=470.0, operations={"ps": ops}, load_share_kg={"ps": 3000e3},
        friction=FrictionParameters(mu_kin=MU_KIN_TRUE, mu_stat=MU_STAT_TRUE), seed=7)
    rec = simulate_crane_ops(cfg, scenario)
    path = tmp_path_factory.mktemp("bags") / "crane_ops"
    write_recording(rec, path)
    return path


def _truth_factors(path):
    rec = read_recording(path, include_truth=True)
    state = rec.state("ps")
    ops = find_operations(state.t_s, state.winch_speed_m_s)
    truth = rec.truth_of("ps")
    steps = []
    for i in range(truth.pin_wire_force_N.shape[1]):
        steps += measure_steps(truth.t_s, truth.pin_wire_force_N[:, i], i + 1, ops)
    return {(f.sensor_id, f.kind): f.value for f in correction_factors(steps)}, len(ops)


def test_calibrate_recovers_correction_factors_and_mu_kin(ops_bag, capsys):
    assert main(["calibrate", str(ops_bag), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    res = out["cranes"]["ps"]
    truth, n_ops = _truth_factors(ops_bag)
    assert len(res["operations"]) == n_ops == 6
    got = {(f["sensor_id"], "lower" if f["direction"] == "lowering" else "hoist"): f["C_f"]
           for f in res["correction_factors"]}
    assert set(got) == set(truth) == {(1, "lower"), (1, "hoist"), (2, "lower"), (2, "hoist")}
    for key, value in truth.items():
        assert abs(got[key] - value) < 0.01, (key, got[key], value)
    # hoisting lowers a dead-end pin's reading (C_f > 1), lowering raises it (C_f < 1)
    assert got[(1, "hoist")] > 1.0 > got[(1, "lower")]
    assert abs(res["mu_kin"] - MU_KIN_TRUE) / MU_KIN_TRUE < 0.10
    assert abs(res["hook_load_t"] - 3000.0) / 3000.0 < 0.01


def test_calibrate_bad_input_is_one_line_exit_1(tmp_path, capsys):
    assert main(["calibrate", str(tmp_path / "missing")]) == 1
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "missing" in err
    (tmp_path / "foreign.mcap").write_bytes(b"\x00not a bag" * 100)
    assert main(["calibrate", str(tmp_path / "foreign.mcap")]) == 1
    assert capsys.readouterr().err.strip().count("\n") == 0
