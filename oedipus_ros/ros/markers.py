"""Shell: :class:`oedipus_ros.viz.markers.MarkerSpec` -> ``visualization_msgs/MarkerArray`` messages.

The ROS-free :mod:`oedipus_ros.viz` describes the markers and encodes their CDR
bytes with :func:`oedipus_ros.cdr.encode_marker_array` (what the visualization node
publishes); this builds the same array as rclpy message objects, for code that
wants messages (and for the tests, which hold the two equal).
"""

from __future__ import annotations

from typing import Iterable

from builtin_interfaces.msg import Duration, Time
from geometry_msgs.msg import Point, Pose, Quaternion, Vector3
from std_msgs.msg import ColorRGBA, Header
from visualization_msgs.msg import Marker, MarkerArray

from ..viz.markers import MarkerSpec

FRAME = "inertial"
_NS = 1_000_000_000


def _stamp(t: float) -> Time:
    ns = int(round(t * _NS))
    return Time(sec=ns // _NS, nanosec=ns % _NS)


def marker(spec: MarkerSpec, *, frame: str = FRAME) -> Marker:
    """One Marker (action ADD, lifetime 0 = until replaced, not frame-locked)."""
    p, q, s, c = spec.position, spec.orientation, spec.scale, spec.color
    return Marker(
        header=Header(stamp=_stamp(spec.t), frame_id=frame), ns=spec.ns, id=int(spec.id), type=int(spec.kind),
        action=Marker.ADD,
        pose=Pose(position=Point(x=p[0], y=p[1], z=p[2]), orientation=Quaternion(x=q[0], y=q[1], z=q[2], w=q[3])),
        scale=Vector3(x=s[0], y=s[1], z=s[2]), color=ColorRGBA(r=c[0], g=c[1], b=c[2], a=c[3]),
        lifetime=Duration(sec=0, nanosec=0), frame_locked=False,
        points=[Point(x=x, y=y, z=z) for x, y, z in spec.points], text=spec.text,
    )


def marker_array(specs: Iterable[MarkerSpec], *, frame: str = FRAME) -> MarkerArray:
    return MarkerArray(markers=[marker(s, frame=frame) for s in specs])
