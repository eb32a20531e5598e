"""The bag format: what BagWriter writes is what rosbag2's MCAP storage writes (checked with mcap's
own reader and the definition files read directly, not through the bag layer)."""

from __future__ import annotations

import json
import struct
import sys
from pathlib import Path

import jsonschema
import pytest
import yaml
from mcap.reader import make_reader
from rclpy.serialization import serialize_message

from oedipus_ros.bag import BagReader, BagWriter, QosProfileInfo, build_manifest, message_definition, type_hash
from oedipus_ros.errors import BagError

SHARE = Path(sys.prefix) / "share"
REPO = Path(__file__).resolve().parents[2]
SEP = "=" * 80
QOS_KEYS = ["history", "depth", "reliability", "durability", "deadline", "lifespan", "liveliness",
            "liveliness_lease_duration", "avoid_ros_namespace_conventions"]
DATA = QosProfileInfo(reliability="reliable", durability="transient_local", history="keep_last", depth=1000)
CLOCK = QosProfileInfo(reliability="reliable", durability="volatile", history="keep_last", depth=100)
TOPICS = {  # topic -> (type, qos)
    "/aft/attitude": ("geometry_msgs/msg/QuaternionStamped", DATA),
    "/aft/angular_velocity": ("geometry_msgs/msg/Vector3Stamped", DATA),
    "/aft/energy": ("geometry_msgs/msg/Vector3Stamped", DATA),
    "/aft/boom_modes": ("sensor_msgs/msg/JointState", DATA),
    "/aft/magnetometer": ("sensor_msgs/msg/MagneticField", DATA),
    "/clock": ("rosgraph_msgs/msg/Clock", CLOCK),
    "/flight/phase": ("std_msgs/msg/String", QosProfileInfo(durability="transient_local", depth=20)),
    "/aft/sync/tether_node": ("std_msgs/msg/Header", QosProfileInfo(durability="transient_local", depth=1)),
}
N_STEPS = 300


def _msg_file(type_name: str, ext: str = ".msg") -> Path:
    pkg, _, name = type_name.split("/")
    return SHARE / pkg / "msg" / f"{name}{ext}"


def _text(type_name: str) -> str:
    return _msg_file(type_name).read_text()


def _cls(type_name: str):
    import importlib

    pkg, _, name = type_name.split("/")
    return getattr(importlib.import_module(f"{pkg}.msg"), name)


def _message(type_name: str, i: int):
    m = _cls(type_name)()
    if hasattr(m, "header"):
        m.header.stamp.sec, m.header.stamp.nanosec = i // 10, (i % 10) * 100_000_000
        m.header.frame_id = "aft/body"
    if type_name.endswith("Vector3Stamped"):
        m.vector.x, m.vector.y, m.vector.z = i * 0.5, -i * 1e-3, float(i) ** 2
    elif type_name.endswith("QuaternionStamped"):
        m.quaternion.w = 1.0
    elif type_name.endswith("JointState"):
        m.name = ["boom1/mode1/t1", "boom1/mode1/t2"]
        m.position = [i * 1e-4, -i * 1e-4]
        m.velocity = [0.0, 1.0]
    elif type_name.endswith("MagneticField"):
        m.magnetic_field.x = 5.3e-5
        m.magnetic_field_covariance = [float(k) for k in range(9)]
    elif type_name.endswith("Clock"):
        m.clock.sec, m.clock.nanosec = i // 10, (i % 10) * 100_000_000
    elif type_name.endswith("String"):
        m.data = "separation"
    elif type_name.endswith("Header"):
        m.stamp.sec = i // 10
    return m


def _write_bag(path: Path, **kwargs) -> tuple[BagWriter, dict[str, int]]:
    counts = dict.fromkeys(TOPICS, 0)
    kwargs.setdefault("chunk_size", 8 * 1024)
    with BagWriter(path, **kwargs) as w:
        for topic, (type_name, qos) in TOPICS.items():
            w.add_topic(topic, type_name, qos=qos)
        for i in range(N_STEPS):
            t = 1_000_000_000 + i * 100_000_000
            for topic, (type_name, _) in TOPICS.items():
                if topic == "/flight/phase" and i % 100:
                    continue
                w.write(topic, serialize_message(_message(type_name, i)), log_time_ns=t, publish_time_ns=t - 5)
                counts[topic] += 1
    return w, counts


