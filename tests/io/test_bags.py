"""Bag round trips (mcap, sqlite3) of the five msg/ types plus DiagnosticArray, and bag errors.

Written bags are read back by independent readers, not only by our helpers: rosbags'
``AnyReader`` directly, and for mcap the ``mcap`` + ``mcap-ros2-support`` libraries, decoding
from the schema embedded in the file without any typestore. Expected values come from the test's
own inputs, never from the code under test.
"""
from __future__ import annotations

import json
import math
import os
import shutil
import socket
import sqlite3
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from rosbags.highlevel import AnyReader

import hoist_estimator
from hoist_estimator.errors import BagError, InputError
from hoist_estimator.io.bags import BagWriter, QosInfo, open_bag, read_messages
from hoist_estimator.io.typestore import (
    DIAGNOSTIC_ARRAY,
    MSG_TYPES,
    build_typestore,
    find_msg_dir,
    make_message,
    message_to_dict,
    stamp_ns,
)

T0_NS = 1_765_000_000_123_456_789  # an epoch time with a non-zero nanosecond part
LATENCY_NS = 1_500_000  # header stamp = bag time - 1.5 ms (sensor latency), so both are checked

# topic -> (short type, QoS profile name)
TOPICS = {
    "/mru/motion": ("VesselMotion", "sensor"),
    "/crane/ps/load_pin": ("LoadPin", "sensor"),
    "/crane/ps/state": ("CraneState", "sensor"),
    "/crane/ps/hook_load": ("HookLoadEstimate", "reliable"),
    "/crane/ps/alarm": ("HookLoadAlarm", "transient_local"),
    "/diagnostics": ("DiagnosticArray", "reliable"),
}
QOS_EXPECTED = {
    "sensor": ("best_effort", "volatile", "keep_last", 5),
    "reliable": ("reliable", "volatile", "keep_last", 10),
    "transient_local": ("reliable", "transient_local", "keep_last", 1),
}


def _fields(topic: str, i: int) -> dict:
    """Field values (header excluded) of message number ``i`` on ``topic``: all fields given."""
    x = 0.1234567890123 + i
    if topic == "/mru/motion":
        return {
            "heave": 1.25 * x, "roll": -0.0321 * x, "pitch": 0.0123 * x,
            "heave_rate": 0.5 * x, "roll_rate": -1e-3 * x, "pitch_rate": 2e-3 * x,
            # the MRU gives no accelerations: NaN by convention (VesselMotion.msg)
            "heave_accel": math.nan if i % 2 else -0.75 * x, "roll_accel": math.nan,
            "pitch_accel": 3e-4 * x,
        }
    if topic == "/crane/ps/load_pin":
        return {"crane": "ps", "sensor_id": 1 + i % 2, "pin_force": 2.5e6 + 1e3 * x}
    if topic == "/crane/ps/state":
        return {
            "crane": "ps", "boom_angle": 1.1 + 1e-3 * x, "slew_angle": -0.4 * x,
            "hoist_length": 42.0 + x,
            "winch_payout": [0.1 * x, 0.2 * x, -0.3 * x, 0.4 * x],
            "winch_speed": [1e-2 * x, -2e-2 * x, 3e-2 * x, 4e-2 * x],
        }
    if topic == "/crane/ps/hook_load":
        return {
            "crane": "ps", "hook_load": 9.81e6 + x, "hook_load_sigma": 2.0e4 + x,
            "static_load": 9.5e6 + x, "dynamic_amplification": 1.03 + 1e-3 * x,
            "plc_load": 9.2e6 + x, "corrected_load": 9.7e6 + x,
            "pin_wire_force_corrected": [1.2e6 + x, 1.3e6 - x],
            "correction_factor": 1.05 + 1e-4 * x, "winch_mode": i % 3,
            "sheaves_stuck": bool(i % 2), "model_residual": -1.5e3 * x, "status": i % 4,
        }
    if topic == "/crane/ps/alarm":
        return {
            "crane": "ps", "level": i % 4, "code": "DAF_EXCEEDED",
            "message": f"dynamic amplification {1.2 + i:.2f} > limit 1.15",
            "value": 1.2 + i, "limit": 1.15,
        }
    assert topic == "/diagnostics"
    return {
        "status": [
            {"level": 0, "name": "hoist_estimator: ps", "message": "OK",
             "hardware_id": "crane_ps", "values": [{"key": "hook_load_N", "value": f"{x:.6e}"}]},
            {"level": 2, "name": "hoist_estimator: inputs", "message": "load pin 2 stale",
             "hardware_id": "", "values": []},
        ],
    }


