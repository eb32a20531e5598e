"""Lumped-mass tether for the coupled two-body system (issue 12; no rclpy).

The massless Kelvin-Voigt line of :mod:`.kernel` is replaced by N point masses
(beads) joined by N+1 tension-only Kelvin-Voigt segments, the ends at the two
payloads' attachment points; the equations are in :mod:`.lumped_kernel`.

Deployment scheme: the beads sit at material coordinates that scale with the
deployed length (all segments have the unstretched length ell / (N+1) and
stretch together as wire pays out), with the mass of the new wire carried from
the spool along the chain (upwind mass and momentum transport). This is the
"variable-length element" (scaled-coordinate) approach of the tether
deployment literature: R. P. Banerjee, "Dynamics of tethered payloads with
deployment rate control", J. Guidance 13 (4), 1990, 759-762, and E. Kim and
S. R. Vadali, "Modeling issues related to retrieval of flexible tethers from an
orbiting spacecraft", J. Guidance 18 (5), 1995, 1169-1176 (the
variable-length-element discretization, with its mass-flux terms); reviewed
in P. Williams, "Deployment/retrieval optimization for flexible tethered
satellite systems", Nonlinear Dynamics 52, 2008, 159-179. The simplifications
made here (exit velocity of the wire = the forward mass centre's, end half
segments not represented) are stated and their consequences (exact linear
momentum; the recorded accretion loss and angular-momentum source) are in
:mod:`.lumped_kernel` and tested (tests/test_lumped.py).

N = 0 is the massless line exactly (same segment law, same spool pull
T (1 + T / 2EA)); the tests compare it with :func:`.system.simulate_coupled`.

Integrator: the segments are stiff (longitudinal wave speed sqrt(EA / rho) ~
2.6 km/s: a segment of 0.05 m at separation oscillates at ~1e5 rad/s, far
above the 4.5 rad/s spin), so the run uses an implicit method (scipy Radau by
default) with a sparse finite-difference Jacobian pattern (the chain is
banded). Mode changes (thrust off, brake stick/slip, spool empty) are events
as in :mod:`.system`; the taut/slack switch is per segment inside the
right-hand side (a kink the adaptive step resolves) instead of an event.
"""

from __future__ import annotations

import time as _time
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np
from numpy.typing import NDArray
from scipy.integrate import solve_ivp
from scipy.sparse import lil_matrix

from .errors import CoupledConfigError, CoupledIntegrationError
from .kernel import OFF, spool_radius
from .lumped_kernel import N_EXTRA, N_LP, chain_forces, rhs_lumped, rhs_lumped_with_hold
from .system import CoupledModel, Event

__all__ = ["LumpedModel", "LumpedOptions", "LumpedTrajectory", "build_lumped", "initial_lumped_state", "lumped_from_scenario",
           "simulate_lumped"]


@dataclass(frozen=True, kw_only=True)
class LumpedOptions:
    """solve_ivp method and tolerances for the lumped-tether run."""

    method: str = "Radau"
    rtol: float = 1e-8
    atol: float = 1e-9
    max_step: float = np.inf
    max_events: int = 200_000
    sparse_jacobian: bool = True

    def __post_init__(self) -> None:
        if self.method not in ("DOP853", "RK45", "Radau", "BDF", "LSODA"):
            raise CoupledConfigError(f"lumped integrator method must be DOP853, RK45, Radau, BDF or LSODA, got {self.method!r}")
        if not (0 < self.rtol < 1 and 0 < self.atol < 1):
            raise CoupledConfigError(f"lumped integrator rtol and atol must be in (0, 1), got {self.rtol}, {self.atol}")


