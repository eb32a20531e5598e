"""Test helper: start the graph's nodes and commands as real processes, with known signal dispositions."""

from __future__ import annotations

import os
import re
import subprocess
import sys
import threading
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


# The child must not inherit an ignored SIGINT/SIGTERM (a background job of a non-interactive
# shell ignores SIGINT, and exec keeps an ignored disposition): a launcher resets both to the
# default and execs the command in the same process (same pid). A launcher instead of
# ``preexec_fn``, which is unsafe in a parent with threads (the stderr readers below).
_LAUNCH = ("import os, signal, sys; signal.signal(signal.SIGINT, signal.SIG_DFL); "
           "signal.signal(signal.SIGTERM, signal.SIG_DFL); os.execv(sys.argv[1], sys.argv[1:])")


def with_default_signals(cmd: list[str]) -> list[str]:
    return [sys.executable, "-c", _LAUNCH, *cmd]


def child_env(**extra: str) -> dict[str, str]:
    env = {**os.environ, "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST", "PYTHONPATH": str(ROOT),
           "PYTHONUNBUFFERED": "1"}
    for k, v in extra.items():
        if v is None:
            env.pop(k, None)
        else:
            env[k] = v
    return env


class Proc:
    """A child process whose stderr is read by a thread (``err`` so far; ``wait_for(pattern)``)."""

    def __init__(self, cmd: list[str], *, env: dict[str, str] | None = None, cwd: Path | None = None) -> None:
        self.cmd = cmd
        self.p = subprocess.Popen(with_default_signals(cmd), env=env or child_env(), cwd=cwd,
                                  stdout=subprocess.PIPE, stderr=subprocess.PIPE)
        self._err = bytearray()
        self._out = bytearray()
        self._lock = threading.Lock()
        self._threads = [threading.Thread(target=self._pump, args=(self.p.stderr, self._err), daemon=True),
                         threading.Thread(target=self._pump, args=(self.p.stdout, self._out), daemon=True)]
        for t in self._threads:
            t.start()

    def _pump(self, stream, buf: bytearray) -> None:  # noqa: ANN001
        for chunk in iter(lambda: stream.read1(4096), b""):
            with self._lock:
                buf.extend(chunk)

    @property
    def err(self) -> str:
        with self._lock:
            return self._err.decode(errors="replace")

    @property
    def out(self) -> str:
        with self._lock:
            return self._out.decode(errors="replace")

    def wait_for(self, pattern: str, timeout: float) -> re.Match:
        """Wait until stderr matches ``pattern``; fail if the process exits first or on timeout."""
        deadline = time.monotonic() + timeout
        rx = re.compile(pattern)
        while time.monotonic() < deadline:
            m = rx.search(self.err)
            if m:
                return m
            if self.p.poll() is not None:
                time.sleep(0.2)
                m = rx.search(self.err)
                if m:
                    return m
                raise AssertionError(f"{self.cmd[:4]} exited ({self.p.returncode}) before /{pattern}/:\n{self.err[-3000:]}")
            time.sleep(0.05)
        raise AssertionError(f"{self.cmd[:4]}: no /{pattern}/ in {timeout:.0f} s:\n{self.err[-3000:]}")

    def wait(self, timeout: float) -> int | None:
        try:
            rc = self.p.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            return None
        for t in self._threads:
            t.join(timeout=5)
        return rc

    def kill(self) -> None:
        if self.p.poll() is None:
            self.p.kill()
            self.p.wait(timeout=30)


def node_cmd(node: str, *params: str, ns: str = "/aft", scenario: str = "aft_tether") -> list[str]:
    cmd = [sys.executable, "-m", f"oedipus_ros.nodes.{node}", "--ros-args", "--params-file",
           str(ROOT / "config" / f"{scenario}.yaml"), "-r", f"__ns:={ns}"]
    for p in params:
        cmd += ["-p", p]
    return cmd


def mission_cmd(*args: str) -> list[str]:
    return [sys.executable, "-m", "oedipus_ros.cli.mission", *args]


def read_bag_both_ways(path: Path) -> dict[str, int]:
    """Open ``path`` with mcap's indexed reader and with rosbags; both must read every message.

    Returns message counts per topic (equal in both readers).
    """
    from mcap.reader import make_reader
    from rosbags.highlevel import AnyReader

    with open(path, "rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        assert summary is not None, f"{path}: no summary section (file not finished)"
        counts: dict[str, int] = {}
        for _, channel, _ in reader.iter_messages():
            counts[channel.topic] = counts.get(channel.topic, 0) + 1
        assert summary.statistics is not None and summary.statistics.message_count == sum(counts.values())
    with AnyReader([path]) as r:
        got: dict[str, int] = {}
        for conn, _, raw in r.messages():
            r.deserialize(raw, conn.msgtype)
            got[conn.topic] = got.get(conn.topic, 0) + 1
    assert got == counts, f"{path}: rosbags {got} vs mcap {counts}"
    return counts


def wait_for_clock(flight_time: float, timeout: float, procs: "dict[str, Proc] | None" = None) -> None:
    """Spin a /clock listener until the graph's clock reaches ``flight_time`` (s); fail on timeout
    or when one of ``procs`` exits first."""
    import rclpy
    from rclpy.context import Context
    from rclpy.experimental.events_executor import EventsExecutor
    from rclpy.node import Node
    from rosgraph_msgs.msg import Clock

    from oedipus_ros.ros import qos, topics

    ctx = Context()
    rclpy.init(context=ctx)
    node = Node("clock_watch", context=ctx)
    seen = [0.0]
    node.create_subscription(Clock, topics.CLOCK, lambda m: seen.__setitem__(0, max(seen[0], m.clock.sec + m.clock.nanosec * 1e-9)),
                             qos.CLOCK)
    ex = EventsExecutor(context=ctx)
    ex.add_node(node)
    try:
        deadline = time.monotonic() + timeout
        while seen[0] < flight_time:
            assert time.monotonic() < deadline, f"the clock did not reach T+{flight_time} in {timeout:.0f} s (at {seen[0]})"
            for name, p in (procs or {}).items():
                assert p.p.poll() is None, f"{name} exited ({p.p.returncode}):\n{p.err[-3000:]}"
            ex.spin_once(timeout_sec=0.1)
    finally:
        ex.shutdown()
        node.destroy_node()
        rclpy.shutdown(context=ctx)