def _header(t_ns: int, frame_id: str) -> dict:
    sec, nanosec = divmod(t_ns - LATENCY_NS, 1_000_000_000)
    return {"stamp": {"sec": sec, "nanosec": nanosec}, "frame_id": frame_id}


def _plan() -> list[tuple[str, int, dict]]:
    """(topic, bag time [ns], expected full field dict) for every message, in write order.

    Written topic by topic, so time order on read must come from the readers; the times of the
    topics interleave.
    """
    plan = []
    for k, topic in enumerate(TOPICS):
        for i in range(4):
            t_ns = T0_NS + i * 100_000_000 + k * 7_000_000
            frame = "vessel_cog" if topic == "/mru/motion" else "crane_ps"
            plan.append((topic, t_ns, {"header": _header(t_ns, frame), **_fields(topic, i)}))
    return plan


def _write(path: Path, storage: str) -> list[tuple[str, int, dict]]:
    ts = build_typestore()
    plan = _plan()
    with BagWriter(path, storage=storage) as bag:
        for topic, (msgtype, qos) in TOPICS.items():
            bag.add_topic(topic, msgtype, qos=qos)
        for topic, t_ns, expected in plan:
            fields = {k: v for k, v in expected.items() if k != "header"}
            frame = expected["header"]["frame_id"]
            msg = make_message(ts, TOPICS[topic][0], t_ns - LATENCY_NS, frame, **fields)
            bag.write(topic, t_ns, msg)
    return plan


def _get(obj, key):
    return obj[key] if isinstance(obj, dict) else getattr(obj, key)


def _assert_same(actual, expected, where: str) -> None:
    """Exact, NaN-aware comparison of a decoded message (any library's objects) with a dict."""
    if isinstance(expected, dict):
        for key, value in expected.items():
            _assert_same(_get(actual, key), value, f"{where}.{key}")
    elif isinstance(expected, list):
        assert len(actual) == len(expected), where
        for i, (a, e) in enumerate(zip(actual, expected)):
            _assert_same(a, e, f"{where}[{i}]")
    elif isinstance(expected, bool):
        assert isinstance(actual, (bool, np.bool_)) and bool(actual) is expected, where
    elif isinstance(expected, float):
        if math.isnan(expected):
            assert math.isnan(actual), where
        else:
            assert float(actual) == expected, f"{where}: {actual!r} != {expected!r}"
    elif isinstance(expected, int):
        assert int(actual) == expected, f"{where}: {actual!r} != {expected!r}"
    else:
        assert actual == expected, f"{where}: {actual!r} != {expected!r}"


def _time_sorted(plan):
    return sorted(plan, key=lambda x: x[1])


def _one_line(err: pytest.ExceptionInfo) -> str:
    text = str(err.value)
    assert text and "\n" not in text
    return text


@pytest.fixture(scope="module")
def bags(tmp_path_factory) -> dict[str, tuple[Path, list]]:
    root = tmp_path_factory.mktemp("bags")
    return {storage: (root / f"run_{storage}", _write(root / f"run_{storage}", storage))
            for storage in ("mcap", "sqlite3")}


# --------------------------------------------------------------------------------------------
# typestore


def test_msg_dir_and_types_parse():
    folder = find_msg_dir()
    assert all((folder / f"{name}.msg").is_file() for name in MSG_TYPES)
    ts = build_typestore()
    assert build_typestore() is ts  # cached
    for full in MSG_TYPES.values():
        assert full in ts.fielddefs
    # constants of the .msg files (uint8 OK=0 ...) parse as class constants
    alarm = ts.types[MSG_TYPES["HookLoadAlarm"]]
    assert (alarm.OK, alarm.WARN, alarm.ERROR, alarm.STALE) == (0, 1, 2, 3)
    est = ts.types[MSG_TYPES["HookLoadEstimate"]]
    assert (est.WINCH_IDLE, est.WINCH_HOISTING, est.WINCH_LOWERING) == (0, 1, 2)
    # indented comment continuation lines add no fields
    names = [x for x, _ in ts.fielddefs[MSG_TYPES["CraneState"]][1]]
    assert names == ["header", "crane", "boom_angle", "slew_angle", "hoist_length",
                     "winch_payout", "winch_speed"]


