"""In-process mission runner: every node of the graph in one executor.

    oedipus-mission SCENARIO [--rate 0|FACTOR] [--set key=value ...] [--executor events|single|multi]

Composes tether, payload, magnetometer, coning and flight-sequence nodes in a
fresh rclpy Context, runs the scenario from separation to the end of the
flight (as fast as possible, or paced at a real-time factor), shows progress
(simulated flight time, real-time factor) and prints a summary.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Callable

from .ros_env import ensure_ros_environment

if TYPE_CHECKING:
    from rclpy.node import Node

    from .scenario import Scenario

EXECUTORS = ("events", "single", "multi")


@dataclass
class MissionResult:
    """What a run did: wall time, steps, and whether every node finished cleanly."""

    scenario: str
    wall_time_s: float
    simulated_s: float
    steps: int
    ok: bool
    nodes: list[str] = field(default_factory=list)
    bag: str | None = None

    @property
    def real_time_factor(self) -> float:
        return self.simulated_s / self.wall_time_s if self.wall_time_s > 0 else float("inf")


def scenario_parameters(scenario: "Scenario") -> list[Any]:
    """The scenario as rclpy Parameter overrides (same names as the YAML keys)."""
    from rclpy.parameter import Parameter

    out = []
    for key, value in scenario.to_flat().items():
        if isinstance(value, tuple):
            value = [float(x) for x in value]
        out.append(Parameter(key, value=value))
    return out


def node_classes() -> dict[str, type]:
    from .nodes.coning_node import ConingNode
    from .nodes.flight_sequence_node import FlightSequenceNode
    from .nodes.magnetometer_node import MagnetometerNode
    from .nodes.payload_node import PayloadNode
    from .nodes.tether_node import TetherNode

    return {"tether_node": TetherNode, "payload_node": PayloadNode, "magnetometer_node": MagnetometerNode,
            "coning_node": ConingNode, "flight_sequence_node": FlightSequenceNode}


def run_mission(
    scenario: "Scenario",
    *,
    executor: str = "events",
    extra_nodes: Callable[[Any, list[Any], str], list["Node"]] | None = None,
    participants: list[str] | None = None,
    progress: Callable[[float, float], None] | None = None,
    domain_id: int | None = None,
    record: bool = False,
) -> MissionResult:
    """Run ``scenario`` through the whole graph in this process and return when the flight ends.

    ``extra_nodes(context, parameters, namespace)`` may add nodes (the recorder,
    test probes) to the same executor; ``participants`` overrides the node
    names the clock waits for. ``progress(flight_time_s, real_time_factor)`` is
    called as the clock advances. ``record=True`` adds the MCAP recorder
    (configured by the scenario's ``record.*`` keys) as a lock-step participant.
    """
    ensure_ros_environment()
    import rclpy
    from rclpy.context import Context
    from rclpy.executors import MultiThreadedExecutor, SingleThreadedExecutor
    from rclpy.experimental.events_executor import EventsExecutor
    from rclpy.parameter import Parameter

    if executor not in EXECUTORS:
        raise ValueError(f"executor must be one of {EXECUTORS}, got {executor!r}")
    ctx = Context()
    rclpy.init(context=ctx, domain_id=domain_id)
    nodes: list[Node] = []
    ns = "/" + scenario.payload.preset
    params = scenario_parameters(scenario)
    try:
        classes = node_classes()
        if record:
            from .nodes.recorder_node import RecorderNode

            classes = {"recorder_node": RecorderNode, **classes}
            if participants is None:
                from .nodes.flight_sequence_node import DEFAULT_PARTICIPANTS

                participants = [*DEFAULT_PARTICIPANTS, "recorder_node"]
        for name, cls in classes.items():
            extra = []
            if name == "flight_sequence_node" and participants is not None:
                extra = [Parameter("participants", value=list(participants))]
            nodes.append(cls(context=ctx, namespace=ns, parameter_overrides=params + extra))
        if extra_nodes is not None:
            nodes.extend(extra_nodes(ctx, params, ns))
        ex = {"events": lambda: EventsExecutor(context=ctx),
              "single": lambda: SingleThreadedExecutor(context=ctx),
              "multi": lambda: MultiThreadedExecutor(num_threads=2, context=ctx)}[executor]()
        for n in nodes:
            ex.add_node(n)
        flight = next(n for n in nodes if n.get_name() == "flight_sequence_node")
        start = time.perf_counter()
        t0 = scenario.flight.separation_start
        last_report = 0.0
        while not flight.finished.done():
            ex.spin_once(timeout_sec=0.1)
            now = time.perf_counter()
            if progress is not None and now - last_report > 0.2 and flight.now_ns is not None:
                last_report = now
                progress(flight.now_ns / 1e9, (flight.now_ns / 1e9 - t0) / max(now - start, 1e-9))
        wall = time.perf_counter() - start
        # Drain: deliver what is still in flight to non-participants (probes, the end phase).
        drain_until = time.perf_counter() + 0.3
        while time.perf_counter() < drain_until:
            ex.spin_once(timeout_sec=0.01)
        ok = bool(flight.finished.result()) and all(
            (not n.finished.done()) or n.finished.result() is not False for n in nodes if hasattr(n, "finished"))
        ex.shutdown()
        bag = next((str(n.writer.path) for n in nodes if n.get_name() == "recorder_node"), None)
        return MissionResult(scenario.name, wall, scenario.flight.end - t0, flight.steps, ok,
                             [n.get_name() for n in nodes], bag)
    finally:
        for n in nodes:
            n.destroy_node()
        if ctx.ok():
            rclpy.shutdown(context=ctx)


def main(argv: list[str] | None = None) -> int:
    from .cli.sim import EXIT_INPUT
    from .ros.errors import NodeConfigError
    from .scenario import ScenarioError, load_scenario, parse_set_args, scenario_names

    p = argparse.ArgumentParser(prog="oedipus-mission", description=__doc__.split("\n\n")[0])
    p.add_argument("scenario", help=f"name ({', '.join(scenario_names())}) or path")
    p.add_argument("--rate", type=float, default=None, help="real-time factor (0 = as fast as possible)")
    p.add_argument("--set", action="append", metavar="KEY=VALUE", help="override a scenario key (repeatable)")
    p.add_argument("--executor", choices=EXECUTORS, default="events")
    args = p.parse_args(argv)
    overrides = parse_set_args(args.set or [])
    if args.rate is not None:
        overrides["graph.rate"] = str(args.rate)
    try:
        scenario = load_scenario(args.scenario, overrides=overrides)
    except ScenarioError as exc:
        print(f"oedipus-mission: error: {exc}", file=sys.stderr)
        return EXIT_INPUT

    def show(T: float, rtf: float) -> None:
        print(f"\rT+{T:7.1f} s  ({rtf:6.0f}x real time)", end="", file=sys.stderr, flush=True)

    collectors: list = []

    def collect(ctx: Any, params: list[Any], ns: str) -> list["Node"]:
        from .ros.collector import ConingCollector

        collectors.append(ConingCollector(ns, context=ctx))
        return collectors

    try:
        res = run_mission(scenario, executor=args.executor, progress=show, extra_nodes=collect,
                          record=scenario.record.enabled)
    except NodeConfigError as exc:
        print(f"\noedipus-mission: error: {exc}", file=sys.stderr)
        return EXIT_INPUT
    print(file=sys.stderr)
    print(f"{res.scenario}: {res.simulated_s:.0f} s of flight in {res.wall_time_s:.2f} s wall "
          f"({res.real_time_factor:.0f}x real time), {res.steps} clock steps, {'ok' if res.ok else 'FAILED'}")
    _print_summary(collectors[0])
    if res.bag:
        _write_analysis(Path(res.bag))
    return 0 if res.ok else 3


def _write_analysis(bag: Path) -> None:
    """The recorded bag's paper-style plot and JSON summary beside it (msgs_json/analysis.json)."""
    import json

    from .analysis.bagdata import load_run
    from .analysis.plots import plot_runs
    from .analysis.summary import summarize

    run = load_run(bag)
    base = bag.with_suffix("") if bag.suffix == ".mcap" else bag
    plot = base.parent / f"{base.name}.png"
    summary = base.parent / f"{base.name}.summary.json"
    plot_runs([run], plot)
    summary.write_text(json.dumps(summarize(run).to_dict(), indent=2) + "\n")
    print(f"bag: {bag}\nplot: {plot}\nsummary: {summary}")


def _print_summary(col: Any) -> None:
    """Coning at T+450 / T+800 and maxima, true and magnetometer-only (degrees)."""
    import numpy as np

    from .analysis.metrics import coning_metrics

    t, v = col.arrays("true")
    tm, vm = col.arrays("measured")
    if t.size == 0:
        return
    true = coning_metrics(t, v[:, 0], v[:, 1], v[:, 2]).to_dict()
    meas = coning_metrics(tm, vm[:, 0], np.nan_to_num(vm[:, 1]), np.nan_to_num(vm[:, 2])).to_dict()
    keys = ("deviation_deg", "coning_deg", "momentum_offset_deg")
    print(f"{'(deg)':10s}{'true (attitude, H)':>30s} |{'magnetometer only':>30s}")
    print(f"{'':10s}" + "".join(f"{h:>10s}" for h in ("deviation", "coning", "H offset")) + " |"
          + "".join(f"{h:>10s}" for h in ("deviation", "coning", "H offset")))
    for when in true["at"]:
        a, b = true["at"][when], meas["at"][when]
        print(f"{when:10s}" + "".join(f"{a[k]:>10.3f}" for k in keys) + " |" + "".join(f"{b[k]:>10.3f}" for k in keys))
    print(f"{'max':10s}" + "".join(f"{true['max'][k]['value']:>10.3f}" for k in keys) + " |"
          + "".join(f"{meas['max'][k]['value']:>10.3f}" for k in keys))


if __name__ == "__main__":
    sys.exit(main())
