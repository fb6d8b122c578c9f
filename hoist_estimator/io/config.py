"""Configuration: a YAML file read into frozen dataclasses, validated with key-path messages.

The structure of ``config/thialf_dual_4x20.yaml`` is the schema: one dataclass per section,
every key required, its unit in its suffix (``_m``, ``_kg``, ``_N``, ``_rad``, ``_s``, ``_hz``;
``_t`` is tonnes). The loader is generic: it walks the YAML mapping along the dataclasses'
field types (``float``, ``int``, ``str``, ``Literal``, ``tuple``, ``dict``, nested
dataclasses), applies the per-field range rules declared as ``field(metadata={"check": ...})``
and then each class's cross-field ``_validate``. The first problem found is raised as a
:class:`~hoist_estimator.errors.ConfigError` with a one-line message
``"<file>: <key.path>: <reason>"``, e.g.
``"thialf.yaml: cranes.ps.reeving.falls: must be a positive multiple of 4, got 78"``.

Only PyYAML's safe loader is used, in a subclass that also rejects duplicate keys (which
``yaml.safe_load`` silently collapses to the last one) and reads ``2.0e8``/``2e8`` as floats
(YAML 1.2; plain ``yaml.safe_load`` returns them as strings, so read the file with
:func:`load_config`). This module imports neither rclpy nor rosbags.
"""
from __future__ import annotations

import dataclasses
import difflib
import math
import numbers
import os
import pathlib
import re
import sys
from collections.abc import Callable, Iterable, Iterator, Mapping
from dataclasses import dataclass, field
from typing import Any, Literal, get_args, get_origin, get_type_hints

import yaml

from hoist_estimator.errors import ConfigError

__all__ = [
    "EFFECT_NAMES",
    "WINCH_NAMES",
    "DEFAULT_CONFIG_NAME",
    "Config",
    "VesselConfig",
    "WireConfig",
    "CraneConfig",
    "BoomConfig",
    "RiggingConfig",
    "DynamicsConfig",
    "ReevingConfig",
    "SheaveConfig",
    "PinsConfig",
    "LoadConfig",
    "MruConfig",
    "EffectsConfig",
    "SheaveFrictionConfig",
    "NonlinearWireStiffnessConfig",
    "BlockRotationConfig",
    "SensorDynamicsConfig",
    "PinCalibrationConfig",
    "WireDampingConfig",
    "BoomFlexibilityConfig",
    "AlarmsConfig",
    "load_config",
    "config_from_dict",
    "config_to_dict",
    "default_config_path",
    "replace_effects",
]

#: Name of a switchable model feature (DESIGN.md, "Effects"; stable names).
EffectName = Literal[
    "sheave_friction",
    "nonlinear_wire_stiffness",
    "block_rotation",
    "sensor_dynamics",
    "pin_calibration",
    "wire_damping",
    "boom_flexibility",
]

#: The stable effect names, in the order DESIGN.md lists them.
EFFECT_NAMES: tuple[str, ...] = get_args(EffectName)

#: Winch of a crane: left/right, front/rear (thesis 4.5, Table 4.4).
WinchName = Literal["LF", "RF", "LR", "RR"]

#: The winch names, in the order of the config file.
WINCH_NAMES: tuple[str, ...] = get_args(WinchName)

#: Reeving arrangement: where the load pins sit relative to the winches (thesis 4.7, App. C).
Arrangement = Literal["thialf", "balder"]

#: Winches each arrangement's ``serial_lengths_m`` must give (and no others).
ARRANGEMENT_WINCHES: dict[str, tuple[str, ...]] = {
    "thialf": ("LF", "RF", "LR", "RR"),
    "balder": ("LF", "RF"),
}

#: File name of the default configuration.
DEFAULT_CONFIG_NAME = "thialf_dual_4x20.yaml"


# --------------------------------------------------------------------------------------------
# Declarative range rules: a check takes the converted scalar and returns None (ok) or a reason.
# --------------------------------------------------------------------------------------------

Check = Callable[[Any], "str | None"]


def positive(value: float) -> str | None:
    """Require ``value > 0``."""
    return None if value > 0 else f"must be > 0, got {value!r}"


def non_negative(value: float) -> str | None:
    """Require ``value >= 0``."""
    return None if value >= 0 else f"must be >= 0, got {value!r}"


def interval(
    lo: float,
    hi: float,
    *,
    lo_closed: bool = False,
    hi_closed: bool = False,
    lo_label: str | None = None,
    hi_label: str | None = None,
    hint: str = "",
) -> Check:
    """Return a check requiring ``value`` in the interval from ``lo`` to ``hi``.

    ``lo_closed``/``hi_closed`` include the end points; the labels replace the numbers in the
    message (e.g. ``"pi/2"``); ``hint`` is appended to the message.
    """
    text = (
        ("[" if lo_closed else "(")
        + (lo_label or f"{lo:g}")
        + ", "
        + (hi_label or f"{hi:g}")
        + ("]" if hi_closed else ")")
    )

    def check(value: float) -> str | None:
        above = value >= lo if lo_closed else value > lo
        below = value <= hi if hi_closed else value < hi
        return None if above and below else f"must be in {text}, got {value!r}{hint}"

    return check


def positive_multiple_of(n: int) -> Check:
    """Return a check requiring a positive integer multiple of ``n``."""

    def check(value: int) -> str | None:
        ok = value > 0 and value % n == 0
        return None if ok else f"must be a positive multiple of {n}, got {value!r}"

    return check


