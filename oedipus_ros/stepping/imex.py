"""The compiled IMEX integrator (method ``IMEX``): Kennedy & Carpenter's ARK4(3)6L[2]SA on a Jacobian split.

The problem. The resolved beaded line's explicit step is held by its axial waves (segment frequency ~2c/h,
c = sqrt(EA / rho) ~ 2.6 km/s: ~5900 rad/s at h = 0.94 m), while everything the study reports lives below
~60 rad/s. An implicit method over the whole state (scipy's Radau / BDF on a sparse finite-difference
Jacobian) pays Python per step and a sparse LU of the whole system; the explicit compiled DOP853 pays ~12
evaluations per ~0.5 ms step.

The split. A model that offers the capability (:class:`.stepper.Model`: ``stiff_linearise``,
``stiff_solve``) gives, at the start of every step (t_n, y_n), its stiff part f_I, linearised there, and the
solve of the implicit stage equation z = r + g f_I(y_n + z). The step integrates

    y' = [f(y) - f_I(y)]  +  f_I(y),      f_I(y_n) = 0
         explicit part f_E  implicit part

with an additive Runge-Kutta method: the split is exact (f_E + f_I = f for every y) and both parts are smooth
within the step, so the method keeps its order whatever the linearisation; it only decides which modes are
stable at a long step. f_I is J_n (y_s - y_n,s) in the stiff states s (for the beaded line: the beads and the
segments' internal states), plus the stiff states' response to the other states (the explicit ones e, whose
rows of f_I are 0) through a known function of them, G(y_e) - G(y_n,e) (for the beaded line: the segments next
to the payloads pulled by the attachment points, and the spool-end segment by the pay-out). The stage equation
is then block triangular: z_e = r_e, then (I - g J_n) z_s = r_s + g (G(y_n,e + z_e) - G(y_n,e)), one linear
solve with the same matrix at every stage (one factorisation per step attempt, no Newton iteration). The second
term matters: an explicit state that drives a stiff part through a stiff coupling is what IMEX schemes handle
worst (the explicit stage values of a stiff source of size ~|J| h put the stiff components off their slow
manifold, and the update multiplies that by |J|). On the stiff test oscillator of tests/stepping/test_imex.py
(w = 1e4, its source driven by an explicit phase state): an error of 15 at h w = 400 with the source in f_E
(measured there) against 1.7e-5 with it in f_I.

Since b^E = b^I, the solution is y_n + h sum b_j f(Z_j) and the error estimate h sum (b_j - bhat_j) f(Z_j),
filtered by (I - gamma h J)^-1 (Shampine's filter, as in Hairer & Wanner's RADAU5: it keeps the embedded
method's error on the damped stiff modes from rejecting steps the L-stable main method takes correctly): one
more solve, called with -gamma h, which asks the model for the linear map of its last stage solve (the
explicit rows pass through, the stiff ones see their response to the explicit rows' error; for the beaded
line, with the taut set of the step's last stage held).

The scheme: ARK4(3)6L[2]SA (C. A. Kennedy, M. H. Carpenter, "Additive Runge-Kutta schemes for
convection-diffusion-reaction equations", Appl. Numer. Math. 44 (2003) 139-181, tables of ARK4(3)6L[2]SA-ERK and
-ESDIRK; the coefficients as SUNDIALS ARKODE carries them, ARKODE_ARK436L2SA_ERK_6_3_4 / _DIRK_6_3_4, checked
here against the order conditions by tests/stepping/test_imex.py): 6 stages, order 4 with an embedded order 3,
the implicit part an L-stable, stiffly accurate ESDIRK (gamma = 1/4; first stage explicit, so stage 1 is the
previous step's end evaluation). Why this one (reasoned, not measured against the others): the coupled runs'
rtol 1e-7 favours order 4 over the third-order ARK3(2)4L[2]SA (the step at a given error grows like
rtol^(1 / (order + 1)); 5 evaluations + 6 solves per step against 3 + 4), and the fifth-order
ARK5(4)8L[2]SA costs 7 + 8 per step for a step the explicit part's stability (the transverse waves and boom
modes, up to ~60 rad/s) caps anyway; the pair is L-stable and stiffly accurate in its implicit part, which the
stiff axial modes need. Measured against DOP853C and Radau on the resolved line: benchmarks/bench_line.py,
docs/COUPLED.md ("The IMEX method for the resolved line": 2.2x DOP853C with the Zener law, 4.7x Radau with
Kelvin-Voigt, over 5 s after the first spool stop; 2.3x DOP853C (Zener) and 4.3x BDF (Kelvin-Voigt) over 20 s
of deployment; 10-15x DOP853C while the line is taut, about its cost while
the line is slack and snatching).

Everything else is the compiled DOP853's (:mod:`.dop853`): the calling convention of :mod:`.jit` (the two stiff
functions have the same signature as a right-hand side: ``linearise(t, y, p, work, jac)`` on the work the
right-hand side at (t, y) left, ``solve(g, p, jac, r, x)``), steps shortened to land on each output time, scipy's
error norm (RMS of err / (atol + rtol max(|y|, |y_new|))) and controller (safety 0.9, factor in [0.2, 5],
exponent -1/4 for the embedded order 3, no increase right after a rejection), events evaluated after every
accepted step on the work of the evaluation at its end, their roots located by the same Brent iteration
(:func:`.dop853.brent_next`) on states re-integrated by one step from the step's start.
"""

