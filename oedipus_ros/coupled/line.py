"""The line kernels: the massless elastic line and the beaded (lumped-mass) line, each written once.

Both are built on one constitutive law, :func:`segment_tension` (the place for another damping
law): a segment of unstretched length s (rate sdot) between two points of distance L (rate Ldot)
has the strain eps = (L - s) / s and the strain rate epsdot = (Ldot - (1 + eps) sdot) / s.
Kelvin-Voigt: T = EA eps + c epsdot (c = EA tau) while taut, no force while slack. A bead segment
is taut while eps > 0; the massless line is taut or slack by its mode, switched by an event at
eps = 0 (so its force has a kink there, or with c > 0 a jump of c epsdot, which the integrator
never steps across).
At the spool end the pull that makes the system exactly Lagrangian is
T_s = -dV/ds + (1 + eps) c epsdot = T_el (1 + T_el / (2 EA)) + (1 + eps) c epsdot (V = EA eps^2 s / 2,
T_el = EA eps); it differs from T by T / (2 EA) ~ 1e-4 and makes the segment dissipate exactly
c s epsdot^2 >= 0. Consequence of Kelvin-Voigt: just before a segment goes slack its damping part
may make T slightly negative (at most c |epsdot|); clamping it would need a relaxation state.

Spool geometry (:func:`spool_radius`): r(ell) = sqrt(r_core^2 + (L_total - ell) d_wire^2 / (pi w))
(square packing of the wire over the winding width w), or r_core with a fixed radius.

The parameters are read from the coupled model's parameter vector (layout in :mod:`.kernel`).
No allocation per call: outputs go into the caller's arrays.
"""

from __future__ import annotations

import numpy as np

from ..stepping.jit import njit

# Parameter indices this module reads (the first block of the coupled parameter vector, kernel.P).
_EA, _C, _J, _R_CORE, _WIDTH, _D_WIRE, _L_TOTAL, _BRAKE, _FIXED_R = 8, 9, 10, 14, 15, 16, 17, 18, 30
_RHO_A, _RHO_F = 2, 5

#: Entries of the massless line state :func:`massless_line` writes: distance between the attachment
#: points L (m), its rate (m/s), strain, strain rate (1/s), tension T (N), spool pull T_s (N), deployed
#: length rate (m/s), spool radius (m), unit vector u forward -> aft (3), p_a (3), p_f (3) (m, inertial),
#: the strain gate EA eps (N; taut while > 0).
LINE = dict(L=0, L_rate=1, eps=2, eps_rate=3, T=4, T_s=5, ell_rate=6, radius=7, u=8, pa=11, pf=14, gate=17)


@njit(cache=True)
def segment_tension(eps: float, eps_rate: float, EA: float, c: float):  # noqa: ANN201 - (T, T_s)
    """The constitutive law of a taut segment: (tension T, N; its pull T_s on the spool if it is the
    spool-end segment, N). Kelvin-Voigt (module docstring); its dissipation is c s epsdot^2."""
    T_el = EA * eps
    T_d = c * eps_rate
    return T_el + T_d, T_el * (1.0 + T_el / (2.0 * EA)) + (1.0 + eps) * T_d


@njit(cache=True)
def spool_radius(ell: float, p) -> float:  # noqa: ANN001
    """Winding radius (m) with ``ell`` metres paid out."""
    if p[_FIXED_R] != 0.0:
        return p[_R_CORE]
    wound = max(p[_L_TOTAL] - ell, 0.0)
    return np.sqrt(p[_R_CORE] ** 2 + wound * p[_D_WIRE] ** 2 / (np.pi * p[_WIDTH]))


@njit(cache=True)
def spool_radius_slope(ell: float, p) -> float:  # noqa: ANN001
    """d r / d ell (1/1)."""
    if p[_FIXED_R] != 0.0 or ell >= p[_L_TOTAL]:
        return 0.0
    r = spool_radius(ell, p)
    return -p[_D_WIRE] ** 2 / (2.0 * np.pi * p[_WIDTH] * r)


@njit(cache=True)
def _attachment(y, R, oR, rho0, rho1, rho2, o_r, o_v, o_w, pos, op, k):  # noqa: ANN001, ANN202
    """Component k of an attachment point's inertial position (into pos[op + k]) and velocity
    (returned): r + R rho and v + R (omega x rho), R = R[oR:oR+9] row-major, the body's mass centre
    at y[o_r:], its velocity at y[o_v:], its rates at y[o_w:]."""
    w0, w1, w2 = y[o_w], y[o_w + 1], y[o_w + 2]
    c0 = w1 * rho2 - w2 * rho1
    c1 = w2 * rho0 - w0 * rho2
    c2 = w0 * rho1 - w1 * rho0
    r0, r1, r2 = R[oR + 3 * k], R[oR + 3 * k + 1], R[oR + 3 * k + 2]
    pos[op + k] = y[o_r + k] + (r0 * rho0 + r1 * rho1 + r2 * rho2)
    return y[o_v + k] + (r0 * c0 + r1 * c1 + r2 * c2)