def one_of(*allowed: object) -> Check:
    """Return a check requiring ``value`` to be one of ``allowed``."""

    def check(value: object) -> str | None:
        if value in allowed:
            return None
        return f"must be one of {', '.join(map(repr, allowed))}, got {value!r}"

    return check


_IDENTIFIER = re.compile(r"[a-z][a-z0-9_]*\Z")


def lowercase_identifier(value: str) -> str | None:
    """Require a lowercase identifier (a ROS topic-name token: ``[a-z][a-z0-9_]*``)."""
    if _IDENTIFIER.match(value):
        return None
    return f"must be a lowercase identifier ([a-z][a-z0-9_]*), got {value!r}"


def non_empty(value: str) -> str | None:
    """Require a non-blank string."""
    return None if value.strip() else "must not be empty"


def at_most(hi: float, hint: str = "") -> Check:
    """Return a check requiring ``value <= hi`` (a plausibility bound; ``hint`` says why)."""

    def check(value: float) -> str | None:
        return None if value <= hi else f"must be <= {hi:g}{hint}, got {value!r}"

    return check


def at_least(lo: float, hint: str = "") -> Check:
    """Return a check requiring ``value >= lo`` (a plausibility bound; ``hint`` says why)."""

    def check(value: float) -> str | None:
        return None if value >= lo else f"must be >= {lo:g}{hint}, got {value!r}"

    return check


def magnitude_at_most(hi: float, hint: str = "") -> Check:
    """Return a check requiring ``|value| <= hi``."""

    def check(value: float) -> str | None:
        return None if abs(value) <= hi else f"must be within +-{hi:g}{hint}, got {value!r}"

    return check


def all_of(*checks: Check) -> Check:
    """Return a check that applies ``checks`` in order; the first reason wins."""

    def check(value: Any) -> str | None:
        for c in checks:
            reason = c(value)
            if reason is not None:
                return reason
        return None

    return check


#: Plausibility bounds (DESIGN: every value is checked for physical plausibility, so a unit
#: slip such as a mass in kg under a ``_t`` key, or a count that would make a model run for
#: ever, is refused with its key path). Generous: several times what heavy-lift cranes reach.
MAX_MASS_T = 50_000.0
"""Largest load, rigging or crane capacity [t]: the heaviest single lifts are ~48 000 t."""
MAX_FALLS = 160
"""Most parallel falls of a reeving [-]: 4 x 40 parts per winch (Thialf: 4 x 20)."""
MAX_SEGMENTS = 50
"""Most serial wire segments per winch in ``serial_lengths_m`` [-]."""
MAX_RATE_HZ = 1000.0
"""Highest sensor rate [Hz] (the model samples every input)."""
MIN_TIME_STEP_S = 1e-4
"""Smallest Newmark step [s] (a 1 h bag takes 3.6e7 steps at this one)."""
MIN_REEVING_TIME_STEP_S = 1e-5
"""Smallest sheave-chain sub-step [s] (the friction was tuned at 2 ms)."""
MAX_LENGTH_M = 1000.0
"""Longest crane dimension, wire segment or hoist length [m]."""
MAX_TIME_S = 3600.0
"""Longest alarm window, timeout or latch [s]."""

_T_HINT = " t (tonnes: is it in kg?)"
_LEN_HINT = " m"


def _length(lo_check: Check | None = None, hi: float = MAX_LENGTH_M) -> Any:
    return _rule(all_of(lo_check or positive, at_most(hi, _LEN_HINT)))


def _rule(check: Check | None = None, *, key_check: Check | None = None) -> Any:
    """Field carrying a range rule for its scalars (and for its mapping keys)."""
    return field(metadata={"check": check, "key_check": key_check})


# A cross-field rule yields (key path relative to the object, reason) pairs; the first wins.
Problems = Iterator[tuple[str, str]]


# --------------------------------------------------------------------------------------------
# Schema: one frozen dataclass per YAML section.
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True, slots=True)
class VesselConfig:
    """Vessel the cranes stand on."""

    name: str = _rule(non_empty)
    """Label of the vessel [-], e.g. ``thialf``; no physics depends on it."""
    mass_kg: float = _rule(all_of(positive, at_most(2e9, " kg (2 million t)")))
    """Displaced mass of the vessel [kg] (its motion is prescribed: only M_pp of eq. 5.5)."""
    radii_of_gyration_m: tuple[float, float, float] = _length(hi=500.0)
    """Radii of gyration about the x (roll), y (pitch), z (yaw) axes through the CoG [m]."""


@dataclass(frozen=True, slots=True)
class WireConfig:
    """Hoist wire rope, Thialf 6xK36WS IWRC (thesis 2.2, Table 2.1)."""

    diameter_m: float = _rule(all_of(positive, at_most(0.5, " m")))
    """Nominal rope diameter d [m]."""
    effective_area_m2: float = _rule(positive)
    """Net steel (metallic) cross-section A_eff [m^2]."""
    mass_per_length_kg_per_m: float = _rule(all_of(positive, at_most(1000.0, " kg/m")))
    """Mass per unit length in air [kg/m]."""
    ea_N: float = _rule(all_of(positive, at_most(1e11, " N")))
    """Linear axial stiffness E*A_eff [N] (eq. 2.4)."""
    log_decrement: float = _rule(interval(0.0, 1.0, hi_closed=True))
    """Logarithmic decrement delta of the axial vibration [-] (eq. 2.17-2.18, thesis 4.4)."""

    def _validate(self) -> Problems:
        circle_m2 = math.pi * self.diameter_m**2 / 4.0
        if self.effective_area_m2 >= circle_m2:
            yield (
                "effective_area_m2",
                f"must be below the full circle pi d^2/4 = {circle_m2:.4g} m^2 of "
                f"diameter_m {self.diameter_m!r}, got {self.effective_area_m2!r}",
            )


