"""Print crane/<c>/hook_load and crane/<c>/alarm as JSON lines, each with its receipt time.

usage: watch.py CRANE SECONDS

``t`` is time.monotonic() at receipt (comparable across processes on this machine), ``hook``
the hook load [N]; alarms carry code, level and message. The first line is {"kind": "ready"}.
"""
import json
import sys
import time

from rclpy.executors import SingleThreadedExecutor

from hoist_estimator.msg import HookLoadAlarm, HookLoadEstimate
from hoist_estimator.ros.qos import alarm_qos, estimate_qos
from hoist_estimator.ros.session import own_node


def main():
    crane, seconds = sys.argv[1], float(sys.argv[2])
    with own_node("hoist_view_test_watch") as n:
        def on_est(m):
            print(json.dumps({"kind": "est", "t": time.monotonic(), "hook": m.hook_load}),
                  flush=True)

        def on_alarm(m):
            print(json.dumps({"kind": "alarm", "t": time.monotonic(), "code": m.code,
                              "level": int(m.level), "message": m.message}), flush=True)

        n.create_subscription(HookLoadEstimate, f"crane/{crane}/hook_load", on_est,
                              estimate_qos())
        n.create_subscription(HookLoadAlarm, f"crane/{crane}/alarm", on_alarm, alarm_qos())
        ex = SingleThreadedExecutor(context=n.context)
        ex.add_node(n)
        print(json.dumps({"kind": "ready"}), flush=True)
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            ex.spin_once(timeout_sec=0.05)


if __name__ == "__main__":
    main()
