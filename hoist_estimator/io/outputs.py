"""Where the commands write: checks that run before anything is written, and staging folders.

The rule the commands follow: nothing a command did not write is ever deleted.

* An output path equal to an input, inside one, or holding one is refused
  (:func:`check_not_an_input`): ``replay B --out B --overwrite`` must not destroy ``B``.
* An existing output is replaced only with ``overwrite`` and only if it is what the command
  writes: a rosbag2 bag folder holding nothing but its ``metadata.yaml`` and storage files
  (:func:`is_bag_folder`), or a PNG file (:func:`check_file_output`). A report folder is
  replaced only if the tool wrote it (:mod:`hoist_estimator.diagnosis.report` marks it).
* Everything is written into a *staging* folder beside the target (:func:`make_staging`) and
  renamed into place at the end. A staging folder carries a marker with the writing process's
  id; a run that was killed leaves it behind, and the next run for the same target removes it
  (:func:`clean_stale_staging`) once that process is gone. Nothing without the marker is
  touched.

Every refusal is an :class:`~hoist_estimator.errors.InputError` with one line naming the
option and the path.
"""
from __future__ import annotations

import json
import os
import shutil
import socket
import tempfile
from collections.abc import Iterable
from pathlib import Path

import yaml

from hoist_estimator.errors import InputError

__all__ = [
    "STAGING_MARKER",
    "PNG_MAGIC",
    "check_not_an_input",
    "check_writable_parent",
    "check_bag_output",
    "check_file_output",
    "is_bag_folder",
    "bag_folder_problem",
    "make_staging",
    "clean_stale_staging",
    "remove_staging",
]

#: File inside every staging folder: which process made it (JSON ``{"pid", "host"}``).
STAGING_MARKER = ".hoist_estimator_staging"

#: First bytes of a PNG file.
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def _real(path: str | os.PathLike[str]) -> Path:
    return Path(os.path.realpath(os.path.abspath(os.fspath(path))))


def _inside(inner: Path, outer: Path) -> bool:
    return inner == outer or outer in inner.parents


def check_not_an_input(out: str | os.PathLike[str], inputs: Iterable[str | os.PathLike[str] | None],
                       option: str = "--out") -> None:
    """Refuse an output that is an input, lies inside one, or holds one (symlinks resolved).

    Raises
    ------
    InputError
        ``"--out B: is the input B"``, ``"... lies inside the input B"``, ``"... holds the
        input B"``.
    """
    target = _real(out)
    for item in inputs:
        if item is None:
            continue
        source = _real(item)
        if target == source:
            raise InputError(f"{option} {out}: is the input {item}; choose another path")
        if _inside(target, source):
            raise InputError(f"{option} {out}: lies inside the input {item}; choose another path")
        if _inside(source, target):
            raise InputError(f"{option} {out}: holds the input {item}; choose another path")


def check_writable_parent(out: str | os.PathLike[str], option: str) -> None:
    """Refuse an output whose nearest existing parent is not a writable folder."""
    parent = Path(os.path.abspath(os.fspath(out))).parent
    while not parent.exists() and parent != parent.parent:
        parent = parent.parent
    if not parent.is_dir() or not os.access(parent, os.W_OK | os.X_OK):
        raise InputError(f"{option} {out}: cannot create it in {parent} (not a writable folder)")
    try:  # access() says yes to root on a read-only mount; nothing is written to find out
        read_only = bool(os.statvfs(parent).f_flag & os.ST_RDONLY)
    except (OSError, AttributeError):
        read_only = False
    if read_only:
        raise InputError(f"{option} {out}: cannot create it in {parent} (a read-only file "
                         "system)")


def bag_folder_problem(path: str | os.PathLike[str]) -> str | None:
    """Why ``path`` is not a rosbag2 bag folder that may be replaced, or None if it is one.

    A replaceable bag folder is a real directory (not a symlink) holding a ``metadata.yaml``
    with ``rosbag2_bagfile_information`` and nothing but that file and the storage files it
    lists.
    """
    p = Path(path)
    if p.is_symlink():
        return "is a symbolic link"
    if not p.is_dir():
        return "is a file, not a rosbag2 bag folder"
    meta = p / "metadata.yaml"
    if not meta.is_file():
        return "is a folder without metadata.yaml, not a rosbag2 bag"
    try:
        data = yaml.safe_load(meta.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, yaml.YAMLError):
        return "has an unreadable metadata.yaml, not a rosbag2 bag"
    info = data.get("rosbag2_bagfile_information") if isinstance(data, dict) else None
    files = info.get("relative_file_paths") if isinstance(info, dict) else None
    if not isinstance(files, list) or not all(isinstance(x, str) for x in files):
        return "has a metadata.yaml that is not rosbag2 metadata"
    allowed = {"metadata.yaml"} | {Path(x).name for x in files}
    try:
        entries = sorted(os.listdir(p))
    except OSError as err:
        return f"cannot be listed ({err.strerror or err})"
    others = [x for x in entries if x not in allowed]
    if others:
        shown = ", ".join(others[:3]) + (", ..." if len(others) > 3 else "")
        return f"holds files that are not part of the bag ({shown})"
    for name in entries:
        if (p / name).is_dir() or (p / name).is_symlink():
            return f"holds a folder or link {name}, not a bag's storage file"
    return None


