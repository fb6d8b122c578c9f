"""The 3-s test bag for the live bag player (written with the real BagWriter).

Topics, bag (log) time t from 0 to 3.0 s after T0_NS:

- /mru/motion          VesselMotion  10 Hz, t = 0.0 .. 3.0 (31 messages)  qos sensor
- /crane/ps/load_pin   LoadPin       pins 1 and 2, 10 Hz each, t = 0.05 (+1 ms for pin 2) .. 2.95
                                     (60 messages)                        qos sensor
- /crane/ps/state      CraneState    5 Hz, t = 0.0 .. 3.0 (16 messages)   qos sensor
- /truth/ps/hook_load  HookLoadEstimate 10 Hz (30 messages)               qos reliable

Header stamps are the sample times; the log time is 2 ms later (transport delay), so a player
that restamps or plays by header stamps instead of log times is caught. Every message carries
distinct field values.
"""
import math

from hoist_estimator.io.bags import BagWriter
from hoist_estimator.io.typestore import build_typestore, make_message

T0_NS = 1_700_000_000_000_000_000
LOG_DELAY_NS = 2_000_000
SPAN_S = 3.0
SENSOR_TOPICS = ("/mru/motion", "/crane/ps/load_pin", "/crane/ps/state")
TRUTH_TOPIC = "/truth/ps/hook_load"
TYPES = {"/mru/motion": "VesselMotion", "/crane/ps/load_pin": "LoadPin",
         "/crane/ps/state": "CraneState", TRUTH_TOPIC: "HookLoadEstimate"}


def _ns(seconds):
    return T0_NS + round(seconds * 1e9)


def write_play_bag(path):
    """Write the bag at ``path``; return the number of sensor messages."""
    ts = build_typestore()
    items = []  # (log time, topic, message)
    for k in range(31):
        t = _ns(0.1 * k)
        msg = make_message(
            ts, "VesselMotion", t, "vessel_cog", heave=0.5 * math.sin(0.3 * k), roll=0.001 * k,
            pitch=-0.0005 * k, heave_rate=0.15 * math.cos(0.3 * k), roll_rate=1e-4 * k,
            pitch_rate=-2e-5 * k, heave_accel=float("nan") if k % 7 == 0 else -0.045 * k,
            roll_accel=float("nan"), pitch_accel=float("nan"))
        items.append((t + LOG_DELAY_NS, "/mru/motion", msg))
    for k in range(30):
        for sensor in (1, 2):
            t = _ns(0.05 + 0.1 * k) + (sensor - 1) * 1_000_000
            msg = make_message(ts, "LoadPin", t, f"ps_pin_{sensor}", crane="ps",
                               sensor_id=sensor, pin_force=1.40e6 + 1000.0 * k + 0.25 * sensor)
            items.append((t + LOG_DELAY_NS, "/crane/ps/load_pin", msg))
    for k in range(16):
        t = _ns(0.2 * k)
        msg = make_message(ts, "CraneState", t, "ps", crane="ps", boom_angle=1.0 + 0.001 * k,
                           slew_angle=-0.25, hoist_length=60.0 - 0.01 * k,
                           winch_payout=[0.01 * k, -0.01 * k, 0.02 * k, -0.02 * k],
                           winch_speed=[0.05, -0.05, 0.1, -0.1])
        items.append((t + LOG_DELAY_NS + 500_000, "/crane/ps/state", msg))
    for k in range(30):
        t = _ns(0.1 * k + 0.03)
        msg = make_message(ts, "HookLoadEstimate", t, "ps", crane="ps", hook_load=2.9e7 + k,
                           pin_wire_force_corrected=[3.6e5, 3.7e5])
        items.append((t + LOG_DELAY_NS, TRUTH_TOPIC, msg))
    items.sort(key=lambda x: x[0])
    with BagWriter(path, typestore=ts) as bag:
        for topic in SENSOR_TOPICS:
            bag.add_topic(topic, TYPES[topic], qos="sensor")
        bag.add_topic(TRUTH_TOPIC, TYPES[TRUTH_TOPIC], qos="reliable")
        for t_log, topic, msg in items:
            bag.write(topic, t_log, msg)
    return sum(1 for _, topic, _ in items if topic != TRUTH_TOPIC)
