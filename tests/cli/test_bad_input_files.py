"""Bad input files and values: each is refused with one line (exit 2) before a run starts, in
bounded time and memory, or the run refuses to report NaN; files are not shared by two runs.

The commands are called in-process where the refusal happens before any ROS node exists (their
``main`` returns the exit status and prints the line), and as real processes where the item is
about the process (an environment variable read by rcl, a lock held by another process).
"""

from __future__ import annotations

import struct
import subprocess
import sys
import tracemalloc
from pathlib import Path

import pytest

from reliability_helpers import ROOT, child_env


def one_error_line(err: str) -> str:
    """The single non-empty line of ``err`` (the assertion shows all of it otherwise)."""
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1, err[-3000:]
    assert "Traceback" not in err
    return lines[0]


def alias_bomb(levels: int = 9, width: int = 9) -> str:
    """``levels`` anchors of ``width`` aliases each: ``width ** levels`` strings from ``levels`` lines."""
    lines = [f"a0: &a0 [{', '.join(['lol'] * width)}]"]
    lines += [f"a{i}: &a{i} [{', '.join([f'*a{i - 1}'] * width)}]" for i in range(1, levels)]
    return "\n".join(lines) + "\n"


# -- YAML alias bombs: every YAML input is bounded ------------------------------------------------

@pytest.fixture()
def bomb(tmp_path: Path) -> Path:
    p = tmp_path / "bomb.yaml"
    p.write_text(alias_bomb())
    return p


def test_alias_bomb_is_refused_by_the_loader_in_bounded_memory():
    from oedipus_ros.scenario import ScenarioError
    from oedipus_ros.yamlload import MAX_NODES, load_yaml

    tracemalloc.start()
    try:
        with pytest.raises(ScenarioError, match=f"expands to more than {MAX_NODES} values"):
            load_yaml(alias_bomb(), error=ScenarioError)
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    assert peak < 200 * 2**20, f"peak {peak / 2**20:.0f} MiB while refusing a 9-line file"


def test_aliases_within_the_limit_still_load():
    from oedipus_ros.scenario import ScenarioError
    from oedipus_ros.yamlload import load_yaml

    value, _ = load_yaml("v: &v [1, 2, 3]\nw: *v\n", error=ScenarioError)
    assert value == {"v": [1, 2, 3], "w": [1, 2, 3]}


@pytest.mark.parametrize("command", ["oedipus-sim", "oedipus-mission", "tether_node", "oedipus-sweep"])
def test_alias_bomb_is_one_line_and_exit_2_in_every_command(command, bomb, tmp_path, capsys):
    if command == "oedipus-sim":
        from oedipus_ros.cli.sim import main

        rc = main(["run", str(bomb)])
    elif command == "oedipus-mission":
        from oedipus_ros.cli.mission import main

        rc = main([str(bomb)])
    elif command == "tether_node":  # the node's --params-file is checked before rclpy.init
        from oedipus_ros.nodes.tether_node import main

        rc = main(["--ros-args", "--params-file", str(bomb)])
    else:
        from oedipus_ros.cli.sweep import main

        sweep = tmp_path / "sweep.yaml"
        sweep.write_text(f"scenario: aft_free\ngrid:\n  tether.tension: [1, 2]\n{alias_bomb()}")
        rc = main([str(sweep), "--dry-run"])
    assert rc == 2
    assert "expands to more than" in one_error_line(capsys.readouterr().err)


def test_a_command_line_value_may_not_use_aliases(capsys):
    from oedipus_ros.cli.sim import main

    assert main(["run", "aft_free", "--set", "field.direction=[&x 1, *x, *x]"]) == 2
    assert "aliases" in one_error_line(capsys.readouterr().err)


# -- ROS_DOMAIN_ID for a node executable ------------------------------------------------------------

def test_node_executable_with_a_text_domain_id_exits_2_with_one_line(tmp_path):
    res = subprocess.run([sys.executable, "-m", "oedipus_ros.nodes.tether_node", "--ros-args", "--params-file",
                          str(ROOT / "config" / "aft_tether.yaml")], env=child_env(ROS_DOMAIN_ID="abc"),
                         cwd=tmp_path, capture_output=True, text=True, timeout=120)
    assert res.returncode == 2, res.stderr[-3000:]
    assert one_error_line(res.stderr) == "error: ROS_DOMAIN_ID='abc' is not an integer (allowed 0..101)"


def test_node_executable_with_a_domain_id_out_of_range_exits_2(monkeypatch, capsys):
    from oedipus_ros.nodes.tether_node import main

    monkeypatch.setenv("ROS_DOMAIN_ID", "300")
    assert main(["--ros-args", "--params-file", str(ROOT / "config" / "aft_tether.yaml")]) == 2
    assert one_error_line(capsys.readouterr().err) == "error: ROS_DOMAIN_ID=300 is out of range; allowed 0..101"


# -- output size, directions and NaN results ---------------------------------------------------------

def test_a_sample_interval_that_would_exhaust_memory_is_refused_before_the_run(capsys):
    from oedipus_ros.cli.sim import main

    assert main(["run", "aft_tether", "--set", "output.sample_dt=1e-6"]) == 2
    line = one_error_line(capsys.readouterr().err)
    assert "output.sample_dt: 1e-06 s gives 679000001 samples over the 679 s run; at most 1000000 are allowed" in line


