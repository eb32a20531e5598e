"""Tether-tension profile (inertial frame), no ROS."""

from .history import load_tension_history, TensionHistory
from .profile import held_force_params, NO_TETHER, TetherProfile, TetherSegment

__all__ = [
    "NO_TETHER", "TensionHistory", "TetherProfile", "TetherSegment", "held_force_params",
    "load_tension_history"
]
