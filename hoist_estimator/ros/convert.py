"""Message conversion for the ROS shell: rclpy messages, plain dicts, rosbags messages, YAML text.

Three representations of one message meet here:

- the **rclpy** message (generated class, e.g. ``hoist_estimator.msg.LoadPin``): what DDS carries;
- the **plain dict**: nested ``dict``/``list``/``float``/``int``/``str``/``bool`` in the field
  order of the ``.msg`` definition, the same layout as
  :func:`hoist_estimator.io.typestore.message_to_dict` gives for rosbags messages, so a message
  read from a bag and one received from DDS compare equal as dicts;
- the **rosbags** message (dataclass, primitive sequences as numpy arrays) read from a bag.

Representation choices (the same both ways):

- ``float64[]`` and other primitive sequences are lists in the dict; rclpy holds them as
  ``array.array`` (unbounded/bounded sequences) or numpy arrays (fixed-size arrays);
- ``byte`` (IDL ``octet``, a 1-byte ``bytes`` in rclpy, an int in rosbags) is an int 0..255;
- nested messages are dicts, sequences of messages lists of dicts.

:func:`to_yaml` prints a message the way ``ros2 topic echo`` does (PyYAML block style as in
``rosidl_runtime_py.message_to_yaml``, followed by a ``---`` line). This module imports rclpy
message classes lazily by type name; it is part of the ROS shell (``hoist_estimator.ros``).
"""
from __future__ import annotations

import array
import functools
import importlib
import sys
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
import yaml
from rosidl_parser import definition as idl

from hoist_estimator.errors import InputError

__all__ = [
    "message_class",
    "message_type_name",
    "to_dict",
    "from_dict",
    "from_rosbags",
    "to_yaml",
    "field_value",
    "check_field_path",
]

# array.array type codes of rclpy's primitive sequences; numpy dtypes of its fixed-size arrays.
_TYPECODES = {
    "float": "f", "double": "d",
    "int8": "b", "uint8": "B", "int16": "h", "uint16": "H",
    "int32": "i", "uint32": "I", "int64": "q", "uint64": "Q",
}
_DTYPES = {
    "float": np.float32, "double": np.float64, "long double": np.longdouble,
    "int8": np.int8, "uint8": np.uint8, "int16": np.int16, "uint16": np.uint16,
    "int32": np.int32, "uint32": np.uint32, "int64": np.int64, "uint64": np.uint64,
}
_FLOATS = frozenset(("float", "double", "long double"))
_INTS = frozenset(_TYPECODES) - _FLOATS

# Field kinds in a compiled field spec.
_BASIC, _STRING, _NESTED, _BASIC_SEQ, _BASIC_ARRAY, _STRING_SEQ, _NESTED_SEQ = range(7)


# --------------------------------------------------------------------------------------------
# type lookup


def message_class(msgtype: str) -> type:
    """The rclpy message class of a type name.

    Parameters
    ----------
    msgtype : str
        ``"pkg/msg/Name"`` (rosbag2 / DDS graph form) or ``"pkg/Name"``.

    Returns
    -------
    type
        The generated class, e.g. ``hoist_estimator.msg.LoadPin``.

    Raises
    ------
    InputError
        Malformed name, or the Python package of the type is not importable.
    """
    parts = msgtype.strip("/").split("/")
    if len(parts) == 2:
        parts.insert(1, "msg")
    if len(parts) != 3 or not all(parts) or parts[1] != "msg":
        raise InputError(f"invalid message type name {msgtype!r}; expected 'pkg/msg/Name'")
    pkg, _, name = parts
    return _import_class(pkg, name)


@functools.lru_cache(maxsize=None)
def _import_class(pkg: str, name: str) -> type:
    try:
        module = importlib.import_module(f"{pkg}.msg")
        cls = getattr(module, name)
    except (ImportError, AttributeError):
        raise InputError(
            f"message type {pkg}/msg/{name} is not available to rclpy "
            f"(is the Python package '{pkg}' built and on PYTHONPATH?)"
        ) from None
    if not hasattr(cls, "get_fields_and_field_types"):
        raise InputError(f"{pkg}/msg/{name} is not a ROS message class")
    return cls


def message_type_name(msg_or_cls: Any) -> str:
    """``"pkg/msg/Name"`` of an rclpy message or message class."""
    cls = msg_or_cls if isinstance(msg_or_cls, type) else type(msg_or_cls)
    pkg = cls.__module__.split(".", 1)[0]
    return f"{pkg}/msg/{cls.__name__}"


