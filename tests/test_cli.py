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
    from oedipus_ros.dynamics import IntegrationError
    from oedipus_ros.scenario import Simulation

    def boom(self):
        raise IntegrationError("non-finite state at t = 12.5 s after separation", time=12.5, reason="non-finite state")

    monkeypatch.setattr(Simulation, "run", boom)
    assert main(["run", "aft_free"]) == 3
    err = capsys.readouterr().err
    assert "integration failed" in err and "t = 12.5" in err and "Traceback" not in err
