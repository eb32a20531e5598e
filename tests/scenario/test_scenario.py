"""Scenario layer: schema, loader, overrides, build. Fast: nothing here integrates."""

from __future__ import annotations

import ast
import dataclasses
import json
import math
import pickle
import textwrap
from pathlib import Path

import numpy as np
import pytest
import yaml

from oedipus_ros.dynamics.payload import oedipus_aft, oedipus_forward
from oedipus_ros.scenario import (
    SECTIONS,
    Scenario,
    ScenarioError,
    TetherConfig,
    all_keys,
    build,
    describe_keys,
    dumps,
    format_keys,
    from_ros_parameters,
    key_spec,
    load_scenario,
    loads_scenario,
    parse_set_args,
    preset_defaults,
    scenario_names,
)

REPO = Path(__file__).resolve().parents[2]
CONFIG = REPO / "config"
SCENARIOS = ("aft_free", "aft_tether", "aft_tether_damped", "forward_tether")


def write(tmp_path: Path, text: str, name: str = "case.yaml") -> Path:
    p = tmp_path / name
    p.write_text(textwrap.dedent(text).lstrip("\n"))
    return p


def ros_file(tmp_path: Path, body: str, name: str = "case.yaml") -> Path:
    """A ROS 2 parameter file around ``body`` (parameter lines, unindented)."""
    inner = textwrap.indent(textwrap.dedent(body).strip("\n"), "    ")
    return write(tmp_path, f"/**:\n  ros__parameters:\n{inner}\n", name)


# --------------------------------------------------------------------------- shipped scenarios


def test_scenario_names_lists_the_config_files():
    names = scenario_names()
    for n in SCENARIOS:
        assert n in names
    assert sorted(p.stem for p in CONFIG.glob("*.yaml")) == [n for n in names if (CONFIG / f"{n}.yaml").exists()]


@pytest.mark.parametrize("name", SCENARIOS)
def test_shipped_scenarios_load_and_build(name):
    s = load_scenario(name)
    assert s.scenario.name == name
    assert s.scenario.description
    assert Path(s.source) == CONFIG / f"{name}.yaml"
    assert load_scenario(CONFIG / f"{name}.yaml") == s  # path and name give the same scenario
    sim = build(s)
    assert sim.scenario is s
    assert sim.t_end == pytest.approx(800.0 - 121.0)
    assert sim.flight_time_offset == 121.0
    assert sim.flight_time(0.0) == 121.0
    assert sim.tether.separation_duration == pytest.approx(450.0 - 121.0)
    assert sim.sample_dt == 0.1
    np.testing.assert_allclose(sim.field, [0.0, 0.0, 1.0])
    assert sim.state0.t == 0.0
    assert sim.state0.omega[2] == pytest.approx(2 * math.pi * 0.71)
    assert sim.model.n == 2 * 2 * s.booms.n_modes
    assert math.isinf(sim.options.max_step)


@pytest.mark.parametrize(
    "name, preset, loss, tension, coning",
    [
        ("aft_free", "aft", 0.10, 0.0, 3.5),
        ("aft_tether", "aft", 0.10, 1.0, 3.5),
        ("aft_tether_damped", "aft", 1.6, 1.0, 3.5),
        ("forward_tether", "forward", 0.0, 1.0, 7.0),
    ],
)
def test_shipped_scenarios_match_the_spec_table(name, preset, loss, tension, coning):
    s = load_scenario(name)
    sim = build(s)
    assert s.payload.preset == preset
    assert s.booms.loss_per_cycle == loss
    assert s.initial.coning_deg == coning
    assert sim.tether.tension == tension
    assert sim.tether.residual_tension == 0.0
    assert s.tether.enabled is (tension > 0)
    if tension:
        assert sim.tether.theta == pytest.approx(math.radians(7.0))
        assert sim.tether.phi0 == pytest.approx(math.radians(126.0))
        assert sim.tether.phi_rate == pytest.approx(math.radians(0.65))
        th, ph = math.radians(7.0), math.radians(126.0)
        np.testing.assert_allclose(
            sim.tether.force(0.0), [math.sin(th) * math.cos(ph), math.sin(th) * math.sin(ph), math.cos(th)]
        )
        assert sim.tether.magnitude(328.9) == 1.0 and sim.tether.magnitude(329.0) == 0.0
    # Tip-off coning half-angle of the initial state: angle between body z and H = I(q) w + Gamma(q, qdot).
    c, st = sim.model.coefficients, sim.state0
    Iq = c.I0 + np.einsum("i,iab->ab", st.q, c.I1) + np.einsum("i,j,ijab->ab", st.q, st.q, c.I2)
    h = Iq @ st.omega + st.qdot @ c.g + np.einsum("i,j,ija->a", st.q, st.qdot, c.G)
    assert math.degrees(math.atan2(math.hypot(h[0], h[1]), h[2])) == pytest.approx(coning, abs=1e-9)


