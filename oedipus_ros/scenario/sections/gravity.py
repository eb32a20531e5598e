"""The ``gravity.*`` section of a scenario (see :class:`GravitySection`)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar, Literal

from ..keys import Section, key


@dataclass(frozen=True, kw_only=True)
class GravitySection(Section):
    """``gravity.*``: gravity gradient on the coupled system (coupled.enabled).

    mode: ``arc`` (default: R(t) on a ballistic arc with apogee at
        ``apogee_flight_time``) | ``fixed`` (R = apogee radius) | ``none`` (no gravity
        gradient; not "off", which YAML reads as false).
    apogee_height: m, [0, 1e8], default 512e3 (OEDIPUS-A's reported apogee,
        James & Whalen 1991, the paper's ref. 1; not in Tyc & Han; the arc
        then returns to ~0 km near T+800 s, the paper's re-entry time).
    apogee_flight_time: s, [0, 1e5], default 448 (the paper: apogee T+448 s).
    vertical_from_field_deg: deg, [0, 180], angle of the local vertical from the
        field; default 12 (dip ~78 deg at Andoya, 69.3 N).
    vertical_azimuth_deg: deg, [-360, 360], azimuth of the vertical about the
        field from inertial X; default 0.
    """

    SECTION: ClassVar[str] = "gravity"
    ORDER: ClassVar[int] = 165
    mode: Literal["arc", "fixed", "none"] = key("arc", "enum", "gravity-gradient model", choices=("arc", "fixed", "none"))
    apogee_height: float = key(512e3, "float", "apogee height", unit="m", lo=0.0, hi=1e8)
    apogee_flight_time: float = key(448.0, "float", "apogee flight time", unit="s", lo=0.0, hi=1e5)
    vertical_from_field_deg: float = key(12.0, "float", "local vertical angle from the field", unit="deg",
                                         lo=0.0, hi=180.0)
    vertical_azimuth_deg: float = key(0.0, "float", "local vertical azimuth about the field", unit="deg",
                                      lo=-360.0, hi=360.0)
