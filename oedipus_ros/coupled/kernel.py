"""The coupled two-body system, composed: two payload kernels + translation and gravity + spool + a line.

Frames and state (SI units, radians). N is the non-rotating frame falling with the system mass
centre (inertial Z along the magnetic field, as in the single-payload model); each payload has
its body frame B (origin at its mass centre, z the spin axis). The state vector ``y`` is

    y = [r_a (3), v_a (3), r_f (3), v_f (3),     mass-centre positions / velocities in N, m, m/s
         ell, sigma,                             deployed unstretched length (m), spool rate
                                                 relative to the forward body about its axis (rad/s)
         W_thrust, W_brake, D_aft, D_fwd, D_line,  running energy integrals (J), see below
         y_aft (7 + 2 n_a), y_fwd (7 + 2 n_f),   each payload's [quat, omega, q, qdot]
         q_line (m)]                             the Zener law's dashpot strains (none for Kelvin-Voigt)

followed, with the beaded line, by its own block (:mod:`.lumped`). The pieces, each written once:

- the payloads: :func:`oedipus_ros.dynamics.kernel.payload_rhs`, with the line force at the
  attachment point rho as their effector (torque rho x (R^T F), and the gravity gradient);
- the line: :mod:`.line` (massless elastic, or beaded), giving the force on each attachment point
  (+T u on the forward payload, -T u on the aft one for the massless line) and the pull T_s on the
  spool;
- the spool (on the forward payload, axis a in its body frame): elldot = r(ell) sigma; its axial
  inertia J_s is a rotor inside the forward payload (the forward coefficients carry I0 - J_s a a^T,
  the rotor momentum J_s (omega . a + sigma) enters h), and with Q = r T_s - brake the spool
  equation is J_s (omega_dot . a + sigma_dot) = Q and the body receives -Q a (the reaction).
  Brake: torque -s tau_b with s = sign(sigma) while slipping; stuck (sigma = 0) it holds with
  whatever torque H = J_s omega_dot . a - r T_s keeps sigma_dot = 0, until |H| reaches tau_b
  (events). J_s = 0 is the massless-spool limit: the brake sets the spool pull T_s = tau_b / r and
  ell follows from that algebraic condition (line damping must then be 0);
- translation and gravity: k = mu_E / R(t)^3, R(t) = R_apo - g_apo (t - t_apo)^2 / 2 (ballistic
  arc, g_apo = mu_E / R_apo^2) or R fixed; local vertical e (unit, N). Tidal acceleration
  -k (r - 3 (r.e) e) on each mass, r measured from the system mass centre (so the tidal forces sum
  to zero and the frame origin need not stay on it); thrust F_th along a forward-body direction
  through its mass centre while on.

Energy integrals: W_thrust' = F_th . v_f, W_brake' = tau_b |sigma| while slipping with the brake
on, D_aft' / D_fwd' = qdot^T D qdot, D_line' = the line's damping power.

Parameters ``p`` (:func:`parameters`): the model's constants (:data:`P`), its mode (:data:`MODE`:
taut, thrust on, spool +1/-1 slipping or 0 stuck, brake on), the thrust shut-off rate, the beaded
line's constants (:data:`BEADED`), the shut-off's signal (:data:`SHUTOFF_SIGNAL`), the line's law (:data:`LAW_P`), then both payload blocks. The
right-hand side leaves in its work what the events need (:data:`W_GATE`, :data:`W_HOLD`): the strain
gate (EA eps, or the Zener law's would-be tension) and the brake's holding torque.
"""

from __future__ import annotations

import math

import numpy as np

from ..dynamics.kernel import (IN_E_B, IN_GG, IN_H_ROTOR, IN_TORQUE, boom_dissipation, payload_energy, payload_rhs,
                               rotation_into)
from ..dynamics.kernel import work_size as payload_work_size
from ..stepping.jit import njit, purge_stale_cache
from .line import (LINE_SIZE, chain_forces, chain_jac_size, chain_linearise, chain_solve, massless_line, spool_radius,
                   spool_radius_slope)
from .line_law import LAW, LAW_SIZE

# numba keys this module's cache on its own file; its functions call into the payload kernel and the
# line kernels: drop the cache when one of those changed.
purge_stale_cache(__file__, ("oedipus_ros.dynamics.kernel", "oedipus_ros.coupled.line", "oedipus_ros.coupled.line_law"))

#: Offsets into the parameter vector ``p``: the constants.
P = dict(m_a=0, m_f=1, rho_a=2, rho_f=5, EA=8, c=9, J=10, axis=11, r_core=14, width=15, d_wire=16,
         L_total=17, brake=18, thrust=19, thrust_dir=20, mu=23, R_apo=24, t_apo=25, gravity=26,
         vertical=27, fixed_radius=30)
