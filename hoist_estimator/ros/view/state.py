"""What the live view shows, kept apart from ROS and from the web server.

:class:`ViewState` takes plain values (the subscriber converts the messages), is safe to feed
from the ROS thread while the web server reads it, and hands out JSON-ready snapshots:

- per crane the latest estimate in tonnes, its share of the rated capacity with the warning
  (95 %) and overload lines, and a trend of the last ``trend_window_s`` seconds (estimate,
  PLC-style reading and the 1-sigma band), one point per ``trend_step_s`` of message time;
- the active alarms (a message of level OK clears its crane's code);
- the latest status of every ``/diagnostics`` entry;
- staleness: a crane is stale when no estimate arrived for ``stale_after_s`` of wall time.

Forces arrive in newtons and leave in tonnes (``N / (1000 g)``, g from the configuration, as
the alarms do); times of messages are float seconds of ROS time (header stamps).
"""
from __future__ import annotations

import math
import threading
import time
from collections import deque
from dataclasses import dataclass, field
from typing import Any, Callable

__all__ = ["CraneLimits", "Estimate", "ViewState", "WARNING_FRACTION", "limits_from_config"]

WARNING_FRACTION = 0.95
"""The gauge's warning line, as a fraction of the rated capacity [-]."""

LEVELS = ("OK", "WARN", "ERROR", "STALE")
WINCH_MODES = ("idle", "hoisting", "lowering")


@dataclass(frozen=True)
class CraneLimits:
    """One crane's gauge scale.

    Attributes
    ----------
    rated_capacity_t : float
        Rated hoist capacity [t].
    warning_fraction : float
        Warning line [-] of the rated capacity.
    overload_fraction : float
        OVERLOAD line [-] of the rated capacity (``alarms.overload_fraction``).
    """

    rated_capacity_t: float
    warning_fraction: float
    overload_fraction: float


def limits_from_config(cfg, cranes=None) -> dict[str, CraneLimits]:
    """:class:`CraneLimits` of the cranes of a loaded configuration (all, or those named)."""
    names = list(cfg.cranes) if not cranes else list(cranes)
    return {c: CraneLimits(float(cfg.cranes[c].rated_capacity_t), WARNING_FRACTION,
                           float(cfg.alarms.overload_fraction)) for c in names}


@dataclass(frozen=True)
class Estimate:
    """The fields of one HookLoadEstimate the view shows (forces [N], stamp [s])."""

    stamp_s: float
    hook_load_N: float
    hook_load_sigma_N: float
    static_load_N: float
    dynamic_amplification: float
    plc_load_N: float
    correction_factor: float
    winch_mode: int
    sheaves_stuck: bool


def _num(x: float, digits: int) -> float | None:
    """JSON-safe rounded number (None for NaN/inf)."""
    x = float(x)
    return round(x, digits) if math.isfinite(x) else None


@dataclass
class _Crane:
    limits: CraneLimits
    latest: Estimate | None = None
    received_wall: float | None = None
    count: int = 0
    trend: deque = field(default_factory=deque)  # (seq, t_s, hook_t, sigma_t, plc_t)
    seq: int = 0
    generation: int = 0  # counts trend restarts
    next_point_s: float = -math.inf


