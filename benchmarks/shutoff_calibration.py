"""How often the cheap calibration solves a study's cases, per thrust shut-off signal.

    python benchmarks/shutoff_calibration.py [STUDY.yaml] [--cases 30] [--law zener|kelvin_voigt|all]
                                             [--signals spool_rate separation_rate] [--laws kelvin_voigt zener]

For the study's screening design (``--laws``: the damping-law choices to sample, replacing the file's), the
first ``--cases`` cases whose law is ``--law``: the cheap point-mass calibration
(:func:`oedipus_ros.reconstruct.calibration.calibrate_cheap`, 958 m at T+448 s) under each
``thrust.shutoff_signal``; prints one line per case (solved, the stop's misses in s and m, the deployments it
took, CPU s) and the fraction solved per signal. Not a timing: the CPU seconds say what a failing case costs.
"""

from __future__ import annotations

import argparse
import dataclasses
import re
import time

from oedipus_ros.reconstruct.calibration import TARGET_LENGTH_M, TARGET_STOP_T_S, calibrate_cheap
from oedipus_ros.reconstruct.study import loads_study, screening_plan
from oedipus_ros.scenario.coupled_build import build_coupled_simulation


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("study", nargs="?", default="config/studies/reconstruction.yaml")
    ap.add_argument("--cases", type=int, default=30)
    ap.add_argument("--law", default="zener", choices=("zener", "kelvin_voigt", "all"))
    ap.add_argument("--laws", nargs="+", default=["kelvin_voigt", "zener"])
    ap.add_argument("--signals", nargs="+", default=["spool_rate", "separation_rate"])
    args = ap.parse_args()
    with open(args.study, encoding="utf-8") as fh:
        text = fh.read()
    text, n = re.subn(r"choices: \[kelvin_voigt[^\]]*\]", f"choices: [{', '.join(args.laws)}]", text, count=1)
    if n != 1:
        raise SystemExit(f"{args.study}: no line_damping_model choices to replace")
    cases = [c for c in screening_plan(loads_study(text, path=args.study)).cases
             if args.law == "all" or c.scenario.to_flat()["line.damping_model"] == args.law][: args.cases]
    for signal in args.signals:
        solved = 0
        for c in cases:
            sim = build_coupled_simulation(c.scenario)
            config = dataclasses.replace(sim.config, thrust=dataclasses.replace(sim.config.thrust, shutoff_signal=signal))
            S = sim.flight_time_offset
            t0 = time.process_time()
            cal = calibrate_cheap(sim.factory, config, target_time=TARGET_STOP_T_S - S, target_length=TARGET_LENGTH_M)
            solved += cal.success
            print(f"{signal} case {c.index:4d} {c.scenario.to_flat()['line.damping_model']:12s} solved {cal.success!s:5s} "
                  f"miss {cal.stop_time + S - TARGET_STOP_T_S:+9.3f} s {cal.stop_length - TARGET_LENGTH_M:+9.3f} m "
                  f"deployments {cal.evaluations:3d} cpu {time.process_time() - t0:6.1f} s", flush=True)
        print(f"{signal}: solved {solved} of {len(cases)} ({100.0 * solved / max(len(cases), 1):.1f} %)", flush=True)


if __name__ == "__main__":
    main()
