"""launch/*.launch.py: what they declare (against a stand-in of launch), and one graph they start, run.

``launch`` and ``launch_ros`` are not on the package registries, so the launch files are loaded
with the stand-in of tests/launch_standin (put on ``sys.path`` by this module only) that records
their actions; ``expand`` walks them as ``launch`` does. The recorded nodes are then checked
against the package (executables, parameter files the nodes accept) and, in one test, started as
``launch_ros`` would start them (``<exe> --ros-args -r __node:=<name> -r __ns:=<ns>
--params-file ...``, a dict written to a ``/<ns>/<name>: ros__parameters:`` file as launch_ros
writes it) for a short recorded flight: every process exits 0 and the bag is complete.
The real ``ros2 launch`` run (launch and launch_ros built from the Jazzy sources) is checked by hand, outside
the suite: no package registry has them.
"""

from __future__ import annotations

import importlib.util
import os
import subprocess
import sys
import tomllib
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest
import yaml

REPO = Path(__file__).resolve().parents[2]
STANDIN = REPO / "tests" / "launch_standin"
SCRIPTS = tomllib.loads((REPO / "pyproject.toml").read_text(encoding="utf-8"))["project"]["scripts"]


@pytest.fixture(scope="module")
def launch_api():
    """The stand-in ``launch`` / ``launch_ros`` on sys.path for this module; the real ones must not be there."""
    saved = {k: v for k, v in sys.modules.items() if k.split(".")[0] in ("launch", "launch_ros", "expand")}
    for k in saved:
        del sys.modules[k]
    sys.path.insert(0, str(STANDIN))
    try:
        import expand

        yield expand
    finally:
        sys.path.remove(str(STANDIN))
        for k in [k for k in sys.modules if k.split(".")[0] in ("launch", "launch_ros", "expand")]:
            del sys.modules[k]
        sys.modules.update(saved)


def _load(name: str):
    spec = importlib.util.spec_from_file_location(name.replace(".", "_"), REPO / "launch" / name)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _launch(launch_api, name: str, **arguments: str):
    from oedipus_ros.ros_env import ensure_ros_environment

    ensure_ros_environment()  # AMENT_PREFIX_PATH: the package's share/ (its config files)
    return launch_api.expand(_load(name).generate_launch_description(), arguments)


def _share_config(name: str) -> str:
    from ament_index_python.packages import get_package_share_directory

    return str(Path(get_package_share_directory("oedipus_ros")) / "config" / name)


def _participants(node) -> list[str]:
    return next(p["participants"] for p in node.parameters if isinstance(p, dict) and "participants" in p)


# ------------------------------------------------------------------------------ what they declare


def test_oedipus_launch_declares_its_arguments_and_the_default_graph(launch_api):
    declared, nodes = _launch(launch_api, "oedipus.launch.py")
    assert {"scenario", "flight_end", "namespace", "record", "viz"} <= set(declared)
    assert declared["scenario"].default_value == "aft_tether" and all(d.description for d in declared.values())
    assert [(n.executable, n.name, n.namespace) for n in nodes] == [
        ("tether_node", "tether_node", "/aft"), ("payload_node", "payload_node", "/aft"),
        ("magnetometer_node", "magnetometer_node", "/aft"), ("coning_node", "coning_node", "/aft"),
        ("flight_sequence_node", "flight_sequence_node", "/aft")]
    for n in nodes:
        assert n.package == "oedipus_ros" and n.executable in SCRIPTS
        assert n.parameters[0] == _share_config("aft_tether.yaml")  # the installed (share-path) file
        assert Path(n.parameters[0]).is_file()
    assert _participants(nodes[-1]) == ["tether_node", "payload_node", "magnetometer_node", "coning_node"]


def test_record_and_viz_join_the_lock_step_without_repeating_node_names(launch_api):
    """A launch user adds the recorder with record:=true: the flight node's participants follow."""
    _, nodes = _launch(launch_api, "oedipus.launch.py", scenario="forward_tether", record="true", viz="true",
                       flight_end="130", bag="/tmp/x.mcap")
    names = [n.name for n in nodes]
    assert names == ["tether_node", "payload_node", "magnetometer_node", "coning_node", "visualization_node",
                     "recorder_node", "flight_sequence_node"]
    assert {n.namespace for n in nodes} == {"/forward"}  # the scenario's payload preset
    assert _participants(nodes[-1]) == names[:-1]
    for n in nodes:
        assert n.parameters[0] == _share_config("forward_tether.yaml")
        assert n.parameters[1] == {"flight.end": 130.0, "record.path": "/tmp/x.mcap", "viz.enabled": True}