def test_shipped_files_have_a_paper_header():
    for n in SCENARIOS:
        text = (CONFIG / f"{n}.yaml").read_text()
        header = text.split("/**:")[0]
        assert "Fig." in header and "paper reports" in header.lower(), n


def _walk_ros_values(node, path=""):
    if isinstance(node, dict):
        for k, v in node.items():
            yield from _walk_ros_values(v, f"{path}.{k}" if path else k)
    else:
        yield path, node


@pytest.mark.parametrize("name", SCENARIOS)
def test_shipped_files_are_strict_ros2_parameter_files(name):
    """rclpy rejects an integer for a double parameter and mixed / nested lists: hold the files to that."""
    doc = yaml.safe_load((CONFIG / f"{name}.yaml").read_text())
    assert list(doc) == ["/**"] and list(doc["/**"]) == ["ros__parameters"]
    for key, value in _walk_ros_values(doc["/**"]["ros__parameters"]):
        spec = key_spec(key)
        assert value is not None, key
        if spec.kind == "float":
            assert type(value) is float, f"{key}: write {value!r} as a float literal for ROS"
        elif spec.kind == "vec3":
            assert all(type(v) is float for v in value), key
        elif spec.kind == "int":
            assert type(value) is int, key
        elif spec.kind == "bool":
            assert type(value) is bool, key
        else:
            assert type(value) is str, key


# --------------------------------------------------------------------------- defaults


def test_defaults_match_table1_and_spec():
    aft = preset_defaults("aft")
    fwd = preset_defaults("forward")
    assert aft["payload.inertia"] == (36.59, 39.24, 5.88) and fwd["payload.inertia"] == (24.27, 24.39, 1.84)
    assert aft["payload.mass"] == 131.0 and fwd["payload.mass"] == 84.0
    assert (aft["booms.length"], fwd["booms.length"]) == (2.57, 0.88)
    assert (aft["booms.root_offset"], fwd["booms.root_offset"]) == (0.18, 0.146)
    assert (aft["booms.density"], fwd["booms.density"]) == (0.134, 0.367)
    assert (aft["booms.EI"], fwd["booms.EI"]) == (57.4, 3750.0)
    assert (aft["booms.tip_mass"], fwd["booms.tip_mass"]) == (0.054, 0.015)
    assert (aft["booms.loss_per_cycle"], fwd["booms.loss_per_cycle"]) == (0.10, 0.0)
    assert (aft["initial.coning_deg"], fwd["initial.coning_deg"]) == (3.5, 7.0)
    s = Scenario()
    assert Scenario.from_flat(aft) == s
    assert Scenario.from_flat(fwd) == Scenario.from_flat({"payload.preset": "forward"})
    assert s.booms.n_modes == 3 and s.booms.plane_offset == 0.0
    assert s.damping.convention == "energy_fraction"
    assert s.spin.rate_rev_s == 0.71
    assert (s.initial.nutation_phase_deg, s.initial.booms, s.initial.attitude) == (0.0, "quasi_static", "body_aligned")
    t = s.tether
    assert (t.enabled, t.tension, t.theta_deg, t.phi0_deg, t.phi_rate_deg_s, t.attachment, t.residual_tension) == (
        True, 1.0, 7.0, 126.0, 0.65, 0.5, 0.0)
    assert (s.flight.separation_start, s.flight.separation_end, s.flight.end) == (121.0, 450.0, 800.0)
    assert s.field.direction == (0.0, 0.0, 1.0)
    i = s.integrator
    assert (i.method, i.rtol, i.atol, i.max_step) == ("auto", 1e-8, 1e-10, 0.0)
    assert s.output.sample_dt == 0.1


