"""Assembled I(q), Gamma(q, qdot), M, K against the paper's Eqs. 2-6 (Tyc & Han 1995).

Reference: /work/shared/seeds/000_2e167b6721e2983f.txt -- Eq. 4 ([I] = [[A, -F, -E],
[-F, B, -D], [-E, -D, C]]), Eqs. 5a-5f (A..F), 6a-6c (Gamma_x..z), the kinetic and
potential energies (Eqs. 2-3), and the flexural coefficients defined after Eq. 6:

    M_jn = int phi^2 + sum m^ phi(xi_k)^2           P_jn = int xi phi + sum m^ xi_k phi(xi_k)
    K_jn = int phi   + sum m^ phi(xi_k)             R_jn = int phi''^2
    eps_jnm  = int (1 - xi^2)/2 phi_n' phi_m' + sum m^ xi_k int_0^xi_k phi_n' phi_m'
    ceps_jnm = int (1 - xi) phi_n' phi_m'       + sum m^      int_0^xi_k phi_n' phi_m'

all evaluated HERE by our own Gauss quadrature from the paper's formulas (not from
``BoomIntegrals``, which is compared with them separately). The A..F and Gamma formulas
are typed in literally (the paper writes the M-terms diagonal in n, i.e. it drops the
point-mass coupling between modes: compared with 1 mode per direction, with no point
masses, or -- marked as our extension -- with M_jn replaced by the full M_jnm).

Paper coordinates. The paper gives no figure in the text, so the direction of each
q_i was derived from Eqs. 5-6 themselves (each first-order term fixes one sign, e.g.
F = int x y dm has +rho1 l1^3 (P1 + a1 K1) q1 => q1 along +y on the +x boom):

    boom 1 (+x): q1 +y, q5 -z        boom 3 (-x): q3 -y, q7 +z
    boom 2 (+y): q2 -x, q6 +z        boom 4 (-y): q4 +x, q8 -z
    +z boom (j=3): q9 -y, q10 +x     -z boom (j=4): q11 +y, q12 -x

and the d-hat K terms of Eqs. 6a/6b fix the radial-boom plane at z = -d. Every
first-order term of 5d-5f and 6a-6c is consistent with this table EXCEPT the q12 term of
Eq. 5e (see test_paper_eq5e_q12_sign_is_inconsistent). Eq. 5c as printed also lacks the
axial-boom bending terms of C (test_paper_eq5c_lacks_axial_boom_bending_terms); ``Paper``
uses the corrected sign / completed C by default and the tests show the literal versions
differ from the code by exactly the corresponding term. The code's three_orthogonal_pairs
has t1 = z x e, t2 = +z (radial), t1 = +x, t2 = e x x (axial) and its plane at z = +d_code,
so d_code = -d_paper and several paper coordinates are negatives of code coordinates; the
signed map is built from these direction vectors by dot products with the code's t1, t2.

Tolerances: the paper's formulas and the code are both exact polynomial identities in q
for this configuration, so agreement is to rounding: 1e-12 of |I0| / |Gamma terms|.
"""

from __future__ import annotations

import numpy as np
import pytest

from oedipus_ros.dynamics import assemble, three_orthogonal_pairs
from oedipus_ros.dynamics.beam_modes import clamped_free_eigenvalues, clamped_free_shapes
from oedipus_ros.dynamics.equations import rhs_python

A_OFF = (0.18, 0.20, 0.30, 0.35)
LENGTHS = (2.5, 1.8, 1.2, 1.0)
RHO = (0.134, 0.10, 0.08, 0.09)
EIS = (57.4, 30.0, 120.0, 80.0)
TIPS = (0.054, 0.03, 0.02, 0.025)
HUB = (40.0, 42.0, 8.0)

X, Y, Z = np.eye(3)
# i -> (paper boom type j (1..4), code boom index, direction of q_i), see module docstring.
PAPER_Q = {
    1: (1, 0, +Y), 5: (1, 0, -Z),
    3: (1, 1, -Y), 7: (1, 1, +Z),
    2: (2, 2, -X), 6: (2, 2, +Z),
    4: (2, 3, +X), 8: (2, 3, -Z),
    9: (3, 4, -Y), 10: (3, 4, +X),
    11: (4, 5, +Y), 12: (4, 5, -X),
}


def _gl(n_panels=8, n_pts=24, a=0.0, b=1.0):
    x, w = np.polynomial.legendre.leggauss(n_pts)
    e = np.linspace(a, b, n_panels + 1)
    return (np.concatenate([0.5 * (h - l) * x + 0.5 * (h + l) for l, h in zip(e[:-1], e[1:])]),
            np.concatenate([0.5 * (h - l) * w for l, h in zip(e[:-1], e[1:])]))


