"""YAML with line numbers, read the way ROS 2 reads parameter files: the one loader of every input file.

Scenario files (:mod:`oedipus_ros.scenario.loader`) and sweep files
(:mod:`oedipus_ros.sweep.spec`) are read here, so both accept and refuse the
same YAML with the same messages:

- ``1e-8`` is a float (as ROS 2's parameter parser reads it; plain PyYAML
  reads a string);
- duplicate keys, merge keys (``<<``), recursive aliases and keys that are
  not non-empty strings are errors, located by line;
- malformed YAML is one error naming the line and column (and tabs, when
  they are the cause).

:func:`load_yaml` returns plain Python values in which every mapping is a
:class:`YamlMap` (a ``dict`` that also knows the line of each key) and every
list a :class:`YamlList` (a ``list`` that knows its line), so a later
validation step can point at the line of the offending key. Errors are
raised as the caller's :class:`~oedipus_ros.errors.LocatedError` (``error=ScenarioError`` for a
scenario), located by file and line.
"""

from __future__ import annotations

from pathlib import Path
import re
from typing import Any

import yaml
from yaml.nodes import MappingNode, Node, SequenceNode

from .errors import LocatedError

#: The most values (mappings, lists and scalars, every alias use counted) one document may expand to.
#: The largest shipped file (a sweep) has a few hundred; a scenario about 150.
MAX_NODES = 100_000


class RosSafeLoader(yaml.SafeLoader):
    """SafeLoader that also reads ``1e-8`` / ``1.0e8`` as floats, as ROS 2's parameter parser does."""


RosSafeLoader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?(?:[0-9][0-9_]*(?:\.[0-9_]*)?|\.[0-9_]+)[eE][-+]?[0-9]+$"),
    list("-+0123456789."),
)


class YamlMap(dict):
    """A mapping read from YAML: a plain ``dict`` plus ``line`` (where it starts) and ``key_lines``.

    ``key_lines[k]`` is the 1-based line of key ``k``; :meth:`line_of` falls
    back to the mapping's own line.
    """

    line: int | None = None
    key_lines: dict[str, int]

    def __init__(self, *args: Any, line: int | None = None, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self.line = line
        self.key_lines = {}

    def line_of(self, key: str) -> int | None:
        return self.key_lines.get(key, self.line)


class YamlList(list):
    """A list read from YAML: a plain ``list`` plus ``line`` (where it starts)."""

    line: int | None = None

    def __init__(self, *args: Any, line: int | None = None) -> None:
        super().__init__(*args)
        self.line = line


def malformed_yaml_error(exc: yaml.YAMLError, text: str, *, path: Path | None,
                         error: type[LocatedError]) -> LocatedError:
    """One located error for a YAML syntax error: problem, line and column, context, and tabs when they are the cause."""
    mark = getattr(exc, "problem_mark", None) or getattr(exc, "context_mark", None)
    problem = getattr(exc, "problem", None) or str(exc)
    parts = [f"malformed YAML: {problem}"]
    line = None
    if mark is not None:
        line = mark.line + 1
        parts[0] += f" (line {line}, column {mark.column + 1})"
    ctx, cmark = getattr(exc, "context", None), getattr(exc, "context_mark", None)
    if ctx:
        parts.append(ctx + (f" at line {cmark.line + 1}, column {cmark.column + 1}" if cmark is not None else ""))
    if "\t" in problem or (line is not None and "\t" in (text.splitlines()[line - 1:line] or [""])[0]):
        parts.append("tabs are not allowed for indentation in YAML: use spaces")
    return error("; ".join(parts), path=path, line=line)


def load_yaml(text: str, *, path: Path | None = None, error: type[LocatedError],
              scope_keys: tuple[str, ...] = ()) -> tuple[Any, int | None]:
    """YAML text -> (value, line of the document's top node); ``(None, None)`` for an empty document.

    Mappings become :class:`YamlMap`, sequences :class:`YamlList`, scalars
    plain Python values. Raises ``error`` (located by ``path`` and line) for
    malformed YAML, duplicate keys, merge keys, recursive aliases and keys
    that are not non-empty strings; its ``key`` is the dotted path from the
    top, or from the innermost key named in ``scope_keys`` (``ros__parameters``:
    a scenario key is named without the node wrapper around it).
    """
    try:
        root = yaml.compose(text, Loader=RosSafeLoader)
    except yaml.YAMLError as exc:
        raise malformed_yaml_error(exc, text, path=path, error=error) from None
    if root is None:
        return None, None
    return _Builder(path, error, scope_keys).value(root, "", ()), root.start_mark.line + 1


def load_scalar(text: str) -> Any:
    """One value as a command line gives it (``--set k=1e-8``): YAML with the ROS float rule.

    Raises yaml.YAMLError, also for an alias (``*a``): a command-line value has no use for one,
    and refusing it keeps a one-line value from expanding without bound.
    """
    for event in yaml.parse(text, Loader=RosSafeLoader):
        if isinstance(event, yaml.AliasEvent):
            raise yaml.constructor.ConstructorError(problem="YAML aliases ('*name') are not allowed in a value")
    return yaml.load(text, Loader=RosSafeLoader)


class _Builder:
    """Node tree -> YamlMap / YamlList / scalars, with the checks of :func:`load_yaml`."""

    def __init__(self, path: Path | None, error: type[LocatedError], scope_keys: tuple[str, ...]) -> None:
        self.path = path
        self.error = error
        self.scope_keys = scope_keys
        self.loader = RosSafeLoader("")
        self.budget = MAX_NODES

    def scalar(self, node: Node) -> Any:
        try:
            return self.loader.construct_object(node, deep=True)
        except yaml.YAMLError as exc:
            problem = getattr(exc, "problem", None) or str(exc)
            raise self.error(f"malformed YAML value: {problem}", path=self.path,
                             line=node.start_mark.line + 1) from None

    def value(self, node: Node, prefix: str, stack: tuple[int, ...]) -> Any:
        line = node.start_mark.line + 1
        self.budget -= 1
        if self.budget < 0:
            raise self.error(f"the document expands to more than {MAX_NODES} values (aliases counted at each "
                             "use): too large for an input file", key=prefix or None, path=self.path, line=line)
        if id(node) in stack:
            raise self.error("a YAML alias refers to a node that contains it (a recursive structure)",
                             key=prefix or None, path=self.path, line=line)
        if isinstance(node, MappingNode):
            out = YamlMap(line=line)
            for k, v in node.value:
                kline = k.start_mark.line + 1
                if k.tag == "tag:yaml.org,2002:merge":
                    raise self.error("YAML merge keys ('<<') are not supported", path=self.path, line=kline)
                key = self.scalar(k)
                if not isinstance(key, str) or not key:
                    raise self.error(f"keys must be non-empty strings, got {key!r}", key=prefix or None,
                                     path=self.path, line=kline)
                full = f"{prefix}.{key}" if prefix else key
                if key in out:
                    raise self.error(f"is given twice (lines {out.key_lines[key]} and {kline})", key=full,
                                     path=self.path, line=kline)
                out.key_lines[key] = kline
                out[key] = self.value(v, "" if key in self.scope_keys else full, (*stack, id(node)))
            return out
        if isinstance(node, SequenceNode):
            return YamlList((self.value(v, prefix, (*stack, id(node))) for v in node.value), line=line)
        return self.scalar(node)
