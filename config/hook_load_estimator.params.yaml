# Parameters of the hook_load_estimator node (ros2 run hoist_estimator hook_load_estimator
#   --ros-args --params-file config/hook_load_estimator.params.yaml).
hook_load_estimator:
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
    # ahead [s]; larger tolerates more network reordering, adds that much latency.
    reorder_latency_s: 0.25
    # Period of /diagnostics and of the staleness check [s].
    diagnostics_period_s: 1.0
    # [ADVANCED] Input time runs on with the clock (to release held inputs and flag stale ones
    # once every input stopped) only after no message arrived for this long [s].
    idle_grace_s: 1.0
    # [ADVANCED] History depth of the best-effort sensor subscriptions [messages]; 100 holds
    # 1 s of inputs, so a short pause of the node loses none.
    input_queue_depth: 100
    # Standard: take time from /clock (bag replay with --clock).
    use_sim_time: false
