"""One payload alone, driven by a coupled run's histories (the decoupling check of issue 11).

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
from scipy.integrate import solve_ivp

from ..dynamics.equations import rhs_general, rotation_matrix, unpack_coefficients
from .errors import CoupledConfigError
from .kernel import gravity_k, line_state
from .system import CoupledTrajectory

__all__ = ["drive_payload"]


def drive_payload(tr: CoupledTrajectory, which: str, *, rtol: float = 1e-11, atol: float = 1e-13
                  ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Integrate payload ``which`` ('aft' or 'forward') over the coupled run's span; returns (t, y) at tr.t."""
    if which not in ("aft", "forward"):
        raise CoupledConfigError(f"which must be 'aft' or 'forward', got {which!r}")
    if not tr.segments:
        raise CoupledConfigError("drive_payload needs a coupled run made with dense=True")
    m = tr.model
    p = m.params
    buf = m.buffers[0] if which == "aft" else m.buffers[1]
    I0, I1, I2, g, G, Minv, K, D, _r, blocks = unpack_coefficients(buf)
    sl = m.aft_slice if which == "aft" else m.forward_slice
    rho = np.asarray(m.config.separation.attachment_aft if which == "aft" else m.config.separation.attachment_forward)
    sign = -1.0 if which == "aft" else 1.0
    e = np.asarray(m.config.gravity.vertical)
    J = m.config.spool.inertia
    a = np.asarray(m.config.spool.axis)

    def fun(t: float, y: NDArray[np.float64], sol, mode) -> NDArray[np.float64]:  # noqa: ANN001
        Y = sol(t)
        ls = line_state(t, Y, p, mode, m.na, m.nf)
        F = sign * ls[4] * ls[8:11]
        R = rotation_matrix(y[0:4])
        torque = np.cross(rho, R.T @ F)
        k = gravity_k(t, p)
        eb = R.T @ e
        h_rot = np.zeros(3)
        if which == "forward" and J > 0:
            dY = m.derivative(t, Y, mode)
            wf = Y[sl][4:7]
            h_rot = J * (wf @ a + Y[13]) * a
            Q = J * (dY[sl][4:7] @ a + dY[13])
            torque = torque - Q * a + 3.0 * k * J * (a @ eb) * np.cross(eb, a)
        return rhs_general(y, I0, I1, I2, g, G, Minv, K, D, blocks, torque, h_rot, k, eb)

    y = tr.y[0, sl].copy()
    out = [y.copy()]
    for (a0, b0, sol, mode) in tr.segments:
        te = tr.t[(tr.t > a0) & (tr.t <= b0)]
        r = solve_ivp(fun, (a0, b0), y, method="DOP853", rtol=rtol, atol=atol, args=(sol, mode),
                      t_eval=np.append(te, b0) if te.size == 0 or te[-1] < b0 else te)
        if r.status != 0:
            raise CoupledConfigError(f"driven {which} run failed at t = {r.t[-1]:.6g} s: {r.message}")
        keep = r.t <= b0
        ys = r.y.T[keep]
        tt = r.t[keep]
        on = np.isin(tt, tr.t)
        out.extend(ys[on])
        y = r.y[:, -1].copy()
    return tr.t.copy(), np.array(out)
