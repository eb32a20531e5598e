# energy_tolerance -- the energy-transfer study (docs/COUPLED.md): how much of a row of the other tables is the physics and how much
# the integration. The same flights at three relative tolerances of the coupled integrator (the
# default 1e-9 and two tighter; atol stays at its default 1e-11), for the reference ends, the
# off-axis aft end that carries the study's answer, and the forward exit at its mass centre or on its
# axis (coupled_flight, massless line, 10 % aft boom loss). With an end off the axis the line goes
# slack and taut again hundreds of times after the spool stop, and each snatch's timing against the
# spin phase sets the next: the individual outcome (deviation maximum, coning at T+800) can move by
# degrees with the integration error, while the energies move less. The study reports the spread.
#
#   oedipus-sweep config/sweeps/energy_tolerance.yaml --workers 1     # then: oedipus-reproduce --energy-only

scenario: ../coupled_flight.yaml
description: integrator tolerance x attachments (numerical sensitivity), massless line

set:
  # The energy study ran with separation at T+121 s and that start's calibration (coupled_flight.yaml's
  # values until the reconstruction's start replaced them,
  # the thrust stopped at the spool's rate): pinned, so its tables and figures stay its own.
  flight.separation_start: 121.0
  spool.brake_torque: 0.0525030088
  thrust.shutoff_rate: 76.8561522
  thrust.shutoff_signal: spool_rate

grid:
  coupled.rtol: [1.0e-9, 1.0e-10, 1.0e-11]
  separation.attachment_aft: [[0, 0, 0], [0.18, 0, 0.5]]
  separation.attachment_forward: [[0, 0, 0], [0, 0, -0.6]]

metrics:
  report_times: [450, 800]

output: docs/energy_study/energy_tolerance.csv
