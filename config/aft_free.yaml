# aft_free -- reproduces Fig. 5 of Tyc & Han ("Simulation results for the aft payload with no
# tether interaction").
#
# What the paper reports: aft payload (Table 1), tip-off coning of 3.5 deg at separation, boom
# hysteretic loss 10 % per stress cycle, no tether torque, magnetic field inertially fixed. The
# coning stays well within 10 deg over the flight, in close agreement with NASA's pre-flight
# analysis -- and NOT with the flight data (the paper's Fig. 3: 3.5 deg growing to almost 40 deg
# by T+800 s). Boom vibration alone does not explain the anomaly.
#
# This is a ROS 2 parameter file (--ros-args --params-file config/aft_free.yaml). Only the keys
# that define the scenario are set; the rest take their defaults (Table 1 values of
# payload.preset, SPEC flight sequence T+121 s .. T+800 s). Angles in degrees (*_deg), else SI.
#
# Start of separation: T+121 s, the time the paper's own model used (its prescribed force acts from
# T+121 s). This paper-replay scenario keeps the paper's model and that time; the coupled flight
# (coupled_flight.yaml) treats the start as uncertain, T+121..T+225 s (docs/COUPLED.md, 'The start
# of separation').
/**:
  ros__parameters:
    scenario:
      name: aft_free
      description: "Fig. 5 of Tyc & Han: aft payload, 10 % boom loss, no tether. Paper: coning from the 3.5 deg tip-off stays well within 10 deg (matches NASA pre-flight, not the flight)."
    payload:
      preset: aft
    booms:
      loss_per_cycle: 0.10
    initial:
      coning_deg: 3.5
    tether:
      enabled: false
