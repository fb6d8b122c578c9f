"""Soak benchmark: a day of a dual lift through one estimator, made in chunks and streamed.

One coupled model (the truth, friction in it) runs the whole day from its own state, chunk
after chunk (``--chunk-min``, 30 min by default): each chunk has its own sea state (Hs, Tp,
heading), its own winch operations (interval, payout) and seeds, its vessel motion faded in
and out over 30 s (a change of sea state), and its payouts starting where the last chunk's
ended. A producer process simulates and samples the chunks and hands them, one at a time
through a queue of two, to this process, where a single :class:`Estimator` takes every
sample in stamp order as the live node would. Only the current chunk is ever held; nothing
of the day accumulates but its summary rows.

Reported (``benchmarks/results/soak.json`` and ``soak.md``, rewritten after every chunk, and
``soak.png``): the estimator process's resident memory over the simulated day (and the
producer's), the static-load error 40 s after each winch operation against the truth (its
trend over the day: the slope of a straight line fitted to it, and the first against the last
quarter of the day), each chunk's hook-load RMS error, and every alarm (none are expected:
the day has no fault).

    .venv/bin/python benchmarks/soak.py [--hours 24] [--chunk-min 30] [--seed 100]
"""
from __future__ import annotations

import argparse
import json
import math
import multiprocessing as mp
import os
import resource
import time
from pathlib import Path

import numpy as np

try:
    from benchmarks.machine import machine
except ImportError:  # run as a script from benchmarks/
    from machine import machine

RESULTS = Path(__file__).resolve().parent / "results"

#: Seconds of fade-in and fade-out of the vessel motion in each chunk [s].
RAMP_S = 30.0

#: Truth sent to the estimator's side (for the errors only) at this rate [Hz].
TRUTH_RATE_HZ = 10.0


def rss_mb() -> float:
    """Resident memory of this process now [MB]."""
    with open("/proc/self/status", encoding="ascii") as f:
        for line in f:
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024.0
    return float("nan")


def peak_rss_mb() -> float:
    """Peak resident memory of this process so far [MB]."""
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def chunk_plan(hours: float, chunk_min: float, seed: int) -> list[dict]:
    """The day's chunks: sea state, operations and seed of each (random, reproducible)."""
    rng = np.random.default_rng(seed)
    n = max(1, int(math.ceil(60.0 * hours / chunk_min - 1e-9)))
    plan = []
    for k in range(n):
        hs = float(rng.uniform(0.5, 3.0))
        plan.append({
            "chunk": k, "duration_s": 60.0 * chunk_min, "seed": int(seed * 1000 + k),
            "hs_m": round(hs, 2),
            "tp_s": round(float(np.clip(rng.uniform(6.0, 12.0), 4.5 * math.sqrt(hs), 15.0)), 2),
            "heading_deg": round(float(rng.uniform(90.0, 210.0)), 1),
            "interval_s": float(rng.choice([120.0, 180.0, 300.0])),
            "payout_m": round(float(rng.uniform(0.3, 1.5)), 2),
        })
    return plan


def _fade_out(presc: np.ndarray, dt_s: float, ramp_s: float) -> None:
    """Fade the vessel motion ``[z, roll, pitch, rates, accels]`` out over the last ramp_s,
    with the rates and accelerations of the product (in place): the chunk ends at rest."""
    nt = presc.shape[0]
    t = np.arange(nt) * dt_s
    s = np.clip((t[-1] - t) / ramp_s, 0.0, 1.0)
    w = 10 * s ** 3 - 15 * s ** 4 + 6 * s ** 5
    dw = -(30 * s ** 2 - 60 * s ** 3 + 30 * s ** 4) / ramp_s
    ddw = (60 * s - 180 * s ** 2 + 120 * s ** 3) / ramp_s ** 2
    x, v, a = presc[:, 0:3].copy(), presc[:, 3:6].copy(), presc[:, 6:9].copy()
    presc[:, 0:3] = w[:, None] * x
    presc[:, 3:6] = dw[:, None] * x + w[:, None] * v
    presc[:, 6:9] = ddw[:, None] * x + 2 * dw[:, None] * v + w[:, None] * a


