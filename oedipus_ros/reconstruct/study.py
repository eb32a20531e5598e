"""Study files: every uncertain input with its range and reasoning, the quasi-random design, the cases.

A study file (``config/studies/*.yaml``)::

    description: ...
    scenario: coupled_flight          # the base scenario (a name in config/ or a path)
    cases: 512                        # >= 1 screening cases
    seed: 18                          # the design's scrambling seed
    design: sobol                     # sobol (scrambled Sobol') | lhs (Latin hypercube), scipy.stats.qmc
    set: {output.sample_dt: 0.1}      # scenario keys fixed for every case
    output: docs/reconstruction/screening.csv     # the screening table (relative to the working directory)
    converged:
      best: 20                        # the best cases by score re-run on the converged line
      set: {line.per_wavelength: 10}  # that line's keys (default: oedipus_ros.reconstruct.case.CONVERGED_LINE)
      output: docs/reconstruction/converged.csv
    inputs:                           # name -> {low, high[, log]} | {choices: [...]}, and why: "..."
      flight.separation_start: {low: 121, high: 225, why: "..."}
      aft_attachment_radius_m: {low: 0, high: 0.18, why: "..."}

An input is a scenario key (``oedipus-sim keys``), in the scenario's units, or one of the derived
inputs of :data:`DERIVED` (a quantity that sets several keys, e.g. an attachment's radius, azimuth and
axial lever arm -> ``separation.attachment_aft``). Every input needs ``why`` (its reasoning, quoted in
the report). Bad input is a :class:`~oedipus_ros.errors.LocatedError` naming the file, line and key: an
unknown input, an empty range, a range outside the key's allowed range, zero cases.

The design: ``scipy.stats.qmc`` (scrambled Sobol' or a Latin hypercube) over the unit cube of the
inputs (one dimension each; a choice input takes floor(u k) of its k choices; log-uniform inputs are
uniform in log), drawn for ``cases`` points with ``seed``; case i is the same point whatever
``cases`` is for Sobol' (raising it extends the list, and a rerun skips what is done), not for a
Latin hypercube. Case ids are the sweep package's (:func:`oedipus_ros.sweep.case_id`: a hash of the
case's resolved scenario and the evaluation salt).
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..scenario import Scenario, ScenarioError, is_key, key_spec, read_scenario_file, resolve_scenario_path
from ..sweep.cases import Case, case_id
from ..errors import LocatedError
from ..sweep.fields import At, Check, Choice, Field, Integer, Record, Text
from ..sweep.run import Plan
from ..sweep.spec import SweepSpec
from ..sweep.table import Column
from ..yamlload import YamlMap, load_yaml

DESIGNS = ("sobol", "lhs")
MAX_STUDY_CASES = 65_536
RUNNER_SCREENING = "oedipus_ros.reconstruct.case:run_screening"
RUNNER_CONVERGED = "oedipus_ros.reconstruct.case:run_converged"


# --------------------------------------------------------------------------- derived inputs


@dataclass(frozen=True)
class Derived:
    """A derived input: its unit, the allowed range [lo, hi], what it means, and the choices when categorical."""

    unit: str
    lo: float | None
    hi: float | None
    doc: str
    choices: tuple[str, ...] = ()


DERIVED: dict[str, Derived] = {
    "aft_attachment_radius_m": Derived("m", 0.0, 5.0, "distance of the tether's aft end from the aft spin axis"),
    "aft_attachment_azimuth_deg": Derived("deg", 0.0, 360.0, "its azimuth about the aft body z axis from body x"),
    "aft_attachment_axial_m": Derived("m", -5.0, 5.0, "its axial lever arm (body z) from the aft mass centre"),
    "forward_exit_radius_m": Derived("m", 0.0, 5.0, "distance of the spool exit from the forward spin axis"),
    "forward_exit_azimuth_deg": Derived("deg", 0.0, 360.0, "its azimuth about the forward body z axis"),
    "forward_exit_axial_m": Derived("m", -5.0, 5.0, "its axial lever arm (body z) from the forward mass centre"),
    "line_EA_N": Derived("N", 1e2, 1e9, "axial stiffness line.EA; line.linear_density follows it (the copper area: "
                                        "2.0 g/m at 8e3 N to 3.6 g/m at 5e4 N, linear in log EA, clipped to that band)"),
    "line_damping_model": Derived("", None, None, "the line's damping law (line.damping_model)",
                                  choices=("kelvin_voigt", "zener")),
    "line_loss_factor": Derived("", 0.0, 1.0, "the line's axial loss factor at the spin frequency Omega: Kelvin-Voigt "
                                              "line.damping_time = eta / Omega, Zener line.loss_factor = eta"),
}
_ATTACH = {"aft": ("aft_attachment", "separation.attachment_aft"),
           "forward": ("forward_exit", "separation.attachment_forward")}


def linear_density_for(EA: float) -> float:
    """line.linear_density (kg/m) for a sampled EA (N): 2.0 g/m at 8e3 N to 3.6 g/m at 5e4 N, linear in
    log EA, clipped to that band (docs/reconstruction/RESEARCH.md, table 3.1: the copper area sets both)."""
    x = (math.log(EA) - math.log(8e3)) / (math.log(5e4) - math.log(8e3))
    return 1e-3 * (2.0 + 1.6 * min(max(x, 0.0), 1.0))


# --------------------------------------------------------------------------- the file


@dataclass(frozen=True)
class Input:
    """One uncertain input: uniform on [low, high] (log-uniform if ``log``) or one of ``choices``; ``why``."""

    name: str
    low: Any = None
    high: Any = None
    log: bool = False
    choices: tuple[Any, ...] = ()
    why: str = ""
    unit: str = ""

    def value(self, u: float) -> Any:
        """The input's value at the unit coordinate u in [0, 1)."""
        if self.choices:
            return self.choices[min(int(u * len(self.choices)), len(self.choices) - 1)]
        if self.log:
            return float(math.exp(math.log(self.low) + u * (math.log(self.high) - math.log(self.low))))
        return float(self.low + u * (self.high - self.low))

    @property
    def range_text(self) -> str:
        if self.choices:
            return " | ".join(map(str, self.choices)) + " (equal weights)"
        return f"{'log-' if self.log else ''}U[{self.low:g}, {self.high:g}]" + (f" {self.unit}" if self.unit else "")


