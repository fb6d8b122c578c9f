"""Lift scenarios on the coupled model: a sea state, the crane operations, the sensors.

Three scenarios (thesis 1.2, 3.1.3; the lift phases of a heavy lift):

``free_hanging``
    The load hangs on the hook(s) while the vessel moves in the sea state.
``crane_ops``
    Free hanging with several hoists and lowers (all winches of every crane together,
    :func:`~hoist_estimator.simulation.schedule.alternating_operations`).
``full_lift``
    Free floating (the load on the barge: the hook carries block and rigging only), load
    transfer (the winches hoist while the barge's support force on the load ramps from the
    load's weight to zero), free hanging with hoist and lower operations, set down (the reverse
    ramp) and free floating again. The barge is an external upward force on the load
    (:class:`~hoist_estimator.physics.coupled.CoupledLift`); the payout that goes with the
    support (the wire stretch the load's weight takes) is chosen so that the load stays at its
    height quasi-statically while the support changes, as a load resting on a barge does.
``quay_lift``
    The load rests on a fixed support (a quay, or a barge moored in sheltered water: it does
    not move with the waves) and the hooks carry block, rigging and a tenth of the load
    (:meth:`~hoist_estimator.physics.coupled.CoupledLift.land`). The winches haul in until the
    hooks take the weight through the rope's stiffness and the load lifts off, hoist it clear,
    hold it free hanging, then pay the same length out: the load lands and the hooks unload.
    Unlike the prescribed support of ``full_lift``, the hook load during lift-off and set-down
    follows the payout through the hoist system's stiffness (wire EA(eps), friction): the
    phase where the rope's nonlinear stiffness shows in the pins. Phases
    (:func:`quay_lift_phases`): landed ``0.055 D``, haul-in of ``1.6 x``
    :meth:`~hoist_estimator.physics.coupled.CoupledLift.transfer_payout_m` per winch at
    ``operation_speed_m_s`` (the 1.6 covers a rope up to 33 % softer than the linear one and
    leaves the load ~0.1 m clear), free hanging, pay-out from ``0.64 D``. The quay carries
    90 % of the weight at the start (:data:`QUAY_LIFT_CARRIED`).

The vessel motion is JONSWAP (Hs, Tp, gamma, heading; DNV-RP-C205) through the parametric
semi-submersible RAOs (:mod:`hoist_estimator.waves.rao`) on the coupling time grid, faded in
over ``ramp_s`` with a C2 window (``w = 10 s^3 - 15 s^4 + 6 s^5``, s = t / ramp: motion, rate
and acceleration start at 0; those of the windowed motion are exact), so the model starts at
rest in its static equilibrium. The seed fixes the wave phases and the
sensor noise (two independent streams), so the same inputs give the same recording.

Sensors (config): load pins at ``pins.rate_hz`` with ``noise_std_N`` and the effects
``sensor_dynamics`` and ``pin_calibration``; crane state at ``state_rate_hz``; MRU at
``mru.rate_hz``. The truth is the hook load (slings on the hook), the static load carried
(quasi-static, with the support), the noise-free measuring-sheave wire forces, winch mode and
whether all sheaves stick.
"""
from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from hoist_estimator.errors import InputError
from hoist_estimator.io.config import Config
from hoist_estimator.models import coupled_lift, parse_cranes
from hoist_estimator.physics.coupled import CoupledLift, CoupledRun, quasi_static_free
from hoist_estimator.physics.friction import FrictionParameters
from hoist_estimator.simulation.recording import (CraneStateStream, MruStream, PinStream,
                                                  Recording, TruthStream)
from hoist_estimator.simulation.schedule import (WinchOperation, alternating_operations,
                                                 payout_history, winch_mode)
from hoist_estimator.simulation.sensors import pin_measurement, sample
from hoist_estimator.waves.rao import MotionRAO, SemiSubRAO, vessel_motion_from_waves
from hoist_estimator.waves.spectrum import jonswap
from hoist_estimator.waves.synthesis import frequency_grid_for_duration, wave_components

__all__ = [
    "SCENARIOS",
    "SeaState",
    "LiftScenario",
    "vessel_motion",
    "full_lift_phases",
    "quay_lift_phases",
    "QuayLiftPhases",
    "simulate_lift",
]

