"""Reliability: a failed or vanished node ends the run with one line; SIGTERM keeps the bag;
concurrent runs never share a ROS domain; bags start at the flight time they belong to.

Fault tests use real processes and real signals (tests/reliability_helpers.py resets SIGINT and
SIGTERM to their defaults in every child) and synchronise on what the processes print, with
generous timeouts, not on sleeps.
"""

from __future__ import annotations

import datetime
import os
import re
import signal
import subprocess
import sys
from pathlib import Path

import pytest

from reliability_helpers import Proc, child_env, mission_cmd, node_cmd, read_bag_both_ways, wait_for_clock
from oedipus_ros.ros.lockstep import EXIT_FAILED, STACK_DUMP_SIGNAL, TEARDOWN_TIMEOUT_S
from oedipus_ros.scenario import load_scenario

SHORT = {"flight.end": "141", "coning.window_s": "5"}


@pytest.fixture()
def alarm():
    """Fail (instead of hanging the suite) if an in-process run does not return in time."""

    def on_alarm(signum, frame):  # noqa: ANN001
        raise TimeoutError("the run did not end within the test's time limit (it hangs)")

    old = signal.signal(signal.SIGALRM, on_alarm)
    signal.alarm(240)
    yield
    signal.alarm(0)
    signal.signal(signal.SIGALRM, old)


# -- item 1: in-process node failure ends the whole run ------------------------------------------

def test_in_process_integration_failure_ends_run_and_closes_bag(tmp_path, monkeypatch, alarm):
    from oedipus_ros.dynamics import integrate
    from oedipus_ros.errors import IntegrationError
    from oedipus_ros.graph.mission import run_mission

    real_step = integrate.Stepper.step
    calls = []

    def failing_step(self, *a, **k):  # noqa: ANN001, ANN202
        calls.append(1)
        if len(calls) == 4:  # the 4th step (T+122.5 .. 123 s) fails
            raise IntegrationError("synthetic solver failure", time=1.75, reason="solver failure")
        return real_step(self, *a, **k)

    monkeypatch.setattr(integrate.Stepper, "step", failing_step)
    bag = tmp_path / "fail.mcap"
    sc = load_scenario("aft_tether", overrides={**SHORT, "record.path": str(bag)})
    res = run_mission(sc, record=True)
    assert not res.ok
    assert res.failure is not None and res.failure.startswith("payload_node: integration failed at flight time T+122.750 s")
    assert "synthetic solver failure" in res.failure and "\n" not in res.failure
    counts = read_bag_both_ways(bag)
    assert counts["/aft/attitude"] == 1 + 3 * 10  # the initial sample and three full steps, nothing after


def test_mission_command_exits_3_on_a_real_integration_failure(tmp_path):
    # A tension history far beyond the booms' small-deflection range makes the core diverge
    # (tip deflection > 0.25 of the boom length) a second and a half into the flight.
    csv = tmp_path / "huge.csv"
    csv.write_text("flight_time_s,tension_N\n0,1e9\n3600,1e9\n")
    bag = tmp_path / "huge.mcap"
    p = Proc(mission_cmd("aft_tether", "--set", "flight.end=141", "--set", "coning.window_s=5",
                         "--set", f"tether.history_csv={csv}", "--set", f"record.path={bag}"), cwd=tmp_path)
    rc = p.wait(timeout=240)
    if rc is None:
        p.kill()
        pytest.fail(f"oedipus-mission still running 240 s after a node failure:\n{p.err[-3000:]}")
    assert rc == 3, p.err[-3000:]
    errors = [ln for ln in p.err.splitlines() if "error:" in ln]
    assert len(errors) == 1 and re.search(r"oedipus-mission: error: payload_node: integration failed at flight time "
                                          r"T\+12\d\.\d+ s: divergence", errors[0]), p.err[-3000:]
    assert "Traceback" not in p.err
    counts = read_bag_both_ways(bag)
    assert counts["/aft/attitude"] > 1 and "/flight/phase" not in counts  # internal: not recorded by default


