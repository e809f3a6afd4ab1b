# `make demo`: the Bioloid walks the 1 m course through the node graph, everything recorded.
grace_s: 5
nodes:
  - package: biped_sim_bridge
    executable: sim_bridge
    parameters: [package://biped_sim_bridge/config/bioloid.yaml]
  - package: bioloid_gait
    executable: gait_generator
    parameters: [package://bioloid_gait/config/hand_tuned.yaml]
  - package: bioloid_gait
    executable: leg_ik
  - package: biped_msgs_py
    executable: record
    arguments: [-o, "{output_dir}/bag"]
  - package: bioloid_gait
    executable: course_referee
    parameters: [package://bioloid_gait/config/course.yaml]
    overrides: {autostart: true, exit_after_trial: true}
    required: true
