"""Quaternion arithmetic on (N, 4) arrays [x, y, z, w], compiled, with scipy's ``Rotation`` bits.

The magnetometer (:mod:`.model`), its node's attitude interpolation and the coning node's
rotation matrices run these once per lock-step on a handful of samples, where ``Rotation`` and
``Slerp`` spend most of their time in per-call dispatch and checks. Each kernel here is the
arithmetic of scipy 1.17's compiled ``Rotation`` kernel (read in its source, not imported) in the
same order, compiled by numba (no fast-math: no reassociation, no fused multiply-add), so the
results are the same floating-point numbers as the public API's (``tests/nodes/test_fast_paths.py``
holds every function to ``Rotation`` / ``Slerp`` with ``array_equal``, at random and at small
angles). Vector products go through the same numpy calls ``Rotation.apply`` makes.

Per call on 11 attitudes (one lock-step; ``python benchmarks/bench_quaternion.py``, best of 7,
shared 2-core machine at load 1.8-1.9): the slerp 4.2 us here against 321 us with ``Slerp``, the
rotation matrices 6.7 us against 27 us, the field in body axes 31 us against 51 us (the code
this replaced, which called scipy's non-public kernels: 64, 4.6 and 37 us).

Conventions: scalar last; a quaternion maps body to inertial (``R(q) v_body = v_inertial``);
float64 arrays of shape (N, 4) (vectors (N, 3)); every function returns new arrays.
"""

from __future__ import annotations

import numpy as np
from numba import njit
from numpy.typing import ArrayLike, NDArray


def _rows(a: ArrayLike, width: int) -> NDArray[np.float64]:
    """``a`` as a C-contiguous float64 (N, width) array (one kernel specialisation per function)."""
    out = np.ascontiguousarray(a, dtype=np.float64)
    if out.ndim != 2 or out.shape[1] != width:
        raise ValueError(f"expected an array of shape (N, {width}), got shape {out.shape}")
    return out


@njit(cache=True)
def _normalized(q):  # noqa: ANN001, ANN202 - (N, 4) -> (N, 4)
    out = np.empty_like(q)
    for i in range(q.shape[0]):
        x, y, z, w = q[i, 0], q[i, 1], q[i, 2], q[i, 3]
        norm = np.sqrt(x * x + y * y + z * z + w * w)
        for j in range(4):
            out[i, j] = q[i, j] / norm
    return out


@njit(cache=True)
def _compose(p, q):  # noqa: ANN001, ANN202 - (N | 1, 4), (N | 1, 4) -> (N, 4)
    n = max(p.shape[0], q.shape[0])
    out = np.empty((n, 4))
    for i in range(n):
        a = p[i if p.shape[0] > 1 else 0]
        b = q[i if q.shape[0] > 1 else 0]
        out[i, 0] = a[3] * b[0] + b[3] * a[0] + (a[1] * b[2] - a[2] * b[1])
        out[i, 1] = a[3] * b[1] + b[3] * a[1] + (a[2] * b[0] - a[0] * b[2])
        out[i, 2] = a[3] * b[2] + b[3] * a[2] + (a[0] * b[1] - a[1] * b[0])
        out[i, 3] = a[3] * b[3] - a[0] * b[0] - a[1] * b[1] - a[2] * b[2]
    return out


@njit(cache=True)
def _as_matrix(q):  # noqa: ANN001, ANN202 - (N, 4) -> (N, 3, 3)
    m = np.empty((q.shape[0], 3, 3))
    for i in range(q.shape[0]):
        x, y, z, w = q[i, 0], q[i, 1], q[i, 2], q[i, 3]
        x2, y2, z2, w2 = x * x, y * y, z * z, w * w
        xy, zw, xz, yw, yz, xw = x * y, z * w, x * z, y * w, y * z, x * w
        m[i, 0, 0] = x2 - y2 - z2 + w2
        m[i, 1, 0] = 2 * (xy + zw)
        m[i, 2, 0] = 2 * (xz - yw)
        m[i, 0, 1] = 2 * (xy - zw)
        m[i, 1, 1] = -x2 + y2 - z2 + w2
        m[i, 2, 1] = 2 * (yz + xw)
        m[i, 0, 2] = 2 * (xz + yw)
        m[i, 1, 2] = 2 * (yz - xw)
        m[i, 2, 2] = -x2 - y2 + z2 + w2
    return m


@njit(cache=True)
def _as_rotvec(q):  # noqa: ANN001, ANN202 - (N, 4) -> (N, 3)
    out = np.empty((q.shape[0], 3))
    for i in range(q.shape[0]):
        x, y, z, w = q[i, 0], q[i, 1], q[i, 2], q[i, 3]
        if w < 0 or (w == 0 and (x < 0 or (x == 0 and (y < 0 or (y == 0 and z < 0))))):
            x, y, z, w = -x, -y, -z, -w  # w >= 0: the angle in [0, pi]
        angle = 2 * np.arctan2(np.sqrt(x * x + y * y + z * z), w)
        if angle <= 1e-3:  # the series near zero
            angle2 = angle * angle
            scale = 2 + angle2 / 12 + 7 * angle2 * angle2 / 2880
        else:
            scale = angle / np.sin(angle / 2)
        out[i, 0], out[i, 1], out[i, 2] = scale * x, scale * y, scale * z
    return out