#: Scenario names of ``hoist-estimator simulate --scenario``.
SCENARIOS = ("free_hanging", "crane_ops", "full_lift", "quay_lift")

_OMEGA_BAND = (0.2, 3.0)  # rad/s: wave periods 2.1-31 s (JONSWAP energy outside is negligible)


@dataclass(frozen=True)
class SeaState:
    """A short-crested-free (long-crested) JONSWAP sea state (DNV-RP-C205 3.5.5).

    Attributes
    ----------
    hs_m : float
        Significant wave height Hs [m] (0: calm).
    tp_s : float
        Peak period Tp [s].
    gamma : float
        Peak-enhancement factor [-] (1: Pierson-Moskowitz, 3.3: mean JONSWAP).
    heading_rad : float
        Wave heading [rad]: direction the waves travel towards, from the bow counter-clockwise
        (pi: head seas, pi/2: beam seas, waves travelling to port).
    """

    hs_m: float = 2.0
    tp_s: float = 10.0
    gamma: float = 3.3
    heading_rad: float = math.radians(150.0)

    def __post_init__(self) -> None:
        for name in ("hs_m", "tp_s", "gamma", "heading_rad"):
            if not math.isfinite(getattr(self, name)):
                raise InputError(f"{name} must be finite, got {getattr(self, name)!r}")
        if self.hs_m < 0:
            raise InputError(f"Hs must be >= 0 m, got {self.hs_m}")
        if not 2.0 <= self.tp_s <= 30.0:
            raise InputError(f"Tp must be in [2, 30] s, got {self.tp_s}")
        if not 1.0 <= self.gamma <= 10.0:
            raise InputError(f"gamma must be in [1, 10], got {self.gamma}")


@dataclass(frozen=True)
class LiftScenario:
    """What to simulate.

    Attributes
    ----------
    name : {"free_hanging", "crane_ops", "full_lift", "quay_lift"}
    duration_s : float
        Length of the recording [s].
    sea : SeaState
    cranes : tuple of str or None
        One crane (single lift) or two (dual lift); None: the config's first two.
    seed : int
        Seed of the wave phases and the sensor noise.
    ramp_s : float
        Fade-in of the vessel motion [s] (C2 polynomial window).
    operation_payout_m, operation_speed_m_s, operation_interval_s : float
        Hoists/lowers of ``crane_ops`` and the free-hanging phase of ``full_lift``: payout per
        winch [m], winch speed [m/s], start-to-start interval [s].
    friction : FrictionParameters or None
        Friction law of the truth (None: the config's).
    spring_element : bool
        Hoist wires as the linear k_eq springs (thesis 6.4) instead of the reevings.
    record_rate_hz : float
        Rate of the model outputs the sensors sample from [Hz] (a divisor of 1 / dt).
    barge_operations : bool
        ``full_lift`` only: the winches lower and then hoist the hooks by
        ``operation_payout_m`` while the load still rests on the barge (5 s into the first
        free-floating phase and halfway through it), as a crane does when its hooks are
        brought down to the rigging and the slack taken up before a lift-off. The hooks then
        carry block and rigging only.
    t0_ns : int
        Epoch of t = 0 for the bag stamps.
    """

    name: str = "free_hanging"
    duration_s: float = 600.0
    sea: SeaState = field(default_factory=SeaState)
    cranes: tuple[str, ...] | None = None
    seed: int = 0
    ramp_s: float = 30.0
    operation_payout_m: float = 1.0
    operation_speed_m_s: float = 0.1
    operation_interval_s: float = 60.0
    friction: FrictionParameters | None = None
    spring_element: bool = False
    record_rate_hz: float = 50.0
    barge_operations: bool = False
    t0_ns: int = 1_700_000_000_000_000_000

    def __post_init__(self) -> None:
        if self.name not in SCENARIOS:
            raise InputError(f"unknown scenario {self.name!r}; use one of {', '.join(SCENARIOS)}")
        if not (math.isfinite(self.duration_s) and self.duration_s > 0):
            raise InputError(f"duration must be > 0 s, got {self.duration_s}")
        if self.name == "full_lift" and self.duration_s < 120.0:
            raise InputError(f"full_lift needs a duration of at least 120 s, got "
                             f"{self.duration_s:g}")
        if not (math.isfinite(self.ramp_s) and self.ramp_s >= 0):
            raise InputError(f"ramp must be >= 0 s, got {self.ramp_s}")
        if not (self.operation_payout_m > 0 and self.operation_speed_m_s > 0
                and self.operation_interval_s * self.operation_speed_m_s
                > self.operation_payout_m):
            raise InputError("operations need payout > 0, speed > 0 and an interval longer "
                             "than one operation")
        if self.barge_operations:
            if self.name != "full_lift":
                raise InputError(f"barge operations are part of full_lift, not {self.name}")
            lift_off = full_lift_phases(self.duration_s).transfer_start_s
            if barge_operations(self)[-1].t_end_s >= lift_off:
                raise InputError(
                    f"full_lift: the barge operations ({abs(self.operation_payout_m):g} m at "
                    f"{self.operation_speed_m_s:g} m/s) do not fit before the lift-off at "
                    f"{lift_off:g} s; use a longer duration or a shorter payout")
        if not self.record_rate_hz > 0:
            raise InputError(f"record rate must be > 0 Hz, got {self.record_rate_hz}")


