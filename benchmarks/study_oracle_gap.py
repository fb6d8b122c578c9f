"""Study: how far can any model shrink a case's held-out gap? The oracle.

For each case of the diagnosis study (the same draws: :func:`~hoist_estimator.diagnosis.cases.
draw_case` with one hidden effect, the same seeds), the held-out gap (the definition of
:mod:`hoist_estimator.diagnosis.gap`, the split of :func:`~hoist_estimator.diagnosis.workflow.
diagnose`) of

- the baseline (what the diagnosis starts from);
- the *oracle*: the baseline plus the hidden effect with its **true** parameters, each
  times ``1 + delta`` for delta = +-1e-4, +-1e-3, +-1e-2 (a model that knows the truth far
  better than any fit on a bag can: the diagnosis fits wire damping to about 1 %);
- the same two as *ensemble means*: the mean of ``--twins`` predictions with the load mass
  times ``1 + d``, d = +-1e-4, +-2e-4, ... (the least-squares predictor when the stick-slip's
  phase cannot be predicted: each single run carries its own unpredictable part, the mean
  only the truth's); the oracle's ensemble with the true parameters times ``1 + delta`` for
  each of ``--ensemble-deltas`` (default 0 and +-1e-2, about how well the diagnosis fits).

Beside each single run's gap, its *spectral gap* (:func:`~hoist_estimator.diagnosis.gap.
spectral_gap`, the held-out gap of the pins' PSDs, blind to the stick-slip's phase), also for
the model with the parameters the diagnosis study fitted (its ``params``): how much of the
hidden effect a fit has found when the stick-slip's phase is set aside. An ensemble mean has
less of the unpredictable part's power than either the truth or a single run, so it has no
spectral gap here.

A case whose oracle does not halve the gap is halved by a diagnosis only by chance (a fitted
model whose stick-slip happens to keep the truth's phase longer): the hidden effect's footprint
is not larger than what the stick-slip's phase makes unpredictable (the floor). The tool's own result (named and held-out gap -50 %) is read from the diagnosis study's
results (``benchmarks/results/diagnosis_study*.json``) where that case was run. Uses the truth
values of the draw, which is what a study may do and the diagnosis never does. Writes
``benchmarks/results/NAME.json``, ``.md`` and ``.png`` (shrink per case: tool, oracle, ensemble
oracle).

    .venv/bin/python benchmarks/study_oracle_gap.py [--effects wire_damping] \\
        [--first-seeds 1000,2000,3000,4000] [--seeds 10] [--twins 4] \\
        [--ensemble-deltas 0,1e-2,-1e-2] [--jobs 2]
"""
from __future__ import annotations

import argparse
import dataclasses
import json
import multiprocessing as mp
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from machine import machine  # noqa: E402

from hoist_estimator.diagnosis.cases import draw_case, simulate_case  # noqa: E402
from hoist_estimator.diagnosis.catalogue import with_effect  # noqa: E402
from hoist_estimator.diagnosis.gap import gap, spectral_gap  # noqa: E402
from hoist_estimator.diagnosis.prediction import predict_pins  # noqa: E402
from hoist_estimator.diagnosis.workflow import DiagnoseSettings, starts_at_rest  # noqa: E402
from hoist_estimator.io.config import EFFECT_NAMES, Config, load_config  # noqa: E402

RESULTS = Path(__file__).resolve().parent / "results"
CFG = load_config()
DELTAS = (1e-4, -1e-4, 1e-3, -1e-3, 1e-2, -1e-2)
#: Parameters that are choices, not magnitudes (not perturbed).
DISCRETE = ("sensor_id",)


