"""Writing and reading rosbag2 bags (mcap or sqlite3 storage) with rosbags, without a ROS build.

Time in this module is integer nanoseconds since the epoch (``t_ns``): the bag's receive/log
time, which the writers here set to the time the caller passes. Conversion to float seconds
happens in the callers, once.

Every failure to read or write a bag raises :class:`~hoist_estimator.errors.BagError` with a
one-line message naming the path and the reason; the library's own exception is chained
(``raise BagError(...) from err``) for debugging.
"""
from __future__ import annotations

import contextlib
import os
import tempfile
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType
from typing import TYPE_CHECKING, Any

import numpy as np
import yaml
from rosbags.highlevel import AnyReader
from rosbags.interfaces import (
    Qos,
    QosDurability,
    QosHistory,
    QosLiveliness,
    QosReliability,
    QosTime,
)
from rosbags.rosbag2 import StoragePlugin, Writer

from hoist_estimator.errors import BagError, HoistEstimatorError, InputError
from hoist_estimator.io.outputs import bag_folder_problem, make_staging, remove_staging
from hoist_estimator.io.typestore import build_typestore, resolve_msgtype

if TYPE_CHECKING:
    from types import TracebackType

    from rosbags.interfaces import Connection
    from rosbags.typesys.store import Typestore

__all__ = [
    "QOS_PROFILES",
    "QosInfo",
    "TopicInfo",
    "BagInfo",
    "BagWriter",
    "open_bag",
    "read_messages",
]

_RMW_DEFAULT = QosTime(0, 0)  # deadline / lifespan / lease duration "default" (= infinite)


def _qos(reliability: QosReliability, durability: QosDurability, depth: int) -> Qos:
    return Qos(
        QosHistory.KEEP_LAST,
        depth,
        reliability,
        durability,
        _RMW_DEFAULT,
        _RMW_DEFAULT,
        QosLiveliness.SYSTEM_DEFAULT,
        _RMW_DEFAULT,
        False,
    )


QOS_PROFILES: Mapping[str, Qos] = MappingProxyType(
    {
        # rmw_qos_profile_sensor_data / rclpy SensorDataQoS (REP 2003 for sensor drivers).
        "sensor": _qos(QosReliability.BEST_EFFORT, QosDurability.VOLATILE, 5),
        # rmw_qos_profile_default / rclpy QoSProfile(depth=10).
        "reliable": _qos(QosReliability.RELIABLE, QosDurability.VOLATILE, 10),
        # latched topic: the last message is kept for late subscribers.
        "transient_local": _qos(QosReliability.RELIABLE, QosDurability.TRANSIENT_LOCAL, 1),
    }
)
"""Offered QoS profile stored in the bag for each ``qos=`` name of :meth:`BagWriter.add_topic`."""

_STORAGES: Mapping[str, StoragePlugin] = MappingProxyType(
    {"mcap": StoragePlugin.MCAP, "sqlite3": StoragePlugin.SQLITE3}
)
_MCAP_MAGIC = b"\x89MCAP0\r\n"
_SQLITE_MAGIC = b"SQLite format 3\x00"
_SUFFIX_STORAGE = MappingProxyType({".mcap": "mcap", ".db3": "sqlite3"})


@dataclass(frozen=True)
class QosInfo:
    """The QoS policies of one offered profile that decide whether endpoints connect.

    Attributes
    ----------
    reliability, durability, history : str
        Lower-case rosbag2 names, e.g. ``"best_effort"``, ``"volatile"``, ``"keep_last"``.
    depth : int
        History depth [messages].
    """

    reliability: str
    durability: str
    history: str
    depth: int

    @classmethod
    def from_qos(cls, qos: Qos) -> QosInfo:
        """From a rosbags :class:`~rosbags.interfaces.Qos`."""
        return cls(
            qos.reliability.name.lower(),
            qos.durability.name.lower(),
            qos.history.name.lower(),
            int(qos.depth),
        )

    @property
    def profile(self) -> str | None:
        """Name in :data:`QOS_PROFILES` this profile equals, or None."""
        for name, qos in QOS_PROFILES.items():
            if self == QosInfo.from_qos(qos):
                return name
        return None


