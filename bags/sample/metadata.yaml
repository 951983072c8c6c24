rosbag2_bagfile_information:
  version: 9
  storage_identifier: mcap
  duration:
    nanoseconds: 13992875549
  starting_time:
    nanoseconds_since_epoch: 1797777468557222040
  message_count: 1816
  topics_with_message_count:
  - topic_metadata:
      name: /clock
      type: rosgraph_msgs/msg/Clock
      serialization_format: cdr
      offered_qos_profiles:
      - history: keep_last
        depth: 5000
        reliability: reliable
        durability: volatile
        deadline:
          sec: 0
          nsec: 0
        lifespan:
          sec: 0
          nsec: 0
        liveliness: automatic
        liveliness_lease_duration:
          sec: 0
          nsec: 0
        avoid_ros_namespace_conventions: false
      type_description_hash: RIHS01_692f7a66e93a3c83e71765d033b60349ba68023a8c689a79e48078bcb5c58564
    message_count: 192
  - topic_metadata:
      name: /bridge/truth/pass
      type: scour_msgs/msg/PassTruth
      serialization_format: cdr
      offered_qos_profiles:
      - history: keep_last
        depth: 100
        reliability: reliable
        durability: transient_local
        deadline:
          sec: 0
          nsec: 0
        lifespan:
          sec: 0
          nsec: 0
        liveliness: automatic
        liveliness_lease_duration:
          sec: 0
          nsec: 0
        avoid_ros_namespace_conventions: false
      type_description_hash: RIHS01_02e0195deaca72ff0dc5276f866eaad1c5ea0f37a30e3609bd6465aa1372fe00
    message_count: 3
  - topic_metadata:
      name: /bridge/truth/bridge
      type: scour_msgs/msg/BridgeTruth
      serialization_format: cdr
      offered_qos_profiles:
      - history: keep_last
        depth: 100
        reliability: reliable
        durability: transient_local
        deadline:
          sec: 0
          nsec: 0
        lifespan:
          sec: 0
          nsec: 0
        liveliness: automatic
        liveliness_lease_duration:
          sec: 0
          nsec: 0
        avoid_ros_namespace_conventions: false
      type_description_hash: RIHS01_8092c09a4a143c8eddc5f3f7ef5fcfdaab06735a493ddcb951d41ccaf19cfba0
    message_count: 1
  - topic_metadata:
      name: /bridge/truth/vehicles
      type: scour_msgs/msg/PassTruth
      serialization_format: cdr
      offered_qos_profiles:
      - history: keep_last
        depth: 100
        reliability: reliable
        durability: transient_local
        deadline:
          sec: 0
          nsec: 0
        lifespan:
          sec: 0
          nsec: 0
        liveliness: automatic
        liveliness_lease_duration:
          sec: 0
          nsec: 0
        avoid_ros_namespace_conventions: false
      type_description_hash: RIHS01_02e0195deaca72ff0dc5276f866eaad1c5ea0f37a30e3609bd6465aa1372fe00
    message_count: 0
  - topic_metadata:
      name: /scour/modes
      type: scour_msgs/msg/ModalEstimates
      serialization_format: cdr
      offered_qos_profiles:
      - history: keep_last
        depth: 100
        reliability: reliable
        durability: transient_local
        deadline:
          sec: 0
          nsec: 0
        lifespan:
          sec: 0
          nsec: 0
        liveliness: automatic
        liveliness_lease_duration:
          sec: 0
          nsec: 0
        avoid_ros_namespace_conventions: false
      type_description_hash: RIHS01_73854e461a905cfa638cd19d27453d5fac90820ede697e710e6b6d571b2b9d64
    message_count: 3
  - topic_metadata:
      name: /scour/alerts
      type: scour_msgs/msg/ScourAlert
      serialization_format: cdr
      offered_qos_profiles:
      - history: keep_last
        depth: 100
        reliability: reliable
        durability: transient_local
        deadline:
          sec: 0
          nsec: 0
        lifespan:
          sec: 0
          nsec: 0
        liveliness: automatic
        liveliness_lease_duration:
          sec: 0
          nsec: 0
        avoid_ros_namespace_conventions: false
      type_description_hash: RIHS01_b473a5276c44d9677e781e166fe695464b8d01caebeae14eaa3cb2b7424c7e60
    message_count: 1
  - topic_metadata:
      name: /scour/identity
      type: scour_msgs/msg/HostIdentity
      serialization_format: cdr
      offered_qos_profiles:
      - history: keep_last
        depth: 100
        reliability: reliable
        durability: transient_local
        deadline:
          sec: 0
          nsec: 0
        lifespan:
          sec: 0
          nsec: 0
        liveliness: automatic
        liveliness_lease_duration:
          sec: 0
          nsec: 0
        avoid_ros_namespace_conventions: false
      type_description_hash: RIHS01_f52db5eda7ad22406717546219b24d935100a2550f11fb44508b1c85859d3aa3
    message_count: 0
  - topic_metadata:
      name: /diagnostics
      type: diagnostic_msgs/msg/DiagnosticArray
      serialization_format: cdr
      offered_qos_profiles:
      - history: keep_last
        depth: 100
        reliability: reliable
        durability: transient_local
        deadline:
          sec: 0
          nsec: 0
        lifespan:
          sec: 0
          nsec: 0
        liveliness: automatic
        liveliness_lease_duration:
          sec: 0
          nsec: 0
        avoid_ros_namespace_conventions: false
      type_description_hash: RIHS01_5a8a36efb05fb25070fa0fb3810290c0e6cd4862b54a8fb975a1ee8dc55a333e
    message_count: 69
  - topic_metadata:
      name: /bridge/raw/S1
      type: scour_msgs/msg/AccelBlock
      serialization_format: cdr
      offered_qos_profiles:
      - history: keep_last
        depth: 5000
        reliability: reliable
        durability: volatile
        deadline:
          sec: 0
          nsec: 0
        lifespan:
          sec: 0
          nsec: 0
        liveliness: automatic
        liveliness_lease_duration:
          sec: 0
          nsec: 0
        avoid_ros_namespace_conventions: false
      type_description_hash: RIHS01_83f8f4725ccae95a51a4ce0a5adfc25111b002b52768e323a6823ec715fd6531
    message_count: 192
  - topic_metadata:
      name: /bridge/sensor/S1
      type: scour_msgs/msg/AccelBlock
      serialization_format: cdr
      offered_qos_profiles:
      - history: keep_last
        depth: 5000
        reliability: reliable
        durability: volatile
        deadline:
          sec: 0
          nsec: 0
        lifespan:
          sec: 0
          nsec: 0
        liveliness: automatic
        liveliness_lease_duration:
          sec: 0
          nsec: 0
        avoid_ros_namespace_conventions: false
      type_description_hash: RIHS01_83f8f4725ccae95a51a4ce0a5adfc25111b002b52768e323a6823ec715fd6531
    message_count: 192
  - topic_metadata:
      name: /bridge/sensor/S1/departure
      type: scour_msgs/msg/Departure
      serialization_format: cdr
      offered_qos_profiles:
      - history: keep_last
        depth: 100
        reliability: reliable
        durability: transient_local
        deadline:
          sec: 0
          nsec: 0
        lifespan:
          sec: 0
          nsec: 0
        liveliness: automatic
        liveliness_lease_duration:
          sec: 0
          nsec: 0
        avoid_ros_namespace_conventions: false
      type_description_hash: RIHS01_1194d8247c3d3afe74a43bf9dfe7c7091a15606c5fd4749d20f0453f779856ef
    message_count: 3
  - topic_metadata:
      name: /bridge/sensor/S1/episodes
      type: scour_msgs/msg/Episodes
      serialization_format: cdr
      offered_qos_profiles:
      - history: keep_last
        depth: 5000
        reliability: reliable
        durability: volatile
        deadline:
          sec: 0
          nsec: 0
        lifespan:
          sec: 0
          nsec: 0
        liveliness: automatic
        liveliness_lease_duration:
          sec: 0
          nsec: 0
        avoid_ros_namespace_conventions: false
      type_description_hash: RIHS01_2706fcc76ac687a794c9be2abebe7cba2260f8a63da26c500d604a91506c99f5
    message_count: 0
  - topic_metadata:
      name: /bridge/raw/S2
      type: scour_msgs/msg/AccelBlock
      serialization_format: cdr
      offered_qos_profiles:
      - history: keep_last
        depth: 5000
        reliability: reliable
        durability: volatile
        deadline:
          sec: 0
          nsec: 0
        lifespan:
          sec: 0
          nsec: 0
        liveliness: automatic
        liveliness_lease_duration:
          sec: 0
          nsec: 0
        avoid_ros_namespace_conventions: false
      type_description_hash: RIHS01_83f8f4725ccae95a51a4ce0a5adfc25111b002b52768e323a6823ec715fd6531
    message_count: 192
  - topic_metadata:
      name: /bridge/sensor/S2
      type: scour_msgs/msg/AccelBlock
      serialization_format: cdr
      offered_qos_profiles:
      - history: keep_last
        depth: 5000
        reliability: reliable
        durability: volatile
        deadline:
          sec: 0
          nsec: 0
        lifespan:
          sec: 0
          nsec: 0
        liveliness: automatic
        liveliness_lease_duration:
          sec: 0
          nsec: 0
        avoid_ros_namespace_conventions: false
      type_description_hash: RIHS01_83f8f4725ccae95a51a4ce0a5adfc25111b002b52768e323a6823ec715fd6531
    message_count: 192
  - topic_metadata:
      name: /bridge/sensor/S2/departure
      type: scour_msgs/msg/Departure
      serialization_format: cdr
      offered_qos_profiles:
      - history: keep_last
        depth: 100
        reliability: reliable
        durability: transient_local
        deadline:
          sec: 0
          nsec: 0
        lifespan:
          sec: 0
          nsec: 0
        liveliness: automatic
        liveliness_lease_duration:
          sec: 0
          nsec: 0
        avoid_ros_namespace_conventions: false
      type_description_hash: RIHS01_1194d8247c3d3afe74a43bf9dfe7c7091a15606c5fd4749d20f0453f779856ef
    message_count: 2
  - topic_metadata:
      name: /bridge/sensor/S2/episodes
      type: scour_msgs/msg/Episodes
      serialization_format: cdr
      offered_qos_profiles:
      - history: keep_last
        depth: 5000
        reliability: reliable
        durability: volatile
        deadline:
          sec: 0
          nsec: 0
        lifespan:
          sec: 0
          nsec: 0
        liveliness: automatic
        liveliness_lease_duration:
          sec: 0
          nsec: 0
        avoid_ros_namespace_conventions: false
      type_description_hash: RIHS01_2706fcc76ac687a794c9be2abebe7cba2260f8a63da26c500d604a91506c99f5
    message_count: 0
  - topic_metadata:
      name: /bridge/raw/S3
      type: scour_msgs/msg/AccelBlock
      serialization_format: cdr
      offered_qos_profiles:
      - history: keep_last
        depth: 5000
        reliability: reliable
        durability: volatile
        deadline:
          sec: 0
          nsec: 0
        lifespan:
          sec: 0
          nsec: 0
        liveliness: automatic
        liveliness_lease_duration:
          sec: 0
          nsec: 0
        avoid_ros_namespace_conventions: false
      type_description_hash: RIHS01_83f8f4725ccae95a51a4ce0a5adfc25111b002b52768e323a6823ec715fd6531
    message_count: 192
  - topic_metadata:
      name: /bridge/sensor/S3
      type: scour_msgs/msg/AccelBlock
      serialization_format: cdr
      offered_qos_profiles:
      - history: keep_last
        depth: 5000
        reliability: reliable
        durability: volatile
        deadline:
          sec: 0
          nsec: 0
        lifespan:
          sec: 0
          nsec: 0
        liveliness: automatic
        liveliness_lease_duration:
          sec: 0
          nsec: 0
        avoid_ros_namespace_conventions: false
      type_description_hash: RIHS01_83f8f4725ccae95a51a4ce0a5adfc25111b002b52768e323a6823ec715fd6531
    message_count: 192
  - topic_metadata:
      name: /bridge/sensor/S3/departure
      type: scour_msgs/msg/Departure
      serialization_format: cdr
      offered_qos_profiles:
      - history: keep_last
        depth: 100
        reliability: reliable
        durability: transient_local
        deadline:
          sec: 0
          nsec: 0
        lifespan:
          sec: 0
          nsec: 0
        liveliness: automatic
        liveliness_lease_duration:
          sec: 0
          nsec: 0
        avoid_ros_namespace_conventions: false
      type_description_hash: RIHS01_1194d8247c3d3afe74a43bf9dfe7c7091a15606c5fd4749d20f0453f779856ef
    message_count: 3
  - topic_metadata:
      name: /bridge/sensor/S3/episodes
      type: scour_msgs/msg/Episodes
      serialization_format: cdr
      offered_qos_profiles:
      - history: keep_last
        depth: 5000
        reliability: reliable
        durability: volatile
        deadline:
          sec: 0
          nsec: 0
        lifespan:
          sec: 0
          nsec: 0
        liveliness: automatic
        liveliness_lease_duration:
          sec: 0
          nsec: 0
        avoid_ros_namespace_conventions: false
      type_description_hash: RIHS01_2706fcc76ac687a794c9be2abebe7cba2260f8a63da26c500d604a91506c99f5
    message_count: 0
  - topic_metadata:
      name: /bridge/raw/S4
      type: scour_msgs/msg/AccelBlock
      serialization_format: cdr
      offered_qos_profiles:
      - history: keep_last
        depth: 5000
        reliability: reliable
        durability: volatile
        deadline:
          sec: 0
          nsec: 0
        lifespan:
          sec: 0
          nsec: 0
        liveliness: automatic
        liveliness_lease_duration:
          sec: 0
          nsec: 0
        avoid_ros_namespace_conventions: false
      type_description_hash: RIHS01_83f8f4725ccae95a51a4ce0a5adfc25111b002b52768e323a6823ec715fd6531
    message_count: 192
  - topic_metadata:
      name: /bridge/sensor/S4
      type: scour_msgs/msg/AccelBlock
      serialization_format: cdr
      offered_qos_profiles:
      - history: keep_last
        depth: 5000
        reliability: reliable
        durability: volatile
        deadline:
          sec: 0
          nsec: 0
        lifespan:
          sec: 0
          nsec: 0
        liveliness: automatic
        liveliness_lease_duration:
          sec: 0
          nsec: 0
        avoid_ros_namespace_conventions: false
      type_description_hash: RIHS01_83f8f4725ccae95a51a4ce0a5adfc25111b002b52768e323a6823ec715fd6531
    message_count: 192
  - topic_metadata:
      name: /bridge/sensor/S4/departure
      type: scour_msgs/msg/Departure
      serialization_format: cdr
      offered_qos_profiles:
      - history: keep_last
        depth: 100
        reliability: reliable
        durability: transient_local
        deadline:
          sec: 0
          nsec: 0
        lifespan:
          sec: 0
          nsec: 0
        liveliness: automatic
        liveliness_lease_duration:
          sec: 0
          nsec: 0
        avoid_ros_namespace_conventions: false
      type_description_hash: RIHS01_1194d8247c3d3afe74a43bf9dfe7c7091a15606c5fd4749d20f0453f779856ef
    message_count: 3
  - topic_metadata:
      name: /bridge/sensor/S4/episodes
      type: scour_msgs/msg/Episodes
      serialization_format: cdr
      offered_qos_profiles:
      - history: keep_last
        depth: 5000
        reliability: reliable
        durability: volatile
        deadline:
          sec: 0
          nsec: 0
        lifespan:
          sec: 0
          nsec: 0
        liveliness: automatic
        liveliness_lease_duration:
          sec: 0
          nsec: 0
        avoid_ros_namespace_conventions: false
      type_description_hash: RIHS01_2706fcc76ac687a794c9be2abebe7cba2260f8a63da26c500d604a91506c99f5
    message_count: 0
  - topic_metadata:
      name: /bridge/raw/axles
      type: scour_msgs/msg/AxleCrossing
      serialization_format: cdr
      offered_qos_profiles:
      - history: keep_last
        depth: 100
        reliability: reliable
        durability: transient_local
        deadline:
          sec: 0
          nsec: 0
        lifespan:
          sec: 0
          nsec: 0
        liveliness: automatic
        liveliness_lease_duration:
          sec: 0
          nsec: 0
        avoid_ros_namespace_conventions: false
      type_description_hash: RIHS01_3d2a17fdc79de0b7a95b717ef8825e2788960b3f14369e65480c22af4f5e427e
    message_count: 0
  - topic_metadata:
      name: /bridge/sensor/AX/departure
      type: scour_msgs/msg/Departure
      serialization_format: cdr
      offered_qos_profiles:
      - history: keep_last
        depth: 100
        reliability: reliable
        durability: transient_local
        deadline:
          sec: 0
          nsec: 0
        lifespan:
          sec: 0
          nsec: 0
        liveliness: automatic
        liveliness_lease_duration:
          sec: 0
          nsec: 0
        avoid_ros_namespace_conventions: false
      type_description_hash: RIHS01_1194d8247c3d3afe74a43bf9dfe7c7091a15606c5fd4749d20f0453f779856ef
    message_count: 0
  - topic_metadata:
      name: /bridge/temperature/air
      type: sensor_msgs/msg/Temperature
      serialization_format: cdr
      offered_qos_profiles:
      - history: keep_last
        depth: 5000
        reliability: reliable
        durability: transient_local
        deadline:
          sec: 0
          nsec: 0
        lifespan:
          sec: 0
          nsec: 0
        liveliness: automatic
        liveliness_lease_duration:
          sec: 0
          nsec: 0
        avoid_ros_namespace_conventions: false
      type_description_hash: RIHS01_72514a14126ab9f8a9abec974c78e5610a367b59db5da355ff1fb982d5bad4b8
    message_count: 0
  - topic_metadata:
      name: /bridge/temperature/deck
      type: sensor_msgs/msg/Temperature
      serialization_format: cdr
      offered_qos_profiles:
      - history: keep_last
        depth: 5000
        reliability: reliable
        durability: transient_local
        deadline:
          sec: 0
          nsec: 0
        lifespan:
          sec: 0
          nsec: 0
        liveliness: automatic
        liveliness_lease_duration:
          sec: 0
          nsec: 0
        avoid_ros_namespace_conventions: false
      type_description_hash: RIHS01_72514a14126ab9f8a9abec974c78e5610a367b59db5da355ff1fb982d5bad4b8
    message_count: 0
  compression_format: ''
  compression_mode: ''
  relative_file_paths:
  - sample_0.mcap
  files:
  - path: sample_0.mcap
    starting_time:
      nanoseconds_since_epoch: 1797777468557222040
    duration:
      nanoseconds: 13992875549
    message_count: 1816
  custom_data:
    scourwatch.alerts_trusted: '1'
    scourwatch.alerts_flagged: '0'
    scourwatch.alerts_flags: '[]'
    scourwatch.alert_signers: local
  ros_distro: jazzy
