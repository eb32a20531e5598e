"""tf_node: the payload's frames on /tf and /tf_static, live, for RViz, Foxglove and tf2.

Subscribes ``attitude`` (geometry_msgs/QuaternionStamped, body -> inertial, relative to its
namespace <ns>) and publishes, as tf2_msgs/TFMessage:

* /tf: at every attitude sample, ``inertial -> <ns>/body`` (rotation = the attitude, translation 0:
  a single payload's graph has no trajectory of its mass centre), stamped with the sample;
* /tf_static (latched, once at start-up): ``<ns>/body -> <ns>/magnetometer`` (the mount) and
  ``<ns>/body -> <ns>/<boom>_root`` (each boom's root, m).

These are the transforms ``oedipus-analyze BAG --tf OUT.mcap`` adds to a recorded bag
(:mod:`oedipus_ros.viz.tf`, written once there). tf2_msgs is on no package registry, so this node
runs where a ROS 2 installation provides it and refuses with one line elsewhere. It is a bystander,
not a lock-step participant: the clock does not wait for it, and it ends with the flight (the
end phase on /flight/phase) or on SIGINT / SIGTERM.
"""

from __future__ import annotations

import importlib.util

from geometry_msgs.msg import QuaternionStamped
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rclpy.task import Future

from ..cdr import encode_tf_message, unpack_stamped
from ..errors import ParameterError
from ..graph_names import frames
from ..ros import qos
from ..ros.lockstep import ros_arguments, run_node, watch_end
from ..ros.params import started_scenario
from ..viz.tf import scenario_static_transforms, TF, TF_STATIC

#: tf2's own QoS for /tf (tf2_ros TransformBroadcaster: reliable, volatile, depth 100) and
#: /tf_static (StaticTransformBroadcaster: reliable, transient local, depth 1)
TF_QOS = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.VOLATILE)
TF_STATIC_QOS = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                           durability=DurabilityPolicy.TRANSIENT_LOCAL)


def tf_message_type() -> type:
    """tf2_msgs/msg/TFMessage, or ParameterError saying where it comes from."""
    if importlib.util.find_spec("tf2_msgs") is None:
        raise ParameterError(
            "tf_node: live /tf needs the tf2_msgs message package, which no package registry has: run it in a "
            "ROS 2 installation (source /opt/ros/jazzy/setup.bash); a recorded bag gets /tf with "
            "oedipus-analyze BAG --tf OUT.mcap")
    # optional: tf2_msgs exists only in a ROS 2 installation (checked just above)
    from tf2_msgs.msg import TFMessage

    return TFMessage


class TfNode(Node):
    """Publishes the frames of the payload under its namespace (see the module docstring)."""

    def __init__(self, **kwargs) -> None:  # noqa: ANN003
        kwargs.setdefault("parameter_overrides", [])
        given = list(kwargs["parameter_overrides"])
        kwargs["parameter_overrides"] = [*given, Parameter("use_sim_time", value=True)]
        super().__init__("tf_node", **kwargs)
        tf_type = tf_message_type()
        scenario = started_scenario(self, given, ros_arguments())
        ns = self.get_namespace().strip("/")
        self._frames = frames(ns)
        self._pub = self.create_publisher(tf_type, TF, TF_QOS)
        self._static = self.create_publisher(tf_type, TF_STATIC, TF_STATIC_QOS)
        stamp = round(scenario.flight.separation_start * 1e9)
        self._static.publish(encode_tf_message(
            (stamp, parent, child, translation, rotation)
            for parent, child, translation, rotation in scenario_static_transforms(scenario, ns)))
        self.create_subscription(QuaternionStamped, "attitude", self._on_attitude, qos.INPUT, raw=True)
        self.finished = Future()
        watch_end(self, self.finished)

    def _on_attitude(self, data: bytes) -> None:
        t_ns, q = unpack_stamped(data, 4)
        self._pub.publish(encode_tf_message([(t_ns, self._frames["inertial"], self._frames["body"],
                                              (0.0, 0.0, 0.0), q)]))


def main(args: list[str] | None = None) -> int:
    return run_node(TfNode, args)


if __name__ == "__main__":
    raise SystemExit(main())
