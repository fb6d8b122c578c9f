"""Single and dual lift (thesis 5.2-5.4): statics, response peaks vs eigh, effects, coupling.

Issue #4 acceptance for the imposed-motion model: the hoist-force response peaks (force at the
load, imposed heave, roll, pitch) lie at the natural periods of eigh(K, M) within 2 %; statics
follow the weights and the lever rule within 0.1 %; block rotation gives anti-phase groups in
the sway (roll-sway) mode; the hoist-wire elongation rows have the structure of eq. 5.13-5.15.
"""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from hoist_estimator.physics.lift import (
    build_lift,
    dual_lift_geometry,
    equivalent_hoist_stiffness,
    single_lift_geometry,
    vessel_motion_series,
)
from hoist_estimator.physics.multibody import frequency_response

G = 9.81
EFFECTS = list(itertools.product([False, True], repeat=2))  # (block_rotation, boom_flexibility)


# --- statics ---------------------------------------------------------------------------------


@pytest.mark.parametrize("block_rotation,boom_flexibility", EFFECTS)
def test_single_lift_hoist_force_is_suspended_weight(block_rotation, boom_flexibility):
    geom = single_lift_geometry(block_rotation=block_rotation, boom_flexibility=boom_flexibility)
    model = build_lift(geom)
    weight = (geom.load_mass_kg + geom.rigging_mass_kg + geom.cranes[0].block_mass_kg) * G
    assert model.static_hoist_tension_N()[0] == pytest.approx(weight, rel=1e-3)
    # the slings carry the load and rigging, equally by symmetry
    lin = model.linear
    slings = [i for i, c in enumerate(lin.connectors) if c.kind == "sling"]
    vertical = sum(lin.static_tension_N[i] * -lin.connectors[i].direction[2] for i in slings)
    assert vertical == pytest.approx((geom.load_mass_kg + geom.rigging_mass_kg) * G, rel=1e-3)


@pytest.mark.parametrize("block_rotation,boom_flexibility", EFFECTS)
def test_dual_lift_split_follows_lever_rule(block_rotation, boom_flexibility):
    offset = 4.0  # CoG 4 m towards PS along the hook line
    geom = dual_lift_geometry(load_cog_offset_m=offset, block_rotation=block_rotation,
                              boom_flexibility=boom_flexibility)
    model = build_lift(geom)
    t_ps, t_sb = model.static_hoist_tension_N()
    ps, sb = geom.cranes
    hook_ps, hook_sb = ps.tip_m[:2], sb.tip_m[:2]
    span = np.linalg.norm(hook_ps - hook_sb)
    w_load = (geom.load_mass_kg + geom.rigging_mass_kg) * G
    # lever rule: the load's weight splits by the CoG's distances to the two hooks
    share_ps = (0.5 * span + offset) / span
    assert t_ps == pytest.approx(share_ps * w_load + ps.block_mass_kg * G, rel=1e-3)
    assert t_sb == pytest.approx((1 - share_ps) * w_load + sb.block_mass_kg * G, rel=1e-3)


def test_equivalent_hoist_stiffness_default():
    # 80 falls, EA 2e8 N, 80 x 60 m + 500 m serial -> 2.4e8 N/m (brief / thesis 4.5)
    assert equivalent_hoist_stiffness(80, 2.0e8, 60.0, 500.0) == pytest.approx(2.415e8, rel=1e-3)


# --- hoist-wire elongation rows (eq. 5.13-5.15) ----------------------------------------------