# --------------------------------------------------------------------------------------------
# compiled field specs (one per rclpy class, cached)


@dataclass(frozen=True)
class _Field:
    name: str
    kind: int
    typename: str = ""          # basic type name (double, uint8, octet, boolean, ...)
    cls: type | None = None     # nested message class
    size: int = 0               # fixed array size (0 for sequences)


def _nested_class(t: idl.NamespacedType) -> type:
    *pkg, name = t.namespaced_name()
    return _import_class(pkg[0], name)


@functools.lru_cache(maxsize=None)
def _fields(cls: type) -> tuple[_Field, ...]:
    names = list(cls.get_fields_and_field_types())
    out = []
    for name, t in zip(names, cls.SLOT_TYPES):
        if isinstance(t, idl.BasicType):
            out.append(_Field(name, _BASIC, t.typename))
        elif isinstance(t, idl.AbstractGenericString):
            out.append(_Field(name, _STRING))
        elif isinstance(t, idl.NamespacedType):
            out.append(_Field(name, _NESTED, cls=_nested_class(t)))
        elif isinstance(t, idl.AbstractNestedType):
            vt = t.value_type
            size = t.size if isinstance(t, idl.Array) else 0
            if isinstance(vt, idl.BasicType):
                numeric = vt.typename in _TYPECODES or vt.typename == "long double"
                kind = (_BASIC_ARRAY if size else _BASIC_SEQ) if numeric else _BASIC_SEQ
                out.append(_Field(name, kind, vt.typename, size=size))
            elif isinstance(vt, idl.AbstractGenericString):
                out.append(_Field(name, _STRING_SEQ, size=size))
            elif isinstance(vt, idl.NamespacedType):
                out.append(_Field(name, _NESTED_SEQ, cls=_nested_class(vt), size=size))
            else:  # pragma: no cover - rosidl has no other element types
                raise InputError(f"unsupported element type of {cls.__name__}.{name}")
        else:  # pragma: no cover
            raise InputError(f"unsupported field type of {cls.__name__}.{name}")
    return tuple(out)


# --------------------------------------------------------------------------------------------
# rclpy -> dict


def _basic_to_plain(typename: str, value: Any) -> Any:
    if typename == "octet":
        return value[0] if isinstance(value, (bytes, bytearray)) else int(value)
    if typename in _FLOATS:
        return float(value)
    if typename == "boolean":
        return bool(value)
    if typename in ("char", "wchar"):
        return value if isinstance(value, str) else int(value)
    return int(value)


def to_dict(msg: Any) -> dict[str, Any]:
    """Plain nested dict of an rclpy message, in the field order of its definition.

    Parameters
    ----------
    msg : rclpy message

    Returns
    -------
    dict
        Values are Python ``float``/``int``/``str``/``bool``, lists for arrays and sequences,
        dicts for nested messages; a ``byte`` field is an int 0..255. NaN stays ``float('nan')``.
    """
    out: dict[str, Any] = {}
    for f in _fields(type(msg)):
        value = getattr(msg, f.name)
        if f.kind == _BASIC:
            out[f.name] = _basic_to_plain(f.typename, value)
        elif f.kind == _STRING:
            out[f.name] = str(value)
        elif f.kind == _NESTED:
            out[f.name] = to_dict(value)
        elif f.kind in (_BASIC_SEQ, _BASIC_ARRAY):
            if isinstance(value, (array.array, np.ndarray)) and f.typename != "octet":
                out[f.name] = value.tolist()
            else:
                out[f.name] = [_basic_to_plain(f.typename, x) for x in value]
        elif f.kind == _STRING_SEQ:
            out[f.name] = [str(x) for x in value]
        else:
            out[f.name] = [to_dict(x) for x in value]
    return out


# --------------------------------------------------------------------------------------------
# dict / rosbags -> rclpy


def _basic_from(typename: str, value: Any, where: str) -> Any:
    try:
        if typename in _FLOATS:
            return float(value)
        if typename == "boolean":
            return bool(value)
        if typename == "octet":
            if isinstance(value, (bytes, bytearray)) and len(value) == 1:
                return bytes(value)
            return bytes((int(value) % 256,))
        if typename in ("char", "wchar"):
            return value if isinstance(value, str) else chr(int(value))
        if isinstance(value, (float, np.floating)) and not float(value).is_integer():
            raise InputError(f"{where} must be an integer ({typename}), got {value!r}")
        return int(value)
    except (TypeError, ValueError):
        raise InputError(f"{where} must be a {typename}, got {value!r}") from None