@dataclass(frozen=True, eq=False)
class Study:
    """A parsed, checked study file."""

    path: Path | None
    description: str
    scenario_source: Path
    cases: int
    seed: int
    design: str
    fixed: dict[str, Any]
    inputs: tuple[Input, ...]
    output: Path
    best: int
    converged_set: dict[str, Any] | None
    converged_output: Path
    lines: dict[str, int] = field(default_factory=dict, repr=False)

    def error(self, reason: str, key: str | None = None) -> LocatedError:
        return LocatedError(reason, key=key, path=self.path, line=self.lines.get(key or ""))

    def with_cases(self, n: int) -> "Study":
        return Study(**{**self.__dict__, "cases": int(n)})

    def with_outputs(self, directory: Path) -> "Study":
        return Study(**{**self.__dict__, "output": directory / self.output.name,
                        "converged_output": directory / self.converged_output.name})


def _scenario_keys(raw: Any, at: At) -> dict[str, Any]:
    if not isinstance(raw, Mapping):
        raise at.error(f"expected a mapping of scenario keys to values, got {raw!r}")
    out = {}
    for k, v in raw.items():
        here = at.child(k, raw)
        try:
            out[k] = key_spec(k).coerce(v, k)
        except ScenarioError as exc:
            raise here.error(exc.reason) from None
        if isinstance(out[k], tuple):
            out[k] = list(out[k])
    return out


def _bound_check(name: str, value: Any, at: At) -> Any:
    """A low/high value checked against the input's allowed range (scenario key or derived input)."""
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise at.error(f"expected a finite number, got {value!r}")
    if name in DERIVED:
        d = DERIVED[name]
        if (d.lo is not None and value < d.lo) or (d.hi is not None and value > d.hi):
            raise at.error(f"{value:g} is outside the allowed range [{d.lo:g}, {d.hi:g}] {d.unit}".rstrip())
        return float(value)
    try:
        return key_spec(name).coerce(value, name)
    except ScenarioError as exc:
        raise at.error(exc.reason) from None


