"""The payload kernel: the compiled right-hand side of one payload (hub + any booms), written once.

The equations are those of :mod:`.equations` (the exact Euler-Lagrange equations of the truncated
Lagrangian, whose reference form :func:`.equations.rhs_python` states them as one (3 + n) solve).
Here they are assembled from the non-zero entries of I1, I2 and G only (a radial boom pair has
14 % of I2 and 8 % of G non-zero) and solved by the Schur complement,

    (I - B^T M^-1 B) wdot = r_w - B^T M^-1 r_q,    qddot = M^-1 (r_q - B wdot),

with the external inputs a composed system needs, which an *effector* writes into the kernel's
work before the call (body frame, SI):

- torque N (N m) on the payload;
- h_rotor (N m s): angular momentum of internal rotors (the spool), constant in the body frame
  over the call; it enters h = I(q) w + Gamma + h_rotor in the w x h term only (its rate is the
  caller's: the rotor's reaction belongs in N);
- gg_k = mu_E / R^3 (1/s^2) and e_b (the local vertical, unit): the gravity-gradient torque
  3 gg_k e_b x (I(q) e_b) and, on the modes, the generalised force -dV/dq of
  V = gg_k / 2 (3 e_b^T I(q) e_b - tr I(q)) (MacCullagh's second-order term; gg_k = 0: none).

The effectors: :func:`tethered_payload` (the paper's Eq. 11 prescribed inertial tether force, the
single payload), and in :mod:`oedipus_ros.coupled` the line force at an attachment, the spool
rotor and the graph's spline-driven force. :func:`payload_energy` is the payload's energy
bookkeeping beside it.

Memory: the payload's parameters are a block of the model's parameter vector ``p`` (see
:func:`pack`), its scratch a block of the model's ``work`` (:func:`work_size`), both addressed by
offsets: carving them into 2-D views in every call cost ~0.6 us, a quarter of an evaluation.

Arithmetic: ``fastmath`` contracts multiply-adds but does not reassociate, so every sum runs in
the order written, whatever the caller the kernel is compiled into (the same numbers in the
single payload, the coupled system and a driven payload).

Speed (process CPU, medians of 5 runs interleaved with the tree before this kernel, load < 1):
aft_tether_damped 0.656 s against 0.836 s, aft_tether 0.723 against 0.909 (``python
benchmarks/bench_core.py --quick --speed-only --repeat 1``); the coupled flight 1.47 s against
2.22 s (``python benchmarks/bench_coupled.py --no-compile-cost --no-convergence``, where the
previous coupled path assembled densely).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from ..stepping.jit import int_bits, njit
from .assembly import Coefficients

_FM = {"contract"}

# Work block of one payload (offsets from its start): the inputs first (fixed offsets), then the
# 3x3 and 3-vector scratch, then the n-dependent arrays.
IN_TORQUE, IN_H_ROTOR, IN_GG, IN_E_B = 0, 3, 6, 7
_W_IQ, _W_S, _W_R, _W_INV = 10, 19, 28, 37
_W_FB, _W_H, _W_RW, _W_RS, _W_WD, _W_N = 46, 49, 52, 55, 58, 61
#: Scratch of the block that the kernel itself leaves alone, for its effectors: a rotation matrix (9)
#: and a 3-vector.
SCRATCH_R, SCRATCH_V = _W_R, _W_FB
_W_FIXED = 64

# Parameter block of one payload: a header (n, and the number of non-zero entries of I1, I2, G),
# I0, then g, M^-1, K, D, M, the coordinate block of each coordinate, and the entries: I1 (i, a, b,
# value), I2 (i, j, a, b, value), G (i, j, a, value), their indices stored as int64 bit patterns
# (:func:`~oedipus_ros.stepping.jit.int_bits`; read back through ``p.view(int64)``: converting
# float-valued indices instead made the kernel 11 % slower).
_P_I0 = 4
_P_FIXED = 13
_E1, _E2, _E3 = 4, 5, 4


@njit(cache=True)
def work_size(n: int) -> int:
    """Floats of scratch one payload of ``n`` modal coordinates needs."""
    return _W_FIXED + 18 * n + 2 * n * n


def pack(c: Coefficients) -> NDArray[np.float64]:
    """The parameter block of a payload with coefficients ``c`` (M enters inverted: constant, so
    inverted once). Entries carry their flat indices, so the kernel does no index arithmetic."""
    n = c.n
    e1 = [((i, a, b), c.I1[i, a, b]) for i in range(n) for a in range(3) for b in range(3) if c.I1[i, a, b] != 0.0]
    e2 = [((i, j, a, b), c.I2[i, j, a, b])
          for i in range(n) for j in range(n) for a in range(3) for b in range(3) if c.I2[i, j, a, b] != 0.0]
    e3 = [((i, j, a), c.G[i, j, a]) for i in range(n) for j in range(n) for a in range(3) if c.G[i, j, a] != 0.0]
    Minv = np.linalg.inv(c.M) if n else np.zeros((0, 0))
    parts = [[n, len(e1), len(e2), len(e3)], c.I0, c.g, Minv, c.K, c.D, c.M, np.asarray(c.blocks, dtype=float)]
    for entries, width in ((e1, _E1), (e2, _E2), (e3, _E3)):
        rows = np.zeros((len(entries), width))
        for r, (idx, value) in enumerate(entries):
            rows[r, : width - 1] = int_bits(idx)
            rows[r, width - 1] = value
        parts.append(rows)
    return np.ascontiguousarray(np.concatenate([np.ravel(np.asarray(x, dtype=float)) for x in parts]))


@njit(cache=True, fastmath=_FM)
def rotation_into(y, oq, out, o) -> None:  # noqa: ANN001
    """out[o:o+9] = the rotation matrix body -> inertial (row-major) of the quaternion y[oq:oq+4]
    ([x, y, z, w], normalised here)."""
    qs = 1.0 / np.sqrt(y[oq] ** 2 + y[oq + 1] ** 2 + y[oq + 2] ** 2 + y[oq + 3] ** 2)
    qx, qy, qz, qw = y[oq] * qs, y[oq + 1] * qs, y[oq + 2] * qs, y[oq + 3] * qs
    out[o] = 1.0 - 2.0 * (qy * qy + qz * qz)
    out[o + 1] = 2.0 * (qx * qy - qz * qw)
    out[o + 2] = 2.0 * (qx * qz + qy * qw)
    out[o + 3] = 2.0 * (qx * qy + qz * qw)
    out[o + 4] = 1.0 - 2.0 * (qx * qx + qz * qz)
    out[o + 5] = 2.0 * (qy * qz - qx * qw)
    out[o + 6] = 2.0 * (qx * qz - qy * qw)
    out[o + 7] = 2.0 * (qy * qz + qx * qw)
    out[o + 8] = 1.0 - 2.0 * (qx * qx + qy * qy)


@njit(cache=True, fastmath=_FM)
def payload_rhs(y, oy, p, op, work, ow, dy, od) -> None:  # noqa: ANN001
    """dy[od:] = d/dt of the payload state y[oy:] = [quat, omega, q, qdot] (7 + 2n), the parameters
    the block p[op:] (:func:`pack`), the scratch and the inputs work[ow:] (the module docstring)."""
    # Every offset and index is clamped to >= 0 (max(., 0), free): numba wraps negative indices
    # around, and an index LLVM cannot prove non-negative costs that check on every access (with the
    # clamps the aft payload's integration took 0.84x the time, 100 s of aft_tether in one process).
    n = max(int(p[op]), 0)
    n1, n2, n3 = max(int(p[op + 1]), 0), max(int(p[op + 2]), 0), max(int(p[op + 3]), 0)
    op, ow, oy, od = max(op, 0), max(ow, 0), max(oy, 0), max(od, 0)
    oI0 = op + _P_I0
    og = op + _P_FIXED
    oMi = og + 3 * n
    oK = oMi + n * n
    oD = oK + n * n
    obl = oD + 2 * n * n
    oe1 = obl + 2 * n
    oe2 = oe1 + _E1 * n1
    oe3 = oe2 + _E2 * n2
    wIq, wS, wInv = ow + _W_IQ, ow + _W_S, ow + _W_INV
    wH, wRw, wRs, wWd, wN = ow + _W_H, ow + _W_RW, ow + _W_RS, ow + _W_WD, ow + _W_N
    wA1 = ow + _W_FIXED
    wB = wA1 + 3 * n
    wBd = wB + 3 * n
    wX = wBd + 3 * n
    wY = wX + 3 * n
    wW2 = wY + 3 * n
    wWG = wW2 + n * n
    wRq = wWG + n * n
    wZ = wRq + n
    wGq = wZ + n
    yw = oy + 4
    yq = oy + 7
    yv = oy + 7 + n
    for k in range(n):
        work[wZ + k] = 0.0
        for a in range(3):
            work[wX + 3 * k + a] = 0.0
            work[wY + 3 * k + a] = 0.0
            work[wBd + 3 * k + a] = 0.0
    for a in range(3):
        for b in range(3):
            work[wIq + 3 * a + b] = p[oI0 + 3 * a + b]
    for i in range(n):
        for a in range(3):
            work[wA1 + 3 * i + a] = 0.0
            work[wB + 3 * i + a] = p[og + 3 * i + a]
        for j in range(n):
            work[wW2 + n * i + j] = 0.0
            work[wWG + n * i + j] = 0.0
    ip = p.view(np.int64)
    for k in range(n1):
        e = oe1 + _E1 * k
        i, a, b, c = max(ip[e], 0), max(ip[e + 1], 0), max(ip[e + 2], 0), p[e + 3]
        work[wIq + 3 * a + b] += y[yq + i] * c
        work[wA1 + 3 * i + a] += c * y[yw + b]
    for k in range(n2):
        e = oe2 + _E2 * k
        i, j, a, b, c = max(ip[e], 0), max(ip[e + 1], 0), max(ip[e + 2], 0), max(ip[e + 3], 0), p[e + 4]
        qi = y[yq + i]
        work[wIq + 3 * a + b] += qi * y[yq + j] * c
        cw = c * y[yw + b]
        work[wX + 3 * j + a] += qi * cw
        work[wW2 + n * i + j] += cw * y[yw + a]
    for k in range(n3):
        e = oe3 + _E3 * k
        i, j, a, c = max(ip[e], 0), max(ip[e + 1], 0), max(ip[e + 2], 0), p[e + 3]
        work[wB + 3 * j + a] += y[yq + i] * c
        work[wBd + 3 * j + a] += y[yv + i] * c
        work[wWG + n * i + j] += c * y[yw + a]

    w0, w1, w2 = y[yw], y[yw + 1], y[yw + 2]
    for a in range(3):
        s = work[wIq + 3 * a] * w0 + work[wIq + 3 * a + 1] * w1 + work[wIq + 3 * a + 2] * w2
        for j in range(n):
            s += work[wB + 3 * j + a] * y[yv + j]
        work[wH + a] = s + work[ow + IN_H_ROTOR + a]
    gg = work[ow + IN_GG]
    for a in range(3):
        work[wN + a] = work[ow + IN_TORQUE + a]
    if gg != 0.0:
        _gravity_gradient(y, yq, p, ip, oe1, oe2, n, n1, n2, work, ow, wIq, wN, wGq, gg)
    r0 = work[wN] - (w1 * work[wH + 2] - w2 * work[wH + 1])
    r1 = work[wN + 1] - (w2 * work[wH] - w0 * work[wH + 2])
    r2 = work[wN + 2] - (w0 * work[wH + 1] - w1 * work[wH])
    work[wRw] = r0
    work[wRw + 1] = r1
    work[wRw + 2] = r2
    for a in range(3):
        s = work[wRw + a]
        for j in range(n):
            s -= y[yv + j] * (work[wA1 + 3 * j + a] + 2.0 * work[wX + 3 * j + a] + work[wBd + 3 * j + a])
        work[wRw + a] = s
    for k in range(n):
        s = 0.5 * (work[wA1 + 3 * k] * w0 + work[wA1 + 3 * k + 1] * w1 + work[wA1 + 3 * k + 2] * w2)
        if gg != 0.0:
            s -= work[wGq + k]
        for j in range(max(int(p[obl + 2 * k]), 0), int(p[obl + 2 * k + 1])):
            s += (work[wW2 + n * k + j] * y[yq + j] + (work[wWG + n * k + j] - work[wWG + n * j + k]) * y[yv + j]
                  - p[oK + n * k + j] * y[yq + j] - p[oD + n * k + j] * y[yv + j])
        work[wRq + k] = s

    for k in range(n):
        for j in range(max(int(p[obl + 2 * k]), 0), int(p[obl + 2 * k + 1])):
            m = p[oMi + n * k + j]
            work[wZ + k] += m * work[wRq + j]
            for a in range(3):
                work[wY + 3 * k + a] += m * work[wB + 3 * j + a]
    for a in range(3):
        work[wRs + a] = work[wRw + a]
        for b in range(3):
            work[wS + 3 * a + b] = work[wIq + 3 * a + b]
    for a in range(3):
        for j in range(n):
            work[wRs + a] -= work[wB + 3 * j + a] * work[wZ + j]
            for b in range(3):
                work[wS + 3 * a + b] -= work[wB + 3 * j + a] * work[wY + 3 * j + b]
    # 3x3 solve by cofactors (S is symmetric positive definite, well conditioned).
    S00, S01, S02 = work[wS], work[wS + 1], work[wS + 2]
    S10, S11, S12 = work[wS + 3], work[wS + 4], work[wS + 5]
    S20, S21, S22 = work[wS + 6], work[wS + 7], work[wS + 8]
    c00 = S11 * S22 - S12 * S21
    c01 = S12 * S20 - S10 * S22
    c02 = S10 * S21 - S11 * S20
    det = S00 * c00 + S01 * c01 + S02 * c02
    work[wInv] = c00
    work[wInv + 3] = c01
    work[wInv + 6] = c02
    work[wInv + 1] = S02 * S21 - S01 * S22
    work[wInv + 4] = S00 * S22 - S02 * S20
    work[wInv + 7] = S01 * S20 - S00 * S21
    work[wInv + 2] = S01 * S12 - S02 * S11
    work[wInv + 5] = S02 * S10 - S00 * S12
    work[wInv + 8] = S00 * S11 - S01 * S10
    for a in range(3):
        work[wWd + a] = (work[wInv + 3 * a] * work[wRs] + work[wInv + 3 * a + 1] * work[wRs + 1]
                         + work[wInv + 3 * a + 2] * work[wRs + 2]) / det

    # quat' = 1/2 quat (x) (w, 0)
    qv0, qv1, qv2, qw_ = y[oy], y[oy + 1], y[oy + 2], y[oy + 3]
    dy[od] = 0.5 * (qw_ * w0 + qv1 * w2 - qv2 * w1)
    dy[od + 1] = 0.5 * (qw_ * w1 + qv2 * w0 - qv0 * w2)
    dy[od + 2] = 0.5 * (qw_ * w2 + qv0 * w1 - qv1 * w0)
    dy[od + 3] = -0.5 * (qv0 * w0 + qv1 * w1 + qv2 * w2)
    wd0, wd1, wd2 = work[wWd], work[wWd + 1], work[wWd + 2]
    dy[od + 4] = wd0
    dy[od + 5] = wd1
    dy[od + 6] = wd2
    for k in range(n):
        dy[od + 7 + n + k] = (work[wZ + k] - work[wY + 3 * k] * wd0 - work[wY + 3 * k + 1] * wd1
                              - work[wY + 3 * k + 2] * wd2)
        dy[od + 7 + k] = y[yv + k]


@njit(cache=True, fastmath=_FM)
def _gravity_gradient(y, yq, p, ip, oe1, oe2, n, n1, n2, work, ow, wIq, wN, wGq, gg) -> None:  # noqa: ANN001
    """Add the gravity-gradient torque 3 gg e x (I(q) e) to work[wN:] and put the modal force's
    -dV/dq / (-1) into work[wGq:]: gq_k = -gg/2 (tr I'_k - 3 e.I'_k.e), I'_k = I1[k] + 2 sum_j q_j I2[k, j]."""
    e0, e1, e2 = work[ow + IN_E_B], work[ow + IN_E_B + 1], work[ow + IN_E_B + 2]
    Ie0 = work[wIq] * e0 + work[wIq + 1] * e1 + work[wIq + 2] * e2
    Ie1 = work[wIq + 3] * e0 + work[wIq + 4] * e1 + work[wIq + 5] * e2
    Ie2 = work[wIq + 6] * e0 + work[wIq + 7] * e1 + work[wIq + 8] * e2
    work[wN] += 3.0 * gg * (e1 * Ie2 - e2 * Ie1)
    work[wN + 1] += 3.0 * gg * (e2 * Ie0 - e0 * Ie2)
    work[wN + 2] += 3.0 * gg * (e0 * Ie1 - e1 * Ie0)
    for k in range(n):
        work[wGq + k] = 0.0
    for k in range(n1):
        e = oe1 + _E1 * k
        i, a, b, c = ip[e], ip[e + 1], ip[e + 2], p[e + 3]
        ea = e0 if a == 0 else (e1 if a == 1 else e2)
        eb = e0 if b == 0 else (e1 if b == 1 else e2)
        work[wGq + i] += (c if a == b else 0.0) - 3.0 * ea * c * eb
    for k in range(n2):
        e = oe2 + _E2 * k
        i, j, a, b, c = ip[e], ip[e + 1], ip[e + 2], ip[e + 3], p[e + 4]
        ea = e0 if a == 0 else (e1 if a == 1 else e2)
        eb = e0 if b == 0 else (e1 if b == 1 else e2)
        work[wGq + i] += 2.0 * y[yq + j] * ((c if a == b else 0.0) - 3.0 * ea * c * eb)
    for k in range(n):
        work[wGq + k] *= -0.5 * gg


