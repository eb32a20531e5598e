"""The key type system of the scenario schema: :class:`KeySpec`, the :func:`key` field and :class:`Section`.

Every scenario key is a field of a :class:`Section` dataclass whose metadata
holds its :class:`KeySpec` (kind, unit, range, description); validation,
:func:`~oedipus_ros.scenario.describe_keys` and the ROS parameter
declarations all read that one table. Values are ROS 2 parameter types only
(str, float, int, bool, homogeneous lists), so a scenario is also a ROS 2
parameter file. Nothing here knows any particular section
(:mod:`oedipus_ros.scenario.sections`).
"""

from __future__ import annotations

from collections.abc import Mapping
import dataclasses
from dataclasses import dataclass
import difflib
import math
import numbers
import re
from typing import Any, ClassVar, Literal, Protocol

import numpy as np

from ..errors import ScenarioError

#: The shortest direction vector accepted (any unit): a direction is divided by its length, and
#: one of 1e-170 squares to 0 in float64, giving NaN everywhere downstream; 1e-9 still takes a
#: field given in tesla (~5e-5 T) and refuses only what is a mistake.
MIN_DIRECTION_LENGTH = 1e-9

Kind = Literal["str", "name", "float", "int", "bool", "enum", "vec3"]

#: What a ``name`` key (used in file names) may hold.
NAME_PATTERN = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.\-]{0,63}$")

@dataclass(frozen=True, kw_only=True)
class KeySpec:
    """How one key is typed, bounded and documented.

    kind: ``float`` (int accepted and converted), ``int``, ``bool``, ``str``,
    ``name`` (a str usable in file names), ``enum`` (one of ``choices``),
    ``vec3`` (list of 3 numbers). ``lo``/``hi`` bound numbers (and each
    component of a vec3); ``lo_open``/``hi_open`` make a bound exclusive.
    ``nonzero``: a vec3 is a direction (normalised by the build step): its length must be at
    least :data:`MIN_DIRECTION_LENGTH`. ``preset``: the default comes from ``payload.preset``.
    """

    kind: Kind
    doc: str
    unit: str = ""
    lo: float | None = None
    hi: float | None = None
    lo_open: bool = False
    hi_open: bool = False
    choices: tuple[str, ...] = ()
    nonzero: bool = False
    preset: bool = False

    @property
    def type_name(self) -> str:
        return {"vec3": "float[3]", "name": "str", "enum": "str"}.get(self.kind, self.kind)

    def range_text(self) -> str:
        """The allowed values, as written in error messages and ``--help``."""
        if self.kind == "enum":
            return "one of " + ", ".join(repr(c) for c in self.choices)
        if self.kind == "bool":
            return "true or false"
        if self.kind == "str":
            return "any string"
        if self.kind == "name":
            return "1-64 characters from [A-Za-z0-9_.-], starting with a letter or digit"
        if self.kind == "int":
            return f"an integer in {fmt_number(self.lo)}..{fmt_number(self.hi)}"
        interval = self._interval()
        unit = f" {self.unit}" if self.unit else ""
        if self.kind == "vec3":
            what = "a list of 3 numbers"
            if interval:
                what += f", each in {interval}{unit}"
            elif unit:
                what += f" ({self.unit.strip()})"
            if self.nonzero:
                what += f", not all zero (length >= {fmt_number(MIN_DIRECTION_LENGTH)})"
            return what
        return f"a number in {interval}{unit}" if interval else f"a number{unit}"

    def _interval(self) -> str:
        if self.lo is None and self.hi is None:
            return ""
        lo = "(-inf" if self.lo is None else ("(" if self.lo_open else "[") + fmt_number(self.lo)
        hi = "inf)" if self.hi is None else fmt_number(self.hi) + (")" if self.hi_open else "]")
        return f"{lo}, {hi}"

    def _in_range(self, v: float) -> bool:
        if self.lo is not None and (v < self.lo or (self.lo_open and v == self.lo)):
            return False
        if self.hi is not None and (v > self.hi or (self.hi_open and v == self.hi)):
            return False
        return True

    def coerce(self, value: Any, key: str) -> Any:
        """Return ``value`` converted to this key's Python type, or raise :class:`ScenarioError`."""
        allowed = self.range_text()
        if value is None:
            raise ScenarioError(f"has no value (null; ROS parameters cannot be null); expected {allowed}", key=key)
        if isinstance(value, Mapping):
            raise ScenarioError(f"expected {allowed}, got a mapping {_short(value)}", key=key)
        k = self.kind
        if k in ("str", "name", "enum"):
            if not isinstance(value, str):
                hint = " (quote it to make it a string)" if k != "enum" else ""
                raise ScenarioError(f"expected {allowed}, got {_type(value)} {_short(value)}{hint}", key=key)
            if k == "name" and not NAME_PATTERN.match(value):
                raise ScenarioError(f"{value!r} is not a valid name; allowed: {allowed}", key=key)
            if k == "enum" and value not in self.choices:
                near = difflib.get_close_matches(value, self.choices, n=1, cutoff=0.5) or [
                    c for c in self.choices if c.lower() == value.lower()
                ]
                hint = f"; did you mean {near[0]!r}?" if near else ""
                raise ScenarioError(f"{value!r} is not allowed; expected {allowed}{hint}", key=key)
            return value
        if k == "bool":
            if not isinstance(value, bool):
                raise ScenarioError(f"expected {allowed}, got {_type(value)} {_short(value)}", key=key)
            return value
        if k == "int":
            if isinstance(value, bool) or not isinstance(value, numbers.Integral):  # Integral: int, numpy ints
                raise ScenarioError(f"expected {allowed}, got {_type(value)} {_short(value)}", key=key)
            value = int(value)
            if not self._in_range(value):
                raise ScenarioError(f"{value} is out of range; expected {allowed}", key=key)
            return value
        if k == "float":
            v = _number(value)
            if v is None:
                raise ScenarioError(f"expected {allowed}, got {_type(value)} {_short(value)}", key=key)
            if not math.isfinite(v):
                raise ScenarioError(f"{value} is not finite; expected {allowed}", key=key)
            if not self._in_range(v):
                raise ScenarioError(f"{fmt_number(v)} is out of range; expected {allowed}", key=key)
            return v
        if k == "vec3":
            if isinstance(value, (str, bytes)) or not (hasattr(value, "__len__") and hasattr(value, "__iter__")):
                raise ScenarioError(f"expected {allowed}, got {_type(value)} {_short(value)}", key=key)
            value = list(value)  # list, tuple, array.array (rclpy DOUBLE_ARRAY), numpy array
            if len(value) != 3:
                raise ScenarioError(f"expected {allowed}, got {len(value)} element(s) {_short(value)}", key=key)
            out = []
            for i, item in enumerate(value):
                v = _number(item)
                if v is None:
                    raise ScenarioError(
                        f"element {i} is {_type(item)} {_short(item)}; expected {allowed}", key=key
                    )
                if not math.isfinite(v) or not self._in_range(v):
                    raise ScenarioError(f"element {i} = {fmt_number(v)} is out of range; expected {allowed}", key=key)
                out.append(v)
            if self.nonzero and not any(out):
                raise ScenarioError(f"{_short(value)} is the zero vector; expected {allowed}", key=key)
            if self.nonzero and math.hypot(*out) < MIN_DIRECTION_LENGTH:
                raise ScenarioError(f"{_short(value)} is too short to be normalised (length "
                                    f"{fmt_number(math.hypot(*out))}); expected {allowed}", key=key)
            return tuple(out)
        raise AssertionError(f"unknown kind {k!r}")  # pragma: no cover


