"""Assembled I(q), Gamma(q, qdot) and M against DIRECT integration of the deformed booms.

Reference: the model of SPEC section 2, evaluated by brute force. For each boom the
deformed body-frame position of every mass element is built explicitly,

    p(xi) = r + (l xi - Delta(xi)) e + l sum_n phi_n(xi) (q_n1 t1 + q_n2 t2),
    Delta(xi) = (l/2) int_0^xi |sum_n phi_n'(z) q_n|^2 dz,

with Delta obtained by a nested Gauss-Legendre quadrature of the slope squared at
every outer node and at every point mass (nothing of ``BoomIntegrals`` is used),
and then

    I_direct(q)  = I_hub + int (|p|^2 1 - p p^T) dm,
    Gamma_direct = int p x pdot dm,      KE_qq = 1/2 int |pdot|^2 dm,

with dm the distributed density plus the point masses. Only the mode shapes come
from the package (``clamped_free_shapes``); they are checked independently at the top
of this file (boundary conditions, ODE, derivative relations, orthonormality, an
independently written formula).

Because p is exactly quadratic in q, I_direct(s q) is a polynomial of degree 4 in s
and Gamma_direct(s q, s qdot) one of degree 3: the code's second-order truncation
must differ from them by O(s^3) (checked by the ratio err(s)/err(s/2) ~ 8 and by
err(1e-4)/err(1e-3) ~ 1e-3), and the Taylor coefficients of order 1 and 2 in s,
extracted EXACTLY by the 5-point stencils (exact for polynomials of degree <= 4),
must equal the code's I1.q and q.I2.q (and g, G, M) to rounding.
"""

from __future__ import annotations

import numpy as np
import pytest

from oedipus_ros.dynamics import assemble, oedipus_aft, oedipus_forward, three_orthogonal_pairs
from oedipus_ros.dynamics.beam_modes import clamped_free_eigenvalues, clamped_free_shapes
from oedipus_ros.dynamics.boom import Boom, PointMass
from oedipus_ros.dynamics.payload import Payload

# ----------------------------------------------------------------------------------
# Mode shapes: independent checks of the cancellation-free formula (20 modes).
# ----------------------------------------------------------------------------------

N20 = 20


def _composite_gl(n_panels: int, n_pts: int, a: float = 0.0, b: float = 1.0):
    x, w = np.polynomial.legendre.leggauss(n_pts)
    edges = np.linspace(a, b, n_panels + 1)
    xs = [0.5 * (hi - lo) * x + 0.5 * (hi + lo) for lo, hi in zip(edges[:-1], edges[1:])]
    ws = [0.5 * (hi - lo) * w for lo, hi in zip(edges[:-1], edges[1:])]
    return np.concatenate(xs), np.concatenate(ws)


def test_eigenvalues_solve_characteristic_equation_and_match_literature():
    """lam_n roots of 1 + cos(lam) cosh(lam) = 0.

    Reference: the characteristic equation itself, in the form cos(lam) + sech(lam) = 0
    (|f'| ~ 1, so the residual is the root's error: tolerance 16 ulp of lam, ~1e-14, the
    brentq tolerance xtol + rtol lam used by the code); the literature values
    1.87510407, 4.69409113, 7.85475744, 10.99554073, 14.13716839 (Blevins, 9 digits:
    tolerance 5e-9); the asymptote (2n-1) pi / 2 with the known correction
    ~ (-1)^(n+1) 2 e^{-lam} (tolerance 1e-12 for n >= 6), one root per interval.
    """
    lam = clamped_free_eigenvalues(N20)
    assert np.all(np.abs(np.cos(lam) + 1.0 / np.cosh(lam)) <= 16 * np.spacing(lam))
    ref = np.array([1.87510407, 4.69409113, 7.85475744, 10.99554073, 14.13716839])
    np.testing.assert_allclose(lam[:5], ref, rtol=0, atol=5e-9)
    n = np.arange(1, N20 + 1)
    asym = (2 * n - 1) * np.pi / 2
    # cos(lam) = -sech(lam) => lam - (2n-1)pi/2 ~ (-1)^(n+1) * 2 e^{-lam} (first order).
    corr = (-1.0) ** (n + 1) * 2.0 * np.exp(-asym)
    np.testing.assert_allclose(lam[5:], (asym + corr)[5:], rtol=0, atol=1e-12)
    assert np.all(((n - 1) * np.pi < lam) & (lam < n * np.pi))  # one root per ((n-1) pi, n pi)


