"""Load-pin faults against the live node: what it raises, the status of its estimates, and how
long after the last bad sample the estimate is back within 0.5 % of the truth.

Four processes, real DDS (own ROS domain, localhost discovery): the node
(``hoist-estimator node --ros-args -p cranes:=[ps]``, the default coupled plant), the bag
player (``hoist-estimator play``, the bag's MRU and crane-state topics at 2x), the crane's pin
driver with the faults (``scripts/inject_pin_faults.py``: the bag's two pin streams, faulty
where the plan says, on ``/crane/ps/load_pin`` with SensorDataQoS, in step with the bag time
it sees on ``/mru/motion``) and a recorder (``scripts/record_topics.py``).

One bag of 215 s, one crane in calm water (``simulate_crane_ops``, 3000 t), with the faults
spaced 15 to 26 s apart (:data:`FAULTS`); the last one comes during a hoist. For each fault the
test measures the alarms raised and cleared around it, the statuses of the estimates, the
largest error against the bag's truth (and that of the offline replay of the fault-free bag),
and the recovery: the time from the last bad sample to the first estimate after which the
hook load stays within 0.5 % of the true hook load up to :data:`HORIZON_S` after the last bad
sample. It asserts a
recovery within 5 s, INPUT_INVALID (or SENSOR_STALE for the dropout) raised, estimates
coming throughout, no OVERLOAD and the node alive at the end. ``pytest -s`` prints the rows of
``docs/fault_table.md``.
"""
from __future__ import annotations

import dataclasses
import json
import re
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Callable

import numpy as np
import pytest

from hoist_estimator.estimation.replay import replay
from hoist_estimator.io.config import load_config
from hoist_estimator.io.recording_bag import read_recording, write_recording
from hoist_estimator.ros.session import NodeProcess
from hoist_estimator.simulation.crane_ops import CraneOpsScenario, simulate_crane_ops
from hoist_estimator.simulation.recording import PinStream
from hoist_estimator.simulation.schedule import WinchOperation

from .conftest import spawn

CFG = load_config()
CLI = [sys.executable, "-m", "hoist_estimator.cli"]
CRANE = "ps"
RATE = 2.0
DURATION_S = 215.0
HOIST_AT_S = 200.0      # a hoist of 0.5 m at 0.1 m/s: the winches move 200-206 s
HORIZON_S = 10.0        # the estimate must stay within the tolerance this long
TOLERANCE = 0.005
RECOVER_WITHIN_S = 5.0
STATUS = {0: "ok", 1: "learning", 2: "re-initialising", 3: "model-only"}


@dataclasses.dataclass(frozen=True)
class Fault:
    """One fault of pins ``sensors`` in [t0_s, t1_s] of bag time.

    ``value(t, x)`` gives the faulty readings for the true ones ``x`` at ``t``; None is a
    dropout (no samples in [t0_s, t1_s)); ``kind == "future"`` is one extra sample at t0_s
    stamped ``+3600 s``.
    """

    name: str
    what: str
    sensors: tuple[int, ...]
    t0_s: float
    t1_s: float
    value: Callable | None = None
    kind: str = "value"


def _const(v):
    return lambda t, x: np.full_like(x, v)


FAULTS = [
    Fault("burst_1.4s_one_pin", "4.0 MN for 1.4 s on pin 1", (1,), 15.0, 16.4, _const(4.0e6)),
    Fault("burst_1.4s_both_pins", "4.0 MN for 1.4 s on both pins", (1, 2), 30.0, 31.4,
          _const(4.0e6)),
    Fault("burst_10s_one_pin", "4.0 MN for 10 s on pin 2", (2,), 45.0, 55.0, _const(4.0e6)),
    Fault("burst_10s_both_pins", "4.0 MN for 10 s on both pins", (1, 2), 70.0, 80.0,
          _const(4.0e6)),
    Fault("spikes_one_pin", "every 5th reading of pin 1 x3 for 5 s", (1,), 95.0, 100.0,
          lambda t, x: np.where(np.arange(x.size) % 5 == 0, 3.0 * x, x)),
    Fault("stuck_one_pin", "pin 1 stuck at its reading for 10 s", (1,), 115.0, 125.0,
          lambda t, x: np.full_like(x, x[0])),
    Fault("ramp_one_pin", "pin 1 ramps to +30 % in 5 s", (1,), 140.0, 145.0,
          lambda t, x: x * (1.0 + 0.3 * (t - 140.0) / 5.0)),
    Fault("future_stamp", "one pin 2 reading stamped +3600 s", (2,), 160.0, 160.0,
          kind="future"),
    Fault("dropout_10s", "pin 2 silent for 10 s", (2,), 175.0, 185.0, None, kind="dropout"),
    Fault("burst_while_hoisting", "4.0 MN for 1.4 s on pin 1, winches hoisting", (1,),
          HOIST_AT_S + 1.0, HOIST_AT_S + 2.4, _const(4.0e6)),
]
_EPS = 1e-6


