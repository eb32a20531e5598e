"""Setup shared by the graph's nodes: scenario parameters, namespace, sync, liveliness, end of run.

Liveliness (independent of step progress, so a step that takes seconds of wall
time is fine): every node publishes ``<ns>/alive/<node>`` and the
flight-sequence node ``/flight/run`` (frame_id = a run id drawn at start-up),
both with DDS automatic liveliness and a lease of ``graph.participant_timeout_s``.
The flight-sequence node watches its participants' topics, the others watch
``/flight/run``; a writer that disappears (process killed: one lease after its
last assertion; process ended: at once) aborts the run naming it. A node that
hears two different run ids on ``/flight/run`` heard a second flight clock
(another graph on the same ROS domain) and stops, saying so.

In one process (the in-process mission) DDS liveliness is not used for the peers the runner
created there (:meth:`GraphMember.set_in_process_peers`): Fast DDS 2.14 does not assert the
automatic liveliness of a writer to a reader of the same participant (every node of an rclpy
Context shares one), so those writers are declared not alive one lease after their last sample
(here the single one at start-up) although they are still there. The runner knows their state
instead: a node there cannot vanish without the whole process, and its failure ends the run.
"""

from __future__ import annotations

import contextlib
from dataclasses import dataclass
import functools
import time
from typing import TYPE_CHECKING, TypeVar

from rclpy.clock import Clock as RclClock, ClockType
from rclpy.event_handler import SubscriptionEventCallbacks
from rclpy.exceptions import InvalidHandle
from rclpy.task import Future
from std_msgs.msg import Header, String

from . import qos, topics
from ..dynamics.integrate import PayloadState
from ..errors import ParameterError
from ..scenario import ScenarioError
from ..scenario.coupled_build import build_coupled_simulation
from .claims import InputClaims
from .lockstep import aborted_phase, ros_arguments, standalone, SyncPublisher, watch_end
from .params import declare_scenario_parameters, scenario_from_node, ScenarioKeys, started_scenario
from .tap import TapPublisher

if TYPE_CHECKING:
    from collections.abc import Callable, Iterable

    from rclpy.node import Node

    from ..coupled.flight import FlightSetup
    from ..dynamics.integrate import PayloadModel
    from ..scenario import Scenario
    from ..scenario.coupled_build import CoupledSimulation

T = TypeVar("T")

FLIGHT_NODE = "flight_sequence_node"
#: how long a node waits, after the flight-sequence node's liveliness topic went away, for the
#: end phase that a cleanly ending flight node published just before (s, wall time)
_END_GRACE_S = 1.0


def _destroyed_if_construction_fails(init: "Callable[..., None]") -> "Callable[..., None]":
    """Wrap a node class's ``__init__`` so that a node whose construction raises is destroyed (and
    ``start_parameters`` holds the ``parameter_overrides`` it is constructed with).

    By the time a constructor refuses a parameter the node has announced itself on
    /flight/participants with a latched writer. Left to the garbage collector (the exception's
    traceback keeps it alive), its DDS writers would go on serving that announcement to every later
    run on the domain, which would then see a second node of that name.
    """

    @functools.wraps(init)
    def construct(self: "Node", *args: object, **kwargs: object) -> None:
        self.start_parameters = tuple(kwargs.get("parameter_overrides") or ())  # type: ignore[attr-defined, arg-type]
        try:
            init(self, *args, **kwargs)
        except BaseException:
            # AttributeError: rclpy's own Node.__init__ failed, there is no node to destroy
            with contextlib.suppress(AttributeError, InvalidHandle):
                self.destroy_node()
            raise

    return construct


