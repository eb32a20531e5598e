"""Energy-bookkept coupled runs: ``run_energy``, ``oedipus-sim run --energy / line.beads``, and
the coupled rows of the core sweep. Short flights only (seconds after separation).

Physics checks (independent of the code's earlier output): each payload's energy balance (attachment
work + tidal work = its energy change + boom dissipation; the forward with thrust, spool, brake and
wire), a line through both mass centres does no work on either attitude (zero torque), and the
lumped-line kernel with N = 0 gives the massless line's (simulate_coupled) history.
"""

from __future__ import annotations

import csv
import json
import math
import textwrap

import numpy as np
import pytest

from oedipus_ros.cli.sim import main as sim_main
from oedipus_ros.scenario import ScenarioError, load_scenario
from oedipus_ros.scenario.coupled_build import ENERGY_COLUMNS, build_coupled_simulation, energy_columns, run_energy
from oedipus_ros.sweep import loads_sweep, prepare, read_table, run_sweep

START = 121.0  # the short runs' own start of separation, not the file's default
SHORT = {"flight.separation_start": START, "flight.end": 129.0}  # 8 s of flight after separation at T+121


def _sim(**over):  # noqa: ANN003, ANN202
    return build_coupled_simulation(load_scenario("coupled_flight", overrides={**SHORT, **over}))


@pytest.fixture(scope="module")
def offset_run():  # noqa: ANN201
    return run_energy(_sim(**{"separation.attachment_aft": [0.18, 0.0, 0.5],
                              "separation.attachment_forward": [0.146, 0.0, -0.6]}))


def test_per_body_energy_balances_close(offset_run) -> None:  # noqa: ANN001
    e = energy_columns(offset_run)
    # the aft exchanges several J with the line in 8 s (recoil of the springs); the balance closes to ~1e-5 J
    assert abs(e["aft_attach_work_J"]) > 1.0
    assert abs(e["aft_balance_residual_J"]) < 1e-4 * abs(e["aft_attach_work_J"])
    assert abs(e["forward_balance_residual_J"]) < 1e-4 * abs(e["thrust_work_J"])
    # the attitude share: attachment work minus the mass-centre work = rotational + vibrational + boom loss
    assert abs(e["aft_attitude_work_J"]) > 1e-3
    assert abs(e["aft_attitude_residual_J"]) < 1e-2 * abs(e["aft_attitude_work_J"])


def test_line_through_the_mass_centres_does_no_attitude_work() -> None:
    e = energy_columns(run_energy(_sim(**{"separation.attachment_aft": [0.0, 0.0, 0.0],
                                          "separation.attachment_forward": [0.0, 0.0, 0.0]})))
    assert abs(e["aft_attach_work_J"]) > 1.0
    assert abs(e["aft_attitude_work_J"]) < 1e-4
    # with no torque from the line the aft attitude energy changes only by its boom loss (gravity gradient ~0)
    assert abs(e["aft_rotational_change_J"] + e["aft_vibrational_change_J"] + e["aft_boom_dissipation_J"]) < 1e-4


def test_zero_beads_is_the_massless_line(offset_run) -> None:  # noqa: ANN001
    sim = offset_run.sim
    ref = sim.run()  # simulate_coupled: the massless line with its taut/slack events
    h = offset_run.history
    assert offset_run.beads == 0 and offset_run.protocol == "separation"
    np.testing.assert_allclose(h.t, ref.t)
    for a, b in ((h.aft, ref.aft), (h.forward, ref.forward)):
        np.testing.assert_allclose(a.coning, b.coning, atol=1e-7)
        np.testing.assert_allclose(a.deviation, b.deviation, atol=1e-7)
    np.testing.assert_allclose(h.length, ref.length, rtol=1e-8)


def test_beads_from_the_spool_stop_protocol() -> None:
    # a low shut-off rate and a strong brake stop the spool within 7 s (T+128), so the protocol fits a short flight
    sim = _sim(**{"thrust.shutoff_rate": 20.0, "spool.brake_torque": 1.0, "flight.end": 131.0, "line.beads": 2,
                  "line.beads_from": "spool_stop"})
    run = run_energy(sim)
    stop = next(e.t for e in run.history.events if e.kind == "spool_stop")
    assert run.beads == 2 and run.energy_from_flight_time == pytest.approx(stop + START)
    assert run.lumped.model.n_beads == 2
    assert np.all(np.diff(run.history.t) > 0) and run.history.t[-1] == pytest.approx(10.0)
    e = energy_columns(run)
    assert abs(e["aft_balance_residual_J"]) < 1e-3 and abs(e["forward_balance_residual_J"]) < 1e-3
    assert e["thrust_work_J"] == 0.0  # the window starts after the thrust phase
    # the brake holds from the stop on: no slip in the beaded part, and no brake work there
    assert not [ev for ev in run.lumped.events if ev.kind == "spool_slip"] and e["brake_work_J"] == 0.0