def test_in_process_run_longer_than_the_participant_timeout_is_not_aborted(alarm):
    # Every node of an in-process run shares one DDS participant, inside which Fast DDS does not
    # assert automatic liveliness: each alive writer (one sample at start-up) was declared gone one
    # lease after start-up and the run aborted with "participant(s) tether_node vanished". The runner
    # watches its own nodes instead. The run must take several leases of wall time to prove it.
    from oedipus_ros.graph.mission import run_mission

    timeout_s = 0.5
    # Paced (graph.rate) so the run lasts several leases of wall time however fast the machine is.
    sc = load_scenario("aft_tether", overrides={"flight.end": "200", "coning.window_s": "5", "graph.rate": "40",
                                                "graph.participant_timeout_s": str(timeout_s)})
    res = run_mission(sc)
    assert res.ok and res.failure is None, res.failure
    assert res.wall_time_s > 2 * timeout_s, f"the run took {res.wall_time_s:.2f} s: too short to prove anything"


def test_in_process_coupled_run_longer_than_the_participant_timeout_is_not_aborted(alarm):
    # The coupled graph names its participants '<ns>/<node>' (tether/tether_node under the flight
    # node's /flight namespace): the in-process exemption must match those names too. Before the
    # fix the flight node looked for /flight/tether/tether_node and aborted one lease after start-up.
    from oedipus_ros.graph.mission import run_mission

    timeout_s = 0.5
    sc = load_scenario("coupled_flight", overrides={"flight.separation_start": "121", "flight.end": "124",
                                                    "viz.enabled": "false", "graph.rate": "2",
                                                    "graph.participant_timeout_s": str(timeout_s)})
    res = run_mission(sc)
    assert res.ok and res.failure is None, res.failure
    assert res.wall_time_s > 2 * timeout_s, f"the run took {res.wall_time_s:.2f} s: too short to prove anything"


# -- item 2: a vanished node in the multi-process graph ------------------------------------------

PARTICIPANTS = "['tether_node', 'payload_node', 'magnetometer_node', 'coning_node', 'recorder_node']"
GRAPH = ["tether_node", "payload_node", "magnetometer_node", "coning_node", "flight_sequence_node", "recorder_node"]
TIMEOUT_S = 3.0


def _start_graph(tmp_path: Path) -> tuple[dict[str, Proc], Path]:
    bag = tmp_path / "graph.mcap"
    common = [f"graph.participant_timeout_s:={TIMEOUT_S}", "flight.end:=800.0", "coning.window_s:=10.0"]
    procs = {}
    for node in GRAPH:
        extra = list(common)
        if node == "flight_sequence_node":
            extra.append(f"participants:={PARTICIPANTS}")
        if node == "recorder_node":  # with the phases: the abort must be there
            extra += [f"record.path:={bag}", "record.include_internal:=true"]
        procs[node] = Proc(node_cmd(node, *extra), cwd=tmp_path)
    return procs, bag


def _wait_mid_flight(procs: dict[str, Proc]) -> None:
    # The clock starts only once every participant (the recorder included) is up; the fault then
    # comes somewhere in the first steps of a 679 s flight, which takes far longer than the test.
    procs["flight_sequence_node"].wait_for(r"phase separation at T\+121\.0 s", timeout=180)
    wait_for_clock(124.0, timeout=180, procs=procs)


def _stop_all(procs: dict[str, Proc]) -> None:
    for p in procs.values():
        p.kill()


def _hang_report(procs: dict[str, Proc], survivors: list[str], timeout: float) -> str:
    """Every survivor's state once one of them hangs: the exit status and last lines of those that
    ended, and the Python stacks of those still running (lockstep.STACK_DUMP_SIGNAL), so a rare hang
    says which node waited and where (seen once: only the first survivor's start-up lines)."""
    running = [n for n in survivors if procs[n].p.poll() is None]
    for node in running:
        procs[node].p.send_signal(STACK_DUMP_SIGNAL)
    for node in running:
        try:
            procs[node].wait_for(r"\(most recent call first\)", timeout=30)
        except AssertionError:
            pass  # the report says what there is
    parts = []
    for node in survivors:
        rc = procs[node].p.poll()
        state = "STILL RUNNING" if node in running else f"exited {rc}"
        parts.append(f"--- {node}: {state}\n{procs[node].err[-6000 if node in running else -1500:]}")
    return f"{', '.join(running)} still running {timeout:.0f} s after the fault (hangs):\n" + "\n".join(parts)


