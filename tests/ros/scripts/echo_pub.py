"""Publish one sample of msg_samples.py with rclpy until killed (a separate process).

usage: echo_pub.py TOPIC QOS SECONDS [--latched-once]

QOS is 'sensor', 'estimate' or 'alarm' (hoist_estimator.ros.qos). Repeated publishing at 20 Hz
puts a counter into header.stamp.sec (sample's sec + k, k = 0, 1, ...) so that every printed
message can be told apart; with --latched-once the sample is published once and the process
then only spins (a late transient-local subscriber must still get it).
"""
import sys
import time

import rclpy

import hoist_estimator.msg as hmsg
from hoist_estimator.ros import qos as qos_mod
from msg_samples import SAMPLES


def fill(msg, values):
    """Set the fields of an rclpy message from nested dicts (independent of ros.convert)."""
    for name, value in values.items():
        if isinstance(value, dict):
            fill(getattr(msg, name), value)
        else:
            setattr(msg, name, value)
    return msg


def main():
    topic, qos_name, seconds = sys.argv[1], sys.argv[2], float(sys.argv[3])
    once = "--latched-once" in sys.argv[4:]
    type_name, values = SAMPLES[topic]
    profile = {"sensor": qos_mod.sensor_qos, "estimate": qos_mod.estimate_qos,
               "alarm": qos_mod.alarm_qos}[qos_name]()
    rclpy.init()
    node = rclpy.create_node("hoist_echo_test_publisher")
    pub = node.create_publisher(getattr(hmsg, type_name), topic, profile)
    sec0 = values["header"]["stamp"]["sec"]
    print("publisher ready", flush=True)
    deadline = time.monotonic() + seconds
    k = 0
    if once:
        pub.publish(fill(getattr(hmsg, type_name)(), values))
    while time.monotonic() < deadline:
        if not once:
            msg = fill(getattr(hmsg, type_name)(), values)
            msg.header.stamp.sec = sec0 + k
            pub.publish(msg)
            k += 1
        rclpy.spin_once(node, timeout_sec=0.05)
    node.destroy_node()
    rclpy.shutdown()


if __name__ == "__main__":
    main()
