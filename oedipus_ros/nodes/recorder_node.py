"""recorder_node: records a run to one MCAP file, as rosbag2's MCAP storage does.

Subscribes raw (serialized) to every data topic of the graph and /clock (or ``record.topics``:
resolved names) under its namespace (a coupled run's recorder, in /flight: those of the namespaces
beside it; ``record.include_internal`` adds the coordination topics /flight/phase and ``<ns>/sync/*``) and
writes the CDR bytes unchanged through :class:`oedipus_ros.bag.BagWriter`:
log time = receive time on the sim clock (never before flight.separation_start:
what arrives before the first /clock reached the recorder, such as the first
syncs, the first /clock and the first phase, belongs to the start of the
flight; a /clock tick at the time it sets), publish time = the header stamp where there is one. It takes part in the lock-step (its sync reports the
stamp up to which every dense topic has arrived), so the clock cannot outrun
it and nothing is lost. The run manifest (scenario, every parameter, package
version, git commit, seed, wall-clock start) is written when the file opens;
Ctrl-C, SIGTERM and the end of the run close the file properly (node teardown),
and a killed recorder leaves every complete chunk readable.

Default file name: :func:`oedipus_ros.bag.names.default_bag_path` (sub-second UTC time and the
process id: unique per run). ``record.overwrite`` replaces an existing file. A write error (disk
full) stops the recording: the node keeps the BagError (file, byte offset, OS error) in
``write_error`` and resolves ``finished`` with False; what was written stays readable. The
in-process mission raises it (``oedipus-mission`` prints one line, exit 2); a recorder process's
``main`` returns 2 after the one line ``recorder_node: error: <file>: ... byte offset ...``. Nothing escapes a callback (rclpy would log a traceback).

In one process with the publishers (``oedipus-mission``), :meth:`RecorderNode.tap_in_process` takes
their messages from the publishing call instead of a DDS subscription (:mod:`oedipus_ros.ros.tap`):
the same bytes, the same per-message code; the clock is then the last /clock the flight-sequence
node published (what the subscription's TimeSource would hold once /clock has reached it), so log
times are those of a recorder that receives every message after the /clock it follows. What the
nodes published while they were built (their first syncs, latched) comes from the publishers'
late-reader history (:meth:`~oedipus_ros.ros.tap.TapPublisher.attach`), as a subscription gets it.
"""

from __future__ import annotations

from pathlib import Path
import struct
import sys
from typing import TYPE_CHECKING

from rclpy.node import Node

from ..bag import BagWriter, build_manifest, QosProfileInfo
from ..bag.names import default_bag_path
from ..errors import BagError, ParameterError
from ..graph_names import is_internal_topic
from ..ros import qos, timebase, topics
from ..ros.common import GraphMember
from ..ros.lockstep import run_node, standalone
from ..ros.params import check_ros_arguments, EVERY_KEY, ScenarioKeys
from ..ros.tap import TapPublisher

if TYPE_CHECKING:
    from collections.abc import Callable, Iterable

    from rclpy.publisher import Publisher
    from rclpy.subscription import Subscription

_HEADER_FIRST = {"geometry_msgs/msg/Vector3Stamped", "geometry_msgs/msg/QuaternionStamped",
                 "sensor_msgs/msg/JointState", "sensor_msgs/msg/MagneticField", "std_msgs/msg/Header",
                 "rosgraph_msgs/msg/Clock", "trajectory_msgs/msg/JointTrajectory"}


_STAMP = struct.Struct("<iI")  # builtin_interfaces/Time after the 4-byte CDR encapsulation


def _qos_info(profile) -> QosProfileInfo:  # noqa: ANN001 - rclpy QoSProfile
    return QosProfileInfo(reliability=profile.reliability.name.lower(), durability=profile.durability.name.lower(),
                          history=profile.history.name.lower(), depth=int(profile.depth))


_WRITE_ERRORS: list[BagError] = []  # of this process's recorders, for main()


