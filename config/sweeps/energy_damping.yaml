# energy_damping -- the energy-transfer study (docs/COUPLED.md): the tether's Kelvin-Voigt damping (line.damping_time, T = EA (eps +
# tau eps_rate)) x the attachments on / off the axis (coupled_flight, massless line, 10 % aft boom loss).
#
#   oedipus-sweep config/sweeps/energy_damping.yaml --workers 1    # then: oedipus-reproduce --energy-only
#
# Attachments: [0, 0, 0] at both ends is the reference (no torque from the line) for the same damping;
# the offset ends are the largest plausible radial offsets (aft 0.18 m, forward 0.146 m: Table 1's boom
# base radial offsets) with the default axial components. damping_time 0.2 s is 4x the default (a loss
# factor ~0.12 at the deployed line's ~0.6 rad/s); 0 is an elastic line.

scenario: ../coupled_flight.yaml
description: line damping time x attachments (reference / largest radial offsets), massless line

set:
  # The energy study ran with separation at T+121 s and that start's calibration (coupled_flight.yaml's
  # values until the reconstruction's start replaced them,
  # the thrust stopped at the spool's rate): pinned, so its tables and figures stay its own.
  flight.separation_start: 121.0
  spool.brake_torque: 0.0525030088
  thrust.shutoff_rate: 76.8561522
  thrust.shutoff_signal: spool_rate

grid:
  line.damping_time: [0.0, 0.01, 0.05, 0.2]
  separation.attachment_aft: [[0, 0, 0], [0.18, 0, 0.5]]
  separation.attachment_forward: [[0, 0, 0], [0.146, 0, -0.6]]

metrics:
  report_times: [450, 800]

output: docs/energy_study/energy_damping.csv