@dataclass(frozen=True, slots=True)
class ReevingConfig:
    """Hoist reeving of one crane (thesis 3.1.1, 4.2, 4.5)."""

    arrangement: Arrangement
    """Load-pin position [-]: ``thialf`` at the dead end, ``balder`` next to the winches."""
    falls: int = _rule(all_of(positive_multiple_of(4),
                              at_most(MAX_FALLS, " (4 x 40 parts per winch)")))
    """Parallel falls between main fall axle and block axle [-], 4 x parts per winch."""
    hoist_length_m: float = _length()
    """Boom tip (main fall axle) to main block at the start [m]."""
    boom_angle_rad: float = _rule(
        interval(0.0, math.pi / 2, hi_label="pi/2", hint=" (radians above the horizontal)")
    )
    """Boom angle above the horizontal at the start [rad]."""
    measuring_segment_m: float = _length()
    """Wire length from the main fall axle to the measuring sheave [m] (thesis 4.5)."""
    serial_lengths_m: dict[WinchName, tuple[float, ...]] = _length()
    """Per winch, the wire segments from drum to the main fall lead-in sheave, in order [m],
    without the boom-angle dependent segment (eq. 4.17), which follows the first entry."""
    boom_segment_offset_x_m: float = _rule(magnitude_at_most(MAX_LENGTH_M, _LEN_HINT))
    """Horizontal offset x_0 in the boom segment length of eq. 4.17 [m]."""
    boom_segment_offset_z_m: float = _rule(magnitude_at_most(MAX_LENGTH_M, _LEN_HINT))
    """Vertical offset z_0 in the boom segment length of eq. 4.17 [m]."""
    boom_segment_radius_m: float = _length()
    """Radius R in eq. 4.17: L2 = sqrt((x_0 + R cos a)^2 + (z_0 + R sin a)^2) [m]."""

    @property
    def winches(self) -> tuple[str, ...]:
        """Winch names of this reeving, in the order of ``serial_lengths_m`` [-]."""
        return tuple(self.serial_lengths_m)

    @property
    def parts_per_winch(self) -> int:
        """Parts of wire per winch [-]: ``falls / 4``."""
        return self.falls // 4

    def _validate(self) -> Problems:
        required = ARRANGEMENT_WINCHES[self.arrangement]
        for winch in required:
            if winch not in self.serial_lengths_m:
                yield (
                    f"serial_lengths_m.{winch}",
                    f"missing winch: arrangement {self.arrangement!r} needs "
                    f"{', '.join(required)}",
                )
        for winch, lengths in self.serial_lengths_m.items():
            if winch not in required:
                yield (
                    f"serial_lengths_m.{winch}",
                    f"arrangement {self.arrangement!r} has winches {', '.join(required)} only",
                )
            if not lengths:
                yield (f"serial_lengths_m.{winch}", "must list at least one segment length")
            elif len(lengths) > MAX_SEGMENTS:
                yield (f"serial_lengths_m.{winch}",
                       f"must list at most {MAX_SEGMENTS} segment lengths, got {len(lengths)}")


@dataclass(frozen=True, slots=True)
class SheaveConfig:
    """Sheave type used throughout the reeving (thesis 2.4, 4.3)."""

    radius_m: float = _rule(all_of(positive, at_most(10.0, " m")))
    """Pitch radius R of the sheave [m]."""
    inertia_kg_m2: float = _rule(all_of(positive, at_most(1e6, " kg m^2")))
    """Polar mass moment of inertia J about the axle [kg m^2] (eq. 4.1)."""
    friction_radius_m: float = _rule(positive)
    """Arm r of the axle friction torque M_fric = mu F_pin r [m] (eq. 2.23)."""

    def _validate(self) -> Problems:
        if self.friction_radius_m >= self.radius_m:
            yield (
                "friction_radius_m",
                f"must be smaller than radius_m {self.radius_m!r}, "
                f"got {self.friction_radius_m!r}",
            )


@dataclass(frozen=True, slots=True)
class PinsConfig:
    """The two load pins in the measuring sheaves (thesis 3.1-3.2)."""

    beta_rad: float = _rule(
        interval(0.0, math.pi / 2, lo_closed=True, hi_label="pi/2", hint=" (radians)")
    )
    """Half-angle between wire and pin measuring direction [rad] (eq. 3.1)."""
    plc_correction_factor: float = _rule(all_of(positive, at_most(10.0)))
    """Constant correction factor C_f applied by the PLC [-] (eq. 3.2)."""
    rate_hz: float = _rule(all_of(positive, at_most(MAX_RATE_HZ, " Hz")))
    """Sampling rate of each load pin [Hz]."""
    noise_std_N: float = _rule(all_of(non_negative, at_most(1e7, " N")))
    """Standard deviation of the white noise on each pin force [N]."""


@dataclass(frozen=True, slots=True)
class BoomConfig:
    """The crane boom in the vessel frame (multibody lift, thesis 5.2.2; REP-103 axes at the
    vessel CoG: x forward, y to port, z up). The boom angle is ``reeving.boom_angle_rad``."""

    hinge_m: tuple[float, float, float] = _rule(magnitude_at_most(MAX_LENGTH_M, _LEN_HINT))
    """Boom hinge (foot) position relative to the vessel CoG [m]."""
    slew_rad: float = _rule(
        interval(-2 * math.pi, 2 * math.pi, lo_closed=True, hi_closed=True, lo_label="-2 pi",
                 hi_label="2 pi", hint=" (radians from +x towards +y)")
    )
    """Horizontal direction of the boom, from +x (forward) counter-clockwise about +z [rad]."""
    length_m: float = _length(hi=500.0)
    """Hinge to boom tip (main fall axle) [m]."""
    mass_kg: float = _rule(all_of(positive, at_most(1e8, " kg")))
    """Mass of the boom [kg]."""
    cog_fraction: float = _rule(interval(0.0, 1.0))
    """Position of the boom's CoG from the hinge, as a fraction of its length [-]."""
    width_m: float = _length(hi=100.0)
    """Width/depth of the boom's section, for its rotational inertia [m]."""


