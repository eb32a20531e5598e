"""Topic names (from the neutral :mod:`oedipus_ros.graph_names`) and the graph's topic registry with message types."""

from __future__ import annotations

from ..graph_names import CLOCK, DENSE_KEYS, PHASE, RUN, SYNC_NODES, alive_topic, frames, ns_topics, sync_topic

__all__ = ["CLOCK", "PHASE", "RUN", "alive_topic", "DENSE_KEYS", "SYNC_NODES", "ns_topics", "sync_topic", "frames", "graph_topics"]


def graph_topics(ns: str) -> dict[str, tuple[str, "type", object]]:
    """Every topic the graph publishes: topic -> (type name, message class, QoS profile).

    The registry the recorder and replay use (msgs_json/topics/ documents the same set).
    """
    from geometry_msgs.msg import QuaternionStamped, Vector3Stamped
    from rosgraph_msgs.msg import Clock
    from sensor_msgs.msg import JointState, MagneticField
    from std_msgs.msg import Header, String
    from visualization_msgs.msg import MarkerArray

    from . import qos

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

