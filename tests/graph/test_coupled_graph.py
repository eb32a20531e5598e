"""The coupled graph (coupled_flight: /aft and /forward at once, one coupled tether node under /tether).

Verification against an independent path: the monolithic coupled core (one ODE system,
:func:`oedipus_ros.coupled.system.simulate_coupled`) run over the same shortened flight; the graph
splits it into the tether node's prediction and each payload node's own integration with the
handed-over force profile (:mod:`oedipus_ros.coupled.exchange`). The full-flight convergence table
over graph.step is produced by benchmarks/bench_coupled_graph.py (docs/COUPLED.md), not here.
Determinism: byte-identical payloads run to run, as for the single-payload graph.
"""

from __future__ import annotations

import time

import numpy as np
import pytest

from coupled_probe import compare_with_core, core_reference, coupled_probe_factory, stamp_ns
from oedipus_ros.ros import topics
from oedipus_ros.graph.mission import run_mission
from oedipus_ros.scenario import load_scenario

# 20 s from separation at T+121 s (the test's own start, not the file's default): the spike, the thrust
# phase and its shut-off at ~T+135 s, the brake start.
SHORT = {"flight.separation_start": "121", "flight.end": "141", "coning.window_s": "5"}


def _run(**over: str):
    store: list = []
    sc = load_scenario("coupled_flight", overrides={**SHORT, **over})
    res = run_mission(sc, extra_nodes=coupled_probe_factory(store))
    assert res.ok, res.failure
    return sc, res, store[0]


@pytest.fixture(scope="module")
def baseline():
    return _run()


def test_both_namespaces_and_the_line_state_carry_every_sample(baseline):
    sc, res, probe = baseline
    n = 20 * 20 + 1  # 20 Hz from T+121 to T+141 inclusive
    every = 121 * 10**9 + np.arange(n) * 50_000_000
    for ns in topics.COUPLED_NAMESPACES:
        for key in ("attitude", "angular_velocity", "angular_momentum", "boom_modes", "energy", "magnetometer",
                    "coning_true", "coning_measured"):
            stamps = np.array([stamp_ns(b) for b in probe.raw[topics.ns_topics(ns)[key]]])
            np.testing.assert_array_equal(stamps, every, err_msg=f"/{ns} {key}")
        assert len(probe.raw[topics.profile_topic(ns)]) == 40  # one profile per 0.5 s step
        assert not probe.raw.get(topics.ns_topics(ns)["tether_force"])
    for topic in topics.tether_topics().values():
        np.testing.assert_array_equal([stamp_ns(b) for b in probe.raw[topic]], every, err_msg=topic)
    prof = probe.messages(topics.profile_topic("forward"))[0]
    assert list(prof.joint_names) == ["force.x", "force.y", "force.z", "spool.momentum"]
    assert len(prof.points) == 101 and prof.points[-1].time_from_start.nanosec == 500_000_000


def test_graph_agrees_with_the_monolithic_core(baseline):
    """Over the separation spike (2000 N), the thrust phase and the shut-off: the split run follows the
    one-ODE-system run. Bounds: 30x the differences measured at graph.step = 0.5 s (tension RMS 3.6e-5 N,
    aft attitude 3.5e-7 rad, forward 6.1e-5 rad); the coning angles themselves are ~3.5 and ~7 deg."""
    sc, _, probe = baseline
    d = compare_with_core(probe, sc)
    assert d["tension_rms_diff_N"] < 1e-3
    assert d["aft_attitude_max_diff_rad"] < 1e-5
    assert d["forward_attitude_max_diff_rad"] < 2e-3
    assert abs(d["aft_coning_end_deg_diff"]) < 1e-3
    assert abs(d["forward_deviation_end_deg_diff"]) < 1e-2


def test_same_scenario_twice_gives_identical_payloads(baseline):
    _, _, probe = baseline
    _, _, again = _run()
    assert set(probe.raw) == set(again.raw)
    for topic in probe.raw:
        assert probe.raw[topic] == again.raw[topic], topic


def test_shorter_step_agrees_too():
    """graph.step = 0.25 s over 10 s: the same agreement (the scheme does not need the default step)."""
    sc, _, probe = _run(**{"flight.end": "131", "graph.step": "0.25"})
    d = compare_with_core(probe, sc)
    assert d["tension_rms_diff_N"] < 1e-3 and d["aft_attitude_max_diff_rad"] < 1e-5
    assert len(probe.raw[topics.profile_topic("aft")]) == 40


