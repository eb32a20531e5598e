"""Test helper: a node that records the serialized payload of every graph topic."""

from __future__ import annotations

from collections import defaultdict

from geometry_msgs.msg import QuaternionStamped, Vector3Stamped
from rclpy.node import Node
from sensor_msgs.msg import JointState, MagneticField

from oedipus_ros.ros import qos, topics

TYPES = {
    "tether_force": Vector3Stamped, "attitude": QuaternionStamped, "angular_velocity": Vector3Stamped,
    "angular_momentum": Vector3Stamped, "boom_modes": JointState, "energy": Vector3Stamped,
    "magnetometer": MagneticField, "coning_measured": Vector3Stamped, "coning_window": Vector3Stamped,
    "coning_true": Vector3Stamped,
}


class Probe(Node):
    def __init__(self, ns: str, **kwargs) -> None:
        super().__init__("probe", **kwargs)
        self.raw: dict[str, list[bytes]] = defaultdict(list)
        for key, topic in topics.ns_topics(ns.strip("/")).items():
            self.create_subscription(TYPES[key], topic, lambda m, k=key: self.raw[k].append(m), qos.DATA, raw=True)


def probe_factory(store: list):
    def make(ctx, params, ns):
        p = Probe(ns, context=ctx)
        store.append(p)
        return [p]

    return make
