"""Crane operations on a hanging load with the vessel at rest: the reeving models alone.

This is the scenario of thesis 4.6-4.7 and of the calibration procedure (3.2): the load hangs
free, the winches hoist and lower, and the pins show the friction steps. Each crane's load
share hangs on its own reeving model (block + share as one mass, free to move vertically).
The coupled simulator with vessel motion builds on the same recording format.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from hoist_estimator.errors import InputError
from hoist_estimator.io.config import Config, replace_effects
from hoist_estimator.models import crane_config, reeving_model
from hoist_estimator.physics.friction import FrictionParameters
from hoist_estimator.simulation.recording import (CraneStateStream, MruStream, PinStream,
                                                  Recording, TruthStream)
from hoist_estimator.simulation.schedule import WinchOperation, payout_history, winch_mode
from hoist_estimator.simulation.sensors import pin_measurement, sample

__all__ = ["CraneOpsScenario", "simulate_crane_ops"]

_FINE_DT_S = 0.01  # model output grid [s]; the model steps internally at its own step


@dataclass(frozen=True)
class CraneOpsScenario:
    """A free-hanging load with crane operations, vessel at rest.

    Attributes
    ----------
    duration_s : float
        Length of the recording [s].
    operations : dict crane -> list of WinchOperation
    load_share_kg : dict crane -> float
        Load hanging on each crane [kg] (the block's own mass comes from config).
    friction : FrictionParameters or None
        Friction law of the truth (None: the config's).
    seed : int
        Seed of the sensor noise.
    t0_ns : int
        Epoch of t = 0 for the bag stamps.
    extra_load_N : dict crane -> (t_s array, force array), optional
        An additional downward force on the load [N] over time (linear between points):
        e.g. water filling a module, or an overload ramp for alarm tests.
    """

    duration_s: float
    operations: dict[str, list[WinchOperation]]
    load_share_kg: dict[str, float]
    friction: FrictionParameters | None = None
    seed: int = 0
    t0_ns: int = 1_700_000_000_000_000_000
    extra_load_N: dict = field(default_factory=dict)
    meta: dict = field(default_factory=dict)


def simulate_crane_ops(cfg: Config, scenario: CraneOpsScenario,
                       effects: list[str] | None = None, progress=None) -> Recording:
    """Run the scenario and sample it with the configured sensors.

    Parameters
    ----------
    cfg : Config
    scenario : CraneOpsScenario
    effects : list of str, optional
        Effects in the truth (None: the config's ``effects.enabled``). Only those that act on
        the reeving or the sensors apply here (``sheave_friction``,
        ``nonlinear_wire_stiffness``, ``wire_damping``, ``sensor_dynamics``,
        ``pin_calibration``).
    progress : callable, optional
        ``progress(fraction)`` after each crane.

    Returns
    -------
    Recording
    """
    if effects is not None:
        cfg = replace_effects(cfg, effects)
    if not scenario.duration_s > 0:
        raise InputError(f"duration must be > 0 s, got {scenario.duration_s}")
    rng = np.random.default_rng(scenario.seed)
    t = np.arange(0.0, scenario.duration_s + 1e-9, _FINE_DT_S)
    eff = cfg.effects
    rec = Recording(t0_ns=scenario.t0_ns, meta=dict(scenario.meta))
    t_mru = np.arange(0.0, scenario.duration_s + 1e-9, 1.0 / cfg.mru.rate_hz)
    rec.mru = MruStream.still(t_mru)
    cranes = list(scenario.load_share_kg)
    for k, name in enumerate(cranes):
        _, crane = crane_config(cfg, name)
        model, topo = reeving_model(cfg, name, friction=scenario.friction)
        load_kg = float(scenario.load_share_kg[name])
        model.settle_static(load_kg)
        payout, speed = payout_history(t, scenario.operations.get(name, []), topo.n_winches)
        extra = np.zeros_like(t)
        if name in scenario.extra_load_N:
            te, fe = scenario.extra_load_N[name]
            extra = np.interp(t, te, fe)
        run = model.run(t, payout, hook_force_N=-extra)
        m_tot = model.suspended_mass_kg
        # hook load = m_load (g + a) + F_extra with m_tot a = F_falls - m_tot g - F_extra
        hook = load_kg * (run.fall_force_sum_N - extra) / m_tot + extra
        static = load_kg * cfg.gravity_m_per_s2 + extra
        rec.truth.append(TruthStream(name, t, hook, static, run.measuring_wire_force_N,
                                     winch_mode(speed), run.n_stuck == topo.n_sheaves))
        sd = eff.sensor_dynamics
        pc = eff.pin_calibration
        for i in range(topo.n_sensors):
            sid = i + 1
            miscal = eff.is_enabled("pin_calibration") and pc.sensor_id == sid
            ts, ys = pin_measurement(
                t, run.pin_force_N[:, i], rate_hz=crane.pins.rate_hz,
                noise_std_N=crane.pins.noise_std_N, rng=rng,
                time_constant_s=sd.time_constant_s if eff.is_enabled("sensor_dynamics") else 0.0,
                latency_s=sd.latency_s if eff.is_enabled("sensor_dynamics") else 0.0,
                scale=pc.scale if miscal else 1.0, offset_N=pc.offset_N if miscal else 0.0)
            rec.pins.append(PinStream(name, sid, ts, ys))
        ts, pay_s = sample(t, payout, crane.state_rate_hz)
        # speed is piecewise constant: take the value in force at each sample, not a blend
        idx = np.clip(np.searchsorted(t, ts, side="right") - 1, 0, t.size - 1)
        spd_s = speed[idx]
        hoist_len = crane.reeving.hoist_length_m + pay_s.sum(axis=1) / topo.falls
        rec.states.append(CraneStateStream(
            name, ts, np.full(ts.size, crane.reeving.boom_angle_rad), np.zeros(ts.size),
            hoist_len, pay_s, spd_s))
        if progress is not None:
            progress((k + 1) / len(cranes))
    return rec
