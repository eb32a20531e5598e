"""Lumped-mass tether for the coupled two-body system (no rclpy).

The massless Kelvin-Voigt line of :mod:`.kernel` is replaced by a chain of point
masses (beads) joined by tension-only Kelvin-Voigt segments, the ends at the two
payloads' attachment points: the beaded line kernel (:func:`.line.chain_forces`) composed
with the payloads, translation and spool (:func:`.kernel.beaded_rhs`).

State: the massless-line state of :mod:`.kernel` (same offsets, ``OFF``), followed by
``N_EXTRA`` running integrals / bookkeeping entries and the beads present now (n of them;
the number changes only at insertion events)::

    y = [coupled state (19 + 7 + 2 n_a + 7 + 2 n_f),
         P_aft, P_fwd, P_spool, E_insert, W_wire,   integrals (J), see below
         H_insert (3),                              angular momentum created by insertions (N m s)
         n,                                         number of beads present (a float; constant between events)
         W_tid_aft, W_tid_fwd, G_aft, G_fwd,        gravity integrals per payload (J), see below
         X_1 .. X_n (3 n), V_1 .. V_n (3 n)]        bead positions / velocities in N (m, m/s)

Chain (nodes 0 .. n+1): node 0 is the forward attachment p_f (the spool), node j
(1 <= j <= n) bead j, node n+1 the aft attachment p_a. Segment k joins node k-1
to node k. Segment 1, the spool-end segment, has the variable unstretched length
s = ell - n h (ell the deployed length, state offset 12); every other segment the
fixed unstretched length h (``line.segment_length``). Only segment 1 pulls on the
spool (T_s, :func:`.line.segment_tension`); with n = 0 segment 1 is the whole line
and this is the massless line exactly.

Masses: every bead has the mass m_b = rho h of one fixed segment (rho =
line.linear_density); the n fixed segments' wire (rho n h) is in the beads, the
spool-end segment's wire (rho s) and the wound wire stay in the forward payload,
whose translational mass is m_f = m_f0 - n rho h. Between insertions no mass
moves (no accretion terms): m_b Vdot_j = F_j + m_b (tidal + uniform field), and
linear momentum, angular momentum and energy are exactly those of a closed
mechanical system. Insertions (:func:`insert_bead`) carry all the scheme's
bookkeeping: see that function.

Integrals: P_aft' = F_a . v(p_a), P_fwd' = F_f . v(p_f) (line force times the
attachment-point velocity), P_spool' = T_s elldot (power of the pull on the spool
rotor); E_insert, W_wire and H_insert change only at insertions / removals. D_line
(coupled offset 18) is the sum over segments of c s_k epsdot_k^2. Gravity, per payload:
W_tid' = m t(r) . v (power of the tidal force on its mass centre) and G' = (dk/dt / k) V_gg
with V_gg = k/2 (3 e_b^T I(q) e_b - tr I(q)) its gravity-gradient potential (for the forward
payload including the spool rotor J_s a a^T): the gravity-gradient work on the payload's
rotation and booms is G - (V_gg(t) - V_gg(0)) (the potential depends on time through k(t)).

Deployment scheme: node insertion at the deployer, with a bounded segment
length. Every segment has the fixed unstretched length h (``line.segment_length``;
default h = ell_ref / (N + 1.5) with ell_ref the calibrated deployed length at the
end of separation, 958 m, and N = ``line.beads``, so that N beads are out at
ell_ref with the spool segment at 1.5 h) except the one at the spool, whose
unstretched length s = ell - n h grows with the pay-out. When s reaches 2 h a bead
is inserted into it (an integration event: the run restarts with six more
states), leaving a free segment h and a new spool segment h; below a deployed
length of 2 h (and for N = 0) the line is exactly the massless line of
:mod:`.kernel`. The smallest segment is h (at N = 10, 83 m): the segment
frequencies ~2 c / h (c = sqrt(EA / rho) ~ 2.6 km/s) and damping rates
tau c^2 / h^2 stay of the order of the payloads' boom modes, so an explicit
integrator is not held by the line. This is the variable-length-cable scheme
described by F. W. Kamman and R. L. Huston, "Modeling of variable length towed and
tethered cable systems", J. Guidance, Control, and Dynamics 22 (4), 1999, 602-608
(the segment next to the reel changes length and a node is added when it exceeds
a limit). That reference, and the three the previous (scaled-coordinate) scheme
cited (Banerjee 1990, Kim & Vadali 1995, Williams 2008), could not be checked
against their text here; the previous scheme is replaced and those three are no
longer cited. The bookkeeping at an insertion (what it conserves exactly, what it
creates and records) is stated in :func:`insert_bead` and tested
(tests/coupled/test_lumped.py). A reversing spool merges the first bead back into the
forward payload when s falls to h / 2 (:func:`remove_bead`).

Neglected: the spool segment's wire (at most 2 rho h, 0.5 kg at N = 10) is carried
in the forward payload's mass (at its mass centre, with its velocity), so its
kinetic energy relative to the payload and the continuous momentum flux of the
wire leaving the spool (rho elldot^2 ~ 0.03 N at 3 m/s) are not applied between
insertions; each insertion gives the new bead the wire's own velocity and the
forward payload the matching recoil at once, creating the small kinetic energy
E_insert (recorded). No bending stiffness, no aerodynamic or electrodynamic load.

N = 0 is the massless line exactly (same segment law, same spool pull
T (1 + T / 2EA)); the tests compare it with :func:`.system.simulate_coupled`.

Integrator: the one stepper (:mod:`oedipus_ros.stepping`): DOP853 (compiled, ``DOP853C``, or
scipy's); Radau with the sparse finite-difference Jacobian below is faster once the segments'
damping rate tau (2c/h)^2 exceeds ~1000 1/s (N = 40 on the flight): :func:`suggested_options`
picks by the measured rule (benchmarks/bench_lumped.py, docs/COUPLED.md). ``IMEX`` (the compiled
additive Runge-Kutta loop, :mod:`oedipus_ros.stepping.imex`) takes the segments' axial forces implicitly
(:class:`LumpedSystem`'s stiff part, :func:`.kernel.beaded_linearise` / :func:`.kernel.beaded_solve`): on
the resolved line (h = 0.94 m) 2.2x DOP853C (Zener) and 4.7x Radau (Kelvin-Voigt) over 5 s after the first
spool stop (benchmarks/bench_line.py, docs/COUPLED.md); :func:`suggested_options` gives it to the resolved
line of either law (Kelvin-Voigt: the whole flight at 1.66x real time; Zener: 1.22x DOP853C over 5 s after an
off-axis stop, 0.40 against 0.18 sim s per CPU s in its slack, snatching deployment).
Mode changes (thrust off, brake stick/slip, spool empty) and bead insertions are
events; the taut/slack switch is per segment inside the right-hand side (a kink
with line damping 0, a jump of c epsdot with Kelvin-Voigt damping, which the
adaptive step resolves; its effect is measured by the tolerance comparison in the
benchmark).

Stored samples (:class:`LumpedTrajectory`) have a fixed width: the beads present
(entry ``n`` of the extra block) followed by zeros up to :attr:`LumpedModel.capacity`.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property
import math
import time as _time

import numpy as np
from numpy.typing import NDArray
from scipy.sparse import csc_matrix, lil_matrix

from ..dynamics.equations import rotation_matrix
from ..errors import ParameterError
from ..stepping import COMPILED, METHODS, Stepper
from .energy import energy_breakdown
from .kernel import (beaded_events, beaded_jac_size, beaded_linearise, beaded_rhs, beaded_solve, beaded_work_size, EX,
                     MODE, N_EXTRA, OFF, W_HOLD, work_size)
from .line import chain_forces, spool_radius
from .line_law import LAW, law_vector
from .system import CoupledModel, CoupledSystem, CoupledTrajectory

__all__ = ["LumpedModel", "LumpedOptions", "LumpedTrajectory", "build_lumped", "initial_lumped_state",
           "simulate_lumped", "suggested_options", "insert_bead", "remove_bead", "REFERENCE_LENGTH", "MAX_BEADS",
           "resolved_segment_length", "SPIN_RATE", "LOWEST_TAUT_TENSION"]

#: Deployed length at the end of separation that the default segment length refers to (m): the
#: calibration target of :mod:`.calibrate` (958 m at T+448 s).
REFERENCE_LENGTH = 958.0
#: Most beads of a line (the schema's line.beads limit): a three-level halving table from h = lambda/10 at the
#: run's lowest taut tension (0.13 N: 1016 beads) needs ~4100.
MAX_BEADS = 5000


@dataclass(frozen=True, kw_only=True)
class LumpedOptions:
    """Method (``DOP853C``: the compiled loop; or scipy's) and tolerances for the lumped-tether run;
    ``sparse_jacobian``: Radau and BDF take the finite-difference Jacobian on the line's sparsity."""

    method: str = COMPILED
    rtol: float = 1e-8
    atol: float = 1e-9
    max_step: float = np.inf
    max_events: int = 200_000
    sparse_jacobian: bool = True

    def __post_init__(self) -> None:
        if self.method not in METHODS:
            raise ParameterError(f"lumped integrator method must be one of {', '.join(METHODS)}, got {self.method!r}")
        if not (0 < self.rtol < 1 and 0 < self.atol < 1):
            raise ParameterError(f"lumped integrator rtol and atol must be in (0, 1), got {self.rtol}, {self.atol}")


@dataclass(frozen=True, eq=False)
class LumpedModel:
    """A :class:`CoupledModel` whose line is a chain of beads: ``n_beads`` N (the number out at the
    reference length), wire density ``rho`` (kg/m), ``segment_length`` h (m; 0: no beads ever, the
    massless line), ``ell0`` the deployed length of the initial state (m)."""

    coupled: CoupledModel
    n_beads: int
    rho: float
    ell0: float
    uniform_field: tuple[float, float, float] = (0.0, 0.0, 0.0)
    segment_length: float = 0.0

    @property
    def n_coupled(self) -> int:
        return self.coupled.n_state

    @property
    def arms(self) -> int:
        """Zener arms per segment (0: Kelvin-Voigt)."""
        return self.coupled.arms

    @property
    def per_bead(self) -> int:
        """State entries per bead: position, velocity and the arms of the segment on its aft side."""
        return 6 + self.coupled.arms

    @property
    def extra(self) -> slice:
        return slice(self.n_coupled, self.n_coupled + N_EXTRA)

    @property
    def capacity(self) -> int:
        """Largest number of beads (the whole spool paid out)."""
        h = self.segment_length
        if h <= 0:
            return 0
        return max(0, int(math.floor(self.coupled.config.spool.total_length / h + 1e-9)) - 1)

    @property
    def n_state(self) -> int:
        """Width of a stored (padded) state: room for :attr:`capacity` beads."""
        return self.n_coupled + N_EXTRA + self.per_bead * self.capacity

    @property
    def bead_pos(self) -> slice:
        o = self.n_coupled + N_EXTRA
        return slice(o, o + 3 * self.capacity)

    @property
    def bead_vel(self) -> slice:
        o = self.n_coupled + N_EXTRA + 3 * self.capacity
        return slice(o, o + 3 * self.capacity)

    @property
    def bead_arms(self) -> slice:
        """The Zener arms' dashpot strains of segments 2 .. capacity + 1 (stored state; empty for Kelvin-Voigt)."""
        o = self.n_coupled + N_EXTRA + 6 * self.capacity
        return slice(o, o + self.arms * self.capacity)

    def beads_for_length(self, ell: float) -> int:
        """Beads present with ``ell`` deployed on a pure pay-out: the n with s = ell - n h in [h, 2h) (0 below 2h)."""
        h = self.segment_length
        if h <= 0:
            return 0
        return int(min(self.capacity, max(0, math.floor(ell / h + 1e-12) - 1)))

    @cached_property
    def lparams(self) -> NDArray[np.float64]:
        """The beaded line's constants: wire density (kg/m), segment length h (m), forward mass with no
        beads (kg), uniform field (3, m/s^2) (:data:`.kernel.BEADED`)."""
        lp = np.zeros(6)
        lp[0], lp[1], lp[2] = self.rho, self.segment_length, self.coupled.forward_mass
        lp[3:6] = self.uniform_field
        lp.setflags(write=False)
        return lp

    def p(self, mode: NDArray[np.float64]) -> NDArray[np.float64]:
        """A fresh parameter vector of the beaded kernel in ``mode``."""
        return self.coupled.p(np.asarray(mode, dtype=float), beaded=self.lparams)

    def work(self, n: int) -> NDArray[np.float64]:
        """A work array for ``n`` beads."""
        return np.zeros(beaded_work_size(self.coupled.na, self.coupled.nf, n))

    @property
    def bead_mass_value(self) -> float:
        """Mass of every bead, rho h (kg)."""
        return self.rho * self.segment_length

    def forward_mass(self, n):  # noqa: ANN001, ANN201
        """Translational mass of the forward payload with ``n`` beads out (scalar or array), kg."""
        return self.coupled.forward_mass - self.rho * self.segment_length * np.asarray(n, float)

    def bead_mass(self, ell=None):  # noqa: ANN001, ANN201, ARG002
        """Mass of each bead, kg (rho h; the argument, the deployed length of the old scheme, is ignored)."""
        return self.bead_mass_value

    # -- state layout -------------------------------------------------------------------------------------
    def n_active(self, y: NDArray[np.float64]) -> int:
        """Number of beads in a state (padded or active)."""
        return int(round(float(y[self.n_coupled + EX["n"]])))

    def active(self, y: NDArray[np.float64]) -> NDArray[np.float64]:
        """The integrated state (only the beads present) of a padded or active state."""
        n = self.n_active(y)
        ob = self.n_coupled + N_EXTRA
        if y.shape[0] == ob + self.per_bead * n:
            return np.array(y, float)
        cap, m = self.capacity, self.arms
        return np.concatenate([y[:ob], y[ob: ob + 3 * n], y[ob + 3 * cap: ob + 3 * cap + 3 * n],
                               y[ob + 6 * cap: ob + 6 * cap + m * n]])

    def pad(self, ya: NDArray[np.float64]) -> NDArray[np.float64]:
        """The stored (padded) form of active states: one state (1-D) or rows (2-D)."""
        ya = np.asarray(ya, float)
        one = ya.ndim == 1
        Y = ya[None, :] if one else ya
        ob = self.n_coupled + N_EXTRA
        n = (Y.shape[1] - ob) // self.per_bead
        cap, m = self.capacity, self.arms
        out = np.zeros((Y.shape[0], self.n_state))
        out[:, :ob] = Y[:, :ob]
        out[:, ob: ob + 3 * n] = Y[:, ob: ob + 3 * n]
        out[:, ob + 3 * cap: ob + 3 * cap + 3 * n] = Y[:, ob + 3 * n: ob + 6 * n]
        out[:, ob + 6 * cap: ob + 6 * cap + m * n] = Y[:, ob + 6 * n:]
        return out[0] if one else out

    def derivative(self, t: float, y: NDArray[np.float64], mode: NDArray[np.float64]) -> NDArray[np.float64]:
        """dy/dt of an active state."""
        return self.evaluate(t, y, mode)[0]

    def evaluate(self, t: float, y: NDArray[np.float64], mode: NDArray[np.float64]):  # noqa: ANN201
        """(dy/dt, segment tensions (n+1), spool pull, holding torque) at (t, y) in ``mode`` (y padded or active)."""
        ya = np.ascontiguousarray(self.active(np.asarray(y, float)))
        n = self.n_active(ya)
        work, dy = self.work(n), np.empty(ya.shape[0])
        beaded_rhs(float(t), ya, self.p(mode), work, dy)
        o = work_size(self.coupled.na, self.coupled.nf) + 3 * (n + 2)  # the segment tensions, then T_s
        return dy, work[o: o + n + 1].copy(), float(work[o + n + 1]), float(work[W_HOLD])

    def holding_torque(self, t: float, y: NDArray[np.float64], mode: NDArray[np.float64]) -> float:
        m = np.array(mode, float)
        m[2] = 0.0
        return float(self.evaluate(t, y, m)[3])

    def insert(self, y: NDArray[np.float64]) -> NDArray[np.float64]:
        """Active state after a bead insertion at the spool (:func:`insert_bead`)."""
        return insert_bead(self.active(y), self.p(np.zeros(4)), self.lparams, self.n_coupled, self.arms)

    def remove(self, y: NDArray[np.float64]) -> NDArray[np.float64]:
        """Active state after merging the first bead into the forward payload (:func:`remove_bead`)."""
        return remove_bead(self.active(y), self.p(np.zeros(4)), self.lparams, self.n_coupled, self.arms)

    # -- implicit-method support --------------------------------------------------------------------------
    def jac_sparsity(self, n: int):  # noqa: ANN201
        """Sparsity pattern of the active state with ``n`` beads: the coupled block dense and depending on the
        first and last bead; each bead on its neighbours and the coupled state. (The tidal coupling of every
        mass to all beads through the system mass centre, relative size ~k m_b / M, is left out: an approximate
        Jacobian only costs Newton iterations, not accuracy.)"""
        cache = self.__dict__.setdefault("_jac_cache", {})
        if n in cache:
            return cache[n][0]
        nc = self.n_coupled
        ne = nc + N_EXTRA
        m = self.arms
        size = ne + self.per_bead * n
        reach = 2 if self.coupled.law[LAW["bending"]] > 0 else 1  # the bending damping reaches two beads
        S = lil_matrix((size, size), dtype=np.int8)
        S[:ne, :nc] = 1
        px, pv, pq = ne, ne + 3 * n, ne + 6 * n
        for j in (0, n - 1) if n else ():
            S[:ne, px + 3 * j: px + 3 * j + 3] = 1
            S[:ne, pv + 3 * j: pv + 3 * j + 3] = 1
        if n and m:
            S[:ne, pq + m * (n - 1): pq + m * n] = 1
        for j in range(n):
            rows_x = slice(px + 3 * j, px + 3 * j + 3)
            rows_v = slice(pv + 3 * j, pv + 3 * j + 3)
            S[rows_x, rows_v] = 1
            S[rows_v, :nc] = 1
            for i in range(j - reach, j + reach + 1):
                if 0 <= i < n:
                    S[rows_v, px + 3 * i: px + 3 * i + 3] = 1
                    S[rows_v, pv + 3 * i: pv + 3 * i + 3] = 1
            if m:
                rows_q = slice(pq + m * j, pq + m * j + m)  # segment j + 2: bead j + 1 to the next node
                S[rows_v, pq + m * max(j - 1, 0): pq + m * (j + 1)] = 1
                S[rows_q, rows_q] = 1
                S[rows_q, px + 3 * j: px + 3 * min(j + 2, n)] = 1
                if j == n - 1:
                    S[rows_q, :nc] = 1
        S = S.tocsc()
        cache[n] = (S, _colour(S))
        return S

    def jacobian(self, t: float, y: NDArray[np.float64], mode: NDArray[np.float64]):  # noqa: ANN201
        """Finite-difference Jacobian of an active state on :meth:`jac_sparsity` (forward differences, step
        sqrt(eps) max(1, |y|)), sparse CSC."""
        p = self.p(mode)
        n = (y.shape[0] - self.n_coupled - N_EXTRA) // self.per_bead
        S = self.jac_sparsity(n)
        groups = self.__dict__["_jac_cache"][n][1]
        work, f0, f1 = self.work(n), np.empty(y.shape[0]), np.empty(y.shape[0])
        y = np.ascontiguousarray(y, dtype=float)
        beaded_rhs(t, y, p, work, f0)
        h = 1.5e-8 * np.maximum(1.0, np.abs(y))
        data = np.zeros(S.nnz)
        for g in groups:
            yp = y.copy()
            yp[g] += h[g]
            beaded_rhs(t, yp, p, work, f1)
            df = f1 - f0
            for j in g:
                a, b = S.indptr[j], S.indptr[j + 1]
                data[a:b] = df[S.indices[a:b]] / h[j]
        return csc_matrix((data, S.indices, S.indptr), shape=S.shape)


def _colour(S):  # noqa: ANN001, ANN202
    """Greedy column colouring (columns in a group share no row)."""
    groups: list[list[int]] = []
    rows_of: list[set] = []
    for j in range(S.shape[1]):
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


def suggested_options(model: LumpedModel) -> LumpedOptions:
    """The integrator that measured fastest for this model's segment length (benchmarks/bench_lumped.py,
    docs/COUPLED.md; coupled_flight, 2 shared cores): DOP853 at rtol 1e-7 while the segments' Kelvin-Voigt
    damping rate tau (2c/h)^2 (c = sqrt(EA / rho)) is below 1000 1/s (N = 10: 199 1/s, 74 sim s per CPU s at
    rtol 1e-7, its T+450/T+800 angles within 4e-4 deg of rtol 1e-11, 400x below the N = 10 -> 20 change; N = 20:
    693 1/s), else Radau at rtol 1e-6 (N = 40: 2590 1/s, Radau 15.9 against DOP853's 8.9 sim s per CPU s at
    rtol 1e-6, results within 0.002 deg of DOP853 at 1e-9); from a rate of :data:`RESOLVED_DAMPING_RATE` on (the
    resolved line) IMEX at rtol 1e-7: coupled_flight at line.per_wavelength 10 (h = 0.94 m, 1033 beads at the end),
    separation to T+800 s in 408.9 CPU s, 1.66x real time on one core under stress-ng load (python
    benchmarks/bench_line.py --window flight --seconds 0 --variant kelvin_voigt:IMEX; Radau 0.26 and BDF 1.95 sim s
    per CPU s in its windows, docs/COUPLED.md). The Zener law: DOP853 at rtol 1e-7 (its decay rates are bounded
    by the arms' relaxation rates; at h = 0.94 m, the whole line out, 1.35x Kelvin-Voigt with BDF per bead and 4.6x
    Zener with Radau: benchmarks/bench_line.py, docs/COUPLED.md). Either law, once the line is resolved (a segment's
    axial frequency 2c/h from :data:`RESOLVED_AXIAL_FREQUENCY` on, whatever the damping): IMEX at rtol 1e-7. Measured
    on the off-axis stop window of docs/COUPLED.md (1014 beads, 5 s from the spool stop, the two variants at once,
    load ~4): Zener IMEX 33.9 CPU s against DOP853C 41.5 (1.22x; 1.13x in the slack and snatching part); Kelvin-Voigt
    with the study's low loss factors (damping_time 3e-4 s: rate 9e3 1/s) IMEX 1.37 sim s per CPU s, Radau at
    rtol 1e-6 not one 0.5-s piece in ~5 min."""
    ln = model.coupled.config.line
    h = model.segment_length
    if h <= 0 or model.rho <= 0:
        return LumpedOptions(method=COMPILED, rtol=1e-7, atol=1e-9)
    if 2.0 * math.sqrt(ln.EA / model.rho) / h >= RESOLVED_AXIAL_FREQUENCY:
        # the resolved line, either law, whatever its damping: IMEX
        return LumpedOptions(method="IMEX", rtol=1e-7, atol=1e-9)
    if ln.damping_model == "zener":
        # the Zener law's decay rates are bounded by its largest relaxation rate (line_law): explicit
        return LumpedOptions(method=COMPILED, rtol=1e-7, atol=1e-9)
    rate = ln.damping_time * 4.0 * ln.EA / (model.rho * h * h)
    if rate >= RESOLVED_DAMPING_RATE:
        return LumpedOptions(method="IMEX", rtol=1e-7, atol=1e-9)
    if rate < 1000.0:
        return LumpedOptions(method=COMPILED, rtol=1e-7, atol=1e-9)
    return LumpedOptions(method="Radau", rtol=1e-6, atol=1e-8)


#: Kelvin-Voigt damping rate tau (2c/h)^2 (1/s) from which :func:`suggested_options` gives IMEX: the resolved lines
#: (h <= ~5 m; lambda/10 at 0.13 N, h = 0.94 m, is 1.6e6 1/s, where it was measured); below it (N = 40: 2590 1/s)
#: Radau as before.
RESOLVED_DAMPING_RATE = 1.0e5
#: A segment's highest axial frequency 2 sqrt(EA / rho) / h (rad/s) from which :func:`suggested_options` gives IMEX
#: to either law whatever its damping: the resolved lines (h <= ~5 m on the flight; lambda/10 at 0.13 N: ~5500 rad/s;
#: N = 40: ~230 rad/s, which keeps its measured integrators). The value between them is a choice, not a measured
#: crossover: chains of ~180-1000 beads were not timed.
RESOLVED_AXIAL_FREQUENCY = 1000.0


#: The flight's spin rate (rad/s, 0.71 rev/s) and the run's lowest taut tension (N, after the recoil), at
#: which :func:`resolved_segment_length` resolves the transverse waves by default.
SPIN_RATE = 2.0 * np.pi * 0.71
LOWEST_TAUT_TENSION = 0.13


def resolved_segment_length(per_wavelength: float, linear_density: float, *, tension: float = LOWEST_TAUT_TENSION,
                            omega: float = SPIN_RATE) -> float:
    """h (m) = lambda / ``per_wavelength``, lambda = 2 pi sqrt(T / rho) / omega the transverse wavelength at
    ``omega`` (rad/s) and ``tension`` (N) on a wire of ``linear_density`` (kg/m). The chain's errors at fixed omega
    (docs/reconstruction/RESEARCH.md, section 4.3): lambda/10 -1.7 % phase speed, -5.1 % wave power; lambda/20 -0.41 %, -1.24 %.
    Default tension and omega: 0.94 m at 10 per wavelength for the flight wire (1016 beads over 958 m)."""
    if not (per_wavelength > 0 and linear_density > 0 and tension > 0 and omega > 0):
        raise ParameterError("resolved_segment_length: per_wavelength, linear_density, tension and omega must "
                                 "be > 0")
    return float(2.0 * np.pi * np.sqrt(tension / linear_density) / omega / per_wavelength)


def default_segment_length(n_beads: int, reference_length: float = REFERENCE_LENGTH) -> float:
    """h = ell_ref / (N + 1.5): N beads out at ell_ref, the spool segment then 1.5 h (0 for N = 0)."""
    return 0.0 if n_beads == 0 else float(reference_length) / (n_beads + 1.5)


def build_lumped(coupled: CoupledModel, *, n_beads: int, linear_density: float | None = None,
                 uniform_field: tuple[float, float, float] = (0.0, 0.0, 0.0), segment_length: float | None = None,
                 reference_length: float = REFERENCE_LENGTH) -> LumpedModel:
    """The lumped-tether model of ``coupled``: ``n_beads`` beads out at ``reference_length`` (segment length
    h = reference_length / (n_beads + 1.5)) unless ``segment_length`` (m, > 0) is given; linear density from
    the line config."""
    if not (isinstance(n_beads, (int, np.integer)) and 0 <= n_beads <= MAX_BEADS):
        raise ParameterError(f"line.beads must be an integer in [0, {MAX_BEADS}], got {n_beads!r}")
    rho = coupled.config.line.linear_density if linear_density is None else float(linear_density)
    if n_beads > 0 and not rho > 0:
        raise ParameterError("a lumped-mass line (line.beads > 0) needs line.linear_density > 0 kg/m")
    if not coupled.config.spool.inertia > 0:
        raise ParameterError("the lumped-mass line needs a spool with inertia (spool.inertia > 0 kg m^2)")
    if n_beads == 0:
        h = 0.0
    elif segment_length:
        h = float(segment_length)
        if not (np.isfinite(h) and 0 < h <= coupled.config.spool.total_length):
            raise ParameterError(f"line.segment_length must be in (0, spool.total_length] m, got {segment_length!r}")
    else:
        if not (np.isfinite(reference_length) and reference_length > 0):
            raise ParameterError(f"reference_length must be > 0 m, got {reference_length!r}")
        h = default_segment_length(int(n_beads), reference_length)
    lm = LumpedModel(coupled, int(n_beads), float(rho), float(coupled.config.separation.initial_length),
                     tuple(float(v) for v in uniform_field), h)
    if n_beads > 0 and lm.capacity * rho * h >= coupled.forward_mass:
        raise ParameterError("the wire on the spool outweighs the forward payload (line.linear_density)")
    return lm


def initial_lumped_state(model: LumpedModel, y0: NDArray[np.float64], mode0: NDArray[np.float64]
                         ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Extend a coupled initial state (stored, padded form): the beads for ``model.ell0`` deployed
    (:meth:`LumpedModel.beads_for_length`), at their material points on the straight line between the
    attachments (spool segment s first, then segments h), velocities interpolated linearly between the
    attachment-point velocities (unstrained chain if the coupled line is)."""
    c = model.coupled
    if abs(y0[OFF["ell"]] - model.ell0) > 1e-12 * max(1.0, model.ell0):
        raise ParameterError("initial_lumped_state: the state's deployed length differs from the model's ell0")
    n = model.beads_for_length(model.ell0)
    ob = model.n_coupled + N_EXTRA
    ya = np.zeros(ob + model.per_bead * n)
    ya[: model.n_coupled] = y0
    ya[model.n_coupled + EX["n"]] = n
    ls = c.line(0.0, y0, np.asarray(mode0, float))
    pa, pf = ls[11:14], ls[14:17]
    va, vf = _attachment_velocities(c, y0)
    h = model.segment_length
    s0 = model.ell0 - n * h
    f = (s0 + h * np.arange(n)) / model.ell0
    ya[ob: ob + 3 * n] = (pf[None, :] + f[:, None] * (pa - pf)[None, :]).ravel()
    ya[ob + 3 * n: ob + 6 * n] = (vf[None, :] + f[:, None] * (va - vf)[None, :]).ravel()
    ya[ob + 6 * n:] = np.tile(y0[c.arms_slice], n)  # every segment in the line's (initial) internal state
    mode = np.array(mode0, float)
    mode[0] = 1.0
    return model.pad(ya), mode


def _attachment_velocities(c: CoupledModel, y: NDArray[np.float64]):  # noqa: ANN202
    sa, sf = c.aft_slice, c.forward_slice
    ya, yf = y[sa], y[sf]
    ra, rf = np.asarray(c.config.separation.attachment_aft), np.asarray(c.config.separation.attachment_forward)
    va = y[3:6] + rotation_matrix(ya[0:4]) @ np.cross(ya[4:7], ra)
    vf = y[9:12] + rotation_matrix(yf[0:4]) @ np.cross(yf[4:7], rf)
    return va, vf


@dataclass(frozen=True, eq=False)
class LumpedTrajectory:
    """Samples of a lumped-tether run (t s after separation, y stored states (padded), mode per sample, events)."""

    model: LumpedModel
    t: NDArray[np.float64]
    y: NDArray[np.float64]
    modes: NDArray[np.float64]
    events: tuple[Event, ...] = ()
    field: NDArray[np.float64] = field(default_factory=lambda: np.array([0.0, 0.0, 1.0]))
    wall_time: float = 0.0
    n_rhs: int = 0
    cpu_time: float = 0.0

    @cached_property
    def coupled(self):  # noqa: ANN201
        """The payload/translation part as a :class:`~.system.CoupledTrajectory` (its line-derived
        properties are the massless line's formulas; use :attr:`tension_segments` for the chain)."""
        return CoupledTrajectory(self.model.coupled, self.t, self.y[:, : self.model.n_coupled], self.modes,
                                 self.events, self.field)

    @property
    def n_active(self) -> NDArray[np.int64]:
        """Beads present at each sample."""
        return np.rint(self.y[:, self.model.n_coupled + EX["n"]]).astype(int)

    @cached_property
    def _eval(self):  # noqa: ANN202
        cap = self.model.capacity
        T = np.full((len(self.t), cap + 1), np.nan)
        Ts = np.zeros(len(self.t))
        for i, (t, y, m) in enumerate(zip(self.t, self.y, self.modes)):
            o = self.model.evaluate(t, y, m)
            T[i, : o[1].size] = o[1]
            Ts[i] = o[2]
        return T, Ts

    @property
    def tension_segments(self) -> NDArray[np.float64]:
        """Tension of each segment (spool end first; NaN past the aft end, segment n), N; (samples, capacity+1)."""
        return self._eval[0]

    @property
    def tension(self) -> NDArray[np.float64]:
        """Tension of the segment at the spool (the forward end), N."""
        return self._eval[0][:, 0]

    @property
    def tension_aft(self) -> NDArray[np.float64]:
        """Tension of the segment at the aft attachment, N."""
        return self._eval[0][np.arange(len(self.t)), self.n_active]

    @property
    def spool_pull(self) -> NDArray[np.float64]:
        return self._eval[1]

    @property
    def length(self) -> NDArray[np.float64]:
        return self.y[:, OFF["ell"]]

    @property
    def beads(self) -> NDArray[np.float64]:
        """Bead positions, (samples, capacity, 3), m (zeros past the beads present, :attr:`n_active`)."""
        return self.y[:, self.model.bead_pos].reshape(len(self.t), self.model.capacity, 3)

    @property
    def bead_velocities(self) -> NDArray[np.float64]:
        return self.y[:, self.model.bead_vel].reshape(len(self.t), self.model.capacity, 3)

    @cached_property
    def linear_momentum(self) -> NDArray[np.float64]:
        m = self.model
        P = m.coupled.aft_mass * self.y[:, 3:6] + m.forward_mass(self.n_active)[:, None] * self.y[:, 9:12]
        return P + m.bead_mass_value * self.bead_velocities.sum(1)

    @cached_property
    def angular_momentum(self) -> NDArray[np.float64]:
        """About the frame origin: orbital (payloads + beads) + both payloads' spin + spool, N m s."""
        m = self.model
        c = self.coupled
        L = m.coupled.aft_mass * np.cross(self.y[:, 0:3], self.y[:, 3:6])
        L = L + m.forward_mass(self.n_active)[:, None] * np.cross(self.y[:, 6:9], self.y[:, 9:12])
        L = L + m.bead_mass_value * np.cross(self.beads, self.bead_velocities).sum(1)
        return L + c.aft.h_inertial + c.forward.h_inertial

    @property
    def scheme_angular_momentum(self) -> NDArray[np.float64]:
        """Angular momentum created by the insertions so far (N m s; :func:`insert_bead`)."""
        o = self.model.extra.start + EX["H_insert"]
        return self.y[:, o: o + 3]

    @property
    def integrals(self) -> dict[str, NDArray[np.float64]]:
        """Running energy integrals, J (coupled ones plus attachment powers, spool pull, the insertions' energy
        ``insertion_energy`` (and ``deploy_loss`` = its negative), the forward payload's translational energy
        given to the inserted wire ``wire_out``)."""
        o = self.model.extra.start
        w = dict(self.coupled.work)
        w.update(attach_aft=self.y[:, o], attach_forward=self.y[:, o + 1], spool_pull=self.y[:, o + 2],
                 insertion_energy=self.y[:, o + EX["E_insert"]], deploy_loss=-self.y[:, o + EX["E_insert"]],
                 wire_out=self.y[:, o + EX["W_wire"]])
        return w

    @cached_property
    def energy_terms(self) -> dict[str, NDArray[np.float64]]:
        """:func:`.energy.energy_breakdown` at every sample."""
        rows = [energy_breakdown(self.model, t, y) for t, y in zip(self.t, self.y)]
        return {k: np.array([r[k] for r in rows]) for k in rows[0]}


class LumpedSystem(CoupledSystem):
    """The coupled system with the beaded line as the stepper's model: the massless system's spool and
    thrust events (no taut/slack: each segment is tension-only) and the bead insertions and removals,
    which change the state's size."""

    rhs = staticmethod(beaded_rhs)
    events = staticmethod(beaded_events)
    stiff_linearise = staticmethod(beaded_linearise)
    stiff_solve = staticmethod(beaded_solve)
    n_events = 7
    label = "lumped integration"

    def __init__(self, model: LumpedModel, mode: NDArray[np.float64]) -> None:
        self.lumped = model
        self.model = model.coupled
        self.p = model.p(np.asarray(mode, dtype=float))
        self._sparse = True

    def n_beads(self, y: NDArray[np.float64]) -> int:
        return (y.shape[0] - self.lumped.n_coupled - N_EXTRA) // self.lumped.per_bead

    def work_for(self, y: NDArray[np.float64]) -> NDArray[np.float64]:
        return self.lumped.work(self.n_beads(y))

    def stiff_work_for(self, y: NDArray[np.float64]) -> NDArray[np.float64]:
        """The linearisation array of the stiff part (:func:`.kernel.beaded_linearise`) for a state like ``y``."""
        return np.zeros(beaded_jac_size(self.p, self.n_beads(y)))

    def watched(self, y: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        active, direction = super().watched(y)
        active[0] = 0.0
        lm, n = self.lumped, self.n_beads(y)
        if lm.segment_length > 0 and n < lm.capacity:
            active = np.append(active, 1.0)
            direction = np.append(direction, 1.0)
        else:
            active, direction = np.append(active, 0.0), np.append(direction, 0.0)
        if lm.segment_length > 0 and n > 0:
            active, direction = np.append(active, 1.0), np.append(direction, -1.0)
        else:
            active, direction = np.append(active, 0.0), np.append(direction, 0.0)
        return active, direction

    def kind(self, j: int) -> str:
        return ("", "thrust_off", "spool_stop", "spool_slip", "spool_empty", "bead_insert", "bead_remove")[j]

    def on_event(self, j: int, t: float, y: NDArray[np.float64]) -> tuple[str, NDArray[np.float64]]:
        kind = self.kind(j)
        if kind == "bead_insert":
            return kind, self.lumped.insert(y)
        if kind == "bead_remove":
            return kind, self.lumped.remove(y)
        y = np.array(y, dtype=float)
        self.switch(kind, t, y)
        return kind, y

    def holding(self, t: float, y: NDArray[np.float64]) -> float:
        return self.lumped.holding_torque(t, y, self.p[MODE: MODE + 4])

    def jacobian(self):  # noqa: ANN201
        if not self._sparse:
            return None
        mode = self.p[MODE: MODE + 4].copy()
        return lambda t, y: self.lumped.jacobian(t, y, mode)


def simulate_lumped(model: LumpedModel, y0: NDArray[np.float64], mode0: NDArray[np.float64], *, t_end: float,
                    t0: float = 0.0,
                    sample_dt: float = 0.5, options: LumpedOptions = LumpedOptions(),
                    field: NDArray[np.float64] | tuple = (0.0, 0.0, 1.0)) -> LumpedTrajectory:
    """Integrate the lumped-tether system from ``t0`` to ``t_end`` (s after separation); ``y0`` stored (padded)
    or active. Samples every ``sample_dt`` and at the end; the insertions are in ``events`` (kind
    'bead_insert'). ``wall_time`` / ``cpu_time`` (time.process_time) of the integration, s."""
    if not t_end > t0:
        raise ParameterError(f"t_end must be after t0 = {t0} s, got {t_end}")
    if not sample_dt > 0:
        raise ParameterError(f"sample_dt must be > 0 s, got {sample_dt}")
    grid = t0 + sample_dt * np.arange(1, int(np.floor((t_end - t0) / sample_dt + 1e-9)) + 1)
    if grid.size == 0 or grid[-1] < t_end - 1e-9:
        grid = np.append(grid, t_end)
    y0 = np.asarray(y0, float)
    system = LumpedSystem(model, mode0)
    system._sparse = options.method in ("Radau", "BDF") and options.sparse_jacobian
    ya = model.active(y0)
    stepper = Stepper(system, ya, t0, options)
    start, cpu = _time.perf_counter(), _time.process_time()
    adv = stepper.advance_to(t_end, grid)
    wall, cpu = _time.perf_counter() - start, _time.process_time() - cpu
    t_all = np.concatenate([[t0], *(s.t for s in adv.segments)])
    y_all = np.concatenate([model.pad(ya)[None, :], *(model.pad(s.y) for s in adv.segments)])
    m_all = np.concatenate([np.asarray(mode0, float)[None, :], adv.modes.reshape(-1, 4)])
    return LumpedTrajectory(model, t_all, y_all, m_all, tuple(adv.events), np.asarray(field, float), wall_time=wall,
                            n_rhs=stepper.n_rhs, cpu_time=cpu)


def chain_state(pf, vpf, pa, vpa, X, V, s, sd, h, EA, c, law=None, Q=None):  # noqa: ANN001, ANN201
    """:func:`.line.chain_forces` with its outputs allocated: (F (n+2, 3) node forces, N; T (n+1) segment
    tensions, N; T_s spool pull, N; D line damping power, W; stored energy, J; dQ (n+1, m) the arms' rates).
    ``law``: the law block (:data:`.line_law.LAW`; default Kelvin-Voigt of EA); ``Q`` (n+1, m): the segments'
    dashpot strains, spool end first (Zener)."""
    X = np.ascontiguousarray(np.asarray(X, float).reshape(-1, 3))
    V = np.ascontiguousarray(np.asarray(V, float).reshape(-1, 3))
    n = X.shape[0]
    if law is None:
        law = law_vector("kelvin_voigt", float(EA))
    law = np.ascontiguousarray(law, dtype=float)
    m = int(law[LAW["arms"]])
    q = np.zeros((n + 1) * m) if Q is None else np.ascontiguousarray(np.asarray(Q, float).ravel())
    dq = np.zeros((n + 1) * m)
    F, T = np.empty((n + 2, 3)), np.empty(n + 1)
    Ts, D, Vel = chain_forces(np.asarray(pf, float), np.asarray(vpf, float), np.asarray(pa, float),
                              np.asarray(vpa, float), X, V, float(s), float(sd), float(h), float(EA), float(c), law, 0,
                              q, 0, m, dq, 0, m, F, T)
    return F, T, Ts, D, Vel, dq.reshape(n + 1, m)


def chain_tensions(pf, pa, X, s, h, EA):  # noqa: ANN001, ANN201
    """:func:`chain_state` of a Kelvin-Voigt chain at rest, spool segment ``s``, the others ``h``."""
    z = np.zeros(3)
    return chain_state(pf, z, pa, z, X, np.zeros_like(np.asarray(X, float)), s, 0.0, h, EA, 0.0)


def deployed_radius(model: LumpedModel, ell: float) -> float:
    return float(spool_radius(float(ell), model.coupled.params))


def attachments(y: NDArray[np.float64], p: NDArray[np.float64]):  # noqa: ANN201
    """(p_a, p_f, v(p_a), v(p_f)): the attachment points of a coupled state and their velocities in N
    (m, m/s); p: the coupled constants (:data:`.kernel.P`: rho_a at 2, rho_f at 5)."""
    na = int(p[int(p[42])]) if p.size > 42 else None
    oa = 19
    of = 19 + 7 + 2 * na
    Ra, Rf = rotation_matrix(y[oa: oa + 4]), rotation_matrix(y[of: of + 4])
    pa = y[0:3] + Ra @ p[2:5]
    pf = y[6:9] + Rf @ p[5:8]
    vpa = y[3:6] + Ra @ np.cross(y[oa + 4: oa + 7], p[2:5])
    vpf = y[9:12] + Rf @ np.cross(y[of + 4: of + 7], p[5:8])
    return pa, pf, vpa, vpf


def insert_bead(y: NDArray[np.float64], p: NDArray[np.float64], lp: NDArray[np.float64], oe: int,
                arms: int = 0) -> NDArray[np.float64]:
    """The state after inserting a bead into the spool-end segment (node insertion at the deployer).

    ``y`` has n beads and the spool segment's unstretched length s = ell - n h has reached 2h (the
    event); the result has n + 1 beads, the new one first (next to the spool), and a spool segment of
    unstretched length s - h (= h at the event).

    - Position: the material point of the (uniformly stretched) spool segment at unstretched distance h
      from its far node X_1 (bead 1, or p_a if n = 0): x = X_1 + (h/s)(p_f - X_1), the midpoint at s = 2h.
      Both new segments then have the old segment's strain: tensions and elastic energy are unchanged.
    - Velocity: that material point's velocity, w = V_1 + (h/s)(v(p_f) - V_1) - (h sdot / s^2)(p_f - X_1)
      (the wire paying out with sdot = elldot at the spool): both new segments then have the old strain
      rate too, so the Kelvin-Voigt tensions do not jump (apart from the recoil below).
    - Mass: m_b = rho h leaves the forward payload (it was the spool segment's wire, carried there):
      mass exactly conserved.
    - Linear momentum: exactly conserved, the forward payload recoils,
      v_f' = (m_f v_f - m_b w) / (m_f - m_b) (the integrated momentum flux of the wire leaving the
      spool, which the scheme does not apply continuously).
    - Energy: the kinetic energy rises by E_ins = (1/2) m_b |w - v_f|^2 m_f / (m_f - m_b) >= 0 (the
      scheme's only energy source; recorded in E_insert). W_wire records the forward payload's
      translational energy given up, (1/2) m_f |v_f|^2 - (1/2) (m_f - m_b) |v_f'|^2.
    - Angular momentum: it changes by m_b (x - r_f) x w (the wire's mass jumps from the forward mass
      centre r_f to x); recorded in H_insert.
    - Internal state (Zener, ``arms`` per segment): both new segments carry the old spool segment's dashpot
      strains (the coupled state's, ``oe - arms``), so their stored energy and tension are the old ones.
    """
    ob = oe + N_EXTRA
    n = (y.shape[0] - ob) // (6 + arms)
    rho, h = lp[0], lp[1]
    X = y[ob: ob + 3 * n].reshape(n, 3)
    V = y[ob + 3 * n: ob + 6 * n].reshape(n, 3)
    pa, pf, vpa, vpf = attachments(y, p)
    x1, v1 = (X[0], V[0]) if n else (pa, vpa)
    s = y[12] - n * h
    sd = spool_radius(y[12], p) * y[13]
    f = h / s
    x = x1 + f * (pf - x1)
    w = v1 + f * (vpf - v1) - (f * sd / s) * (pf - x1)
    mb = rho * h
    mf = lp[2] - n * rho * h
    vf = y[9:12].copy()
    vf2 = (mf * vf - mb * w) / (mf - mb)
    out = np.empty(y.shape[0] + 6 + arms)
    out[:ob] = y[:ob]
    out[9:12] = vf2
    out[ob: ob + 3] = x
    out[ob + 3: ob + 3 * (n + 1)] = X.ravel()
    out[ob + 3 * (n + 1): ob + 3 * (n + 1) + 3] = w
    out[ob + 3 * (n + 1) + 3: ob + 6 * (n + 1)] = V.ravel()
    ow = ob + 6 * (n + 1)
    out[ow: ow + arms] = y[oe - arms: oe]
    out[ow + arms:] = y[ob + 6 * n:]
    ke0 = 0.5 * mf * vf @ vf
    ke1 = 0.5 * (mf - mb) * vf2 @ vf2
    out[oe + EX["E_insert"]] += ke1 + 0.5 * mb * w @ w - ke0
    out[oe + EX["W_wire"]] += ke0 - ke1
    out[oe + EX["H_insert"]: oe + EX["H_insert"] + 3] += mb * np.cross(x - y[6:9], w)
    out[oe + EX["n"]] = n + 1
    return out


def remove_bead(y: NDArray[np.float64], p: NDArray[np.float64], lp: NDArray[np.float64], oe: int,
                arms: int = 0) -> NDArray[np.float64]:
    """The state after merging bead 1 back into the forward payload (retrieval: the spool segment's unstretched
    length fell to h/2; the new spool segment joins p_f to bead 2 with s + h). Perfectly inelastic: linear
    momentum exactly conserved (v_f' = (m_f v_f + m_b V_1) / (m_f + m_b)), the kinetic energy lost
    (1/2) m_b |V_1 - v_f|^2 m_f / (m_f + m_b) counts negatively in E_insert, the angular momentum change
    m_b (r_f - X_1) x V_1 in H_insert. The strain of the merged segment is not that of the two it replaces
    (its tension jumps); retrieval is not part of the flight, this only keeps a reversing spool running."""
    ob = oe + N_EXTRA
    n = (y.shape[0] - ob) // (6 + arms)
    rho, h = lp[0], lp[1]
    X = y[ob: ob + 3 * n].reshape(n, 3)
    V = y[ob + 3 * n: ob + 6 * n].reshape(n, 3)
    mb = rho * h
    mf = lp[2] - n * rho * h
    vf = y[9:12].copy()
    vf2 = (mf * vf + mb * V[0]) / (mf + mb)
    out = np.empty(y.shape[0] - 6 - arms)
    out[:ob] = y[:ob]
    out[9:12] = vf2
    out[ob: ob + 3 * (n - 1)] = X[1:].ravel()
    out[ob + 3 * (n - 1): ob + 6 * (n - 1)] = V[1:].ravel()
    if arms:
        s = y[12] - n * h
        q1, q2 = y[oe - arms: oe], y[ob + 6 * n: ob + 6 * n + arms]
        out[oe - arms: oe] = (s * q1 + h * q2) / (s + h)
        out[ob + 6 * (n - 1):] = y[ob + 6 * n + arms:]
    ke0 = 0.5 * mf * vf @ vf + 0.5 * mb * V[0] @ V[0]
    ke1 = 0.5 * (mf + mb) * vf2 @ vf2
    out[oe + EX["E_insert"]] += ke1 - ke0
    out[oe + EX["W_wire"]] += 0.5 * mf * vf @ vf - ke1
    out[oe + EX["H_insert"]: oe + EX["H_insert"] + 3] += mb * np.cross(y[6:9] - X[0], V[0])
    out[oe + EX["n"]] = n - 1
    return out
