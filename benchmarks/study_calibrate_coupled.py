"""Study: would `calibrate` fit mu_kin better with the waves in its model?

`calibrate` fits mu_kin by replaying the recorded winch operations through the reeving model
with the vessel at rest (``estimation/friction_fit.calibrate_crane``), mu_stat / mu_kin held
at the config's ratio. Where the crane's ratio is far from the config's, the fit misses by
10-26 % (``results/calibrate_range.md``). This study asks whether the missing waves or the
missing mu_stat are the cause, and how well any step fit could do: the same bags as the
calibrate study (``study_calibrate_range.draw``: 20 min ``crane_ops`` dual lifts, the fit
bag), the steps measured as `calibrate` measures them (``measure_steps``, both pins of both
cranes), and the model's steps from the coupled model run on the bag's own measured vessel
motion and winch payouts (``diagnosis.prediction.predict_pins``: the waves the crane saw),
on a grid of mu_kin (0.8-1.25 x the truth's) and mu_stat / mu_kin (the config's and the
truth's). Each grid point's RMS step misfit [percentage points] is reported; if the truth's
own friction is not the smallest, no step fit with this model can find it.

    .venv/bin/python benchmarks/study_calibrate_coupled.py --cases 6 --jobs 2

Writes ``benchmarks/results/calibrate_coupled.json`` and ``.md`` (``_seeds<N>`` for another
``--first-seed``).
"""
from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from seed_studies import run_cases, study_arguments, write_study  # noqa: E402
from study_calibrate_range import draw, lift_bag, truth  # noqa: E402  (the calibrate study's)

#: mu_kin of the grid as multiples of the truth's [-]
K_GRID = (0.8, 0.9, 1.0, 1.1, 1.25)


def run_case(case: dict) -> dict:
    from hoist_estimator.diagnosis.catalogue import set_effect_params
    from hoist_estimator.diagnosis.wave_fit import model_config, model_steps
    from hoist_estimator.estimation.friction_fit import calibrate_crane

    t0 = time.perf_counter()
    cfg, _, mk, ms, _ = truth(case)
    f = cfg.effects.sheave_friction
    rec = lift_bag(case, case["hs_fit_m"], case["seed"]).without_truth()
    cranes = [c for c in rec.cranes if c in cfg.cranes]
    cals = {c: calibrate_crane(cfg, rec, c) for c in cranes}  # the no-wave fit, as shipped
    measured = {(c, s.operation, s.sensor_id): s.percent
                for c, cal in cals.items() for s in cal.steps}
    # the model's load as `calibrate --waves` reads it from the pins
    base = model_config(cfg, cals.values())
    ops = {c: cal.operations for c, cal in cals.items()}
    ratios = {"config": f.mu_stat / f.mu_kin, "truth": ms / mk}
    grid = []
    for rname, ratio in ratios.items():
        for k in K_GRID:
            model_cfg = set_effect_params(base, "sheave_friction", mu_kin=k * mk,
                                          mu_stat=k * mk * ratio)
            got = model_steps(model_cfg, rec, None, ops)
            d = np.asarray([v - measured[key] for key, v in got.items() if key in measured])
            grid.append({"ratio": rname, "k": k, "steps": int(d.size),
                         "rms_misfit_pp": float(np.sqrt(np.mean(d ** 2))),
                         "mean_misfit_pp": float(np.mean(d))})
    load_t = sum(cal.load_N for cal in cals.values()) / cfg.gravity_m_per_s2 / 1000.0
    return dict(case, mu_kin_truth=mk, mu_stat_truth=ms, load_pins_t=load_t,
                ratio_config=ratios["config"], ratio_truth=ratios["truth"],
                calibrate_error={c: cal.mu_kin / mk - 1.0 for c, cal in cals.items()},
                mean_step_pp=float(np.mean([abs(v) for v in measured.values()])),
                grid=grid, seconds=time.perf_counter() - t0)


def summarise(results: list[dict]) -> str:
    rows = ["| seed | mu_kin x | mu_stat/mu_kin x config | Hs [m] | mean step [%] | calibrate "
            "(no waves) error ps / sb | misfit at the truth [pp] | smallest misfit [pp] at "
            "(mu_kin / truth's, ratio) | best at the config's ratio: mu_kin error |",
            "|---|---|---|---|---|---|---|---|---|"]
    at_truth_best = 0
    for r in results:
        g = r["grid"]
        truth = next(x for x in g if x["ratio"] == "truth" and x["k"] == 1.0)
        best = min(g, key=lambda x: x["rms_misfit_pp"])
        best_cfg = min((x for x in g if x["ratio"] == "config"),
                       key=lambda x: x["rms_misfit_pp"])
        at_truth_best += best is truth
        cal = " / ".join(f"{100 * r['calibrate_error'][c]:+.1f} %"
                         for c in sorted(r["calibrate_error"]))
        rows.append(f"| {r['seed']} | {r['k_kin']:.2f} | "
                    f"{r['ratio_truth'] / r['ratio_config']:.2f} | {r['hs_fit_m']:.1f} | "
                    f"{r['mean_step_pp']:.2f} | {cal} | {truth['rms_misfit_pp']:.3f} | "
                    f"{best['rms_misfit_pp']:.3f} at ({best['k']:.2f}, {best['ratio']}) | "
                    f"{100 * (best_cfg['k'] - 1.0):+.0f} % |")
    rows.append(f"\nThe truth's own friction has the smallest step misfit in {at_truth_best} of "
                f"{len(results)} cases. Grid: mu_kin {', '.join(f'{k:g}' for k in K_GRID)} x "
                f"the truth's, mu_stat / mu_kin the config's or the truth's.")
    return "\n".join(rows) + "\n"


def main(argv=None) -> int:
    a = study_arguments(__doc__, 6000, 6).parse_args(argv)
    cases = [draw(a.first_seed + i) for i in range(a.cases)]
    results, seconds = run_cases(run_case, cases, a.jobs)
    name = "calibrate_coupled" + ("" if a.first_seed == 6000 else f"_seeds{a.first_seed}")
    write_study(name, "calibrate's step fit with the waves in the model", results,
                summarise(results), a.first_seed, seconds)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
