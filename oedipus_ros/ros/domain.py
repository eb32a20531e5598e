"""ROS domain ids for in-process runs: one per run, never shared by two concurrent runs.

A run holds an exclusive ``fcntl.flock`` on ``/tmp/oedipus_ros-domain-<id>.lock``
for as long as it runs (the kernel drops it when the process dies, so a killed
run never leaves a stale lock). Without ``ROS_DOMAIN_ID`` in the environment
the first free id of :data:`DOMAIN_RANGE` is taken (ids >= 102 run into the
ephemeral port range and break discovery); ``OEDIPUS_ROS_DOMAIN_RANGE=LO-HI``
narrows the scan. An explicit ``ROS_DOMAIN_ID`` (or ``domain_id`` argument) is
respected, but still locked: a second run on the same id fails at once naming
the process that holds it, instead of crashing both runs later.

Nodes started as their own processes (``ros2 run``) take a *shared* lock on
their domain (:func:`share_domain`), so an in-process run never picks, and an
explicit one refuses, a domain on which a hand-started graph is running.
"""

from __future__ import annotations

from dataclasses import dataclass
import fcntl
import os
from pathlib import Path

from ..errors import ParameterError

DOMAIN_RANGE = (10, 99)
LOCK_DIR = Path("/tmp")


@dataclass
class DomainLease:
    """A ROS domain id held for a run; :meth:`release` (or ``with``) gives it back."""

    domain_id: int
    path: Path
    fd: int | None
    exclusive: bool = True

    def release(self) -> None:
        if self.fd is not None:
            if self.exclusive:
                os.ftruncate(self.fd, 0)  # no stale pid for the next holder's messages
            os.close(self.fd)  # closing drops the flock
            self.fd = None

    def __enter__(self) -> "DomainLease":
        return self

    def __exit__(self, *exc: object) -> None:
        self.release()


def lock_path(domain_id: int) -> Path:
    return LOCK_DIR / f"oedipus_ros-domain-{domain_id}.lock"


def _try_lock(domain_id: int) -> DomainLease | None:
    path = lock_path(domain_id)
    fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o666)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        os.close(fd)
        return None
    os.ftruncate(fd, 0)
    os.write(fd, f"{os.getpid()}\n".encode())
    return DomainLease(domain_id, path, fd)



def domain_id_from_env() -> int | None:
    """``$ROS_DOMAIN_ID`` as an id (None if unset or blank); ParameterError unless an integer in 0..101.

    Checked before ``rclpy.init``, which would raise an RCLError traceback for text, and would run
    a node on an id above 101 whose ports collide with the ephemeral range (no discovery).
    """
    text = os.environ.get("ROS_DOMAIN_ID", "").strip()
    if not text:
        return None
    try:
        domain_id = int(text)
    except ValueError:
        raise ParameterError(f"ROS_DOMAIN_ID={text!r} is not an integer (allowed 0..101)") from None
    if not 0 <= domain_id <= 101:
        raise ParameterError(f"ROS_DOMAIN_ID={domain_id} is out of range; allowed 0..101")
    return domain_id


def share_domain() -> DomainLease | None:
    """Shared lock on ``$ROS_DOMAIN_ID`` (default 0) for a node process; None if a run holds it
    exclusively (the node then hears that run: its second-clock check will say so)."""
    text = os.environ.get("ROS_DOMAIN_ID", "").strip() or "0"
    try:
        domain_id = int(text)
    except ValueError:
        return None
    try:
        fd = os.open(lock_path(domain_id), os.O_RDWR | os.O_CREAT, 0o666)
    except OSError:
        return None
    try:
        fcntl.flock(fd, fcntl.LOCK_SH | fcntl.LOCK_NB)
    except BlockingIOError:
        os.close(fd)
        return None
    return DomainLease(domain_id, lock_path(domain_id), fd, exclusive=False)


