"""Tests of hoist_estimator.io.config: the default file, the schema's rules, the error messages."""
from __future__ import annotations

import ast
import copy
import dataclasses
import inspect
import math
import os
import pathlib
import re
import subprocess
import sys

import pytest
import yaml

from hoist_estimator.errors import ConfigError
from hoist_estimator.io import config as config_module
from hoist_estimator.io.config import (
    EFFECT_NAMES,
    Config,
    EffectsConfig,
    config_from_dict,
    config_to_dict,
    default_config_path,
    load_config,
    replace_effects,
)

DELETE = object()


@pytest.fixture(scope="module")
def default_cfg() -> Config:
    return load_config(default_config_path())


@pytest.fixture()
def default_dict(default_cfg: Config) -> dict:
    return copy.deepcopy(config_to_dict(default_cfg))


def _tokens(path: str) -> list[str | int]:
    """``"a.b[1].c"`` -> ``["a", "b", 1, "c"]``."""
    out: list[str | int] = []
    for part in path.split("."):
        name, *indices = re.split(r"\[(\d+)\]", part)
        if name:
            out.append(name)
        out.extend(int(i) for i in indices if i)
    return out


def _mutate(data: dict, path: str, value: object) -> None:
    *parents, last = _tokens(path)
    node = data
    for token in parents:
        node = node[token]
    if value is DELETE:
        del node[last]
    else:
        node[last] = value


def _write(tmp_path: pathlib.Path, data: object, name: str = "bad.yaml") -> pathlib.Path:
    file = tmp_path / name
    file.write_text(yaml.safe_dump(data, sort_keys=False), encoding="utf-8")
    return file


def _assert_one_line_error(err: ConfigError, source: str, path: str, fragment: str) -> None:
    message = str(err)
    assert "\n" not in message, message
    assert message.startswith(f"{source}: "), message
    if path:
        assert f"{source}: {path}: " in message, message
    assert fragment in message, message


def test_default_config_loads_with_expected_values(default_cfg: Config) -> None:
    cfg = default_cfg
    assert list(cfg.cranes) == ["ps", "sb"]
    assert cfg.gravity_m_per_s2 == 9.81
    assert cfg.vessel.name == "thialf"
    # Thesis Table 2.1 and 2.2 numbers; 2.0e8 is read as a float although YAML 1.1 would not.
    assert cfg.wire.diameter_m == 0.0617
    assert cfg.wire.effective_area_m2 == pytest.approx(1.939e-3)
    assert cfg.wire.ea_N == 2.0e8 and isinstance(cfg.wire.ea_N, float)
    assert cfg.wire.log_decrement == 0.1
    for crane in cfg.cranes.values():
        assert crane.reeving.arrangement == "thialf"
        assert crane.reeving.falls == 80 and isinstance(crane.reeving.falls, int)
        assert crane.reeving.parts_per_winch == 20
        assert crane.reeving.winches == ("LF", "RF", "LR", "RR")
        assert crane.reeving.serial_lengths_m["LF"] == (27.5, 28.8, 20.5)
        assert crane.reeving.measuring_segment_m == 12.8
        assert crane.rated_capacity_t == 7100.0 and isinstance(crane.rated_capacity_t, float)
        assert crane.block_mass_kg == 236000.0
        assert crane.sheave.friction_radius_m < crane.sheave.radius_m
    assert cfg.effects.enabled == ("sheave_friction",)
    assert cfg.effects.is_enabled("sheave_friction")
    assert not cfg.effects.is_enabled("block_rotation")
    assert cfg.effects.sheave_friction.mu_kin == 0.261
    assert cfg.effects.sheave_friction.mu_stat == 0.524
    assert cfg.effects.sheave_friction.stribeck_lambda_s_per_m == 1000.0
    assert cfg.effects.nonlinear_wire_stiffness.ea_poly_N == (1.2e8, 3.2e10, -3.2e12)
    assert cfg.effects.boom_flexibility.boom_wire_parts == 24
    assert cfg.alarms.daf_design == 1.10
    # lift geometry and dynamics of the coupled model
    assert cfg.vessel.radii_of_gyration_m == (30.0, 60.0, 62.0)
    ps, sb = cfg.cranes["ps"], cfg.cranes["sb"]
    assert ps.boom.hinge_m == (-80.0, 30.0, 30.0) and sb.boom.hinge_m == (-80.0, -30.0, 30.0)
    assert ps.boom.slew_rad + sb.boom.slew_rad == pytest.approx(2 * math.pi)  # mirrored
    # the tips 30 m apart across the centre line (boom 130 m at 60 deg: 65 m horizontal)
    radius = ps.boom.length_m * math.cos(ps.reeving.boom_angle_rad)
    tip_y = ps.boom.hinge_m[1] + radius * math.sin(ps.boom.slew_rad)
    assert tip_y == pytest.approx(15.0, abs=0.01)
    assert ps.rigging.sling_half_spread_m == (12.0, 5.0)
    assert cfg.load.box_m == (30.0, 40.0, 20.0) and cfg.load.cog_offset_m == 0.0
    assert cfg.dynamics.time_step_s == 0.01 and cfg.dynamics.reeving_time_step_s == 0.002
    assert cfg.effects.boom_flexibility.boom_wire_arm_m == 55.0