@njit(cache=True)
def _from_rotvec(r):  # noqa: ANN001, ANN202 - (N, 3) -> (N, 4)
    out = np.empty((r.shape[0], 4))
    for i in range(r.shape[0]):
        x, y, z = r[i, 0], r[i, 1], r[i, 2]
        angle = np.sqrt(x * x + y * y + z * z)
        if angle <= 1e-3:  # the series near zero
            angle2 = angle * angle
            scale = 0.5 - angle2 / 48 + angle2 * angle2 / 3840
        else:
            scale = np.sin(angle / 2) / angle
        out[i, 0], out[i, 1], out[i, 2], out[i, 3] = scale * x, scale * y, scale * z, np.cos(angle / 2)
    return out


@njit(cache=True)
def _slerp(times, quat, at):  # noqa: ANN001, ANN202 - (N,), (N, 4), (M,) -> (M, 4)
    q = _normalized(quat)
    start = q[:-1]
    inv = start.copy()
    inv[:, :3] = -inv[:, :3]
    rotvecs = _as_rotvec(_normalized(_compose(inv, q[1:])))
    ind = np.searchsorted(times, at) - 1
    step = np.empty((at.shape[0], 3))
    knots = np.empty((at.shape[0], 4))
    for i in range(at.shape[0]):
        k = 0 if at[i] == times[0] else ind[i]
        alpha = (at[i] - times[k]) / (times[k + 1] - times[k])
        for j in range(3):
            step[i, j] = rotvecs[k, j] * alpha
        knots[i] = start[k]
    return _normalized(_compose(knots, _from_rotvec(step)))


def normalized(q: ArrayLike) -> NDArray[np.float64]:
    """Each row divided by its norm sqrt(x^2 + y^2 + z^2 + w^2) (the caller rejects zero rows)."""
    return _normalized(_rows(q, 4))


def inverse(q: ArrayLike) -> NDArray[np.float64]:
    """The conjugate (x, y, z negated): the inverse rotation of a unit quaternion."""
    out = np.array(_rows(q, 4))
    out[:, :3] *= -1.0
    return out


def compose(p: ArrayLike, q: ArrayLike) -> NDArray[np.float64]:
    """The Hamilton product p q (rotation q first, then p), row by row; either may be one row."""
    return _compose(_rows(p, 4), _rows(q, 4))


def as_matrix(q: ArrayLike) -> NDArray[np.float64]:
    """Rotation matrices (N, 3, 3) of unit quaternions (N, 4)."""
    return _as_matrix(_rows(q, 4))


def as_rotvec(q: ArrayLike) -> NDArray[np.float64]:
    """Rotation vectors (N, 3), rad: axis times angle in [0, pi], of unit quaternions (N, 4)."""
    return _as_rotvec(_rows(q, 4))


def from_rotvec(r: ArrayLike) -> NDArray[np.float64]:
    """Unit quaternions (N, 4) of rotation vectors (N, 3), rad."""
    return _from_rotvec(_rows(r, 3))


def apply(q: ArrayLike, v: ArrayLike) -> NDArray[np.float64]:
    """R(q) v for unit quaternions q (N or 1, 4) and vectors v (N or 1, 3): (N, 3). The product is
    formed as ``Rotation.apply`` forms it (``matmul`` for one rotation, ``einsum`` for a stack), so
    its sums run in the same order."""
    m, v = as_matrix(q), _rows(v, 3)
    if len(v) == 1 and len(m) == 1:
        return np.matmul(m, v[0])
    if len(m) == 1:
        return np.matmul(m, v, axes=[(-2, -1), (-1, -2), (-1, -2)])[0]
    return np.einsum("ijk,ik->ij", m, v)


def slerp(times: ArrayLike, quat: ArrayLike, at: ArrayLike) -> NDArray[np.float64]:
    """Attitudes (M, 4) at ``at`` (M,), s, by spherical linear interpolation between the knots
    ``quat`` (N >= 2, normalised here) at strictly increasing ``times`` (N,), s, ``at`` within them:
    ``Slerp(times, Rotation.from_quat(quat))(at).as_quat()``, the same steps in the same order
    (relative rotation vectors from each knot's inverse composed with the next, scaled by the
    fraction of the interval, composed back onto the knot, each product renormalised)."""
    return _slerp(np.ascontiguousarray(times, dtype=np.float64), _rows(quat, 4),
                  np.ascontiguousarray(at, dtype=np.float64).reshape(-1))
