"""The repository as an ament_python package: `ros2 run oedipus_ros <exe>` layouts from pip and colcon.

`ros2 run PKG EXE` asks ament_index_python for PKG's prefix (the first entry of AMENT_PREFIX_PATH
holding ``share/ament_index/resource_index/packages/PKG``) and executes ``<prefix>/lib/PKG/EXE``.
Both ways of installing the repository must give that layout:

- pip (wheel): ``pip install .`` into a fresh venv. Console scripts go to ``bin/``; setup.py adds
  ``lib/oedipus_ros/<exe>`` launchers (executable bit recorded in the wheel) that exec them.
- colcon: ``colcon build`` (colcon from PyPI, the ``test`` extra) writes the console scripts
  themselves to ``install/oedipus_ros/lib/oedipus_ros/`` (setup.cfg ``install_scripts``).

Speed: the fresh venv gets this project with ``--no-deps`` (the wheel is built with build
isolation, as ``pip install .`` does, from pip's cache or PyPI), and sees the running
interpreter's site-packages (numpy, rclpy, ...) through a ``.pth`` path entry placed after its own
site-packages, so its ``oedipus_ros`` is the freshly installed copy. The whole module takes ~15 s.
"""

from __future__ import annotations

import importlib
import os
import shutil
import signal
import subprocess
import sys
import sysconfig
import time
import tomllib
import xml.etree.ElementTree as ET
import zipfile
from pathlib import Path

import pytest

from child_signals import default_sigint

REPO = Path(__file__).resolve().parents[1]
PKG = "oedipus_ros"
PYPROJECT = tomllib.loads((REPO / "pyproject.toml").read_text(encoding="utf-8"))
SCRIPTS: dict[str, str] = PYPROJECT["project"]["scripts"]
NODES = ["tether_node", "payload_node", "magnetometer_node", "coning_node", "flight_sequence_node"]
EXPECTED_SCRIPTS = {
    **{n: f"oedipus_ros.nodes.{n}:main" for n in NODES},
    "recorder_node": "oedipus_ros.nodes.recorder_node:main",
    "visualization_node": "oedipus_ros.nodes.visualization_node:main",
    "coupled_tether_node": "oedipus_ros.nodes.coupled_tether_node:main",
    "tf_node": "oedipus_ros.nodes.tf_node:main",  # live /tf where tf2_msgs exists
    "oedipus-sim": "oedipus_ros.cli.sim:main",
    "oedipus-mission": "oedipus_ros.cli.mission:main",
    "oedipus-replay": "oedipus_ros.cli.replay:main",
    "oedipus-analyze": "oedipus_ros.cli.analyze:main",
    "oedipus-reproduce": "oedipus_ros.cli.reproduce:main",
    "oedipus-sweep": "oedipus_ros.cli.sweep:main",
    "oedipus-fit": "oedipus_ros.cli.fit:main",
    "oedipus-reconstruct": "oedipus_ros.cli.reconstruct:main",
}
PARAMS_FILE = "aft_tether.yaml"
STARTUP_TIMEOUT = 60.0  # s until the node's first message (cold start: imports, scenario build)
SIGINT_TIMEOUT = 20.0  # s from SIGINT to exit
_IGNORED_DIRS = {".git", ".venv", "build", "install", "log", "bags", "dist", "__pycache__", ".pytest_cache"}


# ------------------------------------------------------------------------------------ helpers


def _copy_repo(dst: Path) -> Path:
    """The working tree (tracked or not) without venvs, build outputs and caches."""

    def ignore(directory: str, names: list[str]) -> set[str]:
        out = set()
        for n in names:
            p = Path(directory, n)
            if n in _IGNORED_DIRS or n.endswith(".egg-info") or (p.is_dir() and (p / "pyvenv.cfg").exists()):
                out.add(n)
        return out

    shutil.copytree(REPO, dst, ignore=ignore)
    return dst


def _run(cmd: list[str], *, timeout: float = 300, **kwargs) -> subprocess.CompletedProcess:  # noqa: ANN003
    res = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, **kwargs)
    assert res.returncode == 0, f"{cmd[:4]} failed ({res.returncode}):\n{res.stdout[-4000:]}\n{res.stderr[-4000:]}"
    return res


