"""``hoist-estimator modes``: natural periods of the lift (thesis 5.3)."""
from __future__ import annotations

import argparse
import json
import math
import sys

NAME = "modes"
HELP = "natural periods and mode descriptions of the single or dual lift"
DESCRIPTION = """\
Build the linear multibody lift of the config (vessel held at rest: its heave, roll and pitch
are prescribed; booms, blocks and load free; each hoist wire the linear spring of its reeving's
equivalent stiffness k_eq, settled under its static load share) and solve eigh(K, M) for the
natural periods [s] and mode shapes. Each mode gets a short description from its dominant
coordinates and where its strain energy sits, e.g. "heave of load on hoist wires",
"sway of load (pendulum)", "rotation of boom_ps on boom wires" (with boom_flexibility).

examples:
  hoist-estimator modes
  hoist-estimator modes --cranes ps --json
  hoist-estimator modes --effects block_rotation,boom_flexibility --json

JSON: {"cranes", "effects", "load_t", "hoist_stiffness_N_per_m": {crane: k_eq},
"static_hoist_tension_t": {crane: t}, "modes": [{"period_s" (null for a mechanism),
"frequency_hz", "description", "damping_ratio", "dominant_dofs": [{"dof", "fraction"}]}]}
(longest period first).
"""


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--config", default=None, metavar="YAML",
                   help="configuration file (default: config/thialf_dual_4x20.yaml)")
    p.add_argument("--cranes", default=None, metavar="LIST",
                   help="one crane (single lift) or two, comma-separated (default: the "
                        "config's first two, e.g. ps,sb)")
    p.add_argument("--effects", default=None, metavar="LIST",
                   help="effects, comma-separated ('' = none; default: config); "
                        "block_rotation and boom_flexibility add coordinates")
    p.add_argument("--json", action="store_true", help="print the results as JSON")


def run(args: argparse.Namespace) -> int:
    from hoist_estimator.io.config import load_config
    from hoist_estimator.models import coupled_lift, parse_cranes, parse_effects
    from hoist_estimator.physics.multibody import modes_report

    cfg = parse_effects(load_config(args.config), args.effects)
    cranes = parse_cranes(cfg, args.cranes)
    lift = coupled_lift(cfg, cranes, spring_element=True).lift
    g = cfg.gravity_m_per_s2
    modes = []
    for m in modes_report(lift):
        period = m["period_s"]
        finite = math.isfinite(period)
        modes.append({"period_s": period if finite else None,
                      "frequency_hz": 1.0 / period if finite else 0.0,
                      "description": m["description"], "damping_ratio": m["damping_ratio"],
                      "dominant_dofs": m["dominant_dofs"]})
    out = {
        "cranes": list(cranes), "effects": list(cfg.effects.enabled),
        "load_t": cfg.load.mass_t + cfg.load.rigging_mass_t,
        "hoist_stiffness_N_per_m": {c.name: c.hoist_stiffness_N_per_m
                                    for c in lift.geometry.cranes},
        "static_hoist_tension_t": {n: float(t) / g / 1000.0
                                   for n, t in zip(lift.crane_names,
                                                   lift.static_hoist_tension_N())},
        "modes": modes,
    }
    if args.json:
        json.dump(out, sys.stdout, indent=2)
        print()
        return 0
    kind = "dual" if len(cranes) == 2 else "single"
    print(f"natural periods of the {kind} lift ({', '.join(cranes)}; load + rigging "
          f"{out['load_t']:.0f} t; effects {', '.join(out['effects']) or 'none'})")
    print(f"  {'period [s]':>10s}  {'damping':>7s}  mode")
    for m in modes:
        p = "inf" if m["period_s"] is None else f"{m['period_s']:.3f}"
        z = "-" if m["damping_ratio"] is None else f"{100 * m['damping_ratio']:.1f} %"
        print(f"  {p:>10s}  {z:>7s}  {m['description']}")
    return 0
