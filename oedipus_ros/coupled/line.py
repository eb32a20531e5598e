"""The line kernels: the massless elastic line and the beaded (lumped-mass) line, each written once.

Both are built on the constitutive laws of :mod:`.line_law` (Kelvin-Voigt, or a Zener fit of a constant
loss factor with internal variables): a segment of unstretched length s (rate sdot) between two points of
distance L (rate Ldot) has the strain eps = (L - s) / s and the strain rate epsdot = (Ldot - (1 + eps) sdot) / s.

- The massless line is taut or slack by its mode, switched by an event at the strain gate (Kelvin-Voigt:
  EA eps; Zener: the would-be tension S(eps, q), so its tension is continuous at both switches). Kelvin-Voigt
  while taut: T = EA eps + c epsdot (c = EA tau), which the integrator never steps across a switch of; just
  before the line goes slack its damping part may make T slightly negative (at most c |epsdot|). At the spool
  end the pull that makes the system exactly Lagrangian is T_s = T_el (1 + T_el / (2 EA)) + (1 + eps) c epsdot
  (:func:`segment_tension`); the segment then dissipates exactly c s epsdot^2 >= 0.
- Every segment of the beaded line carries the continuous tension-only laws of :mod:`.line_law` (no events
  per segment): Kelvin-Voigt T = max(0, EA eps + c epsdot) (:func:`chain_tension`), Zener T = max(0, S) with
  the material strain max(eps, eps_0(q)) (:func:`zener_segment`); the spool-end segment pulls with
  T_s = T (1 + eps) - W (W its stored energy per unit length), the general form of the massless line's.
  Optionally a viscous bending damping of each bead's velocity normal to the chord of its neighbours
  (:func:`chain_forces`).

Spool geometry (:func:`spool_radius`): r(ell) = sqrt(r_core^2 + (L_total - ell) d_wire^2 / (pi w))
(square packing of the wire over the winding width w), or r_core with a fixed radius.

The parameters are read from the coupled model's parameter vector (layout in :mod:`.kernel`; the law block
:data:`.line_law.LAW` at offset ``ol``). No allocation per call: outputs go into the caller's arrays.

The helpers called once per segment inside the chain's loops (the tension laws, the stage solve's extension and
stiffness, the 3x3 inverse) are compiled inline (numba ``inline="always"``): called as separate compiled functions,
each call paid the reference counting of its array arguments. Measured on the resolved flight line (1019 beads, Zener,
5 s after the spool stop; per call, time.process_time over 500 calls, both variants in one process): the stage solve
:func:`chain_solve` 211 us -> 118 us, the same x bit for bit; the IMEX integration of the 5 s after the stop (the
protocol of benchmarks/bench_line.py's stop window) takes the same steps to the same results with 1.4x less CPU.
"""

from __future__ import annotations

import numpy as np

from ..stepping.jit import njit
from .line_law import LAW, MAX_ARMS

_L_MODEL, _L_ARMS, _L_E0, _L_KU, _L_BEND, _L_K, _L_RATE = (LAW["model"], LAW["arms"], LAW["E0"], LAW["Ku"],
                                                           LAW["bending"], LAW["k"], LAW["rate"])

# Parameter indices this module reads (the first block of the coupled parameter vector, kernel.P).
_EA, _C, _J, _R_CORE, _WIDTH, _D_WIRE, _L_TOTAL, _BRAKE, _FIXED_R = 8, 9, 10, 14, 15, 16, 17, 18, 30
_RHO_A, _RHO_F = 2, 5

#: Entries of the massless line state :func:`massless_line` writes: distance between the attachment
#: points L (m), its rate (m/s), strain, strain rate (1/s), tension T (N), spool pull T_s (N), deployed
#: length rate (m/s), spool radius (m), unit vector u forward -> aft (3), p_a (3), p_f (3) (m, inertial),
#: the strain gate (N; taut while > 0: EA eps for Kelvin-Voigt, the would-be tension S(eps, q) for Zener),
#: the line's stored energy (J), its dissipation (W), and the Zener arms' rates dq_i/dt (1/s, MAX_ARMS).
LINE = dict(L=0, L_rate=1, eps=2, eps_rate=3, T=4, T_s=5, ell_rate=6, radius=7, u=8, pa=11, pf=14, gate=17,
            W=18, D=19, dq=20)
#: Floats of one massless line state.
LINE_SIZE = 20 + MAX_ARMS


@njit(cache=True)
def segment_tension(eps: float, eps_rate: float, EA: float, c: float):  # noqa: ANN201 - (T, T_s)
    """The constitutive law of a taut segment: (tension T, N; its pull T_s on the spool if it is the
    spool-end segment, N). Kelvin-Voigt (module docstring); its dissipation is c s epsdot^2."""
    T_el = EA * eps
    T_d = c * eps_rate
    return T_el + T_d, T_el * (1.0 + T_el / (2.0 * EA)) + (1.0 + eps) * T_d