@dataclass(frozen=True, eq=False)
class LumpedModel:
    """A :class:`CoupledModel` whose line is N beads (``n_beads``), wire density ``rho`` (kg/m)."""

    coupled: CoupledModel
    n_beads: int
    rho: float
    ell0: float
    uniform_field: tuple[float, float, float] = (0.0, 0.0, 0.0)

    @property
    def n_coupled(self) -> int:
        return self.coupled.n_state

    @property
    def extra(self) -> slice:
        return slice(self.n_coupled, self.n_coupled + N_EXTRA)

    @property
    def n_state(self) -> int:
        return self.n_coupled + N_EXTRA + 6 * self.n_beads

    @property
    def bead_pos(self) -> slice:
        o = self.n_coupled + N_EXTRA
        return slice(o, o + 3 * self.n_beads)

    @property
    def bead_vel(self) -> slice:
        o = self.n_coupled + N_EXTRA + 3 * self.n_beads
        return slice(o, o + 3 * self.n_beads)

    @cached_property
    def lparams(self) -> NDArray[np.float64]:
        lp = np.zeros(N_LP)
        lp[0], lp[1], lp[2] = self.n_beads, self.rho, self.ell0
        lp[3:6] = self.uniform_field
        lp.setflags(write=False)
        return lp

    def forward_mass(self, ell):  # noqa: ANN001, ANN201
        """Translational mass of the forward payload with ``ell`` deployed, kg."""
        n = self.n_beads
        return self.coupled.forward_mass - self.rho * n * (np.asarray(ell) - self.ell0) / (n + 1)

    def bead_mass(self, ell):  # noqa: ANN001, ANN201
        return self.rho * np.asarray(ell) / (self.n_beads + 1)

    def derivative(self, t: float, y: NDArray[np.float64], mode: NDArray[np.float64]) -> NDArray[np.float64]:
        ba, bf = self.coupled.buffers
        return rhs_lumped(float(t), np.asarray(y, float), ba, bf, self.coupled.params, self.lparams,
                          np.asarray(mode, float))

    def evaluate(self, t: float, y: NDArray[np.float64], mode: NDArray[np.float64]):  # noqa: ANN201
        """(dy/dt, segment tensions, spool pull, holding torque) at (t, y) in ``mode``."""
        ba, bf = self.coupled.buffers
        return rhs_lumped_with_hold(float(t), np.asarray(y, float), ba, bf, self.coupled.params, self.lparams,
                                    np.asarray(mode, float))

    def holding_torque(self, t: float, y: NDArray[np.float64], mode: NDArray[np.float64]) -> float:
        m = np.array(mode, float)
        m[2] = 0.0
        return float(self.evaluate(t, y, m)[3])

    @cached_property
    def jac_sparsity(self):  # noqa: ANN201
        """Sparsity pattern: the coupled block dense and depending on every bead (spool pull); each bead on its
        neighbours and the coupled state."""
        n, nc, nb = self.n_state, self.n_coupled, self.n_beads
        S = lil_matrix((n, n), dtype=np.int8)
        ne = nc + N_EXTRA
        S[:ne, :nc] = 1
        if nb == 0:
            return S.tocsc()
        px, pv = self.bead_pos.start, self.bead_vel.start
        # the end beads act on the payloads; every segment on the spool pull (the mean over segments)
        S[:ne, px:] = 1
        for j in range(nb):
            rows_x = slice(px + 3 * j, px + 3 * j + 3)
            rows_v = slice(pv + 3 * j, pv + 3 * j + 3)
            S[rows_x, rows_v] = 1
            S[rows_v, :nc] = 1
            for i in (j - 1, j, j + 1):
                if 0 <= i < nb:
                    S[rows_v, px + 3 * i: px + 3 * i + 3] = 1
                    S[rows_v, pv + 3 * i: pv + 3 * i + 3] = 1
        return S.tocsc()

    @cached_property
    def _groups(self):  # noqa: ANN202
        """Greedy column colouring of :attr:`jac_sparsity` (columns in a group share no row)."""
        S = self.jac_sparsity
        n = S.shape[1]
        groups: list[list[int]] = []
        rows_of: list[set] = []
        for j in range(n):
            rows = set(S.indices[S.indptr[j]: S.indptr[j + 1]].tolist())
            for g, used in zip(groups, rows_of):
                if not (rows & used):
                    g.append(j)
                    used |= rows
                    break
            else:
                groups.append([j])
                rows_of.append(set(rows))
        return [np.array(g) for g in groups]

    def jacobian(self, t: float, y: NDArray[np.float64], mode: NDArray[np.float64]):  # noqa: ANN201
        """Finite-difference Jacobian on :attr:`jac_sparsity` (forward differences, step sqrt(eps) max(1, |y|)),
        as a sparse CSC matrix. (scipy's own num_jac grows its step without bound on the integral
        states' empty columns; this fixed step does not.)"""
        from scipy.sparse import csc_matrix

        ba, bf = self.coupled.buffers
        p, lp = self.coupled.params, self.lparams
        S = self.jac_sparsity
        f0 = rhs_lumped(t, y, ba, bf, p, lp, mode)
        h = 1.5e-8 * np.maximum(1.0, np.abs(y))
        data = np.zeros(S.nnz)
        for g in self._groups:
            yp = y.copy()
            yp[g] += h[g]
            df = rhs_lumped(t, yp, ba, bf, p, lp, mode) - f0
            for j in g:
                a, b = S.indptr[j], S.indptr[j + 1]
                data[a:b] = df[S.indices[a:b]] / h[j]
        return csc_matrix((data, S.indices, S.indptr), shape=S.shape)