from __future__ import annotations

import functools

import numpy as np
from numba import types

from .dop853 import (BRENT_B, BRENT_FB, STATUS_EVENT, STATUS_MAX_STEPS, STATUS_NON_FINITE, STATUS_OK,
                     STATUS_STEP_TOO_SMALL, ZERO_START_HALVINGS, all_finite, brent_next, brent_start, crossed,
                     other_side)
from .jit import RHS_TYPE, njit, purge_stale_cache

# numba keys this module's cache on its own file; the loop calls the compiled DOP853's helpers (the Brent
# iteration, the crossing rule): drop the cache when that module changed.
purge_stale_cache(__file__, ("oedipus_ros.stepping.dop853",))

#: The diagonal of the ESDIRK part.
GAMMA = 0.25
STAGES = 6
# ARK4(3)6L[2]SA (Kennedy & Carpenter 2003): explicit and implicit stage coefficients (row i: stage i + 1).
_AE = np.zeros((6, 6))
_AE[1, 0] = 1 / 2
_AE[2, :2] = 13861 / 62500, 6889 / 62500
_AE[3, :3] = -116923316275 / 2393684061468, -2731218467317 / 15368042101831, 9408046702089 / 11113171139209
_AE[4, :4] = (-451086348788 / 2902428689909, -2682348792572 / 7519795681897, 12662868775082 / 11960479115383,
              3355817975965 / 11060851509271)
_AE[5, :5] = (647845179188 / 3216320057751, 73281519250 / 8382639484533, 552539513391 / 3454668386233,
              3354512671639 / 8306763924573, 4040 / 17871)
_AI = np.zeros((6, 6))
_AI[1, :2] = 1 / 4, 1 / 4
_AI[2, :3] = 8611 / 62500, -1743 / 31250, 1 / 4
_AI[3, :4] = 5012029 / 34652500, -654441 / 2922500, 174375 / 388108, 1 / 4
_AI[4, :5] = 15267082809 / 155376265600, -71443401 / 120774400, 730878875 / 902184768, 2285395 / 8070912, 1 / 4
_AI[5, :6] = 82889 / 524892, 0.0, 15625 / 83664, 69875 / 102672, -2260 / 8211, 1 / 4
#: Weights (both parts), the embedded order-3 weights, the nodes.
_B = _AI[5].copy()
_BHAT = np.array([4586570599 / 29645900160, 0.0, 178811875 / 945068544, 814220225 / 1159782912,
                  -3700637 / 11593932, 61727 / 225920])
_C = np.array([0.0, 1 / 2, 83 / 250, 31 / 50, 17 / 20, 1.0])
_BERR = _B - _BHAT
#: The tableau, for tests: (A explicit, A implicit, b, bhat, c).
TABLEAU = (_AE, _AI, _B, _BHAT, _C)

_SAFETY = 0.9
_MIN_FACTOR = 0.2
_MAX_FACTOR = 5.0
_ERR_EXP = -1.0 / 4.0