def _shifted(rec, offset_s: float, end_s: float):
    """The chunk's streams on the day's clock: samples at local t < end_s (the chunk's last
    instant is the next chunk's first), times + offset_s; truth decimated."""
    from hoist_estimator.simulation.recording import (CraneStateStream, MruStream, PinStream,
                                                      Recording, TruthStream)

    def cut(t):
        return np.asarray(t) < end_s - 1e-9

    m = rec.mru
    k = cut(m.t_s)
    mru = MruStream(m.t_s[k] + offset_s, *(getattr(m, f)[k] for f in MruStream.FIELDS))
    pins = [PinStream(p.crane, p.sensor_id, p.t_s[cut(p.t_s)] + offset_s,
                      p.pin_force_N[cut(p.t_s)]) for p in rec.pins]
    states = []
    for s in rec.states:
        k = cut(s.t_s)
        states.append(CraneStateStream(s.crane, s.t_s[k] + offset_s, s.boom_angle_rad[k],
                                       s.slew_angle_rad[k], s.hoist_length_m[k],
                                       s.winch_payout_m[k], s.winch_speed_m_s[k]))
    truth = []
    for tr in rec.truth:
        step = max(1, int(round(1.0 / (TRUTH_RATE_HZ * (tr.t_s[1] - tr.t_s[0])))))
        k = np.flatnonzero(cut(tr.t_s))[::step]
        truth.append(TruthStream(tr.crane, tr.t_s[k] + offset_s, tr.hook_load_N[k],
                                 tr.static_load_N[k], tr.pin_wire_force_N[k], tr.winch_mode[k],
                                 tr.sheaves_stuck[k]))
    return Recording(rec.t0_ns, mru, pins, states, truth, {})