def _expect_aborted(procs: dict[str, Proc], survivors: list[str], *, names: str, timeout: float = 120) -> None:
    for node in survivors:
        if procs[node].wait(timeout=timeout) is None:
            pytest.fail(_hang_report(procs, survivors, timeout), pytrace=False)
    for node in survivors:
        rc = procs[node].wait(timeout=timeout)
        err = procs[node].err
        assert rc == EXIT_FAILED, f"{node} exited {rc}:\n{err[-3000:]}"
        lines = [ln for ln in err.splitlines() if ln.startswith(f"{node}: error:")]
        assert len(lines) == 1, f"{node}:\n{err[-3000:]}"
        # "participant(s) A[, B] vanished": the victim among those still gone when the abort came (a
        # peer's shared-memory lapse after a SIGKILL may still be on), or the literal phrase
        listed = re.search(r"participant\(s\) (.*?) vanished", lines[0])
        victim = re.fullmatch(r"participant\(s\) (\S+) vanished", names)
        if listed and victim:
            assert victim.group(1) in listed.group(1).split(", "), f"{node}:\n{err[-3000:]}"
        else:
            assert names in lines[0], f"{node}:\n{err[-3000:]}"
        assert "Traceback" not in err, err[-3000:]


@pytest.mark.parametrize(("victim", "sig", "named"), [
    ("magnetometer_node", signal.SIGKILL, "participant(s) /aft/magnetometer_node vanished"),
    ("flight_sequence_node", signal.SIGKILL, "flight_sequence_node vanished"),
    ("recorder_node", signal.SIGTERM, "participant(s) /aft/recorder_node vanished"),
], ids=["SIGKILL-magnetometer", "SIGKILL-flight_sequence", "SIGTERM-recorder"])
def test_a_vanished_node_aborts_the_multiprocess_graph(tmp_path, victim, sig, named):
    procs, bag = _start_graph(tmp_path)
    try:
        _wait_mid_flight(procs)
        procs[victim].p.send_signal(sig)
        if victim == "recorder_node":  # SIGTERM: the recorder finishes its bag and exits 0
            assert procs[victim].wait(timeout=60) == 0, procs[victim].err[-3000:]
        _expect_aborted(procs, [n for n in GRAPH if n != victim], names=named)
    finally:
        _stop_all(procs)
    counts = read_bag_both_ways(bag)  # finished by the recorder at the abort (or at its SIGTERM)
    assert counts["/aft/attitude"] > 1
    if victim == "magnetometer_node":
        assert counts["/flight/phase"] == 2  # separation, and the flight node's abort


def test_a_lapse_is_confirmed_before_the_abort_names_anyone():
    """The flight node names the participants still without liveliness a moment after the first
    loss (a shared-memory hiccup after a peer's SIGKILL made another node lapse first)."""
    from types import SimpleNamespace

    import rclpy
    from rclpy.context import Context

    from oedipus_ros.nodes.flight_sequence_node import FlightSequenceNode
    from oedipus_ros.graph.mission import scenario_parameters

    ctx = Context()
    rclpy.init(context=ctx)
    try:
        params = scenario_parameters(load_scenario("aft_tether"))
        node = FlightSequenceNode(context=ctx, namespace="/aft", parameter_overrides=params)
        try:
            def lost(name: str, count: int, change: int) -> None:
                node._on_liveliness(name, SimpleNamespace(alive_count=count, alive_count_change=change))

            for name in node.participants:
                lost(name, 1, 1)
            lost("payload_node", 0, -1)  # a lapse ...
            assert node._confirm_timer is not None and not node.finished.done()
            lost("payload_node", 1, 1)  # ... that comes back
            node._confirm_lost()
            assert not node.finished.done() and node._confirm_timer is None
            lost("payload_node", 0, -1)  # a lapse, then the real loss
            lost("magnetometer_node", 0, -1)
            lost("payload_node", 1, 1)
            node._confirm_lost()
            assert node.finished.done() and node.finished.result() is False
            assert node.failure.startswith("participant(s) magnetometer_node vanished"), node.failure
        finally:
            node.destroy_node()
    finally:
        rclpy.shutdown(context=ctx)


