"""Study: `calibrate` across the friction range, and `replay` with the file it writes.

Random cases from the friction-learning study's range: mu_kin and mu_stat each x0.4-2.5 of
the config's (independently; mu_stat at least mu_kin), Hs 0.5-3 m, Tp 8-12 s, dual-lift
``crane_ops`` bags (hoists and lowers of 1 m per winch every 60 s) of 20 min, load
3000-10000 t. Per case two bags of the same crane (the truth's friction and load) with other
seeds and sea states: the first is calibrated (``calibrate_crane`` per crane, the fit
``calibrate --params-out`` runs), the second replayed three ways: on the default config
(learning from scratch), from the calibration's parameters file, and on a config with the
truth's own friction (matched: the accuracy to reach). Reports the fitted mu_kin against the
truth's and the three hook-load RMS errors after the first 300 s. ``--waves`` refits the
friction in the waves the crane saw (``calibrate --waves``, ``diagnosis.wave_fit``).

    .venv/bin/python benchmarks/study_calibrate_range.py --cases 6 --jobs 2 [--waves]

Writes ``benchmarks/results/calibrate_range.json`` and ``.md`` (``calibrate_range_waves.*``
with ``--waves``, ``_seeds<N>`` for another ``--first-seed``).
"""
from __future__ import annotations

import dataclasses
import math
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from seed_studies import run_cases, study_arguments, write_study  # noqa: E402


def draw(seed: int) -> dict:
    rng = np.random.default_rng(seed)
    return {"seed": seed, "k_kin": float(np.exp(rng.uniform(math.log(0.4), math.log(2.5)))),
            "k_stat": float(np.exp(rng.uniform(math.log(0.4), math.log(2.5)))),
            "hs_fit_m": float(rng.uniform(0.5, 3.0)), "hs_test_m": float(rng.uniform(0.5, 3.0)),
            "tp_s": float(rng.uniform(8.0, 12.0)), "load_t": float(rng.uniform(3000.0, 10000.0))}


def _rms_percent(res, rec, crane: str) -> float:
    est = res.estimates[crane]
    tr = rec.truth_of(crane)
    t = est["t_s"]
    h = np.interp(t, tr.t_s, tr.hook_load_N)
    late = t > t[0] + 300.0
    return float(100.0 * np.sqrt(np.mean((est["hook_load_N"][late] - h[late]) ** 2))
                 / np.mean(h[late]))


def truth(case: dict):
    """(default config, the truth's config with the case's load, mu_kin, mu_stat, the truth's
    FrictionParameters) of a case."""
    from hoist_estimator.io.config import load_config
    from hoist_estimator.models import friction_parameters

    cfg = load_config()
    f = cfg.effects.sheave_friction
    mk = f.mu_kin * case["k_kin"]
    ms = max(f.mu_stat * case["k_stat"], mk)
    truth_cfg = dataclasses.replace(cfg, load=dataclasses.replace(
        cfg.load, mass_t=case["load_t"] - cfg.load.rigging_mass_t))
    return cfg, truth_cfg, mk, ms, friction_parameters(cfg, mu_kin=mk, mu_stat=ms)


def lift_bag(case: dict, hs_m: float, seed: int):
    """The case's 20 min ``crane_ops`` dual lift in a sea of ``hs_m`` [m] (with /truth)."""
    from hoist_estimator.simulation.scenarios import LiftScenario, SeaState, simulate_lift

    _, truth_cfg, _, _, fr = truth(case)
    sc = LiftScenario("crane_ops", 1200.0, SeaState(hs_m, case["tp_s"]), seed=seed, friction=fr)
    return simulate_lift(truth_cfg, sc)[0]


def run_case(case: dict, waves: bool = False) -> dict:
    from hoist_estimator.diagnosis.catalogue import set_effect_params
    from hoist_estimator.diagnosis.wave_fit import fit_with_waves
    from hoist_estimator.estimation.friction_fit import calibrate_crane, calibration_parameters
    from hoist_estimator.estimation.replay import replay

    cfg, _, mk, ms, _ = truth(case)
    t0 = time.perf_counter()
    fit_rec = lift_bag(case, case["hs_fit_m"], case["seed"])
    test_rec = lift_bag(case, case["hs_test_m"], case["seed"] + 50_000)
    cals = [calibrate_crane(cfg, fit_rec.without_truth(), c) for c in fit_rec.cranes
            if c in cfg.cranes]
    if waves:
        cals = fit_with_waves(cfg, fit_rec.without_truth(), cals)
    params = calibration_parameters(cals)
    matched_cfg = set_effect_params(cfg, "sheave_friction", mu_kin=mk, mu_stat=ms)
    scratch = replay(cfg, test_rec.without_truth())
    from_file = replay(cfg, test_rec.without_truth(), learned=params)
    matched = replay(matched_cfg, test_rec.without_truth())
    out = dict(case, mu_kin_truth=mk, mu_stat_truth=ms, seconds=time.perf_counter() - t0,
               cranes={})
    for cal in cals:
        c = cal.crane
        out["cranes"][c] = {
            "mu_kin_fit": cal.mu_kin, "mu_kin_error": cal.mu_kin / mk - 1.0,
            "log_sigma": params.friction[c].log_sigma if c in params.friction else None,
            "rms_scratch_percent": _rms_percent(scratch, test_rec, c),
            "rms_file_percent": _rms_percent(from_file, test_rec, c),
            "rms_matched_percent": _rms_percent(matched, test_rec, c)}
    return out


def summarise(results: list[dict]) -> str:
    rows = ["| seed | crane | mu_kin x | mu_stat/mu_kin x config | Hs fit / test [m] | fitted "
            "mu_kin error | RMS from scratch [%] | RMS from the file [%] | RMS matched "
            "friction [%] |", "|---|---|---|---|---|---|---|---|---|"]
    errs, file_over = [], []
    for r in results:
        ratio = (r["mu_stat_truth"] / r["mu_kin_truth"]) / 2.0
        for c, v in r["cranes"].items():
            errs.append(abs(v["mu_kin_error"]))
            file_over.append(v["rms_file_percent"] / v["rms_matched_percent"])
            rows.append(f"| {r['seed']} | {c} | {r['k_kin']:.2f} | {ratio:.2f} | "
                        f"{r['hs_fit_m']:.1f} / {r['hs_test_m']:.1f} | "
                        f"{100 * v['mu_kin_error']:+.1f} % | {v['rms_scratch_percent']:.2f} | "
                        f"{v['rms_file_percent']:.2f} | {v['rms_matched_percent']:.2f} |")
    within = sum(e <= 0.10 for e in errs)
    rows.append(f"\nFitted mu_kin within 10 % of the truth's: {within} of {len(errs)} cranes. "
                f"RMS from the file over RMS with the matched friction: "
                f"{min(file_over):.2f}-{max(file_over):.2f} (median "
                f"{float(np.median(file_over)):.2f}).")
    return "\n".join(rows) + "\n"


def main(argv=None) -> int:
    ap = study_arguments(__doc__, 6000, 6)
    ap.add_argument("--waves", action="store_true",
                    help="refit the friction in the waves the crane saw (calibrate --waves)")
    a = ap.parse_args(argv)
    cases = [draw(a.first_seed + i) for i in range(a.cases)]
    results, seconds = run_cases(run_case, cases, a.jobs, [a.waves] * len(cases))
    name = ("calibrate_range" + ("_waves" if a.waves else "")
            + ("" if a.first_seed == 6000 else f"_seeds{a.first_seed}"))
    write_study(name, f"calibrate{' --waves' if a.waves else ''} across the friction range",
                results, summarise(results), a.first_seed, seconds)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
