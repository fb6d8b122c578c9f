"""The diagnosis report: a Markdown page with PNG figures, for an engineer.

:func:`write_report` turns a :class:`~hoist_estimator.diagnosis.workflow.DiagnosisResult`
into a folder::

    out_dir/
      report.md            summary, added effects, every round's candidates, the regions
                           of disagreement (``where``), the figures
      traces.png           measured vs predicted pin readings before / after, 60 s of the
                           held-out part, and the residuals
      psd.png              power spectral densities (Welch) of the held-out part, per crane
                           and pin: measured, predicted before / after, residual before / after
      residual_tests.png   whiteness (autocorrelation and its 95 % band) and the
                           cross-correlation with the inputs, of the held-out residual
      gap.png              the held-out gap effect by effect (baseline, + effect 1, ...)
      diagnosis.json       ``result.to_json()`` (what ``hoist-estimator diagnose --json`` prints)

"Before" is the baseline's prediction (``result.before``), "after" the prediction with the
added effects at their fitted parameters (``result.after``). The gap is the one of
:mod:`~hoist_estimator.diagnosis.gap` (normalised RMS residual of the pin readings beyond the
pins' noise, on the held-out part). Forces are shown in kN, times in seconds since the bag's
first whole second. The folder is written atomically: into a temporary sibling folder that is
renamed into place at the end, so a failure leaves nothing half-written and an existing
``out_dir`` is replaced only after success. The folder carries a marker
(:data:`REPORT_MARKER`, the list of the files written); only a folder with it, and with no
other file, is ever replaced: a folder of the user's is refused, not emptied. matplotlib (Agg
backend) only.
"""
from __future__ import annotations

import contextlib
import json
import math
import os
import shutil
import uuid
from pathlib import Path
from typing import Any

import numpy as np
from scipy import signal

from hoist_estimator.diagnosis import residual_tests as rt
from hoist_estimator.diagnosis.prediction import PinPrediction, PinTrace
from hoist_estimator.diagnosis.workflow import FLOOR_MASS_CHANGE, DiagnosisResult
from hoist_estimator.errors import HoistEstimatorError, InputError
from hoist_estimator.io.config import Config
from hoist_estimator.io.figures import pyplot, save_figure
from hoist_estimator.io.outputs import STAGING_MARKER, make_staging

__all__ = ["write_report", "report_folder_problem", "REPORT_MARKER", "param_unit",
           "format_params", "json_ready", "TRACE_WINDOW_S", "FIGURES"]

#: Length of the time-trace window in the held-out part [s].
TRACE_WINDOW_S = 60.0

#: The figure files of a report, in the order the page shows them.
FIGURES = ("gap.png", "traces.png", "psd.png", "residual_tests.png")

#: Unit suffixes of parameter names (longest first) and the unit they stand for.
_UNIT_SUFFIXES = (
    ("_Ns_per_m", "N s/m"), ("_N_per_m", "N/m"), ("_kg_m2", "kg m^2"), ("_kg", "kg"),
    ("_rad", "rad"), ("_deg", "deg"), ("_Hz", "Hz"), ("_hz", "Hz"), ("_N", "N"),
    ("_s", "s"), ("_m", "m"), ("_t", "t"),
)

_KIND_TITLES = {
    "time": "In time (winch modes, idle stretches after operations)",
    "frequency": "In frequency (measured vs predicted power per band)",
    "sensors": "Between sensors (pin 1 vs pin 2 of a crane, wave band)",
    "residual": "Residual tests (whiteness, cross-correlation with the inputs)",
}

_COLOURS = {"measured": "k", "before": "tab:red", "after": "tab:blue",
            "res_before": "tab:orange", "res_after": "tab:green"}


# ---------------------------------------------------------------------------------------------
# formatting
# ---------------------------------------------------------------------------------------------


def param_unit(name: str) -> str:
    """The unit a parameter name carries in its suffix (``offset_N`` -> ``"N"``,
    ``pin_lever_arm_m`` -> ``"m"``); ``""`` for an id (``sensor_id``), ``"-"`` for a
    dimensionless factor (``scale``, ``mu_kin``, ``log_decrement_factor``)."""
    if name == "sensor_id" or name.endswith("_id"):
        return ""
    for suffix, unit in _UNIT_SUFFIXES:
        if name.endswith(suffix):
            return unit
    return "-"


def _num(x: Any, digits: int = 4) -> str:
    """A number for a table: 4 significant digits, '-' for None/NaN, ints and bools as is."""
    if x is None:
        return "-"
    if isinstance(x, (bool, np.bool_)):
        return "yes" if x else "no"
    if isinstance(x, (int, np.integer)):
        return str(int(x))
    if isinstance(x, (float, np.floating)):
        return f"{float(x):.{digits}g}" if math.isfinite(float(x)) else "-"
    return str(x)


