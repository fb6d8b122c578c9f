"""Publish the estimator's outputs with rclpy, as the node does, under the test's control.

usage: feed.py CRANE[,CRANE...] RATE_HZ

Publishes HookLoadEstimate on /crane/<c>/hook_load (estimate QoS) for every crane at RATE_HZ,
/diagnostics at 1 Hz, and HookLoadAlarm on /crane/<c>/alarm (alarm QoS: reliable, transient
local) when told. Until told a value, crane k's hook load swings around (3000 + 500 k) t with
a 12 s period. Commands, one JSON object per line on stdin; each is answered on stdout with a
JSON line carrying ``t``, the time.monotonic() right after the first publication it caused:

  {"cmd": "load", "crane": "ps", "hook_load_N": 3.0e7}  constant hook load from now on
  {"cmd": "alarm", "crane": "ps", "level": 2, "code": "OVERLOAD", "message": "..."}
  {"cmd": "stop"}   stop publishing estimates (answer: the time of the last one)
  {"cmd": "resume"}
  {"cmd": "quit"}
"""
import json
import math
import queue
import sys
import threading
import time

import rclpy
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue

from hoist_estimator.msg import HookLoadAlarm, HookLoadEstimate
from hoist_estimator.ros.qos import alarm_qos, diagnostics_qos, estimate_qos

G = 9.81


def say(**fields):
    print(json.dumps(fields), flush=True)


def main():
    cranes = sys.argv[1].split(",")
    period = 1.0 / float(sys.argv[2])
    rclpy.init()
    node = rclpy.create_node("hoist_view_test_feed")
    est_pub = {c: node.create_publisher(HookLoadEstimate, f"/crane/{c}/hook_load",
                                        estimate_qos()) for c in cranes}
    alarm_pub = {c: node.create_publisher(HookLoadAlarm, f"/crane/{c}/alarm", alarm_qos())
                 for c in cranes}
    diag_pub = node.create_publisher(DiagnosticArray, "/diagnostics", diagnostics_qos())
    commands: queue.Queue = queue.Queue()
    threading.Thread(target=lambda: [commands.put(json.loads(x)) for x in sys.stdin if x.strip()],
                     daemon=True).start()
    fixed: dict[str, float] = {}
    pending: list[dict] = []  # answers due after the next publication of an estimate
    publishing = True
    t0 = time.monotonic()
    next_est = next_diag = t0
    last_est = None
    say(event="ready", t=time.monotonic())
    while True:
        now = time.monotonic()
        try:
            cmd = commands.get(timeout=max(0.0, min(next_est, next_diag) - now))
        except queue.Empty:
            cmd = None
        if cmd is not None:
            kind = cmd["cmd"]
            if kind == "quit":
                break
            if kind == "load":
                fixed[cmd["crane"]] = float(cmd["hook_load_N"])
                pending.append({"event": "load", "crane": cmd["crane"]})
                next_est = time.monotonic()
            elif kind == "alarm":
                m = HookLoadAlarm()
                m.header.stamp = node.get_clock().now().to_msg()
                m.header.frame_id = m.crane = cmd["crane"]
                m.level, m.code, m.message = int(cmd["level"]), cmd["code"], cmd["message"]
                m.value, m.limit = float(cmd.get("value", 0.0)), float(cmd.get("limit", 0.0))
                alarm_pub[cmd["crane"]].publish(m)
                say(event="alarm", t=time.monotonic(), level=m.level, code=m.code)
            elif kind == "stop":
                publishing = False
                say(event="stopped", t=last_est)
            elif kind == "resume":
                publishing = True
                pending.append({"event": "resumed"})
                next_est = time.monotonic()
            continue
        now = time.monotonic()
        if now >= next_est:
            next_est += period
            if next_est < now:
                next_est = now + period
            if publishing:
                stamp = node.get_clock().now().to_msg()
                for k, c in enumerate(cranes):
                    base = (3000.0 + 500.0 * k) * 1000.0 * G
                    hook = fixed.get(c, base * (1.0 + 0.03 * math.sin(2 * math.pi * (now - t0)
                                                                      / 12.0 + k)))
                    m = HookLoadEstimate()
                    m.header.stamp = stamp
                    m.header.frame_id = m.crane = c
                    m.hook_load = hook
                    m.hook_load_sigma = 0.004 * hook
                    m.static_load = base
                    m.dynamic_amplification = max(hook / base, 1.0)
                    m.plc_load = hook * 0.952
                    m.corrected_load = hook
                    m.pin_wire_force_corrected = [hook / 40.0, hook / 40.0]
                    m.correction_factor = 1.0 / 0.952
                    m.winch_mode = 1 if k == 0 else 0
                    m.sheaves_stuck = k == 1
                    m.model_residual = 0.0
                    est_pub[c].publish(m)
                last_est = time.monotonic()
                for p in pending:
                    say(t=last_est, **p)
                pending.clear()
        if now >= next_diag:
            next_diag += 1.0
            arr = DiagnosticArray()
            arr.header.stamp = node.get_clock().now().to_msg()
            for name, level, text in [("hoist_estimator/input/mru", 0, "10.0 Hz (configured 10)"),
                                      ("hoist_estimator/input/ps/load_pin/1", 0, "10.0 Hz"),
                                      ("hoist_estimator/input/ps/load_pin/2", 1, "7.1 Hz: below "
                                       "0.8 x the configured 10 Hz")]:
                st = DiagnosticStatus(level=bytes([level]), name=name, message=text,
                                      hardware_id="hoist_estimator")
                st.values = [KeyValue(key="rate_hz", value="10.0")]
                arr.status.append(st)
            diag_pub.publish(arr)
    node.destroy_node()
    rclpy.shutdown()


if __name__ == "__main__":
    main()
