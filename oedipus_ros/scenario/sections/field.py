"""The ``field.*`` section of a scenario (see :class:`FieldConfig`)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

from ..keys import Section, key


@dataclass(frozen=True, kw_only=True)
class FieldConfig(Section):
    """``field.*``: the geomagnetic field, inertially fixed.

    direction: 3-vector in the inertial frame, any length but not zero
        (normalised by the build step); default [0, 0, 1] (inertial Z: the ACS
        aligned the spin axis to within 1 deg of the field).
    """

    SECTION: ClassVar[str] = "field"
    ORDER: ClassVar[int] = 90
    direction: tuple[float, float, float] = key(
        (0.0, 0.0, 1.0), "vec3", "field direction, inertial (normalised)", unit="inertial", nonzero=True
    )
