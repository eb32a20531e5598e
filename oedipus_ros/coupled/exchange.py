"""The coupled run split for the node graph: the line side predicts, each payload integrates itself.

The exchange scheme of the coupled graph (docs/COUPLED.md, "The graph"):

1. At a lock-step boundary t_k the tether side holds the line state (both mass
   centres, deployed length, spool rate, energy integrals; 19 components) and
   receives each payload's *own* state at t_k (quaternion, body rates, modal
   coordinates and rates: the payload nodes' telemetry).
2. :class:`LinePredictor` integrates the whole coupled ODE system (the
   monolithic equations and events of :mod:`.system`) from that composed state
   over [t_k, t_k + h]: the payloads' motion over the step is *predicted by the
   coupled model itself* started from the payloads' states, so the stiff line
   is integrated with adaptive steps together with the attachment points'
   motion it depends on (no stiff force is held or extrapolated across a step).
   It samples, every ``profile_dt``, the inertial line force on each payload and
   the spool's axial momentum p = J_s (omega_f . a + sigma) and its rate Q: a
   force *profile* for the step.
3. Each payload (:class:`DrivenPayload`) integrates its own equations over the
   step with the profile, interpolated by a cubic spline (the torque from its
   own attitude, the gravity-gradient torque from its own attitude, for the
   forward payload the rotor momentum p a and reaction -Q a), exactly the
   decoupled equations of :mod:`.driven`.
4. The next step starts from the payloads' integrated states (step 1): the
   prediction is corrected every step, so the prediction error does not grow.

Why it is stable: what crosses a step boundary is a smooth, sampled function of
time, not a stiff force held constant while the attachment point moves; the
payload integrating a profile that the coupled equations produced for its own
starting state reproduces the coupled motion up to the interpolation error of
the profile (cubic spline: O(profile_dt^4) for smooth parts), and the line state
never sees a payload state other than one integrated by the same equations.
There is no explicit feedback of a stiff force with a step delay, which is what
goes unstable when EA dt^2 / (mu l) is not small. The residual error is the
interpolation error (and the spline's ringing next to a kink: taut/slack with
line damping, spool stop) and is measured by the convergence table
(tests/graph/test_coupled_graph.py, docs/COUPLED.md).

Both sides integrate through the one stepper (:mod:`oedipus_ros.stepping`): the line side the
coupled system (:class:`.system.CoupledSystem`), each payload the payload kernel with the
profile's spline as its effector (:func:`driven_payload`, compiled). Plain numpy / numba / scipy;
no rclpy. :mod:`oedipus_ros.nodes.coupled_tether_node` and the coupled mode of
:mod:`oedipus_ros.nodes.payload_node` are the shells.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy.interpolate import CubicSpline

from ..dynamics.integrate import Trajectory
from ..dynamics.kernel import (IN_E_B, IN_GG, IN_H_ROTOR, IN_TORQUE, payload_rhs, rotation_into, SCRATCH_R,
                               SCRATCH_V, work_size as payload_work_size)
from ..errors import IntegrationError, ParameterError
from ..stepping import COMPILED, Event, Model, Stepper
from ..stepping.jit import njit, purge_stale_cache
from .energy_massless import attachment_powers
from .kernel import attached_force, gravity_k, line_state, massless_rhs, MODE
from .system import CoupledModel, CoupledOptions, CoupledSystem

# driven_payload (below) calls into the payload kernel and the coupled kernel's gravity: numba's cache
# of this module must follow them.
purge_stale_cache(__file__, ("oedipus_ros.dynamics.kernel", "oedipus_ros.coupled.kernel"))

N_LINE = 19
_GL_X, _GL_W = np.polynomial.legendre.leggauss(4)
#: the attachment-work integral of a step is accepted from its samples when fine and coarse Simpson
#: agree to this (J, relative to 1 + step * max |power|); else the step is integrated on dense output
WORK_TOL = 1e-8


@dataclass(frozen=True)
class ForceProfile:
    """A payload's inputs over one step, sampled: t (s after separation, K >= 2 increasing, from the
    step start to its end), force (K, 3; N, inertial, on this payload), and for the forward payload the
    spool's axial momentum p (K; N m s) and its rate Q (K; N m) (zeros for the aft payload)."""

    t: NDArray[np.float64]
    force: NDArray[np.float64]
    spool_momentum: NDArray[np.float64]
    spool_torque: NDArray[np.float64]

    def __post_init__(self) -> None:
        t = np.asarray(self.t)
        if t.ndim != 1 or t.size < 2 or np.any(np.diff(t) <= 0):
            raise ParameterError("force profile: times must be >= 2 increasing values")
        if np.shape(self.force) != (t.size, 3) or np.shape(self.spool_momentum) != (t.size,) \
                or np.shape(self.spool_torque) != (t.size,):
            raise ParameterError("force profile: force (K, 3), spool_momentum (K,), spool_torque (K,) for K times")

    def spline(self) -> CubicSpline:
        """Cubic spline (not-a-knot; linear for 2 points) of [force, p, Q] over t."""
        data = np.column_stack([self.force, self.spool_momentum, self.spool_torque])
        return CubicSpline(self.t, data, axis=0, bc_type="not-a-knot" if self.t.size > 3 else "natural")