@pytest.mark.timeout(300)  # the failure this guards against is a run that never ends
def test_a_flight_that_is_not_a_whole_number_of_steps_ends_with_its_last_step_cut():
    """T+121..123.2 s in 0.5 s steps: the last step is T+123.0..123.2 s (the default flight's is T+799.8..800 s:
    T+170.8 s plus 0.5 s steps). Every node does that step's work at flight.end, not only on the step grid:
    the samples reach T+123.2 s in both namespaces, and the split run still follows the monolithic core."""
    sc, res, probe = _run(**{"flight.end": "123.2"})
    every = 121 * 10**9 + np.arange(45) * 50_000_000  # 20 Hz from T+121 to T+123.2 inclusive
    for ns in topics.COUPLED_NAMESPACES:
        for key in ("attitude", "angular_momentum", "magnetometer", "coning_true", "coning_measured"):
            stamps = np.array([stamp_ns(b) for b in probe.raw[topics.ns_topics(ns)[key]]])
            np.testing.assert_array_equal(stamps, every, err_msg=f"/{ns} {key}")
        last = probe.messages(topics.profile_topic(ns))[-1]
        assert len(probe.raw[topics.profile_topic(ns)]) == 5 and last.points[-1].time_from_start.nanosec == 200_000_000
    d = compare_with_core(probe, sc)
    assert d["tension_rms_diff_N"] < 1e-3 and d["aft_attitude_max_diff_rad"] < 1e-5


def test_single_payload_nodes_refuse_the_coupled_scenario_and_back():
    import rclpy
    from rclpy.context import Context

    from oedipus_ros.nodes.coupled_tether_node import CoupledTetherNode
    from oedipus_ros.nodes.tether_node import TetherNode
    from oedipus_ros.errors import ParameterError
    from oedipus_ros.graph.mission import scenario_parameters

    ctx = Context()
    rclpy.init(context=ctx)
    try:
        probe = rclpy.create_node("refusal_probe", context=ctx)
        # the exception infos keep the refused nodes referenced (their tracebacks hold the frames):
        # only an explicit destruction removes their writers from the graph
        with pytest.raises(ParameterError, match="coupled_tether_node") as refused_single:
            TetherNode(context=ctx, namespace="/aft",
                       parameter_overrides=scenario_parameters(load_scenario("coupled_flight")))
        with pytest.raises(ParameterError, match="coupled.enabled") as refused_coupled:
            CoupledTetherNode(context=ctx, namespace="/tether",
                              parameter_overrides=scenario_parameters(load_scenario("aft_tether")))
        # A refused node leaves no latched announcement behind, which a later run on the domain
        # would take for a second node of that name. The graph cache of the probe's own participant
        # is updated locally; the deadline only bounds a failure.
        deadline = time.monotonic() + 30
        while probe.count_publishers(topics.PARTICIPANTS) and time.monotonic() < deadline:
            time.sleep(0.05)
        assert probe.count_publishers(topics.PARTICIPANTS) == 0, (refused_single, refused_coupled)
        assert "tether_node" not in probe.get_node_names()
    finally:
        rclpy.shutdown(context=ctx)


def test_a_failing_coupled_tether_node_ends_the_run_naming_it(monkeypatch):
    """Reliability rules hold for the coupled tether node: its failure is announced as an aborted
    phase, every node stops, the run fails naming the node and the step."""
    from oedipus_ros.coupled import exchange
    from oedipus_ros.errors import IntegrationError

    calls = []
    orig = exchange.LinePredictor.advance

    def failing(self, t1, *a, **k):  # noqa: ANN001
        calls.append(t1)
        if len(calls) == 4:  # the 4th step, T+122.5 .. 123 s
            raise IntegrationError("step size underflow (injected)", time=1.5)
        return orig(self, t1, *a, **k)

    monkeypatch.setattr(exchange.LinePredictor, "advance", failing)
    sc = load_scenario("coupled_flight", overrides=SHORT)
    res = run_mission(sc)
    assert not res.ok
    assert res.failure.startswith("tether_node: line integration failed at flight time T+122.500 s"), res.failure
    assert "injected" in res.failure


# --- /tether/energy_budget: the coupled system's energy bookkeeping ------------------------------------------------