@pytest.mark.parametrize("by, relayed", [("flight_sequence_node", True), ("payload_node", False)])
def test_an_abort_from_another_flight_clock_is_relayed_in_the_flight_nodes_name(by, relayed):
    """A flight node that hears another flight node's abort (another graph's clock, which its own
    participants may never have discovered) aborts in its own name, so they hear why their clock
    ended instead of seeing it vanish; an abort by one of its participants ends its run as before."""
    import rclpy
    from rclpy.context import Context
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.task import Future
    from std_msgs.msg import String

    from oedipus_ros.nodes.flight_sequence_node import FlightSequenceNode
    from oedipus_ros.graph.mission import scenario_parameters
    from oedipus_ros.ros import qos, topics

    ctx = Context()
    rclpy.init(context=ctx)
    try:
        params = scenario_parameters(load_scenario("aft_tether"))
        node = FlightSequenceNode(context=ctx, namespace="/aft", parameter_overrides=params)
        probe = rclpy.create_node("abort_probe", context=ctx)
        heard: list[str] = []
        relay = Future()

        def on_phase(msg: String) -> None:
            heard.append(msg.data)
            if msg.data.startswith("aborted: flight_sequence_node: another graph's") and not relay.done():
                relay.set_result(msg.data)

        probe.create_subscription(String, topics.PHASE, on_phase, qos.LATCHED_READER)
        executor = SingleThreadedExecutor(context=ctx)
        executor.add_node(node)
        executor.add_node(probe)
        try:
            why = "heard a second flight clock on /clock (flight run a besides run b on /flight/run)"
            probe.create_publisher(String, topics.PHASE, qos.PHASE).publish(String(data=f"aborted: {by}: {why}"))
            executor.spin_until_future_complete(node.finished, timeout_sec=60)
            assert node.finished.done() and node.finished.result() is False
            if relayed:
                assert node.failed_here and node.failure == f"another graph's flight_sequence_node aborted: {why}"
                executor.spin_until_future_complete(relay, timeout_sec=60)  # the relay, on the graph's /flight/phase
                assert relay.done() and relay.result() == f"aborted: flight_sequence_node: {node.failure}", heard
            else:
                assert not node.failed_here and node.failure == f"run aborted by {by}: {why}"
        finally:
            executor.shutdown()
            probe.destroy_node()
            node.destroy_node()
    finally:
        rclpy.shutdown(context=ctx)


_TEARDOWN_CHILD = """
import sys, time
from rclpy.node import Node
from rclpy.task import Future
from oedipus_ros.ros import lockstep
lockstep.TEARDOWN_TIMEOUT_S = 1.0

def flush_forever(node, timeout_s=5.0):
    time.sleep(3600)  # a wait inside the middleware that never returns, whatever its own timeout

if sys.argv[1] == "flush":
    lockstep.flush_publishers = flush_forever

class Failed(Node):
    def __init__(self):
        super().__init__("stuck_node")
        self.finished = Future()
        self.finished.set_result(False)
        self.failure = "the test's failure"

    def destroy_node(self):
        if sys.argv[1] == "hang":
            time.sleep(3600)  # a teardown that never returns
        super().destroy_node()

raise SystemExit(lockstep.run_node(Failed, []))
"""


@pytest.mark.parametrize("teardown", ["hang", "flush", "normal"])
def test_a_node_whose_teardown_hangs_still_exits(teardown):
    """Seen after a peer's SIGKILL: a node printed its one-line abort and never exited. The
    teardown watchdog (lockstep.TEARDOWN_TIMEOUT_S, here 1 s) ends it with status 1 and the stack
    where it hung; a teardown that returns exits with the run's status, the watchdog silent.
    ``flush``: the wait for the abort phase's acknowledgements (after the run, before the teardown)
    never returns: the node has said its one line first and the watchdog ends it (seen once after a
    peer's clean exit: a survivor printed nothing after its start-up lines and never exited)."""
    try:
        r = subprocess.run([sys.executable, "-c", _TEARDOWN_CHILD, teardown], env=child_env(),
                           capture_output=True, text=True, timeout=120)
    except subprocess.TimeoutExpired as exc:
        pytest.fail(f"the node ({teardown}) still running 120 s after its run ended:\n{str(exc.stderr or '')[-3000:]}")
    assert "stuck_node: error: the test's failure" in r.stderr, r.stderr[-3000:]
    if teardown != "normal":
        hung_in = {"hang": "in destroy_node", "flush": "in flush_forever"}[teardown]
        assert r.returncode == 1, r.stderr[-3000:]
        assert "Timeout (0:00:01)!" in r.stderr and hung_in in r.stderr, r.stderr[-3000:]
    else:
        assert r.returncode == EXIT_FAILED and "Timeout" not in r.stderr, r.stderr[-3000:]


