"""Test-wide settings: DDS stays on loopback, tests use their own ROS domain."""

from __future__ import annotations

import os

# Every process that may create a ROS node keeps discovery on localhost.
os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
# Linux supports domain ids 0..101 with the default port mapping (higher ones run into the
# ephemeral port range); pick one per test session, away from the default 0.
os.environ.setdefault("ROS_DOMAIN_ID", str(10 + os.getpid() % 90))
