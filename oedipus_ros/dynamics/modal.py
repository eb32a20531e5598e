"""Linearised modal analysis about steady spin about body z.

Two problems, both from the same equations as the integrator:

(a) ``clamped_hub_modes``: the hub is *held* at constant rate w = (0, 0, Omega),
    so wdot = 0 and only the boom equations remain:

        M qddot + (WG^T - WG) qdot + (K - W2) q = 0,

    W2[i, j] = w^T I2[i, j] w (centrifugal softening and foreshortening
    stiffening), WG[i, j] = w . G[i, j] (Coriolis). For a radial boom this gives
    the Southwell form omega^2 = omega_0^2 + kappa Omega^2 (out of plane) and
    omega_0^2 + (kappa - 1) Omega^2 (in plane).

(b) ``free_modes``: the free system (hub rates, modal coordinates and rates)
    linearised about steady spin; the attitude does not enter the torque-free
    equations. The nutation pair carries the minor-axis instability: its real
    part is the coning growth rate (1/s), positive for a minor-axis spinner
    with boom damping.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from .equations import rhs_python
from .integrate import PayloadModel, _static_deflection


@dataclass(frozen=True)
class ClampedHubModes:
    """Boom frequencies with the hub held at constant spin.

    omega: damped natural frequencies, rad/s, ascending (one per mode).
    decay: modal decay rates -Re(lambda), 1/s (0 without damping).
    boom: boom name per mode; plane: 'out-of-plane' or 'in-plane' (relative to
    the spin plane, from where the mode's kinetic energy lies).
    spin_rate: Omega, rad/s.
    """

    omega: NDArray[np.float64]
    decay: NDArray[np.float64]
    boom: tuple[str, ...]
    plane: tuple[str, ...]
    spin_rate: float


@dataclass(frozen=True)
class FreeModes:
    """Eigenvalues of the free system linearised about steady spin.

    eigenvalues: all eigenvalues (1/s), sorted by |Im|.
    nutation: the nutation eigenvalue (Im > 0). Its real part is the coning
    growth rate (1/s): > 0 unstable (minor-axis spinner with damping).
    rigid_nutation_frequency: Omega sqrt((A - C)(B - C) / (A B)), the body-frame
    nutation frequency of the undeformed payload as a rigid body (rad/s), for
    comparison (reduces to |C - A| / A Omega when A = B).
    """

    eigenvalues: NDArray[np.complex128]
    nutation: complex
    rigid_nutation_frequency: float
    spin_rate: float

    @property
    def nutation_growth_rate(self) -> float:
        return float(self.nutation.real)

    @property
    def nutation_frequency(self) -> float:
        return float(abs(self.nutation.imag))


def clamped_hub_modes(model: PayloadModel, spin_rate: float, *, damped: bool = False) -> ClampedHubModes:
    """Boom frequencies with the hub held at w = (0, 0, ``spin_rate``) (rad/s)."""
    c = model.coefficients
    n = c.n
    w = np.array([0.0, 0.0, float(spin_rate)])
    W2 = np.einsum("ija,a->ij", c.I2 @ w, w)
    WG = c.G @ w
    Keff = c.K - W2
    Gy = WG.T - WG
    D = c.D if damped else np.zeros_like(c.D)
    Minv = np.linalg.inv(c.M)
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-Minv @ Keff, -Minv @ (Gy + D)]])
    lam, vec = np.linalg.eig(A)
    keep = lam.imag > 1e-12 * max(1.0, np.abs(lam).max())
    if keep.sum() != n:  # overdamped or static-unstable modes: report the real roots too
        keep = np.argsort(-lam.imag)[:n]
    lam, vec = lam[keep], vec[:, keep]
    order = np.argsort(np.abs(lam.imag))
    lam, vec = lam[order], vec[:, order]
    booms, planes = [], []
    names = [lab.boom for lab in c.labels]
    dirs = []
    z = np.array([0.0, 0.0, 1.0])
    boom_by_name = {b.name: b for b in model.payload.booms}
    for lab in c.labels:
        b = boom_by_name[lab.boom]
        t = np.asarray(b.t1 if lab.direction == 1 else b.t2)
        dirs.append(abs(t @ z))
    dirs_a = np.array(dirs)
    for k in range(vec.shape[1]):
        qk = vec[:n, k]
        energy = np.abs(np.conj(qk) * (c.M @ qk))
        j = int(np.argmax(energy))
        booms.append(names[j])
        out_share = energy @ dirs_a / energy.sum()
        planes.append("out-of-plane" if out_share > 0.5 else "in-plane")
    return ClampedHubModes(np.abs(lam.imag), -lam.real, tuple(booms), tuple(planes), float(spin_rate))


def _free_jacobian(model: PayloadModel, w0: NDArray[np.float64], q0: NDArray[np.float64]) -> NDArray[np.float64]:
    """d(wdot, qdot, qddot)/d(w, q, qdot) by central differences of the RHS."""
    c = model.coefficients
    n = c.n
    args = (c.I0, c.I1, c.I2, c.g, c.G, c.M, c.K, c.D, np.zeros(4), model.tether_attachment)
    x0 = np.concatenate([w0, q0, np.zeros(n)])
    m = x0.size
    J = np.empty((m, m))
    quat = np.array([0.0, 0.0, 0.0, 1.0])
    for k in range(m):
        h = 1e-6 * max(1.0, abs(x0[k])) if k < 3 else 1e-7
        xp, xm = x0.copy(), x0.copy()
        xp[k] += h
        xm[k] -= h
        fp = rhs_python(0.0, np.concatenate([quat, xp]), *args)[4:]
        fm = rhs_python(0.0, np.concatenate([quat, xm]), *args)[4:]
        J[:, k] = (fp - fm) / (2 * h)
    return J


def free_modes(model: PayloadModel, spin_rate: float) -> FreeModes:
    """Eigenvalues of the torque-free system linearised about steady spin (rad/s)."""
    c = model.coefficients
    w0 = np.array([0.0, 0.0, float(spin_rate)])
    q0 = _static_deflection(model, w0)
    J = _free_jacobian(model, w0, q0)
    lam, vec = np.linalg.eig(J)
    order = np.argsort(np.abs(lam.imag))
    lam, vec = lam[order], vec[:, order]
    # Nutation: the oscillatory pair whose eigenvector lives mostly in the transverse hub rates.
    share = (np.abs(vec[0]) ** 2 + np.abs(vec[1]) ** 2) / np.sum(np.abs(vec) ** 2, axis=0)
    cand = np.where(lam.imag > 1e-9)[0]
    k = int(cand[np.argmax(share[cand])])
    A, B, C = np.diag(c.I0)
    rigid = abs(spin_rate) * np.sqrt(abs((A - C) * (B - C)) / (A * B))
    return FreeModes(lam, complex(lam[k]), float(rigid), float(spin_rate))
