"""Load scenario files (ROS 2 parameter files, or plain mappings) into :class:`Scenario`.

Accepted layouts::

    /**:                      # or a node name: payload_node, /aft/payload_node,
      ros__parameters:        # or namespace + node nested: /aft: {payload_node: ...}
        scenario: {name: aft_tether}
        tether: {tension: 1.0}

    scenario: {name: aft_tether}     # plain mapping, no wrapper
    tether.tension: 1.0              # dotted keys, at any level (as ROS flattens them)

A scenario file (the commands' ``--scenario``) holds exactly one node section. A node's
``--params-file`` may hold several (``/**``, ``tether_node``, ``/aft/payload_node``, wildcards):
:func:`scenario_from_ros_arguments` applies the ones that match the node, in rcl's order
(:func:`node_parameter_entries`), and checks the merged result. ROS's own parameters ``use_sim_time``,
``qos_overrides.*`` and ``start_type_description_service`` are ignored so the
file can also configure the nodes. YAML duplicate keys, nulls, and mappings
where a value belongs are errors. Floats may be written ``1e-8`` (as ROS reads
them; plain PyYAML would read a string).

Name resolution: a bare name (``aft_tether``) is looked up as ``<name>.yaml``
in the directories of ``OEDIPUS_CONFIG_DIR`` (``os.pathsep``-separated, searched
first) and then the repository's ``config/``.
"""

from __future__ import annotations

from collections.abc import Collection, Mapping, Sequence
from dataclasses import dataclass
import difflib
import os
import re
from pathlib import Path
import sys
from typing import Any

import yaml

from ..errors import ScenarioError
from ..yamlload import load_scalar, load_yaml, YamlMap
from .aggregate import Scenario
from .catalogue import is_key, key_spec, unknown_key_error
from .keys import NAME_PATTERN
from .sections import SECTIONS

CONFIG_ENV = "OEDIPUS_CONFIG_DIR"
#: ROS parameters every node has; ignored by the scenario layer.
IGNORED_ROS_KEYS = ("use_sim_time", "qos_overrides", "start_type_description_service")
_SUFFIXES = (".yaml", ".yml")


@dataclass(frozen=True)
class _Entry:
    value: Any
    line: int | None
    path: Path | None = None  # the file, when entries of several files are merged
    section: str | None = None  # the node section of a ROS parameter file it came from ('/**', 'tether_node')
    override: str | None = None  # a command-line rule instead of a file: how it was typed ('-p tether.tension:=2')


# --------------------------------------------------------------------------- locating files


def config_dirs() -> list[Path]:
    """Directories searched for scenario names: $OEDIPUS_CONFIG_DIR entries, the repo's config/, the install share."""
    dirs: list[Path] = []
    env = os.environ.get(CONFIG_ENV, "")
    dirs += [Path(p).expanduser() for p in env.split(os.pathsep) if p.strip()]
    dirs.append(Path(__file__).resolve().parents[2] / "config")
    dirs.append(Path(sys.prefix) / "share" / "oedipus_ros" / "config")
    seen: list[Path] = []
    for d in dirs:
        if d.is_dir() and d.resolve() not in [s.resolve() for s in seen]:
            seen.append(d)
    return seen


def scenario_names() -> list[str]:
    """Scenario names available in :func:`config_dirs` (file stems; files starting with '_' are skipped)."""
    names: set[str] = set()
    for d in config_dirs():
        for p in d.iterdir():
            if p.suffix in _SUFFIXES and p.is_file() and not p.name.startswith(("_", ".")):
                names.add(p.stem)
    return sorted(names)


def resolve_scenario_path(source: str | os.PathLike[str]) -> Path:
    """The file a source refers to: an existing path, or a bare name looked up in :func:`config_dirs`."""
    text = os.fspath(source)
    p = Path(text).expanduser()
    if p.is_file():
        return p
    if isinstance(source, os.PathLike) or os.sep in text or "/" in text:
        raise ScenarioError("is not a regular file" if p.exists() else "no such scenario file", path=p)
    name = p.stem if p.suffix in _SUFFIXES else text
    for d in config_dirs():
        for suf in _SUFFIXES:
            cand = d / f"{name}{suf}"
            if cand.is_file():
                return cand
    names = scenario_names()
    near = difflib.get_close_matches(name, names, n=1, cutoff=0.5)
    hint = f"; did you mean {near[0]!r}?" if near else ""
    where = ", ".join(str(d) for d in config_dirs()) or "(no config directory found)"
    missing = [p for p in os.environ.get(CONFIG_ENV, "").split(os.pathsep) if p.strip() and not Path(p).expanduser().is_dir()]
    if missing:
        where += f"; {CONFIG_ENV} names missing director{'y' if len(missing) == 1 else 'ies'} {', '.join(missing)}"
    raise ScenarioError(
        f"unknown scenario {name!r}{hint} (available: {', '.join(names) or 'none'}; searched {where}; "
        f"set {CONFIG_ENV} to add directories, or pass a file path)"
    )


