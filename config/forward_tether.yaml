# forward_tether -- reproduces Fig. 9 of Tyc & Han ("Simulation results for the forward payload
# with tether interaction").
#
# What the paper reports: forward payload (Table 1: booms only partly deployed, 0.88 m, and very
# stiff, so boom vibration is negligible), no energy dissipation (loss 0), tip-off 7 deg, the same
# tether model as Fig. 7 (1 N to T+450 s, theta = 7 deg, phi0 = 126 deg, phi_rate = 0.65 deg/s).
# Result: a cyclic oscillation with a period of nearly 100 s while the mean angular deviation from
# the field stays about constant, as in the flight data up to T+450 s (flight: ~7 deg, varying by
# several degrees). No extra dissipation was needed, unlike the aft payload.
# The ~100 s period is what sets the default tether.attachment a_t ~ 0.5 m (a_t F / H ~ 2 pi / 100 s).
# The forward booms are stiff: hub-clamped modes at 421, 2672 and 7568 rad/s against a 4.46 rad/s
# spin, so their residual flexibility is ~ (4.46/421)^2 ~ 1e-4. Integrating those undamped
# oscillations costs ~30 s of wall time per 100 s of flight (any method: explicit solvers are
# stability-bound, BDF orders > 2 are not stable on the imaginary axis) and changes nothing
# measurable: over T+121..T+221 s, runs with 1, 2 or 3 modes per direction agree with each other
# to 1e-7 deg and with rigid booms to 4e-4 deg in deviation, 1.2e-4 deg in coning (maximum
# difference; tests/dynamics/test_convergence.py checks 1 mode vs rigid over 30 s).
# So this scenario uses rigid booms (booms.n_modes: 0, their inertia kept). Override with
# --set booms.n_modes=3 to integrate the flexible booms anyway.
#
# This is a ROS 2 parameter file (--ros-args --params-file config/forward_tether.yaml). Only the
# keys that define the scenario are set; the rest take their defaults. Angles in degrees, else SI.
/**:
  ros__parameters:
    scenario:
      name: forward_tether
      description: "Fig. 9 of Tyc & Han: forward payload, no boom loss, tip-off 7 deg, tether as Fig. 7. Paper: cyclic oscillation, period ~100 s, mean deviation ~constant (flight ~7 deg)."
    payload:
      preset: forward
    booms:
      n_modes: 0
      loss_per_cycle: 0.0
    initial:
      coning_deg: 7.0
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
