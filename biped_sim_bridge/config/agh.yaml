# sim_bridge parameters for the agh model (standard ROS 2 parameter file).
sim_bridge:
  ros__parameters:
    robot: agh
    physics_rate: 1000.0        # Hz; the rate at which this model is stable
    publish_rate: 100.0         # Hz (sim time); rounded to a divisor of physics_rate
    real_time_factor: 1.0      # 1.0 wall clock, larger faster, 0 as fast as possible
    seed: 0
    ground_friction: 1.0
    fixed_base: false