@dataclass(frozen=True, slots=True)
class RiggingConfig:
    """Hook and slings of one crane (thesis App. A)."""

    hook_offset_m: float = _length(hi=100.0)
    """Hook (sling attachment) below the block centre (sheave axle) [m]."""
    sling_half_spread_m: tuple[float, float] = _length(hi=200.0)
    """Lift points at (+-sx, +-sy) around the hook in plan, global x and y [m]."""


@dataclass(frozen=True, slots=True)
class CraneConfig:
    """One crane: capacity, main block, reeving, sheaves, load pins, boom, rigging."""

    rated_capacity_t: float = _rule(all_of(positive, at_most(MAX_MASS_T, _T_HINT)))
    """Rated hoist capacity with this reeving [t] (1 t = 1000 kg)."""
    block_mass_kg: float = _rule(all_of(positive, at_most(5e6, " kg")))
    """Mass of the main block [kg]."""
    reeving: ReevingConfig
    """Hoist reeving of this crane."""
    sheave: SheaveConfig
    """Sheave type of this crane's reeving."""
    pins: PinsConfig
    """Load pins of this crane."""
    state_rate_hz: float = _rule(all_of(positive, at_most(MAX_RATE_HZ, " Hz")))
    """Publishing rate of the crane state (boom, hoist length, winches) [Hz]."""
    boom: BoomConfig
    """Boom geometry and mass (multibody lift)."""
    rigging: RiggingConfig
    """Hook offset and sling spread of this crane's rigging."""


@dataclass(frozen=True, slots=True)
class LoadConfig:
    """The lifted load, shared by all cranes."""

    mass_t: float = _rule(all_of(positive, at_most(MAX_MASS_T, _T_HINT)))
    """Mass of the lifted object [t]."""
    rigging_mass_t: float = _rule(all_of(non_negative, at_most(MAX_MASS_T, _T_HINT)))
    """Mass of slings, shackles and spreader [t]."""
    box_m: tuple[float, float, float] = _length(hi=500.0)
    """Sides of the uniform box along x, y, z whose inertia the load has [m]."""
    cog_offset_m: float = _rule(magnitude_at_most(MAX_LENGTH_M, _LEN_HINT))
    """Dual lift: CoG offset from the midpoint between the hooks, along the hook line towards
    the first crane [m] (0: equal split); ignored for a single lift (CoG under the hook)."""
    lift_point_height_m: float = _length(non_negative, hi=500.0)
    """Height of the lift points (sling ends on the load) above the load's CoG [m]."""
    sling_height_m: float = _length(hi=500.0)
    """Height of the hook above the lift points [m]."""
    sling_ea_N: float = _rule(all_of(positive, at_most(1e12, " N")))
    """Axial stiffness E*A of one sling or grommet [N] (k = EA / L, thesis App. A)."""


@dataclass(frozen=True, slots=True)
class MruConfig:
    """Motion reference unit of the vessel."""

    rate_hz: float = _rule(all_of(positive, at_most(MAX_RATE_HZ, " Hz")))
    """Output rate of the vessel motion [Hz]."""


@dataclass(frozen=True, slots=True)
class DynamicsConfig:
    """Time stepping and damping of the coupled lift model (thesis 5.1-5.4)."""

    time_step_s: float = _rule(all_of(interval(0.0, 0.05, hi_closed=True),
                                      at_least(MIN_TIME_STEP_S, " s")))
    """Newmark step of the multibody model and of the coupling [s]."""
    reeving_time_step_s: float = _rule(all_of(
        positive, at_least(MIN_REEVING_TIME_STEP_S, " s (the friction is tuned at 2 ms)")))
    """Largest internal step of the sheave-chain reeving within one coupling step [s]."""
    hoist_tangent_fraction: float = _rule(
        interval(0.7, 1.3, lo_closed=True, hi_closed=True,
                 hint=" (the explicit hoist correction needs k_t within ~30 % of k_eq)")
    )
    """Tangent hoist stiffness kept implicit, as a fraction of the reeving's k_eq [-]."""
    sling_damping_ratio: float = _rule(interval(0.0, 1.0, lo_closed=True))
    """Damping ratio of the block bouncing on its slings [-]."""
    boom_damping_ratio: float = _rule(interval(0.0, 1.0, lo_closed=True))
    """Damping ratio of the boom rotating on its boom wires (effect boom_flexibility) [-]."""
    pendulum_damping_ratio: float = _rule(interval(0.0, 1.0, lo_closed=True))
    """Damping ratio given to the pendulum (swing) modes by lateral dashpots [-]."""

    def _validate(self) -> Problems:
        if self.reeving_time_step_s > self.time_step_s:
            yield (
                "reeving_time_step_s",
                f"must not exceed time_step_s {self.time_step_s!r}, "
                f"got {self.reeving_time_step_s!r}",
            )


