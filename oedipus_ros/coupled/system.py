"""The coupled two-body system: model assembly, initial state, event-driven integration.

Both payloads (each the hub + boom model of :mod:`oedipus_ros.dynamics`), the
translation of both mass centres, the massless elastic line and the spool with its
thrust phase and hysteresis brake are one ODE system (:mod:`.kernel`, composed of the
payload kernel and the line kernel), integrated through the one stepper
(:mod:`oedipus_ros.stepping`: the compiled DOP853 loop with its events, method ``DOP853C``,
the default, or one of scipy's methods). The right-hand side is smooth within a
*mode* (line taut or slack; thrust on or off; spool slipping forward, backward or
stuck); mode changes are integration events located by the solver, and the run
restarts in the new mode from the event state:

- line: strain eps = 0 (taut <-> slack; the force has a kink or, with line
  damping, a jump there);
- thrust: spool rate reaches the shut-off rate -> thrust off, brake on;
- brake slip -> stick: spool rate reaches 0 (passes it by :data:`.kernel.SPOOL_STOP_RATE`);
  it sticks if the holding torque needed, |H|, is within the brake's capacity tau_b, else it
  slips the other way (a slip that would end at the instant it began is a stick);
- brake stick -> slip: |H| reaches tau_b (stick-slip as events, no smoothed sign).
  Both tests carry a hysteresis of 1e-9 tau_b (:data:`.kernel.STICK_MARGIN`,
  :data:`.kernel.SLIP_MARGIN`) so that a decision at |H| = tau_b to rounding
  cannot flip stop and slip at one instant.

Two APIs, as in :mod:`oedipus_ros.dynamics.integrate`: :func:`simulate_coupled` (whole
run, samples on a grid) and :class:`CoupledStepper` (advance to a time, for a
driver that exchanges data with other processes between steps); :class:`CoupledSystem`
is the stepper's model. Time t is seconds after separation.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from functools import cached_property
import time as _time

import numpy as np
from numpy.typing import NDArray

from ..dynamics.equations import rotation_matrix
from ..dynamics.integrate import PayloadModel, PayloadState, Trajectory
from ..errors import IntegrationError, ParameterError
from ..stepping import COMPILED, Event, METHODS, Model, Stepper
from .config import CoupledConfig, R_EARTH
from .kernel import (BEADED, gravity_k, HEADER, LAW_P, line_rows, line_state, massless_events, massless_rhs, MODE,
                     N_PARAMS, OFF, SHUTOFF, SHUTOFF_SIGNAL, SHUTOFF_SIGNALS, STICK_MARGIN, W_HOLD,
                     work_size)
from .line import LINE, LINE_SIZE
from .line_law import LAW_SIZE, law_vector

_GRAVITY_MODE = {"none": 0.0, "arc": 1.0, "fixed": 2.0}


@dataclass(frozen=True, kw_only=True)
class CoupledOptions:
    """Integration method and tolerances (rtol, atol on every state component).

    method: ``DOP853C`` (default: the compiled DOP853 loop with events, :mod:`oedipus_ros.stepping.dop853`)
    or a solve_ivp method (``DOP853``, ``RK45``, ``Radau``, ``BDF``, ``LSODA``). DOP853C is scipy's DOP853
    run without Python per step; ``simulate_coupled(dense=True)`` needs an interpolant and runs scipy's
    DOP853 for it. The default tolerances are the scenario's (``coupled.rtol``/``atol``), chosen from
    the convergence table of benchmarks/bench_coupled.py (docs/COUPLED.md)."""

    method: str = COMPILED
    rtol: float = 1e-9
    atol: float = 1e-11
    max_step: float = np.inf
    max_events: int = 200_000

    def __post_init__(self) -> None:
        if self.method not in METHODS:
            raise ParameterError(f"coupled integrator method must be one of {', '.join(METHODS)}, got {self.method!r}")
        if not (0 < self.rtol < 1 and 0 < self.atol < 1):
            raise ParameterError(f"coupled integrator rtol and atol must be in (0, 1), got {self.rtol}, {self.atol}")


@dataclass(frozen=True, eq=False)
class CoupledModel:
    """Aft and forward payload models plus the coupled-system configuration.

    ``forward_body`` is the forward payload with the spool's axial inertia J_s
    taken out of I0 (the rotor is carried separately); ``forward`` keeps it.
    """

    aft: PayloadModel
    forward: PayloadModel
    config: CoupledConfig
    aft_mass: float
    forward_mass: float

    @property
    def na(self) -> int:
        return self.aft.n

    @property
    def nf(self) -> int:
        return self.forward.n

    @property
    def arms(self) -> int:
        """The line law's internal variables (Zener arms; 0 for Kelvin-Voigt)."""
        return self.config.line.arms

    @property
    def n_state(self) -> int:
        return 19 + 7 + 2 * self.na + 7 + 2 * self.nf + self.arms

    @property
    def aft_slice(self) -> slice:
        return slice(OFF["aft"], OFF["aft"] + 7 + 2 * self.na)

    @property
    def forward_slice(self) -> slice:
        return slice(OFF["aft"] + 7 + 2 * self.na, OFF["aft"] + 14 + 2 * (self.na + self.nf))

    @property
    def arms_slice(self) -> slice:
        """The Zener arms' dashpot strains of the massless line (of the beaded line's spool-end segment)."""
        return slice(self.n_state - self.arms, self.n_state)

    @cached_property
    def law(self) -> NDArray[np.float64]:
        """The line's constitutive law (:data:`.line_law.LAW`)."""
        ln = self.config.line
        v = law_vector(ln.damping_model, ln.EA, loss_factor=ln.loss_factor, arms=ln.zener_arms,
                       transverse_loss_factor=ln.transverse_loss_factor, linear_density=ln.linear_density)
        v.setflags(write=False)
        return v

    @cached_property
    def forward_body(self) -> PayloadModel:
        s = self.config.spool
        a = np.asarray(s.axis)
        c = self.forward.coefficients
        I0 = c.I0 - s.inertia * np.outer(a, a)
        if np.linalg.eigvalsh(I0).min() <= 0:
            raise ParameterError("spool.inertia is larger than the forward payload's inertia about the spool axis")
        return PayloadModel(self.forward.payload, dataclasses.replace(c, I0=I0), self.forward.tether_attachment)

    @cached_property
    def params(self) -> NDArray[np.float64]:
        """The model's constants (:data:`.kernel.P`; the head of every parameter vector :meth:`p`)."""
        cf = self.config
        ln, sp, th, se, gr = cf.line, cf.spool, cf.thrust, cf.separation, cf.gravity
        p = np.zeros(N_PARAMS)
        p[0], p[1] = self.aft_mass, self.forward_mass
        p[2:5], p[5:8] = se.attachment_aft, se.attachment_forward
        p[8], p[9] = ln.EA, ln.EA * ln.damping_time
        p[10], p[11:14] = sp.inertia, sp.axis
        p[14], p[15], p[16], p[17] = sp.core_radius, sp.winding_width, sp.wire_diameter, sp.total_length
        p[18] = sp.brake_torque
        p[19], p[20:23] = th.force, th.direction
        p[23], p[24], p[25], p[26] = gr.mu, R_EARTH + gr.apogee_height, gr.apogee_time, _GRAVITY_MODE[gr.mode]
        p[27:30] = gr.vertical
        p[30] = 1.0 if sp.fixed_radius else 0.0
        p.setflags(write=False)
        return p

    def p(self, mode: NDArray[np.float64], beaded: NDArray[np.float64] | None = None) -> NDArray[np.float64]:
        """A fresh parameter vector of the composed kernels (:mod:`.kernel`) in ``mode``; ``beaded``:
        the beaded line's constants (:data:`.kernel.BEADED`)."""
        head = np.zeros(HEADER)
        head[:N_PARAMS] = self.params
        head[MODE: MODE + 4] = mode
        head[SHUTOFF] = self.config.thrust.shutoff_rate
        head[SHUTOFF_SIGNAL] = SHUTOFF_SIGNALS.index(self.config.thrust.shutoff_signal)
        if beaded is not None:
            head[BEADED: BEADED + len(beaded)] = beaded
        head[LAW_P: LAW_P + LAW_SIZE] = self.law
        aft, fwd = self.aft.rhs_buffer, self.forward_body.rhs_buffer
        head[42], head[43] = HEADER, HEADER + aft.size
        return np.ascontiguousarray(np.concatenate([head, aft, fwd]))

    def work(self) -> NDArray[np.float64]:
        """A work array for the composed kernels."""
        return np.zeros(work_size(self.na, self.nf))
    @property
    def reduced_mass(self) -> float:
        return self.aft_mass * self.forward_mass / (self.aft_mass + self.forward_mass)

    def derivative(self, t: float, y: NDArray[np.float64], mode: NDArray[np.float64]) -> NDArray[np.float64]:
        """dy/dt at (t, y) in ``mode``."""
        return self._evaluate(t, y, mode)[0]

    def _evaluate(self, t: float, y: NDArray[np.float64], mode: NDArray[np.float64]):  # noqa: ANN202
        y = np.ascontiguousarray(y, dtype=float)
        dy, work = np.empty(y.shape[0]), self.work()
        massless_rhs(float(t), y, self.p(mode), work, dy)
        return dy, work

    def line(self, t: float, y: NDArray[np.float64], mode: NDArray[np.float64]) -> NDArray[np.float64]:
        """The line's state at (t, y) in ``mode`` (:data:`.line.LINE`: L, L_rate, eps, eps_rate, T, T_s,
        ell_rate, radius, u (3), p_a (3), p_f (3), gate, stored energy, dissipation, arm rates)."""
        out = np.empty(LINE_SIZE)
        line_state(np.ascontiguousarray(y, dtype=float), self.p(mode), self.work(), out)
        return out

    def lines(self, y: NDArray[np.float64], modes: NDArray[np.float64]) -> NDArray[np.float64]:
        """:meth:`line` of every row of y (n, N) in the modes (n, 4): (n, LINE_SIZE)."""
        y = np.ascontiguousarray(np.atleast_2d(y), dtype=float)
        out = np.empty((y.shape[0], LINE_SIZE))
        line_rows(y, np.ascontiguousarray(np.atleast_2d(modes), dtype=float), self.p(np.zeros(4)), self.work(), out)
        return out

    def holding_torque(self, t: float, y: NDArray[np.float64], mode: NDArray[np.float64]) -> float:
        """Brake torque (N m) needed to keep the spool stuck at (t, y); mode[2] is taken as 0."""
        m = np.array(mode, dtype=float)
        m[2] = 0.0
        return float(self._evaluate(t, y, m)[1][W_HOLD])