@dataclass(frozen=True)
class LineStep:
    """What one predicted step gives: the two profiles, and the line samples at ``t_samples``:
    tension (N), deployed length (m) and its rate (m/s), spool rate (rad/s), distance between the
    attachment points (m), line direction (aft -> forward, inertial unit vector)."""

    aft: ForceProfile
    forward: ForceProfile
    t_samples: NDArray[np.float64]
    tension: NDArray[np.float64]
    length: NDArray[np.float64]
    length_rate: NDArray[np.float64]
    spool_rate: NDArray[np.float64]
    distance: NDArray[np.float64]
    direction: NDArray[np.float64]
    #: mass centres at ``t_samples`` (K, 6): aft y[0:3], forward y[6:9], m, falling frame (the visualization)
    centres: NDArray[np.float64] | None = None


class LinePredictor:
    """The tether side: the line state, advanced a step at a time from the payloads' reported states."""

    def __init__(self, model: CoupledModel, y0: NDArray[np.float64], mode0: NDArray[np.float64], *,
                 t0: float = 0.0, options: CoupledOptions = CoupledOptions(), energy: bool = False) -> None:
        """``energy``: also integrate the power through each attachment point and the spool pull's
        (:attr:`attach_work`, J, of :func:`.energy_massless.attachment_powers`). Per step: composite
        Simpson over the profile's samples (uniform, a multiple of 4 intervals), accepted when it agrees
        with Simpson over every other sample to WORK_TOL (smooth power: its error is ~1e-9 J per step
        here); otherwise (the separation spike, a taut/slack or spool event inside the step) the step is
        integrated again with the solver's dense output and 4-point Gauss-Legendre quadrature over every
        solver step (:attr:`n_dense_work` counts those). The prediction itself is the same either way."""
        self.model = model
        self.options = options
        self.system = CoupledSystem(model, mode0)
        self._stepper = Stepper(self.system, np.asarray(y0, dtype=float), t0, options)
        self.energy = bool(energy)
        #: [attach_power_aft, attach_power_forward, spool_pull_work] integrated since t0, J (``energy``)
        self.attach_work = np.zeros(3)
        #: steps whose work integral needed the dense re-integration
        self.n_dense_work = 0
        self._yl = np.array(y0[:N_LINE], dtype=float)

    @property
    def t(self) -> float:
        return self._stepper.t

    @property
    def mode(self) -> NDArray[np.float64]:
        return np.array(self.system.mode())

    @property
    def events(self) -> tuple[Event, ...]:
        return tuple(self._stepper.events)

    @property
    def line_state(self) -> NDArray[np.float64]:
        """The line side's state (the first 19 components of the coupled state)."""
        return self._yl.copy()

    def compose(self, aft: NDArray[np.float64], forward: NDArray[np.float64]) -> NDArray[np.float64]:
        m = self.model
        y = np.empty(m.n_state)
        y[:N_LINE] = self._yl
        y[m.aft_slice] = aft
        y[m.forward_slice] = forward
        return y

    def _consistent_mode(self, t: float, y: NDArray[np.float64]) -> None:
        """After the payload states were replaced, the taut/slack mode must match the strain's sign."""
        mode = self.mode
        gate = self.model.line(t, y, mode)[17]
        kind = "slack" if (mode[0] and gate < 0) else "taut" if (not mode[0] and gate > 0) else None
        if kind is not None:
            self.system.switch(kind, t, y)
            self._stepper.events.append(Event(t, kind, self.system.mode()))

    def sample(self, t: float, y: NDArray[np.float64], mode: NDArray[np.float64]) -> NDArray[np.float64]:
        """[force on aft (3), force on forward (3), p, Q, T, ell, ell_rate, sigma, L, direction (3),
        aft mass centre (3), forward mass centre (3)] at (t, y)."""
        m = self.model
        ls = m.line(t, y, mode)
        f = ls[4] * ls[8:11]
        J = m.config.spool.inertia
        a = np.asarray(m.config.spool.axis)
        wf = y[m.forward_slice][4:7]
        p = J * (wf @ a + y[13])
        if J > 0:
            dy = m.derivative(t, y, mode)
            Q = J * (dy[m.forward_slice][4:7] @ a + dy[13])
        else:
            Q = 0.0
        return np.concatenate([-f, f, [p, Q, ls[4], y[12], ls[6], y[13], ls[0]], -ls[8:11], y[0:3], y[6:9]])

    def _step_work(self, t0: float, t1: float, y0: NDArray[np.float64], mode0: NDArray[np.float64],
                   grid: NDArray[np.float64], profile_t: NDArray[np.float64], t_all: NDArray[np.float64],
                   y_all: NDArray[np.float64], m_all: NDArray[np.float64]) -> NDArray[np.float64]:
        """The attachment and spool-pull work over one predicted step (J, (3,)); see ``__init__``."""
        n = profile_t.size - 1
        h = np.diff(profile_t)
        if n % 4 == 0 and np.allclose(h, h[0], rtol=1e-9, atol=0.0):
            hi = np.clip(np.searchsorted(t_all, profile_t), 1, t_all.size - 1)
            idx = np.where(np.abs(t_all[hi - 1] - profile_t) <= np.abs(t_all[hi] - profile_t), hi - 1, hi)
            if np.all(np.abs(t_all[idx] - profile_t) <= 1e-9):
                P = attachment_powers(self.model, t_all[idx], y_all[idx], m_all[idx])
                w = np.ones(n + 1)
                w[1:-1:2], w[2:-1:2] = 4.0, 2.0
                fine = (h[0] / 3.0) * (w @ P)
                w2 = np.ones(n // 2 + 1)
                w2[1:-1:2], w2[2:-1:2] = 4.0, 2.0
                coarse = (2.0 * h[0] / 3.0) * (w2 @ P[::2])
                scale = (t1 - t0) * np.abs(P).max(axis=0)
                if np.all(np.abs(fine - coarse) <= WORK_TOL * (1.0 + scale)):
                    return fine
        self.n_dense_work += 1
        dense = Stepper(CoupledSystem(self.model, mode0), y0, t0, self.options, dense=True)
        adv = dense.advance_to(t1, grid)
        return self._work([(s.t_start, s.t_end, s.dense, np.asarray(s.mode)) for s in adv.segments])

    def _work(self, segments) -> NDArray[np.float64]:  # noqa: ANN001 - (t_a, t_b, OdeSolution, mode) list
        """Integral of :func:`.energy_massless.attachment_powers` over the segments (J, (3,))."""
        total = np.zeros(3)
        for ta, tb, sol, md in segments:
            ts = np.clip(np.asarray(sol.ts, dtype=float), ta, tb)
            a, b = ts[:-1], ts[1:]
            keep = b > a
            a, b = a[keep], b[keep]
            if a.size == 0:
                continue
            half = 0.5 * (b - a)
            nodes = (half[:, None] * _GL_X[None, :] + 0.5 * (a + b)[:, None]).ravel()
            Y = np.asarray(sol(nodes), dtype=float).T
            P = attachment_powers(self.model, nodes, Y, np.repeat(np.asarray(md, dtype=float)[None, :], nodes.size, 0))
            total += np.einsum("s,k,skc->c", half, _GL_W, P.reshape(a.size, _GL_W.size, 3))
        return total

    def advance(self, t1: float, aft: NDArray[np.float64], forward: NDArray[np.float64], *,
                profile_t: NDArray[np.float64], sample_t: NDArray[np.float64], spool_torque: bool = True) -> LineStep:
        """Predict [t, t1] from the payloads' states ``aft``, ``forward`` at the current time.

        ``profile_t``: the profile's times (from the current time to t1, included); ``sample_t``: the
        line-state sample times in (t, t1]. Returns the profiles and samples; keeps the line state at t1.
        ``spool_torque=False``: the forward profile's Q is left 0 (a payload takes its reaction from the
        interpolant of p, :class:`DrivenPayload`; Q costs a right-hand side per sample).
        """
        t0 = self.t
        if not t1 > t0:
            raise ParameterError(f"advance: t1 must be after the current time {t0} s, got {t1}")
        profile_t = np.asarray(profile_t, dtype=float)
        if abs(profile_t[0] - t0) > 1e-9 or abs(profile_t[-1] - t1) > 1e-9:
            raise ParameterError("advance: the profile must span the step [t, t1]")
        y = self.compose(aft, forward)
        self._consistent_mode(t0, y)
        grid = np.union1d(profile_t[1:], np.asarray(sample_t, dtype=float))
        mode_start = self.mode
        st = self._stepper
        st.t, st.y = t0, y
        adv = st.advance_to(t1, grid)
        t_all = np.concatenate([[t0], adv.t])
        y_all = np.concatenate([y[None, :], adv.y])
        m_all = np.concatenate([mode_start[None, :], adv.modes.reshape(-1, 4)])
        m = self.model
        rows = _sample_rows(t_all, np.ascontiguousarray(y_all), np.ascontiguousarray(m_all), self.system.p,
                            m.work(), m.forward_slice.start, float(m.config.spool.inertia),
                            np.asarray(m.config.spool.axis, dtype=float), bool(spool_torque))
        self._yl = np.array(st.y[:N_LINE])

        def at(times: NDArray[np.float64]) -> NDArray[np.float64]:
            # the nearest output time (the outputs are increasing; an event time may repeat)
            hi = np.clip(np.searchsorted(t_all, times), 1, t_all.size - 1)
            idx = np.where(np.abs(t_all[hi - 1] - times) <= np.abs(t_all[hi] - times), hi - 1, hi)
            if np.any(np.abs(t_all[idx] - times) > 1e-9):
                raise IntegrationError(f"line side: a sample time is missing in the step to {t1:.6g} s", time=t0)
            return rows[idx]

        P = at(profile_t)
        if self.energy:
            self.attach_work = self.attach_work + self._step_work(t0, t1, y, mode_start, grid, profile_t, t_all, y_all,
                                                                  m_all)
        S = at(np.asarray(sample_t, dtype=float))
        zeros = np.zeros(profile_t.size)
        return LineStep(
            aft=ForceProfile(profile_t, P[:, 0:3], zeros, zeros),
            forward=ForceProfile(profile_t, P[:, 3:6], P[:, 6], P[:, 7]),
            t_samples=np.asarray(sample_t, dtype=float), tension=S[:, 8], length=S[:, 9], length_rate=S[:, 10],
            spool_rate=S[:, 11], distance=S[:, 12], direction=S[:, 13:16], centres=S[:, 16:22])


@njit(cache=True)
def _sample_rows(t_all, y_all, m_all, p, work, fo, J, a, with_q):  # pragma: no cover - compiled
    """:meth:`LinePredictor.sample` for every row (t_all (n,), y_all (n, N), m_all (n, 4)): (n, 22);
    Q (column 7) only ``with_q`` (else 0: it costs a right-hand side per row)."""
    n = t_all.shape[0]
    out = np.empty((n, 22))
    q = p.copy()
    ls = np.empty(18)
    dy = np.empty(y_all.shape[1])
    for i in range(n):
        t = t_all[i]
        y = y_all[i]
        for j in range(4):
            q[MODE + j] = m_all[i, j]
        line_state(y, q, work, ls)
        f = ls[4] * ls[8:11]
        pm = J * (np.dot(y[fo + 4 : fo + 7], a) + y[13])
        Q = 0.0
        if with_q and J > 0:
            massless_rhs(t, y, q, work, dy)
            Q = J * (np.dot(dy[fo + 4 : fo + 7], a) + dy[13])
        out[i, 0:3] = -f
        out[i, 3:6] = f
        out[i, 6] = pm
        out[i, 7] = Q
        out[i, 8] = ls[4]
        out[i, 9] = y[12]
        out[i, 10] = ls[6]
        out[i, 11] = y[13]
        out[i, 12] = ls[0]
        out[i, 13:16] = -ls[8:11]
        out[i, 16:19] = y[0:3]
        out[i, 19:22] = y[6:9]
    return out


def _spline_at(x: NDArray[np.float64], c: NDArray[np.float64], t: NDArray[np.float64], col: int) -> NDArray[np.float64]:
    """Column ``col`` of the piecewise cubic (breaks x, coefficients c (4, K-1, m)) at times t."""
    i = np.clip(np.searchsorted(x, t, side="right") - 1, 0, x.size - 2)
    d = t - x[i]
    return ((c[0, i, col] * d + c[1, i, col]) * d + c[2, i, col]) * d + c[3, i, col]


# The driven payload's parameter vector: the coupled constants (gravity, the vertical, the spool's
# J and axis: kernel.P), the attachment point rho (3, body), the rotor's inertia (J_s for the forward
# payload, 0 for the aft), the number K of spline breaks, the payload block's offset, the breaks (K)
# and the spline's coefficients (4, K - 1, 4: [force (3), spool momentum p]), then the payload block.
_D_RHO, _D_J, _D_K, _D_BLOCK, _D_X = 31, 34, 35, 36, 37


@njit(cache=True)
def driven_payload(t, y, p, work, dy) -> None:  # noqa: ANN001
    """One payload driven by a force profile: the spline [force (3, N, inertial), p] at t (breaks and
    coefficients in p), the torque rho x (R^T F) from this payload's own attitude, the gravity gradient,
    and for the forward payload the rotor momentum p a and its reaction -Q a, Q = dp/dt of the same
    interpolant: the momentum the rotor exchanges over the step is then exactly the change of p,
    whatever p does between the samples (the separation spike turns the spool within a millisecond;
    a separately sampled Q would lose that impulse)."""
    K = int(p[_D_K])
    ox, oc = _D_X, _D_X + K
    lo, hi = 0, K - 1  # the interval of t: x[i] <= t < x[i + 1], clamped to the first and last
    while hi - lo > 1:
        mid = (lo + hi) // 2
        if p[ox + mid] <= t:
            lo = mid
        else:
            hi = mid
    i = lo
    d = t - p[ox + i]
    n1 = K - 1
    rotation_into(y, 0, work, SCRATCH_R)
    spool_p = 0.0
    spool_q = 0.0
    for col in range(4):
        c0 = p[oc + (0 * n1 + i) * 4 + col]
        c1 = p[oc + (1 * n1 + i) * 4 + col]
        c2 = p[oc + (2 * n1 + i) * 4 + col]
        c3 = p[oc + (3 * n1 + i) * 4 + col]
        if col < 3:
            work[SCRATCH_V + col] = ((c0 * d + c1) * d + c2) * d + c3
        else:
            spool_p = ((c0 * d + c1) * d + c2) * d + c3
            spool_q = (3.0 * c0 * d + 2.0 * c1) * d + c2
    attached_force(work, SCRATCH_R, p, _D_RHO, work, SCRATCH_V, gravity_k(t, p), work, 0)
    J = p[_D_J]
    if J > 0.0:
        a0, a1, a2 = p[11], p[12], p[13]
        k = work[IN_GG]
        e0, e1, e2 = work[IN_E_B], work[IN_E_B + 1], work[IN_E_B + 2]
        ae = a0 * e0 + a1 * e1 + a2 * e2
        work[IN_TORQUE] += -spool_q * a0 + 3.0 * k * J * ae * (e1 * a2 - e2 * a1)
        work[IN_TORQUE + 1] += -spool_q * a1 + 3.0 * k * J * ae * (e2 * a0 - e0 * a2)
        work[IN_TORQUE + 2] += -spool_q * a2 + 3.0 * k * J * ae * (e0 * a1 - e1 * a0)
        work[IN_H_ROTOR] = spool_p * a0
        work[IN_H_ROTOR + 1] = spool_p * a1
        work[IN_H_ROTOR + 2] = spool_p * a2
    payload_rhs(y, 0, p, int(p[_D_BLOCK]), work, 0, dy, 0)


class _Driven(Model):
    """One payload driven by a force profile, as the stepper's model (no events)."""

    rhs = staticmethod(driven_payload)

    def __init__(self, which: str, block: NDArray[np.float64], head: NDArray[np.float64]) -> None:
        self.which, self.block, self.head = which, block, head
        self.p = head
        self.label = f"{which} payload integration"

    def set_spline(self, x: NDArray[np.float64], c: NDArray[np.float64]) -> None:
        head = self.head.copy()
        head[_D_K] = x.size
        head[_D_BLOCK] = _D_X + x.size + c.size
        self.p = np.ascontiguousarray(np.concatenate([head, x, np.ravel(c), self.block]))

    def work_for(self, y: NDArray[np.float64]) -> NDArray[np.float64]:
        return np.zeros(payload_work_size(int(self.block[0])))

    def error(self, message: str, *, time: float, reason: str) -> Exception:
        return IntegrationError(message, time=time)


class DrivenPayload:
    """One payload integrating itself over a step, driven by a :class:`ForceProfile` (the decoupled
    equations of :mod:`.driven`; the forward payload with the spool rotor's momentum and reaction)."""

    def __init__(self, model: CoupledModel, which: str, y0: NDArray[np.float64], *, t0: float = 0.0,
                 rtol: float = 1e-10, atol: float = 1e-12, method: str = "DOP853", compiled: bool = True) -> None:
        """``compiled``: with ``method`` DOP853 (or DOP853C), integrate with the compiled loop (the same
        method, the step size carried from step to step) instead of scipy's ``solve_ivp`` (the reference
        path)."""
        if which not in ("aft", "forward"):
            raise ParameterError(f"which must be 'aft' or 'forward', got {which!r}")
        self.model = model
        self.which = which
        # "DOP853C" (the compiled coupled core's name for the same method) runs the compiled loop here too,
        # and scipy's DOP853 on the reference path (the profile spline is not a scipy-callable for it).
        self.compiled = bool(compiled) and method in ("DOP853", "DOP853C")
        self.rtol, self.atol, self.method = rtol, atol, "DOP853" if method == "DOP853C" else method
        pm = model.aft if which == "aft" else model.forward_body
        head = np.zeros(_D_X)
        head[:31] = model.params
        head[_D_RHO: _D_RHO + 3] = (model.config.separation.attachment_aft if which == "aft"
                                    else model.config.separation.attachment_forward)
        self._J = model.config.spool.inertia if which == "forward" else 0.0
        head[_D_J] = self._J
        self._a = np.asarray(model.config.spool.axis, dtype=float)
        self._system = _Driven(which, pm.rhs_buffer, head)
        options = CoupledOptions(method=COMPILED if self.compiled else self.method, rtol=rtol, atol=atol)
        self._stepper = Stepper(self._system, np.array(y0, dtype=float), float(t0), options)
        #: the published model: the forward one keeps the spool's inertia (the rotor turning with it)
        self.payload_model = model.aft if which == "aft" else model.forward

    @property
    def t(self) -> float:
        return self._stepper.t

    @property
    def y(self) -> NDArray[np.float64]:
        return self._stepper.y.copy()

    def step(self, profile: ForceProfile, sample_t: NDArray[np.float64]) -> Trajectory:
        """Integrate over the profile's span (it must start at the current time); samples at ``sample_t``
        (in (t, t_end], the last one the step end). The forward payload's h_body includes the rotor's
        relative momentum (p - J_s omega . a) a, as the coupled run's does."""
        t0, t1 = float(profile.t[0]), float(profile.t[-1])
        if abs(t0 - self.t) > 1e-9:
            raise ParameterError(f"profile starts at {t0} s, the payload is at {self.t} s")
        sample_t = np.asarray(sample_t, dtype=float)
        if sample_t.size == 0 or abs(sample_t[-1] - t1) > 1e-9:
            raise ParameterError("the last sample time must be the step end")
        x = np.ascontiguousarray(profile.t, dtype=float)
        if self.compiled and x.size > 3:  # the same not-a-knot spline, built in compiled code
            c = not_a_knot_coefficients(x, np.ascontiguousarray(np.column_stack([profile.force,
                                                                                  profile.spool_momentum])))
        else:
            sp = profile.spline()
            c = np.ascontiguousarray(sp.c[:, :, 0:4])
            x = np.ascontiguousarray(sp.x)
        self._system.set_spline(x, c)
        self._stepper.t = t0
        ys = self._stepper.advance_to(t1, sample_t).y
        p = _spline_at(x, c, sample_t, 3) if self._J > 0 else None
        return self.trajectory(sample_t, ys, p)

    def trajectory(self, t: NDArray[np.float64], ys: NDArray[np.float64],
                   spool_momentum: NDArray[np.float64] | None = None) -> Trajectory:
        tr = Trajectory(self.payload_model, np.asarray(t, dtype=float), ys)
        if self._J > 0 and spool_momentum is not None:
            rel = np.asarray(spool_momentum) - self._J * (ys[:, 4:7] @ self._a)
            tr.__dict__["h_body"] = tr.h_body + rel[:, None] * self._a[None, :]
        return tr


@njit(cache=True)
def not_a_knot_coefficients(x: NDArray[np.float64], y: NDArray[np.float64]):  # pragma: no cover - compiled
    """Coefficients (4, K-1, m) of the not-a-knot cubic spline through (x (K,), y (K, m)), K >= 4, in
    scipy's ``CubicSpline(x, y, bc_type="not-a-knot").c`` layout (highest power first, local variable
    x - x_i). The same equations as scipy's (the slopes from the tridiagonal system whose end rows are
    the not-a-knot conditions), solved by the Thomas algorithm instead of LAPACK's banded solver, so
    the coefficients agree to rounding (tests/graph/test_coupled_graph.py); per step this replaces scipy's
    Python-side construction, the payload node's largest cost after its integration."""
    n = x.shape[0]
    m = y.shape[1]
    dx = np.empty(n - 1)
    for i in range(n - 1):
        dx[i] = x[i + 1] - x[i]
    slope = np.empty((n - 1, m))
    for i in range(n - 1):
        for j in range(m):
            slope[i, j] = (y[i + 1, j] - y[i, j]) / dx[i]
    lo = np.zeros(n)  # sub-diagonal (row i, column i-1)
    di = np.zeros(n)
    up = np.zeros(n)  # super-diagonal (row i, column i+1)
    rhs = np.zeros((n, m))
    d = x[2] - x[0]
    di[0] = dx[1]
    up[0] = d
    for j in range(m):
        rhs[0, j] = ((dx[0] + 2.0 * d) * dx[1] * slope[0, j] + dx[0] ** 2 * slope[1, j]) / d
    for i in range(1, n - 1):
        lo[i] = dx[i]
        di[i] = 2.0 * (dx[i - 1] + dx[i])
        up[i] = dx[i - 1]
        for j in range(m):
            rhs[i, j] = 3.0 * (dx[i] * slope[i - 1, j] + dx[i - 1] * slope[i, j])
    d = x[n - 1] - x[n - 3]
    lo[n - 1] = d
    di[n - 1] = dx[n - 3]
    for j in range(m):
        rhs[n - 1, j] = (dx[n - 2] ** 2 * slope[n - 3, j] + (2.0 * d + dx[n - 2]) * dx[n - 3] * slope[n - 2, j]) / d
    # Thomas algorithm (the system is diagonally dominant in its interior rows)
    cp = np.empty(n)
    dp = np.empty((n, m))
    cp[0] = up[0] / di[0]
    for j in range(m):
        dp[0, j] = rhs[0, j] / di[0]
    for i in range(1, n):
        den = di[i] - lo[i] * cp[i - 1]
        cp[i] = up[i] / den if i < n - 1 else 0.0
        for j in range(m):
            dp[i, j] = (rhs[i, j] - lo[i] * dp[i - 1, j]) / den
    s = np.empty((n, m))
    for j in range(m):
        s[n - 1, j] = dp[n - 1, j]
    for i in range(n - 2, -1, -1):
        for j in range(m):
            s[i, j] = dp[i, j] - cp[i] * s[i + 1, j]
    c = np.empty((4, n - 1, m))
    for i in range(n - 1):
        for j in range(m):
            t = (s[i, j] + s[i + 1, j] - 2.0 * slope[i, j]) / dx[i]
            c[0, i, j] = t / dx[i]
            c[1, i, j] = (slope[i, j] - s[i, j]) / dx[i] - t
            c[2, i, j] = s[i, j]
            c[3, i, j] = y[i, j]
    return c