def _make_bag(tmp_path):
    sc = CraneOpsScenario(DURATION_S, {CRANE: [WinchOperation(HOIST_AT_S, -0.5, 0.1)]},
                          {CRANE: 3000e3}, seed=13)
    path = tmp_path / "lift"
    write_recording(simulate_crane_ops(CFG, sc), path)
    return path


def _faulty_pins(rec):
    """The plan's samples ``[at, stamp, sensor, force, fault]`` and the faulted pin streams
    (for the offline replay: without the run-ahead stamp), and each fault's last bad stamp."""
    plan, streams, last_bad = [], [], {}
    for p in rec.pins:
        if p.crane != CRANE:
            continue
        y = p.pin_force_N.copy()
        keep = np.ones(y.size, bool)
        label = np.full(y.size, "", dtype=object)
        for f in FAULTS:
            if p.sensor_id not in f.sensors or f.kind == "future":
                continue
            if f.kind == "dropout":
                m = (p.t_s >= f.t0_s - _EPS) & (p.t_s < f.t1_s - _EPS)
                keep &= ~m
                last_bad[f.name] = f.t1_s           # the pin speaks again
                continue
            m = (p.t_s >= f.t0_s - _EPS) & (p.t_s <= f.t1_s + _EPS)
            y[m] = f.value(p.t_s[m], y[m])
            label[m] = f.name
            last_bad[f.name] = max(last_bad.get(f.name, -np.inf), float(p.t_s[m][-1]))
        for t, v, lab in zip(p.t_s[keep], y[keep], label[keep]):
            plan.append([float(t), float(t), p.sensor_id, float(v), lab])
        streams.append(PinStream(p.crane, p.sensor_id, p.t_s[keep], y[keep]))
    for f in FAULTS:
        if f.kind == "future":
            pin = rec.pin(CRANE, f.sensors[0])
            k = int(np.searchsorted(pin.t_s, f.t0_s - _EPS))
            plan.append([float(pin.t_s[k]), float(pin.t_s[k]) + 3600.0, f.sensors[0],
                         float(pin.pin_force_N[k]), f.name])
            last_bad[f.name] = float(pin.t_s[k])
    plan.sort(key=lambda s: (s[0], s[1], s[2]))
    others = [p for p in rec.pins if p.crane != CRANE]
    return plan, dataclasses.replace(rec, pins=others + streams), last_bad


class _Reader:
    """A child's stdout and stderr read by threads from its start (kept as text)."""

    def __init__(self, proc):
        self.proc = proc
        self.out: list[str] = []
        self.err: list[str] = []
        self._got = threading.Event()
        self._threads = [threading.Thread(target=self._read, args=(proc.stdout, self.out),
                                          daemon=True),
                         threading.Thread(target=self._read, args=(proc.stderr, self.err),
                                          daemon=True)]
        for th in self._threads:
            th.start()

    def _read(self, stream, into):
        for line in stream:
            into.append(line)
            self._got.set()
        self._got.set()

    def first(self, timeout: float) -> str:
        """The first stdout line (waits for it)."""
        end = time.monotonic() + timeout
        while not self.out and time.monotonic() < end and self.proc.poll() is None:
            self._got.wait(0.1)
        assert self.out, "".join(self.err)[-2000:]
        return self.out[0]

    def stop(self, timeout: float = 10.0) -> str:
        """SIGINT, kill after ``timeout``; everything it printed on stdout."""
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGINT)
            try:
                self.proc.wait(timeout)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()
        for th in self._threads:
            th.join(5.0)
        return "".join(self.out)


