"""visualization_node: 3-D markers of the payload for Foxglove and RViz.

Subscribes (raw, deserializing only the samples it draws) <ns>/attitude,
<ns>/boom_modes, <ns>/angular_momentum and <ns>/tether/force, and publishes
<ns>/markers (visualization_msgs/MarkerArray, frame ``inertial``) at
``viz.rate_hz`` of flight time, from separation on: the hub cylinder, each boom's
deflected shape (magnified ``viz.magnification`` times) with its point masses,
the spin axis, H, the field and the tether force arrows, and a text label (see
:mod:`oedipus_ros.viz`). The tether force drawn at t is the one held over the
step ending at t (at separation, the first step's).

It takes part in the lock-step: its sync reports the step boundary up to which
every marker array is published, so the clock cannot outrun it. It changes
nothing another node publishes (only subscribes). The arrays are encoded
straight to CDR (:mod:`oedipus_ros.cdr`) and published as bytes.

Coupled flight (one node under /aft and one under /forward, participants
``<ns>/visualization_node``): the payload is drawn with its mass centre at
``viz.separation_scale`` x <ns>/position (from the coupled tether node), the
tether-force arrow is the line force on it (tension x /tether/direction, at the
same sample), and the /aft node adds the tether line between the two drawn
attachment points (it also subscribes /forward/attitude and /forward/position).
Names are relative to the node's namespace; /tether and /forward are the namespaces
beside it (:func:`oedipus_ros.graph_names.sibling_namespace`: under an outer
namespace, /outer/aft's are /outer/tether and /outer/forward);
see :mod:`oedipus_ros.viz.coupled`.
"""

from __future__ import annotations

import struct

from geometry_msgs.msg import PointStamped, QuaternionStamped, Vector3Stamped
import numpy as np
from rclpy.node import Node
from rclpy.serialization import deserialize_message
from sensor_msgs.msg import JointState
from visualization_msgs.msg import MarkerArray

from ..cdr import encode_marker_array
from ..errors import ParameterError
from ..ros import qos, timebase, topics
from ..ros.common import build_part, coupled_member, GraphMember
from ..ros.lockstep import run_node
from ..ros.params import COUPLED_BUILD_KEYS, ScenarioKeys
from ..scenario.build import build_field, build_payload_model
from ..viz import describe, GeometryOptions, payload_geometry, PayloadSampler
from ..viz.coupled import check_separation_scale, coupled_samplers, describe_payload, line_marker
from ..viz.geometry import rotation_matrix

_IN = ("attitude", "boom_modes", "angular_momentum")


def _stamp_ns(data: bytes) -> int:
    sec, nsec = struct.unpack_from("<iI", data, 4)
    return sec * timebase.NS + nsec


def sample_period_ns(rate_hz: float, telemetry_rate_hz: float) -> int:
    """Marker period in ns; must be a whole number of telemetry periods (raises ParameterError)."""
    ratio = telemetry_rate_hz / rate_hz
    if abs(ratio - round(ratio)) > 1e-9 or round(ratio) < 1:
        raise ParameterError(
            f"viz.rate_hz = {rate_hz:g} Hz must divide graph.telemetry_rate_hz = {telemetry_rate_hz:g} Hz "
            f"(markers are drawn at telemetry samples), e.g. 1, 2, 4, 5, 10, 20 Hz at 20 Hz")
    return int(round(ratio)) * timebase.to_ns(1.0 / telemetry_rate_hz)