def format_params(params: dict[str, float]) -> str:
    """``"sensor_id 2, scale 1.027, offset_N -1.423e+04 N"``: fitted parameters with the
    units of their names (ids as integers, dimensionless factors bare)."""
    parts = []
    for name, value in params.items():
        unit = param_unit(name)
        if unit == "" and value is not None and math.isfinite(float(value)):
            parts.append(f"{name} {int(round(float(value)))}")
        else:
            parts.append(f"{name} {_num(value)}" + (f" {unit}" if unit not in ("", "-") else ""))
    return ", ".join(parts) if parts else "-"


def _cell(x: Any) -> str:
    """A value of a ``where`` region as a Markdown table cell."""
    if isinstance(x, (list, tuple)):
        if len(x) == 2 and all(isinstance(v, (int, float)) or v is None for v in x):
            return f"{_num(x[0])} - {_num(x[1])}"
        return ", ".join(_cell(v) for v in x)
    if isinstance(x, dict):
        return "; ".join(f"{k} {_cell(v)}" for k, v in x.items())
    return _num(x).replace("|", "\\|")


def _table(header: list[str], rows: list[list[str]]) -> list[str]:
    esc = [h.replace("|", "\\|") for h in header]
    lines = ["| " + " | ".join(esc) + " |", "|" + "|".join("---" for _ in header) + "|"]
    lines += ["| " + " | ".join(c.replace("\n", " ") for c in row) + " |" for row in rows]
    return lines


def _shrink(before: float, after: float) -> str:
    if not (math.isfinite(before) and math.isfinite(after)) or before <= 0:
        return "-"
    return f"{100.0 * (after - before) / before:+.0f} %"


