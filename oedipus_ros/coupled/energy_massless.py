"""Energy bookkeeping of the coupled system with the massless line (what the coupled graph publishes).

The lumped tether has :func:`oedipus_ros.coupled.energy.energy_breakdown` (a LumpedModel state with
its own work integrals); the massless model of :mod:`.system` carries five running integrals in its
state (thrust and brake work, boom dissipation of each payload, line damping) but not the power
through the attachment points, so this module gives the same terms for a
:class:`~.system.CoupledModel` state, plus the instantaneous powers, and the attachment-power
integrals are accumulated by whoever integrates the line (:class:`.exchange.LinePredictor`
by Gauss-Legendre quadrature over its solver steps). Pure numpy; no rclpy.

Terms (:data:`TERMS`, in this order), energies in J, in the frame N falling with the system mass centre:

* stored: ``aft_translational``, ``forward_translational`` (1/2 m v^2 of each mass centre),
  ``aft_rotational``, ``forward_rotational`` (the payload's kinetic energy without the booms' own
  1/2 qdot^T M qdot: rigid rotation plus the rotation-vibration coupling), ``aft_vibrational``,
  ``forward_vibrational`` (1/2 qdot^T M qdot + 1/2 q^T K q), ``spool`` (1/2 J_s (omega . a + sigma)^2,
  the rotor), ``tether_elastic`` (EA eps^2 ell / 2 while taut), ``tether_kinetic`` (0: the line is
  massless), ``gravity`` (tidal potential of both mass centres and both payloads' gravity-gradient
  potential at R(t); 0 with gravity off), ``total_mechanical`` (their sum: the core's
  ``CoupledTrajectory.energy``);
* running integrals since separation: ``thrust_work``, ``brake_work``, ``boom_dissipation_aft``,
  ``boom_dissipation_forward``, ``tether_damping`` (state components 14..18), ``attach_power_aft``,
  ``attach_power_forward`` (the integral of F . v at each attachment point, F the line force on that
  payload, v the attachment point's velocity in N), ``spool_pull_work`` (integral of T_s elldot, the
  line's power on the rotor; T_s the spool pull of :mod:`.kernel`).

Rates (W, :func:`energy_rates`): of the integrals, exactly their integrands (the right-hand side's
components 14..18, F . v, T_s elldot); of the stored terms, the derivative along the motion, d/dt
E(t, y) = (E(t + h, y + h ydot) - E(t - h, y - h ydot)) / 2h with ydot the model's right-hand side
and h = 1e-6 s (a directional derivative of an explicit function, not a difference of samples:
truncation ~ h^2 E''' / 6, rounding ~ 1e-16 E / h, both below 1e-9 E here).

Balances (gravity off; exact in the model): aft: attach_power_aft = Delta(aft translational +
rotational + vibrational) + boom_dissipation_aft; forward: attach_power_forward + spool_pull_work +
thrust_work = Delta(forward translational + rotational + vibrational + spool) + boom_dissipation_forward
+ brake_work; whole system: Delta total_mechanical = thrust_work - brake_work - boom dissipation -
tether_damping.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from ..dynamics.integrate import Trajectory
from ..dynamics.kernel import payload_energy, rotation_into
from ..stepping.jit import njit, purge_stale_cache
from .kernel import MODE, gravity_k, line_state

# The compiled bookkeeping below calls into the payload kernel and the coupled kernel.
purge_stale_cache(__file__, ("oedipus_ros.dynamics.kernel", "oedipus_ros.coupled.kernel"))

STORED = ("aft_translational", "forward_translational", "aft_rotational", "aft_vibrational", "forward_rotational",
          "forward_vibrational", "spool", "tether_elastic", "tether_kinetic", "gravity", "total_mechanical")
INTEGRALS = ("thrust_work", "brake_work", "boom_dissipation_aft", "boom_dissipation_forward", "tether_damping",
             "attach_power_aft", "attach_power_forward", "spool_pull_work")
TERMS = STORED + INTEGRALS
_H = 1e-6


def stored_energies(model, t: NDArray[np.float64], y: NDArray[np.float64],  # noqa: ANN001 - CoupledModel
                    modes: NDArray[np.float64]) -> NDArray[np.float64]:
    """The stored terms (:data:`STORED`, J) of n states: t (n,), y (n, N), modes (n, 4) -> (n, 11)."""
    t = np.atleast_1d(np.asarray(t, dtype=float))
    y = np.atleast_2d(np.asarray(y, dtype=float))
    modes = np.atleast_2d(np.asarray(modes, dtype=float))
    m = model
    out = np.zeros((t.size, len(STORED)))
    out[:, 0] = 0.5 * m.aft_mass * np.sum(y[:, 3:6] ** 2, 1)
    out[:, 1] = 0.5 * m.forward_mass * np.sum(y[:, 9:12] ** 2, 1)
    trs = []
    for k, (pm, sl) in enumerate(((m.aft, m.aft_slice), (m.forward_body, m.forward_slice))):
        tr = Trajectory(pm, t, y[:, sl])
        c = pm.coefficients
        kin_booms = 0.5 * np.einsum("ti,ij,tj->t", tr.qdot, c.M, tr.qdot)
        out[:, 2 + 2 * k] = tr.kinetic_energy - kin_booms
        out[:, 3 + 2 * k] = kin_booms + tr.potential_energy
        trs.append(tr)
    s = m.config.spool
    a = np.asarray(s.axis, dtype=float)
    out[:, 6] = 0.5 * s.inertia * (trs[1].omega @ a + y[:, 13]) ** 2
    eps = m.lines(y, modes)[:, 2]
    out[:, 7] = np.where(modes[:, 0] > 0, 0.5 * m.config.line.EA * eps**2 * y[:, 12], 0.0)
    if m.config.gravity.mode != "none":
        k = np.array([gravity_k(float(tt), m.params) for tt in t])
        e = np.asarray(m.config.gravity.vertical, dtype=float)
        rc = (m.aft_mass * y[:, 0:3] + m.forward_mass * y[:, 6:9]) / (m.aft_mass + m.forward_mass)
        g = np.zeros(t.size)
        for r, mass in ((y[:, 0:3] - rc, m.aft_mass), (y[:, 6:9] - rc, m.forward_mass)):
            g += 0.5 * k * mass * (np.sum(r**2, 1) - 3.0 * (r @ e) ** 2)
        for tr in (Trajectory(m.aft, t, y[:, m.aft_slice]), Trajectory(m.forward, t, y[:, m.forward_slice])):
            eb = np.einsum("tba,b->ta", tr.rotation, e)
            inertia = tr.inertia
            g += 0.5 * k * (3.0 * np.einsum("ta,tab,tb->t", eb, inertia, eb) - np.trace(inertia, axis1=1, axis2=2))
        out[:, 9] = g
    out[:, 10] = out[:, :10].sum(1)
    return out


@njit(cache=True)
def _powers(t, y, modes, p, work):  # pragma: no cover - compiled
    """[F_aft . v_aft, F_fwd . v_fwd, T_s elldot] (W) per row of t (n,), y (n, N), modes (n, 4)."""
    n = t.shape[0]
    out = np.zeros((n, 3))
    q = p.copy()
    ls = np.empty(18)
    R = np.empty(9)
    oa = 19
    of = 19 + 7 + 2 * int(p[int(p[42])])
    for i in range(n):
        yy = y[i]
        for j in range(4):
            q[MODE + j] = modes[i, j]
        line_state(yy, q, work, ls)
        T = ls[4]
        if T == 0.0 and ls[5] == 0.0:
            continue
        for which in range(2):
            o = oa if which == 0 else of
            rho = p[2:5] if which == 0 else p[5:8]
            rotation_into(yy, o, R, 0)
            wx, wy, wz = yy[o + 4], yy[o + 5], yy[o + 6]
            cx = wy * rho[2] - wz * rho[1]
            cy = wz * rho[0] - wx * rho[2]
            cz = wx * rho[1] - wy * rho[0]
            b = 3 if which == 0 else 9
            vx = yy[b] + R[0] * cx + R[1] * cy + R[2] * cz
            vy = yy[b + 1] + R[3] * cx + R[4] * cy + R[5] * cz
            vz = yy[b + 2] + R[6] * cx + R[7] * cy + R[8] * cz
            sign = -1.0 if which == 0 else 1.0  # +T u on the forward payload, -T u on the aft one
            out[i, which] = sign * T * (ls[8] * vx + ls[9] * vy + ls[10] * vz)
        out[i, 2] = ls[5] * ls[6]
    return out


def attachment_powers(model, t: NDArray[np.float64], y: NDArray[np.float64],  # noqa: ANN001 - CoupledModel
                      modes: NDArray[np.float64]) -> NDArray[np.float64]:
    """[F . v at the aft attachment, at the forward one, T_s elldot] (W) of n states -> (n, 3)."""
    t = np.ascontiguousarray(np.atleast_1d(t), dtype=float)
    y = np.ascontiguousarray(np.atleast_2d(y), dtype=float)
    modes = np.ascontiguousarray(np.atleast_2d(modes), dtype=float)
    return _powers(t, y, modes, model.p(np.zeros(4)), model.work())


def _values_and_rates(model, t: float, y: NDArray[np.float64], mode: NDArray[np.float64]  # noqa: ANN001
                      ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """(stored terms at (t, y), d/dt of every term of :data:`TERMS`): one vectorized evaluation of the
    stored terms at t - h, t, t + h along the right-hand side."""
    y = np.asarray(y, dtype=float)
    mode = np.asarray(mode, dtype=float)
    yd = model.derivative(t, y, mode)
    E = stored_energies(model, np.array([t - _H, t, t + _H]), np.stack([y - _H * yd, y, y + _H * yd]),
                        np.stack([mode, mode, mode]))
    flows = attachment_powers(model, np.array([t]), y[None, :], mode[None, :])[0]
    return E[1], np.concatenate([(E[2] - E[0]) / (2 * _H), yd[14:19], flows])


def energy_rates(model, t: float, y: NDArray[np.float64], mode: NDArray[np.float64]  # noqa: ANN001
                 ) -> NDArray[np.float64]:
    """d/dt of every term of :data:`TERMS` (W) at one state (see the module docstring)."""
    return _values_and_rates(model, t, y, mode)[1]


def energy_sample(model, t: float, y: NDArray[np.float64], mode: NDArray[np.float64],  # noqa: ANN001
                  attach_work: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """(values, rates) of :data:`TERMS` at one state: J and W. ``attach_work``: the integrals
    [attach_power_aft, attach_power_forward, spool_pull_work] (J) accumulated up to ``t``."""
    y = np.asarray(y, dtype=float)
    E, rates = _values_and_rates(model, t, y, mode)
    return np.concatenate([E, y[14:19], np.asarray(attach_work, dtype=float)]), rates


@njit(cache=True)
def _stored_rows(t, y, modes, p, work, EA, grav):  # pragma: no cover - compiled
    """:func:`stored_energies` in compiled code, the payloads' terms from the payload kernel's
    :func:`~oedipus_ros.dynamics.kernel.payload_energy` (p: the composed kernels' parameter vector)."""
    nr = t.shape[0]
    out = np.zeros((nr, 11))
    ma, mf = p[0], p[1]
    J = p[10]
    ax = p[11:14]
    e = p[27:30]
    opa, opf = int(p[42]), int(p[43])
    oa = 19
    of = 19 + 7 + 2 * int(p[opa])
    q = p.copy()
    ls = np.empty(18)
    ea = np.empty(15)
    ef = np.empty(15)
    R = np.empty(9)
    for r in range(nr):
        yy = y[r]
        out[r, 0] = 0.5 * ma * (yy[3] ** 2 + yy[4] ** 2 + yy[5] ** 2)
        out[r, 1] = 0.5 * mf * (yy[9] ** 2 + yy[10] ** 2 + yy[11] ** 2)
        payload_energy(yy, oa, p, opa, ea)
        payload_energy(yy, of, p, opf, ef)
        out[r, 2], out[r, 3], out[r, 4], out[r, 5] = ea[0], ea[1] + ea[2], ef[0], ef[1] + ef[2]
        wa = yy[of + 4] * ax[0] + yy[of + 5] * ax[1] + yy[of + 6] * ax[2]
        out[r, 6] = 0.5 * J * (wa + yy[13]) ** 2
        if modes[r, 0] > 0:
            for j in range(4):
                q[MODE + j] = modes[r, j]
            line_state(yy, q, work, ls)
            out[r, 7] = 0.5 * EA * ls[2] * ls[2] * yy[12]
        if grav:
            k = gravity_k(t[r], p)
            gsum = 0.0
            rc = (ma * yy[0:3] + mf * yy[6:9]) / (ma + mf)
            for which in range(2):
                d = (yy[0:3] if which == 0 else yy[6:9]) - rc
                mass = ma if which == 0 else mf
                de = d[0] * e[0] + d[1] * e[1] + d[2] * e[2]
                gsum += 0.5 * k * mass * (d[0] ** 2 + d[1] ** 2 + d[2] ** 2 - 3.0 * de * de)
            for which in range(2):
                rotation_into(yy, oa if which == 0 else of, R, 0)
                en = ea if which == 0 else ef
                inertia = en[3:12].reshape(3, 3).copy()
                if which == 1:
                    inertia += J * np.outer(ax, ax)
                eb = R.reshape(3, 3).T @ e
                gsum += 0.5 * k * (3.0 * (eb @ (inertia @ eb)) - (inertia[0, 0] + inertia[1, 1] + inertia[2, 2]))
            out[r, 9] = gsum
        s = 0.0
        for c in range(10):
            s += out[r, c]
        out[r, 10] = s
    return out


class EnergyBook:
    """:func:`energy_sample` with the stored terms in compiled code (:func:`_stored_rows`, the payloads'
    energies from the payload kernel's bookkeeping; checked against the numpy :func:`stored_energies`,
    built on the payload Trajectory, in tests/graph/test_coupled_graph.py): what the coupled tether node
    calls once per lock-step."""

    def __init__(self, model) -> None:  # noqa: ANN001 - CoupledModel
        self.model = model
        cf = model.config
        self._p = model.p(np.zeros(4))
        self._work = model.work()
        self._args = (float(cf.line.EA), cf.gravity.mode != "none")

    def stored(self, t: NDArray[np.float64], y: NDArray[np.float64], modes: NDArray[np.float64]) -> NDArray[np.float64]:
        return _stored_rows(np.ascontiguousarray(t, dtype=float), np.ascontiguousarray(y, dtype=float),
                            np.ascontiguousarray(modes, dtype=float), self._p, self._work, *self._args)

    def sample(self, t: float, y: NDArray[np.float64], mode: NDArray[np.float64],
               attach_work: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """(values, rates) of :data:`TERMS` as :func:`energy_sample`."""
        y = np.asarray(y, dtype=float)
        mode = np.asarray(mode, dtype=float)
        yd = self.model.derivative(t, y, mode)
        E = self.stored(np.array([t - _H, t, t + _H]), np.stack([y - _H * yd, y, y + _H * yd]),
                        np.stack([mode, mode, mode]))
        flows = attachment_powers(self.model, np.array([t]), y[None, :], mode[None, :])[0]
        rates = np.concatenate([(E[2] - E[0]) / (2 * _H), yd[14:19], flows])
        return np.concatenate([E[1], y[14:19], np.asarray(attach_work, dtype=float)]), rates