def _balances(names: list[str], v: np.ndarray) -> dict[str, np.ndarray]:
    """Residuals (J) of the per-body and whole-system balances (gravity off), from the topic's values."""
    e = {n: v[:, i] for i, n in enumerate(names)}
    aft = e["aft_translational"] + e["aft_rotational"] + e["aft_vibrational"]
    fwd = e["forward_translational"] + e["forward_rotational"] + e["forward_vibrational"] + e["spool"]
    return {
        "aft": e["attach_power_aft"] - (aft - aft[0]) - e["boom_dissipation_aft"],
        "forward": (e["attach_power_forward"] + e["spool_pull_work"] + e["thrust_work"] - (fwd - fwd[0])
                    - e["boom_dissipation_forward"] - e["brake_work"]),
        "system": (e["total_mechanical"] - e["total_mechanical"][0]) - (e["thrust_work"] - e["brake_work"]
                   - e["boom_dissipation_aft"] - e["boom_dissipation_forward"] - e["tether_damping"]),
    }


def test_energy_topic_equals_the_core_bookkeeping(baseline):
    """/tether/energy_budget at every lock-step boundary (T+121 .. T+141: the spike, thrust, shut-off) against the
    monolithic core run at the same times: every term (stored energies, the state's work integrals, the
    attachment-work integrals from the core's own dense output), and the topic's total against the core's
    own energy function (CoupledTrajectory.energy, an independent implementation)."""
    from coupled_probe import core_energy, energy_series
    from oedipus_ros.coupled.energy_massless import TERMS

    sc, _, probe = baseline
    t, names, v, _ = energy_series(probe)
    assert v[-1, names.index("thrust_work")] > 100 and v[-1, names.index("tether_damping")] > 0.1  # not all zero
    assert names == list(TERMS)
    np.testing.assert_array_equal(t, 121 * 10**9 + np.arange(41) * 500_000_000)
    ref, core_total = core_energy(sc, t)
    scale = np.max(np.abs(ref), axis=0) + 1e-3
    rel = np.max(np.abs(v - ref), axis=0) / scale
    # measured at graph.step 0.5 s: <= 6e-8 of each term's range, except the aft booms' vibrational energy
    # (~1e-3 J, 5e-6) and dissipation (3e-6): the graph/core attitude difference; bound 1e-4
    worst = {n: float(r) for n, r in zip(names, rel) if r > 1e-4}
    assert not worst, worst
    np.testing.assert_allclose(v[:, names.index("total_mechanical")], core_total, rtol=0, atol=1e-6 * core_total.max())


def test_energy_balance_closes_on_the_topic():
    """Gravity off (the balances are exact in the model then): from the topic alone, the work through the
    aft attachment equals the aft payload's energy change plus its boom dissipation, the forward one's
    (with the spool pull and thrust in, brake out) likewise, and the whole system's change equals thrust
    minus brake, boom and line losses; the published rates close the same way at every sample."""
    from coupled_probe import energy_series

    _, _, probe = _run(**{"flight.end": "131", "gravity.mode": "none"})
    t, names, v, r = energy_series(probe)
    assert len(t) == 21
    res = _balances(names, v)
    ref = np.abs(v[:, names.index("thrust_work")]).max()  # ~620 J by T+131
    for body, x in res.items():
        assert np.abs(x).max() < 1e-7 * ref, (body, np.abs(x).max())
    e = {n: r[:, i] for i, n in enumerate(names)}
    stored = sum(e[n] for n in ("aft_translational", "forward_translational", "aft_rotational", "aft_vibrational",
                                "forward_rotational", "forward_vibrational", "spool", "tether_elastic"))
    flows = e["thrust_work"] - e["brake_work"] - e["boom_dissipation_aft"] - e["boom_dissipation_forward"] \
        - e["tether_damping"]
    np.testing.assert_allclose(stored, e["total_mechanical"], rtol=0, atol=1e-6 * np.abs(e["total_mechanical"]).max())
    # the first sample is the separation spike's start (2 kW of line damping); the rest: 1e-6 of the thrust power
    np.testing.assert_allclose(stored[1:], flows[1:], rtol=0, atol=1e-6 * np.abs(e["thrust_work"]).max())


# --- the coupled graph's CDR layouts (oedipus_ros/cdr.py) against a typed publish on the wire -----------------------


