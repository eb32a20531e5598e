"""Sweep files: schema, parsing and validation (nothing runs here).

A sweep file is YAML::

    scenario: aft_tether            # base scenario: a name in config/ or a path
    set:                            # optional: overrides applied to every case
      booms.n_modes: 1
    grid:                           # EITHER a full-factorial grid, key -> values
      tether.tension: [0.5, 1.0, 1.5]
      booms.loss_per_cycle: {start: 0.1, stop: 1.6, num: 4}   # = numpy.linspace
    random:                         # OR seeded random sampling
      n: 20                         #   number of cases, >= 1
      seed: 1                       #   default 0
      tether.tension: {low: 0.5, high: 1.5}            # uniform (ints: inclusive)
      booms.EI: {low: 20, high: 100, log: true}        # log-uniform
      booms.n_modes: {choices: [1, 2, 3]}              # uniform over a list
    metrics:
      report_times: [450, 800]      # flight times T+ (s) for the *_T<time>_deg columns
    reference: flight.csv           # optional: or {path: ..., quantity: deviation|coning|momentum_offset,
                                    #               grid: reference|model}
    output: sweeps/tension.csv      # .csv or .parquet; default sweeps/<sweep file stem>.csv
    runner: core                    # how a case runs: 'core' (fast path) or 'graph' (node graph, a bag per case)

Every key under ``set``, ``grid`` and ``random`` is a dotted scenario key (see
``oedipus-sim keys``), in the scenario's units (degrees for ``*_deg``). Paths:
``scenario`` (when it is a path) and ``reference`` are relative to the sweep
file's directory; ``output`` is relative to the current working directory
(it is a product of the run, like ``bags/``).

The file's structure is declared once, in :data:`SWEEP_FILE` (built from the
field types of :mod:`.fields`); :func:`load_sweep` reads the YAML with
:func:`oedipus_ros.yamlload.load_yaml` and checks it against that
declaration; :func:`oedipus_ros.sweep.cases.build_cases` then builds every
case's validated Scenario before anything runs. Every problem is a
:class:`LocatedError` naming the file, line and key.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
import hashlib
import json
import math
import os
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import LocatedError
from ..fit.reference import GRIDS, QUANTITIES
from ..scenario import all_keys, is_key, key_spec, resolve_scenario_path, ScenarioError
from ..yamlload import load_yaml, YamlMap
from .fields import At, Check, Choice, Field, Integer, Numbers, Record, Text, ValueType

#: runner name -> "module:function" that turns a CaseTask into a History (imported in the worker, so a
#: runner added here works in every engine). The core runner never imports rclpy. Shell-side runners
#: register themselves (``oedipus_ros.sweep.run.register_runner``): ``graph`` is added by importing
#: ``oedipus_ros.graph.sweep_runner`` (oedipus-sweep does).
RUNNERS = {"core": "oedipus_ros.sweep.run:run_core"}
OUTPUT_FORMATS = {".csv": "csv", ".parquet": "parquet", ".pq": "parquet"}
DEFAULT_REPORT_TIMES = (450.0, 800.0)
#: The most cases one sweep may have (a grid's product, ``random.n``, and the values of one grid key).
#: Every case is validated before any runs: on the 2-core test machine a tension grid of 10,000 cases
#: takes 6.5 s with ``--dry-run`` and one of 100,000 cases 52 s, so this bounds ``--dry-run`` to about a minute.
MAX_CASES = 100_000


@dataclass(frozen=True)
class Distribution:
    """One random-sampling key: uniform in [low, high] (log-uniform if ``log``), or a choice from ``choices``."""

    key: str
    low: Any = None
    high: Any = None
    log: bool = False
    choices: tuple[Any, ...] = ()

    def draw(self, rng: np.random.Generator) -> Any:
        if self.choices:
            return self.choices[int(rng.integers(len(self.choices)))]
        if key_spec(self.key).kind == "int":
            if self.log:
                return round(math.exp(rng.uniform(math.log(self.low), math.log(self.high))))
            return int(rng.integers(self.low, self.high + 1))
        if self.log:
            return float(math.exp(rng.uniform(math.log(self.low), math.log(self.high))))
        return float(rng.uniform(self.low, self.high))


@dataclass(frozen=True)
class ReferenceSpec:
    """``reference:``: the file, which quantity to compare, and the residual grid."""

    path: Path
    quantity: str | None = None
    grid: str = "reference"


@dataclass(frozen=True, eq=False)
class SweepSpec:
    """A parsed, structurally valid sweep file (the cases are built by :func:`~.cases.build_cases`).

    scenario_source: the resolved base scenario file. fixed: ``set:`` overrides.
    mode: ``grid`` or ``random``. grid: key -> values. random: key ->
    :class:`Distribution`, with ``n`` and ``seed``. report_times: flight times
    T+ (s). output: the table (``.csv`` or ``.parquet``). lines: the line of
    every sweep-file key, by dotted name (``grid.tether.tension``).
    """

    path: Path | None
    scenario: str
    scenario_source: Path
    description: str
    fixed: dict[str, Any]
    mode: str
    grid: dict[str, tuple[Any, ...]]
    random: dict[str, Distribution]
    n: int
    seed: int
    report_times: tuple[float, ...]
    reference: ReferenceSpec | None
    output: Path
    runner: str
    lines: dict[str, int] = field(default_factory=dict, repr=False)

    @property
    def keys(self) -> tuple[str, ...]:
        """The swept scenario keys, in file order (the parameter columns of the table)."""
        return tuple(self.grid) if self.mode == "grid" else tuple(self.random)

    @property
    def output_format(self) -> str:
        return OUTPUT_FORMATS[self.output.suffix.lower()]

    def error(self, reason: str, key: str | None = None) -> LocatedError:
        """A LocatedError located in this file (at ``key``'s line when known)."""
        return LocatedError(reason, key=key, path=self.path, line=self.lines.get(key or ""))

    def with_output(self, output: str | os.PathLike[str]) -> "SweepSpec":
        out = _output_path(str(output), At(None, "--output"))
        return SweepSpec(**{**self.__dict__, "output": out})


# --------------------------------------------------------------------------- value types of scenario keys


def _plain(value: Any) -> Any:
    """Coerced schema values back to plain YAML types (tuples -> lists) for overrides and columns."""
    return list(value) if isinstance(value, tuple) else value


def _coerce(key: str, value: Any, at: At) -> Any:
    """One value checked against the scenario key's type and range, plain again (raises LocatedError at ``at``)."""
    try:
        return _plain(key_spec(key).coerce(value, key))
    except ScenarioError as exc:
        raise at.error(exc.reason) from None


def _number(value: Any, at: At, *, integer: bool = False) -> Any:
    ok = isinstance(value, int) if integer else isinstance(value, (int, float))
    if isinstance(value, bool) or not ok or (not integer and not math.isfinite(value)):
        raise at.error(f"expected {'an integer' if integer else 'a finite number'}, got {value!r}")
    return value


def _distinct(values: list[Any], at: At) -> tuple[Any, ...]:
    seen: set[Any] = set()
    for v in values:
        h = json.dumps(v) if isinstance(v, list) else v
        if h in seen:
            raise at.error(f"value {v!r} is listed twice")
        seen.add(h)
    return tuple(values)


@dataclass(frozen=True)
class ScenarioKeys(ValueType):
    """A mapping of dotted scenario keys (nested or dotted, ``{tether: {tension: x}}`` or ``{tether.tension: x}``)
    to values, each read by ``fn(key, value, at)``; ``leaf(v)`` says whether a mapping value is a value (e.g.
    ``{start, stop, num}``) rather than a further level of keys."""

    fn: Callable[[str, Any, At], Any]
    leaf: Callable[[Any], bool] | None = None

    def read(self, value: Any, at: At) -> dict[str, Any]:
        out: dict[str, Any] = {}
        leaf = self.leaf or (lambda v: not isinstance(v, Mapping))

        def walk(d: Mapping[str, Any], prefix: str, where: At) -> None:
            for k, v in d.items():
                full = f"{prefix}.{k}" if prefix else k
                here = where.child(k, d)
                if not is_key(full) and isinstance(v, Mapping) and v and not leaf(v):
                    walk(v, full, here)
                    continue
                try:
                    key_spec(full)
                except ScenarioError as exc:
                    raise here.error(exc.reason) from None
                if full in out:
                    raise here.error("is given twice")
                out[full] = self.fn(full, v, here)

        walk(value, "", at)
        return out


def _fixed_value(key: str, value: Any, at: At) -> Any:
    return _coerce(key, value, at)


def _grid_values(key: str, raw: Any, at: At) -> tuple[Any, ...]:
    """``[v, ...]``, ``{values: [...]}`` or ``{start, stop, num}`` (numpy.linspace; ints rounded, distinct)."""
    spec = key_spec(key)
    if isinstance(raw, Mapping):
        if set(raw) == {"values"}:
            raw = raw["values"]
        elif set(raw) == {"start", "stop", "num"}:
            start = _number(raw["start"], at.child("start", raw))
            stop = _number(raw["stop"], at.child("stop", raw))
            num_at = at.child("num", raw)
            num = _number(raw["num"], num_at, integer=True)
            if num < 1:
                raise num_at.error(f"empty range: num = {num}, need >= 1")
            if num > MAX_CASES:
                raise num_at.error(f"num = {num} is more than the cap of {MAX_CASES} values per key "
                                   f"(a sweep has at most {MAX_CASES} cases)")
            if spec.kind not in ("float", "int"):
                raise at.error(f"start/stop/num needs a numeric key; {key} is {spec.type_name}")
            raw = [float(x) for x in np.linspace(start, stop, num)]
            if spec.kind == "int":
                raw = sorted({round(x) for x in raw})
        else:
            raise at.error(f"expected a list of values, or {{start, stop, num}}, got keys {sorted(raw)}")
    if spec.kind == "vec3" and isinstance(raw, list) and raw and all(isinstance(x, (int, float)) for x in raw):
        raise at.error("a vector key takes a list of vectors, e.g. [[0, 0, 1], [0, 0.1, 1]]")
    if not isinstance(raw, list):
        raise at.error(f"expected a list of values, got {raw!r}")
    if not raw:
        raise at.error("empty range: no values to sweep")
    if len(raw) > MAX_CASES:
        raise at.error(f"{len(raw)} values is more than the cap of {MAX_CASES} values per key")
    return _distinct([_coerce(key, v, at) for v in raw], at)


def _distribution(key: str, raw: Any, at: At) -> Distribution:
    """``{low, high}`` (optionally ``log: true``) or ``{choices: [...]}``."""
    spec = key_spec(key)
    if not isinstance(raw, Mapping):
        raise at.error(f"expected {{low, high}} or {{choices: [...]}}, got {raw!r}")
    if "choices" in raw:
        extra = sorted(set(raw) - {"choices"})
        if extra:
            raise at.error(f"'choices' cannot be combined with {extra}")
        ch = raw["choices"]
        ch_at = At(at.path, f"{at.key}.choices", at.line, at.lines)
        if not isinstance(ch, list):
            raise ch_at.error(f"choices must be a list, got {ch!r}")
        if not ch:
            raise ch_at.error("empty range: no choices")
        return Distribution(key, choices=tuple(_coerce(key, v, at) for v in ch))
    unknown = sorted(set(raw) - {"low", "high", "log"})
    if unknown or not {"low", "high"} <= set(raw):
        raise at.error(f"expected {{low, high}} (optionally log: true) or {{choices: [...]}}, got keys {sorted(raw)}")
    if spec.kind not in ("float", "int"):
        raise at.error(f"low/high needs a numeric key; {key} is {spec.type_name} ({spec.range_text()}): use choices")
    lo = _coerce(key, raw["low"], at)
    hi = _coerce(key, raw["high"], at)
    if not lo < hi:
        raise at.error(f"empty range: low = {lo:g} must be less than high = {hi:g}")
    log = raw.get("log", False)
    if not isinstance(log, bool):
        raise At(at.path, f"{at.key}.log", at.line, at.lines).error(f"log must be true or false, got {log!r}")
    if log and lo <= 0:
        raise at.error(f"log-uniform sampling needs low > 0, got {lo:g}")
    return Distribution(key, low=lo, high=hi, log=log)


def _is_grid_leaf(v: Any) -> bool:
    return not isinstance(v, Mapping) or set(v) in ({"values"}, {"start", "stop", "num"})


def _is_dist_leaf(v: Any) -> bool:
    return not isinstance(v, Mapping) or "choices" in v or "low" in v or "high" in v


# --------------------------------------------------------------------------- other values


def _output_path(raw: Any, at: At) -> Path:
    if not isinstance(raw, str) or not raw.strip():
        raise at.error(f"expected a file path ending in {', '.join(OUTPUT_FORMATS)}, got {raw!r}")
    out = Path(raw).expanduser()
    if out.suffix.lower() not in OUTPUT_FORMATS:
        raise at.error(f"{raw!r} must end in {', '.join(OUTPUT_FORMATS)} (CSV or Parquet)")
    if out.is_dir():
        raise LocatedError(f"{raw!r} is a directory", key=at.key)
    return out


def _relative_to(base: Path | None, raw: str) -> Path:
    p = Path(raw).expanduser()
    if base is not None and not p.is_absolute():
        return base.parent / p
    return p


def _scenario_source(raw: Any, at: At) -> tuple[str, Path]:
    scen = Text("a scenario name or path", nonempty=True).read(raw, at)
    cand = _relative_to(at.path, scen)
    try:
        return scen, (cand if cand.is_file() else resolve_scenario_path(scen))
    except ScenarioError as exc:
        raise at.error(exc.reason if exc.path is None else str(exc)) from None


def _quantities() -> tuple[str, ...]:
    return QUANTITIES


def _grids() -> tuple[str, ...]:
    return GRIDS


_REFERENCE_RECORD = Record(
    {
        "path": Field(Text("a file path", nonempty=True), "CSV of the flight's angles (relative to the sweep file)",
                      required="missing 'path:'"),
        "quantity": Field(Choice(_quantities), "deviation | coning | momentum_offset (default: every column found)"),
        "grid": Field(Choice(_grids), "residuals on the 'reference' or the 'model' time grid", default="reference"),
    },
    expected="a path, or {path, quantity, grid}",
)


def _reference(raw: Any, at: At) -> ReferenceSpec:
    if isinstance(raw, str):
        raw = YamlMap({"path": raw}, line=at.line)
    if not isinstance(raw, Mapping) or "path" not in raw:
        raise at.error(f"expected a path, or {{path, quantity, grid}}, got {raw!r}")
    r = _REFERENCE_RECORD.read(raw, at)
    return ReferenceSpec(_relative_to(at.path, r["path"]), r["quantity"], r["grid"])


# --------------------------------------------------------------------------- the sweep file


def _top_key_hint(key: str) -> str | None:
    if "." in key and is_key(key):
        return f"; scenario keys go under set:, grid: or random: (e.g. 'grid: {{{key}: [...]}}')"
    return None


def _before_top(raw: Mapping[str, Any], at: At) -> None:
    if "grid" in raw and "random" in raw:
        raise at.child("random", raw).error("give either 'grid:' or 'random:', not both")
    if "grid" not in raw and "random" not in raw:
        raise at.error("nothing to sweep: give 'grid: {key: [values]}' or 'random: {key: {low, high}, n: N}'")


def _check_top(values: dict[str, Any], at: At) -> None:
    fixed = values["set"]
    mode = "grid" if values["grid"] is not None else "random"
    swept = values["grid"] if mode == "grid" else values["random"]["keys"]
    for key in swept:
        if key in fixed:
            raise at.error(f"is both fixed (set: line {at.lines.get('set.' + key)}) and swept", f"{mode}.{key}")
    if mode == "grid":
        n = math.prod(len(v) for v in swept.values())
        if n > MAX_CASES:
            raise at.error(f"the grid has {n} cases, more than the cap of {MAX_CASES}", "grid")


def _grid(raw: Any, at: At) -> dict[str, tuple[Any, ...]]:
    if not isinstance(raw, Mapping) or not raw:
        raise at.error("empty grid: give at least one key with a list of values" if raw in (None, {}, [])
                       else f"expected a mapping of scenario keys to value lists, got {raw!r}")
    return ScenarioKeys(_grid_values, leaf=_is_grid_leaf).read(raw, at)


def _random_keys(raw: Any, at: At) -> dict[str, Distribution]:
    if not raw:
        raise at.error("no keys to sample: add e.g. 'tether.tension: {low: 0.5, high: 1.5}'")
    return ScenarioKeys(_distribution, leaf=_is_dist_leaf).read(raw, at)


def _set(raw: Any, at: At) -> dict[str, Any]:
    if not isinstance(raw, Mapping):
        raise at.error(f"expected a mapping of scenario keys to values, got {raw!r}")
    return ScenarioKeys(_fixed_value).read(raw, at)


#: The sweep file, declared: every top-level key, its type and meaning (the module docstring has an example).
SWEEP_FILE = Record(
    {
        "scenario": Field(Check(_scenario_source), "base scenario: a name in config/ or a path (relative to this file)",
                          required="missing 'scenario:' (the base scenario: a name such as aft_tether, or a path)"),
        "description": Field(Text("text"), "free text", default="", null_is_default=False),
        "set": Field(Check(_set), "overrides applied to every case: scenario key -> value", default=dict),
        "grid": Field(Check(_grid), "full-factorial grid: scenario key -> [values] | {values} | {start, stop, num}",
                      null_is_default=False),
        "random": Field(
            Record(
                {
                    "n": Field(Integer(1, MAX_CASES), "number of cases", required="missing n (the number of random cases)"),
                    "seed": Field(Integer(0), "seed of numpy.random.default_rng", default=0),
                },
                expected="a mapping with n, seed and scenario keys",
                rest=("keys", Check(_random_keys)),
            ),
            "seeded random sampling: n, seed, scenario key -> {low, high[, log]} | {choices}",
            null_is_default=False,
        ),
        "metrics": Field(
            Record({"report_times": Field(Numbers("flight times (s)", 0.0, 3600.0, " s"),
                                          "flight times T+ (s) of the *_T<time>_deg columns",
                                          default=DEFAULT_REPORT_TIMES)},
                   expected="a mapping (report_times: [...])"),
            "what each case reports", default=lambda: {"report_times": DEFAULT_REPORT_TIMES},
        ),
        "reference": Field(Check(_reference), "flight data to compare each case with: a path or {path, quantity, grid}"),
        "output": Field(Check(_output_path), "the table, .csv or .parquet (relative to the working directory)",
                        null_is_default=False),
        "runner": Field(Choice(lambda: tuple(RUNNERS)), "how a case runs: core | graph", default="core",
                        null_is_default=False),
    },
    expected="a mapping (scenario:, grid: / random:, ...)",
    unknown_hint=_top_key_hint,
    before=_before_top,
    check=_check_top,
)
TOP_KEYS = tuple(SWEEP_FILE.fields)


# --------------------------------------------------------------------------- public


def loads_sweep(text: str, *, path: str | os.PathLike[str] | None = None,
                output: str | os.PathLike[str] | None = None) -> SweepSpec:
    """Parse and check a sweep file's text (``path`` locates messages and relative paths)."""
    p = Path(path) if path is not None else None
    root, line = load_yaml(text, path=p, error=LocatedError)
    if root is None and line is None:
        raise LocatedError("file is empty; a sweep file needs 'scenario:' and 'grid:' or 'random:'", path=p)
    if not isinstance(root, YamlMap):
        raise LocatedError("top level must be a mapping (scenario:, grid: / random:, ...)", path=p, line=line)
    if output is not None and "output" in root:  # --output replaces the file's output: key unread
        kept = YamlMap({k: x for k, x in root.items() if k != "output"}, line=root.line)
        kept.key_lines = {k: ln for k, ln in root.key_lines.items() if k != "output"}
        root = kept
    at = At(p, None, None, {})
    v = SWEEP_FILE.read(root, at)
    scen, source = v["scenario"]
    mode = "grid" if v["grid"] is not None else "random"
    rnd = v["random"] or {"n": 0, "seed": 0, "keys": {}}
    if output is not None:
        out = _output_path(str(output), At(None, "--output"))
    elif v["output"] is not None:
        out = v["output"]
    else:
        out = Path("sweeps") / f"{p.stem if p is not None else 'sweep'}.csv"
    return SweepSpec(
        path=p, scenario=scen, scenario_source=source, description=v["description"], fixed=v["set"],
        mode=mode, grid=v["grid"] or {}, random=rnd["keys"],
        n=math.prod(len(x) for x in v["grid"].values()) if mode == "grid" else rnd["n"], seed=rnd["seed"],
        report_times=tuple(v["metrics"]["report_times"]), reference=v["reference"], output=out,
        runner=v["runner"], lines=at.lines,
    )


def load_sweep(path: str | os.PathLike[str], *, output: str | os.PathLike[str] | None = None) -> SweepSpec:
    """Read and check a sweep file (raises :class:`LocatedError` naming the file, line and key)."""
    p = Path(path).expanduser()
    try:
        text = p.read_text()
    except FileNotFoundError:
        raise LocatedError("no such sweep file", path=p) from None
    except IsADirectoryError:
        raise LocatedError("is a directory, not a sweep file", path=p) from None
    except OSError as exc:
        raise LocatedError(f"cannot read: {exc.strerror or exc}", path=p) from None
    except UnicodeDecodeError:
        raise LocatedError("is not a text (UTF-8) file", path=p) from None
    return loads_sweep(text, path=p, output=output)


def fingerprint(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()[:16]