def test_hoist_elongation_rows_structure():
    geom = single_lift_geometry(boom_flexibility=True, block_rotation=True)
    model = build_lift(geom)
    lin = model.linear
    crane = geom.cranes[0]
    tip = crane.tip_m
    rows_p, rows_f = model.hoist_elongation_rows()
    # vessel part: tip heave = z + y_tip roll - x_tip pitch (T_motion, eq. 5.7), both groups
    # (the groups hang at +- lever arm along the hinge axis, here y)
    lever = crane.block_lever_arm_m * crane.hinge_axis
    for g, sign in ((0, 1.0), (1, -1.0)):
        np.testing.assert_allclose(rows_p[g], [1.0, tip[1] + sign * lever[1],
                                               -(tip[0] + sign * lever[0])], atol=1e-9)
    names = lin.free_names
    f = {n: rows_f[:, names.index(n)] for n in names}
    # boom rotation: the tip rises by R_boom alpha (eq. 5.13 "-k R_boom" column)
    np.testing.assert_allclose(f["boom_ps.alpha"], crane.boom_radius_m, rtol=1e-9)
    np.testing.assert_allclose(f["block_ps.z"], -1.0, atol=1e-12)
    # block tilt: +- lever arm (common +- lever_arm * tilt)
    np.testing.assert_allclose(f["block_ps.tilt"], [crane.block_lever_arm_m,
                                                   -crane.block_lever_arm_m], rtol=1e-9)
    for n in ("load.x", "load.z", "block_ps.x", "block_ps.y"):
        np.testing.assert_allclose(f[n], 0.0, atol=1e-12)
    # the force pair's generalized force is minus the transposed rows (virtual work)
    np.testing.assert_allclose(model.hoist_force_matrix(), -rows_f.T)


# --- response peaks vs eigh (thesis 5.3) -------------------------------------------------------


def _hoist_force_rows(model, crane=0):
    rows = model.hoist_rows[crane]
    kr = model.hoist_group_stiffness_N_per_m[crane] @ rows
    cr = model.hoist_group_damping_Ns_per_m[crane] @ rows
    return kr, cr


def _excitations(model):
    lin = model.linear
    unit = 1.0e6  # 100 mT ~ 1 MN, thesis 5.3
    out = {}
    for label, wrench in (("force_z", [0, 0, 1, 0, 0, 0]), ("force_y", [0, 1, 0, 0, 0, 0]),
                          ("force_x", [1, 0, 0, 0, 0, 0])):
        out[label] = (model.load_force_vector(unit * np.asarray(wrench, float)), None)
    for label, j in (("heave", 0), ("roll", 1), ("pitch", 2)):
        amp = np.zeros(lin.n_prescribed)
        amp[j] = 0.1 if j == 0 else 0.1 * math.pi / 180  # 0.1 m, 0.1 deg (thesis 5.3)
        out[label] = (None, amp)
    return out


def _peaks(w, h):
    """Local maxima of |h| refined by a parabola in log(omega): (omega, |h|)."""
    a = np.abs(h)
    idx = np.where((a[1:-1] > a[:-2]) & (a[1:-1] >= a[2:]))[0] + 1
    out = []
    lw = np.log(w)
    for i in idx:
        c = np.polyfit(lw[i - 1 : i + 2] - lw[i], a[i - 1 : i + 2], 2)
        out.append((math.exp(lw[i] - c[1] / (2 * c[0])), a[i]))
    return out


def _modal_peak_estimates(model, force, presc, kr, cr):
    """Expected resonant amplitude of each mode in the hoist force, |r_j p_j| / (2 zeta w^2)."""
    lin = model.linear
    _, omega, phi = lin.modes()
    zeta = lin.modal_damping_ratios()
    mfp, bfp, kfp = lin.matrices_fp()
    est = np.zeros(omega.size)
    for j, wj in enumerate(omega):
        if wj == 0:
            continue
        if force is not None:
            p = phi[:, j] @ force
        else:
            p = -phi[:, j] @ ((kfp + 1j * wj * bfp - wj**2 * mfp) @ presc)
        r = (kr + 1j * wj * cr)[lin.free] @ phi[:, j]
        est[j] = abs(r * p) / (2 * zeta[j] * wj**2)
    return omega, est


@pytest.mark.parametrize("effects", [(False, False), (True, True)],
                         ids=["plain", "block_rotation+boom_flexibility"])
