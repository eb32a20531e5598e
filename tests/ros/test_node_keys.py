"""Each node declares the scenario keys it uses (its ``SCENARIO_KEYS`` table plus the shared keys), and
a dump of its parameters, read through the parameter services, loads back with ``--params-file``.

Which keys a node uses is measured, not assumed: a short flight of the whole graph (single-payload and
coupled, with the recorder and the visualization) runs with each node's scenario wrapped in a recorder of
every key read, at construction and in every callback. A key read but missing from the node's table
fails the test.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path
import signal

import pytest
import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter_client import AsyncParameterClient

from oedipus_ros.graph.mission import run_mission, scenario_parameters
from oedipus_ros.nodes.payload_node import PayloadNode
from oedipus_ros.nodes.tether_node import TetherNode
from oedipus_ros.ros import common
from oedipus_ros.ros.domain import acquire_domain
from oedipus_ros.ros.params import dump_yaml, read_parameters, SHARED_KEYS
from oedipus_ros.scenario import load_scenario
from oedipus_ros.scenario.sections import SECTIONS

from reliability_helpers import child_env, node_cmd, Proc

GOLDEN = Path(__file__).resolve().parent / "golden"


class _ReadSection:
    """A scenario section that records each key read (``<section>.<key>``)."""

    def __init__(self, real: object, section: str, log: set[str]) -> None:
        self._real, self._section, self._log = real, section, log

    def __getattr__(self, name: str) -> object:
        if name in {f.name for f in dataclasses.fields(self._real)}:  # type: ignore[arg-type]
            self._log.add(f"{self._section}.{name}")
            return getattr(self._real, name)
        attr = getattr(type(self._real), name)
        if isinstance(attr, property):
            return attr.fget(self)
        return attr.__get__(self) if callable(attr) else attr


class _ReadScenario:
    """A scenario that records each key read, also through its properties and methods
    (``duration``, ``to_flat``: they read the keys through this wrapper)."""

    def __init__(self, real: object, log: set[str]) -> None:
        self._real, self._log = real, log

    def __getattr__(self, name: str) -> object:
        if name in SECTIONS:
            return _ReadSection(getattr(self._real, name), name, self._log)
        attr = getattr(type(self._real), name, None)
        if isinstance(attr, property):
            return attr.fget(self)
        if callable(attr):
            return attr.__get__(self)
        return getattr(self._real, name)  # source


def _keys_read(monkeypatch, scenario: str, **overrides: str) -> dict[tuple[str, type], tuple[set[str], set[str]]]:
    """(namespace/name, class) -> (keys read, scenario parameters declared) of every node of a short flight;
    each node's scenario is the whole scenario of the flight, also the keys it does not declare."""
    seen: dict[tuple[str, type], tuple[set[str], object]] = {}
    real = common.scenario_from_node
    sc = load_scenario(scenario, overrides={"viz.enabled": "true", **overrides})

    def recording(node, started):  # noqa: ANN001, ANN202
        log: set[str] = set()
        seen[(node.get_fully_qualified_name(), type(node))] = (log, node)
        whole = real(node, started)
        assert whole.to_flat() == sc.to_flat(), f"{node.get_fully_qualified_name()}: not the mission's scenario"
        return _ReadScenario(whole, log)

    monkeypatch.setattr(common, "scenario_from_node", recording)
    res = run_mission(sc, record=True)
    assert res.ok, res.failure
    out = {}
    for key, (log, node) in seen.items():
        declared = set(node.SCENARIO_KEYS.keys(coupled=sc.coupled.enabled))
        out[key] = (log, declared)
    return out


@pytest.mark.parametrize(("scenario", "overrides", "nodes"), [
    ("aft_tether", {"flight.end": "122"}, 7),
    ("coupled_flight", {"flight.separation_start": "121", "flight.end": "122", "coning.window_s": "1"}, 11),
], ids=["single", "coupled"])
def test_every_key_a_node_reads_is_in_its_table(monkeypatch, tmp_path, scenario, overrides, nodes):
    read = _keys_read(monkeypatch, scenario, **overrides, **{"record.path": str(tmp_path / "bag")})
    assert len(read) == nodes, sorted(read)
    for (name, cls), (log, declared) in sorted(read.items(), key=lambda kv: kv[0][0]):
        missing = log - declared
        assert not missing, f"{name} ({cls.__name__}) reads {sorted(missing)}, not in its SCENARIO_KEYS"
        assert set(SHARED_KEYS) <= declared, name