@njit(cache=True)
def payload_energy(y, oy, p, op, out) -> None:  # noqa: ANN001
    """out[0:3] = (rotational, boom kinetic, strain) energy of the payload state y[oy:] (J):
    1/2 w^T I(q) w + w^T Gamma, 1/2 qdot^T M qdot, 1/2 q^T K q; out[3:12] = I(q) (kg m^2, row-major);
    out[12:15] = h = I(q) w + Gamma (N m s, body axes)."""
    n = int(p[op])
    n1, n2, n3 = int(p[op + 1]), int(p[op + 2]), int(p[op + 3])
    og = op + _P_FIXED
    oK = og + 3 * n + n * n
    oM = oK + 2 * n * n
    oe1 = oM + n * n + 2 * n
    oe2 = oe1 + _E1 * n1
    oe3 = oe2 + _E2 * n2
    yq, yv = oy + 7, oy + 7 + n
    ip = p.view(np.int64)
    for a in range(9):
        out[3 + a] = p[op + _P_I0 + a]
    for a in range(3):
        out[12 + a] = 0.0
    for k in range(n1):
        e = oe1 + _E1 * k
        out[3 + 3 * ip[e + 1] + ip[e + 2]] += y[yq + ip[e]] * p[e + 3]
    for k in range(n2):
        e = oe2 + _E2 * k
        out[3 + 3 * ip[e + 2] + ip[e + 3]] += y[yq + ip[e]] * y[yq + ip[e + 1]] * p[e + 4]
    for i in range(n):
        for a in range(3):
            out[12 + a] += y[yv + i] * p[og + 3 * i + a]
    for k in range(n3):
        e = oe3 + _E3 * k
        out[12 + ip[e + 2]] += y[yq + ip[e]] * y[yv + ip[e + 1]] * p[e + 3]
    w = y[oy + 4: oy + 7]
    rot = 0.0
    for a in range(3):
        rot += w[a] * (0.5 * (out[3 + 3 * a] * w[0] + out[4 + 3 * a] * w[1] + out[5 + 3 * a] * w[2]) + out[12 + a])
    kin = 0.0
    strain = 0.0
    for i in range(n):
        for j in range(n):
            kin += 0.5 * y[yv + i] * p[oM + n * i + j] * y[yv + j]
            strain += 0.5 * y[yq + i] * p[oK + n * i + j] * y[yq + j]
    out[0] = rot
    out[1] = kin
    out[2] = strain
    for a in range(3):
        out[12 + a] += out[3 + 3 * a] * w[0] + out[4 + 3 * a] * w[1] + out[5 + 3 * a] * w[2]