# ---------------------------------------------------------------------------------------------
# vessel motion
# ---------------------------------------------------------------------------------------------


def vessel_motion(sea: SeaState, duration_s: float, dt_s: float, rng: np.random.Generator,
                  ramp_s: float = 30.0, rao: MotionRAO | None = None) -> np.ndarray:
    """Prescribed vessel motion ``[z, roll, pitch, rates, accelerations]`` from a sea state.

    JONSWAP on the frequency grid of the record (d_omega = 2 pi / duration, thesis 6.1),
    random phases from ``rng``, heave/roll/pitch by the RAOs (amplitude and phase), exact
    rates and accelerations, faded in by ``w(s) = 10 s^3 - 15 s^4 + 6 s^5``, s = t / ramp
    (w, w', w'' vanish at the start; ``x_w = w x``, ``x_w' = w' x + w x'``,
    ``x_w'' = w'' x + 2 w' x' + w x''``).

    Parameters
    ----------
    sea : SeaState
    duration_s, dt_s : float
        Record length and sample interval [s]; ``round(duration / dt) + 1`` samples.
    rng : numpy.random.Generator
    ramp_s : float
        Fade-in [s] (0: none).
    rao : MotionRAO, optional
        Default :class:`~hoist_estimator.waves.rao.SemiSubRAO`.

    Returns
    -------
    ndarray, shape (nt, 9) [m, rad, m/s, rad/s, m/s^2, rad/s^2]
    """
    nt = int(round(duration_s / dt_s)) + 1
    out = np.zeros((nt, 9))
    if sea.hs_m == 0.0:
        return out
    w, dw = frequency_grid_for_duration(max(duration_s, 10.0 * sea.tp_s), *_OMEGA_BAND)
    # DNV-RP-C205 shape (sigma 0.07/0.09); normalised exactly to m0 = Hs^2/16 instead of the
    # approximate A_gamma = 1 - 0.287 ln(gamma) (1.75 % low at gamma = 7)
    comp = wave_components(w, jonswap(w, sea.hs_m, sea.tp_s, sea.gamma, exact_m0=True), dw, rng)
    m = vessel_motion_from_waves(comp, sea.heading_rad, dt_s, nt, rao or SemiSubRAO())
    x = np.column_stack([m.heave, m.roll, m.pitch])
    v = np.column_stack([m.heave_rate, m.roll_rate, m.pitch_rate])
    a = np.column_stack([m.heave_accel, m.roll_accel, m.pitch_accel])
    if ramp_s > 0:
        t = np.arange(nt) * dt_s
        s = np.clip(t / ramp_s, 0.0, 1.0)[:, None]
        win = s ** 3 * (10.0 - 15.0 * s + 6.0 * s * s)
        win1 = 30.0 * s * s * (1.0 - s) ** 2 / ramp_s
        win2 = 60.0 * s * (1.0 - s) * (1.0 - 2.0 * s) / ramp_s ** 2
        x, v, a = win * x, win1 * x + win * v, win2 * x + 2.0 * win1 * v + win * a
    out[:, 0:3], out[:, 3:6], out[:, 6:9] = x, v, a
    return out


