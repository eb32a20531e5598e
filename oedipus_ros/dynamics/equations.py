"""Equations of motion: the exact Euler-Lagrange equations of the truncated Lagrangian.

State vector (body frame B, SI units), n = number of modal coordinates:

    y = [quat (4: x, y, z, w), omega (3, rad/s), q (n), qdot (n, 1/s)]

``quat`` is the unit quaternion of the rotation from B to the inertial frame N
(scalar last, as in geometry_msgs/Quaternion); C = R(quat)^T maps inertial
components to body components, so C' = -[w x] C (the paper's Eq. 9).

With h = dT/dw = I(q) w + Gamma and p = dT/dqdot = M qdot + B^T w,
B[j] = dGamma/dqdot_j = g[j] + sum_i q_i G[i, j]:

    dh/dt + w x h = N_ext                       (quasi-coordinates)
    dp/dt - dT/dq + K q + D qdot = 0            (Lagrange)

which, written for (wdot, qddot), is one symmetric (3 + n) solve per call:

    [ I(q)  B^T ] [ wdot  ]   [ N - w x h - Idot w - qdot^T G qdot                ]
    [ B     M   ] [ qddot ] = [ 1/2 A1 w + W2 q + (WG - WG^T) qdot - K q - D qdot ]

with A1[k] = I1[k] w, W2[k, j] = w^T I2[k, j] w, WG[k, j] = w . G[k, j].
The tether torque N = r_t x (C F_N) is evaluated from the current attitude in
every call, with the inertial force F_N = F (sin th cos ph, sin th sin ph, cos th),
ph = ph0 + phdot t (the paper's Eq. 11).
"""

from __future__ import annotations

import os

import numpy as np
from numpy.typing import NDArray

__all__ = [
    "rotation_matrix",
    "rhs",
    "rhs_python",
    "NUMBA_ENABLED",
    "kinetic_energy",
    "potential_energy",
    "body_momentum",
]

try:  # numba turns the right-hand side into one compiled call (~30x faster).
    if os.environ.get("OEDIPUS_NO_NUMBA"):
        raise ImportError
    from numba import njit

    NUMBA_ENABLED = True
except ImportError:  # pragma: no cover - exercised with OEDIPUS_NO_NUMBA=1
    NUMBA_ENABLED = False

    def njit(*args, **kwargs):  # type: ignore[no-redef]
        def wrap(f):
            return f

        return wrap(args[0]) if args and callable(args[0]) else wrap


@njit(cache=True)
def _cross(a: NDArray[np.float64], b: NDArray[np.float64]) -> NDArray[np.float64]:
    out = np.empty(3)
    out[0] = a[1] * b[2] - a[2] * b[1]
    out[1] = a[2] * b[0] - a[0] * b[2]
    out[2] = a[0] * b[1] - a[1] * b[0]
    return out


@njit(cache=True)
def _rotation_matrix(quat: NDArray[np.float64]) -> NDArray[np.float64]:
    s = 1.0 / np.sqrt(quat[0] ** 2 + quat[1] ** 2 + quat[2] ** 2 + quat[3] ** 2)
    x, y, z, w = quat[0] * s, quat[1] * s, quat[2] * s, quat[3] * s
    R = np.empty((3, 3))
    R[0, 0] = 1.0 - 2.0 * (y * y + z * z)
    R[0, 1] = 2.0 * (x * y - z * w)
    R[0, 2] = 2.0 * (x * z + y * w)
    R[1, 0] = 2.0 * (x * y + z * w)
    R[1, 1] = 1.0 - 2.0 * (x * x + z * z)
    R[1, 2] = 2.0 * (y * z - x * w)
    R[2, 0] = 2.0 * (x * z - y * w)
    R[2, 1] = 2.0 * (y * z + x * w)
    R[2, 2] = 1.0 - 2.0 * (x * x + y * y)
    return R