@dataclass(frozen=True, slots=True)
class SheaveFrictionConfig:
    """Stick-slip axle friction with exponential mu(v) (thesis 2.4, eq. 2.19-2.24)."""

    mu_kin: float = _rule(all_of(non_negative, at_most(1.0, " (a bearing's friction factor)")))
    """Kinetic friction factor mu_kin [-]."""
    mu_stat: float = _rule(all_of(non_negative, at_most(1.0, " (a bearing's friction factor)")))
    """Static friction factor mu_stat [-], not below mu_kin."""
    stribeck_lambda_s_per_m: float = _rule(all_of(positive, at_most(1e6, " s/m")))
    """Decay rate lambda of mu(v) with the wire speed over the sheave [s/m] (eq. 2.20)."""

    def _validate(self) -> Problems:
        if self.mu_kin > self.mu_stat:
            yield (
                "mu_kin",
                f"must not exceed mu_stat {self.mu_stat!r}, got {self.mu_kin!r}",
            )


@dataclass(frozen=True, slots=True)
class NonlinearWireStiffnessConfig:
    """Strain-dependent axial stiffness EA(eps) = c1 + c2 eps + c3 eps^2 (thesis eq. 2.5)."""

    ea_poly_N: tuple[float, float, float]
    """Coefficients (c1, c2, c3) of EA(eps) [N]; c1 is EA at zero strain."""

    def _validate(self) -> Problems:
        if self.ea_poly_N[0] <= 0:
            yield ("ea_poly_N[0]", f"EA at zero strain must be > 0, got {self.ea_poly_N[0]!r}")


@dataclass(frozen=True, slots=True)
class BlockRotationConfig:
    """Roll of the main block that loads the two pins in anti-phase (thesis 3.3.2, App. E)."""

    block_inertia_kg_m2: float = _rule(all_of(positive, at_most(1e9, " kg m^2")))
    """Roll mass moment of inertia of the main block [kg m^2]."""
    pin_lever_arm_m: float = _length(hi=20.0)
    """Offset of each equalizer's falls from the block centre [m]."""


@dataclass(frozen=True, slots=True)
class SensorDynamicsConfig:
    """Load-pin amplifier low-pass and transport delay."""

    time_constant_s: float = _rule(all_of(non_negative, at_most(60.0, " s")))
    """Time constant of the first-order low-pass [s] (0 = none)."""
    latency_s: float = _rule(all_of(non_negative, at_most(10.0, " s")))
    """Transport delay PLC -> network [s]."""


@dataclass(frozen=True, slots=True)
class PinCalibrationConfig:
    """A mis-calibrated load pin: F_meas = scale F + offset."""

    sensor_id: int = _rule(one_of(1, 2))
    """Which pin is off [-] (``LoadPin.sensor_id``, 1 or 2)."""
    scale: float = _rule(all_of(positive, at_most(10.0)))
    """Multiplicative error [-] (1.0 = calibrated)."""
    offset_N: float = _rule(magnitude_at_most(1e7, " N"))
    """Additive error [N]."""


@dataclass(frozen=True, slots=True)
class WireDampingConfig:
    """Wire damping off its nominal value (thesis 2.3, eq. 2.17-2.18)."""

    log_decrement_factor: float = _rule(positive)
    """Actual logarithmic decrement / ``wire.log_decrement`` [-] (1.0 = nominal)."""


@dataclass(frozen=True, slots=True)
class BoomFlexibilityConfig:
    """Elastic boom suspension through the luffing (boom) wire."""

    boom_wire_ea_N: float = _rule(all_of(positive, at_most(1e11, " N")))
    """Axial stiffness E*A of one part of the boom wire [N]."""
    boom_wire_length_m: float = _length(hi=1e5)
    """Installed length of the boom wire [m] (thesis Table 2.1)."""
    boom_wire_parts: int = _rule(all_of(positive, at_most(200)))
    """Parallel parts in the luffing reeving [-]."""
    boom_wire_arm_m: float = _length(hi=500.0)
    """Lever arm of the boom-wire line about the boom hinge [m]."""


@dataclass(frozen=True, slots=True)
class EffectsConfig:
    """Switchable model features: which ones run, and every one's parameters."""

    enabled: tuple[EffectName, ...]
    """Effects the model runs with [-], names from :data:`EFFECT_NAMES`, no duplicates."""
    sheave_friction: SheaveFrictionConfig
    """Parameters of ``sheave_friction``."""
    nonlinear_wire_stiffness: NonlinearWireStiffnessConfig
    """Parameters of ``nonlinear_wire_stiffness``."""
    block_rotation: BlockRotationConfig
    """Parameters of ``block_rotation``."""
    sensor_dynamics: SensorDynamicsConfig
    """Parameters of ``sensor_dynamics``."""
    pin_calibration: PinCalibrationConfig
    """Parameters of ``pin_calibration``."""
    wire_damping: WireDampingConfig
    """Parameters of ``wire_damping``."""
    boom_flexibility: BoomFlexibilityConfig
    """Parameters of ``boom_flexibility``."""

    def is_enabled(self, name: str) -> bool:
        """Return whether effect ``name`` (one of :data:`EFFECT_NAMES`) is enabled."""
        if name not in EFFECT_NAMES:
            raise ValueError(f"unknown effect {name!r}; known: {', '.join(EFFECT_NAMES)}")
        return name in self.enabled

    def _validate(self) -> Problems:
        seen: set[str] = set()
        for i, name in enumerate(self.enabled):
            if name in seen:
                yield (f"enabled[{i}]", f"duplicate effect {name!r}")
            seen.add(name)


