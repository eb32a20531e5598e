"""Lock-step protocol shared by the graph's nodes.

The flight-sequence node advances ``/clock`` one lock-step (``graph.step``) at a
time. A tick on a step boundary t_k opens the step [t_k, t_k+1]: each participant
does its part of it (the tether force stamped t_k, the payload's samples up to
t_k+1, the measurements drawn from them) and publishes on its sync topic
(std_msgs/Header, stamp = the sim time up to which it has finished,
transient-local) the step's end t_k+1 (:func:`step_end`). Only when every
participant has reached t_k+1 does the clock tick on, at the telemetry rate
(t_k + 1 / graph.telemetry_rate_hz, ..., t_k+1): every tick comes after the data
stamped up to it was published, so a ``use_sim_time`` node never sees the clock
ahead of the data, and the ticks inside a step start nothing (nodes act on the
boundaries). The boundary t_k+1 then opens the next step. Inputs that a node
needs for an interval are therefore always published before the clock passes
that interval, and a node that is still missing one simply waits for it: nobody
integrates past data it has not received, whatever the executor or process
layout, and results do not depend on timing.

Ending: the flight node publishes the phase ``end`` on /flight/phase; every
node resolves its ``finished`` future and its ``main`` returns.

Failing: a node that cannot go on (an integration failure, a vanished
participant, a second flight clock) publishes ``aborted: <node>: <reason>`` on
/flight/phase and resolves its ``finished`` with False; every node that sees
an ``aborted`` phase does the same, so the whole graph stops, each node with a
one-line reason and a non-zero exit (:data:`EXIT_FAILED`). Liveliness (which
node is still there) is in :mod:`oedipus_ros.ros.common`.
"""

from __future__ import annotations

import faulthandler
import json
import os
import signal
import sys
import time
import uuid
from typing import TYPE_CHECKING, Callable

import rclpy
from rclpy.duration import Duration
from rclpy.executors import ExternalShutdownException
from rclpy.experimental.events_executor import EventsExecutor
from rclpy.signals import SignalHandlerOptions
from rclpy.task import Future
from std_msgs.msg import Header, String

from .. import cdr
from ..ros_env import ensure_ros_environment
from . import qos, topics
from .domain import domain_id_from_env, share_domain
from ..errors import ParameterError, ScenarioError, one_line
from .stop import StopSignals, Terminated  # noqa: F401 - re-exported

if TYPE_CHECKING:
    from rclpy.node import Node

PHASE_END = "end"
PHASE_ABORTED = "aborted"
#: exit status of a node (or mission) whose run failed or was aborted.
EXIT_FAILED = 3
#: the signal on which a node process prints every thread's Python stack to stderr and runs on
#: (:func:`run_node`): where a node that does not end waits
STACK_DUMP_SIGNAL = signal.SIGUSR1
#: wall seconds a node process's teardown (node, context, interpreter exit) may take once its run has
#: ended before the process is ended anyway (:func:`run_node`)
TEARDOWN_TIMEOUT_S = 30.0


def step_end(t_ns: int, origin_ns: int, step_ns: int, end_ns: int) -> int:
    """The end of the lock-step that the clock at ``t_ns`` is in (ns): a tick on a boundary opens the
    step after it, a tick inside a step belongs to that step; ``end_ns`` from the last boundary on.

    The grid is ``origin_ns + k * step_ns`` (flight.separation_start, graph.step), cut at ``end_ns``
    (flight.end). A participant acknowledges a tick with this (its part of the step is done)."""
    if t_ns >= end_ns:
        return end_ns
    k = (t_ns - origin_ns) // step_ns
    return min(origin_ns + (k + 1) * step_ns, end_ns)


def on_step_boundary(t_ns: int, origin_ns: int, step_ns: int, end_ns: int) -> bool:
    """Whether a sample stamped ``t_ns`` ends a lock-step (ns): a point of the grid ``origin_ns + k * step_ns``,
    or ``end_ns`` (flight.end), where the last step ends when the flight's span is not a whole number of steps
    (T+170.8 s to T+800 s in 0.5 s steps: its last step is T+799.8..800.0 s). A node that does a step's work
    once its last sample is in waits for this."""
    return t_ns == end_ns or (t_ns - origin_ns) % step_ns == 0


def aborted_phase(node: str, reason: str) -> str:
    """The /flight/phase text announcing that ``node`` aborted the run."""
    return f"{PHASE_ABORTED}: {node}: {' '.join(reason.split())}"


def abort_reason(phase: str) -> str | None:
    """``'<node>: <reason>'`` of an aborted phase, else None."""
    prefix = PHASE_ABORTED + ": "
    return phase[len(prefix):] if phase.startswith(prefix) else None


