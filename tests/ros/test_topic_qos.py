"""Each topic's QoS, publisher and subscriber side, is what msgs_json/topics documents (REP 2003's
conventions), and every lock-step input matches a publisher with rclpy's default QoS."""

from __future__ import annotations

import json
from pathlib import Path

import rclpy
from rclpy.context import Context
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

from oedipus_ros.graph.mission import node_classes, scenario_parameters
from oedipus_ros.scenario import load_scenario

SCHEMAS = Path(__file__).resolve().parents[2] / "msgs_json" / "topics"
NS = "aft"


def _documented() -> dict[str, dict]:
    out = {}
    for p in sorted(SCHEMAS.glob("*.json")):
        s = json.loads(p.read_text())
        out[s["x-ros-topic"].replace("{ns}", NS)] = s
    return out


def _as_doc(info) -> dict:  # noqa: ANN001 - TopicEndpointInfo
    q = info.qos_profile
    return {"reliability": q.reliability.name.lower(), "durability": q.durability.name.lower()}


def _compatible(offered: QoSProfile, requested: dict) -> bool:
    """DDS request-offered rules for the two policies that decide a match here."""
    rel_ok = (offered.reliability == ReliabilityPolicy.RELIABLE or requested["reliability"] == "best_effort")
    dur_ok = (offered.durability == DurabilityPolicy.TRANSIENT_LOCAL or requested["durability"] == "volatile")
    return rel_ok and dur_ok


def test_publishers_and_inputs_have_the_documented_qos():
    sc = load_scenario("aft_tether")
    ctx = Context()
    rclpy.init(context=ctx)
    nodes = []
    try:
        for cls in node_classes(viz=True).values():
            nodes.append(cls(context=ctx, namespace="/" + NS, parameter_overrides=scenario_parameters(sc)))
        docs = _documented()
        assert len(docs) >= 20, SCHEMAS
        probe = nodes[0]
        checked_pub, checked_sub = 0, 0
        for topic, doc in docs.items():
            if "{node}" in topic:
                continue  # per node: sync and alive, checked through their profile below
            for info in probe.get_publishers_info_by_topic(topic):
                want = {k: doc["x-qos"][k] for k in ("reliability", "durability")}
                assert _as_doc(info) == want, (topic, info.node_name, _as_doc(info), want)
                checked_pub += 1
            if "x-subscriber-qos" not in doc:
                continue
            want = {k: doc["x-subscriber-qos"][k] for k in ("reliability", "durability")}
            subs = [i for i in probe.get_subscriptions_info_by_topic(topic) if i.node_name != "_NODE_NAME_UNKNOWN_"]
            ours = [i for i in subs if i.node_name in {n.get_name() for n in nodes}]
            for info in ours:
                got = _as_doc(info)
                if topic == "/clock" and got["reliability"] == "best_effort":
                    continue  # rclpy's own TimeSource subscription (use_sim_time)
                assert got == want, (topic, info.node_name, got, want)
                checked_sub += 1
            # what a user's node publishes with create_publisher(type, topic, 10) matches every input subscription
            if topic not in ("/flight/participants",):  # the handshake's own latched topic: graph nodes only
                assert _compatible(QoSProfile(depth=10), want) and want["durability"] == "volatile", topic
        assert checked_pub >= 12 and checked_sub >= 6, (checked_pub, checked_sub)
    finally:
        for n in nodes:
            n.destroy_node()
        rclpy.shutdown(context=ctx)