@njit(cache=True, inline="always")
def kelvin_voigt_stress(eps: float, eps_rate: float, EA: float, c: float) -> float:
    """The Kelvin-Voigt law's would-be tension EA eps + c epsdot (N), before the wire's tension-only clip."""
    return EA * eps + c * eps_rate


@njit(cache=True, inline="always")
def chain_tension(eps: float, eps_rate: float, EA: float, c: float):  # noqa: ANN201 - (T, T_s, W, D)
    """Kelvin-Voigt, tension-only and continuous in the state (:mod:`.line_law`): T = max(0, EA eps + c epsdot);
    the spool pull T_s = T (1 + eps) - W; the stored energy W = EA max(eps, 0)^2 / 2 and the dissipation
    (T - EA max(eps, 0)) epsdot >= 0, both per unit unstretched length (J/m, W/m)."""
    T = kelvin_voigt_stress(eps, eps_rate, EA, c)
    if T < 0.0:
        T = 0.0
    ep = eps if eps > 0.0 else 0.0
    W = 0.5 * EA * ep * ep
    return T, T * (1.0 + eps) - W, W, (T - EA * ep) * eps_rate


@njit(cache=True, inline="always")
def zener_tension(eps: float, q, oq: int, law, ol: int):  # noqa: ANN001, ANN201 - (S, eps_0)
    """The Zener law's would-be tension S = K_u eps - sum k_i q_i (N) of a straight segment at strain eps, and its
    tension-free strain eps_0 = sum k_i q_i / K_u; q[oq:] the arms' dashpot strains, law[ol:] the law block."""
    m = int(law[ol + _L_ARMS])
    s = 0.0
    for i in range(m):
        s += law[ol + _L_K + i] * q[oq + i]
    Ku = law[ol + _L_KU]
    return Ku * eps - s, s / Ku


