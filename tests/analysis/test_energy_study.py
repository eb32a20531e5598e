"""The energy study on tiny hand-made sweep tables: no flights.

The computed study (oedipus_ros.analysis.energy_study) is checked as data: the derived quantities
against values worked out by hand from the table's numbers, the answer's criterion met or not, the
needed-energy formula against the rotational energy computed from the body rates of a symmetric body
at constant angular momentum. The rendering (oedipus_ros.reports.energy) is checked on the rows it
must print for a given study.
"""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path

import pytest

from oedipus_ros.analysis import energy_study as es
from oedipus_ros.cli.reproduce import main as reproduce_main
from oedipus_ros.reports import energy as render
from oedipus_ros.scenario.coupled_build import ENERGY_COLUMNS

REF = ([0.0, 0.0, 0.0], [0.0, 0.0, 0.0])
AFT_OFF = ([0.18, 0.0, 0.5], [0.0, 0.0, 0.0])
BOTH_OFF = ([0.18, 0.0, 0.5], [0.146, 0.0, -0.6])


def _row(i: int, att: tuple, damping: float, **over: float) -> dict:
    r = {k: 0.0 for k in ENERGY_COLUMNS}
    r.update(energy_from_T_s=121.0, forward_attach_work_J=-10.0, forward_translational_change_J=-12.0, wire_out_J=0.5,
             thrust_work_J=1.0, forward_tidal_work_J=0.5, aft_boom_dissipation_J=0.03, tether_damping_J=0.76)
    r.update(over)
    base = {"case_id": f"c{i}", "case_index": i, "separation.attachment_aft": json.dumps(att[0]),
            "separation.attachment_forward": json.dumps(att[1]), "line.damping_time": damping, "status": "ok",
            "deviation_T800_deg": 2.0, "deviation_max_deg": 7.0, "coning_T800_deg": 3.7, "forward_deviation_T800_deg": 9.0,
            "forward_coning_T800_deg": 5.0}
    base.update({k: v for k, v in over.items() if k in base})
    return {**base, **r, "error": ""}


def _write(path: Path, rows: list[dict]) -> Path:
    names = ["case_id", "case_index", "separation.attachment_aft", "separation.attachment_forward", "line.damping_time",
             "status", "deviation_T800_deg", "deviation_max_deg", "coning_T800_deg", "forward_deviation_T800_deg", "forward_coning_T800_deg",
             *ENERGY_COLUMNS, "error"]
    with path.open("w", newline="") as fh:
        w = csv.DictWriter(fh, names)
        w.writeheader()
        for r in rows:
            w.writerow({k: r[k] for k in names})
    return path


@pytest.fixture
def tables(tmp_path: Path) -> Path:
    d = tmp_path / "tables"
    d.mkdir()
    rows = [
        _row(0, REF, 0.05, aft_attitude_work_J=0.001),
        _row(1, AFT_OFF, 0.05, aft_attitude_work_J=-0.5, aft_boom_dissipation_J=0.08, deviation_T800_deg=4.5),
        _row(2, BOTH_OFF, 0.05, aft_attitude_work_J=-0.7, forward_attach_work_J=-14.0, deviation_T800_deg=6.0,
             forward_deviation_T800_deg=31.0),
        _row(3, AFT_OFF, 0.2, aft_attitude_work_J=-0.9),  # no reference row for damping 0.2
        {**_row(4, REF, 0.2), "status": "failed"},  # failed rows are not used
    ]
    _write(d / "energy_damping.csv", rows)
    return d


