"""Benchmark of the live estimator: per-input latency and offline replay.

1. Per-input latency of the node's work (``Estimator.push`` + ``process`` for each message,
   the code the rclpy callbacks run) for two cranes at 10 Hz MRU, 10 Hz pins (2 per crane) and
   10 Hz crane state: p50 / p99 over all inputs and over the ticks (MRU samples, which step the
   model). Baseline in the same run: the plant's own step for one tick (``plant.advance`` +
   ``output``), so the ratio says what the estimator adds to the model.
   The friction identification's share of it: the time in the learner
   (:class:`~hoist_estimator.estimation.friction_learning.FrictionLearner`'s ``decide``,
   ``is_friction`` and ``level_sigma``, timed around the class's methods), per call and
   against the plant's step in the same run, and the latency of the inputs that ran a
   ``decide`` (an operation's end).
2. Offline replay of a one-hour bag (read from disk + estimate): real-time factor, and the
   replay's time over the time its plant took in it (``plant.advance`` + ``output`` +
   ``reset``, timed inside the same replay: what the estimator adds to the model offline).

Writes ``benchmarks/results/estimator.json`` and prints a table; names the machine.

    .venv/bin/python benchmarks/bench_estimator.py [--minutes 60] [--plant reeving|coupled]
"""
from __future__ import annotations

import argparse
import json
import os
import tempfile
import time
from pathlib import Path

import numpy as np

from hoist_estimator.estimation.estimator import Estimator
from hoist_estimator.estimation.plant import ReevingPlant
from hoist_estimator.estimation.records import MruSample
from hoist_estimator.estimation.replay import recording_samples, replay
from hoist_estimator.io.config import load_config
from hoist_estimator.io.recording_bag import read_recording, write_recording
from hoist_estimator.simulation.crane_ops import CraneOpsScenario, simulate_crane_ops
from hoist_estimator.simulation.schedule import alternating_operations
from machine import machine  # noqa: E402  (benchmarks/machine.py)

RESULTS = Path(__file__).resolve().parent / "results"



def make_plant(cfg, cranes, kind):
    if kind == "reeving":
        return ReevingPlant(cfg, cranes)
    from hoist_estimator.estimation.coupled_plant import CoupledPlant
    return CoupledPlant(cfg, cranes)


class LearnerTimer:
    """Times the friction learner's methods (``calls[name]``, ``ns[name]`` and each
    ``decide``'s duration in ``decide_us``) while active; restores them on exit."""

    NAMES = ("decide", "is_friction", "level_sigma")

    def __init__(self) -> None:
        self.calls = dict.fromkeys(self.NAMES, 0)
        self.ns = dict.fromkeys(self.NAMES, 0)
        self.decide_us: list[float] = []
        self._orig = {}

    def __enter__(self):
        from hoist_estimator.estimation.friction_learning import FrictionLearner

        for name in self.NAMES:
            orig = getattr(FrictionLearner, name)
            self._orig[name] = orig

            def timed(learner, *args, _orig=orig, _name=name, **kwargs):
                t0 = time.perf_counter_ns()
                try:
                    return _orig(learner, *args, **kwargs)
                finally:
                    dt = time.perf_counter_ns() - t0
                    self.calls[_name] += 1
                    self.ns[_name] += dt
                    if _name == "decide":
                        self.decide_us.append(dt / 1e3)
            setattr(FrictionLearner, name, timed)
        return self

    def __exit__(self, *exc) -> None:
        from hoist_estimator.estimation.friction_learning import FrictionLearner

        for name, orig in self._orig.items():
            setattr(FrictionLearner, name, orig)


