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
straight to CDR (:mod:`oedipus_ros.viz.cdr`) and published as bytes.
"""

from __future__ import annotations

import struct

import numpy as np
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.serialization import deserialize_message
from geometry_msgs.msg import QuaternionStamped, Vector3Stamped
from sensor_msgs.msg import JointState
from visualization_msgs.msg import MarkerArray

from ..ros import qos, timebase, topics
from ..ros.common import GraphMember
from ..ros.errors import NodeConfigError
from ..ros.lockstep import run_node
from ..viz import GeometryOptions, PayloadSampler, describe, payload_geometry
from ..viz.cdr import encode_marker_array

_IN = ("attitude", "boom_modes", "angular_momentum")


def _stamp_ns(data: bytes) -> int:
    sec, nsec = struct.unpack_from("<iI", data, 4)
    return sec * timebase.NS + nsec


def sample_period_ns(rate_hz: float, telemetry_rate_hz: float) -> int:
    """Marker period in ns; must be a whole number of telemetry periods (raises NodeConfigError)."""
    ratio = telemetry_rate_hz / rate_hz
    if abs(ratio - round(ratio)) > 1e-9 or round(ratio) < 1:
        raise NodeConfigError(
            f"viz.rate_hz = {rate_hz:g} Hz must divide graph.telemetry_rate_hz = {telemetry_rate_hz:g} Hz "
            f"(markers are drawn at telemetry samples), e.g. 1, 2, 4, 5, 10, 20 Hz at 20 Hz")
    return int(round(ratio)) * timebase.to_ns(1.0 / telemetry_rate_hz)


class VisualizationNode(GraphMember, Node):
    def __init__(self, **kwargs) -> None:  # noqa: ANN003
        super().__init__("visualization_node", **kwargs)
        self.set_parameters([Parameter("use_sim_time", Parameter.Type.BOOL, True)])
        self._setup_member()
        sc, sim = self.scenario, self.sim
        v = sc.viz
        self.period_ns = sample_period_ns(v.rate_hz, sc.graph.telemetry_rate_hz)
        self.origin_ns = timebase.to_ns(sc.flight.separation_start)
        self.end_ns = timebase.to_ns(sc.flight.end)
        self.step_ns = timebase.to_ns(sc.graph.step)
        model = sim.model
        self.labels = [lab.joint_name for lab in model.coefficients.labels]
        self.sampler = PayloadSampler(model.payload, model.coefficients.labels,
                                      tether_attachment=model.tether_attachment, field=sim.field,
                                      options=GeometryOptions(magnification=v.magnification))
        self.frame = topics.frames(self.ns)["inertial"]
        t = topics.ns_topics(self.ns)
        self.next_ns = self.origin_ns  # next marker sample time
        self.data: dict[str, dict[int, bytes]] = {k: {} for k in _IN}
        self.seen = {k: -1 for k in _IN}  # last stamp per input topic (each arrives in order)
        self.forces: dict[int, np.ndarray] = {}
        self.order: np.ndarray | None = None
        self.pub = self.create_publisher(MarkerArray, t["markers"], qos.DATA)
        cls = {"attitude": QuaternionStamped, "boom_modes": JointState, "angular_momentum": Vector3Stamped}
        for key in _IN:
            self.create_subscription(cls[key], t[key], lambda data, k=key: self._on(k, data), qos.DATA, raw=True)
        self.create_subscription(Vector3Stamped, t["tether_force"], self._on_force, qos.DATA, raw=True)
        self.published = 0
        self.sync.done(0)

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
        self.forces[timebase.from_msg(msg.header.stamp)] = np.array([msg.vector.x, msg.vector.y, msg.vector.z])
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
            if any(t_ns not in self.data[k] for k in _IN):
                break
            force = self._force_for(t_ns)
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
        g = payload_geometry(self.sampler, t=t_ns / timebase.NS, quat=(att.x, att.y, att.z, att.w), q=q,
                             momentum=(h.x, h.y, h.z), tether_force=force)
        self.pub.publish(encode_marker_array(describe(g), frame=self.frame))
        self.published += 1
        for k in [k for k in self.forces if k + self.step_ns < t_ns]:
            del self.forces[k]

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