@pytest.mark.parametrize("preset, reference", [("aft", oedipus_aft), ("forward", oedipus_forward)])
def test_preset_payload_equals_the_core_reference(tmp_path, preset, reference):
    s = loads_scenario(f"payload: {{preset: {preset}}}")
    payload = build(s).model.payload
    ref = reference()
    np.testing.assert_allclose(payload.hub_inertia, ref.hub_inertia, rtol=0, atol=1e-12)
    np.testing.assert_allclose(payload.undeformed_inertia, ref.undeformed_inertia, rtol=0, atol=1e-12)
    assert payload.booms == ref.booms
    assert payload.mass == ref.mass and payload.name == ref.name


def test_preset_defaults_are_overridden_by_the_file():
    s = loads_scenario("payload: {preset: forward}\nbooms: {length: 0.5}\ninitial: {coning_deg: 2.0}")
    assert s.booms.length == 0.5 and s.booms.EI == 3750.0 and s.initial.coning_deg == 2.0
    assert s.payload.inertia == (24.27, 24.39, 1.84)


# --------------------------------------------------------------------------- bad input


BAD = [
    # (parameter body, key, fragments the message must contain)
    ("tehter:\n  tension: 1.0", "tehter.tension", ["unknown key", "did you mean 'tether.tension'", "sections: scenario"]),
    ("bogus: 1", "bogus", ["unknown key", "sections:"]),
    ("tether:\n  tensoin: 1.0", "tether.tensoin", ["did you mean 'tether.tension'", "enabled, tension"]),
    ("booms:\n  n_modes: 3\n  EI_value: 5.0", "booms.EI_value", ["unknown key", "n_modes, length"]),
    ("tether: 3.0", "tether", ["is a section", "tension"]),
    ("tether:\n  tension:\n    value: 2.0", "tether.tension", ["[0, 10] N", "mapping"]),
    ("tether:\n  tension: 20.0", "tether.tension", ["out of range", "[0, 10] N"]),
    ("tether:\n  tension: -0.5", "tether.tension", ["out of range", "[0, 10] N"]),
    ("tether:\n  theta_deg: 181.0", "tether.theta_deg", ["[0, 180] deg"]),
    ("booms:\n  n_modes: -1", "booms.n_modes", ["0..20"]),
    ("booms:\n  n_modes: 21", "booms.n_modes", ["0..20"]),
    ("booms:\n  loss_per_cycle: 5.5", "booms.loss_per_cycle", ["[0, 5]"]),
    ("booms:\n  length: 0.0", "booms.length", ["(0, 50] m"]),
    ("initial:\n  coning_deg: 60.0", "initial.coning_deg", ["[0, 60) deg"]),
    ("spin:\n  rate_rev_s: 0.0", "spin.rate_rev_s", ["(0, 10] rev/s"]),
    ("integrator:\n  rtol: 0.5", "integrator.rtol", ["[1e-13, 0.01]"]),
    ("integrator:\n  max_step: -1.0", "integrator.max_step", ["[0, 1000] s"]),
    ("output:\n  sample_dt: 0.0", "output.sample_dt", ["(0, 100] s"]),
    ("tether:\n  tension: .nan", "tether.tension", ["not finite", "[0, 10] N"]),
    # wrong type
    ("tether:\n  tension: strong", "tether.tension", ["expected a number in [0, 10] N", "string"]),
    ("tether:\n  tension: true", "tether.tension", ["expected a number in [0, 10] N", "bool"]),
    ("tether:\n  enabled: 1", "tether.enabled", ["true or false", "integer"]),
    ("tether:\n  enabled: 'yes'", "tether.enabled", ["true or false", "string"]),
    ("booms:\n  n_modes: 3.0", "booms.n_modes", ["an integer in 0..20", "float"]),
    ("payload:\n  inertia: [36.0, 39.0]", "payload.inertia", ["3 numbers", "(0, 1000] kg m^2"]),
    ("payload:\n  inertia: 36.0", "payload.inertia", ["3 numbers"]),
    ("payload:\n  inertia: [36.0, x, 5.0]", "payload.inertia", ["element 1", "3 numbers"]),
    ("payload:\n  inertia: [36.0, -39.0, 5.0]", "payload.inertia", ["element 1", "(0, 1000] kg m^2"]),
    ("scenario:\n  name: 123", "scenario.name", ["quote it", "[A-Za-z0-9_.-]"]),
    ("scenario:\n  name: 'has space'", "scenario.name", ["not a valid name", "[A-Za-z0-9_.-]"]),
    ("tether:\n  tension:", "tether.tension", ["null", "[0, 10] N"]),
    # bad enum
    ("payload:\n  preset: aftt", "payload.preset", ["one of 'aft', 'forward'", "did you mean 'aft'"]),
    ("integrator:\n  method: rk4", "integrator.method", ["one of 'auto', 'DOP853C', 'LSODA', 'DOP853'"]),
    ("integrator:\n  method: lsoda", "integrator.method", ["did you mean 'LSODA'"]),
    ("damping:\n  convention: energy", "damping.convention", ["'energy_fraction', 'paper_eta'"]),
    ("initial:\n  booms: relaxed", "initial.booms", ["'quasi_static', 'static', 'rest'"]),
    ("initial:\n  attitude: 3", "initial.attitude", ["'body_aligned', 'momentum_aligned'"]),
    # cross-field
    ("flight:\n  separation_end: 100.0", "flight.separation_end", ["greater than flight.separation_start", "increase"]),
    ("flight:\n  separation_start: 450.0", "flight.separation_end", ["greater than flight.separation_start"]),
    ("flight:\n  end: 121.0", "flight.end", ["greater than flight.separation_start", "increase"]),
    ("field:\n  direction: [0.0, 0.0, 0.0]", "field.direction", ["zero vector", "not all zero"]),
    ("payload:\n  inertia: [30.0, 5.0, 5.0]", "payload.inertia", ["triangle inequality", "A0"]),
    ("payload:\n  inertia: [2.0, 2.0, 2.0]", "payload.inertia", ["booms' own inertia", "hub"]),
    ("output:\n  sample_dt: 90.0\nflight:\n  end: 200.0", "output.sample_dt", ["run length", "(0, 79] s"]),
    # duplicates
    ("tether:\n  tension: 1.0\n  tension: 2.0", "tether.tension", ["given twice", "lines"]),
    ("tether:\n  tension: 1.0\ntether.tension: 2.0", "tether.tension", ["given twice"]),
]


