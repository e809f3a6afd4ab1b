# Example graph: the simulated Bioloid stands in place for 10 s
# (wall time) while everything is recorded.
duration_s: 10
grace_s: 5
nodes:
  - package: biped_sim_bridge
    executable: sim_bridge
    parameters: [package://biped_sim_bridge/config/bioloid.yaml]
    required: true
  - package: biped_msgs_py
    executable: record
    arguments: [-o, "{output_dir}/bag"]