@pytest.fixture(scope="module")
def bag(tmp_path_factory) -> tuple[Path, dict[str, int]]:
    path = tmp_path_factory.mktemp("fmt") / "run.mcap"
    _, counts = _write_bag(path, manifest={"format": "test"})
    return path, counts


def _summary(path: Path):
    with open(path, "rb") as f:
        reader = make_reader(f)
        return reader.get_header(), reader.get_summary(), list(reader.iter_metadata())


# --------------------------------------------------------------------------- schemas and channels


def test_profile_and_one_schema_per_type(bag) -> None:
    path, _ = bag
    header, summary, _ = _summary(path)
    assert header.profile == "ros2"
    names = sorted(s.name for s in summary.schemas.values())
    assert names == sorted(set(t for t, _ in TOPICS.values()))
    for schema in summary.schemas.values():
        assert schema.encoding == "ros2msg"
    for ch in summary.channels.values():
        assert ch.message_encoding == "cdr"
        assert summary.schemas[ch.schema_id].name == TOPICS[ch.topic][0]


def test_definition_text_is_rosbag2s(bag) -> None:
    """rosbag2: the .msg text, then each dependency once, depth-first, dependencies of a definition
    in sorted order, each after a line of 80 '=' and 'MSG: <type as written in the field>'."""
    path, _ = bag
    _, summary, _ = _summary(path)
    data = {s.name: s.data.decode() for s in summary.schemas.values()}

    def dep(name: str, text: str) -> str:
        return "\n" + SEP + "\n" + f"MSG: {name}\n" + text

    header = dep("std_msgs/Header", _text("std_msgs/msg/Header")) + dep("builtin_interfaces/Time",
                                                                        _text("builtin_interfaces/msg/Time"))
    vector3 = dep("geometry_msgs/Vector3", _text("geometry_msgs/msg/Vector3"))
    expected = {
        "sensor_msgs/msg/MagneticField": _text("sensor_msgs/msg/MagneticField") + vector3 + header,
        "sensor_msgs/msg/JointState": _text("sensor_msgs/msg/JointState") + header,
        "geometry_msgs/msg/Vector3Stamped": _text("geometry_msgs/msg/Vector3Stamped") + vector3 + header,
        "geometry_msgs/msg/QuaternionStamped": _text("geometry_msgs/msg/QuaternionStamped")
        + dep("geometry_msgs/Quaternion", _text("geometry_msgs/msg/Quaternion")) + header,
        "rosgraph_msgs/msg/Clock": _text("rosgraph_msgs/msg/Clock") + dep("builtin_interfaces/Time",
                                                                          _text("builtin_interfaces/msg/Time")),
        "std_msgs/msg/String": _text("std_msgs/msg/String"),
        "std_msgs/msg/Header": _text("std_msgs/msg/Header") + dep("builtin_interfaces/Time",
                                                                  _text("builtin_interfaces/msg/Time")),
    }
    assert data == expected
    assert message_definition("sensor_msgs/msg/MagneticField") == expected["sensor_msgs/msg/MagneticField"]
    # the concatenation a ros2msg parser expects: the MagneticField parts in order
    parts = data["sensor_msgs/msg/MagneticField"].split("\n" + SEP + "\n")
    assert [p.split("\n", 1)[0] for p in parts[1:]] == ["MSG: geometry_msgs/Vector3", "MSG: std_msgs/Header",
                                                        "MSG: builtin_interfaces/Time"]


def test_topic_type_hash_is_the_shipped_rihs01(bag) -> None:
    path, _ = bag
    _, summary, _ = _summary(path)
    for ch in summary.channels.values():
        type_name = TOPICS[ch.topic][0]
        doc = json.loads(_msg_file(type_name, ".json").read_text())
        shipped = next(h["hash_string"] for h in doc["type_hashes"] if h["type_name"] == type_name)
        assert shipped.startswith("RIHS01_")
        assert ch.metadata["topic_type_hash"] == shipped == type_hash(type_name)