def is_bag_folder(path: str | os.PathLike[str]) -> bool:
    """Whether ``path`` is a rosbag2 bag folder holding only the bag (see
    :func:`bag_folder_problem`)."""
    return bag_folder_problem(path) is None


def _exists(path: Path) -> bool:
    return path.exists() or path.is_symlink()


def check_bag_output(out: str | os.PathLike[str], *, overwrite: bool,
                     inputs: Iterable[str | os.PathLike[str] | None] = (),
                     option: str = "--out") -> None:
    """Check a bag output before anything runs: not an input, a writable place, and if it
    exists, ``overwrite`` given and it is a bag folder (nothing else is ever replaced).

    Raises
    ------
    InputError
        One line naming ``option`` and the path.
    """
    check_not_an_input(out, inputs, option)
    path = Path(out)
    if _exists(path):
        if not overwrite:
            raise InputError(f"{option} {out} exists already (use --overwrite to replace it)")
        problem = bag_folder_problem(path)
        if problem is not None:
            raise InputError(f"{option} {out} {problem}; --overwrite replaces only a bag")
    check_writable_parent(out, option)


def check_file_output(out: str | os.PathLike[str], *, overwrite: bool,
                      inputs: Iterable[str | os.PathLike[str] | None] = (),
                      option: str = "--plot", magic: bytes = PNG_MAGIC,
                      kind: str = "PNG image") -> None:
    """Check a single-file output (a figure): not an input, not a folder, a writable place,
    and if it exists, ``overwrite`` given and the file starts with ``magic``.

    Raises
    ------
    InputError
        One line naming ``option`` and the path.
    """
    check_not_an_input(out, inputs, option)
    path = Path(out)
    if path.is_dir():
        raise InputError(f"{option} {out} is a folder; give a file name "
                         f"(e.g. {Path(out) / 'lift.png'})")
    if _exists(path):
        if not overwrite:
            raise InputError(f"{option} {out} exists already (use --overwrite to replace it)")
        if path.is_symlink() or not path.is_file():
            raise InputError(f"{option} {out} is not a regular file; not replacing it")
        try:
            with path.open("rb") as f:
                head = f.read(len(magic))
        except OSError as err:
            raise InputError(f"{option} {out}: cannot read it ({err.strerror or err})") from None
        if head != magic:
            raise InputError(f"{option} {out} exists and is not a {kind}; --overwrite replaces "
                             f"only a {kind}")
    check_writable_parent(out, option)


# --------------------------------------------------------------------------------------------
# staging folders


def _host() -> str:
    try:
        return socket.gethostname()
    except OSError:  # pragma: no cover - no host name
        return ""


def make_staging(parent: str | os.PathLike[str], name: str, suffix: str) -> Path:
    """Create a marked staging folder ``parent/.<name>.<pid>.<random><suffix>`` (mode 0700).

    Leftovers of earlier killed runs for the same ``name`` are removed first
    (:func:`clean_stale_staging`).
    """
    parent = Path(parent)
    parent.mkdir(parents=True, exist_ok=True)
    clean_stale_staging(parent, name)
    folder = Path(tempfile.mkdtemp(prefix=f".{name}.{os.getpid()}.", suffix=suffix, dir=parent))
    try:
        (folder / STAGING_MARKER).write_text(
            json.dumps({"pid": os.getpid(), "host": _host()}) + "\n", encoding="utf-8")
    except BaseException:
        shutil.rmtree(folder, ignore_errors=True)
        raise
    return folder


def _alive(pid: int) -> bool:
    if pid == os.getpid():
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True  # someone else's live process
    except OSError:
        return True
    return True


def clean_stale_staging(parent: str | os.PathLike[str], name: str) -> list[Path]:
    """Remove staging folders for ``name`` in ``parent`` whose process is gone.

    Only folders named ``.<name>.<pid>.*`` that hold a :data:`STAGING_MARKER` written on this
    host by a process that no longer runs are removed; anything else is left alone.

    Returns
    -------
    list of Path
        The folders removed.
    """
    parent = Path(parent)
    prefix = f".{name}."
    removed: list[Path] = []
    try:
        entries = list(os.scandir(parent))
    except OSError:
        return removed
    for entry in entries:
        if not entry.name.startswith(prefix):
            continue
        pid_text = entry.name[len(prefix):].split(".", 1)[0]
        if not pid_text.isdigit():
            continue
        folder = Path(entry.path)
        try:
            if not entry.is_dir(follow_symlinks=False):
                continue
            marker = json.loads((folder / STAGING_MARKER).read_text(encoding="utf-8"))
        except (OSError, ValueError):
            continue
        if not isinstance(marker, dict) or marker.get("pid") != int(pid_text):
            continue
        if marker.get("host") != _host() or _alive(int(pid_text)):
            continue
        shutil.rmtree(folder, ignore_errors=True)
        removed.append(folder)
    return removed


def remove_staging(folder: str | os.PathLike[str] | None) -> None:
    """Remove a staging folder made by :func:`make_staging` (only if it carries the marker)."""
    if folder is None:
        return
    folder = Path(folder)
    if (folder / STAGING_MARKER).is_file() and not folder.is_symlink():
        shutil.rmtree(folder, ignore_errors=True)
