"""Flexible boom description and its modal integrals.

A boom is a uniform Euler-Bernoulli cantilever clamped to the rigid hub at
``root`` (body frame, m), pointing along the unit vector ``axis`` and bending in
the two transverse directions ``t1``, ``t2`` (unit, orthogonal to ``axis`` and
to each other). Its deflection is expanded in ``n_modes`` clamped-free shapes per
transverse direction (see :mod:`.beam_modes`):

    u(xi, t) = l sum_n phi_n(xi) [q_n1(t) t1 + q_n2(t) t2],   xi = s / l.

All integrals are taken against the boom's mass measure, the distributed
density rho plus point masses m_k at xi_k, divided by rho l so they reduce to the
paper's flexural coefficients (Tyc & Han, definitions after Eq. 6).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property, lru_cache

import numpy as np
from numpy.typing import NDArray

from ..errors import ParameterError
from .beam_modes import clamped_free_eigenvalues, clamped_free_shapes

Vector = tuple[float, float, float]

#: Gauss-Legendre points per integration panel. With the mode shapes smooth on
#: each panel, 96 points integrate the products of up to ~15 modes to rounding.
_QUAD_POINTS = 96


@dataclass(frozen=True)
class PointMass:
    """A concentrated mass on a boom.

    Attributes
    ----------
    mass: kg, >= 0.
    xi: position along the boom as a fraction of its length, in (0, 1].
    """

    mass: float
    xi: float = 1.0

    def __post_init__(self) -> None:
        if not (np.isfinite(self.mass) and self.mass >= 0.0):
            raise ParameterError(f"point mass: mass must be >= 0 kg, got {self.mass}")
        if not (0.0 < self.xi <= 1.0):
            raise ParameterError(f"point mass: xi must be in (0, 1], got {self.xi}")


def _unit(v: Vector, name: str) -> NDArray[np.float64]:
    a = np.asarray(v, dtype=float)
    if a.shape != (3,) or not np.all(np.isfinite(a)):
        raise ParameterError(f"boom {name}: must be a finite 3-vector, got {v!r}")
    norm = np.linalg.norm(a)
    if abs(norm - 1.0) > 1e-9:
        raise ParameterError(f"boom {name}: must be a unit vector (|v| = 1), got |v| = {norm:.12g}")
    return a


@dataclass(frozen=True)
class Boom:
    """One flexible boom (see module docstring for the frame conventions).

    Attributes
    ----------
    name: label used in messages and joint names.
    root: root position in the body frame, m.
    axis: unit vector along the undeformed boom, body frame.
    t1: first transverse unit vector (bending direction of q_n1), body frame.
    t2: second transverse unit vector; defaults to axis x t1.
    length: m, > 0.
    density: linear mass density, kg/m, > 0.
    EI: bending stiffness, N m^2, > 0 (same in both directions: symmetric section).
    point_masses: concentrated masses along the boom.
    loss_per_cycle: hysteretic energy fraction lost per stress cycle, >= 0
        (Table 1: 0.10; the paper's 160 % case is 1.6).
    n_modes: comparison functions per transverse direction, 0..20; 0 makes
        the boom rigid (its inertia stays, it has no modal coordinates).
    """

    name: str
    root: Vector
    axis: Vector
    t1: Vector
    length: float
    density: float
    EI: float
    t2: Vector | None = None
    point_masses: tuple[PointMass, ...] = field(default_factory=tuple)
    loss_per_cycle: float = 0.0
    n_modes: int = 3

    def __post_init__(self) -> None:
        for key, lo in (("length", 0.0), ("density", 0.0), ("EI", 0.0)):
            val = getattr(self, key)
            if not (np.isfinite(val) and val > lo):
                raise ParameterError(f"boom {self.name}: {key} must be > 0, got {val}")
        if not (np.isfinite(self.loss_per_cycle) and self.loss_per_cycle >= 0.0):
            raise ParameterError(
                f"boom {self.name}: loss_per_cycle must be >= 0, got {self.loss_per_cycle}"
            )
        if not (isinstance(self.n_modes, (int, np.integer)) and 0 <= self.n_modes <= 20):
            raise ParameterError(f"boom {self.name}: n_modes must be an integer in 0..20 (0 = rigid), got {self.n_modes}")
        root = np.asarray(self.root, dtype=float)
        if root.shape != (3,) or not np.all(np.isfinite(root)):
            raise ParameterError(f"boom {self.name}: root must be a finite 3-vector, got {self.root!r}")
        e = _unit(self.axis, f"{self.name} axis")
        t1 = _unit(self.t1, f"{self.name} t1")
        if abs(e @ t1) > 1e-9:
            raise ParameterError(f"boom {self.name}: t1 must be orthogonal to axis (axis.t1 = {e @ t1:.3g})")
        if self.t2 is None:
            object.__setattr__(self, "t2", tuple(np.cross(e, t1)))
        t2 = _unit(self.t2, f"{self.name} t2")  # type: ignore[arg-type]
        if abs(e @ t2) > 1e-9 or abs(t1 @ t2) > 1e-9:
            raise ParameterError(f"boom {self.name}: t2 must be orthogonal to axis and t1")
        object.__setattr__(self, "point_masses", tuple(self.point_masses))

    @property
    def frame(self) -> NDArray[np.float64]:
        """Rows: axis, t1, t2 (body frame)."""
        return np.array([self.axis, self.t1, self.t2], dtype=float)

    @property
    def mass(self) -> float:
        """Total boom mass including point masses, kg."""
        return self.density * self.length + sum(p.mass for p in self.point_masses)

    @cached_property
    def integrals(self) -> "BoomIntegrals":
        return boom_integrals(self)


@dataclass(frozen=True)
class BoomIntegrals:
    """Modal integrals of one boom, all divided by rho l (dimensionless).

    With the mass measure dmu = rho l dxi + sum_k m_k delta(xi - xi_k) and
    S_nm(xi) = int_0^xi phi_n' phi_m' dzeta (foreshortening kernel):

    mu0, mu1, mu2: int xi^p dmu / (rho l), p = 0, 1, 2.
    K[n]:  int phi_n dmu / (rho l)                 (paper's K_jn)
    P[n]:  int xi phi_n dmu / (rho l)              (paper's P_jn)
    M[n,m]: int phi_n phi_m dmu / (rho l)          (paper's M_jn on the diagonal)
    eps_c[n,m]: int S_nm dmu / (rho l)             (paper's curly epsilon)
    eps[n,m]: int xi S_nm dmu / (rho l)            (paper's straight epsilon)
    R[n,m]: int phi_n'' phi_m'' dxi                (paper's R_jn = lam^4 delta)
    Mcal[n,m]: int phi_n phi_m dxi                 (paper's script M, = delta)
    lam: clamped-free eigenvalues.
    """

    mu0: float
    mu1: float
    mu2: float
    K: NDArray[np.float64]
    P: NDArray[np.float64]
    M: NDArray[np.float64]
    eps_c: NDArray[np.float64]
    eps: NDArray[np.float64]
    R: NDArray[np.float64]
    Mcal: NDArray[np.float64]
    lam: NDArray[np.float64]


@lru_cache(maxsize=8)
def _leggauss(n: int) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Gauss-Legendre nodes and weights on [-1, 1], computed once per n (an eigenvalue problem of
    size n: ~25 ms each, called for every panel of every boom otherwise)."""
    x, w = np.polynomial.legendre.leggauss(n)
    x.setflags(write=False)
    w.setflags(write=False)
    return x, w


def _gauss(a: float, b: float, n: int = _QUAD_POINTS) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    x, w = _leggauss(n)
    return 0.5 * (b - a) * x + 0.5 * (b + a), 0.5 * (b - a) * w


def _panels(n_modes: int) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Composite Gauss-Legendre rule on [0, 1]: enough panels for high modes."""
    n_panels = max(2, (n_modes + 3) // 4 + 1)
    edges = np.linspace(0.0, 1.0, n_panels + 1)
    xs, ws = zip(*(_gauss(a, b) for a, b in zip(edges[:-1], edges[1:])))
    return np.concatenate(xs), np.concatenate(ws)


def _foreshortening_kernel(xi_end: float, n: int) -> NDArray[np.float64]:
    """S_nm(xi_end) = int_0^xi_end phi_n' phi_m' dzeta."""
    x, w = _panels(n)
    x, w = x * xi_end, w * xi_end
    d1 = clamped_free_shapes(x, n, 1)
    return (d1 * w) @ d1.T


def boom_integrals(boom: Boom) -> BoomIntegrals:
    """Compute the modal integrals of ``boom`` by Gauss-Legendre quadrature."""
    n = boom.n_modes
    x, w = _panels(n)
    phi = clamped_free_shapes(x, n, 0)
    d1 = clamped_free_shapes(x, n, 1)
    d2 = clamped_free_shapes(x, n, 2)
    outer_d1 = d1[:, None, :] * d1[None, :, :]
    Mcal = (phi * w) @ phi.T
    K = phi @ w
    P = phi @ (w * x)
    # int_0^1 W(xi) S_nm(xi) dxi = int_0^1 phi_n' phi_m' (int_zeta^1 W) dzeta.
    eps_c = outer_d1 @ (w * (1.0 - x))
    eps = outer_d1 @ (w * 0.5 * (1.0 - x**2))
    R = (d2 * w) @ d2.T
    M = Mcal.copy()
    mu0, mu1, mu2 = 1.0, 0.5, 1.0 / 3.0
    rho_l = boom.density * boom.length
    for pm in boom.point_masses:
        mhat = pm.mass / rho_l
        ph = clamped_free_shapes([pm.xi], n, 0)[:, 0]
        S = _foreshortening_kernel(pm.xi, n)
        mu0 += mhat
        mu1 += mhat * pm.xi
        mu2 += mhat * pm.xi**2
        K = K + mhat * ph
        P = P + mhat * pm.xi * ph
        M = M + mhat * np.outer(ph, ph)
        eps_c = eps_c + mhat * S
        eps = eps + mhat * pm.xi * S
    sym = lambda a: 0.5 * (a + a.T)  # noqa: E731 - remove rounding asymmetry
    return BoomIntegrals(
        mu0=mu0, mu1=mu1, mu2=mu2, K=K, P=P, M=sym(M), eps_c=sym(eps_c), eps=sym(eps),
        R=sym(R), Mcal=sym(Mcal), lam=clamped_free_eigenvalues(n),
    )
