"""True coning measures from attitude and angular momentum (radians).

- deviation: angle between the spin axis (body z) and the magnetic field,
  the flight-data quantity of the paper's Fig. 3;
- coning half-angle: angle between the spin axis and the angular momentum H;
- momentum offset: angle between H and the field.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["angle_between", "spin_axis_inertial", "deviation", "coning_half_angle", "momentum_offset"]


def angle_between(a: ArrayLike, b: ArrayLike) -> NDArray[np.float64]:
    """Angle (rad) between vectors along the last axis; atan2 form, accurate near 0 and pi."""
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    return np.arctan2(np.linalg.norm(np.cross(a, b), axis=-1), np.sum(a * b, axis=-1))


def spin_axis_inertial(quat: ArrayLike) -> NDArray[np.float64]:
    """Body z axis in inertial components for quaternions [x, y, z, w] (..., 4)."""
    q = np.asarray(quat, dtype=float)
    q = q / np.linalg.norm(q, axis=-1, keepdims=True)
    x, y, z, w = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    return np.stack([2 * (x * z + y * w), 2 * (y * z - x * w), 1 - 2 * (x * x + y * y)], axis=-1)


def deviation(quat: ArrayLike, field_inertial: ArrayLike = (0.0, 0.0, 1.0)) -> NDArray[np.float64]:
    """Spin-axis deviation from the (inertially fixed) field, rad."""
    return angle_between(spin_axis_inertial(quat), np.broadcast_to(field_inertial, np.shape(quat)[:-1] + (3,)))


def coning_half_angle(h_body: ArrayLike) -> NDArray[np.float64]:
    """Angle between body z and the angular momentum (body components), rad."""
    h = np.asarray(h_body, dtype=float)
    return angle_between(h, np.broadcast_to([0.0, 0.0, 1.0], h.shape))


def momentum_offset(h_inertial: ArrayLike, field_inertial: ArrayLike = (0.0, 0.0, 1.0)) -> NDArray[np.float64]:
    """Angle between the inertial angular momentum and the field, rad."""
    h = np.asarray(h_inertial, dtype=float)
    return angle_between(h, np.broadcast_to(field_inertial, h.shape))
