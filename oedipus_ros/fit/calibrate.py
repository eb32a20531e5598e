"""Fit scenario parameters to a reference history with :func:`scipy.optimize.least_squares`.

    ref = load_reference("flight_deviation.csv")                 # flight_time_s, deviation_deg
    res = calibrate("aft_tether", ref, ["tether.tension", "booms.loss_per_cycle"])
    res.estimates, res.sigmas, res.residual_rms_deg

Model: the scenario (with ``overrides``) with the fitted keys set to x, run on
the core's fast path (:func:`oedipus_ros.scenario.build` -> ``run()``).
Residual: model minus reference (degrees) on the overlap of the two spans,
see :func:`oedipus_ros.fit.reference.residual` for the ``grid`` choice.
Bounds: each key's range in the scenario schema (open bounds nudged
inside). Start: the scenario's value of each key, or ``start``.

Uncertainty: the Jacobian J at the solution (finite differences, the one
``least_squares`` returns) gives the covariance
``C = (J^T J)^-1 * s^2`` with ``s^2 = sum(r^2) / (m - n)`` the residual
variance (m residuals, n parameters): the usual linearised estimate for
independent, equal-variance errors. ``sigmas`` are ``sqrt(diag(C))``, 1-sigma,
in the keys' own units (N, fraction, degrees for ``*_deg`` keys). Directions
the data cannot resolve (singular J) get an infinite sigma and
``identifiable = False``. Sigmas are optimistic when the residuals are
correlated in time (a systematic model error, or a reference interpolated
onto a denser grid); compare ``residual_rms_deg`` with the expected noise.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import asdict, dataclass, field
import math
import time
from typing import Any

import numpy as np
from scipy.optimize import least_squares

from ..errors import LocatedError
from ..scenario import build, key_spec, load_scenario, Scenario, ScenarioError
from ..scenario.coupled_build import build_coupled_simulation
from .reference import GRIDS, model_history, Reference, residual

FITTABLE_KINDS = ("float",)
#: keys that change the sample grid or the solver, not the physics: not fittable.
_NOT_FITTABLE_SECTIONS = ("flight", "output", "integrator", "graph", "magnetometer", "coning", "record", "scenario")


@dataclass(frozen=True)
class FitResult:
    """Estimates with 1-sigma uncertainties and the fit's residual (degrees).

    estimates / sigmas / start: key -> value (the keys' units). bounds: key ->
    (low, high). correlation: n x n list. residual_rms_deg: at the solution;
    start_rms_deg: at the start. n_points: residuals used. n_eval: model runs
    (including those for the finite-difference Jacobian). success, status,
    message: from ``least_squares``. at_bound: key -> the estimate sits on a
    bound (its sigma then means little).
    """

    params: tuple[str, ...]
    estimates: dict[str, float]
    sigmas: dict[str, float]
    start: dict[str, float]
    bounds: dict[str, tuple[float, float]]
    correlation: list[list[float]]
    residual_rms_deg: float
    start_rms_deg: float
    n_points: int
    n_eval: int
    success: bool
    status: int
    message: str
    quantity: str
    grid: str
    reference: str
    identifiable: bool = True
    at_bound: dict[str, bool] = field(default_factory=dict)
    wall_time_s: float = 0.0

    def to_dict(self) -> dict[str, Any]:
        d = asdict(self)
        d["params"] = list(self.params)
        d["bounds"] = {k: list(v) for k, v in self.bounds.items()}
        return d


def fit_bounds(key: str) -> tuple[float, float]:
    """The schema range of a fittable key as (low, high), open ends nudged inside, None -> inf."""
    spec = key_spec(key)
    lo = -math.inf if spec.lo is None else float(spec.lo)
    hi = math.inf if spec.hi is None else float(spec.hi)
    width = (hi - lo) if math.isfinite(hi - lo) else 1.0
    if spec.lo_open and math.isfinite(lo):
        lo += max(1e-12, 1e-9 * width)
    if spec.hi_open and math.isfinite(hi):
        hi -= max(1e-12, 1e-9 * width)
    return lo, hi


def _check_params(params: Sequence[str]) -> tuple[str, ...]:
    if not params:
        raise LocatedError("no parameters to fit: name at least one scenario key, e.g. tether.tension", key="params")
    seen: list[str] = []
    for k in params:
        try:
            spec = key_spec(k)
        except ScenarioError as exc:
            raise LocatedError(exc.reason, key=k) from None
        if k in seen:
            raise LocatedError("is listed twice", key=k)
        if k.split(".")[0] in _NOT_FITTABLE_SECTIONS:
            raise LocatedError(f"cannot be fitted: {k.split('.')[0]}.* keys set the run, not the physics", key=k)
        if spec.kind not in FITTABLE_KINDS:
            raise LocatedError(f"cannot be fitted: it is {spec.type_name} ({spec.range_text()}); only continuous "
                           "(float) keys can; sweep it instead (oedipus-sweep)", key=k)
        seen.append(k)
    return tuple(seen)


def calibrate(
    scenario: str | Scenario,
    reference: Reference,
    params: Sequence[str],
    *,
    overrides: Mapping[str, Any] | None = None,
    start: Mapping[str, float] | None = None,
    grid: str = "reference",
    diff_step: float = 1e-3,
    max_evals: int = 200,
    callback: Callable[[int, dict[str, float], float], None] | None = None,
) -> FitResult:
    """Least-squares fit of ``params`` (scenario keys) so the model's history matches ``reference``.

    scenario: a name, path or :class:`Scenario`; ``overrides`` ({key: value},
    as ``--set``) apply first. start: starting values (default: the
    scenario's). diff_step: relative finite-difference step for the Jacobian
    (step = diff_step * max(1, |x|)). The default 1e-3 is deliberate: the
    adaptive integrator's step sequence changes with the parameters, which
    makes the history non-smooth at the ~1e-10 rad level, so steps near
    sqrt(machine eps) give derivatives dominated by that noise (measured: a
    1e-6 step sent the loss factor of a short aft run to a wrong minimum;
    1e-3 recovers it). max_evals: cap on residual
    evaluations by the optimiser. callback(n_eval, values, rms_deg) after each
    model run. Raises :class:`LocatedError` (bad keys, no overlap), and lets
    ``IntegrationError`` through (a model run failed).
    """
    keys = _check_params(params)
    if grid not in GRIDS:
        raise LocatedError(f"unknown residual grid {grid!r}; expected one of {', '.join(GRIDS)}", key="grid")
    try:
        if isinstance(scenario, Scenario):
            base = scenario.replace(**dict(overrides)) if overrides else scenario
        else:
            base = load_scenario(scenario, overrides=dict(overrides or {}))
    except ScenarioError as exc:
        raise LocatedError(str(exc)) from None
    flat = base.to_flat()
    bounds = {k: fit_bounds(k) for k in keys}
    x0 = np.array([float(flat[k]) for k in keys])
    for i, k in enumerate(keys):
        if start and k in start:
            try:
                x0[i] = key_spec(k).coerce(start[k], k)
            except ScenarioError as exc:
                raise LocatedError(exc.reason, key=k) from None
        lo, hi = bounds[k]
        x0[i] = min(max(x0[i], lo), hi)
    if start:
        for k in start:
            if k not in keys:
                raise LocatedError("has a start value but is not fitted", key=k)
    lb = np.array([bounds[k][0] for k in keys])
    ub = np.array([bounds[k][1] for k in keys])

    n_eval = 0
    n_res: list[int] = []

    def model(x: np.ndarray) -> np.ndarray:
        nonlocal n_eval
        values = {k: float(v) for k, v in zip(keys, x)}
        try:
            scen = base.replace(**values)
        except ScenarioError as exc:
            raise LocatedError(f"the optimiser reached an invalid scenario: {exc}", key=exc.key) from None
        if scen.coupled.enabled:  # coupled flight (both payloads on the computed line): fit the aft payload's history

            sim = build_coupled_simulation(scen)
            tr = sim.run().aft
        else:
            sim = build(scen)
            tr = sim.run()
        t_model = np.asarray(sim.flight_time(tr.t))
        _, r = residual(t_model, model_history(tr, reference.quantity), reference, grid)
        n_eval += 1
        if not n_res:
            n_res.append(r.size)
            if r.size < len(keys) + 1:
                rs, re = reference.span
                raise LocatedError(
                    f"reference and model overlap in only {r.size} sample(s) (reference T+{rs:g}..T+{re:g} s, model "
                    f"T+{t_model[0]:g}..T+{t_model[-1]:g} s); need more than the {len(keys)} fitted parameter(s)",
                    path=reference.source or None)
        elif r.size != n_res[0]:  # pragma: no cover - guarded by _NOT_FITTABLE_SECTIONS
            raise LocatedError("the residual length changed between model runs", key=keys[0])
        rd = np.degrees(r)
        if callback is not None:
            callback(n_eval, values, float(np.sqrt(np.mean(rd * rd))))
        return rd

    t0 = time.perf_counter()
    r0 = model(x0)
    start_rms = float(np.sqrt(np.mean(r0 * r0)))
    cache = {x0.tobytes(): r0}

    def fun(x: np.ndarray) -> np.ndarray:
        key = np.asarray(x, dtype=float).tobytes()
        r = cache.get(key)
        if r is None:
            r = model(x)
            if len(cache) < 4:
                cache[key] = r
        return r

    sol = least_squares(fun, x0, bounds=(lb, ub), method="trf", x_scale="jac", diff_step=diff_step,
                        max_nfev=max_evals)
    r = sol.fun
    m, n = r.size, len(keys)
    rms = float(np.sqrt(np.mean(r * r)))
    dof = max(m - n, 1)
    s2 = float(r @ r) / dof
    J = np.asarray(sol.jac, dtype=float)
    _, S, Vt = np.linalg.svd(J, full_matrices=False)
    tol = S[0] * max(J.shape) * np.finfo(float).eps if S.size and S[0] > 0 else np.inf
    good = S > tol
    identifiable = bool(good.all())
    with np.errstate(divide="ignore"):
        inv = np.where(good, 1.0 / np.where(good, S, 1.0) ** 2, 0.0)
    cov = (Vt.T * inv) @ Vt * s2
    sig = np.sqrt(np.clip(np.diag(cov), 0.0, None))
    if not identifiable:
        # a direction J cannot see: every parameter with a component along it is unresolved
        null = Vt[~good]
        sig = np.where(np.abs(null).max(axis=0) > 1e-8, np.inf, sig)
    with np.errstate(invalid="ignore", divide="ignore"):
        d = np.sqrt(np.diag(cov))
        corr = cov / np.outer(d, d)
    corr = np.where(np.isfinite(corr), corr, np.nan)
    at_bound = {k: bool(sol.active_mask[i] != 0) for i, k in enumerate(keys)}
    return FitResult(
        params=keys,
        estimates={k: float(v) for k, v in zip(keys, sol.x)},
        sigmas={k: float(s) for k, s in zip(keys, sig)},
        start={k: float(v) for k, v in zip(keys, x0)},
        bounds=bounds,
        correlation=[[float(c) for c in row] for row in corr],
        residual_rms_deg=rms,
        start_rms_deg=start_rms,
        n_points=m,
        n_eval=n_eval,
        success=bool(sol.success),
        status=int(sol.status),
        message=str(sol.message),
        quantity=reference.quantity,
        grid=grid,
        reference=reference.source,
        identifiable=identifiable,
        at_bound=at_bound,
        wall_time_s=time.perf_counter() - t0,
    )
