"""Property-based bad input: every generated scenario file, ``--set`` value, node params file,
tension-history CSV, sweep file and study file (``oedipus-reconstruct``) either loads (with finite
numbers only) or is refused with an input error whose message is one line -- what the commands
print as ``<prog>: error: <message>`` with exit status 2 -- within a memory bound (tracemalloc),
never another exception. A hang fails through pytest-timeout (the suite's limit), not a timed assertion.

Settings: a modest number of examples and no deadline (the examples' run time depends on the
machine; a deadline would make the suite speed-dependent). A longer local run:
``OEDIPUS_HYPOTHESIS_PROFILE=long .venv/bin/python -m pytest -q tests/cli/test_property_inputs.py``.
"""

from __future__ import annotations

import contextlib
import io
import math
import os
import tempfile
import tracemalloc
from pathlib import Path

import pytest
import yaml
from hypothesis import event, HealthCheck, given, settings
from hypothesis import strategies as st

from oedipus_ros.cli._entry import report
from oedipus_ros.errors import InputError
from oedipus_ros.graph_names import EXIT_INPUT
from oedipus_ros.scenario import describe_keys

settings.register_profile("ci", max_examples=15, deadline=None, database=None,
                          suppress_health_check=[HealthCheck.too_slow])
settings.register_profile("medium", max_examples=150, deadline=None, database=None,
                          suppress_health_check=[HealthCheck.too_slow])
settings.register_profile("long", max_examples=1000, deadline=None, suppress_health_check=[HealthCheck.too_slow])
PROFILE = os.environ.get("OEDIPUS_HYPOTHESIS_PROFILE", "ci")

#: The most memory (bytes, tracemalloc peak) loading one generated input may take.
MEMORY_BOUND = 64 * 2**20

KEYS = describe_keys()
KEY_NAMES = [k.key for k in KEYS]


def refused_or_loaded(load, prog: str = "oedipus-sim"):  # noqa: ANN001, ANN201
    """Run ``load()``; return its value, or None if it raised an input error that the commands turn
    into one line and exit 2 (as ``prog`` prints it). Any other exception, or more than MEMORY_BOUND,
    fails the example."""
    tracemalloc.start()
    try:
        try:
            value = load()
        except InputError as exc:
            err = io.StringIO()
            with contextlib.redirect_stderr(err):
                rc = report(prog, exc)
            assert rc == EXIT_INPUT
            lines = err.getvalue().splitlines()
            lead = f"{prog}: error: "
            assert len(lines) == 1 and lines[0].startswith(lead) and len(lines[0]) > len(lead), lines
            value = None
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    assert peak < MEMORY_BOUND, f"loading took {peak / 2**20:.0f} MiB"
    return value


def assert_finite(scenario) -> None:  # noqa: ANN001
    """A loaded scenario holds finite numbers only (so no run starts from NaN or inf)."""
    for key, v in scenario.to_flat().items():
        for x in (v if isinstance(v, (list, tuple)) else [v]):
            if isinstance(x, float):
                assert math.isfinite(x), f"{key} = {v}"


# -- values -----------------------------------------------------------------------------------------

numbers = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.integers(min_value=-10**30, max_value=10**30),
    st.sampled_from([0, 1, -1, 1e-170, 1e-6, 0.1, 1e308, 2**63, -0.0]),
)
scalars = st.one_of(numbers, st.booleans(), st.none(), st.text(max_size=20))
values = st.recursive(scalars, lambda inner: st.lists(inner, max_size=4), max_leaves=8)
value_texts = st.one_of(
    values.map(lambda v: yaml.safe_dump(v, default_flow_style=True).strip().removesuffix("...").strip()),
    st.text(max_size=30),
    st.sampled_from(["[1, 2]", "[1e-170, 0, 0]", "[nan, 0, 1]", ".inf", "-.inf", "&a [*a]", "[&a 1, *a, *a]",
                     "{a: 1}", "!!python/object:os.system", "'", "[", "1e999", "0x10", "1_000", "true", "~"]),
)


def as_file_value(v):  # noqa: ANN001, ANN201
    """A generated value as YAML can hold it (tuples as lists)."""
    return list(v) if isinstance(v, tuple) else v


@settings(settings.get_profile(PROFILE))
@given(key=st.sampled_from(KEY_NAMES), text=value_texts)
def test_any_set_value_loads_or_is_one_line(key, text):
    from oedipus_ros.scenario import load_scenario

    sc = refused_or_loaded(lambda: load_scenario("aft_tether", overrides={key: text}))
    if sc is not None:
        assert_finite(sc)


