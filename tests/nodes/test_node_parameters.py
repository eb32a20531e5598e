"""Nodes accept and refuse parameters exactly as the commands do (real node processes).

A refused argument must end the process at once with one line and exit 2 (on main some were silently
ignored, so the node would wait for /clock for ever: every start here is bounded by a timeout). An
accepted one is read back from the running node through its parameter service.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
PARAMS = str(ROOT / "config" / "aft_tether.yaml")


def _node(name: str, *ros_args: str) -> subprocess.Popen:
    env = {**os.environ, "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST", "PYTHONPATH": str(ROOT)}
    return subprocess.Popen([sys.executable, "-m", f"oedipus_ros.nodes.{name}", "--ros-args", *ros_args],
                            env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))


def _refused(name: str, *ros_args: str) -> str:
    proc = _node(name, *ros_args)
    try:
        _, err = proc.communicate(timeout=90)
    finally:
        if proc.poll() is None:  # accepted: the node waits for /clock
            proc.kill()
            proc.communicate()
    assert proc.returncode == 2, f"exit {proc.returncode}: {err[-2000:]}"
    assert err.count("\n") == 1 and "Traceback" not in err and "RCLError" not in err, err[-2000:]
    return err


@pytest.mark.parametrize(
    ("args", "fragments"),
    [
        (["-p", "tether.tensoin:=2.0"], ["tether.tensoin: unknown key; did you mean 'tether.tension'?", "-p"]),
        (["-p", "tether.tension:=-1"], ["tether.tension: -1 is out of range; expected a number in [0, 10] N"]),
        (["-p", "tether.tension:=-1.5"], ["tether.tension: -1.5 is out of range"]),
        (["-p", "booms.n_modes:=2.5"], ["booms.n_modes: expected an integer in 0..20, got a float 2.5"]),
        (["-p", "tether.tension"], ["-p tether.tension: expected NAME:=VALUE"]),
        (["--params-file", "/nonexistent/params.yaml"], ["/nonexistent/params.yaml: no such parameter file"]),
    ],
)
def test_bad_command_line_parameters_are_refused_like_the_commands(args, fragments):
    err = _refused("payload_node", "--params-file", PARAMS, *args)
    for f in fragments:
        assert f in err, err


@pytest.mark.parametrize(
    ("text", "fragments"),
    [
        ("/**:\n  ros__parameters:\n    tether:\n      tension: 1.0\n      tension: 2.0\n",
         [":5: tether.tension: is given twice (lines 4 and 5)"]),
        ("/**:\n  ros__parameters:\n    tether: {tension: [1.0\n", ["malformed YAML", "line 3"]),
        ("- 1\n- 2\n", ["top level must be a mapping"]),
        ("/**:\n  ros__parameters:\n    tether: {tension: 11}\n", [":3: tether.tension: 11 is out of range"]),
        ("/**:\n  ros__parameters:\n    tether: {tensio: 1}\n", [":3: tether.tensio: unknown key; did you mean"]),
    ],
)
def test_bad_parameter_files_are_refused_in_one_line(tmp_path, text, fragments):
    p = tmp_path / "params.yaml"
    p.write_text(text)
    err = _refused("tether_node", "--params-file", str(p))
    assert str(p) in err, err
    for f in fragments:
        assert f in err, err


def _get_parameters(node: str, names: list[str], proc: subprocess.Popen, timeout: float = 90.0) -> list:
    import rclpy
    from rcl_interfaces.srv import GetParameters
    from rclpy.context import Context
    from rclpy.parameter import parameter_value_to_python

    ctx = Context()
    rclpy.init(context=ctx)
    try:
        probe = rclpy.create_node("param_probe", context=ctx)
        client = probe.create_client(GetParameters, f"/{node}/get_parameters")
        end = time.monotonic() + timeout
        while not client.wait_for_service(timeout_sec=0.5):
            assert proc.poll() is None, proc.communicate()[1][-2000:]
            assert time.monotonic() < end, f"{node} never offered its parameter service"
        future = client.call_async(GetParameters.Request(names=names))
        from rclpy.executors import SingleThreadedExecutor

        ex = SingleThreadedExecutor(context=ctx)
        ex.add_node(probe)
        ex.spin_until_future_complete(future, timeout_sec=timeout)
        assert future.done(), "no answer from the parameter service"
        return [parameter_value_to_python(v) for v in future.result().values]
    finally:
        rclpy.shutdown(context=ctx)


def test_integers_are_accepted_for_number_keys_as_the_commands_accept_them(tmp_path):
    p = tmp_path / "params.yaml"
    p.write_text("/**:\n  ros__parameters:\n    scenario: {name: ints}\n    tether: {tension: 1}\n"
                 "    field: {direction: [0, 0, 1]}\n    payload: {mass: 131}\n")
    proc = _node("tether_node", "--params-file", str(p), "-p", "tether.residual_tension:=0", "-p", "flight.end:=130")
    try:
        values = _get_parameters("tether_node", ["tether.tension", "tether.residual_tension", "flight.end"], proc)
        assert values == [1, 0, 130]
        # field.direction and payload.mass are valid keys of the file, but not the tether node's parameters:
        # it does not use them (the service answers nothing for names the node does not have)
        assert _get_parameters("tether_node", ["field.direction", "payload.mass"], proc) == []
        proc.send_signal(signal.SIGINT)
        _, err = proc.communicate(timeout=60)
        assert proc.returncode == 0, err[-2000:]
        assert "Traceback" not in err, err[-2000:]
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()