def test_mode_shapes_boundary_conditions_20_modes():
    """Clamped-free BCs phi(0) = phi'(0) = 0, phi''(1) = phi'''(1) = 0, phi(1) = 2 (-1)^(n+1).

    Reference: the boundary conditions of a cantilever, exactly zero. Tolerance 1e-8
    relative to the natural scale lam^k of the k-th derivative (the function values are
    O(1), so a cancelling formula would be off by e^lam * 1e-16 ~ 1e11 for mode 20).
    """
    lam = clamped_free_eigenvalues(N20)
    for k in range(4):
        at0 = clamped_free_shapes([0.0], N20, k)[:, 0] / lam**k
        at1 = clamped_free_shapes([1.0], N20, k)[:, 0] / lam**k
        if k < 2:
            assert np.abs(at0).max() < 1e-8, (k, at0)
        else:
            assert np.abs(at1).max() < 1e-8, (k, at1)
    tip = clamped_free_shapes([1.0], N20, 0)[:, 0]
    np.testing.assert_allclose(tip, 2.0 * (-1.0) ** np.arange(N20), rtol=0, atol=1e-10)


def test_mode_shapes_ode_and_derivative_relations_by_finite_differences():
    """d/dxi phi^(k) = phi^(k+1) (k = 0..2) and d/dxi phi''' = lam^4 phi, 20 modes.

    Reference: Euler-Bernoulli ODE phi'''' = lam^4 phi and the definition of a
    derivative. 4th-order central differences with step h = 0.01 / lam_n (truncation
    ~ (lam h)^4 / 30 = 3e-10, rounding ~ 1e-16 / (lam h) = 1e-14). Tolerance 1e-8 of
    lam^(k+1) max|phi| (the scale of the derivative being checked).
    """
    lam = clamped_free_eigenvalues(N20)
    x = np.linspace(0.02, 0.98, 49)
    for n in range(N20):
        h = 0.01 / lam[n]

        def f(xx, k):
            return clamped_free_shapes(xx, N20, k)[n]

        for k in range(4):
            fd = (-f(x + 2 * h, k) + 8 * f(x + h, k) - 8 * f(x - h, k) + f(x - 2 * h, k)) / (12 * h)
            exact = f(x, k + 1) if k < 3 else lam[n] ** 4 * f(x, 0)
            scale = lam[n] ** (k + 1) * 2.0
            assert np.abs(fd - exact).max() < 1e-8 * scale, (n + 1, k)


def test_mode_shapes_orthonormal_and_curvature_orthogonal_20_modes():
    """int phi_n phi_m = delta_nm (1e-12) and int phi_n'' phi_m'' = lam_n^4 delta_nm (1e-12 rel).

    Reference: orthogonality of the cantilever eigenfunctions with the normalisation of
    beam_modes' docstring. Own composite Gauss-Legendre rule (40 panels x 40 points, exact
    to rounding for these entire functions with lam <= 62). The curvature identity follows
    from integrating by parts twice with the clamped-free BCs.
    """
    x, w = _composite_gl(40, 40)
    lam = clamped_free_eigenvalues(N20)
    phi = clamped_free_shapes(x, N20, 0)
    d2 = clamped_free_shapes(x, N20, 2)
    gram = (phi * w) @ phi.T
    assert np.abs(gram - np.eye(N20)).max() < 1e-12
    curv = (d2 * w) @ d2.T / np.sqrt(np.outer(lam**4, lam**4))
    assert np.abs(curv - np.eye(N20)).max() < 1e-12


