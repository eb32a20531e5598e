"""The node graph: determinism, executor independence, no loss, parameter errors.

Each test runs the real nodes in a fresh rclpy Context (in-process executor) on
its own ROS domain, with discovery limited to localhost (tests/conftest.py).
"""

from __future__ import annotations

import numpy as np
import pytest
from rclpy.serialization import deserialize_message

from graph_probe import TYPES, probe_factory
from oedipus_ros.graph.mission import run_mission
from oedipus_ros.scenario import load_scenario

SHORT = {"flight.end": "141", "coning.window_s": "5"}


def _run(executor: str = "events", **over: str):
    store: list = []
    sc = load_scenario("aft_tether", overrides={**SHORT, **over})
    # The probe is a lock-step participant: the run cannot end before it has every dense sample
    # (as a bystander it depended on the 0.3 s drain, which a loaded machine can outlast).
    from oedipus_ros.nodes.flight_sequence_node import DEFAULT_PARTICIPANTS

    participants = [*DEFAULT_PARTICIPANTS, *(["visualization_node"] if sc.viz.enabled else []), "probe"]
    res = run_mission(sc, executor=executor, extra_nodes=probe_factory(store, participant=True),
                      participants=participants)
    assert res.ok
    return res, dict(store[0].raw)


@pytest.fixture(scope="module")
def baseline():
    return _run()


def test_every_topic_carries_data_with_no_gaps(baseline):
    _, raw = baseline
    assert set(raw) == set(TYPES)
    att = [deserialize_message(b, TYPES["attitude"]) for b in raw["attitude"]]
    stamps = np.array([m.header.stamp.sec * 10**9 + m.header.stamp.nanosec for m in att])
    # 20 Hz from T+121 to T+141 inclusive: every sample, once, in order.
    np.testing.assert_array_equal(stamps, 121 * 10**9 + np.arange(401) * 50_000_000)
    assert len(raw["magnetometer"]) == 401 and len(raw["coning_true"]) == 401
    assert len(raw["tether_force"]) == 40  # one per 0.5 s step
    assert len(raw["coning_window"]) == 4  # 5 s windows in 20 s


@pytest.mark.timeout(300)  # the failure this guards against is a run that never ends
def test_a_flight_that_is_not_a_whole_number_of_steps_ends_with_its_last_step_cut():
    """T+121..123.2 s in 0.5 s steps: the last step, T+123.0..123.2 s, ends at flight.end, off the step grid;
    the magnetometer and coning nodes do its work there, and every sample up to T+123.2 s is out once."""
    _, raw = _run(**{"flight.end": "123.2"})
    every = 121 * 10**9 + np.arange(45) * 50_000_000
    for topic in ("attitude", "magnetometer", "coning_true", "coning_measured"):
        stamps = np.array([m.header.stamp.sec * 10**9 + m.header.stamp.nanosec
                           for m in (deserialize_message(b, TYPES[topic]) for b in raw[topic])])
        np.testing.assert_array_equal(stamps, every, err_msg=topic)
    assert len(raw["tether_force"]) == 5  # one per step, the cut one included


def test_same_scenario_twice_gives_identical_payloads(baseline):
    _, raw = baseline
    _, again = _run()
    for topic in TYPES:
        assert raw[topic] == again[topic], topic


@pytest.mark.parametrize("executor", ["single", "multi"])
def test_executor_choice_does_not_change_payloads(baseline, executor):
    _, raw = baseline
    _, other = _run(executor)
    for topic in TYPES:
        assert raw[topic] == other[topic], topic


def test_paced_run_gives_identical_payloads(baseline):
    _, raw = baseline
    res, paced = _run(**{"graph.rate": "40"})  # 20 s of flight at 40x real time
    assert res.wall_time_s > 0.45
    for topic in TYPES:
        assert raw[topic] == paced[topic], topic


def test_measured_deviation_tracks_truth(baseline):
    _, raw = baseline
    meas = np.array([[m.vector.x] for m in (deserialize_message(b, TYPES["coning_measured"]) for b in raw["coning_measured"])])
    true = np.array([[m.vector.x] for m in (deserialize_message(b, TYPES["coning_true"]) for b in raw["coning_true"])])
    # 5 nT noise and 2 nT LSB on a 53 uT field: ~1e-4 rad per sample.
    assert np.abs(meas - true).max() < 1e-3


def test_node_refuses_out_of_range_parameter():
    from rclpy.context import Context
    import rclpy
    from rclpy.parameter import Parameter

    from oedipus_ros.nodes.payload_node import PayloadNode
    from oedipus_ros.errors import ParameterError

    ctx = Context()
    rclpy.init(context=ctx)
    try:
        with pytest.raises(ParameterError, match="booms.n_modes"):
            PayloadNode(context=ctx, parameter_overrides=[Parameter("booms.n_modes", value=99)])
        with pytest.raises(ParameterError, match="graph.telemetry_rate_hz"):
            PayloadNode(context=ctx, parameter_overrides=[Parameter("graph.telemetry_rate_hz", value=3.0)])
    finally:
        rclpy.shutdown(context=ctx)