class TimedPlant:
    """A plant whose ``advance``, ``output`` and ``reset`` are timed (``seconds``)."""

    def __init__(self, plant) -> None:
        self._plant = plant
        self.seconds = 0.0

    def __getattr__(self, name):
        attr = getattr(self._plant, name)
        if name not in ("advance", "output", "reset"):
            return attr

        def timed(*args, **kwargs):
            t0 = time.perf_counter()
            try:
                return attr(*args, **kwargs)
            finally:
                self.seconds += time.perf_counter() - t0
        return timed


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--minutes", type=float, default=60.0, help="length of the replayed bag")
    ap.add_argument("--plant", choices=("reeving", "coupled"), default="reeving")
    args = ap.parse_args()
    cfg = load_config()
    cranes = ["ps", "sb"]
    duration = 60.0 * args.minutes
    ops = alternating_operations(60.0, 300.0, duration)
    sc = CraneOpsScenario(duration, {c: ops for c in cranes}, {c: 3000e3 for c in cranes},
                          seed=1)
    t0 = time.perf_counter()
    rec = simulate_crane_ops(cfg, sc)
    t_sim = time.perf_counter() - t0
    with tempfile.TemporaryDirectory() as tmp:
        bag = Path(tmp) / "hour"
        t0 = time.perf_counter()
        write_recording(rec, bag)
        t_write = time.perf_counter() - t0
        # 2. offline replay from disk
        t0 = time.perf_counter()
        back = read_recording(bag)
        t_read = time.perf_counter() - t0
        plant = make_plant(cfg, cranes, args.plant)
        if hasattr(plant, "warm_up"):
            plant.warm_up()
        timed = TimedPlant(plant)
        t0 = time.perf_counter()
        res = replay(cfg, back, plant=timed)
        t_replay = time.perf_counter() - t0
    # 1. per-input latency on the first 10 minutes (after JIT warm-up)
    est = Estimator(cfg, make_plant(cfg, cranes, args.plant))
    lat_all, lat_tick, lat_learn = [], [], []
    limit = min(duration, 600.0)
    with LearnerTimer() as learner:
        for s in recording_samples(rec):
            if s.t_s > limit:
                break
            n_decide = learner.calls["decide"]
            t1 = time.perf_counter_ns()
            est.push(s)
            out = est.process()
            dt = (time.perf_counter_ns() - t1) / 1e3
            if s.t_s > 5.0:
                lat_all.append(dt)
                if isinstance(s, MruSample) or out.estimates:
                    lat_tick.append(dt)
                if learner.calls["decide"] > n_decide:
                    lat_learn.append(dt)
    # baseline: the plant alone, one 0.1 s tick with the same payout
    plant = make_plant(cfg, cranes, args.plant)
    plant.reset(0.0, {c: 3000e3 * cfg.gravity_m_per_s2 for c in cranes},
                {c: np.zeros(4) for c in cranes})
    base = []
    for k in range(1, 3001):
        t1 = time.perf_counter_ns()
        plant.advance(0.1 * k, None, {c: np.zeros(4) for c in cranes})
        for c in cranes:
            plant.output(c)
        base.append((time.perf_counter_ns() - t1) / 1e3)
    base = np.array(base[100:])
    lat_all, lat_tick = np.array(lat_all), np.array(lat_tick)
    out = {
        "machine": machine(),
        "plant": args.plant,
        "bag_duration_s": duration,
        "inputs_per_s": 10 + 2 * (2 * 10 + 10),
        "latency_us": {
            "all_inputs_p50": float(np.percentile(lat_all, 50)),
            "all_inputs_p99": float(np.percentile(lat_all, 99)),
            "ticks_p50": float(np.percentile(lat_tick, 50)),
            "ticks_p99": float(np.percentile(lat_tick, 99)),
            "baseline_plant_tick_p50": float(np.percentile(base, 50)),
            "baseline_plant_tick_p99": float(np.percentile(base, 99)),
        },
        "ratios": {
            "tick_p50_over_plant_p50": float(np.percentile(lat_tick, 50) / np.percentile(base, 50)),
            "tick_p99_over_plant_p99": float(np.percentile(lat_tick, 99) / np.percentile(base, 99)),
        },
        "offline": {"simulate_s": t_sim, "write_bag_s": t_write, "read_bag_s": t_read,
                    "replay_s": t_replay,
                    "replay_real_time_factor": duration / t_replay,
                    "read_and_replay_real_time_factor": duration / (t_read + t_replay),
                    "plant_in_replay_s": timed.seconds,
                    "replay_over_plant": t_replay / timed.seconds,
                    "ticks": res.ticks},
    }
    n_ticks = len(lat_tick)
    learn_s = sum(learner.ns.values()) / 1e9
    out["friction_identification"] = {
        "seconds_in_latency_run": learn_s,
        "calls": learner.calls,
        "seconds_per_method": {k: v / 1e9 for k, v in learner.ns.items()},
        "decide_us_p50": float(np.percentile(learner.decide_us, 50)) if learner.decide_us
        else float("nan"),
        "decide_us_max": float(max(learner.decide_us, default=float("nan"))),
        "per_tick_us": 1e6 * learn_s / max(n_ticks, 1),
        "per_tick_over_plant_p50": 1e6 * learn_s / max(n_ticks, 1) / float(np.percentile(base, 50)),
        "inputs_with_decide_latency_us_max": float(max(lat_learn, default=float("nan"))),
        "inputs_with_decide": len(lat_learn),
    }
    out["load_average"] = list(os.getloadavg())
    RESULTS.mkdir(exist_ok=True)
    (RESULTS / f"estimator_{args.plant}.json").write_text(json.dumps(out, indent=2) + "\n")
    m = out["machine"]
    L = out["latency_us"]
    print(f"machine: {m['cpu_model']}, {m['cpu_count']} cpus, {m['platform']}")
    print(f"plant {args.plant}, two cranes, {out['inputs_per_s']} inputs/s")
    print(f"per-input latency: all p50 {L['all_inputs_p50']:.0f} us, p99 "
          f"{L['all_inputs_p99']:.0f} us; ticks p50 {L['ticks_p50']:.0f} us, p99 "
          f"{L['ticks_p99']:.0f} us (target p99 < 2000 us)")
    print(f"baseline (plant step alone per tick): p50 {L['baseline_plant_tick_p50']:.0f} us, "
          f"p99 {L['baseline_plant_tick_p99']:.0f} us; tick/plant ratio p50 "
          f"{out['ratios']['tick_p50_over_plant_p50']:.2f}, p99 "
          f"{out['ratios']['tick_p99_over_plant_p99']:.2f}")
    fi = out["friction_identification"]
    print(f"friction identification: {1e3 * fi['seconds_in_latency_run']:.1f} ms in "
          f"{limit / 60:.0f} min of inputs ({fi['calls']['decide']} decisions, decide p50 "
          f"{fi['decide_us_p50']:.0f} us, max {fi['decide_us_max']:.0f} us; "
          f"{fi['calls']['is_friction']} provisional verdicts, {fi['calls']['level_sigma']} "
          f"level sigmas): {fi['per_tick_us']:.2f} us per tick, "
          f"{100 * fi['per_tick_over_plant_p50']:.2f} % of the plant's step p50; the inputs "
          f"that ran a decision: at most {fi['inputs_with_decide_latency_us_max']:.0f} us")
    o = out["offline"]
    print(f"offline replay of {duration / 60:.0f} min: {o['replay_s']:.1f} s "
          f"({o['replay_real_time_factor']:.0f}x real time; with reading the bag "
          f"{o['read_and_replay_real_time_factor']:.0f}x; target 100x); its plant "
          f"{o['plant_in_replay_s']:.1f} s, replay / plant {o['replay_over_plant']:.2f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
