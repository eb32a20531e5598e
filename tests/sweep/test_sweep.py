"""oedipus-sweep: sweep-file validation, stable case ids, the process and Dask engines, the results
table (CSV and Parquet), failed cases, and interruption (a real sweep process killed mid-run).

Tiny sweeps on short flights (T+121 .. T+131..200 s) with one boom mode keep this file fast.
"""

from __future__ import annotations

import csv
import json
import math
import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest

from child_signals import default_sigint
from oedipus_ros.cli.sweep import main
from oedipus_ros.scenario import build, load_scenario
from oedipus_ros.sweep import load_sweep, loads_sweep, prepare, read_table, run_sweep
from oedipus_ros.errors import LocatedError
from oedipus_ros.sweep import spec as spec_mod
from oedipus_ros.sweep.cases import case_id, case_overrides
from oedipus_ros.sweep.table import Column, CsvTable, ParquetTable

REPO = Path(__file__).resolve().parents[2]
SHORT = {"booms.n_modes": 1, "flight.end": 140}


def write_sweep(tmp_path: Path, body: str, name: str = "sweep.yaml", *, base: dict | None = None,
                output: str = "out.csv") -> Path:
    fixed = {k: v for k, v in {**SHORT, **(base or {})}.items() if v is not None}  # None: drop a fixed key
    text = "scenario: aft_tether\nset:\n" + "".join(f"  {k}: {v}\n" for k, v in fixed.items())
    text += textwrap.dedent(body)
    if "output:" not in body:
        text += f"\noutput: {tmp_path / output}\n"
    p = tmp_path / name
    p.write_text(text)
    return p


def csv_rows(path: Path) -> list[dict[str, str]]:
    with path.open(newline="") as fh:
        return list(csv.DictReader(fh))


# --------------------------------------------------------------------------- validation before running


