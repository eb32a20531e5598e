"""A node's ``--params-file`` follows rcl's rules: several node sections, wildcards, rcl's order.

The rules (rcl_yaml_param_parser and rclpy's node parameters, Jazzy): every section of every file and
every ``-p`` rule is filed, in command-line order, under its node name (a ``-p`` without a prefix under
``/**``); a name seen again keeps its first place. The node applies the names that match its fully
qualified name in that order, a later one overriding an earlier one. A bare ``tether_node`` is
``/tether_node``; ``/*`` is one namespace level, ``/**`` any number. The project's checks (unknown
keys, "did you mean", ranges) apply to the merged result and name the file and section. The last test
runs a short graph of node processes from one file with a ``/**`` section and per-node sections.
"""

from __future__ import annotations

from pathlib import Path
import signal
import sys

import pytest
import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node

from oedipus_ros.ros.params import check_ros_arguments, node_fqn, parse_ros_arguments, read_parameters
from oedipus_ros.scenario import node_name_matches, ScenarioError, scenario_from_ros_arguments

from reliability_helpers import child_env, Proc

ROOT = Path(__file__).resolve().parents[2]


@pytest.mark.parametrize(("section", "node", "match"), [
    ("/**", "/tether_node", True),
    ("/**", "/aft/tether_node", True),
    ("tether_node", "/tether_node", True),
    ("tether_node", "/aft/tether_node", False),  # a bare name is the node in the root namespace
    ("/aft/tether_node", "/aft/tether_node", True),
    ("/aft/tether_node", "/forward/tether_node", False),
    ("/**/tether_node", "/aft/tether_node", True),
    ("/**/tether_node", "/tether_node", True),
    ("/**/tether_node", "/a/b/tether_node", True),
    ("/*/tether_node", "/aft/tether_node", True),
    ("/*/tether_node", "/tether_node", False),
    ("/*/tether_node", "/a/b/tether_node", False),
    ("/aft/*", "/aft/payload_node", True),
    ("/aft/*", "/forward/payload_node", False),
])
def test_sections_match_the_node_as_rclpy_matches_them(section, node, match):
    assert node_name_matches(section, node) is match


def _scenario(tmp_path, text: str, *args: str, node: str = "/tether_node"):
    p = tmp_path / "params.yaml"
    p.write_text(text)
    rules, remaps = parse_ros_arguments(["x", "--ros-args", "--params-file", str(p), *args])
    return scenario_from_ros_arguments(rules, node=node_fqn(remaps, node.rsplit("/", 1)[-1],
                                                            node.rsplit("/", 1)[0] or "/"))


SECTIONS = """\
/**:
  ros__parameters:
    tether: {tension: 1.0, theta_deg: 5.0}
tether_node:
  ros__parameters:
    tether: {tension: 2.0}
/**/payload_node:
  ros__parameters:
    booms: {n_modes: 2}
"""


def test_each_node_merges_the_sections_that_match_it(tmp_path):
    sc = _scenario(tmp_path, SECTIONS)  # /tether_node: /** then its own section
    assert (sc.tether.tension, sc.tether.theta_deg, sc.booms.n_modes) == (2.0, 5.0, 3)
    sc = _scenario(tmp_path, SECTIONS, node="/payload_node")
    assert (sc.tether.tension, sc.booms.n_modes) == (1.0, 2)
    sc = _scenario(tmp_path, SECTIONS, node="/aft/tether_node")  # 'tether_node' is /tether_node only
    assert sc.tether.tension == 1.0


def test_a_later_section_wins_and_a_name_keeps_its_first_place(tmp_path):
    """rcl's order, quirks included: a node section written before ``/**`` is overridden by it, and a
    ``-p`` (filed under ``/**``) does not override a node's own section that comes after ``/**``."""
    first = "tether_node:\n  ros__parameters: {tether: {tension: 2.0}}\n/**:\n  ros__parameters: {tether: {tension: 1.0}}\n"
    assert _scenario(tmp_path, first).tether.tension == 1.0
    assert _scenario(tmp_path, SECTIONS, "-p", "tether.tension:=3.0").tether.tension == 2.0
    assert _scenario(tmp_path, SECTIONS, "-p", "tether.tension:=3.0", node="/payload_node").tether.tension == 3.0


def test_a_node_prefixed_p_applies_to_that_node_only(tmp_path):
    args = ("-p", "my_tether:tether.tension:=4.0")
    assert _scenario(tmp_path, SECTIONS, *args, node="/tether_node").tether.tension == 2.0
    assert _scenario(tmp_path, SECTIONS, *args, node="/my_tether").tether.tension == 4.0
    # the name a renamed node has is the one the rules see
    rules, remaps = parse_ros_arguments(["x", "--ros-args", "-r", "__node:=my_tether", "-r", "__ns:=/aft", *args])
    assert node_fqn(remaps, "tether_node") == "/aft/my_tether"
    assert node_fqn(["payload_node:__ns:=/aft"], "tether_node") == "/tether_node"  # another node's rule


