"""Parameters are what they say: start-up keys read-only, static types, use_sim_time held, the pace live.

Checked with rclpy's parameter client (the services ``ros2 param`` uses), against nodes in one process.
"""

from __future__ import annotations

import pytest
import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.parameter_client import AsyncParameterClient

from oedipus_ros.graph.mission import scenario_parameters
from oedipus_ros.nodes.flight_sequence_node import FlightSequenceNode
from oedipus_ros.nodes.tether_node import TetherNode
from oedipus_ros.ros.domain import acquire_domain
from oedipus_ros.ros.params import check_ros_arguments, node_overrides
from oedipus_ros.scenario import load_scenario

ARGS = ["tether_node", "--ros-args", "-p", "tether.tension:=2", "-p", "flight.end:=130"]


@pytest.fixture
def nodes():
    with acquire_domain(from_env=False) as lease:
        ctx = Context()
        rclpy.init(context=ctx, domain_id=lease.domain_id, args=ARGS)
        params = scenario_parameters(load_scenario("aft_tether"))
        # the tether node as its process builds it: typed overrides from its --ros-args
        tether = TetherNode(context=ctx, namespace="/aft", parameter_overrides=node_overrides(ARGS, node="/aft/tether_node"))
        flight = FlightSequenceNode(context=ctx, namespace="/aft", parameter_overrides=params)
        client = Node("param_client", context=ctx)
        ex = SingleThreadedExecutor(context=ctx)
        for n in (tether, flight, client):
            ex.add_node(n)
        try:
            yield ex, client, tether, flight
        finally:
            ex.shutdown()
            for n in (tether, flight, client):
                n.destroy_node()
            rclpy.shutdown(context=ctx)


def _set(ex, client, node: str, *params: Parameter):  # noqa: ANN001, ANN202
    c = AsyncParameterClient(client, node)
    assert c.wait_for_services(timeout_sec=60.0), node
    fut = c.set_parameters(list(params))
    ex.spin_until_future_complete(fut, timeout_sec=60.0)
    return fut.result().results


def test_start_up_keys_are_read_only_and_typed(nodes):
    ex, client, tether, _flight = nodes
    # an integer on the command line for a float key is a DOUBLE, not an INTEGER
    p = tether.get_parameter("tether.tension")
    assert p.type_ == Parameter.Type.DOUBLE and p.value == 2.0
    assert tether.get_parameter("flight.end").value == 130.0
    for value in (3.0, "abc"):
        (res,) = _set(ex, client, "/aft/tether_node", Parameter("tether.tension", value=value))
        assert not res.successful and "read-only" in res.reason, res.reason
    assert tether.get_parameter("tether.tension").value == 2.0
    (res,) = _set(ex, client, "/aft/tether_node", Parameter("use_sim_time", value=False))
    assert not res.successful and "flight clock" in res.reason, res.reason
    assert tether.get_parameter("use_sim_time").value is True


def test_the_pace_is_live_on_the_flight_node(nodes):
    ex, client, _tether, flight = nodes
    assert flight.get_parameter("use_sim_time").value is False  # it makes the clock from the wall clock
    (res,) = _set(ex, client, "/aft/flight_sequence_node", Parameter("graph.rate", value=2.5))
    assert res.successful, res.reason
    assert flight.rate == 2.5
    (res,) = _set(ex, client, "/aft/flight_sequence_node", Parameter("graph.rate", value=5000.0))
    assert not res.successful and flight.rate == 2.5  # outside the declared range
    (res,) = _set(ex, client, "/aft/flight_sequence_node", Parameter("graph.step", value=1.0))
    assert not res.successful and "read-only" in res.reason


def test_use_sim_time_false_is_refused_in_one_line(capsys):
    assert check_ros_arguments(["payload_node", "--ros-args", "-p", "use_sim_time:=false"], node="payload_node") == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "use_sim_time" in err and "flight clock" in err, err