def _shapes_independent(x: np.ndarray, n: int) -> np.ndarray:
    """phi_n written differently: hyperbolic part = e^{-x} + (1 - sigma) sinh x, with
    1 - sigma = (e^{-lam} + cos lam + sin lam) / (cosh lam + cos lam) and
    sinh(x) / cosh(lam) evaluated as (e^{x-lam} - e^{-x-lam}) / (1 + e^{-2 lam}).
    Eigenvalues found here by bisection on cos + sech (independent root finder)."""
    lams = []
    for k in range(1, n + 1):
        lo, hi = max((k - 1) * np.pi, 1e-9), k * np.pi
        f = lambda t: np.cos(t) + 1.0 / np.cosh(t)  # noqa: E731
        for _ in range(200):
            mid = 0.5 * (lo + hi)
            if np.sign(f(mid)) == np.sign(f(lo)):
                lo = mid
            else:
                hi = mid
        lams.append(0.5 * (lo + hi))
    lam = np.array(lams)[:, None]
    X = lam * x[None, :]
    em = np.exp(-lam)
    one_minus_sigma_cosh = (em + np.cos(lam) + np.sin(lam)) / (1.0 + 2.0 * np.cos(lam) * em / (1.0 + em**2))
    sinh_over_cosh = (np.exp(X - lam) - np.exp(-X - lam)) / (1.0 + em**2)
    hyper = np.exp(-X) + one_minus_sigma_cosh * sinh_over_cosh
    sigma = 1.0 - (em + np.cos(lam) + np.sin(lam)) / (np.cosh(lam) + np.cos(lam))
    return hyper - np.cos(X) + sigma * np.sin(X)


def test_mode_shapes_match_independent_formulas():
    """Shapes against (a) the textbook form cosh - cos - sigma (sinh - sin) for modes 1..4,
    where float64 cancellation costs only e^lam * 1e-16 <~ 1e-11 (tolerance 1e-10), and (b) an
    independently rearranged cancellation-free form (own root finder) for all 20 modes
    (tolerance 1e-11 absolute on values of size <= 2)."""
    x = np.linspace(0.0, 1.0, 201)
    lam = clamped_free_eigenvalues(4)[:, None]
    X = lam * x
    sig = (np.sinh(lam) - np.sin(lam)) / (np.cosh(lam) + np.cos(lam))
    naive = np.cosh(X) - np.cos(X) - sig * (np.sinh(X) - np.sin(X))
    np.testing.assert_allclose(clamped_free_shapes(x, 4), naive, rtol=0, atol=1e-10)
    np.testing.assert_allclose(clamped_free_shapes(x, N20), _shapes_independent(x, N20), rtol=0, atol=1e-11)


# ----------------------------------------------------------------------------------
# Direct integration of the deformed mass distribution.
# ----------------------------------------------------------------------------------

_OUT = _composite_gl(8, 24)  # outer rule on [0, 1] (mass integral)
_IN = _composite_gl(8, 24)  # inner rule on [0, 1], rescaled to [0, xi] for Delta(xi)


