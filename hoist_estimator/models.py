"""Build the physics models from a validated :class:`~hoist_estimator.io.config.Config`.

The physics modules take their own small dataclasses (they never read YAML); this module is
the one place that maps configuration sections onto them, so the command line, the simulator,
the estimator and the diagnosis build identical models from the same file.
"""
from __future__ import annotations

from collections.abc import Sequence

from hoist_estimator.errors import ConfigError
from hoist_estimator.io.config import Config, CraneConfig, replace_effects
from hoist_estimator.physics.coupled import CoupledLift
from hoist_estimator.physics.friction import FrictionParameters
from hoist_estimator.physics.lift import CraneGeometry, LiftGeometry, LiftModel, build_lift
from hoist_estimator.physics.reeving import ReevingGeometry, ReevingTopology, build_reeving
from hoist_estimator.physics.sheave_chain import ReevingModel, SheaveProperties, SolverSettings
from hoist_estimator.physics.statics import equivalent_stiffness_N_per_m
from hoist_estimator.physics.wire import WireProperties

__all__ = [
    "crane_config",
    "reeving_geometry",
    "wire_properties",
    "sheave_properties",
    "friction_parameters",
    "reeving_model",
    "parse_reeving_name",
    "parse_cranes",
    "parse_effects",
    "lift_geometry",
    "lift_model",
    "coupled_lift",
]


def crane_config(cfg: Config, crane: str | None = None) -> tuple[str, CraneConfig]:
    """Return ``(name, CraneConfig)`` of ``crane`` (default: the first crane of the file)."""
    if crane is None:
        crane = next(iter(cfg.cranes))
    try:
        return crane, cfg.cranes[crane]
    except KeyError:
        raise ConfigError(f"unknown crane {crane!r}; the config has {', '.join(cfg.cranes)}") \
            from None


def parse_reeving_name(name: str, default_falls: int) -> tuple[str, int]:
    """Parse a reeving name of the command line into ``(arrangement, falls)``.

    Accepted: ``thialf`` (the config's falls), ``balder``, ``4xN`` or ``thialf-4xN`` (Thialf
    arrangement with 4 x N falls, e.g. ``4x14``), ``balder-2xN``.
    """
    n = name.strip().lower()
    if n in ("thialf", "balder"):
        return n, int(default_falls)
    arrangement = "thialf"
    for prefix in ("thialf-", "balder-"):
        if n.startswith(prefix):
            arrangement, n = prefix[:-1], n[len(prefix):]
    try:
        a, b = n.split("x")
        groups, parts = int(a), int(b)
    except ValueError:
        raise ConfigError(f"unknown reeving {name!r}: use thialf, balder, 4xN (e.g. 4x16), "
                          "thialf-4xN or balder-2xN") from None
    if groups not in (2, 4) or parts <= 0:
        raise ConfigError(f"unknown reeving {name!r}: groups must be 4 (thialf) or 2 (balder)")
    return arrangement, groups * parts


def reeving_geometry(crane: CraneConfig, *, arrangement: str | None = None,
                     falls: int | None = None, hoist_length_m: float | None = None,
                     boom_angle_rad: float | None = None) -> ReevingGeometry:
    """Reeving geometry of a crane (config ``cranes.<c>.reeving`` and ``pins``)."""
    r = crane.reeving
    return ReevingGeometry(
        arrangement=arrangement or r.arrangement,
        falls=int(falls or r.falls),
        hoist_length_m=float(hoist_length_m if hoist_length_m is not None else r.hoist_length_m),
        boom_angle_rad=float(boom_angle_rad if boom_angle_rad is not None else r.boom_angle_rad),
        measuring_segment_m=r.measuring_segment_m,
        serial_lengths_m={k: tuple(v) for k, v in r.serial_lengths_m.items()},
        boom_segment_offset_x_m=r.boom_segment_offset_x_m,
        boom_segment_offset_z_m=r.boom_segment_offset_z_m,
        boom_segment_radius_m=r.boom_segment_radius_m,
        measuring_beta_rad=crane.pins.beta_rad,
    )