def test_frequency_response_peaks_at_natural_periods(effects):
    model = build_lift(dual_lift_geometry(block_rotation=effects[0], boom_flexibility=effects[1]))
    kr, cr = _hoist_force_rows(model)
    w = np.exp(np.arange(math.log(2 * math.pi / 40), math.log(2 * math.pi / 0.08), 1e-3))
    checked = 0
    worst: list[float] = []
    for label, (force, presc) in _excitations(model).items():
        h = frequency_response(model.linear, w, force_free=force, prescribed_amplitude=presc,
                               output_rows=kr[None], output_rate_rows=cr[None])[:, 0]
        hmax = np.abs(h).max()
        if hmax < 1e-6 * 1.0e6:
            # no first-order response (e.g. surge force in the symmetric dual lift: the load
            # pitches about the hook line and neither hoist wire stretches)
            continue
        peaks = [(wp, a) for wp, a in _peaks(w, h) if a > 0.1 * hmax]
        omega, est = _modal_peak_estimates(model, force, presc, kr, cr)
        # every prominent peak lies at a natural frequency ...
        for wp, _ in peaks:
            nearest = np.min(np.abs(omega / wp - 1.0))
            worst.append(nearest)
            assert nearest < 0.02, (label, 2 * math.pi / wp)
        # ... and every mode that should stand out shows a peak there
        for wj, e in zip(omega, est):
            if e > 0.25 * hmax:
                assert any(abs(wp / wj - 1.0) < 0.02 for wp, _ in peaks), (label, 2 * math.pi / wj)
                checked += 1
    assert checked >= 6
    print(f"{checked} modes checked; worst peak offset {max(worst):.4f}")


def _sine_amplitude(t, y, w):
    a = np.column_stack([np.sin(w * t), np.cos(w * t), np.ones_like(t)])
    c = np.linalg.lstsq(a, y, rcond=None)[0]
    return math.hypot(c[0], c[1])


def test_time_domain_peaks_at_natural_periods():
    """Newmark runs to steady state at 5 frequencies around a mode; parabola fit of the peak."""
    model = build_lift(dual_lift_geometry())
    lin = model.linear
    kr, cr = _hoist_force_rows(model)
    kg = model.hoist_group_stiffness_N_per_m[0]
    cg = model.hoist_group_damping_Ns_per_m[0]
    w_grid = np.exp(np.arange(math.log(2 * math.pi / 40), math.log(2 * math.pi / 0.08), 2e-3))
    zeta = lin.modal_damping_ratios()
    _, omega, _ = lin.modes()
    checked = []
    for label, (force, presc) in _excitations(model).items():
        h = frequency_response(lin, w_grid, force_free=force, prescribed_amplitude=presc,
                               output_rows=kr[None], output_rate_rows=cr[None])[:, 0]
        if np.abs(h).max() < 1e-6 * 1.0e6:
            continue  # no first-order hoist-force response to this excitation
        # the strongest peak of this excitation and its mode
        wp, _ = max(_peaks(w_grid, h), key=lambda p: p[1])
        j = int(np.argmin(np.abs(omega - wp)))
        wj = omega[j]
        dt = min(0.01, 2 * math.pi / wj / 50)
        sim = model.simulator(dt)
        settle = 6.0 / (zeta[j] * wj)
        ws = wj * (1.0 + np.array([-0.03, -0.015, 0.0, 0.015, 0.03]))
        amps = []
        for wk in ws:
            t = np.arange(0.0, settle + 8 * 2 * math.pi / wk, dt)
            pr = np.zeros((t.size, 9))
            fs = None
            if force is not None:
                fs = np.outer(np.sin(wk * t), force)
            else:
                k = int(np.flatnonzero(presc)[0])
                a = presc[k]
                pr[:, k] = a * np.sin(wk * t)
                pr[:, 3 + k] = a * wk * np.cos(wk * t)
                pr[:, 6 + k] = -a * wk**2 * np.sin(wk * t)
            sim.reset_quasi_static(pr[0])
            y, yd, _ = sim.run(pr, fs)
            force_ps = y[:, 0] @ kg + yd[:, 0] @ cg
            tail = t > settle
            amps.append(_sine_amplitude(t[tail], force_ps[tail], wk))
        c = np.polyfit(ws / wj - 1.0, amps, 2)
        w_peak = wj * (1.0 - c[1] / (2 * c[0]))
        assert abs(w_peak / wj - 1.0) < 0.02, (label, 2 * math.pi / wj, 2 * math.pi / w_peak)
        # the time integrator's amplitude at resonance agrees with the frequency-domain solve
        h0 = abs(frequency_response(lin, [wj], force_free=force, prescribed_amplitude=presc,
                                    output_rows=kr[None], output_rate_rows=cr[None])[0, 0])
        assert amps[2] == pytest.approx(h0, rel=0.03), label
        checked.append((label, round(2 * math.pi / wj, 3), round(w_peak / wj - 1.0, 5)))
    print(checked)
    assert len(checked) == 5


