"""The ``output.*`` section of a scenario (see :class:`OutputConfig`)."""

from __future__ import annotations

from dataclasses import dataclass
import math
from typing import ClassVar

from ...errors import ScenarioError
from ..keys import Section, SectionsView, fmt_number, key

#: The most output samples one run may hold (the run length over sample_dt): the check keeps a
#: sample_dt inside the key's range from asking for more memory than a workstation has. Measured:
#: 1 000 000 samples of aft_tether (`oedipus-sim run aft_tether --set flight.end=200 --set
#: output.sample_dt=7.91e-5`, `/usr/bin/time -v`) peak at 0.99 GB resident; 1e-6 s over the
#: 679 s flight would be 679 M samples.
MAX_SAMPLES = 1_000_000


@dataclass(frozen=True, kw_only=True)
class OutputConfig(Section):
    """``output.*``.

    sample_dt: s, (0, 100], output sample interval; default 0.1. Must not
        exceed the run length (flight.end - flight.separation_start), nor give
        more than :data:`MAX_SAMPLES` samples over it (checked before the run).
    """

    SECTION: ClassVar[str] = "output"
    ORDER: ClassVar[int] = 110
    sample_dt: float = key(0.1, "float", "output sample interval", unit="s", lo=0.0, hi=100.0, lo_open=True)

    def check_scenario(self, scenario: SectionsView) -> None:
        duration = scenario.flight.end - scenario.flight.separation_start
        n = math.floor(duration / self.sample_dt + 1e-9) + 1
        if n > MAX_SAMPLES:
            raise ScenarioError(
                f"{fmt_number(self.sample_dt)} s gives {n} samples over the {fmt_number(duration)} s run; at most "
                f"{MAX_SAMPLES} are allowed (sample_dt >= {fmt_number(duration / (MAX_SAMPLES - 1))} s)",
                key="output.sample_dt")