def test_namespace_argument_is_pushed_for_the_whole_group(launch_api):
    declared, nodes = _launch(launch_api, "oedipus.launch.py", namespace="aft")
    assert {n.namespace for n in nodes} == {"/aft"}
    group = _load("oedipus.launch.py")  # the namespace is a PushRosNamespace in a scoped group
    assert "PushRosNamespace" in Path(group.__file__).read_text()


def _launch_under(launch_api, outer: str, name: str, **arguments: str):
    """``name`` included under ``PushRosNamespace(outer)`` in a scoped group, as a user's launch file does."""
    from launch import LaunchDescription
    from launch.actions import GroupAction
    from launch_ros.actions import PushRosNamespace

    from oedipus_ros.ros_env import ensure_ros_environment

    ensure_ros_environment()
    inner = _load(name).generate_launch_description()
    return launch_api.expand(LaunchDescription([GroupAction([PushRosNamespace(outer), *inner.entities])]), arguments)


@pytest.mark.parametrize(("name", "expected"), [
    ("oedipus.launch.py", {"/sim1/aft"}),
    ("coupled.launch.py", {"/sim1/tether", "/sim1/aft", "/sim1/forward", "/sim1/flight"}),
])
def test_both_launch_files_compose_under_an_outer_namespace(launch_api, name, expected):
    """Their namespaces are relative: pushed under /sim1, every node of the graph is below it."""
    _, nodes = _launch_under(launch_api, "sim1", name)
    assert {n.namespace for n in nodes} == expected


def test_coupled_launch_declares_the_two_payload_graph(launch_api):
    from oedipus_ros.graph_names import COUPLED_PARTICIPANTS

    declared, nodes = _launch(launch_api, "coupled.launch.py", record="true", flight_end="200")
    assert {"scenario", "flight_end", "record", "viz"} <= set(declared)
    got = [(n.executable, n.name, n.namespace) for n in nodes]
    assert got[0] == ("coupled_tether_node", "tether_node", "/tether")
    for ns in ("/aft", "/forward"):
        assert [g[1] for g in got if g[2] == ns] == ["payload_node", "magnetometer_node", "coning_node"]
    assert got[-2:] == [("recorder_node", "recorder_node", "/flight"),
                        ("flight_sequence_node", "flight_sequence_node", "/flight")]
    assert _participants(nodes[-1]) == [*COUPLED_PARTICIPANTS, "flight/recorder_node"]
    assert all(n.parameters[0] == _share_config("coupled_flight.yaml") for n in nodes)


def test_every_launched_node_accepts_its_parameters(launch_api, tmp_path):
    """Each node's own --ros-args check (the scenario loader's rules) passes on what launch hands it."""
    from importlib import import_module

    for file, args in (("oedipus.launch.py", {"record": "true", "viz": "true", "flight_end": "140"}),
                       ("coupled.launch.py", {"record": "true", "viz": "true"})):
        for n in _launch(launch_api, file, **args)[1]:
            argv = [n.executable, *_ros_args(n, tmp_path)]
            main_module = import_module(SCRIPTS[n.executable].split(":")[0])
            own = ("participants",) if n.name == "flight_sequence_node" else getattr(main_module, "OWN_PARAMETERS", ())
            from oedipus_ros.ros.params import check_ros_arguments

            assert check_ros_arguments(argv, node=n.name, own=own) == 0, (file, n.name)


@pytest.mark.parametrize(("arguments", "fragment"), [
    ({"scenario": "nope"}, "scenario:='nope': no such parameter file"),
    ({"record": "maybe"}, "record:='maybe': expected true or false"),
    ({"flight_end": "soon"}, "flight_end:='soon': expected a flight time"),
    ({"flight_end": "5"}, "flight.end"),
    ({"scenario": "coupled_flight"}, "launch it with coupled.launch.py"),
])
def test_bad_launch_argument_is_one_clear_message(launch_api, arguments, fragment):
    with pytest.raises(Exception) as info:
        _launch(launch_api, "oedipus.launch.py", **arguments)
    msg = str(info.value)
    assert fragment in msg and "\n" not in msg, msg


# ----------------------------------------------------------------- packaging: rosdep keys, share path

#: pyproject dependency -> its rosdep key (ros/rosdistro rosdep/python.yaml), or None: no key exists.
ROSDEP_KEYS = {
    "numpy": "python3-numpy", "scipy": "python3-scipy", "numba": "python3-numba", "pyyaml": "python3-yaml",
    "matplotlib": "python3-matplotlib", "tqdm": "python3-tqdm", "mcap-ros2-support": "mcap-ros2-support",
    "mcap": "mcap-ros2-support",  # mcap-ros2-support's pip key installs mcap
    "zstandard": None, "lz4": None,
    "ros-jazzy-rclpy": "rclpy", "ros-jazzy-common-interfaces": "std_msgs", "ros-jazzy-rmw-fastrtps-cpp": None,
}


