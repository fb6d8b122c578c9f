"""A bag streamed in stamp order (:class:`SampleStream`) and the ``replay`` command on it.

The stream yields the samples of ``recording_samples(read_recording(bag))``, in the same
order, for bags whose stamps run out of order against their log time (within the reorder
window), with repeated stamps, a start cut and truth; a message logged later than the window
is passed on and counted. It holds only its window of the bag (memory that does not grow
with the bag: ``benchmarks/bench_replay_memory.py`` measures the command's).
The ``replay`` command, which streams, writes the library replay's estimates into ``--out``
message by message and its summary's errors are :func:`truth_errors`'.
"""
from __future__ import annotations

import json
import math

import numpy as np
import pytest

from hoist_estimator.cli import main
from hoist_estimator.estimation.estimator import EstimatorOutput, HookLoadEstimateRecord
from hoist_estimator.estimation.replay import (StreamSummary, recording_samples, replay,
                                               truth_errors)
from hoist_estimator.io.bags import BagWriter, read_messages
from hoist_estimator.io.config import load_config
from hoist_estimator.io.recording_bag import (MRU_TOPIC, SampleStream, TruthPoint, pin_topic,
                                              read_recording, state_topic, truth_topic)
from hoist_estimator.io.typestore import build_typestore, make_message
from hoist_estimator.models import parse_cranes
from hoist_estimator.simulation.scenarios import LiftScenario, SeaState, simulate_lift

CFG = load_config()
T0_NS = 1_700_000_000_300_000_000


def _jittered_bag(path, duration_s: float, jitter_s: float = 0.05, seed: int = 0,
                  late=()) -> None:
    """Two cranes' pins and states and an MRU at 10 Hz with truth, each message logged
    ``|jitter|`` after its stamp (so stamps run out of order against the log); some pin
    stamps repeated; ``late``: (k, delay_s) pin messages logged ``delay_s`` after."""
    ts = build_typestore()
    rng = np.random.default_rng(seed)
    items = []
    n = int(duration_s * 10)
    for k in range(n):
        st = T0_NS + k * 100_000_000
        items.append((st, MRU_TOPIC, make_message(
            ts, "VesselMotion", st, "vessel_cog", heave=0.1 * math.sin(k / 7), roll=0.001,
            pitch=-0.002, heave_rate=0.01, roll_rate=0.0, pitch_rate=0.0,
            heave_accel=float("nan"), roll_accel=0.0, pitch_accel=0.0)))
        for crane in ("ps", "sb"):
            for sid in (1, 2):
                sp = st + (0 if k % 50 == 7 else 3_000_000 * sid)   # some equal to the MRU's
                items.append((sp, pin_topic(crane), make_message(
                    ts, "LoadPin", sp, f"{crane}_pin{sid}", crane=crane, sensor_id=sid,
                    pin_force=4.0e6 + 1e4 * rng.normal())))
            items.append((st, state_topic(crane), make_message(
                ts, "CraneState", st, crane, crane=crane, boom_angle=0.9, slew_angle=0.0,
                hoist_length=40.0, winch_payout=np.zeros(4), winch_speed=np.zeros(4))))
            items.append((st, truth_topic(crane), make_message(
                ts, "HookLoadEstimate", st, crane, crane=crane, hook_load=3e7 + k,
                static_load=3e7)))
    late = dict(late)
    logged = []
    for i, (stamp, topic, msg) in enumerate(items):
        delay = late.get(i, abs(rng.normal()) * jitter_s)
        logged.append((stamp + int(delay * 1e9), i, topic, msg))
    logged.sort()
    with BagWriter(path, storage="mcap", typestore=ts) as bag:
        bag.add_topic(MRU_TOPIC, "VesselMotion", qos="sensor")
        for crane in ("ps", "sb"):
            bag.add_topic(pin_topic(crane), "LoadPin", qos="sensor")
            bag.add_topic(state_topic(crane), "CraneState", qos="sensor")
            bag.add_topic(truth_topic(crane), "HookLoadEstimate", qos="reliable")
        for log_ns, _, topic, msg in logged:
            bag.write(topic, log_ns, msg)


def _same(a, b) -> bool:
    """The same samples in the same order (NaN fields equal, as their repr is)."""
    return len(a) == len(b) and all(repr(x) == repr(y) for x, y in zip(a, b))


@pytest.fixture(scope="module")
def jittered(tmp_path_factory):
    path = tmp_path_factory.mktemp("stream") / "jittered"
    _jittered_bag(path, 30.0)
    return path


@pytest.mark.parametrize("start_s", [None, 7.25])
def test_stream_yields_the_recordings_samples_in_order(jittered, start_s):
    want = list(recording_samples(read_recording(jittered, start_s=start_s)))
    stream = SampleStream(jittered, start_s=start_s)
    got = list(stream)
    assert _same(got, want)
    assert stream.t0_ns == read_recording(jittered).t0_ns and stream.out_of_window == 0


