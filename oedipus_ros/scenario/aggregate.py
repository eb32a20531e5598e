"""The aggregate: :class:`Scenario`, one field per section of :data:`~oedipus_ros.scenario.sections.SECTIONS`.

The dataclass is made from the section registry (``dataclasses.make_dataclass``),
so a section added as one file in :mod:`oedipus_ros.scenario.sections`
becomes a field here with no edit. Angles are in degrees and say so in the
key (``*_deg``, ``*_deg_s``); everything else is SI. :mod:`.build` converts
to radians.

Keys whose default depends on ``payload.preset`` (Table 1 of Tyc & Han,
:mod:`.presets`): ``payload.inertia``, ``payload.mass``, the ``booms.*``
geometry and material values and ``initial.coning_deg``. The dataclass
defaults are the aft payload's; :meth:`Scenario.from_flat` (used by the
loader) substitutes the chosen preset's before applying what the file sets.
"""

from __future__ import annotations

from collections.abc import Mapping
import dataclasses
import functools
from typing import Any, TYPE_CHECKING

import numpy as np

from ..dynamics.payload import boom_undeformed_inertia, radial_pair
from ..errors import ScenarioError
from .catalogue import is_key, key_default, key_spec, preset_defaults, unknown_key_error
from .keys import fmt_number
from .sections import SECTIONS

if TYPE_CHECKING:  # the fields the registry gives the shipped sections (for readers and type checkers)
    from .sections import (
        BoomsConfig, ConingSection, DampingConfig, FieldConfig, FlightConfig, GraphConfig, InitialConfig,
        IntegratorOptionsConfig, MagnetometerSection, OutputConfig, PayloadConfig, RecordSection, ScenarioInfo,
        SpinConfig, TetherConfig,
    )


class _ScenarioMethods:
    """Behaviour of :class:`Scenario` (the fields are added from the section registry below)."""

    if TYPE_CHECKING:
        scenario: ScenarioInfo
        payload: PayloadConfig
        booms: BoomsConfig
        damping: DampingConfig
        spin: SpinConfig
        initial: InitialConfig
        tether: TetherConfig
        flight: FlightConfig
        field: FieldConfig
        integrator: IntegratorOptionsConfig
        output: OutputConfig
        graph: GraphConfig
        magnetometer: MagnetometerSection
        coning: ConingSection
        record: RecordSection
        source: str | None

    def __post_init__(self) -> None:
        for sec, cls in SECTIONS.items():
            if not isinstance(getattr(self, sec), cls):
                raise ScenarioError(f"must be a {cls.__name__}, got {type(getattr(self, sec)).__name__}", key=sec)
        if self.output.sample_dt > self.duration:
            raise ScenarioError(
                f"{fmt_number(self.output.sample_dt)} s exceeds the run length flight.end - flight.separation_start = "
                f"{fmt_number(self.duration)} s; expected a number in (0, {fmt_number(self.duration)}] s",
                key="output.sample_dt",
            )
        self._check_hub()
        for sec in SECTIONS:
            getattr(self, sec).check_scenario(self)

    def _check_hub(self) -> None:
        b = self.booms
        reason = _hub_problem(self.payload.inertia, b.root_offset, b.length, b.density, b.EI, b.tip_mass,
                              b.loss_per_cycle, b.n_modes, b.plane_offset)
        if reason is not None:
            raise ScenarioError(reason, key="payload.inertia")

    # ---- convenience -----------------------------------------------------

    @property
    def name(self) -> str:
        return self.scenario.name

    @property
    def duration(self) -> float:
        """Run length, s after separation (flight.end - flight.separation_start)."""
        return self.flight.end - self.flight.separation_start

    # ---- conversions -----------------------------------------------------

    def to_dict(self) -> dict[str, dict[str, Any]]:
        """Nested plain types ({section: {key: value}}), lists for vectors."""
        return {sec: getattr(self, sec).to_dict() for sec in SECTIONS}

    def to_flat(self) -> dict[str, Any]:
        """Dotted keys -> plain values, in file order (as ROS parameter names)."""
        return {f"{sec}.{k}": v for sec, d in self.to_dict().items() for k, v in d.items()}

    def replace(self, **flat: Any) -> "Scenario":
        """A copy with dotted keys changed (``s.replace(**{"tether.tension": 2.0})``), re-validated."""
        merged = self.to_flat()
        for k in flat:
            key_spec(k)
        merged.update(flat)
        return Scenario.from_flat(merged, source=self.source)

    @classmethod
    def from_flat(cls, values: Mapping[str, Any], *, source: str | None = None) -> "Scenario":
        """Build from dotted keys: preset defaults first, then ``values``. Unknown keys are errors."""
        for k in values:
            if not is_key(k):
                raise unknown_key_error(k)
        merged = preset_defaults(values.get("payload.preset", key_default("payload.preset")))
        merged.update(values)
        sections: dict[str, Any] = {}
        for sec, sec_cls in SECTIONS.items():
            kwargs = {f.name: merged[f"{sec}.{f.name}"] for f in dataclasses.fields(sec_cls)}  # type: ignore[arg-type]
            sections[sec] = sec_cls(**kwargs)
        return cls(**sections, source=source)

    @classmethod
    def from_dict(cls, nested: Mapping[str, Any], *, source: str | None = None) -> "Scenario":
        """Build from a nested (or partly dotted) mapping, as :meth:`to_dict` produces."""
        return cls.from_flat(flatten(nested), source=source)


