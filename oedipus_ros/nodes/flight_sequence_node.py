"""flight_sequence_node: owns /clock and the flight phases, drives the lock-step.

Publishes rosgraph_msgs/Clock on /clock (flight time T, s) from
flight.separation_start to flight.end in steps of graph.step, and
std_msgs/String on /flight/phase (transient-local): ``separation`` at the
start, ``separation_complete`` at flight.separation_end, ``end`` when every
participant has finished the last step. The clock advances only when every
participant (``participants`` parameter: node names under the payload
namespace) has published its sync at the current time; with graph.rate > 0 it
also waits for the wall clock (rate x real time), so paced and fast runs
produce identical messages.

Liveliness: it publishes ``/flight/run`` (its run id, DDS automatic liveliness)
and watches each participant's ``<ns>/alive/<name>``; a participant that was
there and vanishes (killed, or ended before the run did) aborts the run with
``aborted: flight_sequence_node: participant(s) ... vanished`` on
/flight/phase, after at most graph.participant_timeout_s + 1 s of wall time (the
second: a lost participant is confirmed before it is named). A
second flight clock (another run id on /flight/run) aborts too. Participants in the same
process (the in-process mission) are not watched over DDS liveliness (:mod:`oedipus_ros.ros.common`).
"""

from __future__ import annotations

import time
import uuid

from rclpy.clock import Clock as RclClock
from rclpy.clock import ClockType
from rclpy.event_handler import SubscriptionEventCallbacks
from rclpy.node import Node
from rosgraph_msgs.msg import Clock
from std_msgs.msg import Header, String

from .. import cdr
from ..ros import qos, timebase, topics
from ..ros.common import GraphMember, second_clock_message
from ..ros.lockstep import PHASE_END, run_node, standalone
from ..ros.params import check_ros_arguments, declare

DEFAULT_PARTICIPANTS = ["tether_node", "payload_node", "magnetometer_node", "coning_node"]
#: wall seconds between a participant's loss of liveliness and the abort naming those still gone
_CONFIRM_S = 1.0


