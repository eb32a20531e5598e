"""In-process mission runner: every node of the graph in one executor.

Composes tether, payload, magnetometer, coning and flight-sequence nodes in a
fresh rclpy Context, runs the scenario from separation to the end of the
flight (as fast as possible, or paced at a real-time factor) and reports
progress through a callback. The command is :mod:`oedipus_ros.cli.mission`.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Callable

from ..ros_env import ensure_ros_environment

if TYPE_CHECKING:
    from rclpy.node import Node

    from ..scenario import Scenario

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


def node_classes(*, viz: bool = False) -> dict[str, type]:
    from ..nodes.coning_node import ConingNode
    from ..nodes.flight_sequence_node import FlightSequenceNode
    from ..nodes.magnetometer_node import MagnetometerNode
    from ..nodes.payload_node import PayloadNode
    from ..nodes.tether_node import TetherNode

    out = {"tether_node": TetherNode, "payload_node": PayloadNode, "magnetometer_node": MagnetometerNode,
           "coning_node": ConingNode, "flight_sequence_node": FlightSequenceNode}
    if viz:  # viz.enabled: the 3-D markers (nodes/visualization_node.py)
        from ..nodes.visualization_node import VisualizationNode

        out = {"visualization_node": VisualizationNode, **out}
    return out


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
        viz = scenario.viz.enabled
        classes = node_classes(viz=viz)
        if (record or viz) and participants is None:
            from ..nodes.flight_sequence_node import DEFAULT_PARTICIPANTS

            participants = [*DEFAULT_PARTICIPANTS, *(["visualization_node"] if viz else []),
                            *(["recorder_node"] if record else [])]
        if record:
            from ..nodes.recorder_node import RecorderNode

            classes = {"recorder_node": RecorderNode, **classes}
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
