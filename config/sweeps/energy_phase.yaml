# energy_phase -- the energy-transfer study (docs/COUPLED.md): the aft tip-off's nutation phase, an initial condition the flight
# does not give (the paper gives the 3.5 deg half-angle only), as a small physical ensemble. With the
# tether's end off the aft spin axis the outcome of a single flight is sensitive (energy_tolerance: a
# change of the integration error alone moves it by degrees), so a single run is one sample; this
# sweep gives the spread over an unknown that does exist in the flight (coupled_flight, massless line,
# 10 % aft boom loss; reference: both ends at the mass centres, one per phase).
#
#   oedipus-sweep config/sweeps/energy_phase.yaml --workers 1     # then: oedipus-reproduce --energy-only

scenario: ../coupled_flight.yaml
description: aft tip-off nutation phase x attachments (ensemble), massless line

set:
  # The energy study ran with separation at T+121 s and that start's calibration (coupled_flight.yaml's
  # values until the reconstruction's start replaced them,
  # the thrust stopped at the spool's rate): pinned, so its tables and figures stay its own.
  flight.separation_start: 121.0
  spool.brake_torque: 0.0525030088
  thrust.shutoff_rate: 76.8561522
  thrust.shutoff_signal: spool_rate

grid:
  initial.nutation_phase_deg: [0, 90, 180, 270]
  separation.attachment_aft: [[0, 0, 0], [0.18, 0, 0.5]]
  separation.attachment_forward: [[0, 0, 0], [0, 0, -0.6]]

metrics:
  report_times: [450, 800]

output: docs/energy_study/energy_phase.csv
