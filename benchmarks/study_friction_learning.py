"""Study: the estimator on cranes whose friction is not the config's (coupled model, waves).

Random cases from the documented range: mu_kin and mu_stat each x0.4-2.5 of the config's
(independently; mu_stat at least mu_kin), Hs 0.5-3 m, Tp 8-12 s, dual-lift bags of 20-30 min,
load 3000-10000 t, ``crane_ops`` (free hanging, hoists and lowers of 1 m per winch every
60 s) or with ``--scenarios crane_ops,full_lift`` either of them drawn per case (``full_lift``:
the load on the barge, lift-off under a long hoist, free hanging with operations, set-down;
its load within 5 % of the config's, the planned one). The truth runs the coupled model with those
factors and load; the estimator runs on the default config (its friction, its load) and
learns. Per case and crane it reports the learned friction, the static error 40 s after each
operation from the fourth on, the hook-load RMS error after the first 300 s against plc_load
and against an oracle constant C_f fitted on the whole record, the 2-sigma coverage from the
start, and the alarms raised; an alarm the truth also calls for (DAF_EXCEEDED where the true
hook load's amplification over the same window passes the design value, SLACK_WIRE where a
true fall tension, the smallest of the crane's reeving, falls below 1.2 x the slack limit
within 2 s) is marked "(true)", any other is a false alarm. The JSON has two more per crane:
for a full lift, the RMS error left if it were 0 from 40 s after the first lower that follows
the lift-off (``rms_bound_first_lower_percent``: what a learner exact from the first operation
that tells it the friction could reach); and the pins' wave-band fluctuation over the model's
(``wave_band_ratio``, see ``_wave_band_ratio``) beside the crane's mu_stat over the model's
(``mu_stat_mismatch``), the signature a learner of mu_stat in waves would have to read.

    .venv/bin/python benchmarks/study_friction_learning.py --cases 12 --jobs 2
    .venv/bin/python benchmarks/study_friction_learning.py --cases 12 --first-seed 6000 \
        --scenarios crane_ops,full_lift --name friction_learning_full_lift
    .venv/bin/python benchmarks/study_friction_learning.py --cases 12 --first-seed 6000 \
        --scenarios crane_ops,full_lift --prior previous --name friction_learning_prior

``--barge-operations``: each full lift also lowers and hoists its hooks by 1 m while the
load still rests on the barge (the hooks brought down to the rigging, the slack taken up):
operations the estimator must not learn the friction from, as their light, swinging load
leaves levels set by the sea and the static friction as much as by mu_kin.

``--prior previous``: the estimator starts each bag from the parameters it learned on an
earlier bag of the same cranes (a 20 min ``crane_ops`` lift in the same sea, another seed,
the default config's load), as the node does after its first lift on a vessel.

``--prior truth`` and ``--prior truth_mu_kin`` are oracles: the estimator's config has the
crane's own friction, both factors (``truth``) or its mu_kin with mu_stat at the config's
ratio to it (``truth_mu_kin``: what an estimator that knew mu_kin exactly and nothing of
mu_stat could do), and it learns from there as from the config. They bound what learning
mu_kin alone, or both factors, can reach on the same bags. ``--prior truth_fixed`` has both
factors, known exactly and held (a 1-sigma of 1e-4 in ln k, no drift, no widening): each
operation is judged as the learner judges it, but k stays the truth's; what a learner that had
converged on the crane's two factors could do.

Writes ``benchmarks/results/friction_learning.json`` and ``.md``.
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


def draw(seed: int, scenarios: tuple[str, ...] = ("crane_ops",)) -> dict:
    rng = np.random.default_rng(seed)
    case = {"seed": seed, "k_kin": float(np.exp(rng.uniform(math.log(0.4), math.log(2.5)))),
            "k_stat": float(np.exp(rng.uniform(math.log(0.4), math.log(2.5)))),
            "hs_m": float(rng.uniform(0.5, 3.0)), "tp_s": float(rng.uniform(8.0, 12.0)),
            "duration_s": float(rng.choice([1200.0, 1500.0, 1800.0])),
            "load_t": float(rng.uniform(3000.0, 10000.0))}
    case["scenario"] = str(scenarios[int(rng.integers(len(scenarios)))])
    if case["scenario"] != "crane_ops":
        from hoist_estimator.io.config import load_config
        cfg = load_config()
        # the planned lift's load, as weighed: within 5 % of the config's
        case["load_t"] = ((cfg.load.mass_t + cfg.load.rigging_mass_t)
                          * float(rng.uniform(0.95, 1.05)))
    return case


def _true_alarm(a, tr, cfg, min_fall) -> bool:
    """Whether the truth calls for alarm event ``a`` too (see module docstring);
    ``min_fall``: (times [s], the crane's smallest fall tension [N])."""
    t = tr.t_s
    if a.code == "DAF_EXCEEDED":
        m = (t >= a.t_s - cfg.alarms.daf_window_s) & (t <= a.t_s)
        ok = m & (tr.static_load_N > 0)
        return bool(ok.any() and np.max(tr.hook_load_N[ok] / tr.static_load_N[ok])
                    > cfg.alarms.daf_design - 0.02)
    if a.code == "SLACK_WIRE":
        tf, lowest = min_fall
        m = np.abs(tf - a.t_s) <= 2.0
        return bool(m.any() and np.min(lowest[m]) < 1.2 * cfg.alarms.slack_min_tension_N)
    return False


def _operations(rec) -> list:
    """The recording's winch operations (``meta["operations"]``: start [s], payout per winch
    [m], speed [m/s]) as :class:`WinchOperation`, with the speed ramps the scenarios give
    them (their ends, ``t_end_s``, include the ramps)."""
    from hoist_estimator.simulation.schedule import WinchOperation
    return [WinchOperation(float(t0), float(p), float(v))
            for t0, p, v in rec.meta.get("operations", [])]


def _wave_band_ratio(est: dict, rec, late: np.ndarray, phases: dict) -> tuple[float, float]:
    """The pins' wave-band fluctuation over the model's, free hanging with the winches idle
    (20 s after an operation on, after the first 300 s, outside the lift-off and set-down):
    the 1-sigma of the pins' sum in hook-load terms (``plc_load_N``, its constant C_f 1) and
    of the model's pins (that less ``model_residual_N``), both band-passed to 4-20 s periods
    [-]; and the model's 1-sigma [kN]. The model runs with mu_stat at the config's ratio to
    the learned mu_kin: a crane whose sheaves hold more (mu_stat higher) shows less."""
    from scipy.signal import butter, sosfiltfilt
    t = est["t_s"]
    meas = est["plc_load_N"]
    model = meas - est["model_residual_N"]
    ok = np.isfinite(meas) & np.isfinite(model)
    if ok.sum() < 1000:
        return float("nan"), float("nan")
    dt = float(np.median(np.diff(t)))
    sos = butter(2, [1.0 / 20.0, 1.0 / 4.0], btype="band", fs=1.0 / dt, output="sos")
    fill = lambda x: np.interp(t, t[ok], x[ok])  # noqa: E731
    bm, bo = sosfiltfilt(sos, fill(meas)), sosfiltfilt(sos, fill(model))
    use = late & ok & (est["winch_mode"] == 0)
    ends = [op.t_end_s for op in _operations(rec)]
    for e in ends:
        use &= ~((t >= e) & (t < e + 20.0))
    for a, b in (phases.get("transfer"), phases.get("set_down")) if "transfer" in phases else ():
        use &= ~((t >= a - 20.0) & (t <= b + 20.0))
    if use.sum() < 600:
        return float("nan"), float("nan")
    so = float(np.std(bo[use]))
    return (float(np.std(bm[use]) / so) if so > 0 else float("nan")), so / 1e3


def run_case(case: dict) -> dict:
    from hoist_estimator.estimation.estimator import EstimatorSettings
    from hoist_estimator.estimation.friction_learning import FrictionLearningSettings
    from hoist_estimator.estimation.replay import replay, static_errors_after_operations
    from hoist_estimator.io.config import load_config
    from hoist_estimator.models import friction_parameters
    from hoist_estimator.simulation.scenarios import LiftScenario, SeaState, simulate_lift

    cfg = load_config()
    f = cfg.effects.sheave_friction
    mk = f.mu_kin * case["k_kin"]
    ms = max(f.mu_stat * case["k_stat"], mk)
    truth_cfg = dataclasses.replace(cfg, load=dataclasses.replace(
        cfg.load, mass_t=case["load_t"] - cfg.load.rigging_mass_t))
    scenario = case.get("scenario", "crane_ops")
    sc = LiftScenario(scenario, case["duration_s"], SeaState(case["hs_m"], case["tp_s"]),
                      seed=case["seed"], friction=friction_parameters(cfg, mu_kin=mk, mu_stat=ms),
                      barge_operations=bool(case.get("barge_operations"))
                      and scenario == "full_lift")
    t0 = time.perf_counter()
    learned, prior = None, {}
    if case.get("prior") == "previous":
        # an earlier lift of the same cranes: what the estimator learned there
        before = dataclasses.replace(sc, name="crane_ops", duration_s=1200.0,
                                     seed=case["seed"] + 100000)
        rec0, _ = simulate_lift(cfg, before)
        learned = replay(cfg, rec0.without_truth()).estimator.learned_parameters("previous lift")
        prior = {c: learned.friction[c].mu_kin / mk - 1.0 for c in learned.friction}
    rec, run = simulate_lift(truth_cfg, sc)
    t1 = time.perf_counter()
    est_cfg = cfg
    settings = EstimatorSettings()
    if case.get("prior") in ("truth", "truth_mu_kin", "truth_fixed"):
        # an oracle: the estimator's config has the crane's friction (both factors, or
        # mu_kin with mu_stat at the config's ratio to it)
        est_ms = (max(f.mu_stat * case["k_kin"], mk) if case["prior"] == "truth_mu_kin"
                  else ms)
        est_cfg = dataclasses.replace(cfg, effects=dataclasses.replace(
            cfg.effects, sheave_friction=dataclasses.replace(f, mu_kin=mk, mu_stat=est_ms)))
    if case.get("prior") == "truth_fixed":
        # the crane's friction, known exactly and held: each operation is still judged
        # (friction the model does not reproduce, or a load change) as the learner judges
        # it, but k does not move from the truth
        settings = dataclasses.replace(settings, friction=FrictionLearningSettings(
            prior_log_sigma=1e-4, drift_log_sigma=0.0, widen_on_gate=False))
    res = replay(est_cfg, rec.without_truth(), learned=learned, settings=settings)
    t2 = time.perf_counter()
    out = dict(case, mu_kin_truth=mk, mu_stat_truth=ms, replay_s=t2 - t1, simulate_s=t1 - t0,
               prior_mu_kin_error=prior, cranes={})
    rms = lambda x: float(np.sqrt(np.mean(x ** 2)))  # noqa: E731
    for c, est in res.estimates.items():
        tr = rec.truth_of(c)
        min_fall = (run.t_s, run.min_fall_tension_N[:, run.crane_names.index(c)])
        t = est["t_s"]
        h = np.interp(t, tr.t_s, tr.hook_load_N)
        ok = np.isfinite(est["plc_load_N"])
        late = ok & (t > t[0] + 300.0)
        block = cfg.cranes[c].block_mass_kg * cfg.gravity_m_per_s2
        raw = est["plc_load_N"] + block
        a = float(np.sum(raw[ok] * (h[ok] + block)) / np.sum(raw[ok] ** 2))
        ops = static_errors_after_operations(res, rec, c)
        statics = [e for _, e in ops]
        # the operations that end a load transfer (lift-off, set-down) apart
        phases = rec.meta.get("phases_s", {})
        transfer = [(a, b + 1.0) for a, b in (phases.get("transfer"), phases.get("set_down"))
                    if a is not None] if "transfer" in phases else []
        free = [e for (t_end, e) in ops[3:] if not any(a <= t_end <= b for a, b in transfer)]
        set_down = [e for (t_end, e) in ops[3:] if any(a <= t_end <= b for a, b in transfer)]
        fl = res.estimator.friction(c)
        mean_h = float(np.mean(h[late]))
        # what the static error 40 s after the first operation that reverses the lift-off's
        # hoist (the first lower after it) and every error after it at 0 leaves: a bound
        # for a learner that reads the level through the config's friction until then
        err = est["hook_load_N"] - h
        lowers = [op.t_end_s for op in _operations(rec)
                  if "transfer" in phases and op.payout_m > 0
                  and op.t_start_s > phases["transfer"][1]]
        bound = float("nan")
        if lowers:
            zeroed = np.where(t >= lowers[0] + 40.0, 0.0, err)
            bound = 100 * rms(zeroed[late]) / mean_h
        ratio, ratio_model = _wave_band_ratio(est, rec, late, phases)
        out["cranes"][c] = {
            "scale": fl.scale, "scale_sigma": fl.log_sigma, "state": fl.state,
            "mu_kin_error": fl.mu_kin / mk - 1.0, "operations": fl.operations,
            "load_changes": fl.load_changes,
            "static_errors_after_3": statics[3:],
            "static_errors_free_hanging_after_3": free,
            "static_errors_transfer_after_3": set_down,
            "static_load_t": float(np.interp(t[-1], tr.t_s, tr.static_load_N)) / 9.81e3,
            "estimate_rms_percent": 100 * rms(est["hook_load_N"][late] - h[late]) / mean_h,
            "plc_rms_percent": 100 * rms(est["plc_load_N"][late] - h[late]) / mean_h,
            "oracle_cf_rms_percent": 100 * rms(a * raw[late] - block - h[late]) / mean_h,
            "rms_bound_first_lower_percent": bound,
            "wave_band_ratio": ratio, "wave_band_model_kN": ratio_model,
            "mu_stat_mismatch": ms / (fl.scale * f.mu_stat),
            "coverage_2sigma": float(np.mean(np.abs(est["hook_load_N"][ok] - h[ok])
                                             <= 2 * est["hook_load_sigma_N"][ok])),
            "alarms": sorted({a.code + (" (true)" if _true_alarm(a, tr, cfg, min_fall) else "")
                              for a in res.alarms if a.level > 0 and a.crane == c}),
            "false_alarms": sum(1 for a in res.alarms if a.level > 0 and a.crane == c
                                and not _true_alarm(a, tr, cfg, min_fall)),
        }
    return out


def summarise(results: list[dict]) -> str:
    rows = []
    statics, n_ok = [], 0
    for r in results:
        for c, v in r["cranes"].items():
            statics += v["static_errors_after_3"]
            rows.append(
                f"| {r['seed']} | {r.get('scenario', 'crane_ops')} | {c} | {r['k_kin']:.2f} | {r['k_stat']:.2f} | {r['hs_m']:.1f} | "
                f"{r['load_t']:.0f} | {v['scale']:.3f} ({100 * v['mu_kin_error']:+.1f} %) | "
                f"{100 * max(map(abs, v['static_errors_after_3']), default=0):.2f} | "
                f"{v['estimate_rms_percent']:.2f} | {v['plc_rms_percent']:.2f} | "
                f"{v['oracle_cf_rms_percent']:.2f} | {v['coverage_2sigma']:.3f} | "
                f"{', '.join(v['alarms']) or '-'} |")
            n_ok += (v["estimate_rms_percent"] * 5 <= v["plc_rms_percent"]
                     and v["estimate_rms_percent"] * 2 <= v["oracle_cf_rms_percent"])
    within = sum(abs(e) <= 0.005 for e in statics)
    free = [e for r in results for v in r["cranes"].values()
            for e in v.get("static_errors_free_hanging_after_3", [])]
    trans = [e for r in results for v in r["cranes"].values()
             for e in v.get("static_errors_transfer_after_3", [])]
    free_within = sum(abs(e) <= 0.005 for e in free)
    head = ("| seed | scenario | crane | mu_kin x | mu_stat x | Hs [m] | load [t] | learned x (error) | "
            "max static err after op 4+ [%] | est RMS [%] | plc RMS [%] | oracle C_f RMS [%] | "
            "2-sigma coverage | alarms |\n|" + "---|" * 14)
    n = sum(len(r["cranes"]) for r in results)
    n_false = sum(v.get("false_alarms", 0) for r in results for v in r["cranes"].values())
    # full lifts: the bound of a learner exact from 40 s after the first lower on
    bounds = [(v["plc_rms_percent"], v["estimate_rms_percent"], v["rms_bound_first_lower_percent"])
              for r in results if r.get("scenario") == "full_lift" for v in r["cranes"].values()
              if math.isfinite(v.get("rms_bound_first_lower_percent", math.nan))]
    bound_line = (f" Full lifts: {sum(p >= 5 * e for p, e, _ in bounds)} of {len(bounds)} cranes "
                  f">= 5x the PLC; exact from 40 s after the first lower that follows the lift-off "
                  f"(the error 0 from then on), {sum(p >= 5 * b for p, _, b in bounds)} of "
                  f"{len(bounds)} would be." if bounds else "")
    cov = [v["coverage_2sigma"] for r in results for v in r["cranes"].values()]
    return (f"{head}\n" + "\n".join(rows) +
            f"\n\nStatic error <= 0.5 % 40 s after an operation (4th on): {within} of "
            f"{len(statics)} ({100 * within / max(len(statics), 1):.0f} %)"
            + (f"; free hanging {free_within} of {len(free)} "
               f"({100 * free_within / max(len(free), 1):.0f} %), after the set-downs (the hooks "
               f"carrying block and rigging only) within {100 * max(map(abs, trans)):.1f} %"
               if trans else "") + ". Estimate >= 5x better "
            f"than plc_load and >= 2x better than the oracle constant C_f: {n_ok} of {n} cranes. "
            f"2-sigma coverage {min(cov):.3f}-{max(cov):.3f}. False alarms: {n_false}."
            f"{bound_line}\n")


def main(argv=None) -> int:
    ap = study_arguments(__doc__, 5000, 12)
    ap.add_argument("--name", default="friction_learning")
    ap.add_argument("--scenarios", default="crane_ops",
                    help="comma-separated scenarios, one drawn per case (crane_ops, full_lift)")
    ap.add_argument("--prior", choices=("config", "previous", "truth", "truth_mu_kin",
                                        "truth_fixed"),
                    default="config",
                    help="start from the config's friction (default), from the parameters "
                         "learned on an earlier bag of the same cranes, or (oracles) from a "
                         "config with the crane's own friction: both factors (truth) or its "
                         "mu_kin with mu_stat at the config's ratio (truth_mu_kin), or both "
                         "factors known exactly and held (truth_fixed)")
    ap.add_argument("--barge-operations", action="store_true",
                    help="full lifts lower and hoist the hooks on the barge before the lift-off "
                         "(LiftScenario.barge_operations)")
    a = ap.parse_args(argv)
    scen = tuple(x.strip() for x in a.scenarios.split(",") if x.strip())
    cases = [dict(draw(a.first_seed + i, scen), prior=a.prior,
                  barge_operations=a.barge_operations) for i in range(a.cases)]
    results, seconds = run_cases(run_case, cases, a.jobs)
    write_study(a.name, "Friction learning study", results, summarise(results), a.first_seed,
                seconds)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
