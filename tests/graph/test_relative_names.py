"""Topic names are relative to a node's namespace: ``__ns``, relative remaps and namespaces compose.

Real node processes (``python -m oedipus_ros.nodes.<node> --ros-args ...``, as ``ros2 run`` starts
them) and a probe in the test process that looks at the graph through rclpy's graph API
(``get_subscriptions_info_by_topic``) and the readiness announcements on /flight/participants.
"""

from __future__ import annotations

import json
import time

import rclpy
from rclpy.context import Context
from rclpy.experimental.events_executor import EventsExecutor
from rclpy.node import Node
from std_msgs.msg import String

from reliability_helpers import node_cmd, Proc
from oedipus_ros.graph_names import frames, join_name, ns_topics, participant_name, sibling_namespace
from oedipus_ros.ros import qos, topics

TIMEOUT_S = 240.0  # process start-up (imports, numba caches) on a loaded 2-core machine


def test_names_join_under_a_namespace_and_its_siblings():
    assert ns_topics("/aft")["tether_force"] == "/aft/tether/force"
    assert ns_topics("")["attitude"] == "/attitude"  # a node in / has its topics at the root
    assert ns_topics("/sim1/aft")["coning_true"] == "/sim1/aft/coning/true"
    assert join_name("/", "clock") == "/clock"
    assert sibling_namespace("/aft", "forward") == "/forward"
    assert sibling_namespace("/sim1/flight", "tether") == "/sim1/tether"
    assert frames("aft")["body"] == "aft/body" and frames("")["magnetometer"] == "magnetometer"
    assert participant_name("recorder_node", "/aft") == "/aft/recorder_node"
    assert participant_name("tether/tether_node", "/sim1/flight") == "/sim1/tether/tether_node"
    assert participant_name("/x/y", "/sim1/flight") == "/x/y"


class _Probe:
    """A node in the test process: the latest announcement per node, and the graph's endpoints."""

    def __init__(self) -> None:
        self.ctx = Context()
        rclpy.init(context=self.ctx)
        self.node = Node("names_probe", context=self.ctx)
        self.announced: dict[str, dict] = {}
        self.node.create_subscription(String, topics.PARTICIPANTS, self._on_announcement, qos.LATCHED_READER)
        self.ex = EventsExecutor(context=self.ctx)
        self.ex.add_node(self.node)

    def _on_announcement(self, msg: String) -> None:
        a = json.loads(msg.data)
        self.announced[a["node"]] = a

    def subscribers(self, topic: str) -> set[str]:
        return {f"{i.node_namespace.rstrip('/')}/{i.node_name}" for i in self.node.get_subscriptions_info_by_topic(topic)}

    def spin_until(self, done, what: str, procs: list[Proc]) -> None:  # noqa: ANN001 - () -> bool
        deadline = time.monotonic() + TIMEOUT_S
        while not done():
            assert time.monotonic() < deadline, f"no {what} in {TIMEOUT_S:.0f} s"
            for p in procs:
                assert p.p.poll() is None, f"{p.cmd[3]} exited ({p.p.returncode}):\n{p.err[-3000:]}"
            self.ex.spin_once(timeout_sec=0.1)

    def close(self) -> None:
        self.ex.shutdown()
        self.node.destroy_node()
        rclpy.shutdown(context=self.ctx)


def test_a_relative_remap_moves_the_magnetometer_input():
    """``magnetometer_node --ros-args -r __ns:=/aft -r attitude:=/x`` subscribes to /x, not /aft/attitude,
    and announces /x as the input it waits for; its own output stays relative (/aft/magnetometer)."""
    probe = _Probe()
    mag = Proc([*node_cmd("magnetometer_node", ns="/aft"), "-r", "attitude:=/x"])
    try:
        me = "/aft/magnetometer_node"
        probe.spin_until(lambda: me in probe.subscribers("/x") and me in probe.announced,
                         "subscription of /x by /aft/magnetometer_node", [mag])
        assert me not in probe.subscribers("/aft/attitude")
        a = probe.announced[me]
        assert a["waiting"] == ["/x"] and not a["ready"]
        assert a["sync"] == "/aft/sync/magnetometer_node" and a["alive"] == "/aft/alive/magnetometer_node"
        pubs = {f"{i.node_namespace}/{i.node_name}" for i in probe.node.get_publishers_info_by_topic("/aft/magnetometer")}
        assert pubs == {me}
    finally:
        mag.p.send_signal(2)
        rc = mag.wait(timeout=60)
        mag.kill()
        probe.close()
    assert rc == 0, mag.err[-3000:]


def test_one_relative_remap_rewires_an_input_and_the_flight_completes():
    """The tether node publishes its force on ``force_cmd`` (``-r tether/force:=force_cmd``) and the
    payload node takes it from there (the same relative remap): the payload claims /aft/force_cmd from
    /aft/tether_node, nobody is on /aft/tether/force, and the graph flies to the end."""
    end = "123.0"
    remap = ["-r", "tether/force:=force_cmd"]
    cmds = {"tether_node": [*node_cmd("tether_node", f"flight.end:={end}"), *remap],
            "payload_node": [*node_cmd("payload_node", f"flight.end:={end}"), *remap],
            "magnetometer_node": node_cmd("magnetometer_node", f"flight.end:={end}"),
            "coning_node": node_cmd("coning_node", f"flight.end:={end}"),
            "flight_sequence_node": node_cmd("flight_sequence_node", f"flight.end:={end}")}
    probe = _Probe()
    procs = {name: Proc(cmd) for name, cmd in cmds.items()}
    try:
        flight = procs["flight_sequence_node"]
        probe.spin_until(lambda: "phase end at T+123.0 s" in flight.err or flight.p.poll() is not None,
                         "end of the flight", [])
        codes = {name: p.wait(timeout=120) for name, p in procs.items()}
    finally:
        for p in procs.values():
            p.kill()
        probe.close()
    for name, rc in codes.items():
        assert rc == 0 and "Traceback" not in procs[name].err, f"{name}: exit {rc}\n{procs[name].err[-3000:]}"
    assert "ready: claimed /aft/force_cmd from /aft/tether_node" in procs["payload_node"].err
    # The payload's own line above is the claim; the probe's copy of its announcement is a second
    # witness only when the probe matched the latched announcement before the node exited (a probe
    # that discovered it late has none: seen once in a quiet full run).
    payload = probe.announced.get("/aft/payload_node")
    if payload is not None:
        assert set(payload["claims"]) == {"/clock", "/aft/force_cmd"}
