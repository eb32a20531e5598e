# Regression file (not an independent result): the parameters of /aft/tether_node for the aft_tether
# scenario, read through its parameter services and written as `ros2 param dump /aft/tether_node` writes
# them (oedipus_ros.ros.params.dump_yaml). tests/ros/test_node_keys.py compares a fresh dump with it
# and loads it back with --params-file. Regenerate it when a node's keys or the scenario change.
/aft/tether_node:
  ros__parameters:
    coupled:
      enabled: false
    flight:
      end: 800.0
      separation_end: 450.0
      separation_start: 121.0
    graph:
      participant_timeout_s: 10.0
      step: 0.5
    payload:
      preset: aft
    scenario:
      name: aft_tether
    start_type_description_service: true
    tether:
      enabled: true
      history_csv: ''
      phi0_deg: 126.0
      phi_rate_deg_s: 0.65
      residual_tension: 0.0
      tension: 1.0
      theta_deg: 7.0
    use_sim_time: true