def test_default_config_path_is_the_repo_file() -> None:
    path = default_config_path()
    assert path.name == "thialf_dual_4x20.yaml"
    repo = pathlib.Path(config_module.__file__).resolve().parents[2]
    assert path == repo / "config" / "thialf_dual_4x20.yaml"
    assert load_config() == load_config(path)


def test_default_config_search_order(monkeypatch: pytest.MonkeyPatch, tmp_path) -> None:
    ament = [tmp_path / "a", tmp_path / "b"]
    monkeypatch.setenv("AMENT_PREFIX_PATH", os.pathsep.join(map(str, ament)))
    dirs = config_module._candidate_config_dirs()
    share = pathlib.Path("share", "hoist_estimator", "config")
    assert dirs[0] == pathlib.Path(config_module.__file__).resolve().parents[2] / "config"
    assert dirs[1:] == [pathlib.Path(sys.prefix) / share, ament[0] / share, ament[1] / share]


def test_effect_names_are_the_stable_names_and_have_a_section() -> None:
    assert EFFECT_NAMES == (
        "sheave_friction",
        "nonlinear_wire_stiffness",
        "block_rotation",
        "sensor_dynamics",
        "pin_calibration",
        "wire_damping",
        "boom_flexibility",
    )
    sections = [f.name for f in dataclasses.fields(EffectsConfig) if f.name != "enabled"]
    assert tuple(sections) == EFFECT_NAMES


def test_config_is_frozen(default_cfg: Config) -> None:
    with pytest.raises(dataclasses.FrozenInstanceError):
        default_cfg.cranes["ps"].reeving.falls = 56  # type: ignore[misc]


def test_every_schema_field_has_a_docstring() -> None:
    tree = ast.parse(inspect.getsource(config_module))
    classes = [n for n in tree.body if isinstance(n, ast.ClassDef) and n.name.endswith("Config")]
    assert len(classes) == 21
    for cls in classes:
        assert ast.get_docstring(cls), cls.name
        body = cls.body
        for i, node in enumerate(body):
            if isinstance(node, ast.AnnAssign):
                following = body[i + 1] if i + 1 < len(body) else None
                assert isinstance(following, ast.Expr) and isinstance(
                    following.value, ast.Constant
                ), f"{cls.name}.{node.target.id} has no docstring"


def test_yaml_round_trip(default_cfg: Config, tmp_path: pathlib.Path) -> None:
    as_dict = config_to_dict(default_cfg)
    raw = yaml.load(
        default_config_path().read_text(encoding="utf-8"),
        Loader=config_module._StrictSafeLoader,
    )
    assert as_dict == raw
    assert config_from_dict(as_dict) == default_cfg
    assert load_config(_write(tmp_path, as_dict, "round.yaml")) == default_cfg


