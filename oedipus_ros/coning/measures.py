"""True coning measures from attitude and angular momentum (radians).

- deviation: angle between the spin axis (body z) and the magnetic field,
  the flight-data quantity of the paper's Fig. 3;
- coning half-angle: angle between the spin axis and the angular momentum H;
- momentum offset: angle between H and the field.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray


def angle_between(a: ArrayLike, b: ArrayLike) -> NDArray[np.float64]:
    """Angle (rad) between vectors along the last axis; atan2 form, accurate near 0 and pi."""
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    return np.arctan2(np.linalg.norm(_cross(a, b), axis=-1), np.sum(a * b, axis=-1))


def _cross(a: NDArray[np.float64], b: NDArray[np.float64]) -> NDArray[np.float64]:
    """``np.cross(a, b)`` for float arrays of 3-vectors (..., 3) of one shape: the products and
    differences ``np.cross`` computes (a1 b2 - a2 b1, a2 b0 - a0 b2, a0 b1 - a1 b0) into the same
    C-ordered array, so the same bits, without its axis bookkeeping (it was most of the coning
    node's truth step, called four times per lock-step). Other shapes: ``np.cross``."""
    if a.shape != b.shape or a.shape[-1:] != (3,):
        return np.cross(a, b)
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    cp = np.empty(a.shape)
    cp[..., 0] = a1 * b2 - a2 * b1
    cp[..., 1] = a2 * b0 - a0 * b2
    cp[..., 2] = a0 * b1 - a1 * b0
    return cp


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
