"""Coupled two-body tethered flight: both payloads, their translation, an
elastic line, the spool with thrust phase and hysteresis brake, one ODE system.

Plain numpy / numba / scipy; no rclpy. :mod:`.line` (the line kernels: massless and beaded, one
constitutive law) and :mod:`.kernel` (the system composed of them, the payload kernel, translation,
gravity and spool) -> :mod:`.system` (the massless line's model, integration and events),
:mod:`.lumped` (the beaded line), :mod:`.exchange` (the graph's split), :mod:`.line_side` and
:mod:`.driven` (the decoupling checks), :mod:`.energy` / :mod:`.energy_massless` (the bookkeeping).
"""

from .config import CoupledConfig, GravityConfig, LineConfig, SeparationConfig, SpoolConfig, ThrustConfig
from .line_side import LineSamples, LineSide
from .system import (build_coupled, CoupledModel, CoupledOptions, CoupledStepper, CoupledTrajectory, Event,
                     initial_coupled_state, simulate_coupled)

__all__ = [
    "CoupledConfig", "GravityConfig", "LineConfig", "SeparationConfig", "SpoolConfig", "ThrustConfig",
    "CoupledModel", "CoupledOptions", "CoupledStepper", "CoupledTrajectory", "Event", "LineSamples",
    "LineSide", "build_coupled", "initial_coupled_state", "simulate_coupled"
]