def _input(name: str, raw: Any, at: At) -> Input:
    if name not in DERIVED and not is_key(name):
        # difflib only for an unknown input's hint
        import difflib

        from ..scenario import all_keys

        near = difflib.get_close_matches(name, [*DERIVED, *all_keys()], n=1, cutoff=0.6)
        hint = f"; did you mean {near[0]!r}?" if near else ""
        raise at.error(f"unknown input{hint} (a scenario key, see oedipus-sim keys, or one of {', '.join(DERIVED)})")
    if not isinstance(raw, Mapping):
        raise at.error(f"expected {{low, high[, log], why}} or {{choices: [...], why}}, got {raw!r}")
    why = raw.get("why")
    if not isinstance(why, str) or not why.strip():
        raise at.error("needs 'why:' (the reasoning for its range, quoted in the report)")
    unknown = sorted(set(raw) - {"low", "high", "log", "choices", "why"})
    if unknown:
        raise at.child(unknown[0], raw).error("unknown field (allowed: low, high, log, choices, why)")
    unit = DERIVED[name].unit if name in DERIVED else key_spec(name).unit
    if "choices" in raw:
        ch = raw["choices"]
        if not isinstance(ch, list) or not ch:
            raise at.child("choices", raw).error("empty range: give a non-empty list of choices")
        allowed = DERIVED[name].choices if name in DERIVED else None
        values = []
        for c in ch:
            if allowed is not None:
                if c not in allowed:
                    raise at.child("choices", raw).error(f"{c!r} is not one of {', '.join(allowed)}")
                values.append(c)
            else:
                values.append(_bound_check(name, c, at) if key_spec(name).kind in ("float", "int") else
                              _choice_value(name, c, at))
        if len(set(map(str, values))) != len(values):
            raise at.child("choices", raw).error("lists a choice twice")
        return Input(name, choices=tuple(values), why=why.strip(), unit=unit)
    if name in DERIVED and DERIVED[name].choices:
        raise at.error(f"a categorical input: give choices: [{', '.join(DERIVED[name].choices)}]")
    if name not in DERIVED and key_spec(name).kind not in ("float", "int"):
        raise at.error(f"low/high needs a numeric key; {name} is {key_spec(name).type_name}: use choices")
    if not {"low", "high"} <= set(raw):
        raise at.error("expected low and high (or choices)")
    lo = _bound_check(name, raw["low"], at.child("low", raw))
    hi = _bound_check(name, raw["high"], at.child("high", raw))
    if not lo < hi:
        raise at.error(f"empty range: low = {lo:g} must be less than high = {hi:g}")
    log = raw.get("log", False)
    if not isinstance(log, bool):
        raise at.child("log", raw).error(f"log must be true or false, got {log!r}")
    if log and lo <= 0:
        raise at.error(f"log-uniform sampling needs low > 0, got {lo:g}")
    return Input(name, low=lo, high=hi, log=log, why=why.strip(), unit=unit)


def _choice_value(name: str, value: Any, at: At) -> Any:
    try:
        v = key_spec(name).coerce(value, name)
    except ScenarioError as exc:
        raise at.error(exc.reason) from None
    return list(v) if isinstance(v, tuple) else v


def _inputs(raw: Any, at: At) -> tuple[Input, ...]:
    if not isinstance(raw, Mapping) or not raw:
        raise at.error("no inputs: give at least one 'name: {low, high, why}'")
    out = tuple(_input(k, v, at.child(k, raw)) for k, v in raw.items())
    names = {i.name for i in out}
    for side, (stem, key) in _ATTACH.items():
        parts = {f"{stem}_radius_m", f"{stem}_azimuth_deg", f"{stem}_axial_m"}
        if names & parts and key in names:
            raise at.error(f"{key} and its derived inputs ({', '.join(sorted(parts & names))}) are both sampled")
    if "line_loss_factor" in names and ("line.damping_time" in names or "line.loss_factor" in names):
        raise at.error("line_loss_factor sets line.damping_time / line.loss_factor: do not sample those too")
    if "line_EA_N" in names and ("line.EA" in names or "line.linear_density" in names):
        raise at.error("line_EA_N sets line.EA and line.linear_density: do not sample those too")
    model = next((i for i in out if i.name == "line_damping_model"), None)
    if model is not None and "zener" in model.choices and not is_key("line.damping_model"):
        raise at.child("line_damping_model", raw).error(
            "the choice 'zener' needs the scenario key line.damping_model (the Zener line), which this build's "
            "schema does not have")
    return out