_STUCK_CHILD = """
import sys, threading
from rclpy.node import Node
from rclpy.task import Future
from oedipus_ros.ros import lockstep

class Stuck(Node):
    def __init__(self):
        super().__init__("stuck_node")
        self.finished = Future()
        self.create_timer(0.01, self.wait_forever)

    def wait_forever(self):
        print("stuck_node: in its callback", file=sys.stderr, flush=True)
        threading.Event().wait()  # a callback that never returns

raise SystemExit(lockstep.run_node(Stuck, []))
"""


def test_a_node_that_does_not_end_prints_where_it_waits_on_the_stack_signal():
    """A node process answers lockstep.STACK_DUMP_SIGNAL (SIGUSR1) with every thread's Python stack
    and runs on: a survivor that neither aborts nor exits says where it waits (the vanished-node
    test sends it to every node still running before it fails). Without the handler the signal's
    default action ends the process and says nothing."""
    p = Proc([sys.executable, "-c", _STUCK_CHILD])
    try:
        p.wait_for(r"stuck_node: in its callback", timeout=120)
        p.p.send_signal(STACK_DUMP_SIGNAL)
        p.wait_for(r"\(most recent call first\)", timeout=60)
        p.wait_for(r'line \d+ in wait_forever', timeout=60)
        assert p.p.poll() is None, f"the node ended on the stack signal ({p.p.returncode}):\n{p.err[-3000:]}"
    finally:
        p.kill()


class _ClockListener:
    """Hears /clock in this process: (wall time s, flight time s) of every tick.

    A lock-step participant (``clock_gaps``, named in the flight node's ``participants``): it
    acknowledges each tick on its sync topic like the graph's nodes, so the clock starts only once
    it is matched and never runs ahead of it -- it hears every tick, however late DDS matched it."""

    NAME = "clock_gaps"
    #: the lock-step grid of the slow-steps run (ns): flight.separation_start, graph.step, flight.end
    GRID = (121 * 10**9, 2 * 10**9, 127 * 10**9)

    def __init__(self, ns: str = "/aft") -> None:
        import rclpy
        from rclpy.context import Context
        from rclpy.experimental.events_executor import EventsExecutor
        from rclpy.node import Node
        from rosgraph_msgs.msg import Clock

        from oedipus_ros.ros import qos, topics
        from oedipus_ros.ros.lockstep import SyncPublisher

        self.ticks: list[tuple[float, float]] = []
        self._ctx = Context()
        rclpy.init(context=self._ctx)
        self._node = Node(self.NAME, context=self._ctx)
        self._sync = SyncPublisher(self._node, ns.strip("/"))  # the graph nodes' own sync publisher
        self._node.create_subscription(Clock, topics.CLOCK, self._heard, qos.CLOCK)
        self._sync.ready({})  # announces itself and is ready (it claims no input), as a node at start-up
        self._ex = EventsExecutor(context=self._ctx)
        self._ex.add_node(self._node)

    def _heard(self, m) -> None:
        import time

        self.ticks.append((time.monotonic(), m.clock.sec + m.clock.nanosec * 1e-9))
        from oedipus_ros.ros.lockstep import step_end

        # this step is done here: a tick is acknowledged with the end of the lock-step it is in
        self._sync.done(step_end(m.clock.sec * 10**9 + m.clock.nanosec, *self.GRID))

    def spin_until_exited(self, procs: dict[str, Proc], timeout: float) -> list[tuple[float, float]]:
        import time

        deadline = time.monotonic() + timeout
        while any(p.p.poll() is None for p in procs.values()) and time.monotonic() < deadline:
            self._ex.spin_once(timeout_sec=0.1)
        return self.ticks

    def close(self) -> None:
        import rclpy

        self._ex.shutdown()
        self._node.destroy_node()
        rclpy.shutdown(context=self._ctx)


