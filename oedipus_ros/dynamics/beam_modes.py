"""Clamped-free Euler-Bernoulli beam modes, evaluated without cancellation.

The n-th mode of a uniform cantilever, with xi = s / l in [0, 1], is

    phi_n(xi) = cosh(lam xi) - cos(lam xi) - sigma_n (sinh(lam xi) - sin(lam xi)),
    sigma_n = (sinh lam - sin lam) / (cosh lam + cos lam),

where lam = lam_n solves 1 + cos(lam) cosh(lam) = 0. The shapes are
normalised so that the integral of phi_n^2 over [0, 1] is 1 and phi_n(1) = 2 (-1)^(n+1).

Written as above, ``cosh - sigma sinh`` loses all significant digits for
lam >~ 18 (mode 6 and up) because both terms grow like exp(lam) and cancel.
We evaluate the hyperbolic part as

    cosh x - sigma sinh x = 1/2 [ e^x (1 - sigma) + e^-x (1 + sigma) ],

with ``e^x (1 - sigma)`` rewritten through e^(x - lam) <= 1 so nothing overflows
or cancels, which keeps every derivative accurate to rounding for any mode count.
"""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np
from numpy.typing import ArrayLike, NDArray


def _sech(x: float) -> float:
    e = math.exp(-x)
    return 2.0 * e / (1.0 + e * e)


@lru_cache(maxsize=None)
def _eigenvalues(n: int) -> tuple[float, ...]:
    # cos(lam) + sech(lam) = 0 is the well-conditioned form of 1 + cos cosh = 0;
    # each interval ((k-1) pi, k pi) holds exactly one root, where f changes sign.
    # Bisection to the last representable bit (instead of scipy.optimize.brentq, whose import
    # costs ~0.3 s of every process's start-up; ~60 halvings per root, microseconds).
    def f(lam: float) -> float:
        return math.cos(lam) + _sech(lam)

    roots = []
    for k in range(1, n + 1):
        lo, hi = max((k - 1) * math.pi, 1e-6), k * math.pi
        f_lo = f(lo)
        for _ in range(200):
            mid = 0.5 * (lo + hi)
            if mid in (lo, hi):
                break
            f_mid = f(mid)
            if f_mid == 0.0:
                lo = hi = mid
                break
            if (f_mid > 0.0) == (f_lo > 0.0):
                lo, f_lo = mid, f_mid
            else:
                hi = mid
        roots.append(0.5 * (lo + hi))
    return tuple(roots)


def clamped_free_eigenvalues(n: int) -> NDArray[np.float64]:
    """First ``n`` roots lam_n of 1 + cos(lam) cosh(lam) = 0 (dimensionless).

    The natural frequencies of a uniform cantilever without tip mass are
    omega_n = lam_n^2 sqrt(EI / (rho l^4)) in rad/s.
    """
    if n < 0:
        raise ValueError(f"number of modes must be >= 0, got {n}")
    return np.array(_eigenvalues(int(n)), dtype=float)


def clamped_free_shapes(
    xi: ArrayLike, n: int, derivative: int = 0
) -> NDArray[np.float64]:
    """Mode shapes (or their xi-derivatives) at points ``xi``.

    Parameters
    ----------
    xi:
        Non-dimensional positions along the boom, 0 at the root, 1 at the tip.
    n:
        Number of modes.
    derivative:
        0..3: order of the derivative d^k phi / d xi^k.

    Returns
    -------
    Array of shape ``(n, len(xi))``.
    """
    if derivative not in (0, 1, 2, 3):
        raise ValueError(f"derivative must be 0..3, got {derivative}")
    x_nd = np.atleast_1d(np.asarray(xi, dtype=float))
    lam = clamped_free_eigenvalues(n)[:, None]
    x = lam * x_nd[None, :]
    elam = np.exp(-lam)
    sin_l, cos_l = np.sin(lam), np.cos(lam)
    # sigma = (sinh - sin) / (cosh + cos), written with e^-lam to stay finite.
    den = 1.0 + elam**2 + 2.0 * cos_l * elam  # = 2 e^-lam (cosh + cos)
    sigma = (1.0 - elam**2 - 2.0 * sin_l * elam) / den
    # e^x (1 - sigma) = 2 e^(x - lam) (e^-lam + cos lam + sin lam) / den
    grow = 2.0 * np.exp(x - lam) * (elam + cos_l + sin_l) / den
    decay = np.exp(-x) * (1.0 + sigma)
    even = 0.5 * (grow + decay)  # cosh x - sigma sinh x
    odd = 0.5 * (grow - decay)  # sinh x - sigma cosh x
    s, c = np.sin(x), np.cos(x)
    if derivative == 0:
        val = even - c + sigma * s
    elif derivative == 1:
        val = odd + s + sigma * c
    elif derivative == 2:
        val = even + c - sigma * s
    else:
        val = odd - s - sigma * c
    return val * lam**derivative