class _DirectBoom:
    """Mass points of one boom and the slope-squared kernel at each of them."""

    def __init__(self, boom: Boom, out=_OUT, inn=_IN):
        n = boom.n_modes
        xo, wo = out
        xi = np.concatenate([xo, [pm.xi for pm in boom.point_masses]])
        mass = np.concatenate([boom.density * boom.length * wo, [pm.mass for pm in boom.point_masses]])
        self.n, self.l = n, boom.length
        self.r, self.e = np.asarray(boom.root, float), np.asarray(boom.axis, float)
        self.t = np.array([boom.t1, boom.t2], dtype=float)
        self.xi, self.mass = xi, mass
        self.phi = clamped_free_shapes(xi, n, 0)  # (n, N)
        # S[k, a, b] = int_0^{xi_k} phi_a' phi_b' dz, by an inner rule on [0, xi_k].
        xin, win = inn
        z = xi[:, None] * xin[None, :]
        d1 = clamped_free_shapes(z.ravel(), n, 1).reshape(n, len(xi), len(xin))
        self.S = np.einsum("akj,bkj,j->kab", d1, d1, win) * xi[:, None, None]

    def points(self, qb: np.ndarray, vb: np.ndarray):
        """Positions and velocities (N, 3) for the boom's 2n coordinates (t1 block, t2 block)."""
        n, l = self.n, self.l
        q = qb.reshape(2, n)
        v = vb.reshape(2, n)
        delta = 0.5 * l * sum(np.einsum("kab,a,b->k", self.S, q[i], q[i]) for i in range(2))
        ddot = l * sum(np.einsum("kab,a,b->k", self.S, q[i], v[i]) for i in range(2))
        u = l * (self.phi.T @ q.T) @ self.t  # (N, 3)
        udot = l * (self.phi.T @ v.T) @ self.t
        p = self.r + (l * self.xi - delta)[:, None] * self.e + u
        pdot = -ddot[:, None] * self.e + udot
        return p, pdot


class _Direct:
    def __init__(self, payload: Payload, **kw):
        self.hub = np.asarray(payload.hub_inertia, float)
        self.booms = [_DirectBoom(b, **kw) for b in payload.booms]
        self.sizes = [2 * b.n_modes for b in payload.booms]

    def _split(self, x):
        out, s = [], 0
        for m in self.sizes:
            out.append(x[s : s + m])
            s += m
        return out

    def all_points(self, q, v):
        ps, pds, ms = [], [], []
        for db, qb, vb in zip(self.booms, self._split(q), self._split(v)):
            p, pd = db.points(qb, vb)
            ps.append(p), pds.append(pd), ms.append(db.mass)
        return np.concatenate(ps), np.concatenate(pds), np.concatenate(ms)

    def inertia(self, q):
        p, _, m = self.all_points(q, np.zeros_like(q))
        return self.hub + np.einsum("k,k->", m, np.einsum("ki,ki->k", p, p)) * np.eye(3) - np.einsum("k,ki,kj->ij", m, p, p)

    def gamma(self, q, v):
        p, pd, m = self.all_points(q, v)
        return np.einsum("k,ki->i", m, np.cross(p, pd))

    def ke_qq(self, q, v):
        _, pd, m = self.all_points(q, v)
        return 0.5 * np.einsum("k,ki,ki->", m, pd, pd)


def _oblique_payload() -> Payload:
    """Two booms with oblique roots/axes, explicit t2 (one left-handed), a mid-span mass."""
    e1 = np.array([1.0, 2.0, -0.5])
    e1 /= np.linalg.norm(e1)
    t11 = np.cross(e1, [0.3, -0.2, 1.0])
    t11 /= np.linalg.norm(t11)
    b1 = Boom(
        name="oblique", root=(0.12, -0.2, 0.3), axis=tuple(e1), t1=tuple(t11), length=1.7,
        density=0.2, EI=40.0, point_masses=(PointMass(0.08, 0.5), PointMass(0.03, 1.0)), n_modes=4,
    )
    e2 = np.array([-0.3, 0.1, -1.0])
    e2 /= np.linalg.norm(e2)
    t12 = np.cross(e2, [1.0, 0.0, 0.0])
    t12 /= np.linalg.norm(t12)
    b2 = Boom(
        name="second", root=(-0.1, 0.05, -0.25), axis=tuple(e2), t1=tuple(t12),
        t2=tuple(np.cross(t12, e2)),  # left-handed (t1, t2) on purpose
        length=1.1, density=0.15, EI=25.0, point_masses=(PointMass(0.05, 0.3),), n_modes=3,
    )
    hub = np.array([[20.0, 0.4, -0.3], [0.4, 22.0, 0.2], [-0.3, 0.2, 6.0]])
    return Payload(name="oblique", hub_inertia=tuple(map(tuple, hub)), booms=(b1, b2))