@njit(cache=True, inline="always")
def zener_segment(eps: float, taut: int, q, oq: int, law, ol: int, dq, odq: int, feed: float = 0.0):  # noqa: ANN001, ANN201
    """The Zener law of one segment (:mod:`.line_law`): (T, T_s, W, D) as :func:`chain_tension`, and the arms'
    rates dq_i/dt = lambda_i (eps_m - q_i) - feed q_i into dq[odq:]. ``taut``: 1 the segment is straight
    (eps_m = eps, T = S), 0 slack (eps_m = eps_0(q), T = 0), -1 by the sign of S (the beaded line: T = max(0, S)).

    ``feed`` (1/s): the pay-out rate over the unstretched length, sdot / s, of a segment growing at the spool
    (0 otherwise). Wire leaves the spool virgin (its dashpot strains 0) and mixes into the segment's mean internal
    state: the dilution -feed q_i above. Its pull is then T_s = T (1 + eps) - W_in, W_in = K_u max(eps, 0)^2 / 2
    the energy per unit length of virgin wire strained to eps, and the mixing dissipates
    feed (W_in - W - sum k_i (eps_m - q_i) q_i) >= 0 per unit length (added to D), which keeps the segment's
    energy balance exact (docs/COUPLED.md). With feed = 0 (or the spool reeling in: wire leaves with the segment's
    state) T_s = T (1 + eps) - W."""
    S, eps0 = zener_tension(eps, q, oq, law, ol)
    if taut < 0:
        taut = 1 if S > 0.0 else 0
    if taut == 1:
        em = eps
        T = S
    else:
        em = eps0
        T = 0.0
    E0 = law[ol + _L_E0]
    W = 0.5 * E0 * em * em
    D = 0.0
    mix = 0.0
    for i in range(int(law[ol + _L_ARMS])):
        qi = q[oq + i]
        d = em - qi
        k = law[ol + _L_K + i]
        lam = law[ol + _L_RATE + i]
        W += 0.5 * k * d * d
        D += k * lam * d * d
        dq[odq + i] = lam * d - feed * qi
        mix += k * d * qi
    if feed > 0.0:
        ep = eps if eps > 0.0 else 0.0
        W_in = 0.5 * law[ol + _L_KU] * ep * ep
        D += feed * (W_in - W - mix)
        return T, T * (1.0 + eps) - W_in, W, D
    return T, T * (1.0 + eps) - W, W, D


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
def massless_line(y, p, taut, slipping, brake_on, R, oRa, oRf, oa, of, out, oo, oq, ol) -> None:  # noqa: ANN001
    """The massless line between the two payloads' attachment points: out[oo:oo+LINE_SIZE] (:data:`LINE`).

    y: the coupled state (mass centres at 0 and 6, velocities at 3 and 9, deployed length at 12,
    spool rate at 14, payloads at oa and of, the Zener arms' dashpot strains at oq); R[oRa:], R[oRf:]: the
    payloads' rotation matrices; p[ol:]: the law block (:data:`.line_law.LAW`).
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
    if p[ol + _L_MODEL] == 0.0:  # Kelvin-Voigt, gated by the mode
        if taut:
            T, Ts = segment_tension(eps, eps_rate, EA, p[_C])
            out[oo + 18] = 0.5 * EA * eps * eps * ell
            out[oo + 19] = p[_C] * ell * eps_rate * eps_rate
        else:
            T = 0.0
            Ts = 0.0
            out[oo + 18] = 0.0
            out[oo + 19] = 0.0
        out[oo + 17] = EA * eps
    else:  # Zener: straight while taut, at its tension-free strain while slack
        T, Ts, W, D = zener_segment(eps, 1 if taut else 0, y, oq, p, ol, out, oo + 20,
                                    elld / ell if elld > 0.0 else 0.0)
        out[oo + 17] = zener_tension(eps, y, oq, p, ol)[0]
        out[oo + 18] = W * ell
        out[oo + 19] = D * ell
    out[oo] = L
    out[oo + 1] = Ld
    out[oo + 2] = eps
    out[oo + 3] = eps_rate
    out[oo + 4] = T
    out[oo + 5] = Ts
    out[oo + 6] = elld
    out[oo + 7] = r


@njit(cache=True)
def chain_forces(pf, vpf, pa, vpa, X, V, s, sd, h, EA, c, law, ol, y, oq0, oqb, dq, odq0, odqb, F, T):  # noqa: ANN001, ANN201
    """Segment forces of the beaded line pf - X_1 .. X_n - pa: the spool-end segment of unstretched
    length ``s`` (rate ``sd``), the others ``h``; each segment tension-only and continuous
    (:func:`chain_tension` with c = EA tau, or :func:`zener_segment` by law[ol:], the law block), plus the
    bending damping of law[ol + bending] (:mod:`.line_law`) when it is not 0.

    Zener arms (m = law[ol + arms]): the spool-end segment's dashpot strains at y[oq0:oq0+m], segment k >= 2's
    at y[oqb + (k - 2) m:]; their rates written to dq[odq0:] and dq[odqb:] alike.
    F (n+2, 3): the force on each node, N (written); T (n+1): segment tensions, N (written, spool end
    first). Returns (Ts spool pull, N; D line dissipation, W; stored energy, J)."""
    n = X.shape[0]
    ns = n + 1
    zener = law[ol + _L_MODEL] != 0.0
    m = int(law[ol + _L_ARMS])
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
            oq, odq = oq0, odq0
        else:
            a, va = X[k - 2], V[k - 2]
            l0, l0d = h, 0.0
            oq, odq = oqb + (k - 2) * m, odqb + (k - 2) * m
        if k == ns:
            b, vb = pa, vpa
        else:
            b, vb = X[k - 1], V[k - 1]
        d0 = b[0] - a[0]
        d1 = b[1] - a[1]
        d2 = b[2] - a[2]
        L = np.sqrt(d0 * d0 + d1 * d1 + d2 * d2)
        e0, e1, e2 = d0 / L, d1 / L, d2 / L
        eps = (L - l0) / l0
        if zener:
            Tk, Tsk, W, Dk = zener_segment(eps, -1, y, oq, law, ol, dq, odq, l0d / l0 if l0d > 0.0 else 0.0)
        else:
            Ld = e0 * (vb[0] - va[0]) + e1 * (vb[1] - va[1]) + e2 * (vb[2] - va[2])
            epsd = (Ld - (1.0 + eps) * l0d) / l0
            Tk, Tsk, W, Dk = chain_tension(eps, epsd, EA, c)
        T[k - 1] = Tk
        if k == 1:
            Ts = Tsk
        D += Dk * l0
        Vel += W * l0
        F[k - 1, 0] += Tk * e0
        F[k - 1, 1] += Tk * e1
        F[k - 1, 2] += Tk * e2
        F[k, 0] -= Tk * e0
        F[k, 1] -= Tk * e1
        F[k, 2] -= Tk * e2
    Bd = law[ol + _L_BEND]
    if Bd > 0.0:
        D += _bending_damping(pf, vpf, pa, vpa, X, V, s, h, Bd, F)
    return Ts, D, Vel


@njit(cache=True)
def _bending_damping(pf, vpf, pa, vpa, X, V, s, h, Bd, F) -> float:  # noqa: ANN001
    """The viscous bending damping of the chain (:mod:`.line_law`), added to the node forces F; returns its
    dissipation (W). At bead j (neighbours j-1, j+1 along unstretched lengths l-, l+): the velocity relative to
    the point of the neighbours' chord at its arc position, u = v_j - w- v_(j-1) - w+ v_(j+1) (w- = l+ / (l- +
    l+), w+ = l- / (l- + l+)), its part normal to the chord P u; force -c P u on bead j and +w-+ c P u on the
    neighbours (so no net force), c = 4 B_d lbar / (l- l+)^2 (lbar their mean: 4 B_d / h^3 on a uniform chain,
    the discrete form of B_d d^4/dx^4 of the velocity); dissipation c |P u|^2 >= 0."""
    n = X.shape[0]
    D = 0.0
    for j in range(1, n + 1):
        lm = s if j == 1 else h
        lp = h
        if j == 1:
            xa, va = pf, vpf
        else:
            xa, va = X[j - 2], V[j - 2]
        if j == n:
            xb, vb = pa, vpa
        else:
            xb, vb = X[j], V[j]
        wm = lp / (lm + lp)
        wp = lm / (lm + lp)
        c0, c1, c2 = xb[0] - xa[0], xb[1] - xa[1], xb[2] - xa[2]
        cn = np.sqrt(c0 * c0 + c1 * c1 + c2 * c2)
        c0, c1, c2 = c0 / cn, c1 / cn, c2 / cn
        u0 = V[j - 1, 0] - wm * va[0] - wp * vb[0]
        u1 = V[j - 1, 1] - wm * va[1] - wp * vb[1]
        u2 = V[j - 1, 2] - wm * va[2] - wp * vb[2]
        cu = c0 * u0 + c1 * u1 + c2 * u2
        u0, u1, u2 = u0 - cu * c0, u1 - cu * c1, u2 - cu * c2
        cb = 4.0 * Bd * 0.5 * (lm + lp) / (lm * lp) ** 2
        f0, f1, f2 = cb * u0, cb * u1, cb * u2
        F[j, 0] -= f0
        F[j, 1] -= f1
        F[j, 2] -= f2
        F[j - 1, 0] += wm * f0
        F[j - 1, 1] += wm * f1
        F[j - 1, 2] += wm * f2
        F[j + 1, 0] += wp * f0
        F[j + 1, 1] += wp * f1
        F[j + 1, 2] += wp * f2
        D += cb * (u0 * u0 + u1 * u1 + u2 * u2)
    return D


# -- the chain's stiff part, for the IMEX method (oedipus_ros.stepping.imex) ----------------------------------------
# The linearisation array (``jac``) of a chain of n beads: a header, then per segment (spool end first) its unit
# vector e (node a -> node b), its law's position and rate moduli along e, kx = dS/deps / l0 (N/m) and
# kv = dS/depsdot / l0 (N s/m), 1 / l0 (1/m), 1 + eps, the would-be tension S and the tension T = max(0, S) at the
# linearisation point (N), whether its Zener arms follow its strain there (taut: 1) and its dashpot's rotation
# vector r = (c / (l0 L)) w_t (N/m; w_t its relative velocity across e); then the factorisation of the beads' reduced
# system for the cached g and taut set (each bead's 3x3 inverse pivot, each segment's row vector u = sigma e + r), and
# scratch.
_JG, _JN, _JM, _JOX, _JOQ0, _JOQB, _JMB, _JZENER, _JK = range(9)
_JRATE = _JK + MAX_ARMS
CHAIN_HEADER = _JRATE + MAX_ARMS
_SEG = 13
_S_E, _S_KX, _S_KV, _S_IL0, _S_ONEP, _S_S, _S_T, _S_ARMS, _S_ROT = 0, 3, 4, 5, 6, 7, 8, 9, 10
#: Passes of the taut-set iteration of one stage solve before it takes the last set (a segment flickering at S = 0).
TAUT_SET_PASSES = 12


@njit(cache=True)
def chain_jac_size(n: int) -> int:
    """Floats of a chain's linearisation (n beads): header, segments, pivots, sigma, tau, the taut sets (the
    current and the factorised one), right-hand side, the segments' row vectors."""
    return CHAIN_HEADER + _SEG * (n + 1) + 9 * n + 4 * (n + 1) + 3 * n + 3 * (n + 1)


