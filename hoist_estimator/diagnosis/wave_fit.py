"""`calibrate`'s friction fit with the waves the crane saw: the coupled model on the bag.

:func:`~hoist_estimator.estimation.friction_fit.calibrate_crane` replays the operations
through the reeving model with the vessel at rest. On a crane in waves the sheaves that stick
after an operation keep slipping in part with the wave groups, and how much depends on
mu_stat / mu_kin: the still-water fit of mu_kin missed by 11-26 % in 4 of 24 cranes, each
with a ratio 2-3.7 x the config's (``benchmarks/results/calibrate_range*.md``).
:func:`fit_with_waves` fits mu_kin again, per crane, with the model that the diagnosis runs
on a bag
(:func:`~hoist_estimator.diagnosis.prediction.predict_pins`: the coupled lift on the bag's
measured vessel motion and winch payouts), mu_stat / mu_kin still at the config's ratio, the
steps measured and compared the same way. Measured (``benchmarks/study_calibrate_range.py
--waves``, three draws of 12 cranes): the median error of mu_kin 1.7-2.7 % (still water
4.3-5.3 %), within 10 % in 31 of 36 (30); the misses are cranes at 0.40-0.57 x the config's
mu_kin with mu_stat / mu_kin 2.1-3.7 x, whose small steps (2.6-3.3 % where measured) have their
least misfit at the config's ratio 10-20 % under the truth's mu_kin
(``benchmarks/study_calibrate_coupled.py``, a grid with the config's and the truth's ratio:
at one of them the truth's ratio fits best, but over 12 cases the steps prefer the truth's
ratio in 6 only, so a fit of mu_stat beside mu_kin would pick its ratio by the scatter).
"""
from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import replace

import numpy as np

from hoist_estimator.diagnosis.prediction import predict_pins
from hoist_estimator.estimation.calibration import Operation, Step, measure_steps
from hoist_estimator.estimation.friction_fit import CraneCalibration
from hoist_estimator.io.config import Config
from hoist_estimator.models import crane_config, friction_parameters
from hoist_estimator.physics.loadpin import wire_force_from_pin
from hoist_estimator.simulation.recording import Recording

__all__ = ["fit_with_waves", "model_config", "model_steps", "WAVE_FIT_RANGE", "WAVE_FIT_POINTS"]

#: The search range of each crane's mu_kin, as multiples of its still-water fit [-].
WAVE_FIT_RANGE = (0.6, 1.7)
#: Points of the search grid over that range (geometric: 11 % apart) [-].
WAVE_FIT_POINTS = 11


def _grid_fit(measured: Sequence[Step], model_steps: Callable[[float], dict], lo: float,
              hi: float) -> tuple[float, float]:
    """mu_kin in [lo, hi] with the least mean squared step misfit, and the RMS misfit there
    [percentage points]. The misfit of single model runs scatters with the stick-slip (a few
    tenths of a point per step), so a bracketing search can settle in a dip of that scatter:
    the misfit is taken on a geometric grid, a parabola in ln(mu_kin) is fitted by least
    squares to the best point and two neighbours on each side, and its vertex (within those
    points) is evaluated once more. A step the model lacks counts as 0 %."""
    target = {(s.operation, s.sensor_id): s.percent for s in measured}

    def misfit(mu: float) -> float:
        got = model_steps(mu)
        return float(np.mean([(got.get(k, 0.0) - v) ** 2 for k, v in target.items()]))

    x = np.linspace(math.log(lo), math.log(hi), WAVE_FIT_POINTS)
    y = np.array([misfit(math.exp(v)) for v in x])
    i = int(np.argmin(y))
    near = slice(max(i - 2, 0), min(i + 3, x.size))
    a, b, _ = np.polyfit(x[near], y[near], 2)
    best = x[i] if a <= 0 else float(np.clip(-b / (2 * a), x[near][0], x[near][-1]))
    mu = math.exp(best)
    return mu, math.sqrt(misfit(mu))