class SyncPublisher:
    """Announces a participant of the lock-step and publishes its progress on its sync topic.

    The announcement (std_msgs/String on :data:`~oedipus_ros.graph_names.PARTICIPANTS`, latched,
    JSON) says who the node is (``node``: its fully qualified name, ``role``, ``ns``, ``pid`` and a
    random ``instance``), where its progress is (``sync``, ``alive``: the resolved names of its
    ``sync/<node>`` and ``alive/<node>``, relative to its namespace), whether it is ``ready`` and,
    once ready, the publishers it claimed on its inputs (``claims``: resolved topic -> node and GID);
    ``waiting`` lists the inputs it has not claimed yet. The flight-sequence node learns its
    participants from these announcements, not from a list of node names.
    """

    def __init__(self, node: "Node", ns: str | None = None, role: str | None = None) -> None:
        """``ns``: None (the graph's nodes) for ``sync/<node>`` relative to the node's namespace, else
        the namespace of an absolute ``/<ns>/sync/<node>`` (a helper node that is not in it)."""
        self._node_name = node.get_name()
        if ns is None:
            sync_name = topics.relative_sync_topic(self._node_name)
            alive_name = topics.relative_alive_topic(self._node_name)
        else:
            sync_name, alive_name = topics.sync_topic(ns, self._node_name), topics.alive_topic(ns, self._node_name)
        # the announcement gives them resolved (namespace, remaps), as the writers use them
        sync, alive = node.resolve_topic_name(sync_name), node.resolve_topic_name(alive_name)
        self._pub = node.create_publisher(Header, sync_name, qos.LATCHED)
        self._pack = cdr.HeaderLayout(self._node_name).pack  # CDR bytes: no message objects per step
        self.done_ns = -1
        self._announce_pub = node.create_publisher(String, topics.PARTICIPANTS, qos.LATCHED)
        self.announcement: dict = {
            "node": node.get_fully_qualified_name(), "role": role or self._node_name,
            "ns": (node.get_namespace() if ns is None else ns).strip("/"), "sync": sync, "alive": alive,
            "pid": os.getpid(),
            "instance": uuid.uuid4().hex[:12], "ready": False, "claims": {}, "waiting": []}
        self.announce()

    def announce(self, **changes: object) -> None:
        self.announcement.update(changes)
        self._announce_pub.publish(String(data=json.dumps(self.announcement, sort_keys=True)))

    def ready(self, claims: dict[str, dict[str, str]]) -> None:
        """Every input is claimed: announce it (with the claims), then the progress 0 (ready)."""
        self.announce(ready=True, claims=claims, waiting=[])
        self.done(0)

    def done(self, t_ns: int) -> None:
        if t_ns > self.done_ns:
            self.done_ns = t_ns
            self._pub.publish(self._pack(t_ns))


def parse_announcement(text: str) -> dict | None:
    """An announcement's fields (see :class:`SyncPublisher`), or None if ``text`` is not one."""
    try:
        a = json.loads(text)
    except ValueError:
        return None
    keys = ("node", "role", "ns", "sync", "alive", "instance", "ready", "claims")
    return a if isinstance(a, dict) and all(k in a for k in keys) else None


def watch_end(node: "Node", finished: Future, on_end: Callable[[], None] | None = None,
              on_abort: Callable[[str], None] | None = None) -> None:
    """Resolve ``finished`` when /flight/phase announces the end of the run (True) or an abort.

    On ``aborted: <node>: <reason>``, ``on_abort('<node>: <reason>')`` is called (it should resolve
    ``finished`` with False); without ``on_abort`` the future is resolved with False directly.
    """

    def cb(msg: String) -> None:
        if finished.done():
            return
        if msg.data == PHASE_END:
            if on_end is not None:
                on_end()
            finished.set_result(True)
            return
        reason = abort_reason(msg.data)
        if reason is not None:
            if on_abort is not None:
                on_abort(reason)
            if not finished.done():
                finished.set_result(False)

    node.create_subscription(String, topics.PHASE, cb, qos.LATCHED_READER)


def flush_publishers(node: "Node", timeout_s: float = 5.0) -> None:
    """Wait until every reliable subscriber acknowledged what this node published.

    A process that exits right after the end phase would otherwise take samples
    still in flight to non-participant subscribers (a viewer, a late recorder)
    with it: DDS drops what a deleted writer had not delivered. ``timeout_s`` bounds
    the whole wait (a killed subscriber never acknowledges), the abort phase first.
    """
    deadline = time.monotonic() + timeout_s
    pubs = sorted(node.publishers, key=lambda p: p.topic_name != topics.PHASE)
    for pub in pubs:
        left = deadline - time.monotonic()
        if left <= 0:
            break
        try:
            pub.wait_for_all_acked(Duration(nanoseconds=int(left * 1e9)))
        except Exception:  # best effort at shutdown
            pass


_DOMAIN_SHARE = None
_STANDALONE = False
_ROS_ARGUMENTS: tuple[list[str], tuple[str, ...]] | None = None


def standalone() -> bool:
    """True in a process started for one node (its ``main`` -> :func:`run_node`), False in a mission."""
    return _STANDALONE


def ros_arguments() -> tuple[list[str], tuple[str, ...]] | None:
    """In a node process (:func:`run_node`): its command line and its node's own (non-scenario)
    parameter names, from which the node reads its scenario; None in a mission."""
    return _ROS_ARGUMENTS


