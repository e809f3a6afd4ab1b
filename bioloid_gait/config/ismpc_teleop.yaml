# The Bioloid on IS-MPC, steered by /cmd_vel (linear.x, linear.y, angular.z): the planner stands until a command,
# walks it (clipped to its step limits), and stops with the feet together on a zero command or 1 s of silence.
# run_graph bioloid_gait/config/ismpc_teleop.yaml, then publish /cmd_vel (README, "Steer the Bioloid on IS-MPC").
nodes:
  - package: biped_sim_bridge
    executable: sim_bridge
    parameters: [package://biped_sim_bridge/config/bioloid.yaml]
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