def wire_properties(cfg: Config) -> WireProperties:
    """Hoist-wire properties (config ``wire``, ``effects.nonlinear_wire_stiffness``,
    ``effects.wire_damping``: the log decrement is scaled by its factor)."""
    w = cfg.wire
    eff = cfg.effects
    delta = w.log_decrement
    if eff.is_enabled("wire_damping"):
        delta *= eff.wire_damping.log_decrement_factor
    return WireProperties(ea_N=w.ea_N, ea_poly_N=tuple(eff.nonlinear_wire_stiffness.ea_poly_N),
                          log_decrement=delta)


def sheave_properties(crane: CraneConfig) -> SheaveProperties:
    """Sheave type of a crane (config ``cranes.<c>.sheave``)."""
    s = crane.sheave
    return SheaveProperties(radius_m=s.radius_m, inertia_kg_m2=s.inertia_kg_m2,
                            friction_radius_m=s.friction_radius_m)


def friction_parameters(cfg: Config, *, mu_kin: float | None = None,
                        mu_stat: float | None = None) -> FrictionParameters:
    """Friction law (config ``effects.sheave_friction``), optionally overridden."""
    f = cfg.effects.sheave_friction
    mk = f.mu_kin if mu_kin is None else float(mu_kin)
    ms = f.mu_stat if mu_stat is None else float(mu_stat)
    if not 0.0 <= mk <= ms:
        raise ConfigError(f"friction factors need 0 <= mu_kin <= mu_stat, got {mk} and {ms}")
    return FrictionParameters(mu_kin=mk, mu_stat=ms,
                              stribeck_lambda_s_per_m=f.stribeck_lambda_s_per_m)


def reeving_model(cfg: Config, crane: str | None = None, *,
                  geometry: ReevingGeometry | None = None,
                  friction: FrictionParameters | None = None,
                  sheave_friction: bool | None = None,
                  solver: SolverSettings = SolverSettings()) -> tuple[ReevingModel,
                                                                      ReevingTopology]:
    """The sheave-chain model of one crane, with the config's enabled effects.

    Parameters
    ----------
    cfg : Config
    crane : str, optional
        Crane name (default: the first).
    geometry : ReevingGeometry, optional
        Replaces the crane's reeving geometry (e.g. another reeving or hoist length).
    friction : FrictionParameters, optional
        Replaces the config's friction law.
    sheave_friction : bool, optional
        Switch the ``sheave_friction`` effect on or off regardless of the config.
    solver : SolverSettings

    Returns
    -------
    (ReevingModel, ReevingTopology)
    """
    _, c = crane_config(cfg, crane)
    geom = geometry or reeving_geometry(c)
    topo = build_reeving(geom)
    model = ReevingModel(
        topo, wire_properties(cfg), sheave_properties(c), friction or friction_parameters(cfg),
        block_mass_kg=c.block_mass_kg, gravity_m_per_s2=cfg.gravity_m_per_s2,
        sheave_friction=(cfg.effects.is_enabled("sheave_friction") if sheave_friction is None
                         else bool(sheave_friction)),
        nonlinear_wire_stiffness=cfg.effects.is_enabled("nonlinear_wire_stiffness"),
        solver=solver)
    return model, topo


# ---------------------------------------------------------------------------------------------
# The lift: multibody model (thesis 5.2-5.3) and its coupling with the reevings (thesis 5.4)
# ---------------------------------------------------------------------------------------------


