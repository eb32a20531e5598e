# energy_beads -- the energy-transfer study (docs/COUPLED.md): the number of beads of the lumped-mass line x the attachments, in the
# spool-stop protocol (line.beads_from: spool_stop): the massless line through separation (T+121 to the
# spool stop at ~T+448 s), then N beads on the straight line between the attachments (velocities
# interpolated, the deployed wire's mass added to the line) to T+800 s, the brake holding from the stop on
# (coupled_build.HOLD_BRAKE_TORQUE: with its own torque the spool sticks and slips again and again when an
# end is off the axis, and the beaded run stalls in those events). The energy columns are over that
# window (energy_from_T_s). N = 0 is the same protocol with the massless line. Beads: the integrator
# oedipus_ros.coupled.lumped.suggested_options picks; N = 0: the scenario's coupled integrator.
#
#   oedipus-sweep config/sweeps/energy_beads.yaml --workers 1      # then: oedipus-reproduce --energy-only
#
# More beads: add them to line.beads below and rerun the same command (finished cases are kept).
# Beads from separation (the whole deployment on the beaded line): config/sweeps/energy_beads_separation.yaml.

scenario: ../coupled_flight.yaml
description: beads (from the spool stop) x attachments (reference / largest radial offsets)

set:
  # The energy study ran with separation at T+121 s and that start's calibration (coupled_flight.yaml's
  # values until the reconstruction's start replaced them,
  # the thrust stopped at the spool's rate): pinned, so its tables and figures stay its own.
  flight.separation_start: 121.0
  spool.brake_torque: 0.0525030088
  thrust.shutoff_rate: 76.8561522
  thrust.shutoff_signal: spool_rate
  line.beads_from: spool_stop

grid:
  line.beads: [0, 5, 10, 20]
  separation.attachment_aft: [[0, 0, 0], [0.18, 0, 0.5]]
  separation.attachment_forward: [[0, 0, 0], [0.146, 0, -0.6]]

metrics:
  report_times: [450, 800]

output: docs/energy_study/energy_beads.csv
