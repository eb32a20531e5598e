"""Bag names that never collide, ``--overwrite``, and a full disk.

Real processes where the item is about them: two writer processes opening default-named bags in
the same second in one directory; ``oedipus-mission`` recording onto a 64 KiB tmpfs (mounted
here when the test runs as root; skipped with the reason otherwise). The simulated full disk
makes ``os.write`` fail with ENOSPC after a byte budget.
"""

from __future__ import annotations

import errno
import os
import subprocess
import sys
import tempfile
import textwrap
import time
from pathlib import Path

import pytest

from oedipus_ros.bag import BagReader, BagWriter
from oedipus_ros.errors import BagError
from oedipus_ros.bag.names import default_bag_path

REPO = Path(__file__).resolve().parents[2]
CLOCK = "rosgraph_msgs/msg/Clock"


def _clock(i: int) -> bytes:
    return b"\x00\x01\x00\x00" + i.to_bytes(4, "little") * 2


def _env() -> dict[str, str]:
    return dict(os.environ, PYTHONPATH=str(REPO), PYTHONUNBUFFERED="1", ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")


# --------------------------------------------------------------------------- item 6: names


def test_default_names_from_two_processes_in_the_same_second_differ(tmp_path) -> None:
    """Two processes open a default-named bag at the same instant in one directory: both succeed,
    with different names (second-resolution names clashed: the second run failed). The instant is
    given to both (``now``), not waited for on the wall clock: the same second whatever the load."""
    code = textwrap.dedent("""
        import sys
        from datetime import datetime, timezone
        from oedipus_ros.bag import BagWriter
        from oedipus_ros.bag.names import default_bag_path
        path = default_bag_path("aft_tether", "file", now=datetime.fromtimestamp(float(sys.argv[1]), timezone.utc))
        with BagWriter(path) as w:
            w.add_topic("/clock", "rosgraph_msgs/msg/Clock")
            w.write("/clock", b"\\x00\\x01\\x00\\x00" + bytes(8), log_time_ns=1)
        print(path)
    """)
    start = int(time.time()) + 0.2  # one instant for both
    procs = [subprocess.Popen([sys.executable, "-c", code, str(start)], cwd=tmp_path, env=_env(),
                              stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True) for _ in range(2)]
    outs = [p.communicate(timeout=60) for p in procs]
    assert [p.returncode for p in procs] == [0, 0], [o[1][-2000:] for o in outs]
    paths = [Path(o[0].strip()) for o in outs]
    assert paths[0] != paths[1]
    stems = [p.name for p in paths]
    second = len("aft_tether_20261215T035444")
    assert stems[0][:second] == stems[1][:second], stems  # the same second indeed
    for p in paths:
        assert p.parent == Path("bags")
        with BagReader(tmp_path / p) as r:
            assert r.complete and r.message_count() == 1


def test_default_name_layout() -> None:
    from datetime import datetime, timezone

    t = datetime(2026, 12, 15, 3, 4, 5, 67, tzinfo=timezone.utc)
    assert default_bag_path("s", "file", now=t, pid=42) == Path("bags/s_20261215T030405_000067Z-p42.mcap")
    assert default_bag_path("s", "directory", now=t, pid=42, root="out") == Path("out/s_20261215T030405_000067Z-p42")
    assert default_bag_path("s", "file", now=t, pid=42) != default_bag_path("s", "file", now=t, pid=43)


def test_existing_file_is_refused_unless_overwrite(tmp_path) -> None:
    path = tmp_path / "run.mcap"
    with BagWriter(path) as w:
        w.add_topic("/clock", CLOCK)
        w.write("/clock", _clock(1), log_time_ns=1)
    with pytest.raises(BagError, match=r"already exists.*--overwrite"):
        BagWriter(path)
    with BagReader(path) as r:  # untouched by the refused open
        assert r.complete and r.message_count() == 1
    with BagWriter(path, overwrite=True) as w:
        w.add_topic("/clock", CLOCK)
    with BagReader(path) as r:
        assert r.complete and r.message_count() == 0


def _mission(args: list[str], cwd: Path, timeout: float = 240) -> subprocess.CompletedProcess:
    env = _env()
    env["ROS_DOMAIN_ID"] = os.environ.get("ROS_DOMAIN_ID", "43")
    return subprocess.run([sys.executable, "-m", "oedipus_ros.cli.mission", *args], cwd=cwd, env=env,
                          capture_output=True, text=True, timeout=timeout)


def _error_lines(stderr: str) -> list[str]:
    return [line for line in stderr.splitlines() if "error" in line.lower()]


def test_mission_overwrite_flag(tmp_path) -> None:
    """oedipus-mission on an existing record.path: one line and exit 2; with --overwrite, the run
    replaces the file."""
    bag = tmp_path / "run.mcap"
    bag.write_bytes(b"an older file")
    args = ["aft_tether", "--set", "flight.end=141", "--set", "coning.window_s=5", "--set", f"record.path={bag}"]
    res = _mission(args, tmp_path)
    assert res.returncode == 2, res.stderr[-3000:]
    assert "Traceback" not in res.stderr
    lines = _error_lines(res.stderr)
    assert len(lines) == 1 and str(bag) in lines[0] and "already exists" in lines[0], res.stderr[-3000:]
    assert bag.read_bytes() == b"an older file"
    res = _mission([*args, "--overwrite"], tmp_path)
    assert res.returncode == 0, res.stderr[-3000:]
    with BagReader(bag) as r:
        assert r.complete and r.message_count() > 0


# --------------------------------------------------------------------------- item 7: full disk, simulated


@pytest.fixture
def enospc_after(monkeypatch):
    """``enospc_after(writer_fd_holder, budget)``: os.write on the bag's descriptor writes at most
    ``budget`` bytes in total, then fails with ENOSPC (a disk that fills up)."""
    import oedipus_ros.bag.writer as writer_mod

    real = os.write
    state = {"budget": None}

    def write(fd, data):  # noqa: ANN001
        if state["budget"] is None or fd in (0, 1, 2):
            return real(fd, data)
        if state["budget"] <= 0:
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        n = real(fd, bytes(data[:state["budget"]]))
        state["budget"] -= n
        return n

    monkeypatch.setattr(writer_mod.os, "write", write)

    def arm(budget: int | None) -> None:
        state["budget"] = budget

    return arm


def test_full_disk_at_open_leaves_no_file(tmp_path, enospc_after) -> None:
    for budget in (0, 20, 200):  # nothing, part of the header, part of the manifest
        enospc_after(budget)
        path = tmp_path / f"open{budget}.mcap"
        with pytest.raises(BagError, match=rf"{path}: writing the (file header|metadata record .*) failed at "
                                                r"byte offset \d+: No space left on device"):
            BagWriter(path, manifest={"format": "test", "pad": "x" * 500})
        assert not path.exists()
    enospc_after(0)
    bagdir = tmp_path / "dir_layout"
    with pytest.raises(BagError, match="No space left"):
        BagWriter(bagdir, layout="directory")
    assert not bagdir.exists()  # the directory it created is gone too


def test_full_disk_mid_run_keeps_what_was_written(tmp_path, enospc_after) -> None:
    path = tmp_path / "mid.mcap"
    w = BagWriter(path, chunk_size=1024)
    w.add_topic("/clock", CLOCK)
    enospc_after(6000)
    with pytest.raises(BagError) as exc:
        for i in range(100_000):
            w.write("/clock", _clock(i), log_time_ns=1000 + i)
    msg = str(exc.value)
    assert msg.startswith(f"{path}: writing a chunk of ") and "No space left on device" in msg
    assert f"byte offset {exc.value.offset}" in msg and exc.value.offset == path.stat().st_size
    assert "\n" not in msg
    flushed = w.flushed_message_count
    with pytest.raises(BagError, match="earlier write error"):
        w.write("/clock", _clock(0), log_time_ns=1)
    enospc_after(None)
    w.close()
    w.close()
    with BagReader(path) as r:
        msgs = list(r.messages())
        assert not r.complete and r.warnings
    assert len(msgs) >= flushed > 0
    assert [m.log_time_ns for m in msgs] == list(range(1000, 1000 + len(msgs)))


# --------------------------------------------------------------------------- item 7: a real full filesystem


@pytest.fixture
def tiny_fs():
    """A 64 KiB tmpfs (needs root; skipped with the reason when mounting is refused)."""
    where = Path(tempfile.mkdtemp(prefix="bag_tinyfs_"))
    res = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=64k", "tmpfs", str(where)], capture_output=True,
                         text=True, timeout=30)
    if res.returncode != 0:
        where.rmdir()
        pytest.skip(f"cannot mount a small tmpfs here: {res.stderr.strip() or res.returncode}")
    try:
        yield where
    finally:
        subprocess.run(["umount", str(where)], capture_output=True, timeout=30)
        where.rmdir()


