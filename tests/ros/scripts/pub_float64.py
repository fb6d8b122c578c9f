"""Publish std_msgs/Float64 load-pin readings (no header) for a while, SensorDataQoS.

usage: pub_float64.py TOPIC1,TOPIC2 VALUE_N SECONDS RATE_HZ

Prints {"kind": "ready"} once every topic has a subscriber, then {"kind": "done", "sent": n}.
"""
import json
import sys
import time

from std_msgs.msg import Float64

from hoist_estimator.ros.qos import sensor_qos
from hoist_estimator.ros.session import own_node


def main():
    topics = sys.argv[1].split(",")
    value, seconds, rate = float(sys.argv[2]), float(sys.argv[3]), float(sys.argv[4])
    with own_node("hoist_test_float64") as n:
        pubs = [n.create_publisher(Float64, t, sensor_qos()) for t in topics]
        end = time.monotonic() + 60.0
        while any(p.get_subscription_count() == 0 for p in pubs) and time.monotonic() < end:
            time.sleep(0.05)
        print(json.dumps({"kind": "ready"}), flush=True)
        time.sleep(0.5)
        sent, k = 0, 0
        start = time.monotonic()
        while time.monotonic() < start + seconds:
            for i, p in enumerate(pubs):
                p.publish(Float64(data=value + 100.0 * i + k))
                sent += 1
            k += 1
            time.sleep(1.0 / rate)
        print(json.dumps({"kind": "done", "sent": sent}), flush=True)


if __name__ == "__main__":
    main()