def build_lumped(coupled: CoupledModel, *, n_beads: int, linear_density: float | None = None,
                 uniform_field: tuple[float, float, float] = (0.0, 0.0, 0.0)) -> LumpedModel:
    """The lumped-tether model of ``coupled`` with ``n_beads`` beads (linear density from its line config)."""
    if not (isinstance(n_beads, (int, np.integer)) and 0 <= n_beads <= 1000):
        raise CoupledConfigError(f"line.beads must be an integer in [0, 1000], got {n_beads!r}")
    rho = coupled.config.line.linear_density if linear_density is None else float(linear_density)
    if n_beads > 0 and not rho > 0:
        raise CoupledConfigError("a lumped-mass line (line.beads > 0) needs line.linear_density > 0 kg/m")
    if not coupled.config.spool.inertia > 0:
        raise CoupledConfigError("the lumped-mass line needs a spool with inertia (spool.inertia > 0 kg m^2)")
    return LumpedModel(coupled, int(n_beads), float(rho), float(coupled.config.separation.initial_length),
                       tuple(float(v) for v in uniform_field))


def initial_lumped_state(model: LumpedModel, y0: NDArray[np.float64], mode0: NDArray[np.float64]
                         ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Extend a coupled initial state: beads evenly on the straight line between the attachments, their
    velocities interpolated linearly between the attachment-point velocities (unstrained chain if the
    coupled line is). ``model.ell0`` must be the state's deployed length."""
    c = model.coupled
    if abs(y0[OFF["ell"]] - model.ell0) > 1e-12 * max(1.0, model.ell0):
        raise CoupledConfigError("initial_lumped_state: the state's deployed length differs from the model's ell0")
    y = np.zeros(model.n_state)
    y[: model.n_coupled] = y0
    ls = c.line(0.0, y0, np.asarray(mode0, float))
    pa, pf = ls[11:14], ls[14:17]
    va, vf = _attachment_velocities(c, y0)
    n = model.n_beads
    s = np.arange(1, n + 1) / (n + 1)
    y[model.bead_pos] = (pf[None, :] + s[:, None] * (pa - pf)[None, :]).ravel()
    y[model.bead_vel] = (vf[None, :] + s[:, None] * (va - vf)[None, :]).ravel()
    mode = np.array(mode0, float)
    mode[0] = 1.0
    return y, mode


def _attachment_velocities(c: CoupledModel, y: NDArray[np.float64]):  # noqa: ANN202
    from ..dynamics.equations import rotation_matrix

    sa, sf = c.aft_slice, c.forward_slice
    ya, yf = y[sa], y[sf]
    ra, rf = np.asarray(c.config.separation.attachment_aft), np.asarray(c.config.separation.attachment_forward)
    va = y[3:6] + rotation_matrix(ya[0:4]) @ np.cross(ya[4:7], ra)
    vf = y[9:12] + rotation_matrix(yf[0:4]) @ np.cross(yf[4:7], rf)
    return va, vf


@dataclass(frozen=True, eq=False)
class LumpedTrajectory:
    """Samples of a lumped-tether run (t s after separation, y states, mode per sample, events)."""

    model: LumpedModel
    t: NDArray[np.float64]
    y: NDArray[np.float64]
    modes: NDArray[np.float64]
    events: tuple[Event, ...] = ()
    field: NDArray[np.float64] = field(default_factory=lambda: np.array([0.0, 0.0, 1.0]))
    wall_time: float = 0.0
    n_rhs: int = 0

    @cached_property
    def coupled(self):  # noqa: ANN201
        """The payload/translation part as a :class:`~.system.CoupledTrajectory` (its line-derived
        properties are the massless line's formulas; use :attr:`tension_segments` for the chain)."""
        from .system import CoupledTrajectory

        return CoupledTrajectory(self.model.coupled, self.t, self.y[:, : self.model.n_coupled], self.modes,
                                 self.events, self.field)

    @cached_property
    def _eval(self):  # noqa: ANN202
        out = [self.model.evaluate(t, y, m) for t, y, m in zip(self.t, self.y, self.modes)]
        return np.array([o[1] for o in out]), np.array([o[2] for o in out])

    @property
    def tension_segments(self) -> NDArray[np.float64]:
        """Tension of each segment (forward -> aft), N; (samples, N+1)."""
        return self._eval[0]

    @property
    def tension(self) -> NDArray[np.float64]:
        """Tension of the segment at the spool (the forward end), N."""
        return self._eval[0][:, 0]

    @property
    def spool_pull(self) -> NDArray[np.float64]:
        return self._eval[1]

    @property
    def length(self) -> NDArray[np.float64]:
        return self.y[:, OFF["ell"]]

    @property
    def beads(self) -> NDArray[np.float64]:
        """Bead positions, (samples, N, 3), m."""
        return self.y[:, self.model.bead_pos].reshape(len(self.t), self.model.n_beads, 3)

    @property
    def bead_velocities(self) -> NDArray[np.float64]:
        return self.y[:, self.model.bead_vel].reshape(len(self.t), self.model.n_beads, 3)

    @cached_property
    def linear_momentum(self) -> NDArray[np.float64]:
        m = self.model
        P = m.coupled.aft_mass * self.y[:, 3:6] + m.forward_mass(self.length)[:, None] * self.y[:, 9:12]
        return P + m.bead_mass(self.length)[:, None] * self.bead_velocities.sum(1)

    @cached_property
    def angular_momentum(self) -> NDArray[np.float64]:
        """About the frame origin: orbital (payloads + beads) + both payloads' spin + spool, N m s."""
        m = self.model
        c = self.coupled
        L = m.coupled.aft_mass * np.cross(self.y[:, 0:3], self.y[:, 3:6])
        L = L + m.forward_mass(self.length)[:, None] * np.cross(self.y[:, 6:9], self.y[:, 9:12])
        L = L + m.bead_mass(self.length)[:, None] * np.cross(self.beads, self.bead_velocities).sum(1)
        return L + c.aft.h_inertial + c.forward.h_inertial

    @property
    def scheme_angular_momentum(self) -> NDArray[np.float64]:
        """Integral of the scheme's angular-momentum source (N m s; see lumped_kernel)."""
        o = self.model.extra.start
        return self.y[:, o + 5: o + 8]

    @property
    def integrals(self) -> dict[str, NDArray[np.float64]]:
        """Running energy integrals, J (coupled ones plus attachment powers, spool pull, accretion loss,
        kinetic energy leaving the forward payload with the wire)."""
        o = self.model.extra.start
        w = dict(self.coupled.work)
        w.update(attach_aft=self.y[:, o], attach_forward=self.y[:, o + 1], spool_pull=self.y[:, o + 2],
                 deploy_loss=self.y[:, o + 3], wire_out=self.y[:, o + 4])
        return w

    @cached_property
    def energy_terms(self) -> dict[str, NDArray[np.float64]]:
        """:func:`.energy.energy_breakdown` at every sample."""
        from .energy import energy_breakdown

        rows = [energy_breakdown(self.model, t, y) for t, y in zip(self.t, self.y)]
        return {k: np.array([r[k] for r in rows]) for k in rows[0]}


class _LumpedRunner:
    def __init__(self, model: LumpedModel, options: LumpedOptions) -> None:
        self.model = model
        self.options = options
        self.n_rhs = 0
        self.events: list[Event] = []

    def _event_functions(self, mode):  # noqa: ANN001, ANN202
        m = self.model
        c = m.coupled
        ba, bf = c.buffers
        p, lp = c.params, m.lparams
        tau = c.config.spool.brake_torque
        evs = []
        if mode[1]:
            sr = c.config.thrust.shutoff_rate

            def shut(t, y, *_):
                return y[13] - sr

            shut.terminal, shut.direction, shut.kind = True, 1.0, "thrust_off"
            evs.append(shut)
        if mode[3]:
            if mode[2] != 0:
                s = mode[2]

                def stop(t, y, *_):
                    return y[13]

                stop.terminal, stop.direction, stop.kind = True, -s, "spool_stop"
                evs.append(stop)
            else:
                def unstick(t, y, *_):
                    return tau - abs(rhs_lumped_with_hold(t, y, ba, bf, p, lp, mode)[3])

                unstick.terminal, unstick.direction, unstick.kind = True, -1.0, "spool_slip"
                evs.append(unstick)
        L_tot = c.config.spool.total_length

        def empty(t, y, *_):
            return y[12] - L_tot

        empty.terminal, empty.direction, empty.kind = True, 1.0, "spool_empty"
        evs.append(empty)
        return evs

    def _switch(self, kind, t, y, mode):  # noqa: ANN001, ANN202
        m = self.model
        mode = mode.copy()
        tau = m.coupled.config.spool.brake_torque
        if kind == "thrust_off":
            mode[1], mode[3] = 0.0, 1.0
            mode[2] = 1.0 if y[13] >= 0 else -1.0
        elif kind == "spool_stop":
            y[13] = 0.0
            H = m.holding_torque(t, y, mode)
            mode[2] = 0.0 if abs(H) <= tau else -np.sign(H)
        elif kind == "spool_slip":
            H = m.holding_torque(t, y, mode)
            mode[2] = -np.sign(H) if H != 0 else 1.0
        elif kind == "spool_empty":
            raise CoupledIntegrationError(f"the spool ran out of wire at t = {t:.6g} s after separation", time=t)
        return mode

    def run(self, t0, y0, mode0, t_end, t_eval):  # noqa: ANN001, ANN201
        m = self.model
        c = m.coupled
        ba, bf = c.buffers
        p, lp = c.params, m.lparams
        o = self.options
        t, y, mode = float(t0), np.array(y0, float), np.array(mode0, float)
        ts, ys, ms = [], [], []
        n_ev = 0
        while t < t_end:
            extra = {}
            if o.method in ("Radau", "BDF") and o.sparse_jacobian:
                md_j = mode.copy()
                extra["jac"] = lambda tt, yy, *_a, _m=md_j: m.jacobian(tt, yy, _m)
            evs = self._event_functions(mode)
            te = t_eval[(t_eval > t) & (t_eval <= t_end)]
            if te.size == 0 or te[-1] < t_end:
                te = np.append(te, t_end)
            md = mode.copy()
            sol = solve_ivp(rhs_lumped, (t, t_end), y, method=o.method, rtol=o.rtol, atol=o.atol,
                            max_step=o.max_step, events=evs, t_eval=te, args=(ba, bf, p, lp, md), **extra)
            self.n_rhs += int(sol.nfev)
            if sol.status == -1 or not np.all(np.isfinite(sol.y)):
                raise CoupledIntegrationError(f"lumped integration failed near t = {sol.t[-1] if sol.t.size else t:.6g} s: "
                                              f"{sol.message}", time=float(sol.t[-1]) if sol.t.size else t)
            if sol.t.size:
                ts.append(sol.t)
                ys.append(sol.y.T)
                ms.append(np.repeat(md[None, :], sol.t.size, 0))
            if sol.status == 1:
                k = [i for i, e in enumerate(sol.t_events) if e.size][0]
                t_new = float(sol.t_events[k][0])
                y = np.array(sol.y_events[k][0], float)
                if t_new <= t + 1e-12 * max(1.0, abs(t)):
                    n_ev += 1000
                t = t_new
                kind = evs[k].kind
                mode = self._switch(kind, t, y, mode)
                self.events.append(Event(t, kind, tuple(float(v) for v in mode)))
                n_ev += 1
                if n_ev > o.max_events:
                    raise CoupledIntegrationError(f"more than {o.max_events} mode changes by t = {t:.6g} s", time=t)
            else:
                t = float(t_end)
                y = sol.y[:, -1].copy()
        return ts, ys, ms


def simulate_lumped(model: LumpedModel, y0: NDArray[np.float64], mode0: NDArray[np.float64], *, t_end: float,
                    t0: float = 0.0,
                    sample_dt: float = 0.5, options: LumpedOptions = LumpedOptions(),
                    field: NDArray[np.float64] | tuple = (0.0, 0.0, 1.0)) -> LumpedTrajectory:
    """Integrate the lumped-tether system from ``t0`` to ``t_end`` (s after separation)."""
    if not t_end > t0:
        raise CoupledConfigError(f"t_end must be after t0 = {t0} s, got {t_end}")
    if not sample_dt > 0:
        raise CoupledConfigError(f"sample_dt must be > 0 s, got {sample_dt}")
    grid = t0 + sample_dt * np.arange(1, int(np.floor((t_end - t0) / sample_dt + 1e-9)) + 1)
    if grid.size == 0 or grid[-1] < t_end - 1e-9:
        grid = np.append(grid, t_end)
    runner = _LumpedRunner(model, options)
    start = _time.perf_counter()
    ts, ys, ms = runner.run(t0, y0, mode0, t_end, grid)
    wall = _time.perf_counter() - start
    return LumpedTrajectory(model, np.concatenate([[t0], *ts]), np.concatenate([y0[None, :], *ys]),
                            np.concatenate([np.asarray(mode0, float)[None, :], *ms]), tuple(runner.events),
                            np.asarray(field, float), wall_time=wall, n_rhs=runner.n_rhs)


def chain_tensions(pf, pa, X, ell, EA):  # noqa: ANN001, ANN201
    """Static segment tensions of a chain at rest (N), for the verification tests."""
    z = np.zeros(3)
    X = np.asarray(X, float).reshape(-1, 3)
    return chain_forces(np.asarray(pf, float), z, np.asarray(pa, float), z, X, np.zeros_like(X), float(ell), 0.0,
                        float(EA), 0.0)


def deployed_radius(model: LumpedModel, ell: float) -> float:
    return float(spool_radius(float(ell), model.coupled.params))


def lumped_from_scenario(scenario, *, n_beads: int | None = None):  # noqa: ANN001, ANN201
    """(model, y0, mode0) of a coupled scenario with its ``line.beads`` (or ``n_beads``) lumped-mass line.

    The scenario layer is imported lazily (core modules do not depend on it at import time).
    """
    from ..scenario.coupled_build import build_coupled_simulation

    sim = build_coupled_simulation(scenario)
    s = sim.factory(sim.config)
    n = int(scenario.line.beads if n_beads is None else n_beads)
    lm = build_lumped(s.model, n_beads=n)
    y, mode = initial_lumped_state(lm, s.y0, s.mode0)
    return lm, y, mode