def _rhs(
    t: float,
    y: NDArray[np.float64],
    I0: NDArray[np.float64],
    I1: NDArray[np.float64],
    I2: NDArray[np.float64],
    g: NDArray[np.float64],
    G: NDArray[np.float64],
    Mqq: NDArray[np.float64],
    Kqq: NDArray[np.float64],
    Dqq: NDArray[np.float64],
    tether: NDArray[np.float64],
    r_t: NDArray[np.float64],
) -> NDArray[np.float64]:
    n = Mqq.shape[0]
    quat = y[0:4]
    w = y[4:7].copy()
    q = y[7 : 7 + n].copy()
    v = y[7 + n : 7 + 2 * n].copy()

    # Tether torque from the inertial force and the *current* attitude.
    F, th, ph = tether[0], tether[1], tether[2] + tether[3] * t
    R = _rotation_matrix(quat)
    f_n = np.empty(3)
    f_n[0] = F * np.sin(th) * np.cos(ph)
    f_n[1] = F * np.sin(th) * np.sin(ph)
    f_n[2] = F * np.cos(th)
    torque = _cross(r_t, R.T @ f_n)

    Iq = I0 + (q @ I1.reshape(n, 9)).reshape(3, 3) + (np.outer(q, q).reshape(n * n) @ I2.reshape(n * n, 9)).reshape(3, 3)
    Gq = G.reshape(n, n * 3)
    B = g + (q @ Gq).reshape(n, 3)  # B[j] = dGamma/dqdot_j
    Bdot = (v @ Gq).reshape(n, 3)
    h = Iq @ w + B.T @ v
    A1 = (I1.reshape(n * 3, 3) @ w).reshape(n, 3)
    A2 = (I2.reshape(n * n * 3, 3) @ w).reshape(n, n * 3)
    X = (q @ A2).reshape(n, 3)  # X[j] = sum_i q_i I2[i, j] w
    Idot_w = v @ A1 + 2.0 * (v @ X)
    rhs_w = torque - _cross(w, h) - Idot_w - Bdot.T @ v
    W2 = (A2.reshape(n * n, 3) @ w).reshape(n, n)
    WG = (G.reshape(n * n, 3) @ w).reshape(n, n)
    rhs_q = 0.5 * (A1 @ w) + W2 @ q + (WG - WG.T) @ v - Kqq @ q - Dqq @ v

    A = np.empty((3 + n, 3 + n))
    A[:3, :3] = Iq
    A[:3, 3:] = B.T
    A[3:, :3] = B
    A[3:, 3:] = Mqq
    b = np.empty(3 + n)
    b[:3] = rhs_w
    b[3:] = rhs_q
    acc = np.linalg.solve(A, b)

    dy = np.empty_like(y)
    qv0, qv1, qv2, qw = quat[0], quat[1], quat[2], quat[3]
    # quat' = 1/2 quat (x) (w, 0)  (Hamilton product, body-frame rate)
    dy[0] = 0.5 * (qw * w[0] + qv1 * w[2] - qv2 * w[1])
    dy[1] = 0.5 * (qw * w[1] + qv2 * w[0] - qv0 * w[2])
    dy[2] = 0.5 * (qw * w[2] + qv0 * w[1] - qv1 * w[0])
    dy[3] = -0.5 * (qv0 * w[0] + qv1 * w[1] + qv2 * w[2])
    dy[4:7] = acc[:3]
    dy[7 : 7 + n] = v
    dy[7 + n :] = acc[3:]
    return dy


rhs_python = _rhs
"""Uncompiled right-hand side (same code as :func:`rhs`, for cross-checks)."""

rhs = njit(cache=True)(_rhs)
"""Compiled right-hand side ``rhs(t, y, I0, I1, I2, g, G, M, K, D, tether, r_t) -> dy/dt``."""


def rotation_matrix(quat: NDArray[np.float64]) -> NDArray[np.float64]:
    """Rotation matrix body -> inertial of a (not necessarily normalised) quaternion [x, y, z, w]."""
    return _rotation_matrix(np.asarray(quat, dtype=float))


def inertia(c, q: NDArray[np.float64]) -> NDArray[np.float64]:  # noqa: ANN001 - Coefficients
    """Instantaneous inertia I(q) (kg m^2, body axes)."""
    return c.I0 + np.einsum("i,iab->ab", q, c.I1) + np.einsum("i,j,ijab->ab", q, q, c.I2)


def gamma(c, q: NDArray[np.float64], v: NDArray[np.float64]) -> NDArray[np.float64]:  # noqa: ANN001
    """Momentum of boom deformation Gamma (N m s, body axes)."""
    return v @ c.g + np.einsum("i,j,ija->a", q, v, c.G)


def body_momentum(c, w, q, v) -> NDArray[np.float64]:  # noqa: ANN001
    """Angular momentum h = I(q) w + Gamma in body axes (N m s)."""
    return inertia(c, q) @ w + gamma(c, q, v)


def kinetic_energy(c, w, q, v) -> float:  # noqa: ANN001
    """T = 1/2 w^T I(q) w + w^T Gamma + 1/2 qdot^T M qdot (J)."""
    return float(0.5 * w @ inertia(c, q) @ w + w @ gamma(c, q, v) + 0.5 * v @ c.M @ v)


def potential_energy(c, q) -> float:  # noqa: ANN001
    """Strain energy V = 1/2 q^T K q (J)."""
    return float(0.5 * q @ c.K @ q)
