"""One sweep at a time per results table (real processes; a case blocks until the test lets it go)."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from oedipus_ros.errors import LocatedError
from oedipus_ros.sweep.table import Column, TableLock, open_table

SHORT = "set:\n  booms.n_modes: 1\n  flight.end: 125\n"

LAUNCHER = """
import sys
from oedipus_ros.sweep import spec
spec.RUNNERS["block"] = "blockrunner:block"
if __name__ == "__main__":  # the pool's workers import this file too
    from oedipus_ros.cli.sweep import main
    sys.exit(main(sys.argv[1:]))
"""

BLOCK_RUNNER = """
import os, time

def block(task):
    # holds the sweep (and so its table) open until the test creates the release file
    release = os.environ["OEDIPUS_TEST_RELEASE"]
    end = time.monotonic() + 300
    while not os.path.exists(release) and time.monotonic() < end:
        time.sleep(0.02)
    from oedipus_ros.sweep.run import run_core
    return run_core(task)
"""


@pytest.fixture()
def launcher(tmp_path):
    (tmp_path / "launch.py").write_text(LAUNCHER)
    (tmp_path / "blockrunner.py").write_text(BLOCK_RUNNER)
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(tmp_path), os.environ.get("PYTHONPATH", "")]),
           "OEDIPUS_TEST_RELEASE": str(tmp_path / "release")}

    def start(sweep: Path, *args: str) -> subprocess.Popen:
        return subprocess.Popen(
            [sys.executable, str(tmp_path / "launch.py"), str(sweep), "--no-progress", "--workers", "1", *args],
            env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True,
            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))

    return start


def _sweep(tmp_path: Path, name: str, values: str, output: Path, runner: str = "block") -> Path:
    p = tmp_path / name
    p.write_text(f"scenario: aft_tether\n{SHORT}grid:\n  tether.tension: {values}\nrunner: {runner}\noutput: {output}\n")
    return p


def _wait_for_lock(lock: Path, proc: subprocess.Popen, timeout: float = 120.0) -> str:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        text = lock.read_text().strip() if lock.exists() else ""
        if text:
            return text
        if proc.poll() is not None:
            raise AssertionError(f"first sweep ended early: {proc.communicate()}")
        time.sleep(0.02)
    raise AssertionError(f"{lock} never appeared")


@pytest.mark.parametrize("suffix", [".csv", ".parquet"])
def test_a_second_sweep_on_the_same_table_fails_at_once(tmp_path, launcher, suffix):
    out = tmp_path / f"out{suffix}"
    first = _sweep(tmp_path, "a.yaml", "[0.5, 1.0]", out)
    other = _sweep(tmp_path, "b.yaml", "[1.5, 2.0]", out)  # a different sweep, same columns, same table
    a = launcher(first)
    try:
        assert _wait_for_lock(tmp_path / f"out{suffix}.lock", a) == str(a.pid)
        for sweep in (first, other):  # the same sweep started twice, and another sweep on the same table
            b = launcher(sweep)
            try:
                _, err = b.communicate(timeout=120)  # "at once": it never reaches the blocking case
            finally:
                if b.poll() is None:
                    os.killpg(b.pid, signal.SIGKILL)
                    b.communicate()
            assert b.returncode == 2, err
            assert err.count("\n") == 1 and "Traceback" not in err, err
            assert f"{out}: output: is being written by another sweep (pid {a.pid}" in err, err
        (tmp_path / "release").touch()
        _, err = a.communicate(timeout=300)
        assert a.returncode == 0, err
    finally:
        if a.poll() is None:
            os.killpg(a.pid, signal.SIGKILL)
            a.communicate()
    assert not (tmp_path / f"out{suffix}.lock").exists()
    # the table is free again: the other sweep now refuses it for its content, not for the lock
    b = launcher(other)
    _, err = b.communicate(timeout=120)
    assert b.returncode == 2 and "not in this sweep" in err, err


def test_a_lock_left_by_a_killed_sweep_is_free(tmp_path, launcher):
    out = tmp_path / "out.csv"
    first = _sweep(tmp_path, "a.yaml", "[0.5]", out)
    a = launcher(first)
    try:
        _wait_for_lock(tmp_path / "out.csv.lock", a)
    finally:
        os.killpg(a.pid, signal.SIGKILL)
        a.communicate()
    assert (tmp_path / "out.csv.lock").exists()  # left behind, but no process holds it
    (tmp_path / "release").touch()
    b = launcher(first)
    _, err = b.communicate(timeout=300)
    assert b.returncode == 0, err
    assert not (tmp_path / "out.csv.lock").exists()


def test_the_lock_follows_symlinks_and_is_released_on_errors(tmp_path):
    cols = [Column("case_id", "str"), Column("case_index", "int"), Column("status", "str"), Column("error", "str")]
    real = tmp_path / "real.csv"
    link = tmp_path / "link.csv"
    link.symlink_to(real)
    t = open_table(real, cols, {"a"})
    with pytest.raises(LocatedError, match=r"link\.csv: output: is being written by another sweep \(pid \d+"):
        open_table(link, cols, {"a"})
    assert TableLock(link).path == TableLock(real).path == tmp_path / "real.csv.lock"
    t.close()
    assert not (tmp_path / "real.csv.lock").exists()
    with pytest.raises(LocatedError, match="different columns"):
        open_table(real, cols[:2], {"a"})
    open_table(real, cols, {"a"}).close()  # the failed open above released its lock
