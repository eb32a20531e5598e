"""The one compiled explicit integrator: scipy's DOP853, with events located inside the loop.

Why hand-written rather than scipy: ``solve_ivp`` calls a compiled right-hand side back through
Python once per evaluation and runs its step loop, error norm and event checks in Python (~2 us
of Python per evaluation against ~2-5 us for the right-hand sides here). :func:`integrate` runs
the whole loop -- stages, error estimate, step-size control, output sampling, the event functions
after every accepted step and the location of the first root -- inside one cached numba function.
It takes the model's right-hand side and event functions as first-class function values of the
one calling convention (:mod:`.jit`), so it is compiled and cached once for every model (an
indirect call costs ~10 ns). CyRK's numba DOP853 does the same but cannot be cached by numba.

The method is exactly scipy's ``DOP853`` (E. Hairer, S. P. Norsett, G. Wanner, *Solving Ordinary
Differential Equations I*, Sec. II.5/II.10): the same tableau (Hairer's
published coefficients, as scipy's DOP853 uses them), the same combined 5th/3rd-order error norm, the
same step-size controller (safety 0.9, factor in [0.2, 10], no increase right after a rejection)
and the same initial-step heuristic. Output: instead of the dense-output interpolant, steps are
shortened to land exactly on each output time (the remaining interval is split into equal steps
no longer than the proposed one), so samples carry the full 8th-order accuracy. (With the
interpolant, the coupled graph's force profiles, a sample every 5 ms, came out rougher by its
error and the payload nodes' integrations of them differed by 2.6e-6 against <= 1e-6.)

Events: after each accepted step the event functions are evaluated at its end on the work the
step's last evaluation (the FSAL derivative, at the step's end) left behind, so detection costs
no evaluation. A sign change is a crossing by scipy's rule (``find_active_events``: up g_old <= 0
<= g_new for direction > 0, down for < 0, either for 0). The root is located by Brent's method
(scipy's ``brentq``, xtol = rtol = 4 eps as in ``solve_ivp``) on g(t + s, y_s), y_s
*re-integrated* by one DOP853 step of length s from the step start: an 8th-order state at the
root (scipy evaluates g on its 7th-order interpolant), ~10 re-integrations (12 evaluations each)
per event. The earliest root of all crossing events wins; the integration stops there.

Being explicit, it is held by stability on the stiffest mode of the model (step ~ a few /
highest frequency); the implicit methods are scipy's, behind the same front (:mod:`.ivp`).
"""

from __future__ import annotations

import functools

import numpy as np
from numba import types
from numpy.typing import NDArray

from .jit import RHS_TYPE, njit

STATUS_OK = 0
STATUS_STEP_TOO_SMALL = 1
STATUS_MAX_STEPS = 2
STATUS_NON_FINITE = 3
#: The integration stopped at a located event.
STATUS_EVENT = 4
#: What each failure status means, for messages.
STATUS_TEXT = {
    STATUS_STEP_TOO_SMALL: "the step size fell below the time resolution",
    STATUS_MAX_STEPS: "the step count reached its cap",
    STATUS_NON_FINITE: "the state became non-finite (NaN/inf)",
}
_EPS4 = 4.0 * np.finfo(float).eps

