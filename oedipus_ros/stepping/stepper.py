"""The one stepper interface: ``Stepper(model, y0, t0, options).advance_to(t_end, times)``.

A *model* is what a body or a composition of bodies provides (:class:`Model`): its compiled
right-hand side and event functions (the calling convention of :mod:`.jit`), their parameters
``p`` (the discrete mode included) and work, which events are watched in the current mode and in
which direction, and what happens at an event (:meth:`Model.on_event`: what it was, and a mode
switch written into ``p`` or a new state, which may have another size, e.g. a bead inserted into a
line). The stepper
integrates mode segment after mode segment: with the compiled DOP853 (method ``DOP853C``,
:mod:`.dop853`), with the compiled IMEX additive Runge-Kutta method (``IMEX``, :mod:`.imex`; only for a
model that offers its stiff part, :attr:`Model.stiff_linearise` and :attr:`Model.stiff_solve`), or with one
of scipy's methods (:mod:`.ivp`; DOP853, RK45, Radau, BDF, LSODA), whose implicit methods take the model's
Jacobian or its sparsity pattern.

Options are any object with ``method``, ``rtol``, ``atol``, ``max_step`` (s; inf: none) and,
optionally, ``max_events`` (mode changes before the run counts as chattering). Time is seconds
(after separation, in this package).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from ..errors import ParameterError
from . import imex
from .dop853 import STATUS_EVENT, STATUS_MAX_STEPS, STATUS_NON_FINITE, STATUS_OK, STATUS_STEP_TOO_SMALL, compiled
from .ivp import SCIPY_METHODS, solve
from .jit import first_class, njit

#: The compiled DOP853 loop; the compiled IMEX loop (:mod:`.imex`); the other methods are scipy's.
COMPILED = "DOP853C"
IMEX = "IMEX"
METHODS = (COMPILED, IMEX, *SCIPY_METHODS)
#: Cap on the compiled loop's step attempts in one segment (the "5e7" of the failure message).
MAX_STEPS = 50_000_000


@njit(cache=True)
def no_events(t, y, p, work, g) -> None:  # noqa: ANN001 - the event function of a model without events
    pass


@dataclass(frozen=True)
class Event:
    """An event met: time (s), what happened, the model's mode after it."""

    t: float
    kind: str
    mode: tuple[float, ...]


@dataclass(frozen=True, eq=False)
class Segment:
    """The samples of one mode segment: times (k,), states (k, N), the mode they were integrated in,
    the segment's span [t_start, t_end] and, when asked for, scipy's dense solution over it."""

    t: NDArray[np.float64]
    y: NDArray[np.float64]
    mode: tuple[float, ...]
    t_start: float
    t_end: float
    dense: object | None = None


@dataclass(frozen=True, eq=False)
class Advance:
    """What one :meth:`Stepper.advance_to` did: its segments, the events met, whether it stopped at
    the requested event kind."""

    segments: list[Segment]
    events: list[Event]
    stopped: bool = False

    @property
    def t(self) -> NDArray[np.float64]:
        return np.concatenate([s.t for s in self.segments]) if self.segments else np.zeros(0)

    @property
    def y(self) -> NDArray[np.float64]:
        """The samples stacked (only when every segment has the same state size)."""
        return np.concatenate([s.y for s in self.segments]) if self.segments else np.zeros((0, 0))

    @property
    def modes(self) -> NDArray[np.float64]:
        """The mode of each sample, stacked."""
        rows = [np.repeat(np.asarray(s.mode, dtype=float)[None, :], s.t.size, 0) for s in self.segments]
        return np.concatenate(rows) if rows else np.zeros((0, 0))


