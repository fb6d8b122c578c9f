"""Subscribe to every sample topic with rclpy, print each first message as one JSON line
(field for field, NaN as the string "nan"), exit when all arrived (a separate process)."""
import json
import math
import sys
import time

import rclpy
from rclpy.qos import QoSProfile, ReliabilityPolicy, DurabilityPolicy

import hoist_estimator.msg as hmsg
from msg_samples import SAMPLES


def to_plain(msg):
    if hasattr(msg, "get_fields_and_field_types"):
        return {name: to_plain(getattr(msg, name)) for name in msg.get_fields_and_field_types()}
    if isinstance(msg, float) and math.isnan(msg):
        return "nan"
    if hasattr(msg, "tolist"):
        return msg.tolist()
    if isinstance(msg, (list, tuple)):
        return [to_plain(v) for v in msg]
    return msg


def main():
    rclpy.init()
    node = rclpy.create_node("hoist_test_subscriber")
    qos = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL)
    got = {}

    def callback_for(topic):
        def cb(msg):
            if topic not in got:
                got[topic] = to_plain(msg)
                print(json.dumps({"topic": topic, "type": type(msg).__name__, "msg": got[topic]}),
                      flush=True)
        return cb

    subs = [node.create_subscription(getattr(hmsg, t), topic, callback_for(topic), qos)
            for topic, (t, _) in SAMPLES.items()]
    deadline = time.monotonic() + float(sys.argv[1] if len(sys.argv) > 1 else 30)
    while len(got) < len(SAMPLES) and time.monotonic() < deadline:
        rclpy.spin_once(node, timeout_sec=0.1)
    del subs
    node.destroy_node()
    rclpy.shutdown()
    sys.exit(0 if len(got) == len(SAMPLES) else 3)


if __name__ == "__main__":
    main()
