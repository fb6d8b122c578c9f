"""The rosbags typestore of hoist_estimator: ROS 2 Kilted types plus the five messages of ``msg/``.

The custom types are parsed from the installed ``.msg`` files, so the bag layer never needs the
ROS build (``rosidl``) of the package. Messages are rosbags dataclass instances; primitive
sequences (``float64[]``, ``uint8[]``, ...) are 1-D numpy arrays, sequences of strings or of
messages are lists, as rosbags represents them.

Time in this module is integer nanoseconds since the epoch (``t_ns``), like the bag layer.
"""
from __future__ import annotations

import dataclasses
import functools
import os
import sys
from pathlib import Path
from types import MappingProxyType
from typing import TYPE_CHECKING, Any

import numpy as np
from rosbags.interfaces import Nodetype
from rosbags.typesys import Stores, TypesysError, get_types_from_msg, get_typestore

import hoist_estimator
from hoist_estimator.errors import BagError, InputError

if TYPE_CHECKING:
    from collections.abc import Mapping

    from rosbags.typesys.store import Typestore

__all__ = [
    "MSG_TYPES",
    "STD_TYPES",
    "DIAGNOSTIC_ARRAY",
    "find_msg_dir",
    "build_typestore",
    "resolve_msgtype",
    "make_message",
    "message_to_dict",
    "stamp_ns",
]

PACKAGE = "hoist_estimator"

MSG_TYPES: Mapping[str, str] = MappingProxyType(
    {
        name: f"{PACKAGE}/msg/{name}"
        for name in ("VesselMotion", "LoadPin", "CraneState", "HookLoadEstimate", "HookLoadAlarm")
    }
)
"""Short name -> full rosbags type name of the package's own messages (``msg/<Name>.msg``)."""

DIAGNOSTIC_ARRAY = "diagnostic_msgs/msg/DiagnosticArray"

STD_TYPES: Mapping[str, str] = MappingProxyType(
    {
        "DiagnosticArray": DIAGNOSTIC_ARRAY,
        "DiagnosticStatus": "diagnostic_msgs/msg/DiagnosticStatus",
        "KeyValue": "diagnostic_msgs/msg/KeyValue",
        "Header": "std_msgs/msg/Header",
        "Time": "builtin_interfaces/msg/Time",
    }
)
"""Short name -> full type name of the standard ROS 2 messages the package uses."""

_HEADER = "std_msgs/msg/Header"
_TIME = "builtin_interfaces/msg/Time"
_NS_PER_S = 1_000_000_000

# Integer ranges rosbags' CDR serializer accepts (note: rosbags packs ``byte`` as signed).
_INT_RANGES: Mapping[str, tuple[int, int]] = MappingProxyType(
    {
        "byte": (-(2**7), 2**7 - 1),
        "char": (0, 2**8 - 1),
        "int8": (-(2**7), 2**7 - 1),
        "uint8": (0, 2**8 - 1),
        "int16": (-(2**15), 2**15 - 1),
        "uint16": (0, 2**16 - 1),
        "int32": (-(2**31), 2**31 - 1),
        "uint32": (0, 2**32 - 1),
        "int64": (-(2**63), 2**63 - 1),
        "uint64": (0, 2**64 - 1),
    }
)
# numpy dtype rosbags uses for arrays/sequences of each primitive.
_ARRAY_DTYPES: Mapping[str, str] = MappingProxyType(
    {"bool": "bool", "byte": "uint8", "char": "uint8", "octet": "uint8"}
)


