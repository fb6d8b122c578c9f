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
reeving puts on it, the input of a coupled vessel/load model, thesis 5.4).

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
  block.  It is solved in O(N): Thomas on each circuit for two right-hand sides (the load vector
  and the block column) and the Schur complement for the block velocity (Sherman-Morrison), no
  dense solve.

Everything per step runs in allocation-free ``@njit(cache=True)`` kernels writing into buffers
that :class:`ReevingModel` allocates once (~2.7 us per step for 4x20 on one core of the
development machine, ~750x real time at h = 2 ms).

Accuracy: frictionless, with Coulomb friction (mu_stat = mu_kin) or with a constant friction
factor the histories converge at first order in h (tests/physics/test_convergence.py).  With
the thesis's mu_stat = 2 mu_kin the sheaves where the wire moves slowly (next to the measuring
sheave) stick and slip in a self-excited limit cycle; its phase is not a converging quantity,
and the reading after an operation sits on discrete levels ~0.3 percentage points apart
depending on the last stick-slip events.  Averages over an operation are stable to ~0.1 pp.

Not modelled here: the wire's own weight and inertia, the sheaves' weight in F_pin, rotation of
the block (the falls all share one z).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from .friction import FrictionParameters
from .reeving import ReevingTopology, boom_segment_length_m
from .wire import WireProperties, _tension_tangent