def parse_cranes(cfg: Config, text: str | Sequence[str] | None) -> tuple[str, ...]:
    """Cranes of a lift from ``"ps,sb"`` (a dual lift) or ``"ps"`` (single); None: the
    config's first two cranes (or its only one)."""
    if text is None:
        names = list(cfg.cranes)[:2]
    else:
        items = text.split(",") if isinstance(text, str) else list(text)
        names = [n.strip() for n in items if n.strip()]
    if not 1 <= len(names) <= 2:
        raise ConfigError(f"a lift has one or two cranes, got {len(names)} ({', '.join(names)})")
    if len(set(names)) != len(names):
        raise ConfigError(f"crane named twice: {', '.join(names)}")
    for n in names:
        crane_config(cfg, n)
    return tuple(names)


def parse_effects(cfg: Config, text: str | None, source: str = "--effects") -> Config:
    """``cfg`` with ``effects.enabled`` from a comma-separated list (``""``: none; None: the
    config's own); unknown names raise a one-line ConfigError naming ``source``."""
    if text is None:
        return cfg
    names = [n.strip() for n in text.split(",") if n.strip()]
    return replace_effects(cfg, names, source=source)


def _crane_geometry(cfg: Config, name: str, k_hoist: float,
                    c_hoist: float | None) -> CraneGeometry:
    c = cfg.cranes[name]
    b = c.boom
    br = cfg.effects.block_rotation
    bf = cfg.effects.boom_flexibility
    return CraneGeometry(
        name=name, hinge_m=tuple(b.hinge_m), slew_rad=b.slew_rad, boom_length_m=b.length_m,
        boom_angle_rad=c.reeving.boom_angle_rad, boom_mass_kg=b.mass_kg,
        boom_cog_fraction=b.cog_fraction, boom_width_m=b.width_m,
        hoist_length_m=c.reeving.hoist_length_m, hoist_stiffness_N_per_m=float(k_hoist),
        hoist_damping_Ns_per_m=c_hoist, block_mass_kg=c.block_mass_kg,
        block_inertia_kg_m2=br.block_inertia_kg_m2, block_lever_arm_m=br.pin_lever_arm_m,
        block_hook_offset_m=c.rigging.hook_offset_m, boom_wire_ea_N=bf.boom_wire_ea_N,
        boom_wire_parts=bf.boom_wire_parts,
        boom_wire_part_length_m=bf.boom_wire_length_m / bf.boom_wire_parts,
        boom_wire_arm_m=bf.boom_wire_arm_m,
        sling_half_spread_m=tuple(c.rigging.sling_half_spread_m))


def lift_geometry(cfg: Config, cranes: Sequence[str] | None = None, *,
                  hoist_stiffness_N_per_m: Sequence[float] | None = None,
                  hoist_damping_Ns_per_m: Sequence[float] | None = None) -> LiftGeometry:
    """The lift of ``cranes`` (one: single lift, two: dual lift) from the config.

    Vessel, boom and rigging from ``vessel``, ``cranes.<c>.boom/rigging/reeving``; the load
    from ``load``; damping from ``dynamics`` and ``wire.log_decrement`` (x the
    ``wire_damping`` factor when enabled); the effects ``block_rotation`` and
    ``boom_flexibility`` from ``effects.enabled``. The hoist stiffness per crane defaults to
    the reeving's frictionless equivalent ``n^2 EA / sum L`` (thesis 4.5).
    """
    names = parse_cranes(cfg, cranes)
    geoms = []
    for i, n in enumerate(names):
        if hoist_stiffness_N_per_m is None:
            topo = build_reeving(reeving_geometry(cfg.cranes[n]))
            k = equivalent_stiffness_N_per_m(topo, cfg.wire.ea_N)
        else:
            k = hoist_stiffness_N_per_m[i]
        c_h = None if hoist_damping_Ns_per_m is None else float(hoist_damping_Ns_per_m[i])
        geoms.append(_crane_geometry(cfg, n, k, c_h))
    eff = cfg.effects
    dyn = cfg.dynamics
    load = cfg.load
    return LiftGeometry(
        cranes=tuple(geoms), vessel_mass_kg=cfg.vessel.mass_kg,
        vessel_radii_of_gyration_m=tuple(cfg.vessel.radii_of_gyration_m),
        load_mass_kg=load.mass_t * 1000.0, rigging_mass_kg=load.rigging_mass_t * 1000.0,
        load_box_m=tuple(load.box_m), load_cog_offset_m=load.cog_offset_m,
        lift_point_height_m=load.lift_point_height_m, sling_height_m=load.sling_height_m,
        sling_ea_N=load.sling_ea_N, hoist_damping_ratio=wire_properties(cfg).damping_ratio,
        sling_damping_ratio=dyn.sling_damping_ratio, boom_damping_ratio=dyn.boom_damping_ratio,
        pendulum_damping_ratio=dyn.pendulum_damping_ratio,
        block_rotation=eff.is_enabled("block_rotation"),
        boom_flexibility=eff.is_enabled("boom_flexibility"),
        gravity_m_per_s2=cfg.gravity_m_per_s2)


