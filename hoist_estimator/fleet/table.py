"""The results table of a batch: one row per bag and crane (per bag for ``diagnose``).

Every row starts with the bag's columns (``name``, ``bag``, ``status``, ``reason``,
``lift_start_utc``, ``wall_s``) and adds what the command's JSON summary says about the crane;
a failed bag is one row with its reason and empty values. Written as CSV, and as Parquet too
when pyarrow is installed.
"""
from __future__ import annotations

import csv
import datetime as _dt
import io
import math
import os
from pathlib import Path

from hoist_estimator.fleet.tasks import BagOutcome

__all__ = ["BAG_COLUMNS", "COLUMNS", "utc_text", "result_rows", "write_table",
           "parquet_available"]

#: Columns of every row.
BAG_COLUMNS = ("name", "bag", "status", "reason", "lift_start_utc", "wall_s", "crane")

#: The command's columns after :data:`BAG_COLUMNS`.
COLUMNS = {
    "replay": ("duration_s", "ticks", "static_load_t", "hook_load_mean_t", "plc_load_mean_t",
               "hook_load_rms_percent", "plc_load_rms_percent", "dynamic_std_ratio", "mu_kin",
               "mu_stat", "friction_scale", "friction_scale_sigma_percent", "friction_state",
               "operations", "load_changes", "alarms"),
    "calibrate": ("hook_load_t", "suspended_weight_t", "operations", "mu_kin", "mu_stat",
                  "mu_kin_sigma", "rms_step_misfit_percent", "cf_lowering_1", "cf_hoisting_1",
                  "cf_lowering_2", "cf_hoisting_2"),
    "diagnose": ("identified", "recalibrated", "explained", "gap_before", "gap_after",
                 "floor_gap", "spectral_gap_before", "spectral_gap_after", "stop_reason",
                 "model_runs", "elapsed_s"),
}


def utc_text(t_ns: int | None) -> str:
    """``2026-05-01T08:30:00.000Z`` for a time in ns since the epoch ("" for None)."""
    if t_ns is None:
        return ""
    t = _dt.datetime.fromtimestamp(t_ns / 1e9, tz=_dt.timezone.utc)
    return t.strftime("%Y-%m-%dT%H:%M:%S.") + f"{t.microsecond // 1000:03d}Z"


def _num(x):
    if isinstance(x, bool) or x is None:
        return x
    if isinstance(x, (int, float)):
        return x if math.isfinite(x) else None
    return x


def _replay_rows(s: dict, params: dict) -> list[dict]:
    rows = []
    for crane, c in s.get("cranes", {}).items():
        e = c.get("errors") or {}
        fr = c.get("friction") or {}
        rows.append({
            "crane": crane, "duration_s": s.get("duration_s"), "ticks": s.get("ticks"),
            "static_load_t": c.get("static_load_t"), "hook_load_mean_t": c.get("hook_load_mean_t"),
            "plc_load_mean_t": c.get("plc_load_mean_t"),
            "hook_load_rms_percent": e.get("hook_load_rms_percent"),
            "plc_load_rms_percent": e.get("plc_load_rms_percent"),
            "dynamic_std_ratio": e.get("dynamic_std_ratio"), "mu_kin": fr.get("mu_kin"),
            "mu_stat": fr.get("mu_stat"), "friction_scale": fr.get("scale"),
            "friction_scale_sigma_percent": fr.get("scale_sigma_percent"),
            "friction_state": fr.get("state"), "operations": fr.get("operations"),
            "load_changes": fr.get("load_changes"),
            "alarms": sum(1 for a in s.get("alarms", []) if a.get("crane") == crane)})
    return rows


def _calibrate_rows(s: dict, params: dict) -> list[dict]:
    rows = []
    for crane, c in s.get("cranes", {}).items():
        row = {"crane": crane, "hook_load_t": c.get("hook_load_t"),
               "suspended_weight_t": c.get("suspended_weight_t"),
               "operations": len(c.get("operations", [])), "mu_kin": c.get("mu_kin"),
               "mu_stat": c.get("mu_stat"),
               "rms_step_misfit_percent": c.get("rms_step_misfit_percent")}
        p = params.get(crane)
        if p is not None and c.get("mu_kin") is not None:
            # 1-sigma of mu_kin from that of ln(mu_kin) (the parameters file's log_sigma)
            row["mu_kin_sigma"] = float(c["mu_kin"]) * float(p["log_sigma"])
        for f in c.get("correction_factors", []):
            key = f"cf_{f['direction']}_{f['sensor_id']}"
            if key in COLUMNS["calibrate"]:
                row[key] = f.get("C_f")
        rows.append(row)
    return rows


def _diagnose_rows(s: dict, params: dict) -> list[dict]:
    recal = [r.get("name", "") if isinstance(r, dict) else str(r)
             for r in s.get("recalibrated", []) or []]
    return [{**{k: s.get(k) for k in COLUMNS["diagnose"]}, "crane": "",
             "identified": ";".join(s.get("identified", [])) or "none",
             "recalibrated": ";".join(recal) or ("none" if "recalibrated" in s else None)}]


_ROWS = {"replay": _replay_rows, "calibrate": _calibrate_rows, "diagnose": _diagnose_rows}


def result_rows(command: str, outcomes: list[BagOutcome]) -> list[dict]:
    """The table's rows, bags in the order of ``outcomes``; every row has every column."""
    columns = BAG_COLUMNS + COLUMNS[command]
    rows = []
    for o in outcomes:
        base = {"name": o.name, "bag": o.bag, "status": o.status, "reason": o.reason,
                "lift_start_utc": utc_text(o.start_ns), "wall_s": round(o.wall_s, 3),
                "crane": ""}
        extra = _ROWS[command](o.summary, o.params) if o.status == "ok" and o.summary else []
        for item in extra or [{}]:
            row = dict.fromkeys(columns)
            row.update(base)
            row.update({k: _num(v) for k, v in item.items() if k in row})
            rows.append(row)
    return rows


def parquet_available() -> bool:
    """Whether pyarrow is installed (Parquet output)."""
    try:
        import pyarrow  # noqa: F401
    except ImportError:
        return False
    return True


def write_table(rows: list[dict], columns: tuple[str, ...], path: str | os.PathLike[str],
                parquet: bool = False) -> list[Path]:
    """Write ``rows`` as ``path`` (CSV; empty cells for None) and, with ``parquet``, beside
    it as ``.parquet``. Returns the files written."""
    path = Path(path)
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=list(columns), lineterminator="\n")
    w.writeheader()
    for r in rows:
        w.writerow({k: ("" if r.get(k) is None else r.get(k)) for k in columns})
    path.write_text(buf.getvalue(), encoding="utf-8")
    written = [path]
    if parquet:
        import pyarrow as pa
        import pyarrow.parquet as pq

        table = pa.Table.from_pylist([{k: r.get(k) for k in columns} for r in rows])
        pq.write_table(table, path.with_suffix(".parquet"))
        written.append(path.with_suffix(".parquet"))
    return written
