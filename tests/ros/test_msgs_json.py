"""Every topic the nodes publish is documented in msgs_json/ and its messages validate."""

from __future__ import annotations

import json
from pathlib import Path

import jsonschema
import pytest
import rclpy
from rclpy.context import Context
from rclpy.serialization import deserialize_message

from graph_probe import TYPES, probe_factory
from oedipus_ros.graph.mission import node_classes, run_mission, scenario_parameters
from oedipus_ros.ros import topics
from oedipus_ros.scenario import load_scenario

SCHEMAS = Path(__file__).resolve().parents[2] / "msgs_json" / "topics"
NS = "aft"
IGNORED = {"/rosout", "/parameter_events"}


def _schemas() -> dict[str, dict]:
    return {p.stem: json.loads(p.read_text()) for p in sorted(SCHEMAS.glob("*.json"))}


def _topic(schema: dict, node: str = "") -> str:
    return schema["x-ros-topic"].replace("{ns}", NS).replace("{node}", node)


def _type_name(cls: type) -> str:
    return f"{cls.__module__.split('.')[0]}/msg/{cls.__name__}"


def _to_dict(msg) -> object:
    if hasattr(msg, "get_fields_and_field_types"):
        return {k: _to_dict(getattr(msg, k)) for k in msg.get_fields_and_field_types()}
    if isinstance(msg, (list, tuple)) or type(msg).__name__ in ("array", "ndarray"):
        return [_to_dict(x) for x in msg]
    if hasattr(msg, "item"):  # numpy scalar
        return msg.item()
    return msg


def _substitute(schema: object) -> object:
    if isinstance(schema, dict):
        return {k: _substitute(v) for k, v in schema.items()}
    if isinstance(schema, list):
        return [_substitute(v) for v in schema]
    if isinstance(schema, str):
        return schema.replace("{ns}", NS)
    return schema


def test_schemas_are_valid_json_schema():
    for name, s in _schemas().items():
        jsonschema.Draft202012Validator.check_schema(s)
        for key in ("x-ros-topic", "x-ros-type", "x-publisher", "x-qos", "description"):
            assert key in s, (name, key)


def test_every_published_topic_is_documented_with_its_type():
    sc = load_scenario("aft_tether")
    ctx = Context()
    rclpy.init(context=ctx)
    nodes = []
    try:
        for cls in node_classes(viz=True).values():
            nodes.append(cls(context=ctx, namespace="/" + NS, parameter_overrides=scenario_parameters(sc)))
        schemas = _schemas()
        documented = set()
        for node in nodes:
            for pub in node.publishers:
                if pub.topic_name in IGNORED:
                    continue
                match = [s for s in schemas.values() if _topic(s, node.get_name()) == pub.topic_name]
                assert match, f"{pub.topic_name} ({node.get_name()}) has no schema in msgs_json/topics"
                assert match[0]["x-ros-type"] == _type_name(pub.msg_type), pub.topic_name
                documented.add(match[0]["$id"])
        stale = {s["$id"] for s in schemas.values() if not s.get("x-coupled")} - documented
        assert not stale, f"schemas for topics nobody publishes: {stale}"
    finally:
        for n in nodes:
            n.destroy_node()
        rclpy.shutdown(context=ctx)


@pytest.fixture(scope="module")
def recorded():
    store: list = []
    sc = load_scenario("aft_tether", overrides={"flight.end": "136", "coning.window_s": "5"})
    assert run_mission(sc, extra_nodes=probe_factory(store)).ok
    return store[0].raw


def test_published_messages_validate(recorded):
    schemas = _schemas()
    by_topic = {_topic(s): s for s in schemas.values()}
    for key, raws in recorded.items():
        topic = topics.ns_topics(NS)[key]
        validator = jsonschema.Draft202012Validator(_substitute(by_topic[topic]))
        for raw in raws[:: max(1, len(raws) // 25)]:
            validator.validate(_to_dict(deserialize_message(raw, TYPES[key])))


def test_schema_fields_carry_units():
    def walk(node, path):
        if isinstance(node, dict):
            if node.get("type") == "number":
                assert "x-unit" in node, path
            for k, v in node.items():
                walk(v, f"{path}/{k}")
        elif isinstance(node, list):
            for i, v in enumerate(node):
                walk(v, f"{path}/{i}")

    for name, s in _schemas().items():
        walk(s, name)


def _coupled_nodes(ctx, sc):
    from oedipus_ros.graph.mission import coupled_nodes

    return [cls(context=ctx, namespace="/" + ns, parameter_overrides=scenario_parameters(sc))
            for ns, _name, cls in coupled_nodes()]


def test_every_coupled_topic_is_documented_with_its_type():
    """The coupled graph (coupled_flight: /aft, /forward, /tether, /flight at once): every topic its
    nodes publish has a schema with its type, and every coupled-only schema is published."""
    sc = load_scenario("coupled_flight", overrides={"flight.separation_start": "121", "flight.end": "125"})
    ctx = Context()
    rclpy.init(context=ctx)
    nodes = []
    try:
        nodes = _coupled_nodes(ctx, sc)
        schemas = _schemas()
        documented = set()
        for node in nodes:
            ns = node.get_namespace().strip("/")
            for pub in node.publishers:
                if pub.topic_name in IGNORED:
                    continue
                match = [s for s in schemas.values() for n in (ns, *topics.COUPLED_NAMESPACES)
                         if s["x-ros-topic"].replace("{ns}", n).replace("{node}", node.get_name()) == pub.topic_name]
                assert match, f"{pub.topic_name} ({node.get_name()}) has no schema in msgs_json/topics"
                assert match[0]["x-ros-type"] == _type_name(pub.msg_type), pub.topic_name
                documented.add(match[0]["$id"])
        assert ns_topic_not_published(nodes, "tether_force")
        missing = {s["$id"] for s in schemas.values() if s.get("x-coupled")} - documented
        assert not missing, f"coupled schemas nobody publishes: {missing}"
    finally:
        for n in nodes:
            n.destroy_node()
        rclpy.shutdown(context=ctx)


def ns_topic_not_published(nodes, key: str) -> bool:
    """The coupled graph hands force profiles, not the single-payload held force."""
    names = {pub.topic_name for n in nodes for pub in n.publishers}
    return not any(topics.ns_topics(ns)[key] in names for ns in topics.COUPLED_NAMESPACES)


def test_coupled_messages_validate():
    from coupled_probe import coupled_probe_factory

    store: list = []
    sc = load_scenario("coupled_flight", overrides={"flight.separation_start": "121", "flight.end": "124",
                                                    "coning.window_s": "2"})
    assert run_mission(sc, extra_nodes=coupled_probe_factory(store)).ok
    probe = store[0]
    schemas = _schemas()
    checked = set()
    for topic, raws in probe.raw.items():
        ns = topic.strip("/").split("/")[0]
        match = [s for s in schemas.values() if s["x-ros-topic"].replace("{ns}", ns) == topic]
        assert match, topic
        schema = json.loads(json.dumps(match[0]).replace("{ns}", ns))
        validator = jsonschema.Draft202012Validator(schema)
        for raw in raws[:: max(1, len(raws) // 10)]:
            validator.validate(_to_dict(deserialize_message(raw, probe.types[topic])))
        checked.add(match[0]["$id"])
    assert {s["$id"] for s in schemas.values() if s.get("x-coupled")} <= checked