def test_offered_qos_profiles_is_rosbag2_yaml(bag) -> None:
    path, _ = bag
    _, summary, _ = _summary(path)
    infinite = {"sec": 9223372036, "nsec": 854775807}
    for ch in summary.channels.values():
        qos = TOPICS[ch.topic][1]
        text = ch.metadata["offered_qos_profiles"]
        profiles = yaml.safe_load(text)
        assert isinstance(profiles, list) and len(profiles) == 1
        p = profiles[0]
        assert list(p) == QOS_KEYS
        assert (p["history"], p["depth"], p["reliability"], p["durability"]) == (
            qos.history, qos.depth, qos.reliability, qos.durability)
        assert p["deadline"] == p["lifespan"] == p["liveliness_lease_duration"] == infinite
        assert p["liveliness"] == "automatic" and p["avoid_ros_namespace_conventions"] is False
        assert not text.endswith("\n")  # yaml-cpp Dump
    # rosbags understands them (as it does rosbag2's)
    from rosbags.interfaces import QosDurability, QosHistory, QosReliability
    from rosbags.rosbag2.metadata import parse_qos

    ch = next(c for c in summary.channels.values() if c.topic == "/clock")
    (q,) = parse_qos(ch.metadata["offered_qos_profiles"])
    assert (q.history, q.depth, q.reliability, q.durability) == (
        QosHistory.KEEP_LAST, 100, QosReliability.RELIABLE, QosDurability.VOLATILE)


def test_several_qos_profiles_and_validation(tmp_path) -> None:
    path = tmp_path / "q.mcap"
    with BagWriter(path) as w:
        w.add_topic("/a", "std_msgs/msg/String", qos=[QosProfileInfo(), QosProfileInfo(reliability="best_effort")])
        w.add_topic("/b", "std_msgs/msg/String", qos=[])
    _, summary, _ = _summary(path)
    meta = {c.topic: c.metadata["offered_qos_profiles"] for c in summary.channels.values()}
    assert [p["reliability"] for p in yaml.safe_load(meta["/a"])] == ["reliable", "best_effort"]
    assert meta["/b"] == "[]"
    with pytest.raises(ValueError, match="reliability"):
        QosProfileInfo(reliability="sometimes")
    with pytest.raises(ValueError, match="depth"):
        QosProfileInfo(depth=-1)


def test_from_rclpy_profile() -> None:
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

    profile = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1000, reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)
    info = QosProfileInfo.from_profile(profile)
    assert (info.reliability, info.durability, info.history, info.depth) == (
        "reliable", "transient_local", "keep_last", 1000)
    assert info.deadline_ns is None


# --------------------------------------------------------------------------- chunks, metadata, summary


def test_chunks_are_zstd_and_indexed(bag) -> None:
    path, counts = bag
    _, summary, _ = _summary(path)
    assert len(summary.chunk_indexes) > 5
    assert {c.compression for c in summary.chunk_indexes} == {"zstd"}
    assert summary.statistics.message_count == sum(counts.values())
    by_topic = {summary.channels[cid].topic: n for cid, n in summary.statistics.channel_message_counts.items()}
    assert by_topic == counts
    raw = path.read_bytes()
    for ci in summary.chunk_indexes:
        assert raw[ci.chunk_start_offset] == 0x06
        assert ci.message_index_offsets  # rosbag2 writes message indexes too
        # zstd frame magic at the start of the compressed records
        comp_len = struct.unpack_from("<I", raw, ci.chunk_start_offset + 9 + 28)[0]
        data_at = ci.chunk_start_offset + 9 + 32 + comp_len + 8
        assert raw[data_at:data_at + 4] == b"\x28\xb5\x2f\xfd"
    # schemas and channels sit outside the chunks (each chunk decodes on its own), before the first chunk
    ops = _top_level_records(raw)
    first_chunk = next(off for op, off in ops if op == 0x06)
    assert {op for op, off in ops if off < first_chunk} == {0x01, 0x03, 0x04, 0x0C}
    assert sum(1 for op, _ in ops if op == 0x03) == len(summary.schemas)
    assert sum(1 for op, _ in ops if op == 0x04) == len(summary.channels)
    import zstandard

    for ci in summary.chunk_indexes:
        comp_len = struct.unpack_from("<I", raw, ci.chunk_start_offset + 9 + 28)[0]
        data_at = ci.chunk_start_offset + 9 + 32 + comp_len + 8
        inner = zstandard.ZstdDecompressor().decompress(raw[data_at:data_at + ci.compressed_size])
        assert {op for op, _ in _top_level_records(b"\x00" * 8 + inner)} == {0x05}


