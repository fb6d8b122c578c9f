"""The bags of a batch: bag paths and folders searched for bags, and each lift's date."""
from __future__ import annotations

import os
from collections.abc import Iterable
from pathlib import Path

from hoist_estimator.errors import InputError

__all__ = ["BAG_SUFFIXES", "find_bags", "bag_names", "lift_start_ns"]

#: Single-file bags (mcap, sqlite3).
BAG_SUFFIXES = (".mcap", ".db3")


def _is_bag_folder(path: Path) -> bool:
    return path.is_dir() and (path / "metadata.yaml").is_file()


def find_bags(paths: Iterable[str | os.PathLike[str]]) -> list[Path]:
    """The bags named by ``paths``, in the order given, each folder's bags sorted by path.

    A path is a bag (a rosbag2 folder with ``metadata.yaml``, or a ``.mcap`` / ``.db3`` file),
    or a folder searched (recursively) for bags: rosbag2 folders, and ``.mcap`` / ``.db3``
    files that are not inside one. A path that does not exist is kept: its task fails with the
    reason, and the other bags go on. A bag named twice is run once.

    Raises
    ------
    InputError
        A folder holding no bag at all.
    """
    out: list[Path] = []
    for item in paths:
        p = Path(item)
        if not p.exists() or _is_bag_folder(p) or not p.is_dir():
            found = [p]
        else:
            found = []
            for root, dirs, files in os.walk(p, followlinks=False):
                r = Path(root)
                if _is_bag_folder(r) and r != p:
                    found.append(r)
                    dirs[:] = []  # a bag's storage files are the bag's
                    continue
                dirs.sort()
                found += [r / f for f in sorted(files) if f.endswith(BAG_SUFFIXES)]
            found.sort()
            if not found:
                raise InputError(f"{p}: a folder with no bag in it (rosbag2 folders, .mcap or "
                                 ".db3 files)")
        for f in found:
            if f not in out:
                out.append(f)
    return out


def bag_names(bags: list[Path]) -> list[str]:
    """A folder name for each bag's outputs: its name without the storage suffix, made unique
    by ``-2``, ``-3``, ... in the order given."""
    names: list[str] = []
    for b in bags:
        stem = b.name[:-len(b.suffix)] if b.suffix in BAG_SUFFIXES else b.name
        stem = stem or "bag"
        name, k = stem, 2
        while name in names:
            name, k = f"{stem}-{k}", k + 1
        names.append(name)
    return names


def lift_start_ns(bag: str | os.PathLike[str]) -> int | None:
    """The lift's date: the bag's first message time [ns since the epoch], or None for a bag
    without messages. Raises :class:`~hoist_estimator.errors.BagError` for a bag that cannot
    be read."""
    from hoist_estimator.io.bags import open_bag

    info = open_bag(bag, verify=False)
    return int(info.start_ns) if info.message_count else None