@dataclass(frozen=True, slots=True)
class AlarmsConfig:
    """Alarm thresholds (codes in ``HookLoadAlarm.msg``)."""

    overload_fraction: float = _rule(interval(0.0, 2.0, hi_closed=True))
    """OVERLOAD above this fraction of the rated capacity [-]."""
    overload_clear_fraction: float = _rule(positive)
    """OVERLOAD clears below this fraction of the rated capacity [-] (hysteresis)."""
    daf_design: float = _rule(interval(1.0, 3.0, hi_closed=True))
    """DAF_EXCEEDED above this dynamic amplification factor [-]."""
    daf_window_s: float = _rule(all_of(positive, at_most(MAX_TIME_S, " s")))
    """Window over which the dynamic amplification factor is taken [s]."""
    slack_min_tension_N: float = _rule(all_of(non_negative, at_most(1e7, " N")))
    """SLACK_WIRE when a fall's tension is below this [N]."""
    sensor_disagree_fraction: float = _rule(interval(0.0, 1.0))
    """SENSOR_DISAGREE margin beyond the modelled pin difference, fraction of static load [-]."""
    sensor_stale_timeout_s: float = _rule(all_of(positive, at_most(MAX_TIME_S, " s")))
    """SENSOR_STALE when an input is older than this [s]."""
    divergence_sigma: float = _rule(all_of(positive, at_most(1000.0)))
    """MODEL_DIVERGENCE when |residual| exceeds this many standard deviations [-]..."""
    divergence_time_s: float = _rule(all_of(positive, at_most(MAX_TIME_S, " s")))
    """... for at least this long [s]."""
    latch_time_s: float = _rule(all_of(non_negative, at_most(MAX_TIME_S, " s")))
    """Minimum time an alarm stays raised [s]."""

    def _validate(self) -> Problems:
        if self.overload_clear_fraction >= self.overload_fraction:
            yield (
                "overload_clear_fraction",
                f"must be below overload_fraction {self.overload_fraction!r}, "
                f"got {self.overload_clear_fraction!r}",
            )


@dataclass(frozen=True, slots=True)
class Config:
    """The whole configuration (``config/thialf_dual_4x20.yaml``)."""

    gravity_m_per_s2: float = _rule(interval(9.7, 9.9, hint=" (Earth's surface)"))
    """Acceleration of gravity g [m/s^2]."""
    vessel: VesselConfig
    """The vessel."""
    wire: WireConfig
    """The hoist wire (all cranes)."""
    cranes: dict[str, CraneConfig] = _rule(key_check=lowercase_identifier)
    """Cranes by name (lowercase identifiers, used in topics ``/crane/<name>/...``)."""
    load: LoadConfig
    """The lifted load."""
    mru: MruConfig
    """The motion reference unit."""
    dynamics: DynamicsConfig
    """Time stepping and damping of the coupled lift model."""
    effects: EffectsConfig
    """Switchable model features."""
    alarms: AlarmsConfig
    """Alarm thresholds."""

    def _validate(self) -> Problems:
        if not self.cranes:
            yield ("cranes", "must name at least one crane")
        capacity = sum(c.rated_capacity_t for c in self.cranes.values())
        suspended = self.load.mass_t + self.load.rigging_mass_t
        if suspended > 2.0 * capacity:
            yield (
                "load.mass_t",
                f"load and rigging {suspended:g} t exceed twice the cranes' rated capacity "
                f"together ({capacity:g} t; tonnes: is it in kg?)",
            )
        factor = self.effects.wire_damping.log_decrement_factor
        delta = self.wire.log_decrement * factor
        if delta > 1.0:
            yield (
                "effects.wire_damping.log_decrement_factor",
                f"must keep wire.log_decrement x factor <= 1, got "
                f"{self.wire.log_decrement!r} x {factor!r} = {delta:.4g}",
            )
        rates = {"mru.rate_hz": self.mru.rate_hz}
        for name, crane in self.cranes.items():
            rates[f"cranes.{name}.pins.rate_hz"] = crane.pins.rate_hz
            rates[f"cranes.{name}.state_rate_hz"] = crane.state_rate_hz
        slowest = min(rates, key=rates.__getitem__)
        period_s = 1.0 / rates[slowest]
        if self.alarms.sensor_stale_timeout_s <= period_s:
            yield (
                "alarms.sensor_stale_timeout_s",
                f"must exceed the sample period {period_s:.4g} s of {slowest}, "
                f"got {self.alarms.sensor_stale_timeout_s!r}",
            )


# --------------------------------------------------------------------------------------------
# Generic loader: walks the mapping along the dataclass field types.
# --------------------------------------------------------------------------------------------


class _Invalid(Exception):
    """A problem at a key path (internal; turned into a ConfigError with the file name)."""

    def __init__(self, path: str, reason: str) -> None:
        super().__init__(path, reason)
        self.path = path
        self.reason = reason


def _join(path: str, key: object) -> str:
    return f"{path}.{key}" if path else str(key)


def _describe(value: object) -> str:
    """Short description of a YAML value for messages, e.g. ``str '2e8'``."""
    if value is None:
        return "null (empty value)"
    if isinstance(value, bool):
        return f"bool {value}"
    if isinstance(value, Mapping):
        return "a mapping"
    if isinstance(value, (list, tuple)):
        return "a list"
    text = repr(value)
    if len(text) > 40:
        text = text[:37] + "..."
    return f"{type(value).__name__} {text}"


def _suggest(word: str, candidates: Iterable[str]) -> str:
    """`` (did you mean 'x'?)`` for the closest candidate, or the list of candidates."""
    candidates = list(candidates)
    close = difflib.get_close_matches(word, candidates, n=1, cutoff=0.6)
    if close:
        return f" (did you mean {close[0]!r}?)"
    return f" (known: {', '.join(candidates)})"


