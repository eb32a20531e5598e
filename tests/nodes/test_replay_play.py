"""oedipus-replay behaves like ``ros2 bag play``: it waits for subscribers, publishes with the recorded
QoS, owns /clock, leaves the graph's internal topics out, pauses, changes rate live, seeks and loops,
and refuses a ROS domain that a mission holds. Real rclpy subscribers, service and parameter clients;
every wait is on an event (a message, a response, the end of the replay)."""

from __future__ import annotations

import os
import subprocess
import sys
import time
from pathlib import Path

import pytest
import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

from oedipus_ros.bag import BagReader
from oedipus_ros.bag.qos import QosProfileInfo, parse_qos_yaml, qos_yaml
from oedipus_ros.graph_names import is_internal_topic
from oedipus_ros.ros.domain import acquire_domain, join_domain

WAIT_S = 120.0  # bound of every event wait (a hang fails, with what was seen)
ATTITUDE = "/aft/attitude"


@pytest.fixture(scope="module")
def bag(tmp_path_factory):
    from oedipus_ros.graph.mission import run_mission
    from oedipus_ros.scenario import load_scenario

    path = tmp_path_factory.mktemp("replay_play") / "run.mcap"
    sc = load_scenario("aft_tether", overrides={"flight.end": "126", "coning.window_s": "2", "record.path": str(path),
                                                "record.include_internal": "true"})  # for the replay to leave out
    assert run_mission(sc, record=True).ok
    return path


def _recorded(bag: Path, topic: str) -> list:
    with BagReader(bag) as r:
        return [(m.log_time_ns, m.data) for m in r.messages([topic])]


def _spin_until(executor, condition, what: str) -> None:  # noqa: ANN001
    deadline = time.monotonic() + WAIT_S
    while not condition():
        assert time.monotonic() < deadline, f"no {what} within {WAIT_S:.0f} s"
        executor.spin_once(timeout_sec=0.05)


def test_offered_qos_profiles_round_trip_and_read_rosbag2_enum_form():
    profiles = [QosProfileInfo(reliability="reliable", durability="transient_local", depth=1000),
                QosProfileInfo(reliability="best_effort", depth=5, deadline_ns=2_500_000_000)]
    assert parse_qos_yaml(qos_yaml(profiles)) == profiles
    older = "- history: 1\n  depth: 7\n  reliability: 2\n  durability: 1\n  deadline: {sec: 1, nsec: 5}\n"
    (p,) = parse_qos_yaml(older)
    assert (p.history, p.depth, p.reliability, p.durability, p.deadline_ns) == (
        "keep_last", 7, "best_effort", "transient_local", 1_000_000_005)
    with pytest.raises(ValueError, match="deadline"):
        parse_qos_yaml("- deadline: 3\n")


