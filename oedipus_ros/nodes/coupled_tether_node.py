"""coupled_tether_node: the one tether node of a coupled run (both payloads), owning translation, spool and line.

Runs as ``/tether/tether_node``. Subscribes /clock and, for each payload
namespace (/aft, /forward), <ns>/attitude, <ns>/angular_velocity and
<ns>/boom_modes: the payload's own state at each lock-step boundary. When the
boundary tick T_k has opened its step and both payloads' states at T_k are in, it
predicts the step [T_k, T_k + graph.step] with the whole coupled model from
those states (:class:`oedipus_ros.coupled.exchange.LinePredictor`: line,
translation of both mass centres, spool, thrust and brake, their events) and
publishes, before acknowledging the step's end T_k + graph.step:

- <ns>/tether/force_profile  trajectory_msgs/JointTrajectory stamped T_k, frame
  ``inertial``: one point every ``1 / profile_rate_hz`` s from T_k to T_k + step
  (time_from_start), positions = the inertial line force on that payload
  (force.x/y/z, N) and, for /forward, the spool's axial momentum
  (spool.momentum, N m s; its reaction is the interpolant's time derivative);
- /tether/spool      sensor_msgs/JointState, joint ``spool``: position =
  deployed (unstretched) length m, velocity = its rate m/s, effort = tension N;
- /tether/line       geometry_msgs/Vector3Stamped, x = tension N, y = distance
  between the attachment points m, z = spool rate rad/s;
- /tether/direction  geometry_msgs/Vector3Stamped, unit vector of the line from
  the aft attachment to the forward one, inertial frame;

- <ns>/position       geometry_msgs/PointStamped, frame ``inertial``: the payload's mass centre
  in the falling frame, m (origin at the pair's barycentre at separation; for the
  visualization, docs/VISUALIZATION.md);

- /tether/energy_budget  sensor_msgs/JointState, frame ``inertial``, at every lock-step boundary (from
  separation to the end): the whole system's energy bookkeeping, name = the terms of
  :data:`oedipus_ros.coupled.energy_massless.TERMS`, position = J, velocity = its rate W
  (msgs_json/topics/tether_energy_budget.json; not /tether/energy, which the payload namespaces'
  ``/{ns}/energy`` template would also match);

the spool, line, direction and position topics at every telemetry sample in (T_k, T_k + step] (and at the
start). Why this exchange is stable and how accurate it is: docs/COUPLED.md and
:mod:`oedipus_ros.coupled.exchange`.

Names: its own topics (spool, line, direction, energy_budget) are relative to its namespace; the
payloads' topics are in the namespaces ``aft`` and ``forward`` beside it
(:func:`oedipus_ros.graph_names.sibling_namespace`), so the whole coupled graph moves together
under an outer namespace (``/outer/tether`` serves ``/outer/aft`` and ``/outer/forward``).
"""

from __future__ import annotations

from geometry_msgs.msg import PointStamped, QuaternionStamped, Vector3Stamped
import numpy as np
from rclpy.node import Node
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from trajectory_msgs.msg import JointTrajectory

from .. import cdr
from ..coupled import energy_massless
from ..coupled.exchange import LinePredictor
from ..errors import OedipusError, ParameterError
from ..ros import qos, timebase, topics
from ..ros.common import build_part, GraphMember
from ..ros.lockstep import on_step_boundary, run_node
from ..ros.params import check_ros_arguments, COUPLED_BUILD_KEYS, declare, ScenarioKeys
from ..scenario.coupled_build import build_coupled_simulation

PROFILE_RATE_HZ = 200.0
OWN_PARAMETERS = ("profile_rate_hz",)