def _convert(tp: Any, value: Any, path: str, check: Check | None, key_check: Check | None) -> Any:
    """Convert YAML ``value`` to type ``tp`` at ``path``, applying ``check`` to its scalars."""
    origin = get_origin(tp)
    if isinstance(tp, type) and dataclasses.is_dataclass(tp):
        return _build(tp, value, path)
    if origin is Literal:
        return _checked(_convert_literal(tp, value, path), path, check)
    if origin is tuple:
        args = get_args(tp)
        if not isinstance(value, (list, tuple)):
            raise _Invalid(path, f"must be a list, got {_describe(value)}")
        if len(args) == 2 and args[1] is Ellipsis:
            item_types = [args[0]] * len(value)
        else:
            if len(value) != len(args):
                raise _Invalid(path, f"must be a list of {len(args)} values, got {len(value)}")
            item_types = list(args)
        return tuple(
            _convert(t, v, f"{path}[{i}]", check, None)
            for i, (t, v) in enumerate(zip(item_types, value))
        )
    if origin is dict:
        key_type, value_type = get_args(tp)
        if not isinstance(value, Mapping):
            raise _Invalid(path, f"must be a mapping, got {_describe(value)}")
        out = {}
        for key, item in value.items():
            key_path = _join(path, key)
            if get_origin(key_type) is Literal:
                key = _convert_literal(key_type, key, key_path, what="key")
            elif not isinstance(key, str):
                raise _Invalid(key_path, f"key must be a string, got {_describe(key)}")
            if key_check is not None:
                _checked(key, key_path, key_check)
            out[key] = _convert(value_type, item, key_path, check, None)
        return out
    if tp is float:
        return _checked(_convert_float(value, path), path, check)
    if tp is int:
        if isinstance(value, bool) or not isinstance(value, numbers.Integral):
            raise _Invalid(path, f"must be an integer, got {_describe(value)}")
        return _checked(int(value), path, check)
    if tp is str:
        if not isinstance(value, str):
            raise _Invalid(path, f"must be a string, got {_describe(value)}")
        return _checked(value, path, check)
    raise TypeError(f"config schema: unsupported field type {tp!r} at {path}")


def _checked(value: Any, path: str, check: Check | None) -> Any:
    if check is not None:
        reason = check(value)
        if reason is not None:
            raise _Invalid(path, reason)
    return value


def _convert_float(value: Any, path: str) -> float:
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        hint = ""
        if isinstance(value, str):
            try:
                float(value)
            except ValueError:
                pass
            else:
                hint = " (a number written as text)"
        raise _Invalid(path, f"must be a number, got {_describe(value)}{hint}")
    try:
        number = float(value)
    except OverflowError:
        number = math.inf
    if not math.isfinite(number):
        raise _Invalid(path, f"must be finite, got {number!r}")
    return number


def _convert_literal(tp: Any, value: Any, path: str, what: str = "") -> Any:
    allowed = get_args(tp)
    for option in allowed:
        if type(value) is type(option) and value == option:
            return option
    if isinstance(value, str) and all(isinstance(a, str) for a in allowed):
        close = difflib.get_close_matches(value, allowed, n=1, cutoff=0.6)
        hint = f" (did you mean {close[0]!r}?)" if close else ""
    else:
        hint = ""
    options = ", ".join(map(repr, allowed))
    prefix = f"{what} must" if what else "must"
    raise _Invalid(path, f"{prefix} be one of {options}, got {_describe(value)}{hint}")


def _build(cls: type, data: Any, path: str) -> Any:
    """Build dataclass ``cls`` from mapping ``data``: keys, types, rules, cross-field rules."""
    if not isinstance(data, Mapping):
        raise _Invalid(path, f"must be a mapping of keys, got {_describe(data)}")
    hints = get_type_hints(cls)
    fields = dataclasses.fields(cls)
    names = [f.name for f in fields]
    for key in data:
        if key not in names:
            raise _Invalid(_join(path, key), "unknown key" + _suggest(str(key), names))
    for f in fields:
        if f.name not in data:
            raise _Invalid(_join(path, f.name), "missing key")
    kwargs = {
        f.name: _convert(
            hints[f.name],
            data[f.name],
            _join(path, f.name),
            f.metadata.get("check"),
            f.metadata.get("key_check"),
        )
        for f in fields
    }
    obj = cls(**kwargs)
    validate = getattr(obj, "_validate", None)
    if validate is not None:
        for sub, reason in validate():
            raise _Invalid(_join(path, sub), reason)
    return obj


def _one_line(text: str) -> str:
    return " ".join(str(text).split())


def _error(source: str, path: str, reason: str) -> ConfigError:
    where = f"{source}: {path}: " if path else f"{source}: "
    return ConfigError(_one_line(where + reason))


def config_from_dict(data: Mapping[str, Any], source: str = "<dict>") -> Config:
    """Build and validate a :class:`Config` from a mapping shaped like the YAML file.

    Parameters
    ----------
    data : mapping
        Nested mappings/lists/scalars as ``yaml.safe_load`` returns them (tuples are accepted
        for lists).
    source : str
        Name of the origin (file name) that starts every error message.

    Raises
    ------
    ConfigError
        One line ``"<source>: <key.path>: <reason>"`` for the first problem found.
    """
    if not isinstance(data, Mapping):
        raise _error(source, "", f"top level must be a mapping of sections, got {_describe(data)}")
    try:
        return _build(Config, data, "")
    except _Invalid as err:
        raise _error(source, err.path, err.reason) from None


