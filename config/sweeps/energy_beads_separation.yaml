# energy_beads_separation -- as energy_beads.yaml, with the beads from separation (line.beads_from:
# separation, the whole deployment on the beaded line, beads inserted at the spool as it pays out;
# oedipus_ros.coupled.lumped):
#
#   oedipus-sweep config/sweeps/energy_beads_separation.yaml --workers 1 && oedipus-reproduce --energy-only
#
# (the generator adds its table and figure when the output exists).

scenario: ../coupled_flight.yaml
description: beads (from separation) x attachments (reference / largest radial offsets)

set:
  # The energy study ran with separation at T+121 s and that start's calibration (coupled_flight.yaml's
  # values until the reconstruction's start replaced them,
  # the thrust stopped at the spool's rate): pinned, so its tables and figures stay its own.
  flight.separation_start: 121.0
  spool.brake_torque: 0.0525030088
  thrust.shutoff_rate: 76.8561522
  thrust.shutoff_signal: spool_rate
  line.beads_from: separation

grid:
  line.beads: [0, 10, 40]
  separation.attachment_aft: [[0, 0, 0], [0.18, 0, 0.5]]
  separation.attachment_forward: [[0, 0, 0], [0.146, 0, -0.6]]

metrics:
  report_times: [450, 800]

output: docs/energy_study/energy_beads_separation.csv