def json_ready(x: Any) -> Any:
    """``x`` with numpy scalars made Python ones and non-finite floats made None (valid
    JSON for ``json.dump(..., allow_nan=False)``)."""
    if isinstance(x, dict):
        return {str(k): json_ready(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [json_ready(v) for v in x]
    if isinstance(x, np.ndarray):
        return [json_ready(v) for v in x.tolist()]
    if isinstance(x, np.generic):
        x = x.item()
    if isinstance(x, float) and not math.isfinite(x):
        return None
    return x


# ---------------------------------------------------------------------------------------------
# the page
# ---------------------------------------------------------------------------------------------


def _summary(result: DiagnosisResult, cfg: Config, bag: str | None) -> list[str]:
    t0, t1 = result.span_s
    split = result.split_s
    share = (t1 - split) / (t1 - t0) if t1 > t0 else float("nan")
    pins = ", ".join(f"{c}/{s}" for c, s in result.before.pins)
    noise = ", ".join(f"{c} {cfg.cranes[c].pins.noise_std_N / 1e3:.2g} kN"
                      for c in result.before.cranes if c in cfg.cranes)
    found = (" -> ".join(f"`{n}`" for n in result.identified) if result.identified
             else "none: nothing the catalogue holds is missing from the baseline")
    recal = ("; ".join(f"`{s.name}` {format_params(s.params_before)} -> "
                       f"{format_params(s.params_after)}" for s in result.recalibrated)
             or "none: the baseline's own effects' parameters fit")
    if result.explained:
        verdict = (f"yes: the final {'spectral gap' if result.explained_by == 'spectral' else 'held-out gap'}"
                   f" is within the margin ({_num(result.explained_limit, 3)})")
    else:
        verdict = (f"**no**: the final {'spectral gap' if result.explained_by == 'spectral' else 'held-out gap'}"
                   f" stays above the margin ({_num(result.explained_limit, 3)}); the model "
                   "misses something the catalogue does not hold (see *What remains*)")
    out = ["## Summary", ""]
    if bag:
        out.append(f"- **Bag:** `{bag}`")
    out += [
        f"- **Explained:** {verdict}",
        f"- **Recalibrated (the baseline's own effects):** {recal}",
        f"- **Identified effects (in the order added):** {found}",
        f"- **Held-out gap:** {_num(result.gap_before, 3)} -> {_num(result.gap_after, 3)} "
        f"({_shrink(result.gap_before, result.gap_after)})",
        "- **Gap:** sqrt(max(sum r^2 - n sigma_pin^2, 0) / sum (y - mean y)^2) over the pins on "
        "the held-out part (r = measured - predicted pin reading, y = measured reading, "
        "sigma_pin = the config's pin noise): 0 = the model explains all but the noise.",
        f"- **Baseline effects:** {', '.join(f'`{e}`' for e in result.baseline_effects) or 'none'}",
        f"- **Split:** fit part {t0:.1f} - {split:.1f} s, held-out part {split:.1f} - {t1:.1f} s "
        f"({100.0 * share:.0f} % held out; times since the bag's first whole second, after "
        f"{result.before.settle_s:.0f} s of model settling)",
        f"- **Pins:** {pins} (noise std per the config: {noise})",
        f"- **Stop reason:** {result.stop_reason}",
        f"- **Floor:** {_num(result.floor_gap, 3)}: the held-out gap between the final model and "
        f"the same model with the load mass {FLOOR_MASS_CHANGE:g} off (the sheaves' stick-slip "
        "makes such twins part); a final gap near it is what the stick-slip leaves, not a "
        "missing effect",
        f"- **Spectral gap:** {_num(result.spectral_gap_before, 3)} -> "
        f"{_num(result.spectral_gap_after, 3)} "
        f"({_shrink(result.spectral_gap_before, result.spectral_gap_after)}): the pins' "
        "Welch PSDs on the held-out part, sqrt(sum (S_y - S_m - S_noise)^2 / sum S_y^2), blind "
        "to the stick-slip's phase (evidence only)",
        f"- **Runtime:** {result.elapsed_s:.1f} s, {result.model_runs} model runs",
        "",
    ]
    return out


def _steps(result: DiagnosisResult) -> list[str]:
    out = ["## Added effects", ""]
    if not result.steps:
        return out + ["No effect was added (see the stop reason and the candidates below).", ""]
    scalar_keys: list[str] = []
    for s in result.steps:
        for k, v in s.evidence.items():
            if not isinstance(v, (dict, list, tuple)) and k not in scalar_keys:
                scalar_keys.append(k)
    header = ["#", "effect", "fitted parameters", "held-out gap before", "after", "change",
              *scalar_keys]
    rows = []
    for i, s in enumerate(result.steps, start=1):
        rows.append([str(i), f"`{s.name}`", format_params(s.params), _num(s.gap_before, 3),
                     _num(s.gap_after, 3), _shrink(s.gap_before, s.gap_after),
                     *[_cell(s.evidence.get(k)) for k in scalar_keys]])
    out += _table(header, rows)
    out += ["", "Evidence: `score_t` is the score test's |t| of the effect's footprint in the "
            "residual of the fit part, `delta_bic` the held-out BIC change (negative: better "
            "after the penalty for the added parameters), `fit_gap` the gap on the fit part, "
            "`n_eff_heldout` the held-out residual's effective sample count.", ""]
    return out


def _recalibrated(result: DiagnosisResult) -> list[str]:
    out = ["## Recalibrated effects", ""]
    if not result.recalibrated:
        return out + ["No parameter of the baseline's effects was changed.", ""]
    rows = [[f"`{s.name}`", format_params(s.params_before), format_params(s.params_after),
             _num(s.gap_before, 3), _num(s.gap_after, 3), _shrink(s.gap_before, s.gap_after),
             _cell(s.evidence.get("score_t")), _cell(s.evidence.get("delta_bic")),
             _cell(s.evidence.get("spectral_gap_before")),
             _cell(s.evidence.get("spectral_gap_after"))] for s in result.recalibrated]
    out += _table(["effect", "before", "after", "held-out gap before", "after", "change",
                   "score_t", "delta_bic", "spectral gap before", "after"], rows)
    return out + ["", "A recalibration is judged as an added effect is: its footprint (the "
                  "parameters moved off the baseline's) in the fit part's residual, a fit on "
                  "the fit part, the held-out BIC change and gap shrink.", ""]


def _remaining(result: DiagnosisResult) -> list[str]:
    out = ["## What remains", ""]
    if result.explained:
        return out + ["Nothing beyond the margin above the floor.", ""]
    cols: list[str] = []
    for r in result.remaining:
        for k in r:
            if k not in cols:
                cols.append(k)
    out += ["The final model and the pins still disagree here (held-out part; per pin its "
            "gap, and the windows whose own gap exceeds the limit):", ""]
    return out + _table(cols, [[_cell(r.get(k)) for k in cols] for r in result.remaining]) \
        + [""]


def _rounds(result: DiagnosisResult) -> list[str]:
    out = ["## Candidates, round by round", ""]
    if not result.rounds:
        return out + ["No round was run (max effects 0).", ""]
    header = ["candidate", "score |t|", "explained", "fired", "fitted parameters",
              "fit gap", "held-out gap", "dBIC", "model runs", ""]
    refits = any(c.refits for rnd in result.rounds for c in rnd)
    if refits:
        header.insert(5, "earlier effects refitted with it")
    seq = result.sequence or result.steps
    for i, rnd in enumerate(result.rounds):
        taken = seq[i] if i < len(seq) else None
        gap_in = seq[i].gap_before if i < len(seq) else result.gap_after
        out += [f"### Round {i + 1} (held-out gap of the model so far {_num(gap_in, 3)})", ""]
        rows = []
        for c in sorted(rnd, key=lambda c: (not c.fired, -c.score_t)):
            chosen = taken is not None and (taken.kind, taken.name) == (c.kind, c.name)
            mark = ("**recalibrated**" if c.kind == "recalibration" else "**added**") \
                if chosen else ""
            name = f"`{c.name}`" if c.kind == "effect" else f"recalibrate `{c.name}`"
            row = [name, _num(c.score_t, 3), f"{100.0 * c.explained:.0f} %",
                   "yes" if c.fired else "no", format_params(c.params) if c.fired else "-",
                   _num(c.fit_gap, 3), _num(c.heldout_gap, 3), _num(c.delta_bic, 3),
                   str(c.model_runs), mark]
            if refits:
                row.insert(5, "; ".join(f"`{n}` {format_params(p)}" for n, p in c.refits.items())
                           or "-")
            rows.append(row)
        out += _table(header, rows) + [""]
    out += ["A candidate fires when its score |t| and the share of the residual power beyond "
            "the noise it explains both pass their thresholds; only fired candidates are "
            "fitted (on the fit part) and judged (held-out gap, dBIC). The parameters are "
            "those of that round; an effect added earlier is refitted once with each new "
            "candidate, so the final values are the ones under *Added effects*.", ""]
    return out


def _where(result: DiagnosisResult) -> list[str]:
    out = ["## Where the baseline and the measurement disagree", "",
           "Regions found on the baseline's prediction (fit and held-out parts).", ""]
    if not result.where:
        return out + ["No region of disagreement was found.", ""]
    kinds: list[str] = []
    for r in result.where:
        k = str(r.get("kind", "other"))
        if k not in kinds:
            kinds.append(k)
    order = [k for k in _KIND_TITLES if k in kinds] + [k for k in kinds if k not in _KIND_TITLES]
    for kind in order:
        regions = [r for r in result.where if str(r.get("kind", "other")) == kind]
        cols: list[str] = []
        for r in regions:
            for k in r:
                if k != "kind" and k not in cols:
                    cols.append(k)
        out += [f"### {_KIND_TITLES.get(kind, kind)}", ""]
        out += _table(cols, [[_cell(r.get(k)) for k in cols] for r in regions]) + [""]
    return out


def _page(result: DiagnosisResult, cfg: Config, figures: dict[str, str],
          bag: str | None) -> str:
    lines = ["# Missing-effect diagnosis", ""]
    lines += _summary(result, cfg, bag)
    lines += _recalibrated(result)
    lines += _steps(result)
    lines += _remaining(result)
    lines += _rounds(result)
    lines += _where(result)
    lines += ["## Figures", ""]
    for name in FIGURES:
        if name in figures:
            lines += [f"![{name[:-4].replace('_', ' ')}]({name})", "", f"*{figures[name]}*", ""]
    lines += ["The numbers of this page are in [diagnosis.json](diagnosis.json).", ""]
    return "\n".join(lines)


# ---------------------------------------------------------------------------------------------
# figures
# ---------------------------------------------------------------------------------------------


def _heldout(pred: PinPrediction, split_s: float) -> PinPrediction:
    return pred.segment(split_s, None)


def _finite(tr: PinTrace) -> PinTrace:
    return tr.cut(np.isfinite(tr.pin_force_N) & np.isfinite(tr.model_pin_force_N))


def _after_trace(result: DiagnosisResult, tr: PinTrace, split_s: float) -> PinTrace | None:
    try:
        return _finite(_heldout(result.after, split_s).pin(tr.crane, tr.sensor_id))
    except KeyError:
        return None


def _fig_gap(result: DiagnosisResult, path: Path) -> str:
    plt = pyplot()
    seq = result.sequence or result.steps
    labels = ["baseline"] + [f"+ {s.name}" if s.kind == "effect" else f"{s.name}\nrecalibrated"
                             for s in seq]
    values = [result.gap_before] + [s.gap_after for s in seq]
    fig, ax = plt.subplots(figsize=(max(5.0, 1.8 * len(values) + 2.0), 4.0))
    try:
        x = np.arange(len(values))
        heights = [v if math.isfinite(v) else 0.0 for v in values]
        colours = ["tab:red"] + ["tab:blue" if s.kind == "effect" else "tab:orange"
                                 for s in seq]
        ax.bar(x, heights, color=colours, width=0.6)
        if math.isfinite(result.floor_gap):
            ax.axhline(result.floor_gap, color="0.3", ls="--", lw=1.0,
                       label=f"floor {result.floor_gap:.3f} (final model, load mass "
                             f"{FLOOR_MASS_CHANGE:g} off)")
        if math.isfinite(result.explained_limit) and result.explained_by == "gap":
            ax.axhline(result.explained_limit, color="tab:green", ls=":", lw=1.2,
                       label=f"explained up to {result.explained_limit:.3f} (floor + margin)")
        if math.isfinite(result.floor_gap) or math.isfinite(result.explained_limit):
            ax.legend(loc="upper right", fontsize=8)
        for i, v in enumerate(values):
            text = _num(v, 3)
            if i > 0:
                text += f"\n({_shrink(values[i - 1], v)})"
            ax.annotate(text, (i, heights[i]), ha="center", va="bottom", fontsize=9,
                        xytext=(0, 2), textcoords="offset points")
        ax.set_xticks(x, labels, rotation=15 if len(values) > 3 else 0)
        ax.set_ylabel("held-out gap [-]")
        ax.set_ylim(0.0, 1.25 * max(max(heights), 1e-3))
        ax.set_title("held-out gap step by step\n(normalised RMS residual beyond the noise)",
                     fontsize=10)
        ax.grid(axis="y", alpha=0.3)
        fig.tight_layout()
        save_figure(fig, path, dpi=100)
    finally:
        plt.close(fig)
    return ("Held-out gap of the baseline and after each step (blue: an added effect, "
            "orange: a recalibrated one; change relative to the bar before); dashed: the floor, how far the final model's held-out pins move "
            f"when the load mass changes by a factor 1 +- {FLOOR_MASS_CHANGE:g}; dotted: the "
            "verdict's limit, up to which the final gap counts as explained.")


def _trace_window(result: DiagnosisResult) -> tuple[float, float]:
    split, end = result.split_s, result.span_s[1]
    mid = 0.5 * (split + end)
    a = max(split, mid - 0.5 * TRACE_WINDOW_S)
    return a, min(end, a + TRACE_WINDOW_S)


def _fig_traces(result: DiagnosisResult, cfg: Config, path: Path) -> str | None:
    plt = pyplot()
    a, b = _trace_window(result)
    before = result.before.segment(a, b)
    traces = [tr for tr in before.traces if tr.t_s.size >= 2]
    if not traces:
        return None
    fig, axes = plt.subplots(len(traces), 2, figsize=(14, 2.6 * len(traces) + 0.6),
                             squeeze=False, gridspec_kw={"width_ratios": [2, 1]})
    try:
        for (ax, axr), tr in zip(axes, traces):
            tr = _finite(tr)
            try:
                ta = _finite(result.after.segment(a, b).pin(tr.crane, tr.sensor_id))
            except KeyError:
                ta = None
            ax.plot(tr.t_s, tr.pin_force_N / 1e3, color=_COLOURS["measured"], lw=0.8,
                    label="measured")
            ax.plot(tr.t_s, tr.model_pin_force_N / 1e3, color=_COLOURS["before"], lw=0.9,
                    label="predicted before")
            if ta is not None:
                ax.plot(ta.t_s, ta.model_pin_force_N / 1e3, color=_COLOURS["after"], lw=0.9,
                        ls="--", label="predicted after")
            ax.set_ylabel(f"{tr.crane}/{tr.sensor_id} reading [kN]")
            ax.grid(alpha=0.3)
            sigma = float(cfg.cranes[tr.crane].pins.noise_std_N) / 1e3 \
                if tr.crane in cfg.cranes else float("nan")
            axr.plot(tr.t_s, tr.residual_N / 1e3, color=_COLOURS["res_before"], lw=0.8,
                     label=f"before (RMS {np.sqrt(np.mean(tr.residual_N ** 2)) / 1e3:.1f} kN)")
            if ta is not None and ta.t_s.size:
                axr.plot(ta.t_s, ta.residual_N / 1e3, color=_COLOURS["res_after"], lw=0.8,
                         label=f"after (RMS {np.sqrt(np.mean(ta.residual_N ** 2)) / 1e3:.1f} kN)")
            if math.isfinite(sigma):
                axr.axhspan(-2 * sigma, 2 * sigma, color="0.85", zorder=0,
                            label=f"+-2 sigma pin noise ({sigma:.1f} kN)")
            axr.axhline(0.0, color="0.4", lw=0.6)
            axr.set_ylabel("residual [kN]")
            axr.grid(alpha=0.3)
            axr.legend(loc="upper right", fontsize=7)
        axes[0, 0].legend(loc="upper right", fontsize=8, ncol=3)
        axes[0, 0].set_title(f"pin readings, held-out part {a:.0f} - {b:.0f} s", fontsize=10)
        axes[0, 1].set_title("residual = measured - predicted", fontsize=10)
        axes[-1, 0].set_xlabel("time [s]")
        axes[-1, 1].set_xlabel("time [s]")
        fig.tight_layout()
        save_figure(fig, path, dpi=90)
    finally:
        plt.close(fig)
    return (f"Measured and predicted pin readings before (baseline) and after (added effects), "
            f"{b - a:.0f} s of the held-out part, with the residuals and the pins' noise band.")


def _nperseg(n: int) -> int:
    """Welch segment: the largest power of two <= n / 2, between 16 and 2048 samples."""
    return int(min(2048, max(16, 2 ** int(math.floor(math.log2(max(n / 2.0, 16.0)))))))


def _fig_psd(result: DiagnosisResult, cfg: Config, path: Path) -> str | None:
    plt = pyplot()
    held = _heldout(result.before, result.split_s)
    cranes = list(held.cranes)
    sids = sorted({tr.sensor_id for tr in held.traces})
    usable = [tr for tr in held.traces if tr.t_s.size >= 32]
    if not usable or not cranes:
        return None
    fig, axes = plt.subplots(len(cranes), len(sids), figsize=(6.2 * len(sids),
                                                              3.8 * len(cranes) + 0.6),
                             squeeze=False)
    try:
        for i, crane in enumerate(cranes):
            for j, sid in enumerate(sids):
                ax = axes[i, j]
                try:
                    tr = _finite(held.pin(crane, sid))
                except KeyError:
                    ax.set_axis_off()
                    continue
                if tr.t_s.size < 32:
                    ax.text(0.5, 0.5, "too few held-out samples", ha="center",
                            transform=ax.transAxes)
                    continue
                fs = tr.rate_hz
                nper = _nperseg(tr.t_s.size)
                ta = _after_trace(result, tr, result.split_s)
                series = [("measured", tr.pin_force_N, "measured", "-"),
                          ("predicted before", tr.model_pin_force_N, "before", "-"),
                          ("residual before", tr.residual_N, "res_before", "-")]
                if ta is not None and ta.t_s.size >= nper:
                    series[2:2] = [("predicted after", ta.model_pin_force_N, "after", "--")]
                    series.append(("residual after", ta.residual_N, "res_after", "-"))
                for label, x, colour, ls in series:
                    f, p = signal.welch(np.asarray(x, dtype=float) / 1e3, fs=fs, nperseg=nper,
                                        detrend="constant")
                    ax.loglog(f[1:], p[1:], color=_COLOURS[colour], ls=ls, lw=0.9, label=label)
                if crane in cfg.cranes:
                    sigma = float(cfg.cranes[crane].pins.noise_std_N) / 1e3
                    ax.axhline(2.0 * sigma ** 2 / fs, color="0.5", ls=":", lw=1.0,
                               label="pin noise level")
                ax.set_title(f"crane {crane}, pin {sid} (held-out part, Welch "
                             f"{nper / fs:.0f} s segments)", fontsize=9)
                ax.set_xlabel("frequency [Hz]")
                ax.set_ylabel("PSD [kN^2/Hz]")
                ax.grid(alpha=0.3, which="both")
        axes[0, 0].legend(loc="lower left", fontsize=7)
        fig.tight_layout()
        save_figure(fig, path, dpi=90)
    finally:
        plt.close(fig)
    return ("Power spectral densities of the held-out part per crane and pin: measured, "
            "predicted before and after, and the residual before and after (means removed: a "
            "constant offset shows in the traces and the gap, not here); the dotted line is "
            "the pins' white noise (2 sigma^2 / fs).")


def _residual_tests(tr: PinTrace) -> tuple[rt.Whiteness, rt.CrossCorrelation] | None:
    r = tr.residual_N
    n = r.size
    if n < 50:
        return None
    try:
        w = rt.whiteness(r, max_lag=min(100, n // 5))
        xc = rt.input_cross_correlation(r, tr.inputs(), max_lag=min(100, n // 5),
                                        fs=tr.rate_hz)
    except HoistEstimatorError:
        return None
    return w, xc


def _fig_residual_tests(result: DiagnosisResult, path: Path) -> str | None:
    plt = pyplot()
    held = _heldout(result.before, result.split_s)
    rows = []
    for tr in held.traces:
        tr = _finite(tr)
        tb = _residual_tests(tr)
        if tb is None:
            continue
        ta_tr = _after_trace(result, tr, result.split_s)
        ta = _residual_tests(ta_tr) if ta_tr is not None else None
        rows.append((tr, tb, ta))
    if not rows:
        return None
    fig, axes = plt.subplots(len(rows), 3, figsize=(16, 2.9 * len(rows) + 0.6), squeeze=False,
                             gridspec_kw={"width_ratios": [1.2, 1.3, 1.2]})
    try:
        for (ax_w, ax_b, ax_x), (tr, (wb, xb), after) in zip(axes, rows):
            fs = tr.rate_hz
            pin = f"{tr.crane}/{tr.sensor_id}"
            # whiteness
            ax_w.axhspan(-wb.bound_95, wb.bound_95, color="0.85", zorder=0,
                         label="95 % band of a white residual")
            ax_w.plot(wb.lags / fs, wb.autocorrelation, color=_COLOURS["res_before"], lw=1.0,
                      label=f"before (Ljung-Box p {wb.p_value:.2g})")
            if after is not None:
                wa = after[0]
                ax_w.plot(wa.lags / fs, wa.autocorrelation, color=_COLOURS["res_after"],
                          lw=1.0, label=f"after (Ljung-Box p {wa.p_value:.2g})")
            ax_w.axhline(0.0, color="0.4", lw=0.6)
            ax_w.set_ylabel(f"{pin}\nautocorrelation [-]")
            ax_w.legend(loc="upper right", fontsize=7)
            ax_w.grid(alpha=0.3)
            # max |rho| per input, before and after, with the familywise threshold
            names = [c.name for c in xb.inputs]
            x = np.arange(len(names))
            ax_b.bar(x - 0.2, [c.max_abs_rho for c in xb.inputs], width=0.4,
                     color=_COLOURS["res_before"], label="before")
            if after is not None:
                xa = after[1]
                ax_b.bar(x + 0.2, [xa[n].max_abs_rho for n in names], width=0.4,
                         color=_COLOURS["res_after"], label="after")
                thr_a = [xa[n].threshold for n in names]
                ax_b.plot(x + 0.2, thr_a, "k_", ms=14, mew=1.5)
            ax_b.plot(x - 0.2, [c.threshold for c in xb.inputs], "k_", ms=14, mew=1.5,
                      label="familywise 95 % bound")
            ax_b.set_xticks(x, [n.replace("_m_s", "").replace("_rad", "").replace("_m", "")
                                for n in names], rotation=25, fontsize=7)
            ax_b.set_ylabel("max |cross-corr.| [-]")
            ax_b.legend(loc="upper right", fontsize=7)
            ax_b.grid(axis="y", alpha=0.3)
            # cross-correlation over lags with the strongest input (before)
            s = xb.strongest
            ax_x.axhspan(-s.bound_95, s.bound_95, color="0.85", zorder=0,
                         label="per-lag 95 % band")
            ax_x.axhline(s.threshold, color="k", ls="--", lw=0.7, label="familywise bound")
            ax_x.axhline(-s.threshold, color="k", ls="--", lw=0.7)
            ax_x.plot(s.lags / fs, s.rho, color=_COLOURS["res_before"], lw=1.0, label="before")
            if after is not None:
                sa = after[1][s.name]
                ax_x.plot(sa.lags / fs, sa.rho, color=_COLOURS["res_after"], lw=1.0,
                          label="after")
            ax_x.set_ylabel(f"cross-corr. with\n{s.name} [-]")
            ax_x.legend(loc="upper right", fontsize=7)
            ax_x.grid(alpha=0.3)
        axes[0, 0].set_title("whiteness of the held-out residual", fontsize=10)
        axes[0, 1].set_title("cross-correlation with the inputs (largest over lags)",
                             fontsize=10)
        axes[0, 2].set_title("strongest input over lags (lag > 0: input leads)",
                             fontsize=10)
        axes[-1, 0].set_xlabel("lag [s]")
        axes[-1, 2].set_xlabel("lag [s]")
        fig.tight_layout()
        save_figure(fig, path, dpi=90)
    finally:
        plt.close(fig)
    return ("Residual tests of the held-out residual before and after: autocorrelation with "
            "the 95 % band of a white series, the largest cross-correlation with each input "
            "against its familywise bound, and the cross-correlation over lags with the input "
            "the baseline's residual follows most.")


# ---------------------------------------------------------------------------------------------
# the folder
# ---------------------------------------------------------------------------------------------


def _write_contents(result: DiagnosisResult, cfg: Config, folder: Path, bag: str | None
                    ) -> None:
    figures: dict[str, str] = {}
    makers = {"gap.png": lambda p: _fig_gap(result, p),
              "traces.png": lambda p: _fig_traces(result, cfg, p),
              "psd.png": lambda p: _fig_psd(result, cfg, p),
              "residual_tests.png": lambda p: _fig_residual_tests(result, p)}
    for name in FIGURES:
        caption = makers[name](folder / name)
        if caption is not None:
            figures[name] = caption
    with open(folder / "diagnosis.json", "w", encoding="utf-8") as f:
        json.dump(json_ready(result.to_json()), f, indent=2, allow_nan=False)
        f.write("\n")
    (folder / "report.md").write_text(_page(result, cfg, figures, bag), encoding="utf-8")


#: File in every report folder the tool writes: the files it wrote (JSON). Only a folder
#: carrying it, and holding no other file, is replaced by a new report.
REPORT_MARKER = ".hoist_estimator_report"


def report_folder_problem(out_dir: str | os.PathLike[str]) -> str | None:
    """Why ``out_dir`` cannot take a report, or None if it can.

    It can if it does not exist, is an empty folder, or is a report folder this tool wrote
    (it carries :data:`REPORT_MARKER` and holds only the files listed there). Anything else
    (a file, a link, a folder with other files) is never replaced.
    """
    out = Path(out_dir)
    if out.is_symlink():
        return "is a symbolic link"
    if not out.exists():
        return None
    if not out.is_dir():
        return "exists and is not a folder"
    try:
        entries = sorted(os.listdir(out))
    except OSError as err:
        return f"cannot be listed ({err.strerror or err})"
    if not entries:
        return None
    try:
        marker = json.loads((out / REPORT_MARKER).read_text(encoding="utf-8"))
        written = set(marker["files"])
    except (OSError, ValueError, KeyError, TypeError):
        return ("is a folder with files the tool did not write (no report marker); "
                "choose a new or empty folder")
    others = [e for e in entries if e != REPORT_MARKER and e not in written]
    if others:
        shown = ", ".join(others[:3]) + (", ..." if len(others) > 3 else "")
        return f"holds files the report did not write ({shown}); not replacing it"
    if any((out / e).is_dir() or (out / e).is_symlink() for e in entries):
        return "holds a folder or link the report did not write; not replacing it"
    return None


def _remove_old_report(old: Path) -> None:
    """Delete a moved-aside old report: only the files its marker lists, then the folder."""
    try:
        written = set(json.loads((old / REPORT_MARKER).read_text(encoding="utf-8"))["files"])
    except (OSError, ValueError, KeyError, TypeError):
        written = set()
    for name in sorted(written | {REPORT_MARKER}):
        with contextlib.suppress(FileNotFoundError, IsADirectoryError, NotADirectoryError):
            (old / name).unlink()
    with contextlib.suppress(OSError):
        old.rmdir()


def _clean_old_reports(parent: Path, name: str) -> None:
    """Remove ``.<name>.<hex>.old`` folders a killed run left while replacing a report (only
    report folders this tool wrote)."""
    try:
        entries = os.listdir(parent)
    except OSError:
        return
    for entry in entries:
        if entry.startswith(f".{name}.") and entry.endswith(".old"):
            old = parent / entry
            if (old / REPORT_MARKER).is_file() and report_folder_problem(old) is None:
                _remove_old_report(old)


def write_report(result: DiagnosisResult, cfg: Config, out_dir: str | os.PathLike[str], *,
                 bag: str | None = None) -> Path:
    """Write the diagnosis report folder (module docstring) and return its ``report.md``.

    Parameters
    ----------
    result : DiagnosisResult
        What :func:`~hoist_estimator.diagnosis.workflow.diagnose` returned.
    cfg : Config
        The config the diagnosis ran with (the pins' noise levels for the bands and floors).
    out_dir : path-like
        The folder to create. An existing one is replaced once the new one is complete, but
        only an empty folder or a report folder this tool wrote (:func:`report_folder_problem`);
        the old report's files are then deleted, nothing else. Missing parent folders are
        created. A temporary folder left beside it by a killed run is removed.
    bag : str, optional
        The bag's path, named on the page.

    Returns
    -------
    Path
        ``out_dir/report.md``.

    Raises
    ------
    InputError
        ``out_dir`` cannot take a report (:func:`report_folder_problem`).
    """
    out = Path(out_dir)
    problem = report_folder_problem(out)
    if problem is not None:
        raise InputError(f"report folder {out} {problem}")
    parent = out.parent
    _clean_old_reports(parent, out.name)
    tmp = make_staging(parent, out.name, ".tmp")
    try:
        _write_contents(result, cfg, tmp, bag)
        files = sorted(e for e in os.listdir(tmp) if e not in (REPORT_MARKER, STAGING_MARKER))
        (tmp / REPORT_MARKER).write_text(
            json.dumps({"written_by": "hoist-estimator diagnose", "files": files}) + "\n",
            encoding="utf-8")
        (tmp / STAGING_MARKER).unlink()
        os.chmod(tmp, 0o755)  # mkdtemp makes it 0700; a report folder is for reading
        problem = report_folder_problem(out)  # again: the folder may have changed meanwhile
        if problem is not None:
            raise InputError(f"report folder {out} {problem}")
        if out.exists():
            old = parent / f".{out.name}.{uuid.uuid4().hex[:8]}.old"
            os.rename(out, old)
            try:
                os.rename(tmp, out)
            except BaseException:
                os.rename(old, out)
                raise
            _remove_old_report(old)
        else:
            os.rename(tmp, out)
    except BaseException:
        if tmp.exists():  # not renamed into place
            shutil.rmtree(tmp, ignore_errors=True)
        raise
    return out / "report.md"
