"""One BLAS thread while a diagnosis runs (:func:`blas_threads`).

The diagnosis takes thousands of dot products of pin-length vectors (the residuals' sums of
squares, the score test's autocovariances, the effective sample count). numpy's and scipy's
OpenBLAS split a long ``ddot`` over all cores; on a machine whose cores are busy the threads
wait for each other, and one ``r @ r`` of 54 000 samples took 8 ms with two threads
against 0.011 ms with one (measured on the 2-core VM at load average 4). The diagnosis's
parallelism is its own worker processes (``DiagnoseSettings.jobs``), so inside it every BLAS
call runs on one thread. With one thread the sums are also taken in one order whatever the
machine (two threads sum some products in another order, a difference of ~1e-13).

The limit is set through OpenBLAS's own ``*_set_num_threads`` in every OpenBLAS library the
process has loaded (found in ``/proc/self/maps``, as threadpoolctl does with
``dl_iterate_phdr``), and the previous counts are restored afterwards. Where that is not
possible (no ``/proc``, another BLAS) it does nothing.
"""
from __future__ import annotations

import ctypes
import os
from contextlib import contextmanager
from typing import Callable, Iterator

__all__ = ["blas_threads"]

#: (setter, getter) symbol names of the OpenBLAS builds numpy and scipy ship, and a plain one.
_SYMBOLS = (("scipy_openblas_set_num_threads64_", "scipy_openblas_get_num_threads64_"),
            ("scipy_openblas_set_num_threads", "scipy_openblas_get_num_threads"),
            ("openblas_set_num_threads64_", "openblas_get_num_threads64_"),
            ("openblas_set_num_threads", "openblas_get_num_threads"))


def _openblas_libraries() -> list[tuple[Callable, Callable]]:
    """(setter, getter) of each OpenBLAS library mapped into this process."""
    try:
        with open("/proc/self/maps", encoding="utf-8", errors="replace") as f:
            paths = sorted({fields[-1] for fields in (line.split() for line in f)
                            if len(fields) >= 6 and "openblas" in fields[-1].lower()
                            and ".so" in fields[-1]})
    except OSError:
        return []
    out = []
    for path in paths:
        if not os.path.isfile(path):
            continue
        try:
            lib = ctypes.CDLL(path, mode=getattr(os, "RTLD_NOLOAD", 0) | ctypes.RTLD_GLOBAL)
        except OSError:
            continue
        for set_name, get_name in _SYMBOLS:
            setter, getter = getattr(lib, set_name, None), getattr(lib, get_name, None)
            if setter is not None and getter is not None:
                setter.argtypes, setter.restype = [ctypes.c_int], None
                getter.argtypes, getter.restype = [], ctypes.c_int
                out.append((setter, getter))
                break
    return out


@contextmanager
def blas_threads(n: int = 1) -> Iterator[int]:
    """Run the block with at most ``n`` OpenBLAS threads in every OpenBLAS library loaded;
    yields how many libraries were limited (0: nothing could be set)."""
    libs = _openblas_libraries()
    before = []
    for setter, getter in libs:
        try:
            before.append(int(getter()))
            setter(int(n))
        except Exception:  # a library that refuses: leave it as it is
            before.append(None)
    try:
        yield sum(b is not None for b in before)
    finally:
        for (setter, _), b in zip(libs, before):
            if b is not None:
                setter(b)
