# The Bioloid on IS-MPC, steered by /cmd_vel (linear.x, linear.y, angular.z): the planner stands until a command,
# walks it (clipped to its step limits), and stops with the feet together on a zero command or 1 s of silence.
# run_graph bioloid_gait/config/ismpc_teleop.yaml, then publish /cmd_vel (README, "Steer the Bioloid on IS-MPC").
# Lock-stepped at the planner's 80 Hz (and paced at wall time): every control cycle is complete before the robot
# moves on, so a busy machine slows the walk instead of feeding the servos late targets (free-running on a loaded
# 2-core CI machine the robot fell in 3 of 4 runs; where a command lands in sim time still depends on the wall).
nodes:
  - package: biped_sim_bridge
    executable: sim_bridge
    parameters: [package://biped_sim_bridge/config/bioloid.yaml]
    overrides: {lockstep_period: 0.0125}
  - package: agh_biped_control
    executable: ismpc_planner
    parameters: [package://bioloid_gait/config/ismpc_bioloid.yaml]
    overrides: {plan_source: cmd_vel, cmd_vel_timeout: 1.0}
  - package: bioloid_gait
    executable: ismpc_walker
    parameters: [package://bioloid_gait/config/ismpc_bioloid.yaml]
  - package: bioloid_gait
    executable: leg_ik
    parameters: [package://bioloid_gait/config/ismpc_bioloid.yaml]
  - package: biped_msgs_py
    executable: state_publisher