N_PARAMS = 31
#: The mode (4 entries: taut, thrust, spool, brake), the thrust shut-off rate (rad/s).
MODE, SHUTOFF = 31, 35
#: The beaded line's constants: wire density (kg/m), segment length h (m), forward mass with no
#: beads (kg), uniform field (3, m/s^2).
BEADED = 36
_BLOCK_AFT, _BLOCK_FWD = 42, 43
#: What the thrust's shut-off watches (:data:`SHUTOFF_SIGNALS`: 0 the spool's own rate, 1 the separation rate).
SHUTOFF_SIGNAL = 44
#: The line's constitutive law (:data:`.line_law.LAW`, :data:`.line_law.LAW_SIZE` floats).
LAW_P = 45
HEADER = LAW_P + LAW_SIZE
_ARMS = LAW_P + LAW["arms"]
#: State offsets.
OFF = dict(r_a=0, v_a=3, r_f=6, v_f=9, ell=12, sigma=13, W_thrust=14, W_brake=15, D_aft=16, D_fwd=17,
           D_line=18, aft=19)
# The Zener arms' dashpot strains of the massless line (the beaded line's spool-end segment) follow the
# forward payload: y[of + 7 + 2 n_f:] (m = p[LAW_P + arms] of them; none for Kelvin-Voigt).
#: The brake's stick/slip hysteresis, relative to its torque tau_b. A spool stop sticks if the holding torque
#: |H| <= tau_b (1 + STICK_MARGIN); a stuck spool slips when |H| rises to tau_b (1 + SLIP_MARGIN). Both margins
#: are far above the holding torque's rounding (~1e-13 relative: a line without a rate term lets the spool creep
#: to rest with |H| = tau_b to rounding) and far below any physical slip margin. The gap between them keeps the
#: slip watch of a fresh stick strictly positive (>= 1e-9 tau_b), so a later rise of |H| is always found, and a
#: slip starts with a net torque of definite sign (2e-9 tau_b), so it leaves rate 0 in the slip's direction:
#: with one threshold, a decision at |H| = tau_b to rounding flipped stop and slip at one instant (Zeno).
STICK_MARGIN, SLIP_MARGIN = 1e-9, 2e-9
#: A slipping spool stops when its rate passes zero by this much (rad/s) toward the other direction. A slip that
#: starts from rest with the line's pull a rounding above the brake's can dip below zero by rounding before it
#: turns (a short spool-end segment makes the line's damping on the spool rate stiff: -6.6e-15 rad/s measured
#: at 1e-6 s on a Zener case whose pull was 2e-9 above the brake), and a stop found there looped with the slip at
#: one instant. 1e-9 rad/s pays out 3e-11 m/s; a real stop is found within ~1e-10 s of the zero.
SPOOL_STOP_RATE = 1e-9
#: The thrust shut-off's signals, by their index in p[SHUTOFF_SIGNAL] (:class:`.config.ThrustConfig`).
SHUTOFF_SIGNALS = ("spool_rate", "separation_rate")
#: Event functions (index -> kind), in the order of :func:`massless_events`; index 0 is "taut" or
#: "slack" by the mode.
EVENT_KINDS = ("taut_slack", "thrust_off", "spool_stop", "spool_slip", "spool_empty")

# Work: the line state, both rotation matrices, the event values, forces, then the payloads' blocks.
W_LINE = 0
_W_RA = W_LINE + LINE_SIZE
_W_RF = _W_RA + 9
W_GATE = _W_RF + 9
W_HOLD = W_GATE + 1
_W_FA = W_HOLD + 1
_W_FF, _W_FTH, _W_RC, _W_TA, _W_TF = _W_FA + 3, _W_FA + 6, _W_FA + 9, _W_FA + 12, _W_FA + 15
_W_FIXED = _W_FA + 18


@njit(cache=True)
def work_size(na: int, nf: int) -> int:
    """Floats of work the composed system needs (payloads of na and nf modal coordinates)."""
    return _W_FIXED + 7 + 2 * nf + payload_work_size(na) + payload_work_size(nf)


#: The beaded line's block after the coupled state: integrals and bookkeeping (:data:`EX`), then the
#: beads present (n of them): positions X_1 .. X_n (3 n, m) and velocities V_1 .. V_n (3 n, m/s) in N, then
#: (Zener law) the dashpot strains of segments 2 .. n+1 (m per segment; segment k + 1 joins bead k to the next
#: node), segment 1's being the coupled state's.
N_EXTRA = 13
EX = dict(attach_aft=0, attach_forward=1, spool_pull=2, E_insert=3, W_wire=4, H_insert=5, n=8, tidal_aft=9,
          tidal_forward=10, gg_time_aft=11, gg_time_forward=12)


@njit(cache=True)
def beaded_work_size(na: int, nf: int, n: int) -> int:
    """Floats of work of the composed system with ``n`` beads: the massless one's, then the chain's
    node forces (3 (n + 2)), segment tensions (n + 1), spool pull, attachment points (12), and the
    payloads' energy scratch (2 x 15)."""
    return work_size(na, nf) + 3 * (n + 2) + (n + 1) + 1 + 12 + 30


