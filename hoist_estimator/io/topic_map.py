"""The topic map: which topic and message type each input comes on (ROS-free).

An ``inputs:`` section, in the node's parameters file (under ``ros__parameters``, where rclpy
reads it as parameters ``inputs.mru.type`` and so on) or in a YAML file of its own (``inputs:``
at the top). ``replay``, ``calibrate``, ``diagnose`` and ``batch`` take either file with
``--topics FILE``. Anything not in the map is the package's own message on its own topic::

    inputs:
      mru:
        type: imu                  # vessel_motion (default) | imu
        topic: mru/imu             # default mru/motion (vessel_motion), mru/imu (imu)
        quaternion_tolerance: 0.01 # [-] |q| within 1 +- this is normalised, else invalid
        sync_tolerance_s: 0.005    # [s] Imu and heave stamps that belong together
        heave:                     # imu only: where the heave comes from
          type: odometry           # point_stamped | odometry | float64
          topic: mru/heave
      cranes:
        ps:
          pin1: {type: wrench, topic: crane/ps/load_cell_1, force: z}
          pin2: {type: wrench, topic: crane/ps/load_cell_2, force: z}
          # or pins: {type: load_pin, topic: crane/ps/load_pin}  (the default), or
          # pin1: {type: float64, topic: crane/ps/pin1_kN, scale: 1000.0}   [N per unit]
          # pin1: {type: float64_multi_array, topic: crane/ps/pins, index: 0}
          state:
            type: joint_state      # crane_state (default) | joint_state
            topic: crane/ps/joint_states
            winches: [ps_winch_lf, ps_winch_rf, ps_winch_lr, ps_winch_rr]
            scale: 1.0             # [m per unit of joint position / velocity]
            boom_angle: ps_boom    # a joint name, or a number [rad]; default: the config's
            slew_angle: 0.0        # joint name or number [rad]; default: the config's
            hoist_length: ps_hoist # joint name or number [m]; default: the config's

Topic names are as the node subscribes them: relative (under the node's namespace) or
absolute. In a bag a relative name is taken in the root namespace (``mru/imu`` ->
``/mru/imu``). Units, signs and frames of each adapter: :mod:`hoist_estimator.io.adapters`.
Every key is checked; a bad one is an :class:`~hoist_estimator.errors.InputError` naming its
path (one line).
"""
from __future__ import annotations

import math
import os
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import yaml

from hoist_estimator.errors import InputError
from hoist_estimator.io.adapters import (FORCE_COMPONENTS, HEAVE_TYPES, PIN_TYPES,
                                         QUATERNION_NORM_TOLERANCE, SYNC_TOLERANCE_S, Adapter,
                                         HeaveAdapter, ImuAdapter, JointStateAdapter,
                                         MruCombiner, PinAdapter)

__all__ = ["MruInput", "PinInput", "StateInput", "TopicMap", "load_topic_map",
           "topic_map_from_dict", "topic_map_from_parameters", "bag_topic"]

OWN_MRU = "vessel_motion"
OWN_PINS = "load_pin"
OWN_STATE = "crane_state"


def bag_topic(topic: str) -> str:
    """The name of a topic in a bag: a relative name in the root namespace."""
    return topic if topic.startswith("/") else "/" + topic


@dataclass(frozen=True)
class MruInput:
    """The MRU input: ``type`` vessel_motion or imu; for imu the heave's type and topic."""

    type: str = OWN_MRU
    topic: str = "mru/motion"
    heave_type: str = ""
    heave_topic: str = ""
    quaternion_tolerance: float = QUATERNION_NORM_TOLERANCE
    sync_tolerance_s: float = SYNC_TOLERANCE_S


@dataclass(frozen=True)
class PinInput:
    """One pin (or, for load_pin, every pin of the crane: ``sensor_id`` 0)."""

    crane: str
    sensor_id: int
    type: str
    topic: str
    force: str = "z"
    index: int = 0
    scale: float = 1.0


@dataclass(frozen=True)
class StateInput:
    """A crane's state input: crane_state, or joint_state with its joint names."""

    crane: str
    type: str
    topic: str
    winches: tuple[str, ...] = ()
    boom_angle: str | float = math.nan
    slew_angle: str | float = math.nan
    hoist_length: str | float = math.nan
    scale: float = 1.0


