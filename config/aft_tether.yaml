# aft_tether -- reproduces Fig. 7 of Tyc & Han ("Simulation results for the aft payload with
# tether interaction").
#
# What the paper reports: aft payload (Table 1), 10 % boom loss per cycle, tip-off 3.5 deg, tether
# force of the paper's Eq. 11 with F_t = 1 N during separation (T+121 s .. T+450 s) and 0 N after,
# theta = 7 deg, phi0 = 126 deg, phi_rate = 0.65 deg/s (the values that gave "reasonable
# agreement"). The momentum vector precesses during separation and becomes nearly fixed after
# T+450 s; the coning angle grows, but more slowly than in the flight data (Fig. 3).
# The attachment height a_t is not given in the paper (default 0.5 m, see tether.attachment).
#
# This is a ROS 2 parameter file (--ros-args --params-file config/aft_tether.yaml). Only the keys
# that define the scenario are set; the rest take their defaults. Angles in degrees, else SI.
#
# Start of separation: T+121 s, the time the paper's own model used (its prescribed force acts from
# T+121 s). This paper-replay scenario keeps the paper's model and that time; the coupled flight
# (coupled_flight.yaml) treats the start as uncertain, T+121..T+225 s (docs/COUPLED.md, 'The start
# of separation').
/**:
  ros__parameters:
    scenario:
      name: aft_tether
      description: "Fig. 7 of Tyc & Han: aft payload, 10 % boom loss, tether 1 N to T+450 s (theta 7 deg, phi0 126 deg, phi_rate 0.65 deg/s). Paper: momentum precesses during separation; coning grows, but slower than in flight."
    payload:
      preset: aft
    booms:
      loss_per_cycle: 0.10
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