def paper_coefficients(n, rho, l, tip):
    """The paper's flexural coefficients (tip mass at xi = 1 only), own quadrature."""
    x, w = _gl()
    phi, d1, d2 = (clamped_free_shapes(x, n, k) for k in range(3))
    mh = tip / (rho * l)
    ph1 = clamped_free_shapes([1.0], n, 0)[:, 0]
    S1 = (d1 * w) @ d1.T  # int_0^1 phi' phi' (xi_k = 1)
    return dict(
        M=(phi * w) @ phi.T + mh * np.outer(ph1, ph1),
        P=phi @ (w * x) + mh * 1.0 * ph1,
        K=phi @ w + mh * ph1,
        R=(d2 * w) @ d2.T,
        eps=(d1 * w * 0.5 * (1 - x**2)) @ d1.T + mh * 1.0 * S1,
        ceps=(d1 * w * (1 - x)) @ d1.T + mh * S1,
        Mcal=(phi * w) @ phi.T,
    )


class Paper:
    """Eqs. 5a-5f, 6a-6c typed in from the paper, for N modes per direction."""

    def __init__(self, n, d_paper=0.0, full_M=False, tips=TIPS):
        self.n, self.d = n, d_paper
        self.co = [paper_coefficients(n, RHO[j], LENGTHS[j], tips[j]) for j in range(4)]
        self.rl3 = [RHO[j] * LENGTHS[j] ** 3 for j in range(4)]
        self.ah = [A_OFF[j] / LENGTHS[j] for j in range(4)]
        self.dh = [d_paper / LENGTHS[j] for j in range(4)]
        self.full_M = full_M

    # building blocks, j = 1..4 (paper numbering)
    def Msq(self, j, a, b):  # sum_n M_jn a_n b_n (paper) or sum_nm M_jnm a_n b_m (extension)
        M = self.co[j - 1]["M"]
        return a @ (M if self.full_M else np.diag(np.diag(M))) @ b

    def PaK(self, j):
        c = self.co[j - 1]
        return c["P"] + self.ah[j - 1] * c["K"]

    def Eps(self, j):
        c = self.co[j - 1]
        return c["eps"] + self.ah[j - 1] * c["ceps"]

    def inertia_ABCDEF(self, q):
        r, M, PK, E = self.rl3, self.Msq, self.PaK, self.Eps
        fs = lambda j, *ii: sum(q[i] @ E(j) @ q[i] for i in ii)  # noqa: E731 - sum_nm (eps + a ceps) q_in q_im
        A = (r[0] * sum(M(1, q[i], q[i]) for i in (1, 3, 5, 7)) + r[1] * sum(M(2, q[i], q[i]) for i in (6, 8))
             + r[2] * M(3, q[9], q[9]) + r[3] * M(4, q[11], q[11])
             - (r[1] * fs(2, 2, 4, 6, 8) + r[2] * fs(3, 9, 10) + r[3] * fs(4, 11, 12)))
        B = (r[0] * sum(M(1, q[i], q[i]) for i in (5, 7)) + r[1] * sum(M(2, q[i], q[i]) for i in (2, 4, 6, 8))
             + r[2] * M(3, q[10], q[10]) + r[3] * M(4, q[12], q[12])
             - (r[0] * fs(1, 1, 3, 5, 7) + r[2] * fs(3, 9, 10) + r[3] * fs(4, 11, 12)))
        # Eq. 5c as printed reads (q1q1 + q3q3 + q3q3 + q5q5 + q7q7): the doubled q3 term is a
        # misprint/OCR duplicate (boom 3 would count twice); read as q1, q3, q5, q7.
        C = (r[0] * sum(M(1, q[i], q[i]) for i in (1, 3)) + r[1] * sum(M(2, q[i], q[i]) for i in (2, 4))
             - (r[0] * fs(1, 1, 3, 5, 7) + r[1] * fs(2, 2, 4, 6, 8)))
        if self.c5c_axial:
            # NOT in Eq. 5c as printed: bending of the axial booms moves their mass off the
            # z axis, C = int (x^2 + y^2) dm gains rho3 l3^3 M3 (q9^2 + q10^2) + rho4 l4^3 M4
            # (q11^2 + q12^2). The paper's own Eq. 10l/10m/10o/10p contain the matching
            # "- delta_nm w_z^2" centrifugal terms, so 5c lost them in print/OCR.
            C += r[2] * (M(3, q[9], q[9]) + M(3, q[10], q[10])) + r[3] * (M(4, q[11], q[11]) + M(4, q[12], q[12]))
        D = (-r[0] * (M(1, q[1], q[5]) + M(1, q[3], q[7])) + r[1] * PK(2) @ (q[6] + q[8])
             - r[2] * PK(3) @ q[9] - r[3] * PK(4) @ q[11])
        # Eq. 5e: last term printed "- rho4 l4^4 (P4 + a4 K4) q12"; l4^4 is read as l4^3
        # (dimensions), and its SIGN is taken from Eqs. 5f/6b/6c (see the dedicated test).
        Eel = (-r[0] * PK(1) @ (q[5] + q[7]) - r[1] * (M(2, q[2], q[6]) + M(2, q[4], q[8]))
               + r[2] * PK(3) @ q[10] + self.e5e_q12_sign * r[3] * PK(4) @ q[12])
        # Eq. 5f: "rho4 l4^4 M4n q11 q12" read with l4^3.
        F = (r[0] * PK(1) @ (q[1] + q[3]) - r[1] * PK(2) @ (q[2] + q[4])
             - r[2] * M(3, q[9], q[10]) - r[3] * M(4, q[11], q[12]))
        return A, B, C, D, Eel, F

    e5e_q12_sign = +1.0  # the printed sign is -1 (inconsistent, see tests)
    c5c_axial = True  # add the axial-boom terms missing from the printed Eq. 5c (see tests)

    def inertia(self, q, I0):
        A, B, C, D, E, F = self.inertia_ABCDEF(q)
        return I0 + np.array([[A, -F, -E], [-F, B, -D], [-E, -D, C]])

    def gamma(self, q, v):
        r, M, PK, dh = self.rl3, self.Msq, self.PaK, self.dh
        K = [self.co[j]["K"] for j in range(4)]
        gx = (r[0] * (M(1, v[1], q[5]) + M(1, v[3], q[7]) - M(1, v[5], q[1]) - M(1, v[7], q[3])
                      + dh[0] * K[0] @ (v[1] - v[3]))
              + r[1] * PK(2) @ (v[6] + v[8]) + r[2] * PK(3) @ v[9] + r[3] * PK(4) @ v[11])
        gy = (r[1] * (M(2, q[2], v[6]) + M(2, q[4], v[8]) - M(2, q[6], v[2]) - M(2, q[8], v[4])
                      + dh[1] * K[1] @ (v[2] - v[4]))
              + r[0] * PK(1) @ (v[5] + v[7]) + r[2] * PK(3) @ v[10] + r[3] * PK(4) @ v[12])
        gz = (r[0] * PK(1) @ (v[1] + v[3]) + r[1] * PK(2) @ (v[2] + v[4])
              + r[2] * M(3, q[9], v[10]) - r[2] * M(3, q[10], v[9])
              + r[3] * M(4, q[11], v[12]) - r[3] * M(4, q[12], v[11]))
        return np.array([gx, gy, gz])


