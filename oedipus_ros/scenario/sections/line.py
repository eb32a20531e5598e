"""The ``line.*`` section of a scenario (see :class:`LineSection`)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar, Literal

from ..keys import Section, key


@dataclass(frozen=True, kw_only=True)
class LineSection(Section):
    """``line.*``: the massless elastic tether of the coupled model (coupled.enabled).

    EA: N, (0, 1e9], axial stiffness; default 2e4 (a ~0.21 mm^2 stranded
        tin-copper conductor inside the 0.95 mm Teflon coat, E ~ 100 GPa for
        the stranded lay; reasoning in oedipus_ros.coupled.config.LineConfig).
    damping_time: s, [0, 10], Kelvin-Voigt retardation time (T = EA (eps +
        tau eps_rate)); default 0.05 (loss factor ~0.03 at the deployed line's
        ~0.6 rad/s oscillation).
    linear_density: kg/m, [0, 1], wire mass per unstretched length (used by the
        lumped-mass line, line.beads > 0; informational for the massless line);
        default 0.0029 (Cu + PTFE of the section above).
    beads: int, [0, 1000], number of point masses of the lumped-mass line
        (oedipus_ros.coupled.lumped) out when the deployed length reaches the
        calibrated 958 m; 0 (default) is the massless line.
    segment_length: m, [0, 1e4], unstretched length of the lumped line's
        segments (beads are inserted at the spool as the wire pays out); 0
        (default): 958 m / (line.beads + 1.5).
    beads_from: ``separation`` (default: the beaded line from T+separation) |
        ``spool_stop`` (the massless line through separation, the beads on the
        straight line from the first spool stop on, the brake held from then);
        ignored when beads = 0 with ``separation``.
    """

    SECTION: ClassVar[str] = "line"
    ORDER: ClassVar[int] = 161
    EA: float = key(2.0e4, "float", "axial stiffness", unit="N", lo=0.0, hi=1e9, lo_open=True)
    damping_time: float = key(0.05, "float", "Kelvin-Voigt retardation time", unit="s", lo=0.0, hi=10.0)
    linear_density: float = key(2.9e-3, "float", "linear density", unit="kg/m", lo=0.0, hi=1.0)
    beads: int = key(0, "int", "lumped-mass line: number of beads (0 = massless)", lo=0, hi=1000)
    segment_length: float = key(0.0, "float", "lumped-mass line: segment length (0 = 958 m / (beads + 1.5))",
                                unit="m", lo=0.0, hi=1e4)
    beads_from: Literal["separation", "spool_stop"] = key(
        "separation", "enum", "lumped-mass line: beads from separation or from the first spool stop",
        choices=("separation", "spool_stop"))
