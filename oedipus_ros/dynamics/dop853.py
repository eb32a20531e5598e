"""A compiled Dormand-Prince 8(5,3) integrator for the packed right-hand side.

Why hand-written rather than scipy: scipy's solvers call the compiled
right-hand side back through Python once per evaluation (~2 us of the ~4 us
each evaluation costs here), and LSODA needs ~600 k evaluations for a full aft
flight. This module runs the whole step loop -- stages, error estimate,
step-size control, output sampling -- inside one numba function that calls
:func:`.equations.rhs_sparse` directly, so no Python runs per step. CyRK's numba
DOP853 does the same but cannot be cached by numba (its JIT costs seconds in
every process); this one is ``cache=True``.

The method is exactly scipy's ``DOP853`` (E. Hairer, S. P. Norsett, G. Wanner,
*Solving Ordinary Differential Equations I*, Sec. II.5/II.10): the same
tableau (copied from ``scipy.integrate._ivp.dop853_coefficients``), the same
combined 5th/3rd-order error norm, the same step-size controller (safety 0.9,
factor in [0.2, 10], no increase right after a rejection) and the same
initial-step heuristic. The one difference is output: instead of the dense
output interpolant, steps are shortened to land exactly on each output time
(the remaining interval is split into equal steps no longer than the proposed
one), so samples carry the full 8th-order accuracy.

Verified in ``tests/test_integrator_dop853.py``: 8th-order convergence on a
problem with a known solution, agreement with scipy's DOP853 and with LSODA on
the payload equations, step-size control against the tolerance, and failure
reporting; the conservation/convergence suites run on it as the default.

Being explicit, it is held by stability on the stiffest boom mode (step ~ a
few / highest modal frequency); :func:`.integrate.resolve_method` therefore
chooses it only when the highest modal frequency is moderate and uses an
implicit method otherwise.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from .equations import _views, njit, rhs_sparse, sparse_pattern

__all__ = ["dop853", "STATUS_OK", "STATUS_STEP_TOO_SMALL", "STATUS_MAX_STEPS", "STATUS_NON_FINITE"]

STATUS_OK = 0
STATUS_STEP_TOO_SMALL = 1
STATUS_MAX_STEPS = 2
STATUS_NON_FINITE = 3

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
def _unpack(buf: NDArray[np.float64]):  # noqa: ANN202 - tuple of arrays
    n = int(buf[0])
    o = 1
    I0 = buf[o : o + 9].reshape(3, 3)
    o += 9
    I1 = buf[o : o + 9 * n].reshape(n, 3, 3)
    o += 9 * n
    I2 = buf[o : o + 9 * n * n].reshape(n, n, 3, 3)
    o += 9 * n * n
    g = buf[o : o + 3 * n].reshape(n, 3)
    o += 3 * n
    G = buf[o : o + 3 * n * n].reshape(n, n, 3)
    o += 3 * n * n
    Minv = buf[o : o + n * n].reshape(n, n)
    o += n * n
    K = buf[o : o + n * n].reshape(n, n)
    o += n * n
    D = buf[o : o + n * n].reshape(n, n)
    o += n * n
    r_t = buf[o : o + 3].copy()
    o += 3
    blocks = buf[o : o + 2 * n].reshape(n, 2).astype(np.int64)
    return (np.ascontiguousarray(I0), np.ascontiguousarray(I1), np.ascontiguousarray(I2), np.ascontiguousarray(g),
            np.ascontiguousarray(G), np.ascontiguousarray(Minv), np.ascontiguousarray(K), np.ascontiguousarray(D),
            r_t, blocks)


@njit(cache=True)
def _rms(x: NDArray[np.float64]) -> float:
    s = 0.0
    for i in range(x.shape[0]):
        s += x[i] * x[i]
    return np.sqrt(s / x.shape[0])


@njit(cache=True)
def dop853(
    y0: NDArray[np.float64], times: NDArray[np.float64], buf: NDArray[np.float64], params: NDArray[np.float64],
    rtol: float, atol: float, max_step: float, h0: float, max_steps: int, beta: float = 0.0,
):  # noqa: ANN201 - (ys, status, nfev, n_accepted, n_rejected, h_next, t_reached)
    """Integrate dy/dt = rhs_packed(t, y, buf, params) from times[0] with y0.

    times: increasing output times, s (times[0] is the start). rtol, atol:
    local error tolerances (atol for every component). max_step: largest step,
    s (inf = none). h0: first step, s (0 = choose). max_steps: cap on attempted
    steps. Returns ``(ys, status, nfev, n_accepted, n_rejected, h_next,
    t_reached)``: ys (len(times), len(y0)) with rows filled up to the failure,
    status one of the ``STATUS_*`` codes, h_next the step proposed for a
    continuation, t_reached the time the solution reached.
    """
    I0, I1, I2, g, G, Minv, Kqq, Dqq, r_t, blocks = _unpack(buf)
    i1, v1, i2, v2, i3, v3 = sparse_pattern(I1, I2, G)
    N = y0.shape[0]
    nt = times.shape[0]
    ys = np.full((nt, N), np.nan)
    ys[0, :] = y0
    y = y0.copy()
    t = times[0]
    K = np.empty((13, N))
    ytmp = np.empty(N)
    scale = np.empty(N)
    e5 = np.empty(N)
    e3 = np.empty(N)
    accv = np.empty(N)
    nfev = 0
    n_acc = 0
    n_rej = 0
    work = np.empty(6 * 3 * Kqq.shape[0] + 2 * Kqq.shape[0] ** 2 + 2 * Kqq.shape[0] + 9 * 4 + 3 * 7)
    scratch = _views(work, Kqq.shape[0])
    f = np.empty(N)
    f1 = np.empty(N)
    rhs_sparse(t, y, I0, i1, v1, i2, v2, i3, v3, g, Minv, Kqq, Dqq, params, r_t, blocks, scratch, f)
    nfev += 1
    if nt < 2:
        return ys, STATUS_OK, nfev, n_acc, n_rej, h0, t
    for i in range(N):
        if not np.isfinite(f[i]):
            return ys, STATUS_NON_FINITE, nfev, n_acc, n_rej, 0.0, t

    h_abs = h0
    if not h_abs > 0.0:  # scipy's select_initial_step (order 7)
        span = times[nt - 1] - t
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
        rhs_sparse(t + hh, ytmp, I0, i1, v1, i2, v2, i3, v3, g, Minv, Kqq, Dqq, params, r_t, blocks, scratch, f1)
        nfev += 1
        for i in range(N):
            e5[i] = (f1[i] - f[i]) / scale[i]
        d2 = _rms(e5) / hh
        if d1 <= 1e-15 and d2 <= 1e-15:
            h1 = max(1e-6, hh * 1e-3)
        else:
            h1 = (0.01 / max(d1, d2)) ** (1.0 / 8.0)
        h_abs = min(100.0 * hh, h1, span, max_step)

    n_steps = 0
    err_old = 1e-4
    for k in range(1, nt):
        t_out = times[k]
        while t < t_out:
            rejected = False
            while True:
                if n_steps >= max_steps:
                    return ys, STATUS_MAX_STEPS, nfev, n_acc, n_rej, h_abs, t
                min_step = 10.0 * abs(np.nextafter(t, np.inf) - t)
                if h_abs > max_step:
                    h_abs = max_step
                if h_abs < min_step:
                    return ys, STATUS_STEP_TOO_SMALL, nfev, n_acc, n_rej, h_abs, t
                remaining = t_out - t
                if h_abs >= remaining:
                    h = remaining
                    t_new = t_out
                else:
                    m = np.ceil(remaining / h_abs)
                    if m <= 4.0:  # land on t_out in equal steps no longer than h_abs
                        h = remaining / m
                    else:
                        h = h_abs
                    t_new = t + h
                n_steps += 1
                # Stages.
                K[0, :] = f
                for s in range(1, 12):
                    for i in range(N):
                        accv[i] = 0.0
                    for j in range(s):  # row by row: contiguous, and the tableau's zeros skipped
                        a = _A[s, j]
                        if a != 0.0:
                            for i in range(N):
                                accv[i] += a * K[j, i]
                    for i in range(N):
                        ytmp[i] = y[i] + h * accv[i]
                    rhs_sparse(t + _C[s] * h, ytmp, I0, i1, v1, i2, v2, i3, v3, g, Minv, Kqq, Dqq, params, r_t, blocks, scratch, K[s])
                for i in range(N):
                    accv[i] = 0.0
                    e5[i] = 0.0
                    e3[i] = 0.0
                for j in range(12):
                    b = _B[j]
                    if b != 0.0:
                        for i in range(N):
                            accv[i] += b * K[j, i]
                for i in range(N):
                    ytmp[i] = y[i] + h * accv[i]
                rhs_sparse(t_new, ytmp, I0, i1, v1, i2, v2, i3, v3, g, Minv, Kqq, Dqq, params, r_t, blocks, scratch, K[12])
                nfev += 12
                # Error norm (scipy's DOP853 estimate).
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
                if n5 == 0.0 and n3 == 0.0:
                    err = 0.0
                else:
                    err = h * n5 / np.sqrt((n5 + 0.01 * n3) * N)
                if err < 1.0:
                    if err == 0.0:
                        factor = _MAX_FACTOR
                    else:
                        factor = min(_MAX_FACTOR, _SAFETY * err ** (_ERR_EXP + 0.2 * beta) * err_old ** beta)
                    err_old = max(err, 1e-4)
                    if rejected:
                        factor = min(1.0, factor)
                    # A step shortened to land on t_out says little against the proposal.
                    h_abs = max(h * factor, h_abs) if (h < h_abs and factor >= 1.0) else h * factor
                    n_acc += 1
                    break
                if not np.isfinite(err):
                    factor = _MIN_FACTOR
                else:
                    factor = max(_MIN_FACTOR, _SAFETY * err ** _ERR_EXP)
                h_abs = h * factor
                rejected = True
                n_rej += 1
            t = t_new
            y[:] = ytmp
            f[:] = K[12]
            for i in range(N):
                if not np.isfinite(y[i]):
                    return ys, STATUS_NON_FINITE, nfev, n_acc, n_rej, h_abs, t
        ys[k, :] = y
    return ys, STATUS_OK, nfev, n_acc, n_rej, h_abs, t


def drop_stale_cache(cache_dir: str | os.PathLike[str], stem: str, dependencies: tuple[str, ...]) -> list[Path]:
    """Delete numba cache index files ``{stem}.*.nbi`` in ``cache_dir`` older than any of ``dependencies``.

    numba keys a cached function on its own source file only. :func:`dop853` inlines
    :mod:`.equations`, so an edit there would otherwise leave a stale compiled integrator in use.
    Deleting the index makes numba recompile (and re-cache) on the next call. Returns what was deleted.
    """
    try:
        newest = max(os.stat(d).st_mtime for d in dependencies)
        stale = [p for p in Path(cache_dir).glob(f"{stem}.*.nbi") if p.stat().st_mtime < newest]
    except OSError:
        return []
    for p in stale:
        p.unlink(missing_ok=True)
    return stale


def _check_cache() -> None:
    cache = getattr(dop853, "_cache", None)
    path = getattr(cache, "_cache_path", None)
    if path:
        from . import equations

        drop_stale_cache(path, Path(__file__).stem, (equations.__file__,))


_check_cache()