def _site_packages(prefix: Path) -> Path:
    return Path(sysconfig.get_path("purelib", vars={"base": str(prefix), "platbase": str(prefix)}))


def _package_prefix(monkeypatch: pytest.MonkeyPatch, ament_prefix_path: str) -> Path:
    """What `ros2 run` resolves: ament_index_python with this AMENT_PREFIX_PATH."""
    from ament_index_python.packages import get_package_prefix

    monkeypatch.setenv("AMENT_PREFIX_PATH", ament_prefix_path)
    return Path(get_package_prefix(PKG))


def _check_ament_prefix(prefix: Path) -> None:
    assert (prefix / "share/ament_index/resource_index/packages" / PKG).is_file()
    manifest = prefix / "share" / PKG / "package.xml"
    assert manifest.read_bytes() == (REPO / "package.xml").read_bytes()
    for yaml in (REPO / "config").glob("*.yaml"):
        assert (prefix / "share" / PKG / "config" / yaml.name).is_file(), yaml.name
    for launch_file in (REPO / "launch").glob("*.launch.py"):  # `ros2 launch oedipus_ros <file>`
        assert (prefix / "share" / PKG / "launch" / launch_file.name).is_file(), launch_file.name
    for schema in (REPO / "msgs_json").rglob("*.json"):  # a new subfolder needs a data-files entry
        rel = schema.relative_to(REPO)
        assert (prefix / "share" / PKG / rel).is_file(), f"{rel} not installed (pyproject.toml data-files)"
    for name in SCRIPTS:
        exe = prefix / "lib" / PKG / name
        assert exe.is_file(), f"{exe} missing"
        assert os.access(exe, os.X_OK), f"{exe} is not executable"


def _node_env(ament_prefix_path: str, pythonpath: str | None = None) -> dict[str, str]:
    env = dict(os.environ, AMENT_PREFIX_PATH=ament_prefix_path, ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
    env.pop("PYTHONPATH", None)
    if pythonpath:
        env["PYTHONPATH"] = pythonpath
    assert env.get("ROS_DOMAIN_ID"), "tests/conftest.py sets the test's own ROS_DOMAIN_ID"
    return env


def _run_node_until_it_publishes(exe: Path, params: Path, env: dict[str, str], tmp: Path) -> None:
    """Start `exe --ros-args --params-file params`, receive one of its messages, SIGINT, exit 0."""
    import rclpy
    from rclpy.context import Context
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.qos import HistoryPolicy, QoSProfile

    out, err = tmp / f"{exe.name}.stdout", tmp / f"{exe.name}.stderr"
    ctx = Context()
    rclpy.init(context=ctx)  # this process's ROS_DOMAIN_ID (conftest), like the child's
    node = rclpy.create_node("packaging_probe", context=ctx)
    executor = SingleThreadedExecutor(context=ctx)
    executor.add_node(node)
    got: list[str] = []
    subs: dict[str, object] = {}
    with out.open("w") as fo, err.open("w") as fe:
        proc = subprocess.Popen([str(exe), "--ros-args", "--params-file", str(params)],
                                env=env, cwd=tmp, stdout=fo, stderr=fe, preexec_fn=default_sigint)
    try:
        deadline = time.monotonic() + STARTUP_TIMEOUT
        while not got and proc.poll() is None and time.monotonic() < deadline:
            # Subscribe to every topic the child publishes (its own QoS: latched topics too), and
            # only the child's: a message of any other node on the domain would prove nothing.
            for topic, types in node.get_topic_names_and_types():
                if topic in subs or topic in ("/rosout", "/parameter_events"):
                    continue
                for info in node.get_publishers_info_by_topic(topic):
                    if info.node_name != exe.name:
                        continue
                    pkg, _, cls = types[0].split("/")
                    msg_type = getattr(importlib.import_module(f"{pkg}.msg"), cls)
                    qos = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10,
                                     reliability=info.qos_profile.reliability, durability=info.qos_profile.durability)
                    subs[topic] = node.create_subscription(msg_type, topic, lambda _m, t=topic: got.append(t), qos)
                    break
            executor.spin_once(timeout_sec=0.1)
        running = proc.poll() is None
        if running:
            proc.send_signal(signal.SIGINT)
            try:
                rc = proc.wait(timeout=SIGINT_TIMEOUT)
            except subprocess.TimeoutExpired:
                rc = None
        else:
            rc = proc.returncode
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
        executor.shutdown()
        node.destroy_node()
        rclpy.shutdown(context=ctx)
    stderr = err.read_text(errors="replace")
    log = f"\n--- stdout\n{out.read_text(errors='replace')[-3000:]}\n--- stderr\n{stderr[-3000:]}"
    assert running, f"{exe.name} exited ({proc.returncode}) before publishing{log}"
    assert got, f"{exe.name}: no message within {STARTUP_TIMEOUT:.0f} s (topics seen: {sorted(subs)}){log}"
    assert rc is not None, f"{exe.name} still running {SIGINT_TIMEOUT:.0f} s after SIGINT (killed){log}"
    assert rc == 0, f"{exe.name} exited with {rc} on SIGINT{log}"
    assert "Traceback" not in stderr, f"{exe.name} printed a traceback{log}"


