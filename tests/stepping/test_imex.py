"""The compiled IMEX integrator (method ``IMEX``, :mod:`oedipus_ros.stepping.imex`) against independent results.

- The tableau (ARK4(3)6L[2]SA, Kennedy & Carpenter 2003): the order conditions of an additive Runge-Kutta pair up
  to order 4 for every colouring of the trees (explicit/implicit coefficients mixed), order 3 for the embedded
  weights, the implicit part's L-stability (R(inf) = 0).
- Convergence order on a stiff oscillator with a manufactured exact solution (x, v) = (sin t, cos t):
  x' = v, v' = -w^2 x - 2 zeta w v - x^3 + s(t), the linear oscillator the implicit part, the cubic and the source
  explicit: fixed steps halved, the error at t = 2 falls by 2^4 per halving; in the stiff regime (w = 1e4, h w
  up to 400) it stays stable and converges at order 2 (the ESDIRK part's stage order, as Prothero-Robinson-type
  problems show), provided the explicit state that drives the stiff part does so through f_I.
- A model without the stiff part is refused with one line.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pytest

from oedipus_ros.errors import ParameterError
from oedipus_ros.stepping import COMPILED, IMEX, Model, Stepper
from oedipus_ros.stepping.imex import TABLEAU
from oedipus_ros.stepping.jit import RHS, njit


@dataclass(frozen=True)
class Opts:
    method: str
    rtol: float = 1e-8
    atol: float = 1e-10
    max_step: float = np.inf


def test_the_tableau_meets_the_additive_order_conditions():
    """Order 4 for every mix of the explicit (E) and implicit (I) matrices in the trees' conditions (b^E = b^I,
    c^E = c^I = the row sums of both); the embedded weights order 3; the ESDIRK part L-stable."""
    AE, AI, b, bh, c = TABLEAU
    np.testing.assert_allclose(AE.sum(1), c, atol=1e-14)
    np.testing.assert_allclose(AI.sum(1), c, atol=1e-14)
    assert np.all(np.triu(AE) == 0) and np.all(np.triu(AI, 1) == 0)
    for w, order in ((b, 4), (bh, 3)):
        conds = [(w.sum(), 1.0), (w @ c, 1 / 2), (w @ c**2, 1 / 3), (w @ c**3, 1 / 4)]
        for X in (AE, AI):
            conds += [(w @ X @ c, 1 / 6), (w @ (c * (X @ c)), 1 / 8), (w @ X @ c**2, 1 / 12)]
            for Y in (AE, AI):
                conds += [(w @ X @ Y @ c, 1 / 24)]
        need = {4: len(conds), 3: 3}[order]  # order 3: the first three conditions plus w X c = 1/6
        got = [abs(a - e) for a, e in conds[:need]]
        if order == 3:
            got += [abs(w @ X @ c - 1 / 6) for X in (AE, AI)]
        assert max(got) < 1e-12, (order, got)
    # L-stability: R(z) = det(I - z A + z 1 b^T) / det(I - z A) falls like 1/z (9.33 / |z| measured)
    for z in (-1e4, -1e8):
        R = np.linalg.det(np.eye(6) - z * AI + z * np.outer(np.ones(6), b)) / np.linalg.det(np.eye(6) - z * AI)
        assert abs(R * z) < 10.0, (z, R)


# the oscillator, y = [theta, x, v] (theta' = 1, the phase of the source: an explicit state driving the stiff part);
# p = [w^2, 2 zeta w, 1: the source's stiff part in f_I (0: in f_E)]
@njit(cache=True)
def _stiff_source(theta, p) -> float:  # noqa: ANN001 - the part of the source of size w^2
    return p[0] * math.sin(theta) + p[1] * math.cos(theta)


@njit(RHS, cache=True)
def _oscillator(t, y, p, work, dy) -> None:  # noqa: ANN001
    s = math.sin(y[0])
    dy[0] = 1.0
    dy[1] = y[2]
    dy[2] = -p[0] * y[1] - p[1] * y[2] - y[1] ** 3 + _stiff_source(y[0], p) + (-s + s**3)


@njit(RHS, cache=True)
def _oscillator_linearise(t, y, p, work, jac) -> None:  # noqa: ANN001 - f_I = A (x, v) + source(theta) terms
    jac[0] = y[0]


@njit(RHS, cache=True)
def _oscillator_solve(g, p, jac, r, x) -> None:  # noqa: ANN001 - x = r + g f_I(y_n + x)
    g = abs(g)
    x[0] = r[0]  # the explicit state
    forcing = 0.0
    if p[2] != 0.0:
        forcing = _stiff_source(jac[0] + x[0], p) - _stiff_source(jac[0], p)
    a, b, c, d = 1.0, -g, g * p[0], 1.0 + g * p[1]  # I - g A, A = [[0, 1], [-w^2, -2 zeta w]]
    r1, r2 = r[1], r[2] + g * forcing
    det = a * d - b * c
    x[1] = (d * r1 - b * r2) / det
    x[2] = (a * r2 - c * r1) / det


class Oscillator(Model):
    """The split oscillator; ``implicit_source``: the source's stiff part, a function of the explicit phase
    state, is in f_I (its response solved exactly at each stage), else in f_E."""

    rhs = staticmethod(_oscillator)
    stiff_linearise = staticmethod(_oscillator_linearise)
    stiff_solve = staticmethod(_oscillator_solve)

    def __init__(self, w: float, zeta: float, implicit_source: bool = True) -> None:
        self.p = np.array([w * w, 2 * zeta * w, 1.0 if implicit_source else 0.0])

    def stiff_work_for(self, y):  # noqa: ANN001, ANN201
        return np.zeros(1)


def _error_at_2(w: float, zeta: float, n: int, implicit_source: bool = True) -> float:
    """|y(2) - (sin 2, cos 2)| with n fixed steps (the tolerances loose, every step landing on a sample)."""
    T = 2.0
    times = T * np.arange(1, n + 1) / n
    st = Stepper(Oscillator(w, zeta, implicit_source), np.array([0.0, 0.0, 1.0]), 0.0,
                 Opts(IMEX, rtol=1e6, atol=1e6, max_step=T / n * (1 + 1e-9)))
    st.h = T / n
    y = st.advance_to(T, times).y[-1]
    return float(np.hypot(y[1] - math.sin(T), y[2] - math.cos(T)))


def test_fourth_order_convergence_on_a_split_oscillator():
    """w = 5 (both parts of the split matter): the error falls by ~16 per halving of the step (observed orders
    4.14, 4.06, 4.03 between 80, 160, 320 and 640 steps: 4 approached from above)."""
    errs = [_error_at_2(5.0, 0.1, n) for n in (80, 160, 320, 640)]
    orders = [math.log2(a / b) for a, b in zip(errs, errs[1:])]
    print("\nnon-stiff errors", " ".join(f"{e:.2e}" for e in errs), "orders", " ".join(f"{o:.2f}" for o in orders))
    assert all(3.9 < o < 4.5 for o in orders) and orders[-1] < 4.2, orders


def test_stiff_regime_is_stable_and_converges():
    """w = 1e4, zeta = 0.5 (decay rate 5e3 1/s), steps h w = 400 .. 50 (an explicit method is unstable beyond
    h w ~ 3): stable, the error 1.7e-5 at h w = 400 and falling at order 2 (measured 1.93, 1.97, 2.00: the stiff
    limit is governed by the ESDIRK part's stage order 2); with the source's stiff part in f_E instead it is 15 at
    h w = 400 and 0.24 at 50 (the reason the stiff part's response to explicit states belongs in f_I). The
    adaptive run at rtol 1e-8 meets 1e-6 with a tenth of DOP853C's evaluations."""
    errs = [_error_at_2(1e4, 0.5, n) for n in (50, 100, 200, 400)]
    orders = [math.log2(a / b) for a, b in zip(errs, errs[1:])]
    bare = [_error_at_2(1e4, 0.5, n, implicit_source=False) for n in (50, 400)]
    print("\nstiff errors", " ".join(f"{e:.2e}" for e in errs), "orders", " ".join(f"{o:.2f}" for o in orders),
          f"; the source in f_E at 50, 400 steps: {bare[0]:.2e} {bare[1]:.2e}")
    assert all(o > 1.8 for o in orders) and errs[0] < 1e-4, (errs, orders)
    assert bare[0] > 1.0 and bare[1] > 100 * errs[-1]
    runs = {}
    for method in (IMEX, COMPILED):
        st = Stepper(Oscillator(1e4, 0.5), np.array([0.0, 0.0, 1.0]), 0.0, Opts(method, rtol=1e-8, atol=1e-10))
        y = st.advance_to(2.0).y[-1]
        runs[method] = (float(np.hypot(y[1] - math.sin(2.0), y[2] - math.cos(2.0))), st.n_rhs)
    print("adaptive (error, evaluations):", runs)
    assert runs[IMEX][0] < 1e-6 and runs[IMEX][1] * 10 < runs[COMPILED][1], runs


@njit(RHS, cache=True)
def _decay(t, y, p, work, dy) -> None:  # noqa: ANN001
    dy[0] = -y[0]


class NoStiffPart(Model):
    rhs = staticmethod(_decay)
    label = "decay test"

    def __init__(self) -> None:
        self.p = np.zeros(1)


def test_a_model_without_a_stiff_part_refuses_imex_in_one_line():
    with pytest.raises(ParameterError, match=r"^method IMEX needs a model with a stiff part .*decay test has none"):
        Stepper(NoStiffPart(), np.array([1.0]), 0.0, Opts(IMEX))
