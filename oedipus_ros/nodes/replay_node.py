"""replay_node: republishes a recorded bag with its original timing and its own /clock, like ``ros2 bag play``.

Messages go out in log-time order, as the CDR bytes recorded (bit-identical payloads), when the
replay clock reaches their log time. The replay clock (flight time, ns) runs at ``rate`` times
wall time from the start point: ``start`` (a flight time, s), else the bag's first message plus
``start_offset`` (s), to ``end`` (s; default the bag's end); with ``loop`` it starts over there.

* QoS: each topic is published with the profile its publishers offered when it was recorded
  (the channel metadata ``offered_qos_profiles``; several publishers that differ: reliable only
  if all were, transient-local only if all were, the deepest history), else system default.
* ``/clock`` is the replay's own (the recorded one is not replayed): one tick at each message's
  log time just before it, and one tick at the replay clock every ``1 / clock_hz`` s of wall
  time (``clock_hz`` 0: message ticks only), so ``use_sim_time`` nodes see time pass between
  messages and while paused.
* ``wait_for_subscribers`` N: nothing is published until the replay's publishers, the replayed
  topics and ``/clock``, have N matched subscriptions between them (counted over the topics: one
  node on two topics counts two); so a listener started before the replay gets every message from
  the first, and a listener of ``/clock`` counted among the N gets every tick from the first (a
  volatile topic's messages published before a subscription is matched never reach it).
* Live control: the parameter ``rate`` (sim s per wall s, (0, 1e6]) takes effect at once
  (``ros2 param set /replay_node rate 10``); the ``std_srvs/SetBool`` service ``~/pause``
  pauses (``data: true``) and resumes (``data: false``); the clock keeps its value while paused.
* A ROS domain in use is refused: one an in-process mission holds (its lease, before any node is
  made), and one where another node publishes /clock (a graph started by hand, which holds no
  exclusive lease; looked for every 50 ms of wall time: the replay stops as soon as discovery
  shows one).
* The graph's internal topics (:func:`oedipus_ros.graph_names.is_internal_topic`: ``/flight/*``,
  ``<ns>/sync/*``, ``<ns>/alive/*``) are left out unless named in ``topics_filter`` or
  ``include_internal`` is set: re-injected into a live domain they would steer its graph.

At the end every reliable publisher waits (bounded) until its messages are acknowledged, so the
last ones reach the subscribers before the node goes.
"""

from __future__ import annotations

import importlib
import math
import time
from typing import Iterable, TYPE_CHECKING

import rclpy
from rclpy.context import Context
from rclpy.experimental.events_executor import EventsExecutor
from rcl_interfaces.msg import FloatingPointRange, ParameterDescriptor, SetParametersResult
from rclpy.clock import Clock as RclClock, ClockType
from rclpy.duration import Duration
from rclpy.signals import SignalHandlerOptions
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, LivelinessPolicy, QoSProfile, ReliabilityPolicy
from rclpy.task import Future
from rosgraph_msgs.msg import Clock
from std_srvs.srv import SetBool

from ..bag import BagReader
from ..bag.qos import QosProfileInfo, parse_qos_yaml
from ..errors import ParameterError
from ..graph_names import is_internal_topic
from ..ros import qos as graph_qos, timebase, topics
from ..ros.domain import join_domain
from ..ros.stop import StopSignals
from ..ros_env import ensure_ros_environment

if TYPE_CHECKING:
    from pathlib import Path

#: Replay speeds accepted (sim seconds per wall second).
RATE_RANGE = (0.0, 1e6)
#: Default /clock publication rate between message ticks (Hz of wall time), as ``ros2 bag play --clock``.
CLOCK_HZ = 40.0
#: How long, at the end, each reliable publisher waits for its last messages to be acknowledged (s).
ACK_TIMEOUT_S = 5.0
#: Upper bound of the drain after the last message when the caller says when it is done (s).
DRAIN_TIMEOUT_S = 60.0
#: Wall period of the look for another /clock publisher on the domain (s).
_WATCH_S = 0.05
#: Wall period of the message pump (s): messages due are published at most this late.
_PUMP_S = 0.002


def message_class(type_name: str) -> type:
    """geometry_msgs/msg/Vector3Stamped -> the Python message class."""
    pkg, _, name = type_name.split("/")
    return getattr(importlib.import_module(f"{pkg}.msg"), name)


