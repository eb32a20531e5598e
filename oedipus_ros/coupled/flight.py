"""The OEDIPUS-A coupled flight: both Table 1 payloads, the paper's tip-offs, the default line/spool.

Flight time T = t + 121 s (separation starts at T+121 s). The calibration
targets (the paper): the spool stops with 958 m deployed at apogee, T+448 s.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from ..dynamics.assembly import DampingConvention
from ..dynamics.integrate import build_model, initial_state
from ..dynamics.payload import oedipus_aft, oedipus_forward
from .config import CoupledConfig
from .system import CoupledModel, build_coupled, initial_coupled_state

#: Flight time of separation start, s (the paper).
SEPARATION_START = 121.0
#: Deployed length at the end of separation, m (the paper).
TARGET_LENGTH = 958.0
#: End of separation (apogee), s after separation start: T+448 s (the paper).
TARGET_STOP_TIME = 448.0 - SEPARATION_START


@dataclass(frozen=True, eq=False)
class FlightSetup:
    """A coupled model with its state and mode at separation (t = 0)."""

    model: CoupledModel
    y0: NDArray[np.float64]
    mode0: NDArray[np.float64]


def oedipus_flight(config: CoupledConfig = CoupledConfig(), *, aft_modes: int = 3, aft_loss: float = 0.10,
                   forward_modes: int = 0, forward_loss: float = 0.0, spin_rev_s: float = 0.71,
                   aft_tipoff_deg: float = 3.5, forward_tipoff_deg: float = 7.0,
                   aft_nutation_phase_deg: float = 0.0, forward_nutation_phase_deg: float = 0.0,
                   damping: DampingConvention = "energy_fraction") -> FlightSetup:
    """Table 1 payloads (aft flexible, 3 modes per direction, 10 % loss; forward rigid booms as in
    config/forward_tether.yaml), tip-offs aft 3.5 deg and forward 7 deg (the paper), both spinning at
    0.71 rev/s, body frames aligned with N at separation (the SPEC default)."""
    aft = build_model(oedipus_aft(n_modes=aft_modes, loss_per_cycle=aft_loss), damping=damping)
    fwd = build_model(oedipus_forward(n_modes=forward_modes, loss_per_cycle=forward_loss), damping=damping)
    spin = 2 * math.pi * spin_rev_s
    a0 = initial_state(aft, spin_rate=spin, coning_half_angle=math.radians(aft_tipoff_deg),
                       nutation_phase=math.radians(aft_nutation_phase_deg))
    f0 = initial_state(fwd, spin_rate=spin, coning_half_angle=math.radians(forward_tipoff_deg),
                       nutation_phase=math.radians(forward_nutation_phase_deg))
    model = build_coupled(aft, fwd, config)
    y0, mode0 = initial_coupled_state(model, a0, f0)
    return FlightSetup(model, y0, mode0)
