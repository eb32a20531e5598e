"""coning_node: coning from the magnetometer alone, and the truth for comparison.

Subscribes <ns>/magnetometer, <ns>/attitude and <ns>/angular_momentum; publishes
(geometry_msgs/Vector3Stamped, radians; every name relative to the node's namespace <ns>):

- <ns>/coning/measured: per magnetometer sample, x = deviation of the spin axis
  from the field (from the calibrated sensor), y = coning half-angle and
  z = momentum offset of the latest completed window fit (NaN before the first);
- <ns>/coning/window: per analysis window, stamped at the window centre,
  x = coning half-angle, y = momentum offset, z = fit residual RMS;
- <ns>/coning/true: per telemetry sample, x = deviation, y = coning half-angle
  (body z vs H), z = momentum offset (H vs field), from attitude and H.

The estimator (a least-squares fit of torque-free axisymmetric motion to the
body-frame field direction over coning.window_s) is described in
docs/ESTIMATORS.md with its measured error.
"""

from __future__ import annotations

import math

import numpy as np
from geometry_msgs.msg import QuaternionStamped, Vector3Stamped
from rclpy.node import Node
from sensor_msgs.msg import MagneticField

from .. import cdr
from ..coning.estimators import ConeFitStream, SpinPrior, WindowConfig, field_deviation
from ..coning.measures import coning_half_angle, deviation, momentum_offset
from ..magnetometer import Magnetometer, quaternion
from ..ros import qos, timebase, topics
from ..ros.common import build_part, GraphMember
from ..ros.lockstep import on_step_boundary, run_node
from ..ros.params import check_ros_arguments, ScenarioKeys
from ..scenario import build_magnetometer
from ..scenario.build import build_field, build_payload_model
from ..scenario.coupled_build import build_coupled_payload


