"""Compiled right-hand side of the coupled system with a lumped-mass tether (no rclpy; numba when available).

The state is the massless-line state of :mod:`.kernel` (same offsets, ``OFF``),
followed by five running integrals and the beads::

    y = [coupled state (19 + 7 + 2 n_a + 7 + 2 n_f),
         P_aft, P_fwd, P_spool, D_deploy, W_wire,      integrals (J), see below
         L_scheme (3),                                 angular-momentum source of the scheme (N m s)
         X_1 .. X_N (3 N), V_1 .. V_N (3 N)]           bead positions / velocities in N (m, m/s)

Chain (nodes 0 .. N+1): node 0 is the forward attachment p_f, node j (1 <= j <= N)
bead j, node N+1 the aft attachment p_a. The N+1 segments all have the unstretched
length h = ell / (N+1) (beads at material coordinates that scale with the deployed
length ell); segment k joins node k-1 to node k, length L_k, unit e_k (node k-1 ->
node k), strain eps_k = (L_k - h)/h, strain rate (Ldot_k - (1 + eps_k) hdot)/h.
Each segment is the Kelvin-Voigt law of :mod:`.kernel` (EA, c = EA tau), tension
only (no force while eps_k <= 0): force +T_k e_k on node k-1, -T_k e_k on node k.
The spool feels the pull T_s = mean_k [T_el,k (1 + T_el,k / 2EA) + (1 + eps_k) c
epsdot_k] = -dV/d ell + damping part (V = sum EA eps_k^2 h / 2), which makes the
elastic part exactly conservative; N = 0 is the kernel's massless line exactly.

Masses: bead mass m_b = rho h (rho = line.linear_density); the half segments at the
two ends (rho h / 2 each) are not represented (they vanish as N grows). The wire on
the spool is part of the forward payload, whose translational mass is
m_f(ell) = m_f0 - rho N (ell - ell_0) / (N + 1): the deployed wire's mass moves from
the forward payload into the beads. Mass transport (upwind): bead j gains
mdot_b = rho elldot / (N+1); the mass reaching bead j comes through node j-1 at
the rate a_j = (N - j + 1) mdot_b with the velocity w_{j-1} of that node's material
(w_0 = v_f, the forward mass centre's velocity; w_j = V_j), so
m_b Vdot_j = F_j + a_j (w_{j-1} - V_j) + m_b (tidal + uniform field). The forward
payload loses its mass at its own velocity (no reaction). Consequences (exact,
tested): total linear momentum is conserved; kinetic energy is lost at the rate
D_deploy' = (1/2) sum_j a_j |V_j - w_{j-1}|^2 >= 0 (inelastic accretion, recorded);
angular momentum changes at L_scheme' = sum_j a_j (X_j - X_{j-1}) x w_{j-1}
(X_0 = r_f; the mass is handed on from node to node across a segment), recorded,
O(rho elldot h |v|). The relative pay-out speed elldot of the wire leaving the
spool is not given to the wire (it enters with the forward payload's velocity):
its kinetic energy rho elldot^3 / 2 and momentum flux rho elldot^2 are neglected.

Integrals: P_aft' = F_a . v(p_a), P_fwd' = F_f . v(p_f) (line force times the
attachment-point velocity), P_spool' = T_s elldot (power of the pull on the spool
rotor), W_wire' = (1/2) N mdot_b |v_f|^2 (kinetic energy leaving the forward payload
with its wire). D_line (coupled offset 18) is the sum over segments of c h epsdot^2.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from ..dynamics.equations import cross3 as _cross
from ..dynamics.equations import njit, rhs_general, unpack_coefficients
from ..dynamics.equations import rotation_matrix_compiled as _rotation_matrix
from .kernel import _mtv, _mv, _quad, _tidal, gravity_k, spool_radius

__all__ = ["chain_forces", "rhs_lumped", "rhs_lumped_with_hold", "N_EXTRA", "LP"]

#: Number of integral states between the coupled state and the beads.
N_EXTRA = 8
#: Offsets into the lumped parameter vector ``lp``.
LP = dict(n=0, rho=1, ell0=2, g=3)
N_LP = 6


@njit(cache=True)
def chain_forces(pf: NDArray[np.float64], vpf: NDArray[np.float64], pa: NDArray[np.float64],
                 vpa: NDArray[np.float64], X: NDArray[np.float64], V: NDArray[np.float64], ell: float,
                 elld: float, EA: float, c: float):
    """Segment forces of the chain pf - X_1 .. X_N - pa (see module docstring).

    Returns (F (N+2, 3) force on each node, N; T (N+1) segment tensions, N; Ts spool pull, N;
    D line damping power, W; elastic energy, J).
    """
    n = X.shape[0]
    ns = n + 1
    h = ell / ns
    hd = elld / ns
    F = np.zeros((n + 2, 3))
    T = np.zeros(ns)
    Ts = 0.0
    D = 0.0
    Vel = 0.0
    for k in range(1, ns + 1):
        if k == 1:
            a, va = pf, vpf
        else:
            a, va = X[k - 2], V[k - 2]
        if k == ns:
            b, vb = pa, vpa
        else:
            b, vb = X[k - 1], V[k - 1]
        d0 = b[0] - a[0]
        d1 = b[1] - a[1]
        d2 = b[2] - a[2]
        L = np.sqrt(d0 * d0 + d1 * d1 + d2 * d2)
        e0, e1, e2 = d0 / L, d1 / L, d2 / L
        Ld = e0 * (vb[0] - va[0]) + e1 * (vb[1] - va[1]) + e2 * (vb[2] - va[2])
        eps = (L - h) / h
        if eps > 0.0:
            epsd = (Ld - (1.0 + eps) * hd) / h
            Tel = EA * eps
            Tk = Tel + c * epsd
            T[k - 1] = Tk
            Ts += Tel * (1.0 + Tel / (2.0 * EA)) + (1.0 + eps) * c * epsd
            D += c * h * epsd * epsd
            Vel += 0.5 * EA * eps * eps * h
            F[k - 1, 0] += Tk * e0
            F[k - 1, 1] += Tk * e1
            F[k - 1, 2] += Tk * e2
            F[k, 0] -= Tk * e0
            F[k, 1] -= Tk * e1
            F[k, 2] -= Tk * e2
    return F, T, Ts / ns, D, Vel


@njit(cache=True)
def rhs_lumped_with_hold(t: float, y: NDArray[np.float64], buf_a: NDArray[np.float64], buf_f: NDArray[np.float64],
                         p: NDArray[np.float64], lp: NDArray[np.float64], mode: NDArray[np.float64]):
    """(dy/dt, chain tensions (N+1), spool pull T_s, brake holding torque H (0 unless stuck)).

    ``mode`` as in :mod:`.kernel` (mode[0], taut, is ignored: each segment is tension-only).
    Needs a spool with inertia (p[10] > 0).
    """
    Ia0, Ia1, Ia2, ga, Ga, Mia, Ka, Da, _ra, bla = unpack_coefficients(buf_a)
    If0, If1, If2, gf, Gf, Mif, Kf, Df, _rf, blf = unpack_coefficients(buf_f)
    na = Ka.shape[0]
    nf = Kf.shape[0]
    oa = 19
    of = 19 + 7 + 2 * na
    oe = of + 7 + 2 * nf
    ob = oe + N_EXTRA
    n = int(lp[0])
    rho = lp[1]
    X = np.ascontiguousarray(y[ob : ob + 3 * n]).reshape(n, 3)
    V = np.ascontiguousarray(y[ob + 3 * n : ob + 6 * n]).reshape(n, 3)
    Ra = _rotation_matrix(y[oa : oa + 4])
    Rf = _rotation_matrix(y[of : of + 4])
    rho_a = p[2:5]
    rho_f = p[5:8]
    pa = y[0:3] + _mv(Ra, rho_a)
    pf = y[6:9] + _mv(Rf, rho_f)
    vpa = y[3:6] + _mv(Ra, _cross(y[oa + 4 : oa + 7], rho_a))
    vpf = y[9:12] + _mv(Rf, _cross(y[of + 4 : of + 7], rho_f))
    ell = y[12]
    r = spool_radius(ell, p)
    J = p[10]
    elld = r * y[13]
    F, Tseg, Ts, Dl, _V = chain_forces(pf, vpf, pa, vpa, X, V, ell, elld, p[8], p[9])
    Ff = F[0]
    Fa = F[n + 1]
    ma = p[0]
    mf = p[1] - rho * n * (ell - lp[2]) / (n + 1)
    mb = rho * ell / (n + 1)
    mbd = rho * elld / (n + 1)
    k = gravity_k(t, p)
    e = p[27:30]
    Fth = np.zeros(3)
    if mode[1] != 0.0:
        Fth = p[19] * _mv(Rf, p[20:23])
    dy = np.zeros_like(y)
    M = ma + mf + n * mb
    rc = ma * y[0:3] + mf * y[6:9]
    for j in range(n):
        rc = rc + mb * X[j]
    rc = rc / M
    ta = _tidal(k, y[0:3] - rc, e)
    tf = _tidal(k, y[6:9] - rc, e)
    for i in range(3):
        dy[i] = y[3 + i]
        dy[3 + i] = Fa[i] / ma + ta[i]
        dy[6 + i] = y[9 + i]
        dy[9 + i] = (Ff[i] + Fth[i]) / mf + tf[i]
    dy[12] = elld
    # Beads.
    Dd = 0.0
    Ls = np.zeros(3)
    g = lp[3:6]
    for j in range(n):
        aj = (n - j) * mbd  # flux into bead j+1 (1-based) through node j
        if j == 0:
            wprev = y[9:12]
            xprev = y[6:9]
        else:
            wprev = V[j - 1]
            xprev = X[j - 1]
        tb = _tidal(k, X[j] - rc, e)
        dw = wprev - V[j]
        for i in range(3):
            dy[ob + 3 * j + i] = V[j, i]
            dy[ob + 3 * n + 3 * j + i] = (F[j + 1, i] + aj * dw[i]) / mb + tb[i] + g[i]
        Dd += 0.5 * aj * (dw[0] * dw[0] + dw[1] * dw[1] + dw[2] * dw[2])
        Ls = Ls + aj * _cross(X[j] - xprev, wprev)
    # Aft payload.
    ea = _mtv(Ra, e)
    Na = _cross(rho_a, _mtv(Ra, Fa))
    ya = y[oa:of]
    dya = rhs_general(ya, Ia0, Ia1, Ia2, ga, Ga, Mia, Ka, Da, bla, Na, np.zeros(3), k, ea)
    # Forward payload with the spool rotor (as kernel.rhs_with_hold, J > 0).
    yf = y[of:oe]
    ef = _mtv(Rf, e)
    axis = p[11:14]
    wf = yf[4:7]
    wa_dot = wf[0] * axis[0] + wf[1] * axis[1] + wf[2] * axis[2]
    Nf = _cross(rho_f, _mtv(Rf, Ff))
    if k != 0.0:
        ae = axis[0] * ef[0] + axis[1] * ef[1] + axis[2] * ef[2]
        gr = _cross(ef, axis)
        for i in range(3):
            Nf[i] += 3.0 * k * J * ae * gr[i]
    brake = 0.0
    slipping = mode[2] != 0.0
    if mode[3] != 0.0 and slipping:
        brake = mode[2] * p[18]
    H = 0.0
    if slipping:
        Q = r * Ts - brake
        h_rot = J * (wa_dot + y[13]) * axis
        dyf = rhs_general(yf, If0, If1, If2, gf, Gf, Mif, Kf, Df, blf, Nf - Q * axis, h_rot, k, ef)
        wd = dyf[4:7]
        dy[13] = Q / J - (wd[0] * axis[0] + wd[1] * axis[1] + wd[2] * axis[2])
    else:
        h_rot = J * wa_dot * axis
        d0 = rhs_general(yf, If0, If1, If2, gf, Gf, Mif, Kf, Df, blf, Nf, h_rot, k, ef)
        d1 = rhs_general(yf, If0, If1, If2, gf, Gf, Mif, Kf, Df, blf, Nf + axis, h_rot, k, ef)
        a0 = d0[4] * axis[0] + d0[5] * axis[1] + d0[6] * axis[2]
        b = (d1[4] - d0[4]) * axis[0] + (d1[5] - d0[5]) * axis[1] + (d1[6] - d0[6]) * axis[2]
        Q = J * a0 / (1.0 + J * b)
        dyf = d0 - Q * (d1 - d0)
        dyf[0:4] = d0[0:4]
        H = Q - r * Ts
        dy[13] = 0.0
    dy[oa:of] = dya
    dy[of:oe] = dyf
    # Energy integrals.
    dy[14] = Fth[0] * y[9] + Fth[1] * y[10] + Fth[2] * y[11]
    dy[15] = p[18] * abs(y[13]) if (mode[3] != 0.0 and slipping) else 0.0
    dy[16] = _quad(Da, ya[7 + na : 7 + 2 * na])
    dy[17] = _quad(Df, yf[7 + nf : 7 + 2 * nf])
    dy[18] = Dl
    dy[oe] = Fa[0] * vpa[0] + Fa[1] * vpa[1] + Fa[2] * vpa[2]
    dy[oe + 1] = Ff[0] * vpf[0] + Ff[1] * vpf[1] + Ff[2] * vpf[2]
    dy[oe + 2] = Ts * elld
    dy[oe + 3] = Dd
    dy[oe + 4] = 0.5 * n * mbd * (y[9] * y[9] + y[10] * y[10] + y[11] * y[11])
    dy[oe + 5 : oe + 8] = Ls
    return dy, Tseg, Ts, H


@njit(cache=True)
def rhs_lumped(t: float, y: NDArray[np.float64], buf_a: NDArray[np.float64], buf_f: NDArray[np.float64],
               p: NDArray[np.float64], lp: NDArray[np.float64], mode: NDArray[np.float64]) -> NDArray[np.float64]:
    """dy/dt of the lumped-tether coupled system in ``mode``."""
    return rhs_lumped_with_hold(t, y, buf_a, buf_f, p, lp, mode)[0]
