"""Message conversion (rosbags -> rclpy -> dict -> YAML) and the QoS profiles, in-process.

No DDS traffic here: the rclpy message classes and QoS objects are plain Python objects.
"""
from __future__ import annotations

import array
import math
import sys

import numpy as np
import pytest
import yaml

from hoist_estimator.errors import InputError
from hoist_estimator.io.bags import QOS_PROFILES
from hoist_estimator.io.typestore import build_typestore, make_message, message_to_dict

from .conftest import HERE

sys.path.insert(0, str(HERE / "scripts"))
from msg_samples import SAMPLES  # noqa: E402

from hoist_estimator.ros import convert, qos  # noqa: E402  (needs rclpy: after conftest's skip)

import hoist_estimator.msg as hmsg  # noqa: E402

TYPESTORE = build_typestore()
SAMPLE_TYPES = {type_name: values for type_name, values in SAMPLES.values()}


def _nan_safe(value):
    """Replace NaN by a marker so that == compares NaN equal to NaN (and nothing else)."""
    if isinstance(value, dict):
        return {k: _nan_safe(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_nan_safe(v) for v in value]
    if isinstance(value, float) and math.isnan(value):
        return "<nan>"
    return value


def _yaml_doc(text: str):
    assert text.endswith("\n---\n")
    docs = [d for d in yaml.safe_load_all(text) if d is not None]
    assert len(docs) == 1
    return docs[0]


def _diagnostic_array():
    return make_message(
        TYPESTORE, "DiagnosticArray", t_ns=1_700_000_000_250_000_000, frame_id="",
        status=[
            {"level": 1, "name": "hoist_estimator: ps", "message": "pin 2 stale",
             "hardware_id": "ps", "values": [{"key": "age_s", "value": "1.5"},
                                             {"key": "yes", "value": ""}]},
            {"level": 0, "name": "hoist_estimator: sb", "message": "", "hardware_id": "sb",
             "values": []},
        ],
    )


@pytest.mark.parametrize("type_name", sorted(SAMPLE_TYPES))
def test_rosbags_message_to_rclpy_to_dict_equals_the_original(type_name):
    original = make_message(TYPESTORE, type_name, **SAMPLE_TYPES[type_name])
    msg = convert.from_rosbags(original)
    assert type(msg) is getattr(hmsg, type_name)
    assert convert.message_type_name(msg) == f"hoist_estimator/msg/{type_name}"
    as_dict = convert.to_dict(msg)
    assert _nan_safe(as_dict) == _nan_safe(message_to_dict(original))
    # and the dict view is exactly what the sample put in (independent of io.typestore)
    assert _nan_safe(as_dict) == _nan_safe(SAMPLE_TYPES[type_name])
    # float64[] fields are array.array('d') in rclpy (what its serializer wants)
    for name, ftype in type(msg).get_fields_and_field_types().items():
        if ftype == "sequence<double>":
            value = getattr(msg, name)
            assert isinstance(value, array.array) and value.typecode == "d"
            assert isinstance(getattr(original, name), np.ndarray)


def test_nested_sequences_and_byte_fields_convert():
    original = _diagnostic_array()
    msg = convert.from_rosbags(original)
    assert msg.status[0].level == b"\x01"  # rclpy's 'byte' is a 1-byte bytes value
    assert msg.status[0].values[0].key == "age_s"
    assert convert.to_dict(msg) == message_to_dict(original)


@pytest.mark.parametrize("type_name", sorted(SAMPLE_TYPES))
def test_dict_to_rclpy_round_trip(type_name):
    msg = convert.from_dict(f"hoist_estimator/msg/{type_name}", SAMPLE_TYPES[type_name])
    assert _nan_safe(convert.to_dict(msg)) == _nan_safe(SAMPLE_TYPES[type_name])


def test_from_dict_accepts_numpy_and_partial_dicts_and_rejects_bad_fields():
    msg = convert.from_dict(hmsg.CraneState, {"winch_payout": np.array([1.5, -2.5])})
    assert msg.winch_payout.tolist() == [1.5, -2.5]
    assert msg.crane == "" and msg.header.stamp.sec == 0
    with pytest.raises(InputError, match="unknown field.*pin_forc"):
        convert.from_dict(hmsg.LoadPin, {"pin_forc": 1.0})
    with pytest.raises(InputError, match="must be a string"):
        convert.from_dict(hmsg.LoadPin, {"crane": 3})
    with pytest.raises(InputError, match="not available to rclpy"):
        convert.message_class("no_such_pkg/msg/Thing")


@pytest.mark.parametrize("type_name", sorted(SAMPLE_TYPES))
def test_yaml_parses_back_to_the_dict(type_name):
    msg = convert.from_dict(getattr(hmsg, type_name), SAMPLE_TYPES[type_name])
    as_dict = convert.to_dict(msg)
    assert _nan_safe(_yaml_doc(convert.to_yaml(msg))) == _nan_safe(as_dict)
    assert convert.to_yaml(msg) == convert.to_yaml(as_dict)


def test_yaml_parses_back_for_nested_sequences():
    as_dict = convert.to_dict(convert.from_rosbags(_diagnostic_array()))
    assert _yaml_doc(convert.to_yaml(as_dict)) == as_dict


def test_yaml_layout_is_that_of_ros2_topic_echo():
    msg = convert.from_dict(hmsg.CraneState, {
        "header": {"stamp": {"sec": 1, "nanosec": 500}, "frame_id": ""},
        "crane": "ps", "boom_angle": 1.0472, "slew_angle": float("nan"), "hoist_length": 1e-05,
        "winch_payout": [0.1, -0.2], "winch_speed": []})
    assert convert.to_yaml(msg) == (
        "header:\n"
        "  stamp:\n"
        "    sec: 1\n"
        "    nanosec: 500\n"
        "  frame_id: ''\n"
        "crane: ps\n"
        "boom_angle: 1.0472\n"
        "slew_angle: .nan\n"
        "hoist_length: 1.0e-05\n"
        "winch_payout:\n"
        "- 0.1\n"
        "- -0.2\n"
        "winch_speed: []\n"
        "---\n"
    )
    # strings are quoted only where YAML would read them as something else
    alarm = convert.from_dict(hmsg.HookLoadAlarm, {
        "crane": "yes", "code": "OVERLOAD", "message": "load: 310 t", "value": 3.0e6,
        "limit": float("inf")})
    text = convert.to_yaml(alarm)
    assert "\ncrane: 'yes'\n" in text and "\ncode: OVERLOAD\n" in text
    assert "\nmessage: 'load: 310 t'\n" in text
    assert "\nvalue: 3000000.0\n" in text and "\nlimit: .inf\n" in text
    # nested sequence of messages: '- ' items at the key's indentation, fields 2 further
    text = convert.to_yaml(convert.from_rosbags(_diagnostic_array()))
    assert "status:\n- level: 1\n  name: 'hoist_estimator: ps'\n" in text
    assert "  values:\n  - key: age_s\n    value: '1.5'\n  - key: 'yes'\n    value: ''\n" in text
    # a single field: one scalar line (no YAML document end marker)
    assert convert.to_yaml(1471234.5) == "1471234.5\n---\n"
    assert convert.to_yaml([0.1, 0.2]) == "- 0.1\n- 0.2\n---\n"


def test_field_paths():
    assert convert.check_field_path(hmsg.LoadPin, "header.stamp.sec") == ["header", "stamp", "sec"]
    data = convert.to_dict(convert.from_dict(hmsg.LoadPin, SAMPLE_TYPES["LoadPin"]))
    assert convert.field_value(data, ["header", "stamp"]) == {"sec": 1700000001, "nanosec": 5}
    with pytest.raises(InputError, match="has no field 'force'"):
        convert.check_field_path(hmsg.LoadPin, "force")
    with pytest.raises(InputError, match="pin_force is not a message"):
        convert.check_field_path(hmsg.LoadPin, "pin_force.x")


# --------------------------------------------------------------------------------------------
# QoS


def _policies(p):
    return (p.reliability.name, p.durability.name, p.history.name, p.depth)


def test_qos_profiles_follow_rep_2003():
    from rclpy.qos import qos_profile_sensor_data

    assert _policies(qos.sensor_qos()) == ("BEST_EFFORT", "VOLATILE", "KEEP_LAST", 5)
    assert _policies(qos.sensor_qos()) == _policies(qos_profile_sensor_data)
    assert _policies(qos.estimate_qos()) == ("RELIABLE", "VOLATILE", "KEEP_LAST", 10)
    assert _policies(qos.alarm_qos()) == ("RELIABLE", "TRANSIENT_LOCAL", "KEEP_LAST", 10)
    assert _policies(qos.diagnostics_qos())[:2] == ("RELIABLE", "VOLATILE")
    assert _policies(qos.clock_qos()) == ("BEST_EFFORT", "VOLATILE", "KEEP_LAST", 1)
    # every call gives a new object: changing one cannot leak into the next or into rclpy's preset
    first = qos.sensor_qos()
    first.depth = 99
    assert qos.sensor_qos().depth == 5 and qos_profile_sensor_data.depth == 5


def test_qos_from_bag_profile_names():
    assert set(QOS_PROFILES) == {"sensor", "reliable", "transient_local"}
    assert _policies(qos.qos_from_bag_profile("sensor")) == _policies(qos.sensor_qos())
    assert _policies(qos.qos_from_bag_profile("reliable")) == (
        "RELIABLE", "VOLATILE", "KEEP_LAST", 10)
    assert _policies(qos.qos_from_bag_profile("transient_local")) == (
        "RELIABLE", "TRANSIENT_LOCAL", "KEEP_LAST", 1)
    with pytest.raises(InputError, match="unknown bag QoS profile"):
        qos.qos_from_bag_profile("latched")


def test_fixed_size_arrays_become_numpy_arrays_of_the_exact_dtype():
    from geometry_msgs.msg import PoseWithCovariance

    covariance = np.arange(36, dtype=float) * 0.5
    original = make_message(TYPESTORE, "geometry_msgs/msg/PoseWithCovariance",
                            pose={"position": {"x": 1.5}}, covariance=covariance)
    msg = convert.from_rosbags(original)
    assert isinstance(msg, PoseWithCovariance)
    assert msg.covariance.dtype == np.float64 and msg.covariance.shape == (36,)
    assert convert.to_dict(msg) == message_to_dict(original)
    with pytest.raises(InputError, match="exactly 36 elements"):
        convert.from_dict(PoseWithCovariance, {"covariance": [0.0] * 35})