@pytest.mark.parametrize("body, key, fragments", BAD, ids=[f"{i}:{b[1]}" for i, b in enumerate(BAD)])
def test_bad_input_names_key_file_and_allowed_values(tmp_path, body, key, fragments):
    path = ros_file(tmp_path, body)
    with pytest.raises(ScenarioError) as info:
        load_scenario(path)
    e = info.value
    msg = str(e)
    assert e.key == key
    assert e.path == path
    assert msg.startswith(str(path)) and key in msg
    for frag in fragments:
        assert frag in msg, f"{frag!r} not in {msg!r}"
    assert "Traceback" not in msg and "\n" not in msg
    assert e.__cause__ is None and (e.__context__ is None or e.__suppress_context__)  # the message stands alone


def test_error_names_the_line_of_the_key(tmp_path):
    path = ros_file(tmp_path, "scenario:\n  name: x\ntether:\n  enabled: true\n  tension: 20.0")
    with pytest.raises(ScenarioError) as info:
        load_scenario(path)
    assert info.value.line == 7
    assert str(info.value).startswith(f"{path}:7: tether.tension: ")


@pytest.mark.parametrize(
    "text, fragments",
    [
        ("/**:\n  ros__parameters:\n    tether:\n\ttension: 1.0\n", ["malformed YAML", "line 4", "tab"]),
        ("/**:\n  ros__parameters:\n    payload:\n      inertia: [36.59, 39.24, 5.88\n", ["malformed YAML", "']'", "line 4"]),
        ("/**:\n  ros__parameters:\n    scenario:\n      description: \"unclosed\n", ["malformed YAML", "quoted"]),
        ("/**:\n  ros__parameters:\n    tether: {tension: 1.0\n", ["malformed YAML"]),
        ("a: 1\n- b\n", ["malformed YAML", "line 2"]),
        ("---\na: 1\n---\nb: 2\n", ["malformed YAML", "single document"]),
    ],
)
def test_malformed_yaml_names_the_file_and_line(tmp_path, text, fragments):
    path = tmp_path / "broken.yaml"
    path.write_text(text)
    with pytest.raises(ScenarioError) as info:
        load_scenario(path)
    e = info.value
    assert e.path == path and e.key is None
    msg = str(e)
    assert msg.startswith(f"{path}:") and e.line is not None
    for frag in fragments:
        assert frag in msg, f"{frag!r} not in {msg!r}"
    assert "Traceback" not in msg and "\n" not in msg
    assert e.__cause__ is None and (e.__context__ is None or e.__suppress_context__)