def _payload(n, d_paper=0.0, tips=TIPS, loss=0.0):
    return three_orthogonal_pairs(hub_inertia=HUB, a=A_OFF, lengths=LENGTHS, densities=RHO, EIs=EIS,
                                  tip_masses=tips, d=-d_paper, n_modes=n, loss_per_cycle=loss)


def _signed_map(payload):
    """S (n_dof x 12 N): q_code = S @ q_paper (paper vector stacked as q1 modes, q2 modes, ...)."""
    n = payload.booms[0].n_modes
    S = np.zeros((payload.n_dof, 12 * n))
    for i, (j, b, u) in PAPER_Q.items():
        boom = payload.booms[b]
        ts = (np.asarray(boom.t1), np.asarray(boom.t2))
        dots = [t @ u for t in ts]
        a = int(np.argmax(np.abs(dots)))
        assert abs(abs(dots[a]) - 1) < 1e-12 and abs(dots[1 - a]) < 1e-12
        for m in range(n):
            S[b * 2 * n + a * n + m, (i - 1) * n + m] = np.sign(dots[a])
    assert np.allclose(np.abs(S).sum(axis=0), 1) and np.allclose(np.abs(S).sum(axis=1), 1)
    return S


def _as_dict(qp, n):
    return {i: qp[(i - 1) * n : i * n] for i in range(1, 13)}


def _code_I(c, q):
    return c.I0 + np.einsum("i,iab->ab", q, c.I1) + np.einsum("i,j,ijab->ab", q, q, c.I2)


def _code_gamma(c, q, v):
    return v @ c.g + np.einsum("i,j,ija->a", q, v, c.G)


def _undeformed_I(payload):
    """A0..F0 (with the hub): rho l [J(r,r) + l J(r,e) + l^2/3 J(e,e)] + m_tip J(r+le, r+le)."""
    J = lambda a, b: (a @ b) * np.eye(3) - 0.5 * (np.outer(a, b) + np.outer(b, a))  # noqa: E731
    I = np.asarray(payload.hub_inertia, float).copy()
    for b in payload.booms:
        r, e, l = np.asarray(b.root), np.asarray(b.axis), b.length
        I += b.density * l * (J(r, r) + l * J(r, e) + l * l / 3.0 * J(e, e))
        for pm in b.point_masses:
            x = r + pm.xi * l * e
            I += pm.mass * J(x, x)
    return I


CONFIGS = {
    # (n_modes, tip masses, use full M_nm in the paper formulas)
    "1mode_tips": (1, TIPS, False),
    "3modes_no_tips": (3, (0.0, 0.0, 0.0, 0.0), False),
    "3modes_tips_fullM(extension)": (3, TIPS, True),
}


