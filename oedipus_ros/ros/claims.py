"""Input claims: every topic a node of the graph consumes has exactly one publisher, known by its GID.

A consumer claims the one publisher it discovers on each of its inputs
(``Node.get_publishers_info_by_topic`` gives each endpoint's GID, node name and
namespace): nothing is asked of the publisher beyond publishing on the documented
topic with a QoS that matches (reliable; any durability, any depth), so a plain
user node can serve an input in place of a node of the graph. An input is claimed
once the graph shows exactly one publisher on it and the consumer's subscription
has matched it; the node reports itself ready (its announcement, then its sync at
0) only once every input is claimed, and the clock starts only when every
participant is ready (:mod:`oedipus_ros.ros.lockstep`). Claims are then fixed: a
second publisher on a claimed topic (another node beside the claimed one, or a
second node with the claimed node's name) ends the run with one line naming the
topic and both nodes.

The graph is looked at when a subscription's matched count changes (the
``matched`` event) and on a wall-clock (steady) timer, which covers a graph cache
that catches up after the event. Nothing here depends on the pace of the run: a
check only compares the publishers the middleware reports with the claim.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Callable

from rclpy.clock import Clock as RclClock
from rclpy.clock import ClockType
from rclpy.event_handler import SubscriptionEventCallbacks

if TYPE_CHECKING:
    from rclpy.node import Node
    from rclpy.subscription import Subscription

#: wall seconds between two looks at the graph (steady clock): the claims before the start, the
#: intruders after it (the ``matched`` event usually comes first)
CHECK_PERIOD_S = 0.1
#: what rmw reports as the node of an endpoint discovered before the node's name (rmw_dds_common)
UNKNOWN = "_UNKNOWN_"


@dataclass(frozen=True)
class Claim:
    """The publisher claimed on one input: its endpoint GID (hex) and its node's fully qualified name."""

    gid: str
    node: str


def endpoint_node(info: Any) -> str:
    """Fully qualified node name of a ``TopicEndpointInfo``."""
    ns = info.node_namespace.rstrip("/")
    return f"{ns}/{info.node_name}"


def endpoint_gid(info: Any) -> str:
    return bytes(info.endpoint_gid).hex()


class InputClaims:
    """The claims of one node; ``on_complete`` runs once, when every watched input is claimed;
    ``on_fault(reason)`` when an input gets a second publisher (before or after its claim)."""

    def __init__(self, node: "Node", on_complete: Callable[[], None], on_fault: Callable[[str], None]) -> None:
        self._node = node
        self._on_complete = on_complete
        self._on_fault = on_fault
        self._subs: dict[str, "Subscription"] = {}
        self._lookup: dict[str, str] = {}
        self.claims: dict[str, Claim] = {}
        self.completed = False
        self.armed = False  # on_complete only after arm(): the node has created all its inputs
        self._faulted = False
        self._timer = node.create_timer(CHECK_PERIOD_S, self.check, clock=RclClock(clock_type=ClockType.STEADY_TIME))

    def event_callbacks(self, topic: str) -> SubscriptionEventCallbacks:
        """Event callbacks for the subscription of ``topic``: a change of its matched publishers is looked at now."""
        return SubscriptionEventCallbacks(matched=lambda _info: self.check(topic))

    def watch(self, topic: str, subscription: "Subscription", lookup: str | None = None) -> None:
        """Claim the one publisher of ``topic`` (a resolved name: the node's ``subscription`` of it)
        once it is there; ``lookup``: the name the subscription was created with (looked up in the
        graph as the subscription resolves it, so a remap is applied once), default ``topic``."""
        self._subs[topic] = subscription
        self._lookup[topic] = lookup or topic
        if self.completed:  # an input added after the start (the flight node's late joiner): claim as found
            self.completed = False

    def arm(self) -> None:
        """Every input is watched: report completion once all are claimed (now, if they are)."""
        self.armed = True
        self.check()

    @property
    def unclaimed(self) -> list[str]:
        return [t for t in self._subs if t not in self.claims]

    def publisher_of(self, topic: str) -> str:
        """The claimed publisher's node of ``topic`` (or a note that it has none yet), for messages."""
        claim = self.claims.get(topic)
        return claim.node if claim is not None else "an unclaimed publisher"

    def as_dict(self) -> dict[str, dict[str, str]]:
        return {t: {"node": c.node, "gid": c.gid} for t, c in sorted(self.claims.items())}

    def check(self, only: str | None = None) -> None:
        if self._faulted:
            return
        for topic in ([only] if only is not None else list(self._subs)):
            sub = self._subs.get(topic)
            if sub is None:
                continue
            try:
                infos = self._node.get_publishers_info_by_topic(self._lookup[topic])
            except Exception:  # the context is shutting down
                return
            # An endpoint is discovered a moment before its node's name, and one of a participant that
            # was shut down without its DDS participant (yet) deleted may stay nameless: neither is a
            # node's publisher yet; a real one is looked at again once its name is known.
            found = {endpoint_gid(i): endpoint_node(i) for i in infos if UNKNOWN not in endpoint_node(i)}
            claim = self.claims.get(topic)
            if claim is None:
                if len(found) > 1:
                    nodes = " and ".join(sorted(found.values()))
                    self._fault(f"two publishers on {topic}: {nodes}; each input of the graph has exactly one "
                                f"publisher (a node may replace a node of the graph, not join it)")
                    return
                if len(found) == 1 and sub.get_publisher_count() >= 1:
                    gid, node = next(iter(found.items()))
                    self.claims[topic] = Claim(gid, node)
                continue
            others = sorted({n for g, n in found.items() if g != claim.gid})
            if others:
                same = " (a second node with the claimed node's name)" if claim.node in others else ""
                self._fault(f"intruder on {topic}: {', '.join(others)}{same} publishes there beside {claim.node}, "
                            f"the publisher claimed at the start; a node may replace a node of the graph, not join it")
                return
        if self.armed and not self.completed and not self.unclaimed:
            self.completed = True
            self._on_complete()

    def _fault(self, reason: str) -> None:
        self._faulted = True
        self._on_fault(reason)