def _duration(ns: int | None) -> Duration:
    return Duration() if ns is None else Duration(nanoseconds=ns)


def recorded_profile(profiles: list[QosProfileInfo]) -> QoSProfile:
    """One rclpy profile that serves the subscribers the recorded publishers served (see module doc)."""
    if not profiles:
        return QoSProfile(depth=10)
    reliable = all(p.reliability == "reliable" for p in profiles)
    latched = all(p.durability == "transient_local" for p in profiles)
    keep_all = any(p.history == "keep_all" for p in profiles)
    first = profiles[0]
    return QoSProfile(
        history=HistoryPolicy.KEEP_ALL if keep_all else HistoryPolicy.KEEP_LAST,
        depth=max(1, max(p.depth for p in profiles)),
        reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
        durability=DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE,
        deadline=_duration(first.deadline_ns), lifespan=_duration(first.lifespan_ns),
        liveliness=(LivelinessPolicy.MANUAL_BY_TOPIC if first.liveliness == "manual_by_topic"
                    else LivelinessPolicy.AUTOMATIC),
        liveliness_lease_duration=_duration(first.liveliness_lease_duration_ns))


def _check_rate(rate: float) -> str | None:
    lo, hi = RATE_RANGE
    if isinstance(rate, bool) or not isinstance(rate, (int, float)) or not (math.isfinite(rate) and lo < rate <= hi):
        return f"rate must be a finite number in ({lo:g}, {hi:g}] (sim seconds per wall second), got {rate!r}"
    return None