@njit(cache=True)
def gravity_k(t: float, p) -> float:  # noqa: ANN001
    """mu_E / R^3 (1/s^2) at time t after separation; 0 with gravity off."""
    mode = p[26]
    if mode == 0.0:
        return 0.0
    R = p[24]
    if mode == 1.0:
        g = p[23] / (R * R)
        dt = t - p[25]
        R = R - 0.5 * g * dt * dt
    return p[23] / (R * R * R)


@njit(cache=True)
def gravity_kdot(t: float, p) -> float:  # noqa: ANN001
    """d k / d t (1/s^3) of :func:`gravity_k` (0 unless gravity.mode is 'arc')."""
    if p[26] != 1.0:
        return 0.0
    R0 = p[24]
    g = p[23] / (R0 * R0)
    dt = t - p[25]
    R = R0 - 0.5 * g * dt * dt
    return 3.0 * p[23] * g * dt / (R * R * R * R)


@njit(cache=True)
def attached_force(R, oR, p, orho, F, oF, k, work, ow) -> None:  # noqa: ANN001
    """The effector of a force F[oF:oF+3] (N, inertial) at the attachment point rho = p[orho:orho+3]
    (body): the payload kernel's inputs (work[ow:]) torque rho x (R^T F), no rotor, the gravity
    gradient k with the local vertical e_b = R^T e (R = R[oR:oR+9], body -> inertial)."""
    f0 = R[oR] * F[oF] + R[oR + 3] * F[oF + 1] + R[oR + 6] * F[oF + 2]
    f1 = R[oR + 1] * F[oF] + R[oR + 4] * F[oF + 1] + R[oR + 7] * F[oF + 2]
    f2 = R[oR + 2] * F[oF] + R[oR + 5] * F[oF + 1] + R[oR + 8] * F[oF + 2]
    r0, r1, r2 = p[orho], p[orho + 1], p[orho + 2]
    work[ow + IN_TORQUE] = r1 * f2 - r2 * f1
    work[ow + IN_TORQUE + 1] = r2 * f0 - r0 * f2
    work[ow + IN_TORQUE + 2] = r0 * f1 - r1 * f0
    for i in range(3):
        work[ow + IN_E_B + i] = R[oR + i] * p[27] + R[oR + 3 + i] * p[28] + R[oR + 6 + i] * p[29]
        work[ow + IN_H_ROTOR + i] = 0.0
    work[ow + IN_GG] = k


@njit(cache=True)
def _spool_rotor(y, of, p, opf, work, owf, wdyf, dy, pull) -> float:  # noqa: ANN001
    """The forward payload with the spool rotor (J_s > 0), its inputs already set by
    :func:`attached_force`: dy[of:] and dy[13] (sigma_dot); returns the holding torque H (N m, 0 unless
    stuck). Slipping (mode spool = +/-1): the spool equation with Q = pull - brake; stuck (0): the
    rotor turns with the body and H solves the rigid-lock constraint (two body solves, linear in the
    rotor reaction; the second into work[wdyf:])."""
    J = p[10]
    a0, a1, a2 = p[11], p[12], p[13]
    w0, w1, w2 = y[of + 4], y[of + 5], y[of + 6]
    wa = w0 * a0 + w1 * a1 + w2 * a2
    k = work[owf + IN_GG]
    if k != 0.0:
        e0, e1, e2 = work[owf + IN_E_B], work[owf + IN_E_B + 1], work[owf + IN_E_B + 2]
        ae = a0 * e0 + a1 * e1 + a2 * e2
        work[owf + IN_TORQUE] += 3.0 * k * J * ae * (e1 * a2 - e2 * a1)
        work[owf + IN_TORQUE + 1] += 3.0 * k * J * ae * (e2 * a0 - e0 * a2)
        work[owf + IN_TORQUE + 2] += 3.0 * k * J * ae * (e0 * a1 - e1 * a0)
    spool = p[MODE + 2]
    brake = spool * p[18] if (p[MODE + 3] != 0.0 and spool != 0.0) else 0.0
    nf = int(p[opf])
    m = 7 + 2 * nf
    if spool != 0.0:
        Q = pull - brake
        work[owf + IN_H_ROTOR] = J * (wa + y[13]) * a0
        work[owf + IN_H_ROTOR + 1] = J * (wa + y[13]) * a1
        work[owf + IN_H_ROTOR + 2] = J * (wa + y[13]) * a2
        work[owf + IN_TORQUE] -= Q * a0
        work[owf + IN_TORQUE + 1] -= Q * a1
        work[owf + IN_TORQUE + 2] -= Q * a2
        payload_rhs(y, of, p, opf, work, owf, dy, of)
        dy[13] = Q / J - (dy[of + 4] * a0 + dy[of + 5] * a1 + dy[of + 6] * a2)
        return 0.0
    work[owf + IN_H_ROTOR] = J * wa * a0
    work[owf + IN_H_ROTOR + 1] = J * wa * a1
    work[owf + IN_H_ROTOR + 2] = J * wa * a2
    t0, t1, t2 = work[owf + IN_TORQUE], work[owf + IN_TORQUE + 1], work[owf + IN_TORQUE + 2]
    payload_rhs(y, of, p, opf, work, owf, dy, of)
    work[owf + IN_TORQUE], work[owf + IN_TORQUE + 1], work[owf + IN_TORQUE + 2] = t0 + a0, t1 + a1, t2 + a2
    payload_rhs(y, of, p, opf, work, owf, work, wdyf)
    b0 = dy[of + 4] * a0 + dy[of + 5] * a1 + dy[of + 6] * a2
    b = ((work[wdyf + 4] - dy[of + 4]) * a0 + (work[wdyf + 5] - dy[of + 5]) * a1
         + (work[wdyf + 6] - dy[of + 6]) * a2)
    Q = J * b0 / (1.0 + J * b)
    for i in range(4, m):
        dy[of + i] = dy[of + i] - Q * (work[wdyf + i] - dy[of + i])
    dy[13] = 0.0
    return Q - pull