@dataclass(frozen=True)
class TopicMap:
    """Where each input comes from (``TopicMap()``: the package's own messages).

    Attributes
    ----------
    mru : MruInput
    pins : dict crane -> tuple of PinInput (cranes not listed: own LoadPin on the default topic)
    states : dict crane -> StateInput (cranes not listed: own CraneState)
    source : str
        The file it was read from ("" for the default).
    """

    mru: MruInput = field(default_factory=MruInput)
    pins: dict[str, tuple[PinInput, ...]] = field(default_factory=dict)
    states: dict[str, StateInput] = field(default_factory=dict)
    source: str = ""

    @property
    def is_default(self) -> bool:
        """Every input is the package's own message on its own topic."""
        return (self.mru == MruInput() and all(
            p.type == OWN_PINS and p.topic == f"crane/{p.crane}/load_pin"
            for ps in self.pins.values() for p in ps)
            and all(s.type == OWN_STATE and s.topic == f"crane/{s.crane}/state"
                    for s in self.states.values()))

    # ---------------------------------------------------------------- own-message topics
    def own_mru_topic(self) -> str | None:
        """The topic of the own VesselMotion, or None when the MRU comes as Imu."""
        return self.mru.topic if self.mru.type == OWN_MRU else None

    def own_pin_topic(self, crane: str) -> str | None:
        """The topic of the crane's own LoadPin messages, or None when its pins are mapped
        to standard messages."""
        pins = self.pins.get(crane)
        if not pins:
            return f"crane/{crane}/load_pin"
        own = [p for p in pins if p.type == OWN_PINS]
        return own[0].topic if own else None

    def own_state_topic(self, crane: str) -> str | None:
        """The topic of the crane's own CraneState, or None when it is a JointState."""
        s = self.states.get(crane)
        if s is None:
            return f"crane/{crane}/state"
        return s.topic if s.type == OWN_STATE else None

    def mapped_cranes(self) -> list[str]:
        """Cranes named in the map."""
        return sorted(set(self.pins) | set(self.states))

    # ---------------------------------------------------------------- adapters
    def adapters(self) -> list[Adapter]:
        """New adapters (with fresh state) for every input that is not an own message;
        several inputs on one topic (a Float64MultiArray of several pins) share one."""
        out: list[Adapter] = []
        if self.mru.type == "imu":
            comb = MruCombiner(self.mru.sync_tolerance_s)
            out.append(ImuAdapter(self.mru.topic, comb, self.mru.quaternion_tolerance))
            out.append(HeaveAdapter(self.mru.heave_topic, self.mru.heave_type, comb))
        for crane, pins in self.pins.items():
            by_topic: dict[str, list[PinInput]] = {}
            for p in pins:
                if p.type != OWN_PINS:
                    by_topic.setdefault(p.topic, []).append(p)
            for topic, group in by_topic.items():
                first = group[0]
                out.append(PinAdapter(topic, first.type, crane,
                                      [(p.sensor_id, p.index) for p in group], first.force,
                                      first.scale))
        for crane, s in self.states.items():
            if s.type == "joint_state":
                out.append(JointStateAdapter(s.topic, crane, s.winches, s.boom_angle,
                                             s.slew_angle, s.hoist_length, s.scale))
        return out


# --------------------------------------------------------------------------------------------
# parsing


def _check_keys(d: Any, where: str, allowed: tuple[str, ...]) -> Mapping:
    if not isinstance(d, Mapping):
        raise InputError(f"{where}: expected a mapping, got {d!r}")
    unknown = [k for k in d if k not in allowed]
    if unknown:
        raise InputError(f"{where}.{unknown[0]}: unknown key (known: {', '.join(allowed)})")
    return d


def _str(d: Mapping, key: str, where: str, default: str) -> str:
    v = d.get(key, default)
    if not isinstance(v, str) or not v:
        raise InputError(f"{where}.{key}: expected a non-empty string, got {v!r}")
    return v


def _num(d: Mapping, key: str, where: str, default: float, lo: float, hi: float) -> float:
    v = d.get(key, default)
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not lo <= float(v) <= hi:
        raise InputError(f"{where}.{key}: expected a number in [{lo:g}, {hi:g}], got {v!r}")
    return float(v)


def _choice(d: Mapping, key: str, where: str, default: str, choices) -> str:
    v = d.get(key, default)
    if v not in choices:
        raise InputError(f"{where}.{key}: {v!r} is not one of {', '.join(choices)}")
    return v


