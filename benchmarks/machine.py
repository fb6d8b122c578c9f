"""The machine a benchmark ran on (every benchmark names it in its results)."""
from __future__ import annotations

import os
import platform
from pathlib import Path


def machine() -> dict:
    """CPU model, core count, platform, Python and the 1-minute load average."""
    cpu = "unknown"
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return {"platform": platform.platform(), "python": platform.python_version(),
            "cpu_count": os.cpu_count(), "cpu_model": cpu,
            "load_average_1min": os.getloadavg()[0] if hasattr(os, "getloadavg") else None}


def pin_one_core() -> int | None:
    """Pin this process to the last core it may run on (its number), None where the platform
    cannot: a benchmark's timings then do not wander between cores."""
    try:
        cores = sorted(os.sched_getaffinity(0))
        os.sched_setaffinity(0, {cores[-1]})
        return cores[-1]
    except (AttributeError, OSError):
        return None
