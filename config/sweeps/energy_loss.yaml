# energy_loss -- the energy-transfer study (docs/COUPLED.md), for scale: the aft boom loss per cycle (energy-fraction convention,
# damping.convention: energy_fraction) at the measured 10 % and the paper's 160 % (its Fig. 8) on the
# coupled flight, with the reference attachments (both at the mass centres), the default ones (on the
# spin axis) and the largest plausible radial offset at the aft end (Table 1's boom base radial offset
# 0.18 m). Massless line.
#
#   oedipus-sweep config/sweeps/energy_loss.yaml --workers 1       # then: oedipus-reproduce --energy-only

scenario: ../coupled_flight.yaml
description: aft boom loss (10 %, 160 %) x attachments, massless line

set:
  # The energy study ran with separation at T+121 s and that start's calibration (coupled_flight.yaml's
  # values until the reconstruction's start replaced them,
  # the thrust stopped at the spool's rate): pinned, so its tables and figures stay its own.
  flight.separation_start: 121.0
  spool.brake_torque: 0.0525030088
  thrust.shutoff_rate: 76.8561522
  thrust.shutoff_signal: spool_rate

grid:
  booms.loss_per_cycle: [0.10, 1.60]
  separation.attachment_aft: [[0, 0, 0], [0, 0, 0.5], [0.18, 0, 0.5]]
  separation.attachment_forward: [[0, 0, 0], [0, 0, -0.6]]

metrics:
  report_times: [450, 800]

output: docs/energy_study/energy_loss.csv