@dataclass(frozen=True)
class TopicInfo:
    """One topic of a bag.

    Attributes
    ----------
    name : str
        Topic name, e.g. ``"/crane/ps/load_pin"``.
    msgtype : str
        Full message type, e.g. ``"hoist_estimator/msg/LoadPin"``.
    count : int
        Number of messages on the topic.
    qos : tuple of QosInfo
        Offered QoS profiles recorded for the topic (may be empty for foreign bags).
    """

    name: str
    msgtype: str
    count: int
    qos: tuple[QosInfo, ...] = ()


@dataclass(frozen=True)
class BagInfo:
    """Summary of a bag, as returned by :func:`open_bag`.

    Attributes
    ----------
    path : pathlib.Path
        The bag (rosbag2 directory, ``.mcap`` or ``.db3`` file).
    storage : str
        ``"mcap"`` or ``"sqlite3"``.
    start_ns, end_ns : int
        Time of the first and of the last message [ns since epoch]; both 0 for an empty bag.
    duration_s : float
        ``(end_ns - start_ns) / 1e9`` [s].
    topics : dict of str to TopicInfo
        Topics by name, sorted by name.
    message_count : int
        Messages in the bag, all topics.
    """

    path: Path
    storage: str
    start_ns: int
    end_ns: int
    duration_s: float
    topics: dict[str, TopicInfo] = field(default_factory=dict)
    message_count: int = 0


def _reason(err: BaseException) -> str:
    """One-line reason from a library exception."""
    text = " ".join(str(err).split())
    if not text:
        return type(err).__name__
    return text if len(text) <= 200 else text[:197] + "..."


def _yaml_reason(err: BaseException) -> str:
    """Short reason for a YAML parse error: the problem and its line."""
    problem = getattr(err, "problem", None)
    mark = getattr(err, "problem_mark", None)
    if problem and mark is not None:
        return f"{problem} at line {mark.line + 1}"
    return _reason(err)


@contextlib.contextmanager
def _bag_errors(path: Path, action: str) -> Iterator[None]:
    """Turn any exception of the bag libraries (rosbags, mcap, sqlite3, OS) into a BagError."""
    try:
        yield
    except HoistEstimatorError:
        raise
    except Exception as err:  # noqa: BLE001 - boundary to third-party readers of foreign data
        raise BagError(f"{action} {path}: {_reason(err)}") from err


# --------------------------------------------------------------------------------------------
# writing


