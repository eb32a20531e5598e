"""flight_sequence_node: owns /clock and the flight phases, drives the lock-step.

Publishes rosgraph_msgs/Clock on /clock (flight time T, s) from
flight.separation_start to flight.end, one lock-step of graph.step at a time,
ticking at graph.telemetry_rate_hz inside each step (:mod:`oedipus_ros.ros.lockstep`:
the ticks of a step follow its data), and
std_msgs/String on /flight/phase (transient-local): ``separation`` at the
start, ``separation_complete`` at flight.separation_end, ``end`` when every
participant has finished the last step. The clock advances only when every
participant (every node that announced itself on /flight/participants, and the
``participants`` parameter's names: ``<node>`` in this node's namespace,
``<ns>/<node>`` in the namespace beside it) has published its sync at the current time; with graph.rate > 0 it
also waits for the wall clock (rate x real time), so paced and fast runs
produce identical messages.

Liveliness: it publishes ``/flight/run`` (its run id, DDS automatic liveliness)
and watches each participant's ``<ns>/alive/<name>``; a participant that was
there and vanishes (killed, or ended before the run did) aborts the run with
``aborted: flight_sequence_node: participant(s) ... vanished`` on
/flight/phase, after at most graph.participant_timeout_s + 1 s of wall time (the
second: a lost participant is confirmed before it is named). A
second flight clock (another run id on /flight/run, or an abort from another flight-sequence node,
relayed in this node's name for the participants that never discovered the other) aborts too. Participants in the same
process (the in-process mission) are not watched over DDS liveliness (:mod:`oedipus_ros.ros.common`).
"""

from __future__ import annotations

import time
import uuid

from rcl_interfaces.msg import ParameterDescriptor
from rclpy.clock import Clock as RclClock
from rclpy.clock import ClockType
from rclpy.event_handler import SubscriptionEventCallbacks
from rclpy.node import Node
from rosgraph_msgs.msg import Clock
from std_msgs.msg import Header, String

from .. import cdr
from ..ros import qos, timebase, topics
from ..ros.claims import endpoint_node
from ..ros.common import FLIGHT_NODE, GraphMember, second_clock_message
from ..ros.lockstep import PHASE_END, parse_announcement, run_node, standalone, step_end
from ..ros.params import check_ros_arguments, ScenarioKeys

DEFAULT_PARTICIPANTS = ["tether_node", "payload_node", "magnetometer_node", "coning_node"]
#: shortest wall time (s) between a participant's loss of liveliness and the abort naming those
#: still gone (the wait is one lease, graph.participant_timeout_s, when that is longer)
_CONFIRM_S = 1.0


def declare_name_list(node: Node, name: str, description: str) -> list[str]:
    """A string-array parameter whose default is ``['']``, read as no names. It has a value so that a
    dump of the node's parameters works (a parameter without one makes the get_parameters service
    answer nothing at all), and rclpy cannot declare an empty string array."""
    value = node.declare_parameter(name, [""], ParameterDescriptor(description=description + " (default ['']: none)"))
    return [str(v) for v in value.value if str(v)]


def required_roles(scenario, ns: str) -> set[tuple[str, str]]:  # noqa: ANN001 - a Scenario
    """(namespace, role) of the participants a run of ``scenario`` cannot start without: the nodes that
    consume the lock-step's data (the payload, the magnetometer, the coning estimator) under each
    payload namespace (a single payload: the flight node's own namespace ``ns``; a coupled run: aft
    and forward beside it), and in a coupled run the coupled tether node (in tether beside it). A tether node is not required:
    its force is the payload's claimed input, so whoever publishes it (the graph's tether_node or a
    user's node) is waited for through the payload. Optional participants (the recorder, the
    visualization node, a tether node) are waited for once they have announced themselves, or by
    name (parameter ``participants``)."""
    roles = ["payload", "magnetometer", "coning"]
    if scenario.coupled.enabled:
        def beside(name: str) -> str:
            return topics.sibling_namespace(ns, name).strip("/")

        out = {(beside(n), r) for n in topics.COUPLED_NAMESPACES for r in roles}
        return out | {(beside(topics.TETHER_NS), "coupled_tether")}
    return {(ns.strip("/"), r) for r in roles}