@njit(cache=True)
def chain_linearise(pf, vpf, pa, vpa, X, V, s, sd, h, EA, c, law, ol, y, oq0, oqb, n, oX, mb,  # noqa: ANN001
                    jac) -> None:
    """The stiff part of the beaded line pf - X_1 .. X_n - pa at a state, into ``jac``: the segments' axial forces
    on the beads (and the Zener arms' strains), linearised with the segment directions held, the attachment points
    (positions, velocities) and the spool-end segment's unstretched length s (rate sd) treated as given (explicit)
    states; h the other segments' (m); EA, c (Kelvin-Voigt) or the law block law[ol:] (:mod:`.line_law`); the
    arms' strains at y[oq0:] (spool end) and y[oqb:] (the others); state offset of the beads' positions ``oX``
    (velocities at oX + 3n); mb the bead mass (kg).

    Each segment keeps its would-be tension S (:func:`kelvin_voigt_stress`, :func:`zener_tension`) and its law's
    moduli: Kelvin-Voigt dS/deps = EA, dS/depsdot = c (the spool-end segment's dS/dL, its strain rate (Ldot - L sdot /
    s) / s depending on L through the pay-out too: (EA - c sdot / s) / s; with the pay-out's drive ds, dsd from the
    caller, its tension is linearised in every state it depends on, and no stiff part of it is left to the explicit
    stages); Zener dS/deps = K_u with the arms' strains as states, their
    rates lambda_i (eps - q_i) while taut and (a diagonal approximation) -lambda_i q_i while slack, as here. The
    stage solve (:func:`chain_solve`) then finds which segments are taut at the stage (the tension-only clip
    T = max(0, S) in the implicit part, so a slack line that snatches is not explicit). Each segment's force is
    linearised along its direction e held, and in the direction's change as far as the tension is concerned: for
    Kelvin-Voigt the dashpot's rotation term (c / (l0 L)) e w_t^T of the exact Jacobian
    (tests/coupled/test_segment_jacobian.py; its strain rate e . w changes as the segment turns). Left explicit, a
    segment turning sideways fast next to an off-axis attachment held the step near c |w_t| / (m_b l0 L) (up to
    2e5 1/s after the spool stop: steps of ~0.05 ms). The geometric (transverse) stiffness (T / L) (I - e e^T) and the
    bending damping stay explicit: their rates (~60 rad/s) are the ones the study resolves, and with the geometric
    stiffness implicit the short spool-end segment's transverse motion is damped by the implicit part's L-stability
    (measured: the forward energy balance of tests/coupled/test_line_imex.py over 20 s of pay-out 8.6e-8 J, against
    6.5e-9 J without it)."""
    m = int(law[ol + _L_ARMS])
    zener = law[ol + _L_MODEL] != 0.0
    jac[_JG] = np.nan  # no factorisation yet
    jac[_JN], jac[_JM], jac[_JOX], jac[_JOQ0], jac[_JOQB], jac[_JMB] = n, m, oX, oq0, oqb, mb
    jac[_JZENER] = 1.0 if zener else 0.0
    for i in range(m):
        jac[_JK + i] = law[ol + _L_K + i]
        jac[_JRATE + i] = law[ol + _L_RATE + i]
    Ku = law[ol + _L_KU]
    oact = CHAIN_HEADER + _SEG * (n + 1) + 9 * n + 2 * (n + 1)
    for k in range(n + 1):
        if k == 0:
            a, va = pf, vpf
            l0, l0d = s, sd
            oq = oq0
        else:
            a, va = X[k - 1], V[k - 1]
            l0, l0d = h, 0.0
            oq = oqb + (k - 1) * m
        if k == n:
            b, vb = pa, vpa
        else:
            b, vb = X[k], V[k]
        d0, d1, d2 = b[0] - a[0], b[1] - a[1], b[2] - a[2]
        L = np.sqrt(d0 * d0 + d1 * d1 + d2 * d2)
        e0, e1, e2 = d0 / L, d1 / L, d2 / L
        eps = (L - l0) / l0
        w0, w1, w2 = vb[0] - va[0], vb[1] - va[1], vb[2] - va[2]
        Ld = e0 * w0 + e1 * w1 + e2 * w2
        if zener:
            S = zener_tension(eps, y, oq, law, ol)[0]
            q = 0.0  # no rate in the law: its arms carry the damping
        else:
            S = kelvin_voigt_stress(eps, (Ld - (1.0 + eps) * l0d) / l0, EA, c)
            q = c / (l0 * L)  # used only where the stage finds the segment taut
        o = CHAIN_HEADER + _SEG * k
        jac[o], jac[o + 1], jac[o + 2] = e0, e1, e2
        # Kelvin-Voigt at the spool end: dS/dL = (EA - c sdot / s) / s (l0d = 0 elsewhere); positive in every stage
        # solve: the stage stiffness kx + kv / g stays > 0 for g below s / sdot (~0.2 s on the flight)
        jac[o + _S_KX] = (Ku if zener else EA - c * l0d / l0) / l0
        jac[o + _S_KV] = 0.0 if zener else c / l0
        jac[o + _S_IL0] = 1.0 / l0
        jac[o + _S_ONEP] = L / l0
        jac[o + _S_S] = S
        jac[o + _S_T] = S if S > 0.0 else 0.0
        jac[o + _S_ARMS] = 1.0 if S > 0.0 else 0.0
        jac[o + _S_ROT] = q * (w0 - Ld * e0)
        jac[o + _S_ROT + 1] = q * (w1 - Ld * e1)
        jac[o + _S_ROT + 2] = q * (w2 - Ld * e2)
        jac[oact + k] = 1.0 if S > 0.0 else 0.0  # the stage solves start from the taut set here


