"""``hoist-estimator simulate``: the bags read back with rosbags and mcap with
the topics, fields and rates of DESIGN.md, the same seed gives identical messages, block rotation
makes the two pins of a crane anti-correlated, a full lift shows its phases, bad input exits 1
with one line and writes nothing."""
from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from rosbags.highlevel import AnyReader
from scipy.signal import detrend

from hoist_estimator.cli import main
from hoist_estimator.io.config import load_config
from hoist_estimator.io.recording_bag import read_recording
from hoist_estimator.simulation.scenarios import full_lift_phases

G = 9.81
TOPICS = {
    "/mru/motion": "hoist_estimator/msg/VesselMotion",
    "/crane/ps/load_pin": "hoist_estimator/msg/LoadPin",
    "/crane/ps/state": "hoist_estimator/msg/CraneState",
    "/truth/crane/ps/hook_load": "hoist_estimator/msg/HookLoadEstimate",
    "/crane/sb/load_pin": "hoist_estimator/msg/LoadPin",
    "/crane/sb/state": "hoist_estimator/msg/CraneState",
    "/truth/crane/sb/hook_load": "hoist_estimator/msg/HookLoadEstimate",
}


def _simulate(tmp: Path, name: str, *args: str) -> Path:
    out = tmp / name
    assert main(["simulate", "--out", str(out), *args]) == 0
    return out


