# `make demo-ismpc`: the Bioloid walks the 1 m course on IS-MPC through the node graph, everything recorded.
# ismpc_planner (the CoM against the footsteps) -> ismpc_walker (foot targets in the hip frames) -> leg_ik (the
# paper's 64 KB table) -> sim_bridge, lock-stepped at the planner's 80 Hz, so the run is the same on any machine.
# The walk is the planner's default plan (40 steps of 4.5 cm: 1.8 m, past the line): /cmd_vel steers it instead (docs/bioloid_gait.md).
grace_s: 5
nodes:
  - package: biped_sim_bridge
    executable: sim_bridge
    parameters: [package://biped_sim_bridge/config/bioloid.yaml]
    overrides: {lockstep_period: 0.0125}
  - package: agh_biped_control
    executable: ismpc_planner
    parameters: [package://bioloid_gait/config/ismpc_bioloid.yaml]
    overrides: {plan_source: default, n_steps: 40, stride: 0.045, t_start: 1.1}
  - package: bioloid_gait
    executable: ismpc_walker
    parameters: [package://bioloid_gait/config/ismpc_bioloid.yaml]
  - package: bioloid_gait
    executable: leg_ik
    parameters: [package://bioloid_gait/config/ismpc_bioloid.yaml]
  - package: biped_msgs_py
    executable: state_publisher   # the links on /tf, for a live view or the recording
  - package: biped_msgs_py
    executable: record
    arguments: [-o, "{output_dir}/bag"]
  - package: bioloid_gait
    executable: course_referee
    parameters: [package://bioloid_gait/config/course.yaml]
    overrides:
      autostart: true
      exit_after_trial: true
      reset_services: [/ismpc_planner/reset, /ismpc_walker/reset, /leg_ik/reset]
    required: true
