"""The ``graph.*`` section of a scenario (see :class:`GraphConfig`)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

from ...errors import ScenarioError
from ..keys import fmt_number, key, Section


@dataclass(frozen=True, kw_only=True)
class GraphConfig(Section):
    """``graph.*``: how the ROS 2 node graph runs a scenario (ignored by the core alone).

    step: s, (0, 10], lock-step interval: the flight-sequence node advances
        /clock by this much once every node has finished the previous step; the
        tether force is held (inertially) over a step; default 0.5.
    telemetry_rate_hz: Hz, [1, 1000], attitude / rates / momentum / modes /
        energy publication rate; default 20. step * rate must be a whole number
        and 1e9 / rate an integer number of nanoseconds.
    magnetometer_rate_hz: Hz, [1, 1000], magnetometer sample rate, same rules;
        default 20.
    rate: real-time factor, [0, 1000]; 0 (default) runs as fast as possible.
    participant_timeout_s: s (wall time), [0.5, 600], how long a node of the graph may
        be silent (no DDS liveliness) before the others abort the run naming it; default 10.
    """

    SECTION: ClassVar[str] = "graph"
    ORDER: ClassVar[int] = 120
    step: float = key(0.5, "float", "lock-step interval of /clock", unit="s", lo=0.0, hi=10.0, lo_open=True)
    telemetry_rate_hz: float = key(20.0, "float", "payload telemetry rate", unit="Hz", lo=1.0, hi=1000.0)
    magnetometer_rate_hz: float = key(20.0, "float", "magnetometer sample rate", unit="Hz", lo=1.0, hi=1000.0)
    rate: float = key(0.0, "float", "real-time factor (0 = as fast as possible)", lo=0.0, hi=1000.0)
    participant_timeout_s: float = key(10.0, "float", "wall time a node may be silent before the run aborts",
                                       unit="s", lo=0.5, hi=600.0)

    def check(self) -> None:
        for key in ("telemetry_rate_hz", "magnetometer_rate_hz"):
            r = getattr(self, key)
            per_step = self.step * r
            period_ns = 1e9 / r
            if abs(per_step - round(per_step)) > 1e-9 or abs(period_ns - round(period_ns)) > 1e-6:
                raise ScenarioError(
                    f"{fmt_number(r)} Hz does not fit the lock-step grid: graph.step * rate = {per_step:g} must be a "
                    f"whole number and 1e9 / rate an integer (e.g. 1, 2, 4, 5, 10, 20, 25, 40, 50, 100 Hz "
                    f"with step 0.5 s)", key=f"graph.{key}",
                )