class VisualizationNode(GraphMember, Node):
    ROLE = "visualization"
    SCENARIO_KEYS = ScenarioKeys(("payload.inertia", "payload.mass", "booms", "damping", "tether.attachment",
                                  "field.direction", "graph.telemetry_rate_hz", "viz.magnification", "viz.rate_hz"),
                                 coupled=(*COUPLED_BUILD_KEYS, "graph.telemetry_rate_hz", "viz.magnification",
                                          "viz.rate_hz", "viz.separation_scale"))

    def __init__(self, **kwargs) -> None:  # noqa: ANN003
        super().__init__("visualization_node", **kwargs)
        self._setup_member()
        sc = self.scenario
        self.coupled = None
        if sc.coupled.enabled:  # the coupled model (both payloads' samplers)
            self.coupled, sim = build_part(coupled_member, sc, self.ns_leaf)
            model = sim.model
        else:  # the payload model and the field only
            model = build_part(build_payload_model, sc)
        v = sc.viz
        self.period_ns = sample_period_ns(v.rate_hz, sc.graph.telemetry_rate_hz)
        self.origin_ns = timebase.to_ns(sc.flight.separation_start)
        self.end_ns = timebase.to_ns(sc.flight.end)
        self.step_ns = timebase.to_ns(sc.graph.step)
        self.labels = [lab.joint_name for lab in model.coefficients.labels]
        options = GeometryOptions(magnification=v.magnification)
        t = topics.RELATIVE_TOPICS  # names relative to the namespace
        cls = {"attitude": QuaternionStamped, "boom_modes": JointState, "angular_momentum": Vector3Stamped}
        inputs = {key: (t[key], cls[key]) for key in _IN}
        if self.coupled is None:
            self.sampler = PayloadSampler(model.payload, model.coefficients.labels,
                                          tether_attachment=model.tether_attachment, field=build_field(sc), options=options)
        else:  # coupled flight: drawn at viz.separation_scale x <ns>/position (module docstring)
            self.scale = check_separation_scale(v.separation_scale)
            pair = coupled_samplers(sim.setup.model, field=sim.field, options=options)
            self.sampler = pair[0] if self.ns_leaf == "aft" else pair[1]
            self.other_r_t = pair[1].r_t
            # the line's state and the forward payload: in the namespaces beside this one
            tt = topics.tether_topics(topics.sibling_namespace(self.ns, topics.TETHER_NS))
            inputs |= {"position": (topics.POSITION, PointStamped),
                       "line": (tt["line"], Vector3Stamped), "direction": (tt["direction"], Vector3Stamped)}
            if self.ns_leaf == "aft":  # draws the line too: the forward attachment point
                forward = topics.sibling_namespace(self.ns, "forward")
                inputs |= {"other_attitude": (topics.ns_topics(forward)["attitude"], QuaternionStamped),
                           "other_position": (topics.position_topic(forward), PointStamped)}
        self.keys = tuple(inputs)
        self.frame = topics.frames(self.ns)["inertial"]
        self.next_ns = self.origin_ns  # next marker sample time
        self.data: dict[str, dict[int, bytes]] = {k: {} for k in self.keys}
        self.seen = {k: -1 for k in self.keys}  # last stamp per input topic (each arrives in order)
        self.forces: dict[int, np.ndarray] = {}
        self.order: np.ndarray | None = None
        self.pub = self.create_publisher(MarkerArray, t["markers"], qos.DATA)
        for key, (topic, c) in inputs.items():
            self.consume(c, topic, lambda data, k=key: self._on(k, data))
        if self.coupled is None:
            self.consume(Vector3Stamped, t["tether_force"], self._on_force)
        self.published = 0
        self.declare_ready()

    # -- inputs
    def _on(self, key: str, data: bytes) -> None:
        """Keep the samples to draw (raw, deserialized only when drawn); act at step boundaries only."""
        s = _stamp_ns(data)
        self.seen[key] = s
        rel = s - self.origin_ns
        if s >= self.next_ns and rel % self.period_ns == 0:
            self.data[key][s] = data
            self._advance()
        elif rel % self.step_ns == 0 or s >= self.end_ns:
            self._advance()

    def _on_force(self, data: bytes) -> None:
        msg = deserialize_message(data, Vector3Stamped)
        t_ns = timebase.from_msg(msg.header.stamp)
        if (t_ns - self.origin_ns) % self.step_ns:
            return  # stamped at a tick inside a step (a publisher that answers every /clock): not a step's force
        self.forces[t_ns] = np.array([msg.vector.x, msg.vector.y, msg.vector.z])
        self._advance()

    def _force_for(self, t_ns: int) -> np.ndarray | None:
        """The force held over the step ending at t (at separation: the first step's)."""
        if t_ns == self.origin_ns:
            return self.forces.get(t_ns)
        ks = [k for k in self.forces if k < t_ns]
        if not ks:
            return None
        k = max(ks)
        # the next step's force must not be missing in between: k + step >= t
        return self.forces[k] if k + self.step_ns >= t_ns else None

    # -- drawing
    def _advance(self) -> None:
        while self.next_ns <= self.end_ns:
            t_ns = self.next_ns
            if any(t_ns not in self.data[k] for k in self.keys):
                break
            force = self._force_for(t_ns) if self.coupled is None else np.zeros(3)  # coupled: from the line
            if force is None:
                break
            self._draw(t_ns, force)
            self.next_ns += self.period_ns
        self._sync()

    def _draw(self, t_ns: int, force: np.ndarray) -> None:
        att = deserialize_message(self.data["attitude"].pop(t_ns), QuaternionStamped).quaternion
        js = deserialize_message(self.data["boom_modes"].pop(t_ns), JointState)
        h = deserialize_message(self.data["angular_momentum"].pop(t_ns), Vector3Stamped).vector
        if self.order is None:
            if list(js.name) != self.labels:
                pos = {n: i for i, n in enumerate(js.name)}
                missing = [n for n in self.labels if n not in pos]
                if missing:
                    self.get_logger().error(f"boom_modes lacks joints {missing}")
                    self.finished.set_result(False)
                    return
                self.order = np.array([pos[n] for n in self.labels], dtype=int)
            else:
                self.order = np.arange(len(self.labels))
        q = np.asarray(js.position, dtype=float)[self.order]
        if self.coupled is not None:
            self.pub.publish(encode_marker_array(self._coupled_specs(t_ns, att, q, h), frame=self.frame))
            self.published += 1
            return
        g = payload_geometry(self.sampler, t=t_ns / timebase.NS, quat=(att.x, att.y, att.z, att.w), q=q,
                             momentum=(h.x, h.y, h.z), tether_force=force)
        self.pub.publish(encode_marker_array(describe(g), frame=self.frame))
        self.published += 1
        for k in [k for k in self.forces if k + self.step_ns < t_ns]:
            del self.forces[k]

    def _coupled_specs(self, t_ns: int, att, q: np.ndarray, h) -> list:  # noqa: ANN001
        """This payload at viz.separation_scale x its mass centre; /aft adds the tether line."""
        def point(key: str) -> np.ndarray:
            p = deserialize_message(self.data[key].pop(t_ns), PointStamped).point
            return np.array([p.x, p.y, p.z])

        def vec(key: str) -> np.ndarray:
            w = deserialize_message(self.data[key].pop(t_ns), Vector3Stamped).vector
            return np.array([w.x, w.y, w.z])

        tension = vec("line")[0]
        force = tension * vec("direction") * (1.0 if self.ns_leaf == "aft" else -1.0)  # direction: aft -> forward
        g = payload_geometry(self.sampler, t=t_ns / timebase.NS, quat=(att.x, att.y, att.z, att.w), q=q,
                             momentum=(h.x, h.y, h.z), tether_force=force, origin=self.scale * point("position"))
        specs = list(describe_payload(g, self.scale))
        if self.ns_leaf == "aft":
            o = deserialize_message(self.data["other_attitude"].pop(t_ns), QuaternionStamped).quaternion
            end = self.scale * point("other_position") + rotation_matrix((o.x, o.y, o.z, o.w)) @ self.other_r_t
            specs.append(line_marker(g.t, g.tether_point, end))
        return specs

    def _sync(self) -> None:
        """Done up to the latest step boundary (or the end) all inputs reached with no sample pending."""
        reached = min(self.seen.values())
        done = min(reached, self.next_ns - 1)
        if done < self.origin_ns:
            return
        boundary = self.origin_ns + (done - self.origin_ns) // self.step_ns * self.step_ns
        if reached >= self.end_ns and self.next_ns > self.end_ns:
            boundary = self.end_ns
        self.sync.done(boundary)


def main(args: list[str] | None = None) -> int:
    return run_node(VisualizationNode, args)


if __name__ == "__main__":
    raise SystemExit(main())