def _build(geom: LiftGeometry, **kw) -> LiftModel:
    try:
        return build_lift(geom, **kw)
    except ValueError as err:
        raise ConfigError(f"lift geometry: {err} (check load.cog_offset_m, the cranes' boom "
                          "and rigging, reeving.hoist_length_m)") from None


def lift_model(cfg: Config, cranes: Sequence[str] | None = None) -> LiftModel:
    """The linear multibody lift (spring element hoist wires of the reevings' k_eq)."""
    return _build(lift_geometry(cfg, cranes))


def coupled_lift(cfg: Config, cranes: Sequence[str] | None = None, *,
                 spring_element: bool = False, friction: FrictionParameters | None = None,
                 ) -> CoupledLift:
    """The coupled lift of the config: multibody + one settled reeving per crane (thesis 5.4).

    1. The lift with the reevings' analytic k_eq gives the static hoist tension T0 per crane
       (load share by the CoG geometry, the lever rule).
    2. Each crane's reeving (``reeving_model``: friction, wire nonlinearity and damping from
       the enabled effects) is settled under T0 (block + load share); its frictionless heave
       stiffness k_eq and damping ``beta k_eq`` become the lift's hoist stiffness and damping,
       so that the spring-element variant is the linear model of the same reeving.
    3. The matrices keep ``dynamics.hoist_tangent_fraction x k_eq`` as the tangent stiffness.

    Parameters
    ----------
    cfg : Config
    cranes : sequence of str, optional
        One or two crane names (default: the config's first two).
    spring_element : bool
        The linear spring-element variant (thesis 6.4) instead of the reeving.
    friction : FrictionParameters, optional
        Replaces the config's friction law in the reevings.
    """
    names = parse_cranes(cfg, cranes)
    g = cfg.gravity_m_per_s2
    first = _build(lift_geometry(cfg, names))
    t0 = first.static_hoist_tension_N()
    solver = SolverSettings(time_step_s=cfg.dynamics.reeving_time_step_s)
    reevings = []
    ks, cs = [], []
    for i, n in enumerate(names):
        model, _ = reeving_model(cfg, n, friction=friction, solver=solver)
        model.settle_static(t0[i] / g - model.block_mass_kg)
        reevings.append(model)
        ks.append(model.heave_stiffness_N_per_m)
        cs.append(model.damping_beta_s * model.heave_stiffness_N_per_m)
    geom = lift_geometry(cfg, names, hoist_stiffness_N_per_m=ks, hoist_damping_Ns_per_m=cs)
    frac = cfg.dynamics.hoist_tangent_fraction
    if spring_element or frac == 1.0:
        lift = _build(geom)
    else:
        # one tangent for all cranes (build_lift takes a scalar): the mean k_eq
        k_t = frac * sum(ks) / len(ks)
        lift = _build(geom, hoist_matrix_stiffness_N_per_m=k_t,
                      hoist_matrix_damping_Ns_per_m=frac * sum(cs) / len(cs))
    return CoupledLift(lift, reevings, cfg.dynamics.time_step_s, spring_element=spring_element)