@pytest.mark.parametrize("key", ["field.direction", "thrust.direction", "spool.axis"])
def test_a_direction_too_short_to_normalise_is_refused(key):
    from oedipus_ros.scenario import ScenarioError, load_scenario

    scenario = "aft_free" if key == "field.direction" else "coupled_flight"
    with pytest.raises(ScenarioError, match=rf"{key}: \[1e-170, 0, 0\] is too short to be normalised"):
        load_scenario(scenario, overrides={key: "[1e-170, 0, 0]"})
    load_scenario(scenario, overrides={key: "[5e-5, 0, 2e-5]"})  # a field in tesla is still a direction


def test_a_run_whose_state_goes_nan_does_not_exit_0(monkeypatch, tmp_path, capsys):
    from oedipus_ros.cli.sim import main
    from oedipus_ros.dynamics.integrate import Trajectory

    real = Trajectory.deviation
    monkeypatch.setattr(Trajectory, "deviation", property(lambda self: real.func(self) * float("nan")))
    summary = tmp_path / "s.json"
    assert main(["run", "aft_free", "--set", "flight.end=125", "--summary", str(summary)]) == 3
    assert "deviation went non-finite" in one_error_line(capsys.readouterr().err)
    assert not summary.exists()


# -- tension-history CSVs ----------------------------------------------------------------------------

@pytest.mark.parametrize("text, reason", [
    ("", "is empty; a tension history needs a header row"),
    ("\n\n", "is empty"),
    ("flight_time_s,tension_N\n", "needs at least 2 (time, tension) rows"),
    ("flight_time_s,tension_N\n1,2,3\n4,5\n", "is not a valid CSV: Line #2 (got 3 columns instead of 2)"),
    ("\xff\xfe", "not UTF-8 text"),
    ("flight_time_s,tension_N\n1000,1\n2000,1\n", "lie wholly outside the flight T+121 .. T+800 s"),
    ("flight_time_s,tension_N\n0,1\n100,1\n", "lie wholly outside the flight"),
])
def test_a_bad_tension_history_is_one_line_and_exit_2(text, reason, tmp_path, capsys):
    from oedipus_ros.cli.sim import main

    csv = tmp_path / "h.csv"
    csv.write_bytes(text.encode("latin-1"))
    assert main(["run", "aft_tether", "--set", f"tether.history_csv={csv}"]) == 2
    line = one_error_line(capsys.readouterr().err)
    assert "tether.history_csv" in line and reason in line, line


def test_a_sweep_validates_every_tension_history_before_any_case_runs(tmp_path, capsys):
    from oedipus_ros.cli.sweep import main

    good, empty = tmp_path / "good.csv", tmp_path / "empty.csv"
    good.write_text("flight_time_s,tension_N\n121,1\n800,1\n")
    empty.write_bytes(b"")
    sweep = tmp_path / "sweep.yaml"
    sweep.write_text(f"scenario: aft_tether\ngrid:\n  tether.history_csv: [{good}, {empty}]\n"
                     f"output: {tmp_path / 'out.csv'}\n")
    assert main([str(sweep)]) == 2
    line = one_error_line(capsys.readouterr().err)
    assert "grid.tether.history_csv" in line and "empty.csv is empty" in line, line
    assert not (tmp_path / "out.csv").exists()  # nothing ran


# -- one recording per bag path ------------------------------------------------------------------------

def _clock_bag(path: Path, stamps: range, *, overwrite: bool = False):
    """A BagWriter on ``path`` with /clock messages at ``stamps`` (s) written, left open."""
    from oedipus_ros.bag.writer import BagWriter

    w = BagWriter(path, overwrite=overwrite)
    w.add_topic("/clock", "rosgraph_msgs/msg/Clock")
    for s in stamps:  # CDR little-endian: encapsulation header, then builtin_interfaces/Time (sec, nanosec)
        w.write("/clock", b"\x00\x01\x00\x00" + struct.pack("<iI", s, 0), log_time_ns=s * 10**9)
    return w


def test_a_second_overwrite_of_a_bag_being_recorded_is_refused_and_the_first_bag_is_intact(tmp_path):
    from oedipus_ros.errors import BagError
    from reliability_helpers import read_bag_both_ways

    bag = tmp_path / "run.mcap"
    first = _clock_bag(bag, range(100, 150), overwrite=True)
    try:
        with pytest.raises(BagError, match="is being recorded by another run"):
            _clock_bag(bag, range(5), overwrite=True)
    finally:
        first.close()
    assert read_bag_both_ways(bag) == {"/clock": 50}
    _clock_bag(bag, range(3), overwrite=True).close()  # the lock went with the first writer
    assert read_bag_both_ways(bag) == {"/clock": 3}


def test_mission_overwrite_onto_a_bag_being_recorded_exits_2_with_one_line(tmp_path):
    from reliability_helpers import mission_cmd

    bag = tmp_path / "run.mcap"
    first = _clock_bag(bag, range(100, 110), overwrite=True)  # another run, recording now
    try:
        res = subprocess.run(mission_cmd("aft_tether", "--overwrite", "--set", f"record.path={bag}", "--set",
                                         "flight.end=141"), env=child_env(ROS_DOMAIN_ID=None), cwd=tmp_path,
                             capture_output=True, text=True, timeout=300)
    finally:
        first.close()
    assert res.returncode == 2, res.stderr[-3000:]
    assert "is being recorded by another run" in one_error_line(res.stderr)


def test_mission_hold_at_outside_the_flight_is_one_line_and_exit_2(capsys):
    from oedipus_ros.cli.mission import main

    assert main(["aft_tether", "--hold-at", "50"]) == 2
    assert one_error_line(capsys.readouterr().err).endswith(
        "--hold-at: 50 is outside the flight; expected a flight time in [121, 800) s")