@pytest.mark.parametrize(
    "text, fragments",
    [
        ("", ["file is empty"]),
        ("# only a comment\n", ["file is empty"]),
        ("- 1\n- 2\n", ["top level must be a mapping"]),
        ("/**:\n  ros__parameters: {tether: {tension: 1.0}}\nnode_b:\n  ros__parameters: {}\n", ["several nodes", "/**"]),
        ("extra: 1\n/**:\n  ros__parameters: {tether: {tension: 1.0}}\n", ["'extra'", "outside 'ros__parameters'"]),
        ("/**:\n  ros__parameters: {}\n  stray: 1\n", ["'stray'", "next to 'ros__parameters'"]),
        ("tether: [1.0, 2.0]\n", ["tether", "is a section"]),
        ("<<: {a: 1}\n", ["merge keys"]),
        ("1: 2\n", ["keys must be non-empty strings"]),
    ],
)
def test_file_level_errors(tmp_path, text, fragments):
    path = tmp_path / "odd.yaml"
    path.write_text(text)
    with pytest.raises(ScenarioError) as info:
        load_scenario(path)
    msg = str(info.value)
    assert info.value.path == path and msg.startswith(str(path))
    for frag in fragments:
        assert frag in msg, f"{frag!r} not in {msg!r}"


def test_missing_file_and_unknown_name(tmp_path):
    with pytest.raises(ScenarioError, match="no such scenario file") as info:
        load_scenario(tmp_path / "nope.yaml")
    assert info.value.path == tmp_path / "nope.yaml"
    with pytest.raises(ScenarioError, match=r"unknown scenario 'aft_tethr'; did you mean 'aft_tether'\?.*aft_free"):
        load_scenario("aft_tethr")
    with pytest.raises(ScenarioError, match="not UTF-8"):
        p = tmp_path / "bin.yaml"
        p.write_bytes(b"\xff\xfe\x00bad")
        load_scenario(p)


def test_scenario_error_is_a_value_error_and_pickles():
    e = ScenarioError("bad", key="tether.tension", path="config/x.yaml", line=3)
    assert isinstance(e, ValueError)
    assert str(e) == "config/x.yaml:3: tether.tension: bad"
    e2 = pickle.loads(pickle.dumps(e))
    assert (str(e2), e2.key, e2.path, e2.line, e2.reason) == (str(e), e.key, e.path, e.line, e.reason)
    assert str(ScenarioError("bad")) == "bad"


# --------------------------------------------------------------------------- layouts


SAME = {
    "wildcard": "/**:\n  ros__parameters:\n    tether:\n      tension: 2.0\n    booms: {n_modes: 4}\n",
    "node_name": "payload_node:\n  ros__parameters:\n    tether:\n      tension: 2.0\n    booms: {n_modes: 4}\n",
    "namespaced": "/aft/payload_node:\n  ros__parameters:\n    tether: {tension: 2.0}\n    booms: {n_modes: 4}\n",
    "nested_ns": "/aft:\n  payload_node:\n    ros__parameters:\n      tether: {tension: 2.0}\n      booms: {n_modes: 4}\n",
    "plain": "tether:\n  tension: 2.0\nbooms:\n  n_modes: 4\n",
    "dotted": "tether.tension: 2.0\nbooms.n_modes: 4\n",
    "ros_dotted": "/**:\n  ros__parameters:\n    tether.tension: 2.0\n    booms:\n      n_modes: 4\n    use_sim_time: true\n",
    "ros_own_keys": (
        "/**:\n  ros__parameters:\n    use_sim_time: true\n    start_type_description_service: false\n"
        "    qos_overrides:\n      /clock:\n        subscription: {depth: 10}\n"
        "    tether: {tension: 2}\n    booms: {n_modes: 4}\n"
    ),
}


@pytest.mark.parametrize("layout", list(SAME))
def test_layouts_are_equivalent(tmp_path, layout):
    s = load_scenario(write(tmp_path, SAME[layout], "same.yaml"))
    assert s.tether.tension == 2.0 and isinstance(s.tether.tension, float)
    assert s.booms.n_modes == 4
    assert s.scenario.name == "same"  # defaults to the file's stem
    assert s == Scenario(booms=dataclasses.replace(Scenario().booms, n_modes=4),
                         tether=TetherConfig(tension=2.0), scenario=dataclasses.replace(Scenario().scenario, name="same"))