def test_writer_on_a_full_filesystem(tiny_fs) -> None:
    path = tiny_fs / "fill.mcap"
    w = BagWriter(path, chunk_size=4096)
    w.add_topic("/clock", CLOCK)
    with pytest.raises(BagError, match=rf"{path}: writing .* failed at byte offset \d+: No space left"):
        for i in range(1_000_000):
            w.write("/clock", _clock(i) + os.urandom(64), log_time_ns=i)
    flushed = w.flushed_message_count
    w.close()
    with BagReader(path) as r:
        assert r.message_count() >= flushed > 0
    with pytest.raises(BagError, match="No space left"):  # the disk is full at open
        BagWriter(tiny_fs / "second.mcap", manifest={"format": "test"})
    assert sorted(p.name for p in tiny_fs.iterdir()) == ["fill.mcap"]


def test_mission_on_a_full_filesystem(tiny_fs, tmp_path) -> None:
    """oedipus-mission recording onto a disk that fills up: one line naming the file and the byte
    offset, exit 2, no traceback, the bag written so far readable."""
    bag = tiny_fs / "run.mcap"
    res = _mission(["aft_tether", "--set", "flight.end=300", "--set", f"record.path={bag}",
                    "--set", "record.chunk_size_kib=8"], tmp_path)
    assert res.returncode == 2, res.stderr[-3000:]
    assert "Traceback" not in res.stderr and "FATAL" not in res.stderr, res.stderr[-3000:]
    lines = _error_lines(res.stderr)
    assert len(lines) == 1, res.stderr[-3000:]
    assert str(bag) in lines[0] and "byte offset" in lines[0] and "No space left on device" in lines[0]
    with BagReader(bag) as r:
        assert r.message_count() > 0 and r.manifest() is not None
    # and a full disk at open: one line, exit 2, no empty file left behind
    res = _mission(["aft_tether", "--set", "flight.end=300", "--set", f"record.path={tiny_fs / 'again.mcap'}"],
                   tmp_path)
    assert res.returncode == 2 and "Traceback" not in res.stderr
    lines = _error_lines(res.stderr)
    assert len(lines) == 1 and "again.mcap" in lines[0] and "No space left" in lines[0], res.stderr[-3000:]
    assert not (tiny_fs / "again.mcap").exists()


