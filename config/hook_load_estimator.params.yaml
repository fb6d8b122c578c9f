# Parameters of the hook_load_estimator node (ros2 run hoist_estimator hook_load_estimator
#   --ros-args --params-file config/hook_load_estimator.params.yaml, or the launch file's
#   params_file). The key matches the node in any namespace (-r __ns:=/vessel1).
# Each parameter is read-only (read at start-up) and has a range, shown by
# `ros2 param describe /hook_load_estimator NAME`; a value of the wrong type or out of range
# stops the node with one error line (exit 1).
/**/hook_load_estimator:
  ros__parameters:
    # Vessel/crane/reeving/alarm configuration (YAML, see config/thialf_dual_4x20.yaml).
    # Empty: the package's default config.
    config_file: ""
    # Cranes to estimate; [""] = every crane of the config.
    cranes: [""]
    # [ADVANCED] Model run beside the crane: "coupled" (each crane's sheave-friction reeving
    # coupled to the vessel/boom/block/load model, the measured vessel motion imposed) or
    # "reeving" (each crane's reeving alone, vessel at rest).
    plant: coupled
    # [ADVANCED] Inputs are applied in header-stamp order once a newer stamp is this far
    # ahead [s], 0-10; larger tolerates more network reordering, adds that much latency.
    reorder_latency_s: 0.25
    # [ADVANCED] An input stamped more than this ahead of the inputs' time (the newest
    # accepted stamp, run on by the node's clock) is rejected as INPUT_INVALID, unless an
    # input of another crane or the MRU confirms the jump [s], 0.05-3600. 1 s is 10 periods
    # at 10 Hz, far beyond synchronised sensor clocks and network reordering.
    max_stamp_lead_s: 1.0
    # Period of /diagnostics and of the staleness check [s], 0.05-60.
    diagnostics_period_s: 1.0
    # [ADVANCED] Input time runs on with the clock (to release held inputs and flag stale ones
    # once every input stopped) only after no message arrived for this long [s], 0-60.
    idle_grace_s: 1.0
    # [ADVANCED] History depth of the best-effort sensor subscriptions [messages], 1-100000;
    # 100 holds 1 s of inputs, so a short pause of the node loses none.
    input_queue_depth: 100
    # Learned crane parameters (YAML) to start the friction learner from: written by
    # `hoist-estimator calibrate --params-out`, `replay --params-out`, or a node's state_file.
    # Empty: start from the config's friction (learned again from the first operations).
    params_file: ""
    # Where the node keeps its state: static loads, the crane's friction state, the learned
    # friction and the active alarms. Written atomically every state_period_s and at shutdown;
    # read at start: after a crash or restart the node resumes from it (estimates flagged
    # STATUS_REINITIALIZING for the first seconds, alarms re-published). It is a parameters
    # file too. Empty: no state kept. E.g. /var/lib/hoist_estimator/ps_sb.state.yaml
    state_file: ""
    # Period of the state file's writes [s], 0.1-3600.
    state_period_s: 2.0
    # [ADVANCED] A state file older than this is not resumed (the load may have changed while
    # the node was down); its learned parameters are still used [s], 0-1e7.
    state_max_age_s: 600.0
    # Standard: take time from /clock (bag replay with --clock).
    use_sim_time: false
