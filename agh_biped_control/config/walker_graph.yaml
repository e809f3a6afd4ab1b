# The AGH biped walking its trained policy (ddpg_agent) in simulation, everything recorded.
# `python -m biped_msgs_py.run_graph package://agh_biped_control/config/walker_graph.yaml --output-dir out/walker`
duration_s: 45
grace_s: 5
nodes:
  - package: biped_sim_bridge
    executable: sim_bridge
    parameters: [package://biped_sim_bridge/config/agh.yaml]
    # 2 ms feedback for a 50 Hz policy; half real time leaves the policy node headroom on a busy machine
    overrides: {publish_rate: 500.0, real_time_factor: 0.5}
    required: true
  - package: agh_biped_control
    executable: ddpg_agent
    required: true
  - package: biped_msgs_py
    executable: record
    arguments: [-o, "{output_dir}/bag"]