def _output(raw: Any, at: At) -> Path:
    if not isinstance(raw, str) or not raw.strip() or not raw.endswith((".csv", ".parquet")):
        raise at.error(f"expected a file path ending in .csv or .parquet, got {raw!r}")
    return Path(raw).expanduser()


def _scenario_source(raw: Any, at: At) -> Path:
    name = Text("a scenario name or path", nonempty=True).read(raw, at)
    cand = Path(name).expanduser()
    if at.path is not None and not cand.is_absolute():
        cand = at.path.parent / cand
    try:
        return cand if cand.is_file() else resolve_scenario_path(name)
    except ScenarioError as exc:
        raise at.error(exc.reason if exc.path is None else str(exc)) from None


_CONVERGED = Record({
    "best": Field(Integer(0, 10_000), "the best cases by score re-run on the converged line", default=20),
    "set": Field(Check(_scenario_keys), "the converged line's scenario keys (default: case.CONVERGED_LINE)"),
    "output": Field(Check(_output), "the converged re-runs' table", null_is_default=False),
}, expected="a mapping (best, set, output)")

STUDY_FILE = Record({
    "description": Field(Text("text"), "free text", default="", null_is_default=False),
    "scenario": Field(Check(_scenario_source), "base scenario", required="missing 'scenario:' (the base scenario)"),
    "cases": Field(Integer(1, MAX_STUDY_CASES), "screening cases",
                   required="missing 'cases:' (the number of screening cases, >= 1)"),
    "seed": Field(Integer(0), "the design's seed", default=0),
    "design": Field(Choice(DESIGNS), "sobol | lhs", default="sobol", null_is_default=False),
    "set": Field(Check(_scenario_keys), "scenario keys fixed for every case", default=dict),
    "output": Field(Check(_output), "the screening table", null_is_default=False),
    "converged": Field(_CONVERGED, "the converged re-run", default=lambda: {"best": 20, "set": None, "output": None}),
    "inputs": Field(Check(_inputs), "the uncertain inputs", required="missing 'inputs:' (the uncertain inputs)"),
}, expected="a mapping (scenario:, cases:, inputs:, ...)")


def loads_study(text: str, *, path: str | os.PathLike[str] | None = None) -> Study:
    """Parse and check a study file's text (``path`` locates messages and relative paths)."""
    p = Path(path) if path is not None else None
    root, line = load_yaml(text, path=p, error=LocatedError)
    if not isinstance(root, YamlMap):
        raise LocatedError("a study file is a mapping (scenario:, cases:, inputs:, ...)", path=p, line=line)
    at = At(p, None, None, {})
    v = STUDY_FILE.read(root, at)
    stem = p.stem if p is not None else "study"
    out = v["output"] or Path("docs/reconstruction") / f"{stem}_screening.csv"
    conv = v["converged"]
    study = Study(path=p, description=v["description"], scenario_source=v["scenario"], cases=v["cases"],
                  seed=v["seed"], design=v["design"], fixed=v["set"], inputs=v["inputs"], output=out,
                  best=conv["best"], converged_set=conv["set"],
                  converged_output=conv["output"] or out.with_name(out.stem.replace("_screening", "") + "_converged.csv"),
                  lines=at.lines)
    for i in study.inputs:
        if i.name in study.fixed:
            raise study.error("is both fixed (set:) and sampled (inputs:)", f"inputs.{i.name}")
    return study


