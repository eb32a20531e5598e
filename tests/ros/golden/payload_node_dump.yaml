# Regression file (not an independent result): the parameters of /aft/payload_node for the aft_tether
# scenario, read through its parameter services and written as `ros2 param dump /aft/payload_node` writes
# them (oedipus_ros.ros.params.dump_yaml). tests/ros/test_node_keys.py compares a fresh dump with it
# and loads it back with --params-file. Regenerate it when a node's keys or the scenario change.
/aft/payload_node:
  ros__parameters:
    booms:
      EI: 57.4
      density: 0.134
      length: 2.57
      loss_per_cycle: 0.1
      n_modes: 3
      plane_offset: 0.0
      root_offset: 0.18
      tip_mass: 0.054
    coupled:
      enabled: false
    damping:
      convention: energy_fraction
    flight:
      end: 800.0
      separation_start: 121.0
    graph:
      participant_timeout_s: 10.0
      step: 0.5
      telemetry_rate_hz: 20.0
    initial:
      attitude: body_aligned
      booms: quasi_static
      coning_deg: 3.5
      nutation_phase_deg: 0.0
    integrator:
      atol: 1.0e-10
      max_step: 0.0
      method: auto
      rtol: 1.0e-08
    payload:
      inertia:
      - 36.59
      - 39.24
      - 5.88
      mass: 131.0
      preset: aft
    scenario:
      name: aft_tether
    spin:
      rate_rev_s: 0.71
    start_type_description_service: true
    tether:
      attachment: 0.5
    use_sim_time: true
