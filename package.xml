<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>hoist_estimator</name>
  <version>0.1.0</version>
  <description>Live on-board hook-load estimation for offshore heavy-lift crane vessels: a sheave-friction
    reeving model coupled to the imposed vessel motion, its messages, an rclpy node, bag replay and
    model-gap diagnosis.</description>
  <maintainer email="maintainers@hoist-estimator.org">hoist_estimator maintainers</maintainer>
  <license>Apache-2.0</license>

  <buildtool_depend>ament_cmake</buildtool_depend>
  <buildtool_depend>ament_cmake_python</buildtool_depend>
  <buildtool_depend>rosidl_default_generators</buildtool_depend>

  <depend>std_msgs</depend>
  <depend>builtin_interfaces</depend>

  <!-- the node and the live tools (echo, play, demo) -->
  <exec_depend>rosidl_default_runtime</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>rosidl_parser</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <!-- launch/hook_load_estimator.launch.py -->
  <exec_depend>launch</exec_depend>
  <exec_depend>launch_ros</exec_depend>
  <!-- the core: numerics, the numba reeving kernel, configuration, figures -->
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-numba</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <!-- bags: rosbags has no rosdep key (pip key by the python3-NAME-pip convention; pinned
       rosbags>=0.11,<0.12 in requirements.txt); lz4 for lz4-compressed bags -->
  <exec_depend>python3-rosbags-pip</exec_depend>
  <exec_depend>python3-lz4</exec_depend>
  <!-- the live view: its web server, and the Foxglove SDK's WebSocket server (pip) -->
  <exec_depend>python3-aiohttp</exec_depend>
  <exec_depend>python3-foxglove-sdk-pip</exec_depend>

  <test_depend>python3-pytest</test_depend>
  <!-- the bag tests read bags back with mcap + mcap-ros2-support too (no rosdep keys) -->
  <test_depend>python3-mcap-pip</test_depend>
  <test_depend>python3-mcap-ros2-support-pip</test_depend>

  <member_of_group>rosidl_interface_packages</member_of_group>

  <export>
    <build_type>ament_cmake</build_type>
  </export>
</package>
