"""Publish a crane's load-pin streams, faults included, in step with a bag played live.

usage: inject_pin_faults.py PLAN_JSON SECONDS [--lead=S] [--rate=R]

The plan (written by the test) holds the pins' samples of one crane, good and faulty, each
as ``[at_s, stamp_s, sensor_id, pin_force_N, fault]``: published on
``/crane/<crane>/load_pin`` (LoadPin, SensorDataQoS as the pins' drivers publish) once the
bag time seen on ``/mru/motion`` (s after the plan's ``t0_ns``) is within ``--lead`` (0.1 s,
one MRU period) of ``at_s``, with the header stamp ``t0_ns + stamp_s``. ``fault`` is empty
for a good sample. The bag player plays the other sensor topics; this process is the crane's
pin driver. The lead keeps the pins from arriving behind the MRU samples of their stamp when
this process is briefly descheduled (the node applies its inputs in stamp order, and drops a
sample that comes more than its reorder latency late); it is well within the node's bound
for stamps ahead (``max_stamp_lead_s``, 1 s).

Prints ``{"kind": "ready"}`` once the node's subscription has matched the publisher, then
one JSON line per fault when its last sample is out (samples, first and last stamp, the
largest delay of a publish behind its ``at_s`` in bag time), and a summary line at the end.
With ``--rate`` (the player's) the delays are measured against the player's schedule
(the first MRU sample's arrival, then the monotonic clock times the rate), so a stall of this
process counts in full; the summary lists the samples more than 0.1 s of bag time behind.
"""
import json
import sys
import time

from rclpy.executors import SingleThreadedExecutor

from hoist_estimator.msg import LoadPin, VesselMotion
from hoist_estimator.ros.qos import sensor_qos
from hoist_estimator.ros.session import own_node


def main():
    plan_path, seconds = sys.argv[1], float(sys.argv[2])
    lead = next((float(a.split("=", 1)[1]) for a in sys.argv[3:] if a.startswith("--lead=")),
                0.1)
    rate = next((float(a.split("=", 1)[1]) for a in sys.argv[3:] if a.startswith("--rate=")),
                None)
    with open(plan_path) as f:
        plan = json.load(f)
    crane, t0_ns = plan["crane"], int(plan["t0_ns"])
    samples = sorted(plan["samples"], key=lambda s: (s[0], s[1], s[2]))
    last_of = {}
    for k, s in enumerate(samples):
        if s[4]:
            last_of[s[4]] = k
    state = {"now": None, "first": None}
    faults = {}
    with own_node("hoist_pin_fault_injector") as n:
        pub = n.create_publisher(LoadPin, f"/crane/{crane}/load_pin", sensor_qos())

        def on_mru(m):
            ns = m.header.stamp.sec * 1_000_000_000 + m.header.stamp.nanosec
            t = (ns - t0_ns) / 1e9
            state["now"] = t if state["now"] is None else max(state["now"], t)
            if state["first"] is None:
                state["first"] = (t, time.monotonic())
        n.create_subscription(VesselMotion, "/mru/motion", on_mru, sensor_qos())
        ex = SingleThreadedExecutor(context=n.context)
        ex.add_node(n)
        end = time.monotonic() + seconds
        while time.monotonic() < end and pub.get_subscription_count() < 1:
            ex.spin_once(timeout_sec=0.05)
        print(json.dumps({"kind": "ready", "subscribers": pub.get_subscription_count()}),
              flush=True)
        k, max_delay, behind = 0, 0.0, []
        while time.monotonic() < end and k < len(samples):
            ex.spin_once(timeout_sec=0.005)
            now = state["now"]
            while now is not None and k < len(samples) and samples[k][0] <= now + lead + 1e-6:
                at, stamp, sid, force, fault = samples[k]
                m = LoadPin()
                ns = t0_ns + int(round(stamp * 1e9))
                m.header.stamp.sec, m.header.stamp.nanosec = ns // 10**9, ns % 10**9
                m.header.frame_id = f"{crane}_pin_{sid}"
                m.crane, m.sensor_id, m.pin_force = crane, int(sid), float(force)
                pub.publish(m)
                sched = (now if rate is None else
                         state["first"][0] + (time.monotonic() - state["first"][1]) * rate)
                delay = max(sched + lead - at, 0.0)
                max_delay = max(max_delay, delay)
                if delay > 0.1 + 1e-6:
                    behind.append([round(stamp, 3), round(delay, 3)])
                if fault:
                    d = faults.setdefault(fault, {"kind": "fault", "fault": fault, "samples": 0,
                                                  "first_stamp": stamp, "max_delay_s": 0.0})
                    d["samples"] += 1
                    d["last_stamp"] = stamp
                    d["max_delay_s"] = max(d["max_delay_s"], delay)
                    if last_of[fault] == k:
                        d["wall"] = time.time()
                        print(json.dumps(d), flush=True)
                k += 1
        print(json.dumps({"kind": "done", "published": k, "planned": len(samples),
                          "max_delay_s": max_delay, "behind": behind[:200]}), flush=True)
        linger = time.monotonic() + 2.0     # keep the participant until the node has them
        while time.monotonic() < min(linger, end):
            ex.spin_once(timeout_sec=0.05)


if __name__ == "__main__":
    main()
