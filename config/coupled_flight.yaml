# coupled_flight -- both OEDIPUS-A payloads joined by a computed tether (SPEC section 7, docs/COUPLED.md).
#
# Beyond the paper: instead of its prescribed force (Eq. 11), the aft and forward payloads fly
# together with the translation of both mass centres (non-rotating frame falling with the system
# mass centre, gravity gradient along a ballistic arc with apogee at T+448 s), a massless elastic
# line paid out from a spool on the forward payload (springs, argon thrust until the separation rate reaches
# the shut-off rate, then a hysteresis brake with stick-slip), all in one ODE system
# (oedipus_ros/coupled). Payloads: aft as Table 1 with flexible booms (3 modes per direction, 10 %
# loss per cycle, energy-fraction convention), tip-off 3.5 deg; forward as Table 1 with rigid booms
# (as in forward_tether.yaml), no loss, tip-off 7 deg (the paper).
#
# From the paper (inputs): masses, Table 1, 1200 m of ~1 mm wire, thrust phase ~15 s ending at a
# spool rate, constant brake torque. Checks (not inputs): tension history (just below 1 N rising to
# nearly 2 N), recoil and ~0.13 N afterwards, line 7-8 deg from the field, aft momentum precessing
# until ~T+450 s. Every other physical input has a default with its reasoning in the key docs
# (oedipus-sim keys) and oedipus_ros/coupled/config.py.
#
# The springs start the relative motion instantly (1 m/s) with the line just taut, so the line's
# Kelvin-Voigt damping gives an initial spike of c eps_rate = EA tau v / ell0 (2000 N for the
# defaults, lasting a fraction of a second): the flight's "initial tension spike" in kind; its size
# only reflects the assumed damping time and initial length, not a prediction.
#
# THE ONLY FIT: spool.brake_torque and thrust.shutoff_rate below were computed by
#     oedipus-sim calibrate-coupled coupled_flight
# (scipy root finding: the spool stops with 958 m deployed at T+448 s, the paper's end of separation).
# Re-run it after changing any other physical key of this file.
#
# This is a ROS 2 parameter file (--ros-args --params-file config/coupled_flight.yaml). Angles in
# degrees, else SI.
/**:
  ros__parameters:
    scenario:
      name: coupled_flight
      description: "The coupled flight: both payloads (aft flexible 10 % loss, tip-off 3.5 deg; forward rigid, 7 deg) on a computed tether from the spool, thrust and hysteresis brake, gravity gradient; brake torque and shut-off rate calibrated to 958 m at T+448 s."
    payload:
      preset: aft
    booms:
      n_modes: 3
      loss_per_cycle: 0.10
    initial:
      coning_deg: 3.5
    tether:
      enabled: false
    coupled:
      enabled: true
      forward_n_modes: 0
      forward_loss_per_cycle: 0.0
      forward_coning_deg: 7.0
    spool:
      brake_torque: 0.0723666472   # N m, oedipus-sim calibrate-coupled coupled_flight
    thrust:
      # The thrust stops when the mass centres' separation speed over the winding radius reaches the shut-off
      # rate, not the spool's own rate: with the brake off the line snatches the spool, whose rate rises in
      # steps, so a shut-off on it jumps between snatches (docs/COUPLED.md, "What the shut-off watches").
      shutoff_signal: separation_rate
      shutoff_rate: 91.0851465     # rad/s, oedipus-sim calibrate-coupled coupled_flight
    flight:
      # The start of separation is not stated by the paper (T+121..225 s, docs/COUPLED.md). T+170.8 s is the
      # flight reconstruction's posterior median (docs/RECONSTRUCTION.md: the best 10 % of its 289 accepted
      # screening cases, 29 cases, range T+132.6..212.1 s); no case there meets every flight fact, so it is
      # the best-supported value, not a confirmed one. The paper-replay scenarios keep T+121 s.
      separation_start: 170.8
    output:
      sample_dt: 0.5