class FlightSequenceNode(GraphMember, Node):
    ROLE = "flight"
    SCENARIO_KEYS = ScenarioKeys(("flight.separation_end", "graph.rate", "graph.stall_warning_s", "graph.stall_abort",
                                  "graph.telemetry_rate_hz"))  # the /clock ticks within a step
    SIM_TIME = False  # it makes the flight clock from the wall clock
    LIVE_KEYS = ("graph.rate",)  # the pacing: applied from the next step on

    def __init__(self, **kwargs) -> None:  # noqa: ANN003
        super().__init__("flight_sequence_node", **kwargs)  # the clock source runs on wall time
        self._setup_member()
        self.extra_participants = declare_name_list(
            self, "participants",
            "further node names the clock waits for, besides the roles the scenario implies (every participant "
            "that announces itself before the start is waited for anyway): '<node>' in this node's namespace, "
            "'<ns>/<node>' in the namespace <ns> beside it, '/<ns>/<node>' absolute")
        self.required_roles = required_roles(self.scenario, self.ns)
        if standalone():
            roles = ", ".join(f"{role} under /{ns}" for ns, role in sorted(self.required_roles))
            self.get_logger().info(f"waiting for the participants ({roles}{''.join(', ' + n for n in self.extra_participants)}) "
                                   f"to announce themselves on {topics.PARTICIPANTS} and claim their inputs "
                                   f"before starting {topics.CLOCK}")
        f, g = self.scenario.flight, self.scenario.graph
        self.start_ns = timebase.to_ns(f.separation_start)
        self.sep_end_ns = timebase.to_ns(f.separation_end)
        self.end_ns = timebase.to_ns(f.end)
        self.step_ns = timebase.to_ns(g.step)
        #: the /clock period inside a step: the telemetry period (the payload checks that it divides graph.step)
        self.tick_ns = timebase.to_ns(1.0 / g.telemetry_rate_hz)
        self.rate = g.rate
        #: announced participants: fully qualified name -> their latest announcement
        self.announced: dict[str, dict] = {}
        #: the lock-step's participants (fixed when the clock starts) and their progress (ns)
        self.participants: list[str] = []
        self.progress: dict[str, int] = {}
        self.clock_pub = self.create_publisher(Clock, topics.CLOCK, qos.CLOCK)
        self.phase_pub = self.create_publisher(String, topics.PHASE, qos.PHASE)
        # liveliness: our run id out, the participants' presence in
        self.run_id = uuid.uuid4().hex[:12]
        self._alive_qos = qos.alive(g.participant_timeout_s)
        self.run_pub = self.create_publisher(Header, topics.RUN, self._alive_qos)
        self.run_pub.publish(Header(frame_id=self.run_id))
        self.create_subscription(Header, topics.RUN, self._on_run_id, self._alive_qos)
        self.alive: dict[str, int] = {}
        self._confirm_timer = None
        self._lost_at_ns = self.start_ns
        self.now_ns: int | None = None  # the last tick published
        self.boundary_ns: int | None = None  # the last step boundary ticked (the step it opened runs to target_ns)
        self.wall_start: float | None = None
        self.steps = 0
        self._pending_timer = None
        self._last_poll = time.monotonic()
        self._suspended_until = 0.0  # steady time until which a lapse is this process's own stall
        self._stall_s = 0.0
        self._waiting_since = time.monotonic()  # the stall watchdog: when the current wait began
        self._next_warning = self._waiting_since + g.stall_warning_s
        self.stall_warnings = 0  # warnings logged so far
        self.create_subscription(String, topics.PARTICIPANTS, self._on_announcement, qos.LATCHED_READER)
        self.claims.arm()  # the sync topics are claimed as participants announce them
        self._pace_ns = self.start_ns  # pacing: flight time ``_pace_ns`` was due at wall time ``wall_start``
        self.add_post_set_parameters_callback(self._on_parameters)
        self.create_timer(0.02, self._poll)  # start-up and paced stepping

    # -- the readiness handshake
    def _on_announcement(self, msg: String) -> None:
        a = parse_announcement(msg.data)
        if a is None or self.finished.done() or a["role"] == self.ROLE:
            return
        name = a["node"]
        known = self.announced.get(name)
        if known is not None and known["instance"] != a["instance"]:
            self.fail(f"a second node named {name} (pid {a.get('pid')}) announced itself on {topics.PARTICIPANTS} "
                      f"beside the participant {name} (pid {known.get('pid')}); each node of a run has its own name")
            return
        self.announced[name] = a
        if known is not None:
            return  # an update (ready, claims) of a participant already subscribed to
        if self.now_ns is not None:  # the lock-step is fixed: a late joiner may only listen
            self.get_logger().warning(f"{name} announced itself after the start of the clock: it is not waited for")
            return
        self.consume(Header, a["sync"], lambda m, n=name: self._on_sync(n, m), qos_profile=qos.LATCHED)
        self.create_subscription(Header, a["alive"], lambda m: None, self._alive_qos,
                                 event_callbacks=SubscriptionEventCallbacks(
                                     liveliness=lambda info, n=name: self._on_liveliness(n, info)))

    def _inputs_claimed(self) -> None:
        """The flight node's inputs are the participants' sync topics, claimed as they are announced
        (a second node with a participant's name is a second publisher there): nothing to announce."""

    def start_blockers(self) -> list[str]:
        """Why the clock cannot start yet, one phrase per reason (empty: it can)."""
        out = []
        present = {(a["ns"], a["role"]) for a in self.announced.values()}
        for ns, role in sorted(self.required_roles - present):
            out.append(f"no {role} node under /{ns} has announced itself on {topics.PARTICIPANTS}")
        # a participant by the namespace it announces and its name (a helper node may announce a
        # namespace other than its own: its sync topic's)
        named = {topics.join_name(a["ns"], n.rsplit("/", 1)[-1]) for n, a in self.announced.items()}
        for extra in self.extra_participants:
            if topics.participant_name(extra, self.ns) not in named:
                out.append(f"{extra} (parameter participants) has not announced itself")
        for name, a in sorted(self.announced.items()):
            if not a["ready"]:
                waits = a.get("waiting") or ["its inputs"]
                out.append(f"{name} has not claimed {', '.join(waits)} (no single matched publisher yet)")
            elif name not in self.progress:
                out.append(f"{name}'s sync on {a['sync']} has not arrived")
        if out:
            return out
        out += self._clock_blockers()
        return out

    def _clock_blockers(self) -> list[str]:
        """Every node that must hear the first /clock has a matched /clock subscription: the
        participants that claimed /clock and the claimed publishers that are not participants
        (a user's node in place of one of the graph's: it publishes when it hears the clock)."""
        me = self.get_fully_qualified_name()
        need = {n for n, a in self.announced.items() if topics.CLOCK in a["claims"]}
        need |= {c["node"] for a in self.announced.values() for c in a["claims"].values()
                 if c["node"] not in self.announced and c["node"] != me}
        subs: dict[str, int] = {}
        for info in self.get_subscriptions_info_by_topic(topics.CLOCK):
            n = endpoint_node(info)
            subs[n] = subs.get(n, 0) + 1
        out = [f"{n} has no {topics.CLOCK} subscription yet" for n in sorted(need - set(subs))]
        wanted = sum(subs.get(n, 0) for n in need)
        if not out and self.clock_pub.get_subscription_count() < wanted:
            out.append(f"{topics.CLOCK} has matched {self.clock_pub.get_subscription_count()} of the {wanted} "
                       f"subscriptions of {', '.join(sorted(need))}")
        return out

    # -- protocol
    def _all_at(self, t_ns: int) -> bool:
        return all(self.progress.get(n, -1) >= t_ns for n in self.participants)

    def _on_sync(self, name: str, data: bytes) -> None:
        self.progress[name] = max(self.progress.get(name, -1), cdr.stamp_ns(data))
        self._try_step()

    def _on_run_id(self, msg: Header) -> None:
        if msg.frame_id != self.run_id:
            self.fail(second_clock_message(self.run_id, msg.frame_id, self.context.get_domain_id()))

    def _on_abort(self, reason: str) -> None:
        """An abort heard on /flight/phase (``'<node>: <why>'``). One from a flight-sequence node is another
        graph's clock (a graph has one, and this node never hears its own before its run has ended): this
        node's participants may not have discovered that node yet, so it aborts in its own name, and they
        hear why their clock ended instead of seeing it vanish (seen: a payload node's "flight_sequence_node
        vanished" when the second clock heard the first's run id and both quit at once)."""
        node, _, why = reason.partition(": ")
        if node in (FLIGHT_NODE, self.get_name()):
            self.fail(f"another graph's {node} aborted: {why}")
            return
        super()._on_abort(reason)

    def _on_liveliness(self, name: str, info) -> None:  # noqa: ANN001 - QoSLivelinessChangedInfo
        if self._peer_in_process(name):
            return  # the in-process runner watches it, not DDS liveliness (ros/common.py)
        self.alive[name] = info.alive_count
        if info.alive_count_change < 0 and info.alive_count == 0 and not self.finished.done():
            if self._confirm_timer is None:  # a participant lost: confirm it a lease later
                self._lost_at_ns = self.now_ns or self.start_ns
                # A whole lease: a node killed at about the same time as a lapse elsewhere has lapsed
                # too by then (seen: a SIGKILLed magnetometer node reported 1 s after another node's
                # shared-memory lapse had begun, so a 1-s window named only the other node).
                wait = max(_CONFIRM_S, self.scenario.graph.participant_timeout_s)
                self._confirm_timer = self.create_timer(wait, self._confirm_lost,
                                                        clock=RclClock(clock_type=ClockType.STEADY_TIME))

    def _confirm_lost(self) -> None:
        """Abort naming the participants still without liveliness, a lease after the first loss.

        After a peer process is SIGKILLed, Fast DDS's shared-memory transport can hold up another
        process's liveliness for a moment (seen here: a killed magnetometer node reported as
        ``payload_node vanished``); the abort names who is still gone, not who lapsed first.
        """
        self.destroy_timer(self._confirm_timer)
        self._confirm_timer = None
        if self.finished.done():
            return
        if time.monotonic() < self._suspended_until:
            # This process did not run for longer than a lease (stopped, e.g. SIGSTOP, or starved):
            # the lapses are its own, and the participants have seen the clock vanish meanwhile.
            self.fail(f"{self.get_name()} itself did not run for {self._stall_s:.1f} s of wall time (stopped or "
                      f"starved; more than graph.participant_timeout_s = "
                      f"{self.scenario.graph.participant_timeout_s:g} s), so its participants saw the clock vanish; "
                      f"the run is incomplete")
            return
        gone = sorted(n for n, c in self.alive.items() if c == 0)
        if not gone:  # every lapse came back: no participant vanished
            self.get_logger().warning("a participant's liveliness lapsed and came back; the run goes on")
            return
        self.fail(f"participant(s) {', '.join(gone)} vanished (no liveliness for "
                  f"graph.participant_timeout_s = {self.scenario.graph.participant_timeout_s:g} s) at "
                  f"T+{self._lost_at_ns / 1e9:.1f} s; the run is incomplete")

    def _poll(self) -> None:
        now = time.monotonic()
        gap, self._last_poll = now - self._last_poll, now
        lease = self.scenario.graph.participant_timeout_s
        if gap > lease:  # this 20 ms timer did not run for a whole lease: we were stopped (or starved) ourselves
            self._stall_s = gap
            self._suspended_until = now + lease + 2 * _CONFIRM_S
        if self.finished.done():
            return
        if now >= self._next_warning:
            self._watchdog(now)
            if self.finished.done():
                return
        if self.now_ns is None:
            if not self.start_blockers():
                self.participants = sorted(self.announced)
                self.wall_start = time.monotonic()
                self._publish_phase("separation")
                self._emit(self.start_ns)
            return
        self._try_step()

    def stall_report(self) -> str | None:
        """Who the clock waits for and on what (None: nobody, e.g. it waits for the pace)."""
        if self.now_ns is None:
            blockers = self.start_blockers()
            return f"the clock has not started: {'; '.join(blockers)}" if blockers else None
        behind = [n for n in self.participants if self.progress.get(n, -1) < self.target_ns]
        if not behind:
            return None
        roots, downstream = [], []
        for name in behind:
            claims = self.announced[name]["claims"]
            waits = [f"{topic} from {c['node']}" for topic, c in sorted(claims.items())
                     if topic != topics.CLOCK and c["node"] not in behind]
            if not waits and any(c["node"] in behind for c in claims.values()):
                downstream.append(name)  # it waits on another participant that is behind
                continue
            done = self.progress.get(name, -1)
            at = f"done to T+{done / 1e9:.3f} s" if done >= self.start_ns else "not started"
            roots.append(f"{name} ({at}) waits on {', '.join(waits) if waits else topics.CLOCK}")
        if not roots:  # a cycle among the participants: name them all
            roots, downstream = [f"{n} (done to T+{self.progress.get(n, -1) / 1e9:.3f} s)" for n in behind], []
        more = f" (downstream of it: {', '.join(downstream)})" if downstream else ""
        return (f"the clock waits at T+{self.now_ns / 1e9:.3f} s for the step to T+{self.target_ns / 1e9:.3f} s: "
                f"{'; '.join(roots)}{more}")

    def _watchdog(self, now: float) -> None:
        g = self.scenario.graph
        self._next_warning = now + g.stall_warning_s
        report = self.stall_report()
        if report is None:
            return
        waited = now - self._waiting_since
        line = f"stalled for {waited:.1f} s of wall time (graph.stall_warning_s = {g.stall_warning_s:g} s): {report}"
        if g.stall_abort:
            self.fail(line + " (graph.stall_abort)")
        else:
            self.stall_warnings += 1
            self.get_logger().warning(line)

    def _on_parameters(self, params: list) -> None:  # noqa: ANN001 - rclpy Parameters, already accepted
        for p in params:
            if p.name == "graph.rate":
                if self.now_ns is not None:  # re-anchor: the new pace counts from now
                    self._pace_ns, self.wall_start = self.now_ns, time.monotonic()
                self.rate = float(p.value)
                self.get_logger().info(f"graph.rate = {self.rate:g} from T+{(self.now_ns or self.start_ns) / 1e9:.1f} s")

    @property
    def target_ns(self) -> int:
        """The end of the step the last boundary opened: every participant reaches it before the next tick."""
        return step_end(self.boundary_ns if self.boundary_ns is not None else self.start_ns,
                        self.start_ns, self.step_ns, self.end_ns)

    def _try_step(self) -> None:
        """Tick on while every participant has finished the current step: the ticks inside it at
        the telemetry period, then its end, the boundary that opens the next step (module docstring)."""
        while self.now_ns is not None and not self.finished.done():
            target = self.target_ns
            if not self._all_at(target):
                return  # a sync or the 20 ms poll timer comes back
            if self.now_ns >= self.end_ns:
                self._publish_phase(PHASE_END)
                self.finished.set_result(True)
                return
            nxt = min(self.now_ns + self.tick_ns, target)
            if self.rate > 0:  # pace: T - T0 = rate * wall time, tick by tick
                due = self.wall_start + (nxt - self._pace_ns) / 1e9 / self.rate
                if time.monotonic() < due:
                    return  # the 20 ms poll timer comes back
            self._emit(nxt, boundary=nxt == target)

    def _emit(self, t_ns: int, *, boundary: bool = True) -> None:
        """Publish the tick ``t_ns``; a ``boundary`` tick opens the next lock-step (``steps`` counts them)."""
        self.now_ns = t_ns
        self._waiting_since = time.monotonic()
        self._next_warning = self._waiting_since + self.scenario.graph.stall_warning_s
        self.clock_pub.publish(Clock(clock=timebase.to_msg(t_ns)))
        if boundary:
            self.boundary_ns = t_ns
            self.steps += 1
            # after the tick: a recorder logs the phase at the boundary it belongs to, whether it
            # takes the clock from the tick's subscription or from the publisher (tap)
            if self.start_ns < t_ns and t_ns - self.step_ns < self.sep_end_ns <= t_ns:
                self._publish_phase("separation_complete")

    def _publish_phase(self, phase: str) -> None:
        self.phase_pub.publish(String(data=phase))
        self.get_logger().info(f"phase {phase} at T+{(self.now_ns or self.start_ns) / 1e9:.1f} s")


def main(args: list[str] | None = None) -> int:
    own = ("participants",)  # its parameter that is not a scenario key
    return (check_ros_arguments(args, node="flight_sequence_node", own=own, sim_time=False)
            or run_node(FlightSequenceNode, args, own=own))


if __name__ == "__main__":
    raise SystemExit(main())
