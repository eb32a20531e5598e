"""Visualization of the payload: ROS-free geometry (:mod:`.geometry`) and marker
descriptions (:mod:`.markers`); :mod:`.ros_msg` (message classes only) turns them
into ``visualization_msgs/MarkerArray``; :mod:`.animate` draws a GIF with matplotlib.
"""

from .errors import VizError
from .geometry import (
    DEFAULT_MAGNIFICATION, BoomShape, GeometryOptions, PayloadGeometry, PayloadSampler, payload_geometry,
    rotation_matrix, tether_line,
)
from .markers import MarkerSpec, describe, describe_tether

__all__ = [
    "DEFAULT_MAGNIFICATION", "BoomShape", "GeometryOptions", "MarkerSpec", "PayloadGeometry", "PayloadSampler",
    "VizError", "describe", "describe_tether", "payload_geometry", "rotation_matrix", "tether_line",
]
