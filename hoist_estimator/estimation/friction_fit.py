"""Calibrate a crane from a recording: correction factors per sensor and direction, and the
sheave friction factors that make the reeving model reproduce the measured steps (thesis 3.2,
4.7, Tables 3.2-3.3).

The steps are measured on the wire force of each measuring sheave (eq. 3.1), in the
free-hanging phase. The friction fit replays the recorded operations (their payout and
duration) through the reeving model of :mod:`hoist_estimator.physics.sheave_chain`, with the
idle time between operations shortened to what the step measurement needs (the sheaves are
stuck there, so nothing the steps depend on changes), and fits mu_kin by a bounded scalar
search with mu_stat / mu_kin held at the configured ratio.
"""
from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np

from hoist_estimator.errors import InputError
from hoist_estimator.estimation.crane_parameters import CraneParameters, LearnedFriction
from hoist_estimator.estimation.calibration import (CorrectionFactor, Operation, Step,
                                                    correction_factors, find_operations,
                                                    fit_friction, free_hanging_mask,
                                                    measure_steps)
from hoist_estimator.io.config import Config
from hoist_estimator.models import crane_config, friction_parameters, reeving_model
from hoist_estimator.physics.loadpin import wire_force_from_pin
from hoist_estimator.simulation.recording import Recording
from hoist_estimator.simulation.schedule import WinchOperation, payout_history

__all__ = ["CraneCalibration", "calibrate_crane", "calibration_parameters"]

_PRE_S = 30.0    # quiet time before each replayed operation [s]
_POST_S = 40.0   # quiet time after it [s]
_SETTLE_S = 10.0
_WINDOW_S = 20.0


@dataclass(frozen=True)
class CraneCalibration:
    """Calibration result of one crane.

    Attributes
    ----------
    crane : str
    operations : list of Operation found in the recording
    steps : list of Step (measured)
    factors : list of CorrectionFactor (per sensor and direction)
    load_N : float, static hook load estimated from the pins before the first operation [N]
    mu_kin, mu_stat : fitted friction factors (NaN if not fitted)
    rms_step_misfit_percent : RMS difference of model and measured steps [percentage points]
    model_steps_percent : dict (replayed Operation, sensor id) -> model step [%]
    """

    crane: str
    operations: list[Operation]
    steps: list[Step]
    factors: list[CorrectionFactor]
    load_N: float
    mu_kin: float
    mu_stat: float
    rms_step_misfit_percent: float
    model_steps_percent: dict


def _replay_schedule(ops: list[Operation]) -> tuple[list[WinchOperation], list[Operation], float]:
    """Recorded operations re-timed with short quiet gaps: (winch ops, shifted ops, duration)."""
    wops, shifted = [], []
    t = _PRE_S
    for op in ops:
        dur = max(op.t_end_s - op.t_start_s, 1e-3)
        speed = abs(op.payout_m) / dur
        if speed <= 0:
            continue
        wops.append(WinchOperation(t, op.payout_m, speed))
        shifted.append(Operation(op.kind, t, t + dur, op.payout_m))
        t += dur + _POST_S + _PRE_S
    return wops, shifted, t


