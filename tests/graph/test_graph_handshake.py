"""The readiness handshake with claims: a user's node can replace one of the graph's, nothing can join it.

Real processes (``python -m oedipus_ros.nodes.<node>``, as ``ros2 run`` starts them) and real rclpy
nodes in the test process that use no project code: default QoS, relative topic names, a force
stamped at each /clock. Every wait is on an event (a line a process prints, a message heard);
the flights are short and held where a check needs them to be (a participant that stops syncing).
"""

from __future__ import annotations

import os
import re
import signal
import time

import pytest
import rclpy
from geometry_msgs.msg import Vector3Stamped
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rosgraph_msgs.msg import Clock

from oedipus_ros.ros import timebase
from oedipus_ros.ros.domain import acquire_domain
from oedipus_ros.ros.lockstep import SyncPublisher
from reliability_helpers import Proc, child_env, node_cmd

#: a short flight: ten lock-steps after separation at T+121 s
FLIGHT = ("flight.end:=126.0", "coning.window_s:=2.0")
TIMEOUT_S = 120.0


class UserTether(Node):
    """What a user writes to replace tether_node: a 5 N force along inertial z on
    ``tether/force`` (relative to its namespace), stamped with each /clock it hears; default QoS."""

    def __init__(self, context: Context, *, name: str = "user_tether", value: float = 5.0) -> None:
        super().__init__(name, namespace="/aft", context=context)
        self.value = value
        self.pub = self.create_publisher(Vector3Stamped, "tether/force", 10)
        self.heard: list[int] = []
        self.create_subscription(Clock, "/clock", self.on_clock, 10)

    def on_clock(self, msg: Clock) -> None:
        self.heard.append(timebase.from_msg(msg.clock))
        out = Vector3Stamped()
        out.header.stamp = msg.clock
        out.header.frame_id = "inertial"
        out.vector.z = self.value
        self.pub.publish(out)


class Holder(Node):
    """A lock-step participant (by name, parameter ``participants``) that never finishes the first
    step: the clock stays at separation for as long as a check needs the graph running."""

    def __init__(self, context: Context) -> None:
        super().__init__("holder", namespace="/aft", context=context)
        self.sync = SyncPublisher(self, "aft", role="holder")
        self.sync.ready({})
        self.clock: list[int] = []
        self.create_subscription(Clock, "/clock", lambda m: self.clock.append(timebase.from_msg(m.clock)), 10)


@pytest.fixture
def domain():
    with acquire_domain(from_env=False) as lease:
        yield lease.domain_id


class Graph:
    """Node processes on one leased domain and an executor for test-side nodes."""

    def __init__(self, domain_id: int) -> None:
        self.env = child_env(ROS_DOMAIN_ID=str(domain_id))
        self.procs: dict[str, Proc] = {}
        self.ctx = Context()
        rclpy.init(context=self.ctx, domain_id=domain_id)
        self.ex = SingleThreadedExecutor(context=self.ctx)
        self.nodes: list[Node] = []

    def start(self, node: str, *params: str, name: str | None = None) -> Proc:
        self.procs[name or node] = p = Proc(node_cmd(node, *FLIGHT, *params), env=self.env)
        return p

    def add(self, node: Node) -> Node:
        self.nodes.append(node)
        self.ex.add_node(node)
        return node

    def spin_until(self, done, what: str, timeout: float = TIMEOUT_S) -> None:  # noqa: ANN001
        deadline = time.monotonic() + timeout
        while not done():
            assert time.monotonic() < deadline, f"no {what} in {timeout:.0f} s:\n" + self.stderr()
            self.ex.spin_once(timeout_sec=0.05)

    def wait_all(self, timeout: float = TIMEOUT_S) -> dict[str, int]:
        deadline = time.monotonic() + timeout
        codes = {}
        for name, p in self.procs.items():
            while p.p.poll() is None:
                assert time.monotonic() < deadline, f"{name} did not exit:\n" + self.stderr()
                self.ex.spin_once(timeout_sec=0.05)
            codes[name] = p.wait(timeout=10)
        return codes

    def stderr(self) -> str:
        return "\n".join(f"--- {n} ---\n{p.err[-2500:]}" for n, p in self.procs.items())

    def close(self) -> None:
        for p in self.procs.values():
            p.kill()
        self.ex.shutdown()
        for n in self.nodes:
            n.destroy_node()
        rclpy.shutdown(context=self.ctx)


