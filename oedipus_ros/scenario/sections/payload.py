"""The ``payload.*`` section of a scenario (see :class:`PayloadConfig`)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar, Literal

from ...errors import ScenarioError
from ..keys import key, Section
from ..presets import PRESET_NAMES, PRESETS


@dataclass(frozen=True, kw_only=True)
class PayloadConfig(Section):
    """``payload.*``: the rigid body (Table 1 of Tyc & Han).

    preset: ``aft`` | ``forward``; selects the Table 1 defaults of every
        preset-dependent key (inertia, mass, booms, tip-off coning).
    inertia: [A0, B0, C0], kg m^2, principal moments about x, y, z of the
        undeformed payload INCLUDING its booms; each in (0, 1000], and they
        must satisfy the triangle inequality (A0 + B0 >= C0, ...), as any rigid
        body does. The hub inertia is what is left after removing the booms
        and must stay positive. Default aft [36.59, 39.24, 5.88], forward
        [24.27, 24.39, 1.84].
    mass: kg, in (0, 1000]; informational (the mass centre is fixed).
        Default aft 131, forward 84.
    """

    SECTION: ClassVar[str] = "payload"
    ORDER: ClassVar[int] = 20
    preset: Literal["aft", "forward"] = key(
        "aft", "enum", "Table 1 payload whose values are the defaults", choices=PRESET_NAMES
    )
    inertia: tuple[float, float, float] = key(
        PRESETS["aft"]["payload.inertia"], "vec3", "principal inertia [A0, B0, C0] including the booms",
        unit="kg m^2", lo=0.0, hi=1000.0, lo_open=True, preset=True,
    )
    mass: float = key(
        PRESETS["aft"]["payload.mass"], "float", "payload mass (informational)",
        unit="kg", lo=0.0, hi=1000.0, lo_open=True, preset=True,
    )

    def check(self) -> None:
        a, b, c = self.inertia
        tol = 1e-9 * (a + b + c)
        for x, y, z, names in ((a, b, c, "A0 + B0 >= C0"), (b, c, a, "B0 + C0 >= A0"), (c, a, b, "C0 + A0 >= B0")):
            if x + y < z - tol:
                raise ScenarioError(
                    f"{list(self.inertia)} violates the triangle inequality {names}; principal moments of "
                    "a rigid body satisfy A0 + B0 >= C0, B0 + C0 >= A0, C0 + A0 >= B0",
                    key="payload.inertia",
                )