# --- block rotation ----------------------------------------------------------------------------


def _free_response_groups(model, mode_dof):
    lin = model.linear
    periods, omega, phi = lin.modes()
    names = lin.free_names
    m, _, _ = lin.matrices_ff()
    ke = phi * (m @ phi)
    j = int(np.argmax(ke[names.index(mode_dof)]))
    x0 = phi[:, j] * (0.5 / max(abs(phi[names.index(mode_dof), j]), 1e-12))
    dt = 0.01
    nt = int(5 * periods[j] / dt)
    sim = model.simulator(dt)
    sim.integrator.reset(x0)
    y, _, _ = sim.run(np.zeros((nt, 9)))
    return y, periods[j]


def test_block_rotation_groups_antiphase_in_sway_in_phase_in_heave():
    on = build_lift(dual_lift_geometry(block_rotation=True))
    y, period = _free_response_groups(on, "load.y")
    assert period > 10.0  # the sway (roll-sway) pendulum mode
    for crane in range(2):
        g1, g2 = y[:, crane, 0], y[:, crane, 1]
        assert np.corrcoef(g1, g2)[0, 1] < -0.9
        assert np.abs(g1 - g2).max() > 1e-3  # mm-level differential stretch
    y, _ = _free_response_groups(on, "load.z")
    for crane in range(2):
        assert np.corrcoef(y[:, crane, 0], y[:, crane, 1])[0, 1] > 0.9
    off = build_lift(dual_lift_geometry(block_rotation=False))
    y, _ = _free_response_groups(off, "load.y")
    np.testing.assert_array_equal(y[:, :, 0], y[:, :, 1])


# --- coupling interface (thesis 5.4) -----------------------------------------------------------


def _vessel_series(dt, nt):
    t = np.arange(nt) * dt
    return vessel_motion_series(dt, 0.3 * np.sin(2 * math.pi / 9 * t),
                                0.003 * np.sin(2 * math.pi / 12 * t),
                                0.002 * np.sin(2 * math.pi / 8 * t))


def _coupled_run(geom, k_t, pr, dt, truth, extrapolate=True):
    k = geom.cranes[0].hoist_stiffness_N_per_m
    model = build_lift(geom, hoist_matrix_stiffness_N_per_m=k_t * k)
    sim = model.simulator(dt, extrapolate=extrapolate)
    sim.reset_quasi_static(pr[0])
    out = np.zeros((pr.shape[0],) + model.hoist_rows.shape[:2])
    out[0] = sim.hoist_elongations()[0]
    for i in range(1, pr.shape[0]):
        dl, dld = sim.hoist_elongations()
        # the "reeving": a linear wire of the true stiffness (truth.hoist_group_tensions)
        sim.step(pr[i], hoist_tension_N=truth.hoist_group_tensions(dl, dld))
        out[i] = sim.hoist_elongations()[0]
        if not np.isfinite(out[i]).all() or np.abs(out[i]).max() > 1e3:
            out[i:] = np.inf
            break
    return out