@njit(cache=True)
def translation(y, p, work, dy, mf, rc, k) -> None:  # noqa: ANN001
    """Both mass centres: dy[0:12] from the line forces work[_W_FA:], work[_W_FF:] (N, inertial), the
    thrust along the forward body's direction (rotation work[_W_RF:]; written to work[_W_FTH:]) and
    the tidal acceleration -k (r - 3 (r.e) e) about the system mass centre work[rc:] (written to
    work[_W_TA:], work[_W_TF:]); mf: the forward payload's translational mass (kg), k = mu / R^3."""
    ma = p[0]
    for i in range(3):
        work[_W_FTH + i] = 0.0
    if p[MODE + 1] != 0.0:
        for i in range(3):
            work[_W_FTH + i] = p[19] * (work[_W_RF + 3 * i] * p[20] + work[_W_RF + 3 * i + 1] * p[21]
                                        + work[_W_RF + 3 * i + 2] * p[22])
    e0, e1, e2 = p[27], p[28], p[29]
    sa = 3.0 * ((y[0] - work[rc]) * e0 + (y[1] - work[rc + 1]) * e1 + (y[2] - work[rc + 2]) * e2)
    sf = 3.0 * ((y[6] - work[rc]) * e0 + (y[7] - work[rc + 1]) * e1 + (y[8] - work[rc + 2]) * e2)
    for i in range(3):
        work[_W_TA + i] = -k * ((y[i] - work[rc + i]) - sa * p[27 + i])
        work[_W_TF + i] = -k * ((y[6 + i] - work[rc + i]) - sf * p[27 + i])
        dy[i] = y[3 + i]
        dy[3 + i] = work[_W_FA + i] / ma + work[_W_TA + i]
        dy[6 + i] = y[9 + i]
        dy[9 + i] = (work[_W_FF + i] + work[_W_FTH + i]) / mf + work[_W_TF + i]


@njit(cache=True)
def bodies(t, y, p, work, dy, mf, rc, oa, of, elld, r, Ts) -> float:  # noqa: ANN001
    """Everything but the line: both mass centres (thrust, tidal acceleration about ``rc`` (work
    offset of the system mass centre), the line forces work[_W_FA:], work[_W_FF:]), the deployed
    length (dy[12] = elld), both payloads (the line forces at their attachments, gravity gradient,
    the spool rotor) and the integrals dy[14:18]. mf: the forward payload's translational mass (kg);
    r: the spool radius (m); Ts: the line's pull on the spool (N). Returns the holding torque H."""
    opa, opf = int(p[_BLOCK_AFT]), int(p[_BLOCK_FWD])
    na, nf = int(p[opa]), int(p[opf])
    owa = _W_FIXED + 7 + 2 * nf
    owf = owa + payload_work_size(na)
    k = gravity_k(t, p)
    translation(y, p, work, dy, mf, rc, k)
    dy[12] = elld
    attached_force(work, _W_RA, p, 2, work, _W_FA, k, work, owa)
    payload_rhs(y, oa, p, opa, work, owa, dy, oa)
    attached_force(work, _W_RF, p, 5, work, _W_FF, k, work, owf)
    H = 0.0
    if p[10] > 0.0:
        H = _spool_rotor(y, of, p, opf, work, owf, _W_FIXED, dy, r * Ts)
    else:
        payload_rhs(y, of, p, opf, work, owf, dy, of)
        dy[13] = 0.0
    dy[14] = work[_W_FTH] * y[9] + work[_W_FTH + 1] * y[10] + work[_W_FTH + 2] * y[11]
    if p[MODE + 3] != 0.0 and p[MODE + 2] != 0.0:
        dy[15] = p[18] * abs(y[13]) if p[10] > 0.0 else p[18] * abs(elld) / r
    else:
        dy[15] = 0.0
    dy[16] = boom_dissipation(y, oa, p, opa)
    dy[17] = boom_dissipation(y, of, p, opf)
    return H