scenario_docs = st.dictionaries(
    st.one_of(st.sampled_from(KEY_NAMES), st.text(max_size=12)), values, max_size=6)


@settings(settings.get_profile(PROFILE))
@given(doc=scenario_docs, wrapped=st.booleans())
def test_any_scenario_file_loads_or_is_one_line(doc, wrapped):
    from oedipus_ros.scenario import loads_scenario

    body = {"/**": {"ros__parameters": doc}} if wrapped else doc
    text = yaml.safe_dump(body, default_flow_style=False, allow_unicode=True)
    sc = refused_or_loaded(lambda: loads_scenario(text, path="generated.yaml"))
    if sc is not None:
        assert_finite(sc)


@settings(settings.get_profile(PROFILE))
@given(text=st.text(max_size=200))
def test_any_text_as_a_scenario_file_loads_or_is_one_line(text):
    from oedipus_ros.scenario import loads_scenario

    sc = refused_or_loaded(lambda: loads_scenario(text, path="generated.yaml"))
    if sc is not None:
        assert_finite(sc)


@settings(settings.get_profile(PROFILE))
@given(doc=scenario_docs, overrides=st.lists(st.tuples(st.sampled_from(KEY_NAMES), value_texts), max_size=3))
def test_any_node_params_file_is_accepted_or_one_line_and_exit_2(doc, overrides):
    from oedipus_ros.ros.params import check_ros_arguments

    with tempfile.TemporaryDirectory() as d:
        params = Path(d) / "params.yaml"
        params.write_text(yaml.safe_dump({"/**": {"ros__parameters": doc}}, allow_unicode=True))
        argv = ["tether_node", "--ros-args", "--params-file", str(params)]
        for key, text in overrides:
            argv += ["-p", f"{key}:={text}"]
        err = io.StringIO()
        tracemalloc.start()
        try:
            with contextlib.redirect_stderr(err):
                rc = check_ros_arguments(argv, node="tether_node")
            _, peak = tracemalloc.get_traced_memory()
        finally:
            tracemalloc.stop()
    assert peak < MEMORY_BOUND
    if rc:
        lines = err.getvalue().splitlines()
        assert rc == 2 and len(lines) == 1 and lines[0].startswith("error: "), lines
    else:
        assert err.getvalue() == ""


# -- tension-history CSVs --------------------------------------------------------------------------

csv_cells = st.one_of(numbers.map(str), st.text(alphabet=",\n\r\"' x#-.e0123456789", max_size=8))
csv_texts = st.one_of(
    st.builds(lambda head, rows: head + "".join(",".join(r) + "\n" for r in rows),
              st.sampled_from(["flight_time_s,tension_N\n", "tension_N,flight_time_s\n", "flight_time_s\n", "",
                               "a,b\n", "flight_time_s,tension_N,extra\n"]),
              st.lists(st.lists(csv_cells, min_size=0, max_size=3), max_size=6)),
    st.text(max_size=100),
)


@settings(settings.get_profile(PROFILE))
@given(text=csv_texts, raw=st.one_of(st.none(), st.binary(max_size=64)))
def test_any_tension_history_csv_loads_or_is_one_line(text, raw):
    from oedipus_ros.scenario import load_scenario

    with tempfile.TemporaryDirectory() as d:
        csv = Path(d) / "tension.csv"
        csv.write_bytes(raw if raw is not None else text.encode())
        sc = refused_or_loaded(lambda: load_scenario("aft_tether", overrides={"tether.history_csv": str(csv)}))
    if sc is not None:
        assert_finite(sc)


# -- sweep files -----------------------------------------------------------------------------------

sweep_docs = st.fixed_dictionaries(
    {"scenario": st.sampled_from(["aft_tether", "aft_free", "nope", 3])},
    optional={
        "grid": st.dictionaries(st.sampled_from(KEY_NAMES[:30] + ["bogus"]),
                                st.lists(values, max_size=3) | values, max_size=2),
        "random": st.fixed_dictionaries({"n": st.integers(-2, 4) | st.text(max_size=3)},
                                        optional={"seed": st.integers(-5, 5),
                                                  "keys": st.dictionaries(st.sampled_from(KEY_NAMES[:30]), values,
                                                                          max_size=2)}),
        "set": st.dictionaries(st.sampled_from(KEY_NAMES), values, max_size=2),
        "metrics": values,
        "runner": st.sampled_from(["core", "graph", "other"]),
        "output": st.sampled_from(["out.csv", "out.parquet", "out.txt", "../x.csv", ""]),
    })


