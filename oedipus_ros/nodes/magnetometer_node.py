"""magnetometer_node: emulates the three-axis magnetometer from the payload attitude.

Subscribes ``attitude`` (geometry_msgs/QuaternionStamped, body -> inertial) and
publishes ``magnetometer`` (sensor_msgs/MagneticField, tesla, frame
``<ns>/magnetometer``, covariance per REP 145), both relative to its namespace <ns>, at graph.magnetometer_rate_hz on
the flight-time grid. Attitude samples are buffered and processed at each
lock-step boundary (the payload's last sample of a step), so the batching is
set by stamps, not by arrival. Samples between attitude samples are slerped;
with equal rates they coincide. Sample k (flight time separation_start + k / rate) always
gets the noise of (seed, k), so any process layout gives the same values.
"""

from __future__ import annotations

import numpy as np
from geometry_msgs.msg import QuaternionStamped
from rclpy.node import Node
from sensor_msgs.msg import MagneticField

from .. import cdr
from ..magnetometer import Magnetometer
from ..magnetometer.quaternion import slerp
from ..ros import qos, timebase, topics
from ..ros.common import GraphMember
from ..ros.lockstep import on_step_boundary, run_node
from ..ros.params import check_ros_arguments, ScenarioKeys
from ..scenario import build_magnetometer


class MagnetometerNode(GraphMember, Node):
    ROLE = "magnetometer"
    SCENARIO_KEYS = ScenarioKeys(("magnetometer", "field.direction", "graph.magnetometer_rate_hz"))

    def __init__(self, **kwargs) -> None:  # noqa: ANN003
        super().__init__("magnetometer_node", **kwargs)
        self._setup_member()
        t = self.topic_names(topics.RELATIVE_TOPICS)  # resolved: namespace and remaps
        self.log_waiting({t["attitude"]: "payload_node"})
        self.sensor = Magnetometer(build_magnetometer(self.scenario))
        self.covariance = list(self.sensor.covariance_row_major())
        self.origin_ns = timebase.to_ns(self.scenario.flight.separation_start)
        self.period_ns = timebase.to_ns(1.0 / self.scenario.graph.magnetometer_rate_hz)
        self.step_ns = timebase.to_ns(self.scenario.graph.step)
        self.end_ns = timebase.to_ns(self.scenario.flight.end)
        self.next_k = 0
        self.last: tuple[int, tuple[float, ...]] | None = None
        self.buffer: list[tuple[int, tuple[float, ...]]] = []
        self.frame = topics.frames(self.ns)["magnetometer"]
        self.pub = self.create_publisher(MagneticField, t["magnetometer"], qos.DATA)
        self._cdr = cdr.StampedLayout(self.frame, 12)  # field (3) + covariance (9), CDR bytes out
        self.attitude_topic = t["attitude"]
        self.consume(QuaternionStamped, t["attitude"], self._on_attitude)
        self.declare_ready()

    def _on_attitude(self, data: bytes) -> None:
        t_ns, q = cdr.unpack_stamped(data, 4)
        self.buffer.append((t_ns, q))  # tuples: one np.array per step, not per sample (same values)
        if on_step_boundary(t_ns, self.origin_ns, self.step_ns, self.end_ns):  # a step's end: process the step at once
            self._process()

    def _process(self) -> None:
        """Measure every sample time covered by the buffered attitude samples."""
        pts = ([self.last] if self.last is not None else []) + self.buffer
        t = np.array([p[0] for p in pts], dtype=np.int64)
        q = np.array([p[1] for p in pts])
        ks = []
        while self.origin_ns + self.next_k * self.period_ns <= t[-1]:
            if self.origin_ns + self.next_k * self.period_ns >= t[0]:
                ks.append(self.next_k)
            self.next_k += 1
        if ks:
            s_ns = self.origin_ns + np.array(ks, dtype=np.int64) * self.period_ns
            if len(t) >= 2:
                # times relative to the first point keep the slerp well conditioned
                qs = slerp((t - t[0]) / 1e9, q, (s_ns - t[0]) / 1e9)
            else:
                qs = q
            b = self.sensor.measure(qs, index=np.array(ks))
            pack, cov, send = self._cdr.pack, self.covariance, self.pub.send  # bytes as publish sends them
            for sn, v in zip(s_ns.tolist(), b.tolist()):
                send(pack(sn, (*v, *cov)))
        self.last = self.buffer[-1]
        self.buffer = []
        self.sync.done(int(t[-1]))


def main(args: list[str] | None = None) -> int:
    return check_ros_arguments(args, node="magnetometer_node") or run_node(MagnetometerNode, args)


if __name__ == "__main__":
    raise SystemExit(main())
