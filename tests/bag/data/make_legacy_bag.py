"""Write tests/bag/data/legacy_v1.mcap and its expected read (legacy_v1.json) -- run ONCE with the
hand-assembled writer/reader of commit d388642 (before the bag layer moved onto mcap.writer.Writer).

The fixture is frozen: it must not be regenerated with a newer writer (test_bag_legacy.py reads it
with the current reader and compares with the JSON the old reader produced: a regression test).

    python tests/bag/data/make_legacy_bag.py
"""

from __future__ import annotations

import hashlib
import json
import struct
from pathlib import Path

from oedipus_ros.bag import BagReader, BagWriter, QosProfileInfo, build_manifest

HERE = Path(__file__).resolve().parent


def vector3_stamped(i: int) -> bytes:
    frame = b"aft/body\x00"
    b = b"\x00\x01\x00\x00" + struct.pack("<iII", i // 10, (i % 10) * 100_000_000, len(frame)) + frame
    return b + bytes(-(len(b) - 4) % 8) + struct.pack("<ddd", i * 0.5, -i * 0.25, 1.0)


def clock(i: int) -> bytes:
    return b"\x00\x01\x00\x00" + struct.pack("<iI", i // 10, (i % 10) * 100_000_000)


def string(s: str) -> bytes:
    raw = s.encode() + b"\x00"
    return b"\x00\x01\x00\x00" + struct.pack("<I", len(raw)) + raw


def write(path: Path) -> None:
    manifest = build_manifest(None, name="legacy", parameters={"graph.step": 0.1, "flight.end": 130.0}, seed=11,
                              commit=None, wall_clock_start=__import__("datetime").datetime(
                                  2026, 12, 15, 3, 0, tzinfo=__import__("datetime").timezone.utc))
    with BagWriter(path, chunk_size=2048, manifest=manifest) as w:
        w.add_topic("/aft/angular_velocity", "geometry_msgs/msg/Vector3Stamped",
                    qos=QosProfileInfo(durability="transient_local", depth=1000))
        w.add_topic("/clock", "rosgraph_msgs/msg/Clock", qos=QosProfileInfo(depth=100))
        w.add_topic("/flight/phase", "std_msgs/msg/String", qos=[QosProfileInfo(depth=20),
                                                                 QosProfileInfo(reliability="best_effort")])
        w.add_topic("/aft/coning_window", "geometry_msgs/msg/Vector3Stamped")  # never written: zero messages
        for i in range(400):
            t = 121_000_000_000 + i * 100_000_000
            w.write("/clock", clock(i), log_time_ns=t)
            w.write("/aft/angular_velocity", vector3_stamped(i), log_time_ns=t, publish_time_ns=t - 7)
            if i % 100 == 0:
                w.write("/flight/phase", string(f"phase {i // 100}"), log_time_ns=t)


def _digest(messages: list) -> dict:
    """The message list as its length, first and last entries and one SHA-256 of the whole list."""
    text = json.dumps(messages, separators=(",", ":"))
    return {"count": len(messages), "first": messages[:2], "last": messages[-2:],
            "sha256": hashlib.sha256(text.encode()).hexdigest()}


def expected_read(path: Path) -> dict:
    """What BagReader reads: topics, every message (sha256 of its bytes), metadata, manifest."""
    with BagReader(path) as r:
        out = {
            "complete": r.complete,
            "warnings": r.warnings,
            "profile": r.profile,
            "topics": {t: list(i) for t, i in r.topics().items()},
            "messages": _digest([[m.topic, m.type_name, m.log_time_ns, m.publish_time_ns,
                                  hashlib.sha256(m.data).hexdigest()] for m in r.messages()]),
            "metadata": r.metadata(),
            "manifest": r.manifest(),
            "rosbag2_metadata": r.rosbag2_metadata(),
        }
    out["warnings"] = [w.replace(str(path), "<file>") for w in out["warnings"]]
    return out


if __name__ == "__main__":
    bag = HERE / "legacy_v1.mcap"
    bag.unlink(missing_ok=True)
    write(bag)
    expected = expected_read(bag)
    # the same file cut at 60 % of its length (a killed recording): what the linear scan recovers
    cut = HERE / "legacy_v1_cut.mcap"
    cut.write_bytes(bag.read_bytes()[:bag.stat().st_size * 6 // 10])
    expected["cut_at"] = cut.stat().st_size
    expected["cut"] = expected_read(cut)
    cut.unlink()
    (HERE / "legacy_v1.json").write_text(json.dumps(expected, indent=1) + "\n")
    print(bag, bag.stat().st_size)