@pytest.mark.parametrize("cfg", list(CONFIGS))
def test_paper_inertia_eqs_4_5_at_d0(cfg):
    """I(q) = Eq. 4 with A..F from Eqs. 5a-5f, d = 0, random q ~ 0.05 (second order matters).

    Reference: the paper's formulas (module docstring), coefficients by own quadrature,
    A0..F0 = undeformed inertia. Tolerance 1e-12 of |I0| (both sides exact polynomials).
    The paper's diagonal M_jn is exact for 1 mode and for booms without point masses; with
    tip masses and 3 modes the paper's own formula misses the mode coupling
    m^ phi_n(1) phi_m(1) (checked to be non-negligible), so there M_jnm (full) is used.
    """
    n, tips, full = CONFIGS[cfg]
    payload = _payload(n, tips=tips)
    c = assemble(payload)
    S = _signed_map(payload)
    paper = Paper(n, full_M=full, tips=tips)
    I0 = _undeformed_I(payload)
    np.testing.assert_allclose(c.I0, I0, rtol=0, atol=1e-13 * np.abs(I0).max())
    rng = np.random.default_rng(21)
    for _ in range(5):
        qp = 0.05 * rng.standard_normal(12 * n)
        Ip = paper.inertia(_as_dict(qp, n), I0)
        Ic = _code_I(c, S @ qp)
        assert np.abs(Ip - Ic).max() < 1e-12 * np.abs(I0).max(), (cfg, Ip - Ic)
        assert np.abs(Ip - I0).max() > 1e-3  # the deformation terms are really exercised
    if full:
        diag_only = Paper(n, full_M=False, tips=tips).inertia(_as_dict(qp, n), I0)
        assert np.abs(diag_only - Ic).max() > 1e-6  # paper's diagonal M misses the coupling


@pytest.mark.parametrize("cfg", list(CONFIGS))
def test_paper_gamma_eq6_at_d0(cfg):
    """Gamma(q, qdot) = Eqs. 6a-6c at d = 0 (then the d-hat terms vanish and the code's
    foreshortening term -rho l^2 ceps (r x e) q qdot is zero because r || e for every boom).
    Tolerance 1e-12 of the largest first-order term."""
    n, tips, full = CONFIGS[cfg]
    payload = _payload(n, tips=tips)
    c = assemble(payload)
    S = _signed_map(payload)
    paper = Paper(n, full_M=full, tips=tips)
    rng = np.random.default_rng(22)
    for _ in range(5):
        qp, vp = 0.05 * rng.standard_normal(12 * n), 0.05 * rng.standard_normal(12 * n)
        gp = paper.gamma(_as_dict(qp, n), _as_dict(vp, n))
        gc = _code_gamma(c, S @ qp, S @ vp)
        assert np.abs(gp - gc).max() < 1e-12 * np.abs(gp).max(), (cfg, gp - gc)


def _omitted_gamma_d(paper: Paper, q, v):
    """Second-order d-terms of Gamma absent from Eqs. 6a-6b: int p0 x d/dt(-Delta e) dm
    = -rho l^2 (r x e) sum ceps_nm q_n qdot_m with r = a e - d z (our derivation):
    Gamma_y += rho1 l1^3 d1^ ceps1 (q1 q1' + q5 q5' - q3 q3' - q7 q7'),
    Gamma_x -= rho2 l2^3 d2^ ceps2 (q2 q2' + q6 q6' - q4 q4' - q8 q8')."""
    r, dh = paper.rl3, paper.dh
    ce = [paper.co[j]["ceps"] for j in range(4)]
    f = lambda j, i: q[i] @ ce[j] @ v[i]  # noqa: E731
    gy = r[0] * dh[0] * (f(0, 1) + f(0, 5) - f(0, 3) - f(0, 7))
    gx = -r[1] * dh[1] * (f(1, 2) + f(1, 6) - f(1, 4) - f(1, 8))
    return np.array([gx, gy, 0.0])