def test_yaml12_floats_and_valid_edge_values(default_dict: dict, tmp_path) -> None:
    text = yaml.safe_dump(default_dict, sort_keys=False)
    text = text.replace("ea_N: 200000000.0", "ea_N: 2e8")
    assert "ea_N: 2e8" in text
    file = tmp_path / "edge.yaml"
    file.write_text(text, encoding="utf-8")
    assert load_config(file).wire.ea_N == 2.0e8
    # Boundary values that are physical: beta 0, mu_kin == mu_stat, no rigging, no noise,
    # the balder arrangement with its two winches.
    _mutate(default_dict, "cranes.ps.pins.beta_rad", 0.0)
    _mutate(default_dict, "effects.sheave_friction.mu_kin", 0.524)
    _mutate(default_dict, "load.rigging_mass_t", 0)
    _mutate(default_dict, "cranes.sb.pins.noise_std_N", 0.0)
    _mutate(default_dict, "cranes.sb.reeving.arrangement", "balder")
    _mutate(default_dict, "cranes.sb.reeving.serial_lengths_m.LR", DELETE)
    _mutate(default_dict, "cranes.sb.reeving.serial_lengths_m.RR", DELETE)
    _mutate(default_dict, "effects.enabled", [])
    cfg = config_from_dict(default_dict)
    assert cfg.cranes["sb"].reeving.winches == ("LF", "RF")
    assert cfg.effects.enabled == ()


def _rename_crane(data: dict, old: str, new: object) -> None:
    data["cranes"] = {(new if k == old else k): v for k, v in data["cranes"].items()}