class BagWriter:
    """Write a rosbag2 bag; nothing is left half-written.

    Use as a context manager. The bag is written into a temporary folder beside ``path`` and
    renamed to ``path`` only when the ``with`` block ends without an exception; otherwise the
    temporary folder is removed and a pre-existing ``path`` is left untouched. The temporary
    folder is marked with the writer's process id; one left by a killed run is removed the next
    time a bag is written to the same ``path`` (:mod:`hoist_estimator.io.outputs`).

    Parameters
    ----------
    path : str or pathlib.Path
        The rosbag2 directory to create (its storage file is ``<path>/<name>.mcap`` or ``.db3``).
    storage : {"mcap", "sqlite3"}
        Storage plugin.
    typestore : Typestore, optional
        Typestore to serialize with; default :func:`~hoist_estimator.io.typestore.build_typestore`.
    overwrite : bool
        Replace an existing ``path`` (only at the clean end of the ``with`` block). Only a bag
        folder is replaced: a ``metadata.yaml`` with rosbag2 metadata and the storage files it
        lists, nothing else.

    Raises
    ------
    BagError
        ``path`` exists and ``overwrite`` is False, or it is not a bag folder (raised here,
        before anything is written).
    InputError
        Unknown ``storage``.

    Examples
    --------
    >>> ts = build_typestore()                                          # doctest: +SKIP
    >>> with BagWriter(tmp / "run1") as bag:                            # doctest: +SKIP
    ...     bag.add_topic("/crane/ps/load_pin", "LoadPin", qos="sensor")
    ...     bag.write("/crane/ps/load_pin", t_ns, make_message(ts, "LoadPin", t_ns, pin_force=1e6))
    """

    def __init__(
        self,
        path: str | os.PathLike[str],
        storage: str = "mcap",
        typestore: Typestore | None = None,
        overwrite: bool = False,
    ) -> None:
        self.path = Path(path)
        if storage not in _STORAGES:
            raise InputError(
                f"unknown bag storage {storage!r}; expected one of {', '.join(_STORAGES)}"
            )
        self.storage = storage
        self.overwrite = bool(overwrite)
        if self._target_exists():
            if not self.overwrite:
                raise BagError(f"cannot write bag {self.path}: it exists already (use overwrite)")
            self._check_replaceable()
        self.typestore = build_typestore() if typestore is None else typestore
        self._staging: Path | None = None
        self._writer: Writer | None = None
        self._connections: dict[str, Connection] = {}

    def _target_exists(self) -> bool:
        return self.path.exists() or self.path.is_symlink()

    def _check_replaceable(self) -> None:
        """Only a bag folder (metadata.yaml and its storage files, nothing else) is replaced."""
        problem = bag_folder_problem(self.path)
        if problem is not None:
            raise BagError(f"cannot write bag {self.path}: it exists and {problem}; only a bag "
                           "is replaced")

    def __enter__(self) -> BagWriter:
        if self._writer is not None or self._staging is not None:
            raise BagError(f"cannot write bag {self.path}: writer is already open")
        with _bag_errors(self.path, "cannot write bag"):
            self._staging = make_staging(self.path.parent, self.path.name, ".partial")
            try:
                writer = Writer(
                    self._staging / self.path.name,
                    version=9,
                    storage_plugin=_STORAGES[self.storage],
                )
                writer.open()
            except BaseException:
                remove_staging(self._staging)
                self._staging = None
                raise
        self._writer = writer
        return self

    def _open_writer(self) -> Writer:
        if self._writer is None:
            raise BagError(f"cannot write bag {self.path}: BagWriter is not open (use 'with')")
        return self._writer

    def add_topic(self, topic: str, msgtype: str, qos: str = "sensor") -> Connection:
        """Add a topic (rosbag2 connection) with its offered QoS profile.

        Parameters
        ----------
        topic : str
            Topic name, e.g. ``"/mru/motion"``.
        msgtype : str
            Short (``"VesselMotion"``, ``"DiagnosticArray"``) or full message type name.
        qos : {"sensor", "reliable", "transient_local"}
            Offered QoS profile stored with the topic, see :data:`QOS_PROFILES`.

        Returns
        -------
        rosbags.interfaces.Connection
            The connection (also reachable by topic name through :meth:`write`).

        Raises
        ------
        InputError
            Unknown type or QoS name, or the topic was added already.
        """
        writer = self._open_writer()
        full = resolve_msgtype(self.typestore, msgtype)
        if qos not in QOS_PROFILES:
            raise InputError(
                f"unknown QoS profile {qos!r}; expected one of {', '.join(QOS_PROFILES)}"
            )
        if topic in self._connections:
            raise InputError(f"topic {topic} was added to bag {self.path} already")
        with _bag_errors(self.path, "cannot write bag"):
            connection = writer.add_connection(
                topic, full, typestore=self.typestore, offered_qos_profiles=[QOS_PROFILES[qos]]
            )
        self._connections[topic] = connection
        return connection

    def write(self, topic: str, t_ns: int, msg: Any) -> None:
        """Serialize ``msg`` (CDR) and write it on ``topic`` at time ``t_ns`` [ns since epoch].

        Raises
        ------
        InputError
            Topic not added, message of another type, ``t_ns`` not a non-negative integer, or a
            field value that cannot be serialized.
        """
        writer = self._open_writer()
        connection = self._connections.get(topic)
        if connection is None:
            raise InputError(f"topic {topic} was not added to bag {self.path} (use add_topic)")
        msgtype = getattr(msg, "__msgtype__", type(msg).__name__)
        if msgtype != connection.msgtype:
            raise InputError(f"topic {topic} carries {connection.msgtype}, got a {msgtype}")
        is_int = isinstance(t_ns, (int, np.integer)) and not isinstance(t_ns, (bool, np.bool_))
        if not is_int or t_ns < 0 or t_ns >= 2**63:
            shown = " ".join(repr(t_ns).split())[:60]
            raise InputError(f"t_ns must be a non-negative integer [ns], got {shown}")
        try:
            data = self.typestore.serialize_cdr(msg, connection.msgtype)
        except Exception as err:  # noqa: BLE001 - serializer errors are bad field values
            raise InputError(f"cannot serialize {msgtype} for {topic}: {_reason(err)}") from err
        with _bag_errors(self.path, "cannot write bag"):
            writer.write(connection, int(t_ns), data)

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc_val: BaseException | None,
        exc_tb: TracebackType | None,
    ) -> bool:
        writer, self._writer = self._writer, None
        staging, self._staging = self._staging, None
        self._connections = {}
        try:
            if writer is None:
                return False
            if exc_type is None:
                with _bag_errors(self.path, "cannot write bag"):
                    writer.close()
                assert staging is not None
                self._install(staging / self.path.name, staging)
            else:
                with contextlib.suppress(Exception):
                    writer.abort()
        finally:
            remove_staging(staging)
        return False

    def _install(self, built: Path, staging: Path) -> None:
        """Move the finished bag ``built`` to ``self.path`` (replacing it if allowed)."""
        with _bag_errors(self.path, "cannot write bag"):
            if not self._target_exists():
                os.replace(built, self.path)
                return
            if not self.overwrite:
                raise BagError(f"cannot write bag {self.path}: it exists already (use overwrite)")
            self._check_replaceable()
            old = staging / f"{self.path.name}.old"
            os.replace(self.path, old)
            try:
                os.replace(built, self.path)
            except BaseException:
                os.replace(old, self.path)
                raise