@pytest.fixture
def graph(domain):
    g = Graph(domain)
    yield g
    g.close()


def test_user_node_started_late_replaces_tether_node(graph):
    """A plain rclpy node with default QoS, started after the rest of the graph is up and waiting,
    serves the tether force: the payload claims it, the clock starts, and the flight completes."""
    for node in ("payload_node", "magnetometer_node", "coning_node"):
        graph.start(node)
    flight = graph.start("flight_sequence_node", "graph.stall_warning_s:=0.5")
    # the watchdog's line: the graph is up and waits for the force, which nobody publishes yet
    flight.wait_for(r"/aft/payload_node has not claimed /aft/tether/force", timeout=TIMEOUT_S)
    user = graph.add(UserTether(graph.ctx))
    codes = graph.wait_all()
    assert codes == dict.fromkeys(graph.procs, 0), graph.stderr()
    assert "ready: claimed /aft/tether/force from /aft/user_tether" in graph.procs["payload_node"].err
    assert user.heard[0] == timebase.to_ns(121.0) and user.heard[-1] == timebase.to_ns(126.0), user.heard
    assert "Traceback" not in graph.stderr()


def test_a_second_force_publisher_ends_the_run_naming_both(graph):
    """A foreign publisher beside the claimed tether publisher, after the claims: every node exits 3 and
    the payload's one line names the topic and both nodes."""
    holder = graph.add(Holder(graph.ctx))
    graph.add(UserTether(graph.ctx))  # the claimed publisher (a process less than tether_node)
    for node in ("payload_node", "magnetometer_node", "coning_node"):
        graph.start(node)
    graph.start("flight_sequence_node", "participants:=[holder]")
    graph.spin_until(lambda: holder.clock, "/clock (the clock never started)")
    graph.add(UserTether(graph.ctx, name="intruder"))
    codes = graph.wait_all()
    assert codes == dict.fromkeys(graph.procs, 3), graph.stderr()
    line = re.search(r"payload_node: error: (.*)", graph.procs["payload_node"].err)
    assert line, graph.stderr()
    assert re.search(r"intruder on /aft/tether/force: /aft/intruder publishes there beside /aft/user_tether",
                     line.group(1)), line.group(1)
    for name in ("magnetometer_node", "coning_node", "flight_sequence_node"):
        assert "run aborted by payload_node: intruder on /aft/tether/force" in graph.procs[name].err, graph.stderr()
    assert "Traceback" not in graph.stderr()


def test_sigstop_of_the_flight_node_blames_nobody_else(graph):
    """SIGSTOP of flight_sequence_node for longer than the lease: the participants name it as vanished
    (it is), and after SIGCONT it names none of them: the stall was its own."""
    holder = graph.add(Holder(graph.ctx))
    graph.add(UserTether(graph.ctx))
    lease = "graph.participant_timeout_s:=1.0"
    for node in ("payload_node", "magnetometer_node", "coning_node"):
        graph.start(node, lease)
    flight = graph.start("flight_sequence_node", lease, "participants:=[holder]")
    graph.spin_until(lambda: holder.clock, "/clock (the clock never started)")
    os.kill(flight.p.pid, signal.SIGSTOP)
    try:
        graph.procs["payload_node"].wait_for(r"flight_sequence_node vanished", timeout=TIMEOUT_S)
    finally:
        os.kill(flight.p.pid, signal.SIGCONT)
    codes = graph.wait_all()
    assert codes == dict.fromkeys(graph.procs, 3), graph.stderr()
    assert not re.search(r"participant\(s\) .*vanished", flight.err), flight.err
    assert re.search(r"flight_sequence_node: error: .*(itself did not run|flight_sequence_node vanished)",
                     flight.err), flight.err