@njit(cache=True)
def _rotations(y, p, work):  # noqa: ANN001, ANN202 - (oa, of)
    na = int(p[int(p[_BLOCK_AFT])])
    oa, of = 19, 26 + 2 * na
    rotation_into(y, oa, work, _W_RA)
    rotation_into(y, of, work, _W_RF)
    return oa, of


@njit(cache=True)
def _massless_line_forces(y, p, work, oa, of) -> int:  # noqa: ANN001
    """The massless line in the mode p[MODE:] (rotations already in work), its end forces on the
    two payloads (N, inertial) and the centre of mass (m, inertial), in work; returns the offset
    of the line law's own state (the Zener arms) in y."""
    taut = p[MODE] != 0.0
    oq = of + 7 + 2 * int(p[int(p[_BLOCK_FWD])])
    massless_line(y, p, taut, p[MODE + 2] != 0.0, p[MODE + 3] != 0.0, work, _W_RA, _W_RF, oa, of, work, W_LINE,
                  oq, LAW_P)
    T = work[W_LINE + 4]
    for i in range(3):
        work[_W_FA + i] = -T * work[W_LINE + 8 + i]
        work[_W_FF + i] = T * work[W_LINE + 8 + i]
    M = p[0] + p[1]
    for i in range(3):
        work[_W_RC + i] = (p[0] * y[i] + p[1] * y[6 + i]) / M
    return oq


@njit(cache=True)
def massless_rhs(t, y, p, work, dy) -> None:  # noqa: ANN001
    """dy/dt of the coupled system with the massless line, in the mode p[MODE:]."""
    oa, of = _rotations(y, p, work)
    oq = _massless_line_forces(y, p, work, oa, of)
    H = bodies(t, y, p, work, dy, p[1], _W_RC, oa, of, work[W_LINE + 6], work[W_LINE + 7], work[W_LINE + 5])
    dy[18] = work[W_LINE + 19]
    for i in range(int(p[_ARMS])):
        dy[oq + i] = work[W_LINE + 20 + i]
    work[W_GATE] = work[W_LINE + 17]
    work[W_HOLD] = H


@njit(cache=True)
def separation_rate(y, p) -> float:  # noqa: ANN001
    """The spool rate (rad/s) of a steady payout at the mass centres' separation speed: d|r_f - r_a|/dt divided by
    the winding radius at the deployed length. A spool that the line snatches and lets overrun turns in steps
    about this rate; it is the mean the spool's own rate keeps over those cycles (the line neither gathers
    slack nor stretches without bound), and it is smooth where the spool's rate is not."""
    d0, d1, d2 = y[6] - y[0], y[7] - y[1], y[8] - y[2]
    dist = math.sqrt(d0 * d0 + d1 * d1 + d2 * d2)
    if dist == 0.0:
        return 0.0
    return (d0 * (y[9] - y[3]) + d1 * (y[10] - y[4]) + d2 * (y[11] - y[5])) / dist / spool_radius(y[12], p)


@njit(cache=True)
def massless_events(t, y, p, work, g) -> None:  # noqa: ANN001
    """The event functions at (t, y), on the work of the right-hand side there: [strain gate EA eps,
    shut-off signal - shut-off rate, spool rate (+ s SPOOL_STOP_RATE slipping in direction s), brake capacity at slip -
    |holding torque|, deployed length - wire].
    The shut-off signal is the spool rate, or the separation rate (:func:`separation_rate`)."""
    g[0] = work[W_GATE]
    g[1] = (y[13] if p[SHUTOFF_SIGNAL] == 0.0 else separation_rate(y, p)) - p[SHUTOFF]
    g[2] = y[13] + p[MODE + 2] * SPOOL_STOP_RATE
    g[3] = p[18] * (1.0 + SLIP_MARGIN) - abs(work[W_HOLD])
    g[4] = y[12] - p[17]


@njit(cache=True)
def attachment_points(y, p, work, oa, of, out, o) -> None:  # noqa: ANN001
    """out[o:o+12] = p_a, p_f, v(p_a), v(p_f): the attachment points and their velocities in N (m, m/s),
    from the rotation matrices already in work."""
    for which in range(2):
        oR = _W_RA if which == 0 else _W_RF
        ob = oa if which == 0 else of
        orho = 2 if which == 0 else 5
        oc = 0 if which == 0 else 6
        r0, r1, r2 = p[orho], p[orho + 1], p[orho + 2]
        w0, w1, w2 = y[ob + 4], y[ob + 5], y[ob + 6]
        c0, c1, c2 = w1 * r2 - w2 * r1, w2 * r0 - w0 * r2, w0 * r1 - w1 * r0
        for i in range(3):
            R0, R1, R2 = work[oR + 3 * i], work[oR + 3 * i + 1], work[oR + 3 * i + 2]
            out[o + 3 * which + i] = y[oc + i] + (R0 * r0 + R1 * r1 + R2 * r2)
            out[o + 6 + 3 * which + i] = y[oc + 3 + i] + (R0 * c0 + R1 * c1 + R2 * c2)