def _basic_seq_from(f: _Field, value: Any, where: str) -> Any:
    if isinstance(value, (str, bytes, Mapping)) or not hasattr(value, "__len__"):
        if not (f.typename == "octet" and isinstance(value, (bytes, bytearray))):
            raise InputError(f"{where} must be a sequence, got {value!r}")
    if f.size and len(value) != f.size:
        raise InputError(f"{where} must have exactly {f.size} elements, got {len(value)}")
    if f.kind == _BASIC_ARRAY:  # fixed-size numeric array: numpy array of the exact dtype
        try:
            return np.array(value, dtype=_DTYPES[f.typename]).reshape(-1)
        except (TypeError, ValueError):
            raise InputError(f"{where} must be a sequence of {f.typename}") from None
    code = _TYPECODES.get(f.typename)
    if code is not None:  # primitive sequence: array.array
        try:
            if isinstance(value, np.ndarray):
                return array.array(code, value.astype(np.dtype(code), copy=False).tobytes())
            return array.array(code, [_basic_from(f.typename, x, where) for x in value])
        except (OverflowError, TypeError, ValueError):
            raise InputError(f"{where} must be a sequence of {f.typename}") from None
    # bool / byte / char elements: lists (rclpy keeps them as lists, also for fixed sizes)
    if f.typename == "octet" and isinstance(value, (bytes, bytearray)):
        return [bytes((x,)) for x in value]
    return [_basic_from(f.typename, x, f"{where}[{i}]") for i, x in enumerate(value)]


def _fill(cls: type, src: Any, where: str) -> Any:
    """New ``cls`` instance with the fields of ``src`` (a Mapping, or an object with them)."""
    msg = cls()
    specs = _fields(cls)
    if isinstance(src, Mapping):
        known = {f.name for f in specs}
        if unknown := [k for k in src if k not in known]:
            raise InputError(
                f"unknown field(s) {', '.join(map(str, unknown))} for {message_type_name(cls)}; "
                f"fields: {', '.join(f.name for f in specs)}"
            )
        items = [(f, src[f.name]) for f in specs if f.name in src]
    else:
        missing = object()
        items = []
        for f in specs:
            value = getattr(src, f.name, missing)
            if value is missing:
                raise InputError(f"{where} has no field {f.name!r} of {message_type_name(cls)}")
            items.append((f, value))
    for f, value in items:
        fwhere = f"{where}.{f.name}"
        if f.kind == _BASIC:
            setattr(msg, f.name, _basic_from(f.typename, value, fwhere))
        elif f.kind == _STRING:
            if not isinstance(value, str):
                raise InputError(f"{fwhere} must be a string, got {value!r}")
            setattr(msg, f.name, value)
        elif f.kind == _NESTED:
            setattr(msg, f.name, _fill(f.cls, value, fwhere))
        elif f.kind in (_BASIC_SEQ, _BASIC_ARRAY):
            setattr(msg, f.name, _basic_seq_from(f, value, fwhere))
        elif f.kind == _STRING_SEQ:
            if isinstance(value, (str, Mapping)) or not all(isinstance(x, str) for x in value):
                raise InputError(f"{fwhere} must be a sequence of strings")
            setattr(msg, f.name, list(value))
        else:
            if isinstance(value, (str, Mapping)) or not hasattr(value, "__iter__"):
                raise InputError(f"{fwhere} must be a sequence of {message_type_name(f.cls)}")
            setattr(msg, f.name, [_fill(f.cls, x, f"{fwhere}[{i}]") for i, x in enumerate(value)])
    return msg


def from_dict(msgtype: str | type, data: Mapping[str, Any]) -> Any:
    """rclpy message of ``msgtype`` from a (possibly partial) plain dict.

    Parameters
    ----------
    msgtype : str or type
        Type name (``"hoist_estimator/msg/LoadPin"``) or the rclpy class.
    data : Mapping
        Field values as :func:`to_dict` gives them; fields left out keep the class defaults.
        Primitive sequences accept lists, tuples or numpy arrays.

    Raises
    ------
    InputError
        Unknown field, or a value of the wrong kind.
    """
    cls = message_class(msgtype) if isinstance(msgtype, str) else msgtype
    if not isinstance(data, Mapping):
        raise InputError(f"{message_type_name(cls)} must be given as a dict, got {data!r}")
    return _fill(cls, data, cls.__name__)