def test_slow_steps_longer_than_the_timeout_do_not_abort(tmp_path):
    # Liveliness is asserted by DDS, not by step progress. Slow steps the schema accepts: 20 boom
    # modes per direction through the explicit RK45, whose stability limit on the stiffest mode
    # holds it to tiny internal steps (`oedipus-sim run aft_tether --set flight.end=122 --set
    # booms.n_modes=20 --set integrator.method=RK45`: 1 s of flight in 5.8 s wall here, load ~5),
    # and 2 s clock steps. The test measures the wall time between clock ticks (a step of every
    # node) and requires one longer than the 1.5 s participant timeout; the run must end normally.
    # The listener takes part in the lock-step (it acknowledges each tick), so it hears every tick:
    # a listener outside it, matched late, missed the first ticks (T+121 and T+123 leave within
    # milliseconds of each other) and the test failed.
    timeout_s = 1.5
    common = [f"graph.participant_timeout_s:={timeout_s}", "graph.step:=2.0", "flight.end:=127.0",
              "booms.n_modes:=20", "integrator.method:=RK45", "coning.window_s:=1.0"]
    listener = _ClockListener()
    parts = "['tether_node', 'payload_node', 'magnetometer_node', 'coning_node', '" + _ClockListener.NAME + "']"
    procs: dict[str, Proc] = {}
    try:
        procs = {n: Proc(node_cmd(n, *common, *([f"participants:={parts}"] if n == "flight_sequence_node" else [])),
                         cwd=tmp_path) for n in GRAPH if n != "recorder_node"}
        ticks = listener.spin_until_exited(procs, timeout=600)
        for name, p in procs.items():
            rc = p.wait(timeout=60)
            assert rc == 0, f"{name} exited {rc}:\n{p.err[-3000:]}"
        assert "phase end at T+127.0 s" in procs["flight_sequence_node"].err
    finally:
        _stop_all(procs)
        listener.close()
    # every tick (the telemetry rate, 20 Hz, inside the 2 s steps): the listener is in the lock-step
    assert [round(t * 20) for _, t in ticks] == list(range(121 * 20, 127 * 20 + 1)), ticks
    gaps = [b[0] - a[0] for a, b in zip(ticks, ticks[1:])]
    assert max(gaps) > timeout_s, f"no step took longer than the {timeout_s} s timeout (wall s: {gaps}): the test proves nothing"


# -- item 4: SIGTERM to oedipus-mission finishes the bag -----------------------------------------

def read_clock(bag: Path) -> list[float]:
    """The flight times (s) of the bag's /clock messages (CDR: header, int32 sec, uint32 nanosec)."""
    import struct

    from mcap.reader import make_reader

    with open(bag, "rb") as f:
        return [sum(x * k for x, k in zip(struct.unpack_from("<iI", m.data, 4), (1.0, 1e-9)))
                for _, _, m in make_reader(f).iter_messages(topics=["/clock"])]


@pytest.mark.parametrize("when", [121.0, 125.0, 200.0], ids=["at_start", "T+125", "T+200"])
def test_sigterm_to_mission_finishes_the_bag(tmp_path, when):
    # The mission holds the graph once the flight passes `when` (--hold-at) and says so: the
    # signal lands at that flight time however fast or slow the machine runs the flight.
    bag = tmp_path / "run.mcap"
    p = Proc(mission_cmd("aft_tether", "--set", f"record.path={bag}", "--hold-at", str(when)), cwd=tmp_path)
    try:
        m = p.wait_for(r"oedipus-mission: holding at T\+ *(\d+\.\d) s", timeout=300)
        assert float(m.group(1)) >= when
        p.p.send_signal(signal.SIGTERM)
        rc = p.wait(timeout=60)
    finally:
        p.kill()
    assert rc == 128 + signal.SIGTERM, p.err[-3000:]
    assert "stopped by SIGTERM" in p.err and "Traceback" not in p.err, p.err[-3000:]
    counts = read_bag_both_ways(bag)
    assert counts["/clock"] >= 1
    assert max(read_clock(bag)) >= when  # the bag holds the flight up to the hold


# -- item 8: isolation ----------------------------------------------------------------------------

def test_domain_leases_are_exclusive(scan_block):
    from oedipus_ros.ros.domain import acquire_domain
    from oedipus_ros.errors import ParameterError

    lo, hi = scan_block  # the session's scanning ids (OEDIPUS_ROS_DOMAIN_RANGE)
    with acquire_domain(from_env=False) as a, acquire_domain(from_env=False) as b:
        assert a.domain_id != b.domain_id and lo <= a.domain_id <= hi and lo <= b.domain_id <= hi
        with pytest.raises(ParameterError, match=f"ROS_DOMAIN_ID={a.domain_id} is in use .*process {os.getpid()}"):
            acquire_domain(a.domain_id)
    with acquire_domain(a.domain_id) as again:  # released on exit
        assert again.domain_id == a.domain_id


