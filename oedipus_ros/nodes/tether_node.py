"""tether_node: publishes the tether force, one lock-step ahead of the clock.

On /clock = T on the lock-step grid (the ticks inside a step publish nothing) it publishes
``tether/force`` (relative to its namespace; geometry_msgs/Vector3Stamped,
frame ``inertial``, N) stamped T: the inertial force to hold over [T, T + step],
evaluated at the step's midpoint (second-order accurate for the slowly rotating
direction). The magnitude is the scenario's tether profile
(:func:`oedipus_ros.scenario.build.build_tether`: the two-level tension, or the
``tether.history_csv`` history of :mod:`oedipus_ros.tether.history`, the same
profile the core integrates). Direction: theta from inertial Z, azimuth
phi0 + phi_rate t (the paper's Eq. 11).
"""

from __future__ import annotations

from geometry_msgs.msg import Vector3Stamped
import numpy as np
from rclpy.node import Node
from rosgraph_msgs.msg import Clock

from .. import cdr
from ..errors import ParameterError
from ..ros import qos, timebase, topics
from ..ros.common import build_part, GraphMember
from ..ros.lockstep import run_node, step_end
from ..ros.params import check_ros_arguments, ScenarioKeys
from ..scenario import build_tether


class TetherNode(GraphMember, Node):
    ROLE = "tether"
    SCENARIO_KEYS = ScenarioKeys(("tether.enabled", "tether.tension", "tether.theta_deg", "tether.phi0_deg",
                                  "tether.phi_rate_deg_s", "tether.residual_tension", "tether.history_csv",
                                  "flight.separation_end"))

    def __init__(self, **kwargs) -> None:  # noqa: ANN003
        super().__init__("tether_node", **kwargs)
        self._setup_member()
        if self.scenario.coupled.enabled:
            raise ParameterError("coupled.enabled: a coupled scenario's tether node is coupled_tether_node "
                                  "(oedipus_ros.nodes.coupled_tether_node), which owns the line of both payloads")
        self.log_waiting({topics.CLOCK: "flight_sequence_node"})
        self.profile = build_part(build_tether, self.scenario)  # the line only, no payload model
        self.offset = self.scenario.flight.separation_start
        self.step_ns = timebase.to_ns(self.scenario.graph.step)
        self.end_ns = timebase.to_ns(self.scenario.flight.end)
        self.enabled = self.scenario.tether.enabled
        self.frame = topics.frames(self.ns)["inertial"]
        self.pub = self.create_publisher(Vector3Stamped, topics.RELATIVE_TOPICS["tether_force"], qos.DATA)
        self._cdr = cdr.StampedLayout(self.frame, 3)  # CDR bytes out (oedipus_ros/cdr.py)
        self.next_ns = timebase.to_ns(self.offset)
        self.consume(Clock, topics.CLOCK, self._on_clock, raw=False, qos_profile=qos.CLOCK)
        self.declare_ready()

    def force_at(self, flight_time: float) -> np.ndarray:
        """Inertial force (N) at a flight time (s)."""
        t = flight_time - self.offset
        if not self.enabled:
            return np.zeros(3)
        return self.profile.force(t)

    def _on_clock(self, msg: Clock) -> None:
        now = timebase.from_msg(msg.clock)
        while self.next_ns <= now and self.next_ns < self.end_ns:
            mid = (self.next_ns + 0.5 * self.step_ns) / timebase.NS
            self.pub.publish(self._cdr.pack(self.next_ns, np.asarray(self.force_at(mid), dtype=float).tolist()))
            self.next_ns += self.step_ns
        self.sync.done(step_end(now, timebase.to_ns(self.offset), self.step_ns, self.end_ns))  # its part of the step


def main(args: list[str] | None = None) -> int:
    return check_ros_arguments(args, node="tether_node") or run_node(TetherNode, args)


if __name__ == "__main__":
    raise SystemExit(main())
