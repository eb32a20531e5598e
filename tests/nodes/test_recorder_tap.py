"""The in-process recorder tap (ros/tap.py, RecorderNode.tap_in_process) records what a subscribed
recorder records.

The reference is the recorder on DDS subscriptions (``record_tap=False``: what a recorder in its own
process does, the path every other bag test exercises): on the same scenario the tapped bag must hold,
topic by topic, the same messages in the same order with the same log and publish times and bytes.
The unit tests check the publisher itself against rclpy's own publish and serialization.
"""

from __future__ import annotations

from collections import defaultdict

import pytest
from rclpy.serialization import serialize_message

from oedipus_ros.bag import BagReader
from oedipus_ros.graph.mission import run_mission
from oedipus_ros.scenario import load_scenario


def _bag(tmp_path, scenario: str, tap: bool, **over: str) -> dict[str, list[tuple[int, int, bytes]]]:
    path = tmp_path / f"{scenario}_{'tap' if tap else 'sub'}.mcap"
    sc = load_scenario(scenario, overrides={"record.path": str(path), "record.include_internal": "true", **over})
    res = run_mission(sc, record=True, record_tap=tap)
    assert res.ok, res.failure
    out: dict[str, list[tuple[int, int, bytes]]] = defaultdict(list)
    with BagReader(path) as bag:
        for m in bag.messages():
            out[m.topic].append((m.log_time_ns, m.publish_time_ns, m.data))
    return dict(out)


@pytest.mark.parametrize(("scenario", "over"), [
    # separation_end inside the run: the phase the flight node publishes just before a clock
    ("aft_tether", {"flight.end": "141", "flight.separation_end": "131", "coning.window_s": "5",
                    "viz.enabled": "true"}),
    # both payloads, the line state and the energy topic
    ("coupled_flight", {"flight.separation_start": "121", "flight.end": "141", "viz.enabled": "false"}),
], ids=["aft_tether", "coupled_flight"])
def test_tapped_bag_equals_subscribed_bag(tmp_path, scenario, over):
    sub = _bag(tmp_path, scenario, tap=False, **over)
    tap = _bag(tmp_path, scenario, tap=True, **over)
    assert sorted(tap) == sorted(sub)
    for topic in sub:
        assert len(tap[topic]) == len(sub[topic]), topic
        assert [m[2] for m in tap[topic]] == [m[2] for m in sub[topic]], f"{topic}: bytes differ"
        assert [m[:2] for m in tap[topic]] == [m[:2] for m in sub[topic]], f"{topic}: times differ"
    # the first syncs (published while the nodes were built, before the tap) are there
    syncs = [t for t in sub if "/sync/" in t]
    assert syncs and all(sub[t][0][1] == 0 for t in syncs if t.startswith("/aft/sync/"))


@pytest.fixture
def ctx():
    import rclpy
    from rclpy.context import Context

    c = Context()
    rclpy.init(context=c)
    yield c
    rclpy.shutdown(context=c)


def test_tap_publisher_hands_over_the_bytes_rclpy_would_send(ctx):
    from rclpy.node import Node
    from rclpy.publisher import Publisher
    from std_msgs.msg import String

    from oedipus_ros.ros.tap import TapPublisher

    node = Node("tap_unit", context=ctx)
    try:
        pub = node.create_publisher(String, "/tap_unit", 10, publisher_class=TapPublisher)
        # untapped: rclpy's public Publisher.publish itself (bytes out as they are)
        assert not pub.tapped and pub.send == Publisher.publish.__get__(pub)
        pub.publish(String(data="before"))  # no tap yet: nothing handed over
        got: list[bytes] = []
        pub.attach(got.append)
        assert pub.tapped
        pub.publish(String(data="message"))
        raw = serialize_message(String(data="raw"))
        pub.publish(raw)
        pub.send(raw)
        assert got == [serialize_message(String(data="message")), raw, raw]
        with pytest.raises(RuntimeError, match="/tap_unit"):
            pub.attach(got.append)
        with pytest.raises(TypeError):
            pub.publish(3)  # neither a message nor bytes: rclpy's own error, before the tap
    finally:
        node.destroy_node()


