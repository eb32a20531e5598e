"""Energy bookkeeping of the coupled system with a lumped (or massless, N = 0) tether (no rclpy).

:func:`energy_breakdown` is a pure function of one state: the quantities a node
can publish as an energy topic, and :func:`energy_summary` integrates them into
the run summary. Units J (energies, integrals), frames: translational energies
in the frame N falling with the system mass centre.

Terms, per payload: ``translational`` (1/2 m v^2 of its mass centre; the forward
mass m_f(ell) loses the deployed wire), ``vibrational`` (1/2 qdot^T M qdot +
1/2 q^T K q of the booms), ``rotational`` (the rest of the payload's kinetic
energy: rigid rotation plus the rotation-vibration coupling), for the forward
payload ``spool`` (1/2 J_s (omega.a + sigma)^2). Tether: ``tether_kinetic``
(beads), ``tether_elastic`` (sum EA eps_k^2 s_k / 2). ``gravity`` (tidal potential of
all masses and the payloads' gravity-gradient potential; 0 with gravity off).
Integrals since separation (from the state): ``thrust_work``, ``brake_work``,
``boom_dissipation_aft/forward``, ``tether_damping``, ``insertion_energy`` (the
kinetic energy the bead insertions created, >= 0; see lumped.insert_bead)
and ``deploy_loss`` = -insertion_energy (kept so that total_mechanical + brake +
dissipations + deploy_loss is the conserved sum), ``wire_out`` (translational
energy the forward payload gave to the inserted wire), ``attach_power_aft/forward``
(the integral of F . v at each attachment point), ``spool_pull_work`` (integral
of T_s elldot, the line's power on the rotor).

Gravity, per payload: ``aft/forward_gravity_gradient`` (its gravity-gradient potential V_gg,
the forward one with the spool rotor), ``tidal_work_aft/forward`` (integral of the tidal force on
its mass centre times its velocity), ``gg_time_aft/forward`` (integral of (dk/dt / k) V_gg);
:func:`gravity_work` combines them into the work of gravity on each payload.

Per-body balances (exact in the model, tests/coupled/test_lumped.py), W_g = :func:`gravity_work`:
aft: attach_power_aft + W_g,aft = Delta(aft translational + rotational + vibrational) + boom_dissipation_aft;
forward: attach_power_forward + spool_pull_work + thrust_work + W_g,fwd = Delta(forward + spool) +
boom_dissipation_forward + brake_work + wire_out.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from ..dynamics.integrate import Trajectory
from .kernel import EX, OFF, gravity_k
from .line import chain_forces

__all__ = ["energy_breakdown", "energy_summary", "gravity_work"]


def _payload_terms(model, y: NDArray[np.float64]) -> tuple[float, float, Trajectory]:  # noqa: ANN001
    tr = Trajectory(model, np.zeros(1), y[None, :], np.array([0.0, 0.0, 1.0]))
    c = model.coefficients
    n = model.n
    q, qd = y[7 : 7 + n], y[7 + n : 7 + 2 * n]
    vib = float(0.5 * qd @ c.M @ qd + 0.5 * q @ c.K @ q) if n else 0.0
    return float(tr.energy[0]) - vib, vib, tr


def energy_breakdown(model, t: float, y: NDArray[np.float64]) -> dict[str, float]:  # noqa: ANN001
    """Energy terms (J) of a :class:`~.lumped.LumpedModel` state ``y`` (stored/padded or active) at ``t``
    (s after separation)."""
    c = model.coupled
    y = model.active(np.asarray(y, float))
    ell = float(y[OFF["ell"]])
    n = model.n_active(y)
    ma, mf = c.aft_mass, float(model.forward_mass(n))
    mb = model.bead_mass_value
    out: dict[str, float] = {}
    out["aft_translational"] = 0.5 * ma * float(y[3:6] @ y[3:6])
    out["forward_translational"] = 0.5 * mf * float(y[9:12] @ y[9:12])
    rot, vib, tra = _payload_terms(c.aft, y[c.aft_slice])
    out["aft_rotational"], out["aft_vibrational"] = rot, vib
    rot, vib, trf = _payload_terms(c.forward_body, y[c.forward_slice])
    out["forward_rotational"], out["forward_vibrational"] = rot, vib
    s = c.config.spool
    a = np.asarray(s.axis)
    out["spool"] = 0.5 * s.inertia * float(trf.omega[0] @ a + y[OFF["sigma"]]) ** 2
    ob = model.extra.stop
    X = y[ob: ob + 3 * n].reshape(n, 3)
    V = y[ob + 3 * n: ob + 6 * n].reshape(n, 3)
    out["tether_kinetic"] = 0.5 * mb * float(np.sum(V * V))
    ls = c.line(t, y[: model.n_coupled], np.array([1.0, 0.0, 1.0, 1.0]))
    pa, pf = ls[11:14], ls[14:17]
    z = np.zeros(3)
    Xc = np.ascontiguousarray(X)
    out["tether_elastic"] = float(chain_forces(pf, z, pa, z, Xc, np.zeros_like(Xc), ell - n * model.segment_length, 0.0,
                                               model.segment_length, c.config.line.EA, 0.0, np.empty((n + 2, 3)),
                                               np.empty(n + 1))[2])
    grav = 0.0
    gg = {"aft": 0.0, "forward": 0.0}
    if c.config.gravity.mode != "none":
        k = float(gravity_k(float(t), c.params))
        e = np.asarray(c.config.gravity.vertical)
        pos = [(ma, y[0:3]), (mf, y[6:9])] + [(mb, X[j]) for j in range(n)]
        M = sum(m for m, _ in pos)
        rc = sum(m * r for m, r in pos) / M
        for m, r in pos:
            d = r - rc
            grav += 0.5 * k * m * (d @ d - 3.0 * (d @ e) ** 2)
        for name, tr in (("aft", tra), ("forward", trf)):
            eb = tr.rotation[0].T @ e
            I = tr.inertia[0]
            if name == "forward":  # the spool rotor, carried outside forward_body's inertia
                I = I + s.inertia * np.outer(a, a)
            gg[name] = 0.5 * k * (3.0 * eb @ I @ eb - np.trace(I))
            grav += gg[name]
    out["gravity"] = float(grav)
    o = model.extra.start
    out.update(thrust_work=float(y[14]), brake_work=float(y[15]), boom_dissipation_aft=float(y[16]),
               boom_dissipation_forward=float(y[17]), tether_damping=float(y[18]),
               attach_power_aft=float(y[o]), attach_power_forward=float(y[o + 1]), spool_pull_work=float(y[o + 2]),
               insertion_energy=float(y[o + EX["E_insert"]]), deploy_loss=-float(y[o + EX["E_insert"]]),
               wire_out=float(y[o + EX["W_wire"]]),
               aft_gravity_gradient=float(gg["aft"]), forward_gravity_gradient=float(gg["forward"]),
               tidal_work_aft=float(y[o + EX["tidal_aft"]]), tidal_work_forward=float(y[o + EX["tidal_forward"]]),
               gg_time_aft=float(y[o + EX["gg_time_aft"]]), gg_time_forward=float(y[o + EX["gg_time_forward"]]))
    out["total_mechanical"] = sum(out[k] for k in ("aft_translational", "forward_translational", "aft_rotational",
                                                    "aft_vibrational", "forward_rotational", "forward_vibrational",
                                                    "spool", "tether_kinetic", "tether_elastic", "gravity"))
    return out


def energy_summary(tr) -> dict[str, float]:  # noqa: ANN001
    """Energy bookkeeping of a :class:`~.lumped.LumpedTrajectory` for the run summary: the terms at the
    start and the end, the integrals at the end, and each body's balance residual (J)."""
    e = tr.energy_terms
    out: dict[str, float] = {}
    for k, v in e.items():
        out[f"{k}_start_J"] = float(v[0])
        out[f"{k}_end_J"] = float(v[-1])
    aft = e["aft_translational"] + e["aft_rotational"] + e["aft_vibrational"]
    fwd = e["forward_translational"] + e["forward_rotational"] + e["forward_vibrational"] + e["spool"]
    ga, gf = gravity_work(e)
    out["gravity_work_aft_J"], out["gravity_work_forward_J"] = float(ga[-1]), float(gf[-1])
    out["aft_balance_residual_J"] = float(e["attach_power_aft"][-1] + ga[-1] - (aft[-1] - aft[0])
                                          - e["boom_dissipation_aft"][-1])
    out["forward_balance_residual_J"] = float(
        e["attach_power_forward"][-1] + e["spool_pull_work"][-1] + e["thrust_work"][-1] + gf[-1] - (fwd[-1] - fwd[0])
        - e["boom_dissipation_forward"][-1] - e["brake_work"][-1] - e["wire_out"][-1])
    return out


def gravity_work(e: dict[str, NDArray[np.float64]]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Work of gravity on each payload since the first sample (J; aft, forward) from :attr:`energy_terms`
    columns: tidal force on its mass centre plus gravity-gradient work on its rotation and booms,
    W = W_tid + G - (V_gg - V_gg[0]) (see :mod:`.lumped`)."""
    out = []
    for b in ("aft", "forward"):
        V = e[f"{b}_gravity_gradient"]
        out.append(e[f"tidal_work_{b}"] + e[f"gg_time_{b}"] - (V - V[0]))
    return out[0], out[1]