class GraphMember:
    """Mixin state for a node of the graph (call :meth:`_setup_member` in ``__init__``).

    A node class whose constructor raises leaves nothing on the graph: its ``__init__`` is wrapped
    so that the half-built node is destroyed before the exception propagates.

    ``failure`` is the one-line reason once the run failed or was aborted (else None),
    ``failed_here`` whether this node is where it failed (False: it saw another's abort);
    ``finished`` resolves True at the end of the run, False on a failure or abort.
    """

    #: what the node does in the graph, announced in the readiness handshake (the flight-sequence
    #: node waits for the roles the scenario implies, whatever the nodes are named)
    ROLE: str = ""
    #: the node's use_sim_time (the graph's nodes follow /clock; the flight-sequence node makes it)
    SIM_TIME: bool = True
    #: scenario keys this node applies while it runs (the others are read-only)
    LIVE_KEYS: tuple[str, ...] = ()
    #: the scenario keys the node reads, declared as its parameters with the shared ones
    #: (:class:`~oedipus_ros.ros.params.ScenarioKeys`; the other keys are not its parameters)
    SCENARIO_KEYS: ScenarioKeys = ScenarioKeys(())
    #: the parameter overrides the node was constructed with (a mission's scenario; empty in a node
    #: process, whose scenario comes from its --ros-args)
    start_parameters: tuple
    scenario: "Scenario"
    ns: str
    finished: Future
    sync: SyncPublisher
    failure: str | None
    failed_here: bool
    run_id: str | None

    def __init_subclass__(cls, **kwargs: object) -> None:
        super().__init_subclass__(**kwargs)
        if "__init__" in cls.__dict__:
            cls.__init__ = _destroyed_if_construction_fails(cls.__dict__["__init__"])  # type: ignore[method-assign]

    def _setup_member(self: "Node") -> None:  # type: ignore[misc]
        started = started_scenario(self, self.start_parameters, ros_arguments())
        keys = self.SCENARIO_KEYS.keys(coupled=started.coupled.enabled)
        declare_scenario_parameters(self, started, keys, live=self.LIVE_KEYS, sim_time=self.SIM_TIME)
        self.scenario = scenario_from_node(self, started)
        # Names follow the namespace alone (``payload.preset`` picks the physics, not the names): a
        # node's topics are relative to it, and a node in / has its topics at the root.
        self.ns = self.get_namespace().strip("/")
        self.ns_leaf = self.ns.rpartition("/")[2]
        self.finished = Future()
        self.failure = None
        self.failed_here = False
        self.run_id = None
        self._abort_pub = self.create_publisher(String, topics.PHASE, qos.PHASE)
        watch_end(self, self.finished, on_abort=self._on_abort)
        self.sync = SyncPublisher(self, role=self.ROLE or None)
        self.claims = InputClaims(self, on_complete=self._inputs_claimed, on_fault=self.fail)
        lease = self.scenario.graph.participant_timeout_s
        self._lease_s = lease
        name = self.get_name()
        self._alive_pub = self.create_publisher(Header, topics.relative_alive_topic(name), qos.alive(lease))
        self._alive_pub.publish(Header(frame_id=name))
        self._flight_alive = 0
        self._flight_gone_at: float | None = None
        self.in_process_peers: frozenset[str] = frozenset()
        if name != FLIGHT_NODE:
            self.create_subscription(Header, topics.RUN, self._on_run, qos.alive(lease),
                                     event_callbacks=SubscriptionEventCallbacks(liveliness=self._on_flight_liveliness))
            # wall-clock (steady) timer: the sim clock stops when the flight node is gone
            self.create_timer(0.25, self._check_flight, clock=RclClock(clock_type=ClockType.STEADY_TIME))

    def create_publisher(self: "Node", msg_type, topic: str, qos_profile, **kwargs):  # type: ignore[misc]  # noqa: ANN001, ANN201
        """``Node.create_publisher`` with :class:`~oedipus_ros.ros.tap.TapPublisher` (``send`` for
        CDR bytes; an in-process recorder can tap it)."""
        kwargs.setdefault("publisher_class", TapPublisher)
        return super().create_publisher(msg_type, topic, qos_profile, **kwargs)  # type: ignore[misc]

    def consume(self: "Node", msg_type, topic: str, callback, *, raw: bool = True,  # type: ignore[misc]  # noqa: ANN001
                qos_profile=qos.INPUT):  # noqa: ANN001, ANN201
        """Subscribe to the input ``topic`` (reliable, volatile: any reliable publisher matches) and claim
        its one publisher (:mod:`oedipus_ros.ros.claims`). ``topic`` may be relative: the claim is
        on its resolved name (expanded in the node's namespace, remapped), as the subscription is."""
        resolved = self.resolve_topic_name(topic)
        sub = self.create_subscription(msg_type, topic, callback, qos_profile, raw=raw,
                                       event_callbacks=self.claims.event_callbacks(resolved))
        self.claims.watch(resolved, sub, lookup=topic)
        return sub

    def topic_names(self: "Node", names: "dict[str, str]") -> "dict[str, str]":  # type: ignore[misc]
        """``names`` (key -> a topic name, relative or absolute) resolved as this node's publishers
        and subscriptions resolve them (expanded in its namespace, then remapped): for messages,
        announcements and claims."""
        return {key: self.resolve_topic_name(name) for key, name in names.items()}

    def declare_ready(self: "Node") -> None:  # type: ignore[misc]
        """Every input is subscribed: the node is ready (announcement, sync at 0) once each is claimed."""
        self.sync.announce(waiting=self.claims.unclaimed)
        self.claims.arm()

    def _inputs_claimed(self: "Node") -> None:  # type: ignore[misc]
        self.sync.ready(self.claims.as_dict())
        if standalone() and self.claims.claims:
            what = ", ".join(f"{t} from {c.node}" for t, c in sorted(self.claims.claims.items()))
            self.get_logger().info(f"ready: claimed {what}")

    def input_fault(self: "Node", topic: str, t_ns: int, value: object, why: str) -> None:  # type: ignore[misc]
        """A sample on the input ``topic`` that the graph cannot use: end the run naming the topic, its
        publisher and the value (a fault of the graph, exit 3, not bad input)."""
        self.fail(f"{why} on {topic} from {self.claims.publisher_of(topic)}: {value} (stamp T+{t_ns / 1e9:.9g} s)")

    def log_waiting(self: "Node", inputs: dict[str, str]) -> None:  # type: ignore[misc]
        """Say once, at start-up, which topics (resolved names) this node waits for and which nodes
        publish them (a node process started on its own; a mission starts them all at once)."""
        if not standalone():
            return
        what = " and ".join(f"{topic} (published by {by})" for topic, by in inputs.items())
        self.get_logger().info(f"waiting for {what}; the clock starts once every participant is up")

    # -- failing
    def fail(self: "Node", reason: str) -> None:  # type: ignore[misc]
        """This node cannot go on: announce ``aborted: <node>: <reason>`` and end the run (False)."""
        if self.finished.done():
            return
        self.failure = " ".join(reason.split())
        self.failed_here = True
        self._abort_pub.publish(String(data=aborted_phase(self.get_name(), self.failure)))
        self.finished.set_result(False)

    def _on_abort(self: "Node", reason: str) -> None:  # type: ignore[misc]
        if self.failure is None:
            self.failure = f"run aborted by {reason}"

    def set_in_process_peers(self: "Node", names: "Iterable[str]") -> None:  # type: ignore[misc]
        """The fully qualified names of the graph nodes in this process (the in-process runner):
        their liveliness is not watched over DDS (see the module docstring)."""
        self.in_process_peers = frozenset(names)

    def _peer_in_process(self: "Node", name: str) -> bool:  # type: ignore[misc]
        """Whether the graph node ``name`` is in this process: a participant ``<node>`` under this
        node's namespace or ``<ns>/<node>`` (the coupled graph's names), or (``name`` = the
        flight-sequence node) a flight-sequence node anywhere here."""
        if name == FLIGHT_NODE:
            return any(p.rsplit("/", 1)[-1] == FLIGHT_NODE for p in self.in_process_peers)
        ns, node = topics.split_participant(name, self.ns)
        return f"/{ns}/{node}" in self.in_process_peers

    # -- the flight-sequence node's run id and liveliness
    def _on_run(self: "Node", msg: Header) -> None:  # type: ignore[misc]
        run = msg.frame_id
        if self.run_id is None:
            self.run_id = run
            if standalone():  # a node process says whose clock it follows (a mission starts them all)
                self.get_logger().info(f"following flight run {run} (heard on {topics.RUN})")
        elif run != self.run_id:
            self.fail(second_clock_message(self.run_id, run, self.context.get_domain_id()))

    def _on_flight_liveliness(self: "Node", info) -> None:  # type: ignore[misc]  # noqa: ANN001
        if self._peer_in_process(FLIGHT_NODE):
            return  # not over DDS liveliness in one process (see the module docstring)
        self._flight_alive = info.alive_count
        if info.alive_count_change < 0 and info.alive_count == 0 and self._flight_gone_at is None:
            self._flight_gone_at = time.monotonic()
        elif info.alive_count > 0:
            self._flight_gone_at = None

    def _check_flight(self: "Node") -> None:  # type: ignore[misc]
        gone = self._flight_gone_at
        if gone is not None and time.monotonic() - gone >= _END_GRACE_S and not self.finished.done():
            self.fail(f"{FLIGHT_NODE} vanished: no liveliness on {topics.RUN} for "
                      f"graph.participant_timeout_s = {self._lease_s:g} s; the run is incomplete")