# ---------------------------------------------------------------------------------------------
# phases of a full lift
# ---------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class _Phases:
    """Times [s] of the full-lift phases (see :func:`full_lift_phases`)."""

    transfer_start_s: float
    transfer_end_s: float
    set_down_start_s: float
    set_down_end_s: float


def full_lift_phases(duration_s: float) -> _Phases:
    """Phase times of ``full_lift`` [s], scaled with the duration (600 s reference):
    free floating 60 s, load transfer 90 s, free hanging with operations, set down 90 s,
    free floating 60 s."""
    f = duration_s / 600.0
    return _Phases(60.0 * f, 150.0 * f, duration_s - 150.0 * f, duration_s - 60.0 * f)


@dataclass(frozen=True)
class QuayLiftPhases:
    """Times [s] and payout [m per winch] of ``quay_lift`` (see :func:`quay_lift_phases`)."""

    haul_start_s: float
    haul_end_s: float
    pay_start_s: float
    pay_end_s: float
    payout_m: float


#: Haul-in of ``quay_lift`` as a multiple of the linear transfer payout (module docstring).
QUAY_LIFT_HAUL_FACTOR = 1.6
#: Share of the load's weight the quay carries at the start of ``quay_lift``: the crane has
#: taken up the slack and pre-tensioned the rigging, as before a real lift-off.
QUAY_LIFT_CARRIED = 0.9


def quay_lift_phases(duration_s: float, transfer_payout_m: float,
                     speed_m_s: float) -> QuayLiftPhases:
    """Phases of ``quay_lift``: haul in from ``0.055 D`` by ``1.6 x transfer_payout_m`` per
    winch at ``speed_m_s``, pay the same out from ``0.64 D`` (InputError if they overlap or
    the pay-out does not end before the recording)."""
    p = QUAY_LIFT_HAUL_FACTOR * float(transfer_payout_m)
    t_run = WinchOperation(0.0, p, float(speed_m_s)).duration_s     # with its speed ramps
    ph = QuayLiftPhases(0.055 * duration_s, 0.055 * duration_s + t_run, 0.64 * duration_s,
                        0.64 * duration_s + t_run, p)
    if ph.haul_end_s >= ph.pay_start_s or ph.pay_end_s >= duration_s:
        raise InputError(f"quay_lift: hauling in {p:.2f} m per winch at {speed_m_s:g} m/s "
                         f"takes {t_run:.0f} s; that needs a duration of at least "
                         f"{math.ceil(t_run / 0.36)} s, got {duration_s:g} s")
    return ph


def _smooth_step(t: np.ndarray, t_a: float, t_b: float) -> np.ndarray:
    """0 before t_a, 1 after t_b, linear in between."""
    return np.clip((t - t_a) / (t_b - t_a), 0.0, 1.0)


def _step_rate(t: np.ndarray, t_a: float, t_b: float) -> np.ndarray:
    """Time derivative of :func:`_smooth_step` [1/s] (the value in force on [t_a, t_b))."""
    return np.where((t >= t_a) & (t < t_b), 1.0 / (t_b - t_a), 0.0)


# ---------------------------------------------------------------------------------------------
# the simulation
# ---------------------------------------------------------------------------------------------


def barge_operations(sc: LiftScenario) -> list[WinchOperation]:
    """The lower and the hoist of the hooks on the barge before a ``full_lift``'s lift-off
    (``LiftScenario.barge_operations``): at 5 s and halfway through the first free-floating
    phase, ``operation_payout_m`` per winch each."""
    half = 0.5 * full_lift_phases(sc.duration_s).transfer_start_s
    return [WinchOperation(5.0, sc.operation_payout_m, sc.operation_speed_m_s),
            WinchOperation(max(half, 5.0 + sc.operation_payout_m / sc.operation_speed_m_s
                               + 10.0), -sc.operation_payout_m, sc.operation_speed_m_s)]


