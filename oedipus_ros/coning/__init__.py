"""Coning measures and estimators, no ROS."""

from .measures import angle_between, coning_half_angle, deviation, momentum_offset, spin_axis_inertial

__all__ = ["angle_between", "coning_half_angle", "deviation", "momentum_offset", "spin_axis_inertial"]
