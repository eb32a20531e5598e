"""Interoperability: bags written by BagWriter are read by third-party readers alone.

The messages are real ROS messages published through rclpy (DDS) and taken by raw subscriptions
(the bytes a recorder receives), written with BagWriter, then read back with no project code:
(a) ``mcap`` + ``mcap-ros2-support``'s decoder, (b) ``rosbags``' AnyReader on the single file and
on the bag directory (its type store built from the bag's own ros2msg schemas; in the directory
layout it also checks the RIHS01 type hashes), (c) ``rclpy.serialization.deserialize_message``.
Every value must equal what was published, bit for bit for floats (NaN, -0.0, infinities).

Why DDS and not only ``serialize_message``: with rmw_fastrtps, ``rclpy.serialization.serialize_message``
returns a buffer of the *estimated* serialized size, so messages with strings or sequences carry up
to a few trailing junk bytes (JointState: 76 bytes for a 68-byte CDR message). The DDS payload a
subscriber (the recorder) receives is exact. ``rosbags`` rejects the padded form ("CDR message size
mismatch"); mcap-ros2-support and rclpy ignore the tail (``test_serialize_message_bytes``).
"""

from __future__ import annotations

import array
import math
import struct
import time
from pathlib import Path

import pytest
import rclpy
from builtin_interfaces.msg import Time
from geometry_msgs.msg import Quaternion, QuaternionStamped, Vector3, Vector3Stamped
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.serialization import deserialize_message
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState, MagneticField
from std_msgs.msg import Header, String

from oedipus_ros.bag import BagWriter, QosProfileInfo

NAN, INF = float("nan"), float("inf")
T0 = 1_000_000_000  # sim time of the first message, ns
TYPES = {
    "/aft/angular_velocity": ("geometry_msgs/msg/Vector3Stamped", Vector3Stamped),
    "/aft/attitude": ("geometry_msgs/msg/QuaternionStamped", QuaternionStamped),
    "/aft/boom_modes": ("sensor_msgs/msg/JointState", JointState),
    "/aft/magnetometer": ("sensor_msgs/msg/MagneticField", MagneticField),
    "/clock": ("rosgraph_msgs/msg/Clock", Clock),
    "/flight/phase": ("std_msgs/msg/String", String),
    "/aft/sync/payload_node": ("std_msgs/msg/Header", Header),
}
QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1000, reliability=ReliabilityPolicy.RELIABLE,
                 durability=DurabilityPolicy.TRANSIENT_LOCAL)
FLOATS = [0.0, -0.0, 1.5, -2.25e-300, 6.02e23, NAN, INF, -INF, 5e-324, math.pi]


def _stamp(ns: int) -> Time:
    return Time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)