def test_crcs_validate_with_mcaps_stream_reader(bag) -> None:
    from mcap.stream_reader import StreamReader

    path, counts = bag
    records = list(StreamReader(str(path), validate_crcs=True).records)  # chunk and data-section CRCs
    assert sum(1 for r in records if type(r).__name__ == "Message") == sum(counts.values())


def _top_level_records(raw: bytes) -> list[tuple[int, int]]:
    """(opcode, offset) of the records after the magic, up to DataEnd."""
    out, pos = [], 8
    while pos < len(raw):
        op, length = struct.unpack_from("<BQ", raw, pos)
        out.append((op, pos))
        if op == 0x0F:
            break
        pos += 9 + length
    return out


@pytest.mark.parametrize("compression", ["lz4", "none"])
def test_other_compressions(tmp_path, compression) -> None:
    path = tmp_path / f"{compression}.mcap"
    _, counts = _write_bag(path, compression=compression)
    _, summary, _ = _summary(path)
    assert {c.compression for c in summary.chunk_indexes} == {"lz4" if compression == "lz4" else ""}
    with BagReader(path) as r:
        assert {t: i.message_count for t, i in r.topics().items()} == counts
        assert sum(1 for _ in r.messages()) == sum(counts.values())


def test_rosbag2_serialized_metadata(bag) -> None:
    path, counts = bag
    _, _, metadata = _summary(path)
    rec = next(m for m in metadata if m.name == "rosbag2")
    doc = yaml.safe_load(rec.metadata["serialized_metadata"])
    assert list(doc) == ["version", "storage_identifier", "duration", "starting_time", "message_count",
                         "topics_with_message_count", "compression_format", "compression_mode",
                         "relative_file_paths", "files", "custom_data", "ros_distro"]
    assert doc["version"] == 9 and doc["storage_identifier"] == "mcap"
    assert doc["message_count"] == sum(counts.values())
    assert doc["starting_time"]["nanoseconds_since_epoch"] == 1_000_000_000
    assert doc["duration"]["nanoseconds"] == (N_STEPS - 1) * 100_000_000
    assert doc["relative_file_paths"] == ["run.mcap"]
    assert doc["files"][0]["path"] == "run.mcap" and doc["files"][0]["message_count"] == sum(counts.values())
    listed = {t["topic_metadata"]["name"]: t for t in doc["topics_with_message_count"]}
    assert {k: v["message_count"] for k, v in listed.items()} == counts
    for topic, (type_name, qos) in TOPICS.items():
        meta = listed[topic]["topic_metadata"]
        assert meta["type"] == type_name and meta["serialization_format"] == "cdr"
        assert meta["type_description_hash"] == type_hash(type_name)
        assert meta["offered_qos_profiles"][0]["depth"] == qos.depth


def test_manifest_record_validates(tmp_path) -> None:
    from oedipus_ros import __version__
    from oedipus_ros.scenario import load_scenario

    scenario = load_scenario("aft_tether", {"magnetometer.seed": "7"})
    manifest = build_manifest(scenario)
    schema = json.loads((REPO / "msgs_json" / "manifest.json").read_text())
    jsonschema.Draft202012Validator.check_schema(schema)
    jsonschema.validate(manifest, schema, format_checker=jsonschema.FormatChecker())
    assert manifest["scenario"] == {"name": "aft_tether", "file": str(REPO / "config" / "aft_tether.yaml")}
    assert manifest["seed"] == 7 and manifest["package"]["version"] == __version__
    assert manifest["parameters"] == json.loads(json.dumps(scenario.to_flat()))
    assert manifest["git"]["commit"] is None or len(manifest["git"]["commit"]) == 40

    path = tmp_path / "m.mcap"
    with BagWriter(path, manifest=manifest) as w:
        w.add_topic("/clock", "rosgraph_msgs/msg/Clock")
    _, _, metadata = _summary(path)
    rec = next(m for m in metadata if m.name == "oedipus_ros.manifest")
    stored = json.loads(rec.metadata["manifest"])
    jsonschema.validate(stored, schema)
    assert stored == manifest
    assert rec.metadata["scenario"] == "aft_tether" and rec.metadata["seed"] == "7"
    with BagReader(path) as r:
        assert r.manifest() == manifest
        assert set(r.metadata()) == {"oedipus_ros.manifest", "rosbag2"}
    # the manifest comes first in the file (a killed recording keeps it)
    ops = [op for op, _ in _top_level_records(path.read_bytes())]
    assert ops[:2] == [0x01, 0x0C]  # header, then the manifest record

    # outside a git work tree: commit None, still valid
    bare = build_manifest(None, name="x", parameters={"a.b": float("nan")}, seed=None, commit=None)
    jsonschema.validate(bare, schema)
    assert bare["parameters"] == {"a.b": "nan"} and bare["git"] == {"commit": None, "dirty": None}