def _operations(sc: LiftScenario, t_first: float, t_last: float) -> list[WinchOperation]:
    if t_last <= t_first:
        return []
    ops = alternating_operations(t_first, sc.operation_interval_s, t_last,
                                 payout_m=sc.operation_payout_m, speed_m_s=sc.operation_speed_m_s)
    return ops


def simulate_lift(cfg: Config, scenario: LiftScenario,
                  progress: Callable[[float], None] | None = None,
                  ) -> tuple[Recording, CoupledRun]:
    """Run a scenario on the coupled model and sample it with the configured sensors.

    Parameters
    ----------
    cfg : Config
        With the truth's effects in ``effects.enabled`` (see
        :func:`~hoist_estimator.models.parse_effects`).
    scenario : LiftScenario
    progress : callable, optional
        ``progress(fraction)`` while the model runs.

    Returns
    -------
    recording : Recording
        Sensor streams and truth (write it with
        :func:`~hoist_estimator.io.recording_bag.write_recording`).
    run : CoupledRun
        The model outputs at ``record_rate_hz`` (for tests and studies).
    """
    sc = scenario
    cranes = parse_cranes(cfg, sc.cranes)
    cl = coupled_lift(cfg, cranes, spring_element=sc.spring_element, friction=sc.friction)
    dt = cl.dt_s
    every = max(1, int(round(1.0 / (sc.record_rate_hz * dt))))
    seeds = np.random.SeedSequence(int(sc.seed)).spawn(2)
    wave_rng, noise_rng = (np.random.default_rng(s) for s in seeds)
    presc = vessel_motion(sc.sea, sc.duration_s, dt, wave_rng, sc.ramp_s)
    nt = presc.shape[0]
    t = np.arange(nt) * dt
    n_c = cl.n_cranes
    n_w = cl.reevings[0].topology.n_winches
    g = cfg.gravity_m_per_s2
    w_load = cfg.load.mass_t * 1000.0 * g
    payout = np.zeros((nt, n_c, n_w))
    speed = np.zeros((nt, n_c, n_w))          # winch speed in force at each time [m/s]
    support = np.zeros(nt)
    ops: list[WinchOperation] = []
    phases = None
    if sc.name == "crane_ops":
        ops = _operations(sc, max(sc.ramp_s, 0.1 * sc.duration_s), sc.duration_s)
    elif sc.name == "full_lift":
        phases = full_lift_phases(sc.duration_s)
        gap = 0.1 * (phases.set_down_start_s - phases.transfer_end_s)
        ops = _operations(sc, phases.transfer_end_s + gap, phases.set_down_start_s - gap)
        if sc.barge_operations:
            ops = barge_operations(sc) + ops
        p0 = cl.transfer_payout_m()
        lift_frac = _smooth_step(t, phases.transfer_start_s, phases.transfer_end_s) \
            - _smooth_step(t, phases.set_down_start_s, phases.set_down_end_s)
        support = w_load * (1.0 - lift_frac)
        payout += (p0[None, :] * (1.0 - lift_frac)[:, None])[:, :, None]
        rate = _step_rate(t, phases.transfer_start_s, phases.transfer_end_s) \
            - _step_rate(t, phases.set_down_start_s, phases.set_down_end_s)
        speed -= (p0[None, :] * rate[:, None])[:, :, None]
        # pre-roll (not recorded): vessel at rest, support and payout ramped up from the free-
        # hanging equilibrium over 20 s and held 10 s, so the recording starts at rest
        cl.set_down(w_load, ramp_s=20.0, hold_s=10.0)
    elif sc.name == "quay_lift":
        quay = quay_lift_phases(sc.duration_s, float(cl.transfer_payout_m().max()),
                                sc.operation_speed_m_s)
        cl.land(QUAY_LIFT_CARRIED * w_load)
        ops = [WinchOperation(quay.haul_start_s, -quay.payout_m, sc.operation_speed_m_s),
               WinchOperation(quay.pay_start_s, quay.payout_m, sc.operation_speed_m_s)]
        payout += cl.payout_m[None]             # the payout the landing left
    if ops:
        p_ops, v_ops = payout_history(t, ops, n_w)
        payout += p_ops[:, None, :]
        speed += v_ops[:, None, :]
    run = cl.run(presc, payout, support, record_every=every, progress=progress)
    rec = _recording(cfg, sc, cl, run, t, presc, payout, speed, support, every, noise_rng)
    rec.meta.update({"scenario": sc.name, "seed": int(sc.seed), "hs_m": sc.sea.hs_m,
                     "tp_s": sc.sea.tp_s, "gamma": sc.sea.gamma,
                     "heading_deg": math.degrees(sc.sea.heading_rad), "cranes": list(cranes),
                     "effects": list(cfg.effects.enabled), "spring_element": sc.spring_element,
                     "duration_s": sc.duration_s})
    if phases is not None:
        rec.meta["phases_s"] = {"transfer": [phases.transfer_start_s, phases.transfer_end_s],
                                "set_down": [phases.set_down_start_s, phases.set_down_end_s]}
    if sc.name == "quay_lift":
        rec.meta["phases_s"] = {"haul_in": [quay.haul_start_s, quay.haul_end_s],
                                "pay_out": [quay.pay_start_s, quay.pay_end_s]}
    if ops:
        rec.meta["operations"] = [[op.t_start_s, op.payout_m, op.speed_m_s] for op in ops]
    return rec, run


