"""``make demo``: the live node fed by a bundled lift bag, estimates shown as they arrive.

1. starts ``hoist-estimator node`` in its own process (its own ROS domain, localhost only)
   and waits until it logs that it is ready (its model loaded; ``--ready-timeout``);
2. once the display has discovered the node, plays the bag's sensor topics onto DDS at their
   recorded timing (x ``--rate``);
3. prints one line per crane every ``--every`` seconds of bag time from the estimates the node
   publishes (true load from the bag's ``/truth`` for comparison; the node never sees it);
4. ends with a summary table (true weight, PLC-style reading error, estimator error) and a
   PNG plot of the lift.

The player's warnings and summary, the node's errors and every alarm are shown as they come.

    python -m hoist_estimator.ros.demo data/sample_lift --rate 4 --out demo_output
"""
from __future__ import annotations

import argparse
import os
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np

from hoist_estimator.msg import HookLoadAlarm, HookLoadEstimate
from hoist_estimator.ros.qos import alarm_qos, estimate_qos
from hoist_estimator.ros.session import NodeProcess, own_node

G = 9.81


def _parse(argv):
    p = argparse.ArgumentParser(prog="python -m hoist_estimator.ros.demo", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("bag", help="bag with the sensor topics (and /truth for the comparison)")
    p.add_argument("--rate", type=float, default=4.0, help="playback speed (default 4)")
    p.add_argument("--every", type=float, default=5.0,
                   help="print a line every this many seconds of bag time (default 5)")
    p.add_argument("--out", default="demo_output", help="folder for the plot (default demo_output)")
    p.add_argument("--ready-timeout", type=float, default=600.0, metavar="S",
                   help="wait up to S seconds for the node to load its model (default 600)")
    return p.parse_args(argv)


_MODES = {0: "idle", 1: "hoisting", 2: "lowering"}


def main(argv=None) -> int:
    args = _parse(argv)
    from hoist_estimator.io.recording_bag import read_recording

    bag = Path(args.bag)
    rec = read_recording(bag, include_truth=True)
    cranes = rec.cranes
    env = dict(os.environ)
    env.setdefault("ROS_DOMAIN_ID", str(40 + os.getpid() % 50))
    env.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    env["PYTHONUNBUFFERED"] = "1"
    os.environ.update({k: env[k] for k in ("ROS_DOMAIN_ID", "ROS_AUTOMATIC_DISCOVERY_RANGE")})
    exe = [sys.executable, "-m", "hoist_estimator.cli"]
    print(f"hoist_estimator demo: {bag} ({rec.pins[0].t_s[-1]:.0f} s, cranes "
          f"{', '.join(cranes)}), played at x{args.rate:g}", flush=True)

    def node_line(line: str) -> None:  # the node's errors as they come (alarms: see below)
        if "[ERROR]" in line or "[FATAL]" in line:
            print(f"node: {line}", file=sys.stderr, flush=True)

    # 1. the node, and wait for its readiness line (its model loaded: a cache load after
    #    `make setup`, a numba compilation of a minute or more without it on a busy machine)
    node = NodeProcess(exe + ["node"], env=env, on_line=node_line)
    print("waiting for the node to load its model ...", flush=True)
    try:
        ready_s = node.wait_ready(args.ready_timeout)
    except RuntimeError as err:
        print(f"demo: {err}", file=sys.stderr)
        node.stop()
        return 1
    print(f"node ready after {ready_s:.1f} s", flush=True)

    got: dict[str, list] = {c: [] for c in cranes}
    alarms: list = []
    lock = threading.Lock()
    stop = threading.Event()
    matched = threading.Event()

    def listen():
        with own_node("hoist_demo_display") as n:
            subs = []
            for c in cranes:
                subs.append(n.create_subscription(
                    HookLoadEstimate, f"/crane/{c}/hook_load", lambda m, c=c: _keep(got[c], m),
                    estimate_qos()))
                n.create_subscription(HookLoadAlarm, f"/crane/{c}/alarm",
                                      lambda m: _alarm(m), alarm_qos())
            from rclpy.executors import SingleThreadedExecutor
            ex = SingleThreadedExecutor(context=n.context)
            ex.add_node(n)
            while not stop.is_set():
                ex.spin_once(timeout_sec=0.05)
                if not matched.is_set() and all(s.get_publisher_count() > 0 for s in subs):
                    matched.set()

    def _keep(lst, m):
        t = m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec
        with lock:
            lst.append((t, m.hook_load, m.static_load, m.plc_load, m.correction_factor,
                        m.winch_mode, m.sheaves_stuck))

    def _alarm(m):
        with lock:
            alarms.append(m)

    listener = threading.Thread(target=listen, daemon=True)
    listener.start()
    # 2. the display has matched the node's estimate publishers (DDS discovery)
    if not matched.wait(60.0):
        print("demo: warning: the display has not discovered the node's estimate topics "
              "after 60 s; playing anyway", file=sys.stderr, flush=True)

    # 3. the player; it waits until the node's subscriptions have matched its publishers, and
    #    its warnings and summary are shown as they come
    player = subprocess.Popen(exe + ["play", str(bag), "--rate", str(args.rate),
                                     "--wait-subscribers", "60"], env=env,
                              stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
                              errors="replace")

    def forward_player():
        for line in player.stderr:
            print(line.rstrip("\n"), file=sys.stderr, flush=True)

    player_reader = threading.Thread(target=forward_player, daemon=True)
    player_reader.start()
    t0 = rec.t0_ns / 1e9
    next_print = args.every
    shown_alarms = 0
    print(f"{'time':>7s} {'crane':5s} {'true':>8s} {'estimate':>9s} {'PLC':>8s} {'C_f':>6s} "
          f" winch     sheaves   [t]", flush=True)
    try:
        while player.poll() is None:
            time.sleep(0.1)
            with lock:
                latest = {c: v[-1] for c, v in got.items() if v}
                new_alarms, shown_alarms = alarms[shown_alarms:], len(alarms)
            for m in new_alarms:
                t_alarm = m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec - t0
                state = f"raised (level {m.level})" if m.level else "cleared"
                print(f"{t_alarm:7.1f} {m.crane:5s} alarm {m.code} {state}: {m.message}",
                      flush=True)
            if not latest:
                continue
            t_bag = max(v[0] for v in latest.values()) - t0
            if t_bag >= next_print:
                for c, v in latest.items():
                    tr = rec.truth_of(c)
                    true = np.interp(v[0] - t0, tr.t_s, tr.hook_load_N)
                    print(f"{v[0] - t0:7.1f} {c:5s} {true / G / 1e3:8.1f} {v[1] / G / 1e3:9.1f} "
                          f"{v[3] / G / 1e3:8.1f} {v[4]:6.3f}  {_MODES.get(v[5], '?'):9s} "
                          f"{'stuck' if v[6] else 'slipping'}", flush=True)
                next_print += args.every
        time.sleep(1.0)
    finally:
        # The estimator node goes first, and the display's node only once the node's endpoint
        # removals have been taken in: Fast DDS (Kilted wheels) deadlocked once when the
        # display's participant was destroyed while it processed the exiting node's reader
        # removal (set_listener waiting on the discovery callback, holding the GIL, so no
        # timeout here could fire).
        node.stop(10.0)
        if player.poll() is None:
            player.kill()
            player.wait()
        player_reader.join(5)
        time.sleep(0.5)
        stop.set()
    listener.join(5)
    if player.returncode not in (0, None):
        print(f"demo: the player exited with code {player.returncode}", file=sys.stderr)
    if not any(got.values()):
        print("demo: no estimates received from the node; its last output:", file=sys.stderr)
        print(node.tail(40), file=sys.stderr)
        return 1
    return _summary(rec, got, alarms, Path(args.out))


def _summary(rec, got, alarms, out: Path) -> int:
    t0 = rec.t0_ns / 1e9
    print("\nsummary (errors against the simulator's truth, after the first 10 s)")
    print(f"  {'crane':5s} {'true weight':>12s} {'PLC error RMS':>14s} {'PLC worst':>10s} "
          f"{'estimate RMS':>13s} {'estimate worst':>15s} {'estimates':>10s}")
    arrays = {}
    for c, rows in got.items():
        a = np.array(rows)
        if not a.size:
            continue
        t = a[:, 0] - t0
        tr = rec.truth_of(c)
        true = np.interp(t, tr.t_s, tr.hook_load_N)
        keep = t > 10.0
        e_est = _finite((a[keep, 1] - true[keep]) / true[keep] * 100)
        # no PLC-style reading while a pin is missing (NaN): left out, as the display does
        e_plc = _finite((a[keep, 3] - true[keep]) / true[keep] * 100)
        arrays[c] = (t, a, true, tr)
        print(f"  {c:5s} {np.median(tr.static_load_N) / G / 1e3:10.1f} t "
              f"{_rms(e_plc):12.2f} % {_worst(e_plc):8.2f} % "
              f"{_rms(e_est):11.2f} % {_worst(e_est):13.2f} % "
              f"{len(rows):10d}")
    raised = [m for m in alarms if m.level > 0]
    print(f"  alarms raised: {len(raised)}" + "".join(
        f"\n    {m.crane} {m.code}: {m.message}" for m in raised[:10]))
    out.mkdir(parents=True, exist_ok=True)
    png = out / "lift.png"
    _plot(arrays, png)
    print(f"  plot: {png}")
    return 0


def _finite(x):
    return x[np.isfinite(x)]


def _rms(x) -> float:
    return float(np.sqrt(np.mean(x ** 2))) if x.size else float("nan")


def _worst(x) -> float:
    return float(np.max(np.abs(x))) if x.size else float("nan")


def _plot(arrays, png: Path) -> None:
    from hoist_estimator.io.figures import pyplot, save_figure

    plt = pyplot()

    fig, axes = plt.subplots(len(arrays), 1, figsize=(12, 3.8 * len(arrays)), squeeze=False)
    for ax, (c, (t, a, true, tr)) in zip(axes[:, 0], arrays.items()):
        ax.plot(tr.t_s, tr.hook_load_N / G / 1e3, "k", lw=1.2, label="true hook load")
        ax.plot(t, a[:, 3] / G / 1e3, color="tab:red", lw=0.8, label="PLC reading (constant C_f)")
        ax.plot(t, a[:, 1] / G / 1e3, color="tab:blue", lw=0.9, label="estimate (live node)")
        ax.plot(t, a[:, 2] / G / 1e3, color="tab:green", ls="--", lw=1.2,
                label="estimated static load")
        ax.set_title(f"crane {c}")
        ax.set_ylabel("hook load [t]")
        ax.grid(alpha=0.3)
        ax.legend(loc="lower right", fontsize=8)
    axes[-1, 0].set_xlabel("time [s]")
    fig.tight_layout()
    save_figure(fig, png, dpi=100)


if __name__ == "__main__":
    sys.exit(main())