def calibrate_crane(cfg: Config, rec: Recording, crane: str, *, fit: bool = True,
                    progress: Callable[[str], None] | None = None) -> CraneCalibration:
    """Correction factors and fitted friction of one crane of a recording.

    Parameters
    ----------
    cfg : Config
        Reeving, sheaves and pins of the crane (the friction factors are what is fitted).
    rec : Recording
        Sensor streams (``/truth`` is not used).
    crane : str
    fit : bool
        Also fit the friction factors (runs the reeving model, a few seconds per crane).
    progress : callable(str), optional
        Receives a line per model evaluation.
    """
    _, c = crane_config(cfg, crane)
    try:
        state = rec.state(crane)
    except KeyError:
        raise InputError(f"crane {crane}: no /crane/{crane}/state in the bag") from None
    pins = sorted((p for p in rec.pins if p.crane == crane), key=lambda p: p.sensor_id)
    if not pins:
        raise InputError(f"crane {crane}: no /crane/{crane}/load_pin messages in the bag")
    ops = find_operations(state.t_s, state.winch_speed_m_s)
    if not ops:
        raise InputError(f"crane {crane}: no hoisting or lowering found in the winch speeds")
    beta = c.pins.beta_rad
    # common time base of the pins for the free-hanging test
    t_ref = pins[0].t_s
    total = sum(np.interp(t_ref, p.t_s, wire_force_from_pin(p.pin_force_N, beta)) for p in pins)
    mask_ref = free_hanging_mask(t_ref, total)
    steps: list[Step] = []
    for p in pins:
        mask = np.interp(p.t_s, t_ref, mask_ref.astype(float)) > 0.5
        steps += measure_steps(p.t_s, wire_force_from_pin(p.pin_force_N, beta), p.sensor_id,
                               ops, settle_s=_SETTLE_S, window_s=_WINDOW_S, mask=mask)
    factors = correction_factors(steps)
    n_sensors = len(pins)
    first = ops[0].t_start_s
    before = (t_ref < first) & (t_ref > first - _WINDOW_S) & mask_ref
    if before.sum() < 5:
        before = mask_ref
    load_N = float(np.median(total[before])) * c.reeving.falls / n_sensors

    mu_kin = mu_stat = rms = float("nan")
    model_steps: dict = {}
    if fit and steps:
        base = friction_parameters(cfg)
        ratio = base.mu_stat / base.mu_kin if base.mu_kin > 0 else 2.0
        # every operation is replayed (the level after one depends on those before it), the
        # steps are compared where they were measured
        used = list(ops)
        wops, shifted, duration = _replay_schedule(used)
        t = np.arange(0.0, duration + 1e-9, 0.02)
        load_kg = max(load_N / cfg.gravity_m_per_s2 - c.block_mass_kg, 0.0)
        cache: dict[float, dict] = {}

        def model_steps_for(mu: float) -> dict:
            key = round(float(mu), 6)
            if key in cache:
                return cache[key]
            fr = replace(base, mu_kin=float(mu), mu_stat=float(mu) * ratio)
            model, topo = reeving_model(cfg, crane, friction=fr, sheave_friction=True)
            model.settle_static(load_kg)
            payout, _ = payout_history(t, wops, topo.n_winches)
            run = model.run(t, payout)
            out = {}
            for i in range(run.measuring_wire_force_N.shape[1]):
                sid = i + 1
                for st in measure_steps(t, run.measuring_wire_force_N[:, i], sid, shifted,
                                        settle_s=_SETTLE_S, window_s=_WINDOW_S):
                    out[(st.operation, sid)] = st.percent
            cache[key] = out
            if progress is not None:
                progress(f"crane {crane}: mu_kin {mu:.4f}")
            return out

        # the measured steps, re-timed onto the replayed operations
        re_keyed = [Step(s.sensor_id, shifted[used.index(s.operation)], s.before_N, s.after_N)
                    for s in steps]
        mu_kin, rms = fit_friction(re_keyed, model_steps_for)
        mu_stat = mu_kin * ratio
        model_steps = model_steps_for(mu_kin)
    return CraneCalibration(crane, ops, steps, factors, load_N, mu_kin, mu_stat, rms,
                            model_steps)


#: Floor of the 1-sigma of ln(mu_kin) a calibration reports [-]: the model's stick-slip makes
#: the level after an operation reproducible to a few tenths of a percent of a 5 % step.
_FIT_LOG_SIGMA_FLOOR = 0.02


def calibration_parameters(calibrations: list[CraneCalibration]) -> CraneParameters:
    """The parameters file's contents from fitted calibrations (cranes without a fit are
    left out). The 1-sigma of ln(mu_kin) is the RMS step misfit over the mean step size,
    divided by the root of the number of steps (the steps grow about linearly with mu_kin),
    floored at 2 %."""
    out = {}
    for cal in calibrations:
        if not (np.isfinite(cal.mu_kin) and cal.mu_kin > 0 and cal.steps):
            continue
        mean_step = float(np.mean([abs(st.percent) for st in cal.steps]))
        sig = (cal.rms_step_misfit_percent / mean_step / np.sqrt(len(cal.steps))
               if mean_step > 0 else 1.0)
        out[cal.crane] = LearnedFriction(float(cal.mu_kin), float(cal.mu_stat),
                                         float(max(sig, _FIT_LOG_SIGMA_FLOOR)),
                                         len(cal.operations))
    return CraneParameters(out, "calibrate")
