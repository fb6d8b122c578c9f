"""``hoist-estimator node``: the live hook-load estimator (rclpy node)."""
from __future__ import annotations

import argparse

NAME = "node"
HELP = "run the live hook-load estimator node (rclpy)"
DESCRIPTION = """\
Subscribe to mru/motion, crane/<c>/load_pin and crane/<c>/state (SensorDataQoS), step the
coupled model (reevings + vessel/boom/block/load, measured vessel motion imposed) beside
the crane, and publish crane/<c>/hook_load (HookLoadEstimate),
crane/<c>/alarm (HookLoadAlarm, latched) and /diagnostics. The names are relative: in the
root namespace /mru/motion, /crane/ps/hook_load, ...; with -r __ns:=/vessel1 they move to
/vessel1/... (/diagnostics stays absolute unless remapped). The same node is installed for
`ros2 run hoist_estimator hook_load_estimator`.

ROS parameters (after --ros-args, e.g. --params-file config/hook_load_estimator.params.yaml or
-p cranes:=[ps]): config_file, cranes, plant, reorder_latency_s, max_stamp_lead_s,
diagnostics_period_s, idle_grace_s, input_queue_depth, params_file, state_file,
state_period_s, state_max_age_s, use_sim_time (descriptions and ranges in the params file).
A bad value is one error line and exit 1. Ctrl-C stops it.

Inputs in standard ROS messages (sensor_msgs/Imu + a heave topic, WrenchStamped / Float64 /
Float64MultiArray load cells, JointState winches): an inputs: section under ros__parameters,
e.g. --params-file config/hook_load_estimator.standard_messages.params.yaml (units, signs and
the frame are in that file and the README); default: the package's own messages.

The node learns each crane's sheave friction from its winch operations. params_file starts it
from a learned-parameters file (`calibrate --params-out`, `replay --params-out`); with
state_file it keeps its state (static loads, friction state, learned friction, active alarms)
in that file, written atomically every state_period_s and at shutdown, and a node started
again with the same file resumes from it (estimates flagged re-initialising for 5 s, the
alarms re-published).

examples:
  hoist-estimator node
  hoist-estimator node --ros-args --params-file config/hook_load_estimator.params.yaml
  hoist-estimator node --ros-args -p cranes:="[ps]" -p use_sim_time:=true
  hoist-estimator node --ros-args -r __ns:=/vessel1
  hoist-estimator node --ros-args -p state_file:=/var/lib/hoist_estimator/lift.state.yaml
"""


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--config", default=None, metavar="YAML",
                   help="configuration file (default for the config_file parameter)")
    p.add_argument("--ros-args", nargs=argparse.REMAINDER, default=None, dest="ros_args",
                   help="everything after this goes to ROS (parameters, remapping)")


def run(args: argparse.Namespace) -> int:
    from hoist_estimator.ros.node import run_node

    return run_node(args)