# (id, key path to mutate, new value or DELETE or a callable(data), expected error key path,
#  fragment of the reason)
BAD_CASES = [
    ("unknown_key", "cranes.ps.reeving.fals", 80, None, "unknown key (did you mean 'falls'?)"),
    ("missing_key", "wire.ea_N", DELETE, None, "missing key"),
    ("missing_section", "alarms", DELETE, None, "missing key"),
    ("str_for_float", "wire.diameter_m", "thick", None, "must be a number, got str 'thick'"),
    ("quoted_number", "wire.ea_N", "2.0e+8", None, "number written as text"),
    ("float_for_int", "cranes.ps.reeving.falls", 80.0, None, "must be an integer, got float"),
    ("list_for_mapping", "vessel", ["thialf"], None, "must be a mapping"),
    ("mapping_for_list", "effects.enabled", {"a": 1}, None, "must be a list"),
    ("null_value", "mru.rate_hz", None, None, "got null"),
    ("bool_for_float", "load.mass_t", True, None, "must be a number, got bool True"),
    ("bool_for_int", "effects.boom_flexibility.boom_wire_parts", True, None, "integer"),
    ("number_for_str", "vessel.name", 5, None, "must be a string"),
    ("empty_name", "vessel.name", " ", None, "must not be empty"),
    ("nan", "wire.ea_N", math.nan, None, "must be finite, got nan"),
    ("inf", "cranes.sb.pins.rate_hz", math.inf, None, "must be finite, got inf"),
    ("negative_mass", "cranes.sb.block_mass_kg", -1.0, None, "must be > 0, got -1.0"),
    ("zero_capacity", "cranes.ps.rated_capacity_t", 0, None, "must be > 0"),
    ("zero_length", "cranes.ps.reeving.hoist_length_m", 0.0, None, "must be > 0"),
    ("zero_stiffness", "wire.ea_N", 0.0, None, "must be > 0"),
    ("negative_radius", "cranes.ps.sheave.radius_m", -0.85, None, "must be > 0"),
    ("zero_inertia", "cranes.ps.sheave.inertia_kg_m2", 0.0, None, "must be > 0"),
    ("zero_rate", "cranes.ps.pins.rate_hz", 0.0, None, "must be > 0"),
    ("negative_state_rate", "cranes.sb.state_rate_hz", -10.0, None, "must be > 0"),
    ("negative_noise", "cranes.ps.pins.noise_std_N", -1.0, None, "must be >= 0"),
    ("negative_rigging", "load.rigging_mass_t", -1.0, None, "must be >= 0"),
    ("mu_kin_above_mu_stat", "effects.sheave_friction.mu_kin", 0.6, None, "mu_stat 0.524"),
    ("negative_mu", "effects.sheave_friction.mu_stat", -0.1, None, "must be >= 0"),
    ("lambda_zero", "effects.sheave_friction.stribeck_lambda_s_per_m", 0.0, None, "> 0"),
    ("log_decrement_zero", "wire.log_decrement", 0.0, None, "must be in (0, 1]"),
    ("log_decrement_above_1", "wire.log_decrement", 1.5, None, "must be in (0, 1]"),
    ("falls_not_multiple_of_4", "cranes.ps.reeving.falls", 78, None, "multiple of 4, got 78"),
    ("falls_zero", "cranes.sb.reeving.falls", 0, None, "positive multiple of 4, got 0"),
    ("boom_angle_zero", "cranes.ps.reeving.boom_angle_rad", 0.0, None, "(0, pi/2)"),
    ("boom_angle_vertical", "cranes.ps.reeving.boom_angle_rad", math.pi / 2, None, "pi/2"),
    ("boom_angle_degrees", "cranes.ps.reeving.boom_angle_rad", 60, None, "radians"),
    ("friction_radius", "cranes.ps.sheave.friction_radius_m", 0.85, None, "radius_m 0.85"),
    ("beta_right_angle", "cranes.sb.pins.beta_rad", math.pi / 2, None, "[0, pi/2)"),
    ("beta_negative", "cranes.sb.pins.beta_rad", -0.1, None, "[0, pi/2)"),
    ("plc_factor_zero", "cranes.ps.pins.plc_correction_factor", 0.0, None, "must be > 0"),
    (
        "unknown_effect",
        "effects.enabled",
        ["sheave_friction", "boom_flex"],
        "effects.enabled[1]",
        "(did you mean 'boom_flexibility'?)",
    ),
    (
        "duplicate_effect",
        "effects.enabled",
        ["sheave_friction", "block_rotation", "sheave_friction"],
        "effects.enabled[2]",
        "duplicate effect 'sheave_friction'",
    ),
    ("overload_clear", "alarms.overload_clear_fraction", 1.0, None, "below overload_fraction"),
    ("overload_zero", "alarms.overload_fraction", 0.0, None, "must be in (0, 2]"),
    ("daf_design_1", "alarms.daf_design", 1.0, None, "must be in (1, 3]"),
    ("disagree_fraction", "alarms.sensor_disagree_fraction", 1.0, None, "must be in (0, 1)"),
    ("stale_timeout", "alarms.sensor_stale_timeout_s", 0.05, None, "sample period 0.1 s"),
    ("gravity", "gravity_m_per_s2", 98.1, None, "must be in (9.7, 9.9)"),
    ("empty_cranes", "cranes", {}, None, "at least one crane"),
    ("crane_uppercase", lambda d: _rename_crane(d, "sb", "SB"), None, "cranes.SB", "lowercase"),
    ("crane_space", lambda d: _rename_crane(d, "sb", "s b"), None, "cranes.s b", "identifier"),
    ("crane_int_key", lambda d: _rename_crane(d, "sb", 1), None, "cranes.1", "must be a string"),
    (
        "bad_winch_name",
        "cranes.ps.reeving.serial_lengths_m.XX",
        [1.0],
        None,
        "key must be one of 'LF', 'RF', 'LR', 'RR', got str 'XX'",
    ),
    ("empty_lengths", "cranes.ps.reeving.serial_lengths_m.LF", [], None, "at least one"),
    ("negative_length", "cranes.ps.reeving.serial_lengths_m.LF[1]", -28.8, None, "> 0"),
    ("lengths_not_list", "cranes.ps.reeving.serial_lengths_m.RF", 31.0, None, "must be a list"),
    ("thialf_missing_winch", "cranes.sb.reeving.serial_lengths_m.RR", DELETE, None, "LR, RR"),
    (
        "balder_extra_winch",
        "cranes.sb.reeving.arrangement",
        "balder",
        "cranes.sb.reeving.serial_lengths_m.LR",
        "has winches LF, RF only",
    ),
    ("arrangement", "cranes.ps.reeving.arrangement", "thailf", None, "did you mean 'thialf'"),
    ("sensor_id", "effects.pin_calibration.sensor_id", 3, None, "must be one of 1, 2, got 3"),
    ("pin_scale", "effects.pin_calibration.scale", 0.0, None, "must be > 0"),
    ("ea_poly_len", "effects.nonlinear_wire_stiffness.ea_poly_N", [1.0e8, 1.0], None, "3 values"),
    ("ea_poly_c1", "effects.nonlinear_wire_stiffness.ea_poly_N[0]", -1.0e8, None, "zero strain"),
    ("area_above_circle", "wire.effective_area_m2", 3.0e-3, None, "full circle"),
    ("damping_factor", "effects.wire_damping.log_decrement_factor", 20.0, None, "0.1 x 20.0 = 2"),
    ("boom_parts", "effects.boom_flexibility.boom_wire_parts", 0, None, "must be > 0"),
    ("time_constant", "effects.sensor_dynamics.time_constant_s", -0.5, None, "must be >= 0"),
    ("latch_time", "alarms.latch_time_s", -1.0, None, "must be >= 0"),
    # lift geometry and dynamics: one or more bad values per new section
    ("vessel_mass", "vessel.mass_kg", 0.0, None, "must be > 0"),
    ("vessel_gyration", "vessel.radii_of_gyration_m[1]", -60.0, None, "must be > 0"),
    ("vessel_gyration_len", "vessel.radii_of_gyration_m", [30.0, 60.0], None, "3 values"),
    ("boom_hinge_len", "cranes.ps.boom.hinge_m", [1.0, 2.0], None, "3 values"),
    ("boom_slew_degrees", "cranes.ps.boom.slew_rad", 193.3, None, "radians from +x"),
    ("boom_length", "cranes.sb.boom.length_m", 0.0, None, "must be > 0"),
    ("boom_mass", "cranes.ps.boom.mass_kg", -1.0, None, "must be > 0"),
    ("boom_cog", "cranes.ps.boom.cog_fraction", 1.0, None, "must be in (0, 1)"),
    ("boom_width", "cranes.ps.boom.width_m", 0.0, None, "must be > 0"),
    ("boom_missing", "cranes.sb.boom", DELETE, None, "missing key"),
    ("hook_offset", "cranes.ps.rigging.hook_offset_m", -5.0, None, "must be > 0"),
    ("sling_spread", "cranes.sb.rigging.sling_half_spread_m[0]", 0.0, None, "must be > 0"),
    ("load_box", "load.box_m[2]", 0.0, None, "must be > 0"),
    ("load_cog_text", "load.cog_offset_m", "centre", None, "must be a number"),
    ("lift_point_height", "load.lift_point_height_m", -1.0, None, "must be >= 0"),
    ("sling_height", "load.sling_height_m", 0.0, None, "must be > 0"),
    ("sling_ea", "load.sling_ea_N", -5.0e9, None, "must be > 0"),
    ("dyn_step_zero", "dynamics.time_step_s", 0.0, None, "must be in (0, 0.05]"),
    ("dyn_step_large", "dynamics.time_step_s", 0.1, None, "must be in (0, 0.05]"),
    ("dyn_reeving_step", "dynamics.reeving_time_step_s", 0.02, None, "time_step_s 0.01"),
    ("dyn_tangent", "dynamics.hoist_tangent_fraction", 0.3, None, "within ~30 %"),
    ("dyn_sling_zeta", "dynamics.sling_damping_ratio", 1.0, None, "must be in [0, 1)"),
    ("dyn_boom_zeta", "dynamics.boom_damping_ratio", -0.01, None, "must be in [0, 1)"),
    ("dyn_pendulum_zeta", "dynamics.pendulum_damping_ratio", 2.0, None, "[0, 1)"),
    ("dyn_missing", "dynamics", DELETE, None, "missing key"),
    ("boom_wire_arm", "effects.boom_flexibility.boom_wire_arm_m", 0.0, None, "must be > 0"),
    # plausibility: unit slips and values that would make a model run for ever
    ("falls_huge", "cranes.ps.reeving.falls", 8 * 10**23, None, "must be <= 160"),
    ("falls_above_bound", "cranes.sb.reeving.falls", 164, None, "4 x 40 parts per winch"),
    ("load_in_kg", "load.mass_t", 6.0e6, None, "must be <= 50000 t (tonnes: is it in kg?)"),
    ("rigging_in_kg", "load.rigging_mass_t", 150000.0, None, "is it in kg?"),
    ("capacity_in_kg", "cranes.ps.rated_capacity_t", 7.1e6, None, "is it in kg?"),
    ("load_beyond_capacity", "load.mass_t", 30000.0, None,
     "exceed twice the cranes' rated capacity together (14200 t"),
    ("segments_many", "cranes.ps.reeving.serial_lengths_m.LF", [1.0] * 51, None,
     "at most 50 segment lengths, got 51"),
    ("segment_km", "cranes.ps.reeving.serial_lengths_m.LF[0]", 27500.0, None, "<= 1000 m"),
    ("hoist_length_mm", "cranes.sb.reeving.hoist_length_m", 60000.0, None, "<= 1000 m"),
    ("pin_rate_huge", "cranes.ps.pins.rate_hz", 1.0e6, None, "must be <= 1000 Hz"),
    ("mru_rate_huge", "mru.rate_hz", 1.0e5, None, "must be <= 1000 Hz"),
    ("reeving_step_tiny", "dynamics.reeving_time_step_s", 1.0e-9, None, "must be >= 1e-05 s"),
    ("time_step_tiny", "dynamics.time_step_s", 1.0e-7, None, "must be >= 0.0001 s"),
    ("mu_above_1", "effects.sheave_friction.mu_stat", 5.0, None, "friction factor"),
    ("boom_parts_huge", "effects.boom_flexibility.boom_wire_parts", 10**9, None, "<= 200"),
    ("offset_huge", "cranes.ps.reeving.boom_segment_offset_x_m", -1.0e6, None, "within +-1000"),
    ("hinge_huge", "cranes.ps.boom.hinge_m[2]", 3.0e4, None, "within +-1000"),
    ("latch_hour", "alarms.latch_time_s", 1.0e5, None, "must be <= 3600 s"),
]