def test_domain_of_hand_started_nodes_is_avoided(monkeypatch, scan_block):
    from oedipus_ros.ros.domain import acquire_domain, share_domain
    from oedipus_ros.errors import ParameterError

    _, hi = scan_block  # ids of this session's scanning block: no other session uses them
    monkeypatch.setenv("ROS_DOMAIN_ID", str(hi))
    monkeypatch.setenv("OEDIPUS_ROS_DOMAIN_RANGE", f"{hi - 1}-{hi}")
    nodes = share_domain()  # what every node process does in run_node
    try:
        assert nodes is not None
        with pytest.raises(ParameterError, match=f"ROS_DOMAIN_ID={hi} is in use"):
            acquire_domain()
        with acquire_domain(from_env=False) as free:
            assert free.domain_id == hi - 1
    finally:
        nodes.release()


def test_mission_on_a_domain_in_use_fails_at_once_with_one_line(tmp_path, scan_block):
    from oedipus_ros.ros.domain import acquire_domain

    _, hi = scan_block  # an id of this session's scanning block: no other session uses it
    with acquire_domain(hi):
        res = subprocess.run(mission_cmd("aft_tether", "--set", "flight.end=141"), env=child_env(ROS_DOMAIN_ID=str(hi)),
                             cwd=tmp_path, capture_output=True, text=True, timeout=120)
    assert res.returncode == 2, res.stderr[-3000:]
    lines = [ln for ln in res.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith(f"oedipus-mission: error: ROS_DOMAIN_ID={hi} is in use by another "
                                                   f"oedipus_ros run (process {os.getpid()}"), res.stderr


def test_two_concurrent_missions_do_not_hear_each_other(tmp_path):
    env = child_env(ROS_DOMAIN_ID=None)  # the missions scan the session's block
    procs = [Proc(mission_cmd("aft_tether", "--set", "flight.end=141", "--set", "coning.window_s=5",
                              "--set", f"record.path={tmp_path / f'm{i}.mcap'}",
                              "--set", "record.include_internal=true"), env=env, cwd=tmp_path)  # the phases too
             for i in range(2)]
    try:
        rcs = [p.wait(timeout=300) for p in procs]
    finally:
        for p in procs:
            p.kill()
    for p, rc in zip(procs, rcs):
        assert rc == 0, p.err[-3000:]
    for i in range(2):
        counts = read_bag_both_ways(tmp_path / f"m{i}.mcap")
        assert counts["/aft/attitude"] == 401 and counts["/flight/phase"] == 2, counts


def test_node_hearing_a_second_flight_clock_stops(tmp_path):
    # Two flight-sequence nodes (two graphs) on one domain, and a payload node started by hand.
    common = ["flight.end:=800.0"]
    procs = {"payload_node": Proc(node_cmd("payload_node", *common), cwd=tmp_path)}
    procs["payload_node"].wait_for("waiting for /clock", timeout=180)
    procs["flight_a"] = Proc(node_cmd("flight_sequence_node", *common), cwd=tmp_path)
    # The payload node must know flight_a (its run id, so every endpoint flight_a created before)
    # before flight_b starts: else, under load, a and b can find each other and quit before the
    # payload node ever matched them, and all it can report is a vanished flight node.
    procs["flight_a"].wait_for("waiting for the participants", timeout=180)
    procs["payload_node"].wait_for(r"following flight run [0-9a-f]{12}", timeout=180)
    procs["flight_b"] = Proc(node_cmd("flight_sequence_node", *common), cwd=tmp_path)
    try:
        for name, p in procs.items():
            rc = p.wait(timeout=120)
            # All three end within milliseconds, the one case where Fast DDS 2.14's participant destruction was
            # seen to livelock (4 of ~216 runs; docs/RELIABILITY.md has the native stacks): the teardown watchdog
            # then ends the node with status 1 and the stack in destroy_node, after its one line.
            watchdog = f"Timeout ({datetime.timedelta(seconds=TEARDOWN_TIMEOUT_S)})!"
            livelocked = rc == 1 and watchdog in p.err and "in destroy_node" in p.err
            assert rc == EXIT_FAILED or livelocked, f"{name} exited {rc}:\n{p.err[-3000:]}"
            lines = [ln for ln in p.err.splitlines() if ": error:" in ln]
            # A node that claimed flight_a's /clock sees flight_b as an intruder on it (the claim check);
            # one that has not claimed yet hears the second run id: either way one line naming it.
            assert len(lines) == 1 and ("heard a second flight clock" in lines[0]
                                        or "intruder on /clock" in lines[0]), p.err[-3000:]
    finally:
        _stop_all(procs)


# -- item 15: bag log times ----------------------------------------------------------------------

def test_bag_log_times_start_at_separation(tmp_path):
    from mcap.reader import make_reader

    from oedipus_ros.graph.mission import run_mission

    bag = tmp_path / "t.mcap"
    sc = load_scenario("aft_tether", overrides={**SHORT, "record.path": str(bag), "record.include_internal": "true"})
    assert run_mission(sc, record=True).ok
    with open(bag, "rb") as f:
        summary = make_reader(f).get_summary()
        times = [(c.topic, m.log_time) for _, c, m in make_reader(f).iter_messages()]
    assert summary.statistics.message_start_time == 121 * 10**9
    assert summary.statistics.message_end_time == 141 * 10**9
    first = {}
    for topic, t in times:
        first.setdefault(topic, t)
    assert first["/clock"] == first["/flight/phase"] == first["/aft/sync/payload_node"] == 121 * 10**9


# -- item 16: a lone payload node says what it waits for -----------------------------------------

def test_lone_payload_node_says_what_it_waits_for(tmp_path):
    p = Proc(node_cmd("payload_node"), cwd=tmp_path)
    try:
        m = p.wait_for(r"waiting for /clock \(published by flight_sequence_node\) and /aft/tether/force "
                       r"\(published by tether_node\)", timeout=180)
        assert m
        p.p.send_signal(signal.SIGINT)
        assert p.wait(timeout=60) == 0, p.err[-3000:]
    finally:
        p.kill()


# -- the sweep package stays out of the ROS shell -------------------------

def test_sweep_package_imports_nothing_from_the_shell():
    import ast

    root = Path(__file__).resolve().parents[2] / "oedipus_ros" / "sweep"
    offenders = []
    for path in sorted(root.glob("*.py")):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ImportFrom):
                mod = ("." * node.level) + (node.module or "")
                if mod.startswith("..ros") or mod.startswith("..nodes") or mod.startswith("oedipus_ros.ros") \
                        or mod.startswith("oedipus_ros.nodes") or mod.startswith("..cli"):
                    offenders.append(f"{path.name}: from {mod} import ...")
            elif isinstance(node, ast.Import):
                offenders += [f"{path.name}: import {a.name}" for a in node.names
                              if a.name.split(".")[0] == "rclpy" or a.name.startswith("oedipus_ros.ros")]
    assert not offenders, offenders


