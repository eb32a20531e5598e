"""One payload alone, driven by a coupled run's histories (the decoupling check).

The payload's equations are integrated by themselves with, as the only inputs
from the coupled run (its dense output): the inertial line force at the
attachment point (the torque is formed from this run's own attitude), and for
the forward payload the spool's absolute axial momentum p = J_s (omega . a +
sigma) and its reaction -Q a, Q = dp/dt. Gravity-gradient torque (and modal
force) from this run's own attitude and R(t). If the coupling is only through
these, the attitude matches the coupled run's to the integration tolerance.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from ..dynamics.equations import rotation_matrix
from ..dynamics.kernel import IN_E_B, IN_GG, IN_H_ROTOR, IN_TORQUE, payload_rhs, work_size
from ..errors import ParameterError
from ..stepping import Model, Stepper
from .kernel import gravity_k
from .system import CoupledOptions, CoupledTrajectory


class _FromHistory(Model):
    """One payload, its inputs read off the coupled run's dense output (a Python right-hand side around
    the payload kernel: scipy's methods only)."""

    def __init__(self, tr: CoupledTrajectory, which: str, sol, mode) -> None:  # noqa: ANN001
        m = tr.model
        self.tr, self.sol, self.mode_ = tr, sol, np.asarray(mode, dtype=float)
        self.sl = m.aft_slice if which == "aft" else m.forward_slice
        self.block = (m.aft if which == "aft" else m.forward_body).rhs_buffer
        self.p = self.block
        self.rho = np.asarray(m.config.separation.attachment_aft if which == "aft"
                              else m.config.separation.attachment_forward)
        self.sign = -1.0 if which == "aft" else 1.0
        self.J = m.config.spool.inertia if which == "forward" else 0.0
        self.a = np.asarray(m.config.spool.axis)
        self.e = np.asarray(m.config.gravity.vertical)
        self.rhs = self._rhs

    def work_for(self, y: NDArray[np.float64]) -> NDArray[np.float64]:
        return np.zeros(work_size(int(self.block[0])))

    def _rhs(self, t: float, y: NDArray[np.float64], p: NDArray[np.float64], work: NDArray[np.float64],
             dy: NDArray[np.float64]) -> None:
        m = self.tr.model
        Y = self.sol(t)
        ls = m.line(t, Y, self.mode_)
        F = self.sign * ls[4] * ls[8:11]
        R = rotation_matrix(y[0:4])
        torque = np.cross(self.rho, R.T @ F)
        k = gravity_k(t, m.params)
        eb = R.T @ self.e
        h_rot = np.zeros(3)
        if self.J > 0:
            dY = m.derivative(t, Y, self.mode_)
            wf = Y[self.sl][4:7]
            h_rot = self.J * (wf @ self.a + Y[13]) * self.a
            Q = self.J * (dY[self.sl][4:7] @ self.a + dY[13])
            torque = torque - Q * self.a + 3.0 * k * self.J * (self.a @ eb) * np.cross(eb, self.a)
        work[IN_TORQUE: IN_TORQUE + 3] = torque
        work[IN_H_ROTOR: IN_H_ROTOR + 3] = h_rot
        work[IN_GG] = k
        work[IN_E_B: IN_E_B + 3] = eb
        payload_rhs(y, 0, p, 0, work, 0, dy, 0)

    def error(self, message: str, *, time: float, reason: str) -> Exception:
        return ParameterError(message)


def drive_payload(tr: CoupledTrajectory, which: str, *, rtol: float = 1e-11, atol: float = 1e-13
                  ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Integrate payload ``which`` ('aft' or 'forward') over the coupled run's span; returns (t, y) at tr.t."""
    if which not in ("aft", "forward"):
        raise ParameterError(f"which must be 'aft' or 'forward', got {which!r}")
    if not tr.segments:
        raise ParameterError("drive_payload needs a coupled run made with dense=True")
    sl = tr.model.aft_slice if which == "aft" else tr.model.forward_slice
    options = CoupledOptions(method="DOP853", rtol=rtol, atol=atol)
    y = tr.y[0, sl].copy()
    out = [y.copy()]
    for (a0, b0, sol, mode) in tr.segments:
        te = tr.t[(tr.t > a0) & (tr.t <= b0)]
        st = Stepper(_FromHistory(tr, which, sol, mode), y, a0, options)
        adv = st.advance_to(b0, te)
        on = np.isin(adv.t, tr.t)
        out.extend(adv.y[on])
        y = st.y.copy()
    return tr.t.copy(), np.array(out)