class Model:
    """The protocol a body or a composition implements for the stepper (defaults: no events).

    ``rhs``, ``events``: compiled functions of the calling convention of :mod:`.jit` (class
    attributes: ``staticmethod``). ``p``: their parameters (float64, contiguous; the mode switches
    write into it). ``n_events``: the number of event functions.
    """

    rhs: object
    events = staticmethod(no_events)
    p: NDArray[np.float64]
    n_events: int = 0
    #: what failed, for messages: "{label} ({method}) failed near t = ..." ("" : "{method} failed ...")
    label: str = ""
    #: The stiff part, for the method ``IMEX`` (:mod:`.imex`; None: the model refuses it): compiled functions of
    #: the calling convention's signature, ``stiff_linearise(t, y, p, work, jac)`` (the stiff part f_I, with
    #: f_I(y) = 0, linearised at (t, y) into ``jac``, on the work the right-hand side at (t, y) left) and
    #: ``stiff_solve(g, p, jac, r, x)`` (x solves x = r + g f_I(y + x), g > 0 in s; f_I affine, or piecewise
    #: affine, in the stiff states, the other states' rows 0; called with -g: the linear map of its last solve at
    #: g, the error filter (I - g J)^-1; it may keep a factorisation in ``jac`` for the same g until the next
    #: linearisation). Both as ``staticmethod`` class attributes.
    stiff_linearise = None
    stiff_solve = None

    def work_for(self, y: NDArray[np.float64]) -> NDArray[np.float64]:
        """A fresh work array for a state like ``y`` (its size may depend on len(y))."""
        return np.zeros(1)

    def stiff_work_for(self, y: NDArray[np.float64]) -> NDArray[np.float64]:
        """A fresh array for the stiff part's linearisation at a state like ``y`` (method ``IMEX``)."""
        return np.zeros(1)

    def watched(self, y: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """(active, direction) of every event function in the current mode, from the state ``y``
        (scipy's directions)."""
        return np.zeros(self.n_events), np.zeros(self.n_events)

    def on_event(self, j: int, t: float, y: NDArray[np.float64]) -> tuple[str, NDArray[np.float64]]:
        """Event j was met at (t, y): switch the mode (in ``p``); returns what happened (its kind) and
        the state to go on from."""
        return str(j), y

    def mode(self) -> tuple[float, ...]:
        """The current discrete mode (recorded with every segment and event)."""
        return ()

    def jacobian(self):  # noqa: ANN201
        """A function (t, y) -> d(dy/dt)/dy (dense or sparse) for scipy's implicit methods, or None: then
        :meth:`jac_sparsity`, else scipy's dense finite differences."""
        return None

    def jac_sparsity(self, y: NDArray[np.float64]):  # noqa: ANN201
        """The Jacobian's sparsity pattern at a state like ``y``, or None (dense)."""
        return None

    def check(self, t: NDArray[np.float64], y: NDArray[np.float64]) -> None:
        """Raise the model's own error if these samples (just before a failure) show why it failed."""

    def error(self, message: str, *, time: float, reason: str) -> Exception:
        """The exception to raise for a failed integration (the message names the time)."""
        return RuntimeError(message)


_WHAT = {
    STATUS_STEP_TOO_SMALL: "the step size fell below the time resolution ({h:.3g} s): the solution is changing "
                           "faster than the tolerances can follow (stiff or diverging)",
    STATUS_MAX_STEPS: "more than 5e7 steps in one segment (max_step too small?)",
    STATUS_NON_FINITE: "the state became non-finite (NaN/inf): the integration diverged",
}


def _failed(label: str, method: str) -> str:
    return f"{label} ({method}) failed" if label else f"{method} failed"


class Stepper:
    """Integrate a :class:`Model` from (t0, y0): :meth:`advance_to` a time, any number of times.

    The mode, the state and the step size proposed by the compiled loop carry over between calls
    (set :attr:`h` to 0 to let it choose the first step afresh). ``dense``: keep scipy's dense
    solution of each segment (then the method's scipy's; ``DOP853C`` runs as scipy's DOP853, whose
    interpolant it is).
    """

    def __init__(self, model: Model, y0: NDArray[np.float64], t0: float = 0.0, options: object = None, *,
                 dense: bool = False) -> None:
        self.model = model
        self.options = options
        method = getattr(options, "method", COMPILED)
        if method not in METHODS:
            raise ValueError(f"method must be one of {', '.join(METHODS)}, got {method!r}")
        if method == IMEX and (model.stiff_linearise is None or model.stiff_solve is None):
            raise ParameterError(f"method IMEX needs a model with a stiff part (stiff_linearise, stiff_solve); "
                                 f"{model.label or type(model).__name__} has none: use {COMPILED} or Radau")
        if method == IMEX and dense:
            raise ParameterError("dense output is scipy's: method IMEX samples at the requested times only")
        self.method = "DOP853" if (dense and method == COMPILED) else method
        self.dense = dense
        self.t = float(t0)
        self.y = np.array(y0, dtype=float)
        #: the compiled loop's proposal for the next step, s (0: choose)
        self.h = 0.0
        #: right-hand-side evaluations so far
        self.n_rhs = 0
        #: every event met so far
        self.events: list[Event] = []
        self._work = model.work_for(self.y)
        self._jac = model.stiff_work_for(self.y) if method == IMEX else None
        self._n_events = 0

    def advance_to(self, t_end: float, times: NDArray[np.float64] | None = None, *,
                   stop_at: str | None = None) -> Advance:
        """Integrate to ``t_end`` (s), sampling at ``times`` in (t, t_end] (t_end is always sampled), through
        every event; ``stop_at``: an event kind at which to stop early (the state is then the event's)."""
        m, o = self.model, self.options
        max_events = int(getattr(o, "max_events", 200_000))
        t_end = float(t_end)
        times = np.zeros(0) if times is None else np.asarray(times, dtype=float)
        segments: list[Segment] = []
        met: list[Event] = []
        while self.t < t_end:
            te = times[(times > self.t) & (times <= t_end)]
            if te.size == 0 or te[-1] < t_end:
                te = np.append(te, t_end)
            mode = m.mode()
            t0 = self.t
            ts, ys, j, t_ev, y_ev, dense = self._segment(te)
            t_stop = t_end if j < 0 else t_ev
            if ts.size or dense is not None:
                segments.append(Segment(ts, ys, mode, t0, t_stop, dense))
            if j < 0:
                self.t = t_end
                self.y = np.array(ys[-1], dtype=float)
                continue
            if t_ev <= t0 + 1e-12 * max(1.0, abs(t0)):
                self._n_events += 1000  # no progress: count heavily
            kind, y_new = m.on_event(j, t_ev, y_ev)
            y_new = np.ascontiguousarray(y_new, dtype=float)
            if y_new.shape != self.y.shape:
                self._work = m.work_for(y_new)
                if self._jac is not None:
                    self._jac = m.stiff_work_for(y_new)
            self.t, self.y = float(t_ev), y_new
            ev = Event(self.t, kind, m.mode())
            self.events.append(ev)
            met.append(ev)
            self._n_events += 1
            if self._n_events > max_events:
                raise m.error(f"more than {max_events} mode changes by t = {self.t:.6g} s (chattering)", time=self.t,
                              reason="solver failure")
            if stop_at is not None and ev.kind == stop_at:
                return Advance(segments, met, True)
        return Advance(segments, met, False)

    def _segment(self, te: NDArray[np.float64]):  # noqa: ANN202 - (ts, ys, event, t_event, y_event, dense)
        m, o = self.model, self.options
        active, direction = m.watched(self.y)
        active = np.ascontiguousarray(active, dtype=float)
        direction = np.ascontiguousarray(direction, dtype=float)
        rtol, atol = float(o.rtol), float(o.atol)
        max_step = float(getattr(o, "max_step", np.inf))
        if self.method in (COMPILED, IMEX):
            if self.method == COMPILED:
                out = compiled()(first_class(m.rhs), first_class(m.events), self.t, self.y, te, m.p, self._work,
                                 active, direction, rtol, atol, max_step, float(self.h), MAX_STEPS)
            else:
                out = imex.compiled()(first_class(m.rhs), first_class(m.events), first_class(m.stiff_linearise),
                                      first_class(m.stiff_solve), self.t, self.y, te, m.p, self._work, self._jac,
                                      active, direction, rtol, atol, max_step, float(self.h), MAX_STEPS)
            ys, n_out, status, j, t_ev, y_ev, nfev, _acc, _rej, h_next, t_reached = out
            self.n_rhs += int(nfev)
            self.h = float(h_next)
            if status not in (STATUS_OK, STATUS_EVENT):
                k = int(np.searchsorted(te, t_reached, side="right"))
                m.check(np.concatenate([[self.t], te[:k]]), np.vstack([self.y[None, :], ys[:k]]))
                raise m.error(f"{_failed(m.label, self.method)} near t = {t_reached:.6g} s after separation: "
                              f"{_WHAT[int(status)].format(h=h_next)}", time=float(t_reached),
                              reason="non-finite state" if status == STATUS_NON_FINITE else "solver failure")
            # a copy of the samples reached: a slice would keep the loop's whole output buffer (every sample
            # time left in the run, at this state size) alive in each segment, thousands of them on a resolved
            # line with its bead insertions (the whole flight at lambda/20 ran out of 24 GiB)
            ys = ys[:n_out].copy()
            if status == STATUS_OK:
                return te[:n_out], ys, -1, np.nan, None, None
            return te[:n_out], ys, int(j), float(t_ev), np.array(y_ev), None
        r = solve(self.method, m.rhs, m.events, m.p, self._work, self.t, self.y, te, active=active, direction=direction,
                  rtol=rtol, atol=atol, max_step=max_step, h0=float(self.h), dense=self.dense,
                  jac=m.jacobian(), jac_sparsity=m.jac_sparsity(self.y))
        self.n_rhs += r.nfev
        self.h = r.h_next
        if r.message is not None:
            m.check(np.concatenate([[self.t], r.t]), np.vstack([self.y[None, :], r.y]))
            raise m.error(f"{_failed(m.label, self.method)} near t = {r.t_fail:.6g} s after separation: {r.message}",
                          time=r.t_fail, reason="solver failure")
        return r.t, r.y, r.event, r.t_event, r.y_event, r.dense