def test_derive_extras_against_the_reference(tables: Path) -> None:
    keys, rows = es.load_table(tables / "energy_damping.csv")
    assert keys == ["separation.attachment_aft", "separation.attachment_forward", "line.damping_time"]
    assert len(rows) == 4
    d = {r["case_id"]: r for r in es.derive(keys, rows)}
    assert d["c0"]["reference"] and not d["c1"]["reference"]
    assert d["c1"]["aft_radial_m"] == pytest.approx(0.18) and d["c2"]["forward_radial_m"] == pytest.approx(0.146)
    # by hand: extra out = -(W - W_ref) = -(-0.5 - 0.001); extra boom = 0.08 - 0.03
    assert d["c1"]["aft_extra_out_J"] == pytest.approx(0.501)
    assert d["c1"]["aft_extra_boom_J"] == pytest.approx(0.05)
    assert d["c0"]["aft_extra_out_J"] == 0.0
    # forward attitude work = attach - (dtrans + wire - thrust - tidal) = -10 - (-12 + 0.5 - 1 - 0.5) = 3
    assert d["c0"]["forward_attitude_work_J"] == pytest.approx(3.0)
    # c2: -14 - (-13) = -1 -> extra out = -(-1 - 3) = 4
    assert d["c2"]["forward_extra_out_J"] == pytest.approx(4.0)
    assert math.isnan(d["c3"]["aft_extra_out_J"])  # damping 0.2 has no (ok) reference row


def test_needed_energy_from_body_rates() -> None:
    A, C, spin, th0, th1 = 37.9, 5.88, 4.46, 3.5, 40.0
    H = C * spin / math.cos(math.radians(th0))

    def T(theta_deg: float) -> float:  # symmetric body at |H| fixed: transverse and axial rates
        th = math.radians(theta_deg)
        wt, wz = H * math.sin(th) / A, H * math.cos(th) / C
        return 0.5 * (A * wt * wt + C * wz * wz)

    got = es.needed_energy(inertia=(A, A, C), spin_rate=spin, theta0_deg=th0, theta1_deg=th1)
    assert got == pytest.approx(T(th0) - T(th1), rel=1e-12)
    assert got > 0


NEED = es.NeededEnergy.of(inertia=(37.9, 37.9, 5.88), spin_rate=4.46, theta0_deg=3.5)


def _study(*tables: tuple[str, Path]) -> es.EnergyStudy:
    return es.study({n: es.sweep_table(n, *es.load_table(p), es.failed_cases(p)) for n, p in tables}, NEED)


def test_the_answer_as_data_when_no_case_meets_the_criterion(tables: Path) -> None:
    a = _study(("damping", tables / "energy_damping.csv")).answer
    assert len(a.rows) == 4 and a.hits == [] and not a.reproduces_the_flight and a.closest is None
    assert a.largest_aft["deviation_max_deg"] == 7.0  # every row has 7; the first wins
    assert a.aft_most_out["case_id"] == "c2" and a.aft_most_out["aft_extra_out_J"] == pytest.approx(0.701)
    assert a.aft_most_out_fraction_of_needed == pytest.approx(0.701 / NEED.joules)
    assert a.forward_most_out["case_id"] == "c2" and a.forward_most_out["forward_extra_out_J"] == pytest.approx(4.0)
    assert a.forward_deviation_on_axis == [9.0, 9.0, 9.0] and a.forward_deviation_off_axis == [31.0]
    # energy_damping's dependence on tau: the off-axis aft rows with the forward end on its axis, by tau
    assert [d["case_id"] for d in a.damping] == ["c1"]  # c3 has no reference (NaN extra)


def test_the_criterion_bounds() -> None:
    c = es.FlightCriterion()
    row = {"deviation_max_deg": 30.0, "forward_deviation_T800_deg": 15.0}
    assert c.met(row) and c.met({**row, "deviation_max_deg": 50.0})
    assert not c.met({**row, "deviation_max_deg": 29.99}) and not c.met({**row, "deviation_max_deg": 50.01})
    assert not c.met({**row, "forward_deviation_T800_deg": 15.01})