@pytest.mark.parametrize("cfg", ["1mode_tips", "3modes_tips_fullM(extension)"])
def test_paper_gamma_dhat_terms_with_plane_offset(cfg):
    """With d = 0.15 m: the first-order part of Gamma (code g) equals Eqs. 6a-6c INCLUDING the
    d-hat K (q1' - q3'), d-hat K (q2' - q4') terms with the paper's signs (plane at z = -d).
    The second-order part equals the paper's M-terms plus the foreshortening-rate term
    -rho l^2 ceps (r x e) q qdot that Eqs. 6a/6b omit (formula in _omitted_gamma_d; it is
    physically present: test_inertia_direct verifies the code's Gamma against direct
    integration at d = 0.1). Tolerance 1e-12 relative; the d-hat terms are checked to be
    exercised (> 1 % of Gamma) and the omitted term to be nonzero."""
    n, tips, full = CONFIGS[cfg]
    d = 0.15
    payload = _payload(n, d_paper=d, tips=tips)
    c = assemble(payload)
    S = _signed_map(payload)
    paper, paper0 = Paper(n, d_paper=d, full_M=full, tips=tips), Paper(n, d_paper=0.0, full_M=full, tips=tips)
    rng = np.random.default_rng(23)
    qp, vp = 0.05 * rng.standard_normal(12 * n), 0.05 * rng.standard_normal(12 * n)
    Q, V = _as_dict(qp, n), _as_dict(vp, n)
    # First order (Gamma is linear in qdot at q = 0):
    g1p = paper.gamma(_as_dict(0 * qp, n), V)
    g1c = (S @ vp) @ c.g
    assert np.abs(g1p - g1c).max() < 1e-12 * np.abs(g1p).max(), (g1p, g1c)
    assert np.abs(g1p - paper0.gamma(_as_dict(0 * qp, n), V)).max() > 1e-2 * np.abs(g1p).max()
    # Second order:
    g2p = paper.gamma(Q, V) - g1p
    g2c = np.einsum("i,j,ija->a", S @ qp, S @ vp, c.G)
    extra = _omitted_gamma_d(paper, Q, V)
    assert np.abs(extra).max() > 1e-3 * np.abs(g2p).max()
    assert np.abs(g2p + extra - g2c).max() < 1e-12 * np.abs(g2c).max(), (g2p + extra - g2c)


def _omitted_inertia_d(paper: Paper, q):
    """Plane-offset terms of A..F absent from Eqs. 5a-5f (our derivation from
    int J(p0, u) and int J(p0, -Delta e) with p0 = a e - d z + l xi e):
    first order  A, B += 2 rho l^3 d^ K (q5 - q7) [boom pair 1] + 2 rho l^3 d^ K (q8 - q6) [pair 2]
                 D    += rho1 l1^3 d1^ K1 (q3 - q1),   E += rho2 l2^3 d2^ K2 (q2 - q4)
    second order D    += 1/2 rho2 l2^3 d2^ ceps2 (q2q2 + q6q6 - q4q4 - q8q8)
                 E    += 1/2 rho1 l1^3 d1^ ceps1 (q1q1 + q5q5 - q3q3 - q7q7)."""
    r, dh = paper.rl3, paper.dh
    K = [paper.co[j]["K"] for j in range(4)]
    ce = [paper.co[j]["ceps"] for j in range(4)]
    s = lambda j, i: q[i] @ ce[j] @ q[i]  # noqa: E731
    AB = 2 * r[0] * dh[0] * K[0] @ (q[5] - q[7]) + 2 * r[1] * dh[1] * K[1] @ (q[8] - q[6])
    D = r[0] * dh[0] * K[0] @ (q[3] - q[1]) + 0.5 * r[1] * dh[1] * (s(1, 2) + s(1, 6) - s(1, 4) - s(1, 8))
    E = r[1] * dh[1] * K[1] @ (q[2] - q[4]) + 0.5 * r[0] * dh[0] * (s(0, 1) + s(0, 5) - s(0, 3) - s(0, 7))
    return np.array([[AB, 0, -E], [0, AB, -D], [-E, -D, 0.0]])


def test_paper_inertia_with_plane_offset_omits_d_terms():
    """Eqs. 5a-5f contain no d at all, but an offset radial plane does change I(q) at first
    and second order. With d = 0.15 m the code's I(q) (verified against direct integration
    in test_inertia_direct at d = 0.1) equals the paper's 5a-5f PLUS the terms listed in
    _omitted_inertia_d (our derivation), to 1e-12 of |I0|; those terms are checked to be
    non-negligible (> 1e-3 of the paper's deformation terms). A0..F0 are the undeformed
    values at that d (D0 = E0 = 0 by the pair symmetry)."""
    n, d = 1, 0.15
    payload = _payload(n, d_paper=d)
    c = assemble(payload)
    S = _signed_map(payload)
    paper = Paper(n, d_paper=d)
    I0 = _undeformed_I(payload)
    np.testing.assert_allclose(c.I0, I0, rtol=0, atol=1e-13 * np.abs(I0).max())
    assert abs(I0[0, 2]) < 1e-14 and abs(I0[1, 2]) < 1e-14
    rng = np.random.default_rng(24)
    for _ in range(3):
        qp = 0.05 * rng.standard_normal(12 * n)
        Q = _as_dict(qp, n)
        Ip, Ic = paper.inertia(Q, I0), _code_I(c, S @ qp)
        extra = _omitted_inertia_d(paper, Q)
        assert np.abs(extra).max() > 1e-3 * np.abs(Ip - I0).max()
        assert np.abs(Ip + extra - Ic).max() < 1e-12 * np.abs(I0).max(), (Ip + extra - Ic)


