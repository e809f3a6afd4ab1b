# gyems_driver for the AGH planar biped: four X8 Pro motors on can0 (V3 firmware, X8-Pro-H 6.2:1).
# For the V2 X8 Pro set protocol: v2 and gear_ratio: 9.0. The knee belt is 1:1 (belt_ratios).
gyems_driver:
  ros__parameters:
    interface: socketcan
    channel: can0
    bitrate: 1000000
    interface_options: ""   # e.g. "sleep_after_open=0.1" for slcan adapters
    protocol: v3
    rate: 500.0
    reply_timeout: 0.005
    command_timeout: 0.1
    autostart: true
    joint_names: [l_hip, l_knee, r_hip, r_knee]
    motor_ids: [1, 2, 3, 4]
    gear_ratio: 6.2
    torque_constant: 2.6
    belt_ratios: [1.0, 1.0, 1.0, 1.0]
    directions: [1, 1, 1, 1]
    offsets: [0.0, 0.0, 0.0, 0.0]
    max_current: 20.0