def test_the_answer_when_a_case_meets_the_criterion(tmp_path: Path) -> None:
    p = _write(tmp_path / "energy_offset.csv", [
        _row(0, REF, 0.05), _row(1, AFT_OFF, 0.05, deviation_max_deg=38.0, forward_deviation_T800_deg=7.0,
                                 aft_attitude_work_J=-2.0, tether_damping_J=1.5, aft_boom_dissipation_J=0.2),
        _row(2, BOTH_OFF, 0.05, deviation_max_deg=85.0)])  # overshoot: not a hit
    a = _study(("offset", p)).answer
    assert [d["case_id"] for d in a.hits] == ["c1"] and a.reproduces_the_flight
    assert a.largest_aft["case_id"] == "c2"
    assert a.closest.row["case_id"] == "c1" and a.closest.min_aft_radial_m == pytest.approx(0.18)
    # extra line damping 1.5 - 0.76 = 0.74 J > extra boom 0.2 - 0.03 = 0.17 J: the tether is the sink
    assert a.closest.tether_is_the_sink
    assert a.closest.forward_on_axis_max_out_J == 0.0  # rows c0, c1: forward work equal to the reference's


def test_the_section_renders_the_table_rows(tables: Path, tmp_path: Path) -> None:
    sec = render.section(_study(("damping", tables / "energy_damping.csv")), tmp_path / "figs")
    assert sec.startswith(render.BEGIN) and sec.rstrip().endswith(render.END)
    body = sec[sec.index("### energy_damping"):sec.index("Largest |residual|")]
    table = [ln for ln in body.splitlines() if ln.startswith("|")]
    assert table[0].startswith("| aft end (m) | fwd end (m) | `line.damping_time` | aft extra out (J) |")
    # by damping time, then radial offsets; '-' where there is no reference; the reference's own extra out is
    # -(W - W) = -0.0, printed as it is (so is the forward's wherever its work equals the reference's)
    assert table[2:] == [
        "| [0, 0, 0] (ref.) | [0, 0, 0] | 0.05 | -0 | 0 | 0 | 7.00 | 2.00 / 3.70 | -0 | 9.00 / 5.00 | 0.76 | 0 | 121.0 |",
        "| [0.18, 0, 0.5] | [0, 0, 0] | 0.05 | 0.501 | 0.05 | 0 | 7.00 | 4.50 / 3.70 | -0 | 9.00 / 5.00 | 0.76 | 0 | 121.0 |",
        "| [0.18, 0, 0.5] | [0.146, 0, -0.6] | 0.05 | 0.701 | 0 | 0 | 7.00 | 6.00 / 3.70 | 4 | 31.00 / 5.00 | 0.76 | 0 "
        "| 121.0 |",
        "| [0.18, 0, 0.5] | [0, 0, 0] | 0.2 | - | - | 0 | 7.00 | 2.00 / 3.70 | - | 9.00 / 5.00 | 0.76 | - | 121.0 |",
    ]
    assert "`config/sweeps/energy_damping.yaml`, 4 cases.\nFailed (not in the table): separation.attachment_aft=" in sec
    assert (tmp_path / "figs" / "energy_damping.png").stat().st_size > 1000
    assert "**0 of 4** at 10 % loss" in sec and "does not explain it" in sec
    assert "**0.701 J** (energy_damping: aft end [0.18, 0, 0.5] m, forward end [0.146, 0, -0.6] m, damping_time 0.05)" in sec
    assert f"= **{NEED.joules:.1f} J** out of its attitude" in sec


def test_the_answer_renders_the_closest_case(tmp_path: Path) -> None:
    p = _write(tmp_path / "energy_offset.csv", [
        _row(0, REF, 0.05), _row(1, AFT_OFF, 0.05, deviation_max_deg=38.0, forward_deviation_T800_deg=7.0),
        _row(2, BOTH_OFF, 0.05, deviation_max_deg=85.0)])
    sec = render.section(_study(("offset", p)), tmp_path / "o")
    assert "**1 of 3**" in sec and "does not explain it" not in sec
    assert "Closest to the flight (energy_offset: aft end [0.18, 0, 0.5] m, forward end [0, 0, 0] m, damping_time 0.05): " \
           "aft deviation at most 38.0 deg" in sec
    assert (tmp_path / "o" / "energy_offset.png").exists()