def test_paper_eq5c_lacks_axial_boom_bending_terms():
    """Eq. 5c as printed, C = C0 + sum [rho1 l1^3 M1n (q1^2 + q3^2) + rho2 l2^3 M2n (q2^2 + q4^2)]
    - (foreshortening), has no term in q9..q12, yet an axial boom deflected sideways by
    l phi q moves mass off the spin axis: C must contain rho3 l3^3 M3n (q9^2 + q10^2) +
    rho4 l4^3 M4n (q11^2 + q12^2). The paper's Eq. 10l (q9) does carry the resulting
    "- delta_nm w_z^2 q9" term, so the omission is in 5c only (print/OCR). Checked: with the
    literal 5c the code's I_zz differs by exactly these terms (1e-12 of |I0|), and everything
    else agrees; the code (and test_inertia_direct's direct integration) keeps them."""
    n = 1
    payload = _payload(n)
    c = assemble(payload)
    S = _signed_map(payload)
    literal = Paper(n)
    literal.c5c_axial = False
    I0 = _undeformed_I(payload)
    rng = np.random.default_rng(26)
    qp = 0.05 * rng.standard_normal(12 * n)
    Q = _as_dict(qp, n)
    co3, co4 = literal.co[2]["M"][0, 0], literal.co[3]["M"][0, 0]
    missing = (literal.rl3[2] * co3 * (Q[9][0] ** 2 + Q[10][0] ** 2)
               + literal.rl3[3] * co4 * (Q[11][0] ** 2 + Q[12][0] ** 2))
    diff = _code_I(c, S @ qp) - literal.inertia(Q, I0)
    expect = np.zeros((3, 3))
    expect[2, 2] = missing
    assert missing > 1e-4
    np.testing.assert_allclose(diff, expect, rtol=0, atol=1e-12 * np.abs(I0).max())


def test_paper_eq5e_q12_sign_is_inconsistent():
    """Eq. 5e prints the -z boom term as "- rho4 l4^4 (P4 + a4 K4) q12"; with the q11, q12
    directions fixed by Eqs. 5d, 5f, 6a, 6b, 6c (q11 +y, q12 -x) the correct term is
    "+ rho4 l4^3 (P4 + a4 K4) q12". Convention-free argument checked on the code (which
    matches direct integration): for ANY in-plane deflection direction of an axial boom,
    the coefficient of q in E (= -I_xz) and of qdot in Gamma_y have the SAME sign (both are
    int x z dm-type moments of the x-deflection), while the paper prints E: -, Gamma_y: + for
    q12 (and +, + for q10 on the +z boom). The literal sign fails against the code."""
    n = 1
    payload = _payload(n)
    c = assemble(payload)
    for lab_idx, lab in enumerate(c.labels):
        if lab.boom in ("z+", "z-") and lab.direction == 1:  # code t1 = +x deflection
            E_coef = -c.I1[lab_idx][0, 2]
            Gy_coef = c.g[lab_idx][1]
            assert E_coef * Gy_coef > 0 and abs(E_coef - Gy_coef) < 1e-14 * abs(Gy_coef)
    S = _signed_map(payload)
    literal = Paper(n)
    literal.e5e_q12_sign = -1.0
    qp = np.zeros(12 * n)
    qp[11] = 0.05  # q12 only
    I0 = _undeformed_I(payload)
    diff = literal.inertia(_as_dict(qp, n), I0) - _code_I(c, S @ qp)
    assert abs(diff[0, 2]) > 1e-3  # the printed sign disagrees
    assert abs(Paper(n).inertia(_as_dict(qp, n), I0)[0, 2] - _code_I(c, S @ qp)[0, 2]) < 1e-14


@pytest.mark.parametrize("n", [1, 3])
def test_paper_kinetic_and_potential_energy_eqs_2_3(n):
    """Eq. 2 modal kinetic term 1/2 sum rho_j l_j^3 M_jn qdot^2 and Eq. 3
    V = 1/2 sum rho_j l_j^3 EI^_j R_jn q^2 (EI^ = EI / (rho l^4)), i.e. code M = rho l^3 M_jnm
    (diagonal = M_jn; off-diagonal = point-mass coupling, which the paper's diagonal form
    omits) and code K = (EI / l) R. Also R_jn = lam_n^4 and script M_jn = 1 (orthonormal
    shapes). Tolerance 1e-12 relative."""
    payload = _payload(n)
    c = assemble(payload)
    S = _signed_map(payload)
    paper = Paper(n)
    lam = clamped_free_eigenvalues(n)
    Mp = np.zeros((12 * n, 12 * n))
    Kp = np.zeros((12 * n, 12 * n))
    for i, (j, _, _) in PAPER_Q.items():
        sl = slice((i - 1) * n, i * n)
        co = paper.co[j - 1]
        Mp[sl, sl] = paper.rl3[j - 1] * co["M"]
        Kp[sl, sl] = paper.rl3[j - 1] * EIS[j - 1] / (RHO[j - 1] * LENGTHS[j - 1] ** 4) * co["R"]
        np.testing.assert_allclose(co["R"], np.diag(lam**4), rtol=0, atol=1e-12 * lam[-1] ** 4)
        np.testing.assert_allclose(co["Mcal"], np.eye(n), rtol=0, atol=1e-13)
    np.testing.assert_allclose(S.T @ c.M @ S, Mp, rtol=0, atol=1e-12 * np.abs(Mp).max())
    np.testing.assert_allclose(S.T @ c.K @ S, Kp, rtol=0, atol=1e-12 * np.abs(Kp).max())


