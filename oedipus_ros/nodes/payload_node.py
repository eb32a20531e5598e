"""payload_node: integrates the flexible payload with the core's stepping API.

Topic names are relative to the node's namespace <ns> (/clock is global).
Subscribes /clock and <ns>/tether/force (inertial force held over the step that
starts at its stamp). A /clock tick on a step boundary T opens the step [T, T + graph.step]
(:func:`oedipus_ros.ros.lockstep.step_end`; the ticks inside a step come after it and start
nothing): it integrates the step holding that inertial force (the torque is recomputed from the
attitude inside the integrator), and publishes every telemetry sample in (T, T + graph.step]:

- <ns>/attitude          geometry_msgs/QuaternionStamped, body -> inertial
- <ns>/angular_velocity  geometry_msgs/Vector3Stamped, body frame, rad/s
- <ns>/angular_momentum  geometry_msgs/Vector3Stamped, inertial frame, N m s
- <ns>/boom_modes        sensor_msgs/JointState, modal coordinates (1) and rates (1/s)
- <ns>/energy            geometry_msgs/Vector3Stamped, x = kinetic J, y = strain J, z = dissipation W

Coupled mode (a coupled scenario, under /aft or /forward): instead of a held force it
takes <ns>/tether/force_profile (trajectory_msgs/JointTrajectory from the coupled
tether node: the inertial line force, and for the forward payload the spool's axial
momentum, sampled over the step that starts at its stamp) and integrates its own
equations with the cubic-spline interpolated profile
(:class:`oedipus_ros.coupled.exchange.DrivenPayload`); the same telemetry out (the
forward payload's angular momentum includes the spool's relative momentum).
"""

from __future__ import annotations

import math

from geometry_msgs.msg import QuaternionStamped, Vector3Stamped
import numpy as np
from rclpy.node import Node
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from trajectory_msgs.msg import JointTrajectory

from .. import cdr
from ..coupled.exchange import DrivenPayload, ForceProfile
from ..dynamics.integrate import Stepper, Trajectory
from ..errors import IntegrationError, OedipusError, ParameterError
from ..ros import qos, timebase, topics
from ..ros.common import build_part, coupled_member, GraphMember
from ..ros.lockstep import run_node, step_end
from ..ros.params import check_ros_arguments, COUPLED_BUILD_KEYS, ScenarioKeys
from ..scenario.build import build_payload_part


