"""Integration of the payload equations: a whole-run API and a stepping API.

Time ``t`` is seconds after separation (flight time T = t + 121 s in the
scenarios). Both APIs evaluate the tether torque from the inertial force and the
current attitude in every right-hand-side call; the stepping API holds the
*inertial* force constant over a step, never the body-frame torque.

The right-hand side is the payload kernel with the Eq. 11 tether (:func:`.kernel.tethered_payload`),
integrated through the one stepper (:mod:`oedipus_ros.stepping`). Methods: ``auto`` (default) picks
``DOP853C`` unless the booms are stiff (highest modal frequency above :data:`STIFF_FREQUENCY`),
then ``Radau``; see :func:`resolve_method`. ``DOP853C``: the compiled Dormand-Prince 8(5,3) loop
(no Python per step; explicit, so its step is held by stability at ~4.5 / highest modal
frequency). ``LSODA`` (scipy's ODEPACK, Adams/BDF switching), ``DOP853``, ``RK45``, ``Radau``,
``BDF``: scipy's.
"""

from __future__ import annotations

from collections.abc import Callable
import dataclasses
from dataclasses import dataclass, field
from functools import cached_property
import math
import time as _time
from typing import Literal, TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..coning.measures import coning_half_angle, deviation, momentum_offset
from ..errors import IntegrationError, ParameterError
from ..stepping import Model, Stepper as _Stepper
from ..tether.profile import held_force_params, NO_TETHER, TetherProfile
from .assembly import assemble, Coefficients, DampingConvention
from .kernel import pack, tethered_payload, work_size

if TYPE_CHECKING:
    from .payload import Payload

Method = Literal["auto", "DOP853C", "LSODA", "DOP853", "RK45", "Radau", "BDF"]
_METHODS = ("auto", "DOP853C", "LSODA", "DOP853", "RK45", "Radau", "BDF")
_EXPLICIT = ("DOP853C", "DOP853", "RK45")
#: Highest modal frequency (rad/s) above which ``auto`` leaves the explicit DOP853C for Radau.
#: An explicit step is held at ~4.5 / omega_max: at 3000 rad/s that is ~8000 RHS evaluations per
#: second of flight (~20 ms at ~2 us each), where Radau's step no longer depends on omega_max.
STIFF_FREQUENCY = 3000.0
#: Tolerances the integrators honour: below rtol 1e-13 or atol 1e-16 the requested local error is
#: under the rounding error of the state (components of order 1, machine epsilon 2.2e-16) and the
#: step size collapses; above 1e-2 the answer is meaningless.
RTOL_RANGE = (1e-13, 1e-2)
ATOL_RANGE = (1e-16, 1e-2)
#: Largest-step limit, s: below 1e-3 s a 679 s flight needs > 6.8e5 steps for no accuracy gain
#: (the default adaptive step is ~0.03 s on the aft payload).
MAX_STEP_RANGE = (1e-3, 1000.0)
#: Tip deflection / boom length beyond which the small-deflection model is meaningless.
MAX_TIP_DEFLECTION_RATIO = 0.25


@dataclass(frozen=True, kw_only=True)
class IntegratorOptions:
    """Integrator choice and tolerances.

    rtol, atol: relative and absolute local error tolerances (atol applies to
    every state component: quaternion, rad/s, modal coordinates).
    max_step: largest internal step, s (inf = no limit).
    """

    method: Method = "auto"
    rtol: float = 1e-8
    atol: float = 1e-10
    max_step: float = np.inf

    def __post_init__(self) -> None:
        if self.method not in _METHODS:
            raise ParameterError(f"integrator.method must be one of {_METHODS}, got {self.method!r}")
        if not (RTOL_RANGE[0] <= self.rtol <= RTOL_RANGE[1]):
            raise ParameterError(f"integrator.rtol must be in [{RTOL_RANGE[0]:g}, {RTOL_RANGE[1]:g}], got {self.rtol}")
        if not (ATOL_RANGE[0] <= self.atol <= ATOL_RANGE[1]):
            raise ParameterError(f"integrator.atol must be in [{ATOL_RANGE[0]:g}, {ATOL_RANGE[1]:g}], got {self.atol}")
        if not (np.isinf(self.max_step) or MAX_STEP_RANGE[0] <= self.max_step <= MAX_STEP_RANGE[1]):
            raise ParameterError(f"integrator.max_step must be inf (no limit) or in [{MAX_STEP_RANGE[0]:g}, "
                             f"{MAX_STEP_RANGE[1]:g}] s, got {self.max_step}")


