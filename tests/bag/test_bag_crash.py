"""Crash safety with a real writer process.

A child process writes messages in a loop through BagWriter (small chunks) and prints how many
messages are in chunks already on disk. Killed with SIGKILL, its file has no summary, yet every
message of the complete chunks reads back (at least as many as it reported flushed), in order and
decodable, with a warning. A program that closes its writer on the way out (``with BagWriter``,
SIGTERM turned into SystemExit, SIGINT's KeyboardInterrupt) finishes the file on SIGTERM and SIGINT:
summary present, mcap's indexed reader and rosbags read it. The child sets both dispositions itself
(nothing depends on what it inherits).
"""

from __future__ import annotations

import contextlib
import os
import select
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest
from geometry_msgs.msg import Vector3Stamped
from rclpy.serialization import deserialize_message
from rosgraph_msgs.msg import Clock

from oedipus_ros.bag import BagReader

REPO = Path(__file__).resolve().parents[2]
WRITER = textwrap.dedent('''
    import signal, struct, sys, time
    from oedipus_ros.bag import BagWriter, build_manifest

    def vector3_stamped(i):  # CDR of geometry_msgs/Vector3Stamped, stamp = i ms, x = i / 2
        frame = b"aft/body\\x00"
        b = b"\\x00\\x01\\x00\\x00" + struct.pack("<iII", i // 1000, (i % 1000) * 1_000_000, len(frame)) + frame
        return b + bytes(-(len(b) - 4) % 8) + struct.pack("<ddd", i * 0.5, -i * 0.25, 1.0)

    def clock(i):
        return b"\\x00\\x01\\x00\\x00" + struct.pack("<iI", i // 1000, (i % 1000) * 1_000_000)

    def on_term(signum, frame):
        raise SystemExit(128 + signum)

    path, mode = sys.argv[1], sys.argv[2]
    if mode == "signals":  # as a program does: the writer closes on the way out of the with block
        signal.signal(signal.SIGINT, signal.default_int_handler)
        signal.signal(signal.SIGTERM, on_term)
    manifest = build_manifest(None, name="crash", parameters={"graph.step": 0.001}, seed=5, commit=None)
    w = BagWriter(path, chunk_size=2048, manifest=manifest)
    flushed = 0
    try:
        with w:
            w.add_topic("/aft/angular_velocity", "geometry_msgs/msg/Vector3Stamped")
            w.add_topic("/clock", "rosgraph_msgs/msg/Clock")
            for i in range(10**7):
                t = 1_000_000_000 + i * 1_000_000
                w.write("/clock", clock(i), log_time_ns=t)
                w.write("/aft/angular_velocity", vector3_stamped(i), log_time_ns=t, publish_time_ns=t)
                if w.flushed_message_count != flushed:
                    flushed = w.flushed_message_count
                    print(f"flushed {flushed}", flush=True)
                time.sleep(0.0001)
    except KeyboardInterrupt:
        print(f"interrupted closed={w.closed}", flush=True)
        sys.exit(130)
    except SystemExit:
        print(f"terminated closed={w.closed}", flush=True)
        raise
''')


def _start(tmp_path: Path, mode: str) -> tuple[subprocess.Popen, Path]:
    script = tmp_path / "writer.py"
    script.write_text(WRITER)
    path = tmp_path / f"{mode}.mcap"
    env = dict(os.environ, PYTHONPATH=str(REPO), PYTHONUNBUFFERED="1")
    proc = subprocess.Popen([sys.executable, str(script), str(path), mode], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, env=env)
    return proc, path


def _lines(proc: subprocess.Popen, until, timeout: float = 20.0) -> list[str]:
    """Read the child's stdout lines until ``until(lines)`` or EOF (bounded by ``timeout``)."""
    lines, buf = [], b""
    fd = proc.stdout.fileno()
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        ready, _, _ = select.select([fd], [], [], 0.1)
        if not ready:
            if proc.poll() is not None:
                break
            continue
        chunk = os.read(fd, 65536)
        if not chunk:
            break
        buf += chunk
        *done, buf = buf.split(b"\n")
        lines += [x.decode() for x in done]
        if until(lines):
            return lines
    return lines


def _flushed(lines: list[str]) -> int:
    return max([int(x.split()[1]) for x in lines if x.startswith("flushed ")], default=0)


