"""Speed of the coupled two-body core (issue 11) next to the single-payload runs.

    python benchmarks/bench_coupled.py [--json PATH]

Runs coupled_flight (T+121 .. T+800 s: aft flexible 3 modes per direction,
forward rigid, line, spool, brake, gravity gradient) with the aft booms
flexible and rigid, and the single-payload aft_tether_damped and
forward_tether, after one short warm-up run that compiles the kernels. Single
runs on a shared machine: compare ratios within one table.
"""

from __future__ import annotations

import argparse
import json

from oedipus_ros.scenario import build, load_scenario, parse_set_args
from oedipus_ros.scenario.coupled_build import build_coupled_simulation


def _coupled(sets: list[str]) -> dict:
    sim = build_coupled_simulation(load_scenario("coupled_flight", overrides=parse_set_args(sets)))
    tr = sim.run()
    span = float(tr.t[-1] - tr.t[0])
    return {"run": "coupled_flight " + " ".join(sets), "simulated_s": span, "wall_s": tr.wall_time,
            "sim_s_per_wall_s": span / tr.wall_time, "rhs_evals": tr.n_rhs, "events": len(tr.events)}


def _single(name: str) -> dict:
    sim = build(load_scenario(name))
    tr = sim.run()
    span = float(tr.t[-1] - tr.t[0])
    return {"run": name, "simulated_s": span, "wall_s": tr.wall_time, "sim_s_per_wall_s": span / tr.wall_time,
            "rhs_evals": tr.n_rhs, "events": 0}


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--json", metavar="PATH")
    args = p.parse_args()
    _coupled(["flight.end=131"])  # compile
    rows = [_coupled([]), _coupled(["booms.n_modes=0"]), _single("aft_tether_damped"), _single("forward_tether")]
    print(f"{'run':40s}{'sim s':>8s}{'wall s':>9s}{'sim/wall':>10s}{'RHS evals':>11s}{'events':>8s}")
    for r in rows:
        print(f"{r['run']:40s}{r['simulated_s']:8.0f}{r['wall_s']:9.2f}{r['sim_s_per_wall_s']:10.1f}{r['rhs_evals']:11d}"
              f"{r['events']:8d}")
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(rows, fh, indent=2)


if __name__ == "__main__":
    main()