def fit_with_waves(cfg: Config, rec: Recording, calibrations: Sequence[CraneCalibration], *,
                   progress: Callable[[str], None] | None = None) -> list[CraneCalibration]:
    """The calibrations with mu_kin (and mu_stat at the config's ratio) refitted in waves.

    Parameters
    ----------
    cfg : Config
        The config the still-water calibrations were made with (its load mass is replaced by
        the calibrations' pin-read suspended weights).
    rec : Recording
        The bag (its MRU, crane states and pins; ``/truth`` is not used).
    calibrations : sequence of CraneCalibration
        :func:`~hoist_estimator.estimation.friction_fit.calibrate_crane` results with a fit,
        one per crane of the lift; each crane's mu_kin is searched within
        :data:`WAVE_FIT_RANGE` of its own, the other cranes held at theirs.
    progress : callable(str), optional
        Receives a line per model run.

    Returns
    -------
    list of CraneCalibration
        In the order given; a calibration without a fit (NaN mu_kin) or without steps is
        returned unchanged.
    """
    fitted = {c.crane: c for c in calibrations if math.isfinite(c.mu_kin) and c.steps}
    if not fitted:
        return list(calibrations)
    base = friction_parameters(cfg)
    ratio = base.mu_stat / base.mu_kin if base.mu_kin > 0 else 2.0
    model_cfg = model_config(cfg, fitted.values())
    cranes = [c for c in cfg.cranes if c in fitted]
    current = {c: fitted[c].mu_kin for c in cranes}
    out = dict(fitted)
    for crane in cranes:
        cal = fitted[crane]
        cache: dict[float, dict] = {}

        def model_steps_for(mu: float, crane=crane, cal=cal, cache=cache) -> dict:
            key = round(float(mu), 6)
            if key not in cache:
                fr = {c: (m, m * ratio) for c, m in current.items()}
                fr[crane] = (float(mu), float(mu) * ratio)
                steps = model_steps(model_cfg, rec, cranes, {crane: cal.operations}, fr)
                cache[key] = {(op, sid): v for (_, op, sid), v in steps.items()}
                if progress is not None:
                    progress(f"crane {crane} in waves: mu_kin {mu:.4f}")
            return cache[key]

        lo, hi = (cal.mu_kin * k for k in WAVE_FIT_RANGE)
        mu_kin, rms = _grid_fit(cal.steps, model_steps_for, lo, hi)
        current[crane] = mu_kin
        out[crane] = replace(cal, mu_kin=mu_kin, mu_stat=mu_kin * ratio,
                             rms_step_misfit_percent=rms,
                             model_steps_percent=model_steps_for(mu_kin))
    return [out.get(c.crane, c) for c in calibrations]


def model_config(cfg: Config, calibrations: Iterable[CraneCalibration]) -> Config:
    """``cfg`` with the load mass the pins carried before the first operation: the
    calibrations' suspended weights (block + rigging + load) less the blocks and the rigging
    [t], at least 1 t."""
    cals = list(calibrations)
    suspended_t = sum(c.load_N for c in cals) / cfg.gravity_m_per_s2 / 1000.0
    blocks_t = sum(cfg.cranes[c.crane].block_mass_kg for c in cals) / 1000.0
    return replace(cfg, load=replace(
        cfg.load, mass_t=max(suspended_t - blocks_t - cfg.load.rigging_mass_t, 1.0)))


def model_steps(model_cfg: Config, rec: Recording, cranes: Sequence[str] | None,
                operations: Mapping[str, Sequence[Operation]],
                friction: Mapping[str, tuple[float, float]] | None = None,
                ) -> dict[tuple[str, Operation, int], float]:
    """The steps [%] of the model's measuring-sheave wire forces across each crane's
    operations, measured as `calibrate` measures the pins' (no free-hanging mask): one
    :func:`~hoist_estimator.diagnosis.prediction.predict_pins` run of the lift ``cranes``
    (None: the bag's) with ``friction`` per crane, keyed (crane, operation, sensor id)."""
    pred = predict_pins(model_cfg, rec, cranes=cranes, settle_s=0.0, friction=friction)
    out = {}
    for crane, ops in operations.items():
        ic = pred.cranes.index(crane)
        beta = crane_config(model_cfg, crane)[1].pins.beta_rad
        for i in range(pred.model_pin_force_N.shape[2]):
            wire = wire_force_from_pin(pred.model_pin_force_N[:, ic, i], beta)
            for st in measure_steps(pred.model_t_s, wire, i + 1, ops):
                out[(crane, st.operation, st.sensor_id)] = st.percent
    return out
