"""Compiled elementwise parts of the cone model (:func:`.estimators._model`), cached by numba.

The fit evaluates the model field and its Jacobian ~50 times per start and window (198 solves
per aft flight); as numpy expressions that is ~70 array operations of 400 elements each per
evaluation, mostly call overhead. These loops compute the same IEEE products, sums and
negations in the same order per element (numba without fastmath: no contraction into fused
multiply-adds, no reassociation), so the same bits; the sines and cosines stay numpy's
(``tests/nodes/test_fast_paths.py`` checks both against the numpy expressions).
"""

from __future__ import annotations

import numpy as np

try:
    from numba import njit
except ImportError:  # pragma: no cover - numba is a dependency; plain Python keeps it importable
    def njit(*args, **kwargs):  # type: ignore[no-redef]
        if args and callable(args[0]):
            return args[0]
        return lambda f: f


@njit(cache=True)
def cone_field(S: np.ndarray, C: np.ndarray) -> np.ndarray:  # pragma: no cover - compiled
    """Model field m (N, 3) from the rows (theta, beta, phi, psi) of sin ``S`` and cos ``C`` (4, N):
    Rz(-psi) Rx(-theta) (sin b cos phi, -sin b sin phi, cos b)."""
    n = S.shape[1]
    m = np.empty((n, 3))
    for k in range(n):
        s, sb, sph, sps = S[0, k], S[1, k], S[2, k], S[3, k]
        c, cb, cph, cps = C[0, k], C[1, k], C[2, k], C[3, k]
        v0 = sb * cph
        v1 = -sb * sph
        v2 = cb
        vy = c * v1 + s * v2
        vz = -s * v1 + c * v2
        m[k, 0] = cps * v0 + sps * vy
        m[k, 1] = -sps * v0 + cps * vy
        m[k, 2] = vz
    return m


@njit(cache=True)
def cone_jacobian(S: np.ndarray, C: np.ndarray, m: np.ndarray, tau: np.ndarray) -> np.ndarray:  # pragma: no cover
    """Jacobian (N, 3, 8) of the model field with respect to
    p = [theta, beta, phi0, phidot, psi0, psidot, thetadot, betadot] (see estimators._model)."""
    n = S.shape[1]
    J = np.empty((n, 3, 8))
    for k in range(n):
        s, sb, sph, sps = S[0, k], S[1, k], S[2, k], S[3, k]
        c, cb, cph, cps = C[0, k], C[1, k], C[2, k], C[3, k]
        t = tau[k]
        w1y = -sb * sph
        w1z = cb
        w2y = c * w1y + s * w1z
        w2z = -s * w1y + c * w1z
        J[k, 0, 0] = sps * w2z
        J[k, 1, 0] = cps * w2z
        J[k, 2, 0] = -w2y
        # d/dbeta: Rz(-psi) Rx(-theta) (cos b cos phi, -cos b sin phi, -sin b)
        v0 = cb * cph
        v1 = -cb * sph
        v2 = -sb
        vy = c * v1 + s * v2
        vz = -s * v1 + c * v2
        J[k, 0, 1] = cps * v0 + sps * vy
        J[k, 1, 1] = -sps * v0 + cps * vy
        J[k, 2, 1] = vz
        # d/dphi: Rz(-psi) Rx(-theta) (-sin b sin phi, -sin b cos phi, 0)
        v0 = -sb * sph
        v1 = -sb * cph
        v2 = 0.0
        vy = c * v1 + s * v2
        vz = -s * v1 + c * v2
        d0 = cps * v0 + sps * vy
        d1 = -sps * v0 + cps * vy
        d2 = vz
        J[k, 0, 2] = d0
        J[k, 1, 2] = d1
        J[k, 2, 2] = d2
        J[k, 0, 3] = d0 * t
        J[k, 1, 3] = d1 * t
        J[k, 2, 3] = d2 * t
        e0 = m[k, 1]
        e1 = -m[k, 0]
        e2 = 0.0
        J[k, 0, 4] = e0
        J[k, 1, 4] = e1
        J[k, 2, 4] = e2
        J[k, 0, 5] = e0 * t
        J[k, 1, 5] = e1 * t
        J[k, 2, 5] = e2 * t
        J[k, 0, 6] = J[k, 0, 0] * t
        J[k, 1, 6] = J[k, 1, 0] * t
        J[k, 2, 6] = J[k, 2, 0] * t
        J[k, 0, 7] = J[k, 0, 1] * t
        J[k, 1, 7] = J[k, 1, 1] * t
        J[k, 2, 7] = J[k, 2, 1] * t
    return J