def test_directory_layout(tmp_path) -> None:
    from rosbags.rosbag2 import Reader

    bagdir = tmp_path / "run_dir"
    w, counts = _write_bag(bagdir, layout="directory")
    assert w.path == bagdir / "run_dir_0.mcap"
    assert sorted(p.name for p in bagdir.iterdir()) == ["metadata.yaml", "run_dir_0.mcap"]
    doc = yaml.safe_load((bagdir / "metadata.yaml").read_text())
    info = doc["rosbag2_bagfile_information"]
    assert info["version"] == 9 and info["storage_identifier"] == "mcap"
    assert info["relative_file_paths"] == ["run_dir_0.mcap"]
    assert info["message_count"] == sum(counts.values())
    _, _, metadata = _summary(w.path)
    inner = yaml.safe_load(next(m for m in metadata if m.name == "rosbag2").metadata["serialized_metadata"])
    assert inner == info
    with Reader(bagdir) as r:  # rosbags' rosbag2 directory reader
        assert r.message_count == sum(counts.values())
        assert {c.topic: c.msgcount for c in r.connections} == counts
        assert {c.topic: c.digest for c in r.connections} == {t: type_hash(ty) for t, (ty, _) in TOPICS.items()}
        assert sum(1 for _ in r.messages()) == sum(counts.values())
    with BagReader(bagdir) as r:  # the directory opens as well
        assert r.path == w.path and r.complete
    with pytest.raises(BagError, match="not empty"):
        BagWriter(bagdir, layout="directory")


# --------------------------------------------------------------------------- reading API


def test_reader_order_filters_and_times(tmp_path) -> None:
    path = tmp_path / "order.mcap"
    with BagWriter(path, chunk_size=200) as w:
        w.add_topic("/a", "std_msgs/msg/String")
        w.add_topic("/b", "std_msgs/msg/String")
        times = [50, 10, 40, 10, 30, 20, 60, 0]  # out of order, across chunks
        for k, t in enumerate(times):
            topic = "/a" if k % 2 else "/b"
            m = _cls("std_msgs/msg/String")(data=f"m{k}" + "x" * 150)
            w.write(topic, serialize_message(m), log_time_ns=t, publish_time_ns=None if k % 3 else 1000 + k)
    with BagReader(path) as r:
        got = list(r.messages())
        # log-time order, ties in file order (k=1 before k=3); publish time = the stamp given, else log time
        assert [(m.log_time_ns, m.publish_time_ns, m.topic) for m in got] == [
            (0, 0, "/a"), (10, 10, "/a"), (10, 1003, "/a"), (20, 20, "/a"), (30, 30, "/b"), (40, 40, "/b"),
            (50, 1000, "/b"), (60, 1006, "/b")]
        assert [m.data for m in got][:2] == [serialize_message(_cls("std_msgs/msg/String")(data=f"m{k}" + "x" * 150))
                                             for k in (7, 1)]
        assert [m.log_time_ns for m in r.messages(["/a"])] == sorted(times[1::2])
        assert [m.log_time_ns for m in r.messages(start_ns=20, end_ns=50)] == [20, 30, 40, 50]
        assert {t: i.message_count for t, i in r.topics().items()} == {"/a": 4, "/b": 4}
        assert r.message_count() == 8 and r.warnings == []
        assert all(m.type_name == "std_msgs/msg/String" for m in got)


