"""The Foxglove layout of the project's topics (``config/foxglove_layout.json``), built from
the configuration with the Foxglove SDK's typed layout classes.

One column per crane: the share of the rated capacity as a gauge (0-120 %), the hook load in
tonnes over the last 10 minutes (estimate, its 1-sigma band, PLC-style reading, static load),
the DAF and the live correction factor, the winch mode and the sheaves' stick state over time;
then the crane's latest alarm. A last column: the ``/diagnostics`` summary. Forces are in
newtons on the topics, so a user script per crane (saved in the layout, run by Foxglove)
publishes ``/studio_script/<crane>/hook_load_t`` in tonnes and as a share of the rated
capacity, with g and the rated capacity of the configuration. The layout works on a live
connection (``hoist-estimator view --foxglove PORT``) and on a recorded bag alike.

usage: python -m hoist_estimator.ros.view.foxglove_layout [--config YAML] [--namespace NS]
       [--out PATH]
"""
from __future__ import annotations

import argparse
import sys

__all__ = ["build_layout", "WINDOW_S"]

WINDOW_S = 600.0
"""Time window of the plots [s]."""

_SCRIPT = """\
// Hook load of crane {crane} in tonnes and as a share of its rated capacity (config: g =
// {g} m/s^2, rated capacity {rated:g} t); written by hoist_estimator.ros.view.foxglove_layout.
// The event type is written out (the fields used of hoist_estimator/msg/HookLoadEstimate),
// so the script compiles before the data source is connected.
type Estimate = {{
  hook_load: number;
  hook_load_sigma: number;
  static_load: number;
  plc_load: number;
}};

type Output = {{
  hook_load_t: number;
  hook_load_upper_t: number;
  hook_load_lower_t: number;
  static_load_t: number;
  plc_load_t: number;
  capacity_share: number;
}};

export const inputs = ["{topic}"];
export const output = "/studio_script/{crane}/hook_load_t";

const T_PER_N = 1 / (1000 * {g});
const RATED_T = {rated};

export default function script(event: {{ topic: string; message: Estimate }}): Output {{
  const m = event.message;
  const t = m.hook_load * T_PER_N, s = m.hook_load_sigma * T_PER_N;
  return {{
    hook_load_t: t,
    hook_load_upper_t: t + s,
    hook_load_lower_t: t - s,
    static_load_t: m.static_load * T_PER_N,
    plc_load_t: m.plc_load * T_PER_N,
    capacity_share: t / RATED_T,
  }};
}}
"""