@pytest.fixture(scope="module")
def run(tmp_path_factory, scripts_env_module):
    """The live run: every fault in one pass of the bag; returns what was recorded."""
    env = scripts_env_module
    tmp = tmp_path_factory.mktemp("node_faults")
    wall0 = time.monotonic()
    bag = _make_bag(tmp)
    rec = read_recording(bag, include_truth=True)
    plan, faulted, last_bad = _faulty_pins(rec)
    plan_path = tmp / "plan.json"
    plan_path.write_text(json.dumps({"crane": CRANE, "t0_ns": rec.t0_ns, "samples": plan}))
    node = NodeProcess(CLI + ["node", "--ros-args", "-p", f"cranes:=[{CRANE}]"], env=env)
    recorder = spawn("record_topics.py", CRANE, "900", env=env)
    injector = spawn("inject_pin_faults.py", str(plan_path), "900", f"--rate={RATE:g}",
                     env=env)
    # their stdout is read from the start: a full pipe would block the recorder's callbacks
    rec_lines, inj_lines = _Reader(recorder), _Reader(injector)
    try:
        ready_s = node.wait_ready(180.0)
        assert json.loads(rec_lines.first(60.0))["kind"] == "ready"
        first = json.loads(inj_lines.first(60.0))
        assert first["kind"] == "ready" and first["subscribers"] >= 1, first
        play_wall = time.monotonic()
        play = subprocess.run(CLI + ["play", str(bag), "--rate", str(RATE), "--topics",
                                     "/mru/motion", f"/crane/{CRANE}/state",
                                     "--wait-subscribers", "60"],
                              env=env, capture_output=True, text=True, timeout=600)
        play_s = time.monotonic() - play_wall
        time.sleep(2.0)
        alive = node.poll() is None
    finally:
        node_rc = node.stop(timeout=60)
        rec_out = rec_lines.stop()
        inj_out = inj_lines.stop()
    lines = [json.loads(x) for x in rec_out.splitlines() if x.strip()]
    injected = [json.loads(x) for x in inj_out.splitlines() if x.strip()]
    # kept for a look after a failure
    (tmp / "recorded.jsonl").write_text(rec_out)
    (tmp / "injector.jsonl").write_text(inj_out + "".join(inj_lines.err))
    (tmp / "node.log").write_text(node.text())
    (tmp / "play.log").write_text(play.stdout + play.stderr)
    m = re.search(r"received (\d+) inputs, (\d+) late", node.text())
    # references: the fault-free bag and the faulted pins (without the run-ahead stamp) offline
    clean = replay(CFG, rec.without_truth())
    offline = replay(CFG, faulted.without_truth())
    return dict(tmp=tmp, bag=bag, rec=rec, lines=lines, injected=injected, last_bad=last_bad,
                alive=alive, node_rc=node_rc, node_log=node.text(), play=play,
                received=int(m.group(1)) if m else None, late=int(m.group(2)) if m else None,
                clean=clean, offline=offline, ready_s=ready_s, play_s=play_s,
                total_s=time.monotonic() - wall0)


@pytest.fixture(scope="module")
def scripts_env_module(tmp_path_factory):
    """``scripts_env`` for a module-scoped run (an own ROS domain id for this module)."""
    import os

    from .conftest import HERE, REPO
    env = dict(os.environ)
    env["ROS_DOMAIN_ID"] = str(101 + os.getpid() % 100)
    env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    env["RMW_IMPLEMENTATION"] = "rmw_fastrtps_cpp"
    env["PYTHONPATH"] = os.pathsep.join([str(HERE / "scripts"), str(REPO),
                                         env.get("PYTHONPATH", "")])
    env["PYTHONUNBUFFERED"] = "1"
    return env


def _series(run):
    t0 = run["rec"].t0_ns / 1e9
    est = [x for x in run["lines"] if x["kind"] == "est"]
    t = np.array([x["t"] - t0 for x in est])
    hook = np.array([x["hook"] for x in est])
    status = np.array([x["status"] for x in est])
    tr = run["rec"].truth_of(CRANE)
    true = np.interp(t, tr.t_s, tr.hook_load_N)
    c = run["clean"].estimates[CRANE]
    clean = np.interp(t, c["t_s"], c["hook_load_N"])
    return t, hook, status, true, clean


