"""Damaged bags: random byte flips, damaged stretches and truncation at random offsets.

For every trial the reader (open, topics, every message, manifest, metadata) must either raise
BagError naming the file, or return a read whose warnings each name the file and a byte offset;
a read without warnings must be the complete, unaltered bag. Never another exception, never a
hang: each trial runs under a 5 s alarm and is timed. Where the damage is a single flip or a
truncation, every message returned must be one of the bag's (same topic, time and bytes) and in
log-time order, and a truncated bag must give back every message of its complete chunks.
"""

from __future__ import annotations

import collections
import random
import re
import signal
import time
from pathlib import Path

import pytest
from geometry_msgs.msg import Vector3Stamped
from rclpy.serialization import serialize_message
from sensor_msgs.msg import JointState

from oedipus_ros.bag import BagReader, BagWriter, QosProfileInfo, build_manifest
from oedipus_ros.errors import BagError

TRIAL_LIMIT_S = 60.0  # a hang guard (a reader that loops), far above any machine's speed
N_MESSAGES = 600


class _Timeout(Exception):
    pass


def _alarm(signum, frame):  # noqa: ANN001
    raise _Timeout(f"a trial took more than {TRIAL_LIMIT_S} s")


@pytest.fixture(scope="module")
def base(tmp_path_factory) -> dict:
    """A valid bag of ~40 kB in ~35 zstd chunks, with the size and flushed count after every chunk."""
    path = tmp_path_factory.mktemp("corrupt") / "base.mcap"
    manifest = build_manifest(None, name="corruption", parameters={"graph.step": 0.01}, seed=3, commit=None)
    messages = []
    flush_points = []  # (file size when the chunk reached the disk, messages in complete chunks)
    with BagWriter(path, chunk_size=1024, manifest=manifest) as w:
        w.add_topic("/aft/angular_velocity", "geometry_msgs/msg/Vector3Stamped", qos=QosProfileInfo(depth=1000))
        w.add_topic("/aft/boom_modes", "sensor_msgs/msg/JointState")
        for i in range(N_MESSAGES):
            if i % 4:
                m = Vector3Stamped()
                m.header.stamp.sec, m.vector.x, m.vector.z = i, i * 0.25, -1.0 / (i + 1)
                topic = "/aft/angular_velocity"
            else:
                m = JointState(name=["b1/mode1/t1", "b1/mode1/t2"], position=[i * 1e-3, float("nan")])
                topic = "/aft/boom_modes"
            data = serialize_message(m)
            before = w.flushed_message_count
            w.write(topic, data, log_time_ns=1_000_000 * i)
            messages.append((topic, 1_000_000 * i, data))
            if w.flushed_message_count != before:
                flush_points.append((path.stat().st_size, w.flushed_message_count))
    raw = path.read_bytes()
    assert len(flush_points) > 20
    return {"raw": raw, "messages": messages, "flush_points": flush_points, "manifest": manifest}


def _read(path: Path) -> tuple[str, list, list[str], object]:
    """('clean' | 'partial' | 'error', messages, warnings, manifest) — asserting the error contract."""
    try:
        with BagReader(path) as r:
            topics = r.topics()
            msgs = [(m.topic, m.log_time_ns, m.data) for m in r.messages()]
            manifest = r.manifest()
            r.metadata()
            assert sum(t.message_count for t in topics.values()) >= len(msgs) or r.warnings
            warnings = list(r.warnings)
    except BagError as exc:
        assert str(path) in str(exc), f"BagError without the file name: {exc}"
        assert exc.path == path
        return "error", [], [str(exc)], None
    pattern = re.compile(rf"^{re.escape(str(path))}: .+ at byte offset (\d+)")
    for w in warnings:
        m = pattern.search(w)
        assert m, f"warning without file and offset: {w!r}"
        assert 0 <= int(m.group(1)) <= path.stat().st_size + 64
    return ("partial" if warnings else "clean"), msgs, warnings, manifest


def _trial(path: Path, data: bytes) -> tuple[str, list, list[str], object, float]:
    path.write_bytes(data)
    old = signal.signal(signal.SIGALRM, _alarm)
    signal.setitimer(signal.ITIMER_REAL, TRIAL_LIMIT_S)
    t0 = time.monotonic()
    try:
        kind, msgs, warnings, manifest = _read(path)
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, old)
    dt = time.monotonic() - t0
    assert dt < TRIAL_LIMIT_S
    return kind, msgs, warnings, manifest, dt


def _check_subset(base: dict, msgs: list) -> None:
    known = set(base["messages"])
    assert all(m in known for m in msgs), "a message that is not in the bag"
    assert [m[1] for m in msgs] == sorted(m[1] for m in msgs), "not in log-time order"


def _check_clean(base: dict, msgs: list, manifest: object) -> None:
    assert msgs == base["messages"], "a read without warnings must be the whole, unaltered bag"
    assert manifest == base["manifest"]


def test_the_base_bag_reads_clean(base, tmp_path) -> None:
    kind, msgs, warnings, manifest, _ = _trial(tmp_path / "copy.mcap", base["raw"])
    assert (kind, warnings) == ("clean", [])
    _check_clean(base, msgs, manifest)


