"""``hoist-estimator simulate``: a lift scenario on the coupled model, written as a bag."""
from __future__ import annotations

import argparse
import json
import math
import sys
import time

NAME = "simulate"
HELP = "simulate a lift (vessel in a sea state, coupled reeving model) and write a bag"
DESCRIPTION = """\
Simulate a single or dual-crane lift on the coupled model (thesis ch. 5: the vessel's heave,
roll and pitch from a JONSWAP sea state through the vessel RAOs, the booms, blocks and load
as a linear multibody model, each crane's hoist wire replaced by its sheave-chain reeving with
stick-slip friction) and write what the vessel would record, plus the ground truth, as a
rosbag2 bag:

  /mru/motion               VesselMotion at mru.rate_hz (10 Hz)
  /crane/<c>/load_pin       LoadPin per sensor at pins.rate_hz, with pins.noise_std_N
  /crane/<c>/state          CraneState (winch payout/speed, boom angle, hoist length)
  /truth/crane/<c>/hook_load  HookLoadEstimate with the true hook_load and static_load
                            (and the noise-free pin wire forces, winch mode, sheaves stuck)

Scenarios:
  free_hanging  the load hangs on the hook(s) in the sea state
  crane_ops     free hanging with hoists and lowers (1 m per winch at 0.1 m/s, every 60 s)
  full_lift     free floating (load on the barge), load transfer (the barge's support ramps
                to zero while the winches hoist), free hanging with hoists and lowers, set
                down, free floating (phases scale with --duration; 600 s: 60/90/../90/60 s)
  quay_lift     the load rests on a quay (fixed, not moving with the waves; the hooks carry
                10 %), the winches haul in until it lifts off, hold it, pay out until it
                lands again: the hook load follows the payout through the rope's stiffness.
                Sheltered water only (e.g. --hs 0.1 --tp 5); needs --duration >= 159 s

--standard-messages writes the sensors in the standard ROS message types a vessel's graph
publishes (the inputs of config/hook_load_estimator.standard_messages.params.yaml) instead:

  /mru/imu                  sensor_msgs/Imu (orientation from roll and pitch, body rates)
  /mru/heave                nav_msgs/Odometry (pose z = heave, twist z = heave rate)
  /crane/<c>/load_cell_<n>  geometry_msgs/WrenchStamped per pin (force z = pin force [N])
  /crane/<c>/joint_states   sensor_msgs/JointState (<c>_winch_lf.. payout and speed; <c>_boom,
                            <c>_slew, <c>_hoist_length)

The MRU's accelerations have no field in these types and are not written (replay --topics
with that file reads the bag).

The same seed gives the same bag. --effects takes effect names separated by commas
(sheave_friction, nonlinear_wire_stiffness, wire_damping, block_rotation, boom_flexibility,
sensor_dynamics, pin_calibration); an empty string means none; without the option the config's
effects.enabled apply.

examples:
  hoist-estimator simulate --out lift_bag
  hoist-estimator simulate --scenario full_lift --hs 2.5 --tp 11 --duration 900 --out lift_bag
  hoist-estimator simulate --scenario crane_ops --cranes ps \\
      --effects sheave_friction,block_rotation --heading 90 --seed 3 --out ops_bag --overwrite
  hoist-estimator simulate --effects "" --storage sqlite3 --out calm_bag --json
  hoist-estimator simulate --scenario crane_ops --standard-messages --out std_bag

JSON: {"bag", "storage", "scenario", "cranes", "effects", "duration_s", "seed", "sea_state":
{"hs_m", "tp_s", "gamma", "heading_deg"}, "topics": {topic: message count},
"hook_load_t": {crane: {"static", "min", "max"}}, "wall_time_s", "real_time_factor"}
"""


def add_arguments(p: argparse.ArgumentParser) -> None:
    from hoist_estimator.simulation.scenarios import SCENARIOS

    p.add_argument("--scenario", choices=SCENARIOS, default="free_hanging",
                   help="lift scenario (default: free_hanging)")
    p.add_argument("--cranes", default=None, metavar="LIST",
                   help="one crane (single lift) or two, comma-separated (default: the "
                        "config's first two, a dual lift, e.g. ps,sb)")
    p.add_argument("--hs", type=float, default=2.0, metavar="M",
                   help="significant wave height Hs [m] (default 2.0; 0: calm)")
    p.add_argument("--tp", type=float, default=10.0, metavar="S",
                   help="peak period Tp [s] (default 10.0)")
    p.add_argument("--gamma", type=float, default=3.3, metavar="G",
                   help="JONSWAP peak enhancement [-] (default 3.3; 1: Pierson-Moskowitz)")
    p.add_argument("--heading", type=float, default=150.0, metavar="DEG",
                   help="wave heading [deg]: direction the waves travel towards, from the bow "
                        "counter-clockwise (180 head seas, 90 beam seas; default 150)")
    p.add_argument("--duration", type=float, default=600.0, metavar="S",
                   help="length of the recording [s] (default 600; full_lift needs >= 120)")
    p.add_argument("--seed", type=int, default=0, help="seed of waves and noise (default 0)")
    p.add_argument("--barge-operations", action="store_true",
                   help="full_lift: lower and hoist the hooks by 1 m per winch while the load "
                        "still rests on the barge (as when the hooks are brought down to the "
                        "rigging and the slack taken up before the lift-off)")
    p.add_argument("--effects", default=None, metavar="LIST",
                   help="effects in the truth, comma-separated ('' = none; default: config)")
    p.add_argument("--out", required=True, metavar="BAG",
                   help="bag folder to create (rosbag2 layout: metadata.yaml and the storage "
                        "file)")
    p.add_argument("--storage", choices=("mcap", "sqlite3"), default="mcap",
                   help="bag storage plugin (default mcap)")
    p.add_argument("--overwrite", action="store_true",
                   help="replace an existing bag (only a bag folder: nothing else is replaced)")
    p.add_argument("--config", default=None, metavar="YAML",
                   help="configuration file (default: config/thialf_dual_4x20.yaml)")
    p.add_argument("--standard-messages", action="store_true",
                   help="write the sensors as sensor_msgs/Imu + nav_msgs/Odometry heave, "
                        "geometry_msgs/WrenchStamped load cells and sensor_msgs/JointState "
                        "winches (see above) instead of the package's own messages")
    p.add_argument("--json", action="store_true", help="print a summary as JSON")