def test_listener_started_first_gets_every_message_with_the_recorded_qos(bag, tmp_path):
    """--wait-for-subscribers 2: a plain subscriber of a topic and of /clock started before the replay
    (the CLI, its own process) gets every recorded message of its topic, byte for byte, from the first,
    and a /clock tick at every message time, never going back; the replay's publisher offers the
    recorded profile; the internal topics stay out. (With 1, the replay may start once the topic is
    matched and before /clock is: on one slow core the first ticks were published before discovery
    matched the listener's /clock subscription, and never reached it.)"""
    recorded = _recorded(bag, ATTITUDE)
    with BagReader(bag) as r:
        (offered,) = parse_qos_yaml(r.topics()[ATTITUDE].qos_yaml)
        internal = sorted(t for t in r.topics() if is_internal_topic(t))
    assert internal  # the bag has them: /flight/phase, /aft/sync/*
    free = acquire_domain(from_env=False)
    domain = free.domain_id
    free.release()
    with join_domain(domain):  # shared, as the replay's own: a mission cannot take it meanwhile
        ctx = Context()
        rclpy.init(context=ctx, domain_id=domain)
        node = rclpy.create_node("listener", context=ctx)
        ex = SingleThreadedExecutor(context=ctx)
        ex.add_node(node)
        got: list[bytes] = []
        clock: list[int] = []
        from geometry_msgs.msg import QuaternionStamped
        from rosgraph_msgs.msg import Clock

        node.create_subscription(QuaternionStamped, ATTITUDE, got.append, QoSProfile(depth=1000), raw=True)
        node.create_subscription(Clock, "/clock", lambda m: clock.append(m.clock.sec * 10**9 + m.clock.nanosec),
                                 QoSProfile(depth=1000))
        env = {**os.environ, "ROS_DOMAIN_ID": str(domain), "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST"}
        proc = subprocess.Popen([sys.executable, "-m", "oedipus_ros.cli.replay", str(bag), "--rate", "20",
                                 "--wait-for-subscribers", "2", "--clock-hz", "50"],
                                env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        try:
            infos: list = []

            def replay_publisher() -> bool:
                infos[:] = [i for i in node.get_publishers_info_by_topic(ATTITUDE) if i.node_name == "replay_node"]
                return bool(infos)

            _spin_until(ex, replay_publisher, "replay publisher on /aft/attitude")
            topics_of_replay = node.get_publisher_names_and_types_by_node("replay_node", "/")
            _spin_until(ex, lambda: len(got) >= len(recorded) or proc.poll() is not None, "attitude messages")
            out, err = proc.communicate(timeout=WAIT_S)
            _spin_until(ex, lambda: len(got) >= len(recorded), "the last attitude messages")
        finally:
            if proc.poll() is None:
                proc.kill()
            ex.shutdown()
            node.destroy_node()
            rclpy.shutdown(context=ctx)
    assert proc.returncode == 0, err
    assert got == [data for _, data in recorded]  # every message, in order, byte for byte
    q = infos[0].qos_profile  # what discovery carries (not the history depth): the recorded profile
    assert (q.reliability.name.lower(), q.durability.name.lower()) == (offered.reliability, offered.durability)
    assert offered.reliability == "reliable"  # so "every message" is a guarantee, not luck
    assert not [t for t, _ in topics_of_replay if is_internal_topic(t)]
    assert "left out the graph's internal topics" in err and internal[0] in err
    assert clock == sorted(clock) and {t for t, _ in recorded} <= set(clock)


def _with_offered_qos(src: Path, dst: Path, topic: str, profile: QosProfileInfo) -> None:
    """A copy of bag ``src`` whose ``topic`` was recorded from a publisher offering ``profile``."""
    from mcap.reader import make_reader
    from mcap.writer import Writer

    with src.open("rb") as fi, dst.open("wb") as fo:
        w = Writer(fo)
        w.start(profile="ros2", library="test")
        schemas: dict[int, int] = {}
        channels: dict[int, int] = {}
        for schema, channel, message in make_reader(fi).iter_messages(log_time_order=False):
            if schema.id not in schemas:
                schemas[schema.id] = w.register_schema(schema.name, schema.encoding, schema.data)
            if channel.id not in channels:
                metadata = dict(channel.metadata)
                if channel.topic == topic:
                    metadata["offered_qos_profiles"] = qos_yaml([profile])
                channels[channel.id] = w.register_channel(channel.topic, channel.message_encoding,
                                                          schemas[schema.id], metadata)
            w.add_message(channels[channel.id], message.log_time, message.data, message.publish_time)
        w.finish()


def test_publishes_with_the_recorded_profile_not_the_graph_table(bag, tmp_path):
    """A topic recorded from a best-effort, volatile, depth-5 publisher is replayed with that profile
    (the graph's own table says reliable for it)."""
    from oedipus_ros.nodes.replay_node import ReplayNode

    other = tmp_path / "best_effort.mcap"
    _with_offered_qos(bag, other, ATTITUDE, QosProfileInfo(reliability="best_effort", durability="volatile", depth=5))
    ctx = Context()
    with acquire_domain(from_env=False) as lease:
        rclpy.init(context=ctx, domain_id=lease.domain_id)
        try:
            node = ReplayNode(other, context=ctx)
            q = node.pubs[ATTITUDE].qos_profile
            kept = node.pubs["/aft/magnetometer"].qos_profile
            node.destroy_node()
        finally:
            rclpy.shutdown(context=ctx)
    assert (q.reliability, q.durability, q.depth) == (ReliabilityPolicy.BEST_EFFORT, DurabilityPolicy.VOLATILE, 5)
    with BagReader(other) as r:  # an untouched topic keeps the profile it was recorded with
        (recorded,) = parse_qos_yaml(r.topics()["/aft/magnetometer"].qos_yaml)
    assert (kept.reliability.name.lower(), kept.durability.name.lower(), kept.depth) == (
        recorded.reliability, recorded.durability, recorded.depth)


def test_pause_resume_live_rate_and_refused_rate(bag):
    """Pause through std_srvs/SetBool: nothing is published and /clock holds still while paused;
    the rate parameter changes live, a bad rate is refused with a reason; then every message."""
    from geometry_msgs.msg import QuaternionStamped
    from rcl_interfaces.msg import Parameter as ParameterMsg
    from rcl_interfaces.msg import ParameterType, ParameterValue
    from rcl_interfaces.srv import SetParameters
    from rosgraph_msgs.msg import Clock
    from std_srvs.srv import SetBool

    from oedipus_ros.nodes.replay_node import ReplayNode

    recorded = _recorded(bag, ATTITUDE)
    lease = acquire_domain(from_env=False)
    ctx = Context()
    rclpy.init(context=ctx, domain_id=lease.domain_id)
    replay = ReplayNode(bag, rate=2.0, topics_filter=[ATTITUDE], wait_for_subscribers=1, clock_hz=100.0, context=ctx)
    user = rclpy.create_node("user", context=ctx)
    ex = SingleThreadedExecutor(context=ctx)
    for n in (replay, user):
        ex.add_node(n)
    got: list[bytes] = []
    clock: list[int] = []
    try:
        user.create_subscription(Clock, "/clock", lambda m: clock.append(m.clock.sec * 10**9 + m.clock.nanosec),
                                 QoSProfile(depth=1000))
        pause = user.create_client(SetBool, "/replay_node/pause")
        params = user.create_client(SetParameters, "/replay_node/set_parameters")
        user.create_subscription(QuaternionStamped, ATTITUDE, got.append, QoSProfile(depth=1000), raw=True)
        _spin_until(ex, lambda: len(got) >= 5, "the first attitude messages")

        def call(client, request):  # noqa: ANN001, ANN202
            future = client.call_async(request)
            _spin_until(ex, future.done, f"a response of {client.srv_name}")
            return future.result()

        answer = call(pause, SetBool.Request(data=True))
        assert answer.success and answer.message.startswith("paused at T+")
        published, seen = replay.published, len(clock)
        _spin_until(ex, lambda: len(clock) >= seen + 10, "/clock ticks while paused")
        assert replay.published == published and len(set(clock[-5:])) == 1  # held still

        def set_rate(value: float):  # noqa: ANN202
            v = ParameterValue(type=ParameterType.PARAMETER_DOUBLE, double_value=value)
            return call(params, SetParameters.Request(parameters=[ParameterMsg(name="rate", value=v)])).results[0]

        refused = set_rate(-1.0)
        assert not refused.successful and "rate out of range" in refused.reason
        assert set_rate(500.0).successful and replay.rate == 500.0
        assert call(pause, SetBool.Request(data=False)).message.startswith("playing")
        _spin_until(ex, replay.finished.done, "the end of the replay")
        _spin_until(ex, lambda: len(got) >= len(recorded), "the last attitude messages")
    finally:
        ex.shutdown()
        for n in (replay, user):
            n.destroy_node()
        rclpy.shutdown(context=ctx)
        lease.release()
    assert got == [data for _, data in recorded]
    assert clock == sorted(clock)


def test_start_offset_and_loop(bag):
    from oedipus_ros.nodes.replay_node import replay

    recorded = _recorded(bag, ATTITUDE)
    first = recorded[0][0]
    with acquire_domain(from_env=False) as lease:
        ctx = Context()
        rclpy.init(context=ctx, domain_id=lease.domain_id)
        try:
            once = replay(bag, rate=1e4, topics_filter=[ATTITUDE], start_offset=2.0, context=ctx)
            twice = replay(bag, rate=1e4, topics_filter=[ATTITUDE], loop=1, context=ctx)
        finally:
            rclpy.shutdown(context=ctx)
    assert once.published == sum(1 for t, _ in recorded if t >= first + 2 * 10**9) < len(recorded)
    assert twice.published == 2 * len(recorded)


def test_replay_refuses_a_domain_a_mission_holds(bag, monkeypatch, capsys):
    """A mission's exclusive lease on the domain: the replay exits 2 with one line naming the holder."""
    from oedipus_ros.cli.replay import main

    with acquire_domain(from_env=False) as mission_lease:  # what run_mission holds for its run
        monkeypatch.setenv("ROS_DOMAIN_ID", str(mission_lease.domain_id))
        assert main([str(bag)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and f"ROS_DOMAIN_ID={mission_lease.domain_id} is held by an oedipus_ros run" in err
    assert f"process {os.getpid()}" in err


def test_replay_stops_when_a_flight_clock_runs_on_its_domain(bag):
    """A graph started by hand holds no exclusive lease; its /clock publisher tells the replay."""
    from rosgraph_msgs.msg import Clock

    from oedipus_ros.nodes.replay_node import replay
    from oedipus_ros.errors import ParameterError

    with acquire_domain(from_env=False) as lease:
        ctx = Context()
        rclpy.init(context=ctx, domain_id=lease.domain_id)
        try:
            flight = rclpy.create_node("flight_sequence_node", namespace="/aft", context=ctx)
            flight.create_publisher(Clock, "/clock", 10)
            with pytest.raises(ParameterError, match=r"another /clock publisher \(/aft/flight_sequence_node\)"):
                replay(bag, rate=1.0, topics_filter=[ATTITUDE], context=ctx, wait_for_subscribers=1)
            flight.destroy_node()
        finally:
            rclpy.shutdown(context=ctx)