def _run_and_signal(tmp_path: Path, mode: str, sig: int) -> tuple[Path, int, list[str], int, str]:
    proc, path = _start(tmp_path, mode)
    try:
        lines = _lines(proc, lambda ls: _flushed(ls) >= 600)
        assert _flushed(lines) >= 600, f"writer did not get going: {lines[-3:]} {proc.stderr.read1(4000)!r}"
        proc.send_signal(sig)
        lines += _lines(proc, lambda ls: False, timeout=15.0)
        rc = proc.wait(timeout=15)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
        proc.stdout.close()
        stderr = proc.stderr.read().decode(errors="replace")
        proc.stderr.close()
    return path, _flushed(lines), lines, rc, stderr


def _check_messages(path: Path) -> list:
    """Every message decodes and is the writer's sequence: a prefix, in log-time order."""
    with BagReader(path) as r:
        msgs = list(r.messages())
        counts = {t: i.message_count for t, i in r.topics().items()}
        manifest = r.manifest()
    assert manifest is not None and manifest["scenario"]["name"] == "crash" and manifest["seed"] == 5
    assert [m.log_time_ns for m in msgs] == sorted(m.log_time_ns for m in msgs)
    v = [m for m in msgs if m.topic == "/aft/angular_velocity"]
    c = [m for m in msgs if m.topic == "/clock"]
    assert counts == {"/aft/angular_velocity": len(v), "/clock": len(c)}
    for i, m in enumerate(v):
        d = deserialize_message(m.data, Vector3Stamped)
        assert (d.vector.x, d.vector.y, d.header.frame_id) == (i * 0.5, -i * 0.25, "aft/body")
        assert m.log_time_ns == m.publish_time_ns == 1_000_000_000 + i * 1_000_000
        assert m.type_name == "geometry_msgs/msg/Vector3Stamped"
    for i, m in enumerate(c):
        assert deserialize_message(m.data, Clock).clock.nanosec == (i % 1000) * 1_000_000
    assert abs(len(v) - len(c)) <= 1
    return msgs