def find_msg_dir() -> Path:
    """Find the folder holding the package's ``.msg`` files.

    Looks, in order, at ``<repo>/msg`` beside the source package, at
    ``<sys.prefix>/share/hoist_estimator/msg`` (``pip install .``) and at
    ``share/hoist_estimator/msg`` under each entry of ``$AMENT_PREFIX_PATH`` (colcon / CMake).

    Returns
    -------
    pathlib.Path
        The first candidate folder that holds all five ``<Name>.msg`` files of :data:`MSG_TYPES`.

    Raises
    ------
    BagError
        No candidate holds them; the message lists the folders searched.
    """
    candidates = [Path(hoist_estimator.__file__).resolve().parent.parent / "msg"]
    candidates.append(Path(sys.prefix) / "share" / PACKAGE / "msg")
    for prefix in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep):
        if prefix:
            candidates.append(Path(prefix) / "share" / PACKAGE / "msg")
    for folder in candidates:
        if all((folder / f"{name}.msg").is_file() for name in MSG_TYPES):
            return folder
    searched = ", ".join(str(x) for x in dict.fromkeys(candidates))
    raise BagError(
        f"message definitions {', '.join(f'{x}.msg' for x in MSG_TYPES)} not found; "
        f"searched: {searched}"
    )


@functools.lru_cache(maxsize=None)
def build_typestore() -> Typestore:
    """Build the typestore: ROS 2 Kilted standard types plus the five ``msg/`` types.

    The result is cached (a pure function of the installed ``.msg`` files); treat it as
    read-only and do not ``register`` further types on it.

    Returns
    -------
    rosbags.typesys.store.Typestore
        Typestore knowing ``hoist_estimator/msg/<Name>`` for every name in :data:`MSG_TYPES`.

    Raises
    ------
    BagError
        The ``.msg`` files are not found or do not parse.
    """
    folder = find_msg_dir()
    typestore = get_typestore(Stores.ROS2_KILTED)
    types = {}
    for name, full in MSG_TYPES.items():
        path = folder / f"{name}.msg"
        try:
            types.update(get_types_from_msg(path.read_text(encoding="utf-8"), full))
        except (OSError, UnicodeDecodeError, TypesysError) as err:
            reason = str(err).strip().splitlines()[0] if str(err).strip() else type(err).__name__
            raise BagError(f"cannot parse message definition {path}: {reason}") from err
    typestore.register(types)
    return typestore


def resolve_msgtype(typestore: Typestore, name: str) -> str:
    """Full type name (``pkg/msg/Name``) for a short name of :data:`MSG_TYPES`/:data:`STD_TYPES`
    or a full name known to ``typestore``.

    Raises
    ------
    InputError
        The name is unknown.
    """
    full = MSG_TYPES.get(name) or STD_TYPES.get(name) or name
    if full not in typestore.fielddefs:
        raise InputError(
            f"unknown message type {name!r}; short names: {', '.join([*MSG_TYPES, *STD_TYPES])}"
        )
    return full


def _short(value: Any) -> str:
    """One-line, at most 60-character repr of a value for error messages."""
    text = " ".join(repr(value).split())
    return text if len(text) <= 60 else text[:57] + "..."


def _time_fields(t_ns: int) -> tuple[int, int]:
    """(sec, nanosec) of ``builtin_interfaces/Time`` for ``t_ns`` [ns]; floor division, as ROS."""
    if isinstance(t_ns, bool) or not isinstance(t_ns, (int, np.integer)):
        raise InputError(f"t_ns must be an integer number of nanoseconds, got {_short(t_ns)}")
    sec, nanosec = divmod(int(t_ns), _NS_PER_S)
    lo, hi = _INT_RANGES["int32"]
    if not lo <= sec <= hi:
        raise InputError(f"t_ns={t_ns} is outside the range of builtin_interfaces/Time")
    return sec, nanosec


def _header(typestore: Typestore, t_ns: int | None, frame_id: str) -> Any:
    sec, nanosec = _time_fields(0 if t_ns is None else t_ns)
    time = typestore.types[_TIME](sec=sec, nanosec=nanosec)
    return typestore.types[_HEADER](stamp=time, frame_id=str(frame_id))


