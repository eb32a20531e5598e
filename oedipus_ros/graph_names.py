"""Names and numbers that the ROS shell and the ROS-free side share (imports nothing of either).

* Topic names, relative to a node's namespace (``attitude``, ``tether/force``; the graph runs a
  payload under ``/aft`` or ``/forward``, documented in ``msgs_json/``), the sync topics of the
  lock-step protocol and the frame ids. The few global topics (/clock, /flight/*) are absolute.
* The time base: simulated time as integer nanoseconds of flight time T (s after launch), so
  T+450 s reads as 450 s in every tool; stamps on an integer-nanosecond grid compare exactly.
* The exit codes of every command (``oedipus-*``) and node.

:mod:`oedipus_ros.ros.topics` and :mod:`oedipus_ros.ros.timebase` re-export these for the shell;
:mod:`oedipus_ros.analysis` reads bags with them without importing ``ros``.
"""

from __future__ import annotations

__all__ = [
    "CLOCK", "PHASE", "RUN", "PARTICIPANTS", "RELATIVE_TOPICS", "ns_topics", "join_name", "parent_namespace",
    "sibling_namespace", "participant_name", "relative_sync_topic", "relative_alive_topic", "POSITION",
    "FORCE_PROFILE", "TETHER_RELATIVE_TOPICS", "ENERGY_BUDGET", "sync_topic", "alive_topic", "frames", "SYNC_NODES", "DENSE_KEYS",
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


#: Short key -> the data topic's name relative to the payload node's namespace (``attitude`` under
#: /aft is /aft/attitude). Every node creates its topics with these relative names, so ``__ns``,
#: relative remaps (``-r attitude:=/x``) and launch namespaces compose.
RELATIVE_TOPICS = {
    "tether_force": "tether/force",
    "attitude": "attitude",
    "angular_velocity": "angular_velocity",
    "angular_momentum": "angular_momentum",
    "boom_modes": "boom_modes",
    "energy": "energy",
    "magnetometer": "magnetometer",
    "coning_measured": "coning/measured",
    "coning_window": "coning/window",
    "coning_true": "coning/true",
    "markers": "markers",
}


def join_name(ns: str, relative: str) -> str:
    """The absolute name of ``relative`` under the namespace ``ns`` (``''`` or ``'/'``: the root)."""
    return "/" + "/".join(p for p in (ns.strip("/"), relative.strip("/")) if p)


def parent_namespace(ns: str) -> str:
    """The namespace that holds ``ns`` (``/outer`` for ``/outer/aft``; ``/`` for ``/aft``)."""
    return "/" + ns.strip("/").rpartition("/")[0]


def sibling_namespace(ns: str, name: str) -> str:
    """The namespace ``name`` beside ``ns`` (same parent): ``/outer/forward`` beside ``/outer/aft``.

    The coupled graph's namespaces (:data:`COUPLED_NAMESPACES`, :data:`TETHER_NS`, :data:`FLIGHT_NS`)
    are siblings: a node that uses another one's topics finds them there, so the whole graph moves
    together under an outer namespace.
    """
    return join_name(parent_namespace(ns), name)


def ns_topics(ns: str) -> dict[str, str]:
    """Short key -> full topic name of the data topics of payload namespace ``ns`` (no remapping)."""
    return {key: join_name(ns, rel) for key, rel in RELATIVE_TOPICS.items()}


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


#: Coupled run, relative to a payload namespace: the payload's mass centre in the falling frame
#: (geometry_msgs/PointStamped, m) and the line's force profile on it over one lock-step
#: (trajectory_msgs/JointTrajectory).
POSITION = "position"
FORCE_PROFILE = "tether/force_profile"
#: Coupled run, relative to the tether namespace: the line state and the whole system's energy
#: bookkeeping (sensor_msgs/JointState: name = the terms, position = J, velocity = its rate W).
TETHER_RELATIVE_TOPICS = {"spool": "spool", "line": "line", "direction": "direction"}
ENERGY_BUDGET = "energy_budget"


def position_topic(ns: str) -> str:
    """Coupled run: payload ``ns``'s mass centre in the falling frame (geometry_msgs/PointStamped, m)."""
    return join_name(ns, POSITION)


def profile_topic(ns: str) -> str:
    """Coupled run: the line's force profile on payload ``ns`` over one lock-step (trajectory_msgs/JointTrajectory)."""
    return join_name(ns, FORCE_PROFILE)


def tether_topics(ns: str = TETHER_NS) -> dict[str, str]:
    """Coupled run: the tether node's line-state topics under its namespace ``ns`` (short key -> topic)."""
    return {key: join_name(ns, rel) for key, rel in TETHER_RELATIVE_TOPICS.items()}


def energy_topic(ns: str = TETHER_NS) -> str:
    """Coupled run: the tether node's energy bookkeeping of the whole system, one sample per lock-step
    boundary (sensor_msgs/JointState: name = the terms, position = J, velocity = its rate W)."""
    return join_name(ns, ENERGY_BUDGET)


def split_participant(name: str, default_ns: str) -> tuple[str, str]:
    """``'<ns>/<node>'`` -> (ns, node); a bare ``'<node>'`` is under ``default_ns``."""
    ns, _, node = name.strip("/").rpartition("/")
    return (ns or default_ns.strip("/")), node


def participant_name(entry: str, ns: str) -> str:
    """The fully qualified node name of a participant entry given to the flight-sequence node under
    ``ns``: ``/<a>/<node>`` as it is, ``<node>`` in ``ns``, ``<a>/<node>`` in the namespace ``<a>``
    beside ``ns`` (the coupled graph's ``tether/tether_node`` seen from ``/flight``)."""
    if entry.startswith("/"):
        return "/" + entry.strip("/")
    sub, _, node = entry.strip("/").rpartition("/")
    return join_name(sibling_namespace(ns, sub) if sub else ns, node)


def relative_sync_topic(node: str) -> str:
    """``sync/<node>``: a participant's lock-step acknowledgement, relative to its namespace."""
    return f"sync/{node}"


def relative_alive_topic(node: str) -> str:
    """``alive/<node>``: a node's liveliness topic, relative to its namespace."""
    return f"alive/{node}"


def sync_topic(ns: str, node: str) -> str:
    """Lock-step acknowledgement of ``node``: std_msgs/Header, stamp = sim time it has completed."""
    return join_name(ns, relative_sync_topic(node))


def alive_topic(ns: str, node: str) -> str:
    """Liveliness of ``node`` (std_msgs/Header, frame_id = node name; QoS ``ros.qos.alive``). Not recorded."""
    return join_name(ns, relative_alive_topic(node))


def is_internal_topic(topic: str) -> bool:
    """True for the graph's own coordination traffic, not data: everything under ``/flight/`` (the
    phase, the run's liveliness), and each node's ``<ns>/sync/<node>`` and ``<ns>/alive/<node>``.
    A replay leaves these out by default: re-injected into a live domain they would steer its graph."""
    parts = topic.strip("/").split("/")
    return parts[0] == FLIGHT_NS or "sync" in parts[:-1] or "alive" in parts[:-1]


def frames(ns: str) -> dict[str, str]:
    """Frame ids: the inertial frame N, the body frame B and the magnetometer frame of ``ns`` (the
    namespace without its leading slash as the prefix, ``aft/body``; at the root: ``body``)."""
    n = ns.strip("/")
    prefix = f"{n}/" if n else ""
    return {"inertial": "inertial", "body": f"{prefix}body", "magnetometer": f"{prefix}magnetometer"}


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
