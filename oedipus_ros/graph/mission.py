"""In-process mission runner: every node of the graph in one executor.

Composes tether, payload, magnetometer, coning and flight-sequence nodes (:mod:`oedipus_ros.nodes`;
this floor sits above them) in a fresh rclpy Context, runs the scenario from separation to the end of the
flight (as fast as possible, or paced at a real-time factor) and reports
progress through a callback. The command is :mod:`oedipus_ros.cli.mission`.

Failure: a node that fails (an integration failure, a bad step) ends the whole
run at once; the result says which node and why (``failure``), the recorder
still closes its bag. Isolation: the run holds a ROS domain of its own for its
duration (:mod:`oedipus_ros.ros.domain`), so two concurrent runs never hear
each other. Signals: SIGINT and SIGTERM end the run between two executor
slices (``KeyboardInterrupt``; for SIGTERM its subclass :class:`Terminated`)
after every node, the recorder included, has been torn down, so the bag is
complete either way.
"""

from __future__ import annotations

from dataclasses import dataclass, field
import time
from typing import Any, Callable

import rclpy
from rclpy.clock import Clock as RclClock, ClockType
from rclpy.context import Context
from rclpy.executors import MultiThreadedExecutor, SingleThreadedExecutor
from rclpy.experimental.events_executor import EventsExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.signals import SignalHandlerOptions
from rclpy.task import Future

from . import EXECUTORS
from ..nodes.coning_node import ConingNode
from ..nodes.coupled_tether_node import CoupledTetherNode
from ..nodes.flight_sequence_node import DEFAULT_PARTICIPANTS, FlightSequenceNode
from ..nodes.magnetometer_node import MagnetometerNode
from ..nodes.payload_node import PayloadNode
from ..nodes.recorder_node import RecorderNode
from ..nodes.tether_node import TetherNode
from ..nodes.visualization_node import VisualizationNode
from ..ros import params, topics
from ..ros.domain import acquire_domain
from ..ros.stop import StopSignals, Terminated
from ..ros_env import ensure_ros_environment
from ..scenario import Scenario

__all__ = ["EXECUTORS", "MissionResult", "Terminated", "coupled_nodes", "node_classes", "run_mission",
           "scenario_parameters"]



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
    #: ``'<node>: <one-line reason>'`` of the node whose failure ended the run (None if ok)
    failure: str | None = None
    domain_id: int | None = None

    @property
    def real_time_factor(self) -> float:
        return self.simulated_s / self.wall_time_s if self.wall_time_s > 0 else float("inf")


def _failure(nodes: list[Any]) -> str | None:
    """The originating failure among the nodes (where it failed, before those that saw its abort)."""
    failed = [n for n in nodes if hasattr(n, "finished") and n.finished.done() and n.finished.result() is False]
    pick = [n for n in failed if getattr(n, "failed_here", False)] or failed
    if not pick:
        return None
    n = pick[0]
    return f"{n.get_name()}: {getattr(n, 'failure', None) or 'failed'}"


def scenario_parameters(scenario: Scenario) -> list[Any]:
    """The scenario as rclpy Parameter overrides (same names as the YAML keys): every key, so each
    node built with them has the whole scenario (it declares the keys it uses)."""
    return params.scenario_parameters(scenario)


def node_classes(*, viz: bool = False) -> dict[str, type]:
    """The node classes of a single-payload run by node name (``viz``: with the visualization node)."""
    out = {"tether_node": TetherNode, "payload_node": PayloadNode, "magnetometer_node": MagnetometerNode,
           "coning_node": ConingNode, "flight_sequence_node": FlightSequenceNode}
    if viz:  # viz.enabled: the 3-D markers (nodes/visualization_node.py)
        out = {"visualization_node": VisualizationNode, **out}
    return out


def coupled_nodes(*, viz: bool = False) -> list[tuple[str, str, type]]:
    """The nodes of a coupled run (coupled_flight) as (namespace, name, class): the one coupled tether
    node under /tether, payload, magnetometer and coning nodes under /aft and /forward (and with
    ``viz`` a visualization node in each: viz.enabled), the flight-sequence node under /flight."""
    out: list[tuple[str, str, type]] = [(topics.TETHER_NS, "tether_node", CoupledTetherNode)]
    for ns in topics.COUPLED_NAMESPACES:
        out += [(ns, "payload_node", PayloadNode), (ns, "magnetometer_node", MagnetometerNode),
                (ns, "coning_node", ConingNode)]
        if viz:
            out.append((ns, "visualization_node", VisualizationNode))
    out.append((topics.FLIGHT_NS, "flight_sequence_node", FlightSequenceNode))
    return out


