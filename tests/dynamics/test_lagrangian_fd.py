"""The right-hand side against Euler-Lagrange equations formed numerically from T and V.

Reference: SPEC section 2 --

    d/dt(dT/dw) + w x dT/dw = N,        d/dt(dT/dqdot) - dT/dq + dV/dq + D qdot = 0,

with T = 1/2 int |w x p + pdot|^2 dm + 1/2 w^T I_hub w truncated at second order in
(q, qdot), V = 1/2 sum (EI/l) int |sum phi_n'' q_n|^2 dxi, N = r_t x (C F_N), C = R(quat)^T.

Nothing of the package's coefficient tensors is used to build T or V: T is evaluated
by direct quadrature of the deformed mass distribution (positions p(xi) with the
foreshortening Delta(xi) integrated from the slope squared, plus point masses), and the
second-order truncation is taken as the s^0 + s^1 + s^2 Taylor part of T(w, s q, s qdot)
(exact 5-point stencil: T is a polynomial of degree 4 in s). The torque uses scipy's
quaternion -> matrix conversion. The package supplies only the mode shapes (checked in
test_inertia_direct.py), the damping matrix D (a convention) and the accelerations under
test (``rhs_python``; and ``PayloadModel.derivative``, the compiled kernel the integrator
actually calls, in test_integrator_derivative_is_euler_lagrange).

All partial derivatives are central differences, and they are EXACT up to rounding: the
truncated T is quadratic in w, in q and in qdot separately, and the momenta along the
motion x + eps xdot are polynomials of degree <= 3 in eps (5-point stencil, exact to
degree 4). The residuals therefore measure the code, not the differencing: they are
~1e-13..1e-11 of the largest term of each row, except where the code's own (3+n) linear
solve sets the floor (normwise backward error eps |A| |x| ~ 4e-10 absolute for the three-pair
layout, whose stiff 3rd modes have accelerations ~1e4). The tolerance is therefore
1e-9 of the row's largest term plus 1e-11 of the largest term of all rows -- far tighter
than the 1e-6 that truncation-limited differences would need, and ~1e-7 of the smallest
gyroscopic/centrifugal term present.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from oedipus_ros.dynamics import assemble, build_model, oedipus_aft, three_orthogonal_pairs
from oedipus_ros.dynamics.beam_modes import clamped_free_shapes
from oedipus_ros.dynamics import kernel
from oedipus_ros.dynamics.equations import rhs_python, rotation_matrix

SPIN = 2 * np.pi * 0.71  # rad/s, Table 1


def _composite_gl(n_panels: int, n_pts: int):
    x, w = np.polynomial.legendre.leggauss(n_pts)
    edges = np.linspace(0.0, 1.0, n_panels + 1)
    xs = [0.5 * (b - a) * x + 0.5 * (b + a) for a, b in zip(edges[:-1], edges[1:])]
    ws = [0.5 * (b - a) * w for a, b in zip(edges[:-1], edges[1:])]
    return np.concatenate(xs), np.concatenate(ws)


class _DirectModel:
    """T(w, q, qdot) and V(q) by direct quadrature of the deformed booms."""

    def __init__(self, payload, n_panels: int = 6, n_pts: int = 20):
        xo, wo = _composite_gl(n_panels, n_pts)
        self.hub = np.asarray(payload.hub_inertia, float)
        self.booms = []
        for b in payload.booms:
            n = b.n_modes
            xi = np.concatenate([xo, [pm.xi for pm in b.point_masses]])
            mass = np.concatenate([b.density * b.length * wo, [pm.mass for pm in b.point_masses]])
            z = xi[:, None] * xo[None, :]
            d1 = clamped_free_shapes(z.ravel(), n, 1).reshape(n, len(xi), len(xo))
            S = np.einsum("akj,bkj,j->kab", d1, d1, wo) * xi[:, None, None]  # int_0^xi phi_a' phi_b'
            self.booms.append(dict(
                n=n, l=b.length, r=np.asarray(b.root, float), e=np.asarray(b.axis, float),
                t=np.array([b.t1, b.t2], float), xi=xi, m=mass, phi=clamped_free_shapes(xi, n, 0), S=S,
                EI=b.EI, d2=clamped_free_shapes(xo, n, 2), wq=wo,
            ))

    def _t_exact(self, w, q, v, deformation_only=False):
        """1/2 w^T I_hub w + 1/2 int |w x p + pdot|^2 dm.  With ``deformation_only`` the
        q-independent part 1/2 w^T I0 w is left out (computed without cancellation as
        1/2 int d.(d + 2 w x p0) dm, d = w x (p - p0) + pdot): the q- and qdot-derivatives are
        the same and the rounding floor drops by the ratio of the two, ~1e4."""
        T = 0.0 if deformation_only else 0.5 * w @ self.hub @ w
        s = 0
        for b in self.booms:
            n, l = b["n"], b["l"]
            qb, vb = q[s : s + 2 * n].reshape(2, n), v[s : s + 2 * n].reshape(2, n)
            s += 2 * n
            delta = 0.5 * l * (np.einsum("kab,a,b->k", b["S"], qb[0], qb[0]) + np.einsum("kab,a,b->k", b["S"], qb[1], qb[1]))
            ddot = l * (np.einsum("kab,a,b->k", b["S"], qb[0], vb[0]) + np.einsum("kab,a,b->k", b["S"], qb[1], vb[1]))
            p = b["r"] + (l * b["xi"] - delta)[:, None] * b["e"] + l * (b["phi"].T @ qb.T) @ b["t"]
            pdot = -ddot[:, None] * b["e"] + l * (b["phi"].T @ vb.T) @ b["t"]
            if deformation_only:
                p0 = b["r"] + (l * b["xi"])[:, None] * b["e"]
                d = np.cross(w, p - p0) + pdot
                T += 0.5 * np.sum(b["m"] * np.einsum("ki,ki->k", d, d + 2.0 * np.cross(w, p0)))
            else:
                vel = np.cross(w, p) + pdot
                T += 0.5 * np.sum(b["m"] * np.einsum("ki,ki->k", vel, vel))
        return T

    def T(self, w, q, v, deformation_only=False):
        """Second-order truncation: s^0 + s^1 + s^2 coefficients of T(w, s q, s v)."""
        f = {s: self._t_exact(w, s * q, s * v, deformation_only) for s in (-2.0, -1.0, 0.0, 1.0, 2.0)}
        a1 = (8.0 * (f[1.0] - f[-1.0]) - (f[2.0] - f[-2.0])) / 12.0
        a2 = (-f[2.0] + 16.0 * f[1.0] - 30.0 * f[0.0] + 16.0 * f[-1.0] - f[-2.0]) / 24.0
        return f[0.0] + a1 + a2

    def dVdq(self, q):
        out, s = np.zeros_like(q), 0
        for b in self.booms:
            n = b["n"]
            for a in range(2):
                sl = slice(s + a * n, s + (a + 1) * n)
                curv = b["d2"].T @ q[sl]
                out[sl] = b["EI"] / b["l"] * (b["d2"] * b["wq"]) @ curv
            s += 2 * n
        return out


def _grad(f, x, h):
    g = np.empty_like(x)
    for i in range(len(x)):
        e = np.zeros_like(x)
        e[i] = h
        g[i] = (f(x + e) - f(x - e)) / (2 * h)
    return g


def _ddt(f, eps):
    """d/deps f(eps) at 0, 5-point stencil (exact for polynomials of degree <= 4)."""
    return (8.0 * (f(eps) - f(-eps)) - (f(2 * eps) - f(-2 * eps))) / (12.0 * eps)


def _skew(a):
    return np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])


def _residuals(model: _DirectModel, c, t, y, tether, r_t, dy=None):
    n = c.n
    quat, w, q, v = y[:4], y[4:7], y[7 : 7 + n], y[7 + n :]
    if dy is None:
        dy = rhs_python(t, y, c.I0, c.I1, c.I2, c.g, c.G, c.M, c.K, c.D, tether, r_t)
    wdot, qddot = dy[4:7], dy[7 + n :]
    assert np.allclose(dy[7 : 7 + n], v, rtol=0, atol=0)

    hw, hq, hv = 0.5, 0.05, 0.05  # any step is exact (quadratic dependence); large = less rounding
    h_of = lambda w_, q_, v_: _grad(lambda ww: model.T(ww, q_, v_), w_, hw)  # noqa: E731
    p_of = lambda w_, q_, v_: _grad(lambda vv: model.T(w_, q_, vv, True), v_, hv)  # noqa: E731
    eps = 0.1
    along = lambda f: _ddt(lambda e: f(w + e * wdot, q + e * v, v + e * qddot), eps)  # noqa: E731
    h = h_of(w, q, v)
    hdot = along(h_of)
    pdot = along(p_of)
    dTdq = _grad(lambda qq: model.T(w, qq, v, True), q, hq)

    F, th, ph = tether[0], tether[1], tether[2] + tether[3] * t
    f_N = F * np.array([np.sin(th) * np.cos(ph), np.sin(th) * np.sin(ph), np.cos(th)])
    C = Rotation.from_quat(quat).as_matrix().T  # scipy: scalar-last [x, y, z, w], body -> inertial
    N = np.cross(r_t, C @ f_N)

    terms_w = [hdot, np.cross(w, h), N]
    r_w = hdot + np.cross(w, h) - N
    kq, dv = model.dVdq(q), c.D @ v
    terms_q = [pdot, dTdq, kq, dv]
    r_q = pdot - dTdq + kq + dv
    # Row-wise scales: each equation's residual against the largest term of that equation,
    # so a stiff high mode cannot hide an error in a soft one.
    scale_w = np.max(np.abs(terms_w), axis=0)
    scale_q = np.max(np.abs(terms_q), axis=0)
    return r_w, r_q, scale_w, scale_q, dict(N=N, dy=dy, c=c)


def _state(c, seed, q_amp=1e-3, qdot_amp=1e-2):
    rng = np.random.default_rng(seed)
    quat = rng.standard_normal(4)
    quat /= np.linalg.norm(quat)
    axis = np.array([0.25, -0.15, 1.0]) + 0.05 * rng.standard_normal(3)
    w = 4.5 * axis / np.linalg.norm(axis)
    q = q_amp * rng.standard_normal(c.n)
    v = qdot_amp * rng.standard_normal(c.n)
    return np.concatenate([quat, w, q, v])


CASES = {
    "aft_loss10": lambda: oedipus_aft(loss_per_cycle=0.10),
    "three_pairs_d0.12_loss": lambda: three_orthogonal_pairs(d=0.12, loss_per_cycle=0.3),
}


@pytest.fixture(scope="module", params=list(CASES))
def case(request):
    payload = CASES[request.param]()
    damping = "energy_fraction" if request.param.startswith("aft") else "paper_eta"
    c = assemble(payload, damping=damping)
    assert np.abs(c.D).max() > 0  # damping really on
    return request.param, payload, c, _DirectModel(payload)


def test_rhs_is_euler_lagrange_torque_free(case):
    """Torque-free, damped: residual of every equation < 1e-9 of the largest term in that row.

    Reference: Euler-Lagrange / quasi-coordinate equations of SPEC section 2 applied to the
    directly integrated, second-order-truncated T and to V (module docstring). State: random
    attitude, |w| = 4.5 rad/s tilted ~17 deg off z, |q_i| ~ 1e-3, |qdot_i| ~ 1e-2 1/s.
    Tolerance 1e-9 of the row's largest term + 1e-11 of the overall largest (module docstring).
    """
    name, payload, c, model = case
    y = _state(c, 1)
    r_w, r_q, sw, sq, _ = _residuals(model, c, 0.0, y, np.zeros(4), np.array([0.0, 0.0, 0.5]))
    assert np.all(np.abs(r_w) < 1e-9 * sw + 1e-11 * sw.max()), (name, r_w / sw)
    assert np.all(np.abs(r_q) < 1e-9 * sq + 1e-11 * sq.max()), (name, r_q / sq)


def test_rhs_is_euler_lagrange_with_tether_torque(case):
    """Nonzero tether force F = 1.3 N, theta = 0.4 rad, phi = phi0 + phidot t at t = 7.3 s,
    applied at r_t = (0.02, -0.01, 0.55) m: torque N = r_t x (C F_N) must enter the w-equation.

    Reference: as above, with N computed here from scipy's rotation matrix (C = R^T).
    Tolerance 1e-9 relative per row; |N| is > 1e-3 of the largest w-term, and the residual
    with the torque built from C^T instead of C (a classic slip) is checked to fail.
    """
    name, payload, c, model = case
    y = _state(c, 2)
    tether = np.array([1.3, 0.4, np.radians(126.0), np.radians(0.65)])
    r_t = np.array([0.02, -0.01, 0.55])
    r_w, r_q, sw, sq, info = _residuals(model, c, 7.3, y, tether, r_t)
    assert np.abs(info["N"]).max() > 1e-3 * sw.max()
    assert np.all(np.abs(r_w) < 1e-9 * sw + 1e-11 * sw.max()), (name, r_w / sw)
    assert np.all(np.abs(r_q) < 1e-9 * sq + 1e-11 * sq.max()), (name, r_q / sq)
    # Control: the same residual with the torque evaluated from R = C^T instead of C fails.
    quat = y[:4]
    F, th, ph = tether[0], tether[1], tether[2] + tether[3] * 7.3
    f_N = F * np.array([np.sin(th) * np.cos(ph), np.sin(th) * np.sin(ph), np.cos(th)])
    wrong = np.cross(r_t, Rotation.from_quat(quat).as_matrix() @ f_N)
    assert np.abs(r_w + info["N"] - wrong).max() > 1e-4 * sw.max()


def test_residual_check_has_teeth(case):
    """Control for the method: perturbing one modal acceleration by 1e-4 of the acceleration
    scale must raise the q-residual to ~1e-4 of the term scale, far above the 1e-9 tolerance
    (reference: the same residual computation with the accelerations replaced)."""
    name, payload, c, model = case
    y = _state(c, 3)
    n = c.n
    dy = rhs_python(0.0, y, c.I0, c.I1, c.I2, c.g, c.G, c.M, c.K, c.D, np.zeros(4), np.zeros(3))
    qdd = dy[7 + n :].copy()
    qdd[0] += 1e-4 * np.abs(qdd).max()
    w, q, v = y[4:7], y[7 : 7 + n], y[7 + n :]
    p_of = lambda w_, q_, v_: _grad(lambda vv: model.T(w_, q_, vv, True), v_, 0.05)  # noqa: E731
    pdot = _ddt(lambda e: p_of(w + e * dy[4:7], q + e * v, v + e * qdd), 0.1)
    dTdq = _grad(lambda qq: model.T(w, qq, v, True), q, 0.05)
    r_q = pdot - dTdq + model.dVdq(q) + c.D @ v
    scale = max(np.abs(pdot).max(), np.abs(dTdq).max())
    assert np.abs(r_q).max() > 1e-6 * scale


def test_quaternion_kinematics():
    """dquat/dt from rhs makes dR/dt = R [w x] (body-frame rate; SPEC C' = -[w x] C) and keeps
    |quat| constant. Reference: rotation kinematics, R from scipy, 5-point derivative along
    quat + eps quat' (R is quadratic in quat: exact). Tolerance 1e-12 absolute (|R| = 1)."""
    c = assemble(oedipus_aft())
    y = _state(c, 4)
    dy = rhs_python(0.0, y, c.I0, c.I1, c.I2, c.g, c.G, c.M, c.K, c.D, np.zeros(4), np.zeros(3))
    quat, dquat, w = y[:4], dy[:4], y[4:7]
    Rm = lambda qq: Rotation.from_quat(qq / np.linalg.norm(qq)).as_matrix() * (qq @ qq) / (quat @ quat)  # noqa: E731
    # Unnormalised quadratic form: R(q) |q|^2 is quadratic in q, so the stencil is exact.
    Rdot = _ddt(lambda e: Rm(quat + e * dquat), 1e-3)
    R = Rotation.from_quat(quat).as_matrix()
    assert abs(quat @ dquat) < 1e-15
    np.testing.assert_allclose(Rdot, R @ _skew(w), rtol=0, atol=1e-12 * np.abs(w).max())
    C, Cdot = R.T, Rdot.T
    np.testing.assert_allclose(Cdot, -_skew(w) @ C, rtol=0, atol=1e-12 * np.abs(w).max())


@pytest.mark.parametrize("which", list(CASES))
def test_compiled_rhs_equals_python_rhs(which):
    """The compiled payload kernel = its own source run by Python (``py_func``) and = ``rhs_python``
    (the equations in matrix form), to 1e-12 relative, torque-free and with tether torque.
    Reference: the uncompiled function is the same source; only the compiler's contraction of
    multiply-adds may differ (~1e-15)."""
    payload = CASES[which]()
    c = assemble(payload)
    model = build_model(payload, tether_attachment=0.5)
    for seed, tether, t in ((5, np.zeros(4), 0.0), (6, np.array([1.0, 0.12, 2.2, 0.011]), 33.0)):
        y = _state(c, seed)
        args = (c.I0, c.I1, c.I2, c.g, c.G, c.M, c.K, c.D, tether, np.array([0.0, 0.0, 0.5]))
        b = rhs_python(t, y, *args)
        F, th, ph = tether[0], tether[1], tether[2] + tether[3] * t
        f_n = F * np.array([np.sin(th) * np.cos(ph), np.sin(th) * np.sin(ph), np.cos(th)])
        work = np.zeros(kernel.work_size(c.n))
        work[kernel.IN_TORQUE: kernel.IN_TORQUE + 3] = np.cross([0.0, 0.0, 0.5], rotation_matrix(y[0:4]).T @ f_n)
        a, interpreted = np.empty_like(y), np.empty_like(y)
        kernel.payload_rhs(y, 0, model.rhs_buffer, 0, work.copy(), 0, a, 0)
        kernel.payload_rhs.py_func(y, 0, model.rhs_buffer, 0, work.copy(), 0, interpreted, 0)
        for got in (a, interpreted):
            assert np.abs(got - b).max() <= 1e-12 * np.abs(b).max()
            np.testing.assert_allclose(got[4:7], b[4:7], rtol=1e-12, atol=1e-14)
        assert np.abs(a - interpreted).max() <= 1e-12 * np.abs(b).max()


@pytest.mark.parametrize("which", list(CASES))
def test_integrator_derivative_is_euler_lagrange(which):
    """The right-hand side the integrator actually calls -- ``build_model(...).derivative(t, y,
    tether_params)`` (compiled loops with M^-1, a Schur complement and boom-block sparsity, not
    ``rhs``) -- tether torque on: the same Euler-Lagrange residual test as above (tolerance 1e-9
    per row + 1e-11 of the largest row), and agreement with ``rhs_python`` to 1e-12 of max|dy|
    (different elimination order, so not bit-identical; measured ~1e-15). The fast kernel's
    docstring says it is "checked against rhs_python in tests": this is that check."""
    payload = CASES[which]()
    damping = "energy_fraction" if which.startswith("aft") else "paper_eta"
    r_t = np.array([0.02, -0.01, 0.55])
    model = build_model(payload, tether_attachment=r_t, damping=damping)
    c = model.coefficients
    tether = np.array([1.3, 0.4, np.radians(126.0), np.radians(0.65)])
    y = _state(c, 8)
    dy = model.derivative(7.3, y, tether)
    ref = rhs_python(7.3, y, c.I0, c.I1, c.I2, c.g, c.G, c.M, c.K, c.D, tether, r_t)
    assert np.abs(dy - ref).max() <= 1e-12 * np.abs(ref).max()
    r_w, r_q, sw, sq, _ = _residuals(_DirectModel(payload), c, 7.3, y, tether, r_t, dy=dy)
    assert np.all(np.abs(r_w) < 1e-9 * sw + 1e-11 * sw.max()), (which, r_w / sw)
    assert np.all(np.abs(r_q) < 1e-9 * sq + 1e-11 * sq.max()), (which, r_q / sq)
