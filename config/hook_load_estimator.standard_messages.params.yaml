# Parameters of the hook_load_estimator node on a vessel whose ROS 2 graph already publishes
# its sensors in standard messages: an MRU driver publishing sensor_msgs/Imu and its heave as
# nav_msgs/Odometry, wrench load cells (geometry_msgs/WrenchStamped) and the winches as joints
# (sensor_msgs/JointState). The node reads the inputs: section (below ros__parameters);
# `hoist-estimator replay|calibrate|diagnose BAG --topics` takes this file too. The topic names
# and joint names are those `hoist-estimator simulate --standard-messages` writes.
# Every other parameter is as in config/hook_load_estimator.params.yaml (defaults when left out).
#
# Units, signs and frames (hoist_estimator/io/adapters.py):
# - Imu: orientation = the rotation of the MRU's body frame (REP 103: x forward, y port, z up;
#   mounted parallel to the vessel axes) relative to a level z-up frame (REP 145; the yaw is not
#   used). roll, pitch = its Z-Y-X Euler angles [rad] (roll + starboard down, pitch + bow down);
#   their rates from angular_velocity [rad/s, body axes]. linear_acceleration is not used.
#   A quaternion with |q| within 1 +- quaternion_tolerance is normalised; further off it is
#   INPUT_INVALID on the mru.
# - heave: Odometry pose.pose.position.z [m, up +], twist.twist.linear.z [m/s] (a level
#   frame); PointStamped point.z or Float64 data [m, up +] with the rate derived (backward
#   difference of the last two samples).
# - load cells: wrench.force.<force> [N]: the cell's measuring axis, signed so the load reads
#   positive (x, y, z, -x, -y, -z, or norm), times scale [N per unit].
# - winches: JointState position [m, + paying out] and velocity [m/s], times scale [m per joint
#   unit], one joint per winch in the order LF, RF, LR, RR; boom_angle [rad], slew_angle [rad],
#   hoist_length [m]: a joint's position or a number (left out: the config's value).
# - A message without a header stamp (Float64, Float64MultiArray) is stamped with the receive
#   time; /diagnostics says so (hoist_estimator/adapter/<topic>, WARN).
/**/hook_load_estimator:
  ros__parameters:
    config_file: ""
    inputs:
      mru:
        type: imu
        topic: mru/imu
        quaternion_tolerance: 0.01
        sync_tolerance_s: 0.005
        heave:
          type: odometry
          topic: mru/heave
      cranes:
        ps:
          pin1: {type: wrench, topic: crane/ps/load_cell_1, force: z, scale: 1.0}
          pin2: {type: wrench, topic: crane/ps/load_cell_2, force: z, scale: 1.0}
          state:
            type: joint_state
            topic: crane/ps/joint_states
            winches: [ps_winch_lf, ps_winch_rf, ps_winch_lr, ps_winch_rr]
            scale: 1.0
            boom_angle: ps_boom
            slew_angle: ps_slew
            hoist_length: ps_hoist_length
        sb:
          pin1: {type: wrench, topic: crane/sb/load_cell_1, force: z, scale: 1.0}
          pin2: {type: wrench, topic: crane/sb/load_cell_2, force: z, scale: 1.0}
          state:
            type: joint_state
            topic: crane/sb/joint_states
            winches: [sb_winch_lf, sb_winch_rf, sb_winch_lr, sb_winch_rr]
            scale: 1.0
            boom_angle: sb_boom
            slew_angle: sb_slew
            hoist_length: sb_hoist_length