# --------------------------------------------------------------------------------------------
# reading


def _read_head_tail(path: Path, size: int) -> tuple[bytes, bytes, int]:
    with path.open("rb") as stream:
        head = stream.read(size)
        length = stream.seek(0, os.SEEK_END)
        stream.seek(max(0, length - size))
        tail = stream.read(size)
    return head, tail, length


def _check_storage_file(path: Path, storage: str, bag: Path) -> None:
    """Check the magic bytes of one storage file; BagError naming ``bag`` if wrong."""
    if not path.is_file():
        raise BagError(f"cannot read bag {bag}: storage file {path.name} is missing")
    with _bag_errors(bag, "cannot read bag"):
        if storage == "mcap":
            head, tail, length = _read_head_tail(path, len(_MCAP_MAGIC))
            if length == 0:
                raise BagError(f"cannot read bag {bag}: {path.name} is empty")
            if head != _MCAP_MAGIC:
                raise BagError(f"cannot read bag {bag}: {path.name} is not an MCAP file")
            if tail != _MCAP_MAGIC or length < 2 * len(_MCAP_MAGIC):
                raise BagError(f"cannot read bag {bag}: {path.name} is truncated (no MCAP footer)")
        else:
            head, _, length = _read_head_tail(path, len(_SQLITE_MAGIC))
            if length == 0:
                raise BagError(f"cannot read bag {bag}: {path.name} is empty")
            if head != _SQLITE_MAGIC:
                raise BagError(f"cannot read bag {bag}: {path.name} is not an SQLite database")


# --------------------------------------------------------------------------------------------
# compressed bags: decompression is bounded

#: Largest ratio of decompressed to compressed bytes accepted when reading a compressed bag
#: (rosbag2 file or message compression, MCAP chunk compression). Sensor bags compress by
#: 5-10x with zstd (this package's bags: 6.4x); a decompression bomb by 1000x and more.
MAX_DECOMPRESSION_RATIO = 200

#: Decompressed bytes always accepted, whatever the ratio (a small file of constant values).
DECOMPRESSION_SLACK_BYTES = 64 * 2**20