@settings(settings.get_profile(PROFILE))
@given(doc=sweep_docs)
def test_any_sweep_file_loads_and_validates_or_is_one_line(doc):
    from oedipus_ros.sweep.cases import build_cases
    from oedipus_ros.sweep.spec import loads_sweep

    with tempfile.TemporaryDirectory() as d:
        text = yaml.safe_dump(doc, allow_unicode=True)
        cases = refused_or_loaded(lambda: build_cases(loads_sweep(text, path=Path(d) / "sweep.yaml")))
    for case in cases or ():
        assert_finite(case.scenario)


# -- study files (oedipus-reconstruct) ------------------------------------------------------------

#: Numeric scenario keys a study samples (and a few others: a vector, a text key, an int key).
STUDY_KEYS = ["flight.separation_start", "spool.core_radius", "spool.inertia", "thrust.force",
              "booms.loss_per_cycle", "initial.coning_deg", "initial.nutation_phase_deg", "line.EA",
              "line.damping_time", "separation.attachment_aft", "scenario.name", "line.beads"]


def _study_input_names() -> list[str]:
    from oedipus_ros.reconstruct.study import DERIVED

    return [*DERIVED, *STUDY_KEYS, "bogus", "flight.separation_strat"]


#: An input as a study file gives it: mostly {low, high, why} with numbers anywhere (NaN, inf, huge,
#: reversed), sometimes log, choices, a missing why, an unknown field.
study_input = st.one_of(
    st.builds(lambda lo, hi, log, why: {"low": lo, "high": hi, **log, **why},
              numbers, numbers, st.sampled_from([{}, {"log": True}, {"log": False}, {"log": "yes"}]),
              st.sampled_from([{"why": "a reason"}, {}, {"why": ""}, {"why": 3}])),
    st.builds(lambda lo, width, why: {"low": lo, "high": lo + width, "why": why},
              st.floats(0.0, 300.0), st.floats(1e-6, 100.0), st.just("inside the key's range, often")),
    st.fixed_dictionaries({"choices": st.lists(values, max_size=3), "why": st.just("choices")}),
    st.fixed_dictionaries({}, optional={"low": values, "high": values, "log": values, "choices": values,
                                        "why": values, "weight": values}),
    values,
)
study_docs = st.builds(
    lambda base, changes, drop: {k: v for k, v in {**base, **changes}.items() if k not in drop},
    st.fixed_dictionaries({
        "scenario": st.sampled_from(["coupled_flight", "aft_tether"]),
        "cases": st.integers(1, 4),
        "seed": st.integers(0, 100),
        "design": st.sampled_from(["sobol", "lhs"]),
        "set": st.just({"flight.end": 470.0}),
        "output": st.just("screening.csv"),
        "inputs": st.dictionaries(st.sampled_from(STUDY_KEYS[:7]),
                                  st.builds(lambda lo, w: {"low": lo, "high": lo + w, "why": "r"},
                                            st.floats(0.0, 1.0), st.floats(1e-3, 2.0)), min_size=1, max_size=3),
    }),
    st.fixed_dictionaries({}, optional={
        "description": values,
        "scenario": st.sampled_from(["nope", "../aft_tether", 3, None, "", "config/aft_tether.yaml"]),
        "cases": st.one_of(st.integers(-2, 6), st.sampled_from([65_537, 10**12, 2.5, "many", None, True, [1]])),
        "seed": st.one_of(st.integers(-5, 2**70), values),
        "design": st.one_of(st.sampled_from(["halton", "", None]), values),
        "set": st.one_of(st.dictionaries(st.sampled_from(KEY_NAMES), values, max_size=2), values),
        "output": st.sampled_from(["out.parquet", "out.txt", "", "../x.csv", None, 7]),
        "converged": st.one_of(values, st.fixed_dictionaries({}, optional={
            "best": st.one_of(st.integers(-1, 20_000), values),
            "set": st.one_of(st.dictionaries(st.sampled_from(KEY_NAMES), values, max_size=2), values),
            "output": st.sampled_from(["conv.csv", "conv.txt", "", None])})),
        "inputs": st.one_of(values, st.dictionaries(st.sampled_from(_study_input_names()), study_input, max_size=4)),
        "extra": values,
    }),
    st.sets(st.sampled_from(["scenario", "cases", "inputs", "output"]), max_size=1),
)


