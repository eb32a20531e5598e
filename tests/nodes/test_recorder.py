"""The recorder on real runs: lossless, readable by everyone's tools, crash-safe.

Reading side of the interoperability checks uses no project code: the mcap
reader with mcap-ros2-support's decoder, rosbags' AnyReader, and rclpy's
deserialize_message; the values must equal what the nodes published (the
probe's raw bytes, taken from the same run).
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from rclpy.serialization import deserialize_message

from child_signals import default_sigint
from graph_probe import TYPES, probe_factory
from oedipus_ros.graph.mission import run_mission
from oedipus_ros.ros import topics
from oedipus_ros.scenario import load_scenario

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def recorded(tmp_path_factory):
    out = tmp_path_factory.mktemp("rec")
    bag = out / "run.mcap"
    store: list = []
    sc = load_scenario("aft_tether", overrides={"flight.end": "141", "coning.window_s": "5", "record.path": str(bag)})
    res = run_mission(sc, record=True, extra_nodes=probe_factory(store))
    assert res.ok and Path(res.bag) == bag
    return bag, store[0].raw, sc


def test_recorded_bytes_equal_what_the_nodes_published(recorded):
    from mcap.reader import make_reader

    bag, raw, _ = recorded
    names = topics.ns_topics("aft")
    got: dict[str, list[bytes]] = {}
    with bag.open("rb") as fh:
        for _schema, channel, message in make_reader(fh).iter_messages():
            got.setdefault(channel.topic, []).append(message.data)
    for key, topic in names.items():
        assert got[topic] == raw[key], topic


def test_mcap_ros2_decoder_reads_every_message(recorded):
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    bag, raw, _ = recorded
    n = 0
    with bag.open("rb") as fh:
        reader = make_reader(fh, decoder_factories=[DecoderFactory()])
        assert reader.get_header().profile == "ros2"
        for _s, channel, _m, decoded in reader.iter_decoded_messages():
            n += 1
            if channel.topic == "/aft/attitude":
                q = decoded.quaternion
                assert abs(q.x**2 + q.y**2 + q.z**2 + q.w**2 - 1) < 1e-12
    # data + clock (20 s at the 20 Hz telemetry rate; coordination topics: not recorded)
    assert n == sum(len(v) for v in raw.values()) + 401


def test_rosbags_anyreader_values_equal_rclpy(recorded):
    from rosbags.highlevel import AnyReader

    bag, raw, _ = recorded
    with AnyReader([bag]) as reader:
        conns = [c for c in reader.connections if c.topic == "/aft/magnetometer"]
        vals = [reader.deserialize(data, c.msgtype) for c, _t, data in reader.messages(connections=conns)]
    ref = [deserialize_message(b, TYPES["magnetometer"]) for b in raw["magnetometer"]]
    assert len(vals) == len(ref) == 401
    for a, b in zip(vals, ref):
        assert (a.magnetic_field.x, a.magnetic_field.y, a.magnetic_field.z) == (
            b.magnetic_field.x, b.magnetic_field.y, b.magnetic_field.z)
        assert a.header.stamp.sec == b.header.stamp.sec and a.header.stamp.nanosec == b.header.stamp.nanosec
        np.testing.assert_array_equal(a.magnetic_field_covariance, b.magnetic_field_covariance)


def test_manifest_carries_the_scenario(recorded):
    from oedipus_ros.bag import BagReader

    bag, _, sc = recorded
    with BagReader(bag) as r:
        m = r.manifest()
    assert m["scenario"]["name"] == "aft_tether"
    assert m["parameters"]["flight.end"] == 141.0
    assert m["parameters"]["magnetometer.seed"] == sc.magnetometer.seed


def _spawn(node: str, env: dict, extra: list[str]) -> subprocess.Popen:
    cmd = [sys.executable, "-m", f"oedipus_ros.nodes.{node}", "--ros-args", "--params-file",
           str(ROOT / "config" / "aft_tether.yaml"), "-r", "__ns:=/aft", *extra]
    return subprocess.Popen(cmd, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
                            preexec_fn=default_sigint)  # SIGINT works even if this process ignores it


@pytest.mark.parametrize("sig", [signal.SIGKILL, signal.SIGTERM, signal.SIGINT])
def test_recorder_process_killed_mid_run_leaves_a_readable_file(tmp_path, sig):
    """A real recorder process in a real multi-process run, killed while recording."""
    from mcap.reader import make_reader

    from oedipus_ros.bag import BagReader

    bag = tmp_path / "killed.mcap"
    env = {**os.environ, "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST", "PYTHONPATH": str(ROOT)}
    common = ["-p", "flight.end:=800.0", "-p", "graph.rate:=20.0"]  # paced so the kill lands mid-run
    parts = "['tether_node', 'payload_node', 'magnetometer_node', 'coning_node', 'recorder_node']"
    procs = {n: _spawn(n, env, common) for n in ("tether_node", "payload_node", "magnetometer_node", "coning_node")}
    procs["recorder_node"] = _spawn("recorder_node", env, [*common, "-p", f"record.path:={bag}",
                                                           "-p", "record.chunk_size_kib:=16"])
    procs["flight_sequence_node"] = _spawn("flight_sequence_node", env, [*common, "-p", f"participants:={parts}"])
    try:
        deadline = time.monotonic() + 300  # a generous bound on start-up (six processes), not a speed
        while (not bag.exists() or bag.stat().st_size < 100_000) and time.monotonic() < deadline:
            time.sleep(0.2)
        assert bag.exists() and bag.stat().st_size >= 100_000, "the recorder did not write in 300 s"
        rec = procs["recorder_node"]
        rec.send_signal(sig)
        rec.wait(timeout=30)
        if sig == signal.SIGKILL:
            assert rec.returncode == -signal.SIGKILL
        else:
            assert rec.returncode == 0, rec.stderr.read()[-2000:]
    finally:
        for p in procs.values():
            if p.poll() is None:
                p.kill()
                p.wait()
    with BagReader(bag) as r:
        msgs = list(r.messages(["/aft/attitude"]))
        warnings = list(r.warnings)
    assert len(msgs) > 100
    stamps = [m.publish_time_ns for m in msgs]
    assert stamps == sorted(stamps) and len(set(stamps)) == len(stamps)
    for m in msgs[:: max(1, len(msgs) // 20)]:
        deserialize_message(m.data, TYPES["attitude"])
    if sig == signal.SIGKILL:
        assert warnings and str(bag) in warnings[0]
    else:  # closed properly: complete summary, indexed reading works
        assert not warnings
        with bag.open("rb") as fh:
            assert make_reader(fh).get_summary() is not None