#: The same floor for a single compressed message or MCAP chunk.
_PIECE_SLACK_BYTES = 8 * 2**20

try:  # Python 3.14 has compression.zstd; rosbags pulls in backports.zstd before that
    from compression import zstd as _zstd  # type: ignore[import-not-found]
except ImportError:  # pragma: no cover - depends on the Python version
    from backports import zstd as _zstd  # type: ignore[import-not-found,no-redef]


class DecompressionLimitError(Exception):
    """Compressed data that expand beyond :data:`MAX_DECOMPRESSION_RATIO` (internal; turned
    into a one-line :class:`BagError` naming the bag)."""


def _decompression_limit(compressed_bytes: int, slack: int = DECOMPRESSION_SLACK_BYTES) -> int:
    return MAX_DECOMPRESSION_RATIO * int(compressed_bytes) + slack


def _limit_message(limit: int) -> str:
    return (f"compressed data expand beyond {limit / 2**20:.0f} MiB ({MAX_DECOMPRESSION_RATIO} x "
            "their size and a margin): refused as a decompression bomb")


def _zstd_bounded(data: bytes, limit: int) -> bytes:
    """Decompress every zstd frame of ``data``; DecompressionLimitError beyond ``limit`` bytes."""
    parts: list[bytes] = []
    total = 0
    rest = bytes(data)
    while rest:
        decompressor = _zstd.ZstdDecompressor()
        chunk = rest
        while True:
            piece = decompressor.decompress(chunk, max_length=limit + 1 - total)
            chunk = b""
            total += len(piece)
            if total > limit:
                raise DecompressionLimitError(_limit_message(limit))
            parts.append(piece)
            if decompressor.eof:
                break
            if decompressor.needs_input:
                raise ValueError("truncated zstd data")
        rest = decompressor.unused_data
    return b"".join(parts)


def _lz4_bounded(data: bytes, limit: int) -> bytes:
    """Decompress an LZ4 frame; DecompressionLimitError beyond ``limit`` bytes."""
    from lz4.frame import LZ4FrameDecompressor  # type: ignore[import-untyped]

    decompressor = LZ4FrameDecompressor()
    parts: list[bytes] = []
    total = 0
    chunk = bytes(data)
    while True:
        piece = decompressor.decompress(chunk, max_length=limit + 1 - total)
        chunk = b""
        total += len(piece)
        if total > limit:
            raise DecompressionLimitError(_limit_message(limit))
        parts.append(piece)
        if decompressor.eof or decompressor.needs_input:
            break
    return b"".join(parts)


def _chunk_limit(data: bytes, size: int) -> int:
    """Bytes an MCAP chunk may expand to: its declared size, if that is within the bound."""
    limit = _decompression_limit(len(data), _PIECE_SLACK_BYTES)
    if size > limit:
        raise DecompressionLimitError(
            f"an MCAP chunk declares {size} bytes from {len(data)} compressed: "
            + _limit_message(limit))
    return size


class _BoundedZstdModule:
    """Stands in for the zstd module in rosbags' rosbag2 reader: per-message decompression is
    bounded (the file mode never reaches it: :func:`_readable` decompresses files itself)."""

    def __getattr__(self, name: str) -> Any:
        return getattr(_zstd, name)

    @staticmethod
    def decompress(data: bytes, *args: Any, **kwargs: Any) -> bytes:
        return _zstd_bounded(data, _decompression_limit(len(data), _PIECE_SLACK_BYTES))


def _install_bounded_decompressors() -> None:
    """rosbags decompresses without a bound (a small zstd bag once wrote 0.96 GB to /tmp);
    its reader's decompressors are replaced by bounded ones."""
    from rosbags.rosbag2 import reader as rosbag2_reader
    from rosbags.rosbag2 import storage_mcap

    storage_mcap.DECOMPRESSORS["zstd"] = lambda x, size: _zstd_bounded(x, _chunk_limit(x, size))
    storage_mcap.DECOMPRESSORS["lz4"] = lambda x, size: _lz4_bounded(x, _chunk_limit(x, size))
    rosbag2_reader.zstd = _BoundedZstdModule()  # type: ignore[attr-defined]