def _recovery(t, err, t_last: float, end: float, tol: float) -> float:
    """Seconds from ``t_last`` to the first stamp after which ``|err|`` stays within ``tol``
    up to ``end`` (0 when it never left it after ``t_last``; inf when it does not come back)."""
    after = (t >= t_last - _EPS) & (t <= end)
    out = np.where(after & (np.abs(err) > tol))[0]
    if not out.size:
        return 0.0
    nxt = out[-1] + 1
    return float(t[nxt] - t_last) if nxt < t.size and t[nxt] <= end else float("inf")


def _measure(run, f: Fault) -> dict:
    t, hook, status, true, clean = _series(run)
    t0 = run["rec"].t0_ns / 1e9
    t_last = run["last_bad"][f.name]
    end = t_last + HORIZON_S
    err = hook / true - 1.0
    win = (t >= f.t0_s - _EPS) & (t <= end)
    spans = []
    for s in sorted(set(status[win].tolist())):
        ts = t[win][status[win] == s]
        spans.append(f"{s} ({STATUS.get(s, '?')}) {ts[0] - f.t0_s:+.1f}..{ts[-1] - f.t0_s:+.1f} s")
    alarms = []
    for a in run["lines"]:
        if a["kind"] != "alarm":
            continue
        ta = a["t"] - t0
        # (an input alarm carries the node's input time, up to the reorder latency before
        # the stamp of the sample that raised it)
        if f.t0_s - 0.5 <= ta <= end:
            alarms.append((a["code"], a["level"], ta - f.t0_s, a["message"]))
    gaps = np.diff(t[win]) if win.sum() > 1 else np.array([np.inf])
    return dict(fault=f, t_last=t_last,
                recover_s=_recovery(t, err, t_last, end, TOLERANCE),
                clean_recover_s=_recovery(t, clean / true - 1.0, t_last, end, TOLERANCE),
                to_clean_s=_recovery(t, hook / clean - 1.0, t_last, end, 0.001),
                max_err=float(np.max(np.abs(err[win]))),
                clean_err=float(np.max(np.abs(clean[win] / true[win] - 1.0))),
                vs_clean=float(np.max(np.abs(hook[win] / clean[win] - 1.0))),
                statuses=spans, alarms=alarms, max_gap_s=float(np.max(gaps)),
                n_est=int(win.sum()))


def _active(run, code: str, t_from: float, t_to: float) -> bool:
    """``code`` was active at some time in [t_from, t_to] of bag time."""
    t0 = run["rec"].t0_ns / 1e9
    ev = sorted((a["t"] - t0, a["level"]) for a in run["lines"]
                if a["kind"] == "alarm" and a["code"] == code)
    before = [lv for ta, lv in ev if ta < t_from]
    return bool(before and before[-1] > 0) or any(lv > 0 for ta, lv in ev
                                                  if t_from <= ta <= t_to)


def _alarm_text(alarms) -> str:
    """``CODE +a.a s (level L), cleared +c.c s`` per code, in order of the first raise."""
    by: dict[str, list] = {}
    for code, level, dt, _ in alarms:
        by.setdefault(code, []).append((level, dt))
    parts = []
    for code, ev in by.items():
        raised = [(lv, dt) for lv, dt in ev if lv > 0]
        cleared = [dt for lv, dt in ev if lv == 0]
        if raised:
            s = f"{code} {raised[0][1]:+.1f} s (level {raised[0][0]})"
            if len(raised) > 1:
                s += f" x{len(raised)}"
            s += f", cleared {cleared[-1]:+.1f} s" if cleared else ", not cleared"
        else:
            s = f"{code} cleared {cleared[-1]:+.1f} s"
        parts.append(s)
    return "; ".join(parts) or "none"


def _secs(x: float, never: str) -> str:
    if x == 0.0:
        return never
    return f"{x:.1f} s" if np.isfinite(x) else f"not within {HORIZON_S:g} s"


