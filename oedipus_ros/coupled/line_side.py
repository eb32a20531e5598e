"""The line side of the coupled system alone: translation, line and spool, with the payloads given.

This is the part a tether node owns in a distributed run: it integrates the
first 19 state components (both mass centres, deployed length, spool rate and
the energy integrals) with the same equations and the same events (taut/slack,
thrust shut-off, brake stick/slip) as the monolithic :mod:`.system`, while each
payload's state comes from a *track*: a callable t -> that payload's state
vector [quat, omega, q, qdot] over the step (in a graph: interpolated from the
payload node's samples). It returns, per sample, the line force on each payload
(inertial) and, for the forward payload, the spool's absolute axial momentum and
its reaction, exactly the inputs :func:`.driven.drive_payload` takes. Given the
exact tracks it reproduces the monolithic run (tests/coupled/test_coupled_decoupling.py);
how a graph predicts the tracks over a lock-step is the graph's scheme.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Callable

import numpy as np
from numpy.typing import NDArray

from ..stepping import COMPILED, Event, Stepper
from .kernel import massless_rhs
from .system import CoupledModel, CoupledOptions, CoupledSystem

Track = Callable[[float], NDArray[np.float64]]
N_LINE = 19


@dataclass(frozen=True)
class LineSamples:
    """Samples of one advance: t (s), line state (T, 19), mode (T, 4), force on each payload (T, 3, N,
    inertial), spool axial momentum p = J_s (omega_f . a + sigma) (N m s) and its rate Q (N m)."""

    t: NDArray[np.float64]
    y: NDArray[np.float64]
    modes: NDArray[np.float64]
    force_aft: NDArray[np.float64]
    force_forward: NDArray[np.float64]
    spool_momentum: NDArray[np.float64]
    spool_torque: NDArray[np.float64]


class _Tracked(CoupledSystem):
    """The coupled system's line side, the payloads' states from tracks: the right-hand side composes
    the whole state and keeps the first 19 components (a Python function: scipy's methods only)."""

    def __init__(self, model: CoupledModel, mode: NDArray[np.float64]) -> None:
        super().__init__(model, mode)
        self.tracks: tuple[Track, Track] | None = None
        self._full = np.empty(model.n_state)
        self._dy = np.empty(model.n_state)
        self.rhs = self._rhs

    def compose(self, t: float, yl: NDArray[np.float64]) -> NDArray[np.float64]:
        m = self.model
        y = np.empty(m.n_state)
        y[:N_LINE] = yl
        y[m.aft_slice] = self.tracks[0](t)
        y[m.forward_slice] = self.tracks[1](t)
        return y

    def _rhs(self, t: float, yl: NDArray[np.float64], p: NDArray[np.float64], work: NDArray[np.float64],
             dy: NDArray[np.float64]) -> None:
        massless_rhs(t, self.compose(t, yl), p, work, self._dy)
        dy[:] = self._dy[:N_LINE]

    def on_event(self, j: int, t: float, y: NDArray[np.float64]) -> tuple[str, NDArray[np.float64]]:
        kind = self.kind(j)
        full = self.compose(t, y)
        self.switch(kind, t, full)
        return kind, full[:N_LINE]


class LineSide:
    """Advance translation + line + spool to a time, the payloads' states given as tracks."""

    def __init__(self, model: CoupledModel, y0: NDArray[np.float64], mode0: NDArray[np.float64], *, t0: float = 0.0,
                 options: CoupledOptions = CoupledOptions()) -> None:
        self.model = model
        self.options = options
        # The payload tracks are Python callables: the compiled loop cannot call them, so DOP853C
        # (the default) runs as scipy's DOP853 here -- the same method.
        if options.method == COMPILED:
            options = dataclasses.replace(options, method="DOP853")
        self._system = _Tracked(model, mode0)
        self._stepper = Stepper(self._system, np.array(y0[:N_LINE], dtype=float), t0, options)

    @property
    def t(self) -> float:
        return self._stepper.t

    @property
    def y(self) -> NDArray[np.float64]:
        return self._stepper.y.copy()

    @property
    def mode(self) -> NDArray[np.float64]:
        return np.array(self._system.mode())

    @property
    def events(self) -> tuple[Event, ...]:
        return tuple(self._stepper.events)

    def advance_to(self, t1: float, aft: Track, forward: Track, *, n_samples: int = 1) -> LineSamples:
        """Integrate to ``t1`` with the given payload tracks; ``n_samples`` equally spaced samples in (t, t1]."""
        m = self.model
        t_now = self._stepper.t
        grid = t_now + (t1 - t_now) * np.arange(1, n_samples + 1) / n_samples
        self._system.tracks = (aft, forward)
        adv = self._stepper.advance_to(t1, grid)
        t_s, y_s, m_s = adv.t, adv.y.reshape(-1, N_LINE), adv.modes.reshape(-1, 4)
        fa, ff, p, q = [], [], [], []
        J = m.config.spool.inertia
        a = np.asarray(m.config.spool.axis)
        for tt, yy, md in zip(t_s, y_s, m_s):
            full = self._system.compose(tt, yy)
            ls = m.line(tt, full, md)
            f = ls[4] * ls[8:11]
            fa.append(-f)
            ff.append(f)
            wf = full[m.forward_slice][4:7]
            dy = m.derivative(tt, full, md)
            p.append(J * (wf @ a + yy[13]))
            q.append(J * (dy[m.forward_slice][4:7] @ a + dy[13]))
        return LineSamples(t_s, y_s, m_s, np.array(fa).reshape(-1, 3), np.array(ff).reshape(-1, 3), np.array(p),
                           np.array(q))