# --------------------------------------------------------------------------- YAML -> flat entries


def _section_name(names: list[str]) -> str:
    """The node name of a section nested under ``names`` as rcl_yaml_param_parser stores it: the names
    joined by '/', with no separator added after a name that ends in one (``/aft`` + ``payload_node``)."""
    out = ""
    for n in names:
        out += n if not out or out.endswith("/") else "/" + n
    return out


def _find_sections(node: YamlMap, names: list[str]) -> list[tuple[str, Any, int]]:
    """Node sections (name, ros__parameters value, line) under ``node``, in file order, or [] if there are none."""
    found: list[tuple[str, Any, int]] = []
    for key, v in node.items():
        if key == "ros__parameters":
            found.append((_section_name(names) or "(top level)", v, node.line_of(key)))
        elif isinstance(v, YamlMap) and len(names) < 4:
            found += _find_sections(v, names + [key])
    return found


def _check_wrapper(node: YamlMap, path: Path | None) -> None:
    """In a ROS parameter file, everything above ros__parameters must be node / namespace names."""
    for key, v in node.items():
        if key == "ros__parameters":
            others = [o for o in node if o != key]
            if others:
                raise ScenarioError(
                    f"unexpected key(s) {others} next to 'ros__parameters'; scenario keys go inside it",
                    path=path, line=node.line_of(key),
                )
            continue
        if not isinstance(v, YamlMap):
            raise ScenarioError(
                f"unexpected key {key!r} outside 'ros__parameters'; a ROS 2 "
                "parameter file holds node names -> ros__parameters -> parameters",
                path=path, line=node.line_of(key),
            )
        _check_wrapper(v, path)


def _flatten(node: YamlMap, prefix: str, out: dict[str, _Entry], path: Path | None) -> None:
    for key, v in node.items():
        line = node.line_of(key)
        full = f"{prefix}.{key}" if prefix else key
        if isinstance(v, YamlMap) and v:
            _flatten(v, full, out, path)
            continue
        if full in out:
            raise ScenarioError(
                f"is given twice (lines {out[full].line} and {line}, once as a dotted key)", key=full, path=path, line=line
            )
        out[full] = _Entry({} if isinstance(v, YamlMap) else v, line)


def _root(text: str, path: Path | None) -> tuple[YamlMap, int | None]:
    root, root_line = load_yaml(text, path=path, error=ScenarioError, scope_keys=("ros__parameters",))
    if root is None and root_line is None:
        raise ScenarioError(
            "file is empty; expected a ROS 2 parameter file ('/**: ros__parameters: ...') or a mapping of "
            "scenario sections", path=path,
        )
    if not isinstance(root, YamlMap):
        raise ScenarioError(
            "top level must be a mapping ('/**: ros__parameters: ...' or scenario sections)",
            path=path, line=root_line,
        )
    return root, root_line


def _section_entries(params: Any, line: int | None, path: Path | None, section: str | None) -> dict[str, _Entry]:
    """One section's parameters -> {dotted key: entry}, ROS's own keys included."""
    if params is None:
        params = YamlMap(line=line)
    if not isinstance(params, YamlMap):
        what = "a list" if isinstance(params, list) else f"the value {params!r}"
        where = f" (section {section})" if section else ""
        raise ScenarioError(f"expected a mapping of keys{where}, got {what}", path=path,
                            line=getattr(params, "line", None) or line)
    out: dict[str, _Entry] = {}
    _flatten(params, "", out, path)
    return {k: _Entry(e.value, e.line, path, section) for k, e in out.items()}


def _without_ros_keys(entries: dict[str, _Entry]) -> dict[str, _Entry]:
    return {k: e for k, e in entries.items() if k.split(".")[0] not in IGNORED_ROS_KEYS}