@pytest.mark.parametrize(
    ("mutation", "value", "expected_path", "fragment"),
    [case[1:] for case in BAD_CASES],
    ids=[case[0] for case in BAD_CASES],
)
def test_bad_config_is_rejected_with_key_path(
    default_dict: dict, tmp_path: pathlib.Path, mutation, value, expected_path, fragment
) -> None:
    if callable(mutation):
        mutation(default_dict)
    else:
        _mutate(default_dict, mutation, value)
        expected_path = expected_path or mutation
    file = _write(tmp_path, default_dict)
    with pytest.raises(ConfigError) as info:
        load_config(file)
    _assert_one_line_error(info.value, str(file), expected_path, fragment)


@pytest.mark.parametrize(("key", "value"), [
    ("cranes.ps.reeving.falls", 8 * 10**23),   # hung the reeving model
    ("load.mass_t", 6.0e6),                     # a load in kg: no static equilibrium
])
def test_cli_refuses_implausible_config_in_one_line(default_dict: dict, tmp_path, key, value,
                                                    capsys) -> None:
    from hoist_estimator.cli import main

    _mutate(default_dict, key, value)
    file = _write(tmp_path, default_dict)
    for argv in (["modes"], ["reeving", "--load-t", "3000"]):
        assert main([*argv, "--config", str(file)]) == 1
        err = capsys.readouterr().err.strip()
        assert "\n" not in err and f"{file}: {key}: must be <= " in err, err


