"""Publish one LoadPin stamped an hour ahead into a running node, among the bag's good ones.

usage: inject_future_stamp.py CRANE AT_S SECONDS

Follows the bag time on /mru/motion; AT_S seconds after the first MRU stamp it publishes one
LoadPin on /crane/<CRANE>/load_pin for sensor 2, with the last force that pin published and
the stamp of the newest MRU sample + 3600 s. Prints one JSON line: the bad stamp, the bag time
it was sent at, and the wall time (time.time()).
"""
import json
import sys
import time

from rclpy.executors import SingleThreadedExecutor

from hoist_estimator.msg import LoadPin, VesselMotion
from hoist_estimator.ros.qos import sensor_qos
from hoist_estimator.ros.session import own_node


def _t(stamp):
    return stamp.sec + 1e-9 * stamp.nanosec


def main():
    crane, at_s, seconds = sys.argv[1], float(sys.argv[2]), float(sys.argv[3])
    state = {"t0": None, "now": None, "force": None}
    with own_node("hoist_future_stamp") as n:
        pub = n.create_publisher(LoadPin, f"/crane/{crane}/load_pin", sensor_qos())

        def on_mru(m):
            t = _t(m.header.stamp)
            state["t0"] = t if state["t0"] is None else state["t0"]
            state["now"] = t

        def on_pin(m):
            if m.sensor_id == 2:
                state["force"] = m.pin_force
        n.create_subscription(VesselMotion, "/mru/motion", on_mru, sensor_qos())
        n.create_subscription(LoadPin, f"/crane/{crane}/load_pin", on_pin, sensor_qos())
        ex = SingleThreadedExecutor(context=n.context)
        ex.add_node(n)
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            ex.spin_once(timeout_sec=0.01)
            if state["t0"] is None or state["force"] is None or state["now"] - state["t0"] < at_s:
                continue
            m = LoadPin()
            ns = int(round((state["now"] + 3600.0) * 1e9))
            m.header.stamp.sec, m.header.stamp.nanosec = ns // 10**9, ns % 10**9
            m.header.frame_id = f"{crane}_pin_2"
            m.crane, m.sensor_id, m.pin_force = crane, 2, state["force"]
            pub.publish(m)
            print(json.dumps({"bad_stamp": ns / 1e9, "sent_at": state["now"],
                              "wall": time.time()}), flush=True)
            break
        while time.monotonic() < end:  # keep the participant until the node has it
            ex.spin_once(timeout_sec=0.05)


if __name__ == "__main__":
    main()