def _parse(text: str, path: Path | None) -> dict[str, _Entry]:
    """YAML text of a scenario file (one section) -> {dotted key: (value, line)}, wrapper removed,
    ROS's own keys dropped."""
    root, root_line = _root(text, path)
    sections = _find_sections(root, [])
    if len(sections) > 1:
        listed = ", ".join(f"{n} (line {ln})" for n, _, ln in sections)
        raise ScenarioError(
            f"parameters for several nodes: {listed}; a scenario file holds exactly one section (use '/**'; "
            "a node's --params-file may hold several)",
            path=path, line=sections[1][2],
        )
    if sections:
        _check_wrapper(root, path)
        _, params, line = sections[0]
        return _without_ros_keys(_section_entries(params, line, path, None))
    return _without_ros_keys(_section_entries(root, root_line, path, None))


def parameter_file_sections(text: str, path: Path | None) -> list[tuple[str, dict[str, _Entry]]]:
    """YAML text of a ROS 2 parameter file -> its node sections in file order: (node name as
    rcl_yaml_param_parser stores it, e.g. ``/**``, ``tether_node``, ``/aft/payload_node``,
    ``/**/payload_node``; {dotted key: entry}), ROS's own keys (``use_sim_time``) included. A plain
    mapping of scenario sections (no ``ros__parameters``) is one ``/**`` section."""
    root, root_line = _root(text, path)
    sections = _find_sections(root, [])
    if not sections:
        return [("/**", _section_entries(root, root_line, path, None))]
    _check_wrapper(root, path)
    return [(name, _section_entries(params, line, path, name)) for name, params, line in sections]


# --------------------------------------------------------------------------- overrides


def parse_override(key: str, raw: Any) -> Any:
    """The value of ``--set key=raw``: YAML-parsed (str keys take the text as is). Raises ScenarioError."""
    spec = key_spec(key) if is_key(key) else None
    if spec is None:
        raise unknown_key_error(key)
    if not isinstance(raw, str):
        return raw
    text = raw.strip()
    if spec.kind in ("str", "name"):
        try:
            v = load_scalar(text)
        except yaml.YAMLError:
            return text
        return v if isinstance(v, str) else text
    try:
        return load_scalar(text)
    except yaml.YAMLError as exc:
        problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
        raise ScenarioError(
            f"cannot parse override value {raw!r}: {problem}; expected {spec.range_text()}", key=key
        ) from None


def parse_set_args(items: list[str] | tuple[str, ...]) -> dict[str, str]:
    """['tether.tension=2', ...] (as given to ``--set``) -> {'tether.tension': '2', ...}."""
    out: dict[str, str] = {}
    for item in items:
        key, sep, value = item.partition("=")
        key = key.strip()
        if not sep or not key:
            raise ScenarioError(f"override {item!r} must look like KEY=VALUE, e.g. tether.tension=2")
        out[key] = value
    return out


# --------------------------------------------------------------------------- public loaders


def _build(entries: dict[str, _Entry], overrides: Mapping[str, Any] | None, path: Path | None,
           default_name: str | None, *, override_text: str = "--set {k}={text}", texts: Mapping[str, str] | None = None,
           parsed: bool = False) -> Scenario:
    """Validate file entries plus overrides. ``override_text`` names an override in messages (``texts``: each
    override as typed, when the values are not that text); ``parsed``: the values are already Python values."""
    # An empty section ('tether:' or 'tether: {}', e.g. with every key commented out) is no error.
    entries = {k: e for k, e in entries.items() if not (k in SECTIONS and e.value in (None, {}))}
    flat = {k: e.value for k, e in entries.items()}
    where = {k: (e.path or path, e.line) for k, e in entries.items()}
    sections = {k: e.section for k, e in entries.items() if e.section is not None}
    for k in flat:
        if not is_key(k):
            raise _in_section(unknown_key_error(k), sections.get(k)).located(path=where[k][0], line=where[k][1])
    origin: dict[str, str] = {}
    for k, raw in (overrides or {}).items():
        label = override_text.format(k=k, text=(texts or {}).get(k, raw))
        try:
            if parsed:
                key_spec(k)  # an unknown key is an error, with "did you mean"
                flat[k] = raw
            else:
                flat[k] = parse_override(k, raw)
        except ScenarioError as exc:
            raise ScenarioError(f"{exc.reason} (in override {label})", key=exc.key, path=path) from None
        origin[k] = label
        where.pop(k, None)
    if default_name is not None and "scenario.name" not in flat:
        flat["scenario.name"] = default_name
    try:
        return Scenario.from_flat(flat, source=str(path) if path is not None else None)
    except ScenarioError as exc:
        if exc.key in origin:
            raise ScenarioError(f"{exc.reason} (in override {origin[exc.key]})", key=exc.key, path=path) from None
        p, line = where.get(exc.key, (path, None)) if exc.key else (path, None)
        raise _in_section(exc, sections.get(exc.key)).located(path=p, line=line) from None


