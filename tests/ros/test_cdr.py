"""oedipus_ros.cdr against the bytes a typed rclpy publish puts on the wire (rmw_fastrtps).

Each layout is published both ways in one process, the typed message and the packed bytes,
and received raw: the two byte strings must be equal, for frame names of every length
modulo 8 (the string's padding), zero and non-zero sequence lengths, and random values.
"""

from __future__ import annotations

import time

import numpy as np
import pytest
import rclpy
from builtin_interfaces.msg import Time
from geometry_msgs.msg import Quaternion, QuaternionStamped, Vector3, Vector3Stamped
from rclpy.context import Context
from rclpy.experimental.events_executor import EventsExecutor
from rclpy.qos import DurabilityPolicy, QoSProfile
from rclpy.serialization import deserialize_message
from rclpy.signals import SignalHandlerOptions
from sensor_msgs.msg import JointState, MagneticField
from std_msgs.msg import Header

from oedipus_ros import cdr

FRAMES = ["", "a", "ab", "abc", "aft/body", "aft/inertial", "aft/magnetometer", "x" * 13, "x" * 14, "x" * 15]


@pytest.fixture(scope="module")
def wire():
    """send(type, typed_message, packed_bytes) -> (bytes received for the typed one, for the packed one)."""
    ctx = Context()
    rclpy.init(context=ctx, signal_handler_options=SignalHandlerOptions.NO)
    node = rclpy.create_node("cdr_probe", context=ctx)
    ex = EventsExecutor(context=ctx)
    ex.add_node(node)
    pubs, got = {}, {}

    def send(cls, msg, packed):
        if cls not in pubs:
            topic = f"/cdr_{cls.__name__.lower()}"
            # CDR leaves padding bytes unspecified: with a volatile writer Fast DDS reuses its payload
            # buffers and rclpy's typed serialization keeps an earlier sample's padding (seen here: b'C'
            # in a padding byte), so the byte comparison uses a transient-local writer, whose kept
            # samples each have a buffer of their own (zero-filled), as the graph's writers had before.
            kept = QoSProfile(depth=5000, durability=DurabilityPolicy.TRANSIENT_LOCAL)  # more than the test sends
            pubs[cls] = node.create_publisher(cls, topic, kept)
            got[cls] = []
            node.create_subscription(cls, topic, got[cls].append, kept, raw=True)
            deadline = time.monotonic() + 60  # generous: DDS matching under load
            while pubs[cls].get_subscription_count() < 1 and time.monotonic() < deadline:
                ex.spin_once(timeout_sec=0.05)
        got[cls].clear()
        pubs[cls].publish(msg)
        pubs[cls].publish(packed)
        deadline = time.monotonic() + 60  # generous: DDS matching under load
        while len(got[cls]) < 2 and time.monotonic() < deadline:
            ex.spin_once(timeout_sec=0.05)
        assert len(got[cls]) == 2
        return got[cls][0], got[cls][1]

    yield send
    ex.shutdown()
    node.destroy_node()
    rclpy.shutdown(context=ctx)


def _header(t_ns: int, frame: str) -> Header:
    return Header(stamp=Time(sec=t_ns // 10**9, nanosec=t_ns % 10**9), frame_id=frame)


rng = np.random.default_rng(7)


@pytest.mark.parametrize("frame", FRAMES)
def test_vector3_quaternion_magnetic_field_and_header(wire, frame):
    t_ns = int(rng.integers(0, 2000 * 10**9))
    v = rng.normal(size=3)
    typed, packed = wire(Vector3Stamped, Vector3Stamped(header=_header(t_ns, frame), vector=Vector3(x=v[0], y=v[1], z=v[2])),
                         cdr.StampedLayout(frame, 3).pack(t_ns, v.tolist()))
    assert typed == packed
    assert cdr.unpack_stamped(packed, 3) == (t_ns, tuple(v.tolist()))
    q = rng.normal(size=4)
    typed, packed = wire(QuaternionStamped, QuaternionStamped(header=_header(t_ns, frame), quaternion=Quaternion(
        x=q[0], y=q[1], z=q[2], w=q[3])), cdr.StampedLayout(frame, 4).pack(t_ns, q.tolist()))
    assert typed == packed
    assert cdr.unpack_stamped(packed, 4) == (t_ns, tuple(q.tolist()))
    cov = rng.normal(size=9).tolist()
    typed, packed = wire(MagneticField, MagneticField(header=_header(t_ns, frame), magnetic_field=Vector3(
        x=v[0], y=v[1], z=v[2]), magnetic_field_covariance=cov), cdr.StampedLayout(frame, 12).pack(t_ns, [*v.tolist(), *cov]))
    assert typed == packed
    assert cdr.unpack_stamped(packed, 3) == (t_ns, tuple(v.tolist()))
    typed, packed = wire(Header, _header(t_ns, frame), cdr.HeaderLayout(frame).pack(t_ns))
    assert typed == packed
    assert cdr.stamp_ns(packed) == t_ns


@pytest.mark.parametrize("n", [0, 1, 3, 6])
@pytest.mark.parametrize("frame", ["aft/body", "abc", "x" * 14])
def test_joint_state(wire, frame, n):
    names = [f"boom{k}_mode{'x' * k}" for k in range(n)]
    t_ns = int(rng.integers(0, 2000 * 10**9))
    q, v = rng.normal(size=n), rng.normal(size=n)
    typed, packed = wire(JointState, JointState(header=_header(t_ns, frame), name=names, position=q.tolist(),
                                                velocity=v.tolist(), effort=[]),
                         cdr.JointStateLayout(frame, names, n, n).pack(t_ns, q.tolist(), v.tolist()))
    assert typed == packed
    m = deserialize_message(packed, JointState)
    assert list(m.name) == names and list(m.position) == q.tolist() and list(m.velocity) == v.tolist()