@pytest.fixture(scope="module")
def bags(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("sim")
    common = ["--duration", "40", "--hs", "2", "--tp", "9", "--heading", "135"]
    return {
        "a": _simulate(tmp, "a", *common, "--seed", "5"),
        "a_again": _simulate(tmp, "a_again", *common, "--seed", "5"),
        "other_seed": _simulate(tmp, "b", *common, "--seed", "6"),
        "sqlite": _simulate(tmp, "c", *common, "--seed", "5", "--storage", "sqlite3"),
    }


def _messages(path: Path) -> dict[str, list]:
    out: dict[str, list] = {}
    with AnyReader([path]) as reader:
        for con, t_ns, raw in reader.messages():
            out.setdefault(con.topic, []).append((t_ns, reader.deserialize(raw, con.msgtype)))
    return out


def _stamps(msgs) -> np.ndarray:
    return np.array([m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec for _, m in msgs])


def test_bag_topics_fields_rates_with_rosbags(bags, capsys):
    cfg = load_config()
    for key in ("a", "sqlite"):
        with AnyReader([bags[key]]) as reader:
            assert {c.topic: c.msgtype for c in reader.connections} == TOPICS
        msgs = _messages(bags[key])
        for topic, rate in [("/mru/motion", cfg.mru.rate_hz),
                            ("/crane/ps/state", cfg.cranes["ps"].state_rate_hz),
                            ("/truth/crane/sb/hook_load", 10.0)]:
            dt = np.diff(_stamps(msgs[topic]))
            assert np.allclose(dt, 1.0 / rate, atol=1e-6), topic
            assert len(msgs[topic]) == 401                     # 40 s at 10 Hz, both ends
        pins = msgs["/crane/ps/load_pin"]
        for sid in (1, 2):
            one = [(t, m) for t, m in pins if m.sensor_id == sid]
            assert len(one) == 401
            assert np.allclose(np.diff(_stamps(one)), 1.0 / cfg.cranes["ps"].pins.rate_hz)
        assert {m.crane for _, m in pins} == {"ps"}
        # fields carry physical values
        mru = [m for _, m in msgs["/mru/motion"]]
        heave = np.array([m.heave for m in mru])
        assert heave[0] == 0.0 and 0.02 < np.abs(heave).max() < 2.0
        assert all(math.isfinite(m.pitch_accel) for m in mru)
        st = msgs["/crane/sb/state"][-1][1]
        assert len(st.winch_payout) == len(st.winch_speed) == 4
        assert st.boom_angle == pytest.approx(cfg.cranes["sb"].reeving.boom_angle_rad)
        assert st.hoist_length == pytest.approx(cfg.cranes["sb"].reeving.hoist_length_m)
        share = (cfg.load.mass_t + cfg.load.rigging_mass_t) * 1000.0 * G / 2
        truth = [m for _, m in msgs["/truth/crane/ps/hook_load"]]
        assert truth[0].static_load == pytest.approx(share, rel=1e-9)
        hooks = np.array([m.hook_load for m in truth])
        assert abs(hooks.mean() / share - 1) < 0.01 and hooks.std() > 1e3
        assert len(truth[0].pin_wire_force_corrected) == 2
        assert truth[0].sheaves_stuck                      # settled: every sheave stuck


def test_bag_reads_with_mcap(bags):
    files = sorted(Path(bags["a"]).glob("*.mcap"))
    assert len(files) == 1
    counts: dict[str, int] = {}
    with open(files[0], "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        for _, channel, _, msg in reader.iter_decoded_messages():
            counts[channel.topic] = counts.get(channel.topic, 0) + 1
            if channel.topic == "/crane/sb/load_pin":
                assert msg.crane == "sb" and msg.sensor_id in (1, 2) and msg.pin_force > 0
    assert counts == {t: (802 if t.endswith("load_pin") else 401) for t in TOPICS}


def test_same_seed_gives_identical_messages(bags):
    def raw(path):
        with AnyReader([path]) as reader:
            return [(c.topic, t, bytes(r)) for c, t, r in reader.messages()]

    a, again, other = raw(bags["a"]), raw(bags["a_again"]), raw(bags["other_seed"])
    assert a == again
    assert len(a) == len(other) and a != other
    # the other seed changes the waves and the noise, not the statics
    ra = read_recording(bags["a"], include_truth=True)
    ro = read_recording(bags["other_seed"], include_truth=True)
    np.testing.assert_array_equal(ra.truth_of("ps").static_load_N, ro.truth_of("ps").static_load_N)
    assert not np.allclose(ra.mru.heave_m, ro.mru.heave_m)


def _pin_correlation(path: Path) -> float:
    rec = read_recording(path)
    p1, p2 = rec.pin("ps", 1), rec.pin("ps", 2)
    sl = p1.t_s > 40.0                                   # after the 30 s fade-in
    return float(np.corrcoef(detrend(p1.pin_force_N[sl]), detrend(p2.pin_force_N[sl]))[0, 1])


def test_block_rotation_makes_the_pins_anti_correlated(tmp_path):
    """Beam seas near the sway period (Tp 16 s) swing the hanging load: with block_rotation the
    slings' side pull tilts the block and the two equalizer groups (pins 1 and 2) see anti-phase
    loads (thesis 3.3.2, App. E); without it both pins follow the same hoist-wire force."""
    sea = ["--cranes", "ps", "--hs", "2", "--tp", "16", "--gamma", "1", "--heading", "90",
           "--duration", "240", "--seed", "2"]
    on = _simulate(tmp_path, "on", *sea, "--effects", "block_rotation")
    off = _simulate(tmp_path, "off", *sea, "--effects", "")
    assert _pin_correlation(on) < -0.3
    assert _pin_correlation(off) > 0.5


def test_full_lift_bag_shows_the_phases(tmp_path, capsys):
    out = _simulate(tmp_path, "full", "--scenario", "full_lift", "--duration", "200", "--hs",
                    "1", "--tp", "8", "--json")
    summary = json.loads(capsys.readouterr().out)
    assert summary["scenario"] == "full_lift" and summary["effects"] == ["sheave_friction"]
    cfg = load_config()
    rec = read_recording(out, include_truth=True)
    ph = full_lift_phases(200.0)
    rig = cfg.load.rigging_mass_t * 1000.0 * G / 2
    share = (cfg.load.mass_t + cfg.load.rigging_mass_t) * 1000.0 * G / 2
    for crane in ("ps", "sb"):
        tr = rec.truth_of(crane)
        t, h = tr.t_s, tr.hook_load_N
        assert np.abs(h[t < ph.transfer_start_s] - rig).max() < 0.05 * share     # ~0
        mid = np.interp(0.5 * (ph.transfer_start_s + ph.transfer_end_s), t, h)
        assert 0.4 * share < mid < 0.6 * share                                    # rising
        hanging = (t > ph.transfer_end_s + 5) & (t < ph.set_down_start_s)
        assert abs(h[hanging].mean() / share - 1) < 0.01                          # plateau
        down = np.interp(0.5 * (ph.set_down_start_s + ph.set_down_end_s), t, h)
        assert 0.4 * share < down < 0.6 * share                                   # falling
        assert np.abs(h[t > ph.set_down_end_s + 5] - rig).max() < 0.05 * share
        # the operations in the free-hanging phase show as friction steps on the pins
        modes = tr.winch_mode[hanging]
        assert {0, 1, 2} <= set(np.unique(tr.winch_mode)) and len(np.unique(modes)) >= 2
    assert summary["topics"]["/truth/crane/ps/hook_load"] == 2001


@pytest.mark.parametrize("args,fragment", [
    (["--effects", "sheave_friction,friction"], "--effects: effects.enabled[1]: must be one of"),
    (["--cranes", "ps,xx"], "unknown crane 'xx'"),
    (["--cranes", "ps,sb,ps"], "one or two cranes"),
    (["--hs", "-1"], "--hs must be a finite number"),
    (["--tp", "nan"], "--tp must be a finite number"),
    (["--duration", "0"], "--duration must be"),
    (["--scenario", "full_lift", "--duration", "60"], ">= 120 s for full_lift"),
    (["--barge-operations"], "barge operations are part of full_lift, not free_hanging"),
    (["--scenario", "full_lift", "--duration", "150", "--barge-operations"],
     "do not fit before the lift-off at 15 s"),
])
def test_bad_input_exits_1_with_one_line_and_writes_nothing(tmp_path, capsys, args, fragment):
    out = tmp_path / "bag"
    assert main(["simulate", "--out", str(out), *args]) == 1
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and fragment in err, err
    assert err.startswith("hoist-estimator simulate: error: ")
    assert not out.exists()


def test_existing_output_needs_overwrite(tmp_path, capsys):
    out = tmp_path / "bag"
    out.mkdir()
    (out / "keep.txt").write_text("mine")
    assert main(["simulate", "--out", str(out), "--duration", "5"]) == 1
    err = capsys.readouterr().err
    assert "exists already" in err and err.count("\n") == 1
    assert (out / "keep.txt").read_text() == "mine"
    # --overwrite replaces only a bag: a folder of the user's is kept
    assert main(["simulate", "--out", str(out), "--duration", "5", "--overwrite",
                 "--hs", "0"]) == 1
    err = capsys.readouterr().err
    assert "replaces only a bag" in err and err.count("\n") == 1
    assert sorted(p.name for p in out.iterdir()) == ["keep.txt"]
    assert (out / "keep.txt").read_text() == "mine"
    bag = tmp_path / "bag2"
    assert main(["simulate", "--out", str(bag), "--duration", "2", "--hs", "0"]) == 0
    assert main(["simulate", "--out", str(bag), "--duration", "5", "--overwrite",
                 "--hs", "0"]) == 0
    rec = read_recording(bag)
    assert rec.cranes == ["ps", "sb"] and rec.pins[0].t_s[-1] > 4.0
    assert capsys.readouterr().err == ""             # no progress when stderr is not a terminal


def test_help_states_units(capsys):
    with pytest.raises(SystemExit) as info:
        main(["simulate", "--help"])
    assert info.value.code == 0
    text = capsys.readouterr().out
    for fragment in ("Hs [m]", "Tp [s]", "heading [deg]", "[s] (default 600", "--storage",
                     "--overwrite", "free_hanging", "full_lift", "crane_ops"):
        assert fragment in text, fragment