PAYLOADS = {
    "aft": lambda: oedipus_aft(),
    "forward": lambda: oedipus_forward(),
    "three_pairs_d0.1": lambda: three_orthogonal_pairs(d=0.1),
    "oblique_midspan": _oblique_payload,
}


@pytest.fixture(scope="module", params=list(PAYLOADS))
def case(request):
    payload = PAYLOADS[request.param]()
    c = assemble(payload)
    return request.param, payload, c, _Direct(payload)


def _code_I(c, q):
    return c.I0 + np.einsum("i,iab->ab", q, c.I1) + np.einsum("i,j,ijab->ab", q, q, c.I2)


def _code_gamma(c, q, v):
    return v @ c.g + np.einsum("i,j,ija->a", q, v, c.G)


def _taylor12(f):
    """Exact s^1 and s^2 coefficients of a polynomial f(s) of degree <= 4 (5-point stencils)."""
    fm2, fm1, f0, f1, f2 = (f(s) for s in (-2.0, -1.0, 0.0, 1.0, 2.0))
    a1 = (8.0 * (f1 - fm1) - (f2 - fm2)) / 12.0
    a2 = (-f2 + 16.0 * f1 - 30.0 * f0 + 16.0 * fm1 - fm2) / 24.0
    return a1, a2


def test_direct_quadrature_is_converged(case):
    """Own-quadrature self-check: the direct I and Gamma at |q| ~ 0.03 with 8x24 outer/inner
    Gauss points agree with a 16x32 rule to 1e-13 relative (so quadrature is not what the
    comparisons below measure)."""
    name, payload, c, direct = case
    fine = _Direct(payload, out=_composite_gl(16, 32), inn=_composite_gl(16, 32))
    rng = np.random.default_rng(7)
    q, v = 0.03 * rng.standard_normal(c.n), 0.03 * rng.standard_normal(c.n)
    I_a, I_b = direct.inertia(q), fine.inertia(q)
    assert np.abs(I_a - I_b).max() < 1e-13 * np.abs(I_b).max()
    g_a, g_b = direct.gamma(q, v), fine.gamma(q, v)
    assert np.abs(g_a - g_b).max() < 1e-13 * np.abs(g_b).max()


def test_undeformed_inertia_I0_matches_direct(case):
    """I0 (hub + undeformed booms, code) = direct quadrature of int(|p0|^2 1 - p0 p0^T) dm + hub.
    Tolerance 1e-10 relative (both exact to rounding; the integrand is a polynomial in xi)."""
    name, payload, c, direct = case
    I_dir = direct.inertia(np.zeros(c.n))
    assert np.abs(c.I0 - I_dir).max() < 1e-10 * np.abs(I_dir).max()
    np.testing.assert_allclose(payload.undeformed_inertia, I_dir, rtol=0, atol=1e-10 * np.abs(I_dir).max())


def test_inertia_second_order_exact_coefficients(case):
    """Order-1 and order-2 Taylor coefficients of I_direct(s q) equal I1.q and q.I2.q.

    Reference: direct integration (module docstring); I_direct(s q) is an exact quartic in s,
    so the 5-point stencils at s = 0, +-1, +-2 give its coefficients exactly (up to rounding
    ~ 60 eps |I|, i.e. ~1e-13 relative to the coefficient at |q| ~ 0.05). Tolerance 1e-10
    of the size of each coefficient, for 4 random directions q.
    """
    name, payload, c, direct = case
    rng = np.random.default_rng(11)
    for _ in range(4):
        q = 0.05 * rng.standard_normal(c.n)
        a1, a2 = _taylor12(lambda s: direct.inertia(s * q))
        c1 = np.einsum("i,iab->ab", q, c.I1)
        c2 = np.einsum("i,j,ijab->ab", q, q, c.I2)
        assert np.abs(a1 - c1).max() < 1e-10 * np.abs(a1).max(), (name, a1, c1)
        assert np.abs(a2 - c2).max() < 1e-10 * np.abs(a2).max(), (name, a2, c2)


