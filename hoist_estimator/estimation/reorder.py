"""A reorder buffer: samples are released in stamp order once the newest stamp seen is a fixed
latency ahead, so the order in which messages arrive (network, bag) does not change what the
estimator computes. Samples older than what was already released are refused as late.
"""
from __future__ import annotations

import heapq
import itertools
from typing import Any

__all__ = ["ReorderBuffer"]


class ReorderBuffer:
    """Release samples in stamp order with a fixed latency.

    Parameters
    ----------
    latency_s : float
        A sample with stamp t is released once a sample with stamp >= t + latency_s has been
        pushed (or on :meth:`flush`) [s].
    """

    def __init__(self, latency_s: float) -> None:
        if latency_s < 0:
            raise ValueError("latency_s must be >= 0")
        self.latency_s = float(latency_s)
        self._heap: list[tuple[float, tuple, int, Any]] = []
        self._seq = itertools.count()
        self._newest = float("-inf")
        self._released = float("-inf")
        self.late = 0

    def push(self, t_s: float, item: Any, rank: tuple = ()) -> bool:
        """Add a sample; False (and counted in ``late``) if it is older than one released.

        Samples with equal stamps are released in ``rank`` order (then arrival order), so the
        order of equal stamps does not depend on how they arrived.
        """
        if t_s < self._released:
            self.late += 1
            return False
        heapq.heappush(self._heap, (float(t_s), rank, next(self._seq), item))
        if t_s > self._newest:
            self._newest = float(t_s)
        return True

    def pop_ready(self, now_s: float | None = None) -> list[tuple[float, Any]]:
        """Samples whose stamp is at least ``latency_s`` behind the newest stamp (or behind
        ``now_s`` when that is later: inputs that stopped), in stamp order."""
        out = []
        newest = self._newest if now_s is None else max(self._newest, float(now_s))
        limit = newest - self.latency_s
        while self._heap and self._heap[0][0] <= limit:
            t, _, _, item = heapq.heappop(self._heap)
            self._released = t
            out.append((t, item))
        return out

    def flush(self) -> list[tuple[float, Any]]:
        """Everything still held, in stamp order (end of a replay)."""
        out = []
        while self._heap:
            t, _, _, item = heapq.heappop(self._heap)
            self._released = t
            out.append((t, item))
        return out

    def __len__(self) -> int:
        return len(self._heap)