def from_rosbags(msg: Any, cls: type | None = None) -> Any:
    """rclpy message of the same type as a rosbags message, field by field (recursively).

    Parameters
    ----------
    msg : rosbags message (dataclass instance)
        E.g. as yielded by :func:`hoist_estimator.io.bags.read_messages`; primitive sequences
        are numpy arrays (``float64[]`` as float64), ``byte`` fields ints.
    cls : type, optional
        The rclpy class; default: looked up from ``msg.__msgtype__``.

    Returns
    -------
    rclpy message
        Header stamps and every other field exactly as in ``msg``.
    """
    if cls is None:
        msgtype = getattr(msg, "__msgtype__", None)
        if msgtype is None:
            raise InputError(f"not a rosbags message: {type(msg).__name__}")
        cls = message_class(msgtype)
    return _fill(cls, msg, cls.__name__)


# --------------------------------------------------------------------------------------------
# field paths (``--field header.stamp``)


def check_field_path(cls: type, path: str) -> list[str]:
    """Split and validate a dotted field path (``"header.stamp"``) against an rclpy class.

    Returns
    -------
    list of str
        The path's parts.

    Raises
    ------
    InputError
        Empty path or a part that is not a field (the message lists the valid ones).
    """
    parts = [x for x in path.split(".") if x]
    if not parts:
        raise InputError(f"invalid field {path!r}")
    current: type | None = cls
    for i, part in enumerate(parts):
        if current is None:
            raise InputError(
                f"invalid field {path!r}: {'.'.join(parts[:i])} is not a message"
            )
        specs = {f.name: f for f in _fields(current)}
        if part not in specs:
            raise InputError(
                f"invalid field {path!r}: {message_type_name(current)} has no field {part!r} "
                f"(fields: {', '.join(specs)})"
            )
        f = specs[part]
        current = f.cls if f.kind == _NESTED else None
    return parts


def field_value(data: Mapping[str, Any], parts: list[str]) -> Any:
    """Value at a field path of a plain dict from :func:`to_dict`."""
    value: Any = data
    for part in parts:
        value = value[part]
    return value


# --------------------------------------------------------------------------------------------
# YAML as ``ros2 topic echo`` prints it


class _EchoDumper(yaml.SafeDumper):
    """PyYAML dumper for echo output; a class of its own so no global representer is touched."""


def _represent_float(dumper: yaml.SafeDumper, value: float) -> yaml.ScalarNode:
    # PyYAML's own float representer (repr, '.nan', '.inf', '1.0e-05'), also for numpy floats.
    return yaml.SafeDumper.represent_float(dumper, float(value))


_EchoDumper.add_representer(np.float64, _represent_float)
_EchoDumper.add_multi_representer(np.floating, _represent_float)
_EchoDumper.add_multi_representer(
    np.integer, lambda d, v: yaml.SafeDumper.represent_int(d, int(v))
)
_EchoDumper.add_representer(
    np.ndarray, lambda d, v: yaml.SafeDumper.represent_list(d, v.tolist())
)
_EchoDumper.add_representer(
    array.array, lambda d, v: yaml.SafeDumper.represent_list(d, v.tolist())
)


def to_yaml(value: Any) -> str:
    """Text of one message as ``ros2 topic echo`` prints it, ending with a ``---`` line.

    Parameters
    ----------
    value : rclpy message, dict from :func:`to_dict`, or a single field value
        Messages are converted with :func:`to_dict` first.

    Returns
    -------
    str
        Block-style YAML: ``key: value`` lines, nested messages indented by 2 spaces,
        sequences as ``- item`` lines at the indentation of their key (PyYAML's layout, as
        ``rosidl_runtime_py.message_to_yaml`` produces), empty sequences as ``[]``; floats as
        Python ``repr`` (``.nan``, ``.inf``, ``-.inf`` for the non-finite ones, an exponent
        gets a ``.0`` mantissa: ``1.0e-05``); strings quoted only where YAML needs it. A field
        value that is a scalar prints as that one YAML scalar. The text ends with ``---\\n``.
        ``yaml.safe_load`` of the text before the ``---`` gives back the dict (NaN as NaN).
    """
    if hasattr(value, "get_fields_and_field_types"):
        value = to_dict(value)
    text = yaml.dump(
        value,
        Dumper=_EchoDumper,
        sort_keys=False,
        allow_unicode=True,
        width=sys.maxsize,
        default_flow_style=False,
    )
    if text.endswith("\n...\n"):  # PyYAML closes a document that is a bare scalar with '...'
        text = text[: -len("...\n")]
    return text + "---\n"