def test_graph_runner_registers_itself_with_the_sweep():
    code = ("import sys; from oedipus_ros.sweep.spec import RUNNERS; assert 'graph' not in RUNNERS, RUNNERS; "
            "import oedipus_ros.graph.sweep_runner as g; assert RUNNERS['graph'] == 'oedipus_ros.graph.sweep_runner:run_graph'; "
            "assert 'rclpy' not in sys.modules, 'registering must not import rclpy'")
    res = subprocess.run([sys.executable, "-c", code], env=child_env(), capture_output=True, text=True, timeout=120)
    assert res.returncode == 0, res.stderr[-3000:]


def test_sigterm_to_a_graph_sweep_finishes_the_case_bag(tmp_path):
    import time

    bags = tmp_path / "bags"
    sweep = tmp_path / "g.yaml"
    sweep.write_text(
        "scenario: aft_tether\n"
        f"set:\n  record.path: {bags}/\n  record.chunk_size_kib: 16\n"
        "grid:\n  tether.tension: [0.5, 1.5]\n"
        "metrics:\n  report_times: [800]\n"
        f"runner: graph\noutput: {tmp_path / 'out.csv'}\n")
    p = Proc([sys.executable, "-m", "oedipus_ros.cli.sweep", str(sweep), "--no-progress", "--workers", "1"],
             env=child_env(), cwd=tmp_path)  # the sweep scans the session's block
    try:
        deadline = time.monotonic() + 240
        def growing() -> bool:
            return bags.exists() and any(f.stat().st_size > 100_000 for f in bags.glob("*.mcap"))

        while not growing():
            assert time.monotonic() < deadline and p.p.poll() is None, f"no case bag grew:\n{p.err[-3000:]}"
            time.sleep(0.1)
        p.p.send_signal(signal.SIGTERM)
        rc = p.wait(timeout=120)
    finally:
        p.kill()
    assert rc is not None and rc != 0, p.err[-3000:]
    files = sorted(bags.glob("*.mcap"))
    assert len(files) == 1, files
    counts = read_bag_both_ways(files[0])
    assert counts["/aft/attitude"] > 1