def _in_section(exc: ScenarioError, section: str | None) -> ScenarioError:
    """``exc`` naming the node section of a parameter file its key came from (none: unchanged)."""
    if section is None:
        return exc
    return ScenarioError(f"{exc.reason} (in section {section})", key=exc.key, path=exc.path, line=exc.line)


def _default_name(path: Path) -> str | None:
    return path.stem if NAME_PATTERN.match(path.stem) else None


@dataclass(frozen=True, eq=False)
class ScenarioFile:
    """A scenario file read and parsed once; :meth:`scenario` validates it with any overrides (fast for many cases)."""

    path: Path
    entries: dict[str, _Entry]

    def scenario(self, overrides: Mapping[str, Any] | None = None) -> Scenario:
        """The validated scenario with ``overrides`` (as :func:`load_scenario` takes them) applied."""
        return _build(self.entries, overrides, self.path, _default_name(self.path))


def read_scenario_file(source: str | os.PathLike[str]) -> ScenarioFile:
    """Resolve, read and parse a scenario file (a path or a bare name); raises :class:`ScenarioError`."""
    path = resolve_scenario_path(source)
    try:
        raw = path.read_bytes()
    except OSError as exc:
        raise ScenarioError(f"cannot read: {exc.strerror or exc}", path=path) from None
    try:
        text = raw.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise ScenarioError(f"not UTF-8 text (byte {exc.start}); a scenario file is YAML", path=path) from None
    return ScenarioFile(path, _parse(text, path))


def load_scenario(source: str | os.PathLike[str], overrides: Mapping[str, str] | None = None) -> Scenario:
    """Load and validate a scenario.

    ``source``: a file path, or a bare scenario name (``aft_tether``) looked
    up in :func:`config_dirs`. ``overrides``: dotted key -> value text as typed
    on a command line (``{"tether.tension": "2", "payload.inertia": "[36,39,5.9]"}``),
    YAML-parsed and validated like the file; they win over the file. Keys the
    file does not set take their defaults (those of ``payload.preset`` where
    they depend on it); ``scenario.name`` defaults to the file's stem.

    Raises :class:`ScenarioError` naming the file, line and dotted key.
    """
    return read_scenario_file(source).scenario(overrides)


def loads_scenario(text: str, overrides: Mapping[str, str] | None = None, *, path: str | os.PathLike[str] | None = None) -> Scenario:
    """Like :func:`load_scenario`, from YAML text (``path`` only labels error messages)."""
    p = Path(path) if path is not None else None
    return _build(_parse(text, p), overrides, p, _default_name(p) if p is not None else None)


def from_ros_parameters(params: Mapping[str, Any], *, source: str | None = None) -> Scenario:
    """A scenario from ROS parameter values (dotted name -> value, as a node reads them).

    ROS's own parameters (:data:`IGNORED_ROS_KEYS`) are dropped; array values
    (``array.array`` from rclpy) are accepted for vectors. Pass only the
    parameters that were actually set, so preset-dependent defaults still
    follow ``payload.preset``.
    """
    flat = {k: v for k, v in params.items() if k.split(".")[0] not in IGNORED_ROS_KEYS}
    try:
        return Scenario.from_flat(flat, source=source)
    except ScenarioError as exc:
        raise exc.located(path=source) from None


@dataclass(frozen=True)
class ParamsFileArg:
    """``--params-file PATH`` of a node's ``--ros-args``."""

    path: str


@dataclass(frozen=True)
class ParamArg:
    """``-p [NODE:]KEY:=TEXT`` of a node's ``--ros-args``: ``node`` the prefix ('' for none, which rcl
    files under ``/**``), ``value`` the text parsed as rcl parses it (YAML)."""

    node: str
    key: str
    value: Any
    text: str

    @property
    def label(self) -> str:
        return f"-p {self.node + ':' if self.node else ''}{self.key}:={self.text}"


