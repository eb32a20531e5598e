"""Coefficient tensors of the truncated Lagrangian, computed once per payload.

With p = p0 + p1 + p2 the position of a boom element (p0 = r + l xi e, the
undeformed position; p1 = u, first order; p2 = -Delta e, the foreshortening,
second order) and J(a, b) = (a.b) 1 - (a b^T + b a^T)/2, the kinetic energy to
second order in (q, qdot) is

    T = 1/2 w^T I(q) w + w^T Gamma(q, qdot) + 1/2 qdot^T M qdot,
    I(q)  = I0 + sum_i I1[i] q_i + sum_ij I2[i, j] q_i q_j,
    Gamma = sum_j g[j] qdot_j + sum_ij G[i, j] q_i qdot_j,

and V = 1/2 q^T K q. Per boom, with coordinate (n, a) = mode n, direction t_a:

    I1[(n,a)]        = 2 rho l^2 [K_n J(r, t_a) + l P_n J(e, t_a)]
    I2[(n,a),(m,b)]  = rho l^3 M_nm J(t_a, t_b)
                       - delta_ab rho l^2 [eps_c_nm J(r, e) + l eps_nm J(e, e)]   (foreshortening)
    g[(n,a)]         = rho l^2 [K_n (r x t_a) + l P_n (e x t_a)]
    G[(m,b),(n,a)]   = rho l^3 M_mn (t_b x t_a) - delta_ab rho l^2 eps_c_mn (r x e)
    M[(n,a),(m,b)]   = delta_ab rho l^3 M_nm,   K[(n,a),(m,b)] = delta_ab (EI / l) R_nm

The foreshortening rows of I2 are what produce centrifugal stiffening.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import NDArray

from ..errors import ParameterError
from .boom import Boom
from .payload import boom_undeformed_inertia, Payload

DampingConvention = Literal["energy_fraction", "paper_eta"]


def _J(a: NDArray[np.float64], b: NDArray[np.float64]) -> NDArray[np.float64]:
    return (a @ b) * np.eye(3) - 0.5 * (np.outer(a, b) + np.outer(b, a))


@dataclass(frozen=True)
class ModalLabel:
    """Which boom, mode (1-based) and transverse direction (1 or 2) a coordinate is."""

    boom: str
    mode: int
    direction: int

    @property
    def joint_name(self) -> str:
        return f"{self.boom}/mode{self.mode}/t{self.direction}"


@dataclass(frozen=True)
class Coefficients:
    """Constant coefficient tensors of T and V for one payload (SI units).

    Shapes: I0 (3,3); I1 (n,3,3); I2 (n,n,3,3), symmetric in its first two
    indices; g (n,3); G (n,n,3) with G[i, j] multiplying q_i qdot_j; M, K, D (n,n).
    ``omega0`` holds the non-spinning (hub clamped) modal frequencies per boom
    and direction block (rad/s); ``zeta`` the modal damping ratios used;
    ``blocks[i] = (start, end)`` the coordinate range of coordinate i's boom
    (the tensors couple coordinates of the same boom only).
    """

    I0: NDArray[np.float64]
    I1: NDArray[np.float64]
    I2: NDArray[np.float64]
    g: NDArray[np.float64]
    G: NDArray[np.float64]
    M: NDArray[np.float64]
    K: NDArray[np.float64]
    D: NDArray[np.float64]
    labels: tuple[ModalLabel, ...]
    omega0: NDArray[np.float64]
    zeta: NDArray[np.float64]
    blocks: NDArray[np.int64]

    @property
    def n(self) -> int:
        return len(self.labels)


def zeta_from_loss(loss_per_cycle: float) -> float:
    """Damping ratio for an energy fraction ``loss_per_cycle`` lost per cycle.

    A lightly damped oscillator loses Delta E / E = 4 pi zeta per cycle, so
    zeta = eta / (4 pi). This is the product's default convention.
    """
    return loss_per_cycle / (4.0 * np.pi)


def _generalized_eigh(K: NDArray[np.float64], M: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """K phi = w2 M phi for symmetric K and positive definite M, phi^T M phi = I (ascending w2).

    What ``scipy.linalg.eigh(K, M)`` returns, through numpy's Cholesky and eigh
    (scipy.linalg's import costs ~0.2 s of every process's start-up).
    """
    L = np.linalg.cholesky(M)
    Linv = np.linalg.inv(L)
    A = Linv @ K @ Linv.T
    w2, y = np.linalg.eigh(0.5 * (A + A.T))
    return w2, Linv.T @ y


def _block_damping(
    boom: Boom, Mb: NDArray[np.float64], Kb: NDArray[np.float64], convention: DampingConvention
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Damping matrix of one boom-direction block, its frequencies and ratios.

    ``energy_fraction``: modal damping in the coupled (tip-mass) modes,
    D = M Phi diag(2 zeta Omega) Phi^T M with Phi mass-normalised, zeta = eta/(4 pi).
    ``paper_eta``: the paper's literal term eta (Mcal/M) Omega qdot in its Eq. 10,
    diagonal in the comparison-function basis: D_nn = eta Omega_n rho l^3 Mcal_nn.
    """
    w2, phi = _generalized_eigh(Kb, Mb)
    omega = np.sqrt(np.clip(w2, 0.0, None))
    eta = boom.loss_per_cycle
    if convention == "energy_fraction":
        zeta = np.full_like(omega, zeta_from_loss(eta))
        Mphi = Mb @ phi
        D = Mphi @ np.diag(2.0 * zeta * omega) @ Mphi.T
    elif convention == "paper_eta":
        ig = boom.integrals
        rho_l3 = boom.density * boom.length**3
        c = eta * omega * rho_l3 * np.diag(ig.Mcal)
        D = np.diag(c)
        zeta = c / (2.0 * np.diag(Mb) * np.where(omega > 0, omega, 1.0))
    else:
        raise ParameterError(
            f"damping convention must be 'energy_fraction' or 'paper_eta', got {convention!r}"
        )
    return 0.5 * (D + D.T), omega, zeta