@functools.lru_cache(maxsize=256)
def _hub_problem(inertia: tuple[float, float, float], root_offset: float, length: float, density: float, EI: float,
                 tip_mass: float, loss_per_cycle: float, n_modes: int, plane_offset: float) -> str | None:
    """Why the hub left by the undeformed booms is not positive definite, or None.

    Cached: the boom integrals take tens of ms, and the cases of a sweep mostly share their booms.
    """
    pair = radial_pair(
        "boom", along="x", root_offset=root_offset, length=length, density=density, EI=EI,
        tip_mass=tip_mass, loss_per_cycle=loss_per_cycle, n_modes=n_modes, plane_offset=plane_offset,
    )
    booms_inertia = sum((boom_undeformed_inertia(x) for x in pair), np.zeros((3, 3)))
    hub = np.diag(inertia) - booms_inertia
    eig = np.linalg.eigvalsh(hub)
    if eig.min() <= 0.0:
        return (
            f"{list(inertia)} kg m^2 is less than the booms' own inertia "
            f"{np.round(np.diag(booms_inertia), 4).tolist()} kg m^2 allows (hub principal values would be "
            f"{np.round(eig, 4).tolist()}); payload.inertia includes the booms, so it must exceed their "
            "contribution: raise it, or reduce booms.length / booms.density / booms.tip_mass / booms.root_offset"
        )
    return None


_DOC = """A complete, validated scenario: one frozen sub-dataclass per section (keyword-only).

Fields, in file order: {fields}; and ``source``, the file it was loaded from
(not part of the schema; ignored by ``==``).

Cross-section checks: the booms' own inertia must leave a positive-definite
hub (payload.inertia minus the undeformed booms), output.sample_dt must not
exceed the run length, then every section's ``check_scenario``.
"""

Scenario = dataclasses.make_dataclass(
    "Scenario",
    [(sec, cls, dataclasses.field(default_factory=cls)) for sec, cls in SECTIONS.items()]
    + [("source", "str | None", dataclasses.field(default=None, compare=False))],
    bases=(_ScenarioMethods,),
    namespace={"__doc__": _DOC.format(fields=", ".join(f"``{s}`` ({c.__name__})" for s, c in SECTIONS.items()))},
    frozen=True,
    kw_only=True,
)
Scenario.__module__ = __name__


def flatten(nested: Mapping[str, Any], prefix: str = "") -> dict[str, Any]:
    """{'a': {'b': 1}, 'c.d': 2} -> {'a.b': 1, 'c.d': 2}; duplicate dotted keys are errors."""
    out: dict[str, Any] = {}
    for k, v in nested.items():
        if not isinstance(k, str):
            raise ScenarioError(f"keys must be strings, got {k!r}", key=prefix or None)
        full = f"{prefix}.{k}" if prefix else k
        items = flatten(v, full) if isinstance(v, Mapping) and v else {full: v}
        for kk, vv in items.items():
            if kk in out:
                raise ScenarioError("is given twice", key=kk)
            out[kk] = vv
    return out
