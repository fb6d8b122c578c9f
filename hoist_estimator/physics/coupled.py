"""Coupled lift: the multibody vessel/boom/block/load model with each crane's hoist wire replaced
by its sheave-chain reeving (thesis 5.4, eq. 5.13-5.15).

Per crane and equalizer group g (two per crane; Thialf circuit g <-> sensor g + 1):

1. The multibody state gives the hoist-wire elongation of the group, the linearised
   relative boom-tip/block motion along the wire (eq. 5.13-5.15, generalised by
   :meth:`~hoist_estimator.physics.lift.LiftModel.hoist_elongation_rows`)::

       dL_g = R_p,g x_p + R_f,g x_f,        dL_g' = R_p,g v_p + R_f,g v_f

   (with ``block_rotation`` the two groups hang at +- the lever arm: ``dL = common +- a tilt``).
2. The reeving is driven by that motion: circuit g sees the block at
   ``z_g = z_ref,g - dL_g`` [m, reeving coordinates, up +] with rate ``-dL_g'`` (cubic
   Hermite path within a coupling step) and the winch payouts, and returns its fall force
   ``F_g`` (friction, wire nonlinearity and damping included).
3. The force pair ``T_g = T0_g + F_g - F_ref,g`` acts equal and opposite on the boom tip and the
   block along the wire (thesis eq. 5.15). It is applied in the tangent-corrected partitioned
   form of :mod:`hoist_estimator.physics.lift`: a tangent stiffness/damping ``k_t, b_t`` stays in
   the implicit Newmark matrices and only the correction ``T_g - T0_g - k_t dL_g - b_t dL_g'``
   is applied explicitly, linearly extrapolated to t + dt (a fully explicit force pair is
   unstable at dt = 10 ms).

Step n -> n + 1 (time t_n -> t_n + dt): the Newmark step with the correction from the reeving
forces at t_n, then the elongations at t_n+1, then each reeving is advanced over the same
interval to those elongations, giving the forces at t_n+1.

The *spring element* variant (thesis 6.4) keeps the hoist wire as the linear spring-dashpot of
the reeving's equivalent stiffness ``k_eq`` (``T_g = T0_g + k_g dL_g + c_g dL_g'``, no reeving):
the measuring-sheave wire force is then the group tension over the circuit's falls.

Outputs (per recorded step): the true hook load per crane (the vertical force of the slings on
the hook, linear connector forces incl. their geometric terms: load + rigging, not the block),
the hoist-wire force per crane and group, the measuring-sheave wire force and load-pin force per
sensor, the number of stuck sheaves, the group elongations and the free displacements (block and
load motions). Linear connector tensions (not eq. 5.9-5.12) are the right output of the linear
model (see :meth:`~hoist_estimator.physics.multibody.LinearModel.connector_tensions_nonlinear`).

An external upward force on the load (a barge's support during load transfer, thesis 1.2,
3.1.3) can be prescribed per step. Its geometric stiffness is that of the free-hanging reference:
the load-on-barge phases are modelled with the pendulum stiffness of the hanging load. A load
can also be landed on a fixed support (:meth:`CoupledLift.land`: a quay): a unilateral
vertical spring-dashpot under its CoG whose force follows the state, so the winches lift the
load off through the rope's stiffness and set it down again (the support holds the load's
height only; horizontally it keeps the hanging load's pendulum stiffness, as above).

All stepping runs in allocation-free ``@njit`` kernels (:func:`_coupled_run` for batch runs, the
same step for the per-tick :meth:`CoupledLift.advance` of the live estimator);
:meth:`CoupledLift.run_reference` is the slow Python loop of the same equations they are tested
against.
"""

from __future__ import annotations

import hashlib
import math
import sys
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numba import njit

from hoist_estimator.physics import lift as _lift_module
from hoist_estimator.physics import multibody as _multibody_module
from hoist_estimator.physics import sheave_chain as _sheave_chain_module
from hoist_estimator.physics import wire as _wire_module
from hoist_estimator.physics.connectors import relative_motion_matrix
from hoist_estimator.physics.lift import LiftModel, _hoist_corrected_step
from hoist_estimator.physics.multibody import NewmarkIntegrator, _outputs
from hoist_estimator.physics.sheave_chain import (ReevingModel, _advance_prescribed,
                                                  _min_fall_tension)

__all__ = ["CoupledLift", "CoupledRun", "CoupledSample", "hook_load_rows", "quasi_static_free",
           "LANDING_STIFFNESS_N_PER_M", "LANDING_DAMPING_RATIO"]

#: Stiffness of the support a landed load rests on [N/m] (:meth:`CoupledLift.land`): a quay
#: with a timber or elastomer grillage under a 6000 t module, 6 cm under the full weight, about
#: three times the dual lift's vertical hoist stiffness (a haul-in unloads it by 1/1.3 of what
#: a rigid support would take). The force is explicit per coupling step (10 ms); 5e9 N/m was
#: tried first and the load bounced (with an error in the scenario's payout since fixed; not
#: tried again).
LANDING_STIFFNESS_N_PER_M = 1.0e9
#: Damping of that support, fraction of critical for the load's mass on it.
LANDING_DAMPING_RATIO = 0.5


def quasi_static_free(lin, f_free: object) -> np.ndarray:
    """Free displacement [m, rad] in static equilibrium under ``f_free`` (n_f,), vessel at rest.

    ``K_ff x = f`` solved on the range of K_ff (eigenvalues above 1e-10 of the largest): a
    mechanism (the yaw of a load on a single hook) carries no static load and stays at 0.
    """
    _, _, k = lin.matrices_ff()
    w, v = np.linalg.eigh(k)
    keep = w > 1e-10 * max(abs(w).max(), 1e-300)
    return v[:, keep] @ ((v[:, keep].T @ np.asarray(f_free, dtype=float)) / w[keep])


# ---------------------------------------------------------------------------------------------
# hook load rows
# ---------------------------------------------------------------------------------------------


