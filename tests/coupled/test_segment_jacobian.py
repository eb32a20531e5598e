"""The exact 3x3 Jacobian of a Kelvin-Voigt segment (:func:`kelvin_voigt_segment_jacobian`, written here from its
derivation), checked against an independent reference: the central finite difference of the chain's own forces
(:func:`oedipus_ros.coupled.line.chain_forces`, the one copy of the tension law) on a small taut chain that bends and
whose beads move sideways relative to each other (the state after a spool stop, where the frozen-direction rank-1
linearisation of the IMEX stiff part leaves the dashpot's direction dependence explicit).

The same finite difference shows what the rank-1 blocks kx e e^T (positions) miss: the geometric stiffness and the
dashpot rotation term, each far above the difference's error; the velocity blocks (c / l0) e e^T are exact. The
stage solve (:func:`oedipus_ros.coupled.line.chain_solve`) carries the axial and the rotation terms (the geometric
stiffness stays explicit): checked against a dense solve of the stage equation with those blocks.
"""

from __future__ import annotations

import numpy as np

from oedipus_ros.coupled.line import chain_forces, chain_jac_size, chain_linearise, chain_solve, kelvin_voigt_stress
from oedipus_ros.coupled.line_law import law_vector

EA, TAU = 2.0e4, 0.05
C = EA * TAU


def kelvin_voigt_segment_jacobian(d, w, l0: float, l0d: float):  # noqa: ANN001, ANN201 - (Kx, Kv), each (3, 3)
    """The exact Jacobian of a Kelvin-Voigt tension-only segment's force on its node a, f = max(0, S) e (N), with
    d = x_b - x_a its relative position (m), w = v_b - v_a its relative velocity (m/s), l0, l0d its unstretched
    length (m) and rate (m/s), S = EA eps + c epsdot: Kx = df/dd (N/m), Kv = df/dw (N s/m). Taut (S > 0), with
    L = |d|, e = d / L, P = I - e e^T, w_t = P w:

        Kx = kx e e^T + (S / L) P + (c / (l0 L)) e w_t^T,   kx = (EA - c l0d / l0) / l0,    Kv = (c / l0) e e^T

    (the axial stiffness, the geometric stiffness, and the dashpot's dependence on the direction through
    Ldot = e . w: de/dd = P / L); slack (S <= 0): both 0."""
    L = float(np.linalg.norm(d))
    e = d / L
    Ld = float(e @ w)
    eps = (L - l0) / l0
    S = kelvin_voigt_stress(eps, (Ld - (1.0 + eps) * l0d) / l0, EA, C)
    if S <= 0.0:
        return np.zeros((3, 3)), np.zeros((3, 3))
    E = np.outer(e, e)
    kx = (EA - C * l0d / l0) / l0
    Kx = kx * E + S / L * (np.eye(3) - E) + C / (l0 * L) * np.outer(e, w - Ld * e)
    return Kx, C / l0 * E


def _taut_chain(n: int, seed: int):
    """A bent chain of n beads between pf = 0 and pa on x, every segment stretched ~2 % (tension ~400 N, its rate
    term at most ~1e2 N): node positions (n + 2, 3) and velocities, unstretched lengths h (spool end s, rate sd)."""
    rng = np.random.default_rng(seed)
    h = 1.0
    nodes = np.zeros((n + 2, 3))
    nodes[:, 0] = np.arange(n + 2) * h * 1.02
    nodes[1:-1, 1:] = 0.05 * rng.standard_normal((n, 2))  # kinks of a few degrees
    vel = np.zeros((n + 2, 3))
    vel[1:-1] = 2.0 * rng.standard_normal((n, 3))  # sideways relative velocities ~ m/s
    vel[1:-1, 0] *= 1e-3  # keep the strain rate small: every segment stays taut
    return nodes, vel, h, h, 0.05


