"""BagWriter.appender, the recorder's hot path: the same file content as write() (every message,
its times and the chunk boundaries), a time out of range refused with a one-line BagError, and
the appender refused after close."""

from __future__ import annotations

import struct

import pytest
from mcap.reader import make_reader

from oedipus_ros.bag import BagReader, BagWriter
from oedipus_ros.errors import BagError

TOPICS = [("/aft/angular_velocity", "geometry_msgs/msg/Vector3Stamped"), ("/clock", "rosgraph_msgs/msg/Clock"),
          ("/flight/phase", "std_msgs/msg/String")]


def _messages(n: int) -> list[tuple[str, bytes, int, int]]:
    """(topic, data, log ns, publish ns as write() is given it)."""
    out = []
    for i in range(n):
        t = 121_000_000_000 + i * 50_000_000
        stamp = t - 7
        sec, nsec = divmod(stamp, 10**9)
        head = b"\x00\x01\x00\x00" + struct.pack("<iI", sec, nsec)
        if i % 3 == 0:
            out.append(("/aft/angular_velocity", head + struct.pack("<I", 9) + b"aft/body\x00" + bytes(3)
                        + struct.pack("<3d", i, -i, 0.5), t, stamp))
        elif i % 3 == 1:
            out.append(("/clock", head, t, stamp))
        else:
            text = f"phase {i}".encode() + b"\x00"
            out.append(("/flight/phase", b"\x00\x01\x00\x00" + struct.pack("<I", len(text)) + text, t, t))
    return out


def _read(path):
    with BagReader(path) as r:
        assert r.complete and r.warnings == []
        msgs = [(m.topic, m.log_time_ns, m.publish_time_ns, m.data) for m in r.messages()]
    with open(path, "rb") as f:
        summary = make_reader(f).get_summary()
    return msgs, summary.statistics.chunk_count, [(c.message_start_time, c.message_end_time) for c in summary.chunk_indexes]


def test_appender_writes_what_write_writes(tmp_path) -> None:
    msgs = _messages(3000)
    with BagWriter(tmp_path / "w.mcap", chunk_size=4096) as w:
        for topic, type_name in TOPICS:
            w.add_topic(topic, type_name)
        for topic, data, t, stamp in msgs:
            w.write(topic, data, log_time_ns=t, publish_time_ns=stamp)
    with BagWriter(tmp_path / "a.mcap", chunk_size=4096) as a:
        for topic, type_name in TOPICS:
            a.add_topic(topic, type_name)
        append = {topic: a.appender(topic, stamped=type_name != "std_msgs/msg/String") for topic, type_name in TOPICS}
        for topic, data, t, _ in msgs:
            append[topic](data, t)
        assert a.message_count == len(msgs) and a.counts() == w.counts()
    written, appended = _read(tmp_path / "w.mcap"), _read(tmp_path / "a.mcap")
    assert appended == written and written[1] > 10


def test_appender_refuses_a_time_out_of_range_and_keeps_the_rest(tmp_path) -> None:
    with BagWriter(tmp_path / "bad.mcap", chunk_size=1024) as w:
        w.add_topic("/clock", "rosgraph_msgs/msg/Clock")
        append = w.appender("/clock", stamped=True)
        with pytest.raises(BagError, match=r"log_time_ns must be an integer in \[0, 2\^64\).*'/clock'"):
            for i in range(1000):
                append(b"\x00\x01\x00\x00" + struct.pack("<iI", 1, i), -5 if i == 500 else i)
        good = w.message_count
        for i in range(1000, 1100):
            append(b"\x00\x01\x00\x00" + struct.pack("<iI", 1, i), i)
    with BagReader(tmp_path / "bad.mcap") as r:
        logs = [m.log_time_ns for m in r.messages()]
    assert -5 not in logs and len(logs) == good + 100 and logs == sorted(logs)
    with pytest.raises(BagError, match="closed"):
        append(b"\x00\x01\x00\x00" + bytes(8), 1)  # the first message after close
