"""Record crane/<c>/hook_load and crane/<c>/alarm as JSON lines until killed or timeout.

usage: record_topics.py CRANE SECONDS [--ns=NAMESPACE] [--diagnostics=TOPIC]

The topic names are relative: in the root namespace /crane/<c>/..., with --ns=/vessel1
/vessel1/crane/<c>/...; --diagnostics=/diagnostics also records that topic (kind "diag").
"""
import json
import sys
import time

from diagnostic_msgs.msg import DiagnosticArray
from rclpy.executors import SingleThreadedExecutor

from hoist_estimator.msg import HookLoadAlarm, HookLoadEstimate
from hoist_estimator.ros.qos import alarm_qos, diagnostics_qos, estimate_qos
from hoist_estimator.ros.session import own_node


def main():
    crane, seconds = sys.argv[1], float(sys.argv[2])
    opts = sys.argv[3:]
    ns = next((o.split("=", 1)[1] for o in opts if o.startswith("--ns=")), "")
    diag = next((o.split("=", 1)[1] for o in opts if o.startswith("--diagnostics=")), None)
    with own_node("hoist_test_recorder", namespace=ns) as n:
        def on_est(m):
            print(json.dumps({"kind": "est", "t": m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec,
                              "hook": m.hook_load, "static": m.static_load, "plc": m.plc_load,
                              "sigma": m.hook_load_sigma, "status": int(m.status),
                              "daf": m.dynamic_amplification, "wall": time.time(),
                              "model_only": False}), flush=True)

        def on_alarm(m):
            print(json.dumps({"kind": "alarm", "t": m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec,
                              "code": m.code, "level": m.level, "message": m.message,
                              "wall": time.time()}), flush=True)
        def on_diag(m):
            for st in m.status:
                print(json.dumps({"kind": "diag", "name": st.name, "level": int(st.level[0]),
                                  "message": st.message,
                                  "values": {kv.key: kv.value for kv in st.values}}), flush=True)
        n.create_subscription(HookLoadEstimate, f"crane/{crane}/hook_load", on_est, estimate_qos())
        n.create_subscription(HookLoadAlarm, f"crane/{crane}/alarm", on_alarm, alarm_qos())
        if diag:
            n.create_subscription(DiagnosticArray, diag, on_diag, diagnostics_qos())
        ex = SingleThreadedExecutor(context=n.context)
        ex.add_node(n)
        print(json.dumps({"kind": "ready"}), flush=True)
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            ex.spin_once(timeout_sec=0.05)


if __name__ == "__main__":
    main()
