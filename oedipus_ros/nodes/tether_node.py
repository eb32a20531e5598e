"""tether_node: publishes the tether force, one lock-step ahead of the clock.

On /clock = T it publishes <ns>/tether/force (geometry_msgs/Vector3Stamped,
frame ``inertial``, N) stamped T: the inertial force to hold over [T, T + step],
evaluated at the step's midpoint (second-order accurate for the slowly rotating
direction). The magnitude follows the scenario's two-level profile (tension
until separation completes, then the residual tension) or, with
``tether.history_csv``, a tension history (flight_time_s, tension_N; linear
interpolation, 0 outside). Direction: theta from inertial Z, azimuth
phi0 + phi_rate t (the paper's Eq. 11).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from geometry_msgs.msg import Vector3Stamped
from rclpy.node import Node
from rclpy.parameter import Parameter
from rosgraph_msgs.msg import Clock

from ..ros import convert, qos, timebase, topics
from ..ros.common import GraphMember
from ..ros.errors import NodeConfigError
from ..ros.lockstep import run_node


def load_tension_history(path: str | Path) -> tuple[np.ndarray, np.ndarray]:
    """(flight time s, tension N) from a CSV with a header row; validated."""
    p = Path(path)
    try:
        data = np.genfromtxt(p, delimiter=",", names=True)
    except OSError as exc:
        raise NodeConfigError(f"tether.history_csv: cannot read {p}: {exc}") from None
    except ValueError as exc:
        raise NodeConfigError(f"tether.history_csv: {p} is not a valid CSV: {exc}") from None
    names = data.dtype.names or ()
    if data.dtype.names is None or not {"flight_time_s", "tension_N"} <= set(names):
        raise NodeConfigError(f"tether.history_csv: {p} needs the columns flight_time_s, tension_N; has {list(names)}")
    t = np.atleast_1d(data["flight_time_s"]).astype(float)
    f = np.atleast_1d(data["tension_N"]).astype(float)
    if t.size < 2 or not (np.all(np.isfinite(t)) and np.all(np.isfinite(f))):
        raise NodeConfigError(f"tether.history_csv: {p} needs at least 2 rows of finite numbers")
    if np.any(np.diff(t) <= 0):
        raise NodeConfigError(f"tether.history_csv: {p}: flight_time_s must increase strictly")
    if np.any(f < 0):
        raise NodeConfigError(f"tether.history_csv: {p}: tension_N must be >= 0 N")
    return t, f


class TetherNode(GraphMember, Node):
    def __init__(self, **kwargs) -> None:  # noqa: ANN003
        super().__init__("tether_node", **kwargs)
        self.set_parameters([Parameter("use_sim_time", Parameter.Type.BOOL, True)])
        self._setup_member()
        self.log_waiting({topics.CLOCK: "flight_sequence_node"})
        self.profile = self.sim.tether
        self.offset = self.sim.flight_time_offset
        self.step_ns = timebase.to_ns(self.scenario.graph.step)
        self.end_ns = timebase.to_ns(self.scenario.flight.end)
        self.history = load_tension_history(self.scenario.tether.history_csv) if self.scenario.tether.history_csv else None
        self.enabled = self.scenario.tether.enabled
        self.frame = topics.frames(self.ns)["inertial"]
        self.pub = self.create_publisher(Vector3Stamped, topics.ns_topics(self.ns)["tether_force"], qos.DATA)
        self.create_subscription(Clock, topics.CLOCK, self._on_clock, qos.CLOCK)
        self.next_ns = timebase.to_ns(self.offset)
        self.sync.done(0)

    def force_at(self, flight_time: float) -> np.ndarray:
        """Inertial force (N) at a flight time (s)."""
        t = flight_time - self.offset
        if not self.enabled:
            return np.zeros(3)
        if self.history is None:
            return self.profile.force(t)
        mag = float(np.interp(flight_time, *self.history, left=0.0, right=0.0))
        return mag * self.profile.direction(t)

    def _on_clock(self, msg: Clock) -> None:
        now = timebase.from_msg(msg.clock)
        while self.next_ns <= now and self.next_ns < self.end_ns:
            mid = (self.next_ns + 0.5 * self.step_ns) / timebase.NS
            self.pub.publish(convert.vector3_stamped(self.next_ns, self.frame, self.force_at(mid)))
            self.next_ns += self.step_ns
        self.sync.done(now)


def main(args: list[str] | None = None) -> int:
    return run_node(TetherNode, args)


if __name__ == "__main__":
    raise SystemExit(main())