class ViewState:
    """Thread-safe store of what the page shows.

    Parameters
    ----------
    limits : dict of str to CraneLimits
        The cranes shown, in page order.
    gravity_m_per_s2 : float
        g [m/s^2] for newtons -> tonnes.
    stale_after_s : float
        A crane without an estimate for this long [s, wall time] is stale.
    trend_window_s, trend_step_s : float
        Length of the trend [s] and its spacing [s] in message time.
    clock : callable
        Monotonic wall clock [s] (``time.monotonic``).
    """

    def __init__(self, limits: dict[str, CraneLimits], gravity_m_per_s2: float, *,
                 stale_after_s: float = 1.0, trend_window_s: float = 600.0,
                 trend_step_s: float = 0.5, clock: Callable[[], float] = time.monotonic) -> None:
        if not limits:
            raise ValueError("ViewState needs at least one crane")
        self._lock = threading.Lock()
        self._t_per_N = 1.0 / (1000.0 * float(gravity_m_per_s2))
        self.stale_after_s = float(stale_after_s)
        self.trend_window_s = float(trend_window_s)
        self.trend_step_s = float(trend_step_s)
        self._clock = clock
        self._started = clock()
        self._cranes = {c: _Crane(lim) for c, lim in limits.items()}
        self._alarms: dict[tuple[str, str], dict[str, Any]] = {}
        self._diagnostics: dict[str, dict[str, Any]] = {}
        self._diag_wall: float | None = None

    @property
    def cranes(self) -> tuple[str, ...]:
        return tuple(self._cranes)

    # ------------------------------------------------------------------ feeding
    def on_estimate(self, crane: str, est: Estimate) -> None:
        """A HookLoadEstimate of ``crane`` arrived (ignored for a crane not shown)."""
        c = self._cranes.get(crane)
        if c is None:
            return
        k = self._t_per_N
        with self._lock:
            c.latest = est
            c.received_wall = self._clock()
            c.count += 1
            t = est.stamp_s
            if t < c.next_point_s - self.trend_step_s:  # time went back (bag restarted)
                c.trend.clear()
                c.generation += 1
                c.next_point_s = -math.inf
            if t >= c.next_point_s:
                c.seq += 1
                c.trend.append((c.seq, t, est.hook_load_N * k, est.hook_load_sigma_N * k,
                                est.plc_load_N * k))
                c.next_point_s = t + self.trend_step_s
                while c.trend and c.trend[0][1] < t - self.trend_window_s:
                    c.trend.popleft()

    def on_alarm(self, crane: str, level: int, code: str, message: str, value: float,
                 limit: float, stamp_s: float) -> None:
        """A HookLoadAlarm arrived: level > 0 raises (or refreshes) ``crane``'s ``code``,
        level 0 (OK) clears it."""
        key = (crane, code)
        with self._lock:
            if int(level) == 0:
                self._alarms.pop(key, None)
                return
            first = self._alarms.get(key, {}).get("since_s", stamp_s)
            self._alarms[key] = {
                "crane": crane, "code": code, "level": int(level),
                "level_name": LEVELS[int(level)] if 0 <= int(level) < len(LEVELS) else str(level),
                "message": message, "value": _num(value, 6), "limit": _num(limit, 6),
                "stamp_s": stamp_s, "since_s": first,
            }

    def on_diagnostics(self, statuses: list[tuple[int, str, str, dict[str, str]]]) -> None:
        """A DiagnosticArray arrived: (level, name, message, values) per status."""
        now = self._clock()
        with self._lock:
            self._diag_wall = now
            for level, name, message, values in statuses:
                self._diagnostics[name] = {"name": name, "level": int(level),
                                           "message": message, "values": dict(values),
                                           "wall": now}

    # ------------------------------------------------------------------ reading
    def info(self) -> dict[str, Any]:
        """The page's static part: cranes and their gauge lines, settings."""
        return {
            "cranes": [{"name": c, "rated_capacity_t": v.limits.rated_capacity_t,
                        "warning_fraction": v.limits.warning_fraction,
                        "overload_fraction": v.limits.overload_fraction}
                       for c, v in self._cranes.items()],
            "stale_after_s": self.stale_after_s,
            "trend_window_s": self.trend_window_s,
        }

    def snapshot(self, cursor: dict[str, tuple[int, int]] | None = None
                 ) -> tuple[dict[str, Any], dict[str, tuple[int, int]]]:
        """The page's live part, and the cursor to pass next time.

        Trend points are those newer than ``cursor`` (all of them for None); the payload says
        ``"trend_reset": true`` for a crane whose trend restarted, so the page drops its own.
        """
        now = self._clock()
        cursor = dict(cursor or {})
        out_cranes = []
        k = self._t_per_N
        with self._lock:
            for name, c in self._cranes.items():
                gen, last_seq = cursor.get(name, (-1, 0))
                reset = gen != c.generation
                points = [p[1:] for p in c.trend if reset or p[0] > last_seq]
                cursor[name] = (c.generation, c.seq)
                age = None if c.received_wall is None else now - c.received_wall
                e = c.latest
                entry: dict[str, Any] = {
                    "name": name,
                    "received": c.count,
                    "age_s": None if age is None else round(age, 3),
                    "stale": age is None or age > self.stale_after_s,
                    "trend_reset": bool(reset),
                    "trend": [[round(t, 3), _num(h, 3), _num(s, 3), _num(p, 3)]
                              for t, h, s, p in points],
                }
                if e is not None:
                    cap = c.limits.rated_capacity_t
                    hook_t = e.hook_load_N * k
                    entry.update({
                        "stamp_s": e.stamp_s,
                        "hook_load_t": _num(hook_t, 4),
                        "hook_load_sigma_t": _num(e.hook_load_sigma_N * k, 4),
                        "static_load_t": _num(e.static_load_N * k, 4),
                        "daf": _num(e.dynamic_amplification, 4),
                        "plc_load_t": _num(e.plc_load_N * k, 4),
                        "correction_factor": _num(e.correction_factor, 5),
                        "capacity_share": _num(hook_t / cap, 5) if cap > 0 else None,
                        "winch_mode": (WINCH_MODES[e.winch_mode]
                                       if 0 <= e.winch_mode < len(WINCH_MODES)
                                       else str(e.winch_mode)),
                        "sheaves_stuck": bool(e.sheaves_stuck),
                    })
                out_cranes.append(entry)
            alarms = sorted(self._alarms.values(),
                            key=lambda a: (-a["level"], a["crane"], a["code"]))
            diag_age = None if self._diag_wall is None else now - self._diag_wall
            diagnostics = [{"name": d["name"], "level": d["level"],
                            "level_name": LEVELS[d["level"]] if 0 <= d["level"] < 4 else "?",
                            "message": d["message"], "age_s": round(now - d["wall"], 1)}
                           for d in sorted(self._diagnostics.values(), key=lambda d: d["name"])]
        return {
            "uptime_s": round(now - self._started, 3),
            "stale": any(c["stale"] for c in out_cranes),
            "cranes": out_cranes,
            "alarms": [dict(a) for a in alarms],
            "diagnostics": diagnostics,
            "diagnostics_age_s": None if diag_age is None else round(diag_age, 1),
        }, cursor
