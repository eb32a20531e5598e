"""QoS profiles of the graph.

Data topics are reliable with a deep history: the lock-step protocol bounds the
messages in flight to one step's worth, so nothing is ever dropped. They are
transient-local too, so a subscriber whose discovery completes after the first
samples were written still receives them (no start-up race in any process
layout). Sync and phase topics are transient-local so a late node sees them.
Liveliness topics (:func:`alive`) carry DDS automatic liveliness with a lease:
the middleware asserts it from its own threads, so a node busy in a long step
stays alive, and a killed process is noticed one lease after its last assertion.
"""

from __future__ import annotations

from rclpy.duration import Duration
from rclpy.qos import DurabilityPolicy, HistoryPolicy, LivelinessPolicy, QoSProfile, ReliabilityPolicy

DATA = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1000, reliability=ReliabilityPolicy.RELIABLE,
                  durability=DurabilityPolicy.TRANSIENT_LOCAL)
LATCHED = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1, reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL)
PHASE = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=20, reliability=ReliabilityPolicy.RELIABLE,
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
