"""The ``output.*`` section of a scenario (see :class:`OutputConfig`)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

from ..keys import Section, key


@dataclass(frozen=True, kw_only=True)
class OutputConfig(Section):
    """``output.*``.

    sample_dt: s, (0, 100], output sample interval; default 0.1. Must not
        exceed the run length (flight.end - flight.separation_start).
    """

    SECTION: ClassVar[str] = "output"
    ORDER: ClassVar[int] = 110
    sample_dt: float = key(0.1, "float", "output sample interval", unit="s", lo=0.0, hi=100.0, lo_open=True)