_install_bounded_decompressors()

#: Name (in the system's temporary folder) of the folders a compressed bag is unpacked into.
_UNPACK_NAME = "hoist_estimator-bag"


def _unpack_file(src: Path, dst: Path, bag: Path) -> None:
    """Stream-decompress one zstd storage file, bounded by its size."""
    limit = _decompression_limit(src.stat().st_size)
    total = 0
    with src.open("rb") as raw, _zstd.open(raw, "rb") as infile, dst.open("wb") as outfile:
        while block := infile.read(2**20):
            total += len(block)
            if total > limit:
                raise BagError(f"cannot read bag {bag}: {src.name}: {_limit_message(limit)}")
            outfile.write(block)


@contextlib.contextmanager
def _readable(path: Path) -> Iterator[Path]:
    """The bag to hand to rosbags: ``path`` itself, or for a file-compressed rosbag2 folder an
    uncompressed copy in a marked temporary folder (bounded, removed afterwards; one left by a
    killed run is removed by the next)."""
    meta = _compressed_metadata(path)
    if meta is None or str(meta["rosbag2_bagfile_information"].get(
            "compression_mode", "")).lower() != "file":
        yield path
        return
    info = meta["rosbag2_bagfile_information"]
    if str(info.get("compression_format", "")).lower() != "zstd":
        raise BagError(f"cannot read bag {path}: unsupported compression format "
                       f"{info.get('compression_format')!r} (zstd only)")
    with _bag_errors(path, "cannot read bag"):
        staging = make_staging(tempfile.gettempdir(), _UNPACK_NAME, ".unpacked")
    try:
        bag = staging / path.name
        with _bag_errors(path, "cannot read bag"):
            bag.mkdir()
            names = []
            for name in info["relative_file_paths"]:
                src = path / Path(name).name
                if not src.is_file():
                    raise BagError(f"cannot read bag {path}: storage file {src.name} is missing")
                out_name = src.name[:-5] if src.name.endswith(".zstd") else src.name + ".raw"
                _unpack_file(src, bag / out_name, path)
                _check_storage_file(bag / out_name, info["storage_identifier"], path)
                names.append(out_name)
            info = dict(info, relative_file_paths=names, compression_mode="",
                        compression_format="")
            if isinstance(info.get("files"), list):
                info["files"] = [dict(f, path=n) if isinstance(f, dict) else f
                                 for f, n in zip(info["files"], names)]
            (bag / "metadata.yaml").write_text(
                yaml.safe_dump({"rosbag2_bagfile_information": info}, sort_keys=False),
                encoding="utf-8")
        yield bag
    finally:
        remove_staging(staging)


def _compressed_metadata(path: Path) -> dict | None:
    """The metadata of a rosbag2 folder with compressed storage, else None."""
    if not path.is_dir():
        return None
    try:
        meta = yaml.safe_load((path / "metadata.yaml").read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, yaml.YAMLError):
        return None
    info = meta.get("rosbag2_bagfile_information") if isinstance(meta, dict) else None
    if not isinstance(info, dict) or info.get("compression_mode") in (None, "", "none", "NONE"):
        return None
    return meta