def _recording(cfg: Config, sc: LiftScenario, cl: CoupledLift, run: CoupledRun, t: np.ndarray,
               presc: np.ndarray, payout: np.ndarray, speed: np.ndarray, support: np.ndarray,
               every: int, rng: np.random.Generator) -> Recording:
    rec = Recording(t0_ns=sc.t0_ns)
    # MRU: the prescribed (true) motion sampled at its rate
    ts, xs = sample(t, presc, cfg.mru.rate_hz)
    rec.mru = MruStream(ts, *(xs[:, j].copy() for j in range(9)))
    tr = run.t_s
    eff = cfg.effects
    sd, pc = eff.sensor_dynamics, eff.pin_calibration
    share = cl.support_response()
    # a landed load's support (quay_lift): its contact force, quasi-static to ~0.1 %
    sup_r = support[::every][:tr.size] + run.support_contact_N
    pay_r = payout[::every][:tr.size]
    for c, name in enumerate(cl.crane_names):
        crane = cfg.cranes[name]
        topo = cl.reevings[c].topology
        static = cl.static_hook_load_N()[c] + share[c] * sup_r
        spd_r = speed[::every][:tr.size, c]
        rec.truth.append(TruthStream(
            name, tr, run.hook_load_N[:, c].copy(), static, run.measuring_wire_force_N[:, c],
            winch_mode(spd_r), run.n_stuck[:, c] == topo.n_sheaves))
        for i in range(cl.n_sensors):
            sid = i + 1
            miscal = eff.is_enabled("pin_calibration") and pc.sensor_id == sid
            dyn = eff.is_enabled("sensor_dynamics")
            tp, yp = pin_measurement(
                tr, run.pin_force_N[:, c, i], rate_hz=crane.pins.rate_hz,
                noise_std_N=crane.pins.noise_std_N, rng=rng,
                time_constant_s=sd.time_constant_s if dyn else 0.0,
                latency_s=sd.latency_s if dyn else 0.0,
                scale=pc.scale if miscal else 1.0, offset_N=pc.offset_N if miscal else 0.0)
            rec.pins.append(PinStream(name, sid, tp, yp))
        tsr, pay_s = sample(tr, pay_r[:, c], crane.state_rate_hz)
        # speed is piecewise constant: the value in force at each sample, not a blend
        idx = np.clip(np.searchsorted(t, tsr + 1e-9, side="right") - 1, 0, t.size - 1)
        spd_s = speed[idx, c]
        boom = np.full(tsr.size, crane.reeving.boom_angle_rad)
        alpha = f"boom_{name}.alpha"
        if alpha in run.free_names:
            boom = boom + np.interp(tsr, tr, run.motion(alpha))
        hoist_len = crane.reeving.hoist_length_m + pay_s.sum(axis=1) / topo.falls
        rec.states.append(CraneStateStream(name, tsr, boom, np.full(tsr.size, crane.boom.slew_rad),
                                           hoist_len, pay_s, spd_s))
    return rec