def _bead_forces(nodes, vel, h, s, sd, law):  # noqa: ANN001, ANN202 - the beads' forces (n, 3), N
    n = nodes.shape[0] - 2
    F, T = np.empty((n + 2, 3)), np.empty(n + 1)
    none = np.zeros(1)
    chain_forces(nodes[0], vel[0], nodes[-1], vel[-1], nodes[1:-1].copy(), vel[1:-1].copy(), s, sd, h, EA, C, law,
                 0, none, 0, 0, none, 0, 0, F, T)
    assert np.all(T > 0.0), "the test state must be taut"
    return F[1:-1].copy()


def _finite_difference(nodes, vel, h, s, sd, law, wrt):  # noqa: ANN001, ANN202 - dF_beads / d(X or V), (3n, 3n)
    n = nodes.shape[0] - 2
    J = np.empty((3 * n, 3 * n))
    step = 1e-6 if wrt == "X" else 1e-5
    for j in range(n):
        for i in range(3):
            plus, minus = (nodes.copy(), vel.copy()), (nodes.copy(), vel.copy())
            which = 0 if wrt == "X" else 1
            plus[which][j + 1, i] += step
            minus[which][j + 1, i] -= step
            J[:, 3 * j + i] = ((_bead_forces(*plus, h, s, sd, law) - _bead_forces(*minus, h, s, sd, law)).ravel()
                               / (2 * step))
    return J


def _assembled(nodes, vel, h, s, sd, keep=("axial", "geometric", "rotation"), cut=True):  # noqa: ANN001, ANN202
    """dF_beads / dX and dF_beads / dV from the per-segment blocks: segment k (node a = k, b = k + 1) pulls a by +f,
    b by -f, f a function of d = x_b - x_a, so dF_a/dx_b = K, dF_a/dx_a = -K, dF_b/dx_b = -K, dF_b/dx_a = K.
    ``keep``: which terms of Kx to keep (the rank-1 linearisation keeps "axial" only); ``cut`` false: over all the
    nodes, the attachment points' columns and rows included."""
    n = nodes.shape[0] - 2
    JX, JV = np.zeros((3 * n + 6, 3 * n + 6)), np.zeros((3 * n + 6, 3 * n + 6))  # over all nodes, ends cut below
    for k in range(n + 1):
        d, w = nodes[k + 1] - nodes[k], vel[k + 1] - vel[k]
        l0, l0d = (s, sd) if k == 0 else (h, 0.0)
        Kfull, Kv = kelvin_voigt_segment_jacobian(d, w, l0, l0d)
        e = d / np.linalg.norm(d)
        E = np.outer(e, e)
        P = np.eye(3) - E
        # its documented terms by projection (P Kx E = 0): axial E Kx E = kx e e^T (the rank-1 block of the stiff
        # part), geometric P Kx P = (S / L) P, rotation E Kx P = (c / (l0 L)) e w_t^T
        terms = dict(axial=E @ Kfull @ E, geometric=P @ Kfull @ P, rotation=E @ Kfull @ P)
        kept = sum(terms[name] for name in keep)
        for blocks, K in ((JX, kept), (JV, Kv)):
            a, b = 3 * k, 3 * (k + 1)
            blocks[a: a + 3, b: b + 3] += K
            blocks[a: a + 3, a: a + 3] -= K
            blocks[b: b + 3, b: b + 3] -= K
            blocks[b: b + 3, a: a + 3] += K
    if not cut:
        return JX, JV
    beads = slice(3, 3 * n + 3)
    return JX[beads, beads], JV[beads, beads]