def test_inertia_truncation_error_is_third_order(case):
    """|I_direct(q) - I_code(q)| = O(|q|^3): ratio err(q)/err(q/2) in [7, 9] at |q_i| ~ 1e-3,
    err(q/10)/err(q) within 20 % of 1e-3, and err < C |q|^3 at |q_i| ~ 1e-3 and 1e-4.

    Reference: direct integration. The leading neglected terms are 2 J(u, -Delta e)
    (cubic); the quartic J(Delta e, Delta e) changes the ratio by O(|q|) ~ 1e-3 only.
    Errors are ~1e-9..1e-12 kg m^2 against a rounding floor ~1e-14.
    """
    name, payload, c, direct = case
    rng = np.random.default_rng(3)
    q = 1e-3 * rng.standard_normal(c.n)
    err = lambda qq: np.abs(direct.inertia(qq) - _code_I(c, qq)).max()  # noqa: E731
    e1, e2, e10 = err(q), err(q / 2), err(q / 10)
    assert e10 > 100 * np.finfo(float).eps * np.abs(c.I0).max()  # above the rounding floor
    assert 7.0 < e1 / e2 < 9.0, (name, e1, e2)
    assert 0.8e-3 < e10 / e1 < 1.2e-3, (name, e1, e10)
    # Explicit bound err < C |q|^3 with a generous physical constant C = 10 sum_b m_b l_b^2
    # (measured constants are 0.2..3 kg m^2 for these payloads, the bound 5..60).
    C = 10.0 * sum(b.mass * b.length**2 for b in payload.booms)
    for s in (1.0, 0.1):
        assert err(s * q) < C * np.linalg.norm(s * q) ** 3
    # Sanity of the test: the second-order part is large compared with the error, i.e.
    # a missing I2 (e.g. no foreshortening) would be caught.
    lin_only = np.abs(direct.inertia(q) - c.I0 - np.einsum("i,iab->ab", q, c.I1)).max()
    assert lin_only > 100 * e1


def test_foreshortening_is_what_the_second_order_needs(case):
    """Control: without the foreshortening Delta (Delta = 0 in the direct model) the
    second-order coefficient differs from the code's q.I2.q by the foreshortening part,
    which is a sizeable fraction of it -- so the exact-coefficient test above really checks
    the foreshortening (centrifugal stiffening) rows. Reference: the same direct model.
    Tolerance: the difference must exceed 1 % of |q.I2.q|."""
    name, payload, c, direct = case
    rng = np.random.default_rng(5)
    q = 0.05 * rng.standard_normal(c.n)
    saved = [db.S.copy() for db in direct.booms]
    try:
        for db in direct.booms:
            db.S[:] = 0.0
        _, a2 = _taylor12(lambda s: direct.inertia(s * q))
    finally:
        for db, S in zip(direct.booms, saved):
            db.S = S
    c2 = np.einsum("i,j,ijab->ab", q, q, c.I2)
    assert np.abs(a2 - c2).max() > 1e-2 * np.abs(c2).max()


def test_gamma_second_order_exact_coefficients_and_cubic_error(case):
    """Gamma_direct = int p x pdot dm against Gamma_code = g.qdot + q.G.qdot.

    Reference: direct integration. Gamma_direct(s q, s qdot) is a cubic in s; its s^1 and s^2
    coefficients (exact 5-point stencils) must equal v.g and q.G.v to 1e-10 relative, and the
    full difference at |q|, |qdot| ~ 1e-3 must scale like s^3 (ratio for halving in [7, 9]).
    """
    name, payload, c, direct = case
    rng = np.random.default_rng(13)
    for _ in range(4):
        q, v = 0.05 * rng.standard_normal(c.n), 0.05 * rng.standard_normal(c.n)
        a1, a2 = _taylor12(lambda s: direct.gamma(s * q, s * v))
        c1, c2 = v @ c.g, np.einsum("i,j,ija->a", q, v, c.G)
        assert np.abs(a1 - c1).max() < 1e-10 * np.abs(a1).max(), (name, a1, c1)
        assert np.abs(a2 - c2).max() < 1e-10 * np.abs(a2).max(), (name, a2, c2)
    q, v = 1e-3 * rng.standard_normal(c.n), 1e-3 * rng.standard_normal(c.n)
    err = lambda s: np.abs(direct.gamma(s * q, s * v) - _code_gamma(c, s * q, s * v)).max()  # noqa: E731
    e1, e2 = err(1.0), err(0.5)
    assert 7.0 < e1 / e2 < 9.0, (name, e1, e2)