class ReplayNode(Node):
    def __init__(self, bag: "str | Path", *, rate: float = 1.0, start: float | None = None,
                 end: float | None = None, start_offset: float = 0.0, topics_filter: Iterable[str] | None = None,
                 include_internal: bool = False, wait_for_subscribers: int = 0, clock_hz: float = CLOCK_HZ,
                 loop: bool | int = False, **kwargs) -> None:  # noqa: ANN003
        super().__init__("replay_node", **kwargs)
        problem = _check_rate(rate)
        if problem:
            raise ValueError(problem)
        if not (math.isfinite(clock_hz) and clock_hz >= 0):
            raise ValueError(f"clock_hz must be a finite number >= 0 (Hz of wall time), got {clock_hz!r}")
        self.reader = BagReader(bag)
        info = self.reader.topics()
        named = set(topics_filter) if topics_filter else set()
        missing = named - set(info)
        if missing:
            raise ValueError(f"{bag}: no such topic(s) in the bag: {sorted(missing)}; it has {sorted(info)}")
        wanted = named or {t for t in info if include_internal or not is_internal_topic(t)}
        wanted.discard(topics.CLOCK)
        #: topics left out as internal (neither named nor ``include_internal``)
        self.left_out = sorted(t for t in info if t not in wanted and t != topics.CLOCK)
        self.pubs = {}
        self.profiles: dict[str, QoSProfile] = {}
        for topic in sorted(wanted):
            try:
                recorded = parse_qos_yaml(info[topic].qos_yaml)
            except ValueError as exc:
                self.reader.warnings.append(f"{topic}: offered_qos_profiles unreadable ({exc}); system default QoS")
                recorded = []
            self.profiles[topic] = recorded_profile(recorded)
            self.pubs[topic] = self.create_publisher(message_class(info[topic].type_name), topic, self.profiles[topic])
        self.clock_pub = self.create_publisher(Clock, topics.CLOCK, graph_qos.CLOCK)
        self._wanted = sorted(wanted)
        first = next(iter(self.reader.messages(self._wanted)), None)
        if start is not None:
            self.start_ns = timebase.to_ns(start)
        elif first is not None:
            self.start_ns = first.log_time_ns + timebase.to_ns(start_offset)
        else:
            self.start_ns = None
        self.end_ns = None if end is None else timebase.to_ns(end)
        self.loops_left = math.inf if loop is True else (int(loop) if loop else 0)
        self.wait_for_subscribers = int(wait_for_subscribers)
        self.published = 0
        #: why the replay stopped before its end (another flight clock on the domain), else None
        self.refusal: str | None = None
        self.finished = Future()
        self.paused = False
        self._it = self._messages()
        self._next = next(self._it, None)
        self._sim_anchor: int | None = None  # replay clock (ns) at the wall anchor
        self._wall_anchor = 0.0
        self._last_clock: int | None = None
        self.rate = float(rate)
        self.declare_parameter("rate", float(rate), ParameterDescriptor(
            description="replay speed [sim s per wall s], live", floating_point_range=[
                FloatingPointRange(from_value=1e-9, to_value=RATE_RANGE[1], step=0.0)]))
        self.add_on_set_parameters_callback(self._on_parameters)
        self.create_service(SetBool, "~/pause", self._on_pause)
        steady = RclClock(clock_type=ClockType.STEADY_TIME)
        self.create_timer(_PUMP_S, self._pump, clock=steady)
        self.create_timer(_WATCH_S, self._watch_domain, clock=steady)
        if clock_hz > 0:
            self.create_timer(1.0 / clock_hz, self._clock_tick, clock=steady)

    # -------------------------------------------------------------------------------- the bag

    def _messages(self):  # noqa: ANN202
        return iter(self.reader.messages(self._wanted, start_ns=self.start_ns, end_ns=self.end_ns))

    @property
    def warnings(self) -> list[str]:
        return self.reader.warnings

    # ---------------------------------------------------------------------------- the clock

    def sim_now_ns(self) -> int | None:
        """The replay clock (ns of flight time), None before the start."""
        if self._sim_anchor is None:
            return None
        if self.paused:
            return self._sim_anchor
        return self._sim_anchor + int((time.monotonic() - self._wall_anchor) * self.rate * 1e9)

    def _reanchor(self) -> None:
        now = self.sim_now_ns()
        if now is not None:
            self._sim_anchor, self._wall_anchor = now, time.monotonic()

    def _publish_clock(self, t_ns: int, *, again: bool = False) -> None:
        """Tick /clock at ``t_ns``: never backwards; the same time again only if ``again`` (paused)."""
        if self._last_clock is None or t_ns > self._last_clock or (again and t_ns == self._last_clock):
            self.clock_pub.publish(Clock(clock=timebase.to_msg(t_ns)))
            self._last_clock = t_ns

    def _foreign_clock(self) -> str | None:
        """The node (``/ns/name``) of another /clock publisher on the domain: a graph runs there."""
        me = (self.get_name(), self.get_namespace())
        for info in self.get_publishers_info_by_topic(topics.CLOCK):
            if (info.node_name, info.node_namespace) != me:
                return f"{info.node_namespace.rstrip('/')}/{info.node_name}"
        return None

    def _watch_domain(self) -> None:
        other = None if self.finished.done() else self._foreign_clock()
        if other is not None:  # a graph started by hand holds no lease: its flight clock tells
            self.refusal = (f"another /clock publisher ({other}) runs on this ROS domain: a flight graph "
                            f"is live there, and replayed messages would steer it; replay on another "
                            f"ROS_DOMAIN_ID")
            self.reader.close()
            self.finished.set_result(False)

    def _clock_tick(self) -> None:
        self._pump()
        now = self.sim_now_ns()
        if now is not None and not self.finished.done():
            if self._next is not None:
                now = min(now, self._next.log_time_ns - 1)  # never ahead of a message not yet out
            self._publish_clock(now, again=True)

    # ------------------------------------------------------------------------- live control

    def _on_parameters(self, params) -> SetParametersResult:  # noqa: ANN001
        for p in params:
            if p.name == "rate":
                problem = _check_rate(p.value)
                if problem:
                    return SetParametersResult(successful=False, reason=problem)
                self._reanchor()
                self.rate = float(p.value)
        return SetParametersResult(successful=True)

    def _on_pause(self, request: SetBool.Request, response: SetBool.Response) -> SetBool.Response:
        if bool(request.data) != self.paused:
            self._reanchor()
            self.paused = bool(request.data)
            if not self.paused:
                self._wall_anchor = time.monotonic()
        now = self.sim_now_ns()
        where = "" if now is None else f" at T+{now / 1e9:.3f} s"
        response.success = True
        response.message = ("paused" if self.paused else "playing") + where
        return response

    # ---------------------------------------------------------------------------- the pump

    def _ready(self) -> bool:
        if self.wait_for_subscribers <= 0:
            return True
        matched = sum(p.get_subscription_count() for p in self.pubs.values())
        return matched + self.clock_pub.get_subscription_count() >= self.wait_for_subscribers

    def _pump(self) -> None:
        if self.finished.done():
            return
        if self._sim_anchor is None:
            if not self._ready():
                return
            if self._next is None:
                self._finish()
                return
            self._sim_anchor = self.start_ns if self.start_ns is not None else self._next.log_time_ns
            self._wall_anchor = time.monotonic()
        now = self.sim_now_ns()
        while self._next is not None and self._next.log_time_ns <= now:
            m = self._next
            self._publish_clock(m.log_time_ns)
            self.pubs[m.topic].publish(m.data)
            self.published += 1
            self._next = next(self._it, None)
        if self._next is None:
            if self.loops_left > 0:
                self.loops_left -= 1
                self._it = self._messages()
                self._next = next(self._it, None)
                self._sim_anchor = None  # starts over at the start point, /clock with it
                self._last_clock = None
                self.wait_for_subscribers = 0
            else:
                self._finish()

    def _finish(self) -> None:
        deadline = time.monotonic() + ACK_TIMEOUT_S  # one bound for all the topics together
        for pub, profile in ((self.pubs[t], self.profiles[t]) for t in self.pubs):
            left = deadline - time.monotonic()
            if profile.reliability == ReliabilityPolicy.RELIABLE and left > 0:
                pub.wait_for_all_acked(Duration(nanoseconds=int(left * 1e9)))
        self.reader.close()
        self.finished.set_result(True)


