"""Property-based bad input: every generated scenario file, ``--set`` value, node params file,
tension-history CSV and sweep file either loads (with finite numbers only) or is refused with an
input error whose message is one line -- what the commands print as ``<prog>: error: <message>``
with exit status 2 -- within a memory bound (tracemalloc), never another exception.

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
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from oedipus_ros.cli._entry import report
from oedipus_ros.errors import InputError
from oedipus_ros.graph_names import EXIT_INPUT
from oedipus_ros.scenario import describe_keys

settings.register_profile("ci", max_examples=15, deadline=None, database=None,
                          suppress_health_check=[HealthCheck.too_slow])
settings.register_profile("long", max_examples=1000, deadline=None, suppress_health_check=[HealthCheck.too_slow])
PROFILE = os.environ.get("OEDIPUS_HYPOTHESIS_PROFILE", "ci")

#: The most memory (bytes, tracemalloc peak) loading one generated input may take.
MEMORY_BOUND = 64 * 2**20

KEYS = describe_keys()
KEY_NAMES = [k.key for k in KEYS]


def refused_or_loaded(load):  # noqa: ANN001, ANN201
    """Run ``load()``; return its value, or None if it raised an input error that the commands turn
    into one line and exit 2. Any other exception, or more than MEMORY_BOUND, fails the example."""
    tracemalloc.start()
    try:
        try:
            value = load()
        except InputError as exc:
            err = io.StringIO()
            with contextlib.redirect_stderr(err):
                rc = report("oedipus-sim", exc)
            assert rc == EXIT_INPUT
            lines = err.getvalue().splitlines()
            assert len(lines) == 1 and lines[0].startswith("oedipus-sim: error: ") and len(lines[0]) > 21, lines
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


@pytest.mark.parametrize("text", ["output:\n  sample_dt: 1e-6\n", "field:\n  direction: [1e-170, 0, 0]\n",
                                  "tether:\n  tension: .nan\n"])
def test_the_known_bad_values_are_refused(text):
    """The generators above reach these; kept as plain examples so the cases always run."""
    from oedipus_ros.scenario import loads_scenario

    assert refused_or_loaded(lambda: loads_scenario(text, path="known.yaml")) is None
