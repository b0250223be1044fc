rosbag2_bagfile_information:
  version: 9
  storage_identifier: mcap
  duration:
    nanoseconds: 25000500002
  starting_time:
    nanoseconds_since_epoch: 1735689600000000000
  message_count: 13711
  topics_with_message_count:
  - topic_metadata:
      name: /joint_states
      type: sensor_msgs/msg/JointState
      serialization_format: cdr
      offered_qos_profiles:
      - history: keep_last
        depth: 10
        reliability: reliable
        durability: volatile
        deadline:
          sec: 0
          nsec: 0
        lifespan:
          sec: 0
          nsec: 0
        liveliness: system_default
        liveliness_lease_duration:
          sec: 0
          nsec: 0
        avoid_ros_namespace_conventions: false
      type_description_hash: RIHS01_a13ee3a330e346c9d87b5aa18d24e11690752bd33a0350f11c5882bc9179260e
    message_count: 2501
  - topic_metadata:
      name: /base/state
      type: tipover_msgs_sim/msg/BaseState
      serialization_format: cdr
      offered_qos_profiles:
      - history: keep_last
        depth: 10
        reliability: reliable
        durability: volatile
        deadline:
          sec: 0
          nsec: 0
        lifespan:
          sec: 0
          nsec: 0
        liveliness: system_default
        liveliness_lease_duration:
          sec: 0
          nsec: 0
        avoid_ros_namespace_conventions: false
      type_description_hash: RIHS01_7a9df8854c32a942fd8472685df52a75537b48614c9707f75b2d2bf64715d49f
    message_count: 2501
  - topic_metadata:
      name: /base/imu
      type: sensor_msgs/msg/Imu
      serialization_format: cdr
      offered_qos_profiles:
      - history: keep_last
        depth: 10
        reliability: reliable
        durability: volatile
        deadline:
          sec: 0
          nsec: 0
        lifespan:
          sec: 0
          nsec: 0
        liveliness: system_default
        liveliness_lease_duration:
          sec: 0
          nsec: 0
        avoid_ros_namespace_conventions: false
      type_description_hash: RIHS01_7d9a00ff131080897a5ec7e26e315954b8eae3353c3f995c55faf71574000b5b
    message_count: 2501
  - topic_metadata:
      name: /hydraulics/state
      type: tipover_msgs_sim/msg/HydraulicState
      serialization_format: cdr
      offered_qos_profiles:
      - history: keep_last
        depth: 10
        reliability: reliable
        durability: volatile
        deadline:
          sec: 0
          nsec: 0
        lifespan:
          sec: 0
          nsec: 0
        liveliness: system_default
        liveliness_lease_duration:
          sec: 0
          nsec: 0
        avoid_ros_namespace_conventions: false
      type_description_hash: RIHS01_c6c68443c16bfe96b75fc04a62a038a44b48e173fb0765cdfb387a6e1de55f35
    message_count: 2501
  - topic_metadata:
      name: /valves/boom
      type: tipover_msgs_sim/msg/ValveCommand
      serialization_format: cdr
      offered_qos_profiles:
      - history: keep_last
        depth: 10
        reliability: reliable
        durability: volatile
        deadline:
          sec: 0
          nsec: 0
        lifespan:
          sec: 0
          nsec: 0
        liveliness: system_default
        liveliness_lease_duration:
          sec: 0
          nsec: 0
        avoid_ros_namespace_conventions: false
      type_description_hash: RIHS01_f59b3fd16951b8fb37b6b5e32c6d737fafe91bf1532f6179940adfa20fbbd7ab
    message_count: 1201
  - topic_metadata:
      name: /valves/stick
      type: tipover_msgs_sim/msg/ValveCommand
      serialization_format: cdr
      offered_qos_profiles:
      - history: keep_last
        depth: 10
        reliability: reliable
        durability: volatile
        deadline:
          sec: 0
          nsec: 0
        lifespan:
          sec: 0
          nsec: 0
        liveliness: system_default
        liveliness_lease_duration:
          sec: 0
          nsec: 0
        avoid_ros_namespace_conventions: false
      type_description_hash: RIHS01_f59b3fd16951b8fb37b6b5e32c6d737fafe91bf1532f6179940adfa20fbbd7ab
    message_count: 1201
  - topic_metadata:
      name: /tipover/margin
      type: tipover_msgs_sim/msg/StabilityMargin
      serialization_format: cdr
      offered_qos_profiles:
      - history: keep_last
        depth: 10
        reliability: reliable
        durability: volatile
        deadline:
          sec: 0
          nsec: 0
        lifespan:
          sec: 0
          nsec: 0
        liveliness: system_default
        liveliness_lease_duration:
          sec: 0
          nsec: 0
        avoid_ros_namespace_conventions: false
      type_description_hash: RIHS01_ee5dc750ad03b7844c1bcde231edc1f39362dcc860ea0f19a75fa39cf4337170
    message_count: 1251
  - topic_metadata:
      name: /tipover/alert
      type: tipover_msgs_sim/msg/TipoverAlert
      serialization_format: cdr
      offered_qos_profiles:
      - history: keep_last
        depth: 1
        reliability: reliable
        durability: transient_local
        deadline:
          sec: 0
          nsec: 0
        lifespan:
          sec: 0
          nsec: 0
        liveliness: system_default
        liveliness_lease_duration:
          sec: 0
          nsec: 0
        avoid_ros_namespace_conventions: false
      type_description_hash: RIHS01_c65336e49778cfe15ccbc9e33f5d151c0dfe1d9f83845f9bf00531d14a9a8f12
    message_count: 28
  - topic_metadata:
      name: /diagnostics
      type: diagnostic_msgs/msg/DiagnosticArray
      serialization_format: cdr
      offered_qos_profiles:
      - history: keep_last
        depth: 10
        reliability: reliable
        durability: volatile
        deadline:
          sec: 0
          nsec: 0
        lifespan:
          sec: 0
          nsec: 0
        liveliness: system_default
        liveliness_lease_duration:
          sec: 0
          nsec: 0
        avoid_ros_namespace_conventions: false
      type_description_hash: RIHS01_5a8a36efb05fb25070fa0fb3810290c0e6cd4862b54a8fb975a1ee8dc55a333e
    message_count: 26
  compression_format: ''
  compression_mode: ''
  relative_file_paths:
  - pick_and_place_rigid_0.mcap
  files:
  - path: pick_and_place_rigid_0.mcap
    starting_time:
      nanoseconds_since_epoch: 1735689600000000000
    duration:
      nanoseconds: 25000500002
    message_count: 13711
  custom_data:
    tipover.make_bags: scenario=pick_and_place contact=rigid sensor_rate_hz=100.0
      valve_rate_hz=50.0 pre_roll_s=1.0
  ros_distro: jazzy
