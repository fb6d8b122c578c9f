"""Launch the hook-load estimator node on a ROS 2 install (colcon-built workspace).

    ros2 launch hoist_estimator hook_load_estimator.launch.py
    ros2 launch hoist_estimator hook_load_estimator.launch.py namespace:=vessel1 \\
        params_file:=/path/to/node.params.yaml config_file:=/path/to/vessel.yaml

Arguments: ``params_file`` (the node's parameters, default the package's
config/hook_load_estimator.params.yaml), ``namespace`` (every topic of the node moves under
it, e.g. /vessel1/crane/ps/hook_load; default: none), ``config_file`` (overrides the params
file's config_file when given), ``use_sim_time``.

`launch`/`launch_ros` are not available as PyPI wheels; on machines without them use
`.venv/bin/hoist-estimator node --ros-args -r __ns:=/vessel1 --params-file FILE` instead
(same node, same parameters).
"""
import os

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, OpaqueFunction
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node


def _node(context):
    overrides = {
        "use_sim_time": LaunchConfiguration("use_sim_time").perform(context).lower() == "true"}
    config_file = LaunchConfiguration("config_file").perform(context)
    if config_file:
        overrides["config_file"] = config_file
    return [Node(
        package="hoist_estimator",
        executable="hook_load_estimator",
        name="hook_load_estimator",
        namespace=LaunchConfiguration("namespace").perform(context),
        output="screen",
        parameters=[LaunchConfiguration("params_file").perform(context), overrides],
    )]


def generate_launch_description():
    share = get_package_share_directory("hoist_estimator")
    return LaunchDescription([
        DeclareLaunchArgument(
            "params_file",
            default_value=os.path.join(share, "config", "hook_load_estimator.params.yaml"),
            description="the node's parameters (YAML, key /**/hook_load_estimator)"),
        DeclareLaunchArgument(
            "namespace", default_value="",
            description="namespace of the node and its topics, e.g. vessel1 (default: none)"),
        DeclareLaunchArgument(
            "config_file", default_value="",
            description="vessel/crane/reeving/alarm configuration (YAML); overrides the "
                        "params file's config_file when given"),
        DeclareLaunchArgument("use_sim_time", default_value="false",
                              description="take time from /clock (bag replay)"),
        OpaqueFunction(function=_node),
    ])
