"""The ``spool.*`` section of a scenario (see :class:`SpoolSection`)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

from ..keys import Section, key


@dataclass(frozen=True, kw_only=True)
class SpoolSection(Section):
    """``spool.*``: the tether spool on the forward payload (coupled.enabled).

    inertia: kg m^2, [0, 1], axial inertia of spool + wound wire, constant;
        default 0.008 (drum ~0.002 + wire 0.013 full / 0.003 at 958 m out: the
        mean). 0 = massless spool (test limit).
    axis: forward body frame, unit after normalising; default [0, 0, 1]
        (coaxial with the spin; not in the paper).
    core_radius: m, (0, 1], default 0.03. winding_width: m, (0, 1], default 0.08.
    wire_diameter: m, (0, 0.01], default 0.00095 ("slightly less than 1 mm").
    total_length: m, (0, 1e5], wire on the spool at launch; default 1200 (the paper).
    brake_torque: N m, [0, 100], hysteresis-brake torque (constant while
        slipping, the same static capacity); CALIBRATED by
        `oedipus-sim calibrate-coupled` (spool stops at 958 m at T+448 s);
        default 0.05 (a round starting value; config/coupled_flight.yaml holds the calibrated one).
    """

    SECTION: ClassVar[str] = "spool"
    ORDER: ClassVar[int] = 162
    inertia: float = key(0.008, "float", "spool axial inertia", unit="kg m^2", lo=0.0, hi=1.0)
    axis: tuple[float, float, float] = key((0.0, 0.0, 1.0), "vec3", "spool axis, forward body frame", unit="body",
                                           nonzero=True)
    core_radius: float = key(0.03, "float", "spool core radius", unit="m", lo=0.0, hi=1.0, lo_open=True)
    winding_width: float = key(0.08, "float", "winding width", unit="m", lo=0.0, hi=1.0, lo_open=True)
    wire_diameter: float = key(0.95e-3, "float", "wire diameter", unit="m", lo=0.0, hi=0.01, lo_open=True)
    total_length: float = key(1200.0, "float", "wire on the spool at launch", unit="m", lo=0.0, hi=1e5, lo_open=True)
    brake_torque: float = key(0.05, "float", "hysteresis-brake torque (calibrated in coupled_flight.yaml)", unit="N m", lo=0.0, hi=100.0)
