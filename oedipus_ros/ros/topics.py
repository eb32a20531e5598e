"""Topic names (from the neutral :mod:`oedipus_ros.graph_names`) and the graph's topic registry with message types."""

from __future__ import annotations

from geometry_msgs.msg import PointStamped, QuaternionStamped, Vector3Stamped
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState, MagneticField
from std_msgs.msg import Header, String
from trajectory_msgs.msg import JointTrajectory
from visualization_msgs.msg import MarkerArray

from . import qos
from ..graph_names import (alive_topic, CLOCK, PARTICIPANTS, COUPLED_NAMESPACES, COUPLED_PARTICIPANTS, DENSE_KEYS,
                           ENERGY_BUDGET, energy_topic, FLIGHT_NS, FORCE_PROFILE, frames, join_name, ns_topics, parent_namespace,
                           participant_name, PHASE, POSITION, position_topic, profile_topic, RELATIVE_TOPICS,
                           relative_alive_topic, relative_sync_topic, RUN, sibling_namespace, split_participant,
                           SYNC_NODES, sync_topic, TETHER_NS, TETHER_RELATIVE_TOPICS, tether_topics)


def graph_topics(ns: str) -> dict[str, tuple[str, "type", object]]:
    """Every topic the graph publishes: topic -> (type name, message class, QoS profile).

    The registry the recorder and replay use (msgs_json/topics/ documents the same set).
    """
    t = ns_topics(ns)
    v3 = ("geometry_msgs/msg/Vector3Stamped", Vector3Stamped, qos.DATA)
    out: dict[str, tuple[str, type, object]] = {
        CLOCK: ("rosgraph_msgs/msg/Clock", Clock, qos.CLOCK),
        PHASE: ("std_msgs/msg/String", String, qos.PHASE),
        t["tether_force"]: v3,
        t["attitude"]: ("geometry_msgs/msg/QuaternionStamped", QuaternionStamped, qos.DATA),
        t["angular_velocity"]: v3,
        t["angular_momentum"]: v3,
        t["boom_modes"]: ("sensor_msgs/msg/JointState", JointState, qos.DATA),
        t["energy"]: v3,
        t["magnetometer"]: ("sensor_msgs/msg/MagneticField", MagneticField, qos.DATA),
        t["coning_measured"]: v3,
        t["coning_window"]: v3,
        t["coning_true"]: v3,
        t["markers"]: ("visualization_msgs/msg/MarkerArray", MarkerArray, qos.DATA),
    }
    for node in SYNC_NODES:
        out[sync_topic(ns, node)] = ("std_msgs/msg/Header", Header, qos.LATCHED)
    return out



def coupled_graph_topics(participants: "tuple[str, ...] | list[str]" = COUPLED_PARTICIPANTS, parent: str = "/"
                         ) -> dict[str, tuple[str, "type", object]]:
    """Every topic of a coupled run (both payload namespaces, the force profiles, the line state)
    whose namespaces sit under ``parent``."""
    out: dict[str, tuple[str, type, object]] = {}
    for ns in (join_name(parent, n) for n in COUPLED_NAMESPACES):
        for topic, entry in graph_topics(ns).items():
            if topic == ns_topics(ns)["tether_force"] or "/sync/" in topic:
                continue  # the coupled graph hands force profiles instead; sync topics below
            out[topic] = entry
        out[profile_topic(ns)] = ("trajectory_msgs/msg/JointTrajectory", JointTrajectory, qos.DATA)
        out[position_topic(ns)] = ("geometry_msgs/msg/PointStamped", PointStamped, qos.DATA)
    tether_ns = join_name(parent, TETHER_NS)
    t = tether_topics(tether_ns)
    out[t["spool"]] = ("sensor_msgs/msg/JointState", JointState, qos.DATA)
    out[t["line"]] = ("geometry_msgs/msg/Vector3Stamped", Vector3Stamped, qos.DATA)
    out[t["direction"]] = ("geometry_msgs/msg/Vector3Stamped", Vector3Stamped, qos.DATA)
    out[energy_topic(tether_ns)] = ("sensor_msgs/msg/JointState", JointState, qos.DATA)
    flight_ns = join_name(parent, FLIGHT_NS)
    for name in participants:
        ns, _, node = participant_name(name, flight_ns).rpartition("/")
        out[sync_topic(ns, node)] = ("std_msgs/msg/Header", Header, qos.LATCHED)
    return out


def coupled_dense_topics(parent: str = "/") -> list[str]:
    """Topics of a coupled run (namespaces under ``parent``) with a sample at every lock-step boundary."""
    t = tether_topics(join_name(parent, TETHER_NS))
    return ([ns_topics(join_name(parent, ns))[k] for ns in COUPLED_NAMESPACES for k in DENSE_KEYS]
            + [t["spool"], t["line"], t["direction"]])
