"""Record /crane/<c>/hook_load and /crane/<c>/alarm as JSON lines until killed or timeout."""
import json
import sys
import time

from rclpy.executors import SingleThreadedExecutor

from hoist_estimator.msg import HookLoadAlarm, HookLoadEstimate
from hoist_estimator.ros.qos import alarm_qos, estimate_qos
from hoist_estimator.ros.session import own_node


def main():
    crane, seconds = sys.argv[1], float(sys.argv[2])
    with own_node("hoist_test_recorder") as n:
        def on_est(m):
            print(json.dumps({"kind": "est", "t": m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec,
                              "hook": m.hook_load, "static": m.static_load, "plc": m.plc_load,
                              "model_only": False}), flush=True)

        def on_alarm(m):
            print(json.dumps({"kind": "alarm", "t": m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec,
                              "code": m.code, "level": m.level, "message": m.message}), flush=True)
        n.create_subscription(HookLoadEstimate, f"/crane/{crane}/hook_load", on_est, estimate_qos())
        n.create_subscription(HookLoadAlarm, f"/crane/{crane}/alarm", on_alarm, alarm_qos())
        ex = SingleThreadedExecutor(context=n.context)
        ex.add_node(n)
        print(json.dumps({"kind": "ready"}), flush=True)
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            ex.spin_once(timeout_sec=0.05)


if __name__ == "__main__":
    main()
