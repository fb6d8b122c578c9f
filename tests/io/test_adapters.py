"""The standard-message input adapters against hand-computed values, and their bad inputs.

Messages are real rosbags messages (the typestore's sensor_msgs, geometry_msgs, nav_msgs and
std_msgs types, as a bag reader decodes them) and, where the wheels are installed, real rclpy
messages: the adapters read attributes only, so both give the same samples.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from hoist_estimator.errors import InputError
from hoist_estimator.estimation.inputs import InputValidator
from hoist_estimator.io.adapters import (HeaveAdapter, ImuAdapter, JointStateAdapter,
                                         MruCombiner, PinAdapter, body_rates, euler_rates,
                                         quaternion_from_roll_pitch, roll_pitch_from_quaternion)
from hoist_estimator.io.config import load_config
from hoist_estimator.io.topic_map import (load_topic_map, topic_map_from_dict,
                                          topic_map_from_parameters)
from hoist_estimator.io.typestore import build_typestore, make_message

TS = build_typestore()
CFG = load_config()
T0 = 1_800_000_000_000_000_000
STD_PARAMS = "config/hook_load_estimator.standard_messages.params.yaml"


def _imu(t_ns, q, w=(0.0, 0.0, 0.0)):
    return make_message(TS, "sensor_msgs/msg/Imu", t_ns, "vessel_cog",
                        orientation=dict(zip("xyzw", q)),
                        angular_velocity=dict(zip("xyz", w)))


def _odom(t_ns, z, vz):
    return make_message(TS, "nav_msgs/msg/Odometry", t_ns, "level",
                        pose={"pose": {"position": {"z": z}}},
                        twist={"twist": {"linear": {"z": vz}}})


def _mru(q, w=(0.0, 0.0, 0.0), tol=0.01):
    """One MRU sample from an Imu and an Odometry heave stamped alike."""
    comb = MruCombiner()
    imu = ImuAdapter("mru/imu", comb, tol)
    heave = HeaveAdapter("mru/heave", "odometry", comb)
    assert imu.convert(_imu(T0, q, w), 0) == []   # waits for its heave
    out = heave.convert(_odom(T0, 0.5, -0.25), 0)
    assert len(out) == 1 and out[0].t_ns == T0 and not out[0].receive_time
    return out[0].sample, imu


# ------------------------------------------------------------------------------ attitude


def test_quaternion_of_known_roll_and_pitch():
    # a rotation of 0.1 rad about x: q = (sin 0.05, 0, 0, cos 0.05)
    s, _ = _mru((math.sin(0.05), 0.0, 0.0, math.cos(0.05)))
    assert s.roll_rad == pytest.approx(0.1, abs=1e-15) and s.pitch_rad == pytest.approx(0, abs=1e-15)
    # 0.2 rad about y
    s, _ = _mru((0.0, math.sin(0.1), 0.0, math.cos(0.1)))
    assert s.pitch_rad == pytest.approx(0.2, abs=1e-15) and s.roll_rad == pytest.approx(0, abs=1e-15)
    # roll 0.1 then pitch 0.2 (Z-Y-X, yaw 0): q = (sr cp, cr sp, -sr sp, cr cp) of the halves
    sr, cr, sp, cp = math.sin(0.05), math.cos(0.05), math.sin(0.1), math.cos(0.1)
    s, _ = _mru((sr * cp, cr * sp, -sr * sp, cr * cp))
    assert (s.roll_rad, s.pitch_rad) == pytest.approx((0.1, 0.2), abs=1e-15)
    assert (s.heave_m, s.heave_rate) == (0.5, -0.25)
    assert math.isnan(s.heave_accel) and math.isnan(s.roll_accel) and math.isnan(s.pitch_accel)
    # the yaw (heading) does not change roll and pitch
    r, p, problem = roll_pitch_from_quaternion(*quaternion_from_roll_pitch(0.1, 0.2, 1.3))
    assert problem is None and (r, p) == pytest.approx((0.1, 0.2), abs=1e-14)


def test_signs_are_those_of_vessel_motion():
    """REP 103 (x forward, y port, z up): +roll lifts the port side (starboard down), +pitch
    lowers the bow, as VesselMotion.msg says."""
    def rotate(q, v):
        x, y, z, w = q
        u = np.array([x, y, z])
        v = np.asarray(v, dtype=float)
        return v + 2 * w * np.cross(u, v) + 2 * np.cross(u, np.cross(u, v))

    q = quaternion_from_roll_pitch(0.1, 0.0)
    assert rotate(q, [0, 1, 0])[2] > 0          # the port side goes up: starboard down
    r, p, _ = roll_pitch_from_quaternion(*q)
    assert r > 0
    q = quaternion_from_roll_pitch(0.0, 0.1)
    assert rotate(q, [1, 0, 0])[2] < 0          # the bow goes down
    assert roll_pitch_from_quaternion(*q)[1] > 0


def test_rates_from_the_body_rates():
    # level: the roll and pitch rates are the body rates about x and y
    s, _ = _mru((0.0, 0.0, 0.0, 1.0), (0.01, -0.02, 0.3))
    assert (s.roll_rate, s.pitch_rate) == (0.01, -0.02)
    # at roll 0.1, pitch 0.2, w = (0.01, 0.02, 0): d roll/dt = wx + tan(pitch) sin(roll) wy,
    # d pitch/dt = cos(roll) wy
    s, _ = _mru(quaternion_from_roll_pitch(0.1, 0.2), (0.01, 0.02, 0.0))
    assert s.roll_rate == pytest.approx(0.01 + math.tan(0.2) * math.sin(0.1) * 0.02, abs=1e-15)
    assert s.pitch_rate == pytest.approx(math.cos(0.1) * 0.02, abs=1e-15)
    assert euler_rates(0.1, 0.2, *body_rates(0.1, 0.2, 0.03, -0.04)) == pytest.approx(
        (0.03, -0.04), abs=1e-16)


def test_unnormalised_quaternion():
    validator = InputValidator.from_config(CFG)
    q = quaternion_from_roll_pitch(0.1, 0.2)
    # within the tolerance: normalised, the same angles
    s, imu = _mru(tuple(1.005 * x for x in q))
    assert (s.roll_rad, s.pitch_rad) == pytest.approx((0.1, 0.2), abs=1e-14) and imu.issues == 0
    # twice the norm: invalid, the adapter says why, the validator rejects it (INPUT_INVALID)
    s, imu = _mru(tuple(2.0 * x for x in q))
    assert math.isnan(s.roll_rad) and math.isnan(s.pitch_rad)
    assert imu.issues == 1 and "norm 2 is more than 0.01 from 1" in imu.last_issue
    check = validator.check_mru(s.__class__(0.0, *[getattr(s, f) for f in (
        "heave_m", "roll_rad", "pitch_rad", "heave_rate", "roll_rate", "pitch_rate")]))
    assert not check.accepted and {i.field for i in check.issues} >= {"roll_rad", "pitch_rad"}
    # NaN in the quaternion: the same
    s, imu = _mru((math.nan, 0.0, 0.0, 1.0))
    assert math.isnan(s.roll_rad) and "not finite" in imu.last_issue


def test_mru_pairing_does_not_depend_on_arrival_order():
    q1, q2 = quaternion_from_roll_pitch(0.01, 0.0), quaternion_from_roll_pitch(0.02, 0.0)
    results = []
    for order in ("imu_first", "heave_first"):
        comb = MruCombiner()
        imu, heave = ImuAdapter("i", comb), HeaveAdapter("h", "odometry", comb)
        out = []
        for k, q in enumerate((q1, q2)):
            t = T0 + k * 100_000_000
            pair = [(imu, _imu(t, q)), (heave, _odom(t, 0.1 * k, 0.0))]
            for a, m in (pair if order == "imu_first" else pair[::-1]):
                out += a.convert(m, 0)
        results.append([(x.t_ns, x.sample) for x in out])
    assert results[0] == results[1] and len(results[0]) == 2
    assert [s.heave_m for _, s in results[0]] == [0.0, 0.1]
    # an Imu message with no heave before the next one: dropped, and counted
    comb = MruCombiner()
    imu = ImuAdapter("i", comb)
    assert imu.convert(_imu(T0, q1), 0) == [] and imu.convert(_imu(T0 + 10**8, q2), 0) == []
    assert imu.dropped == 1


def test_heave_rate_derived_from_point_stamped_and_float64():
    for kind in ("point_stamped", "float64"):
        comb = MruCombiner()
        imu, heave = ImuAdapter("i", comb), HeaveAdapter("h", kind, comb)
        out = []
        for k, z in enumerate((0.0, 0.2, 0.1)):
            t = T0 + k * 100_000_000
            if kind == "point_stamped":
                m = make_message(TS, "geometry_msgs/msg/PointStamped", t, "level",
                                 point={"z": z})
            else:
                m = make_message(TS, "std_msgs/msg/Float64", data=z)
            out += heave.convert(m, t)   # Float64: the receive time is its stamp
            out += imu.convert(_imu(t, (0.0, 0.0, 0.0, 1.0)), 0)
        # the first heave gives no sample; then the backward differences 2.0 and -1.0 m/s
        assert [s.sample.heave_rate for s in out] == pytest.approx([2.0, -1.0], abs=1e-12)
        assert heave.receive_stamped == (3 if kind == "float64" else 0)


# ------------------------------------------------------------------------------ pins


def _wrench(t, f):
    return make_message(TS, "geometry_msgs/msg/WrenchStamped", t, "cell",
                        wrench={"force": dict(zip("xyz", f)), "torque": {"x": 5.0}})


def test_wrench_components():
    f = (1.0e3, -2.0e6, 3.0e6)
    for force, want in (("z", 3.0e6), ("-y", 2.0e6), ("x", 1.0e3), ("-z", -3.0e6),
                        ("norm", math.sqrt(1e6 + 4e12 + 9e12))):
        a = PinAdapter("crane/ps/load_cell_1", "wrench", "ps", [(1, 0)], force)
        (out,) = a.convert(_wrench(T0, f), 0)
        assert out.t_ns == T0 and out.sample.crane == "ps" and out.sample.sensor_id == 1
        assert out.sample.pin_force_N == pytest.approx(want, rel=1e-15)
    a = PinAdapter("c", "wrench", "ps", [(2, 0)], "-y", scale=0.5)
    assert a.convert(_wrench(T0, f), 0)[0].sample.pin_force_N == 1.0e6


def test_float64_pins_and_bad_pin_values():
    validator = InputValidator.from_config(CFG)
    a = PinAdapter("p", "float64", "ps", [(1, 0)], scale=1000.0)   # kN on the wire
    (out,) = a.convert(make_message(TS, "std_msgs/msg/Float64", data=1500.0), T0 + 7)
    assert out.sample.pin_force_N == 1.5e6 and out.t_ns == T0 + 7 and out.receive_time
    assert a.receive_stamped == 1
    arr = make_message(TS, "std_msgs/msg/Float64MultiArray", data=[1.1e6, 1.2e6])
    m = PinAdapter("p", "float64_multi_array", "ps", [(1, 1), (2, 0)])
    assert [(x.sample.sensor_id, x.sample.pin_force_N) for x in m.convert(arr, T0)] == [
        (1, 1.2e6), (2, 1.1e6)]
    # an index beyond the array, and NaN: a NaN force, the adapter says why, INPUT_INVALID
    bad = PinAdapter("p", "float64_multi_array", "ps", [(1, 2)])
    (out,) = bad.convert(arr, T0)
    assert math.isnan(out.sample.pin_force_N) and "no index 2" in bad.last_issue
    nan = PinAdapter("p", "float64", "ps", [(2, 0)])
    (out,) = nan.convert(make_message(TS, "std_msgs/msg/Float64", data=math.nan), T0)
    assert math.isnan(out.sample.pin_force_N) and "not finite" in nan.last_issue
    check = validator.check_pin(out.at(1.0))
    assert not check.accepted and check.issues[0].field == "pin_force_N"


# ------------------------------------------------------------------------------ winches


def _joints(t, names, pos, vel):
    return make_message(TS, "sensor_msgs/msg/JointState", t, "ps", name=names, position=pos,
                        velocity=vel)


def test_joint_state_winches():
    a = JointStateAdapter("crane/ps/joint_states", "ps", ["lf", "rf", "lr", "rr"],
                          boom_angle="boom", slew_angle=0.25, hoist_length="hl")
    # joints in another order than the winches, and one joint the map does not use
    names = ["hl", "rr", "lf", "boom", "cab_door", "lr", "rf"]
    pos = [61.5, 0.4, 0.1, 1.2, 9.0, 0.3, 0.2]
    vel = [0.0, -0.04, -0.01, 0.0, 1.0, -0.03, -0.02]
    (out,) = a.convert(_joints(T0, names, pos, vel), 0)
    s = out.sample
    assert s.winch_payout_m == (0.1, 0.2, 0.3, 0.4)
    assert s.winch_speed_m_s == (-0.01, -0.02, -0.03, -0.04)
    assert (s.boom_angle_rad, s.slew_angle_rad, s.hoist_length_m) == (1.2, 0.25, 61.5)
    assert a.issues == 0 and out.t_ns == T0
    # a drum in radians: scale = its effective radius [m]
    r = JointStateAdapter("j", "ps", ["lf", "rf", "lr", "rr"], 1.0, 0.0, 60.0, scale=2.0)
    assert r.convert(_joints(T0, names, pos, vel), 0)[0].sample.winch_payout_m == (
        0.2, 0.4, 0.6, 0.8)


def test_joint_state_missing_joint_and_velocity():
    validator = InputValidator.from_config(CFG)
    a = JointStateAdapter("j", "ps", ["lf", "rf", "lr", "rr"], 1.0, 0.0, 60.0)
    (out,) = a.convert(_joints(T0, ["lf", "rf", "rr"], [0.1, 0.2, 0.4], [0.0, 0.0, 0.0]), 0)
    assert math.isnan(out.sample.winch_payout_m[2]) and math.isnan(out.sample.winch_speed_m_s[2])
    assert a.issues == 1 and "lacks lr (position), lr (velocity)" in a.last_issue
    check = validator.check_crane_state(out.at(1.0))
    assert not check.accepted
    assert {i.field for i in check.issues} == {"winch_payout_m[2]", "winch_speed_m_s[2]"}
    # no velocity at all
    (out,) = a.convert(_joints(T0, ["lf", "rf", "lr", "rr"], [0.1] * 4, []), 0)
    assert all(math.isnan(v) for v in out.sample.winch_speed_m_s) and "velocity" in a.last_issue


def test_rclpy_messages_give_the_same_samples():
    """The node's rclpy messages and a bag's rosbags messages through the same adapter."""
    pytest.importorskip("sensor_msgs.msg", reason="ROS 2 wheels (make setup)")
    from geometry_msgs.msg import WrenchStamped
    from sensor_msgs.msg import Imu, JointState

    from hoist_estimator.ros.convert import from_rosbags

    q = quaternion_from_roll_pitch(0.03, -0.02)
    for bag_msg, cls in ((_wrench(T0, (1.0, 2.0, 3.0e6)), WrenchStamped),
                         (_joints(T0, ["lf", "rf", "lr", "rr"], [0.1, 0.2, 0.3, 0.4],
                                  [0.01, 0.02, 0.03, 0.04]), JointState),
                         (_imu(T0, q, (0.01, 0.02, 0.03)), Imu)):
        ros_msg = from_rosbags(bag_msg, cls)
        assert isinstance(ros_msg, cls)

        def adapter():
            if cls is WrenchStamped:
                return PinAdapter("p", "wrench", "ps", [(1, 0)])
            if cls is JointState:
                return JointStateAdapter("j", "ps", ["lf", "rf", "lr", "rr"], 1.0, 0.0, 60.0)
            comb = MruCombiner()
            comb.add_heave(T0, 0.0, 0.0)
            return ImuAdapter("i", comb)
        assert adapter().convert(bag_msg, 0) == adapter().convert(ros_msg, 0)


# ------------------------------------------------------------------------------ topic map


def test_topic_map_of_the_shipped_parameters_file():
    tm = load_topic_map(STD_PARAMS, CFG)
    assert tm.mru.type == "imu" and tm.mru.heave_type == "odometry"
    assert tm.own_mru_topic() is None and tm.own_pin_topic("ps") is None
    assert tm.states["sb"].winches == ("sb_winch_lf", "sb_winch_rf", "sb_winch_lr", "sb_winch_rr")
    kinds = sorted(type(a).__name__ for a in tm.adapters())
    assert kinds == ["HeaveAdapter", "ImuAdapter", "JointStateAdapter", "JointStateAdapter",
                     "PinAdapter", "PinAdapter", "PinAdapter", "PinAdapter"]
    # the node reads the same section as flattened parameters (rclpy's form)
    import yaml
    doc = yaml.safe_load(open(STD_PARAMS, encoding="utf-8"))
    flat = {}

    def walk(prefix, d):
        for k, v in d.items():
            if isinstance(v, dict):
                walk(f"{prefix}{k}.", v)
            else:
                flat[f"{prefix}{k}"] = v
    walk("inputs.", next(iter(doc.values()))["ros__parameters"]["inputs"])
    assert topic_map_from_parameters(flat, CFG) == tm.__class__(tm.mru, tm.pins, tm.states,
                                                                "parameter")


def test_topic_map_defaults_and_bad_entries():
    tm = topic_map_from_dict({"cranes": {"ps": {"state": {
        "type": "joint_state", "winches": ["a", "b", "c", "d"]}}}}, CFG)
    s = tm.states["ps"]
    c = CFG.cranes["ps"]
    assert (s.boom_angle, s.slew_angle, s.hoist_length) == (
        c.reeving.boom_angle_rad, c.boom.slew_rad, c.reeving.hoist_length_m)
    assert tm.own_pin_topic("ps") == "crane/ps/load_pin" and tm.own_mru_topic() == "mru/motion"
    bad = [({"mru": {"type": "gps"}}, "inputs.mru.type: 'gps' is not one of"),
           ({"mru": {"type": "imu"}}, "inputs.mru.heave: an Imu MRU needs a heave input"),
           ({"cranes": {"xx": {}}}, "inputs.cranes.xx: no crane 'xx' in the config"),
           ({"cranes": {"ps": {"pin1": {"type": "wrench", "force": "w"}}}},
            "inputs.cranes.ps.pin1.force: 'w' is not one of"),
           ({"cranes": {"ps": {"pin1": {"typo": 1}}}}, "inputs.cranes.ps.pin1.typo: unknown key"),
           ({"cranes": {"ps": {"state": {"type": "joint_state", "winches": ["a"]}}}},
            "inputs.cranes.ps.state.winches: 1 names for 4 winches"),
           ({"cranes": {"ps": {"state": {"type": "joint_state", "winches": ["a"] * 4,
                                         "boom_angle": None}}}},
            "inputs.cranes.ps.state.boom_angle: expected a joint name or a number")]
    for inputs, text in bad:
        with pytest.raises(InputError, match=text.replace("(", r"\(").replace(")", r"\)")):
            topic_map_from_dict(inputs, CFG)


def test_topic_map_file_errors(tmp_path):
    p = tmp_path / "t.yaml"
    p.write_text("inputs: [\n", encoding="utf-8")
    with pytest.raises(InputError, match="not valid YAML at line 2"):
        load_topic_map(p, CFG)
    p.write_text("something: 1\n", encoding="utf-8")
    with pytest.raises(InputError, match="no inputs section"):
        load_topic_map(p, CFG)
    with pytest.raises(InputError, match="no such file"):
        load_topic_map(tmp_path / "missing.yaml", CFG)
