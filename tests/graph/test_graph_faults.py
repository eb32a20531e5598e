"""Faults of the graph's inputs are reported as faults of the graph, naming the topic, the node and the value.

The graph's nodes in one process (one rclpy Context on a leased domain) with real rclpy nodes
beside them: a user's tether node (no project code, default QoS) that sends a bad force, and a
second payload node with the participant's name started after the clock. Every wait is on an
event (a node's ``finished`` future), with a generous bound only against a hang.
"""

from __future__ import annotations

import math
import time

import pytest
import rclpy
from geometry_msgs.msg import Vector3Stamped
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rosgraph_msgs.msg import Clock

from oedipus_ros.graph.mission import node_classes, scenario_parameters
from oedipus_ros.ros import timebase
from oedipus_ros.ros.domain import acquire_domain
from oedipus_ros.scenario import load_scenario

TIMEOUT_S = 120.0
T0 = 121.0


class BadTether(Node):
    """A user's tether node that answers /clock = T with a force stamped ``T + skew_s``, whose z is
    ``value`` from flight time ``bad_from`` on (5 N before)."""

    def __init__(self, context: Context, *, value: float, bad_from: float, skew_s: float = 0.0) -> None:
        super().__init__("user_tether", namespace="/aft", context=context)
        self.value, self.bad_from, self.skew_ns = value, timebase.to_ns(bad_from), timebase.to_ns(skew_s)
        self.pub = self.create_publisher(Vector3Stamped, "tether/force", 10)
        self.create_subscription(Clock, "/clock", self.on_clock, 10)

    def on_clock(self, msg: Clock) -> None:
        t = timebase.from_msg(msg.clock)
        bad = t >= self.bad_from
        out = Vector3Stamped()
        out.header.stamp = timebase.to_msg(t + (self.skew_ns if bad else 0))
        out.header.frame_id = "inertial"
        out.vector.z = self.value if bad else 5.0
        self.pub.publish(out)


class InProcessGraph:
    def __init__(self, domain_id: int, *, without: tuple[str, ...] = (), hold: bool = False,
                 extra: dict | None = None, args: list[str] | None = None) -> None:
        over = {"flight.end": "126", "coning.window_s": "2", "viz.enabled": "false"}
        over.update({k: str(v).lower() for k, v in (extra or {}).items()})
        sc = load_scenario("aft_tether", overrides=over)
        self.params = scenario_parameters(sc)
        self.ctx = Context()
        rclpy.init(context=self.ctx, domain_id=domain_id, args=args)
        self.ex = SingleThreadedExecutor(context=self.ctx)
        self.graph = {}
        if hold:  # a participant that never finishes the first step: the clock stays at T0
            from oedipus_ros.ros.lockstep import SyncPublisher

            self.holder = self.add(Node("holder", namespace="/aft", context=self.ctx))
            SyncPublisher(self.holder, "aft", role="holder").ready({})
        for name, cls in node_classes().items():
            if name not in without:
                extra = [Parameter("participants", value=["holder"])] if hold and name == "flight_sequence_node" else []
                self.graph[name] = self.add(cls(context=self.ctx, namespace="/aft",
                                                parameter_overrides=self.params + extra))
        self.others: list[Node] = []

    def add(self, node: Node) -> Node:
        self.ex.add_node(node)
        names = [n.get_fully_qualified_name() for n in self.ex.get_nodes() if hasattr(n, "finished")]
        for n in self.ex.get_nodes():
            if hasattr(n, "set_in_process_peers"):
                n.set_in_process_peers(names)  # liveliness in one process is the runner's (ros/common.py)
        return node

    def spin_until(self, done, what: str, why=lambda: "") -> None:  # noqa: ANN001
        deadline = time.monotonic() + TIMEOUT_S
        while not done():
            assert time.monotonic() < deadline, f"no {what} in {TIMEOUT_S:.0f} s {why()}"
            self.ex.spin_once(timeout_sec=0.05)

    def failed(self) -> bool:
        return any(n.finished.done() for n in self.graph.values())

    def settle(self) -> None:
        """Until every graph node has ended (the abort reaches them all)."""
        self.spin_until(lambda: all(n.finished.done() for n in self.graph.values()), "end of every node")

    def close(self) -> None:
        nodes = list(self.ex.get_nodes())  # before shutdown, which forgets them
        self.ex.shutdown()
        for n in nodes:
            n.destroy_node()
        rclpy.shutdown(context=self.ctx)


@pytest.fixture
def domain():
    with acquire_domain(from_env=False) as lease:
        yield lease.domain_id


