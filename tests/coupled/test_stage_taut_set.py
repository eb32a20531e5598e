"""The stage solve's taut set and stiff blocks against the clipped, linearised stage equation written out here
(the exact Kelvin-Voigt segment linearisation of tests/coupled/test_segment_jacobian.py, its geometric stiffness
left explicit): segments near zero tension that a stage stretches taut or lets go slack while the chain turns
sideways, the spool-end segment short and paying out (ds, dsd), and the error filter's linear map (g < 0)."""

from __future__ import annotations

import numpy as np

from oedipus_ros.coupled.line import chain_jac_size, chain_linearise, chain_solve, kelvin_voigt_stress
from oedipus_ros.coupled.line_law import law_vector

EA, C = 2.0e4, 2.0e4 * 0.05


def _segment(nodes, vel, h, s, sd, k):  # noqa: ANN001, ANN202 - S, e, kx, kv, r, L / l0 at the linearisation point
    d, w = nodes[k + 1] - nodes[k], vel[k + 1] - vel[k]
    l0, l0d = (s, sd) if k == 0 else (h, 0.0)
    L = float(np.linalg.norm(d))
    e = d / L
    Ld = float(e @ w)
    S = kelvin_voigt_stress((L - l0) / l0, (Ld - (L / l0) * l0d) / l0, EA, C)
    return S, e, (EA - C * l0d / l0) / l0, C / l0, C / (l0 * L) * (w - Ld * e), L / l0


def _stage_residual(nodes, vel, h, s, sd, g, mb, r, x, ends, ds, dsd, held=None):  # noqa: ANN001, ANN202
    """x - r - g f_I(x) on the beads' rows, f_I the clipped linearised tensions max(0, S_n + dS) - T_n (``held``:
    the linear map on that taut set, dS alone); and the would-be tensions S_n + dS."""
    n = nodes.shape[0] - 2
    dpf, dvf, dpa, dva = ends
    xX, xV = x[: 3 * n].reshape(n, 3), x[3 * n:].reshape(n, 3)
    F, Snew = np.zeros((n + 2, 3)), np.empty(n + 1)
    for k in range(n + 1):
        S, e, kx, kv, rot, onep = _segment(nodes, vel, h, s, sd, k)
        dd = (dpa if k == n else xX[k]) - (dpf if k == 0 else xX[k - 1])
        dw = (dva if k == n else xV[k]) - (dvf if k == 0 else xV[k - 1])
        dsk, dsdk = (ds, dsd) if k == 0 else (0.0, 0.0)
        dS = kx * (e @ dd - onep * dsk) + kv * (e @ dw - onep * dsdk) + rot @ dd
        Snew[k] = S + dS
        dT = (dS if held[k] else 0.0) if held is not None else max(0.0, S + dS) - max(0.0, S)
        F[k] += dT * e
        F[k + 1] -= dT * e
    res = np.r_[(xX - r[: 3 * n].reshape(n, 3) - g * xV).ravel(),
                (xV - r[3 * n:].reshape(n, 3) - g / mb * F[1:-1]).ravel()]
    return res, Snew, np.abs(g / mb * F[1:-1]).max()


def test_the_stage_taut_set_follows_the_rotation_term_and_the_filter_is_its_linear_map():
    n, h, g = 8, 1.0, 5e-4
    mb = 2.9e-3 * h
    law = law_vector("kelvin_voigt", EA)
    flips = 0
    for seed in range(8):
        for s, sd, ds, dsd in ((h, 0.0, 0.0, 0.0), (1.2 * h, 0.3, 1e-4, -1e-4)):
            rng = np.random.default_rng(seed)
            nodes = np.zeros((n + 2, 3))  # segments within ~4 N of slack, kinked, beads moving sideways ~0.5 m/s
            nodes[:, 0] = np.cumsum(np.r_[0.0, s * (1 + 2e-4 * rng.standard_normal()),
                                          h * (1 + 2e-4 * rng.standard_normal(n))])
            nodes[1:-1, 1:] = 0.05 * rng.standard_normal((n, 2))
            vel = np.zeros((n + 2, 3))
            vel[1:-1] = 0.5 * rng.standard_normal((n, 3))
            vel[1:-1, 0] *= 1e-3
            X, V = nodes[1:-1].copy(), vel[1:-1].copy()
            y = np.r_[X.ravel(), V.ravel()]
            jac = np.zeros(chain_jac_size(n))
            chain_linearise(nodes[0], vel[0], nodes[-1], vel[-1], X, V, s, sd, h, EA, C, law, 0, y, 6 * n, 6 * n,
                            n, 0, mb, jac)
            r = np.r_[1e-3 * rng.standard_normal(3 * n), np.zeros(3 * n)]
            ends = tuple(1e-5 * rng.standard_normal(3) for _ in range(4))
            x = r.copy()
            chain_solve(g, jac, r, x, *ends, ds, dsd)
            res, Snew, scale = _stage_residual(nodes, vel, h, s, sd, g, mb, r, x, ends, ds, dsd)
            S0 = np.array([_segment(nodes, vel, h, s, sd, k)[0] for k in range(n + 1)])
            flips += int(np.sum((S0 > 0) != (Snew > 0)))
            assert np.abs(res).max() < 1e-9 * scale, (seed, s)
            # the error filter: the linear map of the last stage's taut set
            e = np.r_[1e-7 * rng.standard_normal(6 * n)]
            ef = e.copy()
            chain_solve(-g, jac, e, ef, *ends, ds, dsd)
            res, _, scale = _stage_residual(nodes, vel, h, s, sd, g, mb, e, ef, ends, ds, dsd, held=Snew > 0)
            assert np.abs(res).max() < 1e-9 * max(scale, np.abs(ef).max()), (seed, s)
    assert flips >= 3  # the stages do change the taut set (the test is not vacuous)
