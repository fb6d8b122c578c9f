"""Publish bad inputs into a running node, timed by the bag time seen on /mru/motion.

At bag time (s after the first MRU stamp): 12 NaN pin force, 14 inf pin force, 16 negative pin
force, 18 absurd pin force, 20 unknown crane name, 22 a crane state stamped 5 s back,
24 a burst of 1000 pin messages within one second (NaN), 26 VesselMotion with NaN heave.
Prints one JSON line per injected fault.
"""
import json
import math
import sys
import time

from rclpy.executors import SingleThreadedExecutor

from hoist_estimator.msg import CraneState, LoadPin, VesselMotion
from hoist_estimator.ros.qos import sensor_qos
from hoist_estimator.ros.session import own_node


def main():
    crane, seconds = sys.argv[1], float(sys.argv[2])
    state = {"t0": None, "now": None}
    with own_node("hoist_fault_injector") as n:
        pin = n.create_publisher(LoadPin, f"/crane/{crane}/load_pin", sensor_qos())
        cst = n.create_publisher(CraneState, f"/crane/{crane}/state", sensor_qos())
        mru = n.create_publisher(VesselMotion, "/mru/motion", sensor_qos())

        def on_mru(m):
            t = m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec
            if math.isfinite(m.heave):
                state["t0"] = t if state["t0"] is None else state["t0"]
                state["now"] = t
        n.create_subscription(VesselMotion, "/mru/motion", on_mru, sensor_qos())
        ex = SingleThreadedExecutor(context=n.context)
        ex.add_node(n)

        def stamp(msg, t):
            ns = int(round(t * 1e9))
            msg.header.stamp.sec, msg.header.stamp.nanosec = ns // 10**9, ns % 10**9

        def pin_msg(force, name=crane, sid=2, dt=0.0):
            m = LoadPin()
            stamp(m, state["now"] + dt)
            m.crane, m.sensor_id, m.pin_force = name, sid, force
            return m
        plan = [(12, "nan_pin"), (14, "inf_pin"), (16, "negative_pin"), (18, "absurd_pin"),
                (20, "unknown_crane"), (22, "state_backwards"), (24, "burst"), (26, "nan_mru")]
        end = time.monotonic() + seconds
        while time.monotonic() < end and plan:
            ex.spin_once(timeout_sec=0.01)
            if state["t0"] is None or state["now"] - state["t0"] < plan[0][0]:
                continue
            _, what = plan.pop(0)
            if what == "nan_pin":
                pin.publish(pin_msg(float("nan")))
            elif what == "inf_pin":
                pin.publish(pin_msg(float("inf")))
            elif what == "negative_pin":
                pin.publish(pin_msg(-5.0e5))
            elif what == "absurd_pin":
                pin.publish(pin_msg(5.0e8))
            elif what == "unknown_crane":
                pin.publish(pin_msg(7.9e5, name="xx"))
            elif what == "state_backwards":
                m = CraneState()
                stamp(m, state["now"] - 5.0)
                m.crane, m.boom_angle, m.hoist_length = crane, 1.0472, 60.0
                m.winch_payout, m.winch_speed = [0.0] * 4, [0.0] * 4
                cst.publish(m)
            elif what == "burst":
                t_burst = time.monotonic()
                for k in range(1000):
                    pin.publish(pin_msg(float("nan"), dt=0.0))
                    if k % 50 == 0:
                        ex.spin_once(timeout_sec=0.0)
                what += f" ({time.monotonic() - t_burst:.2f} s)"
            elif what == "nan_mru":
                m = VesselMotion()
                stamp(m, state["now"] + 0.001)
                m.heave = float("nan")
                mru.publish(m)
            print(json.dumps({"fault": what, "t": state["now"]}), flush=True)


if __name__ == "__main__":
    main()