class ConingNode(GraphMember, Node):
    ROLE = "coning"
    SCENARIO_KEYS = ScenarioKeys(("coning", "magnetometer", "field.direction", "graph.magnetometer_rate_hz",
                                  "spin.rate_rev_s", "payload.inertia", "payload.mass", "booms", "damping",
                                  "tether.attachment"),
                                 coupled=("coning", "magnetometer", "field.direction", "graph.magnetometer_rate_hz",
                                          "spin.rate_rev_s", "payload.inertia", "payload.mass", "booms", "damping",
                                          "coupled.forward_loss_per_cycle", "coupled.forward_n_modes"))

    def __init__(self, **kwargs) -> None:  # noqa: ANN003
        super().__init__("coning_node", **kwargs)
        self._setup_member()
        t = self.topic_names(topics.RELATIVE_TOPICS)  # resolved: namespace and remaps
        self.log_waiting({t["magnetometer"]: "magnetometer_node", t["attitude"]: "payload_node",
                          t["angular_momentum"]: "payload_node"})
        sc = self.scenario
        self.sensor = Magnetometer(build_magnetometer(sc))  # the calibration it was delivered with
        model = (build_part(build_coupled_payload, sc, self.ns_leaf) if sc.coupled.enabled
                 else build_part(build_payload_model, sc))  # the payload's coefficients only
        I0 = model.coefficients.I0
        prior = SpinPrior(spin_rate=2 * math.pi * sc.spin.rate_rev_s,
                          inertia_ratio=float(I0[2, 2] / (0.5 * (I0[0, 0] + I0[1, 1]))))
        windows = WindowConfig(window=sc.coning.window_s, step=sc.coning.window_step_s or None,
                               origin=sc.flight.separation_start)
        self.stream = ConeFitStream(windows, prior=prior)
        self.field = np.asarray(build_field(sc))
        self.latest = (math.nan, math.nan)
        self.origin_ns = timebase.to_ns(sc.flight.separation_start)
        self.step_ns = timebase.to_ns(sc.graph.step)
        self.end_ns = timebase.to_ns(sc.flight.end)
        self.mag_buf: list[tuple[int, tuple[float, ...]]] = []
        self.mag_ns = -1
        self.truth_ns = -1
        self.att: dict[int, tuple[float, ...]] = {}
        self.mom: dict[int, tuple[float, ...]] = {}
        fr = topics.frames(self.ns)
        self.frame_body, self.frame_inertial = fr["body"], fr["inertial"]
        t = topics.RELATIVE_TOPICS
        self.pub_meas = self.create_publisher(Vector3Stamped, t["coning_measured"], qos.DATA)
        self.pub_win = self.create_publisher(Vector3Stamped, t["coning_window"], qos.DATA)
        self.pub_true = self.create_publisher(Vector3Stamped, t["coning_true"], qos.DATA)
        # per-message path: CDR bytes out and in (oedipus_ros/cdr.py), no message objects
        self._cdr_body = cdr.StampedLayout(self.frame_body, 3)
        self._cdr_inertial = cdr.StampedLayout(self.frame_inertial, 3)
        self.consume(MagneticField, t["magnetometer"], self._on_mag)
        self.consume(QuaternionStamped, t["attitude"], self._on_att)
        self.consume(Vector3Stamped, t["angular_momentum"], self._on_mom)
        self.declare_ready()

    def _step_ends_at(self, t_ns: int) -> bool:
        return on_step_boundary(t_ns, self.origin_ns, self.step_ns, self.end_ns)

    def _on_mag(self, data: bytes) -> None:
        t_ns, b = cdr.unpack_stamped(data, 3)
        self.mag_buf.append((t_ns, b))  # tuples: one np.array per step, not per sample (same values)
        if self._step_ends_at(t_ns):  # a lock-step's end: process the step
            self._process_mag()

    def _process_mag(self) -> None:
        t = np.array([p[0] for p in self.mag_buf], dtype=np.int64)
        b = self.sensor.calibrate(np.array([p[1] for p in self.mag_buf]))
        self.mag_buf = []
        dev = field_deviation(b)
        fits = self.stream.push(t / 1e9, b)
        for fit in fits:
            self.pub_win.publish(self._cdr_body.pack(
                timebase.to_ns(fit.t_center), (float(fit.coning), float(fit.momentum_offset), float(fit.residual_rms))))
        ends = [timebase.to_ns(f.t_end) for f in fits]
        j = 0
        pack, dev, send = self._cdr_body.pack, dev.tolist(), self.pub_meas.send  # bytes as publish sends them
        for k, t_ns in enumerate(t.tolist()):
            while j < len(fits) and ends[j] <= t_ns:  # a window's estimate is known from its end on
                self.latest = (fits[j].coning, fits[j].momentum_offset)
                j += 1
            send(pack(t_ns, (dev[k], *self.latest)))
        self.mag_ns = int(t[-1])
        self._sync()

    def _on_att(self, data: bytes) -> None:
        t_ns, q = cdr.unpack_stamped(data, 4)
        self.att[t_ns] = q
        if t_ns in self.mom and self._step_ends_at(t_ns):
            self._truth()

    def _on_mom(self, data: bytes) -> None:
        t_ns, h = cdr.unpack_stamped(data, 3)
        self.mom[t_ns] = h
        if t_ns in self.att and self._step_ends_at(t_ns):
            self._truth()

    def _truth(self) -> None:
        # Called when a step boundary's sample has both attitude and H (the payload publishes a
        # step's samples in stamp order and the next step only after this node's sync).
        both = sorted(self.att.keys() & self.mom.keys())
        if not both or not self._step_ends_at(both[-1]):
            return  # wait for the step boundary, then do the whole step at once
        q = np.array([self.att.pop(k) for k in both])
        H = np.array([self.mom.pop(k) for k in both])
        R = quaternion.as_matrix(quaternion.normalized(q))  # body -> inertial
        h_body = np.einsum("tba,tb->ta", R, H)
        v = np.stack([deviation(q, self.field), coning_half_angle(h_body), momentum_offset(H, self.field)], axis=1)
        pack, send = self._cdr_inertial.pack, self.pub_true.send
        for t_ns, row in zip(both, v.tolist()):
            send(pack(t_ns, row))
        self.truth_ns = both[-1]
        self._sync()

    def _sync(self) -> None:
        done = min(self.mag_ns, self.truth_ns)
        if done >= 0:
            self.sync.done(done)


def main(args: list[str] | None = None) -> int:
    return check_ros_arguments(args, node="coning_node") or run_node(ConingNode, args)


if __name__ == "__main__":
    raise SystemExit(main())