def test_sigkill_leaves_every_complete_chunk_readable(tmp_path) -> None:
    path, flushed, lines, rc, _ = _run_and_signal(tmp_path, "kill", signal.SIGKILL)
    assert rc == -signal.SIGKILL
    with BagReader(path) as r:
        assert not r.complete
        assert any(str(path) in w and "no MCAP footer" in w and "byte offset" in w for w in r.warnings), r.warnings
    msgs = _check_messages(path)
    assert len(msgs) >= flushed >= 600


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT], ids=["SIGTERM", "SIGINT"])
def test_sigterm_and_sigint_finish_the_file(tmp_path, sig) -> None:
    path, flushed, lines, rc, stderr = _run_and_signal(tmp_path, "signals", sig)
    assert "Traceback" not in stderr, stderr
    if sig == signal.SIGTERM:
        assert rc == 128 + signal.SIGTERM and "terminated closed=True" in lines  # SystemExit after closing
    else:
        assert rc == 130 and "interrupted closed=True" in lines  # KeyboardInterrupt after closing
    with BagReader(path) as r:
        assert r.complete and r.warnings == []
    msgs = _check_messages(path)
    assert len(msgs) >= flushed >= 600

    from mcap.reader import make_reader
    from rosbags.highlevel import AnyReader

    with open(path, "rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        assert summary is not None and summary.statistics.message_count == len(msgs)
        assert sum(1 for _ in reader.iter_messages()) == len(msgs)
        assert any(m.name == "rosbag2" for m in reader.iter_metadata())
    with AnyReader([path]) as ar:
        assert ar.message_count == len(msgs)


@pytest.mark.parametrize("threshold", [40, 250, 1500])
def test_sigkill_at_various_points(tmp_path, threshold) -> None:
    proc, path = _start(tmp_path, "kill")
    try:
        lines = _lines(proc, lambda ls: _flushed(ls) >= threshold)
        proc.kill()
        lines += _lines(proc, lambda ls: False, timeout=10.0)
        proc.wait(timeout=10)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
        proc.stdout.close()
        proc.stderr.close()
    msgs = _check_messages(path)
    assert len(msgs) >= _flushed(lines) >= threshold
    print(f"\nSIGKILL after {threshold}: {_flushed(lines)} reported flushed, {len(msgs)} recovered")


def test_close_from_a_handler_during_write_is_deferred_to_its_end(tmp_path) -> None:
    """A signal handler that calls close() while write() is running (here: while a chunk is being
    written) closes the file only after that write; the file is complete and holds every message."""
    from oedipus_ros.bag import BagWriter
    from oedipus_ros.bag.writer import _DiskStream

    w = BagWriter(tmp_path / "deferred.mcap", chunk_size=512)
    w.add_topic("/clock", "rosgraph_msgs/msg/Clock")
    prev = signal.signal(signal.SIGUSR1, lambda s, f: w.close())
    real = _DiskStream.write
    state = {"raised": False, "open_after": None}

    def interrupted(self, data):  # noqa: ANN001
        if not state["raised"] and data[:1] == b"\x06":  # the first chunk record
            state["raised"] = True
            signal.raise_signal(signal.SIGUSR1)  # handled in the main thread, while this write runs
            state["open_after"] = not w.closed
        return real(self, data)

    try:
        _DiskStream.write = interrupted
        i = 0
        while not w.closed:
            w.write("/clock", b"\x00\x01\x00\x00" + i.to_bytes(4, "little") * 2, log_time_ns=i)
            i += 1
    finally:
        _DiskStream.write = real
        signal.signal(signal.SIGUSR1, prev)
    assert state == {"raised": True, "open_after": True}
    with BagReader(w.path) as r:
        assert r.complete and r.warnings == [] and r.message_count() == i


@contextlib.contextmanager
def _interrupt_on_record(opcode: bytes):
    """While active, the first write of an MCAP record with ``opcode`` sends this process SIGUSR1,
    whose handler raises KeyboardInterrupt (process-directed, like Ctrl-C / kill), then waits a
    little so the handler may run in the main thread meanwhile. Yields a list that is non-empty
    once it fired."""
    from oedipus_ros.bag.writer import _DiskStream

    def handler(signum, frame):  # noqa: ANN001
        raise KeyboardInterrupt

    prev = signal.signal(signal.SIGUSR1, handler)
    real = _DiskStream.write
    fired: list[bool] = []

    def slow(self, data):  # noqa: ANN001
        if data[:1] == opcode and not fired:
            fired.append(True)
            os.kill(os.getpid(), signal.SIGUSR1)
            time.sleep(0.05)
        return real(self, data)

    _DiskStream.write = slow
    try:
        yield fired
    finally:
        _DiskStream.write = real
        signal.signal(signal.SIGUSR1, prev)


def test_keyboard_interrupt_during_a_chunk_write_keeps_the_file_whole(tmp_path) -> None:
    """KeyboardInterrupt raised while a chunk is on its way to the file: the chunk is still written
    whole, ``with`` closes the file, and every message acknowledged (and the interrupted one) reads back."""
    from oedipus_ros.bag import BagWriter

    path = tmp_path / "interrupted.mcap"
    acknowledged = 0
    with _interrupt_on_record(b"\x06") as fired:  # the first chunk record
        with pytest.raises(KeyboardInterrupt):
            with BagWriter(path, chunk_size=512) as w:
                w.add_topic("/clock", "rosgraph_msgs/msg/Clock")
                for i in range(10_000):
                    w.write("/clock", b"\x00\x01\x00\x00" + i.to_bytes(4, "little") * 2, log_time_ns=i)
                    acknowledged += 1
    assert fired and w.closed and w.error is None
    with BagReader(path) as r:
        assert r.complete and r.warnings == []
        assert r.message_count() == acknowledged + 1 == w.message_count
    from mcap.reader import make_reader

    with open(path, "rb") as f:
        assert make_reader(f).get_summary().statistics.message_count == acknowledged + 1


def test_keyboard_interrupt_during_close_still_finishes_the_file(tmp_path) -> None:
    """A second Ctrl-C while close() writes the summary: the file is still finished and released."""
    from oedipus_ros.bag import BagWriter

    path = tmp_path / "close.mcap"
    w = BagWriter(path, chunk_size=512)
    w.add_topic("/clock", "rosgraph_msgs/msg/Clock")
    for i in range(300):
        w.write("/clock", b"\x00\x01\x00\x00" + i.to_bytes(4, "little") * 2, log_time_ns=i)
    with _interrupt_on_record(b"\x0f") as fired:  # the data end record: close() is under way
        try:
            w.close()
        except KeyboardInterrupt:
            pass
        w.close()  # waits for the close in progress; idempotent
    assert fired and w.closed and w.error is None
    with BagReader(path) as r:
        assert r.complete and r.warnings == [] and r.message_count() == 300
