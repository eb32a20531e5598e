"""Replay: bit-identical republication, timing, and the closed loop through a fresh coning node."""

from __future__ import annotations

import time

import pytest
from rclpy.parameter import Parameter

from graph_probe import Probe
from oedipus_ros.bag import BagReader
from oedipus_ros.graph.mission import run_mission, scenario_parameters
from oedipus_ros.nodes.replay_node import replay
from oedipus_ros.scenario import Scenario, load_scenario


@pytest.fixture(scope="module")
def bag(tmp_path_factory):
    path = tmp_path_factory.mktemp("replay") / "run.mcap"
    sc = load_scenario("aft_tether", overrides={"flight.end": "141", "coning.window_s": "5", "record.path": str(path)})
    assert run_mission(sc, record=True).ok
    return path


def _recorded(bag, topic):
    with BagReader(bag) as r:
        return [m.data for m in r.messages([topic])]


def test_replayed_magnetometer_into_fresh_coning_node_reproduces_recorded_coning(bag):
    from oedipus_ros.nodes.coning_node import ConingNode

    with BagReader(bag) as r:
        params = r.manifest()["parameters"]
    sc = Scenario.from_flat(params)
    probes: list = []

    def extra(ctx):
        coning = ConingNode(context=ctx, namespace="/aft", parameter_overrides=scenario_parameters(sc))
        probe = Probe("/aft", context=ctx)
        probes.append(probe)
        return [coning, probe]

    node = replay(bag, rate=200.0, topics_filter=["/aft/magnetometer"], extra_nodes=extra)
    assert node.published == 401 and not node.warnings
    raw = probes[0].raw
    assert raw["coning_measured"] == _recorded(bag, "/aft/coning/measured")
    assert raw["coning_window"] == _recorded(bag, "/aft/coning/window")


def test_replay_republishes_bytes_with_original_timing(bag):
    probes: list = []

    def extra(ctx):
        probes.append(Probe("/aft", context=ctx))
        return probes

    start = time.monotonic()
    node = replay(bag, rate=10.0, start=131.0, end=141.0, topics_filter=["/aft/attitude", "/aft/energy"],
                  extra_nodes=extra)
    wall = time.monotonic() - start
    assert wall >= 0.95  # 10 s of flight at 10x real time
    with BagReader(bag) as r:  # --start / --end select by log time (receive time on the sim clock)
        rec = [m.data for m in r.messages(["/aft/attitude"], start_ns=131 * 10**9, end_ns=141 * 10**9)]
    got = probes[0].raw["attitude"]
    assert got == rec and 195 <= len(rec) <= 211
    assert node.published == 2 * len(rec)


def test_replay_rejects_unknown_topic_and_bad_file(bag, tmp_path):
    from oedipus_ros.errors import BagError
    from oedipus_ros.cli.replay import main

    assert main([str(bag), "--topics", "/nope"]) == 2
    missing = tmp_path / "missing.mcap"
    assert main([str(missing)]) == 2
    with pytest.raises(BagError):
        replay(missing)


# ------------------------------------------------- bad arguments: one line, exit 2


@pytest.mark.parametrize(("argv", "fragment"), [
    (["--rate", "inf"], "--rate: must be a finite number"),
    (["--rate", "nan"], "--rate: must be a finite number"),
    (["--rate", "0"], "--rate: must be a finite number"),
    (["--start", "1e308"], "--start: must be a flight time in [0, 9e+09] s"),
    (["--start", "nan"], "--start: must be a flight time"),
    (["--end", "-1"], "--end: must be a flight time"),
    (["--start", "200", "--end", "150"], "--end: must be greater than --start"),
])
def test_replay_bad_option_is_one_line_exit_2(bag, argv, fragment, capsys):
    from oedipus_ros.cli.replay import main

    assert main([str(bag), *argv]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("oedipus-replay: error: ") and fragment in err, err


def test_replay_of_a_non_ros_mcap_is_one_line_exit_2(tmp_path, capsys):
    import json

    from mcap.writer import Writer

    from oedipus_ros.cli.replay import main

    path = tmp_path / "foreign.mcap"
    with path.open("wb") as f:
        w = Writer(f)
        w.start()
        sid = w.register_schema(name="Pose", encoding="jsonschema", data=b'{"type": "object"}')
        cid = w.register_channel(topic="/pose", message_encoding="json", schema_id=sid)
        w.add_message(channel_id=cid, log_time=10**9, publish_time=10**9, data=json.dumps({"x": 1}).encode())
        w.finish()
    assert main([str(path)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and f"{path}: not a ROS 2 bag: topic /pose" in err, err
