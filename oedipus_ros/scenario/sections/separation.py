"""The ``separation.*`` section of a scenario (see :class:`SeparationSection`)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

from ..keys import Section, key


@dataclass(frozen=True, kw_only=True)
class SeparationSection(Section):
    """``separation.*``: geometry and springs at separation (coupled.enabled).

    spring_velocity: m/s, [0, 100], relative velocity of the mass centres from
        the springs, along the forward spin axis; default 1.0 (assumed).
    attachment_aft: m, aft body frame, each component in [-5, 5]; default
        [0, 0, 0.5] (the paper's a_t on the spin axis).
    attachment_forward: m, forward body frame (the spool exit), each in [-5, 5];
        default [0, 0, -0.6] (assumed, on the spin axis toward the aft payload).
    initial_length: m, (0, 1e4], line deployed at separation (just taut);
        default 0.5 (assumed).
    """

    SECTION: ClassVar[str] = "separation"
    ORDER: ClassVar[int] = 164
    spring_velocity: float = key(1.0, "float", "spring separation velocity", unit="m/s", lo=0.0, hi=100.0)
    attachment_aft: tuple[float, float, float] = key((0.0, 0.0, 0.5), "vec3", "tether end, aft body frame",
                                                     unit="m", lo=-5.0, hi=5.0)
    attachment_forward: tuple[float, float, float] = key((0.0, 0.0, -0.6), "vec3", "spool exit, forward body frame",
                                                         unit="m", lo=-5.0, hi=5.0)
    initial_length: float = key(0.5, "float", "line deployed at separation", unit="m", lo=0.0, hi=1e4, lo_open=True)