def build_coupled(aft: PayloadModel, forward: PayloadModel, config: CoupledConfig, *,
                  aft_mass: float | None = None, forward_mass: float | None = None) -> CoupledModel:
    """Assemble the coupled model; masses default to each payload's ``mass`` (kg)."""
    ma = float(aft.payload.mass if aft_mass is None else aft_mass)
    mf = float(forward.payload.mass if forward_mass is None else forward_mass)
    for name, m in (("aft", ma), ("forward", mf)):
        if not (np.isfinite(m) and m > 0):
            raise ParameterError(f"{name} payload mass must be > 0 kg, got {m}")
    model = CoupledModel(aft, forward, config, ma, mf)
    model.forward_body  # noqa: B018 - validate J_s against the forward inertia now
    return model


def sticks(holding: float, brake: float) -> bool:
    """Whether a spool at rest sticks: the holding torque ``holding`` (N m) within the brake's capacity ``brake``
    (N m) up to :data:`.kernel.STICK_MARGIN` (the stick side of the brake's hysteresis)."""
    return abs(holding) <= brake * (1.0 + STICK_MARGIN)


def initial_coupled_state(model: CoupledModel, aft0: PayloadState, forward0: PayloadState
                          ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """State vector and mode at separation (t = aft0.t).

    The forward attachment sits ``separation.initial_length`` above the aft one
    along inertial Z (the line just taut, zero strain, spool at rest relative to
    its payload); the mass centres separate along Z at the spring velocity,
    total linear momentum zero, system mass centre at the origin.
    """
    se = model.config.separation
    ma, mf = model.aft_mass, model.forward_mass
    M = ma + mf
    Ra, Rf = rotation_matrix(aft0.quat), rotation_matrix(forward0.quat)
    z = np.array([0.0, 0.0, 1.0])
    d = se.initial_length * z + Ra @ np.asarray(se.attachment_aft) - Rf @ np.asarray(se.attachment_forward)
    y = np.zeros(model.n_state)
    y[0:3] = -mf / M * d
    y[6:9] = ma / M * d
    y[3:6] = -mf / M * se.spring_velocity * z
    y[9:12] = ma / M * se.spring_velocity * z
    y[12] = se.initial_length
    y[13] = 0.0
    y[model.aft_slice] = aft0.vector
    y[model.forward_slice] = forward0.vector
    th = model.config.thrust
    thrust_on = th.force > 0 and th.shutoff_rate > 0
    mode = np.array([1.0, 1.0 if thrust_on else 0.0, 1.0, 0.0 if thrust_on else 1.0])
    ls = model.line(aft0.t, y, mode)
    mode[0] = 1.0 if ls[1] - ls[6] > 0 else 0.0  # taut if the strain starts to grow
    if mode[3] and model.config.spool.inertia > 0:
        H = model.holding_torque(aft0.t, y, mode)
        mode[2] = 0.0 if sticks(H, model.config.spool.brake_torque) else -np.sign(H)
    return y, mode


@dataclass(frozen=True, eq=False)
class CoupledTrajectory:
    """Samples of a coupled run: t (s after separation), y (states), mode per sample, events."""

    model: CoupledModel
    t: NDArray[np.float64]
    y: NDArray[np.float64]
    modes: NDArray[np.float64]
    events: tuple[Event, ...] = ()
    field: NDArray[np.float64] = field(default_factory=lambda: np.array([0.0, 0.0, 1.0]))
    wall_time: float = 0.0
    n_rhs: int = 0
    segments: tuple = ()

    def dense(self, t: float) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """(state, mode) at time t from the solver's dense output (run with ``dense=True``).

        At an event time the segment that starts there is used (right limit).
        """
        for a, b, sol, mode in reversed(self.segments):
            if a <= t <= b:
                return sol(t), mode
        raise ParameterError(f"no dense output at t = {t} s (run simulate_coupled with dense=True)")

    @cached_property
    def _line(self) -> NDArray[np.float64]:
        return self.model.lines(self.y, self.modes)

    @property
    def tension(self) -> NDArray[np.float64]:
        """Line tension T, N."""
        return self._line[:, 4]

    @property
    def length(self) -> NDArray[np.float64]:
        """Deployed unstretched length ell, m."""
        return self.y[:, 12]

    @property
    def length_rate(self) -> NDArray[np.float64]:
        return self._line[:, 6]

    @property
    def distance(self) -> NDArray[np.float64]:
        """Distance between the attachment points L, m."""
        return self._line[:, 0]

    @property
    def spool_rate(self) -> NDArray[np.float64]:
        return self.y[:, 13]

    @property
    def line_direction(self) -> NDArray[np.float64]:
        """Unit vector from the aft attachment to the forward one, inertial frame N."""
        return -self._line[:, 8:11]

    @property
    def line_angle(self) -> NDArray[np.float64]:
        """Angle of the line (aft -> forward) from the field, rad."""
        return np.arccos(np.clip(self.line_direction @ self.field, -1.0, 1.0))

    @cached_property
    def aft(self) -> Trajectory:
        return Trajectory(self.model.aft, self.t, self.y[:, self.model.aft_slice], self.field)

    @cached_property
    def forward(self) -> Trajectory:
        """Forward payload; its h_body includes the spool's relative momentum J_s sigma a."""
        tr = Trajectory(self.model.forward, self.t, self.y[:, self.model.forward_slice], self.field)
        s = self.model.config.spool
        tr.__dict__["h_body"] = tr.h_body + s.inertia * self.y[:, 13:14] * np.asarray(s.axis)[None, :]
        return tr

    @cached_property
    def linear_momentum(self) -> NDArray[np.float64]:
        return self.model.aft_mass * self.y[:, 3:6] + self.model.forward_mass * self.y[:, 9:12]

    @cached_property
    def angular_momentum(self) -> NDArray[np.float64]:
        """Total angular momentum about the frame origin (orbital + both payloads + spool), N m s."""
        m = self.model
        orb = m.aft_mass * np.cross(self.y[:, 0:3], self.y[:, 3:6]) + m.forward_mass * np.cross(self.y[:, 6:9], self.y[:, 9:12])
        return orb + self.aft.h_inertial + self.forward.h_inertial

    @cached_property
    def energy(self) -> NDArray[np.float64]:
        """Total mechanical energy, J: translation + both payloads (T + V) + spool + line strain
        (+ tidal and gravity-gradient potentials with gravity on, at the sample's R)."""
        m = self.model
        E = 0.5 * m.aft_mass * np.sum(self.y[:, 3:6] ** 2, 1) + 0.5 * m.forward_mass * np.sum(self.y[:, 9:12] ** 2, 1)
        E = E + self.aft.energy
        fb = Trajectory(m.forward_body, self.t, self.y[:, m.forward_slice], self.field)
        s = m.config.spool
        a = np.asarray(s.axis)
        E = E + fb.energy + 0.5 * s.inertia * (fb.omega @ a + self.y[:, 13]) ** 2
        if m.arms:
            E = E + self._line[:, LINE["W"]]
        else:
            eps = self._line[:, 2]
            E = E + np.where(self.modes[:, 0] > 0, 0.5 * m.config.line.EA * eps**2 * self.y[:, 12], 0.0)
        if m.config.gravity.mode != "none":
            k = np.array([gravity_k(float(t), m.params) for t in self.t])
            e = np.asarray(m.config.gravity.vertical)
            rc = (m.aft_mass * self.y[:, 0:3] + m.forward_mass * self.y[:, 6:9]) / (m.aft_mass + m.forward_mass)
            for r, mass in ((self.y[:, 0:3] - rc, m.aft_mass), (self.y[:, 6:9] - rc, m.forward_mass)):
                E = E + 0.5 * k * mass * (np.sum(r**2, 1) - 3.0 * (r @ e) ** 2)
            for tr in (self.aft, self.forward):
                eb = np.einsum("tba,b->ta", tr.rotation, e)
                I = tr.inertia
                E = E + 0.5 * k * (3.0 * np.einsum("ta,tab,tb->t", eb, I, eb) - np.trace(I, axis1=1, axis2=2))
        return E

    @property
    def work(self) -> dict[str, NDArray[np.float64]]:
        """Running energy integrals, J: thrust work, brake work, boom dissipation (aft, forward), line damping."""
        return {"thrust": self.y[:, 14], "brake": self.y[:, 15], "booms_aft": self.y[:, 16],
                "booms_forward": self.y[:, 17], "line": self.y[:, 18]}

    def force_on(self, which: str) -> NDArray[np.float64]:
        """Inertial line force on the 'aft' or 'forward' payload, N."""
        f = self._line[:, 4:5] * self._line[:, 8:11]
        return -f if which == "aft" else f


class CoupledSystem(Model):
    """The coupled system with the massless line as the stepper's model: its mode (taut, thrust,
    spool, brake) in ``p``, the events and mode switches of the module docstring."""

    rhs = staticmethod(massless_rhs)
    events = staticmethod(massless_events)
    n_events = 5
    label = "coupled integration"
    #: When the spool last started to slip (s): a stop at that same instant means it never moved.
    slip_started_at = float("nan")

    def __init__(self, model: CoupledModel, mode: NDArray[np.float64]) -> None:
        self.model = model
        self.p = model.p(np.asarray(mode, dtype=float))

    def work_for(self, y: NDArray[np.float64]) -> NDArray[np.float64]:
        return self.model.work()

    def mode(self) -> tuple[float, ...]:
        return tuple(float(v) for v in self.p[MODE: MODE + 4])

    def watched(self, y: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Which of the five event functions are watched in the current mode, in which direction: the
        strain gate (taut -> slack falling, slack -> taut rising), the thrust shut-off (thrust on, a
        spool with inertia), the spool stopping (brake on, slipping), the brake slipping (stuck), the
        spool running out of wire."""
        taut, thrust, spool, brake = self.p[MODE: MODE + 4]
        J = self.model.config.spool.inertia
        active, direction = np.zeros(5), np.zeros(5)
        active[0], direction[0] = 1.0, (-1.0 if taut else 1.0)
        if thrust and J > 0:
            active[1], direction[1] = 1.0, 1.0
        if brake and J > 0:
            if spool != 0:
                active[2], direction[2] = 1.0, -spool
            else:
                active[3], direction[3] = 1.0, -1.0
        active[4], direction[4] = 1.0, 1.0
        return active, direction

    def kind(self, j: int) -> str:
        """What event j means in the current mode."""
        if j == 0:
            return "slack" if self.p[MODE] else "taut"
        return ("", "thrust_off", "spool_stop", "spool_slip", "spool_empty")[j]

    def on_event(self, j: int, t: float, y: NDArray[np.float64]) -> tuple[str, NDArray[np.float64]]:
        kind = self.kind(j)
        y = np.array(y, dtype=float)
        self.switch(kind, t, y)
        return kind, y

    def switch(self, kind: str, t: float, y: NDArray[np.float64]) -> None:
        """Switch the mode for the event ``kind`` at (t, y) (a spool stop also zeroes the spool rate in y)."""
        m = self.model
        mode = self.p[MODE: MODE + 4]
        tau = m.config.spool.brake_torque
        if kind == "slack":
            mode[0] = 0.0
        elif kind == "taut":
            mode[0] = 1.0
        elif kind == "thrust_off":
            mode[1], mode[3] = 0.0, 1.0
            mode[2] = 1.0 if y[13] >= 0 else -1.0
        elif kind == "spool_stop":
            y[13] = 0.0
            H = self.holding(t, y)
            # A spool that came to rest while slipping had a line torque at most the brake's (it was
            # decelerating), so |H| = tau within rounding means stuck (the hysteresis of .kernel.STICK_MARGIN).
            # A slip that ends at the instant it began never moved the spool: a slip no interval sustains is
            # a stick (the line's pull was already falling; deciding by |H| alone again looped at one instant).
            same_instant = t == self.slip_started_at
            mode[2] = 0.0 if (same_instant or sticks(H, tau)) else -np.sign(H)
            self.slip_started_at = t if mode[2] != 0.0 else float("nan")
        elif kind == "spool_slip":
            H = self.holding(t, y)
            mode[2] = -np.sign(H) if H != 0 else 1.0
            self.slip_started_at = t
        elif kind == "spool_empty":
            raise IntegrationError(
                f"the spool ran out of wire ({m.config.spool.total_length:g} m) at t = {t:.6g} s after separation",
                time=t)

    def holding(self, t: float, y: NDArray[np.float64]) -> float:
        """The brake torque (N m) that would keep the spool stuck at (t, y) in the current mode."""
        return self.model.holding_torque(t, y, self.p[MODE: MODE + 4])

    def error(self, message: str, *, time: float, reason: str) -> Exception:
        return IntegrationError(message, time=time)


def _samples(adv, t0: float, y0: NDArray[np.float64], mode0: NDArray[np.float64]):  # noqa: ANN001, ANN202
    """(t, y, modes) of an :class:`~oedipus_ros.stepping.Advance` preceded by the start (t0, y0, mode0)."""
    t_all = np.concatenate([[t0], *(s.t for s in adv.segments)])
    y_all = np.concatenate([np.asarray(y0, dtype=float)[None, :], *(s.y for s in adv.segments)])
    m_all = np.concatenate([np.asarray(mode0, dtype=float)[None, :], adv.modes.reshape(-1, 4)])
    return t_all, y_all, m_all


def simulate_coupled(model: CoupledModel, y0: NDArray[np.float64], mode0: NDArray[np.float64], *, t0: float = 0.0,
                     t_end: float, sample_dt: float = 0.5, options: CoupledOptions = CoupledOptions(),
                     field: NDArray[np.float64] | tuple = (0.0, 0.0, 1.0), stop_at: str | None = None,
                     dense: bool = False) -> CoupledTrajectory:
    """Integrate from t0 to t_end (s after separation), sampling every ``sample_dt`` s.

    ``stop_at``: an event kind ('spool_stop', ...) at which to end early (the
    event state is then the last sample). ``dense``: keep the solver's dense
    output per mode segment (``CoupledTrajectory.dense(t)``; scipy's DOP853).
    """
    if not t_end > t0:
        raise ParameterError(f"t_end must be after t0 = {t0} s, got {t_end}")
    if not sample_dt > 0:
        raise ParameterError(f"sample_dt must be > 0 s, got {sample_dt}")
    grid = t0 + sample_dt * np.arange(1, int(np.floor((t_end - t0) / sample_dt + 1e-9)) + 1)
    if grid.size == 0 or grid[-1] < t_end - 1e-9:
        grid = np.append(grid, t_end)
    stepper = Stepper(CoupledSystem(model, mode0), y0, t0, options, dense=dense)
    start = _time.perf_counter()
    adv = stepper.advance_to(t_end, grid, stop_at=stop_at)
    wall = _time.perf_counter() - start
    t_all, y_all, m_all = _samples(adv, t0, y0, mode0)
    if adv.stopped:
        t_all = np.append(t_all, stepper.t)
        y_all = np.vstack([y_all, stepper.y])
        m_all = np.vstack([m_all, stepper.model.mode()])
    segments = tuple((s.t_start, s.t_end, s.dense, np.asarray(s.mode, dtype=float)) for s in adv.segments if s.dense)
    return CoupledTrajectory(model, t_all, y_all, m_all, tuple(adv.events), np.asarray(field, dtype=float),
                             wall_time=wall, n_rhs=stepper.n_rhs, segments=segments)


class CoupledStepper:
    """Advance the coupled system to a given time (the stepping API).

    A driver (e.g. a tether node) calls :meth:`advance_to` with the next
    exchange time and gets the samples in between; the mode (taut/slack,
    thrust, brake stick/slip) carries over between calls, and events inside a
    step are handled exactly as in :func:`simulate_coupled`.
    """

    def __init__(self, model: CoupledModel, y0: NDArray[np.float64], mode0: NDArray[np.float64], *, t0: float = 0.0,
                 options: CoupledOptions = CoupledOptions()) -> None:
        self.model = model
        self._stepper = Stepper(CoupledSystem(model, mode0), y0, t0, options)

    @property
    def t(self) -> float:
        return self._stepper.t

    @property
    def y(self) -> NDArray[np.float64]:
        return self._stepper.y.copy()

    @property
    def mode(self) -> NDArray[np.float64]:
        return np.array(self._stepper.model.mode())

    @property
    def events(self) -> tuple[Event, ...]:
        return tuple(self._stepper.events)

    def advance_to(self, t: float, *, n_samples: int = 1) -> CoupledTrajectory:
        """Integrate to ``t``; returns ``n_samples`` equally spaced samples in (t_now, t]."""
        t_now = self._stepper.t
        if not t > t_now:
            raise ParameterError(f"advance_to: t must be after the current time {t_now} s, got {t}")
        grid = t_now + (t - t_now) * np.arange(1, n_samples + 1) / n_samples
        adv = self._stepper.advance_to(t, grid)
        return CoupledTrajectory(self.model, adv.t, adv.y, adv.modes, self.events)
