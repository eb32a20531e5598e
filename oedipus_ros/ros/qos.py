"""QoS profiles of the graph, by REP 2003's conventions.

* Data (every payload, magnetometer, coning, marker and tether topic) is published
  RELIABLE + VOLATILE with a deep keep-last history (:data:`DATA`): a reliable writer
  matches every subscriber, reliable or best-effort (sensor-data QoS), and a late
  ``ros2 topic echo`` gets the live samples, not a backlog. The depth bounds what a
  slow reader may lag: the lock-step keeps at most one step's worth (graph.step x
  the telemetry rate, 10 samples by default) in flight, far below it.
* Lock-step inputs are subscribed RELIABLE + VOLATILE (:data:`INPUT`): a lost sample
  would stall the graph, and nothing more is asked, so a default-QoS publisher (a
  user's node in place of a node of the graph) always matches. A volatile reader
  gets only what is written after it matched: the readiness handshake
  (:mod:`oedipus_ros.ros.claims`) holds the clock until every input is matched and
  claimed, and nothing is published on the inputs before the first /clock.
* Latched state is TRANSIENT_LOCAL with depth 1 (:data:`LATCHED`): the flight phase,
  each participant's announcement and sync (its progress), so a late node sees the latest.
* /clock is reliable and volatile (:data:`CLOCK`): it matches rclpy's and rclcpp's
  best-effort clock subscriptions as well as default ones.
* Liveliness topics (:func:`alive`) carry DDS automatic liveliness with a lease: the
  middleware asserts it from its own threads, so a node busy in a long step stays alive,
  and a killed process is noticed one lease after its last assertion.

msgs_json/topics/*.json documents each topic's QoS; a test holds the code to it.
"""

from __future__ import annotations

from rclpy.duration import Duration
from rclpy.qos import DurabilityPolicy, HistoryPolicy, LivelinessPolicy, QoSProfile, ReliabilityPolicy

DATA = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1000, reliability=ReliabilityPolicy.RELIABLE,
                  durability=DurabilityPolicy.VOLATILE)
INPUT = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1000, reliability=ReliabilityPolicy.RELIABLE,
                   durability=DurabilityPolicy.VOLATILE)
LATCHED = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1, reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL)
PHASE = LATCHED
#: A subscription to latched state with many publishers (/flight/phase, /flight/participants): the
#: reader's history is per topic, not per writer, so depth 1 would keep one writer's sample of a burst.
LATCHED_READER = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=100, reliability=ReliabilityPolicy.RELIABLE,
                            durability=DurabilityPolicy.TRANSIENT_LOCAL)
CLOCK = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=100, reliability=ReliabilityPolicy.RELIABLE,
                   durability=DurabilityPolicy.VOLATILE)


def alive(lease_s: float) -> QoSProfile:
    """A node's liveliness topic: automatic liveliness with a lease of ``lease_s`` (s), latched.

    Publisher and subscriber use the same lease (``graph.participant_timeout_s``): an offered
    lease longer than the requested one would not match.
    """
    sec = int(lease_s)
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1, reliability=ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.TRANSIENT_LOCAL, liveliness=LivelinessPolicy.AUTOMATIC,
                      liveliness_lease_duration=Duration(seconds=sec, nanoseconds=int(round((lease_s - sec) * 1e9))))