# ---------------------------------------------------------------------- static package checks


def test_console_scripts_are_the_documented_executables():
    assert SCRIPTS == EXPECTED_SCRIPTS


def test_package_xml_is_format_3_ament_python_with_dependencies():
    root = ET.parse(REPO / "package.xml").getroot()
    assert root.tag == "package" and root.get("format") == "3"
    assert root.findtext("name") == PKG
    assert root.findtext("version") == PYPROJECT["project"]["version"]
    assert root.findtext("license") == PYPROJECT["project"]["license"]["text"]
    assert root.find("maintainer") is not None and root.find("maintainer").get("email")
    assert root.findtext("export/build_type") == "ament_python"
    deps = {e.text for e in root.iter() if e.tag in ("depend", "exec_depend")}
    assert {"rclpy", "python3-numpy", "python3-scipy", "python3-yaml"} <= deps
    # Every ROS interface package the code imports is declared.
    imported = set()
    for src in (REPO / PKG).rglob("*.py"):
        for line in src.read_text(encoding="utf-8").splitlines():
            words = line.split()
            if len(words) >= 2 and words[0] in ("from", "import"):
                top = words[1].split(".")[0]
                if top.endswith(("_msgs", "_interfaces")):
                    imported.add(top)
    assert imported <= deps, f"imported but not in package.xml: {sorted(imported - deps)}"


def test_package_xml_parses_with_catkin_pkg():
    from catkin_pkg import package  # test extra (via colcon-ros): a missing one is a failure
    pkg = package.parse_package(str(REPO / "package.xml"))  # validates, raises InvalidPackage
    assert pkg.name == PKG and pkg.package_format == 3
    assert pkg.get_build_type() == "ament_python"


def test_ament_python_files():
    assert (REPO / "resource" / PKG).is_file()
    assert (REPO / "setup.py").is_file() and (REPO / "setup.cfg").is_file()
    import configparser

    cfg = configparser.ConfigParser()
    cfg.read(REPO / "setup.cfg")
    assert cfg.get("develop", "script_dir") == f"$base/lib/{PKG}"
    assert cfg.get("install", "install_scripts") == f"$base/lib/{PKG}"


def test_ensure_ros_environment(monkeypatch):
    from oedipus_ros.ros_env import ensure_ros_environment

    monkeypatch.delenv("AMENT_PREFIX_PATH", raising=False)
    monkeypatch.delenv("ROS_AUTOMATIC_DISCOVERY_RANGE", raising=False)
    ensure_ros_environment()
    assert os.environ["AMENT_PREFIX_PATH"] == sys.prefix
    assert os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] == "LOCALHOST"
    ensure_ros_environment()  # idempotent
    assert os.environ["AMENT_PREFIX_PATH"] == sys.prefix

    monkeypatch.setenv("AMENT_PREFIX_PATH", os.pathsep.join(["/ws/install/oedipus_ros", ""]))
    monkeypatch.setenv("ROS_AUTOMATIC_DISCOVERY_RANGE", "SUBNET")  # the caller's choice is kept
    ensure_ros_environment()
    assert os.environ["AMENT_PREFIX_PATH"] == os.pathsep.join(["/ws/install/oedipus_ros", sys.prefix])
    assert os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] == "SUBNET"