@pytest.mark.parametrize(("text", "fragments"), [
    (SECTIONS.replace("tension: 2.0", "tensoin: 2.0"),
     [":6: tether.tensoin: unknown key; did you mean 'tether.tension'?", "(in section tether_node)"]),
    (SECTIONS.replace("tension: 2.0", "tension: 12.0"), [":6: tether.tension: 12 is out of range", "(in section tether_node)"]),
])
def test_the_checks_apply_to_the_merged_result_naming_file_and_section(tmp_path, text, fragments):
    with pytest.raises(ScenarioError) as info:
        _scenario(tmp_path, text)
    msg = str(info.value)
    assert str(tmp_path / "params.yaml") in msg, msg
    for f in fragments:
        assert f in msg, msg
    _scenario(tmp_path, text, node="/payload_node")  # not a section of the payload node: no error for it


def test_use_sim_time_false_in_a_node_section_is_refused(tmp_path, capsys):
    p = tmp_path / "params.yaml"
    p.write_text("/**:\n  ros__parameters: {use_sim_time: true}\ntether_node:\n  ros__parameters: {use_sim_time: false}\n")
    assert check_ros_arguments(["tether_node", "--ros-args", "--params-file", str(p)], node="tether_node") == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "section tether_node" in err and "flight clock" in err, err
    assert check_ros_arguments(["payload_node", "--ros-args", "--params-file", str(p)], node="payload_node") == 0


GRAPH_FILE = """\
# one file for every node of the graph: the scenario for all, one key each for two of them
/**:
  ros__parameters:
    scenario: {{name: sections}}
    tether: {{enabled: true, tension: 1.0, theta_deg: 7.0, phi0_deg: 126.0, phi_rate_deg_s: 0.65}}
    booms: {{loss_per_cycle: 0.1}}
    initial: {{coning_deg: 3.5}}
    flight: {{separation_start: 121.0, separation_end: 450.0, end: {end}}}
flight_sequence_node:
  ros__parameters:
    graph: {{stall_warning_s: 7.5}}
tether_node:
  ros__parameters:
    tether: {{tension: 2.5}}
"""


def _node(name: str, params: Path) -> Proc:
    return Proc([sys.executable, "-m", f"oedipus_ros.nodes.{name}", "--ros-args", "--params-file", str(params)],
                env=child_env())


def test_a_graph_runs_from_one_file_with_per_node_sections(tmp_path):
    """Node processes in the root namespace, all given the same file: each reads the ``/**`` section and
    its own (read back through the parameter services before the clock can start: the payload,
    magnetometer and coning nodes it waits for are started afterwards), and the flight ends, exit 0."""
    params = tmp_path / "graph.yaml"
    params.write_text(GRAPH_FILE.format(end=123.0))
    first = {n: _node(n, params) for n in ("flight_sequence_node", "tether_node")}
    procs = dict(first)
    try:
        for p in first.values():
            p.wait_for("waiting for", timeout=120)
        ctx = Context()
        rclpy.init(context=ctx)
        try:
            client = Node("sections_reader", context=ctx)
            ex = SingleThreadedExecutor(context=ctx)
            ex.add_node(client)
            flight = read_parameters(client, "/flight_sequence_node", ex, timeout_s=60.0)
            tether = read_parameters(client, "/tether_node", ex, timeout_s=60.0)
        finally:
            rclpy.shutdown(context=ctx)
        assert "graph.stall_warning_s" in flight, sorted(flight)
        assert flight["graph.stall_warning_s"] == 7.5 and flight["flight.end"] == 123.0
        assert "tether.tension" not in flight  # not a key the flight node uses
        assert tether["tether.tension"] == 2.5 and tether["scenario.name"] == "sections"
        assert "graph.stall_warning_s" not in tether
        for n in ("payload_node", "magnetometer_node", "coning_node"):
            procs[n] = _node(n, params)
        for name, p in procs.items():
            rc = p.wait(timeout=300)
            assert rc == 0, f"{name}: exit {rc}: {p.err[-2000:]}"
            assert "Traceback" not in p.err, p.err[-2000:]
        assert "phase end at T+123.0 s" in procs["flight_sequence_node"].err
    finally:
        for p in procs.values():
            if p.p.poll() is None:
                p.p.send_signal(signal.SIGINT)
                if p.wait(timeout=30) is None:
                    p.kill()


def test_a_node_prefixed_p_reaches_a_renamed_node_process(tmp_path):
    """``-r __node:=my_tether -p my_tether:tether.tension:=3.0``: the renamed tether node has the value
    (read back through its parameter service); the ``/**`` section still configures it."""
    params = tmp_path / "graph.yaml"
    params.write_text(GRAPH_FILE.format(end=123.0))
    proc = Proc([sys.executable, "-m", "oedipus_ros.nodes.tether_node", "--ros-args", "--params-file", str(params),
                 "-r", "__node:=my_tether", "-p", "my_tether:tether.tension:=3.0",
                 "-p", "tether_node:tether.tension:=9.0"], env=child_env())
    try:
        proc.wait_for("waiting for", timeout=120)
        ctx = Context()
        rclpy.init(context=ctx)
        try:
            client = Node("renamed_reader", context=ctx)
            ex = SingleThreadedExecutor(context=ctx)
            ex.add_node(client)
            values = read_parameters(client, "/my_tether", ex, timeout_s=60.0)
        finally:
            rclpy.shutdown(context=ctx)
        assert values["tether.tension"] == 3.0 and values["scenario.name"] == "sections"
        proc.p.send_signal(signal.SIGINT)
        assert proc.wait(timeout=60) == 0, proc.err[-2000:]
    finally:
        proc.kill()
