"""Publish every sample of msg_samples.py with rclpy until killed (a separate process)."""
import math
import sys
import time

import rclpy
from rclpy.qos import QoSProfile, ReliabilityPolicy, DurabilityPolicy

import hoist_estimator.msg as hmsg
from msg_samples import SAMPLES


def fill(msg, values):
    for name, value in values.items():
        if isinstance(value, dict):
            fill(getattr(msg, name), value)
        else:
            setattr(msg, name, value)
    return msg


def main():
    rclpy.init()
    node = rclpy.create_node("hoist_test_publisher")
    qos = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL)
    pubs = []
    for topic, (type_name, values) in SAMPLES.items():
        cls = getattr(hmsg, type_name)
        pubs.append((node.create_publisher(cls, topic, qos), fill(cls(), values)))
    print("publisher ready", flush=True)
    deadline = time.monotonic() + float(sys.argv[1] if len(sys.argv) > 1 else 30)
    while time.monotonic() < deadline:
        for pub, msg in pubs:
            pub.publish(msg)
        rclpy.spin_once(node, timeout_sec=0.1)
    node.destroy_node()
    rclpy.shutdown()


if __name__ == "__main__":
    main()
