"""Whole-graph speed: the full flight (T+121 .. T+800 s) through every node, as fast as possible.

    python benchmarks/bench_graph.py [--scenario aft_tether_damped] [--executors events,single]

Prints, in one run: the core alone (whole-run API, and the stepping API with
the graph's lock-step and telemetry rate), the graph with each executor, and
the graph with the recorder (tapping the publishers, as shipped, and on DDS
subscriptions), with a probe subscribed raw to every data topic (as a recorder in
its own process would be), and as ``oedipus-mission`` runs it (collector,
progress, recorder): simulated seconds per wall second, messages per second, and
the overhead against the core. Visualization off unless ``--viz``; the graph
variants run interleaved, ``--repeats`` rounds, medians.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
os.environ.setdefault("ROS_DOMAIN_ID", "42")
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

from oedipus_ros.dynamics.integrate import Stepper  # noqa: E402
from oedipus_ros.graph.mission import run_mission  # noqa: E402
from oedipus_ros.scenario import build, load_scenario  # noqa: E402


def core_stepping(sim, step: float, rate: float) -> float:
    """The payload node's integration work alone: Stepper over lock-steps, n samples each."""
    st = Stepper(sim.model, sim.state0, options=sim.options)
    n = int(round(step * rate))
    start = time.perf_counter()
    t = 0.0
    while t < sim.t_end - 1e-9:
        st.step(step, sim.tether.force(t + 0.5 * step), n_samples=n)
        t += step
    return time.perf_counter() - start


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--scenario", default="aft_tether_damped")
    ap.add_argument("--executors", default="events,single")
    ap.add_argument("--repeats", type=int, default=3, help="interleaved rounds of the graph variants (medians)")
    ap.add_argument("--viz", action="store_true", help="keep the scenario's visualization (default: off)")
    args = ap.parse_args()
    base = {} if args.viz else {"viz.enabled": "false"}  # measured with visualization off
    sc = load_scenario(args.scenario, overrides=base)
    sim = build(sc)
    span = sc.flight.end - sc.flight.separation_start
    g = sc.graph
    samples = int(round(span * g.telemetry_rate_hz)) + 1
    mag = int(round(span * g.magnetometer_rate_hz)) + 1
    steps = int(round(span / g.step))
    # messages the graph publishes (documented topics, excluding /rosout)
    n_msgs = 5 * samples + 2 * mag + samples + steps + (steps + 1) + 5 * (steps + 1)
    sim.run()  # JIT warm-up
    rows = []
    tr = sim.run()
    rows.append(("core, whole-run API", tr.wall_time, None))
    rows.append((f"core, Stepper {g.step:g} s steps x {int(g.step * g.telemetry_rate_hz)} samples",
                 core_stepping(sim, g.step, g.telemetry_rate_hz), None))
    import statistics
    import tempfile

    from graph_probe import probe_factory

    def recorded(tap: bool) -> tuple[float, int | None]:
        with tempfile.TemporaryDirectory() as tmp:
            rec_sc = load_scenario(args.scenario, overrides={**base, "record.path": f"{tmp}/bench.mcap"})
            res = run_mission(rec_sc, executor="events", record=True, record_tap=tap)
            assert res.ok
            return res.wall_time_s, n_msgs * 2

    def probed() -> tuple[float, int | None]:
        store: list = []
        res = run_mission(sc, executor="events", extra_nodes=probe_factory(store))
        return res.wall_time_s, n_msgs + sum(len(v) for v in store[0].raw.values())

    def plain(ex: str):  # noqa: ANN202
        def run() -> tuple[float, int | None]:
            res = run_mission(sc, executor=ex)
            assert res.ok
            return res.wall_time_s, n_msgs
        return run

    # What users run: oedipus-mission's path (the coning collector, a progress callback), viz off,
    # recorder on as shipped; benchmarks/bench_graph_floor.py has it beside rclpy's floor.
    from bench_graph_floor import graph as mission_path

    variants = {f"graph, {ex} executor": plain(ex) for ex in args.executors.split(",")}
    variants.update({
        "graph + MCAP recorder (tap, as shipped), events": lambda: recorded(True),
        "graph + MCAP recorder subscribed (no tap), events": lambda: recorded(False),
        "graph + raw probe on all data topics, events": probed,
        "mission path + recorder, events": lambda: (mission_path(args.scenario, base, record=True)[0], n_msgs * 2),
    })
    runs: dict[str, list[tuple[float, int | None]]] = {k: [] for k in variants}
    for _ in range(args.repeats):  # interleaved rounds
        for name, fn in variants.items():
            runs[name].append(fn())
    for name, got in runs.items():
        rows.append((name, statistics.median(w for w, _ in got), got[0][1]))
    core = rows[0][1]
    graph = next(w for name, w, _ in rows if name.startswith("graph, events"))
    recw = next(w for name, w, _ in rows if "tap, as shipped" in name)
    subw = next(w for name, w, _ in rows if "subscribed" in name)
    print(f"{args.scenario}: {span:.0f} s of flight, telemetry {g.telemetry_rate_hz:g} Hz, magnetometer "
          f"{g.magnetometer_rate_hz:g} Hz, lock-step {g.step:g} s, {sim.model.n} modal DOF, viz "
          f"{'on' if sc.viz.enabled else 'off'}; graph rows: medians of {args.repeats} interleaved runs")
    print(f"{'variant':52s} {'wall s':>8s} {'sim/wall':>9s} {'msgs/s':>9s} {'vs core':>8s}")
    for name, wall, msgs in rows:
        mps = f"{msgs / wall:9.0f}" if msgs else f"{'-':>9s}"
        print(f"{name:52s} {wall:8.2f} {span / wall:8.0f}x {mps} {wall / core:7.1f}x")
    print(f"recording overhead: {100 * (recw / graph - 1):.1f} % of the graph's wall time (target < 20 %); "
          f"subscribed recorder {100 * (subw / graph - 1):.1f} %")


if __name__ == "__main__":
    main()