@njit(cache=True)
def _gg_shape(en, e0, e1, e2) -> float:  # noqa: ANN001
    """3 e^T I e - tr I of the inertia en[3:12] (kg m^2)."""
    s = -(en[3] + en[7] + en[11])
    for a in range(3):
        ea = e0 if a == 0 else (e1 if a == 1 else e2)
        for b in range(3):
            eb = e0 if b == 0 else (e1 if b == 1 else e2)
            s += 3.0 * ea * en[3 + 3 * a + b] * eb
    return s



@njit(cache=True)
def beaded_rhs(t, y, p, work, dy) -> None:  # noqa: ANN001
    """dy/dt of the coupled system with the beaded line (:mod:`.lumped`), in the mode p[MODE:] (its taut
    entry unused: each segment is tension-only); the number of beads is read from len(y)."""
    oa, of = _rotations(y, p, work)
    opa, opf = int(p[_BLOCK_AFT]), int(p[_BLOCK_FWD])
    na, nf = int(p[opa]), int(p[opf])
    m = int(p[_ARMS])
    oq = of + 7 + 2 * nf
    oe = oq + m
    ob = oe + N_EXTRA
    n = (y.shape[0] - ob) // (6 + m)
    rho, h, mf0 = p[BEADED], p[BEADED + 1], p[BEADED + 2]
    wF = work_size(na, nf)
    wT = wF + 3 * (n + 2)
    wTs = wT + n + 1
    wP = wTs + 1
    wE = wP + 12
    attachment_points(y, p, work, oa, of, work, wP)
    ell = y[12]
    r = spool_radius(ell, p)
    elld = r * y[13]
    X = y[ob: ob + 3 * n].reshape(n, 3)
    V = y[ob + 3 * n: ob + 6 * n].reshape(n, 3)
    F = work[wF: wF + 3 * (n + 2)].reshape(n + 2, 3)
    Ts, Dl, _V = chain_forces(work[wP + 3: wP + 6], work[wP + 9: wP + 12], work[wP: wP + 3], work[wP + 6: wP + 9],
                              X, V, ell - n * h, elld, h, p[8], p[9], p, LAW_P, y, oq, ob + 6 * n, dy, oq,
                              ob + 6 * n, F, work[wT: wT + n + 1])
    work[wTs] = Ts
    for i in range(3):
        work[_W_FF + i] = F[0, i]
        work[_W_FA + i] = F[n + 1, i]
    ma = p[0]
    mf = mf0 - n * rho * h
    mb = rho * h
    M = ma + mf + n * mb
    for i in range(3):
        s = ma * y[i] + mf * y[6 + i]
        for j in range(n):
            s += mb * X[j, i]
        work[_W_RC + i] = s / M
    H = bodies(t, y, p, work, dy, mf, _W_RC, oa, of, elld, r, Ts)
    dy[18] = Dl
    k = gravity_k(t, p)
    e0, e1, e2 = p[27], p[28], p[29]
    for j in range(n):
        d0, d1, d2 = X[j, 0] - work[_W_RC], X[j, 1] - work[_W_RC + 1], X[j, 2] - work[_W_RC + 2]
        sb = 3.0 * (d0 * e0 + d1 * e1 + d2 * e2)
        for i in range(3):
            di = d0 if i == 0 else (d1 if i == 1 else d2)
            dy[ob + 3 * j + i] = V[j, i]
            dy[ob + 3 * n + 3 * j + i] = F[j + 1, i] / mb + -k * (di - sb * p[27 + i]) + p[BEADED + 3 + i]
    for i in range(N_EXTRA):
        dy[oe + i] = 0.0
    pa_v, pf_v = wP + 6, wP + 9
    dy[oe] = work[_W_FA] * work[pa_v] + work[_W_FA + 1] * work[pa_v + 1] + work[_W_FA + 2] * work[pa_v + 2]
    dy[oe + 1] = work[_W_FF] * work[pf_v] + work[_W_FF + 1] * work[pf_v + 1] + work[_W_FF + 2] * work[pf_v + 2]
    dy[oe + 2] = Ts * elld
    for i in range(3):  # the tidal force's power on each mass centre: m a_tidal . v
        dy[oe + 9] += ma * work[_W_TA + i] * y[3 + i]
        dy[oe + 10] += mf * work[_W_TF + i] * y[9 + i]
    kd = gravity_kdot(t, p)
    if kd != 0.0:
        owa = _W_FIXED + 7 + 2 * nf
        owf = owa + payload_work_size(na)
        payload_energy(y, oa, p, opa, work[wE: wE + 15])
        dy[oe + 11] = 0.5 * kd * _gg_shape(work[wE: wE + 15], work[owa + IN_E_B], work[owa + IN_E_B + 1],
                                           work[owa + IN_E_B + 2])
        payload_energy(y, of, p, opf, work[wE + 15: wE + 30])
        ef0, ef1, ef2 = work[owf + IN_E_B], work[owf + IN_E_B + 1], work[owf + IN_E_B + 2]
        ae = p[11] * ef0 + p[12] * ef1 + p[13] * ef2
        dy[oe + 12] = 0.5 * kd * (_gg_shape(work[wE + 15: wE + 30], ef0, ef1, ef2) + p[10] * (3.0 * ae * ae - 1.0))
    work[W_HOLD] = H


