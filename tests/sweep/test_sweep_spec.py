"""The sweep file's declared schema: every bad key reported at its line; grid sizes capped (fast: nothing runs)."""

from __future__ import annotations

import os
import resource
import subprocess
import sys
from pathlib import Path

import pytest

import oedipus_ros.graph.sweep_runner  # noqa: F401 - registers runner "graph", as oedipus-sweep does
from oedipus_ros.sweep import loads_sweep
from oedipus_ros.errors import LocatedError
from oedipus_ros.sweep.spec import MAX_CASES, SWEEP_FILE, TOP_KEYS
from oedipus_ros.yamlload import YamlMap, load_yaml

HEAD = "scenario: aft_tether\n"


def _error(tmp_path: Path, text: str) -> LocatedError:
    with pytest.raises(LocatedError) as info:
        loads_sweep(text, path=tmp_path / "s.yaml")
    return info.value


@pytest.mark.parametrize(
    ("body", "key", "line", "fragment"),
    [
        # nested bad keys, each at the line of the key itself
        ("grid:\n  tether:\n    tension: [1]\nmetrics:\n  report_tims: [450]\n", "metrics.report_tims", 6,
         "did you mean 'report_times'"),
        ("grid:\n  tether.tension: [1]\nreference:\n  path: x.csv\n  gird: model\n", "reference.gird", 6,
         "did you mean 'grid'"),
        ("grid:\n  tether.tension: [1]\nreference:\n  path: x.csv\n  quantity: conig\n", "reference.quantity", 6,
         "did you mean 'coning'"),
        ("grid:\n  tether:\n    tension:\n      start: 0\n      stop: 1\n      num: -1\n", "grid.tether.tension.num", 7,
         "empty range"),
        ("grid:\n  tether.tension: [1]\nmetrics:\n  report_times: [450, 450]\n", "metrics.report_times", 5,
         "twice"),
        ("random:\n  n: 2\n  seed: -3\n  tether.tension: {low: 0, high: 1}\n", "random.seed", 4, ">= 0"),
        ("random:\n  n: 2\n  tether:\n    tension: {low: 0, high: 1, log: yes please}\n", "random.tether.tension.log",
         5, "true or false"),
        ("grid:\n  tether.tension: [1]\nrunner: graf\n", "runner", 4, "did you mean 'graph'"),
        ("set:\n  tether:\n    tensoin: 1\ngrid:\n  tether.theta_deg: [5]\n", "set.tether.tensoin", 4,
         "did you mean 'tether.tension'"),
        ("grid:\n  tether.tension: [1]\ngrid.x: 1\n", "grid.x", 4, "unknown key"),
    ],
)
def test_every_bad_key_is_reported_at_its_line(tmp_path, body, key, line, fragment):
    e = _error(tmp_path, HEAD + body)
    assert (e.key, e.line) == (key, line) and fragment in e.reason, str(e)


def test_the_declaration_lists_the_keys_and_documents_each():
    assert TOP_KEYS == ("scenario", "description", "set", "grid", "random", "metrics", "reference", "output", "runner")
    for name, f in SWEEP_FILE.fields.items():
        assert f.doc, name


def test_yaml_errors_are_the_scenario_loaders_and_located(tmp_path):
    e = _error(tmp_path, HEAD + "grid:\n\ttether.tension: [1]\n")
    assert "malformed YAML" in e.reason and "tabs are not allowed" in e.reason and e.line == 3
    e = _error(tmp_path, HEAD + "grid: {tether.tension: [1]}\ngrid: {tether.tension: [2]}\n")
    assert (e.key, e.line) == ("grid", 3) and "given twice (lines 2 and 3)" in e.reason
    e = _error(tmp_path, HEAD + "base: &b {tether.tension: [1]}\ngrid:\n  <<: *b\n")
    assert "merge keys" in e.reason and e.line == 4


def test_load_yaml_keeps_lines_and_ros_floats():
    root, line = load_yaml("a:\n  b: 1e-8\n  c: [1, {d: 2}]\n", error=LocatedError)
    assert line == 1 and isinstance(root, YamlMap) and root == {"a": {"b": 1e-8, "c": [1, {"d": 2}]}}
    assert root["a"].line_of("b") == 2 and root["a"].line_of("c") == 3 and root["a"]["c"].line == 3
    with pytest.raises(LocatedError, match="recursive"):
        load_yaml("a: &x [*x]\n", error=LocatedError)


# --------------------------------------------------------------------------- grid sizes capped


def _limit_memory() -> None:  # 1.5 GB of address space: a grid that tries to grow past it fails instead of swapping
    resource.setrlimit(resource.RLIMIT_AS, (3 << 29, 3 << 29))


def test_a_huge_grid_is_refused_at_once_naming_the_key_and_the_cap(tmp_path):
    p = tmp_path / "huge.yaml"
    p.write_text(HEAD + "grid:\n  tether.tension: {start: 0, stop: 1, num: 100000000}\n"
                 f"output: {tmp_path / 'out.csv'}\n")
    env = {**os.environ, "PYTHONWARNINGS": "ignore"}
    r = subprocess.run([sys.executable, "-m", "oedipus_ros.cli.sweep", str(p), "--dry-run", "--no-progress"],
                       capture_output=True, text=True, timeout=120, env=env, preexec_fn=_limit_memory)
    assert r.returncode == 2, r.stderr[-2000:]
    assert r.stderr.count("\n") == 1 and "Traceback" not in r.stderr
    assert f"{p}:3: grid.tether.tension.num:" in r.stderr and f"cap of {MAX_CASES}" in r.stderr


@pytest.mark.parametrize(
    ("body", "key"),
    [
        (f"grid:\n  tether.tension: {{start: 0, stop: 1, num: {MAX_CASES + 1}}}\n", "grid.tether.tension.num"),
        (f"grid:\n  tether.tension: {{start: 0, stop: 1, num: {MAX_CASES // 10 + 1}}}\n"
         "  tether.theta_deg: {start: 0, stop: 1, num: 10}\n", "grid"),
        (f"random:\n  n: {MAX_CASES + 1}\n  tether.tension: {{low: 0, high: 1}}\n", "random.n"),
    ],
)
def test_grids_and_random_sampling_share_one_cap(tmp_path, body, key):
    e = _error(tmp_path, HEAD + body)
    assert e.key == key and f"the cap of {MAX_CASES}" in e.reason, str(e)
    assert loads_sweep(HEAD + body.replace(str(MAX_CASES + 1), str(MAX_CASES)).replace(
        str(MAX_CASES // 10 + 1), str(MAX_CASES // 10)), path=tmp_path / "s.yaml").n == MAX_CASES