def test_modal_mass_matches_direct_kinetic_energy(case):
    """1/2 qdot^T M qdot = s^2 coefficient of 1/2 int |pdot|^2 dm at (s q, s qdot).

    Reference: direct integration (the s^2 coefficient is 1/2 int |u_dot|^2 dm, exact via the
    5-point stencil). Tolerance 1e-10 relative. Also M symmetric positive definite."""
    name, payload, c, direct = case
    rng = np.random.default_rng(17)
    for _ in range(3):
        q, v = 0.05 * rng.standard_normal(c.n), 0.05 * rng.standard_normal(c.n)
        _, a2 = _taylor12(lambda s: direct.ke_qq(s * q, s * v))
        ref = 0.5 * v @ c.M @ v
        assert abs(a2 - ref) < 1e-10 * abs(a2)
    assert np.allclose(c.M, c.M.T, rtol=0, atol=1e-15 * np.abs(c.M).max())
    assert np.linalg.eigvalsh(c.M).min() > 0


def test_stiffness_matches_direct_strain_energy(case):
    """V = 1/2 q^T K q = 1/2 sum_b (EI/l) int |sum_n phi_n'' q_n|^2 dxi (SPEC section 2).

    Reference: own Gauss quadrature of the curvature squared. Tolerance 1e-10 relative."""
    name, payload, c, direct = case
    x, w = _composite_gl(8, 24)
    rng = np.random.default_rng(19)
    q = rng.standard_normal(c.n)
    V, s = 0.0, 0
    for b in payload.booms:
        n = b.n_modes
        d2 = clamped_free_shapes(x, n, 2)
        for a in range(2):
            curv = d2.T @ q[s + a * n : s + (a + 1) * n]
            V += 0.5 * b.EI / b.length * np.sum(w * curv**2)
        s += 2 * n
    assert abs(0.5 * q @ c.K @ q - V) < 1e-10 * V


def test_table1_undeformed_inertia_and_positive_hub():
    """Table 1 (Tyc & Han): A0, B0, C0 include the booms.

    I0 of the aft payload = diag(36.59, 39.24, 5.88) and of the forward payload =
    diag(24.27, 24.39, 1.84) to 1e-12 (by construction through from_total_inertia), and the
    hub inertia that is left (total minus the direct-integrated undeformed booms) is
    positive definite. The SPEC remark "B0 - A0 equals the pair's contribution about y" is
    checked as an approximate statement of Table 1 (2 %): the pair's own contribution about y,
    integrated here, is 2.674 kg m^2 vs B0 - A0 = 2.65.
    """
    for payload, total in ((oedipus_aft(), (36.59, 39.24, 5.88)), (oedipus_forward(), (24.27, 24.39, 1.84))):
        c = assemble(payload)
        np.testing.assert_allclose(c.I0, np.diag(total), rtol=0, atol=1e-12)
        direct = _Direct(payload)
        booms_only = direct.inertia(np.zeros(c.n)) - direct.hub
        hub = np.diag(total) - booms_only
        np.testing.assert_allclose(np.asarray(payload.hub_inertia), hub, rtol=0, atol=1e-12)
        assert np.linalg.eigvalsh(hub).min() > 0
    aft = oedipus_aft()
    pair_y = _Direct(aft).inertia(np.zeros(aft.n_dof))[1, 1] - np.asarray(aft.hub_inertia)[1, 1]
    assert abs(pair_y - (39.24 - 36.59)) < 0.02 * pair_y