# ------------------------------------------------------------------------------ pip (wheel)


@pytest.fixture(scope="module")
def wheel(tmp_path_factory) -> Path:
    tmp = tmp_path_factory.mktemp("wheel")
    src = _copy_repo(tmp / "src")
    _run([sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", "-w", str(tmp / "dist"), str(src)])
    (whl,) = (tmp / "dist").glob("oedipus_ros-*.whl")
    return whl


@pytest.fixture(scope="module")
def pip_venv(tmp_path_factory, wheel) -> Path:
    """A fresh venv with the wheel installed by pip (no deps: those come from this interpreter)."""
    venv = tmp_path_factory.mktemp("pipvenv") / "venv"
    _run([sys.executable, "-m", "venv", "--without-pip", str(venv)])
    vpy = venv / "bin" / "python"
    _run([sys.executable, "-m", "pip", "--python", str(vpy), "install", "--no-deps", "-q", str(wheel)])
    # Dependencies: this interpreter's site-packages, searched after the venv's own.
    outer = [sysconfig.get_path("purelib"), sysconfig.get_path("platlib")]
    (_site_packages(venv) / "zz_outer_site_packages.pth").write_text("\n".join(dict.fromkeys(outer)) + "\n")
    return venv


def test_wheel_has_ament_layout_with_executable_launchers(wheel):
    with zipfile.ZipFile(wheel) as z:
        infos = {i.filename: i for i in z.infolist()}
        data = f"{PKG}-{PYPROJECT['project']['version']}.data/"
        for name in SCRIPTS:
            info = infos[f"{data}data/lib/{PKG}/{name}"]
            mode = info.external_attr >> 16
            assert mode & 0o111 == 0o111, f"lib/{PKG}/{name} has mode {oct(mode)} in the wheel"
            text = z.read(info).decode()
            assert text.startswith("#!/bin/sh\n") and f'exec "$prefix/bin/{name}" "$@"' in text
        assert f"{data}data/share/ament_index/resource_index/packages/{PKG}" in infos
        assert f"{data}data/share/{PKG}/package.xml" in infos


def test_pip_install_gives_ament_prefix(pip_venv, monkeypatch):
    prefix = _package_prefix(monkeypatch, str(pip_venv))
    assert prefix == pip_venv
    _check_ament_prefix(prefix)
    for name in SCRIPTS:  # the console scripts the launchers exec
        assert os.access(pip_venv / "bin" / name, os.X_OK)


def test_pip_launcher_runs_the_installed_console_script(pip_venv, tmp_path):
    env = _node_env(str(pip_venv))
    code = "import oedipus_ros; print(oedipus_ros.__file__)"
    where = _run([str(pip_venv / "bin/python"), "-c", code], env=env, cwd=tmp_path)  # not the repo as cwd
    assert Path(where.stdout.strip()).is_relative_to(pip_venv), where.stdout
    res = _run([str(pip_venv / "lib" / PKG / "oedipus-sim"), "list"], env=env, cwd=tmp_path, timeout=120)
    assert "aft_tether" in res.stdout.split()


def test_pip_payload_node_starts_publishes_and_stops_on_sigint(pip_venv, tmp_path):
    importlib.import_module("oedipus_ros.nodes.payload_node")  # a broken import fails the test
    env = _node_env(os.pathsep.join([str(pip_venv), sys.prefix]))
    exe = pip_venv / "lib" / PKG / "payload_node"
    _run_node_until_it_publishes(exe, pip_venv / "share" / PKG / "config" / PARAMS_FILE, env, tmp_path)


# ---------------------------------------------------------------------------------- colcon


def _colcon_build(ws: Path, *options: str) -> Path:
    importlib.import_module("colcon_core")  # the test extra: pip install -e '.[test]'
    importlib.import_module("colcon_ros")
    src = _copy_repo(ws / "src" / PKG)
    env = dict(os.environ, COLCON_HOME=str(ws / "colcon_home"))  # no user defaults.yaml
    for var in ("AMENT_PREFIX_PATH", "COLCON_PREFIX_PATH", "PYTHONPATH"):
        env.pop(var, None)
    _run([sys.executable, "-c", "import sys; from colcon_core.command import main; sys.exit(main())",
          "--log-base", str(ws / "log"), "build", "--base-paths", str(src.parent),
          "--build-base", str(ws / "build"), "--install-base", str(ws / "install"), *options], env=env, cwd=ws)
    return ws / "install" / PKG


@pytest.fixture(scope="module")
def colcon_install(tmp_path_factory) -> Path:
    return _colcon_build(tmp_path_factory.mktemp("colcon_ws"))


def _colcon_env(install: Path) -> tuple[str, str]:
    """AMENT_PREFIX_PATH and PYTHONPATH as `source install/setup.sh` gives on top of this venv."""
    return os.pathsep.join([str(install), sys.prefix]), str(_site_packages(install))


def test_colcon_build_gives_ament_prefix(colcon_install, monkeypatch):
    ament, _ = _colcon_env(colcon_install)
    prefix = _package_prefix(monkeypatch, ament)
    assert prefix == colcon_install
    _check_ament_prefix(prefix)
    for name in SCRIPTS:  # the console scripts themselves, not the wheel's sh launchers
        first = (prefix / "lib" / PKG / name).read_text().splitlines()[0]
        assert first.startswith("#!") and "python" in first, first


def test_colcon_executable_runs_the_installed_copy(colcon_install, tmp_path):
    ament, pythonpath = _colcon_env(colcon_install)
    env = _node_env(ament, pythonpath)
    code = "import oedipus_ros; print(oedipus_ros.__file__)"
    where = _run([sys.executable, "-c", code], env=env, cwd=tmp_path)  # not the repo as cwd
    assert Path(where.stdout.strip()).is_relative_to(colcon_install), where.stdout
    res = _run([str(colcon_install / "lib" / PKG / "oedipus-sim"), "list"], env=env, cwd=tmp_path, timeout=120)
    assert "aft_tether" in res.stdout.split()


def test_colcon_payload_node_starts_publishes_and_stops_on_sigint(colcon_install, tmp_path):
    importlib.import_module("oedipus_ros.nodes.payload_node")  # a broken import fails the test
    ament, pythonpath = _colcon_env(colcon_install)
    exe = colcon_install / "lib" / PKG / "payload_node"
    params = colcon_install / "share" / PKG / "config" / PARAMS_FILE
    _run_node_until_it_publishes(exe, params, _node_env(ament, pythonpath), tmp_path)


def test_colcon_symlink_install(tmp_path, monkeypatch):
    """`colcon build --symlink-install` (setup.py develop from colcon's build directory) works too."""
    install = _colcon_build(tmp_path, "--symlink-install")
    prefix = _package_prefix(monkeypatch, os.pathsep.join([str(install), sys.prefix]))
    assert prefix == install
    _check_ament_prefix(prefix)
    # What `source install/setup.sh` puts on PYTHONPATH for a symlink install: the build directory.
    env = _node_env(os.pathsep.join([str(install), sys.prefix]), str(tmp_path / "build" / PKG))
    where = _run([sys.executable, "-c", "import oedipus_ros; print(oedipus_ros.__file__)"], env=env, cwd=tmp_path)
    assert Path(where.stdout.strip()).resolve().is_relative_to(tmp_path / "src"), where.stdout
    res = _run([str(install / "lib" / PKG / "oedipus-sim"), "list"], env=env, cwd=tmp_path, timeout=120)
    assert "aft_tether" in res.stdout.split()
