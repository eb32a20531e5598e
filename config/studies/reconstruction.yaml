# The flight reconstruction: every uncertain input of the coupled flight sampled jointly.
#
#     oedipus-reconstruct config/studies/reconstruction.yaml --workers 2
#
# Each input's range and its reasoning (the "why:" of each input, quoted in docs/RECONSTRUCTION.md)
# follow docs/reconstruction/RESEARCH.md (table 3.1). Distributions: uniform for a length or angle with physical
# bounds, log-uniform for a quantity spanning more than a decade. The paper is Tyc & Han.
# Each case's brake torque and thrust shut-off rate are calibrated (958 m at T+448 s), not sampled.
description: "Flight reconstruction: all uncertain inputs jointly, scored against the flight facts F0..F7"
scenario: coupled_flight
cases: 512
seed: 18
design: sobol
set:
  output.sample_dt: 0.1          # s: the facts' estimators and the energy split read 0.1 s samples
  # The thrust stops at the separation rate, not at the spool's own rate: while the brake is off the line
  # snatches the spool and lets it overrun, so the spool's rate rises in steps and the thrust's duration jumped
  # between snatches with the calibrated shut-off rate (docs/COUPLED.md, "What the shut-off watches"). The cheap
  # calibration on the first 30 cases of each law (benchmarks/shutoff_calibration.py): Zener 24 of 30 solved
  # (0 of the first 7 with the spool's rate), Kelvin-Voigt 26 of 30 (22 of 30).
  thrust.shutoff_signal: separation_rate
  # The two calibrated keys' values in the base file: every case replaces them (its first guess is analytic:
  # oedipus_ros/reconstruct/calibration.py, initial_guess), so they change nothing but the case ids, which hash
  # the resolved scenario. Pinned at the base file's values when the committed tables were run (its T+121 s
  # calibration), so the tables stay this design's after coupled_flight.yaml took the study's start.
  spool.brake_torque: 0.0525030088
  thrust.shutoff_rate: 76.8561522
# docs/reconstruction/screening_spool_rate.csv keeps the previous complete screening (512 cases, Kelvin-Voigt only,
# the thrust stopped at the spool's own rate: 136 calibrations accepted) for comparison.
output: docs/reconstruction/screening.csv
converged:
  best: 20
  # The converged line (oedipus_ros/scenario: line.per_wavelength): 10 segments per transverse
  # wavelength at the spin rate and line.resolved_tension = 0.13 N, h 0.94 m, ~1014 beads
  # (docs/COUPLED.md: its convergence table and speed).
  set: {line.per_wavelength: 10}
  output: docs/reconstruction/converged.csv