@njit(cache=True, inline="always")
def _inverse3(A, Ai) -> None:  # noqa: ANN001 - the inverse of a 3x3 A[0:9] (row-major, adjugate) into Ai[0:9]
    c00 = A[4] * A[8] - A[5] * A[7]
    c01 = A[5] * A[6] - A[3] * A[8]
    c02 = A[3] * A[7] - A[4] * A[6]
    det = A[0] * c00 + A[1] * c01 + A[2] * c02
    inv = 1.0 / det
    Ai[0] = c00 * inv
    Ai[1] = (A[2] * A[7] - A[1] * A[8]) * inv
    Ai[2] = (A[1] * A[5] - A[2] * A[4]) * inv
    Ai[3] = c01 * inv
    Ai[4] = (A[0] * A[8] - A[2] * A[6]) * inv
    Ai[5] = (A[2] * A[3] - A[0] * A[5]) * inv
    Ai[6] = c02 * inv
    Ai[7] = (A[1] * A[6] - A[0] * A[7]) * inv
    Ai[8] = (A[0] * A[4] - A[1] * A[3]) * inv


@njit(cache=True, inline="always")
def _segment_stiffness(g: float, jac, k: int) -> float:  # noqa: ANN001
    """sigma_k (N/m): the segment's would-be tension change per unit extension change within an implicit stage of g,
    the rate and (arms following the strain) the arms' strains eliminated: kx + kv / g - sum k_i g lambda_i /
    (l0 (1 + g lambda_i))."""
    o = CHAIN_HEADER + _SEG * k
    sig = jac[o + _S_KX] + jac[o + _S_KV] / g
    if jac[_JZENER] != 0.0 and jac[o + _S_ARMS] != 0.0:
        for i in range(int(jac[_JM])):
            gl = g * jac[_JRATE + i]
            sig -= jac[_JK + i] * gl / (1.0 + gl) * jac[o + _S_IL0]
    return sig


