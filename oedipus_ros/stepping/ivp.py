"""scipy's integrators behind the stepper: the one adapter (DOP853, RK45, Radau, BDF, LSODA).

A model's compiled right-hand side and event functions (the calling convention of :mod:`.jit`)
become the callables :func:`scipy.integrate.solve_ivp` wants: ``fun(t, y)`` and one terminal event
function per watched event, with the model's directions. The event functions read what the
right-hand side leaves in the model's work; scipy's explicit methods evaluate the right-hand side at
the end of each step (FSAL) just before they check the events there, so that evaluation is reused
and an event check costs no evaluation. Implicit methods (Radau, BDF) take the model's Jacobian
callable or its sparsity pattern (``jac_sparsity``: scipy then builds the Jacobian by grouped finite
differences); that is where a stiff model (a resolved line) plugs in.

LSODA without events or dense output runs through :func:`scipy.integrate.odeint` (the same ODEPACK
code, its step loop in Fortran; ``solve_ivp`` drives it one step at a time from Python): measured
0.87 s CPU against 1.46 s for ``solve_ivp``'s LSODA, the same compiled right-hand side in one
process, 179 s of the aft_tether payload at rtol 1e-10, atol 1e-12, 164 k evaluations each (the
row "LSODA 1e-10" of benchmarks/bench_core.py runs this path).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

SCIPY_METHODS = ("DOP853", "RK45", "Radau", "BDF", "LSODA")
_IMPLICIT = ("Radau", "BDF", "LSODA")


@dataclass
class ScipyResult:
    """One integration from t0: samples ``t`` (k,), ``y`` (k, N) at the requested times reached; the
    first event met (``event``: its index among the model's events, ``t_event``, ``y_event``) or
    -1; the right-hand-side evaluations (all of them: steps, Jacobians, events); the last step size (LSODA's, else 0); the dense solution when asked for; on
    failure ``message`` (scipy's) and the time reached ``t_fail``."""

    t: NDArray[np.float64]
    y: NDArray[np.float64]
    event: int
    t_event: float
    y_event: NDArray[np.float64] | None
    nfev: int
    h_next: float
    dense: object | None
    message: str | None
    t_fail: float


class _Callables:
    """``fun`` and the event functions of one integration, sharing the model's work."""

    def __init__(self, rhs: Callable, events: Callable, p: NDArray[np.float64], work: NDArray[np.float64],
                 n_events: int) -> None:
        self.rhs, self.events, self.p, self.work = rhs, events, p, work
        self.g = np.zeros(n_events)
        #: right-hand-side evaluations (scipy's nfev leaves out those of its finite-difference Jacobians)
        self.n = 0
        self.last_t = np.nan
        self._last_y: NDArray[np.float64] | None = None
        self._g_at: tuple[float, NDArray[np.float64]] | None = None

    def fun(self, t: float, y: NDArray[np.float64]) -> NDArray[np.float64]:
        dy = np.empty(y.shape[0])
        y = np.ascontiguousarray(y, dtype=float)
        self.rhs(float(t), y, self.p, self.work, dy)
        self.n += 1
        self.last_t, self._last_y = float(t), y
        return dy

    def event_values(self, t: float, y: NDArray[np.float64]) -> NDArray[np.float64]:
        t = float(t)
        if self._g_at is not None and self._g_at[0] == t and np.array_equal(self._g_at[1], y):
            return self.g
        y = np.ascontiguousarray(y, dtype=float)
        if not (t == self.last_t and self._last_y is not None and np.array_equal(y, self._last_y)):
            self.fun(t, y)  # the work of the evaluation at (t, y)
        self.events(t, y, self.p, self.work, self.g)
        self._g_at = (t, y.copy())
        return self.g

    def event(self, j: int, direction: float) -> Callable:
        def g(t: float, y: NDArray[np.float64]) -> float:
            return float(self.event_values(t, y)[j])

        g.terminal, g.direction, g.index = True, float(direction), j
        return g


def solve(method: str, rhs: Callable, events: Callable, p: NDArray[np.float64], work: NDArray[np.float64],
          t0: float, y0: NDArray[np.float64], times: NDArray[np.float64], *, active: NDArray[np.float64],
          direction: NDArray[np.float64], rtol: float, atol: float, max_step: float, h0: float = 0.0,
          dense: bool = False, jac: Callable | None = None, jac_sparsity: object | None = None) -> ScipyResult:
    """Integrate from (t0, y0) to times[-1] with scipy's ``method``, sampling at ``times`` (in (t0, t_end]),
    stopping at the first watched event (``active[j] != 0``, scipy's ``direction[j]``). ``jac``
    (t, y) -> Jacobian, or ``jac_sparsity``: for the implicit methods. h0: first step (0: scipy's)."""
    calls = _Callables(rhs, events, p, work, active.shape[0])
    t_end = float(times[-1])
    evs = [calls.event(j, direction[j]) for j in range(active.shape[0]) if active[j] != 0.0]
    if method == "LSODA" and not evs and not dense:
        return _odeint(calls, t0, y0, times, rtol, atol, max_step, h0)
    from scipy.integrate import solve_ivp  # ~0.2 s of start-up the compiled path does not need

    extra: dict[str, object] = {}
    if method in _IMPLICIT:
        if jac is not None:
            extra["jac"] = lambda t, y: jac(t, y)
        elif jac_sparsity is not None:
            extra["jac_sparsity"] = jac_sparsity
    sol = solve_ivp(calls.fun, (float(t0), t_end), y0, method=method, t_eval=times, rtol=rtol, atol=atol,
                    max_step=max_step, first_step=h0 or None, events=evs or None, dense_output=dense, **extra)
    st = np.asarray(sol.t, dtype=float)
    sy = np.asarray(sol.y, dtype=float).reshape(y0.shape[0], -1).T
    if sol.status == -1 or not np.all(np.isfinite(sy)):  # the time reached: the solver's last evaluation
        t_fail = calls.last_t if np.isfinite(calls.last_t) else (float(st[-1]) if st.size else float(t0))
        return ScipyResult(st, sy, -1, np.nan, None, calls.n, 0.0, None, str(sol.message), t_fail)
    event, t_event, y_event = -1, np.nan, None
    if sol.status == 1:
        k = next(i for i, e in enumerate(sol.t_events) if e.size)
        event, t_event, y_event = evs[k].index, float(sol.t_events[k][0]), np.array(sol.y_events[k][0], dtype=float)
    return ScipyResult(st, sy, event, t_event, y_event, calls.n, 0.0, sol.sol if dense else None, None,
                       t_end if event < 0 else t_event)


def _odeint(calls: _Callables, t0: float, y0: NDArray[np.float64], times: NDArray[np.float64], rtol: float,
            atol: float, max_step: float, h0: float) -> ScipyResult:
    from scipy.integrate import odeint  # same start-up saving as solve_ivp above (scipy.integrate)

    grid = np.concatenate([[t0], times])
    y, info = odeint(calls.fun, y0, grid, tfirst=True, rtol=rtol, atol=atol,
                     hmax=0.0 if np.isinf(max_step) else max_step, h0=h0, mxstep=10_000_000, full_output=True)
    if info["message"] != "Integration successful.":
        t_fail = float(info["tcur"].max())
        k = int(np.searchsorted(grid, t_fail))
        return ScipyResult(grid[1:k], y[1:k], -1, np.nan, None, calls.n, 0.0, None, str(info["message"]), t_fail)
    h_last = float(info["hu"][-1]) if len(info["hu"]) else 0.0
    return ScipyResult(grid[1:], y[1:], -1, np.nan, None, calls.n, h_last, None, None, float(times[-1]))
