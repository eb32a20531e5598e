"""Environment defaults for processes that create ROS nodes (no rclpy import here).

DDS discovery stays on loopback (``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST``)
unless the caller chose otherwise, and the PyPI ROS wheels' ament prefix (the
interpreter prefix, where their ``share/`` lives) is made discoverable.
"""

from __future__ import annotations

import os
import sys


def ensure_ros_environment() -> None:
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    prefixes = [p for p in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep) if p]
    if sys.prefix not in prefixes:
        os.environ["AMENT_PREFIX_PATH"] = os.pathsep.join([*prefixes, sys.prefix])