def _check(name: str, value: float, lo: float, hi: float = math.inf) -> None:
    from hoist_estimator.errors import InputError

    if not (math.isfinite(value) and lo <= value <= hi):
        rng = f">= {lo:g}" if hi == math.inf else f"in [{lo:g}, {hi:g}]"
        raise InputError(f"{name} must be a finite number {rng}, got {value}")


def run(args: argparse.Namespace) -> int:
    from hoist_estimator.errors import InputError
    from hoist_estimator.io.bags import open_bag
    from hoist_estimator.io.outputs import check_bag_output
    from hoist_estimator.io.config import load_config
    from hoist_estimator.io.recording_bag import write_recording
    from hoist_estimator.models import parse_cranes, parse_effects
    from hoist_estimator.simulation.scenarios import LiftScenario, SeaState, simulate_lift

    _check("--hs", args.hs, 0.0, 20.0)
    _check("--tp", args.tp, 2.0, 30.0)
    _check("--gamma", args.gamma, 1.0, 10.0)
    _check("--heading", args.heading, -360.0, 360.0)
    _check("--duration", args.duration, 1.0, 6 * 3600.0)
    if not 0 <= args.seed < 2**63:
        raise InputError(f"--seed must be an integer in [0, 2^63), got {args.seed}")
    if args.scenario == "full_lift" and args.duration < 120.0:
        raise InputError(f"--duration must be >= 120 s for full_lift, got {args.duration:g}")
    check_bag_output(args.out, overwrite=args.overwrite, inputs=[args.config])
    cfg = parse_effects(load_config(args.config), args.effects)
    cranes = parse_cranes(cfg, args.cranes)
    sea = SeaState(args.hs, args.tp, args.gamma, math.radians(args.heading))
    scenario = LiftScenario(name=args.scenario, duration_s=args.duration, sea=sea,
                            cranes=cranes, seed=args.seed,
                            barge_operations=args.barge_operations)
    tty = sys.stderr.isatty()

    def progress(stage: str):
        def show(fraction: float) -> None:
            if tty:
                print(f"\r  {stage} {100.0 * fraction:5.1f} %", end="", file=sys.stderr,
                      flush=True)
        return show

    t0 = time.perf_counter()
    rec, _ = simulate_lift(cfg, scenario, progress=progress("simulating"))
    wall = time.perf_counter() - t0
    if tty:
        print(file=sys.stderr)
    write_recording(rec, args.out, storage=args.storage, overwrite=args.overwrite,
                    progress=progress("writing   "), standard_messages=args.standard_messages)
    if tty:
        print(file=sys.stderr)
    info = open_bag(args.out, verify=False)
    topics = {name: t.count for name, t in info.topics.items()}
    g = cfg.gravity_m_per_s2
    summary = {
        "bag": str(args.out), "storage": args.storage, "scenario": args.scenario,
        "cranes": list(cranes), "effects": list(cfg.effects.enabled),
        "duration_s": args.duration, "seed": args.seed,
        "sea_state": {"hs_m": args.hs, "tp_s": args.tp, "gamma": args.gamma,
                      "heading_deg": args.heading},
        "topics": topics,
        "hook_load_t": {tr.crane: {"static": float(tr.static_load_N.max()) / g / 1000.0,
                                   "min": float(tr.hook_load_N.min()) / g / 1000.0,
                                   "max": float(tr.hook_load_N.max()) / g / 1000.0}
                        for tr in rec.truth},
        "wall_time_s": wall, "real_time_factor": args.duration / wall if wall > 0 else None,
    }
    if args.json:
        json.dump(summary, sys.stdout, indent=2)
        print()
    else:
        print(f"wrote {args.out} ({args.storage}): {args.scenario}, cranes "
              f"{','.join(cranes)}, {args.duration:g} s, Hs {args.hs:g} m, Tp {args.tp:g} s, "
              f"heading {args.heading:g} deg, effects {','.join(cfg.effects.enabled) or 'none'}")
        for topic, n in topics.items():
            print(f"  {topic:32s} {n:8d} messages")
        for crane, h in summary["hook_load_t"].items():
            print(f"  crane {crane}: hook load {h['min']:.0f} .. {h['max']:.0f} t "
                  f"(static up to {h['static']:.0f} t)")
    return 0
