"""Each crane's sheave friction from lift to lift (from ``batch calibrate``'s rows).

A rising mu_kin over a season is a maintenance finding (lubrication lost, a sheave seizing).
The trend is the fitted mu_kin of every calibrated lift against the lift's date (the bag's
first message time), per crane, with its 1-sigma where the calibration gives one; per crane
a straight line through them (weighted by 1 / sigma^2 when every lift has a sigma) gives the
change per 30 days.
"""
from __future__ import annotations

import datetime as _dt
import os
from pathlib import Path

import numpy as np

from hoist_estimator.fleet.table import write_table

__all__ = ["TREND_COLUMNS", "friction_trend", "trend_summary", "write_trend", "plot_trend"]

#: Columns of the trend table.
TREND_COLUMNS = ("crane", "lift_start_utc", "name", "bag", "mu_kin", "mu_kin_sigma", "mu_stat",
                 "change_percent", "operations", "rms_step_misfit_percent")


def _when(text: str) -> _dt.datetime:
    return _dt.datetime.strptime(text, "%Y-%m-%dT%H:%M:%S.%fZ").replace(tzinfo=_dt.timezone.utc)


def friction_trend(rows: list[dict]) -> list[dict]:
    """Trend rows from the results rows of ``batch calibrate``: the lifts with a fitted mu_kin
    and a date, per crane in date order; ``change_percent`` against the crane's first lift."""
    out = []
    usable = [r for r in rows if r.get("status") == "ok" and r.get("crane")
              and r.get("mu_kin") is not None and r.get("lift_start_utc")]
    for crane in sorted({r["crane"] for r in usable}):
        mine = sorted((r for r in usable if r["crane"] == crane),
                      key=lambda r: (r["lift_start_utc"], r["name"]))
        first = float(mine[0]["mu_kin"])
        for r in mine:
            out.append({"crane": crane, "lift_start_utc": r["lift_start_utc"], "name": r["name"],
                        "bag": r["bag"], "mu_kin": r["mu_kin"], "mu_kin_sigma": r.get("mu_kin_sigma"),
                        "mu_stat": r.get("mu_stat"),
                        "change_percent": 100.0 * (float(r["mu_kin"]) / first - 1.0),
                        "operations": r.get("operations"),
                        "rms_step_misfit_percent": r.get("rms_step_misfit_percent")})
    return out


def trend_summary(trend: list[dict]) -> dict:
    """Per crane: lifts, first and last mu_kin, and the fitted change per 30 days
    (``slope_percent_per_30_days``, of the mean mu_kin; None with fewer than two dates)."""
    out = {}
    for crane in sorted({r["crane"] for r in trend}):
        mine = [r for r in trend if r["crane"] == crane]
        t0 = _when(mine[0]["lift_start_utc"])
        days = np.array([(_when(r["lift_start_utc"]) - t0).total_seconds() / 86400.0
                         for r in mine])
        mu = np.array([float(r["mu_kin"]) for r in mine])
        sig = [r.get("mu_kin_sigma") for r in mine]
        slope = None
        if np.ptp(days) > 0 and mu.size >= 2:
            w = (1.0 / np.array(sig, dtype=float) if all(s is not None and s > 0 for s in sig)
                 else None)
            slope = float(np.polyfit(days, mu, 1, w=w)[0])
        out[crane] = {"lifts": int(mu.size), "first_mu_kin": float(mu[0]),
                      "last_mu_kin": float(mu[-1]),
                      "slope_percent_per_30_days": (None if slope is None
                                                    else 100.0 * 30.0 * slope / float(mu.mean()))}
    return out


def write_trend(trend: list[dict], path: str | os.PathLike[str], parquet: bool = False
                ) -> list[Path]:
    """The trend table as CSV (and Parquet with ``parquet``)."""
    return write_table(trend, TREND_COLUMNS, path, parquet=parquet)


def plot_trend(trend: list[dict], path: str | os.PathLike[str]) -> None:
    """mu_kin against the lift date per crane, 1-sigma error bars, as a PNG."""
    from hoist_estimator.io.figures import pyplot, save_figure

    plt = pyplot()
    fig, ax = plt.subplots(figsize=(9, 4.2))
    for crane in sorted({r["crane"] for r in trend}):
        mine = [r for r in trend if r["crane"] == crane]
        when = [_when(r["lift_start_utc"]) for r in mine]
        mu = [float(r["mu_kin"]) for r in mine]
        err = [float(r["mu_kin_sigma"]) if r.get("mu_kin_sigma") is not None else 0.0
               for r in mine]
        ax.errorbar(when, mu, yerr=err, marker="o", ms=4, capsize=3, lw=1, label=f"crane {crane}")
    ax.set_ylabel("fitted mu_kin [-]")
    ax.set_xlabel("lift date (UTC, the bag's first message)")
    ax.set_title("sheave friction from lift to lift (calibrate, 1-sigma)")
    ax.grid(alpha=0.3)
    if trend:
        ax.legend(fontsize=8)
    fig.autofmt_xdate()
    fig.tight_layout()
    save_figure(fig, path, dpi=100)
