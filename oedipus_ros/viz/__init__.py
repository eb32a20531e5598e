"""Visualization of the payload: ROS-free geometry (:mod:`.geometry`) and marker
descriptions (:mod:`.markers`, encoded as ``visualization_msgs/MarkerArray`` by
:func:`oedipus_ros.cdr.encode_marker_array`), state from a bag (:mod:`.from_bag`) and markers
added to a bag afterwards (:mod:`.export`). The message-object conversion is in the shell,
:mod:`oedipus_ros.ros.markers`; the GIF drawn from the geometry is :mod:`oedipus_ros.reports.animation`.
"""

from .geometry import (BoomShape, DEFAULT_MAGNIFICATION, GeometryOptions, payload_geometry, PayloadGeometry,
                       PayloadSampler, rotation_matrix, tether_line)
from .markers import describe, describe_tether, MarkerSpec

__all__ = [
    "DEFAULT_MAGNIFICATION", "BoomShape", "GeometryOptions", "MarkerSpec", "PayloadGeometry",
    "PayloadSampler", "describe", "describe_tether", "payload_geometry", "rotation_matrix", "tether_line"
]
