"""oedipus-sim command line: machine-readable output and clean errors (no tracebacks)."""

from __future__ import annotations

import csv
import json

import numpy as np
import pytest

from oedipus_ros.cli.sim import main

SHORT = ["--set", "flight.end=200", "--set", "booms.n_modes=1"]


def test_run_json_summary_and_csv(tmp_path, capsys):
    out_csv = tmp_path / "run.csv"
    assert main(["run", "aft_tether", *SHORT, "--json", "--csv", str(out_csv)]) == 0
    s = json.loads(capsys.readouterr().out)
    assert s["scenario"] == "aft_tether"
    assert s["parameters"]["flight.end"] == 200.0
    assert abs(s["metrics"]["tipoff_coning_deg"] - 3.5) < 1e-9
    assert np.isnan(s["metrics"]["at"]["T+800"]["coning_deg"])  # outside the run
    assert s["performance"]["sim_s_per_wall_s"] > 0
    with out_csv.open() as fh:
        rows = list(csv.DictReader(fh))
    assert float(rows[0]["flight_time_s"]) == 121.0
    assert abs(float(rows[-1]["flight_time_s"]) - 200.0) < 1e-9
    assert abs(np.degrees(float(rows[0]["coning_half_angle_rad"])) - 3.5) < 1e-9


def test_modes_json(capsys):
    assert main(["modes", "aft_free", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["nutation"]["growth_rate_1_s"] > 0 and not out["nutation"]["stable"]
    assert len(out["clamped_hub"]) == 12


@pytest.mark.parametrize(
    ("argv", "fragment"),
    [
        (["run", "aft_free", "--set", "tether.tensoin=2"], "tether.tensoin"),
        (["run", "aft_free", "--set", "booms.n_modes=99"], "0..20"),
        (["run", "no_such_scenario"], "no_such_scenario"),
        (["modes", "aft_free", "--set", "spin.rate_rev_s=-1"], "spin.rate_rev_s"),
    ],
)
def test_bad_input_exits_2_with_message_not_traceback(argv, fragment, capsys):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert fragment in err and "Traceback" not in err
    assert err.startswith("oedipus-sim: error:")


def test_integration_failure_exits_3(monkeypatch, capsys):
    """The CLI maps the core's IntegrationError to exit 3 with its message (the core's
    detection itself is tested in test_stepping_and_errors.py)."""
    from oedipus_ros.errors import IntegrationError
    from oedipus_ros.scenario import Simulation

    def boom(self):
        raise IntegrationError("non-finite state at t = 12.5 s after separation", time=12.5, reason="non-finite state")

    monkeypatch.setattr(Simulation, "run", boom)
    assert main(["run", "aft_free"]) == 3
    err = capsys.readouterr().err
    assert "integration failed" in err and "t = 12.5" in err and "Traceback" not in err


# ------------------------------------------------------------------------------- oedipus-mission


def test_mission_short_flight_with_an_empty_coning_window_topic(tmp_path, capfd):
    """A flight that ends before the first coning window records that topic with
    no messages; the mission summary and oedipus-analyze must not crash on it (was KeyError 'x')."""
    from oedipus_ros.bag import BagReader
    from oedipus_ros.cli import analyze, mission

    bag = tmp_path / "short.mcap"
    assert mission.main(["aft_tether", "--set", "flight.end=125", "--set", f"record.path={bag}"]) == 0
    with BagReader(bag) as r:
        assert r.topics()["/aft/coning/window"].message_count == 0  # the premise of the test
    out = capfd.readouterr().out  # capfd: the events executor needs a real stderr (faulthandler)
    summary = json.loads((tmp_path / "short.summary.json").read_text())
    assert summary["magnetometer"]["growth"] is None and summary["true"]["tipoff_coning_deg"] == pytest.approx(3.5)
    assert f"bag: {bag}" in out
    assert analyze.main([str(bag)]) == 0
    assert "Traceback" not in capfd.readouterr().err


def test_mission_ctrl_c_is_one_line_and_exit_130(tmp_path):
    """SIGINT mid-flight -> `oedipus-mission: interrupted`, exit 130, no traceback
    and no node-callback error log. A real process and signal; SIGINT reset in the child."""
    import os
    import signal
    import subprocess
    import sys
    import threading
    import time
    from pathlib import Path

    from child_signals import default_sigint

    repo = Path(__file__).resolve().parents[2]
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(repo), os.environ.get("PYTHONPATH", "")])}
    proc = subprocess.Popen([sys.executable, "-m", "oedipus_ros.cli.mission", "aft_tether", "--hold-at", "125",
                             "--set", f"record.path={tmp_path / 'int.mcap'}"], env=env, cwd=tmp_path,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, preexec_fn=default_sigint)
    lines: list[str] = []
    reader = threading.Thread(target=lambda: lines.extend(proc.stderr), daemon=True)
    reader.start()
    try:
        # --hold-at: the mission holds the graph mid-flight and says so; the signal lands there
        deadline = time.monotonic() + 300
        while not any("holding at T+" in ln for ln in lines) and proc.poll() is None and time.monotonic() < deadline:
            time.sleep(0.05)
        assert proc.poll() is None, "".join(lines)
        assert any("holding at T+" in ln for ln in lines), "the mission did not reach T+125 within 300 s"
        proc.send_signal(signal.SIGINT)
        proc.wait(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    reader.join(timeout=10)
    err = "".join(lines)
    assert proc.returncode == 130, err
    assert err.strip().splitlines()[-1] == "oedipus-mission: interrupted", err
    assert "Traceback" not in err and "KeyboardInterrupt" not in err and "Exception in" not in err, err


def test_keys_markdown_is_generated_from_the_schema(capsys):
    """`oedipus-sim keys --markdown`: one well-formed table row per schema key, nothing kept by hand."""
    import re

    from oedipus_ros.scenario import describe_keys

    assert main(["keys", "--markdown"]) == 0
    lines = capsys.readouterr().out.strip().splitlines()
    assert lines[0].startswith("| key | type | default |") and set(lines[1]) <= {"|", "-"}
    rows = [re.split(r"(?<!\\)\|", ln)[1:-1] for ln in lines[2:]]
    assert all(len(r) == 6 for r in rows), [r for r in rows if len(r) != 6][:3]
    keys = [r[0].strip().strip("`") for r in rows]
    assert keys == [k.key for k in describe_keys()] and len(set(keys)) == len(keys)
    assert "tether.history_csv" in keys and "graph.step" in keys


# ------------------------------------------------------------------------------- oedipus-reproduce

def test_reproduce_a_failed_graph_run_is_one_line_and_exit_3(tmp_path, monkeypatch, capsys):
    """A graph run that fails (a node's integration failure) ends oedipus-reproduce with exit 3 and
    one line naming the run and the node's reason, not a traceback."""
    from types import SimpleNamespace

    from oedipus_ros.cli import _reproduction_runs as runs
    from oedipus_ros.cli.reproduce import main as reproduce

    failed = SimpleNamespace(ok=False, failure="payload_node: integration failed at flight time 125.0 s")
    monkeypatch.setattr(runs, "run_mission", lambda scenario, **kw: failed)
    code = reproduce(["--out", str(tmp_path / "docs"), "--bags", str(tmp_path / "bags"), "--coupled-only"])
    err = capsys.readouterr().err
    assert code == 3, err
    assert "Traceback" not in err
    assert err.strip().splitlines()[-1] == ("oedipus-reproduce: error: graph run coupled_flight failed: "
                                            "payload_node: integration failed at flight time 125.0 s"), err
