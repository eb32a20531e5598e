"""Tether-tension profile (inertial frame), no ROS."""

from .errors import TetherError
from .history import TensionHistory, load_tension_history
from .profile import NO_TETHER, TetherProfile, TetherSegment, held_force_params

__all__ = ["NO_TETHER", "TensionHistory", "TetherError", "TetherProfile", "TetherSegment", "held_force_params",
           "load_tension_history"]
