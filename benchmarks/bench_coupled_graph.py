"""The coupled flight through the node graph: speed, and convergence over the lock-step vs the core.

    python benchmarks/bench_coupled_graph.py [--steps 0.5,0.25,0.1] [--end 800] [--single] [--json PATH]

Runs coupled_flight (its start of separation .. T+end) on the monolithic core (sampled at the graph's telemetry rate,
20 Hz) and through the whole in-process graph (coupled tether node under /tether, payload,
magnetometer and coning nodes under /aft and /forward, events executor, a raw probe on every
data topic) once per ``graph.step``, and prints per run: simulated seconds per wall second (and per CPU second of the process: all
threads, what a loaded machine does not inflate) and
the graph-vs-core differences (tension RMS difference over every 20 Hz sample, aft coning
half-angle and forward deviation at the end, the largest attitude difference of each payload).
``--single`` adds the single-payload graph (aft_tether_damped, same span) for the speed
comparison. Single runs on a shared machine: compare ratios within one table.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

from coupled_probe import compare_with_core, core_reference, coupled_probe_factory  # noqa: E402
from oedipus_ros.graph.mission import run_mission  # noqa: E402
from oedipus_ros.scenario import load_scenario  # noqa: E402


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--steps", default="0.5,0.25,0.1")
    ap.add_argument("--end", default="800")
    ap.add_argument("--single", action="store_true")
    ap.add_argument("--json", default="")
    args = ap.parse_args()
    base = {"flight.end": args.end}
    sc = load_scenario("coupled_flight", overrides=base)
    span = sc.flight.end - sc.flight.separation_start
    warm = {"flight.end": f"{sc.flight.separation_start + 4:g}"}
    core_reference(load_scenario("coupled_flight", overrides=warm), 0.05)  # JIT warm-up
    start, c0 = time.perf_counter(), time.process_time()
    _, ref = core_reference(sc, 1.0 / sc.graph.telemetry_rate_hz)
    core_wall, core_cpu = time.perf_counter() - start, time.process_time() - c0
    rows = [{"run": "core coupled_flight (whole run, 20 Hz samples)", "wall_s": core_wall, "sim_per_wall": span / core_wall,
             "cpu_s": core_cpu, "sim_per_cpu": span / core_cpu}]
    for step in args.steps.split(","):
        s = load_scenario("coupled_flight", overrides={**base, "graph.step": step})
        store: list = []
        c0 = time.process_time()
        res = run_mission(s, extra_nodes=coupled_probe_factory(store))
        cpu = time.process_time() - c0
        assert res.ok, res.failure
        row = {"run": f"graph coupled_flight, graph.step {step} s", "step_s": float(step), "wall_s": res.wall_time_s,
               "sim_per_wall": res.real_time_factor, "cpu_s": cpu, "sim_per_cpu": span / cpu,
               **compare_with_core(store[0], s, ref)}
        rows.append(row)
        print(json.dumps(row), flush=True)
    if args.single:
        s = load_scenario("aft_tether_damped", overrides={"flight.end": args.end})
        c0 = time.process_time()
        res = run_mission(s)
        cpu = time.process_time() - c0
        assert res.ok
        rows.append({"run": "graph aft_tether_damped (single payload)", "wall_s": res.wall_time_s,
                     "sim_per_wall": res.real_time_factor, "cpu_s": cpu, "sim_per_cpu": span / cpu})
    print(f"coupled_flight T+121..T+{args.end}: {span:.0f} s of flight")
    print(f"{'run':52s} {'wall s':>8s} {'sim/wall':>9s} {'sim/cpu':>8s} {'T rms diff N':>13s} {'aft coning diff deg':>20s} "
          f"{'fwd dev diff deg':>17s} {'aft att rad':>12s} {'fwd att rad':>12s}")
    for r in rows:
        extra = ""
        if "tension_rms_diff_N" in r:
            extra = (f" {r['tension_rms_diff_N']:13.3e} {r['aft_coning_end_deg_diff']:20.3e} "
                     f"{r['forward_deviation_end_deg_diff']:17.3e} {r['aft_attitude_max_diff_rad']:12.3e} "
                     f"{r['forward_attitude_max_diff_rad']:12.3e}")
        print(f"{r['run']:52s} {r['wall_s']:8.1f} {r['sim_per_wall']:8.1f}x {r['sim_per_cpu']:7.1f}x{extra}")
    if args.json:
        Path(args.json).write_text(json.dumps(rows, indent=1))


if __name__ == "__main__":
    main()