def test_empty_ros_parameters_gives_all_defaults(tmp_path):
    s = load_scenario(write(tmp_path, "/**:\n  ros__parameters:\n", "blank.yaml"))
    assert s.to_flat() == {**Scenario().to_flat(), "scenario.name": "blank"}


def test_empty_sections_are_allowed():
    s = loads_scenario("/**:\n  ros__parameters:\n    tether:\n    booms: {}\n    flight:\n      # end: 500.0\n")
    assert s == Scenario()


def test_yaml_floats_without_a_dot_are_floats():
    s = loads_scenario("integrator: {rtol: 1e-9, atol: 5E-11}\ntether: {tension: 2e0}")
    assert (s.integrator.rtol, s.integrator.atol, s.tether.tension) == (1e-9, 5e-11, 2.0)
    with pytest.raises(ScenarioError, match="got a string"):
        loads_scenario("integrator: {rtol: '1e-9'}")  # quoted: a string, as in ROS


def test_config_dir_env(tmp_path, monkeypatch):
    write(tmp_path, "/**:\n  ros__parameters:\n    tether: {tension: 3.0}\n", "my_case.yaml")
    monkeypatch.setenv("OEDIPUS_CONFIG_DIR", str(tmp_path))
    assert "my_case" in scenario_names() and "aft_tether" in scenario_names()
    assert load_scenario("my_case").tether.tension == 3.0
    assert load_scenario("my_case.yaml").tether.tension == 3.0
    assert load_scenario("aft_tether").scenario.name == "aft_tether"
    monkeypatch.setenv("OEDIPUS_CONFIG_DIR", str(tmp_path / "missing"))
    with pytest.raises(ScenarioError, match="names missing directory"):
        load_scenario("my_case")


# --------------------------------------------------------------------------- overrides


def test_overrides():
    s = load_scenario(
        "aft_tether",
        overrides={
            "tether.tension": "2",
            "booms.n_modes": "5",
            "payload.inertia": "[36,39,5.9]",
            "tether.enabled": "false",
            "scenario.description": "Fig 7: with a colon",
            "scenario.name": "variant_1",
            "integrator.method": "LSODA",
            "integrator.rtol": "1e-9",
        },
    )
    assert s.tether.tension == 2.0 and type(s.tether.tension) is float
    assert s.booms.n_modes == 5
    assert s.payload.inertia == (36.0, 39.0, 5.9)
    assert s.tether.enabled is False and build(s).tether.tension == 0.0
    assert s.scenario.description == "Fig 7: with a colon"
    assert s.scenario.name == "variant_1"
    assert s.integrator.method == "LSODA" and s.integrator.rtol == 1e-9
    assert s.booms.loss_per_cycle == 0.10  # the rest of the file still applies
    assert build(s).model.n == 2 * 2 * 5


def test_override_preset_switches_the_preset_defaults():
    s = load_scenario("aft_free", overrides={"payload.preset": "forward"})
    assert s.payload.inertia == (24.27, 24.39, 1.84)
    assert s.booms.loss_per_cycle == 0.10  # set explicitly by the file
    assert s.initial.coning_deg == 3.5  # likewise


@pytest.mark.parametrize(
    "overrides, key, fragments",
    [
        ({"tether.tensoin": "2"}, "tether.tensoin", ["unknown key", "did you mean 'tether.tension'", "--set tether.tensoin=2"]),
        ({"nope": "1"}, "nope", ["unknown key"]),
        ({"tether": "{tension: 2}"}, "tether", ["is a section"]),
        ({"tether.tension": "20"}, "tether.tension", ["[0, 10] N", "--set tether.tension=20"]),
        ({"tether.tension": "{a: 1}"}, "tether.tension", ["mapping", "[0, 10] N"]),
        ({"tether.tension": ""}, "tether.tension", ["null", "[0, 10] N"]),
        ({"tether.enabled": "1"}, "tether.enabled", ["true or false"]),
        ({"booms.n_modes": "2.5"}, "booms.n_modes", ["0..20"]),
        ({"payload.inertia": "[36, 39"}, "payload.inertia", ["cannot parse", "3 numbers"]),
        ({"flight.end": "100"}, "flight.end", ["greater than flight.separation_start"]),
    ],
)
def test_bad_overrides(overrides, key, fragments):
    with pytest.raises(ScenarioError) as info:
        load_scenario("aft_tether", overrides=overrides)
    e = info.value
    assert e.key == key and key in str(e)
    assert e.path == CONFIG / "aft_tether.yaml"
    for frag in fragments:
        assert frag in str(e), f"{frag!r} not in {str(e)!r}"


