"""Names and numbers that the ROS shell and the ROS-free side share (imports nothing of either).

* Topic names (one payload namespace per run: ``/aft`` or ``/forward``; documented in
  ``msgs_json/``), the sync topics of the lock-step protocol and the frame ids.
* The time base: simulated time as integer nanoseconds of flight time T (s after launch), so
  T+450 s reads as 450 s in every tool; stamps on an integer-nanosecond grid compare exactly.
* The exit codes of every command (``oedipus-*``) and node.

:mod:`oedipus_ros.ros.topics` and :mod:`oedipus_ros.ros.timebase` re-export these for the shell;
:mod:`oedipus_ros.analysis` reads bags with them without importing ``ros``.
"""

from __future__ import annotations

__all__ = [
    "CLOCK", "PHASE", "RUN", "PARTICIPANTS", "ns_topics", "sync_topic", "alive_topic", "frames", "SYNC_NODES", "DENSE_KEYS",
    "NS", "to_ns", "COUPLED_NAMESPACES", "TETHER_NS", "FLIGHT_NS", "COUPLED_PARTICIPANTS", "profile_topic", "position_topic",
    "tether_topics", "energy_topic", "split_participant", "is_internal_topic",
    "EXIT_OK", "EXIT_INPUT", "EXIT_FAILED", "EXIT_NOT_CONVERGED", "EXIT_INTERRUPTED",
]

# --- topics and frames -------------------------------------------------------------------------

CLOCK = "/clock"
PHASE = "/flight/phase"
#: The flight-sequence node's liveliness topic (std_msgs/Header, frame_id = its flight run id).
RUN = "/flight/run"
#: The readiness handshake: each participant's announcement (std_msgs/String, JSON: its name, role,
#: sync topic, whether it is ready and the publishers it claimed), latched per publisher.
PARTICIPANTS = "/flight/participants"

#: Nodes that acknowledge each lock step on :func:`sync_topic` (visualization_node: when viz.enabled).
SYNC_NODES = ("tether_node", "payload_node", "magnetometer_node", "coning_node", "visualization_node")

#: Data topics with a sample at every lock-step boundary (a recorder's progress is their minimum).
DENSE_KEYS = ("attitude", "angular_velocity", "angular_momentum", "boom_modes", "energy", "magnetometer",
              "coning_measured", "coning_true")


def ns_topics(ns: str) -> dict[str, str]:
    """Short key -> full topic name of the data topics of payload namespace ``ns``."""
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


# --- the coupled graph (coupled_flight: both payloads at once) ----------------------------------

#: Payload namespaces of a coupled run (each with payload, magnetometer and coning nodes).
COUPLED_NAMESPACES = ("aft", "forward")
#: Namespace of the one coupled tether node (its line-state topics and its sync/alive topics).
TETHER_NS = "tether"
#: Namespace of the flight-sequence node (and the recorder) in a coupled run.
FLIGHT_NS = "flight"
#: Lock-step participants of a coupled run, as ``<ns>/<node>``.
COUPLED_PARTICIPANTS = (f"{TETHER_NS}/tether_node",
                        *(f"{ns}/{node}" for ns in COUPLED_NAMESPACES
                          for node in ("payload_node", "magnetometer_node", "coning_node")))


def position_topic(ns: str) -> str:
    """Coupled run: payload ``ns``'s mass centre in the falling frame (geometry_msgs/PointStamped, m)."""
    return f"/{ns.strip('/')}/position"


def profile_topic(ns: str) -> str:
    """Coupled run: the line's force profile on payload ``ns`` over one lock-step (trajectory_msgs/JointTrajectory)."""
    return f"/{ns.strip('/')}/tether/force_profile"


def tether_topics() -> dict[str, str]:
    """Coupled run: the tether node's line-state topics (short key -> topic)."""
    return {"spool": f"/{TETHER_NS}/spool", "line": f"/{TETHER_NS}/line", "direction": f"/{TETHER_NS}/direction"}


def energy_topic() -> str:
    """Coupled run: the tether node's energy bookkeeping of the whole system, one sample per lock-step
    boundary (sensor_msgs/JointState: name = the terms, position = J, velocity = its rate W)."""
    return f"/{TETHER_NS}/energy_budget"


def split_participant(name: str, default_ns: str) -> tuple[str, str]:
    """``'<ns>/<node>'`` -> (ns, node); a bare ``'<node>'`` is under ``default_ns``."""
    ns, _, node = name.strip("/").rpartition("/")
    return (ns or default_ns.strip("/")), node


def sync_topic(ns: str, node: str) -> str:
    """Lock-step acknowledgement of ``node``: std_msgs/Header, stamp = sim time it has completed."""
    return f"/{ns.strip('/')}/sync/{node}"


def alive_topic(ns: str, node: str) -> str:
    """Liveliness of ``node`` (std_msgs/Header, frame_id = node name; QoS ``ros.qos.alive``). Not recorded."""
    return f"/{ns.strip('/')}/alive/{node}"


def is_internal_topic(topic: str) -> bool:
    """True for the graph's own coordination traffic, not data: everything under ``/flight/`` (the
    phase, the run's liveliness), and each node's ``<ns>/sync/<node>`` and ``<ns>/alive/<node>``.
    A replay leaves these out by default: re-injected into a live domain they would steer its graph."""
    parts = topic.strip("/").split("/")
    return parts[0] == FLIGHT_NS or "sync" in parts[:-1] or "alive" in parts[:-1]


def frames(ns: str) -> dict[str, str]:
    """Frame ids: the inertial frame N, the body frame B and the magnetometer frame of ``ns``."""
    n = ns.strip("/")
    return {"inertial": "inertial", "body": f"{n}/body", "magnetometer": f"{n}/magnetometer"}


# --- time base ---------------------------------------------------------------------------------

#: Nanoseconds per second.
NS = 1_000_000_000


def to_ns(seconds: float) -> int:
    """Flight time in s -> integer ns (rounded to the nearest ns)."""
    return int(round(seconds * NS))


# --- exit codes (declared once; every command maps exceptions to them via cli/_entry.py) -------

EXIT_OK = 0
#: Bad input: a key, file, option or parameter outside what is allowed (the message names it).
EXIT_INPUT = 2
#: A run failed: integration failure, a failed node or case, a worker that died.
EXIT_FAILED = 3
#: An optimiser stopped without converging (oedipus-fit).
EXIT_NOT_CONVERGED = 4
#: Interrupted by Ctrl-C / SIGINT (128 + 2, the shell convention).
EXIT_INTERRUPTED = 130