def replay(bag: "str | Path", *, rate: float = 1.0, start: float | None = None, end: float | None = None,
           topics_filter: Iterable[str] | None = None, extra_nodes=None, context=None,  # noqa: ANN001
           drain_until=None, **options) -> ReplayNode:  # noqa: ANN001, ANN003
    """Replay ``bag`` in this process until its end; ``extra_nodes(context)`` join the executor.

    ``drain_until()``: after the last message the executor keeps spinning until it returns True
    (bounded by :data:`DRAIN_TIMEOUT_S`), so the extra nodes finish what they received.

    ``options``: the other :class:`ReplayNode` keywords (``start_offset``, ``include_internal``,
    ``wait_for_subscribers``, ``clock_hz``, ``loop``). Without ``context`` the replay makes its own
    and first joins its ROS domain (:func:`oedipus_ros.ros.domain.join_domain`): a domain that an
    in-process mission holds is refused (ParameterError, naming the process). SIGINT / SIGTERM
    end it between two executor slices (KeyboardInterrupt).
    """
    ensure_ros_environment()
    own = context is None
    lease = join_domain() if own else None
    ctx = context or Context()
    nodes = []
    try:
        with StopSignals() as stop:
            if own:
                rclpy.init(context=ctx, domain_id=lease.domain_id, signal_handler_options=SignalHandlerOptions.NO)
            node = ReplayNode(bag, rate=rate, start=start, end=end, topics_filter=topics_filter, context=ctx,
                              **options)
            nodes = [node, *(extra_nodes(ctx) if extra_nodes else [])]
            ex = EventsExecutor(context=ctx)
            for n in nodes:
                ex.add_node(n)
            # A busy EventsExecutor does not return at its timeout (graph/mission.py): a wall-clock
            # timer ends the slice on a stop request, the end of the replay ends it too.
            wake = Future()

            def _wake(_f: object = None) -> None:
                if not wake.done():
                    wake.set_result(True)

            node.finished.add_done_callback(_wake)
            node.create_timer(0.1, lambda: _wake() if stop.signum is not None else None,
                              clock=RclClock(clock_type=ClockType.STEADY_TIME))
            while not node.finished.done():
                ex.spin_until_future_complete(wake, timeout_sec=0.1)
                stop.check()
            if node.refusal is not None:
                raise ParameterError(node.refusal)
            # Drain: what is still in flight to the extra nodes; ``drain_until()`` says when they have
            # it all (an event, not a wall-clock guess), else a short fixed drain.
            drain = time.monotonic() + (DRAIN_TIMEOUT_S if drain_until is not None else 0.3)
            while time.monotonic() < drain and not (drain_until is not None and drain_until()):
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
        if lease is not None:
            lease.release()