@njit(cache=True)
def _step(rhs, solve, t, y, f, h, p, work, jac, K, KI, R, z) -> None:  # noqa: ANN001
    """One ARK step of length h from (t, y), f = dy/dt(t, y), the stiff part linearised at y (``jac``):
    K[i] = dy/dt at stage i, KI[i] = f_I(Z_i) its implicit part; z = the step's 4th-order solution.
    5 evaluations, 5 solves (one factorisation: the same g = gamma h)."""
    N = y.shape[0]
    g = GAMMA * h
    for k in range(N):
        K[0, k] = f[k]
        KI[0, k] = 0.0
    for i in range(1, STAGES):
        for k in range(N):
            R[k] = 0.0
        for j in range(i):
            ae = _AE[i, j]
            ai = _AI[i, j] - ae
            for k in range(N):
                R[k] += ae * K[j, k] + ai * KI[j, k]
        for k in range(N):
            R[k] *= h
        solve(g, p, jac, R, z)  # z = Z_i - y, the solution of z = R + g f_I(y + z)
        for k in range(N):
            KI[i, k] = (z[k] - R[k]) / g  # = f_I(Z_i)
            z[k] += y[k]
        rhs(t + _C[i] * h, z, p, work, K[i])
    for k in range(N):
        s = 0.0
        for j in range(STAGES):
            s += _B[j] * K[j, k]
        z[k] = y[k] + h * s


@njit(cache=True)
def _error_norm(solve, y, z, h, p, jac, K, e, ef, rtol, atol) -> float:  # noqa: ANN001
    """The filtered error estimate's RMS norm: (I - gamma h J)^-1 h sum (b - bhat) K, over atol + rtol max(|y|, |z|)."""
    N = y.shape[0]
    for k in range(N):
        s = 0.0
        for j in range(STAGES):
            s += _BERR[j] * K[j, k]
        e[k] = h * s
    solve(-GAMMA * h, p, jac, e, ef)  # -g: the linear filter
    n2 = 0.0
    for k in range(N):
        a = ef[k] / (atol + max(abs(y[k]), abs(z[k])) * rtol)
        n2 += a * a
    return np.sqrt(n2 / N)


@njit(cache=True)
def _locate(rhs, events, solve, j, t, y, f, h, fa, fb, p, work, jac, K, KI, R, z, g):  # noqa: ANN001, ANN202
    """Brent's root of event j in the step [t, t + h] (fa, fb its values at the ends): the step length s to
    the root and the evaluations spent; each value is the event at the end of a re-integrated step of length s
    (the events read the work of an evaluation there). An event that starts the step at zero: as
    :func:`.dop853._locate` (its root at the start only if g leaves zero toward fb's side at once)."""
    a, nfev = 0.0, 0
    if fa == 0.0:
        s = h
        for _ in range(ZERO_START_HALVINGS):
            s *= 0.5
            _step(rhs, solve, t, y, f, s, p, work, jac, K, KI, R, z)
            rhs(t + s, z, p, work, R)
            events(t + s, z, p, work, g)
            nfev += STAGES
            if other_side(g[j], fb):
                a, fa = s, g[j]
                break
        if fa == 0.0:
            return 0.0, nfev
    if fb == 0.0:
        return h, nfev
    st = brent_start(a, h, fa, fb)
    for _ in range(200):
        if brent_next(st, t):
            break
        b = st[BRENT_B]
        _step(rhs, solve, t, y, f, b, p, work, jac, K, KI, R, z)
        rhs(t + b, z, p, work, R)
        events(t + b, z, p, work, g)
        st[BRENT_FB] = g[j]
        nfev += STAGES
    return st[BRENT_B], nfev


_f8, _i8, _vec = types.float64, types.int64, types.float64[::1]
INTEGRATE = types.Tuple((types.float64[:, ::1], _i8, _i8, _i8, _f8, _vec, _i8, _i8, _i8, _f8, _f8))(
    RHS_TYPE, RHS_TYPE, RHS_TYPE, RHS_TYPE, _f8, _vec, _vec, _vec, _vec, _vec, _vec, _vec, _f8, _f8, _f8, _f8, _i8)


