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

:func:`rhs_python` states these equations in matrix form, in numpy: one dense (3 + n) solve
per call. It is the reference the compiled payload kernel (:mod:`.kernel`: sparse assembly,
Schur complement, external inputs) is tested against, and what the linearised modal analysis
(:mod:`.modal`) differentiates. The integrators call the kernel.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray


def rotation_matrix(quat: NDArray[np.float64]) -> NDArray[np.float64]:
    """Rotation matrix body -> inertial of a (not necessarily normalised) quaternion [x, y, z, w]."""
    q = np.asarray(quat, dtype=float)
    x, y, z, w = q / np.sqrt(q @ q)
    return np.array([
        [1.0 - 2.0 * (y * y + z * z), 2.0 * (x * y - z * w), 2.0 * (x * z + y * w)],
        [2.0 * (x * y + z * w), 1.0 - 2.0 * (x * x + z * z), 2.0 * (y * z - x * w)],
        [2.0 * (x * z - y * w), 2.0 * (y * z + x * w), 1.0 - 2.0 * (x * x + y * y)],
    ])


def rhs_python(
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
    """dy/dt at (t, y): the equations of the module docstring in matrix form (numpy, one dense solve).

    I0..D: the coefficient tensors (:class:`.assembly.Coefficients`; M itself). tether: [F (N),
    theta (rad), phi0 (rad), phi_rate (rad/s)]. r_t: the attachment, m, body frame.
    """
    n = Mqq.shape[0]
    quat = y[0:4]
    w = y[4:7].copy()
    q = y[7 : 7 + n].copy()
    v = y[7 + n : 7 + 2 * n].copy()

    # Tether torque from the inertial force and the *current* attitude.
    F, th, ph = tether[0], tether[1], tether[2] + tether[3] * t
    f_n = F * np.array([np.sin(th) * np.cos(ph), np.sin(th) * np.sin(ph), np.cos(th)])
    torque = np.cross(r_t, rotation_matrix(quat).T @ f_n)

    Iq = I0 + (q @ I1.reshape(n, 9)).reshape(3, 3) + (np.outer(q, q).reshape(n * n) @ I2.reshape(n * n, 9)).reshape(3, 3)
    Gq = G.reshape(n, n * 3)
    B = g + (q @ Gq).reshape(n, 3)  # B[j] = dGamma/dqdot_j
    Bdot = (v @ Gq).reshape(n, 3)
    h = Iq @ w + B.T @ v
    A1 = (I1.reshape(n * 3, 3) @ w).reshape(n, 3)
    A2 = (I2.reshape(n * n * 3, 3) @ w).reshape(n, n * 3)
    X = (q @ A2).reshape(n, 3)  # X[j] = sum_i q_i I2[i, j] w
    Idot_w = v @ A1 + 2.0 * (v @ X)
    rhs_w = torque - np.cross(w, h) - Idot_w - Bdot.T @ v
    W2 = (A2.reshape(n * n, 3) @ w).reshape(n, n)
    WG = (G.reshape(n * n, 3) @ w).reshape(n, n)
    rhs_q = 0.5 * (A1 @ w) + W2 @ q + (WG - WG.T) @ v - Kqq @ q - Dqq @ v

    A = np.empty((3 + n, 3 + n))
    A[:3, :3] = Iq
    A[:3, 3:] = B.T
    A[3:, :3] = B
    A[3:, 3:] = Mqq
    acc = np.linalg.solve(A, np.concatenate([rhs_w, rhs_q]))

    qv, qw = quat[0:3], quat[3]
    dy = np.empty_like(y)
    dy[0:3] = 0.5 * (qw * w + np.cross(qv, w))  # quat' = 1/2 quat (x) (w, 0)
    dy[3] = -0.5 * (qv @ w)
    dy[4:7] = acc[:3]
    dy[7 : 7 + n] = v
    dy[7 + n :] = acc[3:]
    return dy