def test_package_xml_declares_every_runtime_dependency_with_a_rosdep_key():
    import re

    deps = [re.split(r"[<>=!~ ;\[]", d, maxsplit=1)[0].lower()
            for d in tomllib.loads((REPO / "pyproject.toml").read_text())["project"]["dependencies"]]
    assert set(deps) == set(ROSDEP_KEYS), "a new dependency needs its rosdep key (or None) in ROSDEP_KEYS"
    root = ET.parse(REPO / "package.xml").getroot()
    declared = {e.text for e in root if e.tag in ("depend", "exec_depend")}
    missing = {d: k for d, k in ROSDEP_KEYS.items() if k and k not in declared}
    assert not missing, f"package.xml lacks exec_depend for {missing}"
    assert {"launch", "launch_ros", "ament_index_python", "std_srvs"} <= declared


def test_readme_shows_the_share_path_form():
    text = (REPO / "README.md").read_text(encoding="utf-8")
    assert "$(ros2 pkg prefix oedipus_ros)/share/oedipus_ros/config/" in text
    assert "ros2 launch oedipus_ros oedipus.launch.py" in text


# ----------------------------------------------------------------------- the graph, started for real


def _ros_args(n, tmp: Path) -> list[str]:
    """``--ros-args`` as launch_ros builds them for a Node with a name, a namespace and parameters."""
    out = ["--ros-args", "-r", f"__node:={n.name}", "-r", f"__ns:={n.namespace}"]
    for i, p in enumerate(n.parameters):
        if isinstance(p, dict):
            path = tmp / f"launch_params_{n.namespace.strip('/').replace('/', '_')}_{n.name}_{i}.yaml"
            path.write_text(yaml.dump({f"{n.namespace.rstrip('/')}/{n.name}": {"ros__parameters": p}}))
            p = path
        out += ["--params-file", str(p)]
    return out


@pytest.mark.parametrize("outer", ["", "sim1"])
def test_launched_graph_flies_and_records_a_complete_bag(launch_api, tmp_path, outer):
    """The processes oedipus.launch.py record:=true starts: a short flight, all exit 0, bag complete.
    ``outer``: the launch file included under that namespace (a user's launch file): the nodes, their
    topic names relative to their namespace, fly there (the bag's topics under /sim1/aft)."""
    from oedipus_ros.bag import BagReader
    from oedipus_ros.ros.domain import acquire_domain

    bag = tmp_path / "launched.mcap"
    args = {"record": "true", "flight_end": "124", "bag": str(bag)}
    _, nodes = (_launch_under(launch_api, outer, "oedipus.launch.py", **args) if outer
                else _launch(launch_api, "oedipus.launch.py", **args))
    prefix = f"/{outer}" if outer else ""
    assert {n.namespace for n in nodes} == {f"{prefix}/aft"}
    with acquire_domain(from_env=False) as lease:
        env = {**os.environ, "ROS_DOMAIN_ID": str(lease.domain_id), "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST"}
        bindir = Path(sys.executable).parent
        logs = [tmp_path / f"{n.name}.log" for n in nodes]
        procs = []
        for n, log in zip(nodes, logs):
            with log.open("w") as f:
                procs.append(subprocess.Popen([str(bindir / n.executable), *_ros_args(n, tmp_path)], env=env,
                                              cwd=tmp_path, stdout=f, stderr=subprocess.STDOUT))
        try:
            codes = [p.wait(timeout=120) for p in procs]
        finally:
            for p in procs:
                if p.poll() is None:
                    p.kill()
    for n, rc, log in zip(nodes, codes, logs):
        text = log.read_text(errors="replace")
        assert rc == 0 and "Traceback" not in text, f"{n.name}: exit {rc}\n{text[-2000:]}"
    with BagReader(bag) as r:
        counts = {t: i.message_count for t, i in r.topics().items()}
        assert not r.warnings
    assert counts[f"{prefix}/aft/attitude"] == 3 * 20 + 1  # T+121 .. T+124 at the 20 Hz telemetry rate
    assert counts[f"{prefix}/aft/magnetometer"] == counts[f"{prefix}/aft/attitude"]
    # every topic but the global ones (/clock, /flight/phase) under the launch namespace
    assert not [t for t in counts if t not in ("/clock", "/flight/phase") and not t.startswith(f"{prefix}/aft/")]