def assemble(payload: Payload, *, damping: DampingConvention = "energy_fraction") -> Coefficients:
    """Assemble the coefficient tensors of ``payload`` (see module docstring)."""
    n = payload.n_dof
    I0 = np.asarray(payload.hub_inertia, dtype=float).copy()
    I1 = np.zeros((n, 3, 3))
    I2 = np.zeros((n, n, 3, 3))
    g = np.zeros((n, 3))
    G = np.zeros((n, n, 3))
    M = np.zeros((n, n))
    K = np.zeros((n, n))
    D = np.zeros((n, n))
    labels: list[ModalLabel] = []
    blocks = np.zeros((n, 2), dtype=np.int64)
    omega0: list[float] = []
    zetas: list[float] = []
    start = 0
    for boom in payload.booms:
        I0 += boom_undeformed_inertia(boom)
        nm = boom.n_modes
        if nm == 0:  # rigid boom: inertia only
            continue
        ig = boom.integrals
        r = np.asarray(boom.root, dtype=float)
        e = np.asarray(boom.axis, dtype=float)
        ts = (np.asarray(boom.t1, dtype=float), np.asarray(boom.t2, dtype=float))
        l, rho = boom.length, boom.density
        c2, c3 = rho * l**2, rho * l**3
        Mb = c3 * ig.M
        Kb = (boom.EI / l) * ig.R
        Db, om, ze = _block_damping(boom, Mb, Kb, damping)
        fore_I = c2 * (ig.eps_c[:, :, None, None] * _J(r, e) + l * ig.eps[:, :, None, None] * _J(e, e))
        r_x_e = np.cross(r, e)
        idx = [np.arange(start + a * nm, start + (a + 1) * nm) for a in range(2)]
        for a in range(2):
            ia = idx[a]
            for k in range(nm):
                labels.append(ModalLabel(boom.name, k + 1, a + 1))
            omega0.extend(om)
            zetas.extend(ze)
            I1[ia] = 2.0 * c2 * (ig.K[:, None, None] * _J(r, ts[a]) + l * ig.P[:, None, None] * _J(e, ts[a]))
            g[ia] = c2 * (ig.K[:, None] * np.cross(r, ts[a]) + l * ig.P[:, None] * np.cross(e, ts[a]))
            M[np.ix_(ia, ia)] = Mb
            K[np.ix_(ia, ia)] = Kb
            D[np.ix_(ia, ia)] = Db
            for b in range(2):
                ib = idx[b]
                I2[np.ix_(ia, ib)] += c3 * ig.M[:, :, None, None] * _J(ts[a], ts[b])
                # G[(m,b),(n,a)] = rho l^3 M_mn (t_b x t_a): rows index q, columns qdot.
                G[np.ix_(ib, ia)] += c3 * ig.M[:, :, None] * np.cross(ts[b], ts[a])
            I2[np.ix_(ia, ia)] -= fore_I
            G[np.ix_(ia, ia)] -= c2 * ig.eps_c[:, :, None] * r_x_e
        blocks[start : start + 2 * nm] = (start, start + 2 * nm)
        start += 2 * nm
    I2 = 0.5 * (I2 + I2.transpose(1, 0, 2, 3))
    return Coefficients(
        I0=I0, I1=I1, I2=np.ascontiguousarray(I2), g=g, G=G, M=M, K=K, D=D,
        labels=tuple(labels), omega0=np.array(omega0), zeta=np.array(zetas), blocks=blocks,
    )