inputs:
  flight.separation_start:
    low: 121.0
    high: 225.0
    why: "The paper never states it. The ACS manoeuvre was initiated at T+121 s and the release followed the alignment (so S > 121 s); 'the first 225 s following payload separation ... coincides with the separation phase', which ended at T+448 s, puts it near T+223 s; the issue's range."
  line_EA_N:
    low: 8.0e3
    high: 5.0e4
    log: true
    why: "Copper area of AWG 26-22 builds under ~1 mm OD with thin PTFE walls, 0.13-0.38 mm^2, times E_Cu 110-130 GPa and a lay factor 0.90-0.95; constructional softness at 5-10 MPa can lower it further (unquantified: the low end 8e3 N). The line's density follows (2.0-3.6 g/m)."
  # The damping law is categorical (floor(k u) of the design's column: equal weights).
  line_damping_model:
    choices: [kelvin_voigt, zener]
    why: "No loss factor of such a wire was found measured. A loss factor nearly independent of frequency (Zener arms, +-10 % over 0.05-50 rad/s) is what stranded and insulated cables show; Kelvin-Voigt (loss factor proportional to frequency) is the model's earlier assumption. Both, with equal weights: an earlier trial of the Zener half (docs/reconstruction/zener_trial.csv) calibrated 2 of 124 cases while the thrust stopped at the spool's own rate; with the separation rate its cheap calibration solves 24 of the first 30."
  line_loss_factor:
    low: 1.0e-3
    high: 0.3
    log: true
    why: "Axial loss factor at the spin frequency. Copper internal friction ~1e-4-2e-3, PTFE carries ~1 % of EA; the expected band is <~3e-2. The top keeps the earlier default (tau = 0.05 s: 0.22 at the spin) and the paper's 160 % boom equivalent (0.25) in play, so the study shows whether the flight needs an implausible value. Kelvin-Voigt: tau = eta / Omega (2.2e-4..0.067 s)."
  # With the converged line's transverse damping key in the schema, sample it too:
  # line.transverse_loss_factor:
  #   low: 1.0e-5
  #   high: 1.0e-2
  #   log: true
  #   why: "Material damping reaches a taut string's transverse waves only through the bending fraction EI k^2/T (3e-6..3e-3 here), and in vacuum there is no air damping: eta_t ~1e-7-3e-4; the range reaches 1e-2 to show whether the results depend on it. Inert on the massless screening line."
  aft_attachment_radius_m:
    low: 0.0
    high: 0.18
    why: "The free end was 'attached to an instrument on the aft payload'; within the hub, whose radius is taken as Table 1's boom base offset, 0.18 m (the payload diameter was not found)."
  aft_attachment_azimuth_deg:
    low: 0.0
    high: 360.0
    why: "Unknown: any azimuth about the aft spin axis."
  aft_attachment_axial_m:
    low: 0.2
    high: 1.0
    why: "The aft end's lever arm from the aft mass centre toward the forward payload: the paper's a_t = 0.5 m is a value its model chose (inferred from the forward period), not a drawing; 0.2-1.0 m of a payload ~1-2 m long."
  forward_exit_radius_m:
    low: 0.0
    high: 0.146
    why: "The spool exit within the forward hub (Table 1's forward boom base offset, 0.146 m). F5 rules out most off-axis exits; kept in range so the study shows it."
  forward_exit_azimuth_deg:
    low: 0.0
    high: 360.0
    why: "Unknown: any azimuth about the forward spin axis."
  forward_exit_axial_m:
    low: -1.0
    high: -0.2
    why: "The forward exit's lever arm (toward the aft payload) sets the forward period 2 pi H_f / (a_f T): a 100 s period at 1.3-1.5 N needs a_f ~0.35-0.4 m; 0.2-1.0 m brackets it."
  spool.core_radius:
    low: 0.010
    high: 0.040
    why: "Lower: a hub around a brake shaft; upper: a full spool sqrt(r_c^2 + L d^2/(pi w)) <= ~0.14 m. The 2x tension rise (F1) needs pi w r_c^2 / d^2 <~ 60-100 m of wire-equivalent."
  spool.winding_width:
    low: 0.02
    high: 0.10
    why: "Same bounds; it also absorbs the packing factor (the model packs squares, d^2 per turn; hexagonal packing is 0.87 d^2), so the wire diameter stays 0.95 mm."
  spool.total_length:
    low: 1150.0
    high: 1250.0
    why: "'Approximately 1200 m' of wire: with 958 m out, the wire left (192-292 m) sets the largest possible radius ratio (2.39 to 2.02) and so the tension's rise."
  spool.inertia:
    low: 0.003
    high: 0.013
    why: "Drum ~0.002 plus the wound wire: 0.013 kg m^2 full, 0.003 at 958 m out. The model holds J constant; the late J sets the late tension (T = (tau_b + J sigma_dot)/r: -3 % at 0.003 to -13 % at 0.008 with a small core), so the whole band is sampled."
  thrust.force:
    low: 15.0
    high: 55.0
    why: "The shut-off rate is calibrated, so the thrust level sets the duration: F0's 12-18 s at the 5.1-7.8 m/s needed (S = 121-223 s) takes 84 dv/t ~19-48 N; an impulse of 350-570 N s of argon is within what cold-gas systems deliver."
  booms.loss_per_cycle:
    low: 0.05
    high: 0.20
    why: "Table 1's experimentally determined 10 % per cycle (energy fraction), with no uncertainty given: a factor of 2 either way."
  initial.nutation_phase_deg:
    low: 0.0
    high: 360.0
    why: "The aft tip-off's phase is an unknown initial condition (the energy study: 17-26 J of extra aft energy out spread over it)."
  coupled.forward_nutation_phase_deg:
    low: 0.0
    high: 360.0
    why: "The forward tip-off's phase, unknown likewise."
  coupled.forward_coning_deg:
    low: 6.0
    high: 8.0
    why: "Measured, not evidence: 'a coning angle of approximately 7 deg' (7 +- 1 deg)."
  initial.coning_deg:
    low: 3.0
    high: 4.0
    why: "Measured, not evidence: 'approximately 3.5 deg' (3.5 +- 0.5 deg)."
