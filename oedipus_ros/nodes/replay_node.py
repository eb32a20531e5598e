"""replay_node: republishes a recorded bag with its original timing and /clock, like ``ros2 bag play``.

Messages go out in log-time order, as the CDR bytes recorded (bit-identical
payloads), when the replay clock reaches their log time; /clock is published
from the log times (the recorded /clock is not replayed, the replay owns it).
The replay clock runs at ``rate`` times real time from ``start`` to ``end``
(flight time, s; default the whole bag). QoS per topic: the graph's profile
when the topic is one of the graph's, else reliable / volatile depth 100.
"""

from __future__ import annotations

import importlib
import time
from typing import Iterable, TYPE_CHECKING

import rclpy
from rclpy.context import Context
from rclpy.experimental.events_executor import EventsExecutor
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rclpy.task import Future
from rosgraph_msgs.msg import Clock

from ..bag import BagReader
from ..ros import qos as graph_qos, timebase, topics
from ..ros_env import ensure_ros_environment

if TYPE_CHECKING:
    from pathlib import Path


def message_class(type_name: str) -> type:
    """geometry_msgs/msg/Vector3Stamped -> the Python message class."""
    pkg, _, name = type_name.split("/")
    return getattr(importlib.import_module(f"{pkg}.msg"), name)


class ReplayNode(Node):
    def __init__(self, bag: "str | Path", *, rate: float = 1.0, start: float | None = None,
                 end: float | None = None, topics_filter: Iterable[str] | None = None, **kwargs) -> None:  # noqa: ANN003
        super().__init__("replay_node", **kwargs)
        if not rate > 0:
            raise ValueError(f"rate must be > 0 (sim seconds per wall second), got {rate}")
        self.reader = BagReader(bag)
        info = self.reader.topics()
        wanted = set(topics_filter) if topics_filter else set(info)
        missing = wanted - set(info)
        if missing:
            raise ValueError(f"{bag}: no such topic(s) in the bag: {sorted(missing)}; it has {sorted(info)}")
        wanted.discard(topics.CLOCK)
        ns = next((t.split("/")[1] for t in info if t.count("/") >= 2 and not t.startswith("/flight")), "aft")
        registry = topics.graph_topics(ns)
        self.pubs = {}
        for topic in sorted(wanted):
            profile = registry[topic][2] if topic in registry else QoSProfile(
                depth=100, reliability=ReliabilityPolicy.RELIABLE)
            self.pubs[topic] = self.create_publisher(message_class(info[topic].type_name), topic, profile)
        self.clock_pub = self.create_publisher(Clock, topics.CLOCK, graph_qos.CLOCK)
        self.rate = rate
        self.start_ns = None if start is None else timebase.to_ns(start)
        self.end_ns = None if end is None else timebase.to_ns(end)
        self._it = iter(self.reader.messages(sorted(wanted), start_ns=self.start_ns, end_ns=self.end_ns))
        self._next = next(self._it, None)
        self.published = 0
        self.finished = Future()
        self._t0_sim: int | None = None
        self._t0_wall = 0.0
        self.create_timer(0.002, self._tick)

    @property
    def warnings(self) -> list[str]:
        return self.reader.warnings

    def _tick(self) -> None:
        if self.finished.done():
            return
        if self._next is None:
            self.reader.close()
            self.finished.set_result(True)
            return
        if self._t0_sim is None:
            self._t0_sim = self.start_ns if self.start_ns is not None else self._next.log_time_ns
            self._t0_wall = time.monotonic()
        now_sim = self._t0_sim + int((time.monotonic() - self._t0_wall) * self.rate * 1e9)
        last = None
        while self._next is not None and self._next.log_time_ns <= now_sim:
            m = self._next
            if last != m.log_time_ns:
                self.clock_pub.publish(Clock(clock=timebase.to_msg(m.log_time_ns)))
                last = m.log_time_ns
            self.pubs[m.topic].publish(m.data)
            self.published += 1
            self._next = next(self._it, None)


def replay(bag: "str | Path", *, rate: float = 1.0, start: float | None = None, end: float | None = None,
           topics_filter: Iterable[str] | None = None, extra_nodes=None, context=None) -> ReplayNode:  # noqa: ANN001
    """Replay ``bag`` in this process until its end; ``extra_nodes(context)`` join the executor."""
    ensure_ros_environment()
    own = context is None
    ctx = context or Context()
    if own:
        rclpy.init(context=ctx)
    nodes = []
    try:
        node = ReplayNode(bag, rate=rate, start=start, end=end, topics_filter=topics_filter, context=ctx)
        nodes = [node, *(extra_nodes(ctx) if extra_nodes else [])]
        ex = EventsExecutor(context=ctx)
        for n in nodes:
            ex.add_node(n)
        while not node.finished.done():
            ex.spin_once(timeout_sec=0.05)
        drain = time.monotonic() + 0.3
        while time.monotonic() < drain:
            ex.spin_once(timeout_sec=0.01)
        for n in nodes:
            if hasattr(n, "flush"):
                n.flush()
        ex.shutdown()
        return node
    finally:
        for n in nodes:
            n.destroy_node()
        if own and ctx.ok():
            rclpy.shutdown(context=ctx)