# Tableau (12 stages; the 13th row of the error weights is the FSAL derivative at t + h).
_A = np.array([
    [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    [0.05260015195876773, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    [0.0197250569845379, 0.0591751709536137, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    [0.02958758547680685, 0.0, 0.08876275643042054, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    [0.2413651341592667, 0.0, -0.8845494793282861, 0.924834003261792, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    [0.037037037037037035, 0.0, 0.0, 0.17082860872947386, 0.12546768756682242, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    [0.037109375, 0.0, 0.0, 0.17025221101954405, 0.06021653898045596, -0.017578125, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    [0.03709200011850479, 0.0, 0.0, 0.17038392571223998, 0.10726203044637328, -0.015319437748624402, 0.008273789163814023, 0.0, 0.0, 0.0, 0.0, 0.0],
    [0.6241109587160757, 0.0, 0.0, -3.3608926294469414, -0.868219346841726, 27.59209969944671, 20.154067550477894, -43.48988418106996, 0.0, 0.0, 0.0, 0.0],
    [0.47766253643826434, 0.0, 0.0, -2.4881146199716677, -0.590290826836843, 21.230051448181193, 15.279233632882423, -33.28821096898486, -0.020331201708508627, 0.0, 0.0, 0.0],
    [-0.9371424300859873, 0.0, 0.0, 5.186372428844064, 1.0914373489967295, -8.149787010746927, -18.52006565999696, 22.739487099350505, 2.4936055526796523, -3.0467644718982196, 0.0, 0.0],
    [2.273310147516538, 0.0, 0.0, -10.53449546673725, -2.0008720582248625, -17.9589318631188, 27.94888452941996, -2.8589982771350235, -8.87285693353063, 12.360567175794303, 0.6433927460157636, 0.0],
])
_B = np.array([0.054293734116568765, 0.0, 0.0, 0.0, 0.0, 4.450312892752409, 1.8915178993145003, -5.801203960010585, 0.3111643669578199, -0.1521609496625161, 0.20136540080403034, 0.04471061572777259])
_C = np.array([0.0, 0.05260015195876773, 0.0789002279381516, 0.1183503419072274, 0.2816496580927726, 0.3333333333333333, 0.25, 0.3076923076923077, 0.6512820512820513, 0.6, 0.8571428571428571, 1.0])
_E3 = np.array([-0.18980075407240762, 0.0, 0.0, 0.0, 0.0, 4.450312892752409, 1.8915178993145003, -5.801203960010585, -0.4226823213237919, -0.1521609496625161, 0.20136540080403034, 0.02265179219836082, 0.0])
_E5 = np.array([0.01312004499419488, 0.0, 0.0, 0.0, 0.0, -1.2251564463762044, -0.4957589496572502, 1.6643771824549864, -0.35032884874997366, 0.3341791187130175, 0.08192320648511571, -0.022355307863886294, 0.0])


_SAFETY = 0.9
_MIN_FACTOR = 0.2
_MAX_FACTOR = 10.0
_ERR_EXP = -1.0 / 8.0


@njit(cache=True)
def _rms(x: NDArray[np.float64]) -> float:
    s = 0.0
    for i in range(x.shape[0]):
        s += x[i] * x[i]
    return np.sqrt(s / x.shape[0])


# Controller state, a float array: proposed step, last attempt rejected, attempts so far, attempt
# cap, accepted, rejected, right-hand-side evaluations.
_H, _REJECTED, _ATTEMPTS, _MAX_ATTEMPTS, _N_ACC, _N_REJ, _NFEV = range(7)


@njit(cache=True)
def controller(h_abs: float, max_attempts: int) -> NDArray[np.float64]:
    """A fresh step-size controller: first proposal h_abs (s), at most max_attempts step attempts."""
    ctl = np.zeros(7)
    ctl[_H] = h_abs
    ctl[_MAX_ATTEMPTS] = max_attempts
    return ctl


@njit(cache=True)
def workspace(n: int):  # noqa: ANN201 - (K, ytmp, accv, e5, e3)
    """Scratch arrays of a step for an n-component state: K (13, n) stages (K[12] the FSAL derivative),
    ytmp (the stage input, after stage 12 the step's solution) and three work vectors."""
    return np.empty((13, n)), np.empty(n), np.empty(n), np.empty(n), np.empty(n)


@njit(cache=True)
def initial_trial(y, f, span, rtol, atol, max_step, ws) -> float:  # noqa: ANN001
    """First half of scipy's ``select_initial_step`` (order 7): the trial step hh; ws's ytmp = y + hh f.
    Evaluate dy/dt(t + hh, ytmp) into K[1], then call :func:`initial_finish`."""
    _K, ytmp, scale, e5, e3 = ws
    N = y.shape[0]
    for i in range(N):
        scale[i] = atol + abs(y[i]) * rtol
        e5[i] = y[i] / scale[i]
        e3[i] = f[i] / scale[i]
    d0 = _rms(e5)
    d1 = _rms(e3)
    hh = 1e-6 if (d0 < 1e-5 or d1 < 1e-5) else 0.01 * d0 / d1
    hh = min(hh, span, max_step)
    for i in range(N):
        ytmp[i] = y[i] + hh * f[i]
    return hh


@njit(cache=True)
def initial_finish(f, hh, span, max_step, ws) -> float:  # noqa: ANN001
    """Second half of the initial-step heuristic: the first step, s (K[1] = dy/dt at the trial point)."""
    K, _ytmp, scale, e5, e3 = ws
    N = f.shape[0]
    for i in range(N):
        e3[i] = f[i] / scale[i]
        e5[i] = (K[1, i] - f[i]) / scale[i]
    d1 = _rms(e3)
    d2 = _rms(e5) / hh
    if d1 <= 1e-15 and d2 <= 1e-15:
        h1 = max(1e-6, hh * 1e-3)
    else:
        h1 = (0.01 / max(d1, d2)) ** (1.0 / 8.0)
    return min(100.0 * hh, h1, span, max_step)


@njit(cache=True)
def begin_step(ctl, t, t_out, max_step):  # noqa: ANN001, ANN201 - (status, h, t_new)
    """The next attempt from t towards t_out (never past it): ``(status, h, t_new)``; a step that would
    end within 4 proposals of t_out is split in equal parts so the last lands exactly on t_out.
    Counts the attempt and its 12 evaluations; status is STATUS_MAX_STEPS or STATUS_STEP_TOO_SMALL
    (the step fell below the time resolution at t) when no step can be taken."""
    if ctl[_ATTEMPTS] >= ctl[_MAX_ATTEMPTS]:
        return STATUS_MAX_STEPS, 0.0, t
    h_abs = min(ctl[_H], max_step)
    ctl[_H] = h_abs
    if h_abs < 10.0 * abs(np.nextafter(t, np.inf) - t):
        return STATUS_STEP_TOO_SMALL, 0.0, t
    remaining = t_out - t
    if h_abs >= remaining:
        h = remaining
        t_new = t_out
    else:
        m = np.ceil(remaining / h_abs)
        h = remaining / m if m <= 4.0 else h_abs  # land on t_out in equal steps no longer than h_abs
        t_new = t + h
    ctl[_ATTEMPTS] += 1.0
    ctl[_NFEV] += 12.0
    return STATUS_OK, h, t_new


@njit(cache=True)
def stage_input(s, t, y, h, t_new, ws) -> float:  # noqa: ANN001
    """Stage s (1..11) of the step (t, y, h): ws's ytmp = y + h sum_j a_sj K_j, returns its time
    t + c_s h; s = 12: ytmp = the step's 8th-order solution, returns t_new. K[0] must hold dy/dt(t, y)
    and K[1..s-1] the earlier stages; evaluate dy/dt(returned time, ytmp) into K[s]."""
    K, ytmp, accv = ws[0], ws[1], ws[2]
    N = y.shape[0]
    for i in range(N):
        accv[i] = 0.0
    if s < 12:
        for j in range(s):  # row by row: contiguous, and the tableau's zeros skipped
            a = _A[s, j]
            if a != 0.0:
                for i in range(N):
                    accv[i] += a * K[j, i]
        t_s = t + _C[s] * h
    else:
        for j in range(12):
            b = _B[j]
            if b != 0.0:
                for i in range(N):
                    accv[i] += b * K[j, i]
        t_s = t_new
    for i in range(N):
        ytmp[i] = y[i] + h * accv[i]
    return t_s


@njit(cache=True)
def finish_step(ctl, y, h, rtol, atol, ws) -> bool:  # noqa: ANN001
    """Accept or reject the step just evaluated (ws's K[0..12], ytmp) with scipy's DOP853 error
    estimate and step-size controller; updates the proposal. True: accepted (ytmp is y(t_new))."""
    K, ytmp, _accv, e5, e3 = ws
    N = y.shape[0]
    for i in range(N):
        e5[i] = 0.0
        e3[i] = 0.0
    for j in range(13):
        c5 = _E5[j]
        c3 = _E3[j]
        for i in range(N):
            e5[i] += c5 * K[j, i]
            e3[i] += c3 * K[j, i]
    n5 = 0.0
    n3 = 0.0
    for i in range(N):
        sc = atol + max(abs(y[i]), abs(ytmp[i])) * rtol
        a5 = e5[i] / sc
        a3 = e3[i] / sc
        n5 += a5 * a5
        n3 += a3 * a3
    err = 0.0 if (n5 == 0.0 and n3 == 0.0) else h * n5 / np.sqrt((n5 + 0.01 * n3) * N)
    h_abs = ctl[_H]
    if err < 1.0:
        if err == 0.0:
            factor = _MAX_FACTOR
        else:
            factor = min(_MAX_FACTOR, _SAFETY * err ** _ERR_EXP)
        if ctl[_REJECTED] != 0.0:
            factor = min(1.0, factor)
        # A step shortened to land on t_out says little against the proposal.
        ctl[_H] = max(h * factor, h_abs) if (h < h_abs and factor >= 1.0) else h * factor
        ctl[_REJECTED] = 0.0
        ctl[_N_ACC] += 1.0
        return True
    factor = _MIN_FACTOR if not np.isfinite(err) else max(_MIN_FACTOR, _SAFETY * err ** _ERR_EXP)
    ctl[_H] = h * factor
    ctl[_REJECTED] = 1.0
    ctl[_N_REJ] += 1.0
    return False


@njit(cache=True)
def counts(ctl):  # noqa: ANN001, ANN201 - (nfev, n_accepted, n_rejected, h_next)
    """The controller's evaluation, accepted and rejected counts, and its next proposal (s)."""
    return int(ctl[_NFEV]), int(ctl[_N_ACC]), int(ctl[_N_REJ]), ctl[_H]


@njit(cache=True)
def all_finite(x) -> bool:  # noqa: ANN001
    for i in range(x.shape[0]):
        if not np.isfinite(x[i]):
            return False
    return True


@njit(cache=True)
def _stages(rhs, t, y, f, h, t_new, ws, p, work) -> None:  # noqa: ANN001
    """One DOP853 step of length h from (t, y), f = dy/dt(t, y): ws's ytmp = y(t_new), K[12] its
    derivative, and ``work`` what that last evaluation (at the step's end) left (12 evaluations)."""
    K, ytmp = ws[0], ws[1]
    K[0, :] = f
    for s in range(1, 13):
        ts = stage_input(s, t, y, h, t_new, ws)
        rhs(ts, ytmp, p, work, K[s])


@njit(cache=True)
def crossed(g_old: float, g_new: float, direction: float) -> bool:
    """Whether an event went from g_old to g_new across 0 in its direction (scipy's rule)."""
    up = g_old <= 0.0 <= g_new
    down = g_old >= 0.0 >= g_new
    return (up and direction > 0.0) or (down and direction < 0.0) or ((up or down) and direction == 0.0)


# Brent's root finder in reverse communication (scipy's brentq, xtol = rtol = 4 eps on the time t + b), so
# that every compiled integrator locates its events with the same iteration: the state array holds
# a, b, c, d, e, fa, fb, fc; the caller evaluates the event at step length b and stores it in fb.
_BA, _BB, _BC, _BD, _BE, _BFA, _BFB, _BFC = range(8)
#: Where Brent's state holds the step length b to evaluate next (the root once converged), and its event value.
BRENT_B, BRENT_FB = _BB, _BFB


#: Halvings of a step searched for the other side of an event that starts the step at zero (:func:`_locate`).
ZERO_START_HALVINGS = 40


@njit(cache=True)
def brent_start(a: float, h: float, fa: float, fb: float):  # noqa: ANN201 - the state array
    """Brent's state for a root of g(t + s) in s in [a, h], fa, fb the values at the ends (opposite signs)."""
    st = np.empty(8)
    st[_BA], st[_BB], st[_BC] = a, h, a
    st[_BD] = st[_BE] = h - a
    st[_BFA], st[_BFB], st[_BFC] = fa, fb, fa
    return st


@njit(cache=True)
def other_side(g: float, fb: float) -> bool:
    """Whether g is strictly on the other side of zero from fb (a bracket's start for a root before fb)."""
    return g != 0.0 and (g > 0.0) != (fb > 0.0)


@njit(cache=True)
def brent_next(st, t: float) -> bool:  # noqa: ANN001
    """One Brent iteration: True when converged (the root is st[1], the step length); else st[1] is the next
    step length at which to evaluate the event, whose value goes into st[6]."""
    a, b, c, d, e = st[_BA], st[_BB], st[_BC], st[_BD], st[_BE]
    fa, fb, fc = st[_BFA], st[_BFB], st[_BFC]
    if (fb > 0.0) == (fc > 0.0):  # keep the root between b and c
        c, fc = a, fa
        d = e = b - a
    if abs(fc) < abs(fb):
        a, b, c = b, c, b
        fa, fb, fc = fb, fc, fb
    tol = 0.5 * (_EPS4 + _EPS4 * abs(t + b))  # brentq's (xtol + rtol |x|) / 2
    m = 0.5 * (c - b)
    if abs(m) <= tol or fb == 0.0:
        st[_BA], st[_BB], st[_BC], st[_BD], st[_BE] = a, b, c, d, e
        st[_BFA], st[_BFB], st[_BFC] = fa, fb, fc
        return True
    if abs(e) >= tol and abs(fa) > abs(fb):
        sr = fb / fa
        if a == c:  # secant
            pp = 2.0 * m * sr
            q = 1.0 - sr
        else:  # inverse quadratic interpolation
            q = fa / fc
            r = fb / fc
            pp = sr * (2.0 * m * q * (q - r) - (b - a) * (r - 1.0))
            q = (q - 1.0) * (r - 1.0) * (sr - 1.0)
        if pp > 0.0:
            q = -q
        else:
            pp = -pp
        if 2.0 * pp < min(3.0 * m * q - abs(tol * q), abs(e * q)):
            e = d
            d = pp / q
        else:
            d = m
            e = m
    else:
        d = m
        e = m
    a, fa = b, fb
    b = b + d if abs(d) > tol else b + (tol if m > 0.0 else -tol)
    st[_BA], st[_BB], st[_BC], st[_BD], st[_BE] = a, b, c, d, e
    st[_BFA], st[_BFB], st[_BFC] = fa, fb, fc
    return False


@njit(cache=True)
def _locate(rhs, events, j, t, y, f, h, fa, fb, ws, p, work, g):  # noqa: ANN001, ANN202 - (s, evals)
    """Brent's root of event j in the step [t, t + h] (fa, fb its values at the ends, of opposite sign
    or zero): the step length s to the root, and the evaluations spent (:func:`brent_next`). Each value
    is the event at the end of a re-integrated step of length s.

    An event that starts the step at zero (fa = 0: a switch just put it there, as a spool stop zeroes the
    spool rate that the next slip starts from) has its root at the start only if g leaves zero toward fb's
    side at once. If g first leaves to the other side, the crossing is later: the halvings s = h/2, h/4, ...
    look for that side (:data:`ZERO_START_HALVINGS`) and Brent brackets [s, h]. Taking the start either way
    made a slip and a stop follow each other at one instant until the run ended as chattering."""
    a, nfev = 0.0, 0
    if fa == 0.0:
        s = h
        for _ in range(ZERO_START_HALVINGS):
            s *= 0.5
            _stages(rhs, t, y, f, s, t + s, ws, p, work)
            events(t + s, ws[1], p, work, g)
            nfev += 12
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
        b = st[_BB]
        _stages(rhs, t, y, f, b, t + b, ws, p, work)
        events(t + b, ws[1], p, work, g)
        st[_BFB] = g[j]
        nfev += 12
    return st[_BB], nfev


_f8, _i8, _vec = types.float64, types.int64, types.float64[::1]
INTEGRATE = types.Tuple((types.float64[:, ::1], _i8, _i8, _i8, _f8, _vec, _i8, _i8, _i8, _f8, _f8))(
    RHS_TYPE, RHS_TYPE, _f8, _vec, _vec, _vec, _vec, _vec, _vec, _f8, _f8, _f8, _f8, _i8)


def integrate(rhs, events, t0, y0, times, p, work, active, direction, rtol, atol, max_step, h0,
              max_steps):  # noqa: ANN001, ANN201
    """Integrate dy/dt = rhs(t, y, p, work) from (t0, y0) through the output ``times`` (increasing, in
    (t0, t_end], the last one t_end) until t_end or the first event.

    active[j] != 0: event j of ``events`` (len(active) of them) is watched, with scipy's
    ``direction[j]``. rtol, atol: local error tolerances (atol for every component). max_step:
    largest step, s (inf = none). h0: first step, s (0 = choose, scipy's heuristic). max_steps: cap
    on attempted steps. Returns ``(ys, n_out, status, event, t_event, y_event, nfev, n_accepted,
    n_rejected, h_next, t_reached)``: ys[:n_out] the samples at times[:n_out] (NaN after); status
    STATUS_OK (t_end reached), STATUS_EVENT (event index ``event`` at ``t_event`` with state
    ``y_event``; a sample at t_event itself is included) or a failure code; h_next the step the
    controller proposes for a continuation, t_reached the time the solution reached.
    """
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
    ws = workspace(N)
    K, ytmp = ws[0], ws[1]
    f = np.empty(N)
    g_old = np.zeros(ne)
    g_new = np.zeros(ne)
    g_tmp = np.zeros(ne)
    rhs(t, y, p, work, f)
    nfev = 1
    if watching:
        events(t, y, p, work, g_old)
    if not all_finite(f):
        return ys, 0, STATUS_NON_FINITE, -1, t, y, nfev, 0, 0, 0.0, t
    h_abs = h0
    if not h_abs > 0.0:
        span = times[nt - 1] - t
        hh = initial_trial(y, f, span, rtol, atol, max_step, ws)
        rhs(t + hh, ytmp, p, work, K[1])
        nfev += 1
        h_abs = initial_finish(f, hh, span, max_step, ws)
    ctl = controller(h_abs, max_steps)
    k = 0
    while k < nt:
        t_out = times[k]
        status, h, t_new = begin_step(ctl, t, t_out, max_step)
        if status != STATUS_OK:
            n, n_acc, n_rej, h_abs = counts(ctl)
            return ys, k, status, -1, t, y, nfev + n, n_acc, n_rej, h_abs, t
        _stages(rhs, t, y, f, h, t_new, ws, p, work)
        if not finish_step(ctl, y, h, rtol, atol, ws):
            continue
        if watching:
            events(t_new, ytmp, p, work, g_new)
            hit = -1
            s_hit = np.inf
            for j in range(ne):
                if active[j] != 0.0 and crossed(g_old[j], g_new[j], direction[j]):
                    s, n = _locate(rhs, events, j, t, y, f, h, g_old[j], g_new[j], ws, p, work, g_tmp)
                    nfev += n
                    if s < s_hit:
                        hit, s_hit = j, s
            if hit >= 0:
                t_hit = t + s_hit if s_hit < h else t_new
                y_hit = y.copy()
                if s_hit > 0.0:
                    _stages(rhs, t, y, f, s_hit, t_hit, ws, p, work)
                    nfev += 12
                    y_hit[:] = ytmp
                if t_hit == t_out:
                    ys[k, :] = y_hit
                    k += 1
                n, n_acc, n_rej, h_abs = counts(ctl)
                return ys, k, STATUS_EVENT, hit, t_hit, y_hit, nfev + n, n_acc, n_rej, h_abs, t_hit
            g_old[:] = g_new
        t = t_new
        y[:] = ytmp
        f[:] = K[12]
        if not all_finite(y):
            n, n_acc, n_rej, h_abs = counts(ctl)
            return ys, k, STATUS_NON_FINITE, -1, t, y, nfev + n, n_acc, n_rej, h_abs, t
        if t == t_out:
            ys[k, :] = y
            k += 1
    n, n_acc, n_rej, h_abs = counts(ctl)
    return ys, k, STATUS_OK, -1, t, y.copy(), nfev + n, n_acc, n_rej, h_abs, t


@functools.cache
def compiled():  # noqa: ANN201 - the compiled dispatcher
    """:func:`integrate` compiled for its one signature (:data:`INTEGRATE`), loaded from numba's cache or
    compiled on the first call: importing the package compiles nothing (numba's start-up, ~0.3 s with
    the scipy.linalg it loads, is paid by the first integration, not by every process that imports)."""
    return njit(INTEGRATE, cache=True)(integrate)
