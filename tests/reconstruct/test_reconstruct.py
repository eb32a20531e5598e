"""oedipus-reconstruct: bad input (one line, exit 2), the quick study end to end with a real SIGINT and a
resume that loses no finished case, the calibration's acceptance on the cases run, the report rebuilt
from the table alone, and the point-mass deployment against an independent constant-tension stop.
"""

from __future__ import annotations

import csv
import math
import os
import re
import signal
import socket
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest

from child_signals import default_sigint
from oedipus_ros.cli.reconstruct import main
from oedipus_ros.reconstruct.calibration import LENGTH_TOLERANCE_M, TIME_TOLERANCE_S, settled_stop
from oedipus_ros.reconstruct.study import design, load_study, loads_study, overrides_of, screening_plan

REPO = Path(__file__).resolve().parents[2]
QUICK = REPO / "config" / "studies" / "quick.yaml"


def _study(tmp_path: Path, inputs: str, *, cases: int = 4, extra: str = "") -> Path:
    p = tmp_path / "study.yaml"
    p.write_text(textwrap.dedent(f"""\
        scenario: coupled_flight
        cases: {cases}
        output: {tmp_path / 'screening.csv'}
        {extra}
        inputs:
        """) + textwrap.indent(textwrap.dedent(inputs), "  "))
    return p


START = "flight.separation_start: {low: 121, high: 225, why: the paper's window}\n"