def run_mission(
    scenario: Scenario,
    *,
    executor: str = "events",
    extra_nodes: Callable[[Any, list[Any], str], list[Node]] | None = None,
    participants: list[str] | None = None,
    progress: Callable[[float, float], None] | None = None,
    domain_id: int | None = None,
    record: bool = False,
    record_tap: bool = True,
    hold_at: float | None = None,
    on_hold: Callable[[float], None] | None = None,
) -> MissionResult:
    """Run ``scenario`` through the whole graph in this process and return when the flight ends.

    ``extra_nodes(context, parameters, namespace)`` may add nodes (the recorder,
    test probes) to the same executor; ``participants`` overrides the node
    names the clock waits for. ``progress(flight_time_s, real_time_factor)`` is
    called as the clock advances. ``record=True`` adds the MCAP recorder
    (configured by the scenario's ``record.*`` keys) as a lock-step participant; with
    ``record_tap`` (default) it takes the graph's messages from their publishers in this process
    (:meth:`RecorderNode.tap_in_process`: the same bytes, no DDS delivery), else it subscribes.
    ``domain_id``: the ROS domain (default ``$ROS_DOMAIN_ID`` if set, else a free one),
    locked for the run; ``domain_id=-1`` scans for a free one whatever the environment says.
    A node's failure ends the run at once (``ok=False``, ``failure`` names the node and why).
    ``hold_at``: a flight time (s); once the clock has passed it, ``on_hold(flight_time_s)`` is
    called and the graph holds there (nothing is spun) until SIGINT or SIGTERM ends the run as
    usual: a run stopped at a known flight time, whatever the machine's speed (the signal tests).
    """
    ensure_ros_environment()
    if executor not in EXECUTORS:
        raise ValueError(f"executor must be one of {EXECUTORS}, got {executor!r}")
    if domain_id == -1:
        lease = acquire_domain(from_env=False)
    else:
        lease = acquire_domain(domain_id)
    with lease, StopSignals() as stop:
        return _run(scenario, executor=executor, extra_nodes=extra_nodes, participants=participants,
                    progress=progress, domain_id=lease.domain_id, record=record, record_tap=record_tap,
                    stop=stop, hold_at=hold_at, on_hold=on_hold)


