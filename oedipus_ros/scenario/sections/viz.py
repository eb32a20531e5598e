"""The ``viz.*`` section of a scenario (see :class:`VizSection`)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

from ...errors import ScenarioError
from ..keys import fmt_number, key, Section, SectionsView


@dataclass(frozen=True, kw_only=True)
class VizSection(Section):
    """``viz.*``: the visualization node's 3-D markers (graph only; see docs/VISUALIZATION.md).

    enabled: bool, default true: oedipus-mission runs the visualization node
        and records <ns>/markers (visualization_msgs/MarkerArray).
    rate_hz: Hz, (0, 1000], marker arrays per second of flight time; the marker
        period must be a whole number of telemetry periods (rate_hz divides
        graph.telemetry_rate_hz, e.g. 1, 2, 4, 5, 10, 20 Hz at 20 Hz); default 1
        (measured CPU time of the whole graph: +6 % at 1 Hz, +13 % at 2 Hz, medians
        of 6 full flights each; docs/VISUALIZATION.md).
    magnification: [1, 10000], factor the boom deflections are drawn with
        (1 = true geometry); default 10.
    separation_scale: (0, 1], coupled flight only: each payload is drawn at its
        own size with its mass centre at separation_scale x its position, the
        tether between the drawn attachment points; default 0.01.
    """

    SECTION: ClassVar[str] = "viz"
    ORDER: ClassVar[int] = 170
    enabled: bool = key(True, "bool", "run the visualization node (3-D markers)")
    rate_hz: float = key(1.0, "float", "marker rate in flight time", unit="Hz", lo=0.0, hi=1000.0, lo_open=True)
    magnification: float = key(10.0, "float", "boom deflection magnification", lo=1.0, hi=10000.0)
    separation_scale: float = key(0.01, "float", "coupled flight: scale of the mass-centre positions",
                                  lo=0.0, hi=1.0, lo_open=True)

    def check_scenario(self, scenario: SectionsView) -> None:
        tel = scenario.graph.telemetry_rate_hz
        ratio = tel / self.rate_hz
        if abs(ratio - round(ratio)) > 1e-9 or round(ratio) < 1:
            raise ScenarioError(
                f"{fmt_number(self.rate_hz)} Hz must divide graph.telemetry_rate_hz = {fmt_number(tel)} Hz "
                f"(markers are drawn at telemetry samples), e.g. 1, 2, 4, 5, 10, 20 Hz at 20 Hz", key="viz.rate_hz")