@pytest.fixture
def in_process_nodes():
    """The payload and tether nodes of aft_tether under /aft in one context, with a parameter client."""
    with acquire_domain(from_env=False) as lease:
        ctx = Context()
        rclpy.init(context=ctx, domain_id=lease.domain_id)
        params = scenario_parameters(load_scenario("aft_tether"))
        nodes = [PayloadNode(context=ctx, namespace="/aft", parameter_overrides=params),
                 TetherNode(context=ctx, namespace="/aft", parameter_overrides=params)]
        client = Node("param_client", context=ctx)
        ex = SingleThreadedExecutor(context=ctx)
        for n in (*nodes, client):
            ex.add_node(n)
        try:
            yield ex, client
        finally:
            ex.shutdown()
            for n in (*nodes, client):
                n.destroy_node()
            rclpy.shutdown(context=ctx)


def _list(ex, client, target: str) -> set[str]:  # noqa: ANN001
    remote = AsyncParameterClient(client, target)
    assert remote.wait_for_services(timeout_sec=60.0), target
    fut = remote.list_parameters()
    ex.spin_until_future_complete(fut, timeout_sec=60.0)
    return set(fut.result().result.names)


def test_param_list_shows_the_node_s_own_keys(in_process_nodes):
    """``ros2 param list /aft/payload_node``: the payload's keys and the shared ones, not the
    magnetometer's, the coning estimator's or the tether's; the tether node: no payload model."""
    ex, client = in_process_nodes
    payload = _list(ex, client, "/aft/payload_node")
    assert {"booms.EI", "payload.inertia", "initial.coning_deg", "integrator.rtol", "graph.step"} <= payload
    assert not [n for n in payload if n.startswith(("magnetometer.", "coning.", "record.", "viz."))], sorted(payload)
    assert "tether.tension" not in payload and "tether.attachment" in payload  # the torque arm is the payload's
    tether = _list(ex, client, "/aft/tether_node")
    assert {"tether.tension", "tether.phi0_deg", "flight.separation_end", "graph.step"} <= tether
    assert not [n for n in tether if n.startswith(("booms.", "payload.inertia", "magnetometer.", "integrator."))]


@pytest.mark.parametrize("node", ["payload_node", "tether_node"])
def test_a_dump_matches_the_golden_file(in_process_nodes, node):
    """Regression test: the dump of the node's parameters (aft_tether under /aft) equals the committed
    golden file, which is what ``ros2 param dump /aft/<node>`` prints for it. No value is null."""
    ex, client = in_process_nodes
    text = dump_yaml(f"/aft/{node}", read_parameters(client, f"/aft/{node}", ex))
    assert "null" not in text
    golden = GOLDEN / f"{node}_dump.yaml"
    body = "".join(ln for ln in golden.read_text().splitlines(keepends=True) if not ln.startswith("#"))
    assert text == body, f"the dump of /aft/{node} differs from {golden} (regenerate it if the change is meant)"


@pytest.mark.parametrize("node", ["payload_node", "tether_node"])
def test_a_dump_loads_back_into_a_node_process(node):
    """The golden dump as the only ``--params-file`` of a node process under /aft: it starts (no
    refusal), and its parameters, read through its services, are the dump's values."""
    import yaml

    golden = GOLDEN / f"{node}_dump.yaml"
    dumped = yaml.safe_load(golden.read_text())[f"/aft/{node}"]["ros__parameters"]
    cmd = node_cmd(node, ns="/aft")
    cmd[cmd.index("--params-file") + 1] = str(golden)
    proc = Proc(cmd, env=child_env())
    try:
        proc.wait_for("waiting for", timeout=120)
        ctx = Context()
        rclpy.init(context=ctx)
        try:
            client = Node("dump_reader", context=ctx)
            ex = SingleThreadedExecutor(context=ctx)
            ex.add_node(client)
            values = read_parameters(client, f"/aft/{node}", ex, timeout_s=60.0)
        finally:
            rclpy.shutdown(context=ctx)
        reread = yaml.safe_load(dump_yaml(f"/aft/{node}", values))[f"/aft/{node}"]["ros__parameters"]
        assert reread == dumped
        proc.p.send_signal(signal.SIGINT)
        assert proc.wait(timeout=60) == 0, proc.err[-2000:]
        assert "Traceback" not in proc.err, proc.err[-2000:]
    finally:
        proc.kill()