@njit(cache=True)
def boom_dissipation(y, oy, p, op) -> float:  # noqa: ANN001
    """Power dissipated in the booms, qdot^T D qdot (W), of the payload state y[oy:]."""
    n = max(int(p[op]), 0)
    oD = max(op, 0) + _P_FIXED + 3 * n + 2 * n * n
    yv = max(oy, 0) + 7 + n
    s = 0.0
    for i in range(n):
        for j in range(n):
            s += y[yv + i] * p[oD + n * i + j] * y[yv + j]
    return s


# The single payload's parameter vector: the Eq. 11 tether [F, theta, phi0, phi_rate], the
# attachment r_t (m, body), then the payload block.
TETHER, ATTACHMENT, PAYLOAD = 0, 4, 7


@njit(cache=True, fastmath=_FM)
def tethered_payload(t, y, p, work, dy) -> None:  # noqa: ANN001
    """The single payload with the paper's Eq. 11 tether: the inertial force
    F (sin th cos ph, sin th sin ph, cos th), ph = ph0 + phdot t, at r_t, its torque r_t x (C F)
    formed from the *current* attitude (C = R^T) in every call; no rotor, no gravity gradient."""
    F, th, ph = p[TETHER], p[TETHER + 1], p[TETHER + 2] + p[TETHER + 3] * t
    rotation_into(y, 0, work, _W_R)
    fx, fy, fz = F * np.sin(th) * np.cos(ph), F * np.sin(th) * np.sin(ph), F * np.cos(th)
    for a in range(3):
        work[_W_FB + a] = work[_W_R + a] * fx + work[_W_R + 3 + a] * fy + work[_W_R + 6 + a] * fz
    rx, ry, rz = p[ATTACHMENT], p[ATTACHMENT + 1], p[ATTACHMENT + 2]
    work[IN_TORQUE] = ry * work[_W_FB + 2] - rz * work[_W_FB + 1]
    work[IN_TORQUE + 1] = rz * work[_W_FB] - rx * work[_W_FB + 2]
    work[IN_TORQUE + 2] = rx * work[_W_FB + 1] - ry * work[_W_FB]
    for a in range(3):
        work[IN_H_ROTOR + a] = 0.0
    work[IN_GG] = 0.0
    payload_rhs(y, 0, p, PAYLOAD, work, 0, dy, 0)