def test_plausibility_bounds_keep_edge_values(default_dict: dict) -> None:
    config_from_dict(default_dict)
    _mutate(default_dict, "load.mass_t", 14000.0)  # twice the dual lift, still plausible
    _mutate(default_dict, "cranes.ps.reeving.falls", 160)
    _mutate(default_dict, "dynamics.reeving_time_step_s", 1.0e-5)
    config_from_dict(default_dict)


def test_bad_config_kinds_are_many() -> None:
    assert len({case[0] for case in BAD_CASES}) == len(BAD_CASES) >= 12


def test_exact_message_format(default_dict: dict) -> None:
    _mutate(default_dict, "cranes.ps.reeving.falls", 78)
    with pytest.raises(ConfigError) as info:
        config_from_dict(default_dict, source="thialf.yaml")
    assert str(info.value) == (
        "thialf.yaml: cranes.ps.reeving.falls: must be a positive multiple of 4, got 78"
    )


def test_unknown_key_suggestions(default_dict: dict) -> None:
    default_dict["gravity_m_per_s"] = default_dict.pop("gravity_m_per_s2")
    with pytest.raises(ConfigError) as info:
        config_from_dict(default_dict, source="x.yaml")
    assert str(info.value) == (
        "x.yaml: gravity_m_per_s: unknown key (did you mean 'gravity_m_per_s2'?)"
    )
    del default_dict["gravity_m_per_s"]
    default_dict["gravity_m_per_s2"] = 9.81
    default_dict["wire"]["zzz"] = 1.0
    with pytest.raises(ConfigError) as info:
        config_from_dict(default_dict, source="x.yaml")
    message = str(info.value)
    assert message.startswith("x.yaml: wire.zzz: unknown key (known: diameter_m, ")
    assert "log_decrement)" in message