def _joint_or_number(d: Mapping, key: str, where: str, default: float) -> str | float:
    v = d.get(key, default)
    if isinstance(v, str) and v:
        return v
    if isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(float(v)):
        return float(v)
    raise InputError(f"{where}.{key}: expected a joint name or a number, got {v!r}")


def topic_map_from_dict(inputs: Any, cfg=None, source: str = "") -> TopicMap:
    """A :class:`TopicMap` from the ``inputs`` mapping.

    Parameters
    ----------
    inputs : mapping (or None: the default map)
    cfg : Config, optional
        Cranes are checked against it, and a JointState crane's boom angle, slew angle and
        hoist length default to its values; without it they must be given.
    source : str
        Named in error messages and kept in :attr:`TopicMap.source`.

    Raises
    ------
    InputError
        A bad key or value, naming its path (``inputs.cranes.ps.pin1.force``).
    """
    pre = f"{source}: inputs" if source else "inputs"
    if inputs is None:
        return TopicMap(source=source)
    d = _check_keys(inputs, pre, ("mru", "cranes"))
    m = _check_keys(d.get("mru") or {}, f"{pre}.mru",
                    ("type", "topic", "heave", "quaternion_tolerance", "sync_tolerance_s"))
    mtype = _choice(m, "type", f"{pre}.mru", OWN_MRU, (OWN_MRU, "imu"))
    mru = MruInput(mtype, _str(m, "topic", f"{pre}.mru",
                               "mru/motion" if mtype == OWN_MRU else "mru/imu"))
    if mtype == "imu":
        if "heave" not in m:
            raise InputError(f"{pre}.mru.heave: an Imu MRU needs a heave input "
                             f"(type: {', '.join(HEAVE_TYPES)}; topic)")
        h = _check_keys(m["heave"], f"{pre}.mru.heave", ("type", "topic"))
        mru = MruInput(mtype, mru.topic,
                       _choice(h, "type", f"{pre}.mru.heave", "odometry", tuple(HEAVE_TYPES)),
                       _str(h, "topic", f"{pre}.mru.heave", "mru/heave"),
                       _num(m, "quaternion_tolerance", f"{pre}.mru", QUATERNION_NORM_TOLERANCE,
                            0.0, 0.5),
                       _num(m, "sync_tolerance_s", f"{pre}.mru", SYNC_TOLERANCE_S, 0.0, 1.0))
    elif "heave" in m:
        raise InputError(f"{pre}.mru.heave: only for type imu (a VesselMotion carries heave)")
    pins: dict[str, tuple[PinInput, ...]] = {}
    states: dict[str, StateInput] = {}
    cranes = d.get("cranes") or {}
    if not isinstance(cranes, Mapping):
        raise InputError(f"{pre}.cranes: expected a mapping of crane names, got {cranes!r}")
    for crane, c in cranes.items():
        where = f"{pre}.cranes.{crane}"
        if cfg is not None and crane not in cfg.cranes:
            raise InputError(f"{where}: no crane {crane!r} in the config "
                             f"(cranes: {', '.join(cfg.cranes)})")
        keys = tuple(k for k in (c or {}) if isinstance(k, str) and
                     (k.startswith("pin") and k[3:].isdigit()))
        c = _check_keys(c or {}, where, ("pins", "state", *keys))
        plist = []
        if "pins" in c:
            p = _check_keys(c["pins"], f"{where}.pins", ("type", "topic"))
            _choice(p, "type", f"{where}.pins", OWN_PINS, (OWN_PINS,))
            plist.append(PinInput(crane, 0, OWN_PINS,
                                  _str(p, "topic", f"{where}.pins", f"crane/{crane}/load_pin")))
        for key in keys:
            if "pins" in c:
                raise InputError(f"{where}.{key}: give either pins (LoadPin) or pin<N> entries")
            sid = int(key[3:])
            if cfg is not None and sid not in (1, 2):
                raise InputError(f"{where}.{key}: sensor ids are 1 and 2")
            p = _check_keys(c[key], f"{where}.{key}", ("type", "topic", "force", "index",
                                                       "scale"))
            ptype = _choice(p, "type", f"{where}.{key}", "wrench", tuple(PIN_TYPES))
            plist.append(PinInput(
                crane, sid, ptype, _str(p, "topic", f"{where}.{key}", f"crane/{crane}/{key}"),
                _choice(p, "force", f"{where}.{key}", "z", FORCE_COMPONENTS),
                int(_num(p, "index", f"{where}.{key}", 0, 0, 1e6)),
                _num(p, "scale", f"{where}.{key}", 1.0, -1e12, 1e12)))
        types = {(p.topic, p.type) for p in plist}
        if len({t for t, _ in types}) != len(types):
            raise InputError(f"{where}: pins on one topic must have one type")
        if plist:
            pins[crane] = tuple(plist)
        if "state" in c:
            s = _check_keys(c["state"], f"{where}.state",
                            ("type", "topic", "winches", "scale", "boom_angle", "slew_angle",
                             "hoist_length"))
            stype = _choice(s, "type", f"{where}.state", OWN_STATE, (OWN_STATE, "joint_state"))
            if stype == OWN_STATE:
                states[crane] = StateInput(crane, stype, _str(s, "topic", f"{where}.state",
                                                              f"crane/{crane}/state"))
                continue
            winches = s.get("winches")
            if (not isinstance(winches, (list, tuple)) or not winches
                    or not all(isinstance(x, str) and x for x in winches)):
                raise InputError(f"{where}.state.winches: expected the joint name of each "
                                 f"winch (LF, RF, LR, RR), got {winches!r}")
            cc = cfg.cranes[crane] if cfg is not None else None
            if cc is not None and len(winches) != len(cc.reeving.serial_lengths_m):
                raise InputError(f"{where}.state.winches: {len(winches)} names for "
                                 f"{len(cc.reeving.serial_lengths_m)} winches")
            defaults = ((cc.reeving.boom_angle_rad, cc.boom.slew_rad, cc.reeving.hoist_length_m)
                        if cc is not None else (None, None, None))
            vals = []
            for key, dflt in zip(("boom_angle", "slew_angle", "hoist_length"), defaults):
                if key not in s and dflt is None:
                    raise InputError(f"{where}.state.{key}: needed (a joint name or a number)")
                vals.append(_joint_or_number(s, key, f"{where}.state", dflt))
            states[crane] = StateInput(crane, stype,
                                       _str(s, "topic", f"{where}.state",
                                            f"crane/{crane}/joint_states"),
                                       tuple(winches), *vals,
                                       _num(s, "scale", f"{where}.state", 1.0, -1e6, 1e6))
    return TopicMap(mru, pins, states, source)


