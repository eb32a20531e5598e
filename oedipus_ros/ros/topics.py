"""Topic names (one payload namespace per run: /aft or /forward). Documented in msgs_json/."""

from __future__ import annotations

CLOCK = "/clock"
PHASE = "/flight/phase"


def ns_topics(ns: str) -> dict[str, str]:
    n = "/" + ns.strip("/")
    return {
        "tether_force": f"{n}/tether/force",
        "attitude": f"{n}/attitude",
        "angular_velocity": f"{n}/angular_velocity",
        "angular_momentum": f"{n}/angular_momentum",
        "boom_modes": f"{n}/boom_modes",
        "energy": f"{n}/energy",
        "magnetometer": f"{n}/magnetometer",
        "coning_measured": f"{n}/coning/measured",
        "coning_window": f"{n}/coning/window",
        "coning_true": f"{n}/coning/true",
        "markers": f"{n}/markers",
    }


def sync_topic(ns: str, node: str) -> str:
    """Lock-step acknowledgement of ``node``: std_msgs/Header, stamp = sim time it has completed."""
    return f"/{ns.strip('/')}/sync/{node}"


def frames(ns: str) -> dict[str, str]:
    n = ns.strip("/")
    return {"inertial": "inertial", "body": f"{n}/body", "magnetometer": f"{n}/magnetometer"}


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
    for node in ("tether_node", "payload_node", "magnetometer_node", "coning_node", "visualization_node"):
        out[sync_topic(ns, node)] = ("std_msgs/msg/Header", Header, qos.LATCHED)
    return out


#: Data topics with a sample at every lock-step boundary (a recorder's progress is their minimum).
DENSE_KEYS = ("attitude", "angular_velocity", "angular_momentum", "boom_modes", "energy", "magnetometer",
              "coning_measured", "coning_true")
