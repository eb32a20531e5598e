"""The replay's check: is a ROS domain held by a run or by node processes?"""

from __future__ import annotations

import os

from oedipus_ros.ros.domain import acquire_domain, domain_in_use, share_domain


def test_a_held_domain_names_its_holder_and_a_free_one_is_free(monkeypatch):
    # the lease is taken in the session's scanning block (OEDIPUS_ROS_DOMAIN_RANGE, tests/conftest.py)
    with acquire_domain(from_env=False) as lease:  # a mission's exclusive lease
        assert domain_in_use(lease.domain_id) == f"process {os.getpid()}"
    assert domain_in_use(lease.domain_id) is None  # released
    monkeypatch.setenv("ROS_DOMAIN_ID", str(lease.domain_id))
    shared = share_domain()  # a node process's shared lease
    try:
        assert shared is not None and domain_in_use(lease.domain_id) is not None
    finally:
        shared.release()
    assert domain_in_use(lease.domain_id) is None