def test_top_level_not_a_mapping(tmp_path: pathlib.Path) -> None:
    with pytest.raises(ConfigError, match=r"^<dict>: top level must be a mapping"):
        config_from_dict([1, 2])  # type: ignore[arg-type]
    file = _write(tmp_path, ["gravity_m_per_s2", 9.81], "list.yaml")
    with pytest.raises(ConfigError, match=r"top level must be a mapping of sections, got a list"):
        load_config(file)
    empty = tmp_path / "empty.yaml"
    empty.write_text("# nothing\n", encoding="utf-8")
    with pytest.raises(ConfigError, match=r"empty document"):
        load_config(empty)


def test_yaml_syntax_error_gives_line(tmp_path: pathlib.Path) -> None:
    file = tmp_path / "syntax.yaml"
    file.write_text("gravity_m_per_s2: 9.81\nvessel:\n  name: a: b\n", encoding="utf-8")
    with pytest.raises(ConfigError) as info:
        load_config(file)
    message = str(info.value)
    assert "\n" not in message
    assert message.startswith(f"{file}: line 3, column ")
    assert "invalid YAML: mapping values are not allowed here" in message


def test_yaml_unclosed_list_gives_line(tmp_path: pathlib.Path) -> None:
    text = default_config_path().read_text(encoding="utf-8")
    lines = text.splitlines()
    number = next(i for i, line in enumerate(lines) if "enabled: [sheave_friction]" in line)
    lines[number] = lines[number].replace("]", "")
    file = tmp_path / "unclosed.yaml"
    file.write_text("\n".join(lines) + "\n", encoding="utf-8")
    with pytest.raises(ConfigError) as info:
        load_config(file)
    message = str(info.value)
    assert "\n" not in message and "invalid YAML" in message
    assert re.search(r": line \d+, column \d+: ", message), message


