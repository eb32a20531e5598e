"""Tether-tension profile (inertial frame), no ROS."""

from .errors import TetherError
from .profile import NO_TETHER, TetherProfile, TetherSegment, held_force_params

__all__ = ["NO_TETHER", "TetherError", "TetherProfile", "TetherSegment", "held_force_params"]