@njit(cache=True)
def beaded_events(t, y, p, work, g) -> None:  # noqa: ANN001
    """The beaded system's event functions: the massless ones (the strain gate unused: 0), and the
    deployed length reaching the next bead insertion ((n + 2) h) and falling to a removal ((n + 1/2) h)."""
    massless_events(t, y, p, work, g)
    g[0] = 0.0
    opf = int(p[_BLOCK_FWD])
    m = int(p[_ARMS])
    oe = 26 + 2 * int(p[int(p[_BLOCK_AFT])]) + 7 + 2 * int(p[opf]) + m
    n = (y.shape[0] - oe - N_EXTRA) // (6 + m)
    h = p[BEADED + 1]
    g[5] = y[12] - (n + 2) * h
    g[6] = y[12] - (n + 0.5) * h


@njit(cache=True)
def line_state(y, p, work, out) -> None:  # noqa: ANN001
    """The massless line's state (:data:`.line.LINE`, LINE_SIZE floats) at y in the mode p[MODE:] into ``out``."""
    oa, of = _rotations(y, p, work)
    oq = of + 7 + 2 * int(p[int(p[_BLOCK_FWD])])
    massless_line(y, p, p[MODE] != 0.0, p[MODE + 2] != 0.0, p[MODE + 3] != 0.0, work, _W_RA, _W_RF, oa, of, out, 0,
                  oq, LAW_P)



@njit(cache=True)
def line_rows(y, modes, p, work, out) -> None:  # noqa: ANN001
    """:func:`line_state` of every row of y (n, N) in the mode of the same row of modes (n, 4): out (n, LINE_SIZE)."""
    q = p.copy()
    for r in range(y.shape[0]):
        for i in range(4):
            q[MODE + i] = modes[r, i]
        line_state(y[r], q, work, out[r])


@njit(cache=True)
def point_mass_rhs(t, y, p, work, dy) -> None:  # noqa: ANN001
    """dy/dt of translation + massless line + spool alone, the payloads as point masses (no attitude
    dynamics), in the mode p[MODE:]: the state is the coupled one, its payload blocks held (dy = 0;
    their rates must be 0), both rotations the identity, so each attachment sits at its body-frame
    offset in N (the lever arms of the line). The spool turns on a body that does not rotate:
    J sigma_dot = r T_s - brake while slipping; stuck, the brake holds -r T_s (returned in
    work[W_HOLD] for the events). Thrust along its body direction in N, tidal force, line damping
    and brake work as in :func:`massless_rhs`; no boom dissipation. The calibration's cheap model
    (:mod:`.point_mass`)."""
    for i in range(9):
        one = 1.0 if i % 4 == 0 else 0.0
        work[_W_RA + i] = one
        work[_W_RF + i] = one
    na = int(p[int(p[_BLOCK_AFT])])
    oa, of = 19, 26 + 2 * na
    oq = _massless_line_forces(y, p, work, oa, of)
    translation(y, p, work, dy, p[1], _W_RC, gravity_k(t, p))
    elld = work[W_LINE + 6]
    dy[12] = elld
    for i in range(19, y.shape[0]):
        dy[i] = 0.0
    pull = work[W_LINE + 7] * work[W_LINE + 5]
    spool = p[MODE + 2]
    braking = p[MODE + 3] != 0.0 and spool != 0.0
    H = 0.0
    dy[13] = 0.0
    if p[10] > 0.0:
        if spool != 0.0:
            dy[13] = (pull - (spool * p[18] if braking else 0.0)) / p[10]
        else:
            H = -pull
    dy[14] = work[_W_FTH] * y[9] + work[_W_FTH + 1] * y[10] + work[_W_FTH + 2] * y[11]
    if braking:
        dy[15] = p[18] * abs(y[13]) if p[10] > 0.0 else p[18] * abs(elld) / work[W_LINE + 7]
    else:
        dy[15] = 0.0
    dy[16] = 0.0
    dy[17] = 0.0
    dy[18] = work[W_LINE + 19]  # the line law's dissipation rate, as in massless_rhs
    for i in range(int(p[_ARMS])):  # the Zener arms' strains evolve as on the full model
        dy[oq + i] = work[W_LINE + 20 + i]
    work[W_GATE] = work[W_LINE + 17]
    work[W_HOLD] = H


