"""The catalogue of every dotted key: look-up, defaults, "did you mean" and the documentation table.

Built from :data:`~oedipus_ros.scenario.sections.SECTIONS` (the sections'
:class:`~oedipus_ros.scenario.keys.KeySpec` fields), so a new section's keys
appear here with no edit. :func:`describe_keys` / :func:`format_keys` are
what ``oedipus-sim keys`` and the ROS parameter declarations read.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
import difflib
from typing import Any

from ..errors import ScenarioError
from .keys import fmt_number, KeySpec
from .presets import PRESET_NAMES, PRESETS
from .sections import SECTIONS


def _specs() -> dict[str, tuple[KeySpec, Any]]:
    out: dict[str, tuple[KeySpec, Any]] = {}
    for sec, cls in SECTIONS.items():
        for f in dataclasses.fields(cls):  # type: ignore[arg-type]
            out[f"{sec}.{f.name}"] = (f.metadata["spec"], f.default)
    return out


_SPECS = _specs()


def all_keys() -> tuple[str, ...]:
    """Every dotted key, in file order."""
    return tuple(_SPECS)


def is_key(key: str) -> bool:
    """Whether ``key`` is a dotted scenario key."""
    return key in _SPECS


def key_spec(key: str) -> KeySpec:
    """The :class:`KeySpec` of a dotted key (raises :class:`ScenarioError` if unknown)."""
    try:
        return _SPECS[key][0]
    except KeyError:
        raise unknown_key_error(key) from None


def key_default(key: str) -> Any:
    """The dataclass default of a dotted key (the aft payload's for preset-dependent keys)."""
    key_spec(key)
    return _SPECS[key][1]


def preset_defaults(preset: str) -> dict[str, Any]:
    """Flat defaults of every key for ``preset`` (``aft`` or ``forward``)."""
    spec = _SPECS["payload.preset"][0]
    preset = spec.coerce(preset, "payload.preset")
    out = {k: d for k, (s, d) in _SPECS.items()}
    out.update(PRESETS[preset])
    out["payload.preset"] = preset
    return out


def unknown_key_error(key: str) -> ScenarioError:
    """ScenarioError for a key not in the schema, with a 'did you mean' suggestion."""
    parts = key.split(".")
    if parts[0] in SECTIONS and len(parts) == 1:
        return ScenarioError(
            f"is a section, not a key; set one of its keys: {', '.join(section_keys(parts[0]))}", key=key
        )
    for n in range(len(parts) - 1, 0, -1):  # value given as a mapping: 'tether.tension.x'
        prefix = ".".join(parts[:n])
        if prefix in _SPECS:
            spec = _SPECS[prefix][0]
            return ScenarioError(f"expected {spec.range_text()}, got a mapping (key {key!r})", key=prefix)
    near = difflib.get_close_matches(key, list(_SPECS), n=1, cutoff=0.6)
    hint = f"; did you mean {near[0]!r}?" if near else ""
    if parts[0] in SECTIONS:
        allowed = f"keys of {parts[0]!r}: {', '.join(section_keys(parts[0]))}"
    else:
        sec_near = difflib.get_close_matches(parts[0], list(SECTIONS), n=1, cutoff=0.6)
        if not near and sec_near:
            hint = f"; did you mean section {sec_near[0]!r}?"
        allowed = f"sections: {', '.join(SECTIONS)}"
    return ScenarioError(f"unknown key{hint} (allowed {allowed})", key=key)


def section_keys(section: str) -> list[str]:
    """The key names (without the section) of ``section``, in file order."""
    return [f.name for f in dataclasses.fields(SECTIONS[section])]  # type: ignore[arg-type]


@dataclass(frozen=True, kw_only=True)
class KeyInfo:
    """One row of :func:`describe_keys`.

    default: the value, or {preset: value} when it depends on payload.preset.
    lo, hi: numeric bounds (None if unbounded or not numeric); choices: enum values.
    """

    key: str
    type: str
    default: Any
    range: str
    unit: str
    description: str
    lo: float | None = None
    hi: float | None = None
    choices: tuple[str, ...] = ()

    @property
    def default_text(self) -> str:
        def one(v: Any) -> str:
            if isinstance(v, tuple):
                return "[" + ", ".join(fmt_number(x) for x in v) + "]"
            if isinstance(v, bool):
                return "true" if v else "false"
            if isinstance(v, float):
                return fmt_number(v)
            return repr(v) if isinstance(v, str) else str(v)

        if isinstance(self.default, dict):
            return ", ".join(f"{p}: {one(v)}" for p, v in self.default.items())
        return one(self.default)


def describe_keys() -> list[KeyInfo]:
    """Every key with type, default, allowed range, unit and description (README / ``--help``)."""
    rows = []
    for key, (spec, default) in _SPECS.items():
        if spec.preset:
            default = {p: PRESETS[p][key] for p in PRESET_NAMES}
        rows.append(
            KeyInfo(
                key=key, type=spec.type_name, default=default, range=spec.range_text(), unit=spec.unit,
                description=spec.doc, lo=spec.lo, hi=spec.hi, choices=spec.choices,
            )
        )
    return rows


def format_keys() -> str:
    """:func:`describe_keys` as a plain-text table."""
    rows = [("key", "type", "default", "unit", "allowed", "description")]
    rows += [(r.key, r.type, r.default_text, r.unit, r.range, r.description) for r in describe_keys()]
    widths = [max(len(r[i]) for r in rows) for i in range(4)]
    lines = []
    for r in rows:
        head = "  ".join(c.ljust(w) for c, w in zip(r[:4], widths))
        lines.append(f"{head}  {r[4]}; {r[5]}" if r is not rows[0] else f"{head}  allowed; description")
    return "\n".join(lines)