def test_recorder_process_on_a_full_filesystem(tiny_fs) -> None:
    """The recorder as its own process in a multi-process graph, recording onto a disk that fills
    up: it exits 2 with one line naming the file and the byte offset; the bag so far is readable."""
    env = _env()
    env["ROS_DOMAIN_ID"] = os.environ.get("ROS_DOMAIN_ID", "43")
    bag = tiny_fs / "rec.mcap"

    def spawn(node: str, extra: list[str]) -> subprocess.Popen:
        cmd = [sys.executable, "-m", f"oedipus_ros.nodes.{node}", "--ros-args", "--params-file",
               str(REPO / "config" / "aft_tether.yaml"), "-r", "__ns:=/aft", "-p", "flight.end:=800.0", *extra]
        return subprocess.Popen(cmd, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)

    parts = "['tether_node', 'payload_node', 'magnetometer_node', 'coning_node', 'recorder_node']"
    procs = {n: spawn(n, []) for n in ("tether_node", "payload_node", "magnetometer_node", "coning_node")}
    procs["recorder_node"] = spawn("recorder_node", ["-p", f"record.path:={bag}", "-p", "record.chunk_size_kib:=8"])
    procs["flight_sequence_node"] = spawn("flight_sequence_node", ["-p", f"participants:={parts}"])
    rec = procs["recorder_node"]
    try:
        rc = rec.wait(timeout=180)
        stderr = rec.stderr.read()
    finally:
        for p in procs.values():
            if p.poll() is None:
                p.kill()
            p.wait()
            p.stderr.close()
    assert rc == 2, stderr[-3000:]
    assert "Traceback" not in stderr and "FATAL" not in stderr, stderr[-3000:]
    lines = _error_lines(stderr)
    assert len(lines) == 1 and str(bag) in lines[0] and "byte offset" in lines[0], stderr[-3000:]
    assert "No space left on device" in lines[0]
    with BagReader(bag) as r:
        assert r.message_count() > 0
