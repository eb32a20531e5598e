# energy_offset -- the energy-transfer study (docs/COUPLED.md): the tether's energy exchange with each payload's attitude vs the
# attachment points' radial offsets from the spin axis (coupled_flight, massless line, 10 % aft boom loss).
#
#   oedipus-sweep config/sweeps/energy_offset.yaml --workers 1     # then: oedipus-reproduce --energy-only
#
# The payloads' radius: Table 1's boom base radial offset (aft 0.18 m, forward 0.146 m; the booms are
# rooted at the hub's skin), so a radial offset of the tether's end is plausible within [0, 0.18] m on
# the aft payload and [0, 0.146] m on the forward one. The axial components stay the defaults (aft
# +0.5 m, forward -0.6 m: the ends facing each other). [0, 0, 0] at both ends is the study's reference:
# the line through both mass centres exerts no torque, so it cannot exchange energy with the attitude.
# Each row: both payloads' coning metrics and the energy bookkeeping of the flight (J, T+121..800; the
# columns of oedipus_ros.scenario.coupled_build.ENERGY_COLUMNS). Measured: 7-57 s per case (integration wall
# time on the shared 2-core machine), 20 cases in ~12 min with --workers 1.

scenario: ../coupled_flight.yaml
description: attachment radial offsets (aft x forward), massless line, reference = both ends at the mass centres

set:
  # The energy study ran with separation at T+121 s and that start's calibration (coupled_flight.yaml's
  # values until the reconstruction's start replaced them,
  # the thrust stopped at the spool's rate): pinned, so its tables and figures stay its own.
  flight.separation_start: 121.0
  spool.brake_torque: 0.0525030088
  thrust.shutoff_rate: 76.8561522
  thrust.shutoff_signal: spool_rate

grid:
  separation.attachment_aft: [[0, 0, 0], [0, 0, 0.5], [0.06, 0, 0.5], [0.12, 0, 0.5], [0.18, 0, 0.5]]
  separation.attachment_forward: [[0, 0, 0], [0, 0, -0.6], [0.073, 0, -0.6], [0.146, 0, -0.6]]

metrics:
  report_times: [450, 800]

output: docs/energy_study/energy_offset.csv