def test_splice_replaces_only_its_section() -> None:
    text = "# R\n\nbefore\n\n" + render.BEGIN + "\nold\n" + render.END + "\n\nafter\n"
    new = render.BEGIN + "\nnew\n" + render.END + "\n"
    out = render.splice(text, new)
    assert "old" not in out and "new" in out and out.startswith("# R\n\nbefore") and out.endswith("after\n")
    assert render.splice(out, new) == out
    assert render.splice("# R\n", new).endswith(new)


def test_bad_tables_are_input_errors(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    bad = tmp_path / "energy_offset.csv"
    bad.write_text("case_id,case_index,tether.tension,status,coning_T800_deg\nx,0,1.0,ok,3.0\n")
    with pytest.raises(es.ParameterError, match="energy columns"):
        es.load_table(bad)
    with pytest.raises(es.ParameterError, match="no energy_"):
        es.load_tables(tmp_path / "none")
    assert reproduce_main(["--energy-only", "--tables", str(tmp_path / "none"), "--out", str(tmp_path)]) == 2
    assert "no energy_*.csv" in capsys.readouterr().err


def test_reproduce_energy_only_splices(tables: Path, tmp_path: Path) -> None:
    out = tmp_path / "docs"
    out.mkdir()
    (out / "REPRODUCTION.md").write_text("# Reproduction\n\nkeep me\n")
    assert reproduce_main(["--energy-only", "--tables", str(tables), "--out", str(out)]) == 0
    text = (out / "REPRODUCTION.md").read_text()
    assert "keep me" in text and render.BEGIN in text and render.END in text
    assert "Failed (not in the table): separation.attachment_aft" in text
    assert (out / "figures" / "energy_damping.png").exists()


def test_sensitivity_spread_over_the_tolerance(tables: Path, tmp_path: Path) -> None:
    """energy_tolerance: the spread of one pair of ends over the tolerances, as data and as the answer's bullet."""
    rows = [_row(0, REF, 0.0), _row(1, REF, 0.0),
            _row(2, AFT_OFF, 0.0, aft_attitude_work_J=-17.0, deviation_max_deg=45.0, coning_T800_deg=37.0),
            _row(3, AFT_OFF, 0.0, aft_attitude_work_J=-19.0, deviation_max_deg=55.0, coning_T800_deg=38.5)]
    for r, tol in zip(rows, (1e-9, 1e-10, 1e-9, 1e-10)):
        r["line.damping_time"] = tol
    path = _write(tmp_path / "energy_tolerance.csv", rows)
    path.write_text(path.read_text().replace("line.damping_time", "coupled.rtol", 1))
    st = _study(("damping", tables / "energy_damping.csv"), ("tolerance", path))
    (sp,) = st.answer.spreads
    assert (sp.name, sp.key, sp.values) == ("tolerance", "coupled.rtol", [1e-10, 1e-9])
    (g,) = sp.groups
    assert (g.aft_end, g.forward_end) == ("[0.18, 0, 0.5]", "[0, 0, 0]")
    assert sorted(d["aft_extra_out_J"] for d in g.rows) == pytest.approx([17.0, 19.0])  # each against its own tol's ref
    assert all(d not in st.answer.rows for d in st.tables["tolerance"].rows)  # the spread rows are not in the answer's
    sec = render.section(st, tmp_path / "figs")
    assert "Numerical sensitivity (energy_tolerance: the same flights at coupled.rtol 1e-10, 1e-09)" in sec
    assert "read the other tables' angles to within the spreads above" in sec
    assert "aft deviation maximum 45.0..55.0 deg, coning at T+800 37.0..38.5 deg" in sec
    assert "extra energy out of the aft attitude 17..19 J" in sec
    assert (tmp_path / "figs" / "energy_tolerance.png").stat().st_size > 1000