def _row(m) -> str:
    f = m["fault"]
    return (f"| {f.what} | {_alarm_text(m['alarms'])} | {'; '.join(m['statuses'])} | "
            f"{100 * m['max_err']:.2f} % ({100 * m['clean_err']:.2f} %) | "
            f"{100 * m['vs_clean']:.2f} %, {_secs(m['to_clean_s'], 'never 0.1 % off')} | "
            f"{_secs(m['recover_s'], 'never left')} "
            f"({_secs(m['clean_recover_s'], 'never left')}) |")


HEADER = ("| fault (its first bad sample at +0) | alarms (stamp from +0) | status of the "
          "estimates | largest error against the truth (fault-free) | largest difference "
          "from the fault-free estimate; back within 0.1 % of it | back within 0.5 % of the "
          "truth after the last bad sample (fault-free) |\n"
          "| --- | --- | --- | --- | --- | --- |")


@pytest.mark.parametrize("fault", FAULTS, ids=[f.name for f in FAULTS])
def test_fault_is_held_out_and_the_estimate_recovers(run, fault):
    m = _measure(run, fault)
    print("\n" + _row(m))
    assert m["n_est"] > 10 and m["max_gap_s"] < 1.0, m          # estimates kept coming
    assert m["recover_s"] <= RECOVER_WITHIN_S, m
    codes = {c for c, lv, dt, _ in m["alarms"] if lv > 0}
    if fault.kind == "dropout":
        assert "SENSOR_STALE" in codes, m["alarms"]
        assert any(c == "SENSOR_STALE" and lv == 0 for c, lv, _, _ in m["alarms"]), m["alarms"]
    else:
        # raised by this fault, or still active (latched) from an input issue just before
        assert _active(run, "INPUT_INVALID", fault.t0_s, m["t_last"] + 1.0), m["alarms"]
    if fault.kind == "future":
        assert any("ahead" in msg for c, lv, _, msg in m["alarms"] if c == "INPUT_INVALID")


def test_node_alive_no_overload_and_the_run(run):
    assert run["play"].returncode == 0, run["play"].stderr[-2000:]
    assert run["alive"], run["node_log"][-3000:]
    assert run["node_rc"] == 0, run["node_log"][-3000:]
    alarms = [x for x in run["lines"] if x["kind"] == "alarm"]
    assert not [a for a in alarms if a["code"] == "OVERLOAD" and a["level"] > 0], alarms
    done = [x for x in run["injected"] if x["kind"] == "done"]
    assert done and done[0]["published"] == done[0]["planned"], run["injected"]
    faults = {x["fault"] for x in run["injected"] if x["kind"] == "fault"}
    assert faults == {f.name for f in FAULTS if f.kind != "dropout"}, faults
    # the live estimates against the offline replay of the same (faulted) pin streams: equal
    # when every sample reached the node in time
    t0 = run["rec"].t0_ns
    live = {round(x["t"], 6): x["hook"] for x in run["lines"] if x["kind"] == "est"}
    o = run["offline"].estimates[CRANE]
    off = {round((t0 + int(round(t * 1e9))) / 1e9, 6): h
           for t, h in zip(o["t_s"], o["hook_load_N"])}
    common = set(live) & set(off)
    diff = max(abs(live[k] / off[k] - 1.0) for k in common)
    est = [x for x in run["lines"] if x["kind"] == "est"]
    behind = np.array([x["wall"] - x["t"] / RATE for x in est])
    node_lag = float(np.max(behind - np.min(behind)))
    print(f"\nnode ready after {run['ready_s']:.1f} s; bag played in {run['play_s']:.1f} s at "
          f"{RATE:g}x; whole run {run['total_s']:.1f} s; node received {run['received']} "
          f"inputs, {run['late']} late; injector's largest delay behind the bag time "
          f"{done[0]['max_delay_s']:.3f} s ({len(done[0]['behind'])} samples more than 0.1 s); "
          f"largest delay of an estimate behind the earliest {node_lag:.3f} s (wall); "
          f"{len(common)} of {len(off)} offline stamps live, largest difference live vs "
          f"offline {diff:.2e}")
    print(HEADER)
    for f in FAULTS:
        print(_row(_measure(run, f)))
    assert len(common) >= 0.95 * len(off), (len(common), len(off))