def _run(scenario: Scenario, *, executor: str, extra_nodes: Any, participants: list[str] | None,
         progress: Callable[[float, float], None] | None, domain_id: int, record: bool,
         record_tap: bool, stop: StopSignals, hold_at: float | None = None,
         on_hold: Callable[[float], None] | None = None) -> MissionResult:
    ctx = Context()
    # No rclpy signal handlers: Ctrl-C is a KeyboardInterrupt, SIGTERM a Terminated, both
    # leave through the ``finally`` below that destroys the nodes (the recorder closes its bag).
    rclpy.init(context=ctx, domain_id=domain_id, signal_handler_options=SignalHandlerOptions.NO)
    nodes: list[Node] = []
    ns = "/" + scenario.payload.preset
    params = scenario_parameters(scenario)
    try:
        if scenario.coupled.enabled:  # both payloads at once: /aft, /forward, /tether, /flight
            ns = "/" + topics.FLIGHT_NS
            layout = coupled_nodes(viz=scenario.viz.enabled)
            if participants is None and (record or scenario.viz.enabled):  # <ns>/visualization_node, recorder
                participants = [*topics.COUPLED_PARTICIPANTS,
                                *(f"{n}/visualization_node" for n in topics.COUPLED_NAMESPACES
                                  if scenario.viz.enabled),
                                *([f"{topics.FLIGHT_NS}/recorder_node"] if record else [])]
            if record:
                layout = [(topics.FLIGHT_NS, "recorder_node", RecorderNode), *layout]
            for node_ns, name, cls in layout:
                extra = []
                if name == "flight_sequence_node" and participants is not None:
                    extra = [Parameter("participants", value=list(participants))]
                nodes.append(cls(context=ctx, namespace="/" + node_ns, parameter_overrides=params + extra))
            classes = {}
        else:
            viz = scenario.viz.enabled
            classes = node_classes(viz=viz)
            if (record or viz) and participants is None:
                participants = [*DEFAULT_PARTICIPANTS, *(["visualization_node"] if viz else []),
                                *(["recorder_node"] if record else [])]
        if record and classes:
            classes = {"recorder_node": RecorderNode, **classes}
        for name, cls in classes.items():
            extra = []
            if name == "flight_sequence_node" and participants is not None:
                extra = [Parameter("participants", value=list(participants))]
            nodes.append(cls(context=ctx, namespace=ns, parameter_overrides=params + extra))
        if extra_nodes is not None:
            nodes.extend(extra_nodes(ctx, params, ns))
        # Every graph node is here: liveliness between them is this loop's (a failure ends the
        # run below), not DDS's, which Fast DDS does not assert inside one participant (ros/common.py).
        here = [n.get_fully_qualified_name() for n in nodes]
        for n in nodes:
            if hasattr(n, "set_in_process_peers"):
                n.set_in_process_peers(here)
        recorder = next((n for n in nodes if n.get_name() == "recorder_node"), None)
        if recorder is not None and record_tap:
            recorder.tap_in_process(nodes)  # before any step: the publishers hand it their bytes
        ex = {"events": lambda: EventsExecutor(context=ctx),
              "single": lambda: SingleThreadedExecutor(context=ctx),
              "multi": lambda: MultiThreadedExecutor(num_threads=2, context=ctx)}[executor]()
        for n in nodes:
            ex.add_node(n)
        flight = next(n for n in nodes if n.get_name() == "flight_sequence_node")
        start = time.perf_counter()
        t0 = scenario.flight.separation_start
        members = [n for n in nodes if hasattr(n, "finished")]
        # Spin in slices, not one event per call: the checks (signals, a failed node, progress) then
        # cost nothing per message. A busy EventsExecutor does not return at its timeout, so a
        # 0.1 s wall-clock timer does the checks and ends the slice (``wake``) on a stop request;
        # ``wake`` is also set when the flight ends or any node fails (a recorder's write error too).
        wake = Future()

        def _wake(f: Future | None = None) -> None:
            if not wake.done() and (f is None or f is flight.finished or f.result() is False):
                wake.set_result(True)

        hold_ns = None if hold_at is None else round(hold_at * 1e9)

        def _hold_due() -> bool:
            return hold_ns is not None and flight.now_ns is not None and flight.now_ns >= hold_ns

        def _tick() -> None:
            if stop.signum is not None or _hold_due():
                _wake()
            now = time.perf_counter()
            if progress is not None and flight.now_ns is not None:
                progress(flight.now_ns / 1e9, (flight.now_ns / 1e9 - t0) / max(now - start, 1e-9))

        for n in members:
            n.finished.add_done_callback(_wake)
        ticker = flight.create_timer(0.2 if progress is not None else 0.1, _tick,
                                     clock=RclClock(clock_type=ClockType.STEADY_TIME))
        while not flight.finished.done():
            ex.spin_until_future_complete(wake, timeout_sec=0.1)
            stop.check()  # SIGINT / SIGTERM: leave through the teardown below
            if _hold_due():
                hold_ns = None
                if on_hold is not None:
                    on_hold(flight.now_ns / 1e9)
                while stop.signum is None:  # a signal ends the hold (and the run, just below)
                    time.sleep(0.05)
                stop.check()
            if recorder is not None and recorder.write_error is not None:
                raise recorder.write_error  # disk full while recording: end the run (BagError)
            if any(n.finished.done() and n.finished.result() is False for n in members):
                break  # a node failed: the run ends now (its abort phase is already on its way)
        flight.destroy_timer(ticker)
        wall = time.perf_counter() - start
        # Drain: deliver what is still in flight to non-participants (probes, the end phase).
        drain_until = time.perf_counter() + 0.3
        while time.perf_counter() < drain_until:
            ex.spin_once(timeout_sec=0.01)
        failure = _failure(members)
        ok = failure is None and flight.finished.done() and bool(flight.finished.result())
        ex.shutdown()
        bag = next((str(n.writer.path) for n in nodes if n.get_name() == "recorder_node"), None)
        return MissionResult(scenario.name, wall, scenario.flight.end - t0, flight.steps, ok,
                             [n.get_name() for n in nodes], bag, failure, domain_id)
    finally:
        for n in nodes:
            n.destroy_node()
        if ctx.ok():
            rclpy.shutdown(context=ctx)
