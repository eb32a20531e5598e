"""oedipus-fit: reference loading, the residual, and parameter recovery from synthetic data.

The synthetic reference is a core run with known parameters on a short aft_tether flight
(T+121 .. T+160 s, one boom mode) with seeded Gaussian noise added to its deviation history.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from oedipus_ros.cli.fit import main
from oedipus_ros.fit import Reference, calibrate, fit_bounds, load_reference, register_loader, residual
from oedipus_ros.errors import LocatedError
from oedipus_ros.fit.reference import LOADERS
from oedipus_ros.scenario import build, load_scenario

SHORT = {"flight.end": "160", "booms.n_modes": "1"}
TRUTH = {"tether.tension": 1.2, "booms.loss_per_cycle": 0.8}
NOISE_DEG = 0.05


def _run(**params: float):
    sim = build(load_scenario("aft_tether", overrides={**SHORT, **{k: str(v) for k, v in params.items()}}))
    tr = sim.run()
    return np.asarray(sim.flight_time(tr.t)), tr


@pytest.fixture(scope="module")
def synthetic() -> Reference:
    T, tr = _run(**TRUTH)
    rng = np.random.default_rng(20240130)
    noisy = tr.deviation + np.radians(NOISE_DEG) * rng.standard_normal(T.size)
    return Reference("deviation", T, noisy, source="synthetic")


def _write_csv(path: Path, T, values_deg, column: str = "deviation_deg", header: str = "") -> Path:
    lines = [header] if header else []
    lines.append(f"flight_time_s,{column}")
    lines += [f"{float(t)!r},{float(v)!r}" for t, v in zip(T, values_deg)]
    path.write_text("\n".join(lines) + "\n")
    return path


# --------------------------------------------------------------------------- recovery


@pytest.mark.parametrize("start", [{"tether.tension": 0.8, "booms.loss_per_cycle": 0.3},
                                   {"tether.tension": 1.6, "booms.loss_per_cycle": 1.5}])
def test_recovers_known_parameters_within_reported_uncertainty(synthetic, start):
    res = calibrate("aft_tether", synthetic, list(TRUTH), overrides=SHORT, start=start)
    assert res.success and res.identifiable and not any(res.at_bound.values())
    for k, truth in TRUTH.items():
        assert abs(res.estimates[k] - truth) < 3 * res.sigmas[k], (k, res.estimates[k], res.sigmas[k])
    # sensible sigmas: the tension is pinned by the precession, the loss factor only weakly in 39 s
    assert 0 < res.sigmas["tether.tension"] < 0.02
    assert 0 < res.sigmas["booms.loss_per_cycle"] < 0.2
    # the residual is the noise (not a local minimum) and the start was far off
    assert 0.8 * NOISE_DEG < res.residual_rms_deg < 1.2 * NOISE_DEG < res.start_rms_deg
    assert res.n_points == len(synthetic) and res.n_eval < 60
    assert res.start == start and res.quantity == "deviation"
    c = res.correlation
    assert abs(c[0][1]) < 0.99 and c[0][1] == pytest.approx(c[1][0]) and c[0][0] == pytest.approx(1.0)


def test_noise_free_single_parameter_is_exact_and_sparse_reference_counts_its_samples():
    T, tr = _run(**{"tether.tension": 1.3})
    ref = Reference("coning", T[::10], tr.coning[::10])
    res = calibrate("aft_tether", ref, ["tether.tension"], overrides=SHORT)
    assert res.success and res.estimates["tether.tension"] == pytest.approx(1.3, abs=1e-6)
    assert res.residual_rms_deg < 1e-6 and res.n_points == len(ref)
    assert res.start["tether.tension"] == 1.0  # the scenario's value


def test_residual_grids():
    tm = np.linspace(121.0, 131.0, 101)
    xm = np.radians(np.linspace(3.0, 4.0, 101))
    ref = Reference("deviation", np.array([120.0, 122.0, 125.0, 135.0]), np.radians([3.0, 3.1, 3.3, 4.0]))
    t, r = residual(tm, xm, ref, "reference")
    assert t.tolist() == [122.0, 125.0] and np.allclose(np.degrees(r), [0.0, 0.1])
    t, r = residual(tm, xm, ref, "model")
    assert t[0] == 121.0 and t[-1] == 131.0 and t.size == 101
    with pytest.raises(LocatedError, match="grid"):
        residual(tm, xm, ref, "nope")


def test_bounds_come_from_the_schema():
    assert fit_bounds("tether.tension") == (0.0, 10.0)
    lo, hi = fit_bounds("booms.EI")  # (0, 1e7]: open low end nudged inside
    assert 0.0 < lo < 1e-1 and hi == 1e7


@pytest.mark.parametrize(
    ("params", "fragment"),
    [
        (["tether.tensoin"], "did you mean 'tether.tension'"),
        (["booms.n_modes"], "cannot be fitted"),
        (["payload.preset"], "cannot be fitted"),
        (["flight.end"], "cannot be fitted"),
        (["tether.tension", "tether.tension"], "listed twice"),
        ([], "no parameters"),
    ],
)
def test_bad_parameters_are_named(synthetic, params, fragment):
    with pytest.raises(LocatedError, match=fragment):
        calibrate("aft_tether", synthetic, params, overrides=SHORT)


def test_no_overlap_is_an_error():
    ref = Reference("deviation", np.array([500.0, 600.0, 700.0]), np.zeros(3), source="late.csv")
    with pytest.raises(LocatedError, match="overlap in only 0"):
        calibrate("aft_tether", ref, ["tether.tension"], overrides=SHORT)


# --------------------------------------------------------------------------- reference files


def test_csv_reference_degrees_radians_and_sim_output(tmp_path):
    T = np.array([121.0, 121.5, 122.0])
    a = load_reference(_write_csv(tmp_path / "a.csv", T, [3.5, 3.6, 3.7], header="# flight data, Fig. 3"))
    assert a.quantity == "deviation" and np.allclose(a.degrees, [3.5, 3.6, 3.7]) and a.span == (121.0, 122.0)
    b = load_reference(_write_csv(tmp_path / "b.csv", T, np.radians([3.5, 3.6, 3.7]), "coning_half_angle_rad"))
    assert b.quantity == "coning" and np.allclose(b.degrees, [3.5, 3.6, 3.7])
    # the time series oedipus-sim run --csv writes holds all three measures: choose one
    from oedipus_ros.cli.sim import main as sim_main

    out = tmp_path / "run.csv"
    assert sim_main(["run", "aft_tether", "--set", "flight.end=125", "--set", "booms.n_modes=1", "--csv", str(out),
                     "--json"]) == 0
    with pytest.raises(LocatedError, match="several quantities"):
        load_reference(out)
    c = load_reference(out, "coning")
    assert c.quantity == "coning" and abs(c.degrees[0] - 3.5) < 1e-9 and len(c) == 41


@pytest.mark.parametrize(
    ("text", "fragment", "line"),
    [
        ("time,deviation_deg\n1,2\n", "no 'flight_time_s' column", 1),
        ("flight_time_s,coning\n1,2\n", "no value column", 1),
        ("flight_time_s,deviation_deg\n121,3.5\n122,abc\n", "deviation_deg: 'abc' is not a number", 3),
        ("flight_time_s,deviation_deg\n121,3.5\n121,3.6\n", "must strictly increase", 3),
        ("flight_time_s,deviation_deg\n121,3.5\n122\n", "no value for 'deviation_deg'", 3),
        ("flight_time_s,deviation_deg\n121,3.5\n", "at least 2 data rows", None),
        ("flight_time_s,deviation_deg\n121,3.5\n122,nan\n", "not finite", 3),
        ("", "is empty", None),
    ],
)
def test_bad_reference_csv_names_file_and_line(tmp_path, text, fragment, line):
    p = tmp_path / "ref.csv"
    p.write_text(text)
    with pytest.raises(LocatedError) as ei:
        load_reference(p)
    assert fragment in str(ei.value) and str(p) in str(ei.value) and ei.value.line == line


def test_bag_reference_hook(tmp_path):
    bag = tmp_path / "run.mcap"
    bag.write_bytes(b"\x89MCAP0\r\n")
    saved = dict(LOADERS)
    try:
        LOADERS.pop(".mcap", None)
        with pytest.raises(LocatedError, match="bag references are not supported yet"):
            load_reference(bag)
        register_loader(".mcap", lambda p, q: Reference(q or "coning", np.array([121.0, 122.0]), np.zeros(2),
                                                         source=str(p)))
        assert load_reference(bag).quantity == "coning"
    finally:
        LOADERS.clear()
        LOADERS.update(saved)
    with pytest.raises(LocatedError, match="unsupported reference type"):
        (tmp_path / "x.json").write_text("{}")
        load_reference(tmp_path / "x.json")
    with pytest.raises(LocatedError, match="no such reference file"):
        load_reference(tmp_path / "missing.csv")


# --------------------------------------------------------------------------- CLI


def test_cli_fit_json_and_text(synthetic, tmp_path, capsys):
    ref = _write_csv(tmp_path / "ref.csv", synthetic.flight_time, synthetic.degrees)
    argv = [str(ref), "--scenario", "aft_tether", "--params", "tether.tension", "--set", "flight.end=160",
            "--set", "booms.n_modes=1", "--set", "booms.loss_per_cycle=0.8", "--start", "tether.tension=0.9"]
    assert main([*argv, "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["success"] and out["params"] == ["tether.tension"] and out["start"]["tether.tension"] == 0.9
    est, sig = out["estimates"]["tether.tension"], out["sigmas"]["tether.tension"]
    assert abs(est - 1.2) < 3 * sig and 0 < sig < 0.02
    short = _write_csv(tmp_path / "short.csv", synthetic.flight_time[:50], synthetic.degrees[:50])
    assert main([str(short), *argv[1:], "--set", "flight.end=130"]) == 0
    text = capsys.readouterr().out
    assert "tether.tension" in text and "residual RMS" in text and "converged" in text and "50 points" in text


@pytest.mark.parametrize(
    ("extra", "fragment"),
    [
        (["--params", "tether.tensoin"], "tether.tensoin"),
        (["--params", "booms.n_modes"], "booms.n_modes: cannot be fitted"),
        (["--params", "tether.tension", "--set", "booms.n_modes=99"], "booms.n_modes"),
        (["--params", "tether.tension", "--start", "tether.tension=x"], "tether.tension: start value"),
        (["--params", "tether.tension", "--start", "tether.theta_deg=5"], "tether.theta_deg: has a start value"),
        (["--params", "tether.tension", "--start", "tether.tension=50"], "tether.tension: 50 is out of range"),
    ],
)
def test_cli_bad_input_exits_2(synthetic, tmp_path, capsys, extra, fragment):
    ref = _write_csv(tmp_path / "ref.csv", synthetic.flight_time[:50], synthetic.degrees[:50])
    assert main([str(ref), "--scenario", "aft_tether", "--set", "flight.end=130", *extra]) == 2
    err = capsys.readouterr().err
    assert fragment in err and "Traceback" not in err and err.count("\n") == 1


def test_cli_missing_reference_and_not_converged(synthetic, tmp_path, capsys):
    assert main([str(tmp_path / "nope.csv"), "--scenario", "aft_tether", "--params", "tether.tension"]) == 2
    assert "nope.csv: no such reference file" in capsys.readouterr().err
    ref = _write_csv(tmp_path / "ref.csv", synthetic.flight_time[:50], synthetic.degrees[:50])
    code = main([str(ref), "--scenario", "aft_tether", "--params", "tether.tension,booms.loss_per_cycle",
                 "--set", "flight.end=130", "--set", "booms.n_modes=1", "--max-evals", "1", "--json"])
    assert code == 4
    out = json.loads(capsys.readouterr().out)
    assert not out["success"] and out["status"] == 0 and math.isfinite(out["residual_rms_deg"])


def test_bag_reference_reads_the_recorded_magnetometer_deviation(tmp_path):
    """A recorded run is a reference: deviation from coning/measured, coning from coning/true."""
    from oedipus_ros.analysis.bagdata import load_run
    from oedipus_ros.fit.reference import load_bag_reference
    from oedipus_ros.graph.mission import run_mission
    from oedipus_ros.scenario import load_scenario as _load

    bag = tmp_path / "ref.mcap"
    sc = _load("aft_tether", overrides={"flight.end": "131", "record.path": str(bag)})
    assert run_mission(sc, record=True).ok
    ref = load_bag_reference(bag)
    run = load_run(bag)
    assert ref.quantity == "deviation"
    np.testing.assert_array_equal(ref.values, run.coning_measured.deviation)
    con = load_bag_reference(bag, "coning")
    np.testing.assert_array_equal(con.values, run.coning_true.coning)
