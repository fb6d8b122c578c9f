"""Record crane/<c>/hook_load and crane/<c>/alarm as JSON lines until killed or timeout.

usage: record_topics.py CRANE SECONDS [--ns=NAMESPACE] [--diagnostics=TOPIC]

Lines go out through a writer thread, so a parent that reads the output only at the end (a
pipe's buffer holds 64 KiB) never stalls the subscriptions: they keep taking messages while
the writer waits.

The topic names are relative: in the root namespace /crane/<c>/..., with --ns=/vessel1
/vessel1/crane/<c>/...; --diagnostics=/diagnostics also records that topic (kind "diag").
"""
import json
import queue
import sys
import threading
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
    lines: queue.Queue = queue.Queue()

    def writer():
        while (line := lines.get()) is not None:
            sys.stdout.write(line + "\n")
            sys.stdout.flush()

    out_thread = threading.Thread(target=writer, daemon=True)
    out_thread.start()
    try:
        _record(crane, seconds, ns, diag, lines.put)
    except KeyboardInterrupt:
        pass
    finally:
        lines.put(None)
        out_thread.join(60.0)


def _record(crane, seconds, ns, diag, out):
    with own_node("hoist_test_recorder", namespace=ns) as n:
        def on_est(m):
            out(json.dumps({"kind": "est", "t": m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec,
                              "hook": m.hook_load, "static": m.static_load, "plc": m.plc_load,
                              "sigma": m.hook_load_sigma, "status": int(m.status),
                              "daf": m.dynamic_amplification, "wall": time.time(),
                              "model_only": False}))

        def on_alarm(m):
            out(json.dumps({"kind": "alarm", "t": m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec,
                              "code": m.code, "level": m.level, "message": m.message,
                              "wall": time.time()}))
        def on_diag(m):
            for st in m.status:
                out(json.dumps({"kind": "diag", "name": st.name, "level": int(st.level[0]),
                                  "message": st.message,
                                  "values": {kv.key: kv.value for kv in st.values}}))
        n.create_subscription(HookLoadEstimate, f"crane/{crane}/hook_load", on_est, estimate_qos())
        n.create_subscription(HookLoadAlarm, f"crane/{crane}/alarm", on_alarm, alarm_qos())
        if diag:
            n.create_subscription(DiagnosticArray, diag, on_diag, diagnostics_qos())
        ex = SingleThreadedExecutor(context=n.context)
        ex.add_node(n)
        out(json.dumps({"kind": "ready"}))
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            ex.spin_once(timeout_sec=0.05)


if __name__ == "__main__":
    main()
