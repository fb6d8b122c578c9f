"""Sheave-chain model of a crane's hoist reeving with set-valued sheave friction (thesis 4.2-4.7).

Equations (thesis eq. 4.1-4.13, all three cases of 4.3 follow from the fall flags a_j)
-----------------------------------------------------------------------------------------
Per circuit (see :mod:`hoist_estimator.physics.reeving`), with u_i = R phi_i [m] the wire
displacement over sheave i and z [m, up +] the block height:

* segment j (nodes j, j+1): elongation ``e_j = (G_j - W_j) - (u_j - u_{j+1}) - a_j z``,
  unstretched length ``L_j = W_j + (u_j - u_{j+1})`` (wire passing over the sheaves changes it),
  tension ``T_j = max(0, T_el(e_j / L_j) + c_j de_j/dt)`` (eq. 2.1, 2.6, 4.4-4.6);
* sheave i: ``(J / R^2) u_i'' = T_i - T_{i-1} + r_i`` with the friction force on the wire
  ``r_i = -mu(u_i') F_pin,i (r / R) sign(u_i')`` while slipping (eq. 2.20, 2.23) and
  ``|r_i| <= mu_stat F_pin,i r / R`` while stuck (u_i' = 0);
* block: ``m_z z'' = sum_falls T_j - m_z g + F_hook`` (m_z = block + load mass hanging with it).

The block can instead follow a prescribed height z(t) (then ``sum_falls T_j`` is the force the
reeving puts on it, the input of a coupled vessel/load model, thesis 5.4).  A prescribed block
may give each circuit's falls its own height z_c (a tilting block: the two equalizer groups of a
Thialf block hang at +- the lever arm from its centre); the free block has one z.

Damping: ``c_j = beta k_j`` (stiffness-proportional).  With ``beta = 2 zeta / omega_h``, omega_h
the frictionless heave frequency of the block on the reeving, the block's heave mode gets exactly
the damping ratio zeta of the logarithmic decrement (eq. 2.18): for stiffness-proportional
damping each mode has ``zeta_n = beta omega_n / 2``.  In the form of eq. 4.14,
``b_j = zeta 2 sqrt(k_j m_j)`` this is the reference mass ``m_j = k_j / omega_h^2`` per segment
(the thesis's "mass of the load" is ambiguous for a segment that is not the whole reeving).  The
stiff sheave-chain modes get more damping (zeta_n = zeta omega_n / omega_h); that is what makes
them decay in a few periods, as they do in a wire bent over sheaves.

Time stepping (the key numerical decision)
------------------------------------------
The system is stiff: the block heaves at 0.74 s on the 4x20 reeving (3000 t), the sheave chain
(sheaves of J/R^2 ~ 550 kg between segments of 4-60 m) has modes up to ~80 Hz, and also slow
modes of the wire sliding over all sheaves of a circuit (1.2 s for 4x20, frictionless).  Only
the heave mode and the slow tension redistribution matter for the load readings.  An explicit
scheme would need h < ~2 ms for stability (highest mode with its damping) and cannot enforce
true stick; a smooth regularised friction (tanh) creeps while "stuck" and makes the ODE stiffer
still.  Therefore:

* fixed step h (default 2 ms), implicit theta-method on the first-order form (Moreau-Jean time
  stepping): ``M (v1 - v0) = h F(q_theta, v_theta) + h r``, ``q1 = q0 + h v_theta``,
  ``v_theta = theta v1 + (1 - theta) v0``, theta = 0.52.  It is A-stable; the resolved heave
  mode gets the numerical damping ratio ``(theta - 1/2) omega h`` (0.02 x 8.5 rad/s x 2 ms =
  3.4e-4, 2 % of the physical 1.6e-2), and what it cannot resolve is damped (amplification
  -> -(1 - theta)/theta for omega h -> inf, on top of the strong physical damping of those
  modes).  Forces are linearised about the start of the step (one Newton step per time step;
  exact for the linear wire).  A segment that is slack at the start of a step carries nothing
  during it (T = max(0, ...) with the activity lagged by one step);
* friction is a set-valued law solved per step by an active set on the sheaves: the stick/slip
  set is guessed from the previous step; slipping sheaves get ``r = -mu(|v0|) F_pin r/R sign``
  (friction factor and pin force from the start of the step), stuck sheaves get ``v1 = 0`` and
  their reaction is computed afterwards; a stuck sheave whose reaction exceeds
  ``mu_stat F_pin r / R`` is released in the direction of the driving force, a slipping sheave
  whose velocity changed sign is stuck; repeat (bounded; after 20 sweeps one sheave is flipped
  at a time; non-convergence is counted).  A sheave released in a step slips with mu_kin in
  that step: with lambda = 1000 s/m the Stribeck drop (eq. 2.20) happens within ~1 mm/s, i.e.
  well within one step of the ~3 m/s^2 a released sheave accelerates with, so it is taken as
  instantaneous (using mu(|v0| = 0) = mu_stat for that step instead costs O(h) per event and
  made the results depend on h).  A stuck sheave has v1 = 0 exactly, so once stuck its position
  does not change at all (no creep, no drift);
* the linear system per step, ``(M + h theta C + h^2 theta^2 K) v1 = M v0 + h F* + h r``, is
  tridiagonal per circuit (stuck rows become identity rows) bordered by one row/column for the
  block.  It is solved in O(N): a tridiagonal solve on each circuit for two right-hand sides
  (the load vector and the block column) and the Schur complement for the block velocity
  (Sherman-Morrison), no dense solve; with a prescribed block one right-hand side per circuit.
  Each circuit is eliminated from both ends towards its middle row at once (twisted
  factorisation: two independent division chains, the sweep being latency-bound).  A circuit
  whose sheaves are all stuck is skipped (v1 = 0).

Implementation (for speed, measured in ``benchmarks/bench_reeving.py``): one allocation-free
``@njit(cache=True)`` function, :func:`_interval`, does all sub-steps of an output or coupling
interval, writing into buffers that :class:`ReevingModel` allocates once.  Three things
decided its cost: (1) calls between numba functions cost ~15-50 ns per array argument (the
reference counting of each array; the kernels are compiled with ``_nrt=False``, which they can
be since they allocate nothing), so a step is not a call; (2) the loops over segments and
sheaves vectorise only when the arrays are arguments (not views made inside) and the indices
are unsigned (numba's negative-index wrap-around defeats LLVM's vectoriser), so they are written
that way and the first/last segment of a circuit (ending on its boundary nodes) are peeled off;
(3) the tridiagonal sweeps are latency-bound, hence the two-ended elimination (interleaving
two circuits' sweeps as well gave nothing measurable).  No ``fastmath``.  About 0.65 us per
step with all sheaves stuck and 1.1-1.4 us while hoisting (4x20, thesis or Coulomb friction,
one core of the development machine; ~2000x real time at h = 2 ms over hoist/rest cycles,
2.4 us per step before).  Loops that only decide (the stick test) count instead of storing, so
that they vectorise; the diagonal and the static limits are recomputed where they are used.

Held circuits (``SolverSettings.hold_stuck_circuits``, on by default): most of the time a
crane's sheaves all stick (free hanging: 98 % of the coupled model's 10 ms intervals), and a
step then only evaluates every segment to find that no sheave breaks away.  For a circuit at
rest (every sheave stuck with v = 0, its payout held) the segment lengths are fixed, so with
the linear wire the tensions and each sheave's stick reaction are affine in the block motion;
:func:`_stays_stuck` bounds them over the interval's range of (z, w, prescribed w) and, if
every reaction stays below its static limit by a margin far above round-off, the circuit's
sub-steps are skipped (a prescribed block: only its block height is moved, to the values the
steps would give).  A free block at rest takes chunks of 5 sub-steps with the sheaves held
(segments and block row only), tests them afterwards over the range the block went through,
and takes a chunk again in full when the test fails.  Either way the state is the full
algorithm's to the last bit (tested in ``tests/physics/test_held_circuits.py``); the sub-steps
run where a sheave may slip.  ``solver_counters["held_steps"]`` counts the steps held.

Accuracy: frictionless, with Coulomb friction (mu_stat = mu_kin) or with a constant friction
factor the histories converge at first order in h (tests/physics/test_convergence.py).  With
the thesis's mu_stat = 2 mu_kin the sheaves where the wire moves slowly (next to the measuring
sheave) stick and slip in a self-excited limit cycle; its phase is not a converging quantity,
and the reading after an operation sits on discrete levels ~0.3 percentage points apart
depending on the last stick-slip events.  Averages over an operation are stable to ~0.1 pp.

Not modelled here: the wire's own weight and inertia, the sheaves' weight in F_pin, the block's
own dynamics when it tilts (a tilting block is prescribed per circuit by the coupled model).
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np
from numba import njit, uint64

from .friction import FrictionParameters
from .reeving import ReevingTopology, boom_segment_length_m
from .wire import WireProperties, _tension_tangent

__all__ = [
    "CircuitForces",
    "SheaveProperties",
    "SolverSettings",
    "ReevingModel",
    "ReevingRun",
    "DEFAULT_FRICTION_RADIUS_M",
    "payout_ramp_m",
]

#: Friction radius r [m] tuned with this model (time step 2 ms) so that the default 4x20 Thialf
#: reeving (R = 0.85 m, J = 400 kg m^2, EA = 2e8 N, block 236 t, hoist length 60 m, boom 60 deg,
#: mu_kin 0.261, mu_stat 0.524) reproduces the thesis's 5 % step at the measuring sheaves
#: (thesis 4.7): hoisting 1.0 m per winch at 0.1 m/s (1 s speed ramps) with 3000 t gives
#: -5.05 %, lowering +5.17 %, 60 s after the operation.  The quasi-static geometric series
#: alone would give r ~ 8 mm; the stuck sheaves next to the measuring sheave hold part of the
#: drop, so the model needs a little more.
DEFAULT_FRICTION_RADIUS_M = 0.0087

# indices into the scalar parameter vector of the kernels
_P_THETA, _P_EA, _P_C1, _P_C2, _P_C3, _P_NONLIN, _P_BETA, _P_FRIC, _P_MUK, _P_MUS, _P_LAM, \
    _P_MZ, _P_G, _P_MAXIT, _P_TOL, _P_ZFREE, _P_ALLPI, _P_HOLD = range(18)
_N_PAR = 18
# rows of the per-segment work array
_S_G, _S_TS = range(2)          # conductance or stiffness, predictor tension
_N_WS = 2
# rows of the per-sheave work array
_H_D, _H_LO, _H_UP, _H_BC, _H_RHS, _H_FKH, _H_FS, _H_FN, _H_CP, _H_Y, _H_YY, _H_V1 = range(12)
_N_WH = 12
# counters
_C_STEPS, _C_ITER, _C_NONCONV, _C_MAXIT, _C_HELD = range(5)


@dataclass(frozen=True)
class SheaveProperties:
    """One sheave type used throughout the reeving (config ``sheave``).

    Attributes
    ----------
    radius_m : float
        Pitch radius R [m] (u = R phi).
    inertia_kg_m2 : float
        Mass moment of inertia J [kg m^2]; the wire sees the mass J / R^2.
    friction_radius_m : float
        Arm r [m] of the friction moment M_fric = mu F_pin r (eq. 2.23); only mu r / R matters.
    """

    radius_m: float = 0.85
    inertia_kg_m2: float = 400.0
    friction_radius_m: float = DEFAULT_FRICTION_RADIUS_M

    def __post_init__(self) -> None:
        if not self.radius_m > 0.0 or not self.inertia_kg_m2 >= 0.0:
            raise ValueError("radius_m must be > 0 and inertia_kg_m2 >= 0")
        if not 0.0 <= self.friction_radius_m < self.radius_m:
            raise ValueError("friction_radius_m must lie in [0, radius_m)")


@dataclass(frozen=True)
class SolverSettings:
    """Numerical settings of the sheave-chain time stepping.

    Attributes
    ----------
    time_step_s : float
        Largest internal step h [s]; ``step(dt)`` takes ceil(dt / h) equal sub-steps.
    theta : float
        Implicitness of the theta-method, in (0.5, 1]; 1 is backward Euler.
    max_active_set_iterations : int
        Bound on the stick/slip iterations per step (then the step is counted as not converged
        and the last iterate is kept).
    stick_tolerance : float
        Relative tolerance on the static friction limit in the stick test.
    hold_stuck_circuits : bool
        Skip the sub-steps of a circuit at rest whose sheaves provably stay stuck through an
        interval (linear wire, friction on, its payout held; see :func:`_stays_stuck`): the
        same results to the last bit, faster.  False: every sub-step runs in full (the
        reference the held path is tested against).
    """

    time_step_s: float = 0.002
    theta: float = 0.52
    max_active_set_iterations: int = 60
    stick_tolerance: float = 1e-9
    hold_stuck_circuits: bool = True

    def __post_init__(self) -> None:
        if not self.time_step_s > 0.0:
            raise ValueError("time_step_s must be > 0")
        if not 0.5 <= self.theta <= 1.0:
            raise ValueError("theta must lie in [0.5, 1]")
        if self.max_active_set_iterations < 1:
            raise ValueError("max_active_set_iterations must be >= 1")


@dataclass(frozen=True)
class CircuitForces:
    """Outputs of one prescribed-block interval (:meth:`ReevingModel.step_prescribed`).

    Attributes
    ----------
    fall_force_N : ndarray, shape (n_circuits,)
        Sum of each circuit's fall tensions [N]: the force its falls put on the block (up).
    stiffness_N_per_m : ndarray, shape (n_circuits,)
        Frictionless quasi-static tangent ``-d(fall_force)/dz`` [N/m] of each circuit at the end
        (sheaves free: ``n_falls^2 / sum_j 1 / k_j``; 0 if a segment is slack).  The matching
        tangent damping is ``damping_beta_s * stiffness`` (stiffness-proportional dashpots).
    measuring_wire_force_N, pin_force_N : ndarray, shape (n_sensors,)
        Wire force ``(T_in + T_out) / 2`` and load-pin force ``(T_in + T_out) cos beta`` [N].
    n_stuck : int
        Number of stuck sheaves.
    """

    fall_force_N: np.ndarray
    stiffness_N_per_m: np.ndarray
    measuring_wire_force_N: np.ndarray
    pin_force_N: np.ndarray
    n_stuck: int


@dataclass(frozen=True)
class ReevingRun:
    """Time histories recorded by :meth:`ReevingModel.run` at the requested output times.

    Attributes
    ----------
    t_s : ndarray, shape (n_t,)
    block_z_m, block_velocity_m_per_s : ndarray, shape (n_t,)
    fall_force_sum_N : ndarray, shape (n_t,)
        Sum of all fall tensions (force of the reeving on the block).
    n_stuck : ndarray of int, shape (n_t,)
        Number of stuck sheaves.
    measuring_wire_force_N : ndarray, shape (n_t, n_sensors)
        Wire force at each measuring sheave, ``0.5 F_pin / cos beta`` (eq. 3.1).
    pin_force_N : ndarray, shape (n_t, n_sensors)
        Force on each load pin in its measuring direction.
    segment_tension_N : ndarray, shape (n_t, n_segments) or None
        All segment tensions (only with ``record_tensions=True``).
    sheave_displacement_m : ndarray, shape (n_t, n_sheaves) or None
        Wire displacement u = R phi over every sheave (only with ``record_sheaves=True``).
    """

    t_s: np.ndarray
    block_z_m: np.ndarray
    block_velocity_m_per_s: np.ndarray
    fall_force_sum_N: np.ndarray
    n_stuck: np.ndarray
    measuring_wire_force_N: np.ndarray
    pin_force_N: np.ndarray
    segment_tension_N: np.ndarray | None
    sheave_displacement_m: np.ndarray | None = None


def payout_ramp_m(t_s, start_s: float, distance_m: float, speed_m_per_s: float,
                  ramp_s: float = 1.0) -> np.ndarray:
    """Winch payout [m] of one operation: cosine speed ramps, constant speed in between.

    The speed rises as ``V (1 - cos(pi s / ramp)) / 2`` over ``ramp_s``, stays at ``V`` and falls
    the same way, so that the operation pays out ``distance_m`` (negative: hoisting) in
    ``|distance_m| / V + ramp_s`` seconds from ``start_s``.  ``ramp_s = 0`` gives the linear
    payout of thesis Fig. 4.16 (speed steps).

    Parameters
    ----------
    t_s : array_like
        Times [s], any shape.
    start_s : float
        Start of the operation [s].
    distance_m : float
        Payout per winch [m] (+ lowering, - hoisting).
    speed_m_per_s : float
        Plateau winch speed V > 0 [m/s].
    ramp_s : float
        Duration of each speed ramp [s], at most |distance| / V.

    Returns
    -------
    numpy.ndarray
        Payout [m], same shape as ``t_s``.
    """
    t = np.asarray(t_s, dtype=float)
    v = float(speed_m_per_s)
    d = abs(float(distance_m))
    ta = float(ramp_s)
    if not v > 0.0 or not 0.0 <= ta <= d / v:
        raise ValueError("need speed_m_per_s > 0 and 0 <= ramp_s <= |distance_m| / speed")
    total = d / v + ta
    s = np.clip(t - start_s, 0.0, total)
    if ta == 0.0:
        x = v * s
    else:
        def ramp(q):   # distance covered q seconds into a ramp-up
            return 0.5 * v * (q - ta / np.pi * np.sin(np.pi * q / ta))
        x = np.where(s < ta, ramp(s), 0.5 * v * ta + v * (s - ta))
        x = np.where(s > total - ta, d - ramp(np.clip(total - s, 0.0, ta)), x)
    return np.sign(distance_m) * x


# --------------------------------------------------------------------------------------------
# kernels
# --------------------------------------------------------------------------------------------

@njit(cache=True, error_model="numpy", _nrt=False)
def _solve_step(sh_off, lo, d, up, bc, rhs, fkh, stuck, dz, rz, z_free, w_fixed, cp, y, yy, v1):
    """Solve a bordered tridiagonal system in O(N): Thomas per circuit + Schur complement for w.

    Used by the statics and the heave-mode estimate (the time step has its own solve inside
    :func:`_interval`).

    Sheave rows read ``lo[i] v[i-1] + d[i] v[i] + up[i] v[i+1] + bc[i] w_c = rhs[i] - fkh[i]``
    (``lo`` of a circuit's first row and ``up`` of its last row are 0; ``w_c`` the block velocity
    seen by circuit c); a row with ``stuck[i] != 0`` is replaced by ``v[i] = 0``.

    * ``z_free``: one block velocity w for all circuits with the block row
      ``sum_i bc[i] v[i] + dz w = rz`` (symmetric border).  With ``A y = rhs - fkh`` and
      ``A yy = bc`` (two right-hand sides of one Thomas sweep), ``w = (rz - bc.y) / (dz - bc.yy)``
      and ``v = y - yy w`` (Sherman-Morrison).  Returns (w, dz - bc.yy).
    * otherwise circuit c's block velocity is prescribed, ``w_c = w_fixed[c]`` (shape
      (n_circuits,)): one Thomas sweep of ``A v = rhs - fkh - bc w_c`` per circuit.  Returns
      (w_fixed[0], dz).

    Writes v1 (cp, y, yy are scratch).
    """
    n_c = sh_off.size - 1
    if not z_free:
        for c in range(n_c):
            o = sh_off[c]
            e = sh_off[c + 1]
            wc = w_fixed[c]
            cprev = 0.0
            yprev = 0.0
            for i in range(o, e):
                if stuck[i] != 0:
                    cprev = 0.0
                    yprev = 0.0
                else:
                    lw = lo[i]
                    inv = 1.0 / (d[i] - lw * cprev)
                    cprev = up[i] * inv
                    yprev = (rhs[i] - fkh[i] - bc[i] * wc - lw * yprev) * inv
                cp[i] = cprev
                y[i] = yprev
            ynext = 0.0
            for i in range(e - 1, o - 1, -1):
                ynext = y[i] - cp[i] * ynext
                v1[i] = ynext
        return w_fixed[0], dz
    s = dz
    num = rz
    for c in range(n_c):
        o = sh_off[c]
        e = sh_off[c + 1]
        cprev = 0.0
        yprev = 0.0
        yyprev = 0.0
        for i in range(o, e):
            if stuck[i] != 0:
                cprev = 0.0
                yprev = 0.0
                yyprev = 0.0
            else:
                lw = lo[i]
                inv = 1.0 / (d[i] - lw * cprev)
                cprev = up[i] * inv
                yprev = (rhs[i] - fkh[i] - lw * yprev) * inv
                yyprev = (bc[i] - lw * yyprev) * inv
            cp[i] = cprev
            y[i] = yprev
            yy[i] = yyprev
        ynext = 0.0
        yynext = 0.0
        for i in range(e - 1, o - 1, -1):
            ynext = y[i] - cp[i] * ynext
            yynext = yy[i] - cp[i] * yynext
            y[i] = ynext
            yy[i] = yynext
            s -= bc[i] * yynext
            num -= bc[i] * ynext
    w = num / s
    for i in range(sh_off[n_c]):
        v1[i] = y[i] - yy[i] * w
    return w, s


@njit(cache=True, error_model="numpy", _nrt=False)
def _boundary(p, lw, rw, pl, pr):
    """Boundary displacements per circuit: +payout at node 0, -payout at node n+1, 0 anchored."""
    for c in range(lw.size):
        pl[c] = p[lw[c]] if lw[c] >= 0 else 0.0
        pr[c] = -p[rw[c]] if rw[c] >= 0 else 0.0


@njit(cache=True, error_model="numpy", _nrt=False)
def _segment_terms(ua, ub, va, vb, dsa, dsb, vsa, vsb, geo_j, wire_j, a, z, w, dzp, wp, nonlin,
                   ea, c1, c2, c3, beta, hth):
    """One segment of a step (scalars; inlined into the step loop).

    ua, ub, va, vb : displacement [m] and velocity [m/s] of its two end nodes (state);
    dsa, dsb, vsa, vsb : their predictor displacement increments and velocities; geo_j, wire_j
    : G_j, W_j [m]; a : fall flag; z, w : block height/velocity of the circuit, dzp, wp : their
    predictor increment and velocity.  Returns (trial tension, tension, conductance
    g = h theta (c + h theta k), predictor tension T*), the last three 0 for a slack segment.
    """
    du = ua - ub
    inv_l = 1.0 / (wire_j + du)
    e = geo_j - wire_j - du - a * z
    if nonlin:
        tel, kt = _tension_tangent(e * inv_l, True, ea, c1, c2, c3)
    else:
        tel = ea * (e * inv_l)
        kt = ea
    k = kt * inv_l
    cc = beta * k
    tr = tel + cc * (-(va - vb) - a * w)
    act = tr >= 0.0
    t_ = tr if act else 0.0
    g_ = hth * (cc + hth * k) if act else 0.0
    ts_ = (tel + k * (-(dsa - dsb) - a * dzp) + cc * (-(vsa - vsb) - a * wp)) if act else 0.0
    return tr, t_, g_, ts_


@njit(cache=True, error_model="numpy", _nrt=False)
def _state_segment(ua, ub, va, vb, geo_j, wire_j, a, z, w, nonlin, ea, c1, c2, c3, beta):
    """Trial tension, tension and compliance 1 / k [m/N] (inf if slack) of one segment of the
    state (scalars; inlined)."""
    du = ua - ub
    length = wire_j + du
    inv_l = 1.0 / length
    tel, kt = _tension_tangent((geo_j - wire_j - du - a * z) * inv_l, nonlin, ea, c1, c2, c3)
    tr = tel + beta * kt * inv_l * (-(va - vb) - a * w)
    act = tr > 0.0
    return tr, tr if act else 0.0, length / kt if act else np.inf


@njit(cache=True, error_model="numpy", _nrt=False)
def _state_tensions(sh_off, seg_off, geo, wire, afall, par, pl, pr, bvel, u, v, zw, tension,
                    trial, compliance, want_compliance, work):
    """Tensions of the current state: trial = T_el(e/L) + beta k de/dt, tension = max(0, trial).

    pl, pr : (n_circuits,) boundary displacements [m]; bvel : (2, n_circuits) boundary
    velocities [m/s] (node 0, node n+1) of the last step; zw : (2, n_circuits) block height and
    velocity seen by each circuit.  With ``want_compliance``, compliance : (n_circuits,) is
    written: ``sum_j 1 / k_j`` [m/N] over the circuit's segments (tangent k_j = dT/de; inf if a
    segment is slack).  work : (n_segments,) scratch.
    """
    n_c = sh_off.size - 1
    nonlin = par[_P_NONLIN] > 0.5
    beta = par[_P_BETA]
    ea, c1, c2, c3 = par[_P_EA], par[_P_C1], par[_P_C2], par[_P_C3]
    for c in range(n_c):
        o = sh_off[c]
        e_last = sh_off[c + 1] - 1
        so = seg_off[c]
        se = seg_off[c + 1]
        z = zw[0, c]
        w = zw[1, c]
        # end segments (boundary nodes), then the interior ones (sheaves j - c - 1, j - c;
        # unsigned indices so that the loop vectorises)
        trial[so], tension[so], work[so] = _state_segment(
            pl[c], u[o], bvel[0, c], v[o], geo[so], wire[so], afall[so], z, w, nonlin, ea, c1,
            c2, c3, beta)
        j = se - 1
        trial[j], tension[j], work[j] = _state_segment(
            u[e_last], pr[c], v[e_last], bvel[1, c], geo[j], wire[j], afall[j], z, w, nonlin,
            ea, c1, c2, c3, beta)
        cu1 = uint64(c + 1)
        cu = uint64(c)
        if nonlin:
            for j in range(uint64(so + 1), uint64(se - 1)):
                ia = j - cu1
                ib = j - cu
                trial[j], tension[j], work[j] = _state_segment(
                    u[ia], u[ib], v[ia], v[ib], geo[j], wire[j], afall[j], z, w, True, ea, c1,
                    c2, c3, beta)
        else:
            for j in range(uint64(so + 1), uint64(se - 1)):
                ia = j - cu1
                ib = j - cu
                trial[j], tension[j], work[j] = _state_segment(
                    u[ia], u[ib], v[ia], v[ib], geo[j], wire[j], afall[j], z, w, False, ea, c1,
                    c2, c3, beta)
        if want_compliance:
            comp = 0.0
            for j in range(so, se):
                comp += work[j]
            compliance[c] = comp


@njit(cache=True, error_model="numpy", _nrt=False)
def _twist_setup(sh_off, cbuf, c, n_c, z_free, v1e):
    """Index ranges of circuit c's two-ended elimination (unsigned): (first row o, end e,
    middle row m, rows above m, rows below m, prescribed block velocity).  A circuit whose
    sheaves are all stuck gets m = e and empty chains, and its v1 = 0 is written."""
    one = uint64(1)
    o = uint64(sh_off[c])
    e = uint64(sh_off[c + 1])
    if cbuf[6, c] == 0.0:
        q0 = uint64(2 * c + 1)
        for i in range(o, e):
            v1e[i + q0] = 0.0
        return o, e, e, uint64(0), uint64(0), 0.0
    m = o + (e - o) // uint64(2)
    wc = 0.0 if z_free else cbuf[4, c]
    return o, e, m, m - o, e - one - m, wc


@njit(cache=True, error_model="numpy", _nrt=False)
def _elim_row(stuck_i, d_i, g_near, g_far, r_i, b_i, c_prev, y_prev, yy_prev):
    """One elimination step (scalars; inlined): row ``-g_near x_prev + d x - g_far x_next = r``
    (right-hand sides r, b) after the previous row was reduced to
    ``x_prev = y_prev - c_prev x``; returns the new (c, y, yy).  A stuck row is x = 0."""
    if stuck_i != 0:
        return 0.0, 0.0, 0.0
    inv = 1.0 / (d_i + g_near * c_prev)
    return -g_far * inv, (r_i + g_near * y_prev) * inv, (b_i + g_near * yy_prev) * inv


@njit(cache=True, error_model="numpy", _nrt=False)
def _middle_row(stuck_m, d_m, g_lo, g_up, r_m, b_m, ca, ya, yya, cb, yb, yyb):
    """Middle row of the two-ended elimination (scalars; inlined): with
    ``x_(m-1) = ya - ca x_m`` and ``x_(m+1) = yb - cb x_m`` from the two chains, returns
    (x_m, xx_m) for the right-hand sides r and b (0 if the row is stuck)."""
    if stuck_m != 0:
        return 0.0, 0.0
    inv = 1.0 / (d_m + g_lo * ca + g_up * cb)
    return (r_m + g_lo * ya + g_up * yb) * inv, (b_m + g_lo * yya + g_up * yyb) * inv


@njit(cache=True, error_model="numpy", _nrt=False)
def _stays_stuck_segment(ua, ub, geo_j, wire_j, a, ea, beta, z_c, w_c, c_ts, d2):
    """Tension, predictor tension, a k and whether it may go slack, of one segment of a circuit
    at rest (scalars; inlined into :func:`_stays_stuck`)."""
    du = ua - ub
    kk = ea * (1.0 / (wire_j + du))
    tel = kk * (geo_j - wire_j - du - a * z_c)
    tsz = a * kk
    t_c = tel - beta * tsz * w_c
    ts_c = tel - c_ts * tsz * w_c
    slack = not t_c - tsz * d2 > 1e-8 * abs(t_c) + 1e-6
    return t_c, ts_c, tsz, slack


@njit(cache=True, error_model="numpy", _nrt=False)
def _stays_stuck(o, e, so, se, cu, pl, pr, u, geo, wire, afall, cwrap, rho, all_pi, ea, beta,
                 mu_s, h, hth, a_pred, b_pred, z_c, dz, w_c, dw, wc_c, dwc, t_s, ts_s, k_s):
    """Whether every sheave of a circuit at rest stays stuck through an interval (inlined into
    :func:`_interval`; ``o, e`` its sheaves, ``so, se`` its segments, ``cu`` its index, all
    unsigned; t_s, ts_s, k_s : (n_segments,) scratch).

    The circuit's sheaves are all stuck with v = 0 and its ends do not move (payout held), so
    every segment keeps its length L_j, and for the linear wire its tension and predictor
    tension are affine in the block height z and velocity w of a step's start state, and each
    sheave's stick reaction (what :func:`_interval` computes as ``row residual / h``) is affine
    in them and in the step's prescribed velocity w_c (k_j = EA / L_j, c_j = beta k_j)::

        T_j  = k_j (G_j - W_j - du_j - a_j z) - beta a_j k_j w
        T*_j = k_j (G_j - W_j - du_j - a_j z) - (a_pred + beta b_pred) a_j k_j w
        r_i  = bc_i w_c / h - (T*_out - T*_in),
        bc_i = a_out g_out - a_in g_in = h theta (beta + h theta) (a_out k_out - a_in k_in)

    The sub-steps' (z, w, w_c) lie in the box centre +- (dz, dw, dwc).  True only if over the
    whole box every segment stays taut and every reaction stays below the static limit
    ``mu_stat |F_pin| r / R`` (|F_pin| is 1-Lipschitz in the two tensions) by a margin of 1e-8
    of the tensions, far above the round-off between this form and the step's own expressions.
    Then each sub-step's stick test passes and the step leaves the circuit's sheaves as they
    are: the caller skips them (the same state to the last bit).
    """
    one = uint64(1)
    c_ts = a_pred + beta * b_pred
    d2 = dz + beta * dw                     # |dT/dz| dz + |dT/dw| dw = a k d2
    d1 = dz + c_ts * dw                     # the same for T*
    hb = hth * (beta + hth)
    n_bad = 0
    t_s[so], ts_s[so], k_s[so], bad = _stays_stuck_segment(
        pl, u[o], geo[so], wire[so], afall[so], ea, beta, z_c, w_c, c_ts, d2)
    n_bad += bad
    j = se - one
    t_s[j], ts_s[j], k_s[j], bad = _stays_stuck_segment(
        u[e - one], pr, geo[j], wire[j], afall[j], ea, beta, z_c, w_c, c_ts, d2)
    n_bad += bad
    cu1 = cu + one
    for j in range(so + one, se - one):
        ia = j - cu1
        ib = j - cu
        t_s[j], ts_s[j], k_s[j], bad = _stays_stuck_segment(
            u[ia], u[ib], geo[j], wire[j], afall[j], ea, beta, z_c, w_c, c_ts, d2)
        n_bad += bad
    for i in range(o, e):
        j = i + cu
        ti = t_s[j]
        to = t_s[j + one]
        dk = k_s[j + one] - k_s[j]
        bcw = hb * dk * wc_c / h
        r_c = bcw - (ts_s[j + one] - ts_s[j])
        d_r = abs(dk) * (hb / h * dwc + d1)
        if all_pi:
            f_c = ti + to
        else:
            f2 = ti * ti + to * to - 2.0 * ti * to * cwrap[i]
            f_c = math.sqrt(f2) if f2 > 0.0 else 0.0
        f_lo = (f_c - (k_s[j] + k_s[j + one]) * d2) * rho[i]
        margin = 1e-8 * (abs(ti) + abs(to) + abs(bcw)) + 1e-6
        n_bad += not abs(r_c) + d_r + margin < mu_s * f_lo
    return n_bad == 0


@njit(cache=True, error_model="numpy", _nrt=False)
def _interval(dt, h_max, pay_end, z_end, w_end, fh0, fh1, p_cur, sh_off, seg_off, lw, rw, geo,
              wire, afall, msh, cwrap, rho, par, u, v, zw, bvel, stuck, sgn, tension, trial, cnt,
              pbuf, cbuf, v1e, gg, tss, dd, bc, rhs, fkh, fs, fn, cp, yv, yy):
    """Advance the state by one interval dt [s] in ceil(dt / h_max) equal steps h.

    Parameters (arrays are read or written in place; nothing is allocated)
    ----------
    dt, h_max : interval and largest step [s].
    pay_end : (n_winches,) payout [m] at the end, ramped linearly from p_cur (updated in place).
    z_end : (n_circuits,) block height seen by each circuit at the end [m], ``z_end[0]`` NaN:
        free block.
    w_end : (n_circuits,) block velocity per circuit at the end [m/s], or ``w_end[0]`` NaN.
        Without it the heights are ramped linearly over the interval and the state's w is the
        theta-method's own, ``(z1 - z0) / (theta h) - (1 - theta) / theta w0``; with it they
        follow the cubic Hermite curve from (z, w) of the state to (z_end, w_end) and the
        state's w is its slope.  Inside a prescribed step only the mean block velocity
        ``(z1 - z0) / h`` enters (theta point), whatever the state's w.
    fh0, fh1 : external block force at the start/end [N, up +], linear (taken at the theta
        point of each step).
    sh_off, seg_off, lw, rw, geo, wire, afall, msh, cwrap, rho, par : topology and parameters
        as in :class:`ReevingModel`.
    u, v : (n_sheaves,) state [m, m/s]; zw : (2, n_circuits) block z [m] and w [m/s] seen by
        each circuit (all equal for the free block); bvel : (2, n_circuits) boundary
        velocities of the last step [m/s]; stuck, sgn : (n_sheaves,) int8 stick flag and slip
        direction; tension : (n_segments,) work here (the callers recompute the state's
        tensions after the interval); trial : (n_segments,) not used here.
    cnt : int64 counters (steps, iterations, non-converged steps, most iterations, held
        steps).
    pbuf (6, max(n_winches, n_circuits)), cbuf (10, n_circuits) rows 0-4, 6-9 : work (z, w
        at the start; z, w targets of the step; prescribed w of the step; free sheaves, moving
        sheaves (v != 0 at the start of the step), inconsistent sheaves, and 1 for a circuit
        held through the interval (prescribed block) or 2 while a chunk is taken held (free
        block), per circuit; a free block's held chunk keeps its z range in rows 0-1).
    v1e : (n_sheaves + 2 n_circuits,) work: the new velocities in a padded node layout, node
        k = 0 .. n+1 of circuit c (boundary, sheaves, boundary) at
        ``sheave_offset[c] + 2 c + k`` (sheave i at ``i + 2 c + 1``; the boundary nodes hold
        0), so that the neighbours of every sheave exist.
    gg, tss : (n_segments,) work: conductance h theta (c + h theta k), predictor tension.
    dd, bc, rhs, fkh, fs, fn, cp, yv, yy : (n_sheaves,) work: (dd and fs not used: the
        diagonal ``m + g_in + g_out`` and the static limit ``mu_stat fn`` are recomputed where
        they are needed), block column and right-hand side of the sheave rows, h x kinetic
        friction force (read only for slipping rows), normal force x r / R, Thomas scratch,
        solutions (yy also holds the state a free block's held chunk may go back to).
    (Separate 1D arguments rather than rows of 2D arrays: LLVM vectorises the loops only
    over arguments; views made inside the function defeat its alias analysis.)

    Returns
    -------
    bool
        False as soon as a state tension or a block velocity is not finite (the integration
        stops there).

    Notes
    -----
    Everything of a step is in this one function (only scalar helpers, which LLVM inlines):
    a call between numba functions costs ~15-50 ns per array argument when they count
    references, which was a third of the step; these kernels are compiled with ``_nrt=False``
    (they allocate nothing), and a step is still not a call.  The loops over segments and
    sheaves carry no dependencies (and vectorise); only the tridiagonal sweeps, the slip-state
    update and the stick/slip decisions are sequential.
    """
    n_w = p_cur.size
    n_c = sh_off.size - 1
    n_seg = seg_off[n_c]
    ONE = uint64(1)
    th = par[_P_THETA]
    beta = par[_P_BETA]
    nonlin = par[_P_NONLIN] > 0.5
    fric = par[_P_FRIC] > 0.5
    mu_k = par[_P_MUK]
    mu_s = par[_P_MUS]
    lam = par[_P_LAM]
    mz = par[_P_MZ]
    max_it = int(par[_P_MAXIT])
    tol = par[_P_TOL]
    ea, c1, c2, c3 = par[_P_EA], par[_P_C1], par[_P_C2], par[_P_C3]
    nsub = int(math.ceil(dt / h_max - 1e-9))
    if nsub < 1:
        nsub = 1
    h = dt / nsub
    free = math.isnan(z_end[0])
    herm = (not free) and (not math.isnan(w_end[0]))
    z_free = free and par[_P_ZFREE] > 0.5
    held = free and not z_free                  # no falls: the block height is irrelevant
    a_pred = th * h * (1.0 - th)              # predictor q* = q0 + theta h (1 - theta) v0
    b_pred = 1.0 - th                         # v* = (1 - theta) v0
    hth = h * th
    n_sh = sh_off[n_c]
    all_pi = par[_P_ALLPI] > 0.5
    for c in range(n_c):
        cbuf[0, c] = zw[0, c]
        cbuf[1, c] = zw[1, c]
        v1e[sh_off[c] + 2 * c] = 0.0            # boundary nodes of the padded layout
        v1e[sh_off[c + 1] + 2 * c + 1] = 0.0
        cbuf[9, c] = 0.0
    # ---- circuits at rest that stay stuck through the interval (prescribed block, friction,
    # linear wire): their sub-steps change nothing but the block height they see, so they are
    # skipped below (cbuf[9] = 1).  At rest: every sheave stuck with v = 0, the payout at its
    # ends held and its boundary velocities 0.  The sub-steps' block motion (z, w at the start
    # of each step, the step's prescribed w) is that of the step loop below, the same
    # expressions; :func:`_stays_stuck` tests the stick reactions over its range.
    hold = par[_P_HOLD] > 0.5
    if hold and (not free) and fric and (not nonlin):
        for c in range(n_c):
            ql = lw[c]
            qr = rw[c]
            if ql >= 0 and pay_end[ql] != p_cur[ql]:
                continue
            if qr >= 0 and pay_end[qr] != p_cur[qr]:
                continue
            if bvel[0, c] != 0.0 or bvel[1, c] != 0.0:
                continue
            n_mov = 0
            for i in range(uint64(sh_off[c]), uint64(sh_off[c + 1])):
                n_mov += (stuck[i] == 0) | (v[i] != 0.0)
            if n_mov > 0:
                continue
            za = cbuf[0, c]
            zs = za
            ws = cbuf[1, c]
            z_lo = z_hi = zs
            w_lo = w_hi = ws
            wc_lo = math.inf
            wc_hi = -math.inf
            for s in range(nsub):
                f1 = (s + 1) / nsub
                if herm:
                    t2 = f1 * f1
                    t3 = t2 * f1
                    wa = cbuf[1, c] * dt
                    wb = w_end[c] * dt
                    zt = ((2.0 * t3 - 3.0 * t2 + 1.0) * za + (t3 - 2.0 * t2 + f1) * wa
                          + (3.0 * t2 - 2.0 * t3) * z_end[c] + (t3 - t2) * wb)
                    wt = ((6.0 * t2 - 6.0 * f1) * za + (3.0 * t2 - 4.0 * f1 + 1.0) * wa
                          + (6.0 * f1 - 6.0 * t2) * z_end[c] + (3.0 * t2 - 2.0 * f1) * wb) / dt
                else:
                    zt = za + (z_end[c] - za) * f1
                    wt = math.nan
                wcs = ((zt - zs) / h - (1.0 - th) * ws) / th
                wc_lo = min(wc_lo, wcs)
                wc_hi = max(wc_hi, wcs)
                zs = zt                         # (z, w) at the start of the next step
                ws = wcs if math.isnan(wt) else wt
                if s < nsub - 1:
                    z_lo = min(z_lo, zs)
                    z_hi = max(z_hi, zs)
                    w_lo = min(w_lo, ws)
                    w_hi = max(w_hi, ws)
                else:                           # the state at the end of the interval
                    cbuf[2, c] = zs
                    cbuf[3, c] = ws
            # (finite, as the step loop checks: otherwise the steps find the NaN)
            if not (abs(w_lo) < 1e300 and abs(w_hi) < 1e300 and abs(wc_lo) < 1e300
                    and abs(wc_hi) < 1e300 and abs(z_lo) < 1e300 and abs(z_hi) < 1e300
                    and abs(zs) < 1e300 and abs(ws) < 1e300):
                continue
            pl = p_cur[ql] if ql >= 0 else 0.0
            pr = -p_cur[qr] if qr >= 0 else 0.0
            if _stays_stuck(uint64(sh_off[c]), uint64(sh_off[c + 1]), uint64(seg_off[c]),
                            uint64(seg_off[c + 1]), uint64(c), pl, pr, u, geo, wire, afall,
                            cwrap, rho, all_pi, ea, beta, mu_s, h, hth, a_pred, b_pred,
                            0.5 * (z_lo + z_hi), 0.5 * (z_hi - z_lo), 0.5 * (w_lo + w_hi),
                            0.5 * (w_hi - w_lo), 0.5 * (wc_lo + wc_hi), 0.5 * (wc_hi - wc_lo),
                            tension, tss, gg):
                cbuf[9, c] = 1.0
        n_held = 0
        for c in range(n_c):
            n_held += cbuf[9, c] == 1.0
        if n_held == n_c:
            # every circuit stays stuck: the steps would only move the block height they see
            # to the values found above (and the boundary velocities stay 0)
            for c in range(n_c):
                zw[0, c] = cbuf[2, c]
                zw[1, c] = cbuf[3, c]
                bvel[0, c] = 0.0
                bvel[1, c] = 0.0
            cnt[_C_STEPS] += nsub
            cnt[_C_ITER] += nsub
            cnt[_C_HELD] += nsub
            if cnt[_C_MAXIT] < 1:
                cnt[_C_MAXIT] = 1
            for q in range(n_w):
                p_cur[q] = pay_end[q]
            return True
    # ---- a free block with every circuit at rest (the whole payout held): chunks of up to 5
    # sub-steps are first taken with the sheaves held (cbuf[9] = 2: only the segments and the
    # block row), recording the range of the block's (z, w) at the steps' starts and of its new
    # velocity; if :func:`_stays_stuck` passes over that range for every circuit, these were
    # the full algorithm's steps (the same state to the last bit), otherwise the chunk is taken
    # again from its start by the full algorithm.  yy holds the state to go back to.
    chunk_free = hold and z_free and fric and (not nonlin) and n_sh >= 2 * n_c + 4
    if chunk_free:
        for q in range(n_w):
            if pay_end[q] != p_cur[q]:
                chunk_free = False
        for c in range(n_c):
            if bvel[0, c] != 0.0 or bvel[1, c] != 0.0:
                chunk_free = False
    s = 0
    s_chunk = 0
    chunk_end = 0
    held_chunk = False
    w_lo = w_hi = wc_lo = wc_hi = 0.0
    while s < nsub:
        if chunk_free and s == chunk_end:
            n_mov = 0
            for i in range(n_sh):
                n_mov += (stuck[i] == 0) | (v[i] != 0.0)
            rest = n_mov == 0
            s_chunk = s
            chunk_end = min(s + 5, nsub)
            held_chunk = rest
            for c in range(n_c):
                cbuf[9, c] = 2.0 if rest else 0.0
                if rest:
                    yy[c] = zw[0, c]
                    yy[n_c + c] = zw[1, c]
                    cbuf[0, c] = zw[0, c]       # z range of the chunk per circuit
                    cbuf[1, c] = zw[0, c]
            if rest:
                for q in range(4):
                    yy[2 * n_c + q] = cnt[q]
                w_lo = w_hi = zw[1, 0]
                for c in range(n_c):
                    w_lo = min(w_lo, zw[1, c])
                    w_hi = max(w_hi, zw[1, c])
                wc_lo = math.inf
                wc_hi = -math.inf
                for c in range(n_c):            # the segments' length terms (see below)
                    ql = lw[c]
                    qr = rw[c]
                    pl = p_cur[ql] + 0.0 if ql >= 0 else 0.0
                    pr = -(p_cur[qr] + 0.0) if qr >= 0 else 0.0
                    o = sh_off[c]
                    n = sh_off[c + 1] - o
                    for k in range(n + 1):
                        j = seg_off[c] + k
                        ua = pl if k == 0 else u[o + k - 1]
                        ub = pr if k == n else u[o + k]
                        du = ua - ub
                        inv_l = 1.0 / (wire[j] + du)
                        trial[j] = geo[j] - wire[j] - du
                        v1e[j] = inv_l
        f0 = s / nsub
        f1 = (s + 1) / nsub
        # ---- boundary displacements (payout ramp) and prescribed block heights of the step
        for q in range(n_w):
            dp = pay_end[q] - p_cur[q]
            pbuf[0, q] = p_cur[q] + dp * f0
            pbuf[1, q] = p_cur[q] + dp * f1
        for c in range(n_c):
            pbuf[2, c] = pbuf[0, lw[c]] if lw[c] >= 0 else 0.0       # node 0, start
            pbuf[3, c] = -pbuf[0, rw[c]] if rw[c] >= 0 else 0.0      # node n+1, start
            pbuf[4, c] = pbuf[1, lw[c]] if lw[c] >= 0 else 0.0       # node 0, end
            pbuf[5, c] = -pbuf[1, rw[c]] if rw[c] >= 0 else 0.0      # node n+1, end
            if free:
                cbuf[2, c] = math.nan
                cbuf[3, c] = math.nan
            elif herm:
                t2 = f1 * f1
                t3 = t2 * f1
                za = cbuf[0, c]
                wa = cbuf[1, c] * dt
                wb = w_end[c] * dt
                cbuf[2, c] = ((2.0 * t3 - 3.0 * t2 + 1.0) * za + (t3 - 2.0 * t2 + f1) * wa
                              + (3.0 * t2 - 2.0 * t3) * z_end[c] + (t3 - t2) * wb)
                cbuf[3, c] = ((6.0 * t2 - 6.0 * f1) * za + (3.0 * t2 - 4.0 * f1 + 1.0) * wa
                              + (6.0 * f1 - 6.0 * t2) * z_end[c]
                              + (3.0 * t2 - 2.0 * f1) * wb) / dt
            else:
                za = cbuf[0, c]
                cbuf[2, c] = za + (z_end[c] - za) * f1
                cbuf[3, c] = math.nan
        f_hook = fh0 + (fh1 - fh0) * (s + th) / nsub

        # ---- segments: tensions of the state, linearisation about it, predictor tensions T*
        # and conductances g = h theta (c + h theta k) (slack: the segment carries nothing).
        # The first and last segment of a circuit end at its boundary nodes (drum or dead end,
        # moving over the step from p0 to p1); the interior ones join sheaves i - 1 and i.
        nbad = 0                # non-finite trial tensions (a NaN would be masked as slack)
        if held_chunk and s > s_chunk:
            # a held chunk's later steps: every sheave stuck with v = 0 and the ends held, so
            # each segment's length terms are those of the chunk's first step (cached below:
            # G - W - du in trial, 1 / L in v1e) and the step's velocity terms
            # vanish; the same expressions as _segment_terms with va = vb = 0 (exact zeros),
            # for the predictor tensions of the block row (the conductances stay those of the
            # first step: a segment going slack fails the chunk's test)
            for c in range(n_c):
                z = zw[0, c]
                w = zw[1, c]
                dzp = a_pred * w
                wp = b_pred * w
                for j in range(uint64(seg_off[c]), uint64(seg_off[c + 1])):
                    a = afall[j]
                    inv_l = v1e[j]
                    tel = ea * ((trial[j] - a * z) * inv_l)
                    kj = ea * inv_l
                    cc = beta * kj
                    tr = tel + cc * (-(a * w))
                    nbad += 0 if abs(tr) < math.inf else 1
                    tss[j] = (tel + kj * (-(a * dzp))) + cc * (-(a * wp)) if tr >= 0.0 else 0.0
        else:
            for c in range(n_c):
                o = sh_off[c]
                so = seg_off[c]
                se = seg_off[c + 1]
                z = zw[0, c]
                w = zw[1, c]
                if not z_free:
                    zt = z if held else cbuf[2, c]
                    cbuf[4, c] = ((zt - z) / h - (1.0 - th) * w) / th      # prescribed w of step
                dzp = a_pred * w
                wp = b_pred * w
                pl0 = pbuf[2, c]
                pl1 = pbuf[4, c]
                pr0 = pbuf[3, c]
                pr1 = pbuf[5, c]
                vl = (pl1 - pl0) / h
                vr = (pr1 - pr0) / h
                if cbuf[9, c] == 1.0:               # stays stuck: nothing else of it is needed
                    bvel[0, c] = vl
                    bvel[1, c] = vr
                    continue
                e_last = sh_off[c + 1] - 1
                # first segment: boundary node 0 -> sheave o
                tr, t_, g_, ts_ = _segment_terms(pl0, u[o], bvel[0, c], v[o], th * (pl1 - pl0),
                                                 a_pred * v[o], vl, b_pred * v[o], geo[so],
                                                 wire[so], afall[so], z, w, dzp, wp, nonlin, ea,
                                                 c1, c2, c3, beta, hth)
                nbad += 0 if abs(tr) < math.inf else 1
                tension[so] = t_
                gg[so] = g_
                tss[so] = ts_
                # last segment: sheave e_last -> boundary node n+1
                tr, t_, g_, ts_ = _segment_terms(u[e_last], pr0, v[e_last], bvel[1, c],
                                                 a_pred * v[e_last], th * (pr1 - pr0),
                                                 b_pred * v[e_last], vr, geo[se - 1], wire[se - 1],
                                                 afall[se - 1], z, w, dzp, wp, nonlin, ea, c1, c2,
                                                 c3, beta, hth)
                nbad += 0 if abs(tr) < math.inf else 1
                tension[se - 1] = t_
                gg[se - 1] = g_
                tss[se - 1] = ts_
                bvel[0, c] = vl                     # boundary velocities of this step
                bvel[1, c] = vr
                # interior segments j join sheaves j - c - 1 and j - c (unsigned indices: no
                # negative-index wrap-around, so the loop vectorises)
                cu1 = uint64(c + 1)
                cu = uint64(c)
                if nonlin:
                    for j in range(uint64(so + 1), uint64(se - 1)):
                        ia = j - cu1
                        ib = j - cu
                        va = v[ia]
                        vb = v[ib]
                        tr, t_, g_, ts_ = _segment_terms(u[ia], u[ib], va, vb, a_pred * va,
                                                         a_pred * vb, b_pred * va, b_pred * vb,
                                                         geo[j], wire[j], afall[j], z, w, dzp, wp,
                                                         True, ea, c1, c2, c3, beta, hth)
                        nbad += 0 if abs(tr) < math.inf else 1
                        tension[j] = t_
                        gg[j] = g_
                        tss[j] = ts_
                else:
                    for j in range(uint64(so + 1), uint64(se - 1)):
                        ia = j - cu1
                        ib = j - cu
                        va = v[ia]
                        vb = v[ib]
                        tr, t_, g_, ts_ = _segment_terms(u[ia], u[ib], va, vb, a_pred * va,
                                                         a_pred * vb, b_pred * va, b_pred * vb,
                                                         geo[j], wire[j], afall[j], z, w, dzp, wp,
                                                         False, ea, c1, c2, c3, beta, hth)
                        nbad += 0 if abs(tr) < math.inf else 1
                        tension[j] = t_
                        gg[j] = g_
                        tss[j] = ts_
        # block row sums of the free block (four partial sums: no long latency chain); a
        # prescribed block needs none
        sum_ag = 0.0
        sum_at = 0.0
        if z_free:
            s0 = 0.0
            s1 = 0.0
            s2 = 0.0
            s3 = 0.0
            r0 = 0.0
            r1 = 0.0
            r2 = 0.0
            r3 = 0.0
            n4 = n_seg - n_seg % 4
            for j in range(0, n4, 4):
                s0 += afall[j] * gg[j]
                s1 += afall[j + 1] * gg[j + 1]
                s2 += afall[j + 2] * gg[j + 2]
                s3 += afall[j + 3] * gg[j + 3]
                r0 += afall[j] * tss[j]
                r1 += afall[j + 1] * tss[j + 1]
                r2 += afall[j + 2] * tss[j + 2]
                r3 += afall[j + 3] * tss[j + 3]
            for j in range(n4, n_seg):
                s0 += afall[j] * gg[j]
                r0 += afall[j] * tss[j]
            sum_ag = (s0 + s1) + (s2 + s3)
            sum_at = (r0 + r1) + (r2 + r3)
        # a NaN or inf in a trial tension (or a block sum) stops the integration
        check = sum_at if nbad == 0 else math.nan

        # ---- sheave rows of (M + h theta C + h^2 theta^2 K) v1 = M v0 + h F* (+ h r) and the
        # friction limits from the state's tensions (sheave i of circuit c: in-segment i + c)
        for c in range(n_c):
            if cbuf[9, c] != 0.0:
                continue
            cu = uint64(c)
            for i in range(uint64(sh_off[c]), uint64(sh_off[c + 1])):
                j = i + cu
                gi = gg[j]
                go = gg[j + ONE]
                bc[i] = afall[j + ONE] * go - afall[j] * gi
                rhs[i] = msh[i] * v[i] + h * (tss[j + ONE] - tss[j])
                ti = tension[j]
                to = tension[j + ONE]
                if all_pi:          # 180 deg wraps: |F_pin| = T_in + T_out
                    fnr = (ti + to) * rho[i]
                else:
                    fn2 = ti * ti + to * to - 2.0 * ti * to * cwrap[i]
                    fnr = (math.sqrt(fn2) if fn2 > 0.0 else 0.0) * rho[i]
                fn[i] = fnr
        # slip state: a slipping sheave keeps slipping with mu(|v0|) (eq. 2.20); at rest it sticks
        for c in range(n_c):
            if cbuf[9, c] != 0.0:
                cbuf[6, c] = 0.0
                cbuf[7, c] = 0.0
                continue
            nf = 0
            ib = uint64(sh_off[c])
            ie = uint64(sh_off[c + 1])
            nmov = 0
            if fric:
                # (fkh of a stuck row is never read: the solve makes the row v = 0)
                for i in range(ib, ie):
                    mov = v[i] != 0.0
                    slip = (stuck[i] == 0) & mov
                    stuck[i] = 0 if slip else 1
                    nf += slip
                    nmov += mov
                if nf > 0:
                    # mu_kin where lambda |v| >= 38 (the Stribeck term is below round-off) ...
                    n_str = 0
                    for i in range(ib, ie):
                        vi = v[i]
                        sl = stuck[i] == 0
                        sg = 1 if vi > 0.0 else -1
                        sgn[i] = sg if sl else sgn[i]
                        fkh[i] = h * sg * mu_k * fn[i] if sl else 0.0
                        n_str += sl & (lam * abs(vi) < 38.0)
                    # ... and eq. 2.20 with its exponential for the slow ones
                    if n_str > 0 and mu_s != mu_k:
                        for i in range(ib, ie):
                            if stuck[i] == 0:
                                x = lam * abs(v[i])
                                if x < 38.0:
                                    mu = mu_k + (mu_s - mu_k) * math.exp(-x)
                                    fkh[i] = h * sgn[i] * mu * fn[i]
            else:
                for i in range(ib, ie):
                    fkh[i] = 0.0
                    nf += stuck[i] == 0
                nmov = 1
            cbuf[6, c] = nf
            cbuf[7, c] = nmov
        dz = mz + sum_ag
        rz = mz * zw[1, 0] + h * (sum_at - mz * par[_P_G] + f_hook)

        # ---- active set on the stick/slip state
        it = 0
        converged = False
        w1 = 0.0
        while it < max_it:
            it += 1
            # Solve the bordered system in O(N): rows ``lo v[i-1] + d v[i] + up v[i+1] + bc w_c
            # = rhs - fkh`` with lo = -g_in, up = -g_out (stuck rows: v[i] = 0).  Prescribed
            # block: w_c known, one tridiagonal solve per circuit.  Free block: solves for the
            # two right-hand sides rhs - fkh (y) and bc (yy); the block row
            # sum_i bc v + dz w = rz gives w = (rz - bc.y) / (dz - bc.yy) and v = y - yy w
            # (Sherman-Morrison).  A circuit without a free sheave has v = 0.  Each circuit is
            # solved by a twisted factorisation: elimination from both ends towards its middle
            # row m in one loop (two independent division chains: the sweep is latency-bound),
            # then back-substitution outwards.
            if z_free:
                sden = dz
                snum = rz
            for c in range(n_c):
                if cbuf[9, c] != 0.0:
                    continue
                o, e, m, n_a, n_b, wc = _twist_setup(sh_off, cbuf, c, n_c, z_free, v1e)
                if m == e:                      # all sheaves stuck: v1 = 0 (written)
                    continue
                cu = uint64(c)
                ca = ya = yya = cb = yb = yyb = 0.0
                for k in range(n_a):
                    i = o + k                   # top down
                    ca, ya, yya = _elim_row(stuck[i], msh[i] + gg[i + cu] + gg[i + cu + ONE],
                                            gg[i + cu], gg[i + cu + ONE],
                                            rhs[i] - fkh[i] - bc[i] * wc, bc[i], ca, ya, yya)
                    cp[i] = ca
                    yv[i] = ya
                    yy[i] = yya
                    if k < n_b:
                        i = e - ONE - k         # bottom up
                        cb, yb, yyb = _elim_row(stuck[i],
                                                msh[i] + gg[i + cu] + gg[i + cu + ONE],
                                                gg[i + cu + ONE], gg[i + cu],
                                                rhs[i] - fkh[i] - bc[i] * wc, bc[i], cb, yb,
                                                yyb)
                        cp[i] = cb
                        yv[i] = yb
                        yy[i] = yyb
                # middle row: the lo side from the top chain, the up side from the bottom one
                xa, xxa = _middle_row(stuck[m], msh[m] + gg[m + cu] + gg[m + cu + ONE],
                                      gg[m + cu], gg[m + cu + ONE],
                                      rhs[m] - fkh[m] - bc[m] * wc, bc[m], ca, ya, yya, cb, yb,
                                      yyb)
                yv[m] = xa
                yy[m] = xxa
                xb = xa
                xxb = xxa
                sa = bc[m] * xxa                # Schur complement sums (free block)
                na = bc[m] * xa
                sb = 0.0
                nb = 0.0
                # back-substitution outwards: x_i = y_i - cp_i x_(i+-1)
                for k in range(n_a):
                    i = m - ONE - k
                    xa = yv[i] - cp[i] * xa
                    xxa = yy[i] - cp[i] * xxa
                    yv[i] = xa
                    yy[i] = xxa
                    sa += bc[i] * xxa
                    na += bc[i] * xa
                    if k < n_b:
                        i = m + ONE + k
                        xb = yv[i] - cp[i] * xb
                        xxb = yy[i] - cp[i] * xxb
                        yv[i] = xb
                        yy[i] = xxb
                        sb += bc[i] * xxb
                        nb += bc[i] * xb
                if z_free:
                    sden -= sa + sb
                    snum -= na + nb
                else:                           # prescribed block: v1 = y
                    q0 = uint64(2 * c + 1)
                    for i in range(o, e):
                        v1e[i + q0] = yv[i]
            if z_free:
                w1 = snum / sden
                if held_chunk:
                    wc_lo = min(wc_lo, w1)
                    wc_hi = max(wc_hi, w1)
                for c in range(n_c):
                    if cbuf[6, c] == 0.0:
                        continue
                    q0 = uint64(2 * c + 1)
                    for i in range(uint64(sh_off[c]), uint64(sh_off[c + 1])):
                        v1e[i + q0] = yv[i] - yy[i] * w1
            else:
                w1 = cbuf[4, 0]
            if not fric:
                converged = True
                break
            # stick reactions (friction force on the wire that keeps v1_i = 0: row residual / h,
            # static limit mu_stat F_pin r / R) and the sheaves whose state is inconsistent with
            # them: only counted here (a loop without stores, which vectorises), the rare
            # inconsistent step recomputes the same expressions below
            nviol = 0
            lim = 1.0 + tol
            for c in range(n_c):
                if cbuf[9, c] != 0.0:
                    cbuf[8, c] = 0.0
                    continue
                wc = w1 if z_free else cbuf[4, c]
                q0 = uint64(2 * c + 1)
                cu = uint64(c)
                nv = 0
                for i in range(uint64(sh_off[c]), uint64(sh_off[c + 1])):
                    q = i + q0
                    r = (bc[i] * wc - rhs[i] - gg[i + cu] * v1e[q - ONE]
                         - gg[i + cu + ONE] * v1e[q + ONE]) / h
                    bad_stuck = abs(r) > mu_s * fn[i] * lim + 1e-12
                    bad_slip = sgn[i] * v1e[q] < 0.0
                    nv += bad_stuck if stuck[i] != 0 else bad_slip
                cbuf[8, c] = nv
                nviol += nv
            if nviol == 0:
                converged = True
                break
            single = it > 20          # after 20 sweeps flip one sheave at a time
            changed = 0
            for c in range(n_c):
                if cbuf[8, c] == 0.0:
                    continue
                wc = w1 if z_free else cbuf[4, c]
                q0 = uint64(2 * c + 1)
                cu = uint64(c)
                for i in range(uint64(sh_off[c]), uint64(sh_off[c + 1])):
                    q = i + q0
                    if stuck[i] != 0:
                        r = (bc[i] * wc - rhs[i] - gg[i + cu] * v1e[q - ONE]
                             - gg[i + cu + ONE] * v1e[q + ONE]) / h
                        if abs(r) > mu_s * fn[i] * lim + 1e-12:
                            # breakaway: slip in the direction of the driving force; the
                            # Stribeck drop to mu_kin is taken as instantaneous (lambda |v| >> 1
                            # within a step)
                            stuck[i] = 0
                            sgn[i] = -1 if r > 0.0 else 1
                            fkh[i] = h * sgn[i] * mu_k * fn[i]
                            cbuf[6, c] += 1.0
                            changed += 1
                    elif sgn[i] * v1e[q] < 0.0:
                        stuck[i] = 1
                        cbuf[6, c] -= 1.0
                        changed += 1
                    if single and changed > 0:
                        break
                if single and changed > 0:
                    break

        cnt[_C_STEPS] += 1
        cnt[_C_ITER] += it
        if not converged:
            cnt[_C_NONCONV] += 1
        if it > cnt[_C_MAXIT]:
            cnt[_C_MAXIT] = it

        # ---- new state: q1 = q0 + h (theta v1 + (1 - theta) v0); a circuit that was at rest
        # and stays stuck keeps u (u + h (theta 0 + (1 - theta) 0) = u) and v = 0
        for c in range(n_c):
            if cbuf[6, c] == 0.0 and cbuf[7, c] == 0.0:
                continue
            q0 = uint64(2 * c + 1)
            for i in range(uint64(sh_off[c]), uint64(sh_off[c + 1])):
                v1 = 0.0 if stuck[i] != 0 else v1e[i + q0]
                u[i] += h * (th * v1 + b_pred * v[i])
                v[i] = v1
        for c in range(n_c):
            if z_free:
                zw[0, c] = zw[0, c] + h * (th * w1 + b_pred * zw[1, c])
                zw[1, c] = w1
            else:
                if not held:
                    zw[0, c] = cbuf[2, c]
                wt = cbuf[3, c]
                zw[1, c] = cbuf[4, c] if math.isnan(wt) else wt
                check += zw[1, c]
        if not math.isfinite(check + w1):       # a NaN or inf in the state: stop at once
            return False
        s += 1
        if held_chunk:
            if s < chunk_end:                   # (z, w) at the start of the next step
                for c in range(n_c):
                    cbuf[0, c] = min(cbuf[0, c], zw[0, c])
                    cbuf[1, c] = max(cbuf[1, c], zw[0, c])
                    w_lo = min(w_lo, zw[1, c])
                    w_hi = max(w_hi, zw[1, c])
            else:
                held_chunk = False
                ok = True
                for c in range(n_c):
                    v1e[sh_off[c] + 2 * c] = 0.0            # (the cache's) boundary nodes
                    v1e[sh_off[c + 1] + 2 * c + 1] = 0.0
                for c in range(n_c):
                    cbuf[9, c] = 0.0
                    ql = lw[c]
                    qr = rw[c]
                    pl = p_cur[ql] if ql >= 0 else 0.0
                    pr = -p_cur[qr] if qr >= 0 else 0.0
                    z_lo = cbuf[0, c]
                    z_hi = cbuf[1, c]
                    if ok and not _stays_stuck(
                            uint64(sh_off[c]), uint64(sh_off[c + 1]), uint64(seg_off[c]),
                            uint64(seg_off[c + 1]), uint64(c), pl, pr, u, geo, wire, afall,
                            cwrap, rho, all_pi, ea, beta, mu_s, h, hth, a_pred, b_pred,
                            0.5 * (z_lo + z_hi), 0.5 * (z_hi - z_lo), 0.5 * (w_lo + w_hi),
                            0.5 * (w_hi - w_lo), 0.5 * (wc_lo + wc_hi), 0.5 * (wc_hi - wc_lo),
                            tension, tss, gg):
                        ok = False
                if ok:
                    cnt[_C_HELD] += s - s_chunk
                else:                           # take the chunk again in full
                    for c in range(n_c):
                        zw[0, c] = yy[c]
                        zw[1, c] = yy[n_c + c]
                    for q in range(4):
                        cnt[q] = int(yy[2 * n_c + q])
                    s = s_chunk
    for q in range(n_w):
        p_cur[q] = pay_end[q]
    return True


@njit(cache=True, error_model="numpy", _nrt=False)
def _record(k, sh_off, seg_off, afall, meas, cos_beta, zw, stuck, tension, rec_s, rec_m, rec_t,
            record_t, u, rec_u, record_u):
    """Write the outputs of output time k (tensions must be those of the current state)."""
    fsum = 0.0
    for j in range(tension.size):
        fsum += afall[j] * tension[j]
    ns = 0
    for i in range(stuck.size):
        ns += stuck[i]
    rec_s[k, 0] = zw[0, 0]
    rec_s[k, 1] = zw[1, 0]
    rec_s[k, 2] = fsum
    rec_s[k, 3] = ns
    for s in range(meas.size):
        i = meas[s]
        c = 0
        while sh_off[c + 1] <= i:
            c += 1
        jin = seg_off[c] + (i - sh_off[c])
        tsum = tension[jin] + tension[jin + 1]
        rec_m[k, s, 0] = 0.5 * tsum
        rec_m[k, s, 1] = tsum * cos_beta
    if record_t:
        for j in range(tension.size):
            rec_t[k, j] = tension[j]
    if record_u:
        for i in range(u.size):
            rec_u[k, i] = u[i]


@njit(cache=True, error_model="numpy", _nrt=False)
def _integrate(t_out, pay, z_tar, f_hook, h_max, p_cur, sh_off, seg_off, lw, rw, geo, wire,
               afall, msh, cwrap, rho, par, u, v, zw, bvel, stuck, sgn, tension, trial, ws, wh,
               cnt, pbuf, cbuf, v1e, meas, cos_beta, rec_s, rec_m, rec_t, record_t, rec_u,
               record_u):
    """Integrate over the output times t_out (n_out,), recording after each interval.

    pay : (n_out, n_winches) payout [m] at the output times, ramped linearly within an interval
    (the first interval starts at the current payout p_cur, updated in place); z_tar :
    (n_out, n_circuits) prescribed block height per circuit [m] (linear ramps), a row with NaN
    in column 0: free block; f_hook : (n_out,) external block force [N], interpolated
    linearly.  pbuf : (6, max(n_winches, n_circuits)), cbuf : (10, n_circuits), v1e :
    (n_sheaves + 2 n_circuits,) scratch.  On
    return the tensions are those of the final state.  Returns -1, or the output interval k in
    whose sub-steps the state first became non-finite (the integration stops there).
    """
    n_out = t_out.size
    n_c = sh_off.size - 1
    _boundary(p_cur, lw, rw, pbuf[2], pbuf[3])
    _state_tensions(sh_off, seg_off, geo, wire, afall, par, pbuf[2], pbuf[3], bvel, u, v, zw,
                    tension, trial, cbuf[4], False, ws[_S_TS])
    _record(0, sh_off, seg_off, afall, meas, cos_beta, zw, stuck, tension, rec_s, rec_m, rec_t,
            record_t, u, rec_u, record_u)
    for c in range(n_c):
        cbuf[5, c] = math.nan
    for k in range(n_out - 1):
        ok = _interval(t_out[k + 1] - t_out[k], h_max, pay[k + 1], z_tar[k + 1], cbuf[5],
                       f_hook[k], f_hook[k + 1], p_cur, sh_off, seg_off, lw, rw, geo, wire,
                       afall, msh, cwrap, rho, par, u, v, zw, bvel, stuck, sgn, tension, trial,
                       cnt, pbuf, cbuf, v1e, ws[_S_G], ws[_S_TS],
                       wh[_H_D], wh[_H_BC], wh[_H_RHS], wh[_H_FKH], wh[_H_FS], wh[_H_FN],
                       wh[_H_CP], wh[_H_Y], wh[_H_YY])
        if not ok:
            return k
        _boundary(p_cur, lw, rw, pbuf[2], pbuf[3])
        _state_tensions(sh_off, seg_off, geo, wire, afall, par, pbuf[2], pbuf[3], bvel, u, v,
                        zw, tension, trial, cbuf[4], False, ws[_S_TS])
        _record(k + 1, sh_off, seg_off, afall, meas, cos_beta, zw, stuck, tension, rec_s,
                rec_m, rec_t, record_t, u, rec_u, record_u)
    return -1


@njit(cache=True, error_model="numpy", _nrt=False)
def _min_fall_tension(args):
    """Smallest fall tension [N] of the current state of a model's
    :meth:`ReevingModel.kernel_args` (what :meth:`ReevingModel.fall_tensions_N` holds)."""
    (h_max, p_cur, sh_off, seg_off, lw, rw, geo, wire, afall, msh, cwrap, rho, par, u, v, zw,
     bvel, stuck, sgn, tension, trial, ws, wh, cnt, pbuf, cbuf, meas_seg, cos_beta, v1e) = args
    lo = math.inf
    for j in range(tension.size):
        if afall[j] > 0.0 and tension[j] < lo:
            lo = tension[j]
    return lo


@njit(cache=True, error_model="numpy", _nrt=False)
def _advance_prescribed(args, dt, pay_end, z_end, w_end, fall_force, stiffness, wire_force,
                        pin_force):
    """Advance one reeving with prescribed per-circuit block motion by dt [s] (coupling kernel).

    Allocation-free; callable from another ``@njit`` function (a coupled loop holding several
    cranes' ``args``).

    Parameters
    ----------
    args : tuple
        :meth:`ReevingModel.kernel_args` of the model (state and work arrays, updated in place).
    dt : float
        Interval [s], sub-stepped internally at the model's ``time_step_s``.
    pay_end : ndarray, shape (n_winches,)
        Winch payout at the end of the interval [m, + paying out], ramped linearly from the
        current payout.
    z_end : ndarray, shape (n_circuits,)
        Block height [m, up +, reeving coordinates] seen by each circuit's falls at the end of
        the interval; must be finite.
    w_end : ndarray, shape (n_circuits,)
        Their rates [m/s] at the end of the interval (cubic Hermite path within it), or all NaN
        (``w_end[0]`` NaN: linear ramp of z within the interval).
    fall_force, stiffness : ndarray, shape (n_circuits,), written
        Sum of the circuit's fall tensions at the end [N] (the force its falls put on the block,
        up), and the frictionless quasi-static tangent ``-d(fall_force)/dz`` [N/m] of the state
        at the end, ``n_falls^2 / sum_j (1 / k_j)`` over the circuit's segments (0 if one is
        slack).
    wire_force, pin_force : ndarray, shape (n_sensors,), written
        Wire force at each measuring sheave ``(T_in + T_out) / 2`` [N] and load-pin force
        ``(T_in + T_out) cos beta`` [N] at the end.

    Returns
    -------
    int
        Number of stuck sheaves at the end, or -1 if ``z_end`` is not finite or the state became
        non-finite (then the outputs are not written and the state is not usable).
    """
    (h_max, p_cur, sh_off, seg_off, lw, rw, geo, wire, afall, msh, cwrap, rho, par, u, v, zw,
     bvel, stuck, sgn, tension, trial, ws, wh, cnt, pbuf, cbuf, meas_seg, cos_beta, v1e) = args
    n_c = sh_off.size - 1
    for c in range(n_c):
        if not math.isfinite(z_end[c]):
            return -1
    ok = _interval(dt, h_max, pay_end, z_end, w_end, 0.0, 0.0, p_cur, sh_off, seg_off, lw, rw,
                   geo, wire, afall, msh, cwrap, rho, par, u, v, zw, bvel, stuck, sgn, tension,
                   trial, cnt, pbuf, cbuf, v1e, ws[_S_G],
                   ws[_S_TS], wh[_H_D], wh[_H_BC], wh[_H_RHS], wh[_H_FKH], wh[_H_FS], wh[_H_FN],
                   wh[_H_CP], wh[_H_Y], wh[_H_YY])
    if not ok:
        return -1
    _boundary(p_cur, lw, rw, pbuf[2], pbuf[3])
    _state_tensions(sh_off, seg_off, geo, wire, afall, par, pbuf[2], pbuf[3], bvel, u, v, zw,
                    tension, trial, cbuf[4], True, ws[_S_TS])
    for c in range(n_c):
        f = 0.0
        na = 0.0
        for j in range(seg_off[c], seg_off[c + 1]):
            f += afall[j] * tension[j]
            na += afall[j]
        fall_force[c] = f
        comp = cbuf[4, c]
        stiffness[c] = na * na / comp if na > 0.0 and comp < np.inf else 0.0
    for s in range(meas_seg.size):
        j = meas_seg[s]
        tsum = tension[j] + tension[j + 1]
        wire_force[s] = 0.5 * tsum
        pin_force[s] = tsum * cos_beta
    ns = 0
    for i in range(stuck.size):
        ns += stuck[i]
    return ns


@njit(cache=True, error_model="numpy", _nrt=False)
def _static_solve(pl, pr, f_ext_z, z_free, sh_off, seg_off, geo, wire, afall, par, u, zw, ws,
                  wh, zero_i8, zero_c, tension, max_it, tol_m):
    """Frictionless static equilibrium by Newton iterations (exact for the linear wire).

    Segments act bilaterally here (no slack test).  Updates u and zw[0] (all circuits by the
    same correction; zw[1] is set to 0) and the elastic tensions; returns (iterations, last
    correction [m], heave stiffness [N/m]) where the heave stiffness is the Schur complement
    K_zz - K_zs K_ss^-1 K_sz of the tangent stiffness at the state before the last correction.
    zero_i8 : (n_sheaves,) int8 zeros; zero_c : (n_circuits,) zeros.
    """
    n_c = sh_off.size - 1
    nonlin = par[_P_NONLIN] > 0.5
    n_sh = sh_off[n_c]
    kh = 0.0
    corr = np.inf
    it = 0
    for i in range(n_sh):
        wh[_H_FKH, i] = 0.0
    while it < max_it:
        it += 1
        sum_ak = 0.0
        sum_at = 0.0
        for c in range(n_c):
            o = sh_off[c]
            n = sh_off[c + 1] - o
            so = seg_off[c]
            z = zw[0, c]
            for jl in range(n + 1):
                j = so + jl
                ua = pl[c] if jl == 0 else u[o + jl - 1]
                ub = pr[c] if jl == n else u[o + jl]
                du = ua - ub
                inv_l = 1.0 / (wire[j] + du)
                e = geo[j] - wire[j] - du - afall[j] * z
                tel, kt = _tension_tangent(e * inv_l, nonlin, par[_P_EA], par[_P_C1],
                                           par[_P_C2], par[_P_C3])
                ws[_S_G, j] = kt * inv_l
                tension[j] = tel
                sum_ak += afall[j] * ws[_S_G, j]
                sum_at += afall[j] * tel
        for c in range(n_c):
            o = sh_off[c]
            n = sh_off[c + 1] - o
            so = seg_off[c]
            for il in range(n):
                i = o + il
                jin = so + il
                jout = jin + 1
                ki = ws[_S_G, jin]
                ko = ws[_S_G, jout]
                wh[_H_D, i] = ki + ko
                wh[_H_LO, i] = -ki if il > 0 else 0.0
                wh[_H_UP, i] = -ko if il < n - 1 else 0.0
                wh[_H_BC, i] = afall[jout] * ko - afall[jin] * ki
                wh[_H_RHS, i] = tension[jout] - tension[jin]
        rz = sum_at + f_ext_z
        dzv, kh = _solve_step(sh_off, wh[_H_LO], wh[_H_D], wh[_H_UP], wh[_H_BC], wh[_H_RHS],
                              wh[_H_FKH], zero_i8, sum_ak, rz, z_free, zero_c, wh[_H_CP],
                              wh[_H_Y], wh[_H_YY], wh[_H_V1])
        corr = abs(dzv)
        for i in range(n_sh):
            u[i] += wh[_H_V1, i]
            if abs(wh[_H_V1, i]) > corr:
                corr = abs(wh[_H_V1, i])
        for c in range(n_c):
            zw[0, c] = zw[0, c] + dzv
        if corr < tol_m:
            break
    for c in range(n_c):
        zw[1, c] = 0.0
    return it, corr, kh


# --------------------------------------------------------------------------------------------
# model class
# --------------------------------------------------------------------------------------------

class ReevingModel:
    """Sheave-chain model of one crane's hoist reeving (thesis 4.2-4.7, eq. 4.1-4.13, 2.20-2.23).

    The state is the wire displacement u_i [m] and velocity over every sheave, the stick flag of
    every sheave and the block height z [m, up +] and velocity.  z = 0 is the block height of
    the unstressed reeving at zero payout; ``settle_static`` hangs the load.

    The block is (a) a mass (block + load) under gravity, (b) prescribed (``block_z_m`` of
    ``step``/``run``; the fall tensions are then the force on it) or (c) a mass under gravity
    plus an external force (``hook_force_N``, e.g. -(load weight) with ``load_mass_kg = 0``).

    Example::

        topo = build_reeving(ReevingGeometry())          # 4x20 Thialf
        model = ReevingModel(topo)                        # thesis friction, 2 ms steps
        model.settle_static(3000e3)                       # 3000 t, frictionless equilibrium
        model.step(0.1, np.full(4, -0.01))                # hoist 10 mm per winch in 0.1 s
        model.measuring_wire_force_N()                    # per load pin [N]

    Parameters
    ----------
    topology : ReevingTopology
        From :func:`hoist_estimator.physics.reeving.build_reeving` (or ``build_chain``).
    wire : WireProperties
    sheave : SheaveProperties
    friction : FrictionParameters
    block_mass_kg : float
        Mass of the block [kg] (236 t for Thialf).
    gravity_m_per_s2 : float
    sheave_friction : bool
        Effect ``sheave_friction`` (off: frictionless sheaves).
    nonlinear_wire_stiffness : bool
        Effect ``nonlinear_wire_stiffness`` (eq. 2.5-2.6, ``wire.ea_poly_N``).
    solver : SolverSettings
    """

    def __init__(self, topology: ReevingTopology, wire: WireProperties = WireProperties(),
                 sheave: SheaveProperties = SheaveProperties(),
                 friction: FrictionParameters = FrictionParameters(), *,
                 block_mass_kg: float = 236000.0, gravity_m_per_s2: float = 9.81,
                 sheave_friction: bool = True, nonlinear_wire_stiffness: bool = False,
                 solver: SolverSettings = SolverSettings()) -> None:
        if not block_mass_kg >= 0.0:
            raise ValueError("block_mass_kg must be >= 0")
        self.topology = topology
        self.wire = wire
        self.sheave = sheave
        self.friction = friction
        self.solver = solver
        self.block_mass_kg = float(block_mass_kg)
        self.gravity_m_per_s2 = float(gravity_m_per_s2)
        self.sheave_friction = bool(sheave_friction)
        self.nonlinear_wire_stiffness = bool(nonlinear_wire_stiffness)
        t = topology
        n_sh, n_seg, n_c = t.n_sheaves, t.n_segments, t.n_circuits
        self._sh_off = np.ascontiguousarray(t.sheave_offset, dtype=np.int64)
        self._seg_off = np.ascontiguousarray(t.segment_offset, dtype=np.int64)
        self._lw = np.ascontiguousarray(t.left_winch, dtype=np.int64)
        self._rw = np.ascontiguousarray(t.right_winch, dtype=np.int64)
        self._geo = np.array(t.segment_geometric_m, dtype=float)
        self._wire = np.array(t.segment_wire_m, dtype=float)
        self._afall = np.array(t.segment_is_fall, dtype=float)
        self._msh = np.full(n_sh, sheave.inertia_kg_m2 / sheave.radius_m ** 2)
        self._cwrap = np.cos(np.asarray(t.sheave_wrap_rad, dtype=float))
        self._rho = np.full(n_sh, sheave.friction_radius_m / sheave.radius_m)
        self._meas = np.ascontiguousarray(t.measuring_sheave, dtype=np.int64)
        self._cos_beta = float(np.cos(t.measuring_beta_rad))
        self._boom_angle = (t.geometry.boom_angle_rad if t.geometry is not None else None)
        c1, c2, c3 = (float(x) for x in wire.ea_poly_N)
        self._par = np.zeros(_N_PAR)
        p = self._par
        p[_P_THETA] = solver.theta
        p[_P_EA] = wire.ea_N
        p[_P_C1], p[_P_C2], p[_P_C3] = c1, c2, c3
        p[_P_NONLIN] = 1.0 if self.nonlinear_wire_stiffness else 0.0
        p[_P_FRIC] = 1.0 if self.sheave_friction else 0.0
        p[_P_MUK] = friction.mu_kin
        p[_P_MUS] = friction.mu_stat
        p[_P_LAM] = friction.stribeck_lambda_s_per_m
        p[_P_G] = self.gravity_m_per_s2
        p[_P_MAXIT] = solver.max_active_set_iterations
        p[_P_TOL] = solver.stick_tolerance
        p[_P_ZFREE] = 1.0 if t.falls > 0 else 0.0
        p[_P_ALLPI] = 1.0 if np.all(self._cwrap == -1.0) else 0.0     # all wraps 180 deg
        p[_P_HOLD] = 1.0 if solver.hold_stuck_circuits else 0.0
        # state
        self._u = np.zeros(n_sh)
        self._v = np.zeros(n_sh)
        self._zw = np.zeros((2, n_c))            # block z [m], w [m/s] seen by each circuit
        self._bvel = np.zeros((2, n_c))
        self._stuck = np.zeros(n_sh, dtype=np.int8)
        self._sgn = np.zeros(n_sh, dtype=np.int8)
        self._tension = np.zeros(n_seg)
        self._trial = np.zeros(n_seg)
        self._payout = np.zeros(t.n_winches)
        self._hook = 0.0
        self._time = 0.0
        self._cnt = np.zeros(5, dtype=np.int64)
        # work
        self._ws = np.zeros((_N_WS, n_seg))
        self._wh = np.zeros((_N_WH, n_sh))
        self._pbuf = np.zeros((6, max(t.n_winches, n_c, 1)))
        self._pl = np.zeros(n_c)
        self._pr = np.zeros(n_c)
        self._rec_t_dummy = np.zeros((1, 1))
        self._zero_i8 = np.zeros(n_sh, dtype=np.int8)
        self._zero_c = np.zeros(n_c)
        self._cbuf = np.zeros((10, n_c))
        self._v1e = np.zeros(n_sh + 2 * n_c)
        self._seg_circ = np.repeat(np.arange(n_c), np.diff(self._seg_off))
        self._meas_seg = np.array([t.sheave_segments(int(i))[0] for i in self._meas],
                                  dtype=np.int64)
        self._n_falls_c = np.bincount(self._seg_circ, weights=self._afall, minlength=n_c)
        self.load_mass_kg = 0.0
        self._set_mass(0.0)
        self.heave_stiffness_N_per_m = float("nan")
        self.heave_omega_rad_per_s = float("nan")
        self._update_tensions()
        self._set_damping_from_state()

    # ---------------------------------------------------------------- configuration
    def set_friction(self, mu_kin: float, mu_stat: float) -> None:
        """Replace the friction factors [-] of every sheave (``0 <= mu_kin <= mu_stat``).

        Only the friction law changes: the wire's state, the stick flags and the tensions stay
        as they are, so a change while the sheaves stick acts at their next slip. Kernels read
        the factors from the model's parameter array, so the change applies to every later
        step, also through :meth:`kernel_args` handed out before.
        """
        self.friction = FrictionParameters(float(mu_kin), float(mu_stat),
                                           self.friction.stribeck_lambda_s_per_m)
        self._par[_P_MUK] = self.friction.mu_kin
        self._par[_P_MUS] = self.friction.mu_stat

    def set_hold_stuck_circuits(self, hold: bool) -> None:
        """Switch :attr:`SolverSettings.hold_stuck_circuits` (the results do not change, only
        the time they take; the full algorithm is the reference of the held path).  Applies
        to every later step, also through :meth:`kernel_args` handed out before (a
        ``CoupledLift.reset`` restores the parameters its reevings were built with)."""
        self.solver = dataclasses.replace(self.solver, hold_stuck_circuits=bool(hold))
        self._par[_P_HOLD] = 1.0 if self.solver.hold_stuck_circuits else 0.0

    @property
    def suspended_mass_kg(self) -> float:
        """Mass hanging on the reeving [kg]: block + load (case "load as part of the mass")."""
        return self.block_mass_kg + self.load_mass_kg

    def _set_mass(self, load_mass_kg: float) -> None:
        self.load_mass_kg = float(load_mass_kg)
        self._par[_P_MZ] = self.suspended_mass_kg

    @property
    def damping_beta_s(self) -> float:
        """Stiffness-proportional damping factor beta [s]: c_j = beta k_j."""
        return float(self._par[_P_BETA])

    def set_damping_beta(self, beta_s: float) -> None:
        """Override beta [s] of c_j = beta k_j (normally set from zeta by ``settle_static``)."""
        if not beta_s >= 0.0:
            raise ValueError("beta_s must be >= 0")
        self._par[_P_BETA] = float(beta_s)

    def _heave_mode(self) -> tuple[float, float]:
        """Frictionless heave stiffness [N/m] and heave frequency [rad/s] at the current state.

        The stiffness is the static Schur complement ``K_zz - K_zs K_ss^-1 K_sz`` (sheaves free);
        the frequency is that of the heave mode of ``K x = omega^2 M x`` with the sheave
        inertias, by shifted inverse iteration from the static deflection shape (O(N) solves).
        """
        u = self._u.copy()
        zw = self._zw.copy()
        ten = self._tension.copy()
        _boundary(self._payout, self._lw, self._rw, self._pl, self._pr)
        _, _, kh = _static_solve(self._pl, self._pr, 0.0, self._par[_P_ZFREE] > 0.5,
                                 self._sh_off, self._seg_off, self._geo, self._wire, self._afall,
                                 self._par, u, zw, self._ws, self._wh, self._zero_i8,
                                 self._zero_c, ten, 1, np.inf)
        if not kh > 0.0:
            return float(kh), 0.0
        wh = self._wh
        dz = float(np.dot(self._afall, self._ws[_S_G]))      # K_zz = sum_falls k_j
        m_sh = self._msh
        m_z = self.suspended_mass_kg
        x = -wh[_H_YY].copy()                                 # static shape for z = 1
        xz = 1.0
        # shifted inverse iteration (K - sigma M) y = M x: the reeving also has slow modes of
        # the wire sliding over the sheaves (below the heave mode for 4x20), so shift next to
        # the heave mode's static estimate and converge to the mode nearest to it
        sigma = 0.9 * kh / m_z
        d_shift = wh[_H_D] - sigma * m_sh
        dz_shift = dz - sigma * m_z
        rhs = np.zeros_like(x)
        y = np.zeros_like(x)
        zero = np.zeros_like(x)
        omega2 = kh / m_z
        for _ in range(12):
            rhs[:] = m_sh * x
            yz, _ = _solve_step(self._sh_off, wh[_H_LO], d_shift, wh[_H_UP], wh[_H_BC], rhs,
                                zero, self._zero_i8, dz_shift, m_z * xz, True, self._zero_c,
                                wh[_H_CP],
                                wh[_H_Y], wh[_H_YY], y)
            # Rayleigh quotient: y^T K y / y^T M y = sigma + y^T M x / y^T M y
            omega2 = sigma + (float(np.dot(y, rhs)) + yz * m_z * xz) / (
                float(np.dot(m_sh * y, y)) + m_z * yz * yz)
            x[:] = y / yz
            xz = 1.0
        return float(kh), math.sqrt(omega2)

    def _set_damping_from_state(self) -> None:
        zeta = self.wire.damping_ratio
        m = self.suspended_mass_kg
        if self.topology.falls > 0 and m > 0.0:
            kh, omega = self._heave_mode()
            self.heave_stiffness_N_per_m = kh
            self.heave_omega_rad_per_s = omega
        else:
            # no block mode: refer to the lowest chain mode estimate k_min / m_sheave
            k_min = self.wire.ea_N / float(np.max(self._wire))
            m_sh = float(np.max(self._msh)) if self._msh.size else 0.0
            omega = math.sqrt(2.0 * k_min / m_sh) if m_sh > 0.0 else 0.0
            self.heave_omega_rad_per_s = float("nan")
        self._par[_P_BETA] = 2.0 * zeta / omega if omega > 0.0 else 0.0

    @property
    def heave_period_s(self) -> float:
        """Frictionless heave period [s] of the suspended mass on the reeving (with the sheave
        inertias; sqrt(m / k_heave) alone would be about 1 % shorter for 4x20 at 3000 t)."""
        return 2.0 * math.pi / self.heave_omega_rad_per_s

    def set_boom_angle(self, boom_angle_rad: float) -> None:
        """Change the boom angle: the boom segments get the length of eq. 4.17.

        The geometric length changes, the wire in it does not (the tension follows from the
        next step; pay out or in to compensate, as the crane does while luffing).
        """
        g = self.topology.geometry
        if g is None:
            raise ValueError("this topology has no geometry (built by build_chain)")
        length = boom_segment_length_m(boom_angle_rad, g.boom_segment_offset_x_m,
                                       g.boom_segment_offset_z_m, g.boom_segment_radius_m)
        mask = np.asarray(self.topology.segment_is_boom, dtype=bool)
        g0 = boom_segment_length_m(g.boom_angle_rad, g.boom_segment_offset_x_m,
                                   g.boom_segment_offset_z_m, g.boom_segment_radius_m)
        self._geo[mask] = np.asarray(self.topology.segment_geometric_m)[mask] + (length - g0)
        self._boom_angle = float(boom_angle_rad)
        self._update_tensions()

    @property
    def boom_angle_rad(self) -> float | None:
        """Current boom angle [rad] (None for a hand-built chain)."""
        return self._boom_angle

    @property
    def hoist_length_m(self) -> float:
        """Current boom-tip-to-block distance [m]: the fall length at z = 0 minus z."""
        falls = self._afall > 0.0
        if not np.any(falls):
            return float("nan")
        return float(np.mean(self._geo[falls] - self._zw[0, self._seg_circ[falls]]))

    def set_hoist_length(self, hoist_length_m: float) -> None:
        """Re-base the hoist length (boom tip to block) without changing any tension.

        Every fall's geometric length changes by the same amount d and its wire by
        ``d / (1 + eps)`` (wire at the fall's strain eps), as if the reeving had been re-reeved
        at another height; the falls' stiffness follows.  During a simulation the hoist length
        changes by itself with the payout (1 m per winch changes it by 4 / falls m): use
        :attr:`hoist_length_m` to read it.
        """
        if not hoist_length_m > 0.0:
            raise ValueError("hoist_length_m must be > 0")
        d = float(hoist_length_m) - self.hoist_length_m
        _boundary(self._payout, self._lw, self._rw, self._pl, self._pr)
        t = self.topology
        for c in range(t.n_circuits):
            o, n = int(t.sheave_offset[c]), int(t.sheave_offset[c + 1] - t.sheave_offset[c])
            for jl in range(n + 1):
                j = int(t.segment_offset[c]) + jl
                if self._afall[j] <= 0.0:
                    continue
                ua = self._pl[c] if jl == 0 else self._u[o + jl - 1]
                ub = self._pr[c] if jl == n else self._u[o + jl]
                du = ua - ub
                length = self._wire[j] + du
                eps = (self._geo[j] - self._wire[j] - du - self._zw[0, c]) / length
                self._geo[j] += d
                self._wire[j] += d / (1.0 + eps)
        self._update_tensions()

    # ---------------------------------------------------------------- state
    def set_state(self, *, sheave_displacement_m=None, sheave_velocity_m_per_s=None,
                  block_z_m: float | None = None, block_velocity_m_per_s: float | None = None,
                  stuck=None, winch_payout_m=None) -> None:
        """Set parts of the state directly (tests, restarts); tensions are recomputed.

        Arrays have shape (n_sheaves,) (``stuck``: bool) and (n_winches,) for the payout [m].
        """
        if sheave_displacement_m is not None:
            self._u[:] = np.asarray(sheave_displacement_m, dtype=float)
        if sheave_velocity_m_per_s is not None:
            self._v[:] = np.asarray(sheave_velocity_m_per_s, dtype=float)
        if block_z_m is not None:
            self._zw[0, :] = block_z_m
        if block_velocity_m_per_s is not None:
            self._zw[1, :] = block_velocity_m_per_s
        if stuck is not None:
            self._stuck[:] = np.asarray(stuck, dtype=bool).astype(np.int8)
        if winch_payout_m is not None:
            self._payout[:] = self._check_payout(winch_payout_m)
        self._update_tensions()

    def _update_tensions(self) -> None:
        """Tensions of the current state."""
        _boundary(self._payout, self._lw, self._rw, self._pl, self._pr)
        _state_tensions(self._sh_off, self._seg_off, self._geo, self._wire, self._afall,
                        self._par, self._pl, self._pr, self._bvel, self._u, self._v,
                        self._zw, self._tension, self._trial, self._cbuf[4], True,
                        self._ws[_S_TS])

    def _check_payout(self, p) -> np.ndarray:
        a = np.asarray(p, dtype=float).reshape(-1)
        if a.size != self.topology.n_winches:
            raise ValueError(f"winch_payout_m needs {self.topology.n_winches} values, got {a.size}")
        if not np.all(np.isfinite(a)):
            raise ValueError("winch_payout_m must be finite")
        return a

    def settle_static(self, load_mass_kg: float, hook_force_N: float = 0.0) -> None:
        """Hang ``load_mass_kg`` (with the block) in frictionless static equilibrium.

        Solves the static problem directly (Newton on the frictionless equations; one iteration
        is exact for a linear wire, a few more converge the length tracking and the nonlinear
        EA).  Then all velocities are zero, every sheave is stuck (with friction on), the damping
        factor beta is set from the heave frequency of the suspended mass, and the hook force
        ``hook_force_N`` [N, up +] stays applied in later steps unless changed.

        Parameters
        ----------
        load_mass_kg : float
            Load hanging with the block [kg] (0 for a prescribed-force or massless case).
        hook_force_N : float
            Additional external force on the block [N, up +], e.g. -(load weight) when the load
            is not part of the mass.
        """
        if not load_mass_kg >= 0.0:
            raise ValueError("load_mass_kg must be >= 0")
        self._set_mass(load_mass_kg)
        self._hook = float(hook_force_N)
        _boundary(self._payout, self._lw, self._rw, self._pl, self._pr)
        f_ext = -self.suspended_mass_kg * self.gravity_m_per_s2 + self._hook
        self._bvel[:] = 0.0
        it, corr, kh = _static_solve(self._pl, self._pr, f_ext, self._par[_P_ZFREE] > 0.5,
                                     self._sh_off, self._seg_off, self._geo, self._wire,
                                     self._afall, self._par, self._u, self._zw, self._ws,
                                     self._wh, self._zero_i8, self._zero_c, self._tension, 50,
                                     1e-13)
        if not corr < 1e-9:
            raise RuntimeError(f"static equilibrium did not converge (last correction {corr} m)")
        self._v[:] = 0.0
        self._update_tensions()
        if np.any(self._trial < 0.0):
            raise RuntimeError("static equilibrium has compressed wire segments")
        self._stuck[:] = 1 if self.sheave_friction else 0
        self._sgn[:] = 0
        self.static_iterations = int(it)
        self._set_damping_from_state()

    # ---------------------------------------------------------------- stepping
    def step(self, dt_s: float, winch_payout_m, *, block_z_m=None,
             hook_force_N: float | None = None) -> None:
        """Advance by ``dt_s`` [s] to the payout ``winch_payout_m`` [m] (shape (n_winches,)).

        The payout is ramped linearly from its current value over ceil(dt / h) internal steps.
        ``block_z_m`` [m] (float, or shape (n_circuits,) per circuit) prescribes the block height
        at the end of the interval (ramped; case b); ``hook_force_N`` [N, up +] sets the
        external block force (ramped from its last value; case c), otherwise it keeps its last
        value.
        """
        n_c = self.topology.n_circuits
        zt = None
        if block_z_m is not None:
            zt = np.full((2, n_c), np.nan)
            zt[1] = np.broadcast_to(np.asarray(block_z_m, dtype=float), (n_c,))
        self.run(np.array([self._time, self._time + float(dt_s)]),
                 np.vstack([self._payout, self._check_payout(winch_payout_m)]),
                 block_z_m=zt,
                 hook_force_N=None if hook_force_N is None else
                 np.array([self._hook, hook_force_N]), _record=False)

    # ---------------------------------------------------------------- coupling kernel
    def kernel_args(self) -> tuple:
        """The state, parameter and work arrays of this model for :func:`_advance_prescribed`.

        The tuple holds references to the model's own arrays (no copies): a numba loop that
        advances it changes this model's state, and the Python accessors (tensions, stuck flags,
        ``block_z_m`` ...) read the result.  Order (all float64 unless noted; n_c circuits, n_sh
        sheaves, n_seg segments, n_w winches, n_s sensors)::

            (h_max [s] float, payout (n_w,), sheave_offset int64 (n_c+1,),
             segment_offset int64 (n_c+1,), left_winch int64 (n_c,), right_winch int64 (n_c,),
             geometric_length (n_seg,), wire_length (n_seg,), is_fall (n_seg,),
             sheave_mass (n_sh,), cos_wrap (n_sh,), friction_arm_ratio (n_sh,), params (18,),
             u (n_sh,), v (n_sh,), zw (2, n_c), boundary_velocity (2, n_c), stuck int8 (n_sh,),
             slip_sign int8 (n_sh,), tension (n_seg,), trial_tension (n_seg,), ws (2, n_seg),
             wh (12, n_sh), counters int64 (5,), pbuf (6, max(n_w, n_c)), cbuf (10, n_c),
             measuring_in_segment int64 (n_s,), cos_beta float, v1e (n_sh + 2 n_c,))

        Re-fetch it after changing the solver settings (h_max is a copy of
        ``solver.time_step_s``); everything else is updated in place by the model's methods.
        The model's ``time_s`` is not advanced by the kernel.
        """
        return (float(self.solver.time_step_s), self._payout, self._sh_off, self._seg_off,
                self._lw, self._rw, self._geo, self._wire, self._afall, self._msh, self._cwrap,
                self._rho, self._par, self._u, self._v, self._zw, self._bvel, self._stuck,
                self._sgn, self._tension, self._trial, self._ws, self._wh, self._cnt,
                self._pbuf, self._cbuf, self._meas_seg, self._cos_beta, self._v1e)

    def step_prescribed(self, dt_s: float, winch_payout_m, block_z_m,
                        block_velocity_m_per_s=None) -> CircuitForces:
        """Advance by ``dt_s`` [s] with prescribed per-circuit block heights (Python wrapper).

        Calls the coupling kernel :func:`_advance_prescribed` once (what a coupled numba loop
        does per crane and interval) and returns its outputs.

        Parameters
        ----------
        dt_s : float
            Interval [s] (sub-stepped at ``solver.time_step_s``).
        winch_payout_m : array_like, shape (n_winches,)
            Payout at the end of the interval [m], ramped linearly.
        block_z_m : float or array_like, shape (n_circuits,)
            Block height seen by each circuit's falls at the end [m, up +] (with block rotation
            ``z_block +- lever_arm * tilt`` per equalizer group; Thialf circuit c = sensor c+1).
        block_velocity_m_per_s : float or array_like, shape (n_circuits,), optional
            Their rates at the end [m/s]: the heights follow a cubic Hermite curve within the
            interval.  Not given: linear ramp (as :meth:`step` with ``block_z_m``).

        Returns
        -------
        CircuitForces
        """
        n_c = self.topology.n_circuits
        z = np.ascontiguousarray(np.broadcast_to(np.asarray(block_z_m, dtype=float), (n_c,)))
        if not np.all(np.isfinite(z)):
            raise ValueError("block_z_m must be finite")
        if block_velocity_m_per_s is None:
            w = np.full(n_c, np.nan)
        else:
            w = np.ascontiguousarray(np.broadcast_to(
                np.asarray(block_velocity_m_per_s, dtype=float), (n_c,)))
            if not np.all(np.isfinite(w)):
                raise ValueError("block_velocity_m_per_s must be finite")
        if not dt_s > 0.0:
            raise ValueError("dt_s must be > 0")
        pay = self._check_payout(winch_payout_m)
        ns = self.topology.n_sensors
        out = CircuitForces(np.zeros(n_c), np.zeros(n_c), np.zeros(ns), np.zeros(ns), 0)
        n_stuck = _advance_prescribed(self.kernel_args(), float(dt_s), pay, z, w,
                                      out.fall_force_N, out.stiffness_N_per_m,
                                      out.measuring_wire_force_N, out.pin_force_N)
        if n_stuck < 0:
            raise FloatingPointError(f"non-finite state within t = {self._time:.6g} .. "
                                     f"{self._time + dt_s:.6g} s (block z {z.tolist()})")
        self._time += float(dt_s)
        return CircuitForces(out.fall_force_N, out.stiffness_N_per_m,
                             out.measuring_wire_force_N, out.pin_force_N, int(n_stuck))

    def run(self, t_s, winch_payout_m, *, block_z_m=None, hook_force_N=None,
            record_tensions: bool = False, record_sheaves: bool = False,
            _record: bool = True) -> ReevingRun | None:
        """Integrate over the output times ``t_s`` (shape (n_t,), increasing, t_s[0] = now).

        Parameters
        ----------
        t_s : array_like, shape (n_t,)
            Output times [s]; the model time is set to ``t_s[-1]`` afterwards.
        winch_payout_m : array_like, shape (n_t, n_winches)
            Payout per winch [m, + paying out], linear between output times.  The first
            interval starts from the model's current payout.
        block_z_m : array_like, shape (n_t,) or (n_t, n_circuits), optional
            Prescribed block height [m], linear between output times; per circuit: the height
            seen by each circuit's falls (block rotation).  NaN entries (column 0): free
            block in that interval (a free block keeps the circuits' height differences).  Not
            given: free block.
        hook_force_N : array_like, shape (n_t,), optional
            External force on the block [N, up +].  Not given: the last value is held.
        record_tensions : bool
            Also record all segment tensions (n_t x n_segments floats).
        record_sheaves : bool
            Also record the wire displacement over every sheave (n_t x n_sheaves floats).

        Returns
        -------
        ReevingRun
        """
        t = np.ascontiguousarray(t_s, dtype=float).reshape(-1)
        n_t = t.size
        if n_t < 2 or np.any(np.diff(t) <= 0.0):
            raise ValueError("t_s needs >= 2 strictly increasing times")
        pay = np.ascontiguousarray(winch_payout_m, dtype=float).reshape(n_t, -1)
        if pay.shape[1] != self.topology.n_winches or not np.all(np.isfinite(pay)):
            raise ValueError(f"winch_payout_m must be finite with shape ({n_t}, "
                             f"{self.topology.n_winches})")
        n_c = self.topology.n_circuits
        if block_z_m is None:
            zt = np.full((n_t, n_c), np.nan)
        else:
            zt = np.asarray(block_z_m, dtype=float)
            if zt.ndim == 1:
                zt = np.repeat(zt.reshape(n_t, 1), n_c, axis=1)
            zt = np.ascontiguousarray(zt.reshape(n_t, n_c))
        fh = (np.full(n_t, self._hook) if hook_force_N is None
              else np.ascontiguousarray(hook_force_N, dtype=float).reshape(n_t))
        if not np.all(np.isfinite(fh)):
            raise ValueError("hook_force_N must be finite")
        if hook_force_N is not None:
            fh = fh.copy()
            fh[0] = self._hook
        n_rec = n_t if _record else 2
        rec_s = np.zeros((n_rec, 4))
        rec_m = np.zeros((n_rec, max(self.topology.n_sensors, 1), 2))
        rec_t = np.zeros((n_rec, self.topology.n_segments)) if record_tensions \
            else self._rec_t_dummy
        rec_u = np.zeros((n_rec, self.topology.n_sheaves)) if record_sheaves \
            else self._rec_t_dummy
        bad = _integrate(t, pay, zt, fh, self.solver.time_step_s, self._payout, self._sh_off,
                   self._seg_off, self._lw, self._rw, self._geo, self._wire, self._afall,
                   self._msh, self._cwrap, self._rho, self._par, self._u, self._v, self._zw,
                   self._bvel, self._stuck, self._sgn, self._tension, self._trial, self._ws,
                   self._wh, self._cnt, self._pbuf, self._cbuf, self._v1e, self._meas,
                   self._cos_beta, rec_s,
                   rec_m, rec_t,
                   bool(record_tensions), rec_u, bool(record_sheaves))
        if bad >= 0:
            self._time = float(t[bad])
            raise FloatingPointError(
                f"non-finite state within t = {t[bad]:.6g} .. {t[bad + 1]:.6g} s (block z "
                f"{self._zw[0].tolist()!r}, payout {self._payout.tolist()}, hook force "
                f"{fh[bad]!r} N)")
        self._hook = float(fh[-1])
        self._time = float(t[-1])
        if not _record:
            return None
        ns = self.topology.n_sensors
        return ReevingRun(t_s=t, block_z_m=rec_s[:, 0].copy(),
                          block_velocity_m_per_s=rec_s[:, 1].copy(),
                          fall_force_sum_N=rec_s[:, 2].copy(),
                          n_stuck=rec_s[:, 3].astype(np.int64),
                          measuring_wire_force_N=rec_m[:, :ns, 0].copy(),
                          pin_force_N=rec_m[:, :ns, 1].copy(),
                          segment_tension_N=rec_t if record_tensions else None,
                          sheave_displacement_m=rec_u if record_sheaves else None)

    # ---------------------------------------------------------------- results
    @property
    def time_s(self) -> float:
        """Model time [s]."""
        return self._time

    @property
    def winch_payout_m(self) -> np.ndarray:
        """Current payout per winch [m], shape (n_winches,)."""
        return self._payout.copy()

    @property
    def block_z_m(self) -> float:
        """Block height [m, up +] (0: unstressed reeving at zero payout)."""
        return float(self._zw[0, 0])

    def circuit_block_z_m(self) -> np.ndarray:
        """Block height seen by each circuit's falls [m], shape (n_circuits,)."""
        return self._zw[0].copy()

    def circuit_fall_force_N(self) -> np.ndarray:
        """Sum of each circuit's fall tensions [N], shape (n_circuits,)."""
        return np.bincount(self._seg_circ, weights=self._afall * self._tension,
                           minlength=self.topology.n_circuits)

    def circuit_stiffness_N_per_m(self) -> np.ndarray:
        """Frictionless quasi-static tangent ``-d(fall force)/dz`` per circuit [N/m] (as in
        :class:`CircuitForces`), shape (n_circuits,), of the current state."""
        self._update_tensions()
        comp = self._cbuf[4]
        ok = (self._n_falls_c > 0.0) & np.isfinite(comp)
        return np.where(ok, self._n_falls_c ** 2 / np.where(ok, comp, 1.0), 0.0)

    @property
    def block_velocity_m_per_s(self) -> float:
        """Block velocity [m/s, up +]."""
        return float(self._zw[1, 0])

    @property
    def hook_force_N(self) -> float:
        """External force on the block [N, up +] applied in the steps."""
        return self._hook

    def segment_tensions_N(self) -> np.ndarray:
        """Tension of every segment [N], shape (n_segments,), global segment order."""
        return self._tension.copy()

    def fall_tensions_N(self) -> np.ndarray:
        """Fall tensions [N], shape (n_winches, falls_per_winch).

        Row w holds winch w's falls in reeving order from the wire's far end (the measuring
        sheave for Thialf, the dead end for Balder) towards the winch.
        """
        return self._tension[self.topology.fall_segments]

    def fall_force_sum_N(self) -> float:
        """Sum of all fall tensions [N] (the force of the reeving on the block)."""
        return float(np.dot(self._afall, self._tension))

    def measuring_wire_force_N(self) -> np.ndarray:
        """Wire force at each measuring sheave [N], ``0.5 F_pin / cos beta`` (eq. 3.1)."""
        return 0.5 * self._pin_sum()

    def pin_force_N(self) -> np.ndarray:
        """Load-pin force [N] in its measuring direction, ``(T_a + T_b) cos beta``."""
        return self._pin_sum() * self._cos_beta

    def _pin_sum(self) -> np.ndarray:
        out = np.zeros(self.topology.n_sensors)
        for s, i in enumerate(self._meas):
            j_in, j_out = self.topology.sheave_segments(int(i))
            out[s] = self._tension[j_in] + self._tension[j_out]
        return out

    def stuck(self) -> np.ndarray:
        """Stick flag of every sheave, shape (n_sheaves,) bool."""
        return self._stuck.astype(bool)

    def sheave_displacement_m(self) -> np.ndarray:
        """Wire displacement u = R phi over every sheave [m], shape (n_sheaves,)."""
        return self._u.copy()

    def sheave_velocity_m_per_s(self) -> np.ndarray:
        """Wire speed over every sheave [m/s], shape (n_sheaves,)."""
        return self._v.copy()

    def sheave_rotation_rad(self) -> np.ndarray:
        """Rotation phi = u / R of every sheave [rad], shape (n_sheaves,) (eq. 4.23)."""
        return self._u / self.sheave.radius_m

    @property
    def solver_counters(self) -> dict[str, int]:
        """Steps taken, active-set iterations, non-converged steps, most iterations in a step,
        and the steps in which every sheave was held stuck without being solved for
        (``held_steps``, see :attr:`SolverSettings.hold_stuck_circuits`; a step with a
        prescribed block counts if all its circuits were)."""
        c = self._cnt
        return {"steps": int(c[_C_STEPS]), "iterations": int(c[_C_ITER]),
                "nonconverged_steps": int(c[_C_NONCONV]), "max_iterations": int(c[_C_MAXIT]),
                "held_steps": int(c[_C_HELD])}

    @property
    def nonconverged_steps(self) -> int:
        """Steps whose stick/slip iteration hit the bound."""
        return int(self._cnt[_C_NONCONV])
