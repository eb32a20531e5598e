"""The coupled graph as separate processes (``ros2 run``-style) gives the same records as in one process.

Each node of the coupled run is its own process started as ``python -m oedipus_ros.nodes.<node>
--ros-args --params-file config/coupled_flight.yaml -r __ns:=/<ns>`` (the coupled tether node under
/tether, payload, magnetometer and coning nodes under /aft and /forward, the flight-sequence node
under /flight); a probe in the test process records every coupled data topic and takes part in the
lock-step. A 10 s segment must give byte-identical payloads to the in-process run.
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
from coupled_probe import CoupledProbe, coupled_probe_factory
from oedipus_ros.ros import qos, topics
from oedipus_ros.graph.mission import run_mission
from oedipus_ros.scenario import load_scenario

ROOT = Path(__file__).resolve().parents[2]
# 10 s from separation at T+121 s (the test's own start, not the file's default)
OVERRIDES = {"flight.separation_start": "121.0", "flight.end": "131.0", "coning.window_s": "5.0"}
NODES = [("tether", "coupled_tether_node"),
         *((ns, n) for ns in ("aft", "forward") for n in ("payload_node", "magnetometer_node", "coning_node")),
         ("flight", "flight_sequence_node")]
PARTICIPANTS = "[" + ", ".join(f"'{p}'" for p in (*topics.COUPLED_PARTICIPANTS, "flight/coupled_probe")) + "]"


def _spawn(ns: str, module: str) -> subprocess.Popen:
    cmd = [sys.executable, "-m", f"oedipus_ros.nodes.{module}", "--ros-args", "--params-file",
           str(ROOT / "config" / "coupled_flight.yaml"), "-r", f"__ns:=/{ns}"]
    if module == "flight_sequence_node":
        cmd += ["-p", f"participants:={PARTICIPANTS}"]
    for k, v in OVERRIDES.items():
        cmd += ["-p", f"{k}:={v}"]
    env = {**os.environ, "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST", "PYTHONPATH": str(ROOT)}
    return subprocess.Popen(cmd, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def test_coupled_separate_processes_match_in_process_run():
    ctx = Context()
    rclpy.init(context=ctx)
    probe = CoupledProbe(participant=True, context=ctx, namespace="/" + topics.FLIGHT_NS)
    ended = []
    probe.create_subscription(String, topics.PHASE, lambda m: ended.append(m.data), qos.PHASE)
    ex = EventsExecutor(context=ctx)
    ex.add_node(probe)
    procs = [_spawn(ns, m) for ns, m in NODES]
    try:
        deadline = time.monotonic() + 600  # generous: the processes on a loaded machine
        while "end" not in ended and time.monotonic() < deadline:
            ex.spin_once(timeout_sec=0.1)
            dead = [p for p in procs if p.poll() not in (None, 0)]
            assert not dead, dead[0].communicate()[1][-2000:]
            assert not any(e.startswith("aborted") for e in ended), ended
        assert "end" in ended, "the multi-process coupled run did not finish in 600 s"
        drain_and_reap(ex, procs, timeout=60)
        multi = dict(probe.raw)
    finally:
        for p in procs:
            if p.poll() is None:
                p.kill()
        ex.shutdown()
        probe.destroy_node()
        rclpy.shutdown(context=ctx)
    store: list = []
    sc = load_scenario("coupled_flight", overrides=OVERRIDES)
    assert run_mission(sc, extra_nodes=coupled_probe_factory(store)).ok
    single = store[0].raw
    compared = [topics.profile_topic(ns) for ns in topics.COUPLED_NAMESPACES] + list(topics.tether_topics().values()) \
        + [topics.energy_topic()] \
        + [topics.ns_topics(ns)[k] for ns in topics.COUPLED_NAMESPACES for k in ("attitude", "coning_true", "magnetometer")]
    assert len(single[topics.tether_topics()["line"]]) == 10 * 20 + 1
    assert len(single[topics.energy_topic()]) == 10 * 2 + 1
    for topic in compared:
        a, b = multi[topic], single[topic]
        first = next((i for i, (x, y) in enumerate(zip(a, b)) if x != y), None)
        assert a == b, f"{topic}: {len(a)} vs {len(b)} messages, first difference at index {first}"


def test_killing_the_coupled_tether_node_aborts_every_other_process():
    """Liveliness holds for the coupled graph: SIGKILL to the coupled tether node process and the flight
    node aborts the run naming ``tether/tether_node``; every other node exits with EXIT_FAILED and one line."""
    import signal

    from reliability_helpers import Proc, node_cmd, wait_for_clock

    from oedipus_ros.graph_names import EXIT_FAILED

    common = ["graph.participant_timeout_s:=2.0", "coning.window_s:=5.0", "flight.separation_start:=121.0"]
    procs = {f"{ns}/{m}": Proc(node_cmd(m, *common, ns=f"/{ns}", scenario="coupled_flight")) for ns, m in NODES}
    try:
        procs["flight/flight_sequence_node"].wait_for(r"phase separation at T\+121\.0 s", timeout=240)
        wait_for_clock(123.0, timeout=240, procs=procs)
        procs["tether/coupled_tether_node"].p.send_signal(signal.SIGKILL)
        for name, p in procs.items():
            if name.startswith("tether/"):
                continue
            rc = p.wait(timeout=120)
            err = p.err
            assert rc == EXIT_FAILED, f"{name} exited {rc}:\n{err[-3000:]}"
            assert "tether/tether_node vanished" in err, f"{name}:\n{err[-3000:]}"
            assert "Traceback" not in err, err[-3000:]
    finally:
        for p in procs.values():
            p.kill()
