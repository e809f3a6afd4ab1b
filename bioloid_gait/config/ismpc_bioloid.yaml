# IS-MPC walking on the Bioloid: the planner's robot numbers, the walker's posture, leg_ik's speeds.
# Standard ROS 2 parameter file, read by the nodes of ismpc_walk.yaml and by bioloid_gait.course.ismpc_trials.
# h_com and com_offset_* are the URDF's masses at the walking posture (python -m bioloid_gait.tools.ismpc_posture;
# a test checks them). Units m, s, rad.
ismpc_planner:
  ros__parameters:
    dt: 0.0125               # 80 Hz: three physics steps of the 240 Hz simulation
    horizon: 1.5
    h_com: 0.178
    zmp_weight: 100.0
    foot_size: 0.04          # ZMP box side: the sole is 0.10 x 0.065, less a margin for the servos' compliance
    step_time: 0.3
    t_ss: 0.22
    t_start: 0.6
    width: 0.084             # sole centres: hips 0.074 apart, each sole 5 mm outward
    max_step_length: 0.045   # longer steps slip more (docs/bioloid_gait.md)
    max_step_back: 0.0       # backward walks fell in simulation (2-3 of 3 seeds at 2-6 cm/s): refused by clipping
    max_step_lateral: 0.02
    max_turn: 0.25
    reach_length: 0.07       # landing from the support foot, centre to centre (the IK table's +-69 mm)
    reach_width: 0.12
    plan_source: cmd_vel
    com_offset_x: 0.002      # the CoM in base_link (the walker places the hips by it; the closed loop reads it)
    com_offset_y: 0.0
    com_offset_z: -0.067
    adapt_threshold_x: 0.08  # above the walk's own capture-point error against the plan (6.6 cm at most forward,
    adapt_threshold_y: 0.04  # 2.9 cm sideways, in 8 s walks): a step moves only after a push
ismpc_walker:
  ros__parameters:
    hip_height: 0.155
    step_height: 0.03
    roll_compensation: 0.03
    com_offset_x: 0.002      # the planner's (the URDF's)
    com_offset_y: 0.0
    stance_time: 0.5
    lead_time: 0.12          # the hips on the CoM the plan predicts 0.12 s on: the servos lag their goals (without
                             # it half the walks fell; 0.1-0.15 s walk best, 0.2 s falls)
    t_ss: 0.22               # the planner's
leg_ik:
  ros__parameters:
    min_speed: 0.5           # a servo held at a crawl yields under load (docs/bioloid_gait.md, "IS-MPC walking")