def _number(value: Any) -> float | None:
    """int or float (not bool) as float, else None."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        try:  # numpy scalars

            if isinstance(value, (np.integer, np.floating)) and not isinstance(value, np.bool_):
                return float(value)
        except ImportError:  # pragma: no cover
            pass
        return None
    return float(value)


def fmt_number(v: float | None) -> str:
    """A bound or value as written in messages: ``1`` for 1.0, ``1e-08`` for 1e-8, ``?`` for None."""
    if v is None:
        return "?"
    if isinstance(v, float) and v.is_integer() and abs(v) < 1e15:
        return str(int(v))
    return f"{v:g}"


def _type(value: Any) -> str:
    if isinstance(value, bool):
        return "a bool"
    if isinstance(value, int):
        return "an integer"
    if isinstance(value, float):
        return "a float"
    if isinstance(value, str):
        return "a string"
    if isinstance(value, (list, tuple)):
        return "a list"
    if isinstance(value, Mapping):
        return "a mapping"
    return type(value).__name__


def _short(value: Any, limit: int = 60) -> str:
    text = repr(list(value) if isinstance(value, tuple) else value)
    return text if len(text) <= limit else text[: limit - 3] + "..."


def key(default: Any, kind: Kind, doc: str, **spec: Any) -> Any:
    """A dataclass field carrying its :class:`KeySpec` (``spec`` are KeySpec's keyword options)."""
    return dataclasses.field(default=default, metadata={"spec": KeySpec(kind=kind, doc=doc, **spec)})


class SectionsView(Protocol):
    """What :meth:`Section.check_scenario` sees of the whole scenario: each section by its name
    (``scenario.graph.step``). The :class:`~oedipus_ros.scenario.Scenario` aggregate, a floor above
    the sections it is made of, is one."""

    def __getattr__(self, section: str) -> Any: ...  # noqa: ANN401 - a section dataclass


class Section:
    """Base of the section dataclasses: validate and normalise every field from its KeySpec, then check.

    A subclass is a ``@dataclass(frozen=True, kw_only=True)`` with

    - ``SECTION``: the section name (the first part of its dotted keys);
    - ``ORDER``: its position in a scenario file, :data:`~oedipus_ros.scenario.SECTIONS`
      and ``oedipus-sim keys`` (smaller first; the shipped sections use 10, 20, ... 150);
    - one :func:`key` field per key, documented (name, unit, range, default) in
      the class docstring as ``name: ...``;
    - optionally :meth:`check` (checks across its own keys) and
      :meth:`check_scenario` (checks against other sections).
    """

    SECTION: ClassVar[str]
    ORDER: ClassVar[int]

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):  # type: ignore[arg-type]
            spec: KeySpec = f.metadata["spec"]
            object.__setattr__(self, f.name, spec.coerce(getattr(self, f.name), f"{self.SECTION}.{f.name}"))
        self.check()

    def check(self) -> None:
        """Checks across this section's keys (override; raise :class:`ScenarioError` naming the key)."""

    def check_scenario(self, scenario: SectionsView) -> None:
        """Checks against other sections of the whole ``scenario`` (override; run after the built-in ones)."""

    def to_dict(self) -> dict[str, Any]:
        """Plain types: tuples become lists."""
        out: dict[str, Any] = {}
        for f in dataclasses.fields(self):  # type: ignore[arg-type]
            v = getattr(self, f.name)
            out[f.name] = list(v) if isinstance(v, tuple) else v
        return out