def test_trajectory_and_joint_state_layouts_are_the_typed_bytes_on_the_wire():
    """TrajectoryLayout (the force profiles) and JointStateEffortLayout (spool, energy budget): published
    typed and packed on the same topic and received raw, byte for byte equal; frame and joint names of every
    length modulo 8, 0, 1 and many points, random values; and the parsers read back what was packed."""
    import time

    import rclpy
    from builtin_interfaces.msg import Duration, Time
    from rclpy.context import Context
    from rclpy.experimental.events_executor import EventsExecutor
    from rclpy.signals import SignalHandlerOptions
    from sensor_msgs.msg import JointState
    from std_msgs.msg import Header
    from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

    from oedipus_ros import cdr
    from rclpy.qos import DurabilityPolicy, QoSProfile


    rng = np.random.default_rng(7)
    ctx = Context()
    rclpy.init(context=ctx, signal_handler_options=SignalHandlerOptions.NO)
    node = rclpy.create_node("cdr_coupled_probe", context=ctx)
    ex = EventsExecutor(context=ctx)
    ex.add_node(node)
    got: dict[type, list] = {JointTrajectory: [], JointState: []}
    pubs = {}
    try:
        for cls in got:
            topic = f"/cdr_coupled_{cls.__name__.lower()}"
            # CDR leaves padding bytes unspecified: with a volatile writer Fast DDS reuses its payload
            # buffers and rclpy's typed serialization keeps an earlier sample's padding (seen here: b'C'
            # in a padding byte), so the byte comparison uses a transient-local writer, whose kept
            # samples each have a buffer of their own (zero-filled), as the graph's writers had before.
            kept = QoSProfile(depth=5000, durability=DurabilityPolicy.TRANSIENT_LOCAL)  # more than the test sends
            pubs[cls] = node.create_publisher(cls, topic, kept)
            node.create_subscription(cls, topic, got[cls].append, kept, raw=True)
        deadline = time.monotonic() + 60  # generous: DDS matching under load
        while any(p.get_subscription_count() < 1 for p in pubs.values()) and time.monotonic() < deadline:
            ex.spin_once(timeout_sec=0.05)

        def send(cls, typed, packed) -> tuple[bytes, bytes]:  # noqa: ANN001
            got[cls].clear()
            pubs[cls].publish(typed)
            pubs[cls].publish(packed)
            end = time.monotonic() + 60  # generous: DDS matching under load
            while len(got[cls]) < 2 and time.monotonic() < end:
                ex.spin_once(timeout_sec=0.05)
            assert len(got[cls]) == 2
            return got[cls][0], got[cls][1]

        for frame in ("", "a", "ab", "abc", "inertial", "forward/body", "x" * 13, "x" * 14):
            t = int(rng.integers(0, 10**12))
            head = Header(stamp=Time(sec=t // 10**9, nanosec=t % 10**9), frame_id=frame)
            for names in (["force.x", "force.y", "force.z"], ["force.x", "force.y", "force.z", "spool.momentum"],
                          ["a"], ["abcde", "xy", "q"]):
                for k in (0, 1, 2, 101):
                    rel = np.sort(rng.integers(0, 3 * 10**9, k)).tolist()
                    pos = rng.normal(size=(k, len(names))).tolist()
                    typed = JointTrajectory(header=head, joint_names=names, points=[
                        JointTrajectoryPoint(positions=p, time_from_start=Duration(sec=r // 10**9, nanosec=r % 10**9))
                        for r, p in zip(rel, pos)])
                    packed = cdr.TrajectoryLayout(frame, names).pack(t, rel, pos)
                    a, b = send(JointTrajectory, typed, packed)
                    assert a == b, (frame, names, k)
                    t2, rel2, pos2 = cdr.unpack_trajectory(b)
                    assert t2 == t and rel2.tolist() == rel and (pos2.tolist() == pos if k else True)
                for n_p, n_v, n_e in ((1, 1, 1), (len(names), len(names), 0), (2, 0, 3)):
                    vals = [rng.normal(size=n).tolist() for n in (n_p, n_v, n_e)]
                    typed = JointState(header=head, name=names, position=vals[0], velocity=vals[1], effort=vals[2])
                    packed = cdr.JointStateEffortLayout(frame, names, n_p, n_v, n_e).pack(t, *vals)
                    a, b = send(JointState, typed, packed)
                    assert a == b, (frame, names, n_p, n_v, n_e)
                    t2, *back = cdr.unpack_joint_state(b)
                    assert t2 == t and [list(x) for x in back] == vals
    finally:
        ex.shutdown()
        node.destroy_node()
        rclpy.shutdown(context=ctx)


def test_compiled_driven_payload_agrees_with_scipy_dop853():
    """The payload nodes' compiled DOP853 loop (stepping/dop853.py) against scipy's solve_ivp DOP853
    on the same driven equations (the aft and forward payloads over the first 10 s: separation spike,
    thrust): the same method, so the two differ only by their (different) step sequences, within the
    tolerance: <= 1000 rtol in every state component after 10 s (measured: 6e-6 at the coupled rtol
    1e-8, below 1e-6 at 1e-9; the largest components, the spin rates, are ~4.5 rad/s)."""
    from oedipus_ros.coupled.exchange import DrivenPayload, LinePredictor
    from oedipus_ros.scenario.coupled_build import build_coupled_simulation

    cs = build_coupled_simulation(load_scenario("coupled_flight"))
    s = cs.factory(cs.config)
    m, o = s.model, cs.options
    pred = LinePredictor(m, s.y0, s.mode0, options=o)
    drv = {c: [DrivenPayload(m, w, s.y0[sl], rtol=o.rtol, atol=o.atol, compiled=c)
               for w, sl in (("aft", m.aft_slice), ("forward", m.forward_slice))] for c in (True, False)}
    t = 0.0
    for _ in range(20):
        t1 = t + 0.5
        ls = pred.advance(t1, drv[False][0].y, drv[False][1].y, profile_t=np.linspace(t, t1, 101),
                          sample_t=np.linspace(t, t1, 11)[1:])
        for c in (True, False):
            for d, prof in zip(drv[c], (ls.aft, ls.forward)):
                d.step(prof, np.linspace(t, t1, 11)[1:])
        t = t1
    for a, b in zip(drv[True], drv[False]):
        assert a.t == b.t == t
        np.testing.assert_allclose(a.y, b.y, rtol=0, atol=1000 * o.rtol)
        assert np.abs(a.y - b.y).max() > 0  # two different integrations, not the same code path


def test_compiled_not_a_knot_spline_is_scipys():
    """The payload nodes' compiled spline construction (exchange.not_a_knot_coefficients) against
    scipy's CubicSpline(bc_type="not-a-knot"): random non-uniform knots and values, and a uniform 200 Hz
    grid with a 2 kN-scale column; coefficients equal to rounding."""
    from scipy.interpolate import CubicSpline

    from oedipus_ros.coupled.exchange import not_a_knot_coefficients

    rng = np.random.default_rng(3)
    for k in (4, 5, 6, 11, 101):
        x = np.cumsum(rng.uniform(0.5, 1.5, k))
        y = rng.normal(size=(k, 4))
        ref = CubicSpline(x, y, bc_type="not-a-knot").c
        np.testing.assert_allclose(not_a_knot_coefficients(x, y), ref, rtol=0, atol=1e-13 * np.abs(ref).max())
    x = np.linspace(3.0, 3.5, 101)
    y = np.column_stack([np.sin(4.4 * x), 2000 * np.cos(4.4 * x), x**3, np.exp(x)])
    ref = CubicSpline(x, y, bc_type="not-a-knot").c
    np.testing.assert_allclose(not_a_knot_coefficients(x, y), ref, rtol=0, atol=1e-10 * np.abs(ref).max())


@pytest.mark.parametrize("forward_modes", ["0", "2"])
def test_compiled_energy_book_is_the_numpy_bookkeeping(forward_modes):
    """The tether node's compiled stored terms (energy_massless.EnergyBook) against the numpy
    stored_energies (built on the payload Trajectory's own energy), on 10 s of the core run (spike,
    thrust; arc gravity), with a rigid and a flexible forward payload: equal to rounding."""
    from oedipus_ros.coupled import energy_massless as em
    from oedipus_ros.coupled.system import simulate_coupled
    from oedipus_ros.scenario.coupled_build import build_coupled_simulation

    cs = build_coupled_simulation(load_scenario("coupled_flight", overrides={"coupled.forward_n_modes": forward_modes}))
    s = cs.factory(cs.config)
    m = s.model
    tr = simulate_coupled(m, s.y0, s.mode0, t_end=10.0, sample_dt=0.5, options=cs.options)
    ref = em.stored_energies(m, tr.t, tr.y, tr.modes)
    got = em.EnergyBook(m).stored(tr.t, tr.y, tr.modes)
    assert np.all(np.abs(ref[:, [0, 2, 4, 6, 10]]) > 0)  # translational, rotational, spool, total: not zero
    np.testing.assert_allclose(got, ref, rtol=1e-12, atol=1e-12 * np.abs(ref).max())