@pytest.mark.parametrize(
    ("body", "fragment"),
    [
        ("grid:\n  tether.tensoin: [1, 2]\n", "grid.tether.tensoin"),
        ("grid:\n  tether.tension: []\n", "grid.tether.tension: empty range"),
        ("grid:\n  tether.tension: [1, 20]\n", "grid.tether.tension"),          # out of the schema range
        ("grid:\n  tether.tension: {start: 1, stop: 2, num: 0}\n", "grid.tether.tension.num"),
        ("random:\n  n: 3\n  tether.tension: {low: 1.5, high: 1.0}\n", "random.tether.tension: empty range"),
        ("random:\n  n: 0\n  tether.tension: {low: 1, high: 2}\n", "random.n"),
        ("random:\n  n: 2\n  booms.loss: {low: 0.1, high: 1}\n", "random.booms.loss"),
        ("random:\n  n: 2\n  tether.enabled: {low: 0, high: 1}\n", "random.tether.enabled"),
        ("grid:\n  tether.tension: [1]\nrandom:\n  n: 2\n  tether.theta_deg: {low: 5, high: 9}\n", "random"),
        ("grids:\n  tether.tension: [1]\n", "did you mean 'grid'"),
        ("grid:\n  flight.separation_start: [100, 150]\n", "flight.end"),     # cross-check fails in one case
        ("grid:\n  booms.n_modes: [1, 2]\n", "grid.booms.n_modes: is both fixed"),  # fixed and swept
        ("grid:\n  tether.tension: [1]\nreference: no_such.csv\n", "reference"),
        ("grid:\n  tether.tension: [1]\noutput: out.txt\n", "output"),
        ("grid:\n  tether.tension: [1]\nrunner: gpu\n", "runner"),
    ],
)
def test_bad_sweep_files_fail_before_any_case_runs(tmp_path, capsys, body, fragment):
    p = write_sweep(tmp_path, body)
    assert main([str(p), "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert fragment in err and "Traceback" not in err
    assert err.count("\n") == 1 and str(p) in err  # one line, naming the sweep file
    assert not (tmp_path / "out.csv").exists()


def test_error_names_the_line(tmp_path):
    p = write_sweep(tmp_path, "grid:\n  tether.tension: [1.0]\n  tether.theta_degs: [5, 7]\n")
    with pytest.raises(LocatedError) as ei:
        load_sweep(p)
    e = ei.value
    assert e.key == "grid.tether.theta_degs" and e.line == 7 and "did you mean 'tether.theta_deg'" in str(e)


def test_missing_sweep_file_and_unknown_scenario(tmp_path, capsys):
    assert main([str(tmp_path / "nope.yaml")]) == 2
    assert "no such sweep file" in capsys.readouterr().err
    p = tmp_path / "s.yaml"
    p.write_text("scenario: aft_tethr\ngrid: {tether.tension: [1]}\n")
    assert main([str(p)]) == 2
    assert "scenario: unknown scenario 'aft_tethr'; did you mean 'aft_tether'" in capsys.readouterr().err


# --------------------------------------------------------------------------- the case list


def test_grid_order_linspace_and_nested_keys(tmp_path):
    p = write_sweep(tmp_path, """
        grid:
          tether:
            tension: {start: 0.5, stop: 1.5, num: 3}
          booms.loss_per_cycle: [0.1, 1.6]
        """)
    plan = prepare(load_sweep(p))
    assert [c.params for c in plan.cases][:3] == [
        {"tether.tension": 0.5, "booms.loss_per_cycle": 0.1},
        {"tether.tension": 0.5, "booms.loss_per_cycle": 1.6},
        {"tether.tension": 1.0, "booms.loss_per_cycle": 0.1},
    ]
    assert len(plan.cases) == 6 and len({c.case_id for c in plan.cases}) == 6
    assert all(c.scenario.booms.n_modes == 1 and c.scenario.flight.end == 140 for c in plan.cases)
    assert plan.cases[5].scenario.tether.tension == 1.5 and plan.cases[5].scenario.booms.loss_per_cycle == 1.6


def test_case_ids_are_stable_and_random_cases_extend_with_n(tmp_path):
    body = "random:\n  n: {n}\n  seed: 7\n  tether.tension: {{low: 0.5, high: 1.5}}\n" \
           "  booms.n_modes: {{choices: [0, 1]}}\n  booms.EI: {{low: 20, high: 100, log: true}}\n"
    small = prepare(load_sweep(write_sweep(tmp_path, body.format(n=3), "a.yaml", base={"booms.n_modes": None})))
    large = prepare(load_sweep(write_sweep(tmp_path, body.format(n=6), "b.yaml", base={"booms.n_modes": None})))
    again = prepare(load_sweep(write_sweep(tmp_path, body.format(n=3), "c.yaml", base={"booms.n_modes": None})))
    assert [c.case_id for c in small.cases] == [c.case_id for c in again.cases]
    assert [c.case_id for c in large.cases][:3] == [c.case_id for c in small.cases]
    for c in large.cases:
        assert 0.5 <= c.params["tether.tension"] <= 1.5 and c.params["booms.n_modes"] in (0, 1)
        assert 20 <= c.params["booms.EI"] <= 100
    # the id depends on the resolved scenario, so a different base gives different ids
    other = prepare(load_sweep(write_sweep(tmp_path, body.format(n=3), "d.yaml",
                                           base={"booms.n_modes": None, "tether.theta_deg": 8})))
    assert not {c.case_id for c in other.cases} & {c.case_id for c in small.cases}
    # ... but not on keys left at their defaults, nor the free-text description
    cid = small.cases[0].case_id
    scen = small.cases[0].scenario
    assert case_id(scen.replace(**{"scenario.description": "edited"}), small.salt) == cid
    assert case_id(scen.replace(**{"tether.attachment": 0.5}), small.salt) == cid  # 0.5 is the default
    assert case_id(scen.replace(**{"tether.attachment": 0.6}), small.salt) != cid


def test_identical_random_draws_run_once(tmp_path):
    p = write_sweep(tmp_path, "random:\n  n: 20\n  tether.tension: {choices: [1.0, 1.2]}\n")
    spec = load_sweep(p)
    assert len(case_overrides(spec)) == 20
    assert sorted(c.params["tether.tension"] for c in prepare(spec).cases) == [1.0, 1.2]


# --------------------------------------------------------------------------- running: process engine


def test_process_engine_runs_every_case_once_and_rerun_skips(tmp_path, capsys):
    p = write_sweep(tmp_path, "grid:\n  tether.tension: [0.5, 1.5]\n  booms.loss_per_cycle: [0.1, 1.6]\n"
                              "metrics:\n  report_times: [130, 450]\n")
    assert main([str(p), "--workers", "2", "--no-progress", "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["ran"] == 4 and summary["skipped"] == 0 and summary["complete"] and summary["workers"] == 2
    rows = csv_rows(tmp_path / "out.csv")
    plan = prepare(load_sweep(p))
    assert [r["case_id"] for r in rows] == [c.case_id for c in plan.cases]  # case order, each once
    assert list(rows[0])[:5] == ["case_id", "case_index", "tether.tension", "booms.loss_per_cycle", "status"]
    for r, c in zip(rows, plan.cases):
        assert r["status"] == "ok" and r["error"] == ""
        assert float(r["tether.tension"]) == c.params["tether.tension"]
        assert abs(float(r["tipoff_coning_deg"]) - 3.5) < 1e-9
        assert math.isnan(float(r["coning_T450_deg"]))  # outside the 19 s run
        assert 0 < float(r["coning_T130_deg"]) < 10 and 0 < float(r["deviation_max_deg"]) < 15
        assert 121 <= float(r["coning_max_time_s"]) <= 140 and abs(float(r["simulated_s"]) - 19) < 1e-9
    # the same case on the core directly gives the same numbers
    sim = build(plan.cases[3].scenario)
    tr = sim.run()
    assert float(rows[3]["coning_end_deg"]) == pytest.approx(np.degrees(tr.coning[-1]), abs=1e-12)
    # the tension moves H (momentum offset), the loss factor does not change it at first order
    assert abs(float(rows[2]["momentum_offset_T130_deg"]) - float(rows[0]["momentum_offset_T130_deg"])) > 0.1
    # rerun: nothing to do, table unchanged
    before = (tmp_path / "out.csv").read_text()
    assert main([str(p), "--no-progress", "--json"]) == 0
    s2 = json.loads(capsys.readouterr().out)
    assert s2["ran"] == 0 and s2["skipped"] == 4
    assert (tmp_path / "out.csv").read_text() == before


def test_reference_rms_and_parquet_output(tmp_path):
    # reference = the tension 1.0 case itself, written as oedipus-sim would (radians) -> RMS 0 for it
    scen = load_scenario("aft_tether", overrides={**{k: str(v) for k, v in SHORT.items()}, "tether.tension": "1.0"})
    sim = build(scen)
    tr = sim.run()
    ref = tmp_path / "ref.csv"
    T = sim.flight_time(tr.t)
    with ref.open("w") as fh:
        fh.write("# deviation history of the tension 1.0 case\nflight_time_s,deviation_deg\n")
        for t, d in zip(T[::5], np.degrees(tr.deviation[::5])):
            fh.write(f"{float(t)!r},{float(d)!r}\n")
    p = write_sweep(tmp_path, "grid:\n  tether.tension: [0.5, 1.0]\nreference: ref.csv\n", output="out.parquet")
    res = run_sweep(prepare(load_sweep(p)), workers=1, progress=False)
    assert res.complete and res.ran == 2
    rows = read_table(tmp_path / "out.parquet")
    assert not (tmp_path / "out.parquet.partial.jsonl").exists()
    assert [r["tether.tension"] for r in rows] == [0.5, 1.0]
    assert rows[1]["rms_diff_deviation_deg"] < 1e-9 < rows[0]["rms_diff_deviation_deg"]
    assert rows[0]["n_ref_points"] == len(T[::5])
    assert isinstance(rows[0]["case_index"], int) and math.isnan(rows[0]["coning_T800_deg"])
    import pyarrow.parquet as pq

    meta = json.loads(pq.read_schema(tmp_path / "out.parquet").metadata[b"oedipus_ros.sweep"])
    assert meta["set"]["booms.n_modes"] == 1 and meta["mode"] == "grid"


def flaky_runner(task):
    """Test runner (imported by the workers): the tension 1.5 case fails to integrate."""
    from oedipus_ros.errors import IntegrationError
    from oedipus_ros.sweep.run import run_core

    if task.params.get("tether.tension") == 1.5:
        raise IntegrationError("non-finite state at t = 3 s after separation", time=3.0, reason="non-finite state")
    return run_core(task)


def test_failed_case_is_a_row_not_a_crash(tmp_path, capsys, monkeypatch):
    monkeypatch.setitem(spec_mod.RUNNERS, "flaky", f"{__name__}:flaky_runner")
    p = write_sweep(tmp_path, "grid:\n  tether.tension: [0.5, 1.5, 1.0]\nrunner: flaky\n")
    assert main([str(p), "--workers", "2", "--no-progress"]) == 3
    cap = capsys.readouterr()
    assert "1 of 3 case(s) failed" in cap.err and "Traceback" not in cap.err
    rows = csv_rows(tmp_path / "out.csv")
    assert [r["status"] for r in rows] == ["ok", "failed", "ok"]
    assert "integration failed (non-finite state, t = 3 s)" in rows[1]["error"]
    assert math.isnan(float(rows[1]["coning_end_deg"]))
    # a rerun keeps the failed row (deterministic); --retry-failed runs it again
    assert main([str(p), "--no-progress", "--json"]) == 3
    assert json.loads(capsys.readouterr().out)["ran"] == 0
    assert main([str(p), "--no-progress", "--json", "--retry-failed"]) == 3
    s = json.loads(capsys.readouterr().out)
    assert s["ran"] == 1 and s["skipped"] == 2
    assert len(csv_rows(tmp_path / "out.csv")) == 3


# --------------------------------------------------------------------------- the table


def test_torn_last_line_is_cut_and_foreign_tables_are_refused(tmp_path):
    cols = [Column("case_id", "str"), Column("case_index", "int"), Column("x", "float"), Column("status", "str"),
            Column("error", "str")]
    path = tmp_path / "t.csv"
    t = CsvTable(path, cols, {"a", "b", "c"})
    t.append({"case_id": "a", "case_index": 0, "x": 1.5, "status": "ok", "error": "multi\nline"})
    t.append({"case_id": "b", "case_index": 1, "x": float("nan"), "status": "failed", "error": "x"})
    t._fh.close()  # simulate a crash: no final rewrite
    with path.open("a") as fh:
        fh.write("c,2,3.0,o")  # killed mid-line
    t2 = CsvTable(path, cols, {"a", "b", "c"})
    assert t2.done == {"a", "b"}
    assert t2.rows["a"]["error"] == "multi line" and math.isnan(t2.rows["b"]["x"])
    t2.append({"case_id": "c", "case_index": 2, "x": 3.0, "status": "ok", "error": ""})
    t2.close()
    assert [r["case_id"] for r in csv_rows(path)] == ["a", "b", "c"]
    with pytest.raises(LocatedError, match="not in this sweep"):
        CsvTable(path, cols, {"a", "b"})
    with pytest.raises(LocatedError, match="different columns"):
        CsvTable(path, cols[:3] + cols[4:], {"a", "b", "c"})


def test_parquet_journal_left_by_a_crash_is_merged_by_the_next_run(tmp_path):
    cols = [Column("case_id", "str"), Column("case_index", "int"), Column("v", "json"), Column("x", "float"),
            Column("status", "str"), Column("error", "str")]
    path = tmp_path / "t.parquet"
    t = ParquetTable(path, cols, {"a", "b", "c"})
    t.append({"case_id": "b", "case_index": 1, "v": [0.0, 0.0, 1.0], "x": 2.0, "status": "ok", "error": ""})
    t.append({"case_id": "a", "case_index": 0, "v": [0.0, 1.0, 1.0], "x": None, "status": "failed", "error": "e"})
    t._fh.close()  # killed before the merge: only the journal exists
    assert not path.exists()
    with t.journal.open("a") as fh:
        fh.write('{"case_id": "c", "case_')  # torn line
    t2 = ParquetTable(path, cols, {"a", "b", "c"})
    assert t2.done == {"a", "b"}
    t2.close()
    rows = read_table(path)
    assert [r["case_id"] for r in rows] == ["a", "b"] and rows[1]["v"] == [0.0, 0.0, 1.0]
    assert math.isnan(rows[0]["x"]) and not t2.journal.exists()
    t3 = ParquetTable(path, cols, {"a", "b", "c"}, drop_failed=True)  # --retry-failed
    assert t3.done == {"b"}
    t3.close()
    with pytest.raises(LocatedError, match="different columns"):
        ParquetTable(path, cols[:2] + cols[3:], {"a", "b", "c"})


# --------------------------------------------------------------------------- Dask


def test_dask_engine_on_a_local_cluster_matches_the_process_pool(tmp_path):
    distributed = pytest.importorskip("distributed")
    ref = tmp_path / "ref.csv"
    ref.write_text("flight_time_s,coning_deg\n121,3.5\n130,3.6\n135,3.7\n")
    p = write_sweep(tmp_path, "grid:\n  tether.tension: [0.5, 1.0, 1.5]\n  tether.theta_deg: [5, 9]\n"
                              "reference: ref.csv\n")
    plan = prepare(load_sweep(p, output=tmp_path / "dask.csv"))
    with distributed.LocalCluster(n_workers=2, processes=True, threads_per_worker=1, dashboard_address=None) as cl:
        res = run_sweep(plan, engine="dask", scheduler=cl.scheduler_address, progress=False)
    assert res.complete and res.ran == 6 and res.engine == "dask"
    local = run_sweep(prepare(load_sweep(p, output=tmp_path / "pool.csv")), workers=2, progress=False)
    assert local.complete
    a, b = csv_rows(tmp_path / "dask.csv"), csv_rows(tmp_path / "pool.csv")
    assert [r["case_id"] for r in a] == [r["case_id"] for r in b] == [c.case_id for c in plan.cases]
    assert all(r["n_ref_points"] == "3" and float(r["rms_diff_coning_deg"]) > 0 for r in a)
    skip = {"wall_time_s"}
    for ra, rb in zip(a, b):
        assert {k: v for k, v in ra.items() if k not in skip} == {k: v for k, v in rb.items() if k not in skip}


def test_dask_bad_scheduler_is_an_input_error(tmp_path, capsys, monkeypatch):
    pytest.importorskip("distributed")
    monkeypatch.setattr("oedipus_ros.sweep.run.DASK_CONNECT_TIMEOUT", "1s")
    p = write_sweep(tmp_path, "grid:\n  tether.tension: [1.0]\n")
    assert main([str(p), "--no-progress", "--engine", "dask", "--scheduler", "tcp://127.0.0.1:9"]) == 2
    err = capsys.readouterr().err
    assert "--scheduler" in err and "127.0.0.1:9" in err and "Traceback" not in err
    assert main([str(p), "--no-progress", "--scheduler", "tcp://127.0.0.1:9"]) == 2
    assert "needs --engine dask" in capsys.readouterr().err


# --------------------------------------------------------------------------- interruption


def _start(sweep: Path, *args: str) -> subprocess.Popen:
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(REPO), os.environ.get("PYTHONPATH", "")])}
    return subprocess.Popen([sys.executable, "-m", "oedipus_ros.cli.sweep", str(sweep), "--no-progress", *args],
                            env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            start_new_session=True,  # own process group: the kill reaches the workers too
                            preexec_fn=default_sigint)  # SIGINT works even if this process ignores it


def _wait_for_lines(path: Path, n: int, proc: subprocess.Popen, timeout: float = 300.0) -> None:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if path.exists() and path.read_text().count("\n") >= n:
            return
        if proc.poll() is not None:
            raise AssertionError(f"sweep ended before it could be interrupted: {proc.communicate()}")
        time.sleep(0.02)
    raise AssertionError(f"{path} did not reach {n} lines")


INTERRUPT_GRID = "grid:\n  tether.tension: [0.6, 0.9, 1.2, 1.5]\n  tether.theta_deg: [6, 8]\n"  # 8 cases


def test_kill_9_mid_sweep_loses_nothing_and_rerun_completes_the_rest(tmp_path):
    p = write_sweep(tmp_path, INTERRUPT_GRID, base={"flight.end": 260})
    out = tmp_path / "out.csv"
    proc = _start(p, "--workers", "1")
    try:
        _wait_for_lines(out, 3, proc)  # header + 2 finished cases
    finally:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.communicate()
    before = csv_rows(out)
    assert 2 <= len(before) < 8
    plan = prepare(load_sweep(p))
    assert {r["case_id"] for r in before} <= {c.case_id for c in plan.cases}
    res = run_sweep(plan, workers=2, progress=False)
    assert res.complete and res.skipped == len(before) and res.ran == 8 - len(before)
    after = csv_rows(out)
    assert [r["case_id"] for r in after] == [c.case_id for c in plan.cases]  # each case exactly once, in order
    kept = {r["case_id"]: r for r in before}
    for r in after:  # finished rows survived untouched
        if r["case_id"] in kept:
            assert r == kept[r["case_id"]]


def test_ctrl_c_stops_cleanly_and_parquet_keeps_finished_cases(tmp_path):
    """The interrupt cannot race the sweep finishing: the third case's tension history is a FIFO,
    so that case blocks (opening it) until the test lets it go; the SIGINT arrives while it waits."""
    flat = tmp_path / "flat.csv"
    flat.write_text("flight_time_s,tension_N\n100,1.0\n900,1.0\n")
    gate = tmp_path / "gate.csv"
    os.mkfifo(gate)
    grid = f"grid:\n  tether.history_csv: [{flat}, {gate}]\n  tether.theta_deg: [6, 8]\n"  # 4 cases, gate 3rd
    p = write_sweep(tmp_path, grid, base={"flight.end": 260}, output="out.parquet")
    journal = tmp_path / "out.parquet.partial.jsonl"
    proc = _start(p, "--workers", "1")
    try:
        _wait_for_lines(journal, 2, proc)  # the two cases before the gate
        os.killpg(proc.pid, signal.SIGINT)  # what Ctrl-C in a terminal does: the whole foreground group
        _, err = proc.communicate(timeout=60)
    finally:
        try:  # let a still-waiting reader go (no reader: ENXIO)
            os.close(os.open(gate, os.O_WRONLY | os.O_NONBLOCK))
        except OSError:
            pass
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.communicate()
    assert proc.returncode == 130, err
    assert "interrupted" in err and "Traceback" not in err
    done = read_table(tmp_path / "out.parquet")  # merged at the interrupt
    assert not journal.exists() and len(done) == 2
    assert {str(r["tether.history_csv"]) for r in done} == {str(flat)}
    gate.unlink()
    gate.write_text(flat.read_text())  # the gate opens: the rerun completes the rest
    res = run_sweep(prepare(load_sweep(p)), workers=2, progress=False)
    assert res.complete and res.skipped == len(done)
    rows = read_table(tmp_path / "out.parquet")
    assert len(rows) == 4 and len({r["case_id"] for r in rows}) == 4
    assert [r["case_index"] for r in rows] == list(range(4))


def test_example_sweep_file_is_valid():
    spec = load_sweep(REPO / "config" / "sweeps" / "example_tether.yaml")
    plan = prepare(spec)
    assert spec.keys == ("tether.tension", "booms.loss_per_cycle") and len(plan.cases) == 6
    assert spec.scenario_source.name == "aft_tether.yaml"
    assert loads_sweep(spec.path.read_text(), path=spec.path).output == spec.output


def test_graph_runner_records_one_bag_per_case(tmp_path, capsys):
    """runner: graph goes through the node graph and leaves a bag per case whose coning
    matches the table row (the row is computed from the bag)."""
    import oedipus_ros.graph.sweep_runner  # noqa: F401 - registers runner "graph" (as oedipus-sweep does)
    from oedipus_ros.analysis.bagdata import load_run
    from oedipus_ros.sweep import load_sweep, prepare, run_sweep

    bags = tmp_path / "bags"
    p = tmp_path / "g.yaml"
    p.write_text(
        "scenario: aft_tether\n"
        f"set:\n  flight.end: 131\n  booms.n_modes: 1\n  record.path: {bags}/\n"
        "grid:\n  tether.tension: [0.5, 1.5]\n"
        "metrics:\n  report_times: [131]\n"
        f"runner: graph\noutput: {tmp_path / 'out.csv'}\n")
    res = run_sweep(prepare(load_sweep(p)), workers=1, progress=False)
    assert res.failed == 0 and res.ran == 2
    files = sorted(bags.glob("*.mcap"))
    assert len(files) == 2
    import csv

    rows = list(csv.DictReader((tmp_path / "out.csv").open()))
    for row in rows:
        bag = next(f for f in files if row["case_id"] in f.name)
        ct = load_run(bag, topics=["coning_true"]).coning_true
        assert abs(float(row["coning_T131_deg"]) - np.degrees(ct.coning[-1])) < 1e-9