@njit(cache=True)
def massless_line(y, p, taut, slipping, brake_on, R, oRa, oRf, oa, of, out, oo) -> None:  # noqa: ANN001
    """The massless line between the two payloads' attachment points: out[oo:oo+18] (:data:`LINE`).

    y: the coupled state (mass centres at 0 and 6, velocities at 3 and 9, deployed length at 12,
    spool rate at 14, payloads at oa and of); R[oRa:], R[oRf:]: the payloads' rotation matrices.
    taut, slipping, brake_on: the mode (taut: the line's force acts; the rest matters for a massless
    spool only: slipping with the brake on, EA (L / ell - 1) = T*(ell), T* the tension whose spool
    pull T (1 + T / 2EA) equals tau_b / r(ell), differentiated in time, gives the pay-out rate)."""
    pa, pf, u = oo + 11, oo + 14, oo + 8
    ra0, ra1, ra2 = p[_RHO_A], p[_RHO_A + 1], p[_RHO_A + 2]
    rf0, rf1, rf2 = p[_RHO_F], p[_RHO_F + 1], p[_RHO_F + 2]
    dv0 = (_attachment(y, R, oRa, ra0, ra1, ra2, 0, 3, oa + 4, out, pa, 0)
           - _attachment(y, R, oRf, rf0, rf1, rf2, 6, 9, of + 4, out, pf, 0))
    dv1 = (_attachment(y, R, oRa, ra0, ra1, ra2, 0, 3, oa + 4, out, pa, 1)
           - _attachment(y, R, oRf, rf0, rf1, rf2, 6, 9, of + 4, out, pf, 1))
    dv2 = (_attachment(y, R, oRa, ra0, ra1, ra2, 0, 3, oa + 4, out, pa, 2)
           - _attachment(y, R, oRf, rf0, rf1, rf2, 6, 9, of + 4, out, pf, 2))
    d0, d1, d2 = out[pa] - out[pf], out[pa + 1] - out[pf + 1], out[pa + 2] - out[pf + 2]
    L = np.sqrt(d0**2 + d1**2 + d2**2)
    out[u], out[u + 1], out[u + 2] = d0 / L, d1 / L, d2 / L
    Ld = out[u] * dv0 + out[u + 1] * dv1 + out[u + 2] * dv2
    ell = y[12]
    EA = p[_EA]
    r = spool_radius(ell, p)
    eps = (L - ell) / ell
    if p[_J] > 0.0:
        elld = r * y[13]
    elif slipping and taut and brake_on:
        Ts_star = p[_BRAKE] / r
        root = np.sqrt(1.0 + 2.0 * Ts_star / EA)
        dT_dell = -(1.0 / root) * p[_BRAKE] * spool_radius_slope(ell, p) / (r * r)
        elld = (EA * Ld / ell) / (EA * L / (ell * ell) + dT_dell)
        if elld < 0.0:
            elld = 0.0
    else:
        elld = 0.0
    eps_rate = (Ld - (1.0 + eps) * elld) / ell
    if taut:
        T, Ts = segment_tension(eps, eps_rate, EA, p[_C])
    else:
        T = 0.0
        Ts = 0.0
    out[oo] = L
    out[oo + 1] = Ld
    out[oo + 2] = eps
    out[oo + 3] = eps_rate
    out[oo + 4] = T
    out[oo + 5] = Ts
    out[oo + 6] = elld
    out[oo + 7] = r
    out[oo + 17] = EA * eps


@njit(cache=True)
def chain_forces(pf, vpf, pa, vpa, X, V, s, sd, h, EA, c, F, T):  # noqa: ANN001, ANN201 - (Ts, D, V_el)
    """Segment forces of the beaded line pf - X_1 .. X_n - pa: the spool-end segment of unstretched
    length ``s`` (rate ``sd``), the others ``h``; each segment tension-only (:func:`segment_tension`).

    F (n+2, 3): the force on each node, N (written); T (n+1): segment tensions, N (written, spool end
    first). Returns (Ts spool pull, N; D line damping power, W; elastic energy, J)."""
    n = X.shape[0]
    ns = n + 1
    for k in range(n + 2):
        for i in range(3):
            F[k, i] = 0.0
    Ts = 0.0
    D = 0.0
    Vel = 0.0
    for k in range(1, ns + 1):
        if k == 1:
            a, va = pf, vpf
            l0, l0d = s, sd
        else:
            a, va = X[k - 2], V[k - 2]
            l0, l0d = h, 0.0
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
        eps = (L - l0) / l0
        T[k - 1] = 0.0
        if eps > 0.0:
            epsd = (Ld - (1.0 + eps) * l0d) / l0
            Tk, Tsk = segment_tension(eps, epsd, EA, c)
            T[k - 1] = Tk
            if k == 1:
                Ts = Tsk
            D += c * l0 * epsd * epsd
            Vel += 0.5 * EA * eps * eps * l0
            F[k - 1, 0] += Tk * e0
            F[k - 1, 1] += Tk * e1
            F[k - 1, 2] += Tk * e2
            F[k, 0] -= Tk * e0
            F[k, 1] -= Tk * e1
            F[k, 2] -= Tk * e2
    return Ts, D, Vel