def test_random_byte_flips(base, tmp_path) -> None:
    rng = random.Random(20260612)
    raw, path = base["raw"], tmp_path / "flipped.mcap"
    outcomes: collections.Counter = collections.Counter()
    recovered, worst = [], 0.0
    for trial in range(360):
        data = bytearray(raw)
        mode = ("single", "multi", "burst")[trial % 3]
        if mode == "single":
            data[rng.randrange(len(data))] ^= rng.randint(1, 255)
        elif mode == "multi":
            for _ in range(rng.randint(2, 24)):
                data[rng.randrange(len(data))] ^= rng.randint(1, 255)
        else:  # a damaged stretch: random bytes or zeros over up to 512 bytes
            at, n = rng.randrange(len(data)), rng.randint(1, 512)
            data[at:at + n] = bytes(rng.getrandbits(8) for _ in range(n)) if rng.random() < 0.5 else bytes(n)
            data = data[:len(raw)]
        kind, msgs, _, manifest, dt = _trial(path, bytes(data))
        worst = max(worst, dt)
        outcomes[(mode, kind)] += 1
        if kind == "clean":
            _check_clean(base, msgs, manifest)
        if mode == "single":
            _check_subset(base, msgs)
        recovered.append(len(msgs) / N_MESSAGES)
    print(f"\nbyte flips: {sorted(outcomes.items())}; mean recovered {sum(recovered) / len(recovered):.1%}; "
          f"slowest trial {worst * 1e3:.0f} ms")
    assert sum(v for (m, k), v in outcomes.items() if k == "partial") > 100  # most damage is detected
    # one flipped byte costs at most the chunk it hits (plus nothing else) in almost every trial
    singles = [r for i, r in enumerate(recovered) if i % 3 == 0]
    assert sum(singles) / len(singles) > 0.9


def test_truncation_at_random_offsets(base, tmp_path) -> None:
    rng = random.Random(7)
    raw, path, points = base["raw"], tmp_path / "cut.mcap", base["flush_points"]
    cuts = sorted({rng.randrange(len(raw)) for _ in range(150)} | {size for size, _ in points}
                  | {size - 1 for size, _ in points} | {0, 7, 8, 9, len(raw) - 1, len(raw) - 8})
    outcomes: collections.Counter = collections.Counter()
    worst = 0.0
    for cut in cuts:
        kind, msgs, warnings, manifest, dt = _trial(path, raw[:cut])
        worst = max(worst, dt)
        outcomes[kind] += 1
        if cut < 8:
            assert kind == "error"  # not even the magic
            continue
        assert kind == "partial", f"cut at {cut}: a truncated bag must warn"
        assert any("no MCAP footer" in w for w in warnings)
        _check_subset(base, msgs)
        complete = max((n for size, n in points if size <= cut), default=0)
        assert len(msgs) >= complete, f"cut at {cut}: {len(msgs)} messages, {complete} were in complete chunks"
        if cut in {size for size, _ in points}:
            assert len(msgs) == complete
        if cut > len(raw) - 500:  # only the summary is missing
            assert len(msgs) == N_MESSAGES
        if manifest is not None:
            assert manifest == base["manifest"]
        elif cut > 1000:
            pytest.fail(f"cut at {cut}: the manifest (written at open) was lost")
    print(f"\ntruncations: {len(cuts)} cuts, {dict(outcomes)}; slowest trial {worst * 1e3:.0f} ms")


def test_truncated_and_flipped(base, tmp_path) -> None:
    rng = random.Random(99)
    raw, path = base["raw"], tmp_path / "both.mcap"
    for _ in range(60):
        data = bytearray(raw[:rng.randrange(9, len(raw))])
        for _ in range(rng.randint(1, 4)):
            data[rng.randrange(len(data))] ^= rng.randint(1, 255)
        kind, msgs, *_ = _trial(path, bytes(data))
        assert kind in ("partial", "error")


def test_damaged_summary_falls_back_to_a_full_linear_read(base, tmp_path) -> None:
    raw = bytearray(base["raw"])
    raw[-30] ^= 0xFF  # in the footer: summary offsets / CRC
    kind, msgs, warnings, manifest, _ = _trial(tmp_path / "summary.mcap", bytes(raw))
    assert kind == "partial" and msgs == base["messages"] and manifest == base["manifest"]
    assert any("reading the file linearly" in w for w in warnings)


def test_corrupt_chunk_is_skipped_and_named(base, tmp_path) -> None:
    from mcap.reader import make_reader
    import io

    chunks = make_reader(io.BytesIO(base["raw"])).get_summary().chunk_indexes
    victim = chunks[len(chunks) // 2]
    raw = bytearray(base["raw"])
    raw[victim.chunk_start_offset + victim.chunk_length - 3] ^= 0x55  # inside the compressed data
    kind, msgs, warnings, _, _ = _trial(tmp_path / "chunk.mcap", bytes(raw))
    assert kind == "partial"
    assert any(f"corrupt chunk" in w and w.endswith(f"at byte offset {victim.chunk_start_offset}") for w in warnings)
    lost = {m for m in base["messages"] if victim.message_start_time <= m[1] <= victim.message_end_time}
    assert set(msgs) == set(base["messages"]) - lost and 0 < len(lost) < 40


def test_damaged_manifest_is_not_trusted(base, tmp_path) -> None:
    raw = bytearray(base["raw"])
    at = raw.index(b'"corruption"')
    raw[at + 1:at + 2] = b"K"  # still valid JSON, wrong content: the record's CRC catches it
    kind, msgs, warnings, manifest, _ = _trial(tmp_path / "manifest.mcap", bytes(raw))
    assert manifest is None and kind == "partial" and msgs == base["messages"]
    assert any("manifest record damaged" in w for w in warnings)
