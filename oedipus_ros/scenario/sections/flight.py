"""The ``flight.*`` section of a scenario (see :class:`FlightConfig`)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

from ...errors import ScenarioError
from ..keys import fmt_number, key, Section


@dataclass(frozen=True, kw_only=True)
class FlightConfig(Section):
    """``flight.*``: the flight sequence, in flight time T+ (s).

    separation_start: s, [0, 3600], default 121 (t = 0 of the dynamics).
    separation_end: s, [0, 3600], default 450; the tension drops to the
        residual value here. Must be > separation_start.
    end: s, [0, 3600], default 800 (end of flight data). Must be >
        separation_start; it may come before separation_end (a short run that
        stops during separation).
    """

    SECTION: ClassVar[str] = "flight"
    ORDER: ClassVar[int] = 80
    separation_start: float = key(121.0, "float", "separation starts (t = 0)", unit="s (T+)", lo=0.0, hi=3600.0)
    separation_end: float = key(450.0, "float", "separation completes; tension drops", unit="s (T+)", lo=0.0, hi=3600.0)
    end: float = key(800.0, "float", "end of the run", unit="s (T+)", lo=0.0, hi=3600.0)

    def check(self) -> None:
        if not self.separation_end > self.separation_start:
            raise ScenarioError(
                f"{fmt_number(self.separation_end)} must be greater than flight.separation_start "
                f"({fmt_number(self.separation_start)}); flight times must increase "
                "(separation_start < separation_end, separation_start < end)",
                key="flight.separation_end",
            )
        if not self.end > self.separation_start:
            raise ScenarioError(
                f"{fmt_number(self.end)} must be greater than flight.separation_start ({fmt_number(self.separation_start)}); "
                "flight times must increase (separation_start < separation_end, separation_start < end)",
                key="flight.end",
            )