class CoupledTetherNode(GraphMember, Node):
    ROLE = "coupled_tether"
    SCENARIO_KEYS = ScenarioKeys((*COUPLED_BUILD_KEYS, "graph.telemetry_rate_hz"))

    def __init__(self, **kwargs) -> None:  # noqa: ANN003
        super().__init__("tether_node", **kwargs)
        self._setup_member()
        if not self.scenario.coupled.enabled:
            raise ParameterError("coupled.enabled: coupled_tether_node runs a coupled scenario (coupled.enabled: "
                                  "true, e.g. coupled_flight); a single-payload scenario uses tether_node")
        rate = float(declare(self, "profile_rate_hz", PROFILE_RATE_HZ,
                             "force-profile samples per second handed to each payload", lo=1.0, hi=10000.0))
        sc = self.scenario
        self.step_ns = timebase.to_ns(sc.graph.step)
        self.profile_ns = timebase.to_ns(1.0 / rate)
        self.period_ns = timebase.to_ns(1.0 / sc.graph.telemetry_rate_hz)
        for what, dt in (("profile_rate_hz", self.profile_ns), ("graph.telemetry_rate_hz", self.period_ns)):
            if self.step_ns % dt:
                raise ParameterError(f"{what}: graph.step = {sc.graph.step:g} s must be a whole number of its "
                                      f"periods ({dt / 1e9:g} s)")
        cs = build_part(build_coupled_simulation, sc)
        setup = cs.factory(cs.config)
        self.model = setup.model
        self.predictor = LinePredictor(setup.model, setup.y0, setup.mode0, options=cs.options, energy=True)
        self.offset_ns = timebase.to_ns(cs.flight_time_offset)
        self.end_ns = timebase.to_ns(sc.flight.end)
        self.next_ns = self.offset_ns
        self.now_ns = -1
        self.state: dict[str, dict[int, dict[str, np.ndarray]]] = {ns: {} for ns in topics.COUPLED_NAMESPACES}
        self.n_modes = {"aft": self.model.na, "forward": self.model.nf}
        self.published_initial = False
        self.published_final = False
        #: the payloads' namespaces (beside this node's): "aft" -> /aft (under /outer: /outer/aft)
        self.payload_ns = {ns: topics.sibling_namespace(self.ns, ns) for ns in topics.COUPLED_NAMESPACES}
        self.inertial = topics.frames(self.payload_ns["aft"])["inertial"]
        self.spool_frame = topics.frames(self.payload_ns["forward"])["body"]
        self.pub_profile = {ns: self.create_publisher(JointTrajectory, topics.profile_topic(self.payload_ns[ns]), qos.DATA)
                            for ns in topics.COUPLED_NAMESPACES}
        tt = topics.TETHER_RELATIVE_TOPICS  # its own: relative to its namespace
        self.pub_spool = self.create_publisher(JointState, tt["spool"], qos.DATA)
        self.pub_line = self.create_publisher(Vector3Stamped, tt["line"], qos.DATA)
        self.pub_dir = self.create_publisher(Vector3Stamped, tt["direction"], qos.DATA)
        self.pub_pos = {ns: self.create_publisher(PointStamped, topics.position_topic(self.payload_ns[ns]), qos.DATA)
                        for ns in topics.COUPLED_NAMESPACES}
        self.pub_energy = self.create_publisher(JointState, topics.ENERGY_BUDGET, qos.DATA)
        self._energy_book = energy_massless.EnergyBook(self.model)
        self._cdr_energy = cdr.JointStateEffortLayout(self.inertial, list(energy_massless.TERMS),
                                                      len(energy_massless.TERMS), len(energy_massless.TERMS), 0)
        # per-message path: CDR bytes out and in (oedipus_ros/cdr.py), no message objects
        self._cdr_profile = {"aft": cdr.TrajectoryLayout(self.inertial, ["force.x", "force.y", "force.z"]),
                             "forward": cdr.TrajectoryLayout(self.inertial,
                                                             ["force.x", "force.y", "force.z", "spool.momentum"])}
        self._cdr_spool = cdr.JointStateEffortLayout(self.spool_frame, ["spool"], 1, 1, 1)
        self._cdr_v3 = cdr.StampedLayout(self.inertial, 3)  # Vector3Stamped and PointStamped alike
        waits = {topics.CLOCK: "flight_sequence_node"}
        for ns in topics.COUPLED_NAMESPACES:
            t = topics.ns_topics(self.payload_ns[ns])  # absolute (beside this namespace); remaps still apply
            self.consume(QuaternionStamped, t["attitude"], lambda d, n=ns: self._on_part(n, "q", d))
            self.consume(Vector3Stamped, t["angular_velocity"], lambda d, n=ns: self._on_part(n, "w", d))
            self.consume(JointState, t["boom_modes"], lambda d, n=ns: self._on_part(n, "m", d))
            r = self.topic_names(t)
            waits[f"{r['attitude']}, {r['angular_velocity']}, {r['boom_modes']}"] = \
                topics.join_name(self.payload_ns[ns], "payload_node")
        self.log_waiting(waits)
        self.consume(Clock, topics.CLOCK, self._on_clock, raw=False, qos_profile=qos.CLOCK)
        self.declare_ready()

    # -- inputs
    def _on_part(self, ns: str, part: str, data: bytes) -> None:
        t_ns = cdr.stamp_ns(data)
        if not on_step_boundary(t_ns, self.offset_ns, self.step_ns, self.end_ns):
            return  # only the lock-step boundaries are needed
        if t_ns < self.next_ns:
            return
        if part == "m":
            _, q, v, _e = cdr.unpack_joint_state(data)
            value = np.array(q + v, dtype=float)
        else:
            value = np.array(cdr.unpack_stamped(data, 4 if part == "q" else 3)[1], dtype=float)
        self.state[ns].setdefault(t_ns, {})[part] = value
        self._try()

    def _on_clock(self, msg: Clock) -> None:
        self.now_ns = timebase.from_msg(msg.clock)
        self._try()

    def _payload_state(self, ns: str, t_ns: int) -> np.ndarray | None:
        parts = self.state[ns].get(t_ns)
        if parts is None or len(parts) < 3:
            return None
        return np.concatenate([parts["q"], parts["w"], parts["m"]])

    # -- one step at a time
    def _try(self) -> None:
        """Predict each step once the clock has opened it (its boundary tick) and both payloads'
        states at its start are in; acknowledge its end (its part of the step: the profiles and the
        line samples). After the last step: the energy at the end, once both states there are in."""
        while not self.finished.done():
            states = {ns: self._payload_state(ns, self.next_ns) for ns in topics.COUPLED_NAMESPACES}
            if self.next_ns >= self.end_ns:
                if not self.published_final:
                    if any(v is None for v in states.values()):
                        return  # wait for both payloads' states at the end
                    self._publish_energy(self.end_ns, states["aft"], states["forward"])
                    self.published_final = True
                self.sync.done(self.end_ns)
                return
            if self.next_ns > self.now_ns or any(v is None for v in states.values()):
                return  # wait for the boundary tick that opens this step, and for both payloads' states there
            t0_ns = self.next_ns
            t1_ns = min(t0_ns + self.step_ns, self.end_ns)
            try:
                self._step(t0_ns, t1_ns, states["aft"], states["forward"])
            except OedipusError as exc:
                self.fail(f"line integration failed at flight time T+{t0_ns / 1e9:.3f} s: {exc}")
                return
            for ns in topics.COUPLED_NAMESPACES:
                self.state[ns].pop(t0_ns, None)
            self.next_ns = t1_ns
            if t1_ns < self.end_ns:  # the last step's end: once the energy there is out (above)
                self.sync.done(t1_ns)

    def _seconds(self, stamps: np.ndarray) -> np.ndarray:
        return (stamps - self.offset_ns) / 1e9

    def _step(self, t0_ns: int, t1_ns: int, aft: np.ndarray, forward: np.ndarray) -> None:
        prof_ns = np.arange(t0_ns, t1_ns + 1, self.profile_ns, dtype=np.int64)
        if prof_ns[-1] != t1_ns:
            prof_ns = np.append(prof_ns, t1_ns)
        samp_ns = np.arange(t0_ns + self.period_ns, t1_ns + 1, self.period_ns, dtype=np.int64)
        self._publish_energy(t0_ns, aft, forward)
        if not self.published_initial:
            y = self.predictor.compose(aft, forward)
            row = self.predictor.sample(self._seconds(np.array([t0_ns]))[0], y, self.predictor.mode)
            r = row.tolist()
            self._publish_line(t0_ns, *r[8:13], r[13:16], r[16:22])
            self.published_initial = True
        ls = self.predictor.advance(float(self._seconds(np.array([t1_ns]))[0]), aft, forward,
                                    profile_t=self._seconds(prof_ns), sample_t=self._seconds(samp_ns),
                                    spool_torque=False)
        rel = (prof_ns - t0_ns).tolist()
        for ns, prof in (("aft", ls.aft), ("forward", ls.forward)):
            data = prof.force if ns == "aft" else np.hstack([prof.force, prof.spool_momentum[:, None]])
            self.pub_profile[ns].publish(self._cdr_profile[ns].pack(t0_ns, rel, data.tolist()))
        rows = np.hstack([ls.tension[:, None], ls.length[:, None], ls.length_rate[:, None], ls.spool_rate[:, None],
                          ls.distance[:, None], ls.direction, ls.centres]).tolist()
        for s, row in zip(samp_ns.tolist(), rows):
            self._publish_line(s, *row[0:5], row[5:8], row[8:14])

    def _publish_energy(self, t_ns: int, aft: np.ndarray, forward: np.ndarray) -> None:
        """/tether/energy_budget at a step boundary: the whole system's state composed of the line state and
        both payloads' own states there (:mod:`oedipus_ros.coupled.energy_massless`)."""
        pr = self.predictor
        t = float(self._seconds(np.array([t_ns]))[0])
        y = pr.compose(aft, forward)
        pr._consistent_mode(t, y)
        values, rates = self._energy_book.sample(t, y, pr.mode, pr.attach_work)
        self.pub_energy.publish(self._cdr_energy.pack(t_ns, values.tolist(), rates.tolist(), ()))

    def _publish_line(self, t_ns: int, T: float, ell: float, ell_rate: float, sigma: float, L: float,
                      direction, centres) -> None:  # noqa: ANN001 - sequences of floats
        v3 = self._cdr_v3.pack
        self.pub_spool.publish(self._cdr_spool.pack(t_ns, (ell,), (ell_rate,), (T,)))
        self.pub_line.publish(v3(t_ns, (T, L, sigma)))
        self.pub_dir.publish(v3(t_ns, direction))
        self.pub_pos["aft"].publish(v3(t_ns, centres[0:3]))
        self.pub_pos["forward"].publish(v3(t_ns, centres[3:6]))


def main(args: list[str] | None = None) -> int:
    return (check_ros_arguments(args, node="tether_node", own=OWN_PARAMETERS)
            or run_node(CoupledTetherNode, args, own=OWN_PARAMETERS))


if __name__ == "__main__":
    raise SystemExit(main())
