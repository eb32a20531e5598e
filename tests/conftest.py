"""Test-wide settings: DDS stays on loopback, tests use their own ROS domain."""

from __future__ import annotations

import fcntl
import os

# Every process that may create a ROS node keeps discovery on localhost.
os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"


def _session_domain() -> int:
    """A ROS domain id for this test session that no other session on the machine holds.

    Linux supports ids 0..101 with the default port mapping (higher ones run into the ephemeral
    port range); the scan starts at a pid-dependent id in 10..99, away from the default 0. The
    session keeps an exclusive flock on its own lock file (not the run lock of
    oedipus_ros.ros.domain, which each in-process run of the session takes and releases), so two
    pytest sessions at once never share a domain; the kernel drops the lock when the process ends.
    """
    start = os.getpid() % 90
    for k in range(90):
        domain_id = 10 + (start + k) % 90
        fd = os.open(f"/tmp/oedipus_ros-test-session-{domain_id}.lock", os.O_RDWR | os.O_CREAT, 0o666)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            os.close(fd)
            continue
        _SESSION_LOCKS.append(fd)  # held (open) for the life of the session
        return domain_id
    raise RuntimeError("every test-session domain id 10..99 is held by another pytest session")


_SESSION_LOCKS: list[int] = []
if "ROS_DOMAIN_ID" not in os.environ:
    os.environ["ROS_DOMAIN_ID"] = str(_session_domain())