def load_study(path: str | os.PathLike[str]) -> Study:
    """Read and check a study file (a :class:`LocatedError` names the file, line and key)."""
    p = Path(path).expanduser()
    try:
        text = p.read_text()
    except FileNotFoundError:
        raise LocatedError("no such study file", path=p) from None
    except IsADirectoryError:
        raise LocatedError("is a directory, not a study file", path=p) from None
    except UnicodeDecodeError:
        raise LocatedError("is not a text (UTF-8) file", path=p) from None
    return loads_study(text, path=p)


# --------------------------------------------------------------------------- the design and the cases


def design(study: Study) -> np.ndarray:
    """The unit-cube points (cases, inputs) of the study's design."""
    # scipy.stats.qmc only when a design is drawn
    from scipy.stats import qmc

    d = len(study.inputs)
    if study.design == "lhs":
        return qmc.LatinHypercube(d=d, seed=study.seed).random(study.cases)
    sob = qmc.Sobol(d=d, scramble=True, seed=study.seed)
    m = max(0, math.ceil(math.log2(study.cases)))
    return sob.random_base2(m)[: study.cases]  # a power-of-two prefix keeps the balance; case i fixed


def overrides_of(study: Study, values: Mapping[str, Any], base: Scenario) -> dict[str, Any]:
    """The scenario keys one case sets: its sampled values, the derived inputs expanded (attachments from
    radius / azimuth / axial lever arm, the loss factor to the damping law's key, EA with its density)."""
    out = {k: v for k, v in values.items() if k not in DERIVED}
    flat = base.to_flat()
    for side, (stem, key) in _ATTACH.items():
        names = (f"{stem}_radius_m", f"{stem}_azimuth_deg", f"{stem}_axial_m")
        if any(n in values for n in names):
            x0, y0, z0 = flat[key]
            r = values.get(names[0], math.hypot(x0, y0))
            psi = math.radians(values.get(names[1], math.degrees(math.atan2(y0, x0))))
            z = values.get(names[2], z0)
            out[key] = [r * math.cos(psi), r * math.sin(psi), z]
    if "line_EA_N" in values:
        out["line.EA"] = values["line_EA_N"]
        out["line.linear_density"] = linear_density_for(values["line_EA_N"])
    model = values.get("line_damping_model", flat.get("line.damping_model", "kelvin_voigt"))
    if "line_damping_model" in values and is_key("line.damping_model"):
        out["line.damping_model"] = model
    if "line_loss_factor" in values:
        eta = values["line_loss_factor"]
        if model == "zener":
            out["line.loss_factor"] = eta
        else:
            omega = 2.0 * math.pi * flat["spin.rate_rev_s"]
            out["line.damping_time"] = eta / omega
    return out


def study_cases(study: Study, salt: str, extra: Mapping[str, Any] | None = None) -> list[Case]:
    """Every case of the design, validated (a value the scenario refuses is a LocatedError naming the input)."""
    try:
        source = read_scenario_file(study.scenario_source)
        base = source.scenario(dict(study.fixed))
    except ScenarioError as exc:
        raise study.error(str(exc), "scenario") from None
    pts = design(study)
    cases: list[Case] = []
    seen: set[str] = set()
    for row in pts:
        values = {i.name: i.value(float(u)) for i, u in zip(study.inputs, row)}
        ov = {**study.fixed, **overrides_of(study, values, base), **(extra or {})}
        try:
            scen = source.scenario(ov)
        except ScenarioError as exc:
            label = ", ".join(f"{k}={v}" for k, v in values.items())
            raise study.error(f"{exc.reason} (in the case {label})", f"inputs.{exc.key}" if exc.key else None) from None
        cid = case_id(scen, salt)
        if cid in seen:
            continue
        seen.add(cid)
        cases.append(Case(len(cases), cid, values, scen))
    return cases