def _rosidl_json(full: str) -> Path | None:
    pkg, _, name = full.split("/")
    ament = os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep)
    prefixes = [sys.prefix, *filter(None, ament)]
    for prefix in prefixes:
        path = Path(prefix) / "share" / pkg / "msg" / f"{name}.json"
        if path.is_file():
            return path
    return None


@pytest.mark.parametrize("full", [*MSG_TYPES.values(), DIAGNOSTIC_ARRAY])
def test_type_hash_equals_rosidl(full):
    """rosbags' RIHS01 hash of the .msg text equals the hash rosidl generated at build time,
    so bags written here match what a ROS 2 recorder of the built messages writes."""
    path = _rosidl_json(full)
    if path is None:
        pytest.skip(f"no rosidl type description of {full} installed (msg/ not built)")
    hashes = {x["type_name"]: x["hash_string"] for x in json.loads(path.read_text())["type_hashes"]}
    assert build_typestore().hash_rihs01(full) == hashes[full]


def test_find_msg_dir_search_order(tmp_path, monkeypatch):
    repo_msg = find_msg_dir()
    ament = tmp_path / "ament" / "share" / "hoist_estimator" / "msg"
    ament.mkdir(parents=True)
    fake_init = tmp_path / "src" / "hoist_estimator" / "__init__.py"
    monkeypatch.setattr(hoist_estimator, "__file__", str(fake_init))
    monkeypatch.setattr(sys, "prefix", str(tmp_path / "venv"))
    prefixes = [str(tmp_path / "none"), str(tmp_path / "ament")]
    monkeypatch.setenv("AMENT_PREFIX_PATH", os.pathsep.join(prefixes))
    with pytest.raises(BagError) as err:
        find_msg_dir()
    text = _one_line(err)
    assert str(tmp_path / "src" / "msg") in text and str(tmp_path / "venv") in text
    assert str(ament) in text
    for name in MSG_TYPES:
        shutil.copy(repo_msg / f"{name}.msg", ament)
    assert find_msg_dir() == ament


def test_make_message_header_defaults_and_arrays():
    ts = build_typestore()
    msg = make_message(ts, "CraneState", t_ns=-1, frame_id="crane_ps", crane="ps",
                       winch_payout=[1, 2, 3, 4])
    assert msg.__msgtype__ == "hoist_estimator/msg/CraneState"
    # ROS time convention: floor seconds, nanosec in [0, 1e9)
    assert (msg.header.stamp.sec, msg.header.stamp.nanosec) == (-1, 999_999_999)
    assert stamp_ns(msg) == -1 and msg.header.frame_id == "crane_ps"
    assert isinstance(msg.winch_payout, np.ndarray) and msg.winch_payout.dtype == np.float64
    assert msg.winch_payout.tolist() == [1.0, 2.0, 3.0, 4.0]
    assert msg.winch_speed.dtype == np.float64 and msg.winch_speed.shape == (0,)
    assert (msg.boom_angle, msg.slew_angle, msg.hoist_length) == (0.0, 0.0, 0.0)
    est = make_message(ts, "hoist_estimator/msg/HookLoadEstimate", 5)
    assert (est.sheaves_stuck, est.winch_mode, est.crane, stamp_ns(est)) == (False, 0, "", 5)
    diag = make_message(ts, "DiagnosticArray", 7, status=[{"level": 1, "name": "n"}])
    assert diag.status[0].values == [] and diag.status[0].level == 1
    assert message_to_dict(diag) == {
        "header": {"stamp": {"sec": 0, "nanosec": 7}, "frame_id": ""},
        "status": [{"level": 1, "name": "n", "message": "", "hardware_id": "", "values": []}],
    }


@pytest.mark.parametrize(
    ("msgtype", "kwargs", "needle"),
    [
        ("LoadPin", {"pin_forse": 1.0}, "pin_forse"),
        ("LoadPin", {"sensor_id": 256}, "uint8"),
        ("LoadPin", {"pin_force": "heavy"}, "pin_force"),
        ("CraneState", {"winch_payout": [[1.0, 2.0]]}, "winch_payout"),
        ("NoSuchMsg", {}, "NoSuchMsg"),
        ("KeyValue", {"t_ns": 5}, "no header"),
    ],
)
def test_make_message_rejects_bad_input(msgtype, kwargs, needle):
    with pytest.raises(InputError) as err:
        make_message(build_typestore(), msgtype, **kwargs)
    assert needle in _one_line(err)