def test_boom_integrals_match_paper_coefficients():
    """``BoomIntegrals`` (K, P, M, R, eps, eps_c, Mcal) against the paper's definitions, own
    quadrature, 5 modes, for the four boom types and for a boom with a mid-span point mass
    (general xi_k: the paper's sum over k with int_0^xi_k). Tolerance 1e-12 of each array."""
    from oedipus_ros.dynamics.boom import Boom, PointMass

    n = 5
    for j, b in enumerate(_payload(n).booms[::2] + (_payload(n).booms[5],)):
        ref = paper_coefficients(n, RHO[j], LENGTHS[j], TIPS[j])
        ig = b.integrals
        for key, val in (("K", ig.K), ("P", ig.P), ("M", ig.M), ("R", ig.R), ("eps", ig.eps),
                         ("ceps", ig.eps_c), ("Mcal", ig.Mcal)):
            assert np.abs(val - ref[key]).max() < 1e-12 * np.abs(ref[key]).max(), (j, key)
    # Mid-span point mass at xi = 0.4 plus a tip mass: paper sums, int_0^xi_k by own rule.
    rho, l, pms = 0.2, 1.5, ((0.07, 0.4), (0.03, 1.0))
    b = Boom(name="mid", root=(0.1, 0, 0), axis=(1, 0, 0), t1=(0, 1, 0), length=l, density=rho,
             EI=10.0, point_masses=tuple(PointMass(m, x) for m, x in pms), n_modes=n)
    x, w = _gl()
    phi, d1 = clamped_free_shapes(x, n, 0), clamped_free_shapes(x, n, 1)
    M, P, K = (phi * w) @ phi.T, phi @ (w * x), phi @ w
    eps, ceps = (d1 * w * 0.5 * (1 - x**2)) @ d1.T, (d1 * w * (1 - x)) @ d1.T
    for m, xk in pms:
        mh = m / (rho * l)
        xs, ws = _gl(8, 24, 0.0, xk)
        dk = clamped_free_shapes(xs, n, 1)
        Sk = (dk * ws) @ dk.T
        pk = clamped_free_shapes([xk], n, 0)[:, 0]
        M, P, K = M + mh * np.outer(pk, pk), P + mh * xk * pk, K + mh * pk
        eps, ceps = eps + mh * xk * Sk, ceps + mh * Sk
    ig = b.integrals
    for val, ref in ((ig.M, M), (ig.P, P), (ig.K, K), (ig.eps, eps), (ig.eps_c, ceps)):
        assert np.abs(val - ref).max() < 1e-12 * np.abs(ref).max()


def _eq10_state(d_paper):
    """Code accelerations at a random state (1 mode, no damping), in paper coordinates."""
    n = 1
    payload = _payload(n, d_paper=d_paper)
    c = assemble(payload)
    S = _signed_map(payload)
    rng = np.random.default_rng(25)
    quat = np.array([0.1, -0.2, 0.3, 0.9])
    quat /= np.linalg.norm(quat)
    w = np.array([0.6, -0.4, 4.4])
    qc = S @ (1e-3 * rng.standard_normal(12))
    vc = S @ (1e-2 * rng.standard_normal(12))
    y = np.concatenate([quat, w, qc, vc])
    dy = rhs_python(0.0, y, c.I0, c.I1, c.I2, c.g, c.G, c.M, c.K, c.D, np.zeros(4), np.zeros(3))
    q, v, a = ({i: x[0] for i, x in _as_dict(S.T @ z, n).items()} for z in (qc, vc, dy[7 + c.n :]))
    return Paper(n, d_paper=d_paper), w, dy[4:7], q, v, a


