"""The ``booms.*`` section of a scenario (see :class:`BoomsConfig`)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

from ..keys import Section, key
from ..presets import PRESETS


@dataclass(frozen=True, kw_only=True)
class BoomsConfig(Section):
    """``booms.*``: one radial pair of identical wire booms along +/-x.

    n_modes: int 0..20, clamped-free modes per bending direction, default 3
        (0 = rigid booms: inertia kept, no modal coordinates).
    length: m, (0, 50]; aft 2.57, forward 0.88 (partly deployed).
    root_offset: m, [0, 5], radial offset of each boom root from the spin axis;
        aft 0.18, forward 0.146.
    density: kg/m, (0, 10], linear mass density; aft 0.134, forward 0.367.
    EI: N m^2, (0, 1e7], bending stiffness; aft 57.4, forward 3750 (approximate).
    tip_mass: kg, [0, 10], point mass at each boom tip; aft 0.054, forward 0.015.
    loss_per_cycle: fraction in [0, 5] of the vibrational energy lost per
        stress cycle (0.10 = 10 %; the paper's 160 % case is 1.6); aft 0.10,
        forward 0 (not measured). Its meaning is set by ``damping.convention``.
    plane_offset: m, [-5, 5], height of the boom plane above the mass centre
        along body z, default 0 (the paper's plane sits at z = -d, so this is -d in its notation).
    """

    SECTION: ClassVar[str] = "booms"
    ORDER: ClassVar[int] = 30
    n_modes: int = key(3, "int", "clamped-free modes per bending direction (0 = rigid booms)", lo=0, hi=20)
    length: float = key(
        PRESETS["aft"]["booms.length"], "float", "boom length", unit="m", lo=0.0, hi=50.0, lo_open=True, preset=True
    )
    root_offset: float = key(
        PRESETS["aft"]["booms.root_offset"], "float", "radial offset of each boom root from the spin axis",
        unit="m", lo=0.0, hi=5.0, preset=True,
    )
    density: float = key(
        PRESETS["aft"]["booms.density"], "float", "boom linear mass density",
        unit="kg/m", lo=0.0, hi=10.0, lo_open=True, preset=True,
    )
    EI: float = key(
        PRESETS["aft"]["booms.EI"], "float", "boom bending stiffness",
        unit="N m^2", lo=0.0, hi=1e7, lo_open=True, preset=True,
    )
    tip_mass: float = key(
        PRESETS["aft"]["booms.tip_mass"], "float", "point mass at each boom tip",
        unit="kg", lo=0.0, hi=10.0, preset=True,
    )
    loss_per_cycle: float = key(
        PRESETS["aft"]["booms.loss_per_cycle"], "float",
        "energy fraction lost per stress cycle (0.10 = 10 %, paper's 160 % = 1.6)",
        lo=0.0, hi=5.0, preset=True,
    )
    plane_offset: float = key(
        0.0, "float", "height of the boom plane above the mass centre (= -d in the paper's notation)", unit="m", lo=-5.0, hi=5.0
    )
