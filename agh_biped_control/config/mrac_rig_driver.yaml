# The AGH identification rig (the robot hung by its base, legs free) tracking the normative gait with MRAC
# through the real motor driver, as on the robot PC:
# gait_reference -> mrac_controller -> /joint_commands (efforts) -> gyems_driver -> X8 Pro V3 frames through an
# slcan USB-CAN adapter on a pty -> the simulated motors (sim_bridge interface:=gyems) -> /joint_states from the
# driver. `run_graph package://agh_biped_control/config/mrac_rig_driver.yaml --output-dir out/mrac_rig`
#
# The simulation runs at a fifth of the wall clock's pace. The emulated bus costs about 1 ms of wall time a
# request here (python-can's slcan reads byte by byte, and the adapter answers from the simulator's process), and
# a cycle is 8 requests (a command or a read, then the 0x92 angle, per motor): about 110 cycles a wall second,
# which at real time leaves the 1 kHz design of the thesis (socketcan) 10-20 ms of latency, and MRAC diverges
# (measured: its model-following error passes 0.5 rad within half a second; a PD with gains cut for the latency
# hunts too). At 0.2 the same bus gives 400-500 cycles a simulated second, the nodes on sim time see what a
# socketcan bus would give them, and MRAC tracks as on the direct path. The driver's cycle, its watchdog and the
# motors' watchdogs keep wall time (steady clock), whatever use_sim_time says: its rate is 80 Hz of wall time, 400
# cycles a simulated second. Asked for more than the bus holds, the cycle overruns its timer back to back and the
# commands' callbacks starve: the driver's watchdog then trips (seen at rate 400 wall Hz, every 0.3 s).
duration_s: 30
grace_s: 5
nodes:
  - package: biped_sim_bridge
    executable: sim_bridge
    parameters: [package://biped_sim_bridge/config/agh.yaml]
    overrides: {fixed_base: true, interface: gyems, device_link: "{output_dir}/dev/can", real_time_factor: 0.2}
  - package: agh_biped_control
    executable: gyems_driver
    parameters: [package://agh_biped_control/config/agh_motors.yaml]
    # python-can's slcan waits up to its port timeout (default 1 ms) for each byte it polls, and the driver
    # polls for late replies before each request: 0.1 ms makes a cycle 5 ms instead of 13 (wall)
    # missed_replies_limit: the emulated adapter answers from the simulator's process, which stalls for a second or
    # more while it starts and on a loaded machine; 25 cycles in a row (the default, 0.3 s here) failed the driver
    overrides: {interface: slcan, channel: "{output_dir}/dev/can", reply_timeout: 0.02, rate: 80.0,
                interface_options: "sleep_after_open=0.05,timeout=0.0001", missed_replies_limit: 400}
    wait_for: "{output_dir}/dev/can"
    required: true
  - package: agh_biped_control
    executable: gait_reference
    overrides: {rate: 400.0}
  - package: agh_biped_control
    executable: mrac_controller
    overrides: {rate: 400.0}      # one cycle per driver state, which come at the driver's rate (sim time)
  - package: biped_msgs_py
    executable: record
    arguments: [-o, "{output_dir}/bag"]