@pytest.mark.parametrize("inputs, cases, fragment", [
    ("flight.separation_strat: {low: 121, high: 225, why: typo}\n", 4, "unknown input; did you mean 'flight.separation_start'"),
    ("flight.separation_start: {low: 150, high: 150, why: empty}\n", 4, "empty range"),
    ("flight.separation_start: {low: 121, high: 4000, why: too late}\n", 4, "4000"),
    ("aft_attachment_radius_m: {low: -0.1, high: 0.1, why: negative}\n", 4, "outside the allowed range"),
    ("line_damping_model: {choices: [], why: none}\n", 4, "empty range"),
    (START, 0, "cases"),
], ids=["unknown-input", "empty-range", "outside-key-range", "outside-derived-range", "no-choices", "zero-cases"])
def test_bad_study_files_get_one_line_and_exit_2(tmp_path, capsys, inputs, cases, fragment):
    p = _study(tmp_path, inputs, cases=cases)
    assert main([str(p), "--no-progress"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "Traceback" not in err, err
    assert fragment in err and str(p) in err, err
    assert not (tmp_path / "screening.csv").exists()


def test_without_the_study_extra_the_command_says_what_to_install(tmp_path, capsys, monkeypatch):
    """SALib is an optional extra: without it the command refuses at once, before any case runs."""
    import importlib.util

    real = importlib.util.find_spec
    monkeypatch.setattr(importlib.util, "find_spec", lambda name, *a: None if name == "SALib" else real(name, *a))
    p = _study(tmp_path, START)
    assert main([str(p), "--no-progress"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "oedipus_ros[study]" in err, err
    assert not (tmp_path / "screening.csv").exists()


def test_zero_cases_on_the_command_line_and_an_unreachable_scheduler_exit_2(tmp_path, capsys):
    p = _study(tmp_path, START)
    assert main([str(p), "--cases", "0", "--no-progress"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "--cases" in err and "zero cases" in err, err
    with socket.socket() as s:  # a port nothing listens on: bound, never listening
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
        assert main([str(p), "--scheduler", f"tcp://127.0.0.1:{port}", "--no-progress"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "cannot reach the Dask scheduler" in err, err
    assert not (tmp_path / "screening.csv").exists()


def test_the_design_is_joint_quasi_random_and_every_input_reaches_its_keys():
    study = load_study(REPO / "config" / "studies" / "reconstruction.yaml")
    assert study.cases >= 512 and all(i.why for i in study.inputs)
    pts = design(study)
    assert pts.shape == (study.cases, len(study.inputs))
    # a scrambled Sobol' design: every one-dimensional projection is stratified (each of 2^9 strata once)
    for j in range(pts.shape[1]):
        assert len(set((pts[:, j] * 512).astype(int))) == 512
    plan = screening_plan(study.with_cases(8))
    c = plan.cases[3]
    flat = c.scenario.to_flat()
    r, psi, z = (c.params[k] for k in ("aft_attachment_radius_m", "aft_attachment_azimuth_deg", "aft_attachment_axial_m"))
    assert flat["separation.attachment_aft"] == pytest.approx([r * math.cos(math.radians(psi)),
                                                               r * math.sin(math.radians(psi)), z])
    assert flat["line.damping_time"] == pytest.approx(c.params["line_loss_factor"] / (2 * math.pi * 0.71))
    assert flat["flight.separation_start"] == c.params["flight.separation_start"]
    # case i is the same point whatever the number of cases (a Sobol' prefix): a larger study extends a smaller one
    assert [x.case_id for x in screening_plan(study.with_cases(4)).cases] == [x.case_id for x in plan.cases[:4]]


def test_settled_stop_skips_the_stick_slip_tail():
    class Ev:
        def __init__(self, t, kind):
            self.t, self.kind = t, kind

    t = np.linspace(0.0, 100.0, 1001)
    length = np.minimum(t, 50.0) + np.where(t > 60.0, np.minimum(t - 60.0, 5.0), 0.0)  # stops at 50, slips to 55 by 65
    events = [Ev(50.0, "spool_stop"), Ev(60.0, "spool_slip"), Ev(65.0, "spool_stop")]
    assert settled_stop(t, length, events) == pytest.approx((65.0, 55.0))
    assert settled_stop(t, np.minimum(t, 50.0), events[:1]) == pytest.approx((50.0, 50.0))
    assert settled_stop(t, t, []) == (None, None)


def _rows(path: Path) -> list[dict[str, str]]:
    with path.open(newline="") as fh:
        return list(csv.DictReader(fh))


def _wait_for_lines(path: Path, n: int, proc: subprocess.Popen, timeout: float = 300.0) -> None:
    end = time.monotonic() + timeout  # a safety net against a hang, not a speed assertion
    while time.monotonic() < end:
        if path.exists() and path.read_text().count("\n") >= n:
            return
        if proc.poll() is not None:
            raise AssertionError(f"the study ended before it could be interrupted: {proc.communicate()}")
        time.sleep(0.05)
    raise AssertionError(f"{path} did not reach {n} lines")


def test_quick_study_interrupted_by_sigint_resumes_without_losing_a_case_and_rebuilds_its_report(tmp_path):
    """--quick (its 2 screening cases): SIGINT after the first case's row, the rerun runs only the second,
    the first row is kept byte for byte; every accepted case's settled stop is within 1 m and 1 s of
    958 m at T+448 s; --report-only rebuilds the same report from the table."""
    out = tmp_path / "q"
    env = {**os.environ, "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST"}
    cmd = [sys.executable, "-m", "oedipus_ros.cli.reconstruct", "--quick", "--screening-only", "--workers", "1",
           "--output-dir", str(out), "--no-progress"]
    proc = subprocess.Popen(cmd, cwd=REPO, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            start_new_session=True, preexec_fn=default_sigint)
    table = out / "screening.csv"
    try:
        _wait_for_lines(table, 2, proc)  # header + the first case
        os.killpg(proc.pid, signal.SIGINT)  # Ctrl-C: the whole foreground group
        _, err = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.communicate()
    assert proc.returncode == 130, err
    assert "interrupted" in err and "Traceback" not in err, err
    first = table.read_text().splitlines()
    assert len(first) == 2
    done = subprocess.run(cmd, cwd=REPO, env=env, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    lines = table.read_text().splitlines()
    assert len(lines) == 3 and lines[:2] == first  # the finished case kept as it was, the other one run once
    rows = _rows(table)
    assert [r["case_index"] for r in rows] == ["0", "1"] and all(r["status"] == "ok" for r in rows)
    accepted = [r for r in rows if r["calibration_accepted"] == "true"]
    assert accepted, "no case of the quick study was calibrated"
    for r in accepted:  # the calibration's acceptance, checked on the full run's own stop
        assert abs(float(r["F2_stop_length_m"]) - 958.0) <= LENGTH_TOLERANCE_M
        assert abs(float(r["F2_stop_T_s"]) - 448.0) <= TIME_TOLERANCE_S
        assert math.isfinite(float(r["r_F1b_tension_before_end_N"]))
        assert math.isnan(float(r["F6_aft_envelope_T800_deg"]))  # the quick flight ends at T+470 s
    report = (out / "RECONSTRUCTION.md").read_text()
    assert "## The flight facts and their pass fractions" in report and "F6" in report
    assert (out / "figures" / "reconstruction_marginals.png").stat().st_size > 0
    (out / "RECONSTRUCTION.md").unlink()
    cwd = os.getcwd()
    os.chdir(REPO)  # the quick study file's default location, as the command above ran
    try:
        assert main(["--quick", "--screening-only", "--output-dir", str(out), "--no-progress", "--report-only"]) == 0
    finally:
        os.chdir(cwd)
    assert (out / "RECONSTRUCTION.md").read_text() == report


def test_quick_study_file_is_the_full_one_narrowed():
    quick, full = load_study(QUICK), load_study(REPO / "config" / "studies" / "reconstruction.yaml")
    names = {i.name for i in full.inputs} - {"line_damping_model"}
    assert {i.name for i in quick.inputs} == names
    by = {i.name: i for i in full.inputs}
    for i in quick.inputs:  # every quick range lies inside the full one
        assert by[i.name].low <= i.low < i.high <= by[i.name].high


def test_a_study_text_with_a_fixed_and_sampled_key_is_refused(tmp_path):
    from oedipus_ros.errors import LocatedError

    with pytest.raises(LocatedError, match="both fixed"):
        loads_study(f"scenario: coupled_flight\ncases: 2\nset: {{flight.separation_start: 150}}\ninputs:\n  {START}",
                    path=tmp_path / "s.yaml")
    with pytest.raises(LocatedError, match="why"):
        loads_study("scenario: coupled_flight\ncases: 2\ninputs:\n  thrust.force: {low: 15, high: 55}\n",
                    path=tmp_path / "s.yaml")


def test_overrides_of_the_loss_factor_follow_the_damping_law():
    study = load_study(QUICK)
    base = screening_plan(study.with_cases(1)).cases[0].scenario
    ov = overrides_of(study, {"line_loss_factor": 0.1}, base)
    assert ov == {"line.damping_time": pytest.approx(0.1 / (2 * math.pi * 0.71))}


def test_the_reproduction_verdicts_block_is_replaced_not_repeated(tmp_path):
    from oedipus_ros.reconstruct.results import analyse
    from oedipus_ros.reports.reconstruction import REPRODUCTION_BEGIN, REPRODUCTION_END, update_reproduction

    res = analyse(load_study(QUICK), [], [])
    doc = tmp_path / "REPRODUCTION.md"
    assert not update_reproduction(doc, res)  # no page, nothing written
    doc.write_text("# Reproduction\n\nbody\n")
    assert update_reproduction(doc, res) and update_reproduction(doc, res)
    text = doc.read_text()
    assert text.startswith("# Reproduction\n\nbody\n") and text.count(REPRODUCTION_BEGIN) == 1
    assert text.rstrip().endswith(REPRODUCTION_END) and "Tension rise (F1)" in text and "spin-rate history" in text


def test_pass_fractions_are_split_by_the_damping_law_and_a_subset_is_not_called_a_prefix():
    from oedipus_ros.reconstruct.facts import FACT_GROUPS
    from oedipus_ros.reconstruct.results import analyse

    text = (REPO / "config" / "studies" / "reconstruction.yaml").read_text()
    two_laws = re.sub(r"choices: \[kelvin_voigt[^\]]*\]", "choices: [kelvin_voigt, zener]", text)
    study = loads_study(two_laws, path=REPO / "config" / "studies" / "two_laws.yaml")

    def row(index: int, law: str, passing: set[str], score: float) -> dict:
        return {"case_id": f"c{index}", "case_index": index, "status": "ok", "calibration_accepted": True,
                "line_damping_model": law, "score": score, **{f"pass_{g}": g in passing for g in FACT_GROUPS}}

    rows = [row(0, "kelvin_voigt", {"F0", "F6"}, 2.0), row(1, "zener", {"F0"}, 3.0),
            row(2, "zener", {"F0", "F6"}, 1.0), row(4, "zener", set(), 4.0)]
    res = analyse(study, rows, [])
    kv, zener = res.by_choice["line_damping_model"]["kelvin_voigt"], res.by_choice["line_damping_model"]["zener"]
    assert kv[0] == 1 and kv[1]["F6"] == 1.0 and kv[1]["F0"] == 1.0
    assert zener[0] == 3 and zener[1]["F0"] == pytest.approx(2 / 3) and zener[1]["F6"] == pytest.approx(1 / 3)
    assert kv[2] + zener[2] == len(res.survivors) and zener[2] == 1  # the best 10 % of 4: case 2
    assert not res.ran_prefix  # case 3 never ran
    assert analyse(study, rows[:3], []).ran_prefix