# --------------------------------------------------------------------------------------------
# round trips


@pytest.mark.parametrize("storage", ["mcap", "sqlite3"])
def test_roundtrip_anyreader(bags, storage):
    path, plan = bags[storage]
    got = []
    with AnyReader([path]) as reader:  # rosbags directly, types from the bag's own definitions
        for connection, t_ns, raw in reader.messages():
            msg = reader.deserialize(raw, connection.msgtype)
            fielddef = reader.typestore.fielddefs[connection.msgtype]
            got.append((connection.topic, t_ns, msg, fielddef))
    expected = _time_sorted(plan)
    assert [(x[0], x[1]) for x in got] == [(x[0], x[1]) for x in expected]
    for (topic, t_ns, msg, fielddef), (_, _, fields) in zip(got, expected):
        assert msg.__msgtype__ == MSG_TYPES.get(TOPICS[topic][0], DIAGNOSTIC_ARRAY)
        assert [name for name, _ in fielddef[1]] == list(fields)  # every field is compared
        _assert_same(msg, fields, f"{topic}@{t_ns}")


def test_roundtrip_mcap_library(bags):
    """The mcap file decodes with mcap-ros2-support from its embedded ros2msg schemas alone."""
    path, plan = bags["mcap"]
    files = list(path.glob("*.mcap"))
    assert len(files) == 1
    with files[0].open("rb") as stream:
        reader = make_reader(stream, decoder_factories=[DecoderFactory()])
        summary = reader.get_summary()
        for channel in summary.channels.values():
            qos = yaml.safe_load(channel.metadata["offered_qos_profiles"])
            want = QOS_EXPECTED[TOPICS[channel.topic][1]]
            assert (qos[0]["reliability"], qos[0]["durability"], qos[0]["history"],
                    qos[0]["depth"]) == want
            assert summary.schemas[channel.schema_id].encoding == "ros2msg"
        got = [
            (channel.topic, message.log_time, decoded)
            for _, channel, message, decoded in reader.iter_decoded_messages(log_time_order=True)
        ]
    expected = _time_sorted(plan)
    assert [(x[0], x[1]) for x in got] == [(x[0], x[1]) for x in expected]
    for (topic, t_ns, decoded), (_, _, fields) in zip(got, expected):
        _assert_same(decoded, fields, f"{topic}@{t_ns}")