def _check_source(path: Path) -> str:
    """Check that ``path`` looks like a rosbag2 bag; return its storage (``mcap``/``sqlite3``)."""
    if not path.exists():
        raise BagError(f"cannot read bag {path}: no such file or directory")
    if path.is_dir():
        metapath = path / "metadata.yaml"
        if not metapath.is_file():
            what = "empty directory" if not any(path.iterdir()) else "no metadata.yaml"
            raise BagError(f"cannot read bag {path}: not a rosbag2 bag ({what})")
        try:
            meta = yaml.safe_load(metapath.read_text(encoding="utf-8"))
        except (OSError, UnicodeDecodeError, yaml.YAMLError) as err:
            reason = _yaml_reason(err)
            raise BagError(f"cannot read bag {path}: corrupt metadata.yaml ({reason})") from err
        info = meta.get("rosbag2_bagfile_information") if isinstance(meta, dict) else None
        if not isinstance(info, dict):
            raise BagError(f"cannot read bag {path}: metadata.yaml is not rosbag2 metadata")
        storage = info.get("storage_identifier")
        if storage not in _STORAGES:
            raise BagError(
                f"cannot read bag {path}: unsupported storage {storage!r} in metadata.yaml"
            )
        files = info.get("relative_file_paths")
        if not isinstance(files, list) or not files or not all(isinstance(x, str) for x in files):
            raise BagError(f"cannot read bag {path}: metadata.yaml lists no storage files")
        if info.get("compression_mode") not in (None, "", "none", "NONE"):
            return storage  # compressed storage files: let rosbags check them
        for name in files:
            _check_storage_file(path / Path(name).name, storage, path)
        return storage
    storage = _SUFFIX_STORAGE.get(path.suffix)
    if storage is None:
        raise BagError(
            f"cannot read bag {path}: not a rosbag2 bag "
            "(expected a directory with metadata.yaml, a .mcap or a .db3 file)"
        )
    _check_storage_file(path, storage, path)
    return storage


def _topic_counts(reader: AnyReader) -> dict[str, int]:
    counts: dict[str, int] = {}
    for connection in reader.connections:
        counts[connection.topic] = counts.get(connection.topic, 0) + connection.msgcount
    return counts


def _check_counts(path: Path, expected: Mapping[str, int], seen: Mapping[str, int]) -> None:
    bad = [f"{topic} {seen.get(topic, 0)} of {count}" for topic, count in expected.items()
           if seen.get(topic, 0) != count]
    if bad:
        raise BagError(
            f"cannot read bag {path}: truncated or inconsistent, messages read vs. indexed: "
            + ", ".join(bad)
        )


def _topic_infos(reader: AnyReader) -> dict[str, TopicInfo]:
    topics: dict[str, TopicInfo] = {}
    for name, info in sorted(reader.topics.items()):
        qos: list[QosInfo] = []
        for connection in info.connections:
            for profile in getattr(connection.ext, "offered_qos_profiles", ()) or ():
                item = QosInfo.from_qos(profile)
                if item not in qos:
                    qos.append(item)
        topics[name] = TopicInfo(name, info.msgtype or "", int(info.msgcount), tuple(qos))
    return topics


def _any_reader(path: Path) -> AnyReader:
    """AnyReader on one bag; types from the bag's definitions, else the installed ones."""
    return AnyReader([path], default_typestore=build_typestore())


def open_bag(path: str | os.PathLike[str], verify: bool = True) -> BagInfo:
    """Open a bag and summarise it.

    Parameters
    ----------
    path : str or pathlib.Path
        A rosbag2 directory (``metadata.yaml`` + storage files) or a single ``.mcap``/``.db3`` file.
    verify : bool
        Read through all messages (without decoding) and check that the per-topic counts and the
        time range match the bag's metadata/index, detecting truncated or tampered bags. Costs one
        pass over the raw data.

    Returns
    -------
    BagInfo

    Raises
    ------
    BagError
        The path is missing, not a bag (foreign file, empty directory, corrupt metadata), the bag
        is truncated or its counts/time range are inconsistent.
    """
    path = Path(path)
    storage = _check_source(path)
    with _readable(path) as source, _bag_errors(path, "cannot read bag"), \
            _any_reader(source) as reader:
        topics = _topic_infos(reader)
        message_count = int(reader.message_count)
        if message_count:
            start_ns, end_ns = int(reader.start_time), int(reader.end_time) - 1
        else:
            start_ns = end_ns = 0
        if sum(x.count for x in topics.values()) != message_count:
            raise BagError(
                f"cannot read bag {path}: metadata message count {message_count} does not match "
                f"the sum over topics {sum(x.count for x in topics.values())}"
            )
        if start_ns > end_ns:
            raise BagError(f"cannot read bag {path}: start time {start_ns} after end time {end_ns}")
        if verify:
            seen: dict[str, int] = {}
            first = last = None
            previous = -(2**63)
            for connection, t_ns, _ in reader.messages():
                seen[connection.topic] = seen.get(connection.topic, 0) + 1
                if t_ns < previous:
                    raise BagError(f"cannot read bag {path}: messages are not in time order")
                previous = t_ns
                first = t_ns if first is None else first
                last = t_ns
            _check_counts(path, {k: v.count for k, v in topics.items()}, seen)
            if first is not None and (first, last) != (start_ns, end_ns):
                raise BagError(
                    f"cannot read bag {path}: messages span [{first}, {last}] ns but metadata "
                    f"says [{start_ns}, {end_ns}] ns"
                )
    return BagInfo(
        path=path,
        storage=storage,
        start_ns=start_ns,
        end_ns=end_ns,
        duration_s=(end_ns - start_ns) / 1e9,
        topics=topics,
        message_count=message_count,
    )


