"""Test helper: a node that records the serialized payload of every graph topic."""

from __future__ import annotations

import struct
from collections import defaultdict

from geometry_msgs.msg import QuaternionStamped, Vector3Stamped
from rclpy.node import Node
from sensor_msgs.msg import JointState, MagneticField
from visualization_msgs.msg import MarkerArray

from oedipus_ros.ros import qos, topics
from oedipus_ros.ros.claims import InputClaims
from oedipus_ros.ros.lockstep import SyncPublisher

TYPES = {
    "tether_force": Vector3Stamped, "attitude": QuaternionStamped, "angular_velocity": Vector3Stamped,
    "angular_momentum": Vector3Stamped, "boom_modes": JointState, "energy": Vector3Stamped,
    "magnetometer": MagneticField, "coning_measured": Vector3Stamped, "coning_window": Vector3Stamped,
    "coning_true": Vector3Stamped, "markers": MarkerArray,
}


#: Topics with a sample at every lock-step boundary (the probe's progress is their minimum).
DENSE = ("attitude", "angular_velocity", "angular_momentum", "boom_modes", "energy", "magnetometer",
         "coning_measured", "coning_true")


def stamp_ns(raw: bytes) -> int:
    """Header stamp of a CDR-serialized message that starts with std_msgs/Header."""
    sec, nsec = struct.unpack_from("<iI", raw, 4)
    return sec * 1_000_000_000 + nsec


class Probe(Node):
    """Records raw payloads. As a lock-step participant (``participant=True``) it also
    publishes its progress, so the run cannot end before it has everything.

    ``needs``: sparse topics (keys of :data:`TYPES`) the probe must have heard at least once
    before it reports any progress. As a participant it announces itself and is ready once every
    topic it needs has its publisher matched (the readiness handshake): the data are volatile, so
    nothing published after the start can miss it, whatever the discovery order.
    """

    def __init__(self, ns: str, *, participant: bool = False, needs: tuple[str, ...] = (), **kwargs) -> None:
        super().__init__("probe", **kwargs)
        self.raw: dict[str, list[bytes]] = defaultdict(list)
        self._required = DENSE + tuple(k for k in needs if k not in DENSE)
        self.sync = SyncPublisher(self, ns.strip("/"), role="probe") if participant else None
        claims = None
        if participant:  # ready (announced, sync 0) once the topics it needs have their publisher matched
            claims = InputClaims(self, on_complete=lambda: self.sync.ready(claims.as_dict()),
                                 on_fault=lambda reason: self.get_logger().error(reason))
        for key, topic in topics.ns_topics(ns.strip("/")).items():
            kwargs = {"event_callbacks": claims.event_callbacks(topic)} if claims and key in self._required else {}
            sub = self.create_subscription(TYPES[key], topic, lambda m, k=key: self._on(k, m), qos.INPUT, raw=True,
                                           **kwargs)
            if kwargs:
                claims.watch(topic, sub)
        if claims is not None:
            claims.arm()

    def _on(self, key: str, raw: bytes) -> None:
        self.raw[key].append(raw)
        if self.sync is not None and key in self._required and all(self.raw.get(k) for k in self._required):
            self.sync.done(min(stamp_ns(self.raw[k][-1]) for k in DENSE))


def probe_factory(store: list, *, participant: bool = False):
    def make(ctx, params, ns):
        p = Probe(ns, participant=participant, context=ctx)
        store.append(p)
        return [p]

    return make