@pytest.mark.parametrize("value, skew_s, why", [
    (math.nan, 0.0, r"a non-finite tether force on /aft/tether/force from /aft/user_tether: \[0\.0, 0\.0, nan\] "
                    r"\(stamp T\+122 s\)"),
    (5.0, 0.013, r"a tether force stamped off the lock-step grid .* on /aft/tether/force from /aft/user_tether: "
                 r"\[0\.0, 0\.0, 5\.0\] \(stamp T\+122\.013 s\)"),
], ids=["nan", "off-grid"])
def test_a_bad_force_ends_the_run_naming_topic_publisher_and_value(domain, value, skew_s, why):
    import re

    g = InProcessGraph(domain, without=("tether_node",))
    try:
        g.add(BadTether(g.ctx, value=value, bad_from=T0 + 1.0, skew_s=skew_s))
        g.spin_until(g.failed, "failure")
        g.settle()
        payload = g.graph["payload_node"]
        assert payload.failed_here and payload.finished.result() is False
        assert re.fullmatch(why, payload.failure), payload.failure
        for name, node in g.graph.items():  # the others report the payload's abort, nobody vanished
            assert node.finished.result() is False, name
            if name != "payload_node":
                assert node.failure.startswith("run aborted by payload_node: a "), (name, node.failure)
        # a fault of the graph, not a configuration error (the old "not a multiple of the telemetry period")
        assert "telemetry period" not in payload.failure
    finally:
        g.close()


def test_a_second_payload_node_after_the_start_ends_the_run(domain):
    """A second node named /aft/payload_node, started once the clock runs, is refused: the run ends with
    one line naming it and the topic where it was noticed."""
    g = InProcessGraph(domain, hold=True)
    try:
        flight = g.graph["flight_sequence_node"]
        g.spin_until(lambda: flight.now_ns is not None, "the start of the clock", why=flight.start_blockers)
        g.add(node_classes()["payload_node"](context=g.ctx, namespace="/aft", parameter_overrides=g.params))
        g.spin_until(g.failed, "failure")
        g.settle()
        origin = [n for n in g.graph.values() if n.failed_here]
        assert origin, {k: n.failure for k, n in g.graph.items()}
        line = origin[0].failure
        assert ("a second node named /aft/payload_node" in line and "/flight/participants" in line) or \
            ("/aft/payload_node (a second node with the claimed node's name) publishes there beside "
             "/aft/payload_node" in line), line
    finally:
        g.close()


class StoppingTether(BadTether):
    """A user's tether node that stops answering /clock from ``stop_at`` on (a hung node)."""

    def __init__(self, context: Context, *, stop_at: float) -> None:
        super().__init__(context, value=5.0, bad_from=1e9)
        self.stop_ns = timebase.to_ns(stop_at)

    def on_clock(self, msg: Clock) -> None:
        if timebase.from_msg(msg.clock) < self.stop_ns:
            super().on_clock(msg)


@pytest.mark.parametrize("abort", [False, True], ids=["warns", "aborts"])
def test_the_stall_watchdog_names_the_participant_and_the_topic(domain, abort):
    # aborting: a bound no healthy step of this short flight comes near, even on a loaded machine
    g = InProcessGraph(domain, without=("tether_node",),
                       extra={"graph.stall_warning_s": 3.0 if abort else 0.2, "graph.stall_abort": abort})
    try:
        g.add(StoppingTether(g.ctx, stop_at=T0 + 1.0))
        flight = g.graph["flight_sequence_node"]
        # the boundary T+122 opened the step to T+122.5, whose force never comes
        want = ("the clock waits at T+122.000 s for the step to T+122.500 s: /aft/payload_node (done to T+122.000 s) waits on "
                "/aft/tether/force from /aft/user_tether (downstream of it: /aft/coning_node, /aft/magnetometer_node)")
        if abort:
            g.spin_until(g.failed, "failure")
            g.settle()
            assert flight.failed_here and want in flight.failure, flight.failure
            assert flight.failure.startswith("stalled for ") and flight.failure.endswith("(graph.stall_abort)")
        else:
            g.spin_until(lambda: flight.now_ns == timebase.to_ns(T0 + 1.0) and flight.stall_report(), "stall")
            assert want in flight.stall_report()
            g.spin_until(lambda: flight.stall_warnings >= 2, "a repeated warning")
            assert not g.failed()  # a warning only: the run waits on
    finally:
        g.close()


def test_a_renamed_participant_takes_part(domain):
    """``-r payload_node:__node:=foo``: the flight node finds it by its announcement, the flight completes."""
    g = InProcessGraph(domain, args=["--ros-args", "-r", "payload_node:__node:=foo"])
    try:
        flight = g.graph["flight_sequence_node"]
        g.spin_until(lambda: flight.finished.done(), "end of the flight")
        assert flight.finished.result() is True and "/aft/foo" in flight.participants, flight.failure
    finally:
        g.close()