def test_the_full_segment_jacobian_matches_the_finite_difference_and_the_rank_one_does_not():
    """5 beads, random bent taut state with sideways bead velocities: the assembled 3x3 blocks agree with the central
    difference of chain_forces to 1e-6 of its scale; the rank-1 position blocks (axial only), and the axial plus
    geometric blocks (the dashpot rotation term left out), miss it by more than 1e3 times that."""
    law = law_vector("kelvin_voigt", EA)
    for seed in range(3):
        nodes, vel, h, s, sd = _taut_chain(5, seed)
        fdX = _finite_difference(nodes, vel, h, s, sd, law, "X")
        fdV = _finite_difference(nodes, vel, h, s, sd, law, "V")
        JX, JV = _assembled(nodes, vel, h, s, sd)
        scale = np.abs(fdX).max()
        assert np.abs(JX - fdX).max() < 1e-6 * scale
        assert np.abs(JV - fdV).max() < 1e-6 * np.abs(fdV).max()
        rank_one, _ = _assembled(nodes, vel, h, s, sd, keep=("axial",))
        no_rotation, _ = _assembled(nodes, vel, h, s, sd, keep=("axial", "geometric"))
        assert np.abs(rank_one - fdX).max() > 1e-3 * scale
        assert np.abs(no_rotation - fdX).max() > 1e-3 * scale


def test_the_stage_solve_carries_the_axial_and_rotation_blocks():
    """The IMEX stage equation x = r + g f_I(y_n + x) on the bent chain with sideways velocities, every segment
    taut, f_I linear: the bead rows' forces JX dX + JV dV (+ the attachment points' columns times their stage
    displacements and velocity changes), JX the axial and rotation blocks, JV the exact velocity blocks. chain_solve
    agrees with a dense solve of that 6n system to 1e-9 of |x| (round-off), with the ends moved sideways; the dense
    solve with the rotation term left out (the rank-1 blocks) differs by far more (both printed)."""
    n, g = 5, 5e-4
    law = law_vector("kelvin_voigt", EA)
    rng = np.random.default_rng(7)
    for seed in range(3):
        nodes, vel, h, s, sd = _taut_chain(n, seed)
        mb = 2.9e-3 * h
        X, V = nodes[1:-1].copy(), vel[1:-1].copy()
        y = np.concatenate([X.ravel(), V.ravel()])
        jac = np.zeros(chain_jac_size(n))
        chain_linearise(nodes[0], vel[0], nodes[-1], vel[-1], X, V, s, sd, h, EA, C, law, 0, y, 6 * n, 6 * n, n, 0,
                        mb, jac)
        r = 1e-7 * rng.standard_normal(6 * n)
        dpf, dvf, dpa, dva = (1e-7 * rng.standard_normal(3) for _ in range(4))
        x = r.copy()
        chain_solve(g, jac, r, x, dpf, dvf, dpa, dva, 0.0, 0.0)

        def dense(keep):  # noqa: ANN001, ANN202 - the stage equation's solution with the blocks ``keep``
            JX, JV = _assembled(nodes, vel, h, s, sd, keep=keep, cut=False)
            b, ends = slice(3, 3 * n + 3), np.r_[0:3, 3 * n + 3: 3 * n + 6]
            known = JX[b][:, ends] @ np.r_[dpf, dpa] + JV[b][:, ends] @ np.r_[dvf, dva]
            # x_X - g x_V = r_X;  x_V - (g / mb) (JX x_X + JV x_V) = r_V + (g / mb) known
            A = np.block([[np.eye(3 * n), -g * np.eye(3 * n)],
                          [-(g / mb) * JX[b, b], np.eye(3 * n) - (g / mb) * JV[b, b]]])
            return np.linalg.solve(A, r + np.r_[np.zeros(3 * n), (g / mb) * known])

        full, rank_one = dense(("axial", "rotation")), dense(("axial",))
        err = np.abs(x - full).max() / np.abs(x).max()
        miss = np.abs(rank_one - full).max() / np.abs(x).max()
        print(f"\nseed {seed}: |x| {np.abs(x).max():.2e}; chain_solve against the dense solve {err:.1e} of |x|; "
              f"the rank-1 blocks' solve differs by {miss:.1e}")
        assert err < 1e-9
        assert miss > 1e-2