class PayloadNode(GraphMember, Node):
    ROLE = "payload"
    SCENARIO_KEYS = ScenarioKeys(("payload.inertia", "payload.mass", "booms", "damping", "spin", "initial", "integrator",
                                  "tether.attachment", "graph.telemetry_rate_hz"),
                                 coupled=(*COUPLED_BUILD_KEYS, "graph.telemetry_rate_hz"))

    def __init__(self, **kwargs) -> None:  # noqa: ANN003 - rclpy Node kwargs
        super().__init__("payload_node", **kwargs)
        self._setup_member()
        if self.scenario.coupled.enabled:
            self._setup_coupled()
            return
        t = self.topic_names(topics.RELATIVE_TOPICS)  # resolved: namespace and remaps
        self.log_waiting({topics.CLOCK: "flight_sequence_node", t["tether_force"]: "tether_node"})
        self.sim = build_part(build_payload_part, self.scenario)  # the payload only: no tether profile, no field
        sim = self.sim
        self.stepper = Stepper(sim.model, sim.state0, options=sim.options)
        self.offset_ns = timebase.to_ns(sim.flight_time_offset)
        self.end_ns = timebase.to_ns(self.scenario.flight.end)
        self.period_ns = timebase.to_ns(1.0 / self.scenario.graph.telemetry_rate_hz)
        self.t_ns = self.offset_ns  # state time (flight time)
        self.target_ns = self.offset_ns
        self.forces: dict[int, np.ndarray] = {}
        self.published_initial = False
        self.names = [lab.joint_name for lab in sim.model.coefficients.labels]
        fr = topics.frames(self.ns)
        self.frame_inertial, self.frame_body = fr["inertial"], fr["body"]
        self._create_telemetry_publishers()
        self.force_topic = t["tether_force"]  # its resolved name (messages, claims)
        self.step_ns = timebase.to_ns(self.scenario.graph.step)
        self.consume(Vector3Stamped, topics.RELATIVE_TOPICS["tether_force"], self._on_force)
        self.consume(Clock, topics.CLOCK, self._on_clock, raw=False, qos_profile=qos.CLOCK)
        self.declare_ready()

    def _create_telemetry_publishers(self) -> None:
        """The five telemetry publishers (names relative to the namespace) and their CDR layouts (both modes)."""
        t = topics.RELATIVE_TOPICS
        self.pub_att = self.create_publisher(QuaternionStamped, t["attitude"], qos.DATA)
        self.pub_w = self.create_publisher(Vector3Stamped, t["angular_velocity"], qos.DATA)
        self.pub_h = self.create_publisher(Vector3Stamped, t["angular_momentum"], qos.DATA)
        self.pub_q = self.create_publisher(JointState, t["boom_modes"], qos.DATA)
        self.pub_e = self.create_publisher(Vector3Stamped, t["energy"], qos.DATA)
        # per-message path: CDR bytes out (oedipus_ros/cdr.py), no message objects
        self._cdr_att = cdr.StampedLayout(self.frame_inertial, 4)
        self._cdr_body = cdr.StampedLayout(self.frame_body, 3)
        self._cdr_inertial = cdr.StampedLayout(self.frame_inertial, 3)
        self._cdr_q = cdr.JointStateLayout(self.frame_body, self.names, len(self.names), len(self.names))
        # The bytes go through each publisher's ``send`` (ros/tap.py): the handle's publish_raw,
        # what Publisher.publish does for bytes without its type checks and handle context
        # manager per message (~1 us of 5 x 13.6 k per flight), plus an in-process recorder's tap.
        self._pubs = (self.pub_att, self.pub_w, self.pub_h, self.pub_q, self.pub_e)

    def _on_force(self, data: bytes) -> None:
        t_ns, f = cdr.unpack_stamped(data, 3)
        topic = self.force_topic
        if t_ns == self.end_ns:
            return  # a publisher that answers every /clock, the last one too: no step starts there
        if not all(map(math.isfinite, f)):
            self.input_fault(topic, t_ns, list(f), "a non-finite tether force")
        elif t_ns < self.t_ns and (t_ns - self.offset_ns) % self.period_ns == 0 and (t_ns - self.offset_ns) % self.step_ns:
            # a publisher that answers every /clock, the ticks inside a step too: those come after the
            # step was integrated with the force stamped at its start, and change nothing
            return
        elif (t_ns - self.offset_ns) % self.step_ns or t_ns < self.t_ns or t_ns >= self.end_ns:
            self.input_fault(topic, t_ns, list(f), f"a tether force stamped off the lock-step grid "
                             f"(T+{self.offset_ns / 1e9:g} s + k x graph.step = {self.step_ns / 1e9:g} s, before "
                             f"flight.end, from T+{self.t_ns / 1e9:g} s on)")
        elif t_ns in self.forces:
            self.claims.check(topic)  # a second publisher is the likely cause: name it if the graph shows it
            self.input_fault(topic, t_ns, list(f), "a second tether force for one step")
        if self.finished.done():
            return
        self.forces[t_ns] = np.array(f)
        self._advance()

    def _on_clock(self, msg: Clock) -> None:
        now = timebase.from_msg(msg.clock)
        t = step_end(now, self.offset_ns, self.step_ns, self.end_ns)  # the end of the step this tick is in
        if t > self.target_ns:
            self.target_ns = t
        if not self.published_initial and now >= self.offset_ns:
            self._publish(Trajectory(self.sim.model, np.array([0.0]), self.sim.state0.vector[None, :]), [self.offset_ns])
            self.published_initial = True
            self.sync.done(self.offset_ns)
        self._advance()

    def _advance(self) -> None:
        """Integrate step by step while the force for the current step is known (lock-step)."""
        while self.t_ns < self.target_ns and not self.finished.done():
            force = self.forces.get(self.t_ns)
            if force is None:
                return  # wait for the tether force of this step
            # The force holds until the next one starts: one step at a time.
            nxt = min((k for k in self.forces if k > self.t_ns), default=self.target_ns)
            t1 = min(self.target_ns, nxt)
            n = (t1 - self.t_ns) // self.period_ns
            if n < 1 or (t1 - self.t_ns) % self.period_ns:
                self.fail(
                    f"step {self.t_ns / 1e9:.3f}..{t1 / 1e9:.3f} s is not a multiple of the telemetry period "
                    f"{self.period_ns / 1e9:g} s (graph.step / graph.telemetry_rate_hz)")
                return
            try:
                tr = self.stepper.step((t1 - self.t_ns) / 1e9, force, n_samples=int(n))
            except IntegrationError as exc:
                self.fail(f"integration failed at flight time T+{exc.time + self.sim.flight_time_offset:.3f} s: {exc}")
                return
            stamps = [self.t_ns + (k + 1) * self.period_ns for k in range(int(n))]
            self._publish(tr, stamps)
            del self.forces[self.t_ns]
            self.t_ns = t1
            self.sync.done(t1)

    # -- coupled mode ------------------------------------------------------------------------------
    def _setup_coupled(self) -> None:
        which = self.ns_leaf  # the payload is the namespace's last part: /aft, /outer/forward
        if which not in topics.COUPLED_NAMESPACES:
            raise ParameterError(f"coupled.enabled: a payload node of a coupled run runs in a namespace named aft "
                                  f"or forward, not /{self.ns} (-r __ns:=/aft)")
        self.coupled, self.sim = build_part(coupled_member, self.scenario, which)
        sim = self.sim
        opts = self.coupled.options
        self.driven = DrivenPayload(sim.setup.model, which, sim.state0.vector, rtol=opts.rtol, atol=opts.atol,
                                    method=opts.method)
        tether = topics.join_name(topics.sibling_namespace(self.ns, topics.TETHER_NS), "tether_node")
        self.log_waiting({topics.CLOCK: "flight_sequence_node",
                          self.resolve_topic_name(topics.FORCE_PROFILE): tether})
        self.offset_ns = timebase.to_ns(sim.flight_time_offset)
        self.end_ns = timebase.to_ns(self.scenario.flight.end)
        self.period_ns = timebase.to_ns(1.0 / self.scenario.graph.telemetry_rate_hz)
        self.t_ns = self.offset_ns
        self.target_ns = self.offset_ns
        self.profiles: dict[int, object] = {}
        self.step_ns = timebase.to_ns(self.scenario.graph.step)
        self.published_initial = False
        self.names = [lab.joint_name for lab in sim.model.coefficients.labels]
        fr = topics.frames(self.ns)
        self.frame_inertial, self.frame_body = fr["inertial"], fr["body"]
        self._create_telemetry_publishers()
        self.consume(JointTrajectory, topics.FORCE_PROFILE, self._on_profile)
        self.consume(Clock, topics.CLOCK, self._on_clock_coupled, raw=False, qos_profile=qos.CLOCK)
        self.declare_ready()

    def _on_profile(self, data: bytes) -> None:
        t0, rel, pos = cdr.unpack_trajectory(data)
        t = (t0 + rel - self.offset_ns) / 1e9
        spool = pos[:, 3] if pos.shape[1] > 3 else np.zeros(len(t))
        self.profiles[t0] = (int(t0 + rel[-1]), ForceProfile(t, pos[:, 0:3], spool, np.zeros(len(t))))
        self._advance_coupled()

    def _on_clock_coupled(self, msg: Clock) -> None:
        now = timebase.from_msg(msg.clock)
        t = step_end(now, self.offset_ns, self.step_ns, self.end_ns)  # the end of the step this tick is in
        if t > self.target_ns:
            self.target_ns = t
        if not self.published_initial and now >= self.offset_ns:
            y0 = self.sim.state0.vector[None, :]
            p0 = None
            if self.ns_leaf == "forward":
                m = self.sim.setup.model
                p0 = np.array([m.config.spool.inertia * (y0[0, 4:7] @ np.asarray(m.config.spool.axis))])
            self._publish(self.driven.trajectory(np.array([0.0]), y0, p0), [self.offset_ns])
            self.published_initial = True
            self.sync.done(self.offset_ns)
        self._advance_coupled()

    def _advance_coupled(self) -> None:
        """Integrate each step whose profile is here, up to the clock (lock-step)."""
        while self.t_ns < self.target_ns and not self.finished.done():
            entry = self.profiles.get(self.t_ns)
            if entry is None:
                return  # wait for the tether node's profile of this step
            t1, profile = entry
            if t1 > self.target_ns:
                return
            n = (t1 - self.t_ns) // self.period_ns
            if n < 1 or (t1 - self.t_ns) % self.period_ns:
                self.fail(f"step {self.t_ns / 1e9:.3f}..{t1 / 1e9:.3f} s is not a multiple of the telemetry period "
                          f"{self.period_ns / 1e9:g} s (graph.step / graph.telemetry_rate_hz)")
                return
            stamps = [self.t_ns + (k + 1) * self.period_ns for k in range(int(n))]
            try:
                tr = self.driven.step(profile, (np.array(stamps, dtype=np.int64) - self.offset_ns) / 1e9)
            except OedipusError as exc:
                self.fail(f"integration failed at flight time T+{self.t_ns / 1e9:.3f} s: {exc}")
                return
            self._publish(tr, stamps)
            del self.profiles[self.t_ns]
            self.t_ns = t1
            self.sync.done(t1)

    def _publish(self, tr: Trajectory, stamps: list[int]) -> None:
        quat = tr.quat
        H, w = tr.h_inertial.tolist(), tr.omega.tolist()
        energy = np.stack([tr.kinetic_energy, tr.potential_energy, tr.dissipation], axis=1).tolist()
        q, v = tr.q.tolist(), tr.qdot.tolist()
        att, body, inertial, joints = self._cdr_att.pack, self._cdr_body.pack, self._cdr_inertial.pack, self._cdr_q.pack
        send_att, send_w, send_h, send_q, send_e = (pub.send for pub in self._pubs)  # per step: a tap attaches after __init__
        norm = np.linalg.norm
        for k, s in enumerate(stamps):
            send_att(att(s, (quat[k] / norm(quat[k])).tolist()))
            send_w(body(s, w[k]))
            send_h(inertial(s, H[k]))
            send_q(joints(s, q[k], v[k]))
            send_e(body(s, energy[k]))


def main(args: list[str] | None = None) -> int:
    return check_ros_arguments(args, node="payload_node") or run_node(PayloadNode, args)


if __name__ == "__main__":
    raise SystemExit(main())
