rosbag2_bagfile_information:
  compression_format: ''
  compression_mode: ''
  custom_data: null
  duration:
    nanoseconds: 1469666652
  files:
  - duration:
      nanoseconds: 1469666652
    message_count: 91
    path: recording.db3
    starting_time:
      nanoseconds_since_epoch: 1699999999999000000
  message_count: 91
  relative_file_paths:
  - recording.db3
  ros_distro: rosbags
  starting_time:
    nanoseconds_since_epoch: 1699999999999000000
  storage_identifier: sqlite3
  topics_with_message_count:
  - message_count: 90
    topic_metadata:
      name: /tf
      offered_qos_profiles: ''
      serialization_format: cdr
      type: tf2_msgs/msg/TFMessage
      type_description_hash: 
        RIHS01_e369d0f05a23ae52508854b66f6aa0437f3449d652e8cbf22d5abe85d020f087
  - message_count: 1
    topic_metadata:
      name: /tf_static
      offered_qos_profiles: ''
      serialization_format: cdr
      type: tf2_msgs/msg/TFMessage
      type_description_hash: 
        RIHS01_e369d0f05a23ae52508854b66f6aa0437f3449d652e8cbf22d5abe85d020f087
  version: 8