class FlightSequenceNode(GraphMember, Node):
    def __init__(self, **kwargs) -> None:  # noqa: ANN003
        super().__init__("flight_sequence_node", **kwargs)  # the clock source runs on wall time
        self._setup_member()
        self.participants = list(declare(self, "participants", DEFAULT_PARTICIPANTS,
                                         "node names (under the payload namespace, or '<ns>/<node>') the clock "
                                         "waits for"))
        if self.scenario.coupled.enabled and self.participants == DEFAULT_PARTICIPANTS:
            self.participants = list(topics.COUPLED_PARTICIPANTS)  # both payload namespaces and /tether
        if standalone():
            self.get_logger().info(f"waiting for the participants {', '.join(self.participants)} under /{self.ns} "
                                   f"(their {topics.sync_topic(self.ns, '<name>')}) before starting {topics.CLOCK}")
        f, g = self.scenario.flight, self.scenario.graph
        self.start_ns = timebase.to_ns(f.separation_start)
        self.sep_end_ns = timebase.to_ns(f.separation_end)
        self.end_ns = timebase.to_ns(f.end)
        self.step_ns = timebase.to_ns(g.step)
        self.rate = g.rate
        self.progress: dict[str, int] = {}
        self.clock_pub = self.create_publisher(Clock, topics.CLOCK, qos.CLOCK)
        self.phase_pub = self.create_publisher(String, topics.PHASE, qos.PHASE)
        for name in self.participants:
            self.create_subscription(Header, topics.sync_topic(*topics.split_participant(name, self.ns)),
                                     lambda m, n=name: self._on_sync(n, m), qos.LATCHED, raw=True)
        # liveliness: our run id out, the participants' presence in
        self.run_id = uuid.uuid4().hex[:12]
        alive = qos.alive(g.participant_timeout_s)
        self.run_pub = self.create_publisher(Header, topics.RUN, alive)
        self.run_pub.publish(Header(frame_id=self.run_id))
        self.create_subscription(Header, topics.RUN, self._on_run_id, alive)
        self.alive: dict[str, int] = {}
        self._confirm_timer = None
        self._lost_at_ns = self.start_ns
        for name in self.participants:
            self.create_subscription(Header, topics.alive_topic(*topics.split_participant(name, self.ns)),
                                     lambda m: None, alive,
                                     event_callbacks=SubscriptionEventCallbacks(
                                         liveliness=lambda info, n=name: self._on_liveliness(n, info)))
        self.now_ns: int | None = None
        self.wall_start: float | None = None
        self.steps = 0
        self._pending_timer = None
        self.create_timer(0.02, self._poll)  # start-up and paced stepping

    # -- protocol
    def _all_at(self, t_ns: int) -> bool:
        return len(self.progress) == len(self.participants) and min(self.progress.values()) >= t_ns

    def _on_sync(self, name: str, data: bytes) -> None:
        self.progress[name] = max(self.progress.get(name, -1), cdr.stamp_ns(data))
        self._try_step()

    def _on_run_id(self, msg: Header) -> None:
        if msg.frame_id != self.run_id:
            self.fail(second_clock_message(self.run_id, msg.frame_id, self.context.get_domain_id()))

    def _on_liveliness(self, name: str, info) -> None:  # noqa: ANN001 - QoSLivelinessChangedInfo
        if self._peer_in_process(name):
            return  # the in-process runner watches it, not DDS liveliness (ros/common.py)
        self.alive[name] = info.alive_count
        if info.alive_count_change < 0 and info.alive_count == 0 and not self.finished.done():
            if self._confirm_timer is None:  # a participant lost: confirm it after _CONFIRM_S
                self._lost_at_ns = self.now_ns or self.start_ns
                self._confirm_timer = self.create_timer(_CONFIRM_S, self._confirm_lost,
                                                        clock=RclClock(clock_type=ClockType.STEADY_TIME))

    def _confirm_lost(self) -> None:
        """Abort naming the participants still without liveliness, ``_CONFIRM_S`` after the first loss.

        After a peer process is SIGKILLed, Fast DDS's shared-memory transport can hold up another
        process's liveliness for a moment (seen here: a killed magnetometer node reported as
        ``payload_node vanished``); the abort names who is still gone, not who lapsed first.
        """
        self.destroy_timer(self._confirm_timer)
        self._confirm_timer = None
        if self.finished.done():
            return
        gone = sorted(n for n, c in self.alive.items() if c == 0)
        if not gone:  # every lapse came back: no participant vanished
            self.get_logger().warning("a participant's liveliness lapsed and came back; the run goes on")
            return
        self.fail(f"participant(s) {', '.join(gone)} vanished (no liveliness for "
                  f"graph.participant_timeout_s = {self.scenario.graph.participant_timeout_s:g} s) at "
                  f"T+{self._lost_at_ns / 1e9:.1f} s; the run is incomplete")

    def _poll(self) -> None:
        if self.finished.done():
            return
        if self.now_ns is None:
            ready = len(self.progress) == len(self.participants)
            if ready and self.clock_pub.get_subscription_count() >= len(self.participants):
                self.wall_start = time.monotonic()
                self._publish_phase("separation")
                self._emit(self.start_ns)
            return
        self._try_step()

    def _try_step(self) -> None:
        if self.now_ns is None or self.finished.done() or not self._all_at(self.now_ns):
            return
        if self.now_ns >= self.end_ns:
            self._publish_phase(PHASE_END)
            self.finished.set_result(True)
            return
        nxt = min(self.now_ns + self.step_ns, self.end_ns)
        if self.rate > 0:  # pace: T - T0 = rate * wall time
            due = self.wall_start + (nxt - self.start_ns) / 1e9 / self.rate
            if time.monotonic() < due:
                return  # the 20 ms poll timer comes back
        self._emit(nxt)

    def _emit(self, t_ns: int) -> None:
        self.now_ns = t_ns
        self.steps += 1
        if self.start_ns < t_ns and t_ns - self.step_ns < self.sep_end_ns <= t_ns:
            self._publish_phase("separation_complete")
        self.clock_pub.publish(Clock(clock=timebase.to_msg(t_ns)))

    def _publish_phase(self, phase: str) -> None:
        self.phase_pub.publish(String(data=phase))
        self.get_logger().info(f"phase {phase} at T+{(self.now_ns or self.start_ns) / 1e9:.1f} s")


def main(args: list[str] | None = None) -> int:
    own = ("participants",)  # its parameter that is not a scenario key
    return check_ros_arguments(args, node="flight_sequence_node", own=own) or run_node(FlightSequenceNode, args)


if __name__ == "__main__":
    raise SystemExit(main())
