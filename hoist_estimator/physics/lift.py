"""Single- and dual-crane lift of a Thialf-like SSCV as a linear multibody model (thesis 5.2-5.4).

Bodies (thesis 5.2.2, Figure 5.3): the vessel (heave, roll, pitch prescribed from the MRU;
surge, sway, yaw fixed), per crane a boom hinged on the vessel, a main block, and the load
(6 DOF). Connectors: per crane the hoist wire, a vertical spring-dashpot from the boom tip
(main fall axle) to the block with the reeving's equivalent stiffness ``k_hoist``; four slings
or grommets per block from the hook to the load's lift points (thesis App. A: each sling an
in-line spring EA/L; the 6-DOF sling matrices A.10-A.11 are what the connector linearisation
gives for a sling, with the geometric and moment-arm terms added).

Switchable effects (names as in DESIGN.md):

``boom_flexibility``
    The boom keeps one coordinate, its rotation alpha about the hinge axis (the hinge moving
    with the vessel), held by the boom (luffing) wires as a rotational spring
    ``k_rot = parts EA / L_part * r_arm^2`` [N m/rad] (``parts`` parallel parts of free length
    ``L_part``, lever arm ``r_arm`` of the boom-wire line about the hinge). The boom rotation
    then enters the hoist-wire elongation (thesis eq. 5.13-5.15). Off: the boom is rigid and
    moves with the vessel (alpha not a coordinate).
``block_rotation``
    The block gets a tilt coordinate about the horizontal axis in the boom plane (normal to the
    plane of the two equalizers); the falls of the two measuring-sheave groups hang at
    ``+- lever_arm`` from the block centre along the main-fall axle (the hinge-axis direction),
    each group with half the hoist stiffness, and the slings act at the hook ``hook_offset``
    below the centre. The two group elongations are ``common +- lever_arm * tilt``: in a sway
    (roll-sway) mode the slings' side pull tilts the block and the two pins see anti-phase
    loads (thesis 3.3.2, App. E). Off: one connector; both group elongations are the common one.

Coupling interface (thesis 5.4, for ``coupled.py``). Per crane and group g (two per crane):

1. ``dL_g = rows_p[g] @ x_p + rows_f[g] @ x_f`` and ``dL_g' = rows_p[g] @ v_p + rows_f[g] @ v_f``
   (:meth:`LiftModel.hoist_elongation_rows`): the linearised eq. 5.13-5.15, generalised to any
   geometry (vessel heave/roll/pitch, boom rotation, block motion and tilt).
2. An external force pair along the hoist wire (equal and opposite on the boom tip and the
   block) of group tension increment ``dF_g`` is the generalized force
   ``f_f = -sum_g rows_f[g]' dF_g`` (virtual work; :meth:`LiftModel.hoist_force_matrix`).
3. Which axial hoist stiffness/damping stay in K, B is chosen at build time
   (``hoist_matrix_stiffness_N_per_m``): the full ``k_hoist`` (the linear "spring element"
   model, thesis 6.4, no external force needed), ``0`` (thesis 5.4 literally: spring removed,
   the whole force external), or a tangent ``k_t`` (recommended).

Why a tangent stiffness (recommended, agreed): the reeving force is only known at the start of
a step, so in a partitioned scheme it is applied one step late. With the whole hoist force
explicit (k_t = 0) the load-on-hoist-wire mode (period ~0.9 s, 1.2 % damped) sees a lagged
stiffness force, which acts as negative damping of order ``(k/k_total) omega dt / 2`` and the
scheme is unstable at dt = 10 ms (measured: blows up). Keeping ``k_t dL + b_t dL'`` implicit in
the Newmark matrices and applying only the correction ``F_reeving - T0 - k_t dL - b_t dL'``
explicitly (:meth:`LiftModel.hoist_correction`) leaves only the nonlinear/friction residual
explicit; extrapolating that correction linearly to t + dt (``2 c_n - c_(n-1)``,
:class:`LiftSimulator`, default) removes the one-step lag to first order. Measured on the
default dual lift, dt = 10 ms, "reeving" = the linear spring of the true k_hoist: peak error
against the spring-element model 1.7 % (k_t = 0.7 k) and 4 % (k_t = 0.3 k) with
extrapolation, 36 % and unstable without (tested). So: pass the reeving's current tangent
stiffness as k_t (within ~30 %), and extrapolate.

Frame: origin at the vessel CoG, x forward, y to port, z up (REP-103). Every default below is
"chosen" (the thesis's tables K, 5.1-5.3 were images and are missing) unless marked "thesis".
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np

from hoist_estimator.physics.connectors import Connector
from numba import njit

from hoist_estimator.physics.multibody import (
    Hinge,
    LinearModel,
    MultibodyModel,
    NewmarkIntegrator,
    _newmark_step,
    _outputs,
    modes_report,
)
from hoist_estimator.physics.rigid_body import RigidBody

__all__ = [
    "equivalent_hoist_stiffness",
    "boom_rotation_stiffness",
    "CraneGeometry",
    "LiftGeometry",
    "single_lift_geometry",
    "dual_lift_geometry",
    "LiftModel",
    "LiftSimulator",
    "build_lift",
    "vessel_motion_series",
    "modes_report",
]


def equivalent_hoist_stiffness(
    falls: int, ea_N: float, hoist_length_m: float, serial_length_m: float
) -> float:
    """Equivalent vertical stiffness of a reeving with equal fall tensions [N/m].

    One rope runs through ``falls`` parallel falls of length ``hoist_length_m`` and the serial
    wire ``serial_length_m`` to the drums; with equal tension F in every part the hook load is
    ``n F`` and a hook displacement u stretches the rope by ``n u``, so
    ``k = n^2 EA / sum(L_j)`` over ALL segments (energy: ``1/2 k u^2 = 1/2 (n u)^2 EA / L_tot``).
    Default Thialf-like: 80 falls, EA 2.0e8 N, 80 x 60 m + 500 m -> 2.415e8 N/m per crane.
    """
    total = falls * hoist_length_m + serial_length_m
    return falls**2 * ea_N / total


def boom_rotation_stiffness(ea_N: float, parts: int, part_length_m: float, arm_m: float) -> float:
    """Rotational stiffness of the boom on its boom (luffing) wires [N m/rad].

    ``k_rot = parts EA / L_part * r_arm^2``: ``parts`` parallel parts of free length
    ``L_part`` [m] acting at lever arm ``r_arm`` [m] about the boom hinge. (With the installed
    wire length L_inst of the whole luffing reeving, ``L_part = L_inst / parts``, i.e.
    ``k_line = parts^2 EA / L_inst``.)
    """
    return parts * ea_N / part_length_m * arm_m**2


_DEG = math.pi / 180.0


@dataclass(frozen=True)
class CraneGeometry:
    """One crane of the lift: boom, hoist wire, main block (all defaults "chosen").

    Parameters
    ----------
    name : str
        Crane label (``ps``, ``sb``), as in the config and topics.
    hinge_m : tuple of 3 float
        Boom hinge position, vessel-CoG frame [m]. Default (-80, +30, 30): Thialf's cranes
        stand at the stern corners (LOA 201.6 m, beam 88.4 m), hinge ~10 m above the deck.
    slew_rad : float
        Horizontal direction of the boom, from +x about +z [rad]. Default 193.3 deg: aft and
        13.3 deg inward, so the PS tip is at y = +15 m (tips 30 m apart for the dual lift).
    boom_length_m, boom_angle_rad : float
        Hinge to tip 130 m; 60 deg above the horizontal (config ``boom_angle_rad``).
    boom_mass_kg : float
        1.5e6 kg (a 130 m lattice boom of a 7100 t crane; order of magnitude).
    boom_cog_fraction : float
        CoG at 0.45 of the length from the hinge (heavier foot).
    boom_width_m : float
        12 m: width/depth of the boom for its inertia (slender box).
    hoist_length_m : float
        Tip (main fall axle) to block centre, 60 m (config ``reeving.hoist_length_m``).
    hoist_stiffness_N_per_m : float
        Equivalent hoist stiffness k_hoist, default :func:`equivalent_hoist_stiffness` (80 falls,
        EA 2e8 N, 80 x 60 m + 500 m serial) = 2.415e8 N/m; the lead passes the reeving's k_eq.
    hoist_damping_Ns_per_m : float or None
        Axial hoist damping; None: ``2 zeta sqrt(k T0/g)`` with ``LiftGeometry.
        hoist_damping_ratio`` (zeta = 1.6 % from delta = 0.1, thesis 4.4).
    block_mass_kg : float
        236 t (thesis 2.2).
    block_inertia_kg_m2 : float
        Tilt inertia of the block, 2.0e6 kg m^2 (config ``block_rotation``: r_g ~ 3 m).
    block_lever_arm_m : float
        Offset of each sheave group's falls from the block centre, 1.5 m (config).
    block_hook_offset_m : float
        Hook (sling attachment) below the block centre (sheave axle), 5 m.
    boom_wire_ea_N, boom_wire_parts, boom_wire_part_length_m, boom_wire_arm_m :
        Luffing wires: EA 2e8 N (same rope), 24 parts (config), part length 3650 m / 24 =
        152 m (config's installed length over the parts; includes lead lines: soft side),
        lever arm 55 m (A-frame top ~60 m above the hinge, boom at 60 deg).
    sling_half_spread_m : tuple of 2 float
        Lift points at (+-sx, +-sy) [m] in plan around the hook (global x, y).
    """

    name: str = "ps"
    hinge_m: tuple[float, float, float] = (-80.0, 30.0, 30.0)
    slew_rad: float = math.pi + math.asin(15.0 / 65.0)
    boom_length_m: float = 130.0
    boom_angle_rad: float = 60.0 * _DEG
    boom_mass_kg: float = 1.5e6
    boom_cog_fraction: float = 0.45
    boom_width_m: float = 12.0
    hoist_length_m: float = 60.0
    hoist_stiffness_N_per_m: float = equivalent_hoist_stiffness(80, 2.0e8, 60.0, 500.0)
    hoist_damping_Ns_per_m: float | None = None
    block_mass_kg: float = 236.0e3
    block_inertia_kg_m2: float = 2.0e6
    block_lever_arm_m: float = 1.5
    block_hook_offset_m: float = 5.0
    boom_wire_ea_N: float = 2.0e8
    boom_wire_parts: int = 24
    boom_wire_part_length_m: float = 3650.0 / 24.0
    boom_wire_arm_m: float = 55.0
    sling_half_spread_m: tuple[float, float] = (12.0, 5.0)

    @property
    def boom_direction(self) -> np.ndarray:
        """Unit vector hinge -> tip, shape (3,)."""
        h = self.horizontal_direction
        up = np.array([0.0, 0.0, math.sin(self.boom_angle_rad)])
        return math.cos(self.boom_angle_rad) * h + up

    @property
    def horizontal_direction(self) -> np.ndarray:
        """Unit horizontal boom direction h (slew), shape (3,)."""
        return np.array([math.cos(self.slew_rad), math.sin(self.slew_rad), 0.0])

    @property
    def hinge_axis(self) -> np.ndarray:
        """Hinge axis n = h x z: positive rotation luffs the boom up, shape (3,)."""
        return np.cross(self.horizontal_direction, [0.0, 0.0, 1.0])

    @property
    def tip_m(self) -> np.ndarray:
        """Boom tip (main fall axle) at the reference [m]."""
        return np.asarray(self.hinge_m, float) + self.boom_length_m * self.boom_direction

    @property
    def boom_radius_m(self) -> float:
        """Horizontal hinge-to-tip distance R_boom (thesis eq. 5.13) [m]."""
        return self.boom_length_m * math.cos(self.boom_angle_rad)

    @property
    def boom_rotation_stiffness_N_m_per_rad(self) -> float:
        """k_rot of the boom wires (:func:`boom_rotation_stiffness`) [N m/rad]."""
        return boom_rotation_stiffness(self.boom_wire_ea_N, self.boom_wire_parts,
                                       self.boom_wire_part_length_m, self.boom_wire_arm_m)


def _sb_crane() -> CraneGeometry:
    return CraneGeometry(name="sb", hinge_m=(-80.0, -30.0, 30.0),
                         slew_rad=math.pi - math.asin(15.0 / 65.0))


@dataclass(frozen=True)
class LiftGeometry:
    """A lift: the vessel, the cranes, the load and rigging, damping and effects switches.

    Defaults: the dual-crane lift of a 6000 t topside (:func:`dual_lift_geometry`);
    :func:`single_lift_geometry` gives the 3000 t single lift. All values "chosen" unless noted.

    Parameters
    ----------
    cranes : tuple of CraneGeometry
        One (single lift) or two (dual lift) cranes.
    vessel_mass_kg : float
        1.4e8 kg (Thialf at operating draft, ~137 000 t; only M_pp, never used for the free
        response since the vessel motion is prescribed).
    vessel_radii_of_gyration_m : tuple of 3 float
        (30, 60, 62) m about x, y, z (~0.34 B, 0.30 L, 0.31 L).
    load_mass_kg : float
        6000 t (config ``load.mass_t``; thesis projects 3476-10200 t).
    rigging_mass_kg : float
        150 t (config), lumped into the load body at its CoG.
    load_box_m : tuple of 3 float
        (30, 40, 20) m along x, y, z: the load's inertia is that of a uniform box of these sides.
    load_cog_offset_m : float
        Dual lift: CoG offset from the midpoint between the hooks along the hook line, towards
        the first crane [m] (0: equal split). Single lift: ignored (CoG under the hook).
    lift_point_height_m : float
        Lift points above the load CoG: 10 m (the top of the box).
    sling_height_m : float
        Hook above the lift points: 25 m (slings ~27 deg from vertical).
    sling_ea_N : float
        Axial stiffness of one sling/grommet: 5.0e9 N (cable-laid grommet, two legs of
        ~0.025 m^2 metallic area at ~100 GPa); k = EA/L per sling (thesis App. A).
    hoist_damping_ratio : float
        1.6 %: zeta = delta/(2 pi) with delta = 0.1 (thesis 4.4, config ``wire.log_decrement``).
    sling_damping_ratio, boom_damping_ratio : float
        1.5 % (LiftDyn default of thesis 5.3). Sling axial damping ``2 zeta sqrt(k m_block/4)``
        (the block bouncing on its four slings), boom ``2 zeta sqrt(k_rot I_hinge)`` with the
        boom's and the hoisted mass's inertia about the hinge.
    pendulum_damping_ratio : float
        1.5 %: lateral dashpots ``2 zeta T0/sqrt(g L)`` on every connector so that the pendulum
        modes (which the axial dashpots do not damp) get about this damping, as the thesis's
        uniform 1.5 % of critical (5.3). Set all ratios to 0 for an undamped model.
    block_rotation, boom_flexibility : bool
        The switchable effects (see the module docstring). Default off (config default).
    gravity_m_per_s2 : float
        9.81.
    """

    cranes: tuple[CraneGeometry, ...] = field(
        default_factory=lambda: (CraneGeometry(), _sb_crane()))
    vessel_mass_kg: float = 1.4e8
    vessel_radii_of_gyration_m: tuple[float, float, float] = (30.0, 60.0, 62.0)
    load_mass_kg: float = 6000.0e3
    rigging_mass_kg: float = 150.0e3
    load_box_m: tuple[float, float, float] = (30.0, 40.0, 20.0)
    load_cog_offset_m: float = 0.0
    lift_point_height_m: float = 10.0
    sling_height_m: float = 25.0
    sling_ea_N: float = 5.0e9
    hoist_damping_ratio: float = 0.016
    sling_damping_ratio: float = 0.015
    boom_damping_ratio: float = 0.015
    pendulum_damping_ratio: float = 0.015
    block_rotation: bool = False
    boom_flexibility: bool = False
    gravity_m_per_s2: float = 9.81

    def undamped(self) -> LiftGeometry:
        """The same lift with every damping ratio (and explicit hoist damping) set to zero."""
        cranes = tuple(replace(c, hoist_damping_Ns_per_m=0.0) for c in self.cranes)
        return replace(self, cranes=cranes, hoist_damping_ratio=0.0, sling_damping_ratio=0.0,
                       boom_damping_ratio=0.0, pendulum_damping_ratio=0.0)

    def with_effects(self, *, block_rotation: bool | None = None,
                     boom_flexibility: bool | None = None) -> LiftGeometry:
        """A copy with the named effects switched."""
        return replace(
            self,
            block_rotation=self.block_rotation if block_rotation is None else block_rotation,
            boom_flexibility=(self.boom_flexibility if boom_flexibility is None
                              else boom_flexibility),
        )


def dual_lift_geometry(**overrides: object) -> LiftGeometry:
    """Default Thialf-like dual-crane lift (6000 t + 150 t rigging, PS and SB cranes)."""
    return replace(LiftGeometry(), **overrides)  # type: ignore[arg-type]


def single_lift_geometry(**overrides: object) -> LiftGeometry:
    """Default single lift: 3000 t + 75 t rigging on the PS crane slewed straight aft.

    The same 30 x 40 x 20 m box (chosen), lift points at (+-12, +-15) m around the hook.
    """
    crane = CraneGeometry(slew_rad=math.pi, sling_half_spread_m=(12.0, 15.0))
    base = LiftGeometry(cranes=(crane,), load_mass_kg=3000.0e3, rigging_mass_kg=75.0e3)
    return replace(base, **overrides)  # type: ignore[arg-type]


def _box_inertia(mass: float, box: tuple[float, float, float]) -> np.ndarray:
    lx, ly, lz = box
    return mass / 12.0 * np.array([ly**2 + lz**2, lx**2 + lz**2, lx**2 + ly**2])


def _boom_inertia(c: CraneGeometry) -> np.ndarray:
    d = c.boom_direction
    n = c.hinge_axis
    w = np.cross(d, n)
    m, length, width = c.boom_mass_kg, c.boom_length_m, c.boom_width_m
    i_axial = m * width**2 / 6.0
    i_trans = m * (length**2 + width**2) / 12.0
    return i_axial * np.outer(d, d) + i_trans * (np.outer(n, n) + np.outer(w, w))


@dataclass(frozen=True)
class _Layout:
    """Reference positions derived from a LiftGeometry."""

    tips: list[np.ndarray]
    block_centres: list[np.ndarray]
    hooks: list[np.ndarray]
    lift_points: list[list[np.ndarray]]
    load_cog: np.ndarray
    boom_cogs: list[np.ndarray]


def _layout(g: LiftGeometry) -> _Layout:
    if len(g.cranes) not in (1, 2):
        raise ValueError(f"a lift has one or two cranes, got {len(g.cranes)}")
    tips, centres, hooks, lps, booms = [], [], [], [], []
    for c in g.cranes:
        tip = c.tip_m
        centre = tip - np.array([0.0, 0.0, c.hoist_length_m])
        hook = centre - np.array([0.0, 0.0, c.block_hook_offset_m])
        sx, sy = c.sling_half_spread_m
        z_lp = hook[2] - g.sling_height_m
        lps.append([np.array([hook[0] + a * sx, hook[1] + b * sy, z_lp])
                    for a, b in ((1, 1), (-1, 1), (-1, -1), (1, -1))])
        tips.append(tip)
        centres.append(centre)
        hooks.append(hook)
        booms.append(np.asarray(c.hinge_m, float) + c.boom_cog_fraction * c.boom_length_m
                     * c.boom_direction)
    if len(g.cranes) == 1:
        plan = hooks[0][:2]
    else:
        mid = 0.5 * (hooks[0][:2] + hooks[1][:2])
        u = hooks[0][:2] - hooks[1][:2]
        plan = mid + g.load_cog_offset_m * u / np.linalg.norm(u)
        if abs(hooks[0][2] - hooks[1][2]) > 1e-9:
            raise ValueError("dual lift: both hooks must be at the same height")
    z_cog = hooks[0][2] - g.sling_height_m - g.lift_point_height_m
    return _Layout(tips, centres, hooks, lps, np.array([plan[0], plan[1], z_cog]), booms)


def _hoist_group_names(crane: str, block_rotation: bool) -> tuple[str, str]:
    if block_rotation:
        return (f"hoist_{crane}_g1", f"hoist_{crane}_g2")
    return (f"hoist_{crane}", f"hoist_{crane}")


def _assemble(
    g: LiftGeometry,
    tensions: dict[str, float] | None,
    overrides: dict[str, tuple[float, float]] | None,
) -> LinearModel:
    lay = _layout(g)
    grav = g.gravity_m_per_s2
    mb = MultibodyModel(grav)
    rg = np.asarray(g.vessel_radii_of_gyration_m, float)
    mb.add_body(
        RigidBody("vessel", g.vessel_mass_kg, g.vessel_mass_kg * rg**2, np.zeros(3)),
        dofs=("z", "rx", "ry"),
        prescribed=("z", "rx", "ry"),
    )
    load_mass = g.load_mass_kg + g.rigging_mass_kg
    mb.add_body(
        RigidBody("load", load_mass, _box_inertia(load_mass, g.load_box_m), lay.load_cog),
        dofs=("x", "y", "z", "rx", "ry", "rz"),
    )

    def t0(name: str) -> float:
        return 0.0 if tensions is None else tensions[name]

    def lateral(name: str, length: float) -> float:
        return 2.0 * g.pendulum_damping_ratio * t0(name) / math.sqrt(grav * length)

    def axial(name: str, k: float, zeta: float) -> float:
        return 2.0 * zeta * math.sqrt(k * max(t0(name), 0.0) / grav) if grav > 0 else 0.0

    for ci, c in enumerate(g.cranes):
        boom = f"boom_{c.name}"
        block = f"block_{c.name}"
        boom_body = RigidBody(boom, c.boom_mass_kg, _boom_inertia(c), lay.boom_cogs[ci])
        if g.boom_flexibility:
            mb.add_body(boom_body, parent="vessel",
                        hinge=Hinge(np.asarray(c.hinge_m, float), c.hinge_axis, "alpha"))
        else:
            mb.add_body(boom_body, parent="vessel")
        h = c.horizontal_direction
        dofs: list[object] = ["x", "y", "z"]
        if g.block_rotation:
            dofs.append(("tilt", np.concatenate([np.zeros(3), h])))
        inertia = c.block_inertia_kg_m2 * np.ones(3)
        mb.add_body(RigidBody(block, c.block_mass_kg, inertia, lay.block_centres[ci]), dofs=dofs)
        # hoist wire(s): tip -> block centre (or +- lever arm along the main-fall axle)
        names = _hoist_group_names(c.name, g.block_rotation)
        offsets = [c.block_lever_arm_m * c.hinge_axis, -c.block_lever_arm_m * c.hinge_axis]
        k_hoist = c.hoist_stiffness_N_per_m
        k_groups = [0.5 * k_hoist] * 2 if g.block_rotation else [k_hoist]
        for gi, kg in enumerate(k_groups):
            name = names[gi]
            off = offsets[gi] if g.block_rotation else np.zeros(3)
            if c.hoist_damping_Ns_per_m is None:
                cax = axial(name, kg, g.hoist_damping_ratio)
            else:
                cax = c.hoist_damping_Ns_per_m * kg / c.hoist_stiffness_N_per_m
            mb.add_connector(Connector(
                name, boom, lay.tips[ci] + off, block, lay.block_centres[ci] + off, kg,
                damping_Ns_per_m=cax, lateral_damping_Ns_per_m=lateral(name, c.hoist_length_m),
                tension_only=True, kind="hoist"))
        for si, lp in enumerate(lay.lift_points[ci]):
            name = f"sling_{c.name}_{si + 1}"
            length = float(np.linalg.norm(lay.hooks[ci] - lp))
            ks = g.sling_ea_N / length
            # axial sling damping for the block bouncing on its slings (the mode the slings
            # govern): 2 zeta sqrt(k m) with m = block mass / 4 slings
            m_ref = c.block_mass_kg / len(lay.lift_points[ci])
            cs = 2.0 * g.sling_damping_ratio * math.sqrt(ks * m_ref)
            mb.add_connector(Connector(
                name, block, lay.hooks[ci], "load", lp, ks,
                damping_Ns_per_m=cs,
                lateral_damping_Ns_per_m=lateral(name, length), tension_only=True, kind="sling"))
        if g.boom_flexibility:
            k_rot = c.boom_rotation_stiffness_N_m_per_rad
            n = c.hinge_axis
            hinge = np.asarray(c.hinge_m, float)
            r_cog = lay.boom_cogs[ci] - hinge
            r_tip = lay.tips[ci] - hinge
            i_boom = (n @ _boom_inertia(c) @ n
                      + c.boom_mass_kg * np.linalg.norm(np.cross(n, r_cog)) ** 2)
            hoisted = sum(t0(nm) for nm in set(names)) / grav if grav > 0 else 0.0
            i_h = i_boom + hoisted * np.linalg.norm(np.cross(n, r_tip)) ** 2
            c_rot = 2.0 * g.boom_damping_ratio * math.sqrt(k_rot * i_h)
            mb.add_coordinate_spring(f"{boom}.alpha", k_rot, c_rot, kind="boom")
    return mb.linearise(overrides)


@dataclass(frozen=True)
class LiftModel:
    """A built lift: the :class:`LinearModel` plus the per-crane hoist-wire coupling interface.

    Attributes
    ----------
    geometry : LiftGeometry
    linear : LinearModel
        Generalized coordinates ``vessel.z, vessel.rx, vessel.ry`` (prescribed: heave [m], roll,
        pitch [rad] at the vessel CoG), then ``boom_<c>.alpha`` (with boom_flexibility),
        ``block_<c>.x/y/z`` (+ ``.tilt``), ``load.x ... load.rz``.
    crane_names : tuple of str
    hoist_group_connectors : tuple of (str, str)
        Per crane the connector names of group 1 and group 2 (the same name twice without
        block_rotation).
    hoist_rows : ndarray, shape (n_cranes, 2, n_q)
        Linearised group elongations ``dL[c, g] = hoist_rows[c, g] @ q`` [m].
    hoist_static_group_tension_N : ndarray, shape (n_cranes, 2)
        Static tension of each group T0_g [N] (half the crane's hoist tension each).
    hoist_group_stiffness_N_per_m, hoist_group_damping_Ns_per_m : ndarray, shape (n_cranes, 2)
        The true axial stiffness/damping of each group (k_hoist/2, c/2).
    matrix_group_stiffness_N_per_m, matrix_group_damping_Ns_per_m : ndarray, (n_cranes, 2)
        What is kept in K, B for each group (k_t/2, b_t/2): equal to the true values in the
        "spring element" mode.
    """

    geometry: LiftGeometry
    linear: LinearModel
    crane_names: tuple[str, ...]
    hoist_group_connectors: tuple[tuple[str, str], ...]
    hoist_rows: np.ndarray
    hoist_static_group_tension_N: np.ndarray
    hoist_group_stiffness_N_per_m: np.ndarray
    hoist_group_damping_Ns_per_m: np.ndarray
    matrix_group_stiffness_N_per_m: np.ndarray
    matrix_group_damping_Ns_per_m: np.ndarray

    @property
    def n_hoist(self) -> int:
        """Number of hoist groups, 2 per crane."""
        return 2 * len(self.crane_names)

    def hoist_elongation_rows(self) -> tuple[np.ndarray, np.ndarray]:
        """(rows_p, rows_f), shapes (2 n_cranes, n_p) and (2 n_cranes, n_f).

        ``dL = rows_p @ x_p + rows_f @ x_f`` (and the same rows on the velocities for dL');
        row order ``[crane0 g1, crane0 g2, crane1 g1, ...]`` [m per m or rad].
        """
        rows = self.hoist_rows.reshape(self.n_hoist, -1)
        return rows[:, self.linear.prescribed].copy(), rows[:, self.linear.free].copy()

    def hoist_elongations(self, x_p: object, x_f: object) -> np.ndarray:
        """Group elongations dL [m], shape (..., n_cranes, 2).

        From x_p (..., n_p) and x_f (..., n_f).
        """
        q = self.linear.assemble_q(x_p, x_f)
        out = q @ self.hoist_rows.reshape(self.n_hoist, -1).T
        return out.reshape(out.shape[:-1] + (len(self.crane_names), 2))

    def hoist_force_matrix(self) -> np.ndarray:
        """G with ``f_f = G @ dF`` for group tension increments dF (2 n_cranes,), (n_f, 2 n_cranes).

        The force pair along the hoist wire (tension dF_g pulling tip and block together) does
        virtual work ``-dF_g d(dL_g)``, so ``G = -rows_f'``.
        """
        return -self.hoist_elongation_rows()[1].T

    def hoist_group_tensions(self, dl: object, dl_rate: object | None = None) -> np.ndarray:
        """Linear group tensions ``T0_g + k_g dL_g + c_g dL_g'`` [N], shape like dl (.., n_c, 2)."""
        t = self.hoist_static_group_tension_N + self.hoist_group_stiffness_N_per_m * np.asarray(dl)
        if dl_rate is not None:
            t = t + self.hoist_group_damping_Ns_per_m * np.asarray(dl_rate)
        return t

    def hoist_correction(self, tension_N: object, dl: object, dl_rate: object) -> np.ndarray:
        """Explicit part of the group force: ``F_g - T0_g - k_t,g dL_g - b_t,g dL_g'`` [N].

        ``tension_N`` is the total group tension from the reeving model (n_cranes, 2); the
        result is the dF to apply with :meth:`hoist_force_matrix` (0 for a linear reeving that
        matches the matrices).
        """
        return (np.asarray(tension_N) - self.hoist_static_group_tension_N
                - self.matrix_group_stiffness_N_per_m * np.asarray(dl)
                - self.matrix_group_damping_Ns_per_m * np.asarray(dl_rate))

    def load_force_vector(self, wrench: object) -> np.ndarray:
        """Generalized force (n_f,) of a force/moment [N, N m] at the load's CoG (shape (6,))."""
        return self.linear.body_force_vector("load", wrench)

    def static_hoist_tension_N(self) -> np.ndarray:
        """Static hoist-wire tension per crane [N], shape (n_cranes,)."""
        return self.hoist_static_group_tension_N.sum(axis=1)

    def simulator(self, dt_s: float, extrapolate: bool = True) -> LiftSimulator:
        """A :class:`LiftSimulator` with time step ``dt_s`` [s]."""
        return LiftSimulator(self, dt_s, extrapolate)


def build_lift(
    geometry: LiftGeometry | None = None,
    hoist_matrix_stiffness_N_per_m: float | None = None,
    hoist_matrix_damping_Ns_per_m: float | None = None,
) -> LiftModel:
    """Build the lift model of ``geometry`` (default: :func:`dual_lift_geometry`).

    Parameters
    ----------
    geometry : LiftGeometry, optional
    hoist_matrix_stiffness_N_per_m : float, optional
        Axial hoist stiffness per crane kept in K (None: the crane's own k_hoist, the linear
        "spring element" model; 0: the thesis-5.4 force-pair coupling; else a tangent k_t).
    hoist_matrix_damping_Ns_per_m : float, optional
        The same for the axial hoist damping (None: the crane's own; scaled like k if only the
        stiffness is given).

    Returns
    -------
    LiftModel
    """
    g = dual_lift_geometry() if geometry is None else geometry
    # pass 1: static tensions (damping needs them); pass 2: the damped, overridden model
    first = _assemble(g, None, None)
    tensions = {c.name: float(first.static_tension_N[i]) for i, c in enumerate(first.connectors)}
    nominal = _assemble(g, tensions, None)
    overrides: dict[str, tuple[float, float]] = {}
    for c in g.cranes:
        for name in set(_hoist_group_names(c.name, g.block_rotation)):
            conn = nominal.connectors[nominal.connector_index(name)]
            share = conn.stiffness_N_per_m / c.hoist_stiffness_N_per_m
            k_m = conn.stiffness_N_per_m if hoist_matrix_stiffness_N_per_m is None else \
                share * hoist_matrix_stiffness_N_per_m
            if hoist_matrix_damping_Ns_per_m is not None:
                c_m = share * hoist_matrix_damping_Ns_per_m
            elif hoist_matrix_stiffness_N_per_m is not None and conn.stiffness_N_per_m > 0:
                c_m = conn.damping_Ns_per_m * k_m / conn.stiffness_N_per_m
            else:
                c_m = conn.damping_Ns_per_m
            overrides[name] = (k_m, c_m)
    lin = _assemble(g, tensions, overrides)
    n_c = len(g.cranes)
    rows = np.zeros((n_c, 2, len(lin.q_names)))
    t0 = np.zeros((n_c, 2))
    kg = np.zeros((n_c, 2))
    cg = np.zeros((n_c, 2))
    km = np.zeros((n_c, 2))
    cm = np.zeros((n_c, 2))
    groups = []
    for ci, c in enumerate(g.cranes):
        names = _hoist_group_names(c.name, g.block_rotation)
        groups.append(names)
        for gi, name in enumerate(names):
            i = lin.connector_index(name)
            conn = lin.connectors[i]
            share = 1.0 if g.block_rotation else 0.5
            rows[ci, gi] = lin.connector_rows[i]
            t0[ci, gi] = share * lin.static_tension_N[i]
            kg[ci, gi] = share * conn.stiffness_N_per_m
            cg[ci, gi] = share * conn.damping_Ns_per_m
            km[ci, gi] = share * lin.matrix_axial_stiffness_N_per_m[i]
            cm[ci, gi] = share * lin.matrix_axial_damping_Ns_per_m[i]
    return LiftModel(g, lin, tuple(c.name for c in g.cranes), tuple(groups), rows, t0, kg, cg,
                     km, cm)


@njit(cache=True)
def _hoist_corrected_step(prop, coeffs, state, presc_now, presc_next, f_free, rows_p, rows_f,
                          tension, t0, k_m, c_m, g_mat, c_prev, extrapolate, dl, dld, corr,
                          f_work, work):  # pragma: no cover - numba
    """One Newmark step with the explicit hoist correction (allocation-free).

    dL, dL' from the current state (rows_p/rows_f, presc_now = [x_p; v_p; a_p] at t);
    c = tension - t0 - k_m dL - c_m dL' (per group); applied c_e = 2 c - c_prev (extrapolate,
    after the first step) or c; f = f_free + g_mat @ c_e at t + dt; c_prev <- c.
    c_prev[0] is NaN before the first step (then c_e = c).
    """
    _outputs(rows_p, rows_f, state, presc_now, dl, dld)
    first = np.isnan(c_prev[0])
    nh = dl.shape[0]
    for h in range(nh):
        c = tension[h] - t0[h] - k_m[h] * dl[h] - c_m[h] * dld[h]
        if extrapolate and not first:
            corr[h] = 2.0 * c - c_prev[h]
        else:
            corr[h] = c
        c_prev[h] = c
    n = f_work.shape[0]
    for i in range(n):
        s = f_free[i]
        for h in range(nh):
            s += g_mat[i, h] * corr[h]
        f_work[i] = s
    _newmark_step(prop, coeffs, state, presc_next, f_work, work)


class LiftSimulator:
    """Newmark time stepping of a :class:`LiftModel` with the hoist-wire coupling interface.

    Parameters
    ----------
    model : LiftModel
    dt_s : float
        Time step [s].
    extrapolate : bool
        Apply the hoist correction linearly extrapolated to t + dt, ``2 c_n - c_(n-1)``
        (default), instead of the lagged ``c_n``. Measured on the default dual lift at
        dt = 10 ms with a linear "reeving" of the true k_hoist and k_t = 0.7 k_hoist in the
        matrices: 1.7 % peak error against the spring-element model with extrapolation, 36 %
        lagged; with k_t = 0.3 k_hoist 4 % vs unstable; k_t = 0 (the thesis's literal force
        pair) is unstable lagged.

    Notes
    -----
    Outputs are the hoist group elongations ``dL`` and rates (n_cranes, 2). Per step
    (:meth:`step`): the prescribed vessel motion ``[z, roll, pitch, rates, accelerations]`` at
    t + dt, an optional generalized force on the free coordinates (e.g. a force at the load,
    :meth:`LiftModel.load_force_vector`), and optionally the reeving's total group tensions at
    the current time t, of which only :meth:`LiftModel.hoist_correction` is applied at t + dt
    (partitioned coupling, thesis 5.4 and App. J). The numba kernel
    ``_hoist_corrected_step`` does this step without allocation and can be called from a
    coupled numba loop.
    """

    def __init__(self, model: LiftModel, dt_s: float, extrapolate: bool = True) -> None:
        self.model = model
        self.extrapolate = bool(extrapolate)
        rows = model.hoist_rows.reshape(model.n_hoist, -1)
        self.integrator = NewmarkIntegrator(model.linear, dt_s, output_rows=rows)
        self._g = np.ascontiguousarray(model.hoist_force_matrix())
        nh = model.n_hoist
        self._t0 = model.hoist_static_group_tension_N.reshape(-1).copy()
        self._km = model.matrix_group_stiffness_N_per_m.reshape(-1).copy()
        self._cm = model.matrix_group_damping_Ns_per_m.reshape(-1).copy()
        self._c_prev = np.full(nh, np.nan)
        self._dl = np.zeros(nh)
        self._dld = np.zeros(nh)
        self._corr = np.zeros(nh)
        self._tension = np.zeros(nh)
        self._f = np.zeros(model.linear.n_free)
        self._f_work = np.zeros(model.linear.n_free)
        self._presc_next = np.zeros(3 * model.linear.n_prescribed)

    @property
    def dt_s(self) -> float:
        """Time step [s]."""
        return self.integrator.dt_s

    def reset_quasi_static(self, prescribed: object | None = None) -> None:
        """Start at rest in quasi-static equilibrium with the prescribed displacement."""
        lin = self.model.linear
        pr = np.zeros(3 * lin.n_prescribed) if prescribed is None else np.asarray(prescribed, float)
        x = lin.quasi_static_free(pr[: lin.n_prescribed])
        self.integrator.reset(x, None, pr)
        self._c_prev[:] = np.nan

    def hoist_elongations(self) -> tuple[np.ndarray, np.ndarray]:
        """Current group elongations dL [m] and rates [m/s], each (n_cranes, 2)."""
        y, yd = self.integrator.outputs()
        n = len(self.model.crane_names)
        return y.reshape(n, 2), yd.reshape(n, 2)

    def step(self, prescribed: object, f_free: object | None = None,
             hoist_tension_N: object | None = None) -> None:
        """Advance one step.

        Parameters
        ----------
        prescribed : array_like, shape (9,)
            ``[z, roll, pitch, z', roll', pitch', z'', roll'', pitch'']`` at t + dt [m, rad, /s].
        f_free : array_like, shape (n_f,), optional
            External generalized force at t + dt [N, N m].
        hoist_tension_N : array_like, shape (n_cranes, 2), optional
            Total group tensions from the reeving model at the current time t [N]; None: the
            linear spring element only (no correction).
        """
        if f_free is None:
            self._f[:] = 0.0
        else:
            self._f[:] = f_free
        if hoist_tension_N is None:
            self.integrator.step(prescribed, self._f)
            return
        self._tension[:] = np.asarray(hoist_tension_N, float).reshape(-1)
        self._presc_next[:] = prescribed
        it = self.integrator
        _hoist_corrected_step(it.operator.propagator, it.operator.coeffs, it.state, it._presc,
                              self._presc_next, self._f, it.rows_p, it.rows_f, self._tension,
                              self._t0, self._km, self._cm, self._g, self._c_prev,
                              self.extrapolate, self._dl, self._dld, self._corr, self._f_work,
                              it._work)
        it._presc[:] = self._presc_next

    def run(self, prescribed_series: object, f_series: object | None = None,
            record_state: bool = False) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
        """Integrate a series (spring-element mode, no reeving correction).

        Returns group elongations and rates, shape (nt, n_cranes, 2) each, and optionally the
        free-state history (nt, n_f). See :meth:`NewmarkIntegrator.run`.
        """
        y, yd, xh = self.integrator.run(prescribed_series, f_series, record_state)
        n = len(self.model.crane_names)
        return y.reshape(-1, n, 2), yd.reshape(-1, n, 2), xh


def vessel_motion_series(
    dt_s: float,
    heave_m: object,
    roll_rad: object,
    pitch_rad: object,
    rates: object | None = None,
    accelerations: object | None = None,
) -> np.ndarray:
    """Prescribed-motion series ``[z, roll, pitch, rates, accelerations]``, shape (nt, 9).

    Rates and accelerations not given (or NaN, as the MRU may send) are taken by
    second-order central differences (``numpy.gradient``) of the displacements.

    Parameters
    ----------
    dt_s : float
        Sample interval [s].
    heave_m, roll_rad, pitch_rad : array_like, shape (nt,)
        Vessel heave at the CoG [m, up +], roll, pitch [rad].
    rates, accelerations : array_like, shape (nt, 3), optional
    """
    x = np.column_stack([np.asarray(heave_m, float), np.asarray(roll_rad, float),
                         np.asarray(pitch_rad, float)])
    v = np.gradient(x, dt_s, axis=0) if rates is None else np.array(rates, float)
    if rates is not None and np.isnan(v).any():
        v = np.where(np.isnan(v), np.gradient(x, dt_s, axis=0), v)
    a = np.gradient(v, dt_s, axis=0) if accelerations is None else np.array(accelerations, float)
    if accelerations is not None and np.isnan(a).any():
        a = np.where(np.isnan(a), np.gradient(v, dt_s, axis=0), a)
    return np.hstack([x, v, a])