def produce(plan: list[dict], queue) -> None:
    """Simulate the chunks one after the other on one coupled model; put each chunk's
    recording (on the day's clock) on ``queue``, then None."""
    from hoist_estimator.io.config import load_config
    from hoist_estimator.models import coupled_lift, parse_cranes
    from hoist_estimator.simulation.scenarios import (LiftScenario, SeaState, _recording,
                                                      vessel_motion)
    from hoist_estimator.simulation.schedule import alternating_operations, payout_history

    try:
        cfg = load_config()
        cranes = parse_cranes(cfg, None)
        cl = coupled_lift(cfg, cranes)
        dt = cl.dt_s
        every = max(1, int(round(1.0 / (50.0 * dt))))
        n_w = cl.reevings[0].topology.n_winches
        offset = 0.0
        for ch in plan:
            t_wall = time.perf_counter()
            dur = ch["duration_s"]
            sc = LiftScenario(name="crane_ops", duration_s=dur, seed=ch["seed"], ramp_s=RAMP_S,
                              sea=SeaState(hs_m=ch["hs_m"], tp_s=ch["tp_s"],
                                           heading_rad=math.radians(ch["heading_deg"])),
                              operation_interval_s=ch["interval_s"],
                              operation_payout_m=ch["payout_m"])
            wave_rng, noise_rng = (np.random.default_rng(s)
                                   for s in np.random.SeedSequence(ch["seed"]).spawn(2))
            presc = vessel_motion(sc.sea, dur, dt, wave_rng, RAMP_S)
            _fade_out(presc, dt, RAMP_S)
            nt = presc.shape[0]
            t = np.arange(nt) * dt
            ops = alternating_operations(2 * RAMP_S, ch["interval_s"], dur - 2 * RAMP_S,
                                         payout_m=ch["payout_m"])
            ops = ops[:4 * (len(ops) // 4)]  # the block back at its height by the chunk's end
            p_ops, v_ops = payout_history(t, ops, n_w)
            payout = np.repeat(cl.payout_m[None], nt, axis=0) + p_ops[:, None, :]
            speed = np.repeat(v_ops[:, None, :], len(cranes), axis=1)
            support = np.zeros(nt)
            del p_ops, v_ops
            run = cl.run(presc, payout, support, record_every=every)
            rec = _recording(cfg, sc, cl, run, t, presc, payout, speed, support, every,
                             noise_rng)
            del presc, payout, speed, run
            queue.put({"chunk": ch["chunk"], "offset_s": offset,
                       "recording": _shifted(rec, offset, dur),
                       "operations": len(ops), "simulate_wall_s": time.perf_counter() - t_wall,
                       "producer_rss_mb": rss_mb()})
            del rec
            offset += dur
    except BaseException as err:  # the consumer must not wait for ever
        queue.put({"error": f"{type(err).__name__}: {err}"})
        raise
    queue.put(None)


def _line_fit(x: np.ndarray, y: np.ndarray) -> float | None:
    """Slope of a least-squares line through (x, y), or None with fewer than 3 points."""
    if x.size < 3:
        return None
    return float(np.polyfit(x, y, 1)[0])


def summarise(out: dict) -> None:
    """Day-level numbers from the chunk rows, into ``out['summary']``."""
    chunks = out["chunks"]
    rss = np.array([r["rss_mb"] for r in out["rss"]])
    t_h = np.array([r["t_h"] for r in out["rss"]])
    later = rss[t_h >= min(1.0, t_h.max() / 2)] if rss.size else rss
    summary = {
        "simulated_h": (chunks[-1]["t_end_s"] / 3600.0) if chunks else 0.0,
        "chunks": len(chunks),
        "operations": sum(c["operations"] for c in chunks),
        "wall_s": out["wall_s"],
        "estimator_real_time_factor": (sum(c["duration_s"] for c in chunks)
                                       / max(sum(c["estimate_wall_s"] for c in chunks), 1e-9)),
        "rss_mb_min_after_first_hour": float(later.min()) if later.size else None,
        "rss_mb_max_after_first_hour": float(later.max()) if later.size else None,
        "rss_spread_percent_after_first_hour": (
            float(100.0 * (later.max() - later.min()) / later.min()) if later.size else None),
        "rss_mb_first_chunk_end": chunks[0]["rss_mb"] if chunks else None,
        "rss_mb_last_chunk_end": chunks[-1]["rss_mb"] if chunks else None,
        "peak_rss_mb": (peak_rss_mb() if not out.get("resummarised")
                        else out.get("summary", {}).get("peak_rss_mb")),
        "alarms": sum(len(c["alarms"]) for c in chunks),
        "alarm_codes": sorted({a["code"] for c in chunks for a in c["alarms"]}),
        "alarms_raised": sum(1 for c in chunks for a in c["alarms"] if a["level"] > 0),
        "alarms_raised_list": [f"{a['t_s'] / 3600:.2f} h {a['crane']} {a['code']}: "
                               f"{a['message']}" for c in chunks for a in c["alarms"]
                               if a["level"] > 0],
        "cranes": {},
    }
    for crane in out["cranes"]:
        pts = [(e[0] / 3600.0, e[1]) for c in chunks for e in c["static_error_percent"][crane]]
        x = np.array([p[0] for p in pts])
        y = np.array([p[1] for p in pts])
        hours = summary["simulated_h"]
        q1, q4 = y[x < hours / 4], y[x >= 3 * hours / 4]
        summary["cranes"][crane] = {
            "operations_judged": int(y.size),
            "static_error_abs_max_percent": float(np.abs(y).max()) if y.size else None,
            "static_error_mean_percent": float(y.mean()) if y.size else None,
            "static_error_within_0_5_percent": int(np.count_nonzero(np.abs(y) <= 0.5)),
            "static_error_slope_percent_per_h": _line_fit(x, y),
            "static_error_mean_first_quarter_percent": float(q1.mean()) if q1.size else None,
            "static_error_mean_last_quarter_percent": float(q4.mean()) if q4.size else None,
            "hook_load_rms_percent_max": max(
                (c["hook_load_rms_percent"][crane] for c in chunks), default=None),
            "friction_scale_end": chunks[-1]["friction"][crane]["scale"] if chunks else None,
        }
    out["summary"] = summary


def _f(x, spec: str) -> str:
    return "-" if x is None else format(x, spec)


def write_results(out: dict, stem: Path, figure: bool) -> None:
    """soak.json and soak.md (and soak.png with ``figure``)."""
    summarise(out)
    stem.parent.mkdir(parents=True, exist_ok=True)
    tmp = stem.with_suffix(".json.tmp")
    tmp.write_text(json.dumps(out, indent=1) + "\n")
    os.replace(tmp, stem.with_suffix(".json"))
    s = out["summary"]
    lines = [f"# Soak: {s['simulated_h']:.1f} simulated hours through one estimator"
             + ("" if out.get("complete") else " (partial: the run had not finished)"), "",
             f"{s['chunks']} chunks of {out['chunk_min']:g} min, {s['operations']} winch "
             f"operations, seed {out['seed']}; wall {s['wall_s']:.0f} s on "
             f"{out['machine']['cpu_model']} ({out['machine']['cpu_count']} cores, shared); the estimator "
             f"{s['estimator_real_time_factor']:.0f}x real time.", "",
             "| what | value |", "| --- | --- |",
             f"| estimator process RSS after the first hour | "
             f"{_f(s['rss_mb_min_after_first_hour'], '.1f')}-"
             f"{_f(s['rss_mb_max_after_first_hour'], '.1f')} MB (spread "
             f"{_f(s['rss_spread_percent_after_first_hour'], '.1f')} %) |",
             f"| RSS at the first / last chunk's end | {s['rss_mb_first_chunk_end']:.1f} / "
             f"{s['rss_mb_last_chunk_end']:.1f} MB (peak {s['peak_rss_mb']:.1f} MB) |",
             f"| alarms raised (WARN or ERROR; no fault in the day, so each is a false one) | "
             f"{s['alarms_raised']}" + "".join(f"; {x}" for x in s["alarms_raised_list"])
             + f" ({s['alarms']} alarm messages with the clearings) |"]
    for crane, c in s["cranes"].items():
        lines.append(
            f"| {crane}: static error 40 s after an operation | within 0.5 % in "
            f"{c['static_error_within_0_5_percent']} of {c['operations_judged']}, max "
            f"{_f(c['static_error_abs_max_percent'], '.3f')} %, mean "
            f"{_f(c['static_error_mean_percent'], '+.3f')} %; first / last quarter of the day "
            f"{_f(c['static_error_mean_first_quarter_percent'], '+.3f')} / "
            f"{_f(c['static_error_mean_last_quarter_percent'], '+.3f')} %; trend "
            f"{_f(c['static_error_slope_percent_per_h'], '+.5f')} %/h |")
        lines.append(f"| {crane}: hook-load RMS error, worst chunk | "
                     f"{_f(c['hook_load_rms_percent_max'], '.3f')} % |")
    lines += ["", "| chunk | Hs [m] | Tp [s] | heading [deg] | ops | RSS [MB] | alarms |",
              "| --- | --- | --- | --- | --- | --- | --- |"]
    for c in out["chunks"]:
        p = out["plan"][c["chunk"]]
        lines.append(f"| {c['chunk']} | {p['hs_m']} | {p['tp_s']} | {p['heading_deg']} | "
                     f"{c['operations']} | {c['rss_mb']:.1f} | {len(c['alarms'])} |")
    stem.with_suffix(".md").write_text("\n".join(lines) + "\n")
    if figure and out["chunks"]:
        _figure(out, stem.with_suffix(".png"))


def _figure(out: dict, path: Path) -> None:
    from hoist_estimator.io.figures import pyplot, save_figure

    plt = pyplot()
    fig, axes = plt.subplots(3, 1, figsize=(11, 8.5), sharex=True)
    t = [r["t_h"] for r in out["rss"]]
    axes[0].plot(t, [r["rss_mb"] for r in out["rss"]], color="tab:blue", label="estimator")
    axes[0].plot([c["t_end_s"] / 3600 for c in out["chunks"]],
                 [c["producer_rss_mb"] for c in out["chunks"]], color="tab:grey", ls="--",
                 label="simulator (producer)")
    axes[0].set_ylabel("RSS [MB]")
    axes[0].legend(fontsize=8)
    for crane in out["cranes"]:
        pts = [e for c in out["chunks"] for e in c["static_error_percent"][crane]]
        axes[1].plot([p[0] / 3600 for p in pts], [p[1] for p in pts], ".", ms=3,
                     label=crane)
    axes[1].axhline(0.5, color="k", lw=0.6, ls=":")
    axes[1].axhline(-0.5, color="k", lw=0.6, ls=":")
    axes[1].set_ylabel("static error 40 s\nafter an operation [%]")
    axes[1].legend(fontsize=8)
    hs = [out["plan"][c["chunk"]]["hs_m"] for c in out["chunks"]]
    edges = [c["t_start_s"] / 3600 for c in out["chunks"]] + [out["chunks"][-1]["t_end_s"] / 3600]
    axes[2].stairs(hs, edges, color="tab:cyan", label="Hs")
    alarms = [a["t_s"] / 3600 for c in out["chunks"] for a in c["alarms"]]
    if alarms:
        axes[2].plot(alarms, np.zeros(len(alarms)), "rv", label="alarm")
    axes[2].set_ylabel("Hs [m]")
    axes[2].set_xlabel("simulated time [h]")
    axes[2].legend(fontsize=8)
    for ax in axes:
        ax.grid(alpha=0.3)
    fig.suptitle("soak: one estimator over a simulated day")
    fig.tight_layout()
    save_figure(fig, path, dpi=90)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--hours", type=float, default=24.0, help="simulated hours (default 24)")
    ap.add_argument("--chunk-min", type=float, default=30.0,
                    help="length of a chunk [min] (default 30)")
    ap.add_argument("--seed", type=int, default=100)
    ap.add_argument("--out", default=str(RESULTS / "soak"),
                    help="results stem: STEM.json, STEM.md, STEM.png")
    ap.add_argument("--rss-every-s", type=float, default=300.0,
                    help="sample the RSS every this many simulated seconds (default 300)")
    ap.add_argument("--from-json", default=None, metavar="JSON",
                    help="only summarise a results file written before (STEM.md, STEM.png)")
    args = ap.parse_args()
    if args.from_json is not None:
        out = json.loads(Path(args.from_json).read_text())
        out["resummarised"] = True  # the peak RSS is the run's, kept from its summary
        write_results(out, Path(args.from_json).with_suffix(""), figure=True)
        print(Path(args.from_json).with_suffix(".md").read_text())
        return 0

    from hoist_estimator.estimation.coupled_plant import make_plant
    from hoist_estimator.estimation.estimator import Estimator, HookLoadEstimateRecord
    from hoist_estimator.estimation.replay import (ReplayResult, recording_samples,
                                                   static_errors_after_operations, truth_errors)
    from hoist_estimator.io.config import load_config
    from hoist_estimator.models import parse_cranes

    wall0 = time.perf_counter()
    plan = chunk_plan(args.hours, args.chunk_min, args.seed)
    stem = Path(args.out)
    cfg = load_config()
    cranes = [c for c in cfg.cranes if c in parse_cranes(cfg, None)]
    est = Estimator(cfg, make_plant(cfg, cranes))
    out = {"hours": args.hours, "chunk_min": args.chunk_min, "seed": args.seed,
           "machine": machine(),
           "plan": plan, "cranes": cranes, "chunks": [], "rss": [], "wall_s": 0.0,
           "complete": False}
    ctx = mp.get_context("spawn")
    queue = ctx.Queue(maxsize=2)
    producer = ctx.Process(target=produce, args=(plan, queue), daemon=True)
    producer.start()
    out["rss"].append({"t_h": 0.0, "rss_mb": rss_mb()})
    next_rss = args.rss_every_s
    fields = [f for f in HookLoadEstimateRecord.__dataclass_fields__ if f != "crane"]
    try:
        while True:
            item = queue.get()
            if item is None:
                break
            if "error" in item:
                raise RuntimeError(f"the producer failed: {item['error']}")
            rec = item["recording"]
            t_wall = time.perf_counter()
            rows = {c: {"t_s": [], "static_load_N": [], "hook_load_N": [], "plc_load_N": []}
                    for c in cranes}
            alarms = []
            for sample in recording_samples(rec.without_truth()):
                est.push(sample)
                res = est.process()
                for e in res.estimates:
                    r = rows[e.crane]
                    r["t_s"].append(e.t_s)
                    r["static_load_N"].append(e.static_load_N)
                    r["hook_load_N"].append(e.hook_load_N)
                    r["plc_load_N"].append(e.plc_load_N)
                alarms += res.alarms
                if sample.t_s >= next_rss:
                    out["rss"].append({"t_h": sample.t_s / 3600.0, "rss_mb": rss_mb()})
                    next_rss += args.rss_every_s
            t_est = time.perf_counter() - t_wall
            chunk_res = ReplayResult(estimates={
                c: {k: np.asarray(v, dtype=float) for k, v in r.items()}
                for c, r in rows.items()})
            del rows
            errs = truth_errors(chunk_res, rec)
            dur = plan[item["chunk"]]["duration_s"]
            row = {"chunk": item["chunk"], "t_start_s": item["offset_s"],
                   "t_end_s": item["offset_s"] + dur, "duration_s": dur,
                   "operations": item["operations"], "simulate_wall_s": item["simulate_wall_s"],
                   "estimate_wall_s": t_est, "producer_rss_mb": item["producer_rss_mb"],
                   "rss_mb": rss_mb(),
                   "alarms": [{"t_s": a.t_s, "crane": a.crane, "code": a.code,
                               "level": int(a.level), "message": a.message} for a in alarms],
                   "static_error_percent": {
                       c: [(t, 100.0 * e) for t, e in
                           static_errors_after_operations(chunk_res, rec, c)] for c in cranes},
                   "hook_load_rms_percent": {c: errs[c]["hook_load_rms_percent"]
                                             for c in cranes},
                   "friction": {c: {"scale": est.friction(c).scale,
                                    "state": est.friction(c).state} for c in cranes}}
            out["chunks"].append(row)
            out["wall_s"] = time.perf_counter() - wall0
            write_results(out, stem, figure=False)
            print(f"chunk {row['chunk']:3d}: {row['t_end_s'] / 3600:6.2f} h, Hs "
                  f"{plan[row['chunk']]['hs_m']:.2f} m, {row['operations']} ops, estimator "
                  f"{dur / t_est:5.0f}x, RSS {row['rss_mb']:.1f} MB, alarms "
                  f"{len(row['alarms'])}, static err max "
                  + ", ".join(f"{c} {max((abs(e) for _, e in row['static_error_percent'][c]), default=float('nan')):.3f} %"
                              for c in cranes), flush=True)
            del chunk_res, rec, item
    finally:
        producer.join(timeout=5)
        if producer.is_alive():
            producer.terminate()
    final = est.process(flush=True)
    out["complete"] = len(out["chunks"]) == len(plan)
    out["final_alarms"] = [{"t_s": a.t_s, "crane": a.crane, "code": a.code} for a in final.alarms]
    out["wall_s"] = time.perf_counter() - wall0
    write_results(out, stem, figure=True)
    s = out["summary"]
    print(f"{s['simulated_h']:.1f} h in {s['wall_s']:.0f} s: RSS after the first hour "
          f"{_f(s['rss_mb_min_after_first_hour'], '.1f')}-"
          f"{_f(s['rss_mb_max_after_first_hour'], '.1f')} MB "
          f"({_f(s['rss_spread_percent_after_first_hour'], '.1f')} %), alarms raised "
          f"{s['alarms_raised']}")
    for crane, c in s["cranes"].items():
        print(f"  {crane}: static error within 0.5 % in {c['static_error_within_0_5_percent']} "
              f"of {c['operations_judged']}, max {_f(c['static_error_abs_max_percent'], '.3f')}"
              f" %, trend {_f(c['static_error_slope_percent_per_h'], '+.5f')} %/h")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
