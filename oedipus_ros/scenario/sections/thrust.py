"""The ``thrust.*`` section of a scenario (see :class:`ThrustSection`)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar, Literal

from ..keys import Section, key


@dataclass(frozen=True, kw_only=True)
class ThrustSection(Section):
    """``thrust.*``: the argon separation thrusters on the forward payload (coupled.enabled).

    force: N, [0, 1e4], along ``direction`` through the forward mass centre;
        default 28 ((6 - 1) m/s x 84 kg / 15 s: the paper's ~15 s phase bringing
        the springs' ~1 m/s to the ~6 m/s a constant-deceleration coast to 958 m
        needs).
    direction: forward body frame, default [0, 0, 1] (away from the aft payload).
    shutoff_rate: rad/s, [0, 1e4], spool rate that ends the thrust phase and
        engages the brake; CALIBRATED by `oedipus-sim calibrate-coupled`.
        0 = no thrust phase. Default 75 (a round starting value; config/coupled_flight.yaml
        holds the calibrated one).
    shutoff_signal: ``spool_rate`` (default: the spool's own rate) | ``separation_rate``
        (the separation speed over the winding radius: the rate of a steady payout, smooth where the
        spool's own rate rises in steps, one per snatch of the line; :class:`~oedipus_ros.coupled.config.ThrustConfig`).
    """

    SECTION: ClassVar[str] = "thrust"
    ORDER: ClassVar[int] = 163
    force: float = key(28.0, "float", "thrust", unit="N", lo=0.0, hi=1e4)
    direction: tuple[float, float, float] = key((0.0, 0.0, 1.0), "vec3", "thrust direction, forward body frame",
                                                unit="body", nonzero=True)
    shutoff_rate: float = key(75.0, "float", "spool rate that stops the thrust (calibrated in coupled_flight.yaml)", unit="rad/s",
                              lo=0.0, hi=1e4)
    shutoff_signal: Literal["spool_rate", "separation_rate"] = key(
        "spool_rate", "enum", "what the shut-off rate is compared with", choices=("spool_rate", "separation_rate"))
