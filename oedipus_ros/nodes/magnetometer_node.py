"""magnetometer_node: emulates the three-axis magnetometer from the payload attitude.

Subscribes <ns>/attitude (geometry_msgs/QuaternionStamped, body -> inertial) and
publishes <ns>/magnetometer (sensor_msgs/MagneticField, tesla, frame
``<ns>/magnetometer``, covariance per REP 145) at graph.magnetometer_rate_hz on
the flight-time grid. Samples between attitude samples are slerped; with equal
rates they coincide. Sample k (flight time separation_start + k / rate) always
gets the noise of (seed, k), so any process layout gives the same values.
"""

from __future__ import annotations

import numpy as np
from geometry_msgs.msg import QuaternionStamped, Vector3
from rclpy.node import Node
from rclpy.parameter import Parameter
from scipy.spatial.transform import Rotation, Slerp
from sensor_msgs.msg import MagneticField

from ..magnetometer import Magnetometer
from ..ros import convert, qos, timebase, topics
from ..ros.common import GraphMember
from ..ros.lockstep import run_node
from ..scenario import build_magnetometer


class MagnetometerNode(GraphMember, Node):
    def __init__(self, **kwargs) -> None:  # noqa: ANN003
        super().__init__("magnetometer_node", **kwargs)
        self.set_parameters([Parameter("use_sim_time", Parameter.Type.BOOL, True)])
        self._setup_member()
        self.sensor = Magnetometer(build_magnetometer(self.scenario))
        self.covariance = list(self.sensor.covariance_row_major())
        self.origin_ns = timebase.to_ns(self.scenario.flight.separation_start)
        self.period_ns = timebase.to_ns(1.0 / self.scenario.graph.magnetometer_rate_hz)
        self.next_k = 0
        self.last: tuple[int, np.ndarray] | None = None
        self.frame = topics.frames(self.ns)["magnetometer"]
        t = topics.ns_topics(self.ns)
        self.pub = self.create_publisher(MagneticField, t["magnetometer"], qos.DATA)
        self.create_subscription(QuaternionStamped, t["attitude"], self._on_attitude, qos.DATA)
        self.sync.done(0)

    def _on_attitude(self, msg: QuaternionStamped) -> None:
        t_ns = timebase.from_msg(msg.header.stamp)
        q = convert.quat(msg.quaternion)
        ks, qs = [], []
        while self.origin_ns + self.next_k * self.period_ns <= t_ns:
            s_ns = self.origin_ns + self.next_k * self.period_ns
            if s_ns == t_ns:
                qs.append(q)
            elif self.last is not None and self.last[0] < s_ns:
                slerp = Slerp([self.last[0] / 1e9, t_ns / 1e9], Rotation.from_quat([self.last[1], q]))
                qs.append(slerp([s_ns / 1e9]).as_quat()[0])
            else:  # before the first attitude sample: nothing to measure
                self.next_k += 1
                continue
            ks.append(self.next_k)
            self.next_k += 1
        if ks:
            b = self.sensor.measure(np.array(qs), index=np.array(ks))
            for k, v in zip(ks, b):
                m = MagneticField(header=convert.header(self.origin_ns + k * self.period_ns, self.frame),
                                  magnetic_field=Vector3(x=float(v[0]), y=float(v[1]), z=float(v[2])),
                                  magnetic_field_covariance=self.covariance)
                self.pub.publish(m)
        self.last = (t_ns, q)
        self.sync.done(t_ns)


def main(args: list[str] | None = None) -> int:
    return run_node(MagnetometerNode, args)


if __name__ == "__main__":
    raise SystemExit(main())