def read_messages(
    path: str | os.PathLike[str],
    topics: Sequence[str] | None = None,
    typestore: Typestore | None = None,
) -> Iterator[tuple[str, int, Any]]:
    """Iterate over a bag's messages in time order, decoded.

    Parameters
    ----------
    path : str or pathlib.Path
        A rosbag2 directory or a single ``.mcap``/``.db3`` file.
    topics : sequence of str, optional
        Topics to read; all when None.
    typestore : Typestore, optional
        Decode with this typestore (e.g. :func:`build_typestore`, so the messages are instances
        of its classes); the bag's type hashes must then match it. Default: decode with the
        definitions embedded in the bag (the installed ones if it has none).

    Yields
    ------
    topic : str
    t_ns : int
        Bag (log) time [ns since epoch].
    msg : object
        Decoded rosbags message.

    Raises
    ------
    BagError
        As :func:`open_bag`; a requested topic not in the bag (the message lists those present);
        a message that does not decode; after the last message, if fewer or more messages were
        read than the bag's metadata/index counts (truncated bag). For an all-or-nothing check
        before consuming, call :func:`open_bag` first.
    """
    path = Path(path)
    if isinstance(topics, str):
        topics = [topics]
    _check_source(path)
    with _readable(path) as source, _bag_errors(path, "cannot read bag"), \
            _any_reader(source) as reader:
        present = sorted({x.topic for x in reader.connections})
        wanted = list(dict.fromkeys(present if topics is None else topics))
        if missing := [x for x in wanted if x not in present]:
            raise BagError(
                f"bag {path} has no topic {', '.join(missing)}; "
                f"topics: {', '.join(present) or '(none)'}"
            )
        connections = [x for x in reader.connections if x.topic in wanted]
        if typestore is not None:
            _check_types(path, connections, typestore)
            decode = typestore.deserialize_cdr
        else:
            decode = reader.deserialize
        expected = {k: v for k, v in _topic_counts(reader).items() if k in wanted}
        seen: dict[str, int] = {}
        previous = -(2**63)
        if connections:
            for connection, t_ns, raw in reader.messages(connections=connections):
                if t_ns < previous:
                    raise BagError(f"cannot read bag {path}: messages are not in time order")
                previous = t_ns
                seen[connection.topic] = seen.get(connection.topic, 0) + 1
                msg = decode(raw, connection.msgtype)
                yield connection.topic, int(t_ns), msg
        _check_counts(path, expected, seen)


def _check_types(path: Path, connections: Sequence[Connection], typestore: Typestore) -> None:
    for connection in connections:
        if connection.msgtype not in typestore.fielddefs:
            raise BagError(
                f"cannot read bag {path}: type {connection.msgtype} of {connection.topic} "
                "is unknown to the typestore"
            )
        if connection.digest and connection.digest.startswith("RIHS01_"):
            if typestore.hash_rihs01(connection.msgtype) != connection.digest:
                raise BagError(
                    f"cannot read bag {path}: type {connection.msgtype} of {connection.topic} "
                    "differs from the installed definition (type hash mismatch)"
                )