def _messages() -> list[tuple[str, object]]:
    """(topic, message) in publish order, varied values."""
    out: list[tuple[str, object]] = []
    for i in range(40):
        ns = T0 + i * 10_000_000
        f = FLOATS[i % len(FLOATS)]
        h = Header(stamp=_stamp(ns), frame_id=["inertial", "aft/body", "aft/magnetometer", ""][i % 4])
        out.append(("/clock", Clock(clock=_stamp(ns))))
        out.append(("/aft/angular_velocity", Vector3Stamped(header=h, vector=Vector3(x=f, y=-i * 0.1, z=1e6 + i))))
        out.append(("/aft/attitude", QuaternionStamped(
            header=h, quaternion=Quaternion(x=math.sin(i), y=0.0, z=-math.cos(i) * 0.5, w=f if i % 7 else 1.0))))
        n = i % 5  # 0..4 joints, NaN among the values
        out.append(("/aft/boom_modes", JointState(
            header=h, name=[f"boom{k}/mode1/t{1 + k % 2}" for k in range(n)],
            position=[FLOATS[(i + k) % len(FLOATS)] for k in range(n)],
            velocity=[NAN if k == 1 else k * 1e-3 for k in range(n)], effort=[] if i % 2 else [INF] * n)))
        out.append(("/aft/magnetometer", MagneticField(
            header=h, magnetic_field=Vector3(x=5.3e-5 * math.cos(i), y=NAN if i == 3 else -1e-9 * i, z=f),
            magnetic_field_covariance=[FLOATS[(i * k) % len(FLOATS)] for k in range(9)])))
        if i % 10 == 0:
            out.append(("/flight/phase", String(data=["separation", "séparation ✓", "", "end"][i // 10])))
        if i % 3 == 0:
            out.append(("/aft/sync/payload_node", Header(stamp=_stamp(ns), frame_id="")))
    return out


@pytest.fixture(scope="module")
def published() -> list[tuple[str, str, object, bytes]]:
    """Publish every message through DDS and take the serialized payloads with raw subscriptions."""
    ctx = Context()
    rclpy.init(context=ctx)
    node = Node("bag_interop_probe", context=ctx)
    ex = SingleThreadedExecutor(context=ctx)
    ex.add_node(node)
    try:
        raw: dict[str, list[bytes]] = {t: [] for t in TYPES}
        pubs = {}
        for topic, (_, cls) in TYPES.items():
            node.create_subscription(cls, topic, lambda b, t=topic: raw[t].append(b), QOS, raw=True)
            pubs[topic] = node.create_publisher(cls, topic, QOS)
        deadline = time.monotonic() + 60  # generous: DDS matching under load
        while any(p.get_subscription_count() == 0 for p in pubs.values()):
            assert time.monotonic() < deadline, "publishers did not match their subscriptions"
            ex.spin_once(timeout_sec=0.01)
        msgs = _messages()
        for topic, msg in msgs:
            pubs[topic].publish(msg)
        want = {t: sum(1 for tt, _ in msgs if tt == t) for t in TYPES}
        while any(len(raw[t]) < want[t] for t in TYPES):
            assert time.monotonic() < deadline, "not every message arrived"
            ex.spin_once(timeout_sec=0.01)
        taken = {t: iter(v) for t, v in raw.items()}
        return [(topic, TYPES[topic][0], msg, next(taken[topic])) for topic, msg in msgs]
    finally:
        ex.shutdown()
        node.destroy_node()
        rclpy.shutdown(context=ctx)


def _log_time(i: int) -> int:
    return T0 + i * 1_000_000


def _publish_time(msg: object, i: int) -> int:
    stamp = getattr(getattr(msg, "header", None), "stamp", None) or getattr(msg, "clock", None)
    return _log_time(i) if stamp is None else stamp.sec * 1_000_000_000 + stamp.nanosec


def _write(path: Path, published, layout: str) -> Path:
    with BagWriter(path, layout=layout, chunk_size=2048) as w:
        for topic, (type_name, _) in TYPES.items():
            w.add_topic(topic, type_name, qos=QosProfileInfo(durability="transient_local", depth=1000))
        for i, (topic, _, msg, raw) in enumerate(published):
            w.write(topic, raw, log_time_ns=_log_time(i),
                    publish_time_ns=_publish_time(msg, i) if topic != "/flight/phase" else None)
    return w.path


@pytest.fixture(scope="module")
def bags(published, tmp_path_factory) -> dict[str, Path]:
    d = tmp_path_factory.mktemp("interop")
    return {"file": _write(d / "run.mcap", published, "file"), "directory_mcap": _write(d / "run_dir", published,
                                                                                           "directory"),
            "directory": d / "run_dir"}


def _bits(x: float) -> bytes:
    return struct.pack("<d", x)


def same(expected: object, got: object, where: str = "msg") -> None:
    """Field-by-field equality of an rclpy message and a decoded object (floats bit for bit)."""
    if hasattr(expected, "get_fields_and_field_types"):
        for name in expected.get_fields_and_field_types():
            same(getattr(expected, name), getattr(got, name), f"{where}.{name}")
        return
    if isinstance(expected, str):
        assert got == expected, where
        return
    if isinstance(expected, (list, tuple, array.array)) or type(expected).__name__ == "ndarray":
        e, g = list(expected), list(got)
        assert len(e) == len(g), f"{where}: {len(g)} elements, expected {len(e)}"
        for k, (a, b) in enumerate(zip(e, g)):
            same(a, b, f"{where}[{k}]")
        return
    if isinstance(expected, float) or type(expected).__name__.startswith("float"):
        assert _bits(float(got)) == _bits(float(expected)), f"{where}: {got!r} != {expected!r}"
        return
    assert got == expected, f"{where}: {got!r} != {expected!r}"


def test_published_bytes_are_rclpy_cdr(published) -> None:
    assert len(published) > 200
    assert {t for t, *_ in published} == set(TYPES)
    for topic, _, msg, raw in published:
        assert raw[:4] == b"\x00\x01\x00\x00"  # CDR little endian
        same(msg, deserialize_message(raw, type(msg)), topic)


def test_mcap_reader_with_ros2_decoder(published, bags) -> None:
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    for key in ("file", "directory_mcap"):
        with open(bags[key], "rb") as f:
            reader = make_reader(f, decoder_factories=[DecoderFactory()])
            got = list(reader.iter_decoded_messages(log_time_order=True))
            summary = reader.get_summary()
        assert summary is not None and summary.statistics.message_count == len(published)
        assert len(got) == len(published)
        for i, ((schema, channel, message, decoded), (topic, type_name, msg, raw)) in enumerate(zip(got, published)):
            assert (channel.topic, schema.name, channel.message_encoding) == (topic, type_name, "cdr")
            assert message.log_time == _log_time(i)
            assert message.publish_time == (_publish_time(msg, i) if topic != "/flight/phase" else _log_time(i))
            assert message.data == raw
            same(msg, decoded, f"{key}: {topic} #{i}")


@pytest.mark.parametrize("key", ["file", "directory"])
def test_rosbags_anyreader(published, bags, key) -> None:
    from rosbags.highlevel import AnyReader

    with AnyReader([bags[key]]) as reader:
        assert reader.message_count == len(published)
        assert {c.topic: c.msgtype for c in reader.connections} == {t: ty for t, (ty, _) in TYPES.items()}
        if key == "directory":  # metadata.yaml carries the RIHS01 hashes; AnyReader verified them on open
            assert all(c.digest.startswith("RIHS01_") for c in reader.connections)
        got = list(reader.messages())
        assert len(got) == len(published)
        for i, ((conn, timestamp, raw), (topic, _, msg, sent)) in enumerate(zip(got, published)):
            assert conn.topic == topic and timestamp == _log_time(i) and raw == sent
            same(msg, reader.deserialize(raw, conn.msgtype), f"rosbags {key}: {topic} #{i}")


def test_rclpy_deserialize_message(published, bags) -> None:
    from mcap.reader import make_reader

    with open(bags["file"], "rb") as f:
        got = list(make_reader(f).iter_messages(log_time_order=True))
    assert len(got) == len(published)
    for i, ((schema, channel, message), (topic, _, msg, _raw)) in enumerate(zip(got, published)):
        assert channel.topic == topic
        decoded = deserialize_message(message.data, TYPES[channel.topic][1])
        same(msg, decoded, f"rclpy: {topic} #{i}")
        if not any(math.isnan(x) for x in _floats(msg)):
            assert decoded == msg


def _floats(msg: object) -> list[float]:
    out: list[float] = []
    if hasattr(msg, "get_fields_and_field_types"):
        for name in msg.get_fields_and_field_types():
            out += _floats(getattr(msg, name))
    elif isinstance(msg, float):
        out.append(msg)
    elif isinstance(msg, (list, tuple, array.array)) or type(msg).__name__ == "ndarray":
        for x in msg:
            out += _floats(x)
    return out


def test_bag_reader_round_trip(published, bags) -> None:
    """Our own reader gives back the same bytes and times (what replay and analysis rely on)."""
    from oedipus_ros.bag import BagReader

    with BagReader(bags["directory"]) as r:
        got = list(r.messages())
        assert r.complete and r.warnings == []
        assert [(m.topic, m.type_name, m.log_time_ns, m.data) for m in got] == [
            (t, ty, _log_time(i), raw) for i, (t, ty, _, raw) in enumerate(published)]
        counts = {t: i.message_count for t, i in r.topics().items()}
        assert counts == {t: sum(1 for p in published if p[0] == t) for t in TYPES}


def test_serialize_message_bytes(tmp_path) -> None:
    """Bags of ``serialize_message`` output (trailing bytes included) read with mcap and rclpy."""
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory
    from rclpy.serialization import serialize_message

    msgs = [m for _, m in _messages()]
    path = tmp_path / "ser.mcap"
    with BagWriter(path, chunk_size=1024) as w:
        for topic, (type_name, _) in TYPES.items():
            w.add_topic(topic, type_name)
        for i, (topic, msg) in enumerate(_messages()):
            w.write(topic, serialize_message(msg), log_time_ns=_log_time(i))
    with open(path, "rb") as f:
        got = list(make_reader(f, decoder_factories=[DecoderFactory()]).iter_decoded_messages(log_time_order=True))
    assert len(got) == len(msgs)
    for (_, channel, message, decoded), msg in zip(got, msgs):
        same(msg, decoded, channel.topic)
        same(msg, deserialize_message(message.data, type(msg)), channel.topic)