def domain_in_use(domain_id: int) -> str | None:
    """Who holds ROS domain ``domain_id`` (an in-process run's exclusive lease, or node processes'
    shared ones), as a phrase for a message; None if no oedipus_ros run or node holds it.

    For a command that publishes into a domain without being a node of a graph (the replay): it
    should refuse a held domain, or lease a free one (:func:`acquire_domain`), rather than inject
    its messages into a live run. The lock file is only probed (an exclusive try-lock, released at once).
    """
    path = lock_path(domain_id)
    try:
        fd = os.open(path, os.O_RDONLY)
    except OSError:
        return None  # never leased on this machine
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        return _holder(domain_id)
    else:
        fcntl.flock(fd, fcntl.LOCK_UN)
        return None
    finally:
        os.close(fd)


def _holder(domain_id: int) -> str:
    try:
        pid = lock_path(domain_id).read_text().strip()
    except OSError:
        pid = ""
    return f"process {pid}" if pid else "nodes started by hand"


def _scan_range() -> tuple[int, int]:
    text = os.environ.get("OEDIPUS_ROS_DOMAIN_RANGE", "").strip()
    if not text:
        return DOMAIN_RANGE
    try:
        lo, hi = (int(x) for x in text.split("-"))
    except ValueError:
        lo = hi = -1
    if not (0 <= lo <= hi <= 101):
        raise ParameterError(f"OEDIPUS_ROS_DOMAIN_RANGE={text!r}: expected LO-HI with 0 <= LO <= HI <= 101")
    return lo, hi


def acquire_domain(domain_id: int | None = None, *, from_env: bool = True) -> DomainLease:
    """Lock ``domain_id`` (else ``$ROS_DOMAIN_ID`` if ``from_env``, else the first free id in the scan range)."""
    explicit = domain_id
    if explicit is None and from_env:
        explicit = domain_id_from_env()
    if explicit is not None:
        if not 0 <= explicit <= 101:
            raise ParameterError(f"ROS domain id {explicit} is out of range; allowed 0..101")
        lease = _try_lock(explicit)
        if lease is None:
            raise ParameterError(
                f"ROS_DOMAIN_ID={explicit} is in use by another oedipus_ros run ({_holder(explicit)}, lock "
                f"{lock_path(explicit)}); two graphs on one domain would hear each other: unset ROS_DOMAIN_ID "
                f"(a free domain is chosen) or pick another")
        return lease
    lo, hi = _scan_range()
    for d in range(lo, hi + 1):
        lease = _try_lock(d)
        if lease is not None:
            return lease
    raise ParameterError(f"every ROS domain id in {lo}..{hi} is in use by another oedipus_ros run "
                          f"(locks {LOCK_DIR}/oedipus_ros-domain-*.lock)")


def join_domain(domain_id: int | None = None) -> DomainLease:
    """Shared lock on ``domain_id`` (default ``$ROS_DOMAIN_ID``, else 0) for a process that feeds a
    domain from outside a run, as a replay does; :class:`ParameterError` naming the holder if a
    run holds the domain exclusively (an in-process mission: the replay would steer its graph).
    Hand-started nodes hold shared locks too, so a replay may feed them."""
    if domain_id is None:
        text = os.environ.get("ROS_DOMAIN_ID", "").strip() or "0"
        try:
            domain_id = int(text)
        except ValueError:
            raise ParameterError(f"ROS_DOMAIN_ID={text!r} is not an integer (allowed 0..101)") from None
    if not 0 <= domain_id <= 101:
        raise ParameterError(f"ROS domain id {domain_id} is out of range; allowed 0..101")
    path = lock_path(domain_id)
    fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o666)
    try:
        fcntl.flock(fd, fcntl.LOCK_SH | fcntl.LOCK_NB)
    except BlockingIOError:
        os.close(fd)
        raise ParameterError(
            f"ROS_DOMAIN_ID={domain_id} is held by an oedipus_ros run ({_holder(domain_id)}, lock {path}): "
            f"replaying into it would feed that run's graph; wait for it to end or pick another "
            f"ROS_DOMAIN_ID") from None
    return DomainLease(domain_id, path, fd, exclusive=False)