@njit(cache=True)
def _layout(n: int):  # noqa: ANN202 - the offsets in jac of the pivots, sigma, tau, the taut sets, rhs, the rows u
    op = CHAIN_HEADER + _SEG * (n + 1)
    osig = op + 9 * n
    otau = osig + n + 1
    oact = otau + n + 1
    ofact = oact + n + 1
    ob = ofact + n + 1
    ou = ob + 3 * n
    return op, osig, otau, oact, ofact, ob, ou


@njit(cache=True)
def _factor(g: float, jac) -> None:  # noqa: ANN001
    """The block-tridiagonal elimination, for g and the current taut set, of the beads' reduced system
    I + (g^2 / mb) sum over taut k of e_k u_k^T (coupling neighbours), u_k = sigma_k e_k + r_k (r_k the dashpot's
    rotation vector, so the blocks are rank 1 but not symmetric): each segment's u_k (0 when slack), and each bead's
    inverse pivot after the elimination of its predecessors, D'_j = I + beta (e_j u_j^T + e_{j+1} u_{j+1}^T)
    - beta^2 (u_j . D'^-1_{j-1} e_j) e_j u_j^T (beta = g^2 / m_b; bead j between segments j and j + 1). No pivoting:
    each block's nonzero eigenvalue is beta sigma_k (1 + r_k . e_k / sigma_k) = beta sigma_k (r_k is across e_k), and
    |r_k| / sigma_k ~ g |w_t| / L, the segment's turn within a stage, is small."""
    n = int(jac[_JN])
    beta = g * g / jac[_JMB]
    op, osig, _, oact, ofact, _, ou = _layout(n)
    for k in range(n + 1):
        o = CHAIN_HEADER + _SEG * k
        sig = _segment_stiffness(g, jac, k)
        jac[osig + k] = sig
        jac[ofact + k] = jac[oact + k]
        act = jac[oact + k]
        for i in range(3):
            jac[ou + 3 * k + i] = act * (sig * jac[o + i] + jac[o + _S_ROT + i])
    A = np.empty(9)
    for j in range(n):  # bead j + 1: segments j (to its predecessor) and j + 1 (to its successor)
        oa, ob = CHAIN_HEADER + _SEG * j, CHAIN_HEADER + _SEG * (j + 1)
        ua, ub = ou + 3 * j, ou + 3 * (j + 1)
        ca = beta
        if j > 0 and jac[oact + j] != 0.0:  # the predecessor's pivot, eliminated: - beta^2 (u_j . D'^-1 e_j) e_j u_j^T
            Pi = jac[op + 9 * (j - 1): op + 9 * j]
            e0, e1, e2 = jac[oa], jac[oa + 1], jac[oa + 2]
            ca -= beta * beta * (jac[ua] * (Pi[0] * e0 + Pi[1] * e1 + Pi[2] * e2)
                                 + jac[ua + 1] * (Pi[3] * e0 + Pi[4] * e1 + Pi[5] * e2)
                                 + jac[ua + 2] * (Pi[6] * e0 + Pi[7] * e1 + Pi[8] * e2))
        for r in range(3):
            for q in range(3):
                A[3 * r + q] = ((1.0 if r == q else 0.0) + ca * jac[oa + r] * jac[ua + q]
                                + beta * jac[ob + r] * jac[ub + q])
        _inverse3(A, jac[op + 9 * j: op + 9 * (j + 1)])
    jac[_JG] = g


@njit(cache=True, inline="always")
def _relative_displacement(jac, k: int, n: int, oX: int, x, dpf, dpa, beads: bool):  # noqa: ANN001, ANN202
    """dd_k = dx_b - dx_a (3 floats, m): segment k's relative displacement for the beads' increments x[oX:] (or none:
    ``beads`` false) and the attachment points' dpf, dpa."""
    d0 = d1 = d2 = 0.0
    if k > 0:
        if beads:
            ia = oX + 3 * (k - 1)
            d0, d1, d2 = -x[ia], -x[ia + 1], -x[ia + 2]
    else:
        d0, d1, d2 = -dpf[0], -dpf[1], -dpf[2]
    if k < n:
        if beads:
            ib = oX + 3 * k
            d0, d1, d2 = d0 + x[ib], d1 + x[ib + 1], d2 + x[ib + 2]
    else:
        d0, d1, d2 = d0 + dpa[0], d1 + dpa[1], d2 + dpa[2]
    return d0, d1, d2