def test_parse_set_args():
    assert parse_set_args(["tether.tension=2", "scenario.description=a=b"]) == {
        "tether.tension": "2", "scenario.description": "a=b"}
    with pytest.raises(ScenarioError, match="KEY=VALUE"):
        parse_set_args(["tether.tension"])


# --------------------------------------------------------------------------- round trips


@pytest.mark.parametrize("name", SCENARIOS)
def test_to_flat_round_trips_through_the_loader(tmp_path, name):
    s = load_scenario(name)
    flat = s.to_flat()
    assert set(flat) == set(all_keys())
    p = tmp_path / f"{name}.yaml"
    p.write_text(yaml.safe_dump(flat, sort_keys=False))
    assert load_scenario(p) == s
    p2 = tmp_path / f"{name}_ros.yaml"
    p2.write_text(dumps(s, header=f"{name}\nround trip"))
    assert load_scenario(p2) == s
    assert p2.read_text().startswith(f"# {name}\n# round trip\n/**:\n  ros__parameters:\n")
    assert Scenario.from_dict(s.to_dict()) == s


def test_to_dict_is_plain_and_nested():
    d = load_scenario("forward_tether").to_dict()
    assert list(d) == list(SECTIONS)
    json.dumps(d)  # plain types only
    assert d["payload"]["inertia"] == [24.27, 24.39, 1.84]
    assert d["tether"]["enabled"] is True
    for _, v in _walk_ros_values(d):
        assert v is not None and not isinstance(v, tuple)
        if isinstance(v, list):
            assert len({type(x) for x in v}) == 1  # homogeneous, as ROS requires


def test_from_ros_parameters():
    import array

    params = {
        "use_sim_time": True, "qos_overrides./clock.subscription.depth": 10,
        "payload.preset": "forward", "tether.tension": 2.0,
        "field.direction": array.array("d", [0.0, 1.0, 1.0]),
    }
    s = from_ros_parameters(params)
    assert s.payload.preset == "forward" and s.payload.inertia == (24.27, 24.39, 1.84)
    assert s.tether.tension == 2.0 and s.field.direction == (0.0, 1.0, 1.0)
    assert from_ros_parameters({"field.direction": np.array([0.0, 0.0, 2.0])}).field.direction == (0.0, 0.0, 2.0)
    with pytest.raises(ScenarioError, match="did you mean 'tether.tension'"):
        from_ros_parameters({"tether.tensio": 1.0})


def test_replace_revalidates():
    s = load_scenario("aft_tether")
    s2 = s.replace(**{"tether.tension": 2.0})
    assert s2.tether.tension == 2.0 and s.tether.tension == 1.0
    with pytest.raises(ScenarioError, match="tether.tension"):
        s.replace(**{"tether.tension": 99.0})
    with pytest.raises(ScenarioError, match="did you mean"):
        s.replace(**{"tether.tensoin": 2.0})


# --------------------------------------------------------------------------- dataclasses


def test_dataclasses_are_frozen_and_keyword_only():
    s = Scenario()
    with pytest.raises(dataclasses.FrozenInstanceError):
        s.tether = TetherConfig()  # type: ignore[misc]
    with pytest.raises(dataclasses.FrozenInstanceError):
        s.tether.tension = 2.0  # type: ignore[misc]
    with pytest.raises(TypeError):
        TetherConfig(True, 1.0)  # type: ignore[misc]
    for cls in (*SECTIONS.values(), Scenario):
        assert cls.__dataclass_params__.frozen
    with pytest.raises(ScenarioError) as info:
        TetherConfig(tension=11.0)
    assert info.value.key == "tether.tension" and info.value.path is None
    assert TetherConfig(tension=2).tension == 2.0 and type(TetherConfig(tension=2).tension) is float


# --------------------------------------------------------------------------- build


