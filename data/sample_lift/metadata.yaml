rosbag2_bagfile_information:
  compression_format: ''
  compression_mode: ''
  custom_data: null
  duration:
    nanoseconds: 150000000000
  files:
  - duration:
      nanoseconds: 150000000000
    message_count: 13509
    path: sample_lift.mcap
    starting_time:
      nanoseconds_since_epoch: 1700000000000000000
  message_count: 13509
  relative_file_paths:
  - sample_lift.mcap
  ros_distro: rosbags
  starting_time:
    nanoseconds_since_epoch: 1700000000000000000
  storage_identifier: mcap
  topics_with_message_count:
  - message_count: 1501
    topic_metadata:
      name: /mru/motion
      offered_qos_profiles:
      - avoid_ros_namespace_conventions: false
        deadline:
          nsec: 0
          sec: 0
        depth: 5
        durability: volatile
        history: keep_last
        lifespan:
          nsec: 0
          sec: 0
        liveliness: system_default
        liveliness_lease_duration:
          nsec: 0
          sec: 0
        reliability: best_effort
      serialization_format: cdr
      type: hoist_estimator/msg/VesselMotion
      type_description_hash: 
        RIHS01_2238d160eb2eff13c2161678b59f234be9ec793ac2731eaef373aa7f2ef46b9f
  - message_count: 3002
    topic_metadata:
      name: /crane/ps/load_pin
      offered_qos_profiles:
      - avoid_ros_namespace_conventions: false
        deadline:
          nsec: 0
          sec: 0
        depth: 5
        durability: volatile
        history: keep_last
        lifespan:
          nsec: 0
          sec: 0
        liveliness: system_default
        liveliness_lease_duration:
          nsec: 0
          sec: 0
        reliability: best_effort
      serialization_format: cdr
      type: hoist_estimator/msg/LoadPin
      type_description_hash: 
        RIHS01_b9136080425e43bad2cf1408098a336a514f7b3c656c214c47585f39e8f56f2c
  - message_count: 1501
    topic_metadata:
      name: /crane/ps/state
      offered_qos_profiles:
      - avoid_ros_namespace_conventions: false
        deadline:
          nsec: 0
          sec: 0
        depth: 5
        durability: volatile
        history: keep_last
        lifespan:
          nsec: 0
          sec: 0
        liveliness: system_default
        liveliness_lease_duration:
          nsec: 0
          sec: 0
        reliability: best_effort
      serialization_format: cdr
      type: hoist_estimator/msg/CraneState
      type_description_hash: 
        RIHS01_031d7d07c027e7937db49383cfc8ace8656dee3ec7ac7590a565b4938f03eb64
  - message_count: 1501
    topic_metadata:
      name: /truth/crane/ps/hook_load
      offered_qos_profiles:
      - avoid_ros_namespace_conventions: false
        deadline:
          nsec: 0
          sec: 0
        depth: 10
        durability: volatile
        history: keep_last
        lifespan:
          nsec: 0
          sec: 0
        liveliness: system_default
        liveliness_lease_duration:
          nsec: 0
          sec: 0
        reliability: reliable
      serialization_format: cdr
      type: hoist_estimator/msg/HookLoadEstimate
      type_description_hash: 
        RIHS01_ad53543c1dd92f26170e21d794eabe6b2aa2f33efb67cf1fcbdbe88061b151f2
  - message_count: 3002
    topic_metadata:
      name: /crane/sb/load_pin
      offered_qos_profiles:
      - avoid_ros_namespace_conventions: false
        deadline:
          nsec: 0
          sec: 0
        depth: 5
        durability: volatile
        history: keep_last
        lifespan:
          nsec: 0
          sec: 0
        liveliness: system_default
        liveliness_lease_duration:
          nsec: 0
          sec: 0
        reliability: best_effort
      serialization_format: cdr
      type: hoist_estimator/msg/LoadPin
      type_description_hash: 
        RIHS01_b9136080425e43bad2cf1408098a336a514f7b3c656c214c47585f39e8f56f2c
  - message_count: 1501
    topic_metadata:
      name: /crane/sb/state
      offered_qos_profiles:
      - avoid_ros_namespace_conventions: false
        deadline:
          nsec: 0
          sec: 0
        depth: 5
        durability: volatile
        history: keep_last
        lifespan:
          nsec: 0
          sec: 0
        liveliness: system_default
        liveliness_lease_duration:
          nsec: 0
          sec: 0
        reliability: best_effort
      serialization_format: cdr
      type: hoist_estimator/msg/CraneState
      type_description_hash: 
        RIHS01_031d7d07c027e7937db49383cfc8ace8656dee3ec7ac7590a565b4938f03eb64
  - message_count: 1501
    topic_metadata:
      name: /truth/crane/sb/hook_load
      offered_qos_profiles:
      - avoid_ros_namespace_conventions: false
        deadline:
          nsec: 0
          sec: 0
        depth: 10
        durability: volatile
        history: keep_last
        lifespan:
          nsec: 0
          sec: 0
        liveliness: system_default
        liveliness_lease_duration:
          nsec: 0
          sec: 0
        reliability: reliable
      serialization_format: cdr
      type: hoist_estimator/msg/HookLoadEstimate
      type_description_hash: 
        RIHS01_ad53543c1dd92f26170e21d794eabe6b2aa2f33efb67cf1fcbdbe88061b151f2
  version: 9
