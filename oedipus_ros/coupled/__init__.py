"""Coupled two-body tethered flight (issue 11): both payloads, their translation, an
elastic line, the spool with thrust phase and hysteresis brake, one ODE system.

Plain numpy / numba / scipy; no rclpy. See :mod:`.kernel` for the equations and
:mod:`.system` for the integration and its events.
"""

from .config import CoupledConfig, GravityConfig, LineConfig, SeparationConfig, SpoolConfig, ThrustConfig
from .errors import CoupledConfigError, CoupledError, CoupledIntegrationError
from .line_side import LineSamples, LineSide
from .system import (CoupledModel, CoupledOptions, CoupledStepper, CoupledTrajectory, Event, build_coupled,
                     initial_coupled_state, simulate_coupled)

__all__ = ["CoupledConfig", "GravityConfig", "LineConfig", "SeparationConfig", "SpoolConfig", "ThrustConfig",
           "CoupledConfigError", "CoupledError", "CoupledIntegrationError", "CoupledModel", "CoupledOptions",
           "CoupledStepper", "CoupledTrajectory", "Event", "LineSamples", "LineSide", "build_coupled", "initial_coupled_state",
           "simulate_coupled"]
