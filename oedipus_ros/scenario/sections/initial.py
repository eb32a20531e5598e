"""The ``initial.*`` section of a scenario (see :class:`InitialConfig`)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar, Literal

from ..keys import Section, key
from ..presets import PRESETS


@dataclass(frozen=True, kw_only=True)
class InitialConfig(Section):
    """``initial.*``: the state at separation.

    coning_deg: deg, [0, 60), tip-off coning half-angle (angle between body z
        and H); aft 3.5, forward 7.0 (flight data, the paper's Fig. 3).
    nutation_phase_deg: deg, [-360, 360], direction of the transverse rate in
        the body x-y plane (0 = along boom 1), default 0.
    booms: ``quasi_static`` (default: the quasi-static response to the rigid
        coning motion, deflection and its rate, so separation does not start
        free boom vibration) | ``static`` (centrifugal equilibrium of the
        frozen initial rate, at rest) | ``rest`` (undeformed, at rest).
    attitude: ``body_aligned`` (default: N coincides with B at separation,
        as in the SPEC) | ``momentum_aligned`` (H along inertial Z).
    """

    SECTION: ClassVar[str] = "initial"
    ORDER: ClassVar[int] = 60
    coning_deg: float = key(
        PRESETS["aft"]["initial.coning_deg"], "float", "tip-off coning half-angle",
        unit="deg", lo=0.0, hi=60.0, hi_open=True, preset=True,
    )
    nutation_phase_deg: float = key(
        0.0, "float", "direction of the initial transverse rate in the body x-y plane",
        unit="deg", lo=-360.0, hi=360.0,
    )
    booms: Literal["quasi_static", "static", "rest"] = key(
        "quasi_static", "enum", "initial boom deflection", choices=("quasi_static", "static", "rest")
    )
    attitude: Literal["body_aligned", "momentum_aligned"] = key(
        "body_aligned", "enum", "initial attitude", choices=("body_aligned", "momentum_aligned")
    )