def test_latched_tap_publisher_hands_a_late_tap_what_dds_keeps_for_a_late_reader(ctx):
    """TRANSIENT_LOCAL with depth N: the tap attached late gets the last N messages first (as a late
    DDS reader of the same publisher does: checked with a real late subscription), then the live ones."""
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node
    from rclpy.qos import DurabilityPolicy, QoSProfile
    from std_msgs.msg import String

    from oedipus_ros.ros.tap import TapPublisher

    latched = QoSProfile(depth=2, durability=DurabilityPolicy.TRANSIENT_LOCAL)
    node = Node("tap_latched", context=ctx)
    ex = SingleThreadedExecutor(context=ctx)
    ex.add_node(node)
    try:
        pub = node.create_publisher(String, "/tap_latched", latched, publisher_class=TapPublisher)
        for text in ("one", "two", "three"):
            pub.publish(String(data=text))
        pub.send(serialize_message(String(data="four")))  # the bytes path keeps them too
        late: list[bytes] = []
        node.create_subscription(String, "/tap_latched", late.append, latched, raw=True)
        while len(late) < 2:  # the late reader's history from DDS (an event, not a wait)
            ex.spin_once(timeout_sec=1.0)
        got: list[bytes] = []
        pub.attach(got.append)
        assert got == late == [serialize_message(String(data=t)) for t in ("three", "four")]
        pub.publish(String(data="five"))
        assert got[-1] == serialize_message(String(data="five")) and len(got) == 3
        volatile = node.create_publisher(String, "/tap_volatile", 10, publisher_class=TapPublisher)
        volatile.publish(String(data="gone"))
        kept: list[bytes] = []
        volatile.attach(kept.append)
        assert kept == []  # a volatile publisher keeps nothing for a late reader
    finally:
        ex.shutdown()
        node.destroy_node()


def test_only_topics_of_tap_publishers_are_tapped(ctx, tmp_path):
    """A recorded topic with a publisher that is not a graph node's (a plain rclpy publisher) stays
    a subscription; so does a recorded topic nobody here publishes."""
    from geometry_msgs.msg import Vector3Stamped
    from rclpy.node import Node

    from oedipus_ros.nodes.flight_sequence_node import FlightSequenceNode
    from oedipus_ros.ros import qos

    params = _params(tmp_path)
    rec = _recorder(ctx, params)
    flight = FlightSequenceNode(context=ctx, namespace="/aft", parameter_overrides=params)
    other = Node("plain", namespace="/aft", context=ctx)
    try:
        other.create_publisher(Vector3Stamped, "/aft/coning/window", qos.DATA)  # a plain Publisher
        tapped = rec.tap_in_process([rec, flight, other])
        assert "/clock" in tapped and "/flight/phase" in tapped
        assert "/aft/coning/window" not in tapped  # a plain publisher there: still subscribed
        assert "/aft/attitude" not in tapped  # no publisher here: still subscribed
        assert "/aft/coning/window" in rec._subs and "/aft/attitude" in rec._subs
        assert "/clock" not in rec._subs
    finally:
        for n in (other, flight, rec):
            n.destroy_node()


def test_no_clock_publisher_here_means_no_tap(ctx, tmp_path):
    rec = _recorder(ctx, _params(tmp_path))
    try:
        # its own sync publisher is a TapPublisher, but without /clock here log times could not follow it
        assert rec.tap_in_process([rec]) == []
        assert "/clock" in rec._subs
    finally:
        rec.destroy_node()


def _params(tmp_path) -> list:
    from oedipus_ros.graph.mission import scenario_parameters

    return scenario_parameters(load_scenario("aft_tether", overrides={
        "viz.enabled": "false", "record.path": str(tmp_path / "t.mcap"), "record.include_internal": "true"}))


def _recorder(ctx, params):  # noqa: ANN001, ANN202
    from oedipus_ros.nodes.recorder_node import RecorderNode

    return RecorderNode(context=ctx, namespace="/aft", parameter_overrides=params)