def metric_columns() -> list[Column]:
    """The metric columns of a study's table, in order (the calibration, the facts, the score, the energy)."""
    # the table's energy columns: the coupled build's, loaded with the columns
    from ..scenario.coupled_build import ENERGY_COLUMNS
    from .case import ENERGY_SPLIT_COLUMNS
    from .facts import FACT_GROUPS, FACTS, MEASURED

    cols = [Column("brake_torque_Nm", "float"), Column("shutoff_rate_rad_s", "float"),
            Column("calibration_accepted", "bool"), Column("calibration_corrections", "int"),
            Column("calibration_cheap_evaluations", "int"), Column("calibration_cheap_ok", "bool"),
            Column("stop_time_miss_s", "float"), Column("stop_length_miss_m", "float"), Column("beads", "int")]
    cols += [Column(c, "float") for c in MEASURED]
    cols += [Column(f"r_{f.column}", "float") for f in FACTS]
    cols += [Column(f"pass_{g}", "bool") for g in FACT_GROUPS]
    cols += [Column("score", "float"), Column("pass_all", "bool")]
    cols += [Column(k, "float") for k in ENERGY_COLUMNS if k != "energy_from_T_s"]
    cols += [Column(k, "float") for k in ENERGY_SPLIT_COLUMNS]
    cols += [Column("coning_T450_deg", "float"), Column("deviation_T450_deg", "float"),
             Column("coning_T800_deg", "float"), Column("deviation_T800_deg", "float"),
             Column("simulated_s", "float"), Column("wall_time_s", "float"), Column("rhs_evaluations", "int")]
    return cols


def table_columns(study: Study) -> list[Column]:
    params = [Column(i.name, "str" if i.choices and isinstance(i.choices[0], str) else "float") for i in study.inputs]
    return [Column("case_id", "str"), Column("case_index", "int"), *params, Column("status", "str"),
            *metric_columns(), Column("error", "str")]


def _spec(study: Study, output: Path, runner: str) -> SweepSpec:
    """The sweep package's view of the study (what its table, lock, engines and progress bar read)."""
    return SweepSpec(path=study.path, scenario=str(study.scenario_source), scenario_source=study.scenario_source,
                     description=study.description, fixed=dict(study.fixed), mode="random", grid={}, random={},
                     n=study.cases, seed=study.seed, report_times=(450.0, 800.0), reference=None, output=output,
                     runner=runner)


def _salt(study: Study, stage: str) -> str:
    # json only for the salt
    import json

    return json.dumps({"study": stage, "design": study.design, "seed": study.seed, "rows": 1}, sort_keys=True)


def screening_plan(study: Study) -> Plan:
    """The screening cases as a sweep :class:`~oedipus_ros.sweep.run.Plan` (every case validated now)."""
    salt = _salt(study, "screening")
    spec = _spec(study, study.output, "reconstruct-screening")
    return _Plan(spec, study_cases(study, salt), None, table_columns(study), salt, RUNNER_SCREENING)


def converged_plan(study: Study, chosen: list[Case]) -> Plan:
    """The converged re-runs of ``chosen`` screening cases (their inputs, the converged line's keys)."""
    # case.py is the runner module the workers import: not at import time here
    from .case import CONVERGED_LINE

    salt = _salt(study, "converged")
    keys = study.converged_set if study.converged_set is not None else CONVERGED_LINE
    source = read_scenario_file(study.scenario_source)
    base = source.scenario(dict(study.fixed))
    cases = []
    for c in chosen:
        try:
            scen = source.scenario({**study.fixed, **overrides_of(study, c.params, base), **keys})
        except ScenarioError as exc:
            raise study.error(f"the converged line's keys: {exc.reason}", "converged.set") from None
        cases.append(Case(len(cases), case_id(scen, salt), dict(c.params), scen))
    spec = _spec(study, study.converged_output, "reconstruct-converged")
    return _Plan(spec, cases, None, table_columns(study), salt, RUNNER_CONVERGED)


@dataclass(frozen=True, eq=False)
class _Plan(Plan):
    """A sweep Plan whose tasks name the study's runner (module:function, imported in each worker)."""

    target: str = RUNNER_SCREENING

    def tasks(self):  # noqa: ANN201
        # the sweep's task type, when the tasks are built
        from ..sweep.run import CaseTask

        src = str(self.spec.scenario_source)
        return [CaseTask(c.case_id, c.index, c.params, c.scenario.to_flat(), src, self.spec.report_times, self.target)
                for c in self.cases]
