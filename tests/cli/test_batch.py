"""``hoist-estimator batch`` on a real dask LocalCluster with two workers: six simulated bags
replayed give the serial replay's results exactly; a corrupt and a missing bag are reported
and the others go on; batch calibrate writes the friction trend across the lifts' dates."""
from __future__ import annotations

import csv
import dataclasses
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from hoist_estimator.cli import main
from hoist_estimator.estimation.crane_parameters import load_parameters
from hoist_estimator.io.bags import read_messages
from hoist_estimator.io.config import load_config
from hoist_estimator.io.recording_bag import write_recording
from hoist_estimator.simulation.scenarios import LiftScenario, SeaState, simulate_lift

#: Six short lifts, a week apart (the bag's first stamp is the lift's date).
DAY_NS = 86_400 * 1_000_000_000
T0_NS = 1_777_000_000_000_000_000
N_BAGS = 6
DURATION_S = 60.0

#: What differs between two runs of the same bag: the wall clock, and the output's path.
WALL_KEYS = ("wall_s", "real_time_factor", "params_out")


@pytest.fixture(scope="module")
def bags(tmp_path_factory) -> list[Path]:
    cfg = load_config()
    folder = tmp_path_factory.mktemp("fleet")
    out = []
    for k in range(N_BAGS):
        sc = LiftScenario(name="crane_ops", duration_s=DURATION_S, seed=40 + k,
                          sea=SeaState(hs_m=1.0 + 0.2 * k, tp_s=9.0), t0_ns=T0_NS + 7 * k * DAY_NS,
                          ramp_s=10.0, operation_interval_s=30.0)
        rec, _ = simulate_lift(cfg, sc)
        path = folder / "season" / f"lift_{k}"
        write_recording(rec, path)
        out.append(path)
    return out


#: The serial replays, one process for them all, as `hoist-estimator replay BAG --json --out
#: ... --params-out ...` runs them.
_SERIAL_REPLAYS = """
import contextlib, io, json, sys
from hoist_estimator.cli import main
for bag, ref in zip(sys.argv[1::2], sys.argv[2::2]):
    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        code = main(["replay", bag, "--json", "--out", ref + "/estimates",
                     "--params-out", ref + "/params.yaml"])
    assert code == 0, bag
    print(json.dumps({"bag": bag, "summary": json.loads(buf.getvalue())}))
"""