def test_duplicate_yaml_key_is_rejected(tmp_path: pathlib.Path) -> None:
    text = default_config_path().read_text(encoding="utf-8")
    assert text.count("      falls: 80") == 2
    text = text.replace("      falls: 80", "      falls: 80\n      falls: 56", 1)
    file = tmp_path / "dup.yaml"
    file.write_text(text, encoding="utf-8")
    lines = text.splitlines()
    expected_line = next(i for i, line in enumerate(lines) if line.startswith("      falls: 56"))
    expected_line += 1
    with pytest.raises(ConfigError) as info:
        load_config(file)
    message = str(info.value)
    assert "\n" not in message
    assert message.startswith(f"{file}: line {expected_line}, column 7: ")
    assert "found duplicate key 'falls'" in message


def test_yaml_merge_keys_are_not_duplicates() -> None:
    doc = yaml.load(
        "a: &s {radius_m: 0.85, inertia_kg_m2: 400.0}\nb:\n  <<: *s\n  radius_m: 0.9\n",
        Loader=config_module._StrictSafeLoader,
    )
    assert doc["b"] == {"radius_m": 0.9, "inertia_kg_m2": 400.0}


def test_unreadable_file(tmp_path: pathlib.Path) -> None:
    missing = tmp_path / "missing.yaml"
    with pytest.raises(ConfigError) as info:
        load_config(missing)
    assert str(info.value) == f"{missing}: cannot read config file: No such file or directory"
    with pytest.raises(ConfigError, match=r"cannot read config file"):
        load_config(tmp_path)
    binary = tmp_path / "binary.yaml"
    binary.write_bytes(b"\xff\xfe\x00bad")
    with pytest.raises(ConfigError, match=r"not UTF-8") as info:
        load_config(binary)
    assert "\n" not in str(info.value)


def test_replace_effects(default_cfg: Config) -> None:
    new = replace_effects(default_cfg, ["block_rotation", "sheave_friction"])
    assert new.effects.enabled == ("block_rotation", "sheave_friction")
    assert new.effects.is_enabled("block_rotation")
    assert default_cfg.effects.enabled == ("sheave_friction",)
    assert dataclasses.replace(new, effects=default_cfg.effects) == default_cfg
    assert replace_effects(default_cfg, list(EFFECT_NAMES)).effects.enabled == EFFECT_NAMES
    assert replace_effects(default_cfg, []).effects.enabled == ()


@pytest.mark.parametrize(
    ("enabled", "fragment"),
    [
        (["sheave_frction"], "effects.enabled[0]: must be one of"),
        (["sheave_frction"], "(did you mean 'sheave_friction'?)"),
        (["none"], "effects.enabled[0]: must be one of 'sheave_friction'"),
        (["wire_damping", "wire_damping"], "effects.enabled[1]: duplicate effect"),
        ("sheave_friction", "effects.enabled: must be a list"),
    ],
)
def test_replace_effects_rejects_bad_names(default_cfg: Config, enabled, fragment) -> None:
    with pytest.raises(ConfigError) as info:
        replace_effects(default_cfg, enabled, source="--effects")
    message = str(info.value)
    assert message.startswith("--effects: ") and "\n" not in message
    assert fragment in message


def test_is_enabled_rejects_unknown_name(default_cfg: Config) -> None:
    with pytest.raises(ValueError, match="unknown effect"):
        default_cfg.effects.is_enabled("friction")


def test_importing_config_does_not_import_ros_or_rosbags() -> None:
    code = (
        "import sys, hoist_estimator.io.config; "
        "bad = [m for m in sys.modules if m.split('.')[0] in ('rclpy', 'rosbags', 'mcap')]; "
        "assert not bad, bad"
    )
    repo = pathlib.Path(config_module.__file__).resolve().parents[2]
    subprocess.run([sys.executable, "-c", code], check=True, cwd=repo)