# -- the beaded system's stiff part, for the IMEX method -------------------------------------------------------------
# Its linearisation array: the chain's (:func:`.line.chain_linearise`), then the explicit states the stiff part
# responds to: the coupled state's first entries at the linearisation point (y_n up to the forward payload's rates),
# a scratch copy for a stage's, room for the two rotation matrices at their work offsets, the attachment points and
# their velocities at y_n and at the stage (12 each), and the spool radius at y_n.


@njit(cache=True)
def _explicit_size(p) -> int:  # noqa: ANN001 - the coupled state's entries up to the forward payload's rates
    na, nf = int(p[int(p[_BLOCK_AFT])]), int(p[int(p[_BLOCK_FWD])])
    return 26 + 2 * na + 7


@njit(cache=True)
def beaded_jac_size(p, n: int) -> int:  # noqa: ANN001
    """Floats of the beaded system's linearisation with ``n`` beads (parameters ``p``)."""
    return chain_jac_size(n) + 2 * _explicit_size(p) + _W_RF + 9 + 24 + 2


@njit(cache=True)
def beaded_linearise(t, y, p, work, jac) -> None:  # noqa: ANN001
    """The stiff part of the beaded system at (t, y), on the work :func:`beaded_rhs` left there (the segment
    tensions, the attachment points): the chain's axial forces on the beads and its arms
    (:func:`.line.chain_linearise`), driven by the payloads' attachment points and the pay-out, which stay explicit (payloads of ~100 kg against
    beads of ~3 g: their own response to the line is slow)."""
    opa, opf = int(p[_BLOCK_AFT]), int(p[_BLOCK_FWD])
    na, nf = int(p[opa]), int(p[opf])
    m = int(p[_ARMS])
    oq = 26 + 2 * na + 7 + 2 * nf
    ob = oq + m + N_EXTRA
    n = (y.shape[0] - ob) // (6 + m)
    h = p[BEADED + 1]
    wF = work_size(na, nf)
    wP = wF + 3 * (n + 2) + n + 1 + 1
    X = y[ob: ob + 3 * n].reshape(n, 3)
    V = y[ob + 3 * n: ob + 6 * n].reshape(n, 3)
    r = spool_radius(y[12], p)
    chain_linearise(work[wP + 3: wP + 6], work[wP + 9: wP + 12], work[wP: wP + 3], work[wP + 6: wP + 9], X, V,
                    y[12] - n * h, r * y[13], h, p[8], p[9], p, LAW_P, y, oq, ob + 6 * n, n, ob, p[BEADED] * h, jac)
    o = chain_jac_size(n)
    ne = _explicit_size(p)
    for i in range(ne):
        jac[o + i] = y[i]
    oatt = o + 2 * ne + _W_RF + 9
    for i in range(12):
        jac[oatt + i] = work[wP + i]
    jac[oatt + 24] = r
    jac[oatt + 25] = spool_radius_slope(y[12], p) * y[13]  # d(ell_dot)/d(ell) at sigma held, 1/s


@njit(cache=True)
def beaded_solve(g, p, jac, r, x) -> None:  # noqa: ANN001
    """x = r + g f_I(y_n + x) for the stiff part :func:`beaded_linearise` left in ``jac``: the explicit rows x = r,
    the attachment points and the pay-out at the stage (y_n + r) against y_n drive the chain's rows
    (:func:`.line.chain_solve`)."""
    for i in range(r.shape[0]):
        x[i] = r[i]
    n = int(jac[1])
    if n == 0:
        return
    na = int(p[int(p[_BLOCK_AFT])])
    oa, of = 19, 26 + 2 * na
    o = chain_jac_size(n)
    ne = _explicit_size(p)
    ys = jac[o + ne: o + 2 * ne]
    for i in range(ne):
        ys[i] = jac[o + i] + r[i]
    scratch = jac[o + 2 * ne: o + 2 * ne + _W_RF + 9]
    rotation_into(ys, oa, scratch, _W_RA)
    rotation_into(ys, of, scratch, _W_RF)
    oatt = o + 2 * ne + _W_RF + 9
    attachment_points(ys, p, scratch, oa, of, jac, oatt + 12)
    d = jac[oatt + 12: oatt + 24]
    for i in range(12):
        d[i] -= jac[oatt + i]
    # d = [dp_a, dp_f, dv_a, dv_f]; the spool-end segment: ds = d ell, dsd = d(r(ell) sigma) = r(ell_n) d sigma +
    # r'(ell_n) sigma_n d ell (the winding radius shrinks as the wire pays out)
    chain_solve(g, jac, r, x, d[3:6], d[9:12], d[0:3], d[6:9], r[12], jac[oatt + 24] * r[13] + jac[oatt + 25] * r[12])
