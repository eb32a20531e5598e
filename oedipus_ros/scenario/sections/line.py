"""The ``line.*`` section of a scenario (see :class:`LineSection`)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar, Literal

from ..keys import Section, key


@dataclass(frozen=True, kw_only=True)
class LineSection(Section):
    """``line.*``: the tether of the coupled model (coupled.enabled): massless, or beaded.

    EA: N, (0, 1e9], axial stiffness; default 2e4 (a ~0.21 mm^2 stranded
        tin-copper conductor inside the 0.95 mm Teflon coat, E ~ 100 GPa for
        the stranded lay; reasoning in oedipus_ros.coupled.config.LineConfig).
    damping_time: s, [0, 10], Kelvin-Voigt retardation time (T = EA (eps +
        tau eps_rate)); default 0.05 (loss factor ~0.03 at the deployed line's
        ~0.6 rad/s oscillation); used by the kelvin_voigt law.
    damping_model: ``kelvin_voigt`` (default; loss factor omega tau) |
        ``zener`` (a loss factor line.loss_factor nearly independent of
        frequency over 0.05-50 rad/s: line.zener_arms parallel Maxwell arms;
        EA is then the storage modulus at 1.58 rad/s; oedipus_ros.coupled.line_law).
    loss_factor: (0, 0.5], the Zener law's loss factor eta; default 0.03 (no
        measurement found: docs/COUPLED.md gives the range log-uniform [1e-3, 0.3]).
    zener_arms: int, [2, 8], Maxwell arms of the Zener fit; default 5 (loss
        factor within +-3.5 % of eta over the band for eta <= 0.3).
    transverse_loss_factor: [0, 0.1], loss factor of the beaded line's
        transverse waves at the spin frequency and 1 N from an explicit viscous
        bending damping; default 0 (the axial law barely reaches them:
        docs/COUPLED.md). Ignored by the massless line.
    linear_density: kg/m, [0, 1], wire mass per unstretched length (used by the
        lumped-mass line, line.beads > 0; informational for the massless line);
        default 0.0029 (Cu + PTFE of the section above).
    beads: int, [0, 5000], number of point masses of the lumped-mass line
        (oedipus_ros.coupled.lumped) out when the deployed length reaches the
        calibrated 958 m; 0 (default) is the massless line. Converged at the
        spin frequency down to 0.13 N: >= 1016 (h <= lambda/10 = 0.94 m).
    segment_length: m, [0, 1e4], unstretched length of the lumped line's
        segments (beads are inserted at the spool as the wire pays out); 0
        (default): 958 m / (line.beads + 1.5).
    per_wavelength: [0, 80], the beaded line resolved by wavelength: when > 0,
        the segment length is lambda / per_wavelength, lambda the transverse
        wavelength at the spin frequency (0.71 rev/s) and line.resolved_tension
        (and line.beads is then 958 m / h - 1.5); 0 (default): line.beads and
        line.segment_length decide. 10 is the converged line (h = 0.94 m at
        0.13 N: -1.7 % phase speed, -5.1 % wave power at the spin), 20 the
        finer level (-0.41 %, -1.24 %).
    resolved_tension: N, (0, 10], the tension line.per_wavelength resolves;
        default 0.13 (the run's lowest taut tension, after the recoil).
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
    damping_model: Literal["kelvin_voigt", "zener"] = key(
        "kelvin_voigt", "enum", "line damping law", choices=("kelvin_voigt", "zener"))
    loss_factor: float = key(0.03, "float", "Zener law: loss factor", lo=0.0, hi=0.5, lo_open=True)
    zener_arms: int = key(5, "int", "Zener law: Maxwell arms", lo=2, hi=8)
    transverse_loss_factor: float = key(0.0, "float", "beaded line: transverse loss factor at the spin and 1 N",
                                        lo=0.0, hi=0.1)
    beads: int = key(0, "int", "lumped-mass line: number of beads (0 = massless)", lo=0, hi=5000)
    segment_length: float = key(0.0, "float", "lumped-mass line: segment length (0 = 958 m / (beads + 1.5))",
                                unit="m", lo=0.0, hi=1e4)
    per_wavelength: float = key(0.0, "float", "beaded line: segments per transverse wavelength at the spin (0 = by beads)",
                                lo=0.0, hi=80.0)
    resolved_tension: float = key(0.13, "float", "beaded line: the tension per_wavelength resolves", unit="N",
                                  lo=0.0, hi=10.0, lo_open=True)
    beads_from: Literal["separation", "spool_stop"] = key(
        "separation", "enum", "lumped-mass line: beads from separation or from the first spool stop",
        choices=("separation", "spool_stop"))