class RecorderNode(GraphMember, Node):
    ROLE = "recorder"
    SCENARIO_KEYS = ScenarioKeys((EVERY_KEY,))  # its manifest holds the whole scenario

    def __init__(self, **kwargs) -> None:  # noqa: ANN003
        super().__init__("recorder_node", **kwargs)
        self._setup_member()
        rec = self.scenario.record
        coupled = self.scenario.coupled.enabled  # both payload namespaces, the profiles, the line state
        # The graph's topics under this node's namespace (a coupled run: the namespaces beside it),
        # each by its resolved name (this node's remaps apply): the names it subscribes and records.
        parent = topics.parent_namespace(self.ns)
        listed = topics.coupled_graph_topics(parent=parent) if coupled else topics.graph_topics(self.ns)
        registry = {self.resolve_topic_name(t): entry for t, entry in listed.items()}
        named = [t.strip() for t in rec.topics.split(",") if t.strip()]
        # coordination traffic only on request: its count and padding depend on the process layout
        wanted = named or [t for t in registry if rec.include_internal or not is_internal_topic(t)]
        unknown = [t for t in wanted if t not in registry]
        if unknown:
            raise ParameterError(f"record.topics: unknown topic(s) {unknown}; known: {', '.join(registry)}")
        self.path = Path(rec.path) if rec.path else default_bag_path(self.scenario.name, rec.layout)
        self.write_error: BagError | None = None
        manifest = build_manifest(self.scenario)
        try:
            self.writer = BagWriter(self.path, layout=rec.layout, manifest=manifest,
                                    chunk_size=rec.chunk_size_kib * 1024, overwrite=rec.overwrite)
        except Exception as exc:  # BagError names the file and the OS error
            raise ParameterError(f"record.path: {exc}") from None
        names = self.topic_names(topics.ns_topics(self.ns))
        if coupled:
            self.dense = [t for t in map(self.resolve_topic_name, topics.coupled_dense_topics(parent)) if t in wanted]
        else:
            self.dense = [names[k] for k in topics.DENSE_KEYS if names[k] in wanted]
        # the latest stamp of each dense topic (-1: none yet); the sync reports their minimum
        self._dense_last = [-1] * len(self.dense)
        self.start_ns = timebase.to_ns(self.scenario.flight.separation_start)
        self.end_ns = timebase.to_ns(self.scenario.flight.end)
        self.step_ns = timebase.to_ns(self.scenario.graph.step)
        self._clock_from_tap = [False]  # set by tap_in_process (a list: no node <-> clock cycle)
        self._now = self._sim_clock()
        self._on: dict[str, Callable[[bytes], None]] = {}  # topic -> the per-message callback
        self._subs: dict[str, Subscription] = {}  # topic -> its raw subscription, while it has one
        for topic in wanted:
            type_name, cls, profile = registry[topic]
            self.writer.add_topic(topic, type_name, qos=_qos_info(profile))
            self._on[topic] = on = self._callback(topic, type_name)
            latched = profile.durability == qos.LATCHED.durability
            # latched topics with many writers (/flight/phase): a reader deep enough for a burst of them
            wanted_qos = qos.LATCHED_READER if latched else profile if topic == topics.CLOCK else qos.INPUT
            if standalone() and topic in self.dense:
                # a process of its own: ready once each dense topic's publisher is matched and claimed
                # (volatile data: what is published before would not reach it)
                self._subs[topic] = self.consume(cls, topic, on, qos_profile=wanted_qos)
            else:
                self._subs[topic] = self.create_subscription(cls, topic, on, wanted_qos, raw=True)
        self.declare_ready()

    def tap_in_process(self, nodes: "Iterable[Node]") -> list[str]:
        """Record from the publishers of ``nodes`` (this process's graph, this node included) directly.

        A recorded topic is tapped when every publisher of it among ``nodes`` is a
        :class:`~oedipus_ros.ros.tap.TapPublisher` (the graph's nodes, not a test probe), and only
        if /clock is published there (the tapped messages' log times follow it); its subscription
        is destroyed. Call before spinning. Returns the tapped topics (empty: nothing changed).
        """
        pubs: dict[str, list[Publisher]] = {}
        for node in nodes:
            for pub in node.publishers:
                pubs.setdefault(pub.topic_name, []).append(pub)
        clocks = pubs.get(topics.CLOCK, [])
        if not clocks or not all(isinstance(p, TapPublisher) and not p.tapped for p in clocks):
            return []
        tapped = [t for t, found in pubs.items() if t in self._subs
                  and all(isinstance(p, TapPublisher) and not p.tapped for p in found)]
        cell, unpack, ns_per_s = self._clock_cell, _STAMP.unpack_from, timebase.NS
        record_clock = self._on.get(topics.CLOCK) if topics.CLOCK in tapped else None

        def on_clock(data: bytes) -> None:  # before anyone can publish for the new time
            sec, nsec = unpack(data, 4)
            t_ns = sec * ns_per_s + nsec
            if t_ns > cell[0]:
                cell[0] = t_ns
            if record_clock is not None:
                record_clock(data)

        self._clock_from_tap[0] = True
        for pub in clocks:
            pub.attach(on_clock)
        for topic in tapped:
            # nothing has spun yet: the subscription holds what the nodes published while they were
            # built (latched state only: nothing is published on a volatile topic before the first
            # /clock), and each latched publisher hands the same messages to its tap first
            self.destroy_subscription(self._subs.pop(topic))
            if topic != topics.CLOCK:
                for pub in pubs[topic]:
                    pub.attach(self._on[topic])
        return sorted(tapped)

    def _sim_clock(self):  # noqa: ANN202 - (0) -> int, the sim clock now (ns)
        """A reader of this node's sim clock for the per-message path.

        The node's TimeSource sets the clock with ``ROSClock.set_ros_time_override`` on each
        /clock message; wrapping that method of this node's clock (an instance attribute, the
        TimeSource calls it through the instance) keeps the value in a Python int as it is set,
        so a message costs an int read instead of an rclpy call (~0.6 us each, ~117 k per
        flight). The value is the one ``get_now`` returns while sim time is active (the node
        forces use_sim_time); without the method (another rclpy), ``Clock.now()`` is read per message.
        """
        clock = self.get_clock()
        setter = getattr(clock, "set_ros_time_override", None)
        now = self._clock_cell = [clock.now().nanoseconds]
        from_tap = self._clock_from_tap
        if setter is None:
            return lambda _=0: now[0] if from_tap[0] else clock.now().nanoseconds

        def set_ros_time_override(time) -> None:  # noqa: ANN001 - rclpy Time
            setter(time)
            if not from_tap[0]:  # tapped: the flight node's /clock sets it (tap_in_process)
                now[0] = time.nanoseconds

        clock.set_ros_time_override = set_ros_time_override
        return now.__getitem__

    def _callback(self, topic: str, type_name: str):  # noqa: ANN202 - the subscription callback
        # Per message: the sim clock (_sim_clock) and one append to the chunk being built
        # (BagWriter.appender); the header stamps become publish times in bulk when the chunk is
        # laid out. Dense topics also read their stamp here for the lock-step sync.
        clock = self._now
        append = self.writer.appender(topic, stamped=type_name in _HEADER_FIRST)
        start = self.start_ns

        def on(data: bytes) -> None:
            now = clock(0)
            try:
                append(data, now if now > start else start)
            except BagError as exc:
                self._write_failed(exc)

        if topic == topics.CLOCK:
            unpack_clock = _STAMP.unpack_from

            def on_clock(data: bytes) -> None:
                # a tick is logged at the time it sets: the ticks inside a lock-step leave in a burst,
                # and this node's sim clock may already have taken the later ones
                sec, nsec = unpack_clock(data, 4)
                try:
                    append(data, sec * timebase.NS + nsec)
                except BagError as exc:
                    self._write_failed(exc)

            return on_clock
        if topic not in self.dense:
            return on
        slot = self.dense.index(topic)
        last, unpack, step, origin = self._dense_last, _STAMP.unpack_from, self.step_ns, self.start_ns

        def on_dense(data: bytes) -> None:
            now = clock(0)
            try:
                append(data, now if now > start else start)
            except BagError as exc:
                self._write_failed(exc)
                return
            sec, nsec = unpack(data, 4)
            stamp = sec * timebase.NS + nsec
            last[slot] = stamp
            if (stamp - origin) % step == 0 or stamp >= self.end_ns:  # a lock-step boundary sample
                done = min(last)
                if done >= 0:
                    self.sync.done(done)

        return on_dense

    def _write_failed(self, exc: BagError) -> None:
        if self.write_error is not None:
            return
        if not isinstance(exc, BagError):
            exc = BagError(str(exc), path=self.path)
        self.write_error = exc  # disk full: stop recording, end this node's run as failed
        _WRITE_ERRORS.append(exc)
        self.fail(str(exc))  # the others stop too; run_node prints this one line (file, offset)

    def destroy_node(self) -> None:
        self.writer.close()
        super().destroy_node()


def main(args: list[str] | None = None) -> int:
    rc = check_ros_arguments(args, node="recorder_node")
    if rc:
        return rc
    try:
        rc = run_node(RecorderNode, args)
    except BagError as exc:  # closing the file failed (at teardown): not reported by run_node
        if not _WRITE_ERRORS:
            print(f"recorder_node: error: {exc}", file=sys.stderr)
        _WRITE_ERRORS.append(exc)  # type: ignore[arg-type]
    # disk full while recording: run_node printed the one line (file and byte offset); exit 2
    return 2 if _WRITE_ERRORS else rc


if __name__ == "__main__":
    raise SystemExit(main())
