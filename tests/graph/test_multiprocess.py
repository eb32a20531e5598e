"""Separate processes on localhost give the same records as one in-process executor.

tether, payload, magnetometer, coning, visualization, recorder and flight-sequence nodes each run
as their own process (``python -m oedipus_ros.nodes.<node> --ros-args --params-file
config/aft_tether.yaml``), exactly as ``ros2 run`` would start them; a probe in the test process
records the data topics too (a foreign rclpy participant). The same 30 s flight segment in one
executor (``run_mission``, its recorder tapping the publishers) must give byte-identical payloads:
the probe's, and the two bags', on every topic either bag records (what docs/USAGE.md's "byte for
byte" promises; the coordination topics are not recorded by default, ``record.include_internal``).
"""

from __future__ import annotations

import os
import subprocess
import sys
import time
from pathlib import Path

import rclpy
from rclpy.context import Context
from rclpy.experimental.events_executor import EventsExecutor
from std_msgs.msg import String

from process_helpers import drain_and_reap
from graph_probe import Probe, probe_factory, TYPES
from oedipus_ros.graph.mission import run_mission
from oedipus_ros.ros import qos, topics
from oedipus_ros.scenario import load_scenario

ROOT = Path(__file__).resolve().parents[2]
NODES = ["tether_node", "payload_node", "magnetometer_node", "coning_node", "visualization_node", "recorder_node",
         "flight_sequence_node"]
OVERRIDES = {"flight.end": "151.0", "coning.window_s": "10.0"}
COMPARED = list(TYPES)  # every data topic of the payload's graph


PARTICIPANTS = ("['tether_node', 'payload_node', 'magnetometer_node', 'coning_node', 'visualization_node', "
                "'recorder_node', 'probe']")


def _bag_payloads(path: Path) -> dict[str, list[bytes]]:
    """Every message payload of the bag at ``path``, per topic in log-time order (mcap's own reader)."""
    from mcap.reader import make_reader

    out: dict[str, list[bytes]] = {}
    with open(path, "rb") as f:
        for _schema, channel, message in make_reader(f).iter_messages(log_time_order=True):
            out.setdefault(channel.topic, []).append(message.data)
    return out


def _spawn(node: str, bag: Path) -> subprocess.Popen:
    cmd = [sys.executable, "-m", f"oedipus_ros.nodes.{node}", "--ros-args", "--params-file",
           str(ROOT / "config" / "aft_tether.yaml"), "-r", "__ns:=/aft"]
    if node == "flight_sequence_node":  # the recording probe takes part in the lock-step
        cmd += ["-p", f"participants:={PARTICIPANTS}"]
    if node == "recorder_node":
        cmd += ["-p", f"record.path:={bag}"]
    for k, v in OVERRIDES.items():
        cmd += ["-p", f"{k}:={v}"]
    env = {**os.environ, "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST", "PYTHONPATH": str(ROOT)}
    return subprocess.Popen(cmd, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def _multiprocess_record(bag: Path) -> dict[str, list[bytes]]:
    ctx = Context()
    rclpy.init(context=ctx)
    probe = Probe("/aft", participant=True, needs=("tether_force",), context=ctx)
    ended = []
    probe.create_subscription(String, topics.PHASE, lambda m: ended.append(m.data == "end"), qos.PHASE)
    ex = EventsExecutor(context=ctx)
    ex.add_node(probe)
    procs = [_spawn(n, bag) for n in NODES]
    try:
        deadline = time.monotonic() + 600  # generous: five processes on a loaded machine
        while not any(ended) and time.monotonic() < deadline:
            ex.spin_once(timeout_sec=0.1)
            dead = [p for p in procs if p.poll() not in (None, 0)]
            assert not dead, dead[0].communicate()[1][-2000:]
        assert any(ended), "the multi-process run did not finish in 600 s"
        drain_and_reap(ex, procs, timeout=30)
        return dict(probe.raw)
    finally:
        for p in procs:
            if p.poll() is None:
                p.kill()
        ex.shutdown()
        probe.destroy_node()
        rclpy.shutdown(context=ctx)


def test_separate_processes_match_in_process_run(tmp_path):
    multi_bag, single_bag = tmp_path / "multi.mcap", tmp_path / "single.mcap"
    multi = _multiprocess_record(multi_bag)
    store: list = []
    sc = load_scenario("aft_tether", overrides={**OVERRIDES, "record.path": str(single_bag), "viz.enabled": "true"})
    assert run_mission(sc, record=True, extra_nodes=probe_factory(store)).ok
    single = store[0].raw
    assert len(single["coning_true"]) == 30 * 20 + 1
    for topic in COMPARED:
        a, b = multi[topic], single[topic]
        first = next((i for i, (x, y) in enumerate(zip(a, b)) if x != y), None)
        assert a == b, f"{topic}: {len(a)} vs {len(b)} messages, first difference at index {first}"
    # the bags: the same topics, and on each the same payloads in the same order
    multi_rec, single_rec = _bag_payloads(multi_bag), _bag_payloads(single_bag)
    names = topics.ns_topics("aft")
    assert sorted(multi_rec) == sorted(single_rec) == sorted([topics.CLOCK, *names.values()])
    for topic, a in multi_rec.items():
        b = single_rec[topic]
        first = next((i for i, (x, y) in enumerate(zip(a, b)) if x != y), None)
        assert a == b, f"bag {topic}: {len(a)} vs {len(b)} messages, first difference at index {first}"
