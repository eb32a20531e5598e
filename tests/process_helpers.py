"""Test helper: the end of a run whose nodes are separate processes."""

from __future__ import annotations

import subprocess
import time


def drain_and_reap(executor, procs: list[subprocess.Popen], *, drain_s: float = 1.0, timeout: float = 60.0) -> None:  # noqa: ANN001
    """Spin ``executor`` until every process has exited (each sends its last messages before it
    exits: an event, not a fixed wait), then ``drain_s`` more for what is still in flight; then
    reap them: each must exit 0 without a traceback (its stderr tail is the assertion message)."""
    end = time.monotonic() + timeout
    while any(p.poll() is None for p in procs) and time.monotonic() < end:
        executor.spin_once(timeout_sec=0.02)
    end = time.monotonic() + drain_s
    while time.monotonic() < end:
        executor.spin_once(timeout_sec=0.02)
    for p in procs:
        _out, err = p.communicate(timeout=timeout)
        assert p.returncode == 0, err[-2000:]
        assert "Traceback" not in err, err[-2000:]
