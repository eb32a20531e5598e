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

:func:`load_sweep` checks the file's structure; :func:`oedipus_ros.sweep.cases.build_cases`
then builds every case's validated Scenario before anything runs. Every
problem is a :class:`SweepError` naming the file, line and key.
"""

from __future__ import annotations

import difflib
import hashlib
import math
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import yaml
from yaml.nodes import MappingNode, Node, SequenceNode

from ..scenario import ScenarioError, all_keys, key_spec, resolve_scenario_path
from ..yamlload import RosSafeLoader as _Loader  # reads 1e-8 as a float, as ROS 2 does
from .errors import SweepError

__all__ = ["SweepSpec", "Distribution", "ReferenceSpec", "load_sweep", "loads_sweep", "TOP_KEYS", "RUNNERS",
           "OUTPUT_FORMATS"]

TOP_KEYS = ("scenario", "description", "set", "grid", "random", "metrics", "reference", "output", "runner")
#: runner name -> "module:function" that turns a CaseTask into a History (imported in the worker, so a
#: runner added here works in every engine). A graph runner (one bag per case, through the rclpy node
#: graph) is the planned second entry; the core runner never imports rclpy.
RUNNERS = {"core": "oedipus_ros.sweep.run:run_core", "graph": "oedipus_ros.sweep.graph_runner:run_graph"}
OUTPUT_FORMATS = {".csv": "csv", ".parquet": "parquet", ".pq": "parquet"}
DEFAULT_REPORT_TIMES = (450.0, 800.0)
_MAX_CASES = 1_000_000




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
    T+ (s). output: the table (``.csv`` or ``.parquet``).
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

    def error(self, reason: str, key: str | None = None) -> SweepError:
        """A SweepError located in this file (at ``key``'s line when known)."""
        return SweepError(reason, key=key, path=self.path, line=self.lines.get(key or ""))

    def with_output(self, output: str | os.PathLike[str]) -> "SweepSpec":
        out = _output_path(str(output), self.path, self.lines.get("output"), key="--output")
        return SweepSpec(**{**self.__dict__, "output": out})


# --------------------------------------------------------------------------- YAML with line numbers


def _construct(node: Node, prefix: str, lines: dict[str, int], path: Path | None) -> Any:
    """Node -> Python value, recording the line of every mapping key under its dotted path."""
    if isinstance(node, MappingNode):
        out: dict[str, Any] = {}
        for k, v in node.value:
            if k.tag == "tag:yaml.org,2002:merge":
                raise SweepError("YAML merge keys ('<<') are not supported", path=path, line=k.start_mark.line + 1)
            key = _scalar(k, path)
            if not isinstance(key, str) or not key:
                raise SweepError(f"keys must be non-empty strings, got {key!r}", key=prefix or None, path=path,
                                 line=k.start_mark.line + 1)
            full = f"{prefix}.{key}" if prefix else key
            if key in out:
                raise SweepError(f"is given twice (lines {lines[full]} and {k.start_mark.line + 1})", key=full,
                                 path=path, line=k.start_mark.line + 1)
            lines[full] = k.start_mark.line + 1
            out[key] = _construct(v, full, lines, path)
        return out
    if isinstance(node, SequenceNode):
        return [_construct(v, prefix, lines, path) for v in node.value]
    return _scalar(node, path)


def _scalar(node: Node, path: Path | None) -> Any:
    try:
        return _Loader("").construct_object(node, deep=True)
    except yaml.YAMLError as exc:
        raise SweepError(f"malformed YAML value: {getattr(exc, 'problem', exc)}", path=path,
                         line=node.start_mark.line + 1) from None


def _parse_yaml(text: str, path: Path | None) -> tuple[dict[str, Any], dict[str, int]]:
    try:
        root = yaml.compose(text, Loader=_Loader)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        problem = getattr(exc, "problem", None) or str(exc)
        line = mark.line + 1 if mark is not None else None
        extra = f" (line {line}, column {mark.column + 1})" if mark is not None else ""
        raise SweepError(f"malformed YAML: {problem}{extra}", path=path, line=line) from None
    if root is None:
        raise SweepError("file is empty; a sweep file needs 'scenario:' and 'grid:' or 'random:'", path=path)
    if not isinstance(root, MappingNode):
        raise SweepError("top level must be a mapping (scenario:, grid: / random:, ...)", path=path,
                         line=root.start_mark.line + 1)
    lines: dict[str, int] = {}
    return _construct(root, "", lines, path), lines


# --------------------------------------------------------------------------- validation helpers


def _scenario_key(key: str, where: str, path: Path | None, lines: dict[str, int]) -> None:
    if key not in all_keys():
        try:
            key_spec(key)
        except ScenarioError as exc:
            raise SweepError(exc.reason, key=f"{where}.{key}", path=path, line=lines.get(f"{where}.{key}")) from None


def _coerce(key: str, value: Any, where: str, path: Path | None, lines: dict[str, int]) -> Any:
    """Check one value against the key's schema type and range (raises SweepError naming where.key)."""
    try:
        return key_spec(key).coerce(value, key)
    except ScenarioError as exc:
        raise SweepError(exc.reason, key=f"{where}.{key}", path=path, line=lines.get(f"{where}.{key}")) from None


def _plain(value: Any) -> Any:
    """Coerced schema values back to plain YAML types (tuples -> lists) for overrides and columns."""
    return list(value) if isinstance(value, tuple) else value


def _number(value: Any, name: str, path: Path | None, line: int | None, *, integer: bool = False) -> Any:
    ok = isinstance(value, int) if integer else isinstance(value, (int, float))
    if isinstance(value, bool) or not ok or (not integer and not math.isfinite(value)):
        raise SweepError(f"expected {'an integer' if integer else 'a finite number'}, got {value!r}", key=name,
                         path=path, line=line)
    return value


def _grid_values(key: str, raw: Any, path: Path | None, lines: dict[str, int]) -> tuple[Any, ...]:
    name = f"grid.{key}"
    line = lines.get(name)
    kind = key_spec(key).kind
    if isinstance(raw, dict):
        if set(raw) == {"values"}:
            raw = raw["values"]
        elif set(raw) == {"start", "stop", "num"}:
            start = _number(raw["start"], f"{name}.start", path, lines.get(f"{name}.start"))
            stop = _number(raw["stop"], f"{name}.stop", path, lines.get(f"{name}.stop"))
            num = _number(raw["num"], f"{name}.num", path, lines.get(f"{name}.num"), integer=True)
            if num < 1:
                raise SweepError(f"empty range: num = {num}, need >= 1", key=f"{name}.num", path=path,
                                 line=lines.get(f"{name}.num"))
            if kind not in ("float", "int"):
                raise SweepError(f"start/stop/num needs a numeric key; {key} is {key_spec(key).type_name}",
                                 key=name, path=path, line=line)
            raw = [float(x) for x in np.linspace(start, stop, num)]
            if kind == "int":
                raw = sorted({round(x) for x in raw})
        else:
            raise SweepError(f"expected a list of values, or {{start, stop, num}}, got keys {sorted(raw)}",
                             key=name, path=path, line=line)
    if kind == "vec3" and isinstance(raw, list) and raw and all(isinstance(x, (int, float)) for x in raw):
        raise SweepError("a vector key takes a list of vectors, e.g. [[0, 0, 1], [0, 0.1, 1]]", key=name,
                         path=path, line=line)
    if not isinstance(raw, list):
        raise SweepError(f"expected a list of values, got {raw!r}", key=name, path=path, line=line)
    if not raw:
        raise SweepError("empty range: no values to sweep", key=name, path=path, line=line)
    values = tuple(_plain(_coerce(key, v, "grid", path, lines)) for v in raw)
    seen: list[Any] = []
    for v in values:
        if v in seen:
            raise SweepError(f"value {v!r} is listed twice", key=name, path=path, line=line)
        seen.append(v)
    return values


def _distribution(key: str, raw: Any, path: Path | None, lines: dict[str, int]) -> Distribution:
    name = f"random.{key}"
    line = lines.get(name)
    spec = key_spec(key)
    if not isinstance(raw, dict):
        raise SweepError(f"expected {{low, high}} or {{choices: [...]}}, got {raw!r}", key=name, path=path, line=line)
    if "choices" in raw:
        extra = sorted(set(raw) - {"choices"})
        if extra:
            raise SweepError(f"'choices' cannot be combined with {extra}", key=name, path=path, line=line)
        ch = raw["choices"]
        if not isinstance(ch, list):
            raise SweepError(f"choices must be a list, got {ch!r}", key=f"{name}.choices", path=path, line=line)
        if not ch:
            raise SweepError("empty range: no choices", key=f"{name}.choices", path=path, line=line)
        return Distribution(key, choices=tuple(_plain(_coerce(key, v, "random", path, lines)) for v in ch))
    unknown = sorted(set(raw) - {"low", "high", "log"})
    if unknown or not {"low", "high"} <= set(raw):
        raise SweepError(f"expected {{low, high}} (optionally log: true) or {{choices: [...]}}, got keys "
                         f"{sorted(raw)}", key=name, path=path, line=line)
    if spec.kind not in ("float", "int"):
        raise SweepError(f"low/high needs a numeric key; {key} is {spec.type_name} ({spec.range_text()}): "
                         "use choices", key=name, path=path, line=line)
    lo = _coerce(key, raw["low"], "random", path, lines)
    hi = _coerce(key, raw["high"], "random", path, lines)
    if not lo < hi:
        raise SweepError(f"empty range: low = {lo:g} must be less than high = {hi:g}", key=name, path=path, line=line)
    log = raw.get("log", False)
    if not isinstance(log, bool):
        raise SweepError(f"log must be true or false, got {log!r}", key=f"{name}.log", path=path, line=line)
    if log and lo <= 0:
        raise SweepError(f"log-uniform sampling needs low > 0, got {lo:g}", key=name, path=path, line=line)
    return Distribution(key, low=lo, high=hi, log=log)


def _output_path(raw: Any, path: Path | None, line: int | None, key: str = "output") -> Path:
    if not isinstance(raw, str) or not raw.strip():
        raise SweepError(f"expected a file path ending in {', '.join(OUTPUT_FORMATS)}, got {raw!r}", key=key,
                         path=path if key == "output" else None, line=line if key == "output" else None)
    out = Path(raw).expanduser()
    if out.suffix.lower() not in OUTPUT_FORMATS:
        raise SweepError(f"{raw!r} must end in {', '.join(OUTPUT_FORMATS)} (CSV or Parquet)", key=key,
                         path=path if key == "output" else None, line=line if key == "output" else None)
    if out.is_dir():
        raise SweepError(f"{raw!r} is a directory", key=key)
    return out


def _relative_to(base: Path | None, raw: str) -> Path:
    p = Path(raw).expanduser()
    if base is not None and not p.is_absolute():
        return base.parent / p
    return p


# --------------------------------------------------------------------------- public


def loads_sweep(text: str, *, path: str | os.PathLike[str] | None = None,
                output: str | os.PathLike[str] | None = None) -> SweepSpec:
    """Parse and check a sweep file's text (``path`` locates messages and relative paths)."""
    p = Path(path) if path is not None else None
    data, lines = _parse_yaml(text, p)

    def err(reason: str, key: str | None = None) -> SweepError:
        return SweepError(reason, key=key, path=p, line=lines.get(key or ""))

    for k in data:
        if k not in TOP_KEYS:
            near = difflib.get_close_matches(k, TOP_KEYS, n=1, cutoff=0.6)
            hint = f"; did you mean {near[0]!r}?" if near else ""
            if "." in k and k in all_keys():
                hint = f"; scenario keys go under set:, grid: or random: (e.g. 'grid: {{{k}: [...]}}')"
            raise err(f"unknown key{hint} (allowed: {', '.join(TOP_KEYS)})", k)

    # base scenario
    if "scenario" not in data:
        raise SweepError("missing 'scenario:' (the base scenario: a name such as aft_tether, or a path)", path=p)
    scen = data["scenario"]
    if not isinstance(scen, str) or not scen.strip():
        raise err(f"expected a scenario name or path, got {scen!r}", "scenario")
    cand = _relative_to(p, scen)
    try:
        source = cand if cand.is_file() else resolve_scenario_path(scen)
    except ScenarioError as exc:
        raise err(exc.reason if exc.path is None else str(exc), "scenario") from None
    description = data.get("description", "")
    if not isinstance(description, str):
        raise err(f"expected text, got {description!r}", "description")

    # fixed overrides
    fixed_raw = data.get("set") or {}
    if not isinstance(fixed_raw, dict):
        raise err(f"expected a mapping of scenario keys to values, got {fixed_raw!r}", "set")
    fixed = _flatten_keys(fixed_raw, "set", p, lines)
    fixed = {k: _plain(_coerce(k, v, "set", p, lines)) for k, v in fixed.items()}

    # grid / random
    has_grid, has_random = "grid" in data, "random" in data
    if has_grid and has_random:
        raise err("give either 'grid:' or 'random:', not both", "random")
    if not (has_grid or has_random):
        raise SweepError("nothing to sweep: give 'grid: {key: [values]}' or 'random: {key: {low, high}, n: N}'",
                         path=p)
    grid: dict[str, tuple[Any, ...]] = {}
    random: dict[str, Distribution] = {}
    n, seed = 0, 0
    if has_grid:
        raw = data["grid"]
        if not isinstance(raw, dict) or not raw:
            raise err("empty grid: give at least one key with a list of values" if raw in (None, {}, [])
                      else f"expected a mapping of scenario keys to value lists, got {raw!r}", "grid")
        for key, values in _flatten_keys(raw, "grid", p, lines, leaf=_is_grid_leaf).items():
            if key in fixed:
                raise err(f"is both fixed (set: line {lines.get('set.' + key)}) and swept", f"grid.{key}")
            grid[key] = _grid_values(key, values, p, lines)
        n = math.prod(len(v) for v in grid.values())
        if n > _MAX_CASES:
            raise err(f"the grid has {n} cases, more than {_MAX_CASES}", "grid")
    else:
        raw = data["random"]
        if not isinstance(raw, dict):
            raise err(f"expected a mapping with n, seed and scenario keys, got {raw!r}", "random")
        if "n" not in raw:
            raise err("missing n (the number of random cases)", "random")
        n = raw["n"]
        if isinstance(n, bool) or not isinstance(n, int) or n < 1:
            raise err(f"must be an integer >= 1, got {n!r}" + (" (empty sweep)" if n in (0,) else ""), "random.n")
        if n > _MAX_CASES:
            raise err(f"{n} cases is more than {_MAX_CASES}", "random.n")
        seed = raw.get("seed", 0)
        if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
            raise err(f"must be an integer >= 0, got {seed!r}", "random.seed")
        dists = {k: v for k, v in raw.items() if k not in ("n", "seed")}
        if not dists:
            raise err("no keys to sample: add e.g. 'tether.tension: {low: 0.5, high: 1.5}'", "random")
        for key, d in _flatten_keys(dists, "random", p, lines, leaf=_is_dist_leaf).items():
            if key in fixed:
                raise err(f"is both fixed (set: line {lines.get('set.' + key)}) and swept", f"random.{key}")
            random[key] = _distribution(key, d, p, lines)

    # metrics
    metrics = data.get("metrics") or {}
    if not isinstance(metrics, dict):
        raise err(f"expected a mapping (report_times: [...]), got {metrics!r}", "metrics")
    for k in metrics:
        if k != "report_times":
            raise err("unknown key (allowed: report_times)", f"metrics.{k}")
    rt = metrics.get("report_times", list(DEFAULT_REPORT_TIMES))
    if not isinstance(rt, list) or not rt:
        raise err(f"expected a non-empty list of flight times (s), got {rt!r}", "metrics.report_times")
    report_times = tuple(float(_number(x, "metrics.report_times", p, lines.get("metrics.report_times"))) for x in rt)
    if len(set(report_times)) != len(report_times):
        raise err("lists a time twice", "metrics.report_times")
    if any(not 0 <= x <= 3600 for x in report_times):
        raise err(f"flight times must be in [0, 3600] s, got {list(report_times)}", "metrics.report_times")

    # reference
    reference = None
    if data.get("reference") is not None:
        raw = data["reference"]
        if isinstance(raw, str):
            raw = {"path": raw}
        if not isinstance(raw, dict) or "path" not in raw:
            raise err(f"expected a path, or {{path, quantity, grid}}, got {raw!r}", "reference")
        for k in raw:
            if k not in ("path", "quantity", "grid"):
                raise err("unknown key (allowed: path, quantity, grid)", f"reference.{k}")
        rp = raw["path"]
        if not isinstance(rp, str) or not rp.strip():
            raise err(f"expected a file path, got {rp!r}", "reference.path")
        q = raw.get("quantity")
        from ..fit.reference import GRIDS, QUANTITIES

        if q is not None and q not in QUANTITIES:
            raise err(f"{q!r} is not one of {', '.join(QUANTITIES)}", "reference.quantity")
        g = raw.get("grid", "reference")
        if g not in GRIDS:
            raise err(f"{g!r} is not one of {', '.join(GRIDS)}", "reference.grid")
        reference = ReferenceSpec(_relative_to(p, rp), q, g)

    # output, runner
    if output is not None:
        out = _output_path(str(output), p, None, key="--output")
    elif "output" in data:
        out = _output_path(data["output"], p, lines.get("output"))
    else:
        out = Path("sweeps") / f"{p.stem if p is not None else 'sweep'}.csv"
    runner = data.get("runner", "core")
    if runner not in RUNNERS:
        hint = (" (a graph runner, one bag per case, is a planned hook: oedipus_ros.sweep.spec.RUNNERS)"
                if runner == "graph" else "")
        raise err(f"{runner!r} is not available; expected one of {', '.join(RUNNERS)}{hint}", "runner")

    return SweepSpec(
        path=p, scenario=scen, scenario_source=source, description=description, fixed=fixed,
        mode="grid" if has_grid else "random", grid=grid, random=random, n=n, seed=seed,
        report_times=report_times, reference=reference, output=out, runner=runner, lines=lines,
    )


def load_sweep(path: str | os.PathLike[str], *, output: str | os.PathLike[str] | None = None) -> SweepSpec:
    """Read and check a sweep file (raises :class:`SweepError` naming the file, line and key)."""
    p = Path(path).expanduser()
    try:
        text = p.read_text()
    except FileNotFoundError:
        raise SweepError("no such sweep file", path=p) from None
    except IsADirectoryError:
        raise SweepError("is a directory, not a sweep file", path=p) from None
    except OSError as exc:
        raise SweepError(f"cannot read: {exc.strerror or exc}", path=p) from None
    except UnicodeDecodeError:
        raise SweepError("is not a text (UTF-8) file", path=p) from None
    return loads_sweep(text, path=p, output=output)


def _is_grid_leaf(v: Any) -> bool:
    return not isinstance(v, dict) or set(v) in ({"values"}, {"start", "stop", "num"})


def _is_dist_leaf(v: Any) -> bool:
    return not isinstance(v, dict) or "choices" in v or "low" in v or "high" in v


def _flatten_keys(raw: dict[str, Any], where: str, path: Path | None, lines: dict[str, int],
                  leaf=lambda v: not isinstance(v, dict)) -> dict[str, Any]:
    """{'tether': {'tension': x}} or {'tether.tension': x} -> {'tether.tension': x}; every key must be a scenario key."""
    out: dict[str, Any] = {}

    def walk(d: dict[str, Any], prefix: str) -> None:
        for k, v in d.items():
            full = f"{prefix}.{k}" if prefix else k
            if full not in all_keys() and isinstance(v, dict) and v and not leaf(v):
                walk(v, full)
                continue
            _scenario_key(full, where, path, lines)
            if full in out:
                raise SweepError("is given twice", key=f"{where}.{full}", path=path, line=lines.get(f"{where}.{full}"))
            out[full] = v

    walk(raw, "")
    return out


def fingerprint(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()[:16]
