"""Launch the hook-load estimator node on a ROS 2 install (colcon-built workspace).

    ros2 launch hoist_estimator hook_load_estimator.launch.py config_file:=/path/to/vessel.yaml

`launch`/`launch_ros` are not available as PyPI wheels; on machines without them use
`.venv/bin/hoist-estimator node` instead (same node, same parameters).
"""
import os

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node


def generate_launch_description():
    share = get_package_share_directory("hoist_estimator")
    default_config = os.path.join(share, "config", "thialf_dual_4x20.yaml")
    return LaunchDescription([
        DeclareLaunchArgument("config_file", default_value=default_config,
                              description="vessel/crane/reeving/alarm configuration (YAML)"),
        DeclareLaunchArgument("use_sim_time", default_value="false",
                              description="take time from /clock (bag replay)"),
        Node(
            package="hoist_estimator",
            executable="hook_load_estimator",
            name="hook_load_estimator",
            output="screen",
            parameters=[{
                "config_file": LaunchConfiguration("config_file"),
                "use_sim_time": LaunchConfiguration("use_sim_time"),
            }],
        ),
    ])