def run_node(make_node: Callable[..., "Node"], args: list[str] | None = None, *, own: tuple[str, ...] = ()) -> int:
    """main() body shared by the nodes: init, build, spin until the run ends or SIGINT, destroy.

    Configuration errors print one line naming the parameter and return 2. A failed or
    aborted run prints one line (``<node>: error: <reason>``) and returns :data:`EXIT_FAILED`.
    SIGINT and SIGTERM end the node like the end of the run (files closed) and return 0.
    rclpy's own signal handlers are not installed: on SIGTERM they would shut the context
    down and then re-raise the default action, killing the process before its teardown.
    The node reads its scenario from this process's ``--ros-args`` (:func:`ros_arguments`; ``own``: its
    parameters that are not scenario keys) by rcl's rules for its fully qualified name
    (:func:`oedipus_ros.ros.params.started_scenario`).
    :data:`STACK_DUMP_SIGNAL` (SIGUSR1) prints every thread's Python stack and the node runs on:
    a node that never ends (seen once: a survivor of a fault that neither aborted nor exited) says
    where it waits. faulthandler's handler is C code that needs no GIL, so it answers while the
    main thread is blocked in the middleware too.
    """
    ensure_ros_environment()

    try:
        domain_id_from_env()
    except ParameterError as exc:
        print(f"error: {one_line(exc)}", file=sys.stderr)
        return 2
    global _DOMAIN_SHARE, _STANDALONE, _ROS_ARGUMENTS
    _STANDALONE = True
    faulthandler.register(STACK_DUMP_SIGNAL, all_threads=True)  # a node process from here on
    _ROS_ARGUMENTS = (list(sys.argv if args is None else args), tuple(own))
    _DOMAIN_SHARE = share_domain()  # held until the process exits: in-process runs keep off this domain
    with StopSignals() as stop:
        rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
        node = None
        try:
            node = make_node()
            return _spin(node, stop)
        except (ParameterError, ScenarioError) as exc:
            print(f"error: {one_line(exc)}", file=sys.stderr)
            return 2
        except (KeyboardInterrupt, ExternalShutdownException):
            return 0
        finally:
            _arm_teardown_watchdog()
            if node is not None:
                node.destroy_node()
            if rclpy.ok():
                rclpy.shutdown()


def _arm_teardown_watchdog() -> None:
    """End this process if what follows the end of its run does not finish within
    :data:`TEARDOWN_TIMEOUT_S`: armed (:func:`_spin`) once the run has ended, for the queued callbacks
    and the flush of the end or abort phase, and re-armed (:func:`run_node`) for the teardown.

    Seen here after a peer process was SIGKILLed: a node that had printed its one-line abort
    never exited (its teardown or the interpreter's exit blocked inside the middleware); and once,
    after a peer's clean exit, a survivor printed nothing after its start-up lines and never exited
    (then the flush came before the one line and outside the watchdog). The
    watchdog is faulthandler's, a C thread that needs no GIL and outlives the interpreter's
    finalization: it prints every thread's stack (where it hung) and exits with status 1. A
    teardown that finishes in time (the bag closed, the context shut down) is not affected.
    """
    sys.stderr.flush()
    faulthandler.dump_traceback_later(TEARDOWN_TIMEOUT_S, exit=True)


#: callbacks run, at most, after the one that ended the run (:func:`_spin`)
_QUEUED_AFTER_END = 64


def _spin(node: "Node", stop: StopSignals) -> int:
    """Spin ``node`` until its run ends; one line and :data:`EXIT_FAILED` if it failed."""
    executor = EventsExecutor()
    executor.add_node(node)
    # Spin in slices and look at the stop request between them (SIGINT / SIGTERM).
    while rclpy.ok() and not node.finished.done():  # type: ignore[attr-defined]
        executor.spin_until_future_complete(node.finished, timeout_sec=0.25)  # type: ignore[attr-defined]
        stop.check()
    ok = not node.finished.done() or node.finished.result() is not False  # type: ignore[attr-defined]
    if not ok:  # the reason is known now: say it before any wait inside the middleware
        reason = getattr(node, "failure", None) or "the run failed"
        print(f"{node.get_name()}: error: {reason}", file=sys.stderr, flush=True)
    # What follows (the queued callbacks, the flush, the executor's destruction when we return) calls
    # into the middleware just as the graph's other processes leave: the watchdog bounds it too.
    _arm_teardown_watchdog()
    # The callbacks already queued with the one that ended the run (the end or abort phase reaches the
    # run's watcher and a recorder's own subscription of /flight/phase as two events): run them, so
    # the recorder writes the phase that ended the run. Queued work only: nothing is waited for.
    for _ in range(_QUEUED_AFTER_END):
        if not rclpy.ok():
            break
        executor.spin_once(timeout_sec=0.0)
    if rclpy.ok():
        flush_publishers(node)  # the end or abort phase reaches the others before we go
    return 0 if ok else EXIT_FAILED
