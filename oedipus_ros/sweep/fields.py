"""A small declarative schema for YAML input files: typed fields that report the line of a bad key.

A file is described as a tree of value types (:class:`Record`, :class:`Text`,
:class:`Choice`, :class:`Integer`, :class:`Numbers`, ...), each with a
``read(value, at)`` that returns the checked value or raises a
:class:`~oedipus_ros.sweep.errors.LocatedError` located at ``at`` (the file,
the dotted key and its line, from :class:`~oedipus_ros.yamlload.YamlMap`).
:class:`Record` handles what every mapping needs: unknown keys (with "did
you mean"), required keys, defaults, nulls. The sweep file itself is
declared in :mod:`oedipus_ros.sweep.spec`.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
import difflib
import math
from pathlib import Path
from typing import Any

from ..errors import LocatedError
from ..yamlload import YamlMap


@dataclass(frozen=True)
class At:
    """Where a value sits: the file, its dotted key (``grid.tether.tension``) and line.

    ``lines`` is shared by every :class:`At` of one file and collects the line
    of each key visited, by dotted key (kept on the parsed spec, so later
    steps can still point at a key).
    """

    path: Path | None
    key: str | None = None
    line: int | None = None
    lines: dict[str, int] = field(default_factory=dict, compare=False)

    def child(self, name: str, parent: Any) -> "At":
        """The place of ``parent[name]`` (its line recorded under the dotted key)."""
        key = f"{self.key}.{name}" if self.key else name
        line = parent.line_of(name) if isinstance(parent, YamlMap) else self.line
        if line is not None:
            self.lines.setdefault(key, line)
        return At(self.path, key, line, self.lines)

    def error(self, reason: str, key: str | None = None) -> LocatedError:
        """A LocatedError here (or at the dotted ``key`` of this file, at its line when known)."""
        if key is None:
            return LocatedError(reason, key=self.key, path=self.path, line=self.line)
        return LocatedError(reason, key=key, path=self.path, line=self.lines.get(key))


class ValueType:
    """A checked value: :meth:`read` returns it converted, or raises ``at.error(...)``."""

    def read(self, value: Any, at: At) -> Any:  # pragma: no cover - interface
        raise NotImplementedError


@dataclass(frozen=True)
class Field:
    """One key of a :class:`Record`.

    type: its :class:`ValueType`. required: the message when it is missing
    (``None``: optional). default: the value when missing, or when null and
    ``null_is_default``. doc: what it means (for the reader of the schema).
    """

    type: ValueType
    doc: str = ""
    required: str | None = None
    default: Any = None
    null_is_default: bool = True


@dataclass(frozen=True)
class Record(ValueType):
    """A mapping with known keys.

    expected: what the mapping holds, for the "expected ..., got ..." message.
    rest: ``(name, type)``: the keys not in ``fields``, read together as one
        mapping by ``type`` into ``values[name]`` (without it they are unknown keys).
    unknown_hint(key) -> the text after "unknown key" (or ``None``: "did you mean").
    before(raw, at): checks of the raw mapping before any field is read
        (combinations of keys); check(values, at): checks after.
    """

    fields: Mapping[str, Field]
    expected: str
    rest: tuple[str, ValueType] | None = None
    unknown_hint: Callable[[str], str | None] | None = None
    before: Callable[[Mapping[str, Any], At], None] | None = None
    check: Callable[[dict[str, Any], At], None] | None = None

    def read(self, value: Any, at: At) -> dict[str, Any]:
        if not isinstance(value, Mapping):
            raise at.error(f"expected {self.expected}, got {value!r}")
        out: dict[str, Any] = {}
        rest: dict[str, Any] = {}
        for k in value:
            if k in self.fields:
                continue
            if self.rest is not None:
                rest[k] = value[k]
                continue
            hint = self.unknown_hint(k) if self.unknown_hint else None
            if hint is None:
                near = difflib.get_close_matches(k, list(self.fields), n=1, cutoff=0.6)
                hint = f"; did you mean {near[0]!r}?" if near else ""
            raise at.child(k, value).error(f"unknown key{hint} (allowed: {', '.join(self.fields)})")
        if self.before is not None:
            self.before(value, at)
        for name, f in self.fields.items():
            if name not in value or (value[name] is None and f.null_is_default and f.required is None):
                if name not in value and f.required is not None:
                    raise at.error(f.required)
                out[name] = f.default() if callable(f.default) else f.default
                continue
            out[name] = f.type.read(value[name], at.child(name, value))
        if self.rest is not None:
            out[self.rest[0]] = self.rest[1].read(_submap(value, rest), at)
        if self.check is not None:
            self.check(out, at)
        return out


def _submap(parent: Any, keys: Mapping[str, Any]) -> YamlMap:
    sub = YamlMap(keys, line=getattr(parent, "line", None))
    if isinstance(parent, YamlMap):
        sub.key_lines = {k: parent.key_lines[k] for k in keys if k in parent.key_lines}
    return sub


@dataclass(frozen=True)
class Text(ValueType):
    """A string; ``nonempty``: not blank. ``expected``: e.g. ``a scenario name or path``."""

    expected: str = "text"
    nonempty: bool = False

    def read(self, value: Any, at: At) -> str:
        if not isinstance(value, str) or (self.nonempty and not value.strip()):
            raise at.error(f"expected {self.expected}, got {value!r}")
        return value


@dataclass(frozen=True)
class Choice(ValueType):
    """One of ``options`` (a callable returning them is read when checked, for registries filled later)."""

    options: tuple[Any, ...] | Callable[[], tuple[Any, ...]]

    def read(self, value: Any, at: At) -> Any:
        options = self.options() if callable(self.options) else self.options
        if isinstance(value, bool) or value not in options:
            near = difflib.get_close_matches(value, [str(o) for o in options], n=1, cutoff=0.6) \
                if isinstance(value, str) else []
            extra = f"; did you mean {near[0]!r}?" if near else ""
            raise at.error(f"{value!r} is not one of {', '.join(map(str, options))}{extra}")
        return value


@dataclass(frozen=True)
class Integer(ValueType):
    """An integer (not a bool) in ``[lo, hi]`` (``hi``: the message when above it, e.g. a cap)."""

    lo: int
    hi: int | None = None

    def read(self, value: Any, at: At) -> int:
        if isinstance(value, bool) or not isinstance(value, int) or value < self.lo:
            raise at.error(f"must be an integer >= {self.lo}, got {value!r}"
                           + (" (empty sweep)" if value == 0 and self.lo == 1 and value is not False else ""))
        if self.hi is not None and value > self.hi:
            raise at.error(f"{value} is more than the cap of {self.hi}")
        return value


@dataclass(frozen=True)
class Numbers(ValueType):
    """A non-empty list of distinct finite numbers, each in ``[lo, hi]`` (``what``: e.g. ``flight times (s)``)."""

    what: str
    lo: float
    hi: float
    unit: str = ""

    def read(self, value: Any, at: At) -> tuple[float, ...]:
        if not isinstance(value, list) or not value:
            raise at.error(f"expected a non-empty list of {self.what}, got {value!r}")
        for x in value:
            if isinstance(x, bool) or not isinstance(x, (int, float)) or not math.isfinite(x):
                raise at.error(f"expected a finite number, got {x!r}")
        out = tuple(float(x) for x in value)
        if len(set(out)) != len(out):
            raise at.error("lists a time twice" if "time" in self.what else "lists a value twice")
        if any(not self.lo <= x <= self.hi for x in out):
            raise at.error(f"{self.what.split(' (')[0]} must be in [{self.lo:g}, {self.hi:g}]{self.unit}, "
                           f"got {list(out)}")
        return out


@dataclass(frozen=True)
class Check(ValueType):
    """A value read by a function ``read(value, at)`` (for the few values a combination of types cannot say)."""

    fn: Callable[[Any, At], Any]

    def read(self, value: Any, at: At) -> Any:
        return self.fn(value, at)