def _convert_base(basetype: str, value: Any, where: str) -> Any:
    """Check and convert one primitive value (``where`` names the field in errors)."""
    if basetype in ("string", "wstring"):
        if not isinstance(value, str):
            raise InputError(f"{where} must be a string, got {_short(value)}")
        return value
    if basetype == "bool":
        is_flag = isinstance(value, (bool, np.bool_)) or (
            isinstance(value, (int, np.integer)) and value in (0, 1)
        )
        if not is_flag:
            raise InputError(f"{where} must be a bool, got {_short(value)}")
        return bool(value)
    if basetype.startswith("float"):
        try:
            return float(value)
        except (TypeError, ValueError):
            raise InputError(f"{where} must be a number, got {_short(value)}") from None
    lo, hi = _INT_RANGES.get(basetype, (0, 2**8 - 1))
    is_int = isinstance(value, (int, np.integer)) and not isinstance(value, (bool, np.bool_))
    if not is_int and not (isinstance(value, (float, np.floating)) and float(value).is_integer()):
        raise InputError(f"{where} must be an integer ({basetype}), got {_short(value)}")
    ivalue = int(value)
    if not lo <= ivalue <= hi:
        raise InputError(f"{where}={ivalue} is outside the {basetype} range [{lo}, {hi}]")
    return ivalue


def _base_default(basetype: str) -> Any:
    if basetype in ("string", "wstring"):
        return ""
    if basetype == "bool":
        return False
    if basetype.startswith("float"):
        return 0.0
    return 0


def _build(typestore: Typestore, msgtype: str, fields: Mapping[str, Any], where: str) -> Any:
    """Instance of ``msgtype`` from ``fields`` (values, nested dicts or messages), defaults else."""
    _, fielddefs = typestore.fielddefs[msgtype]
    names = [fname for fname, _ in fielddefs]
    if unknown := [x for x in fields if x not in names]:
        raise InputError(
            f"unknown field(s) {', '.join(unknown)} for {msgtype}; fields: {', '.join(names)}"
        )
    values = {}
    for fname, desc in fielddefs:
        fwhere = f"{where}.{fname}"
        values[fname] = _field_value(typestore, desc, fields.get(fname), fname in fields, fwhere)
    return typestore.types[msgtype](**values)


def _nested(typestore: Typestore, msgtype: str, value: Any, where: str) -> Any:
    if getattr(value, "__msgtype__", None) == msgtype:
        return value
    if isinstance(value, dict):
        return _build(typestore, msgtype, value, where)
    raise InputError(
        f"{where} must be a {msgtype} message or a dict of its fields, got {_short(value)}"
    )


def _field_value(typestore: Typestore, desc: Any, value: Any, given: bool, where: str) -> Any:
    kind, spec = desc
    if kind == Nodetype.BASE:
        basetype = spec[0]
        return _convert_base(basetype, value, where) if given else _base_default(basetype)
    if kind == Nodetype.NAME:
        if given:
            return _nested(typestore, spec, value, where)
        return _build(typestore, spec, {}, where)
    # ARRAY (fixed length) or SEQUENCE (unbounded or bounded).
    (subkind, subspec), length = spec
    fixed = kind == Nodetype.ARRAY
    if subkind == Nodetype.BASE and subspec[0] not in ("string", "wstring"):
        dtype = _ARRAY_DTYPES.get(subspec[0], subspec[0])
        if not given:
            return np.zeros(length if fixed else 0, dtype=dtype)
        if subspec[0].startswith("float"):
            try:
                array = np.array(value, dtype=dtype)
            except (TypeError, ValueError):
                raise InputError(f"{where} must be a 1-D sequence of numbers") from None
            if array.ndim != 1:
                raise InputError(f"{where} must be 1-D, got shape {array.shape}")
            return _check_length(array, fixed, length, where)
        try:
            items = [_convert_base(subspec[0], x, f"{where}[{i}]") for i, x in enumerate(value)]
        except TypeError:
            raise InputError(f"{where} must be a sequence, got {_short(value)}") from None
        array = np.asarray(items, dtype=dtype).reshape(-1)
    else:
        if not given:
            count = length if fixed else 0
            if subkind == Nodetype.BASE:
                return [_base_default(subspec[0])] * count
            return [_build(typestore, subspec, {}, f"{where}[{i}]") for i in range(count)]
        if isinstance(value, (str, bytes, dict)) or not hasattr(value, "__iter__"):
            raise InputError(f"{where} must be a sequence, got {_short(value)}")
        if subkind == Nodetype.BASE:
            array = [_convert_base(subspec[0], x, f"{where}[{i}]") for i, x in enumerate(value)]
        else:
            array = [_nested(typestore, subspec, x, f"{where}[{i}]") for i, x in enumerate(value)]
    return _check_length(array, fixed, length, where)