def test_stream_truth_in_stamp_order(jittered):
    rec = read_recording(jittered, include_truth=True)
    stream = SampleStream(jittered, include_truth=True)
    items = list(stream)
    assert _same([x for x in items if not isinstance(x, TruthPoint)],
                 list(recording_samples(rec.without_truth())))
    assert stream.truth_cranes == ["ps", "sb"]
    for tr in rec.truth:
        pts = [x for x in items if isinstance(x, TruthPoint) and x.crane == tr.crane]
        assert np.array_equal([p.t_s for p in pts], tr.t_s)
        assert np.array_equal([p.hook_load_N for p in pts], tr.hook_load_N)


def test_a_message_logged_later_than_the_window_is_passed_on_and_counted(tmp_path):
    path = tmp_path / "late"
    _jittered_bag(path, 12.0, late=[(100, 8.0)])   # a pin of the second second, 8 s late
    stream = SampleStream(path, reorder_window_s=2.0)
    got = list(stream)
    assert stream.out_of_window == 1
    assert sorted(got, key=lambda s: s.t_s) != got
    assert len(got) == len(list(recording_samples(read_recording(path))))
    # with a window longer than the delay it is in its place again
    assert _same(list(SampleStream(path, reorder_window_s=10.0)),
                 list(recording_samples(read_recording(path))))


def test_stream_holds_only_its_window(tmp_path):
    path = tmp_path / "long"
    _jittered_bag(path, 240.0)
    stream = SampleStream(path, include_truth=True, reorder_window_s=5.0)
    n = sum(1 for _ in stream)
    # 9 messages per 0.1 s: 5 s of them (and the jitter's), whatever the bag's length
    assert n == 9 * 2400 and stream.max_held <= 9 * 10 * 6, stream.max_held


def test_summary_decimates_and_sums_as_truth_errors():
    s = StreamSummary(["ps"], series_cap=50, truth_cranes=["ps"])
    for k in range(1000):
        t = 0.1 * k
        s.add_truth(t + 0.05, "ps", 1e6 + math.sin(t), 1e6)
        s.add_output(EstimatorOutput(estimates=[HookLoadEstimateRecord(
            t, "ps", 1e6 + 1.1 * math.sin(t), 1.0, 1e6 + 3.0, 1.0,
            float("nan") if k % 10 == 0 else 1.02e6, 1e6, (1.0, 1.0), 1.0, 0, False, 0.0)]))
    s.finish()
    est, truth = s.series("ps")
    assert 50 <= est["t_s"].size < 100 and 50 <= truth[0].size < 100
    assert np.all(np.diff(est["t_s"]) > 0)
    assert s.crane_summary("ps")["n"] == 1000
    t = 0.1 * np.arange(1000)
    h = np.interp(t, t + 0.05, 1e6 + np.sin(t))
    ok = (t >= 10.0) & (np.arange(1000) % 10 != 0)
    e = s.errors()["ps"]
    assert e["hook_load_rms_N"] == pytest.approx(
        np.sqrt(np.mean((1e6 + 1.1 * np.sin(t) - h)[ok] ** 2)), rel=1e-12)
    assert e["static_load_rms_N"] == pytest.approx(3.0, rel=1e-12)


@pytest.fixture(scope="module")
def dual_bag(tmp_path_factory):
    from hoist_estimator.io.recording_bag import write_recording

    sc = LiftScenario(name="crane_ops", duration_s=40.0, sea=SeaState(2.0, 10.0),
                      cranes=parse_cranes(CFG, None), seed=5, operation_interval_s=15.0)
    rec, _ = simulate_lift(CFG, sc)
    path = tmp_path_factory.mktemp("dual") / "lift"
    write_recording(rec, path)
    return path


def test_replay_command_writes_the_library_replays_estimates(dual_bag, tmp_path, capsys):
    out = tmp_path / "est"
    assert main(["replay", str(dual_bag), "--json", "--out", str(out)]) == 0
    summary = json.loads(capsys.readouterr().out)
    full = read_recording(dual_bag, include_truth=True)
    res = replay(CFG, full.without_truth())
    want = sorted([(e.t_s, 0, i, e) for i, c in enumerate(res.records)
                   for e in res.records[c]], key=lambda x: (x[0], x[1], x[2]))
    got = [(t, m) for topic, t, m in read_messages(out) if topic.endswith("/hook_load")]
    assert len(got) == len(want) and len(got) > 700
    for (ns, msg), (_, _, _, e) in zip(got, want):
        assert msg.crane == e.crane
        assert (msg.hook_load, msg.static_load, msg.plc_load, msg.status) == (
            e.hook_load_N, e.static_load_N, e.plc_load_N, e.status)
        assert ns >= full.t0_ns + round(e.t_s * 1e9)
    assert summary["ticks"] == res.ticks
    errors = truth_errors(res, full)
    for crane, e in errors.items():
        for k, v in e.items():
            assert summary["cranes"][crane]["errors"][k] == pytest.approx(v, rel=1e-9), k
        est = res.estimates[crane]
        assert summary["cranes"][crane]["static_load_t"] == (
            est["static_load_N"][-1] / CFG.gravity_m_per_s2 / 1000.0)