@dataclass(frozen=True, eq=False)
class PayloadModel:
    """A payload with its coefficient tensors and tether attachment point.

    tether_attachment: r_t in the body frame, m (the paper's (0, 0, a_t)).
    """

    payload: "Payload"
    coefficients: Coefficients
    tether_attachment: NDArray[np.float64]

    @property
    def n(self) -> int:
        return self.coefficients.n

    @cached_property
    def rhs_buffer(self) -> NDArray[np.float64]:
        """The payload kernel's parameter block (:func:`.kernel.pack`; M enters inverted)."""
        return pack(self.coefficients)

    @cached_property
    def max_modal_frequency(self) -> float:
        """Highest undamped boom frequency sqrt(max eig(M^-1 K)), rad/s (0 for rigid booms).

        Sets the stability limit of an explicit method (the spin changes it by
        a few rad/s only, see :mod:`.modal`).
        """
        c = self.coefficients
        if c.n == 0:
            return 0.0
        lam = np.linalg.eigvals(np.linalg.solve(c.M, c.K)).real
        return float(np.sqrt(max(float(lam.max()), 0.0)))

    def derivative(self, t: float, y: NDArray[np.float64], tether_params: ArrayLike = (0.0, 0.0, 0.0, 0.0)) -> NDArray[np.float64]:
        """dy/dt at (t, y) with RHS tether parameters [F, theta, phi0, phi_rate]."""
        m = _Tethered(self, tether_params)
        dy = np.empty(7 + 2 * self.n)
        m.rhs(float(t), np.ascontiguousarray(y, dtype=float), m.p, m.work_for(dy), dy)
        return dy


def build_model(
    payload: "Payload", *, tether_attachment: float | ArrayLike = 0.5, damping: DampingConvention = "energy_fraction"
) -> PayloadModel:
    """Assemble ``payload``; a scalar ``tether_attachment`` means r_t = (0, 0, a_t)."""
    r_t = np.asarray(tether_attachment, dtype=float)
    if r_t.ndim == 0:
        r_t = np.array([0.0, 0.0, float(r_t)])
    if r_t.shape != (3,) or not np.all(np.isfinite(r_t)):
        raise ParameterError(f"tether attachment must be a scalar a_t or a 3-vector in m, got {tether_attachment!r}")
    return PayloadModel(payload, assemble(payload, damping=damping), r_t)


@dataclass(frozen=True, eq=False)
class PayloadState:
    """Instantaneous state; body frame, SI units.

    t: s after separation; quat: [x, y, z, w] body -> inertial; omega: rad/s;
    q: modal coordinates (dimensionless); qdot: 1/s.
    """

    t: float
    quat: NDArray[np.float64]
    omega: NDArray[np.float64]
    q: NDArray[np.float64]
    qdot: NDArray[np.float64]

    @property
    def vector(self) -> NDArray[np.float64]:
        return np.concatenate([self.quat, self.omega, self.q, self.qdot])

    @classmethod
    def from_vector(cls, t: float, y: NDArray[np.float64], n: int) -> "PayloadState":
        y = np.asarray(y, dtype=float)
        return cls(float(t), y[0:4].copy(), y[4:7].copy(), y[7 : 7 + n].copy(), y[7 + n : 7 + 2 * n].copy())