def test_spool_stop_protocol_needs_a_stop() -> None:
    with pytest.raises(ScenarioError, match="line.beads_from"):
        run_energy(_sim(**{"line.beads": 1, "line.beads_from": "spool_stop", "flight.end": 124.0}))


def test_sim_run_energy_json_and_csv(tmp_path, capsys) -> None:  # noqa: ANN001
    csv_path = tmp_path / "e.csv"
    assert sim_main(["run", "coupled_flight", "--set", "flight.separation_start=121", "--set", "flight.end=125",
                     "--energy", "--json", "--csv", str(csv_path)]) == 0
    s = json.loads(capsys.readouterr().out)
    assert set(ENERGY_COLUMNS) <= set(s["energy"])
    assert s["tether"]["beads"] == 0 and {"aft", "forward", "performance"} <= set(s)
    with csv_path.open() as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == 9 and "attach_power_aft_J" in rows[0] and "forward_coning_half_angle_rad" in rows[0]
    assert float(rows[-1]["attach_power_aft_J"]) == pytest.approx(s["energy"]["aft_attach_work_J"], rel=1e-9)


def test_sim_run_text_output(capsys) -> None:  # noqa: ANN001
    assert sim_main(["run", "coupled_flight", "--set", "flight.separation_start=121", "--set", "flight.end=124",
                     "--energy"]) == 0
    out = capsys.readouterr().out
    assert "energy bookkeeping, T+121.0 s" in out and "aft_attach_work" in out and "balance residuals" in out


def test_sim_run_massless_default_unchanged(capsys) -> None:  # noqa: ANN001
    assert sim_main(["run", "coupled_flight", "--set", "flight.separation_start=121", "--set", "flight.end=124",
                     "--json"]) == 0
    s = json.loads(capsys.readouterr().out)
    assert "energy" not in s and "tether" in s


def test_sim_run_bad_protocol_is_exit_2(capsys) -> None:  # noqa: ANN001
    assert sim_main(["run", "coupled_flight", "--set", "line.beads_from=later"]) == 2
    assert "line.beads_from" in capsys.readouterr().err


def test_coupled_sweep_rows(tmp_path) -> None:  # noqa: ANN001
    text = textwrap.dedent(f"""
        scenario: coupled_flight
        set:
          flight.separation_start: 121
          flight.end: 125
        grid:
          separation.attachment_aft: [[0, 0, 0], [0.18, 0, 0.5]]
        metrics:
          report_times: [123, 125]
        output: {tmp_path / 'rows.csv'}
    """)
    plan = prepare(loads_sweep(text))
    names = [c.name for c in plan.columns]
    assert {"forward_coning_T125_deg", "forward_deviation_max_deg", "beads", "beads_from", *ENERGY_COLUMNS} <= set(names)
    res = run_sweep(plan, workers=1, progress=False)
    assert res.complete and res.failed == 0
    rows = read_table(tmp_path / "rows.csv")
    by = {json.loads(r["separation.attachment_aft"])[0]: r for r in rows}
    # the rows equal a direct run of the same case (regression of the row plumbing, not physics)
    direct = energy_columns(run_energy(_sim(**{"flight.end": 125.0, "separation.attachment_aft": [0.18, 0.0, 0.5]})))
    for k in ("aft_attach_work_J", "aft_attitude_work_J", "forward_attach_work_J", "brake_work_J"):
        assert float(by[0.18][k]) == pytest.approx(direct[k], rel=1e-6, abs=1e-9)
    assert abs(float(by[0.0]["aft_attitude_work_J"])) < 1e-4 < abs(float(by[0.18]["aft_attitude_work_J"]))
    assert math.isfinite(float(by[0.0]["forward_coning_T125_deg"]))


def test_plain_sweep_rows_unchanged() -> None:
    text = textwrap.dedent("""
        scenario: aft_tether
        grid:
          tether.tension: [0.5, 1.0]
        output: sweeps/never_written.csv
    """)
    names = [c.name for c in prepare(loads_sweep(text)).columns]
    assert "forward_coning_T800_deg" not in names and "aft_attach_work_J" not in names
