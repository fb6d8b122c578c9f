"""Subscribe to bag-player topics with rclpy (a separate process); print what arrived as JSON.

usage: bag_sub.py EXPECT IDLE_S MAX_S TOPIC=Type [TOPIC=Type ...]

Every TOPIC is subscribed with the sensor-data QoS (best effort, keep last 5: REP 2003, and a
best-effort subscription also connects to reliable publishers); Type is a class of
hoist_estimator.msg or 'Clock' (rosgraph_msgs). Prints 'ready' once subscribed, then exits after
EXPECT messages on non-/clock topics, IDLE_S seconds without a message (after the first one), or
MAX_S seconds, printing one JSON line per message received: topic, receive time
(time.monotonic, comparable across processes) and the fields (independent of ros.convert; NaN
as the string "nan").
"""
import json
import math
import sys
import time

import rclpy
from rclpy.qos import qos_profile_sensor_data, QoSProfile

import hoist_estimator.msg as hmsg
from rosgraph_msgs.msg import Clock


def to_plain(msg):
    if hasattr(msg, "get_fields_and_field_types"):
        return {name: to_plain(getattr(msg, name)) for name in msg.get_fields_and_field_types()}
    if isinstance(msg, float) and math.isnan(msg):
        return "nan"
    if hasattr(msg, "tolist"):
        return [("nan" if isinstance(x, float) and math.isnan(x) else x) for x in msg.tolist()]
    if isinstance(msg, (list, tuple)):
        return [to_plain(v) for v in msg]
    return msg


def main():
    expect, idle_s, max_s = int(sys.argv[1]), float(sys.argv[2]), float(sys.argv[3])
    specs = [x.split("=", 1) for x in sys.argv[4:]]
    rclpy.init()
    node = rclpy.create_node("hoist_test_bag_subscriber")
    # the sensor-data profile with a deeper reader queue (a local setting, no effect on QoS
    # matching): a loaded test machine must not drop best-effort samples in this subscriber
    qos = QoSProfile(depth=200, history=qos_profile_sensor_data.history,
                     reliability=qos_profile_sensor_data.reliability,
                     durability=qos_profile_sensor_data.durability)
    records = []
    data_count = 0
    last = [None]

    def callback_for(topic):
        def cb(msg):
            nonlocal data_count
            now = time.monotonic()
            records.append({"topic": topic, "recv": now, "msg": to_plain(msg)})
            last[0] = now
            if topic != "/clock":
                data_count += 1
        return cb

    subs = []
    for topic, type_name in specs:
        cls = Clock if type_name == "Clock" else getattr(hmsg, type_name)
        subs.append(node.create_subscription(cls, topic, callback_for(topic), qos))
    print("ready", flush=True)
    start = time.monotonic()
    while data_count < expect:
        now = time.monotonic()
        if now - start > max_s or (last[0] is not None and now - last[0] > idle_s):
            break
        rclpy.spin_once(node, timeout_sec=0.02)
    # trailing /clock messages published just before the last data message
    stop = time.monotonic() + 0.2
    while time.monotonic() < stop:
        rclpy.spin_once(node, timeout_sec=0.02)
    for rec in records:
        print(json.dumps(rec))
    del subs
    node.destroy_node()
    rclpy.shutdown()


if __name__ == "__main__":
    main()
