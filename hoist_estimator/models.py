"""Build the physics models from a validated :class:`~hoist_estimator.io.config.Config`.

The physics modules take their own small dataclasses (they never read YAML); this module is
the one place that maps configuration sections onto them, so the command line, the simulator,
the estimator and the diagnosis build identical models from the same file.
"""
from __future__ import annotations

from hoist_estimator.errors import ConfigError
from hoist_estimator.io.config import Config, CraneConfig
from hoist_estimator.physics.friction import FrictionParameters
from hoist_estimator.physics.reeving import ReevingGeometry, ReevingTopology, build_reeving
from hoist_estimator.physics.sheave_chain import ReevingModel, SheaveProperties, SolverSettings
from hoist_estimator.physics.wire import WireProperties

__all__ = [
    "crane_config",
    "reeving_geometry",
    "wire_properties",
    "sheave_properties",
    "friction_parameters",
    "reeving_model",
    "parse_reeving_name",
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