def node_name_matches(section: str, node: str) -> bool:
    """Whether the parameter-file section ``section`` applies to the node whose fully qualified name is
    ``node``, by rclpy's rule: a name without a leading '/' gets one, then ``/*`` stands for one name
    (``(/\\w+)``) and ``/**`` for any number of them, and the whole name must match (so a bare
    ``tether_node`` section is ``/tether_node``: the node in the root namespace)."""
    name = section if section.startswith("/") else "/" + section
    try:
        return re.fullmatch(name.replace("/*", r"(/\w+)"), node, flags=re.ASCII) is not None
    except re.error:
        return False


def _read_parameter_file(f: str | os.PathLike[str]) -> list[tuple[str, dict[str, _Entry]]]:
    p = Path(f)
    if not p.is_file():
        raise ScenarioError("is not a regular file" if p.exists() else "no such parameter file", path=p)
    try:
        text = p.read_bytes().decode("utf-8-sig")
    except OSError as exc:
        raise ScenarioError(f"cannot read: {exc.strerror or exc}", path=p) from None
    except UnicodeDecodeError as exc:
        raise ScenarioError(f"not UTF-8 text (byte {exc.start}); a parameter file is YAML", path=p) from None
    return parameter_file_sections(text, p)


def node_parameter_entries(rules: Sequence[ParamsFileArg | ParamArg], node: str) -> dict[str, _Entry]:
    """The parameters that a node's ``--ros-args`` give the node ``node`` (fully qualified name), merged
    as rcl and rclpy merge them; ROS's own keys (``use_sim_time``) included.

    rcl_yaml_param_parser files every section of every ``--params-file`` and every ``-p`` rule, in
    command-line order, under its node name (a ``-p`` without a node prefix under ``/**``); a name seen
    again (in a later file, or a ``-p``) keeps its first place and its values are overwritten. rclpy then
    applies, in that order, every name that matches the node (:func:`node_name_matches`), a later one
    overriding an earlier one. Each entry keeps its file, line and section (a ``-p``: its ``label``).
    """
    table: dict[str, dict[str, _Entry]] = {}
    for rule in rules:
        if isinstance(rule, ParamsFileArg):
            for name, entries in _read_parameter_file(rule.path):
                table.setdefault(name, {}).update(entries)
        else:
            name = rule.node or "/**"
            table.setdefault(name, {})[rule.key] = _Entry(rule.value, None, None, None, rule.label)
    merged: dict[str, _Entry] = {}
    for name, entries in table.items():
        if node_name_matches(name, node):
            merged.update(entries)
    return merged


def scenario_from_ros_arguments(rules: Sequence[ParamsFileArg | ParamArg], *, node: str,
                                ignore: Collection[str] = ()) -> Scenario:
    """Validate what a node's ``--ros-args`` set for the node ``node`` (its fully qualified name, e.g.
    ``/tether_node``), as the commands validate a scenario file and ``--set``.

    ``rules``: the ``--params-file`` and ``-p`` arguments in command-line order, merged by
    :func:`node_parameter_entries` (rcl's rules: the sections that match the node, later ones winning).
    ``ignore``: the node's own non-scenario parameters. The checks (unknown keys with "did you mean",
    ranges, types) apply to the merged result; a problem raises :class:`ScenarioError` naming the file,
    line and section, or the ``-p`` rule.
    """
    merged = _without_ros_keys({k: e for k, e in node_parameter_entries(rules, node).items() if k not in ignore})
    entries = {k: e for k, e in merged.items() if e.override is None}
    values = {k: e.value for k, e in merged.items() if e.override is not None}
    texts = {k: e.override for k, e in merged.items() if e.override is not None}
    return _build(entries, values, None, "ros", override_text="{text}", texts=texts, parsed=True)


def dumps(scenario: Scenario, *, node: str = "/**", header: str | None = None) -> str:
    """The scenario as a complete ROS 2 parameter file (every key explicit)."""
    body = yaml.safe_dump({node: {"ros__parameters": scenario.to_dict()}}, sort_keys=False, default_flow_style=None,
                          allow_unicode=True, width=100)
    if header:
        body = "".join(f"# {ln}\n" if ln else "#\n" for ln in header.splitlines()) + body
    return body