def test_build_conversions():
    s = loads_scenario(
        "tether: {theta_deg: 90.0, phi0_deg: 180.0, phi_rate_deg_s: 1.0, attachment: -0.25, residual_tension: 0.13}\n"
        "field: {direction: [0, 3, 4]}\nintegrator: {max_step: 5.0, method: Radau}\n"
        "flight: {separation_start: 100.0, separation_end: 300.0, end: 400.0}\n"
        "initial: {nutation_phase_deg: 90.0, attitude: momentum_aligned, booms: rest}\n"
        "spin: {rate_rev_s: 1.0}\noutput: {sample_dt: 0.5}\n"
    )
    sim = build(s)
    assert sim.tether.theta == pytest.approx(math.pi / 2) and sim.tether.phi0 == pytest.approx(math.pi)
    assert sim.tether.phi_rate == pytest.approx(math.pi / 180)
    assert sim.tether.residual_tension == 0.13 and sim.tether.separation_duration == 200.0
    np.testing.assert_allclose(sim.model.tether_attachment, [0.0, 0.0, -0.25])
    np.testing.assert_allclose(sim.field, [0.0, 0.6, 0.8])
    assert not sim.field.flags.writeable
    assert sim.options.max_step == 5.0 and sim.options.method == "Radau"
    assert sim.t_end == 300.0 and sim.flight_time_offset == 100.0 and sim.sample_dt == 0.5
    assert sim.state0.omega[2] == pytest.approx(2 * math.pi)
    assert sim.state0.omega[0] == pytest.approx(0.0, abs=1e-12) and sim.state0.omega[1] > 0  # phase 90 deg
    assert np.all(sim.state0.q == 0.0)  # booms: rest
    assert not np.allclose(sim.state0.quat, [0, 0, 0, 1])  # momentum_aligned


def test_build_initial_booms_options():
    st = {b: build(loads_scenario(f"initial: {{booms: {b}}}")).state0 for b in ("static", "quasi_static", "rest")}
    assert np.all(st["rest"].q == 0) and np.all(st["rest"].qdot == 0)
    assert np.any(st["static"].q != 0) and np.all(st["static"].qdot == 0)
    assert np.any(st["quasi_static"].qdot != 0)


def test_build_damping_convention_and_disabled_tether():
    a = build(loads_scenario("damping: {convention: energy_fraction}"))
    b = build(loads_scenario("damping: {convention: paper_eta}"))
    assert not np.allclose(a.model.coefficients.D, b.model.coefficients.D)
    off = build(loads_scenario("tether: {enabled: false, tension: 5.0, residual_tension: 0.2}"))
    assert off.tether.tension == 0.0 and off.tether.residual_tension == 0.0
    assert np.all(off.tether.force([0.0, 500.0]) == 0.0)


# --------------------------------------------------------------------------- key documentation


def test_describe_keys_documents_every_key():
    rows = describe_keys()
    assert [r.key for r in rows] == list(all_keys())
    assert len(rows) == len(set(all_keys()))
    for r in rows:
        assert r.type and r.range and r.description, r.key
        section, name = r.key.split(".")
        # every key is described, with its range, in its section dataclass's docstring
        assert f"{name}:" in SECTIONS[section].__doc__, r.key
    by_key = {r.key: r for r in rows}
    assert by_key["payload.inertia"].default == {"aft": (36.59, 39.24, 5.88), "forward": (24.27, 24.39, 1.84)}
    assert by_key["tether.tension"].default == 1.0 and by_key["tether.tension"].unit == "N"
    assert (by_key["tether.tension"].lo, by_key["tether.tension"].hi) == (0.0, 10.0)
    assert by_key["integrator.method"].choices == ("auto", "DOP853C", "LSODA", "DOP853", "RK45", "Radau", "BDF")
    table = format_keys()
    for k in all_keys():
        assert k in table


def test_angle_keys_say_degrees():
    for r in describe_keys():
        if r.unit.startswith("deg"):
            assert "_deg" in r.key, r.key


def test_no_ros_imports_in_the_scenario_layer():
    pkg = REPO / "oedipus_ros" / "scenario"
    for f in pkg.glob("*.py"):
        tree = ast.parse(f.read_text())
        for node in ast.walk(tree):
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                names = [node.module or ""]
            else:
                continue
            assert not any(n.split(".")[0] in ("rclpy", "rosidl_runtime_py", "rcl_interfaces") for n in names), f