class _StrictSafeLoader(yaml.SafeLoader):
    """PyYAML's SafeLoader that rejects duplicate keys and reads YAML 1.2 floats.

    YAML 1.1 (PyYAML) needs a dot and a signed exponent for a float: ``2.0e8`` and ``2e8``
    would be strings there. The extra resolver reads them as floats, as YAML 1.2 does.
    """


_StrictSafeLoader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(
        r"""^(?:[-+]?[0-9][0-9_]*(?:\.[0-9_]*)?[eE][-+]?[0-9]+
            |[-+]?\.[0-9][0-9_]*[eE][-+]?[0-9]+)$""",
        re.X,
    ),
    list("-+0123456789."),
)


def _construct_mapping_no_duplicates(loader: yaml.SafeLoader, node: yaml.MappingNode) -> Any:
    seen: set[Any] = set()
    for key_node, _ in node.value:
        if key_node.tag == "tag:yaml.org,2002:merge":
            continue
        key = loader.construct_object(key_node, deep=True)
        try:
            duplicate = key in seen
        except TypeError:
            continue  # unhashable key: construct_mapping reports it
        if duplicate:
            raise yaml.constructor.ConstructorError(
                "while constructing a mapping",
                node.start_mark,
                f"found duplicate key {key!r}",
                key_node.start_mark,
            )
        seen.add(key)
    return loader.construct_mapping(node, deep=True)


_StrictSafeLoader.add_constructor(
    yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, _construct_mapping_no_duplicates
)


def _yaml_error(source: str, err: yaml.YAMLError) -> ConfigError:
    if isinstance(err, yaml.MarkedYAMLError):
        mark = err.problem_mark or err.context_mark
        where = f"line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        what = err.problem or err.context or "syntax error"
        context = f" ({err.context})" if err.problem and err.context else ""
        return _error(source, where, f"invalid YAML: {what}{context}")
    return _error(source, "", f"invalid YAML: {err}")


def load_config(path: str | os.PathLike[str] | None = None) -> Config:
    """Read and validate a configuration file.

    Parameters
    ----------
    path : str or path-like, optional
        The YAML file; :func:`default_config_path` when omitted.

    Returns
    -------
    Config
        The validated configuration (SI units except the ``_t`` keys, in tonnes).

    Raises
    ------
    ConfigError
        One line: unreadable file, YAML syntax error (with line and column), or the first
        invalid key as ``"<file>: <key.path>: <reason>"``.
    """
    file = default_config_path() if path is None else pathlib.Path(path)
    source = str(file)
    try:
        text = file.read_text(encoding="utf-8")
    except OSError as err:
        raise _error(source, "", f"cannot read config file: {err.strerror or err}") from None
    except UnicodeDecodeError as err:
        reason = f"cannot read config file: not UTF-8 text ({err.reason})"
        raise _error(source, "", reason) from None
    try:
        data = yaml.load(text, Loader=_StrictSafeLoader)  # noqa: S506 (a SafeLoader subclass)
    except yaml.YAMLError as err:
        raise _yaml_error(source, err) from None
    if data is None:
        raise _error(source, "", "top level must be a mapping of sections, got an empty document")
    return config_from_dict(data, source)


def config_to_dict(cfg: Any) -> Any:
    """Return ``cfg`` (a :class:`Config` or any part of it) as plain dicts, lists and scalars.

    The result is what the YAML file holds: ``config_from_dict(config_to_dict(cfg)) == cfg``
    and ``yaml.safe_dump`` can write it.
    """
    if dataclasses.is_dataclass(cfg) and not isinstance(cfg, type):
        return {f.name: config_to_dict(getattr(cfg, f.name)) for f in dataclasses.fields(cfg)}
    if isinstance(cfg, Mapping):
        return {key: config_to_dict(value) for key, value in cfg.items()}
    if isinstance(cfg, (list, tuple)):
        return [config_to_dict(value) for value in cfg]
    return cfg


def replace_effects(cfg: Config, enabled: Iterable[str], source: str = "<effects>") -> Config:
    """Return a copy of ``cfg`` with ``effects.enabled`` replaced by ``enabled``.

    Raises
    ------
    ConfigError
        ``"<source>: effects.enabled[i]: ..."`` for an unknown or duplicate effect name.
    """
    data = config_to_dict(cfg)
    data["effects"]["enabled"] = enabled if isinstance(enabled, str) else list(enabled)
    return config_from_dict(data, source)


def _candidate_config_dirs() -> list[pathlib.Path]:
    """Folders searched for the default config, in order."""
    repo = pathlib.Path(__file__).resolve().parents[2]
    dirs = [repo / "config", pathlib.Path(sys.prefix) / "share" / "hoist_estimator" / "config"]
    for prefix in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep):
        if prefix:
            dirs.append(pathlib.Path(prefix) / "share" / "hoist_estimator" / "config")
    return dirs


def default_config_path() -> pathlib.Path:
    """Return the path of ``thialf_dual_4x20.yaml``.

    Searched in order: ``<repo>/config/`` next to the source tree, then
    ``<sys.prefix>/share/hoist_estimator/config/``, then
    ``share/hoist_estimator/config/`` under each ``$AMENT_PREFIX_PATH`` entry.

    Raises
    ------
    ConfigError
        When none of them holds the file (the message lists the folders searched).
    """
    dirs = _candidate_config_dirs()
    for folder in dirs:
        candidate = folder / DEFAULT_CONFIG_NAME
        if candidate.is_file():
            return candidate
    raise ConfigError(
        f"{DEFAULT_CONFIG_NAME}: default config not found in " + ", ".join(map(str, dirs))
    )