def integrate(rhs, events, linearise, solve, t0, y0, times, p, work, jac, active, direction, rtol, atol, max_step,
              h0, max_steps):  # noqa: ANN001, ANN201
    """:func:`.dop853.integrate` with the ARK step (module docstring): the same arguments, plus the model's
    ``linearise`` and ``solve`` and the linearisation's array ``jac``; the same returns."""
    N = y0.shape[0]
    nt = times.shape[0]
    ne = active.shape[0]
    watching = False
    for j in range(ne):
        if active[j] != 0.0:
            watching = True
    ys = np.full((nt, N), np.nan)
    y = y0.copy()
    t = t0
    K = np.empty((STAGES, N))
    KI = np.empty((STAGES, N))
    R = np.empty(N)
    z = np.empty(N)
    f = np.empty(N)
    fn = np.empty(N)
    e = np.empty(N)
    ef = np.empty(N)
    g_old = np.zeros(ne)
    g_new = np.zeros(ne)
    g_tmp = np.zeros(ne)
    rhs(t, y, p, work, f)
    nfev = 1
    if watching:
        events(t, y, p, work, g_old)
    if not all_finite(f):
        return ys, 0, STATUS_NON_FINITE, -1, t, y, nfev, 0, 0, 0.0, t
    linearise(t, y, p, work, jac)
    h_abs = h0
    if not h_abs > 0.0:  # the first step: 1 % of the time scale |y| / |y'| in the error norm's weights
        d0 = 0.0
        d1 = 0.0
        for i in range(N):
            sc = atol + abs(y[i]) * rtol
            d0 += (y[i] / sc) ** 2
            d1 += (f[i] / sc) ** 2
        h_abs = 1e-6 if (d0 < 1e-10 * N or d1 < 1e-10 * N) else 0.01 * np.sqrt(d0 / d1)
        h_abs = min(h_abs, times[nt - 1] - t, max_step)
    rejected = False
    attempts = 0
    n_acc = 0
    n_rej = 0
    k = 0
    while k < nt:
        t_out = times[k]
        if attempts >= max_steps:
            return ys, k, STATUS_MAX_STEPS, -1, t, y, nfev, n_acc, n_rej, h_abs, t
        h_abs = min(h_abs, max_step)
        if h_abs < 10.0 * abs(np.nextafter(t, np.inf) - t):
            return ys, k, STATUS_STEP_TOO_SMALL, -1, t, y, nfev, n_acc, n_rej, h_abs, t
        remaining = t_out - t
        if h_abs >= remaining:
            h = remaining
            t_new = t_out
        else:
            m = np.ceil(remaining / h_abs)
            h = remaining / m if m <= 4.0 else h_abs  # land on t_out in equal steps no longer than h_abs
            t_new = t + h
        attempts += 1
        _step(rhs, solve, t, y, f, h, p, work, jac, K, KI, R, z)
        nfev += STAGES - 1
        err = _error_norm(solve, y, z, h, p, jac, K, e, ef, rtol, atol)
        if not err <= 1.0:  # also NaN
            factor = _MIN_FACTOR if not np.isfinite(err) else max(_MIN_FACTOR, _SAFETY * err ** _ERR_EXP)
            h_abs = h * factor
            rejected = True
            n_rej += 1
            continue
        factor = _MAX_FACTOR if err == 0.0 else min(_MAX_FACTOR, _SAFETY * err ** _ERR_EXP)
        if rejected:
            factor = min(1.0, factor)
        # A step shortened to land on t_out says little against the proposal.
        h_abs = max(h * factor, h_abs) if (h < h_abs and factor >= 1.0) else h * factor
        rejected = False
        n_acc += 1
        rhs(t_new, z, p, work, fn)  # the next step's first stage; its work serves the events and the linearisation
        nfev += 1
        if watching:
            events(t_new, z, p, work, g_new)
            hit = -1
            s_hit = np.inf
            for j in range(ne):
                if active[j] != 0.0 and crossed(g_old[j], g_new[j], direction[j]):
                    s, n = _locate(rhs, events, solve, j, t, y, f, h, g_old[j], g_new[j], p, work, jac, K, KI, R,
                                   e, g_tmp)
                    nfev += n
                    if s < s_hit:
                        hit, s_hit = j, s
            if hit >= 0:
                t_hit = t + s_hit if s_hit < h else t_new
                y_hit = z.copy() if s_hit >= h else y.copy()
                if 0.0 < s_hit < h:
                    _step(rhs, solve, t, y, f, s_hit, p, work, jac, K, KI, R, e)
                    nfev += STAGES - 1
                    y_hit[:] = e
                if t_hit == t_out:
                    ys[k, :] = y_hit
                    k += 1
                return ys, k, STATUS_EVENT, hit, t_hit, y_hit, nfev, n_acc, n_rej, h_abs, t_hit
            g_old[:] = g_new
        t = t_new
        y[:] = z
        f[:] = fn
        if not all_finite(y):
            return ys, k, STATUS_NON_FINITE, -1, t, y, nfev, n_acc, n_rej, h_abs, t
        linearise(t, y, p, work, jac)
        if t == t_out:
            ys[k, :] = y
            k += 1
    return ys, k, STATUS_OK, -1, t, y.copy(), nfev, n_acc, n_rej, h_abs, t


@functools.cache
def compiled():  # noqa: ANN201 - the compiled dispatcher
    """:func:`integrate` compiled for its one signature (:data:`INTEGRATE`), from numba's cache or compiled on the
    first call (importing compiles nothing)."""
    return njit(INTEGRATE, cache=True)(integrate)