def _static_deflection(
    model: PayloadModel, omega: NDArray[np.float64], omega_dot: NDArray[np.float64] | None = None
) -> NDArray[np.float64]:
    """Deflection q balancing the centrifugal load of rate ``omega`` and the
    inertial load of hub acceleration ``omega_dot`` (qddot = 0, qdot = 0):

        (K - W2) q = 1/2 A1 w - g wdot.
    """
    c = model.coefficients
    if c.n == 0:
        return np.zeros(0)
    A1 = c.I1 @ omega
    W2 = np.einsum("ija,a->ij", c.I2 @ omega, omega)
    load = 0.5 * A1 @ omega
    if omega_dot is not None:
        load = load - c.g @ omega_dot
    return np.linalg.solve(c.K - W2, load)


def _quasi_static_booms(
    model: PayloadModel, omega: NDArray[np.float64], inertia: NDArray[np.float64]
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Boom state that follows the rigid torque-free motion quasi-statically.

    A tip-off makes the transverse rate rotate in the body frame, so the booms
    carry a slowly rotating load; starting them at its static response, with
    the rate of change of that response, avoids exciting free boom vibration
    that a real separation would not have produced in this form.
    """

    def wdot(w: NDArray[np.float64]) -> NDArray[np.float64]:
        return np.linalg.solve(inertia, -np.cross(w, inertia @ w))

    wd = wdot(omega)
    q = _static_deflection(model, omega, wd)
    dt = 1e-4
    qp = _static_deflection(model, omega + wd * dt, wdot(omega + wd * dt))
    qm = _static_deflection(model, omega - wd * dt, wdot(omega - wd * dt))
    return q, (qp - qm) / (2 * dt)


def initial_state(
    model: PayloadModel,
    *,
    spin_rate: float,
    coning_half_angle: float,
    nutation_phase: float = 0.0,
    booms: Literal["quasi_static", "static", "rest"] = "quasi_static",
    attitude: Literal["body_aligned", "momentum_aligned"] = "body_aligned",
) -> PayloadState:
    """State at separation for a given spin rate (rad/s) and tip-off coning half-angle (rad).

    The transverse rate is chosen so that the angle between body z and H is
    ``coning_half_angle``; ``nutation_phase`` places it in the body x-y plane.
    ``booms='quasi_static'`` (default) starts the booms on the quasi-static
    response to the rigid coning motion (deflection and its rate);
    ``'static'``: centrifugal equilibrium of the frozen rate, at rest;
    ``'rest'``: undeformed and at rest. ``attitude='body_aligned'``: N coincides with
    B at separation (the SPEC default); ``'momentum_aligned'``: H along inertial Z.
    """
    if not (0.0 <= coning_half_angle < np.pi / 2):
        raise ParameterError(f"tip-off coning half-angle must be in [0, 90) deg, got {np.degrees(coning_half_angle)} deg")
    if not (np.isfinite(spin_rate) and spin_rate > 0.0):
        raise ParameterError(f"spin rate must be > 0 rad/s, got {spin_rate}")
    c = model.coefficients
    u = np.array([np.cos(nutation_phase), np.sin(nutation_phase), 0.0])
    q = np.zeros(c.n)
    v = np.zeros(c.n)
    w = np.array([0.0, 0.0, spin_rate])
    for _ in range(50):  # fixed point: the tilt of h depends on I(q), q on omega
        Iq = c.I0 + np.einsum("i,iab->ab", q, c.I1) + np.einsum("i,j,ijab->ab", q, q, c.I2)
        # h = Iq w must make angle theta with z: solve for the transverse rate magnitude s.
        gam = v @ c.g + np.einsum("i,j,ija->a", q, v, c.G)  # boom-rate momentum
        hz = lambda s: Iq @ (np.array([0, 0, spin_rate]) + s * u) + gam  # noqa: E731
        s_lo, s_hi = 0.0, spin_rate * 10.0
        target = np.tan(coning_half_angle)
        for _ in range(200):
            s_mid = 0.5 * (s_lo + s_hi)
            h = hz(s_mid)
            if np.hypot(h[0], h[1]) / h[2] < target:
                s_lo = s_mid
            else:
                s_hi = s_mid
        w_new = np.array([0.0, 0.0, spin_rate]) + 0.5 * (s_lo + s_hi) * u
        v_new = np.zeros(c.n)
        if booms == "quasi_static":
            q_new, v_new = _quasi_static_booms(model, w_new, Iq)
        elif booms == "static":
            q_new = _static_deflection(model, w_new)
        elif booms == "rest":
            q_new = np.zeros(c.n)
        else:
            raise ParameterError(f"initial.booms must be 'quasi_static', 'static' or 'rest', got {booms!r}")
        done = (np.allclose(w_new, w, rtol=0, atol=1e-15) and np.allclose(q_new, q, rtol=0, atol=1e-15)
                and np.allclose(v_new, v, rtol=0, atol=1e-15))
        w, q, v = w_new, q_new, v_new
        if done:
            break
    quat = np.array([0.0, 0.0, 0.0, 1.0])
    if attitude == "momentum_aligned":
        h = ((c.I0 + np.einsum("i,iab->ab", q, c.I1) + np.einsum("i,j,ijab->ab", q, q, c.I2)) @ w
             + v @ c.g + np.einsum("i,j,ija->a", q, v, c.G))
        hb = h / np.linalg.norm(h)
        # Rotation taking hb (body) onto inertial Z: axis hb x Z, angle between them.
        axis = np.cross(hb, [0.0, 0.0, 1.0])
        s = np.linalg.norm(axis)
        ang = np.arctan2(s, hb[2])
        if s > 0:
            quat = np.concatenate([np.sin(ang / 2) * axis / s, [np.cos(ang / 2)]])
    elif attitude != "body_aligned":
        raise ParameterError(f"initial.attitude must be 'body_aligned' or 'momentum_aligned', got {attitude!r}")
    return PayloadState(0.0, quat, w, q, v)


@dataclass(frozen=True, eq=False)
class Trajectory:
    """Sampled solution with derived quantities (all arrays indexed by sample).

    t (s after separation), y (state vectors), plus properties computed on
    demand: quat, omega, q, qdot, h_body and h_inertial (N m s), kinetic and
    potential energy (J), dissipation power (W, >= 0), deviation, coning
    half-angle, momentum offset (rad), and ``wall_time`` (s).
    """

    model: PayloadModel
    t: NDArray[np.float64]
    y: NDArray[np.float64]
    field: NDArray[np.float64] = field(default_factory=lambda: np.array([0.0, 0.0, 1.0]))
    wall_time: float = 0.0
    n_rhs: int = 0

    @property
    def n(self) -> int:
        return self.model.n

    @property
    def quat(self) -> NDArray[np.float64]:
        return self.y[:, 0:4]

    @property
    def omega(self) -> NDArray[np.float64]:
        return self.y[:, 4:7]

    @property
    def q(self) -> NDArray[np.float64]:
        return self.y[:, 7 : 7 + self.n]

    @property
    def qdot(self) -> NDArray[np.float64]:
        return self.y[:, 7 + self.n :]

    @cached_property
    def inertia(self) -> NDArray[np.float64]:
        c, q = self.model.coefficients, self.q
        return c.I0 + np.einsum("ti,iab->tab", q, c.I1) + np.einsum("ti,tj,ijab->tab", q, q, c.I2)

    @cached_property
    def gamma(self) -> NDArray[np.float64]:
        c, q, v = self.model.coefficients, self.q, self.qdot
        return v @ c.g + np.einsum("ti,tj,ija->ta", q, v, c.G)

    @cached_property
    def h_body(self) -> NDArray[np.float64]:
        return np.einsum("tab,tb->ta", self.inertia, self.omega) + self.gamma

    @cached_property
    def rotation(self) -> NDArray[np.float64]:
        q = self.quat / np.linalg.norm(self.quat, axis=1, keepdims=True)
        x, y, z, w = q.T
        return np.stack(
            [
                np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)], -1),
                np.stack([2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)], -1),
                np.stack([2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)], -1),
            ],
            axis=1,
        )

    @cached_property
    def h_inertial(self) -> NDArray[np.float64]:
        return np.einsum("tab,tb->ta", self.rotation, self.h_body)

    @cached_property
    def kinetic_energy(self) -> NDArray[np.float64]:
        c, w, v = self.model.coefficients, self.omega, self.qdot
        return (
            0.5 * np.einsum("ta,tab,tb->t", w, self.inertia, w)
            + np.einsum("ta,ta->t", w, self.gamma)
            + 0.5 * np.einsum("ti,ij,tj->t", v, c.M, v)
        )

    @cached_property
    def potential_energy(self) -> NDArray[np.float64]:
        return 0.5 * np.einsum("ti,ij,tj->t", self.q, self.model.coefficients.K, self.q)

    @property
    def energy(self) -> NDArray[np.float64]:
        """T + V, J."""
        return self.kinetic_energy + self.potential_energy

    @cached_property
    def dissipation(self) -> NDArray[np.float64]:
        """Power dissipated in the booms, qdot^T D qdot (W)."""
        return np.einsum("ti,ij,tj->t", self.qdot, self.model.coefficients.D, self.qdot)

    @cached_property
    def deviation(self) -> NDArray[np.float64]:
        return deviation(self.quat, self.field)

    @cached_property
    def coning(self) -> NDArray[np.float64]:
        return coning_half_angle(self.h_body)

    @cached_property
    def momentum_offset(self) -> NDArray[np.float64]:
        return momentum_offset(self.h_inertial, self.field)

    def state(self, k: int) -> PayloadState:
        return PayloadState.from_vector(self.t[k], self.y[k], self.n)


def _check_state(model: PayloadModel, t: NDArray[np.float64], y: NDArray[np.float64]) -> None:
    """Raise IntegrationError at the first non-finite or out-of-model sample."""
    bad = ~np.all(np.isfinite(y), axis=1)
    if bad.any():
        k = int(np.argmax(bad))
        cols = np.where(~np.isfinite(y[k]))[0]
        raise IntegrationError(
            f"non-finite state at t = {t[k]:.6g} s after separation (state components {cols.tolist()}); "
            "the integration diverged: loosen nothing, check stiffness/damping inputs or tighten tolerances",
            time=t[k], reason="non-finite state",
        )
    n = model.n
    if n:
        tips = _tip_ratios(model, y[:, 7 : 7 + n])
        k_bad = np.where(tips.max(axis=1) > MAX_TIP_DEFLECTION_RATIO)[0]
        if k_bad.size:
            k = int(k_bad[0])
            j = int(np.argmax(tips[k]))
            raise IntegrationError(
                f"divergence at t = {t[k]:.6g} s after separation: boom {model.payload.booms[j].name!r} tip deflection "
                f"is {tips[k, j]:.3g} of its length (> {MAX_TIP_DEFLECTION_RATIO}); the small-deflection model "
                "no longer applies",
                time=t[k], reason="divergence",
            )


def _tip_ratios(model: PayloadModel, q: NDArray[np.float64]) -> NDArray[np.float64]:
    """|u_tip| / l per boom for samples q (T, n): tip mode values phi_n(1) = 2 (-1)^(n+1)."""
    out = np.empty((q.shape[0], len(model.payload.booms)))
    start = 0
    for j, b in enumerate(model.payload.booms):
        nm = b.n_modes
        tip = 2.0 * (-1.0) ** np.arange(nm)
        u1 = q[:, start : start + nm] @ tip
        u2 = q[:, start + nm : start + 2 * nm] @ tip
        out[:, j] = np.hypot(u1, u2)
        start += 2 * nm
    return out


def resolve_method(model: PayloadModel, method: str) -> str:
    """The method ``method`` stands for on ``model``: ``auto`` -> ``DOP853C``, or ``Radau``
    when the highest modal frequency exceeds :data:`STIFF_FREQUENCY`; others unchanged."""
    if method != "auto":
        return method
    return "Radau" if model.max_modal_frequency > STIFF_FREQUENCY else "DOP853C"


def method_advice(model: PayloadModel, options: IntegratorOptions, *, duration: float | None = None) -> str | None:
    """One line to show at start-up when the chosen method will be slow on ``model``, else None.

    Explicit methods (DOP853C, DOP853, RK45) and LSODA (whose Adams phase is
    held the same way) need a step of ~4.5 / omega_max; above
    :data:`STIFF_FREQUENCY` that is thousands of evaluations per simulated
    second. ``duration``: simulated seconds, for the estimate.
    """
    method = resolve_method(model, options.method)
    w = model.max_modal_frequency
    if w <= STIFF_FREQUENCY or method not in _EXPLICIT + ("LSODA",):
        return None
    evals_per_s = 12.0 * w / 4.5
    span = f" (~{evals_per_s * duration:.2g} evaluations for {duration:g} s of flight)" if duration else ""
    return (f"integrator.method={options.method} will be slow: the highest boom mode is {w:.0f} rad/s "
            f"(> {STIFF_FREQUENCY:.0f}), so an explicit step is held below ~{4.5 / w:.1e} s{span}; "
            "integrator.method=auto (Radau here) or Radau handles stiff booms")


class _Tethered(Model):
    """The single payload under the Eq. 11 tether, as the stepper's model (no events)."""

    rhs = staticmethod(tethered_payload)

    def __init__(self, model: PayloadModel, params: ArrayLike) -> None:
        self.payload_model = model
        self.p = np.ascontiguousarray(np.concatenate([np.asarray(params, dtype=float), model.tether_attachment,
                                                      model.rhs_buffer]))

    def work_for(self, y: NDArray[np.float64]) -> NDArray[np.float64]:
        return np.zeros(work_size(self.payload_model.n))

    def check(self, t: NDArray[np.float64], y: NDArray[np.float64]) -> None:
        _check_state(self.payload_model, t, y)

    def error(self, message: str, *, time: float, reason: str) -> Exception:
        return IntegrationError(message, time=time, reason=reason)


def _integrate_segment(
    model: PayloadModel, y0: NDArray[np.float64], times: NDArray[np.float64], params: NDArray[np.float64],
    options: IntegratorOptions, h0: float = 0.0,
) -> tuple[NDArray[np.float64], int, float]:
    """Integrate from times[0] with y0; returns states at ``times``, RHS count, the next step proposed
    (DOP853C and LSODA; 0 for the others)."""
    method = resolve_method(model, options.method)
    st = _Stepper(_Tethered(model, params), y0, float(times[0]), dataclasses.replace(options, method=method))
    st.h = float(h0)
    out = st.advance_to(float(times[-1]), times[1:])
    return np.concatenate([np.asarray(y0, dtype=float)[None, :], out.y]), st.n_rhs, st.h


def simulate(
    model: PayloadModel,
    state0: PayloadState,
    *,
    t_end: float,
    sample_dt: float = 0.1,
    tether: TetherProfile = NO_TETHER,
    options: IntegratorOptions = IntegratorOptions(),
    field: ArrayLike = (0.0, 0.0, 1.0),
    progress: Callable[[float], None] | None = None,
    progress_interval: float = 10.0,
) -> Trajectory:
    """Integrate from ``state0`` to ``t_end`` (s after separation), sampling every ``sample_dt``.

    The run is split at the tether's tension discontinuity so the solver never
    steps across it. Raises :class:`IntegrationError` on divergence or NaN,
    naming the time. ``progress``: called with the time reached (s after
    separation) every ``progress_interval`` simulated seconds; the integration
    then runs in chunks of that length (the step size carries over for DOP853C,
    so its result is the same; scipy's methods restart at each chunk).
    """
    if not (t_end > state0.t):
        raise ParameterError(f"t_end must be after the initial time {state0.t} s, got {t_end}")
    if not sample_dt > 0:
        raise ParameterError(f"sample_dt must be > 0 s, got {sample_dt}")
    n_samples = int(np.floor((t_end - state0.t) / sample_dt + 1e-9))
    grid = state0.t + sample_dt * np.arange(n_samples + 1)
    if grid[-1] < t_end - 1e-9:
        grid = np.append(grid, t_end)
    t_out, y_out = [grid[:1]], [state0.vector[None, :]]
    y = state0.vector
    calls = 0
    start = _time.perf_counter()
    for seg in tether.segments(state0.t, float(grid[-1])):
        inner = grid[(grid > seg.t_start + 1e-12) & (grid < seg.t_end - 1e-12)]
        times = np.concatenate([[seg.t_start], inner, [seg.t_end]])
        if progress is None:
            ys, k, _ = _integrate_segment(model, y, times, seg.params, options)
            calls += k
        else:
            ys, k = _integrate_chunked(model, y, times, seg.params, options, progress, progress_interval)
            calls += k
        _check_state(model, times, ys)
        keep = ys[1:]
        t_keep = times[1:]
        t_out.append(t_keep)
        y_out.append(keep)
        y = ys[-1]
    t_all = np.concatenate(t_out)
    y_all = np.concatenate(y_out)
    # Segment ends that are not on the sample grid are dropped from the output.
    on_grid = np.isin(np.round(t_all, 9), np.round(grid, 9))
    return Trajectory(
        model, t_all[on_grid], y_all[on_grid], np.asarray(field, dtype=float),
        wall_time=_time.perf_counter() - start, n_rhs=calls,
    )


def _integrate_chunked(
    model: PayloadModel, y0: NDArray[np.float64], times: NDArray[np.float64], params: NDArray[np.float64],
    options: IntegratorOptions, progress: Callable[[float], None], interval: float,
) -> tuple[NDArray[np.float64], int]:
    """:func:`_integrate_segment` in chunks of ~``interval`` s, reporting progress after each."""
    out = np.empty((len(times), len(y0)))
    out[0] = y0
    calls, h, i0, y = 0, 0.0, 0, y0
    while i0 < len(times) - 1:
        i1 = int(np.searchsorted(times, times[i0] + interval, side="right")) - 1
        i1 = min(max(i1, i0 + 1), len(times) - 1)
        ys, k, h = _integrate_segment(model, y, times[i0 : i1 + 1], params, options, h0=h)
        calls += k
        out[i0 + 1 : i1 + 1] = ys[1:]
        y, i0 = ys[-1], i1
        progress(float(times[i1]))
    return out, calls


class Stepper:
    """Advance a payload by steps of dt with an inertial tether force held over each step.

    The payload node drives this: it receives the inertial tension vector for
    the coming step and asks for the state at the end (and optional
    intermediate samples). The torque is recomputed from that force and the
    current attitude in every RHS call.
    """

    def __init__(self, model: PayloadModel, state: PayloadState, *, options: IntegratorOptions = IntegratorOptions()) -> None:
        self.model = model
        self.options = options
        self._t = state.t
        self._y = state.vector
        self._h = 0.0
        self.n_rhs = 0

    @property
    def state(self) -> PayloadState:
        return PayloadState.from_vector(self._t, self._y, self.model.n)

    @property
    def t(self) -> float:
        return self._t

    def step(self, dt: float, force_inertial: ArrayLike = (0.0, 0.0, 0.0), *, n_samples: int = 1) -> Trajectory:
        """Integrate over [t, t + dt] holding ``force_inertial`` (N, inertial frame).

        Returns the ``n_samples`` equally spaced states in (t, t + dt], the last
        at t + dt, as a :class:`Trajectory`.
        """
        if not (np.isfinite(dt) and dt > 0):
            raise ParameterError(f"step dt must be > 0 s, got {dt}")
        if n_samples < 1:
            raise ParameterError(f"n_samples must be >= 1, got {n_samples}")
        params = held_force_params(force_inertial)
        times = self._t + dt * np.arange(n_samples + 1) / n_samples
        ys, calls, h = _integrate_segment(self.model, self._y, times, params, self.options, h0=self._h)
        _check_state(self.model, times, ys)
        self.n_rhs += calls
        self._h = min(h, dt) if h > 0 else 0.0
        self._t = float(times[-1])
        self._y = ys[-1].copy()
        return Trajectory(self.model, times[1:], ys[1:])