def build_layout(cfg, cranes=None, topic_prefix: str = "/") -> str:
    """The layout as JSON text (indented).

    Parameters
    ----------
    cfg : hoist_estimator.io.config.Config
    cranes : list of str, optional
        Default: every crane of ``cfg``.
    topic_prefix : str
        Namespace of the topics (``"/"``, or ``"/vessel1/"``).
    """
    import foxglove.layouts as fl

    g = cfg.gravity_m_per_s2
    warn, over = 0.95, cfg.alarms.overload_fraction
    columns, scripts = [], {}
    for c in (cranes or list(cfg.cranes)):
        rated = cfg.cranes[c].rated_capacity_t
        est = f"{topic_prefix}crane/{c}/hook_load"
        out = f"/studio_script/{c}/hook_load_t"
        scripts[f"hook_load_t_{c}"] = fl.UserScript(
            name=f"{c}: hook load in tonnes",
            source_code=_SCRIPT.format(crane=c, g=g, rated=rated, topic=est))
        gauge = fl.GaugePanel(title=f"{c}: share of rated {rated:g} t (warning {100 * warn:g} %, "
                                    f"overload {100 * over:g} %)",
                              config=fl.GaugeConfig(path=f"{out}.capacity_share", style="bar",
                                                    min_value=0.0, max_value=1.2,
                                                    tick_interval=0.05, show_ticks=True,
                                                    color_mode="colormap",
                                                    color_map="red-yellow-green",
                                                    reverse=True))
        trend = fl.PlotPanel(title=f"{c}: hook load [t], last {WINDOW_S / 60:g} min",
                             config=fl.PlotConfig(
                                 paths=[
                                     fl.PlotSeries(value=f"{out}.hook_load_t", label="estimate",
                                                   color="#1f77b4", timestamp_method="receiveTime"),
                                     fl.PlotSeries(value=f"{out}.hook_load_upper_t",
                                                   label="+1 sigma", color="#9ecae1",
                                                   line_style="dashed",
                                                   timestamp_method="receiveTime"),
                                     fl.PlotSeries(value=f"{out}.hook_load_lower_t",
                                                   label="-1 sigma", color="#9ecae1",
                                                   line_style="dashed",
                                                   timestamp_method="receiveTime"),
                                     fl.PlotSeries(value=f"{out}.plc_load_t",
                                                   label="PLC-style reading", color="#ff7f0e",
                                                   timestamp_method="receiveTime"),
                                     fl.PlotSeries(value=f"{out}.static_load_t",
                                                   label="static load", color="#2ca02c",
                                                   timestamp_method="receiveTime"),
                                 ],
                                 show_legend=True, legend_display="top",
                                 time_window_mode="sliding", following_view_width=WINDOW_S,
                                 y_axis_label="t"))
        factors = fl.PlotPanel(title=f"{c}: DAF and live correction factor C_f [-]",
                               config=fl.PlotConfig(
                                   paths=[fl.PlotSeries(value=f"{est}.dynamic_amplification",
                                                        label="DAF",
                                                        timestamp_method="receiveTime"),
                                          fl.PlotSeries(value=f"{est}.correction_factor",
                                                        label="C_f",
                                                        timestamp_method="receiveTime")],
                                   show_legend=True, legend_display="top",
                                   time_window_mode="sliding", following_view_width=WINDOW_S))
        modes = fl.StateTransitionsPanel(title=f"{c}: winch mode (0 idle, 1 hoisting, "
                                               f"2 lowering), sheaves stuck",
                                         config=fl.StateTransitionsConfig(paths=[
                                             fl.StateTransitionsSeries(
                                                 value=f"{est}.winch_mode", label="winch mode",
                                                 timestamp_method="receiveTime"),
                                             fl.StateTransitionsSeries(
                                                 value=f"{est}.sheaves_stuck",
                                                 label="sheaves stuck",
                                                 timestamp_method="receiveTime")]))
        alarm = fl.RawMessagesPanel(title=f"{c}: latest alarm",
                                    config=fl.RawMessagesConfig(
                                        topic_path=f"{topic_prefix}crane/{c}/alarm",
                                        expansion="all"))
        columns.append(fl.SplitItem(proportion=2, content=fl.SplitContainer(
            direction="column", items=[fl.SplitItem(proportion=p, content=x) for p, x in
                                       ((0.6, gauge), (2.0, trend), (1.0, factors),
                                        (0.6, modes), (1.0, alarm))])))
    diag = fl.DiagnosticsSummaryPanel(title="sensor health (/diagnostics)",
                                      config=fl.DiagnosticsSummaryConfig(
                                          topic_to_render="/diagnostics", sort_by_level=True,
                                          seconds_until_stale=5.0))
    columns.append(fl.SplitItem(proportion=1, content=diag))
    layout = fl.Layout(content=fl.SplitContainer(direction="row", items=columns),
                       user_scripts=scripts)
    import json

    return json.dumps(json.loads(layout.to_json()), indent=1)  # diffable when committed


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m hoist_estimator.ros.view.foxglove_layout",
                                 description="Write the Foxglove layout of the project's "
                                             "topics (JSON).")
    ap.add_argument("--config", default=None, metavar="YAML",
                    help="configuration (default: the package's)")
    ap.add_argument("--namespace", default="/", metavar="NS",
                    help="namespace of the node's topics, e.g. /vessel1 (default: the root)")
    ap.add_argument("--out", default=None, metavar="PATH", help="output file (default stdout)")
    a = ap.parse_args(argv)
    from hoist_estimator.io.config import load_config

    prefix = "/" + a.namespace.strip("/") + "/" if a.namespace.strip("/") else "/"
    text = build_layout(load_config(a.config), topic_prefix=prefix)
    if a.out:
        with open(a.out, "w", encoding="utf-8") as f:
            f.write(text + "\n")
    else:
        sys.stdout.write(text + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