def _eq10_terms(paper, w, wd, q, v, a):
    """The legible modal equations of Eq. 10, typed in (1 mode, eta = 0), as lists of terms.

    10d (q1), 10f (q3), 10g (q4), 10k (q8), 10l (q9), 10m (q10), 10p (q12). OCR readings:
    in 10f/10g "a^ K/M w'" is d^ (as Gamma_x, Gamma_y require), "kappa" is K, in 10k
    "w_z w_z" is w_x w_z. 10e, 10h-10j, 10n, 10o are too garbled to type in."""
    wx, wy, wz = w
    co = paper.co
    M = [co[j]["M"][0, 0] for j in range(4)]
    pk = [paper.PaK(j + 1)[0] / M[j] for j in range(4)]
    fe = [paper.Eps(j + 1)[0, 0] / M[j] for j in range(4)]
    st = [EIS[j] / (RHO[j] * LENGTHS[j] ** 4) * co[j]["R"][0, 0] / M[j] for j in range(4)]
    dk = [paper.dh[j] * co[j]["K"][0] / M[j] for j in range(4)]
    return {
        "10d": [a[1], (st[0] - wx**2 + fe[0] * wy**2 + (fe[0] - 1) * wz**2) * q[1], 2 * wx * v[5],
                (wd[0] - wy * wz) * q[5], pk[0] * (wd[2] + wx * wy), dk[0] * wd[0]],
        "10f": [a[3], (st[0] - wx**2 + fe[0] * wy**2 + (fe[0] - 1) * wz**2) * q[3], 2 * wx * v[7],
                (wd[0] - wy * wz) * q[7], pk[0] * (wd[2] + wx * wy), -dk[0] * wd[0]],
        "10g": [a[4], (st[1] + fe[1] * wx**2 - wy**2 + (fe[1] - 1) * wz**2) * q[4], -2 * wy * v[8],
                -(wd[1] + wx * wz) * q[8], pk[1] * (wd[2] - wx * wy), -dk[1] * wd[1]],
        "10k": [a[8], (st[1] + (fe[1] - 1) * wx**2 - wy**2 + fe[1] * wz**2) * q[8], 2 * wy * v[4],
                (wd[1] - wx * wz) * q[4], pk[1] * (wd[0] + wy * wz)],
        "10l": [a[9], (st[2] + (fe[2] - 1) * wx**2 + fe[2] * wy**2 - wz**2) * q[9], -2 * wz * v[10],
                -(wd[2] + wx * wy) * q[10], pk[2] * (wd[0] - wy * wz)],
        "10m": [a[10], (st[2] + fe[2] * wx**2 + (fe[2] - 1) * wy**2 - wz**2) * q[10], 2 * wz * v[9],
                (wd[2] - wx * wy) * q[9], pk[2] * (wd[1] + wx * wz)],
        "10p": [a[12], (st[3] + fe[3] * wx**2 + (fe[3] - 1) * wy**2 - wz**2) * q[12], 2 * wz * v[11],
                (wd[2] - wx * wy) * q[11], pk[3] * (wd[1] + wx * wz)],
    }


def test_paper_eq10_legible_modal_equations_at_d0():
    """The code's accelerations satisfy the paper's legible modal equations (10d, 10f, 10g,
    10k, 10l, 10m, 10p; see _eq10_terms), e.g. 10d:

        q1'' + [EI^ R/M - wx^2 + (eps + a^ ceps)/M wy^2 + ((eps + a^ ceps)/M - 1) wz^2] q1
             + 2 wx q5' + (wx' - wy wz) q5 + (P + a^ K)/M (wz' + wx wy) + d^ K/M wx' = 0.

    Reference: the paper, with the code's (wdot, qddot) from rhs_python plugged in; d = 0,
    1 mode per direction, no damping. Tolerance 1e-10 of the largest term of each equation.
    10l carries "- delta w_z^2 q9", i.e. the axial-boom term missing from the printed 5c, and
    10p carries "+ (P4 + a4 K4)/M4 (w_y' + w_x w_z)", i.e. the sign of q12 in E that the printed
    5e contradicts -- Eq. 10 agrees with the code on both."""
    for name, terms in _eq10_terms(*_eq10_state(0.0)).items():
        scale = max(abs(t) for t in terms)
        assert abs(sum(terms)) < 1e-10 * scale, (name, sum(terms), scale)


def test_paper_eq10d_10f_with_plane_offset_omit_centrifugal_d_terms():
    """At d = 0.15 m the residual of Eqs. 10d/10f with the code's accelerations equals the terms
    the paper leaves out (our derivation, consistent with _omitted_inertia_d/_omitted_gamma_d):
    -/+ d^ K/M w_y w_z (the centrifugal partner of the paper's d^ K/M w_x': physically
    d^ K/M (w_x' - w_y w_z)) and +/- d^ ceps/M (w_y' + w_x w_z) q1 (resp. q3). Tolerance 1e-10
    of the largest term; the omitted terms are checked to be > 1e-4 of it."""
    paper, w, wd, q, v, a = _eq10_state(0.15)
    terms = _eq10_terms(paper, w, wd, q, v, a)
    wx, wy, wz = w
    co = paper.co[0]
    M1, K1, ce, dh = co["M"][0, 0], co["K"][0], co["ceps"][0, 0], paper.dh[0]
    for name, i, sgn in (("10d", 1, 1.0), ("10f", 3, -1.0)):
        omitted = -sgn * dh * K1 / M1 * wy * wz + sgn * dh * ce / M1 * (wd[1] + wx * wz) * q[i]
        scale = max(abs(t) for t in terms[name])
        assert abs(omitted) > 1e-4 * scale
        assert abs(sum(terms[name]) + omitted) < 1e-10 * scale, (name, sum(terms[name]), omitted)