def _serial_replays(bags: list[Path], tmp_path: Path) -> dict:
    """Serial replays of the bags in a process with the environment dask's nanny gives its
    workers (OMP/MKL/OPENBLAS_NUM_THREADS=1): OpenBLAS with two threads sums some products in
    another order, and the estimates then differ at 1e-13 relative."""
    import dask

    env = dict(os.environ)
    env.update({k: str(v) for k, v in
                dask.config.get("distributed.nanny.pre-spawn-environ").items()})
    argv = [a for b in bags for a in (str(b), str(tmp_path / f"serial_{b.name}"))]
    done = subprocess.run([sys.executable, "-c", _SERIAL_REPLAYS, *argv], env=env,
                          capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr[-3000:]
    return {d["bag"]: d["summary"] for d in map(json.loads, done.stdout.splitlines())}


def _serial(argv: list[str], capsys) -> dict:
    capsys.readouterr()
    assert main(argv) == 0
    return json.loads(capsys.readouterr().out)


def _plain(x):
    """A decoded message as nested plain values (arrays as lists, NaN as "nan": equal to
    itself)."""
    if dataclasses.is_dataclass(x):
        return {f.name: _plain(getattr(x, f.name)) for f in dataclasses.fields(x)}
    if isinstance(x, np.ndarray):
        return _plain(x.tolist())
    if isinstance(x, (list, tuple)):
        return [_plain(v) for v in x]
    if isinstance(x, float) and x != x:
        return "nan"
    return x


def _messages(bag: Path) -> list:
    return [(topic, t, _plain(msg)) for topic, t, msg in read_messages(bag)]


def _without_wall(summary: dict) -> dict:
    return {k: v for k, v in summary.items() if k not in WALL_KEYS}


def _rows(path: Path) -> list[dict]:
    with path.open(newline="", encoding="utf-8") as f:
        return list(csv.DictReader(f))


def test_batch_replay_on_two_workers_equals_serial_replay(bags, tmp_path, capsys):
    out = tmp_path / "batch"
    season = bags[0].parent
    capsys.readouterr()
    code = main(["batch", "replay", str(season), "--out-dir", str(out), "--workers", "2"])
    err = capsys.readouterr().err
    assert code == 0, err
    summary = json.loads((out / "batch.json").read_text())
    assert summary["bags"] == N_BAGS and summary["ok"] == N_BAGS and summary["workers"] == 2
    rows = _rows(out / "results.csv")
    assert len(rows) == 2 * N_BAGS  # a row per bag and crane
    assert {r["status"] for r in rows} == {"ok"}
    assert len({r["lift_start_utc"] for r in rows}) == N_BAGS
    serial = _serial_replays(bags, tmp_path)
    for bag in bags:
        ref = tmp_path / f"serial_{bag.name}"
        serial_summary = serial[str(bag)]
        mine = out / "bags" / bag.name
        batch = json.loads((mine / "summary.json").read_text())
        assert _without_wall(batch) == _without_wall(serial_summary), bag.name
        assert batch["params_out"] == "params.yaml"
        assert _messages(mine / "estimates") == _messages(ref / "estimates"), bag.name
        assert load_parameters(mine / "params.yaml").friction == \
            load_parameters(ref / "params.yaml").friction
        for r in rows:
            if r["name"] == bag.name:
                c = serial_summary["cranes"][r["crane"]]
                assert float(r["static_load_t"]) == c["static_load_t"]
                assert float(r["mu_kin"]) == c["friction"]["mu_kin"]


def test_batch_calibrate_reports_bad_bags_and_writes_the_friction_trend(bags, tmp_path,
                                                                        capsys):
    corrupt = tmp_path / "corrupt.mcap"
    corrupt.write_bytes(b"\x89MCAP0\r\n" + b"\0" * 100)  # an MCAP head without a footer
    missing = tmp_path / "no_such_bag"
    out = tmp_path / "friction"
    good = bags[:3]
    capsys.readouterr()
    code = main(["batch", "calibrate", *map(str, good), str(corrupt), str(missing),
                 "--out-dir", str(out), "--workers", "2"])
    captured = capsys.readouterr()
    assert code == 1  # a bag failed
    assert "2 of 5 bags failed" in captured.err
    rows = _rows(out / "results.csv")
    by_name = {}
    for r in rows:
        by_name.setdefault(r["name"], []).append(r)
    assert by_name["corrupt"][0]["status"] == "failed"
    assert "truncated" in by_name["corrupt"][0]["reason"]
    assert by_name["no_such_bag"][0]["status"] == "failed"
    assert "no such file" in by_name["no_such_bag"][0]["reason"]
    for b in good:
        assert [r["status"] for r in by_name[b.name]] == ["ok", "ok"]
    serial = _serial(["calibrate", str(good[-1]), "--json"], capsys)
    for b in good[-1:]:
        for r in by_name[b.name]:
            # (exact equality is shown by the replay test, in the workers' environment)
            assert float(r["mu_kin"]) == pytest.approx(serial["cranes"][r["crane"]]["mu_kin"],
                                                       rel=1e-9)
            assert float(r["mu_kin_sigma"]) > 0
    trend = _rows(out / "friction_trend.csv")
    assert [r["crane"] for r in trend] == ["ps"] * 3 + ["sb"] * 3
    dates = [r["lift_start_utc"] for r in trend[:3]]
    assert dates == sorted(dates) and len(set(dates)) == 3
    assert float(trend[0]["change_percent"]) == 0.0
    assert (out / "friction_trend.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert (out / "bags" / "corrupt" / "log.txt").read_text().strip().endswith(
        by_name["corrupt"][0]["reason"])
    # the folder is a batch's: refused without --overwrite, replaced with it
    capsys.readouterr()
    assert main(["batch", "calibrate", str(good[0]), "--no-fit", "--out-dir", str(out)]) == 1
    assert "exists already" in capsys.readouterr().err
    assert main(["batch", "calibrate", str(good[0]), "--no-fit", "--out-dir", str(out),
                 "--overwrite", "--workers", "1"]) == 0
    assert [r["name"] for r in _rows(out / "results.csv")] == [good[0].name] * 2


def test_batch_refuses_a_users_folder_and_output_paths(bags, tmp_path, capsys):
    user = tmp_path / "mine"
    user.mkdir()
    (user / "notes.txt").write_text("keep me")
    capsys.readouterr()
    assert main(["batch", "replay", str(bags[0]), "--out-dir", str(user)]) == 1
    assert "not a batch output folder" in capsys.readouterr().err
    assert (user / "notes.txt").read_text() == "keep me"
    assert main(["batch", "replay", str(bags[0]), "--out-dir", str(tmp_path / "x"),
                 "--out", str(tmp_path / "y")]) == 1
    assert "--out: batch writes each bag's outputs itself" in capsys.readouterr().err
    assert not (tmp_path / "x").exists()