def _check_study_plan(plan, study) -> None:  # noqa: ANN001
    """A loaded study's cases: finite scenarios, each numeric input's value inside its [low, high]."""
    assert len(plan.cases) >= 1
    for case in plan.cases:
        assert_finite(case.scenario)
        for inp in study.inputs:
            v = case.params[inp.name]
            assert v in inp.choices if inp.choices else inp.low <= v <= inp.high, (inp, v)


@pytest.fixture(scope="module")
def study_imports():
    """What loading a study imports (scipy's qmc, the report layer) before the memory is measured."""
    from scipy.stats import qmc  # noqa: F401

    from oedipus_ros.cli import reconstruct  # noqa: F401
    from oedipus_ros.reconstruct import results  # noqa: F401
    from oedipus_ros.reports import reconstruction  # noqa: F401


@settings(settings.get_profile(PROFILE))
@given(doc=study_docs)
def test_any_study_file_loads_and_validates_or_is_one_line(doc, study_imports):
    from oedipus_ros.reconstruct.study import load_study, screening_plan

    with tempfile.TemporaryDirectory() as d:
        path = Path(d) / "study.yaml"
        path.write_text(yaml.safe_dump(doc, allow_unicode=True))
        loaded = refused_or_loaded(lambda: (lambda st_: (st_, screening_plan(st_)))(load_study(path)),
                                   prog="oedipus-reconstruct")
    event("loaded" if loaded is not None else "refused")  # both kinds occur (--hypothesis-show-statistics)
    if loaded is not None:
        study, plan = loaded
        _check_study_plan(plan, study)


@settings(settings.get_profile(PROFILE))
@given(text=st.one_of(st.text(max_size=200), st.sampled_from([
    "a: &a [*a]\n", "x: &x [1]\ny: &y [*x, *x, *x]\nz: [*y, *y, *y]\n", "!!python/object:os.system {}\n",
    "scenario: aft_tether\ncases: 1\ninputs: {thrust.force: {low: .nan, high: 2, why: r}}\n", "- 1\n", "[", ""])))
def test_any_text_as_a_study_file_loads_or_is_one_line(text, study_imports):
    from oedipus_ros.reconstruct.study import loads_study

    study = refused_or_loaded(lambda: loads_study(text, path="generated.yaml"), prog="oedipus-reconstruct")
    assert study is None or len(study.inputs) >= 1


@settings(settings.get_profile(PROFILE))
@given(doc=study_docs)
def test_any_study_file_through_the_command_is_one_line_and_exit_2(doc, study_imports):
    """``oedipus-reconstruct STUDY --report-only``: a bad file is refused before anything runs; a good
    one gets as far as the report, which has no results table yet. Either way one line and exit 2."""
    from oedipus_ros.cli.reconstruct import main

    with tempfile.TemporaryDirectory() as d:
        path = Path(d) / "study.yaml"
        path.write_text(yaml.safe_dump(doc, allow_unicode=True))
        err = io.StringIO()
        tracemalloc.start()
        try:
            with contextlib.redirect_stderr(err):
                rc = main([str(path), "--report-only", "--output-dir", str(Path(d) / "out"), "--no-progress"])
            _, peak = tracemalloc.get_traced_memory()
        finally:
            tracemalloc.stop()
        assert not (Path(d) / "out").exists()  # nothing written
    assert peak < MEMORY_BOUND, f"{peak / 2**20:.0f} MiB"
    lines = [ln for ln in err.getvalue().splitlines() if ln.strip()]
    event("reached the report" if lines and "no results in" in lines[0] else "refused")
    assert rc == EXIT_INPUT and len(lines) == 1 and lines[0].startswith("oedipus-reconstruct: error: "), lines
    assert "Traceback" not in err.getvalue()


@pytest.mark.parametrize("text", ["output:\n  sample_dt: 1e-6\n", "field:\n  direction: [1e-170, 0, 0]\n",
                                  "tether:\n  tension: .nan\n"])
def test_the_known_bad_values_are_refused(text):
    """The generators above reach these; kept as plain examples so the cases always run."""
    from oedipus_ros.scenario import loads_scenario

    assert refused_or_loaded(lambda: loads_scenario(text, path="known.yaml")) is None