def _check_length(array: Any, fixed: bool, length: int, where: str) -> Any:
    if fixed and len(array) != length:
        raise InputError(f"{where} must have exactly {length} elements, got {len(array)}")
    if not fixed and length and len(array) > length:
        raise InputError(f"{where} must have at most {length} elements, got {len(array)}")
    return array


def make_message(
    typestore: Typestore,
    msgtype: str,
    t_ns: int | None = None,
    frame_id: str = "",
    **fields: Any,
) -> Any:
    """Build a message instance of one of our or a standard type.

    Parameters
    ----------
    typestore : Typestore
        Typestore from :func:`build_typestore` (or any knowing ``msgtype``).
    msgtype : str
        Short name (``"LoadPin"``, ``"DiagnosticArray"``) or full name
        (``"hoist_estimator/msg/LoadPin"``).
    t_ns : int, optional
        Header stamp [ns since epoch]; 0 when omitted. Only for types with a ``header`` field.
    frame_id : str
        Header ``frame_id``. Only for types with a ``header`` field.
    **fields
        Field values. Primitive sequences (``float64[]``) accept any 1-D sequence and become
        numpy arrays (float64 for ``float64[]``); nested messages accept a message instance or a
        dict of its fields. Fields not given take 0 / ``""`` / ``False`` / empty array, nested
        messages their own defaults.

    Returns
    -------
    object
        The rosbags dataclass instance.

    Raises
    ------
    InputError
        Unknown type or field name, a value of the wrong kind or out of its integer range, or
        ``t_ns``/``frame_id`` given for a type without header.
    """
    full = resolve_msgtype(typestore, msgtype)
    _, fielddefs = typestore.fielddefs[full]
    has_header = any(
        fname == "header" and desc == (Nodetype.NAME, _HEADER) for fname, desc in fielddefs
    )
    if has_header and "header" not in fields:
        fields["header"] = _header(typestore, t_ns, frame_id)
    elif t_ns is not None or frame_id:
        what = "has no header" if not has_header else "got an explicit header as well"
        raise InputError(f"t_ns/frame_id given but {full} {what}")
    return _build(typestore, full, fields, full.rsplit("/", 1)[-1])


def message_to_dict(msg: Any) -> dict[str, Any]:
    """Nested plain-Python view of a message: dicts for messages, lists for arrays/sequences.

    Field order follows the message definition; constants and ``__msgtype__`` are left out.
    Works on any dataclass message (rosbags instances of any typestore).
    """
    # rosbags declares constants and __msgtype__ as string-annotated ``ClassVar`` fields that
    # dataclasses does not recognise as class variables; leave them out by their annotation.
    return {
        x.name: _plain(getattr(msg, x.name))
        for x in dataclasses.fields(msg)
        if not str(x.type).startswith(("ClassVar", "typing.ClassVar"))
    }


def _plain(value: Any) -> Any:
    if hasattr(value, "__dataclass_fields__"):
        return message_to_dict(value)
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, (list, tuple)):
        return [_plain(x) for x in value]
    if isinstance(value, np.generic):
        return value.item()
    return value


def stamp_ns(msg: Any) -> int:
    """Header stamp of ``msg`` in integer nanoseconds since the epoch.

    Raises
    ------
    InputError
        The message has no ``header.stamp``.
    """
    try:
        stamp = msg.header.stamp
        return int(stamp.sec) * _NS_PER_S + int(stamp.nanosec)
    except AttributeError:
        msgtype = getattr(msg, "__msgtype__", type(msg).__name__)
        raise InputError(f"{msgtype} has no header stamp") from None
