"""Environment defaults for processes that create ROS nodes (no rclpy import here).

DDS discovery stays on loopback (``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST``)
unless the caller chose otherwise, and the PyPI ROS wheels' ament prefix (the
interpreter prefix, where their ``share/`` lives) is made discoverable.

Every node's ``main()`` calls :func:`ensure_ros_environment` first, before
``rclpy.init()`` (the RMW reads the discovery variables at init;
``ament_index_python`` reads ``AMENT_PREFIX_PATH`` at each call). The shared
libraries of the wheels need nothing here: the wheels' own start-up hook
(``ros_wheels_bootstrapper.pth``) sets ``LD_LIBRARY_PATH`` and re-executes the
interpreter before any project code runs.
"""

from __future__ import annotations

import os
import sys


def ensure_ros_environment() -> None:
    """Make ``sys.prefix`` an ament prefix and keep discovery on localhost, without overriding.

    - ``ROS_AUTOMATIC_DISCOVERY_RANGE`` is set to ``LOCALHOST`` only if unset.
    - ``AMENT_PREFIX_PATH``: if unset or empty it becomes ``sys.prefix`` (a venv with the PyPI
      wheels: their message definitions and ament index, and this package's own
      ``share/oedipus_ros`` after ``pip install``); if set without ``sys.prefix`` (for example
      a colcon workspace's ``install/oedipus_ros`` on top of that venv), ``sys.prefix`` is
      appended, so the caller's prefixes keep precedence.

    Idempotent; safe to call from every ``main()`` in one process.
    """
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    prefixes = [p for p in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep) if p]
    if sys.prefix not in prefixes:
        os.environ["AMENT_PREFIX_PATH"] = os.pathsep.join([*prefixes, sys.prefix])
