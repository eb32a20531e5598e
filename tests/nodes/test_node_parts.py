"""Each node builds only its part of the scenario (in-process nodes, one rclpy context).

The core's constructors a node must not need are replaced by ones that fail the test: the tether
node never assembles a payload model, the magnetometer and flight-sequence nodes no model at all,
the payload node no tether profile, the coning node of a coupled run no coupled model.
"""

from __future__ import annotations

import importlib

import pytest
import rclpy
from rclpy.context import Context

from oedipus_ros.graph.mission import scenario_parameters
from oedipus_ros.nodes.coning_node import ConingNode
from oedipus_ros.nodes.flight_sequence_node import FlightSequenceNode
from oedipus_ros.nodes.magnetometer_node import MagnetometerNode
from oedipus_ros.nodes.payload_node import PayloadNode
from oedipus_ros.nodes.tether_node import TetherNode
from oedipus_ros.nodes.visualization_node import VisualizationNode
from oedipus_ros.scenario import build, load_scenario

#: what each constructor builds, as (module, name) of the core's constructor the scenario builders call
PAYLOAD_MODEL = ("oedipus_ros.scenario.build", "build_model")
PAYLOAD_STATE = ("oedipus_ros.scenario.build", "initial_state")
TETHER_PROFILE = ("oedipus_ros.scenario.build", "TetherProfile")
COUPLED_PAYLOADS = ("oedipus_ros.scenario.coupled_build", "build_model")
COUPLED_MODEL = ("oedipus_ros.scenario.coupled_build", "build_coupled")
COUPLED_STATE = ("oedipus_ros.scenario.coupled_build", "initial_coupled_state")
SINGLE = (PAYLOAD_MODEL, PAYLOAD_STATE, TETHER_PROFILE)
COUPLED = (COUPLED_PAYLOADS, COUPLED_MODEL, COUPLED_STATE)

CASES = [
    ("aft_tether", TetherNode, "/aft", {PAYLOAD_MODEL, PAYLOAD_STATE}),
    ("aft_tether", PayloadNode, "/aft", {TETHER_PROFILE}),
    ("aft_tether", ConingNode, "/aft", {PAYLOAD_STATE, TETHER_PROFILE}),
    ("aft_tether", VisualizationNode, "/aft", {PAYLOAD_STATE, TETHER_PROFILE}),
    ("aft_tether", MagnetometerNode, "/aft", set(SINGLE)),
    ("aft_tether", FlightSequenceNode, "/aft", set(SINGLE)),
    ("coupled_flight", ConingNode, "/aft", {COUPLED_MODEL, COUPLED_STATE}),
    ("coupled_flight", ConingNode, "/forward", {COUPLED_MODEL, COUPLED_STATE}),
    ("coupled_flight", MagnetometerNode, "/forward", set(COUPLED)),
    ("coupled_flight", FlightSequenceNode, "/flight", set(COUPLED)),
]


@pytest.fixture(scope="module")
def context():
    """One context for the module's nodes (each test destroys what it builds; a refused node is
    destroyed by its own constructor, so no announcement outlives a test)."""
    ctx = Context()
    rclpy.init(context=ctx)
    yield ctx
    rclpy.shutdown(context=ctx)


@pytest.mark.parametrize(("scenario", "cls", "namespace", "forbidden"), CASES,
                         ids=[f"{s}-{c.__name__}-{ns.strip('/')}" for s, c, ns, _ in CASES])
def test_a_node_builds_only_its_part(monkeypatch, context, scenario, cls, namespace, forbidden):
    params = scenario_parameters(load_scenario(scenario))
    for module, name in forbidden:
        def refuse(*_a, _what=f"{module}.{name}", **_k):  # noqa: ANN002, ANN003, ANN202
            raise AssertionError(f"{cls.__name__} built {_what}, which is not its part")
        monkeypatch.setattr(importlib.import_module(module), name, refuse)
    node = cls(context=context, namespace=namespace, parameter_overrides=params)
    node.destroy_node()


def test_the_coning_node_takes_the_payload_inertia_of_the_whole_build(monkeypatch, context):
    """Its part (the payload model alone) has the coefficients of :func:`build`'s model: the coning
    fit's prior is unchanged."""
    from oedipus_ros.nodes import coning_node

    priors = []
    spin_prior = coning_node.SpinPrior

    def recording(**kwargs):  # noqa: ANN003, ANN202
        priors.append(kwargs)
        return spin_prior(**kwargs)

    sc = load_scenario("aft_tether")
    monkeypatch.setattr(coning_node, "SpinPrior", recording)
    node = ConingNode(context=context, namespace="/aft", parameter_overrides=scenario_parameters(sc))
    node.destroy_node()
    I0 = build(sc).model.coefficients.I0
    assert [p["inertia_ratio"] for p in priors] == [float(I0[2, 2] / (0.5 * (I0[0, 0] + I0[1, 1])))]


def test_a_part_the_core_rejects_is_one_line_naming_the_file(context, tmp_path):
    """The tether node's part (an unreadable tether.history_csv) fails as today: a ParameterError."""
    from oedipus_ros.errors import ParameterError

    from rclpy.parameter import Parameter

    # the scenario loader refuses the file itself; here the node is handed it as a parameter
    params = [p for p in scenario_parameters(load_scenario("aft_tether")) if p.name != "tether.history_csv"]
    params.append(Parameter("tether.history_csv", value=str(tmp_path / "missing.csv")))
    with pytest.raises(ParameterError, match="tether.history_csv") as info:
        TetherNode(context=context, namespace="/aft", parameter_overrides=params)
    assert "\n" not in str(info.value)