def test_writer_errors(tmp_path) -> None:
    path = tmp_path / "e.mcap"
    w = BagWriter(path)
    with pytest.raises(BagError, match=r"nosuch_msgs/msg/Thing.*searched.*share") as exc:
        w.add_topic("/x", "nosuch_msgs/msg/Thing")
    assert str(sys.prefix) in str(exc.value)
    with pytest.raises(BagError, match="not a ROS type name"):
        w.add_topic("/x", "Thing")
    with pytest.raises(BagError, match=r"unknown topic '/nope'"):
        w.write("/nope", b"\x00\x01\x00\x00", log_time_ns=0)
    w.add_topic("/s", "std_msgs/msg/String")
    w.add_topic("/s", "std_msgs/String")  # same type again: fine
    with pytest.raises(BagError, match="already recorded with type"):
        w.add_topic("/s", "std_msgs/msg/Header")
    with pytest.raises(BagError, match="log_time_ns"):
        w.write("/s", b"", log_time_ns=-1)
    w.close()
    w.close()  # idempotent
    with pytest.raises(BagError, match="closed"):
        w.write("/s", b"\x00\x01\x00\x00", log_time_ns=0)
    with pytest.raises(BagError, match="already exists"):
        BagWriter(path)
    BagWriter(path, overwrite=True).close()
    blocker = tmp_path / "afile"
    blocker.write_text("x")
    with pytest.raises(BagError, match=str(blocker)):
        BagWriter(blocker / "sub" / "x.mcap")
    with pytest.raises(ValueError, match="compression"):
        BagWriter(tmp_path / "c.mcap", compression="gzip")


@pytest.mark.skipif(not Path("/dev/full").exists(), reason="needs /dev/full")
def test_disk_full_is_reported() -> None:
    with pytest.raises(BagError, match=r"/dev/full: writing the file header failed.*No space left") as exc:
        BagWriter("/dev/full", overwrite=True)
    assert exc.value.path == Path("/dev/full")


def test_disk_full_mid_run_is_reported(tmp_path, monkeypatch) -> None:
    """A failing write (ENOSPC at the n-th write) raises where it happens, and every later call too."""
    import errno
    import os as os_mod

    import oedipus_ros.bag.writer as writer_mod

    path = tmp_path / "full.mcap"
    w = BagWriter(path, chunk_size=256)
    w.add_topic("/s", "std_msgs/msg/String")
    real = os_mod.write

    def failing(fd, data):
        if fd == w._fd:
            raise OSError(errno.ENOSPC, os_mod.strerror(errno.ENOSPC))
        return real(fd, data)

    monkeypatch.setattr(writer_mod.os, "write", failing)
    payload = serialize_message(_cls("std_msgs/msg/String")(data="y" * 300))
    with pytest.raises(BagError, match=rf"{path}: writing a chunk of 1 messages failed at byte offset \d+: "
                                            r"No space left on device"):
        w.write("/s", payload, log_time_ns=1)
    with pytest.raises(BagError, match="earlier write error"):
        w.write("/s", payload, log_time_ns=2)
    monkeypatch.setattr(writer_mod.os, "write", real)
    w.close()  # releases the file, does not pretend to have finished it
    assert w.closed and w.error is not None
    with BagReader(path) as r:  # what reached the disk is still readable
        assert not r.complete and r.warnings


def test_reader_errors(tmp_path) -> None:
    with pytest.raises(BagError, match=str(tmp_path / "missing.mcap")) as exc:
        BagReader(tmp_path / "missing.mcap")
    assert exc.value.path == tmp_path / "missing.mcap"
    (tmp_path / "empty").mkdir()
    with pytest.raises(BagError, match="without an .mcap"):
        BagReader(tmp_path / "empty")
    junk = tmp_path / "junk.mcap"
    junk.write_bytes(b"not an mcap file at all")
    with pytest.raises(BagError, match=rf"{junk}: not an MCAP file \(bad magic at byte offset 0\)"):
        BagReader(junk)
    (tmp_path / "zero.mcap").write_bytes(b"")
    with pytest.raises(BagError, match="empty file"):
        BagReader(tmp_path / "zero.mcap")
    path = tmp_path / "ok.mcap"
    BagWriter(path).close()
    r = BagReader(path)
    assert r.topics() == {} and list(r.messages()) == [] and r.complete
    r.close()
    with pytest.raises(BagError, match="closed"):
        r.topics()


def test_bag_layer_does_not_import_rclpy() -> None:
    import subprocess

    code = ("import sys, oedipus_ros.bag, oedipus_ros.bag.writer, oedipus_ros.bag.reader; "
            "sys.exit('rclpy' in sys.modules)")
    env = {k: v for k, v in __import__("os").environ.items()}
    env["PYTHONPATH"] = str(REPO)
    assert subprocess.run([sys.executable, "-c", code], env=env, timeout=60).returncode == 0