def _twin_masses(n: int) -> list[float]:
    """Relative load-mass changes of ``n`` twins: +-1e-4, +-2e-4, ... [-]."""
    return [s * 1e-4 * (1 + k // 2) for k, s in zip(range(n), (1.0, -1.0) * n)]


def _ensemble_gap(cfg: Config, rec, split_s: float, kw: dict, twins: int) -> float:
    """Held-out gap (:func:`~hoist_estimator.diagnosis.gap.gap`) of the mean of ``twins``
    predictions of ``cfg`` whose load mass differs by :func:`_twin_masses` [-]: the first
    twin's prediction with its predicted readings replaced by the twins' mean."""
    preds = []
    for d in _twin_masses(twins):
        load = dataclasses.replace(cfg.load, mass_t=cfg.load.mass_t * (1.0 + d))
        preds.append(predict_pins(dataclasses.replace(cfg, load=load), rec, **kw)
                     .segment(split_s, None))
    traces = tuple(
        dataclasses.replace(tr, model_pin_force_N=np.mean(
            [np.asarray(p.traces[k].model_pin_force_N, dtype=float) for p in preds], axis=0))
        for k, tr in enumerate(preds[0].traces))
    return gap(cfg, dataclasses.replace(preds[0], traces=traces)).gap


def _perturbed(truth: dict, delta: float) -> dict:
    """The hidden effect's parameters, each magnitude times ``1 + delta``."""
    return {k: (x if k in DISCRETE else x * (1.0 + delta)) for k, x in truth.items()}


def _one(job) -> dict:
    effect, seed, twins, ens_deltas, fitted = job
    case = draw_case(CFG, (effect,), seed)
    rec, base = simulate_case(CFG, case)
    rec = rec.without_truth()  # what a vessel records: no /truth topics, no draw in the metadata
    rec.meta = {}
    kw = {"settle_s": 0.0} if starts_at_rest(rec) else {}
    p = predict_pins(base, rec, **kw)
    split = p.t_start_s + (1.0 - DiagnoseSettings().holdout_fraction) * (p.t_end_s - p.t_start_s)
    truth = case.values[effect]
    held0 = p.segment(split, None)
    oracle, spectral = {}, {"baseline": spectral_gap(base, held0)}
    for d in (0.0, *DELTAS):
        c = with_effect(base, effect, _perturbed(truth, d))
        held = predict_pins(c, rec, **kw).segment(split, None)
        if d:
            oracle[f"{d:+.0e}"] = gap(c, held).gap
        spectral[f"{d:+.0e}"] = spectral_gap(c, held)
    if fitted is not None:  # the diagnosis study's final model (this effect, fitted values)
        c = with_effect(base, effect, fitted)
        spectral["diagnosis"] = spectral_gap(c, predict_pins(c, rec, **kw).segment(split, None))
    ens = {f"{d:+.0e}": _ensemble_gap(with_effect(base, effect, _perturbed(truth, d)), rec,
                                      split, kw, twins) for d in ens_deltas}
    return {"effect": effect, "seed": seed, "case": case.describe(), "values": dict(truth),
            "baseline": gap(base, held0).gap, "oracle": oracle,
            "baseline_ensemble": _ensemble_gap(base, rec, split, kw, twins),
            "oracle_ensemble": ens, "spectral": spectral}


def _tool_results() -> dict[tuple[str, int], dict]:
    """The diagnosis study's cases with one hidden effect, by (effect, seed) (the free-hanging
    or quay groups named after the effect, not ``*_ops``)."""
    out = {}
    for f in sorted(RESULTS.glob("diagnosis_study*.json")):
        for c in json.loads(f.read_text()).get("cases", []):
            if len(c["hidden"]) == 1 and c["group"] == c["hidden"][0]:
                out[(c["group"], c["seed"])] = c
    return out


def _fitted(case: dict | None, effect: str) -> dict | None:
    """The parameters the diagnosis study fitted for ``effect`` in ``case``, None if it was
    not run or did not name the effect."""
    return None if case is None else case.get("params", {}).get(effect)


def _shrink(before: float, after: float) -> float:
    return 1.0 - after / before if before > 0 else 0.0


def _ens_key(r: dict) -> str:
    """The ensemble the cases are sorted by: delta 0 if run, else the first."""
    return "+0e+00" if "+0e+00" in r["ens_shrink"] else next(iter(r["ens_shrink"]))


def _plot(rows: list[dict], path: Path) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    effects = list(dict.fromkeys(r["effect"] for r in rows))
    fig, axes = plt.subplots(len(effects), 1, figsize=(9, 3.4 * len(effects)), squeeze=False)
    for ax, eff in zip(axes[:, 0], effects):
        sel = sorted((r for r in rows if r["effect"] == eff),
                     key=lambda r: r["ens_shrink"][_ens_key(r)])
        x = np.arange(len(sel))
        single = np.array([list(r["oracle_shrink"].values()) for r in sel])
        ens = np.array([list(r["ens_shrink"].values()) for r in sel])
        ax.vlines(x - 0.15, single.min(axis=1), single.max(axis=1), color="0.7", lw=3,
                  label="oracle, single run (range over delta)")
        ax.vlines(x + 0.15, ens.min(axis=1), ens.max(axis=1), color="tab:blue", lw=1.5,
                  label="oracle, ensemble mean (range over delta)")
        ax.plot(x + 0.15, [r["ens_shrink"][_ens_key(r)] for r in sel], "o", color="tab:blue",
                ms=4, label=f"oracle, ensemble mean, delta {_ens_key(sel[0])}")
        tool = [(i, r["tool_shrink"]) for i, r in enumerate(sel) if r["tool_shrink"] is not None]
        if tool:
            ax.plot(*zip(*tool), "x", color="tab:red", ms=8, label="diagnosis (study)")
        spec = [(i, r["spectral_shrink"]["diagnosis"]) for i, r in enumerate(sel)
                if "diagnosis" in r["spectral_shrink"]]
        if spec:
            ax.plot(*zip(*spec), "^", color="tab:green", ms=5, mfc="none",
                    label="diagnosis (study), spectral gap shrink")
        ax.axhline(0.5, color="k", ls="--", lw=1)
        ax.set_ylim(min(-0.1, float(min(single.min(), ens.min())) - 0.05), 1.05)
        ax.set_xticks(x, [str(r["seed"]) for r in sel], rotation=90, fontsize=7)
        ax.set_ylabel("held-out gap shrink [-]")
        ax.set_title(f"{eff}: how far a model with the true parameters shrinks the gap "
                     "(dashed: the issue's 50 %)", fontsize=10)
        ax.legend(fontsize=7, loc="lower right")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _deltas(text: str) -> list[float]:
    return [float(v) for v in text.split(",") if v.strip()]


def main() -> int:
    ap = argparse.ArgumentParser(
        description=__doc__.splitlines()[0],
        epilog="Example (the wire-damping cases of the README's study, about 25 min on 2 "
               "cores): --effects wire_damping --first-seeds 1000,2000,3000,4000 --twins 8 "
               "--ensemble-deltas 0,1e-2,-1e-2,3e-2,-3e-2")
    ap.add_argument("--effects", default="wire_damping",
                    help=f"comma-separated hidden effects (of {', '.join(EFFECT_NAMES)})")
    ap.add_argument("--first-seeds", default="1000,2000",
                    help="comma-separated first seeds of the batches (the study's --first-seed)")
    ap.add_argument("--seeds", type=int, default=10, help="cases per batch")
    ap.add_argument("--twins", type=int, default=4, help="predictions in an ensemble mean")
    ap.add_argument("--ensemble-deltas", default="0,1e-2,-1e-2",
                    help="comma-separated relative errors of the true parameters in the "
                         "oracle's ensembles")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--name", default="oracle_gap",
                    help="results file name (benchmarks/results/NAME.json, .md and .png)")
    args = ap.parse_args()
    effects = [e.strip() for e in args.effects.split(",") if e.strip()]
    bad = [e for e in effects if e not in EFFECT_NAMES]
    if bad or not effects:
        ap.error(f"unknown effect(s) {', '.join(bad) or '(none given)'}; known: "
                 f"{', '.join(EFFECT_NAMES)}")
    try:
        firsts = [int(s) for s in args.first_seeds.split(",") if s.strip()]
        ens_deltas = _deltas(args.ensemble_deltas)
    except ValueError:
        ap.error("--first-seeds must be integers and --ensemble-deltas numbers, separated by "
                 "commas")
    if args.seeds < 1 or args.twins < 2 or not firsts or not ens_deltas:
        ap.error("--seeds must be >= 1, --twins >= 2, --first-seeds and --ensemble-deltas not "
                 "empty")
    tool = _tool_results()
    jobs = [(e, f + k, args.twins, ens_deltas, _fitted(tool.get((e, f + k)), e))
            for e in effects for f in firsts for k in range(args.seeds)]
    t0 = time.perf_counter()
    rows = []
    with mp.get_context("fork").Pool(args.jobs) as pool:
        for i, r in enumerate(pool.imap_unordered(_one, jobs), 1):
            r["oracle_shrink"] = {d: _shrink(r["baseline"], g) for d, g in r["oracle"].items()}
            r["ens_shrink"] = {d: _shrink(r["baseline_ensemble"], g)
                               for d, g in r["oracle_ensemble"].items()}
            t = tool.get((r["effect"], r["seed"]))
            r["tool_shrink"] = None if t is None else _shrink(t["gap_before"], t["gap_after"])
            r["tool_named"] = None if t is None else t["identified"] == [r["effect"]]
            sp = r["spectral"]
            r["spectral_shrink"] = {k: _shrink(sp["baseline"], g) for k, g in sp.items()
                                    if k != "baseline"}
            rows.append(r)
            print(f"[{i}/{len(jobs)} {time.perf_counter() - t0:5.0f} s] {r['case']}: baseline "
                  f"{r['baseline']:.3f}, oracle "
                  + " ".join(f"{g:.3f}" for g in r["oracle"].values())
                  + f"; ensembles {r['baseline_ensemble']:.3f} -> "
                  + " ".join(f"{g:.3f}" for g in r["oracle_ensemble"].values())
                  + f"; spectral {r['spectral']['baseline']:.3f} -> "
                  + " ".join(f"{k} {g:.3f}" for k, g in r["spectral"].items()
                             if k != "baseline"), flush=True)
    wall = time.perf_counter() - t0
    rows.sort(key=lambda r: (r["effect"], r["seed"]))
    single_keys = [f"{d:+.0e}" for d in DELTAS]
    ens_keys = [f"{d:+.0e}" for d in ens_deltas]
    spectral_keys = ["+0e+00", *single_keys]
    per = {}
    for eff in effects:
        sel = [r for r in rows if r["effect"] == eff]
        ran = [r for r in sel if r["tool_shrink"] is not None]
        per[eff] = {
            "cases": len(sel),
            "oracle_halved": {d: sum(r["oracle_shrink"][d] >= 0.5 for r in sel)
                              for d in single_keys},
            "ensemble_oracle_halved": {d: sum(r["ens_shrink"][d] >= 0.5 for r in sel)
                                       for d in ens_keys},
            "tool_cases": len(ran),
            "tool_named_and_halved": sum(bool(r["tool_named"]) and r["tool_shrink"] >= 0.5
                                         for r in ran),
            "spectral_halved": {k: sum(r["spectral_shrink"].get(k, 0.0) >= 0.5 for r in sel)
                                for k in spectral_keys},
            "tool_named_and_spectral_halved": sum(
                bool(r["tool_named"]) and r["spectral_shrink"].get("diagnosis", 0.0) >= 0.5
                for r in ran)}
    out = {"machine": machine(), "first_seeds": firsts, "seeds": args.seeds,
           "twins": args.twins, "twin_mass_changes": _twin_masses(args.twins),
           "ensemble_deltas": ens_deltas, "wall_s": wall, "per_effect": per, "cases": rows}
    RESULTS.mkdir(exist_ok=True)
    (RESULTS / f"{args.name}.json").write_text(json.dumps(out, indent=1) + "\n")
    _plot(rows, RESULTS / f"{args.name}.png")
    n_col = len(single_keys) + len(ens_keys)
    lines = [f"Oracle study: the held-out gap of the baseline against models with the hidden "
             f"effect's true parameters x (1 + delta); seeds "
             + ", ".join(f"{f}-{f + args.seeds - 1}" for f in firsts)
             + f"; ensemble means of {args.twins} twins (load mass x (1 + d), d = "
             + ", ".join(f"{d:+.0e}" for d in _twin_masses(args.twins))
             + f"); {machine()['cpu_model']}, {args.jobs} jobs, {wall / 60:.1f} min.", "",
             "Cases whose gap halves (shrink >= 50 %), by the oracle's delta:", "",
             "| hidden | cases | diagnosis (study): named and -50 % | "
             + " | ".join(f"single {d}" for d in single_keys) + " | "
             + " | ".join(f"ensemble {d}" for d in ens_keys) + " |",
             "|---" * (n_col + 3) + "|"]
    for eff, p in per.items():
        tool_s = (f"{p['tool_named_and_halved']}/{p['tool_cases']}" if p["tool_cases"]
                  else "-")
        lines.append(f"| {eff} | {p['cases']} | {tool_s} | "
                     + " | ".join(str(p["oracle_halved"][d]) for d in single_keys) + " | "
                     + " | ".join(str(p["ensemble_oracle_halved"][d]) for d in ens_keys) + " |")
    lines += ["", "Cases whose *spectral* gap (the pins' PSDs, blind to the stick-slip's phase) "
              "halves: the diagnosis study's fitted model, and the oracle by delta:", "",
              "| hidden | cases | diagnosis: named and spectral -50 % | "
              + " | ".join(f"single {d}" for d in spectral_keys) + " |",
              "|---" * (len(spectral_keys) + 3) + "|"]
    for eff, p in per.items():
        tool_s = (f"{p['tool_named_and_spectral_halved']}/{p['tool_cases']}"
                  if p["tool_cases"] else "-")
        lines.append(f"| {eff} | {p['cases']} | {tool_s} | "
                     + " | ".join(str(p["spectral_halved"][d]) for d in spectral_keys) + " |")
    lines += ["", "Cases where an oracle does not halve the gap (shrinks; spectral: the "
              "diagnosis's fitted model's spectral gap shrink):", "",
              "| case | baseline gap | diagnosis | diagnosis, spectral | "
              + " | ".join(f"single {d}" for d in single_keys) + " | "
              + " | ".join(f"ensemble {d}" for d in ens_keys) + " |",
              "|---" * (n_col + 4) + "|"]
    for r in rows:
        if min(r["oracle_shrink"].values()) >= 0.5 and min(r["ens_shrink"].values()) >= 0.5:
            continue
        tool_s = ("-" if r["tool_shrink"] is None else
                  f"{100 * r['tool_shrink']:.0f} %" + ("" if r["tool_named"] else " (not named)"))
        spec = r["spectral_shrink"].get("diagnosis")
        spec_s = "-" if spec is None else f"{100 * spec:.0f} %"
        lines.append(f"| {r['case']} | {r['baseline']:.3f} | {tool_s} | {spec_s} | "
                     + " | ".join(f"{100 * r['oracle_shrink'][d]:.0f} %" for d in single_keys)
                     + " | "
                     + " | ".join(f"{100 * r['ens_shrink'][d]:.0f} %" for d in ens_keys) + " |")
    (RESULTS / f"{args.name}.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    sys.exit(main())
