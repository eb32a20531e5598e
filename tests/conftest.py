"""Test-wide settings: DDS stays on loopback, tests use their own ROS domain."""

from __future__ import annotations

import os

# Every process that may create a ROS node keeps discovery on localhost.
os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
os.environ.setdefault("ROS_DOMAIN_ID", str(100 + os.getpid() % 100))