def hook_load_rows(lift: LiftModel) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Linear hook load per crane: ``H_c = H0_c + R_c q + Rd_c q'`` [N].

    The vertical force the crane's slings pull its hook down with, from the linearised
    connector forces on the block (axial and geometric stiffness of the static tensions,
    axial and lateral damping; thesis App. A): the force on the block of sling s is
    ``T0 e + K_c D x + C_c D x'`` with ``K_c = k e e' + T0/L0 (I - e e')`` and D the relative
    motion matrix of eq. 5.7 (:mod:`hoist_estimator.physics.connectors`).

    Returns
    -------
    h0 : ndarray, shape (n_cranes,)
        Static hook load [N] (load and rigging share of the crane).
    rows, rate_rows : ndarray, shape (n_cranes, n_q)
        Rows on the generalized displacements [N/m, N/rad] and velocities [N s/m].
    """
    lin = lift.linear
    n_q = len(lin.q_names)
    t = lin.joint_matrix
    index = {n: i for i, n in enumerate(lin.body_names)}
    n_c = len(lift.crane_names)
    h0 = np.zeros(n_c)
    rows = np.zeros((n_c, n_q))
    rate_rows = np.zeros((n_c, n_q))
    for ci, crane in enumerate(lift.crane_names):
        block = f"block_{crane}"
        for i, c in enumerate(lin.connectors):
            if c.kind != "sling" or c.body_a != block:
                continue
            ia, ib = index[c.body_a], index[c.body_b]
            t_ab = np.vstack([t[6 * ia:6 * ia + 6], t[6 * ib:6 * ib + 6]])
            d = relative_motion_matrix(c, lin.bodies[ia].cog_m, lin.bodies[ib].cog_m)
            e = c.direction
            ee = np.outer(e, e)
            t0 = lin.static_tension_N[i]
            kc = lin.matrix_axial_stiffness_N_per_m[i] * ee + t0 / c.length0_m * (np.eye(3) - ee)
            cc = lin.matrix_axial_damping_Ns_per_m[i] * ee \
                + c.lateral_damping_Ns_per_m * (np.eye(3) - ee)
            h0[ci] -= t0 * e[2]
            rows[ci] -= (kc @ d @ t_ab)[2]
            rate_rows[ci] -= (cc @ d @ t_ab)[2]
    return h0, rows, rate_rows


# ---------------------------------------------------------------------------------------------
# results
# ---------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class CoupledRun:
    """Time histories of a :meth:`CoupledLift.run` (row 0 = the state before the first step).

    Attributes
    ----------
    t_s : ndarray, shape (n,)
        Times [s] since the start of the run.
    crane_names : tuple of str
    free_names : tuple of str
        Names of the free coordinates (columns of ``free_displacement``).
    hook_load_N : ndarray, shape (n, n_cranes)
        True hook load (slings on the hook, vertical) [N].
    hoist_force_N : ndarray, shape (n, n_cranes, 2)
        Hoist-wire force of each group [N] (``T0_g + F_g - F_ref,g``, or the spring's).
    hoist_elongation_m : ndarray, shape (n, n_cranes, 2)
        Group elongations dL [m] (+: tip and block apart).
    measuring_wire_force_N, pin_force_N : ndarray, shape (n, n_cranes, n_sensors)
        Wire force at each measuring sheave and force on its load pin [N], noise-free.
    n_stuck : ndarray of int, shape (n, n_cranes)
        Stuck sheaves per crane (0 for the spring element).
    free_displacement : ndarray, shape (n, n_f)
        Free coordinates [m, rad] (increments about the static equilibrium).
    support_contact_N : ndarray, shape (n,)
        Upward force of the fixed support on a landed load [N] (:meth:`CoupledLift.land`;
        0 while the load hangs free). A prescribed ``support_N`` comes on top.
    min_fall_tension_N : ndarray, shape (n, n_cranes)
        Smallest fall tension of each crane's reeving [N] (the spring element: the smaller
        circuit's mean fall force), the quantity SLACK_WIRE judges.
    """

    t_s: np.ndarray
    crane_names: tuple[str, ...]
    free_names: tuple[str, ...]
    hook_load_N: np.ndarray
    hoist_force_N: np.ndarray
    hoist_elongation_m: np.ndarray
    measuring_wire_force_N: np.ndarray
    pin_force_N: np.ndarray
    n_stuck: np.ndarray
    free_displacement: np.ndarray
    support_contact_N: np.ndarray
    min_fall_tension_N: np.ndarray

    def motion(self, name: str) -> np.ndarray:
        """History of one free coordinate (e.g. ``"block_ps.z"``, ``"load.rx"``), shape (n,)."""
        try:
            return self.free_displacement[:, self.free_names.index(name)]
        except ValueError:
            raise KeyError(f"unknown coordinate {name!r}; known: {self.free_names}") from None


@dataclass(frozen=True)
class CoupledSample:
    """Outputs at the current time (:meth:`CoupledLift.advance`); shapes as one row of
    :class:`CoupledRun`."""

    t_s: float
    hook_load_N: np.ndarray
    hoist_force_N: np.ndarray
    hoist_elongation_m: np.ndarray
    measuring_wire_force_N: np.ndarray
    pin_force_N: np.ndarray
    n_stuck: np.ndarray
    free_displacement: np.ndarray


# ---------------------------------------------------------------------------------------------
# kernels
# ---------------------------------------------------------------------------------------------
#
# numba's on-disk cache (cache=True) is keyed by the source of the kernel's own file only, but
# these kernels compile the sheave-chain, Newmark and wire kernels of other modules into
# themselves: an edit there would leave a stale copy in this module's cache. So their cache
# stamp is the hash of this file and of every module whose kernels they call
# (:func:`_stamp_cache`, applied after each definition).

_KERNEL_SOURCES = (_lift_module, _multibody_module, _sheave_chain_module, _wire_module)


def _stamp_cache(dispatcher):
    """Make a dispatcher's cache depend on the sources of :data:`_KERNEL_SOURCES` too."""
    h = hashlib.sha256()
    for module in (sys.modules[__name__], *_KERNEL_SOURCES):
        h.update(Path(module.__file__).read_bytes())
    try:
        dispatcher._cache._cache_file._source_stamp = h.digest()
    except AttributeError:  # pragma: no cover - numba internals changed: plain caching
        pass
    return dispatcher


@njit(cache=True)
def _hook_loads(h0, hr_p, hr_f, hd_p, hd_f, state, presc, out):  # pragma: no cover - numba
    """out[c] = h0[c] + hr_p[c] x_p + hr_f[c] x_f + hd_p[c] v_p + hd_f[c] v_f."""
    npr = hr_p.shape[1]
    for c in range(h0.size):
        s = h0[c]
        for j in range(npr):
            s += hr_p[c, j] * presc[j] + hd_p[c, j] * presc[npr + j]
        for j in range(hr_f.shape[1]):
            s += hr_f[c, j] * state[0, j] + hd_f[c, j] * state[1, j]
        out[c] = s


@njit(cache=True)
def _spring_outputs(t0, k_g, c_g, dl, dld, pay, circ_w, sens_circ, inv_falls, cos_beta, tension,
                    wire, pin):  # pragma: no cover - numba
    """Spring element: group tensions ``T0 + k (dL - delta) + c dL'`` and the pins' forces.

    ``delta_g = (p_left + p_right) / falls_g`` is the hoist-length change of circuit g by the
    payout of its winches (circ_w (n_c, 2, 2): winch index at either end, -1 anchored).
    """
    n_c = wire.shape[0]
    for c in range(n_c):
        for g in range(2):
            p = 0.0
            for e in range(2):
                q = circ_w[c, g, e]
                if q >= 0:
                    p += pay[c, q]
            h = 2 * c + g
            tension[h] = t0[h] + k_g[h] * (dl[h] - p * inv_falls[c, g]) + c_g[h] * dld[h]
    for c in range(n_c):
        for s in range(wire.shape[1]):
            g = sens_circ[c, s]
            w = tension[2 * c + g] * inv_falls[c, g]
            wire[c, s] = w
            pin[c, s] = 2.0 * w * cos_beta[c]


@njit(cache=True)
def _contact_force(contact, ct_rf, ct_rp, state, presc):  # pragma: no cover - numba
    """Upward force of the fixed support on the landed load [N] at the current state.

    contact : (6,) ``[active, k, c, carried, u0, force]`` (stiffness [N/m], damping [N s/m],
    force carried at the landing [N], the load's height there [m]; ``force`` is written);
    ct_rf (n_f,), ct_rp (n_p,) : rows of the load's vertical displacement at its CoG on the free
    and prescribed coordinates. ``F = max(0, carried - k (u - u0) - c u')``: unilateral, the
    load lifts off when the hook takes more than it weighs.
    """
    npr = ct_rp.size
    u = 0.0
    ud = 0.0
    for j in range(ct_rf.size):
        u += ct_rf[j] * state[0, j]
        ud += ct_rf[j] * state[1, j]
    for j in range(npr):
        u += ct_rp[j] * presc[j]
        ud += ct_rp[j] * presc[npr + j]
    f = contact[3] - contact[1] * (u - contact[4]) - contact[2] * ud
    if f < 0.0:
        f = 0.0
    contact[5] = f
    return f


@njit(cache=True)
def _coupled_step(dt, presc_now, presc_next, pay_next, sup_next, mb, hk, sp, rv0, rv1, n_cr,
                  spring):  # pragma: no cover - numba
    """One coupling step t_n -> t_n + dt, allocation-free; returns False on a non-finite state.

    mb : multibody tuple (prop, coeffs, state, rows_p, rows_f, t0, k_m, c_m, g_mat, c_prev,
    extrapolate, dl, dld, corr, f_work, work, f_free, e_sup, contact, ct_rf, ct_rp; see
    :func:`_contact_force`); hk : hook-load tuple
    (h0, hr_p, hr_f, hd_p, hd_f, hook); sp : per-crane reeving buffers (tension (2 n_c,),
    z_ref (n_c, 2), f_ref (n_c, 2), fall (n_c, 2), stiff (n_c, 2), wire (n_c, n_s),
    pin (n_c, n_s), nstuck (n_c,) int64, zbuf (2,), wbuf (2,), k_g, c_g, sens_circ, inv_falls,
    cos_beta, circ_w); rv0, rv1 : ``ReevingModel.kernel_args()`` of crane 0 and 1 (rv1 = rv0 for a
    single crane, n_cr = 1).
    """
    (prop, coeffs, state, rows_p, rows_f, t0, k_m, c_m, g_mat, c_prev, extrapolate, dl, dld,
     corr, f_work, work, f_free, e_sup, contact, ct_rf, ct_rp) = mb
    (tension, z_ref, f_ref, fall, stiff, wire, pin, nstuck, zbuf, wbuf, k_g, c_g, sens_circ,
     inv_falls, cos_beta, circ_w) = sp
    sup = sup_next
    if contact[0] > 0.0:
        sup += _contact_force(contact, ct_rf, ct_rp, state, presc_now)
    for i in range(f_free.size):
        f_free[i] = sup * e_sup[i]
    # 1. Newmark step with the hoist correction from the tensions at t_n
    _hoist_corrected_step(prop, coeffs, state, presc_now, presc_next, f_free, rows_p, rows_f,
                          tension, t0, k_m, c_m, g_mat, c_prev, extrapolate, dl, dld, corr,
                          f_work, work)
    # 2. group elongations at t_n+1
    _outputs(rows_p, rows_f, state, presc_next, dl, dld)
    for h in range(dl.size):
        if not (math.isfinite(dl[h]) and math.isfinite(dld[h])):
            return False
    # 3. the reevings (or the springs) to t_n+1
    if spring:
        _spring_outputs(t0, k_g, c_g, dl, dld, pay_next, circ_w, sens_circ, inv_falls, cos_beta,
                        tension, wire, pin)
        for c in range(n_cr):
            nstuck[c] = 0
    else:
        for c in range(n_cr):
            for g in range(2):
                zbuf[g] = z_ref[c, g] - dl[2 * c + g]
                wbuf[g] = -dld[2 * c + g]
            if c == 0:
                ns = _advance_prescribed(rv0, dt, pay_next[c], zbuf, wbuf, fall[c], stiff[c],
                                         wire[c], pin[c])
            else:
                ns = _advance_prescribed(rv1, dt, pay_next[c], zbuf, wbuf, fall[c], stiff[c],
                                         wire[c], pin[c])
            if ns < 0:
                return False
            nstuck[c] = ns
            for g in range(2):
                tension[2 * c + g] = t0[2 * c + g] + fall[c, g] - f_ref[c, g]
    (h0, hr_p, hr_f, hd_p, hd_f, hook) = hk
    _hook_loads(h0, hr_p, hr_f, hd_p, hd_f, state, presc_next, hook)
    return True


@njit(cache=True)
def _record(row, mb, hk, sp, rv0, rv1, n_cr, spring, rec_hook, rec_hoist, rec_dl, rec_wire,
            rec_pin, rec_stuck, rec_x, rec_contact, rec_min):  # pragma: no cover - numba
    """Write the current outputs into row ``row`` of the record arrays (``rec_min``: each
    crane's smallest fall tension, from its reeving's segments, or the spring's circuits)."""
    state = mb[2]
    dl = mb[11]
    contact = mb[18]
    rec_contact[row] = contact[5] if contact[0] > 0.0 else 0.0
    hook = hk[5]
    tension = sp[0]
    wire = sp[5]
    pin = sp[6]
    nstuck = sp[7]
    for c in range(n_cr):
        rec_hook[row, c] = hook[c]
        rec_stuck[row, c] = nstuck[c]
        for g in range(2):
            rec_hoist[row, c, g] = tension[2 * c + g]
            rec_dl[row, c, g] = dl[2 * c + g]
        for s in range(wire.shape[1]):
            rec_wire[row, c, s] = wire[c, s]
            rec_pin[row, c, s] = pin[c, s]
        lo = math.inf
        if spring:
            inv_falls = sp[13]
            for g in range(2):
                lo = min(lo, tension[2 * c + g] * inv_falls[c, g])
        elif c == 0:
            lo = _min_fall_tension(rv0)
        else:
            lo = _min_fall_tension(rv1)
        rec_min[row, c] = lo
    for j in range(rec_x.shape[1]):
        rec_x[row, j] = state[0, j]


@njit(cache=True)
def _coupled_run(k0, k1, dt, presc, pay, sup, rec_every, mb, hk, sp, rv0, rv1, n_cr, spring,
                 rec_hook, rec_hoist, rec_dl, rec_wire, rec_pin, rec_stuck,
                 rec_x, rec_contact, rec_min):  # pragma: no cover - numba
    """Steps k0 -> k1 of the series (presc (nt, 9), pay (nt, n_c, n_w), sup (nt,)).

    Step k -> k + 1 uses presc[k], presc[k + 1], pay[k + 1], sup[k + 1]; after step k + 1 the
    outputs are recorded in row (k + 1) / rec_every if it divides. Returns -1, or the step at
    whose end the state was first non-finite.
    """
    for k in range(k0, k1):
        ok = _coupled_step(dt, presc[k], presc[k + 1], pay[k + 1], sup[k + 1], mb, hk, sp, rv0,
                           rv1, n_cr, spring)
        if not ok:
            return k
        if (k + 1) % rec_every == 0:
            _record((k + 1) // rec_every, mb, hk, sp, rv0, rv1, n_cr, spring, rec_hook,
                    rec_hoist, rec_dl, rec_wire, rec_pin, rec_stuck, rec_x, rec_contact,
                    rec_min)
    return -1


@njit(cache=True)
def _coupled_interp(n, dt, presc_a, presc_b, pay_a, pay_b, sup_a, sup_b, pbuf0, pbuf1, paybuf,
                    mb, hk, sp, rv0, rv1, n_cr, spring):  # pragma: no cover - numba
    """n steps with the inputs interpolated linearly from (a) to (b) (the per-tick advance).

    pbuf0, pbuf1 : (9,) scratch; paybuf : (n_c, n_w) scratch. Returns -1 or the failing step.
    """
    for i in range(presc_a.size):
        pbuf0[i] = presc_a[i]
    for k in range(n):
        f1 = (k + 1) / n
        for i in range(presc_a.size):
            pbuf1[i] = presc_a[i] + (presc_b[i] - presc_a[i]) * f1
        for c in range(paybuf.shape[0]):
            for q in range(paybuf.shape[1]):
                paybuf[c, q] = pay_a[c, q] + (pay_b[c, q] - pay_a[c, q]) * f1
        s1 = sup_a + (sup_b - sup_a) * f1
        ok = _coupled_step(dt, pbuf0, pbuf1, paybuf, s1, mb, hk, sp, rv0, rv1, n_cr, spring)
        if not ok:
            return k
        for i in range(presc_a.size):
            pbuf0[i] = pbuf1[i]
    return -1


for _kernel in (_hook_loads, _spring_outputs, _contact_force, _coupled_step, _record,
                _coupled_run, _coupled_interp):
    _stamp_cache(_kernel)


# ---------------------------------------------------------------------------------------------
# model class
# ---------------------------------------------------------------------------------------------


class CoupledLift:
    """Multibody lift with each hoist wire replaced by its reeving model (thesis 5.4).

    Parameters
    ----------
    lift : LiftModel
        From :func:`~hoist_estimator.physics.lift.build_lift`. For the reeving variant its
        matrices hold the tangent hoist stiffness k_t (``hoist_matrix_stiffness_N_per_m``,
        recommended: the reeving's k_eq); for the spring element they must hold the true
        hoist stiffness (the default of ``build_lift``).
    reevings : sequence of ReevingModel
        One per crane, in the lift's crane order, each with two circuits (Thialf: circuit g =
        sensor g + 1 = block group g + 1) and settled (``settle_static``) so that its fall force
        equals the lift's static hoist tension of that crane (0.1 %). Their state is advanced
        in place. The spring element reads only their topology (falls per circuit, beta).
    dt_s : float
        Coupling (Newmark) step [s]; the reevings sub-step at their own ``time_step_s``.
    spring_element : bool
        The hoist wire as the linear k_eq spring (thesis 6.4), no reeving dynamics.
    extrapolate : bool
        Extrapolate the explicit hoist correction to t + dt (recommended, see ``lift.py``).

    Notes
    -----
    Stability: the reeving's true stiffness (stuck sheaves: the falls' own ``sum EA/L``, ~10 %
    above k_eq for 4x20) must stay within ~30 % of k_t. The time step limit is that of the
    partitioned correction (measured stable at 10 ms), not of the sheave chain (implicit).
    """

    def __init__(self, lift: LiftModel, reevings: Sequence[ReevingModel], dt_s: float, *,
                 spring_element: bool = False, extrapolate: bool = True) -> None:
        if not (math.isfinite(dt_s) and dt_s > 0.0):
            raise ValueError(f"dt_s must be > 0, got {dt_s!r}")
        n_c = len(lift.crane_names)
        if len(reevings) != n_c:
            raise ValueError(f"need one reeving per crane ({n_c}), got {len(reevings)}")
        if n_c not in (1, 2):
            raise ValueError("the coupled lift has one or two cranes")
        self.lift = lift
        self.reevings = list(reevings)
        self.spring_element = bool(spring_element)
        self.extrapolate = bool(extrapolate)
        self.dt_s = float(dt_s)
        t0_crane = lift.static_hoist_tension_N()
        n_s = None
        for c, r in enumerate(self.reevings):
            topo = r.topology
            if topo.n_circuits != 2:
                raise ValueError(f"crane {lift.crane_names[c]}: the reeving needs 2 circuits "
                                 f"(one per equalizer group), got {topo.n_circuits}")
            if n_s is None:
                n_s = topo.n_sensors
            elif topo.n_sensors != n_s:
                raise ValueError("all reevings need the same number of load pins")
            f = r.fall_force_sum_N()
            if not abs(f - t0_crane[c]) <= 1e-3 * t0_crane[c]:
                raise ValueError(
                    f"crane {lift.crane_names[c]}: reeving fall force {f:.6g} N is not the "
                    f"lift's static hoist tension {t0_crane[c]:.6g} N; settle_static it first")
        if self.spring_element and not np.allclose(lift.matrix_group_stiffness_N_per_m,
                                                   lift.hoist_group_stiffness_N_per_m):
            raise ValueError("the spring element needs the true hoist stiffness in the matrices")
        self.n_sensors = int(n_s)
        lin = lift.linear
        rows = lift.hoist_rows.reshape(lift.n_hoist, -1)
        self._integrator = NewmarkIntegrator(lin, dt_s, output_rows=rows)
        it = self._integrator
        self._g = np.ascontiguousarray(lift.hoist_force_matrix())
        nh = lift.n_hoist
        self._t0 = lift.hoist_static_group_tension_N.reshape(-1).copy()
        self._km = lift.matrix_group_stiffness_N_per_m.reshape(-1).copy()
        self._cm = lift.matrix_group_damping_Ns_per_m.reshape(-1).copy()
        self._kg = lift.hoist_group_stiffness_N_per_m.reshape(-1).copy()
        self._cg = lift.hoist_group_damping_Ns_per_m.reshape(-1).copy()
        self._c_prev = np.full(nh, np.nan)
        self._dl = np.zeros(nh)
        self._dld = np.zeros(nh)
        self._corr = np.zeros(nh)
        self._f_work = np.zeros(lin.n_free)
        self._f_free = np.zeros(lin.n_free)
        self._e_sup = np.ascontiguousarray(lift.load_force_vector([0, 0, 1.0, 0, 0, 0]))
        # landed load: [active, k, c, carried, u0, force] and its height rows (see land())
        self._contact = np.zeros(6)
        i_load = lin.body_names.index("load")
        z_row = lin.joint_matrix[6 * i_load + 2]
        self._ct_rf = np.ascontiguousarray(z_row[lin.free])
        self._ct_rp = np.ascontiguousarray(z_row[lin.prescribed])
        # hook loads
        h0, hr, hd = hook_load_rows(lift)
        self._h0 = h0
        self._hr_p = np.ascontiguousarray(hr[:, lin.prescribed])
        self._hr_f = np.ascontiguousarray(hr[:, lin.free])
        self._hd_p = np.ascontiguousarray(hd[:, lin.prescribed])
        self._hd_f = np.ascontiguousarray(hd[:, lin.free])
        self._hook = np.zeros(n_c)
        # reeving side
        self._tension = self._t0.copy()
        self._z_ref = np.zeros((n_c, 2))
        self._f_ref = np.zeros((n_c, 2))
        self._fall = np.zeros((n_c, 2))
        self._stiff = np.zeros((n_c, 2))
        self._wire = np.zeros((n_c, n_s))
        self._pin = np.zeros((n_c, n_s))
        self._nstuck = np.zeros(n_c, dtype=np.int64)
        self._zbuf = np.zeros(2)
        self._wbuf = np.zeros(2)
        self._sens_circ = np.zeros((n_c, n_s), dtype=np.int64)
        self._inv_falls = np.zeros((n_c, 2))
        self._cos_beta = np.zeros(n_c)
        self._circ_w = np.full((n_c, 2, 2), -1, dtype=np.int64)
        self._snapshots = []
        for c, r in enumerate(self.reevings):
            topo = r.topology
            self._z_ref[c] = r.circuit_block_z_m()
            self._f_ref[c] = r.circuit_fall_force_N()
            for s in range(n_s):
                self._sens_circ[c, s] = topo.circuit_of_sheave(int(topo.measuring_sheave[s]))
            afall = np.asarray(topo.segment_is_fall, float)
            for g in range(2):
                so = topo.segment_offset
                self._inv_falls[c, g] = 1.0 / afall[so[g]:so[g + 1]].sum()
            self._cos_beta[c] = math.cos(topo.measuring_beta_rad)
            self._circ_w[c, :, 0] = topo.left_winch
            self._circ_w[c, :, 1] = topo.right_winch
            self._snapshots.append([a.copy() if isinstance(a, np.ndarray) else a
                                    for a in r.kernel_args()])
        n_winches = {r.topology.n_winches for r in self.reevings}
        if len(n_winches) != 1:
            raise ValueError("all reevings need the same number of winches")
        self._n_w = n_winches.pop()
        self._payout = np.zeros((n_c, self._n_w))
        self._support_N = 0.0
        self._time = 0.0
        self._pbuf0 = np.zeros(3 * lin.n_prescribed)
        self._pbuf1 = np.zeros(3 * lin.n_prescribed)
        self._paybuf = np.zeros((n_c, self._n_w))
        self._mb = (it.operator.propagator, it.operator.coeffs, it.state, it.rows_p, it.rows_f,
                    self._t0, self._km, self._cm, self._g, self._c_prev, self.extrapolate,
                    self._dl, self._dld, self._corr, self._f_work, it._work, self._f_free,
                    self._e_sup, self._contact, self._ct_rf, self._ct_rp)
        self._hk = (self._h0, self._hr_p, self._hr_f, self._hd_p, self._hd_f, self._hook)
        self._no_record: tuple | None = None     # record scratch of run_inputs (never written)
        self._sp = (self._tension, self._z_ref, self._f_ref, self._fall, self._stiff, self._wire,
                    self._pin, self._nstuck, self._zbuf, self._wbuf, self._kg, self._cg,
                    self._sens_circ, self._inv_falls, self._cos_beta, self._circ_w)
        self.reset()

    # ----------------------------------------------------------------------- properties
    @property
    def crane_names(self) -> tuple[str, ...]:
        """Crane labels in the lift's order."""
        return self.lift.crane_names

    @property
    def time_s(self) -> float:
        """Time since the last :meth:`reset` [s]."""
        return self._time

    @property
    def n_cranes(self) -> int:
        """Number of cranes (1 or 2)."""
        return len(self.lift.crane_names)

    @property
    def payout_m(self) -> np.ndarray:
        """Current winch payouts [m], shape (n_cranes, n_winches)."""
        return self._payout.copy()

    def support_response(self) -> np.ndarray:
        """Quasi-static hook-load change per newton of upward support force on the load [N/N],
        shape (n_cranes,) (the support's share taken from each crane; sums to -1)."""
        return self._hr_f @ quasi_static_free(self.lift.linear, self._e_sup)

    def static_hook_load_N(self) -> np.ndarray:
        """Static hook load per crane [N], shape (n_cranes,)."""
        return self._h0.copy()

    def transfer_payout_m(self) -> np.ndarray:
        """Payout per winch [m] per crane that keeps the load in place when an upward support
        force equal to the load's weight replaces the hooks (linear quasi-statics), shape
        (n_cranes,).

        The payout lengthens each circuit's rope: a hoist-length change ``delta = payout x
        winches / falls`` that the lift sees as the force pair ``-k delta`` per crane. Solved so
        that the load under each hook does not move vertically when support and payout change
        together (a load resting on a barge or quay). With a nonlinear rope the true payout
        differs by the rope's secant/tangent stiffness ratio; the support takes the rest.
        """
        lift = self.lift
        lin = lift.linear
        n_c = self.n_cranes
        w_load = lift.geometry.load_mass_kg * lin.gravity_m_per_s2
        x_s = quasi_static_free(lin, self._e_sup * w_load)
        g = lift.hoist_force_matrix()               # (n_f, 2 n_c)
        k = lift.hoist_group_stiffness_N_per_m      # (n_c, 2)
        cols = []
        for c in range(n_c):
            dc = np.zeros(2 * n_c)
            dc[2 * c:2 * c + 2] = -k[c]            # unit hoist-length change of crane c
            cols.append(quasi_static_free(lin, g @ dc))
        # vertical displacement of the load at the points under the hooks
        i = lin.body_names.index("load")
        t = lin.joint_matrix[6 * i:6 * i + 6][:, lin.free]
        cog = lin.bodies[i].cog_m
        rows = []
        for c in range(n_c):
            tip = lift.geometry.cranes[c].tip_m
            r = np.array([tip[0] - cog[0], tip[1] - cog[1], 0.0])
            rows.append(t[2] + r[1] * t[3] - r[0] * t[4])
        rows = np.array(rows)                       # (n_c, n_f)
        a = rows @ np.column_stack(cols)            # (n_c, n_c)
        delta = np.linalg.solve(a, -rows @ x_s)
        out = np.zeros(n_c)
        for c, r in enumerate(self.reevings):
            topo = r.topology
            out[c] = delta[c] * topo.falls / topo.n_winches
        return out

    def set_down(self, carried_N: float, *, ramp_s: float = 20.0, hold_s: float = 10.0) -> None:
        """Let an upward force on the load take ``carried_N`` [N] of its weight, the load kept
        at its height, from the current state (vessel held at its current displacement).

        Over ``ramp_s`` [s] the force ramps from 0 to ``carried_N`` while the winches pay out
        ``carried_N / W x`` :meth:`transfer_payout_m` (the hooks unload, the sheaves slip as in
        a real set-down), then everything is held ``hold_s`` [s]. Not recorded; the force stays
        as the held support (``support_N`` of later runs), the payouts continue from the
        payout reached, and the time runs on by ``ramp_s + hold_s``.
        """
        w = self.lift.geometry.load_mass_kg * self.lift.linear.gravity_m_per_s2
        s = float(carried_N)
        if not (math.isfinite(s) and 0.0 <= s <= w):
            raise ValueError(f"carried_N must be in [0, {w:.6g}] N (the load's weight), got "
                             f"{carried_N!r}")
        dt = self.dt_s
        n_ramp = max(1, int(round(ramp_s / dt)))
        n_hold = max(0, int(round(hold_s / dt)))
        f = np.concatenate([np.arange(n_ramp + 1) / n_ramp, np.ones(n_hold)])
        presc = np.repeat(self._integrator._presc[None].copy(), f.size, axis=0)
        npr = self.lift.linear.n_prescribed
        presc[:, npr:] = 0.0                   # held displacement: no rates, no accelerations
        per_winch = self.transfer_payout_m() * (s / w)
        pay = self._payout[None] + f[:, None, None] * per_winch[None, :, None] \
            * np.ones((1, 1, self._n_w))
        self.run(presc, pay, s * f, record_every=f.size)

    def land(self, carried_N: float, *, ramp_s: float = 20.0, hold_s: float = 10.0,
             stiffness_N_per_m: float = LANDING_STIFFNESS_N_PER_M,
             damping_ratio: float = LANDING_DAMPING_RATIO) -> None:
        """Set the load down on a fixed support (a quay or a moored barge in calm water) that
        then carries ``carried_N`` [N] of its weight, from the free-hanging state after
        :meth:`reset` (vessel at rest or at the reset's displacement).

        :meth:`set_down` first (the ramped force, the payout that keeps the load at its
        height, the hold); then the force is replaced by the support: a unilateral
        spring-dashpot under the load's CoG, ``F = max(0, carried - k (u - u0) - c u')`` with
        u the load's height and u0 its height now. The winches lift the load off by hauling in
        (the hooks take the weight through the rope's stiffness) and set it down by paying out.
        The payouts of later runs continue from the payout reached here; the time restarts
        where it was.

        Parameters
        ----------
        carried_N : float
            Support force at the landing [N], 0 to the load's weight.
        ramp_s, hold_s : float
            Set-down ramp and hold [s] (:meth:`set_down`; not recorded).
        stiffness_N_per_m : float
            Support stiffness [N/m] (:data:`LANDING_STIFFNESS_N_PER_M`).
        damping_ratio : float
            Support damping as a fraction of critical for the load's mass on that stiffness.
        """
        if not (stiffness_N_per_m > 0 and damping_ratio >= 0):
            raise ValueError("the support needs stiffness > 0 and damping ratio >= 0")
        if self._contact[0] > 0.0:
            raise ValueError("the load is already landed; reset() first")
        t_keep = self._time
        self.set_down(carried_N, ramp_s=ramp_s, hold_s=hold_s)
        s = float(carried_N)
        # the support takes over the ramped force at the current height
        npr = self.lift.linear.n_prescribed
        u = float(self._ct_rf @ self._integrator.state[0]
                  + self._ct_rp @ self._integrator._presc[:npr])
        c = 2.0 * float(damping_ratio) * math.sqrt(stiffness_N_per_m
                                                   * self.lift.geometry.load_mass_kg)
        self._contact[:] = (1.0, float(stiffness_N_per_m), c, s, u, s)
        self._support_N = 0.0
        self._time = t_keep

    @property
    def landed(self) -> bool:
        """Whether the load has a support under it (:meth:`land`; it may have lifted off)."""
        return bool(self._contact[0] > 0.0)

    # ----------------------------------------------------------------------- state
    def reset(self, prescribed: object | None = None, settle_s: float = 2.0) -> None:
        """Back to the static equilibrium under gravity, t = 0.

        Without ``prescribed``: the multibody at rest at its reference (vessel at rest, no
        support force) and every reeving at its settled state. With ``prescribed`` (shape (9,),
        the vessel motion at t = 0, e.g. the first MRU sample of the live estimator): the free
        coordinates in quasi-static equilibrium with the vessel displacement (at rest, the
        vessel's rates only enter the next steps), and each reeving moved to the block heights
        that go with it over ``settle_s`` [s] (frictionless this is exact; with friction the
        sheaves keep what that motion leaves, as on board).
        """
        for r, snap in zip(self.reevings, self._snapshots):
            for a, s in zip(r.kernel_args(), snap):
                if isinstance(a, np.ndarray):
                    a[...] = s
        self._integrator.reset()
        self._c_prev[:] = np.nan
        self._tension[:] = self._t0
        for c in range(self.n_cranes):
            self._fall[c] = self._f_ref[c]
        self._payout[:] = 0.0
        self._support_N = 0.0
        self._contact[:] = 0.0
        self._time = 0.0
        if prescribed is not None:
            lin = self.lift.linear
            pr = np.asarray(prescribed, dtype=float).reshape(-1)
            if pr.size != 3 * lin.n_prescribed or not np.all(np.isfinite(pr)):
                raise ValueError(f"prescribed must be finite with shape ({3 * lin.n_prescribed},)")
            _, _, kfp = lin.matrices_fp()
            x = quasi_static_free(lin, -kfp @ pr[:lin.n_prescribed])
            self._integrator.reset(x, None, pr)
            _outputs(self._integrator.rows_p, self._integrator.rows_f, self._integrator.state,
                     self._integrator._presc, self._dl, self._dld)
            if not self.spring_element:
                for c, r in enumerate(self.reevings):
                    z = self._z_ref[c] - self._dl[2 * c:2 * c + 2]
                    res = r.step_prescribed(settle_s, np.zeros(r.topology.n_winches), z,
                                            np.zeros(2))
                    self._tension[2 * c:2 * c + 2] = self._t0[2 * c:2 * c + 2] \
                        + res.fall_force_N - self._f_ref[c]
        self._init_outputs()

    def _init_outputs(self) -> None:
        it = self._integrator
        _outputs(it.rows_p, it.rows_f, it.state, it._presc, self._dl, self._dld)
        _hook_loads(self._h0, self._hr_p, self._hr_f, self._hd_p, self._hd_f, it.state,
                    it._presc, self._hook)
        if self.spring_element:
            _spring_outputs(self._t0, self._kg, self._cg, self._dl, self._dld, self._payout,
                            self._circ_w, self._sens_circ, self._inv_falls, self._cos_beta,
                            self._tension, self._wire, self._pin)
            self._nstuck[:] = 0
        else:
            for c, r in enumerate(self.reevings):
                self._wire[c] = r.measuring_wire_force_N()
                self._pin[c] = r.pin_force_N()
                self._nstuck[c] = int(r.stuck().sum())

    # ----------------------------------------------------------------------- inputs
    def _payout_series(self, payout: object | None, nt: int) -> np.ndarray:
        n_c = self.n_cranes
        if payout is None:
            return np.repeat(self._payout[None], nt, axis=0)
        p = np.ascontiguousarray(payout, dtype=float)
        if p.shape != (nt, n_c, self._n_w) or not np.all(np.isfinite(p)):
            raise ValueError(f"payout must be finite with shape ({nt}, {n_c}, {self._n_w})")
        return p

    def _kernels(self) -> tuple:
        rv0 = self.reevings[0].kernel_args()
        rv1 = self.reevings[1].kernel_args() if self.n_cranes > 1 else rv0
        return rv0, rv1

    def run(self, prescribed: object, payout_m: object | None = None,
            support_N: object | None = None, record_every: int = 1,
            progress: Callable[[float], None] | None = None,
            chunk_steps: int = 6000) -> CoupledRun:
        """Integrate over a series on the coupling grid, from the current state.

        Parameters
        ----------
        prescribed : array_like, shape (nt, 9)
            Vessel motion ``[z, roll, pitch, rates, accelerations]`` at t_k = t_now + k dt
            [m, rad, /s, /s^2] (row 0 is the current time; it must match the current state's
            vessel motion, e.g. 0 after :meth:`reset`), see
            :func:`~hoist_estimator.physics.lift.vessel_motion_series`.
        payout_m : array_like, shape (nt, n_cranes, n_winches), optional
            Winch payouts [m, + paying out] (row 0 must be the current payout); default: held.
        support_N : array_like, shape (nt,), optional
            Upward external force on the load [N] (a barge's support); default 0.
        record_every : int
            Record every this many steps (row 0 is the current state).
        progress : callable, optional
            ``progress(fraction)`` after each chunk of ``chunk_steps`` steps.

        Returns
        -------
        CoupledRun
        """
        pr = np.ascontiguousarray(prescribed, dtype=float)
        npr = self.lift.linear.n_prescribed
        if pr.ndim != 2 or pr.shape[1] != 3 * npr or pr.shape[0] < 1:
            raise ValueError(f"prescribed must have shape (nt, {3 * npr})")
        if not np.all(np.isfinite(pr)):
            raise ValueError("prescribed motion must be finite")
        nt = pr.shape[0]
        pay = self._payout_series(payout_m, nt)
        sup = (np.full(nt, self._support_N) if support_N is None
               else np.ascontiguousarray(support_N, dtype=float).reshape(-1))
        if sup.shape != (nt,) or not np.all(np.isfinite(sup)):
            raise ValueError(f"support_N must be finite with shape ({nt},)")
        every = int(record_every)
        if every < 1:
            raise ValueError("record_every must be >= 1")
        self._start_series(pr, pay)
        n_rec = (nt - 1) // every + 1
        n_c, n_s, n_f = self.n_cranes, self.n_sensors, self.lift.linear.n_free
        rec = dict(hook=np.zeros((n_rec, n_c)), hoist=np.zeros((n_rec, n_c, 2)),
                   dl=np.zeros((n_rec, n_c, 2)), wire=np.zeros((n_rec, n_c, n_s)),
                   pin=np.zeros((n_rec, n_c, n_s)), stuck=np.zeros((n_rec, n_c), np.int64),
                   x=np.zeros((n_rec, n_f)), contact=np.zeros(n_rec),
                   min=np.zeros((n_rec, n_c)))
        self._init_outputs()
        rv0, rv1 = self._kernels()
        _record(0, self._mb, self._hk, self._sp, rv0, rv1, n_c, self.spring_element,
                rec["hook"], rec["hoist"], rec["dl"], rec["wire"], rec["pin"], rec["stuck"],
                rec["x"], rec["contact"], rec["min"])
        k = 0
        chunk = max(1, int(chunk_steps))
        while k < nt - 1:
            k1 = min(nt - 1, k + chunk)
            bad = _coupled_run(k, k1, self.dt_s, pr, pay, sup, every, self._mb, self._hk,
                               self._sp, rv0, rv1, n_c, self.spring_element, rec["hook"],
                               rec["hoist"], rec["dl"], rec["wire"], rec["pin"], rec["stuck"],
                               rec["x"], rec["contact"], rec["min"])
            if bad >= 0:
                self._fail(self._time + bad * self.dt_s)
            k = k1
            if progress is not None:
                progress(k / max(nt - 1, 1))
        self._end_series(pr, pay, sup)
        t = np.arange(n_rec) * every * self.dt_s
        return CoupledRun(t, self.crane_names, self.lift.linear.free_names, rec["hook"],
                          rec["hoist"], rec["dl"], rec["wire"], rec["pin"], rec["stuck"],
                          rec["x"], rec["contact"], rec["min"])

    def run_inputs(self, prescribed: np.ndarray, payout_m: np.ndarray,
                   support_N: np.ndarray) -> None:
        """Integrate over a series as :meth:`run` does, without recording: the end state's
        outputs are in :meth:`sample` (the live plant's tick, which needs no more).

        The arrays are the caller's own, finite and C-contiguous by construction (not
        checked): ``prescribed`` (nt, 9), ``payout_m`` (nt, n_cranes, n_winches),
        ``support_N`` (nt,), row 0 the current state's inputs, nt >= 2.
        """
        nt = prescribed.shape[0]
        if self._no_record is None:
            n_c, n_s, n_f = self.n_cranes, self.n_sensors, self.lift.linear.n_free
            self._no_record = (np.zeros((1, n_c)), np.zeros((1, n_c, 2)),
                               np.zeros((1, n_c, 2)), np.zeros((1, n_c, n_s)),
                               np.zeros((1, n_c, n_s)), np.zeros((1, n_c), np.int64),
                               np.zeros((1, n_f)), np.zeros(1), np.zeros((1, n_c)))
        self._start_series(prescribed, payout_m)
        rv0, rv1 = self._kernels()
        # record_every = nt: no step's end is recorded
        bad = _coupled_run(0, nt - 1, self.dt_s, prescribed, payout_m, support_N, nt,
                           self._mb, self._hk, self._sp, rv0, rv1, self.n_cranes,
                           self.spring_element, *self._no_record)
        if bad >= 0:
            self._fail(self._time + bad * self.dt_s)
        self._end_series(prescribed, payout_m, support_N)

    def _start_series(self, prescribed: np.ndarray, payout_m: np.ndarray) -> None:
        """The current inputs are a series' row 0 (:meth:`run`, :meth:`run_inputs`)."""
        self._integrator._presc[:] = prescribed[0]
        self._payout[:] = payout_m[0]

    def _end_series(self, prescribed: np.ndarray, payout_m: np.ndarray,
                    support_N: np.ndarray) -> None:
        """The time and the current inputs at a series' last row, once it is integrated."""
        self._time += (prescribed.shape[0] - 1) * self.dt_s
        self._payout[:] = payout_m[-1]
        self._support_N = float(support_N[-1])
        self._integrator._presc[:] = prescribed[-1]

    def advance(self, duration_s: float, prescribed_end: object,
                payout_end_m: object | None = None,
                support_end_N: float | None = None) -> CoupledSample:
        """Advance by ``duration_s`` [s] (a whole number of coupling steps), the inputs ramped
        linearly from their current values to the given end values (the live estimator's tick,
        e.g. 0.1 s per MRU sample). Allocation-free inside.

        Parameters
        ----------
        duration_s : float
            Interval [s]; rounded to the nearest multiple of ``dt_s`` (at least one step).
        prescribed_end : array_like, shape (9,)
            Vessel motion at the end of the interval.
        payout_end_m : array_like, shape (n_cranes, n_winches), optional
            Payouts at the end (default: held).
        support_end_N : float, optional
            Support force on the load at the end (default: held).
        """
        n = max(1, int(round(float(duration_s) / self.dt_s)))
        pb = np.ascontiguousarray(prescribed_end, dtype=float).reshape(-1)
        if pb.size != self._pbuf0.size or not np.all(np.isfinite(pb)):
            raise ValueError(f"prescribed_end must be finite with shape ({self._pbuf0.size},)")
        if payout_end_m is None:
            pay_b = self._payout.copy()
        else:
            pay_b = np.ascontiguousarray(payout_end_m, dtype=float).reshape(self._payout.shape)
            if not np.all(np.isfinite(pay_b)):
                raise ValueError("payout_end_m must be finite")
        s_b = self._support_N if support_end_N is None else float(support_end_N)
        rv0, rv1 = self._kernels()
        presc_a = self._integrator._presc.copy()
        bad = _coupled_interp(n, self.dt_s, presc_a, pb, self._payout, pay_b, self._support_N,
                              s_b, self._pbuf0, self._pbuf1, self._paybuf, self._mb, self._hk,
                              self._sp, rv0, rv1, self.n_cranes, self.spring_element)
        if bad >= 0:
            self._fail(self._time + bad * self.dt_s)
        self._time += n * self.dt_s
        self._payout[:] = pay_b
        self._support_N = s_b
        self._integrator._presc[:] = pb
        return self.sample()

    def sample(self) -> CoupledSample:
        """The outputs of the current state (copies)."""
        n = self.n_cranes
        return CoupledSample(self._time, self._hook.copy(), self._tension.reshape(n, 2).copy(),
                             self._dl.reshape(n, 2).copy(), self._wire.copy(), self._pin.copy(),
                             self._nstuck.copy(), self._integrator.state[0].copy())

    def _fail(self, t: float) -> None:
        raise FloatingPointError(
            f"coupled lift: non-finite state by t = {t:.6g} s (hoist elongations "
            f"{self._dl.tolist()} m, payout {self._payout.tolist()} m)")

    # ----------------------------------------------------------------------- reference
    def run_reference(self, prescribed: object, payout_m: object | None = None,
                      support_N: object | None = None) -> CoupledRun:
        """The same coupled integration as :meth:`run` as a plain Python loop (slow reference).

        Multibody: :class:`~hoist_estimator.physics.lift.LiftSimulator`-like numpy Newmark
        steps (``K_eff`` solved each step), correction ``T - T0 - k_t dL - b_t dL'`` extrapolated;
        reevings: :meth:`ReevingModel.step_prescribed` per step (the sheave chain's own tested
        Python wrapper); outputs as numpy expressions. Records every step.
        """
        lin = self.lift.linear
        pr = np.asarray(prescribed, dtype=float)
        nt = pr.shape[0]
        pay = self._payout_series(payout_m, nt)
        sup = np.zeros(nt) if support_N is None else np.asarray(support_N, float).reshape(-1)
        m, b, kmat = lin.matrices_ff()
        mfp, bfp, kfp = lin.matrices_fp()
        dt = self.dt_s
        beta, gam = 0.25, 0.5
        k_eff = kmat + gam / (beta * dt) * b + m / (beta * dt * dt)
        npr = lin.n_prescribed
        x = self._integrator.state[0].copy()
        v = self._integrator.state[1].copy()
        a = self._integrator.state[2].copy()
        rows = self.lift.hoist_rows.reshape(self.lift.n_hoist, -1)
        rp, rf = rows[:, lin.prescribed], rows[:, lin.free]
        g_mat = self._g
        n_c, n_s = self.n_cranes, self.n_sensors
        self._integrator._presc[:] = pr[0]
        self._payout[:] = pay[0]
        self._init_outputs()
        tension = self._tension.copy()
        c_prev = None
        out = dict(hook=[], hoist=[], dl=[], wire=[], pin=[], stuck=[], x=[], contact=[],
                   min=[])
        ct = self._contact.copy()

        def contact_force(xf, vf, p):
            if ct[0] <= 0.0:
                return 0.0
            u = self._ct_rf @ xf + self._ct_rp @ p[:npr]
            ud = self._ct_rf @ vf + self._ct_rp @ p[npr:2 * npr]
            return max(0.0, ct[3] - ct[1] * (u - ct[4]) - ct[2] * ud)

        def elong(xf, vf, p):
            return rp @ p[:npr] + rf @ xf, rp @ p[npr:2 * npr] + rf @ vf

        def record(xf, vf, p, ten, wire, pin, stuck, f_contact):
            dl, _ = elong(xf, vf, p)
            out["contact"].append(f_contact)
            hook = self._h0 + self._hr_p @ p[:npr] + self._hr_f @ xf \
                + self._hd_p @ p[npr:2 * npr] + self._hd_f @ vf
            out["hook"].append(hook)
            out["hoist"].append(ten.reshape(n_c, 2).copy())
            out["dl"].append(dl.reshape(n_c, 2))
            out["wire"].append(np.array(wire, float).reshape(n_c, n_s))
            out["pin"].append(np.array(pin, float).reshape(n_c, n_s))
            out["stuck"].append(np.array(stuck, np.int64))
            out["x"].append(xf.copy())
            if self.spring_element:
                out["min"].append((ten.reshape(n_c, 2) * self._inv_falls[:n_c]).min(axis=1))
            else:
                out["min"].append([r.fall_tensions_N().min() for r in self.reevings])

        wire0 = self._wire.copy()
        pin0 = self._pin.copy()
        record(x, v, pr[0], tension, wire0, pin0, self._nstuck.copy(),
               self._contact[5] if ct[0] > 0.0 else 0.0)
        for k in range(nt - 1):
            p0, p1 = pr[k], pr[k + 1]
            f_c = contact_force(x, v, p0)
            dl, dld = elong(x, v, p0)
            c = tension - self._t0 - self._km * dl - self._cm * dld
            c_e = c if (c_prev is None or not self.extrapolate) else 2.0 * c - c_prev
            c_prev = c
            f1 = (sup[k + 1] + f_c) * self._e_sup + g_mat @ c_e \
                - (mfp @ p1[2 * npr:] + bfp @ p1[npr:2 * npr] + kfp @ p1[:npr])
            # Newmark average acceleration, displacement form
            rhs = f1 + m @ (x / (beta * dt * dt) + v / (beta * dt) + (0.5 / beta - 1.0) * a) \
                + b @ (gam / (beta * dt) * x + (gam / beta - 1.0) * v
                       + dt * (gam / (2 * beta) - 1.0) * a)
            x1 = np.linalg.solve(k_eff, rhs)
            a1 = (x1 - x) / (beta * dt * dt) - v / (beta * dt) - (0.5 / beta - 1.0) * a
            v1 = v + dt * ((1.0 - gam) * a + gam * a1)
            x, v, a = x1, v1, a1
            dl1, dld1 = elong(x, v, p1)
            wires, pins, stucks = [], [], []
            tension = np.zeros_like(tension)
            for ci, r in enumerate(self.reevings):
                if self.spring_element:
                    p = pay[k + 1, ci]
                    delta = np.array([sum(p[q] for q in self._circ_w[ci, g] if q >= 0)
                                      * self._inv_falls[ci, g] for g in range(2)])
                    ten = self._t0[2 * ci:2 * ci + 2] + self._kg[2 * ci:2 * ci + 2] \
                        * (dl1[2 * ci:2 * ci + 2] - delta) + self._cg[2 * ci:2 * ci + 2] \
                        * dld1[2 * ci:2 * ci + 2]
                    tension[2 * ci:2 * ci + 2] = ten
                    w = [ten[self._sens_circ[ci, s]] * self._inv_falls[ci, self._sens_circ[ci, s]]
                         for s in range(n_s)]
                    wires.append(w)
                    pins.append([2.0 * wi * self._cos_beta[ci] for wi in w])
                    stucks.append(0)
                else:
                    res = r.step_prescribed(dt, pay[k + 1, ci, :r.topology.n_winches],
                                            self._z_ref[ci] - dl1[2 * ci:2 * ci + 2],
                                            -dld1[2 * ci:2 * ci + 2])
                    tension[2 * ci:2 * ci + 2] = self._t0[2 * ci:2 * ci + 2] \
                        + res.fall_force_N - self._f_ref[ci]
                    wires.append(res.measuring_wire_force_N)
                    pins.append(res.pin_force_N)
                    stucks.append(res.n_stuck)
            record(x, v, p1, tension, wires, pins, stucks, f_c)
        t = np.arange(nt) * dt
        st = {k: np.array(v_) for k, v_ in out.items()}
        return CoupledRun(t, self.crane_names, lin.free_names, st["hook"], st["hoist"],
                          st["dl"], st["wire"], st["pin"], st["stuck"], st["x"], st["contact"],
                          st["min"])
