"""Test-wide settings: DDS stays on loopback, tests use their own ROS domain."""

from __future__ import annotations

import fcntl
import os

import pytest

# Every process that may create a ROS node keeps discovery on localhost.
os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"


#: Session domains (one per pytest session, below) and the ids a run without a given domain scans
#: (``OEDIPUS_ROS_DOMAIN_RANGE``, oedipus_ros.ros.domain): apart, so that a scanning run of one
#: session (``run_mission(domain_id=-1)``, a command started without ROS_DOMAIN_ID) never takes the
#: domain another session's tests use by id (seen: its run lock made the other session's in-process
#: runs fail with "ROS_DOMAIN_ID=10 is in use", and that session's probes heard the graph).
SESSION_DOMAINS = range(10, 60)
#: The scanning ids, cut into blocks: each session scans only its own block (``scan_block``), so the
#: tests that name scanning ids (a held domain, a free one next to it) never meet another session's
#: runs or tests there (seen with three sessions at once: one session's lease on its "free" id made
#: another's domain tests fail).
SCAN_DOMAINS = range(60, 100)
SCAN_BLOCK = 8


def _hold(path: str) -> bool:
    """Take an exclusive flock on ``path`` for the life of the session, if no other process holds it."""
    fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o666)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        os.close(fd)
        return False
    _SESSION_LOCKS.append(fd)  # held (open) until the process ends, when the kernel drops the lock
    return True


def _session_domain() -> int:
    """A ROS domain id for this test session that no other session on the machine holds.

    Linux supports ids 0..101 with the default port mapping (higher ones run into the ephemeral
    port range); the scan starts at a pid-dependent id of :data:`SESSION_DOMAINS`, away from the
    default 0. The session keeps an exclusive flock on its own lock file (not the run lock of
    oedipus_ros.ros.domain, which each in-process run of the session takes and releases), so two
    pytest sessions at once never share a domain; the kernel drops the lock when the process ends.
    """
    n = len(SESSION_DOMAINS)
    start = os.getpid() % n
    for k in range(n):
        domain_id = SESSION_DOMAINS[(start + k) % n]
        if _hold(f"/tmp/oedipus_ros-test-session-{domain_id}.lock"):
            return domain_id
    raise RuntimeError(f"every test-session domain id {SESSION_DOMAINS.start}..{SESSION_DOMAINS.stop - 1} "
                       "is held by another pytest session")


def _session_scan_block() -> str:
    """A block of :data:`SCAN_BLOCK` scanning ids that no other session on the machine holds, as
    ``"lo-hi"`` (``OEDIPUS_ROS_DOMAIN_RANGE``): an exclusive flock per block, held like the session
    domain's."""
    for lo in range(SCAN_DOMAINS.start, SCAN_DOMAINS.stop, SCAN_BLOCK):
        if _hold(f"/tmp/oedipus_ros-test-scan-{lo}.lock"):
            return f"{lo}-{min(lo + SCAN_BLOCK, SCAN_DOMAINS.stop) - 1}"
    raise RuntimeError(f"every block of scanning domain ids {SCAN_DOMAINS.start}..{SCAN_DOMAINS.stop - 1} "
                       "is held by another pytest session")


_SESSION_LOCKS: list[int] = []
if "ROS_DOMAIN_ID" not in os.environ:
    os.environ["ROS_DOMAIN_ID"] = str(_session_domain())
if "OEDIPUS_ROS_DOMAIN_RANGE" not in os.environ:
    os.environ["OEDIPUS_ROS_DOMAIN_RANGE"] = _session_scan_block()


@pytest.fixture
def scan_block() -> tuple[int, int]:
    """This session's scanning ids (lo, hi), inclusive: where a test may name ids a run can scan."""
    lo, hi = os.environ["OEDIPUS_ROS_DOMAIN_RANGE"].split("-")
    return int(lo), int(hi)
