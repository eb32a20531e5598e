# aft_tether_damped -- reproduces Fig. 8 of Tyc & Han ("Simulation results for the aft payload
# with tether interaction and increased boom damping").
#
# What the paper reports: as Fig. 7 (aft payload, tip-off 3.5 deg, tether 1 N to T+450 s,
# theta = 7 deg, phi0 = 126 deg, phi_rate = 0.65 deg/s) but with the boom damping factor raised
# from the measured 10 % to 160 % of the vibrational energy per cycle -- not a realistic boom
# value; the paper reads it as energy dissipation caused by the tether interaction. Result: good
# agreement with the flight data, the coning approaching ~40 deg near T+800 s.
#
# This is a ROS 2 parameter file (--ros-args --params-file config/aft_tether_damped.yaml). Only the
# keys that define the scenario are set; the rest take their defaults. Angles in degrees, else SI.
#
# Start of separation: T+121 s, the time the paper's own model used (its prescribed force acts from
# T+121 s). This paper-replay scenario keeps the paper's model and that time; the coupled flight
# (coupled_flight.yaml) treats the start as uncertain, T+121..T+225 s (docs/COUPLED.md, 'The start
# of separation').
/**:
  ros__parameters:
    scenario:
      name: aft_tether_damped
      description: "Fig. 8 of Tyc & Han: aft payload, 160 % boom loss, tether as Fig. 7. Paper: good agreement with flight, coning approaches ~40 deg near T+800 s."
    payload:
      preset: aft
    booms:
      loss_per_cycle: 1.6
    initial:
      coning_deg: 3.5
    tether:
      enabled: true
      tension: 1.0
      theta_deg: 7.0
      phi0_deg: 126.0
      phi_rate_deg_s: 0.65
      residual_tension: 0.0
    flight:
      separation_start: 121.0
      separation_end: 450.0
