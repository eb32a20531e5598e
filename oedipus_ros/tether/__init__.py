"""Tether-tension profile (inertial frame), no ROS."""

from .profile import NO_TETHER, TetherProfile, TetherSegment, held_force_params

__all__ = ["NO_TETHER", "TetherProfile", "TetherSegment", "held_force_params"]