__all__ = [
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
    _P_MZ, _P_G, _P_MAXIT, _P_TOL, _P_ZFREE = range(16)
_N_PAR = 16
# rows of the per-segment work array
_S_G, _S_TS = range(2)          # conductance or stiffness, predictor tension
_N_WS = 2
# rows of the per-sheave work array
_H_D, _H_LO, _H_UP, _H_BC, _H_RHS, _H_FKH, _H_FS, _H_FN, _H_CP, _H_Y, _H_YY, _H_V1 = range(12)
_N_WH = 12
# counters
_C_STEPS, _C_ITER, _C_NONCONV, _C_MAXIT = range(4)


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
    """

    time_step_s: float = 0.002
    theta: float = 0.52
    max_active_set_iterations: int = 60
    stick_tolerance: float = 1e-9

    def __post_init__(self) -> None:
        if not self.time_step_s > 0.0:
            raise ValueError("time_step_s must be > 0")
        if not 0.5 <= self.theta <= 1.0:
            raise ValueError("theta must lie in [0.5, 1]")
        if self.max_active_set_iterations < 1:
            raise ValueError("max_active_set_iterations must be >= 1")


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

@njit(cache=True, error_model="numpy")
def _solve_step(sh_off, lo, d, up, bc, rhs, fkh, stuck, dz, rz, z_free, w_fixed, cp, y, yy, v1):
    """Solve the bordered step system in O(N): Thomas per circuit + Schur complement for w.

    Sheave rows read ``lo[i] v[i-1] + d[i] v[i] + up[i] v[i+1] + bc[i] w = rhs[i] - fkh[i]``
    (``lo`` of a circuit's first row and ``up`` of its last row are 0); a row with
    ``stuck[i] != 0`` is replaced by ``v[i] = 0``.  The block row is
    ``sum_i bc[i] v[i] + dz w = rz`` (symmetric border) or ``w = w_fixed`` when not ``z_free``.
    With ``A y = rhs - fkh`` and ``A yy = bc`` (two right-hand sides of one Thomas sweep),
    ``w = (rz - bc.y) / (dz - bc.yy)`` and ``v = y - yy w`` (Sherman-Morrison).

    Writes v1 (cp, y, yy are scratch) and returns (w, dz - bc.yy).
    """
    n_c = sh_off.size - 1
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
    w = num / s if z_free else w_fixed
    for i in range(sh_off[n_c]):
        v1[i] = y[i] - yy[i] * w
    return w, s


@njit(cache=True, error_model="numpy")
def _boundary(p, lw, rw, pl, pr):
    """Boundary displacements per circuit: +payout at node 0, -payout at node n+1, 0 anchored."""
    for c in range(lw.size):
        pl[c] = p[lw[c]] if lw[c] >= 0 else 0.0
        pr[c] = -p[rw[c]] if rw[c] >= 0 else 0.0


@njit(cache=True, error_model="numpy")
def _state_tensions(sh_off, seg_off, geo, wire, afall, par, pl, pr, bvel, u, v, z, w, tension,
                    trial):
    """Tensions of the current state: trial = T_el(e/L) + beta k de/dt, tension = max(0, trial).

    pl, pr : (n_circuits,) boundary displacements [m]; bvel : (2, n_circuits) boundary
    velocities [m/s] (node 0, node n+1) of the last step.
    """
    n_c = sh_off.size - 1
    nonlin = par[_P_NONLIN] > 0.5
    beta = par[_P_BETA]
    for c in range(n_c):
        o = sh_off[c]
        n = sh_off[c + 1] - o
        so = seg_off[c]
        for jl in range(n + 1):
            j = so + jl
            if jl == 0:
                ua = pl[c]
                va = bvel[0, c]
            else:
                ua = u[o + jl - 1]
                va = v[o + jl - 1]
            if jl == n:
                ub = pr[c]
                vb = bvel[1, c]
            else:
                ub = u[o + jl]
                vb = v[o + jl]
            a = afall[j]
            du = ua - ub
            inv_l = 1.0 / (wire[j] + du)
            e = geo[j] - wire[j] - du - a * z
            tel, kt = _tension_tangent(e * inv_l, nonlin, par[_P_EA], par[_P_C1], par[_P_C2],
                                       par[_P_C3])
            tr = tel + beta * kt * inv_l * (-(va - vb) - a * w)
            trial[j] = tr
            tension[j] = tr if tr > 0.0 else 0.0


@njit(cache=True, error_model="numpy")
def _substep(h, pL0, pL1, pR0, pR1, z_target, f_hook, sh_off, seg_off, geo, wire, afall, msh,
             cwrap, rho, par, u, v, zw, bvel, stuck, sgn, tension, trial, ws, wh, cnt):
    """Advance the state by one step h (see the module docstring for the scheme).

    Parameters (arrays are read or written in place; nothing is allocated)
    ----------
    h : step [s]; pL0, pL1, pR0, pR1 : (n_circuits,) boundary displacements [m] at the start and
    end of the step (node 0 / node n+1); z_target : block height at the end of the step [m], or
    NaN for a free block; f_hook : external force on the block at the theta point [N, up +];
    sh_off, seg_off, geo, wire, afall, msh, cwrap, rho, par : topology and parameters as in
    :class:`ReevingModel`; u, v : (n_sheaves,) state [m, m/s]; zw : (2,) block z [m], w [m/s];
    bvel : (2, n_circuits) boundary velocities of the last step [m/s]; stuck, sgn :
    (n_sheaves,) int8 stick flag and slip direction; tension, trial : (n_segments,) tensions of
    the state at the start of the step (written here); ws, wh : work; cnt : int64 counters.

    Returns
    -------
    float
        Sum of the state's trial tensions plus the new block velocity: non-finite exactly when
        the state or the step produced a NaN or inf.
    """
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
    z = zw[0]
    w = zw[1]
    z_free = math.isnan(z_target)
    if z_free and par[_P_ZFREE] < 0.5:
        z_free = False
        z_target = z
    w_fixed = 0.0 if z_free else ((z_target - z) / h - (1.0 - th) * w) / th
    a_pred = th * h * (1.0 - th)              # predictor q* = q0 + theta h (1 - theta) v0
    b_pred = 1.0 - th                         # v* = (1 - theta) v0
    zp = z + a_pred * w
    wp = b_pred * w
    hth = h * th
    n_c = sh_off.size - 1
    n_sh = sh_off[n_c]

    # One pass per circuit over its segments: tensions of the state (for the pin forces), the
    # linearisation about it, the predictor tensions T* and conductances g (per segment), and
    # the sheave rows of (M + h theta C + h^2 theta^2 K) v1 = M v0 + h F* (+ h r) with their
    # friction limits, each row assembled as soon as its out-segment is known.
    sum_ag = 0.0
    sum_at = 0.0
    check = 0.0                                 # sum of the state's tensions: NaN detector
    for c in range(n_c):
        o = sh_off[c]
        n = sh_off[c + 1] - o
        so = seg_off[c]
        vl = (pL1[c] - pL0[c]) / h
        vr = (pR1[c] - pR0[c]) / h
        # left node of the first segment: the boundary
        ua = pL0[c]
        va = bvel[0, c]
        uas = pL0[c] + th * (pL1[c] - pL0[c])
        vas = vl
        g_in = 0.0
        ts_in = 0.0
        t_in = 0.0
        a_in = 0.0
        for jl in range(n + 1):
            j = so + jl
            if jl == n:
                ub = pR0[c]
                vb = bvel[1, c]
                ubs = pR0[c] + th * (pR1[c] - pR0[c])
                vbs = vr
            else:
                ub = u[o + jl]
                vb = v[o + jl]
                ubs = ub + a_pred * vb
                vbs = b_pred * vb
            a = afall[j]
            du = ua - ub
            inv_l = 1.0 / (wire[j] + du)
            e = geo[j] - wire[j] - du - a * z
            tel, kt = _tension_tangent(e * inv_l, nonlin, ea, c1, c2, c3)
            k = kt * inv_l
            cc = beta * k
            tr = tel + cc * (-(va - vb) - a * w)
            trial[j] = tr
            check += tr
            if tr >= 0.0:
                t_out = tr
                g = hth * (cc + hth * k)
                es = geo[j] - wire[j] - (uas - ubs) - a * zp
                ts = tel + k * (es - e) + cc * (-(vas - vbs) - a * wp)
            else:                               # slack: the segment carries nothing this step
                t_out = 0.0
                g = 0.0
                ts = 0.0
            tension[j] = t_out
            sum_ag += a * g
            sum_at += a * ts
            if jl > 0:
                i = o + jl - 1                  # sheave between segment j-1 (in) and j (out)
                wh[_H_D, i] = msh[i] + g_in + g
                wh[_H_LO, i] = -g_in if jl > 1 else 0.0
                wh[_H_UP, i] = -g if jl < n else 0.0
                wh[_H_BC, i] = a * g - a_in * g_in
                vi = va
                wh[_H_RHS, i] = msh[i] * vi + h * (ts - ts_in)
                if fric:
                    fn2 = t_in * t_in + t_out * t_out - 2.0 * t_in * t_out * cwrap[i]
                    fnr = (math.sqrt(fn2) if fn2 > 0.0 else 0.0) * rho[i]
                    wh[_H_FN, i] = fnr
                    wh[_H_FS, i] = mu_s * fnr
                    if stuck[i] == 0 and vi != 0.0:
                        x = lam * abs(vi)
                        mu = mu_k + (mu_s - mu_k) * math.exp(-x) if x < 38.0 else mu_k
                        sgn[i] = 1 if vi > 0.0 else -1
                        wh[_H_FKH, i] = h * sgn[i] * mu * fnr
                    else:
                        stuck[i] = 1
                        wh[_H_FKH, i] = 0.0
                else:
                    wh[_H_FKH, i] = 0.0
            g_in = g
            ts_in = ts
            t_in = t_out
            a_in = a
            ua = ub
            va = vb
            uas = ubs
            vas = vbs
        bvel[0, c] = vl
        bvel[1, c] = vr
    dz = mz + sum_ag
    rz = mz * w + h * (sum_at - mz * par[_P_G] + f_hook)

    # active set on the stick/slip state
    it = 0
    converged = False
    w1 = 0.0
    while it < max_it:
        it += 1
        w1, _ = _solve_step(sh_off, wh[_H_LO], wh[_H_D], wh[_H_UP], wh[_H_BC], wh[_H_RHS],
                            wh[_H_FKH], stuck, dz, rz, z_free, w_fixed, wh[_H_CP], wh[_H_Y],
                            wh[_H_YY], wh[_H_V1])
        if not fric:
            converged = True
            break
        single = it > 20          # after 20 sweeps flip one sheave at a time
        changed = 0
        for i in range(n_sh):
            if stuck[i] != 0:
                # friction force on the wire that keeps v1_i = 0 (row residual / h)
                r = wh[_H_BC, i] * w1 - wh[_H_RHS, i]
                if wh[_H_LO, i] != 0.0:
                    r += wh[_H_LO, i] * wh[_H_V1, i - 1]
                if wh[_H_UP, i] != 0.0:
                    r += wh[_H_UP, i] * wh[_H_V1, i + 1]
                r /= h
                if abs(r) > wh[_H_FS, i] * (1.0 + tol) + 1e-12:
                    # breakaway: slip in the direction of the driving force; the Stribeck drop
                    # to mu_kin is taken as instantaneous (lambda |v| >> 1 within a step)
                    stuck[i] = 0
                    sgn[i] = -1 if r > 0.0 else 1
                    wh[_H_FKH, i] = h * sgn[i] * mu_k * wh[_H_FN, i]
                    changed += 1
            elif sgn[i] * wh[_H_V1, i] < 0.0:
                stuck[i] = 1
                changed += 1
            if single and changed > 0:
                break
        if changed == 0:
            converged = True
            break

    cnt[_C_STEPS] += 1
    cnt[_C_ITER] += it
    if not converged:
        cnt[_C_NONCONV] += 1
    if it > cnt[_C_MAXIT]:
        cnt[_C_MAXIT] = it

    # new state: q1 = q0 + h (theta v1 + (1 - theta) v0)
    for i in range(n_sh):
        v1 = 0.0 if stuck[i] != 0 else wh[_H_V1, i]
        u[i] += h * (th * v1 + b_pred * v[i])
        v[i] = v1
    if z_free:
        zw[0] = z + h * (th * w1 + b_pred * w)
    else:
        zw[0] = z_target
    zw[1] = w1
    return check + w1


@njit(cache=True, error_model="numpy")
def _record(k, sh_off, seg_off, afall, meas, cos_beta, zw, stuck, tension, rec_s, rec_m, rec_t,
            record_t, u, rec_u, record_u):
    """Write the outputs of output time k (tensions must be those of the current state)."""
    fsum = 0.0
    for j in range(tension.size):
        fsum += afall[j] * tension[j]
    ns = 0
    for i in range(stuck.size):
        ns += stuck[i]
    rec_s[k, 0] = zw[0]
    rec_s[k, 1] = zw[1]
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


@njit(cache=True, error_model="numpy")
def _integrate(t_out, pay, z_tar, f_hook, h_max, p_cur, sh_off, seg_off, lw, rw, geo, wire,
               afall, msh, cwrap, rho, par, u, v, zw, bvel, stuck, sgn, tension, trial, ws, wh,
               cnt, pbuf, meas, cos_beta, rec_s, rec_m, rec_t, record_t, rec_u, record_u):
    """Integrate over the output times t_out (n_out,), recording after each interval.

    pay : (n_out, n_winches) payout [m] at the output times, ramped linearly within an interval
    (the first interval starts at the current payout p_cur, updated in place); z_tar : (n_out,)
    prescribed block height [m] or NaN (free); f_hook : (n_out,) external block force [N],
    interpolated linearly.  pbuf : (6, max(n_winches, n_circuits)) scratch.  On return the
    tensions are those of the final state.  Returns -1, or the output interval k in whose
    sub-steps the state first became non-finite (the integration stops there).
    """
    n_out = t_out.size
    n_w = p_cur.size
    th = par[_P_THETA]
    _boundary(p_cur, lw, rw, pbuf[2], pbuf[3])
    _state_tensions(sh_off, seg_off, geo, wire, afall, par, pbuf[2], pbuf[3], bvel, u, v,
                    zw[0], zw[1], tension, trial)
    _record(0, sh_off, seg_off, afall, meas, cos_beta, zw, stuck, tension, rec_s, rec_m, rec_t,
            record_t, u, rec_u, record_u)
    for k in range(n_out - 1):
        dt = t_out[k + 1] - t_out[k]
        nsub = int(math.ceil(dt / h_max - 1e-9))
        if nsub < 1:
            nsub = 1
        h = dt / nsub
        za = zw[0]
        zb = z_tar[k + 1]
        for s in range(nsub):
            f0 = s / nsub
            f1 = (s + 1) / nsub
            for q in range(n_w):
                dp = pay[k + 1, q] - p_cur[q]
                pbuf[0, q] = p_cur[q] + dp * f0
                pbuf[1, q] = p_cur[q] + dp * f1
            _boundary(pbuf[0], lw, rw, pbuf[2], pbuf[3])
            _boundary(pbuf[1], lw, rw, pbuf[4], pbuf[5])
            zt = zb if math.isnan(zb) else za + (zb - za) * f1
            fh = f_hook[k] + (f_hook[k + 1] - f_hook[k]) * (s + th) / nsub
            chk = _substep(h, pbuf[2], pbuf[4], pbuf[3], pbuf[5], zt, fh, sh_off, seg_off, geo,
                           wire, afall, msh, cwrap, rho, par, u, v, zw, bvel, stuck, sgn,
                           tension, trial, ws, wh, cnt)
            if not math.isfinite(chk):          # a NaN or inf in the state: stop at once
                return k
        for q in range(n_w):
            p_cur[q] = pay[k + 1, q]
        _boundary(p_cur, lw, rw, pbuf[2], pbuf[3])
        _state_tensions(sh_off, seg_off, geo, wire, afall, par, pbuf[2], pbuf[3], bvel, u, v,
                        zw[0], zw[1], tension, trial)
        _record(k + 1, sh_off, seg_off, afall, meas, cos_beta, zw, stuck, tension, rec_s,
                rec_m, rec_t, record_t, u, rec_u, record_u)
    return -1


@njit(cache=True, error_model="numpy")
def _static_solve(pl, pr, f_ext_z, z_free, sh_off, seg_off, geo, wire, afall, par, u, zw, ws,
                  wh, zero_i8, tension, max_it, tol_m):
    """Frictionless static equilibrium by Newton iterations (exact for the linear wire).

    Segments act bilaterally here (no slack test).  Updates u and zw[0] (zw[1] is set to 0) and
    the elastic tensions; returns (iterations, last correction [m], heave stiffness [N/m]) where
    the heave stiffness is the Schur complement K_zz - K_zs K_ss^-1 K_sz of the tangent
    stiffness at the state before the last correction.  zero_i8 : (n_sheaves,) int8 zeros.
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
        z = zw[0]
        sum_ak = 0.0
        sum_at = 0.0
        for c in range(n_c):
            o = sh_off[c]
            n = sh_off[c + 1] - o
            so = seg_off[c]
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
                              wh[_H_FKH], zero_i8, sum_ak, rz, z_free, 0.0, wh[_H_CP], wh[_H_Y],
                              wh[_H_YY], wh[_H_V1])
        corr = abs(dzv)
        for i in range(n_sh):
            u[i] += wh[_H_V1, i]
            if abs(wh[_H_V1, i]) > corr:
                corr = abs(wh[_H_V1, i])
        zw[0] = z + dzv
        if corr < tol_m:
            break
    zw[1] = 0.0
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
        # state
        self._u = np.zeros(n_sh)
        self._v = np.zeros(n_sh)
        self._zw = np.zeros(2)
        self._bvel = np.zeros((2, n_c))
        self._stuck = np.zeros(n_sh, dtype=np.int8)
        self._sgn = np.zeros(n_sh, dtype=np.int8)
        self._tension = np.zeros(n_seg)
        self._trial = np.zeros(n_seg)
        self._payout = np.zeros(t.n_winches)
        self._hook = 0.0
        self._time = 0.0
        self._cnt = np.zeros(4, dtype=np.int64)
        # work
        self._ws = np.zeros((_N_WS, n_seg))
        self._wh = np.zeros((_N_WH, n_sh))
        self._pbuf = np.zeros((6, max(t.n_winches, n_c, 1)))
        self._pl = np.zeros(n_c)
        self._pr = np.zeros(n_c)
        self._rec_t_dummy = np.zeros((1, 1))
        self._zero_i8 = np.zeros(n_sh, dtype=np.int8)
        self.load_mass_kg = 0.0
        self._set_mass(0.0)
        self.heave_stiffness_N_per_m = float("nan")
        self.heave_omega_rad_per_s = float("nan")
        self._update_tensions()
        self._set_damping_from_state()

    # ---------------------------------------------------------------- configuration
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
                                 self._par, u, zw, self._ws, self._wh, self._zero_i8, ten, 1,
                                 np.inf)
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
                                zero, self._zero_i8, dz_shift, m_z * xz, True, 0.0, wh[_H_CP],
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
        return float(np.mean(self._geo[falls]) - self._zw[0])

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
                eps = (self._geo[j] - self._wire[j] - du - self._zw[0]) / length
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
            self._zw[0] = float(block_z_m)
        if block_velocity_m_per_s is not None:
            self._zw[1] = float(block_velocity_m_per_s)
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
                        self._zw[0], self._zw[1], self._tension, self._trial)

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
                                     self._wh, self._zero_i8, self._tension, 50, 1e-13)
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
    def step(self, dt_s: float, winch_payout_m, *, block_z_m: float | None = None,
             hook_force_N: float | None = None) -> None:
        """Advance by ``dt_s`` [s] to the payout ``winch_payout_m`` [m] (shape (n_winches,)).

        The payout is ramped linearly from its current value over ceil(dt / h) internal steps.
        ``block_z_m`` prescribes the block height at the end of the interval (ramped; case b);
        ``hook_force_N`` [N, up +] sets the external block force (ramped from its last value;
        case c), otherwise it keeps its last value.
        """
        self.run(np.array([self._time, self._time + float(dt_s)]),
                 np.vstack([self._payout, self._check_payout(winch_payout_m)]),
                 block_z_m=None if block_z_m is None else np.array([np.nan, block_z_m]),
                 hook_force_N=None if hook_force_N is None else
                 np.array([self._hook, hook_force_N]), _record=False)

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
        block_z_m : array_like, shape (n_t,), optional
            Prescribed block height [m] (NaN entries: free).  Not given: free block.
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
        zt = (np.full(n_t, np.nan) if block_z_m is None
              else np.ascontiguousarray(block_z_m, dtype=float).reshape(n_t))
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
                   self._wh, self._cnt, self._pbuf, self._meas, self._cos_beta, rec_s, rec_m, rec_t,
                   bool(record_tensions), rec_u, bool(record_sheaves))
        if bad >= 0:
            self._time = float(t[bad])
            raise FloatingPointError(
                f"non-finite state within t = {t[bad]:.6g} .. {t[bad + 1]:.6g} s (block z "
                f"{self._zw[0]!r}, payout {self._payout.tolist()}, hook force {fh[bad]!r} N)")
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
        return float(self._zw[0])

    @property
    def block_velocity_m_per_s(self) -> float:
        """Block velocity [m/s, up +]."""
        return float(self._zw[1])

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
        """Steps taken, active-set iterations, non-converged steps, most iterations in a step."""
        c = self._cnt
        return {"steps": int(c[_C_STEPS]), "iterations": int(c[_C_ITER]),
                "nonconverged_steps": int(c[_C_NONCONV]), "max_iterations": int(c[_C_MAXIT])}

    @property
    def nonconverged_steps(self) -> int:
        """Steps whose stick/slip iteration hit the bound."""
        return int(self._cnt[_C_NONCONV])