def test_coupled_force_pair_reproduces_spring_element():
    geom = dual_lift_geometry()
    truth = build_lift(geom)
    dt, nt = 0.01, 4000
    pr = _vessel_series(dt, nt)
    sim = truth.simulator(dt)
    sim.reset_quasi_static(pr[0])
    ref, _, _ = sim.run(pr)
    scale = np.abs(ref).max()
    # tangent = true stiffness: the correction is zero, identical to the spring element
    same = _coupled_run(geom, 1.0, pr, dt, truth)
    np.testing.assert_allclose(same, ref, atol=1e-9 * scale)
    # tangent 30 % off: the extrapolated explicit correction keeps it close and stable
    near = _coupled_run(geom, 0.7, pr, dt, truth)
    err_extrap = np.abs(near - ref).max() / scale
    assert err_extrap < 0.03
    lagged = _coupled_run(geom, 0.7, pr, dt, truth, extrapolate=False)
    assert np.abs(lagged - ref).max() / scale > 3 * err_extrap
    # the whole force explicit (k_t = 0, thesis 5.4 literally) is unstable at dt = 10 ms
    explicit = _coupled_run(geom, 0.0, pr, dt, truth, extrapolate=False)
    assert not np.isfinite(explicit).all() or np.abs(explicit).max() > 100 * scale


# --- nonlinear check (eq. 5.9-5.12) ----------------------------------------------------------


def test_linear_and_geometric_connector_tensions_agree_for_small_motion():
    """Eq. 5.9-5.12 on the linear motions vs the linear tensions: equal to first order.

    The difference is second order in the motion (mostly the chord growth delta^2 / (2 L) of a
    wire whose ends move sideways, times a stiffness of ~1e8 N/m: the linear motions do not
    lift a swinging block), so it is small only for small motions and halves with the
    amplitude. With the thesis-size 0.3 m heave / 0.17 deg roll it is ~30 % of the dynamic
    tension: use the linear tensions, and eq. 5.9-5.12 only as a check.
    """
    model = build_lift(dual_lift_geometry(block_rotation=True, boom_flexibility=True))
    lin = model.linear
    dt, nt = 0.01, 3000
    base = _vessel_series(dt, nt)
    sim = model.simulator(dt)
    rel = []
    for scale in (0.04, 0.02):
        pr = scale * base
        sim.reset_quasi_static(pr[0])
        _, _, xh = sim.run(pr, record_state=True)
        q = lin.assemble_q(pr[:, :3], xh)
        t_lin = lin.connector_tensions(q)
        t_nl = lin.connector_tensions_nonlinear(q)
        t_th = lin.connector_tensions_nonlinear(q, exact_rotation=False)
        dyn = np.abs(t_lin - lin.static_tension_N).max(axis=0)
        rel.append(np.abs(t_nl - t_lin).max(axis=0) / dyn)
        # the thesis's variant (points moved with T_motion) agrees to the same order
        assert (np.abs(t_th - t_lin).max(axis=0) / dyn < 2 * rel[-1] + 1e-3).all()
        assert (t_nl > 0).all()  # no connector goes slack
    assert rel[0].max() < 0.03, rel[0]
    np.testing.assert_allclose(rel[0] / rel[1], 2.0, rtol=0.1)


def test_vessel_motion_series_derivatives():
    dt = 0.01
    t = np.arange(2000) * dt
    w = 0.7
    pr = vessel_motion_series(dt, np.sin(w * t), 0.01 * np.cos(w * t), 0.0 * t)
    inner = slice(2, -2)
    np.testing.assert_allclose(pr[inner, 3], w * np.cos(w * t[inner]), atol=1e-4)
    np.testing.assert_allclose(pr[inner, 6], -w**2 * np.sin(w * t[inner]), atol=1e-4)
    # NaN rates (MRU without rates) are filled from the displacements
    rates = np.full((t.size, 3), np.nan)
    pr2 = vessel_motion_series(dt, np.sin(w * t), 0.01 * np.cos(w * t), 0.0 * t, rates=rates)
    np.testing.assert_allclose(pr2, pr)
