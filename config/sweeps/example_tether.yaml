# example_tether -- tether tension x boom damping on the aft payload (Tyc & Han, Figs. 7 and 8).
#
#   oedipus-sweep config/sweeps/example_tether.yaml                      # process pool, all cores
#   oedipus-sweep config/sweeps/example_tether.yaml --workers 2 --output sweeps/tether.parquet
#   oedipus-sweep config/sweeps/example_tether.yaml --engine dask --scheduler tcp://127.0.0.1:8786
#
# The paper's question: how much of the aft payload's coning growth (3.5 deg at separation to almost
# 40 deg by T+800 s) comes from the tether tension during separation, and how much from boom energy
# dissipation? Fig. 7 (1 N, 10 % loss per cycle) grows too slowly; Fig. 8 (1 N, 160 %) matches the
# flight. This grid brackets both: 3 tensions x 2 loss factors = 6 cases of the full flight,
# T+121 .. T+800 s (~3 s each on the core's fast path).
#
# Each case is the base scenario with `set:` and one combination of the `grid:` values applied, as
# `oedipus-sim run aft_tether --set key=value ...` would run it. Keys are the scenario's dotted keys
# (`oedipus-sim keys` lists them with units and ranges; angles in degrees). Every case is validated
# before any runs. Results: one row per case in `output` (CSV here; .parquet also works) with the
# swept values, status, and metrics in degrees: tip-off coning; deviation / coning / momentum offset
# at each report time (columns like coning_T450_deg, NaN outside the run), their maxima (and when)
# and end values; with a `reference:` also rms_diff_<quantity>_deg. Interrupting loses nothing:
# finished cases stay in the table and a rerun skips them.

scenario: aft_tether          # base scenario: a name in config/ or a path (relative to this file)
description: tether tension x boom loss factor, aft payload

set:                          # applied to every case
  booms.n_modes: 3

grid:                         # full factorial: 3 x 2 = 6 cases (last key varies fastest)
  tether.tension: [0.5, 1.0, 1.5]        # N, during separation (T+121 .. T+450 s)
  booms.loss_per_cycle: [0.10, 1.60]     # energy fraction lost per stress cycle (10 %, the paper's 160 %)

# Instead of grid:, seeded random sampling (case i is the same whatever n is):
# random:
#   n: 20
#   seed: 1
#   tether.tension: {low: 0.5, high: 1.5}
#   booms.loss_per_cycle: {low: 0.05, high: 2.0, log: true}
#   tether.theta_deg: {choices: [5, 7, 10]}

metrics:
  report_times: [450, 800]    # flight times T+ (s): separation complete, end of flight data

# reference: flight_deviation.csv   # optional: CSV of flight_time_s, deviation_deg (or coning_deg);
#                                   # or {path: ..., quantity: deviation|coning, grid: reference|model}

output: sweeps/example_tether.csv   # relative to the working directory