@dataclass(frozen=True, eq=False)
class CoupledPayloadSim:
    """What a payload-namespace node of a coupled run needs of its payload (the ``sim`` of a
    single-payload node): the payload model (the forward one with the spool's inertia), its state at
    separation, the field, the flight time offset, and the coupled model and setup."""

    model: "PayloadModel"
    state0: "PayloadState"
    field: "object"
    flight_time_offset: float
    setup: "FlightSetup"
    which: str


def build_part(builder: "Callable[..., T]", *args: object) -> "T":
    """``builder(*args)``: a node's part of its scenario (a builder of :mod:`oedipus_ros.scenario`,
    e.g. ``build_tether``); a :class:`ScenarioError` (e.g. an unreadable tether.history_csv)
    becomes the node's one-line :class:`ParameterError`."""
    try:
        return builder(*args)
    except ScenarioError as exc:
        raise ParameterError(str(exc)) from None


def coupled_member(scenario: "Scenario", ns: str) -> "tuple[CoupledSimulation, object]":
    """(the coupled simulation, the node's ``sim``) of a coupled run for a node whose namespace's
    last part is ``ns``: a :class:`CoupledPayloadSim` for ``aft`` or ``forward``, else the coupled
    simulation itself (use it through :func:`build_part`)."""
    cs = build_coupled_simulation(scenario)
    if ns not in topics.COUPLED_NAMESPACES:
        return cs, cs
    setup = cs.factory(cs.config)
    m = setup.model
    model = m.aft if ns == "aft" else m.forward
    sl = m.aft_slice if ns == "aft" else m.forward_slice
    state0 = PayloadState.from_vector(0.0, setup.y0[sl], model.n)
    return cs, CoupledPayloadSim(model, state0, cs.field, cs.flight_time_offset, setup, ns)


def second_clock_message(mine: str, other: str, domain: int) -> str:
    return (f"heard a second flight clock on {topics.CLOCK} (flight run {other} besides run {mine} on "
            f"{topics.RUN}): another graph runs on ROS_DOMAIN_ID={domain}; give each run its own ROS_DOMAIN_ID")