@njit(cache=True, inline="always")
def _extension(jac, k: int, n: int, oX: int, x, dpf, dpa, ds, beads: bool = True):  # noqa: ANN001, ANN202
    """Segment k's extension change d_k = e_k . dd_k - (1 + eps) ds (m; ds at the spool end only) and its dashpot's
    tension change from turning, r_k . dd_k (N), for the beads' increments x[oX:] (``beads``) and the explicit ends'
    dpf, dpa, ds."""
    o = CHAIN_HEADER + _SEG * k
    d0, d1, d2 = _relative_displacement(jac, k, n, oX, x, dpf, dpa, beads)
    d = jac[o] * d0 + jac[o + 1] * d1 + jac[o + 2] * d2
    if k == 0:
        d -= jac[o + _S_ONEP] * ds
    return d, jac[o + _S_ROT] * d0 + jac[o + _S_ROT + 1] * d1 + jac[o + _S_ROT + 2] * d2


@njit(cache=True)
def chain_solve(g, jac, r, x, dpf, dvf, dpa, dva, ds, dsd) -> None:  # noqa: ANN001
    """The beads' rows of the implicit stage equation x = r + g f_I(y_n + x) of the chain linearised in ``jac``
    (:func:`chain_linearise`), into x (the other rows of x are the caller's): the explicit states' increments in the
    stage enter as the attachment points' displacements dpf, dpa (m) and velocity changes dvf, dva (m/s), and the
    spool-end segment's unstretched length and rate changes ds (m), dsd (m/s).

    f_I: each segment's force on its node a, [max(0, S_n + dS) - T_n] e_k, with
    dS = sigma_k d_k + r_k . dd_k - tau_k the linearised would-be tension change (dd_k = dx_b - dx_a, d_k = e_k . dd_k
    - (1 + eps) ds its extension change, ds at the spool end only; r_k the dashpot's rotation vector; the rate and
    the arms eliminated, :func:`_segment_stiffness`). For a given taut set the bead rows, with x_V = (x_X - r_X) / g,
    are the block-tridiagonal system (I + (g^2 / m_b) K(g)) x_X = r_X + g r_V + (g^2 / m_b) (the known force
    changes), O(n), one elimination per (g, taut set), cached (:func:`_factor`); the taut set is iterated to a fixed
    point (S_n + dS > 0 exactly on the taut segments; at most :data:`TAUT_SET_PASSES` passes), starting from the last
    stage's."""
    n = int(jac[_JN])
    if n == 0:
        return
    linear = g < 0.0  # the error filter: the last taut set, held, and no offsets (a linear map of r)
    g = abs(g)
    m = int(jac[_JM])
    zener = jac[_JZENER] != 0.0
    oX = int(jac[_JOX])
    oV = oX + 3 * n
    oq0, oqb = int(jac[_JOQ0]), int(jac[_JOQB])
    mb = jac[_JMB]
    beta = g * g / mb
    op, osig, otau, oact, ofact, ob, ou = _layout(n)
    none = np.zeros(3)
    if jac[_JG] != g:
        for k in range(n + 1):
            jac[osig + k] = _segment_stiffness(g, jac, k)
    # each segment's known would-be tension change -tau_k at x_X = 0: the rate's and the arms' right-hand sides and
    # the explicit ends' shifts (tau''_k below: what the taut set makes of it)
    for k in range(n + 1):
        o = CHAIN_HEADER + _SEG * k
        e0, e1, e2 = jac[o], jac[o + 1], jac[o + 2]
        kv = jac[o + _S_KV]
        shift, rot = _extension(jac, k, n, oX, none, dpf, dpa, ds, False)
        vshift = 0.0  # the known part of the extension rate
        rho = 0.0  # e . (r_X,b - r_X,a) over the beads
        if k > 0:
            ia = oX + 3 * (k - 1)
            rho -= e0 * r[ia] + e1 * r[ia + 1] + e2 * r[ia + 2]
        else:
            vshift -= e0 * dvf[0] + e1 * dvf[1] + e2 * dvf[2] + jac[o + _S_ONEP] * dsd
        if k < n:
            ib = oX + 3 * k
            rho += e0 * r[ib] + e1 * r[ib + 1] + e2 * r[ib + 2]
        else:
            vshift += e0 * dva[0] + e1 * dva[1] + e2 * dva[2]
        # the rate: e . (x_V,b - x_V,a) + vshift = (d - shift - rho) / g + vshift
        tau = kv * (shift + rho - g * vshift) / g
        if zener:  # - sum k_i x_q,i: its part known from r (the part following the strain is in sigma_k)
            oq = oq0 if k == 0 else oqb + (k - 1) * m
            for i in range(m):
                tau += jac[_JK + i] * r[oq + i] / (1.0 + g * jac[_JRATE + i])
        jac[otau + k] = tau - jac[osig + k] * shift - rot  # dS_k = (sigma_k e + r_k) . (x_X,b - x_X,a) - tau_k
    for _ in range(TAUT_SET_PASSES):
        same = jac[_JG] == g
        if same:
            for k in range(n + 1):
                if jac[ofact + k] != jac[oact + k]:
                    same = False
                    break
        if not same:
            _factor(g, jac)
        # right-hand side r_X + g r_V + beta (known force change), forward sweep. Segment k's tension change:
        # taut: (sigma_k e + r_k).(dd) - tau_k + (S_n - T_n); slack: -T_n.
        for j in range(n):
            oa, obb = CHAIN_HEADER + _SEG * j, CHAIN_HEADER + _SEG * (j + 1)
            ix, iv = oX + 3 * j, oV + 3 * j
            if linear:
                ta = jac[otau + j] if jac[oact + j] != 0.0 else 0.0
                tb = jac[otau + j + 1] if jac[oact + j + 1] != 0.0 else 0.0
            else:
                if jac[oact + j] != 0.0:
                    ta = jac[otau + j] - (jac[oa + _S_S] - jac[oa + _S_T])
                else:
                    ta = jac[oa + _S_T]
                if jac[oact + j + 1] != 0.0:
                    tb = jac[otau + j + 1] - (jac[obb + _S_S] - jac[obb + _S_T])
                else:
                    tb = jac[obb + _S_T]
            for i in range(3):
                # the force on bead j+1: -dT_j e_j (node b of segment j) + dT_{j+1} e_{j+1} (node a of j+1); its known
                # part +ta e_j - tb e_{j+1}
                jac[ob + 3 * j + i] = r[ix + i] + g * r[iv + i] + beta * (ta * jac[oa + i] - tb * jac[obb + i])
            if j > 0 and jac[oact + j] != 0.0:  # eliminate the predecessor: b'_j += beta e_j (u_j . D'^-1_{j-1} b'_{j-1})
                Pi = jac[op + 9 * (j - 1): op + 9 * j]
                pb, ua = ob + 3 * (j - 1), ou + 3 * j
                u0 = Pi[0] * jac[pb] + Pi[1] * jac[pb + 1] + Pi[2] * jac[pb + 2]
                u1 = Pi[3] * jac[pb] + Pi[4] * jac[pb + 1] + Pi[5] * jac[pb + 2]
                u2 = Pi[6] * jac[pb] + Pi[7] * jac[pb + 1] + Pi[8] * jac[pb + 2]
                w = beta * (jac[ua] * u0 + jac[ua + 1] * u1 + jac[ua + 2] * u2)
                for i in range(3):
                    jac[ob + 3 * j + i] += w * jac[oa + i]
        # back substitution: x_j = D'^-1_j (b'_j + beta e_{j+1} (u_{j+1} . x_{j+1}))
        for j in range(n - 1, -1, -1):
            obb = CHAIN_HEADER + _SEG * (j + 1)
            c0, c1, c2 = jac[ob + 3 * j], jac[ob + 3 * j + 1], jac[ob + 3 * j + 2]
            if j < n - 1 and jac[oact + j + 1] != 0.0:
                ix1, ub = oX + 3 * (j + 1), ou + 3 * (j + 1)
                w = beta * (jac[ub] * x[ix1] + jac[ub + 1] * x[ix1 + 1] + jac[ub + 2] * x[ix1 + 2])
                c0 += w * jac[obb]
                c1 += w * jac[obb + 1]
                c2 += w * jac[obb + 2]
            Pi = jac[op + 9 * j: op + 9 * (j + 1)]
            ix = oX + 3 * j
            x[ix] = Pi[0] * c0 + Pi[1] * c1 + Pi[2] * c2
            x[ix + 1] = Pi[3] * c0 + Pi[4] * c1 + Pi[5] * c2
            x[ix + 2] = Pi[6] * c0 + Pi[7] * c1 + Pi[8] * c2
        if linear:
            break
        # the taut set at this solution: the linearised would-be tension S_n + dS > 0
        changed = False
        for k in range(n + 1):
            o = CHAIN_HEADER + _SEG * k
            d, rot = _extension(jac, k, n, oX, x, none, none, 0.0)
            S = jac[o + _S_S] + jac[osig + k] * d + rot - jac[otau + k]
            taut = 1.0 if S > 0.0 else 0.0
            if taut != jac[oact + k]:
                jac[oact + k] = taut
                changed = True
        if not changed:
            break
    for j in range(n):
        for i in range(3):
            x[oV + 3 * j + i] = (x[oX + 3 * j + i] - r[oX + 3 * j + i]) / g
    if zener:  # the arms: x_q = (r_q + g lambda d / l0) / (1 + g lambda) following the strain, r_q / (1 + g lambda) not
        for k in range(n + 1):
            o = CHAIN_HEADER + _SEG * k
            oq = oq0 if k == 0 else oqb + (k - 1) * m
            d = _extension(jac, k, n, oX, x, dpf, dpa, ds)[0] if jac[o + _S_ARMS] != 0.0 else 0.0
            for i in range(m):
                gl = g * jac[_JRATE + i]
                x[oq + i] = (r[oq + i] + gl * d * jac[o + _S_IL0]) / (1.0 + gl)