def load_topic_map(path: str | os.PathLike[str], cfg=None) -> TopicMap:
    """Read the ``inputs`` section of a YAML file: top-level ``inputs:``, or the node's
    parameters file (``inputs`` under a ``ros__parameters``). A file with neither is an error.

    Raises
    ------
    InputError
        Unreadable file, bad YAML, no ``inputs`` section, or a bad entry (one line).
    """
    name = str(path)
    try:
        with open(path, encoding="utf-8") as f:
            doc = yaml.safe_load(f)
    except FileNotFoundError:
        raise InputError(f"{name}: no such file") from None
    except (OSError, UnicodeDecodeError) as err:
        raise InputError(f"{name}: cannot read it ({err})") from None
    except yaml.YAMLError as err:
        mark = getattr(err, "problem_mark", None)
        where = f" at line {mark.line + 1}" if mark is not None else ""
        raise InputError(f"{name}: not valid YAML{where} "
                         f"({getattr(err, 'problem', None) or err})") from None
    if isinstance(doc, Mapping) and "inputs" in doc:
        return topic_map_from_dict(doc["inputs"], cfg, name)
    if isinstance(doc, Mapping):
        for value in doc.values():
            params = value.get("ros__parameters") if isinstance(value, Mapping) else None
            if isinstance(params, Mapping) and "inputs" in params:
                return topic_map_from_dict(params["inputs"], cfg, name)
    raise InputError(f"{name}: no inputs section (top-level inputs:, or inputs: under "
                     f"ros__parameters)")


def topic_map_from_parameters(values: Mapping[str, Any], cfg=None) -> TopicMap:
    """The map from a node's flattened parameters (``inputs.mru.type`` -> value)."""
    nested: dict[str, Any] = {}
    for key, value in values.items():
        if not key.startswith("inputs."):
            continue
        d = nested
        parts = key.split(".")[1:]
        for part in parts[:-1]:
            d = d.setdefault(part, {})
        d[parts[-1]] = list(value) if isinstance(value, (list, tuple)) else value
    return topic_map_from_dict(nested or None, cfg, "parameter")