@pytest.mark.parametrize("storage", ["mcap", "sqlite3"])
def test_open_bag_counts_times_qos(bags, storage):
    path, plan = bags[storage]
    info = open_bag(path)
    times = [t for _, t, _ in plan]
    assert info.storage == storage and info.path == path
    assert info.message_count == len(plan) == 24
    assert (info.start_ns, info.end_ns) == (min(times), max(times))
    assert info.duration_s == pytest.approx((max(times) - min(times)) / 1e9, abs=1e-12)
    assert set(info.topics) == set(TOPICS)
    for topic, (msgtype, qos) in TOPICS.items():
        topic_info = info.topics[topic]
        assert topic_info.count == 4
        assert topic_info.msgtype == MSG_TYPES.get(msgtype, DIAGNOSTIC_ARRAY)
        assert topic_info.qos == (QosInfo(*QOS_EXPECTED[qos]),) and topic_info.qos[0].profile == qos
    # the same QoS as rosbag2 reads it from metadata.yaml
    meta = yaml.safe_load((path / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert meta["version"] == 9 and meta["storage_identifier"] == storage
    for entry in meta["topics_with_message_count"]:
        qos = entry["topic_metadata"]["offered_qos_profiles"][0]
        assert qos["reliability"] == QOS_EXPECTED[TOPICS[entry["topic_metadata"]["name"]][1]][0]


@pytest.mark.parametrize("storage", ["mcap", "sqlite3"])
def test_read_messages_helper(bags, storage):
    path, plan = bags[storage]
    ts = build_typestore()
    got = list(read_messages(path, topics=["/crane/ps/state", "/mru/motion"], typestore=ts))
    expected = [x for x in _time_sorted(plan) if x[0] in ("/crane/ps/state", "/mru/motion")]
    assert [(x[0], x[1]) for x in got] == [(x[0], x[1]) for x in expected]
    for (topic, t_ns, msg), (_, _, fields) in zip(got, expected):
        assert type(msg) is ts.types[MSG_TYPES[TOPICS[topic][0]]]  # decoded with our typestore
        assert stamp_ns(msg) == t_ns - LATENCY_NS
        _assert_same(message_to_dict(msg), fields, f"{topic}@{t_ns}")
    # a single storage file is a bag too
    single = next(path.glob("*.mcap" if storage == "mcap" else "*.db3"))
    got_single = [(x[0], x[1]) for x in read_messages(single)]
    assert got_single == [(x[0], x[1]) for x in _time_sorted(plan)]
    assert open_bag(single).message_count == len(plan)


# --------------------------------------------------------------------------------------------
# reading errors


def _assert_bag_error(path: Path, needle: str) -> None:
    for call in (lambda: open_bag(path), lambda: list(read_messages(path))):
        with pytest.raises(BagError) as err:
            call()
        text = _one_line(err)
        assert str(path) in text and needle in text, text


def test_missing_path(tmp_path):
    _assert_bag_error(tmp_path / "nope", "no such file")


def test_empty_directory(tmp_path):
    _assert_bag_error(tmp_path, "empty directory")


@pytest.mark.parametrize(
    ("name", "content", "needle"),
    [
        ("random.mcap", bytes(np.random.default_rng(3).integers(0, 256, 4096, dtype=np.uint8)),
         "not an MCAP file"),
        ("config.mcap", json.dumps({"crane": "ps", "falls": 8}).encode(), "not an MCAP file"),
        ("random.db3", b"\x00" * 2048, "not an SQLite database"),
        ("notes.txt", b"hello", "not a rosbag2 bag"),
    ],
)
def test_foreign_file(tmp_path, name, content, needle):
    (tmp_path / name).write_bytes(content)
    _assert_bag_error(tmp_path / name, needle)


@pytest.mark.parametrize("cut", ["half", "tail"])
def test_truncated_mcap(bags, tmp_path, cut):
    src_dir, _ = bags["mcap"]
    shutil.copytree(src_dir, tmp_path / "bag")
    data_file = next((tmp_path / "bag").glob("*.mcap"))
    data = data_file.read_bytes()
    data_file.write_bytes(data[: len(data) // 2] if cut == "half" else data[:-64])
    _assert_bag_error(tmp_path / "bag", "truncated")
    single = tmp_path / "single.mcap"
    shutil.copy(data_file, single)
    _assert_bag_error(single, "truncated")


def test_sqlite_rows_missing_detected(bags, tmp_path):
    """Messages lost from the storage (metadata still counts them) are detected."""
    src_dir, _ = bags["sqlite3"]
    shutil.copytree(src_dir, tmp_path / "bag")
    db = sqlite3.connect(next((tmp_path / "bag").glob("*.db3")))
    with db:
        db.execute("DELETE FROM messages WHERE id > (SELECT MAX(id) - 3 FROM messages)")
    db.close()
    _assert_bag_error(tmp_path / "bag", "truncated or inconsistent")


@pytest.mark.parametrize(
    ("text", "needle"),
    [
        ("rosbag2_bagfile_information: [1, 2\n", "corrupt metadata.yaml"),
        ("just a string\n", "not rosbag2 metadata"),
        ("rosbag2_bagfile_information:\n  version: 9\n  storage_identifier: mcap\n"
         "  relative_file_paths: [run_mcap.mcap]\n", "missing"),
    ],
)
def test_corrupt_metadata(bags, tmp_path, text, needle):
    src_dir, _ = bags["mcap"]
    shutil.copytree(src_dir, tmp_path / "bag")
    (tmp_path / "bag" / "metadata.yaml").write_text(text)
    _assert_bag_error(tmp_path / "bag", needle)


def test_unknown_topic(bags):
    path, _ = bags["mcap"]
    with pytest.raises(BagError) as err:
        list(read_messages(path, topics=["/crane/sb/load_pin"]))
    text = _one_line(err)
    assert "/crane/sb/load_pin" in text and all(topic in text for topic in TOPICS)


# --------------------------------------------------------------------------------------------
# writing errors and atomicity


def _tree(path: Path) -> dict[str, bytes]:
    files = sorted(p for p in path.rglob("*") if p.is_file())
    return {str(p.relative_to(path)): p.read_bytes() for p in files}


def test_existing_output_without_overwrite(bags, tmp_path):
    target = tmp_path / "out"
    shutil.copytree(bags["mcap"][0], target)
    before = _tree(target)
    with pytest.raises(BagError) as err:
        BagWriter(target)
    assert str(target) in _one_line(err) and "exists" in str(err.value)
    assert _tree(target) == before
    assert sorted(x.name for x in tmp_path.iterdir()) == ["out"]


def test_overwrite_replaces(bags, tmp_path):
    target = tmp_path / "out"
    shutil.copytree(bags["mcap"][0], target)
    ts = build_typestore()
    with BagWriter(target, storage="sqlite3", overwrite=True) as bag:
        bag.add_topic("/crane/ps/load_pin", "LoadPin")
        bag.write("/crane/ps/load_pin", 10, make_message(ts, "LoadPin", 10, pin_force=1.0))
    info = open_bag(target)
    assert (info.storage, info.message_count) == ("sqlite3", 1)
    assert list(info.topics) == ["/crane/ps/load_pin"]
    assert sorted(x.name for x in tmp_path.iterdir()) == ["out"]


@pytest.mark.parametrize("existing", [False, True])
def test_exception_in_writer_leaves_nothing(bags, tmp_path, existing):
    target = tmp_path / "out"
    if existing:
        shutil.copytree(bags["mcap"][0], target)
    before = _tree(target) if existing else None
    ts = build_typestore()
    with pytest.raises(RuntimeError, match="simulated crash"):
        with BagWriter(target, overwrite=True) as bag:
            bag.add_topic("/mru/motion", "VesselMotion")
            bag.write("/mru/motion", 5, make_message(ts, "VesselMotion", 5, heave=1.0))
            raise RuntimeError("simulated crash")
    if existing:
        assert _tree(target) == before
        assert open_bag(target).message_count == 24
    else:
        assert not target.exists()
    assert sorted(x.name for x in tmp_path.iterdir()) == (["out"] if existing else [])


def test_writer_rejects_misuse(tmp_path):
    ts = build_typestore()
    with pytest.raises(InputError) as err:
        BagWriter(tmp_path / "x", storage="rosbag1")
    _one_line(err)
    with BagWriter(tmp_path / "bag") as bag:
        bag.add_topic("/crane/ps/load_pin", "LoadPin")
        pin = make_message(ts, "LoadPin", 1)
        motion = make_message(ts, "VesselMotion", 1)
        for call, needle in [
            (lambda: bag.write("/crane/ps/state", 1, pin), "not added"),
            (lambda: bag.write("/crane/ps/load_pin", 1, motion), "carries"),
            (lambda: bag.write("/crane/ps/load_pin", -1, pin), "t_ns"),
            (lambda: bag.write("/crane/ps/load_pin", 1.5, pin), "t_ns"),
            (lambda: bag.add_topic("/crane/ps/load_pin", "LoadPin"), "already"),
            (lambda: bag.add_topic("/x", "LoadPin", qos="fast"), "QoS"),
        ]:
            with pytest.raises(InputError) as err:
                call()
            assert needle in _one_line(err)
        bag.write("/crane/ps/load_pin", 1, pin)
    assert open_bag(tmp_path / "bag").message_count == 1


# --------------------------------------------------------------------------------------------
# the writer replaces only a bag


def test_overwrite_refuses_what_is_not_a_bag(bags, tmp_path):
    folder = tmp_path / "folder"
    folder.mkdir()
    (folder / "notes.txt").write_text("mine")
    file = tmp_path / "file.mcap"
    file.write_bytes(b"mine")
    extra = tmp_path / "bag_plus"
    shutil.copytree(bags["mcap"][0], extra)
    (extra / "notes.txt").write_text("mine")
    before = _tree(tmp_path)
    for target, needle in ((folder, "without metadata.yaml"), (file, "is a file"),
                           (extra, "notes.txt")):
        with pytest.raises(BagError) as err:
            BagWriter(target, overwrite=True)
        assert needle in _one_line(err) and "only a bag" in str(err.value)
    assert _tree(tmp_path) == before
    assert sorted(x.name for x in tmp_path.iterdir()) == ["bag_plus", "file.mcap", "folder"]


# --------------------------------------------------------------------------------------------
# compressed bags: rosbag2 file and message compression, MCAP chunk compression (rosbags'
# writer makes them); decompression is bounded


def _compressed_bag(path: Path, mode: str, payload: bytes | None = None,
                    storage: str = "mcap") -> None:
    """A bag written by rosbags' Writer with compression ``mode`` (file, message, storage):
    the test's ten LoadPin messages, or one message whose raw CDR is ``payload``."""
    from rosbags.rosbag2 import CompressionFormat, CompressionMode, StoragePlugin, Writer

    ts = build_typestore()
    writer = Writer(path, version=9, storage_plugin=StoragePlugin[storage.upper()])
    writer.set_compression(CompressionMode[mode.upper()], CompressionFormat.ZSTD)
    with writer:
        conn = writer.add_connection("/crane/ps/load_pin", "hoist_estimator/msg/LoadPin",
                                     typestore=ts)
        if payload is not None:
            writer.write(conn, T0_NS, payload)
            return
        for i in range(10):
            msg = make_message(ts, "LoadPin", T0_NS + i, crane="ps", sensor_id=1,
                               pin_force=1.0e6 + i)
            writer.write(conn, T0_NS + i, ts.serialize_cdr(msg, msg.__msgtype__))


def _unpacked(tmp: Path) -> list[str]:
    return sorted(p.name for p in tmp.iterdir() if p.name.startswith(".hoist_estimator-bag."))


@pytest.mark.parametrize("mode", ["file", "message", "storage"])
def test_compressed_bags_read_back(tmp_path, monkeypatch, mode):
    tmp = tmp_path / "tmp"
    tmp.mkdir()
    monkeypatch.setattr("tempfile.tempdir", str(tmp))  # where an unpacked copy would go
    path = tmp_path / "bag"
    _compressed_bag(path, mode)
    before = _tree(path)
    assert open_bag(path).message_count == 10
    forces = [msg.pin_force for _, _, msg in read_messages(path)]
    assert forces == [1.0e6 + i for i in range(10)]
    assert _tree(path) == before and _unpacked(tmp) == []


@pytest.mark.parametrize("mode, size", [
    ("file", 80 * 2**20),     # beyond 64 MiB + 200 x the compressed file
    ("message", 16 * 2**20),  # beyond 8 MiB + 200 x the compressed message
    ("storage", 16 * 2**20),  # an MCAP chunk: the same bound
])
def test_decompression_bomb_is_refused(tmp_path, monkeypatch, mode, size):
    tmp = tmp_path / "tmp"
    tmp.mkdir()
    monkeypatch.setattr("tempfile.tempdir", str(tmp))
    path = tmp_path / "bomb"
    _compressed_bag(path, mode, payload=bytes(size))
    stored = sum(p.stat().st_size for p in path.iterdir())
    assert stored < size / 1000  # zeros compress by more than 1000 x
    for read in (lambda: open_bag(path), lambda: list(read_messages(path))):
        with pytest.raises(BagError) as err:
            read()
        text = _one_line(err)
        assert str(path) in text and "decompression bomb" in text, text
    assert _unpacked(tmp) == []  # nothing left in the temporary folder


def test_unpacked_copy_of_a_killed_run_is_removed(tmp_path, monkeypatch):
    tmp = tmp_path / "tmp"
    tmp.mkdir()
    monkeypatch.setattr("tempfile.tempdir", str(tmp))
    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"],
                          capture_output=True, text=True, check=True)
    pid = int(dead.stdout)
    left = tmp / f".hoist_estimator-bag.{pid}.x1.unpacked"
    left.mkdir()
    (left / ".hoist_estimator_staging").write_text(json.dumps(
        {"pid": pid, "host": socket.gethostname()}))
    (left / "big.mcap").write_bytes(b"\0" * 1000)
    alive = tmp / f".hoist_estimator-bag.{os.getppid()}.x2.unpacked"  # a running process's
    alive.mkdir()
    (alive / ".hoist_estimator_staging").write_text(json.dumps(
        {"pid": os.getppid(), "host": socket.gethostname()}))
    path = tmp_path / "bag"
    _compressed_bag(path, "file")
    assert open_bag(path).message_count == 10
    assert _unpacked(tmp) == [alive.name]
