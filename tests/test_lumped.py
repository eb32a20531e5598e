"""Lumped-mass tether (issue 12): verification against analytic results and conservation laws.

References: Lagrange's beaded string and the continuous string's modes f_n = n c / (2 L),
c = sqrt(T / rho); Irvine's elastic catenary; the massless-line coupled model (N = 0 and
the stiff massless limit); momentum / energy conservation and per-body energy balances.
Tables are printed (pytest -s shows them).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from scipy.optimize import brentq, root

from oedipus_ros.coupled import (CoupledConfig, CoupledOptions, GravityConfig, LineConfig, SeparationConfig,
                                 SpoolConfig, ThrustConfig, build_coupled, initial_coupled_state, simulate_coupled)
from oedipus_ros.coupled.energy import energy_summary
from oedipus_ros.coupled.lumped import (LumpedOptions, build_lumped, initial_lumped_state, simulate_lumped)
from oedipus_ros.coupled.lumped_kernel import chain_forces
from oedipus_ros.dynamics.integrate import build_model, initial_state
from oedipus_ros.dynamics.payload import oedipus_aft, oedipus_forward

from coupled_helpers import relative_state, two_point_masses

SPIN = 2 * math.pi * 0.71


# ----------------------------------------------------------------------------------------------- N = 0
def test_zero_beads_is_the_massless_line():
    """N = 0 reproduces simulate_coupled (same segment law, same spool pull) to 1e-6 relative."""
    m = two_point_masses(EA=200.0, brake=100.0)
    y0 = relative_state(m, [0.3, 0.2, 10.05], [0.1, 0.05, 0.2], 10.0)
    mode0 = np.array([1.0, 0.0, 0.0, 1.0])
    ct = simulate_coupled(m, y0, mode0, t_end=20.0, sample_dt=1.0)
    lm = dataclasses.replace(build_lumped(m, n_beads=0), ell0=10.0)
    yl, ml = initial_lumped_state(lm, y0, mode0)
    lt = simulate_lumped(lm, yl, ml, t_end=20.0, sample_dt=1.0, options=LumpedOptions(rtol=1e-10, atol=1e-12))
    d = np.abs(lt.y[:, : m.n_state] - ct.y).max() / np.abs(ct.y).max()
    dT = np.abs(lt.tension - ct.tension).max() / ct.tension.max()
    print(f"\nN = 0 vs massless line: state {d:.2e}, tension {dT:.2e} (relative)")
    assert d < 1e-6 and dT < 1e-6


def test_stiff_light_chain_approaches_the_massless_line():
    """N = 4 beads with a wire density 1e-2 of the default (line mass 3e-4 kg, 6e-6 of the reduced mass): the
    payloads' motion and the tension approach the massless line's."""
    m = two_point_masses(EA=200.0, brake=100.0)
    m = build_coupled(m.aft, m.forward, dataclasses.replace(m.config, line=LineConfig(EA=200.0, damping_time=0.0,
                                                                                     linear_density=2.9e-5)))
    y0 = relative_state(m, [0.3, 0.2, 10.05], [0.1, 0.05, 0.2], 10.0)
    mode0 = np.array([1.0, 0.0, 0.0, 1.0])
    ct = simulate_coupled(m, y0, mode0, t_end=10.0, sample_dt=1.0)
    lm = dataclasses.replace(build_lumped(m, n_beads=4), ell0=10.0)
    yl, ml = initial_lumped_state(lm, y0, mode0)
    lt = simulate_lumped(lm, yl, ml, t_end=10.0, sample_dt=1.0, options=LumpedOptions(rtol=1e-9, atol=1e-12))
    sep_l = lt.y[:, 6:9] - lt.y[:, 0:3]
    sep_c = ct.y[:, 6:9] - ct.y[:, 0:3]
    err = np.abs(sep_l - sep_c).max()
    dT = np.abs(lt.tension - ct.tension).max() / ct.tension.max()
    print(f"\nN = 4, rho = 2.9e-5 kg/m vs massless: separation {err:.2e} m, tension {dT:.2e} (relative)")
    assert err < 1e-5 and dT < 1e-3


# ---------------------------------------------------------------------------------------- string modes
def _transverse_frequencies(n: int, L: float, T: float, EA: float, rho: float) -> np.ndarray:
    """Angular frequencies of the transverse modes of the pinned chain, from the chain_forces Jacobian."""
    ell = L / (1.0 + T / EA)
    mb = rho * ell / (n + 1)
    pf, pa = np.zeros(3), np.array([L, 0.0, 0.0])
    x = np.linspace(0, L, n + 2)[1:-1]
    X0 = np.column_stack([x, np.zeros(n), np.zeros(n)])
    z = np.zeros(3)
    h = 1e-7

    def acc_y(dy):
        X = X0.copy()
        X[:, 1] = dy
        F = chain_forces(pf, z, pa, z, X, np.zeros_like(X), ell, 0.0, EA, 0.0)[0]
        return F[1:-1, 1] / mb

    Jm = np.column_stack([(acc_y(h * e) - acc_y(-h * e)) / (2 * h) for e in np.eye(n)])
    w2 = np.sort(-np.linalg.eigvals(Jm).real)
    return np.sqrt(w2)


def test_string_wave_speed_and_modes_converge():
    """Pinned chain under tension T: transverse modes -> n c / (2 L) (c = sqrt(T / rho_stretched)), the beaded
    string's exact 2 sqrt(T/(m a)) sin(n pi / (2 (N+1))) to 1e-6, error falling as 1/N^2."""
    L, T, EA, rho = 100.0, 1.0, 2e4, 2.9e-3
    ell = L / (1 + T / EA)
    c = math.sqrt(T / (rho * ell / L))
    print(f"\nstring L = {L} m, T = {T} N, c = sqrt(T/rho) = {c:.4f} m/s")
    print(" N   c_est (m/s)   f1 err      f2 err      f3 err")
    errs = []
    for n in (5, 10, 20, 40):
        w = _transverse_frequencies(n, L, T, EA, rho)
        a, mb = L / (n + 1), rho * ell / (n + 1)
        exact = 2 * np.sqrt(T / (mb * a)) * np.sin(np.arange(1, n + 1) * np.pi / (2 * (n + 1)))
        assert np.allclose(w, exact, rtol=1e-6), (n, w[:3], exact[:3])
        f = w[:3] / (2 * np.pi)
        fref = np.arange(1, 4) * c / (2 * L)
        e = np.abs(f / fref - 1)
        errs.append(e[0])
        print(f"{n:3d}   {2 * L * f[0]:.6f}    {e[0]:.2e}    {e[1]:.2e}    {e[2]:.2e}")
    assert errs[-1] < 3e-4 and errs[-1] < errs[0] / 40


def test_string_vibration_in_time():
    """The integrated chain (time domain, N = 10) oscillates in its first transverse mode at the beaded-string
    frequency (interpolated zero crossings over 3 periods), 1e-4. EA = 50 N keeps the longitudinal modes (excited
    at second order) only ~7x faster than the transverse wave, so the explicit integrator stays quick."""
    from scipy.integrate import solve_ivp

    n, L, T, EA, rho = 10, 100.0, 1.0, 50.0, 2.9e-3
    ell = L / (1 + T / EA)
    mb = rho * ell / (n + 1)
    pf, pa, z = np.zeros(3), np.array([L, 0.0, 0.0]), np.zeros(3)
    x = np.linspace(0, L, n + 2)[1:-1]

    def f(t, s):
        X = s[: 3 * n].reshape(n, 3)
        V = s[3 * n:].reshape(n, 3)
        F = chain_forces(pf, z, pa, z, np.ascontiguousarray(X), np.ascontiguousarray(V), ell, 0.0, EA, 0.0)[0]
        return np.concatenate([V.ravel(), (F[1:-1] / mb).ravel()])

    X0 = np.column_stack([x, 1e-3 * np.sin(np.pi * x / L), np.zeros(n)])
    s0 = np.concatenate([X0.ravel(), np.zeros(3 * n)])
    w1 = 2 * math.sqrt(T / (mb * L / (n + 1))) * math.sin(math.pi / (2 * (n + 1)))
    P = 2 * math.pi / w1
    sol = solve_ivp(f, (0, 3.2 * P), s0, method="DOP853", rtol=1e-10, atol=1e-13, dense_output=True)
    tt = np.linspace(0, 3.2 * P, 20001)
    yy = sol.sol(tt)[3 * (n // 2) + 1]
    i = np.nonzero(np.sign(yy[1:]) != np.sign(yy[:-1]))[0]
    zc = tt[i] - yy[i] * (tt[i + 1] - tt[i]) / (yy[i + 1] - yy[i])
    P_est = 2 * (zc[-1] - zc[0]) / (len(zc) - 1)
    assert abs(P_est / P - 1) < 1e-4, (P_est, P)


# ---------------------------------------------------------------------------------------- hanging chain
def _elastic_catenary(S: float, L0: float, w: float, EA: float):
    """Irvine's elastic catenary, ends at equal height: (H, sag, end tension) for span S, unstretched L0."""
    def span(H):
        s = L0 / 2
        return 2 * (H * s / EA + H / w * math.asinh(w * s / H)) - S

    H = brentq(span, 1e-6 * w * L0, 1e3 * w * L0, xtol=1e-14)
    s = L0 / 2
    sag = w * s * s / (2 * EA) + H / w * (math.sqrt(1 + (w * s / H) ** 2) - 1)
    return H, sag, math.hypot(H, w * s)


def _hanging_chain(n: int, S: float, L0: float, g: float, EA: float, rho: float):
    mb = rho * L0 / (n + 1)
    pf, pa, z = np.zeros(3), np.array([S, 0.0, 0.0]), np.zeros(3)
    H, sag, _ = _elastic_catenary(S, L0, rho * g, EA)
    w = rho * g
    sm = np.arange(1, n + 1) * L0 / (n + 1) - L0 / 2  # material coordinate from the middle
    x = S / 2 + H * sm / EA + H / w * np.arcsinh(w * sm / H)  # starting guess: the continuous shape
    guess = w * sm**2 / (2 * EA) + H / w * (np.sqrt(1 + (w * sm / H) ** 2) - 1) - sag

    def res(v):
        X = np.column_stack([v[:n], np.zeros(n), v[n:]])
        F = chain_forces(pf, z, pa, z, X, np.zeros_like(X), L0, 0.0, EA, 0.0)[0]
        return np.concatenate([F[1:-1, 0], F[1:-1, 2] - mb * g]) / (rho * g * L0)

    sol = root(res, np.concatenate([x, guess]), method="hybr", tol=1e-12)
    assert np.abs(res(sol.x)).max() < 1e-10, sol.message
    X = np.column_stack([sol.x[:n], np.zeros(n), sol.x[n:]])
    T = chain_forces(pf, z, pa, z, X, np.zeros_like(X), L0, 0.0, EA, 0.0)[1]
    return X, T


def test_hanging_chain_converges_to_the_elastic_catenary():
    """Uniform field g, ends at equal height, span 80 m < chain 100 m: sag, horizontal tension and end tension of
    the bead chain -> Irvine's elastic catenary as N grows (table)."""
    S, L0, g, EA, rho = 80.0, 100.0, 9.81, 200.0, 2.9e-3
    w = rho * g
    H, sag, Tend = _elastic_catenary(S, L0, w, EA)
    print(f"\nelastic catenary: H = {H:.6f} N, sag = {sag:.5f} m, end tension = {Tend:.6f} N")
    print(" N    sag err     H err       T_end err")
    rows = []
    for n in (5, 10, 20, 40):
        X, T = _hanging_chain(n, S, L0, g, EA, rho)
        sag_n = -X[:, 2].min() if n % 2 else -X[n // 2 - 1: n // 2 + 1, 2].mean()
        # the lowest point of an even chain lies mid-segment: its depth is the mean of the two middle beads
        Hn = T[0] * (X[0, 0] / np.linalg.norm(X[0]))
        e = (abs(sag_n / sag - 1), abs(Hn / H - 1), abs(T[0] / Tend - 1))
        rows.append(e)
        print(f"{n:3d}   {e[0]:.2e}    {e[1]:.2e}    {e[2]:.2e}")
    rows = np.array(rows)
    assert np.all(np.diff(rows, axis=0) < 0), rows
    assert rows[-1, 0] < 2e-3 and rows[-1, 1] < 2e-3 and rows[-1, 2] < 2e-2


# ---------------------------------------------------------------------------------------- conservation
OFF_AXIS = SeparationConfig(attachment_aft=(0.2, 0.1, 0.5), attachment_forward=(-0.15, 0.05, -0.6),
                            spring_velocity=1.0, initial_length=5.0)


def _system(n_beads: int, *, brake: float, aft_loss: float = 0.0, line_damping: float = 0.0, EA: float = 500.0,
            rho: float = 2.9e-3):
    aft = build_model(oedipus_aft(n_modes=1, loss_per_cycle=aft_loss))
    fwd = build_model(oedipus_forward(n_modes=0))
    a0 = initial_state(aft, spin_rate=SPIN, coning_half_angle=math.radians(3.5))
    f0 = initial_state(fwd, spin_rate=SPIN, coning_half_angle=math.radians(7.0))
    cfg = CoupledConfig(line=LineConfig(EA=EA, damping_time=line_damping, linear_density=rho),
                        spool=SpoolConfig(brake_torque=brake), thrust=ThrustConfig(force=0.0, shutoff_rate=0.0),
                        separation=OFF_AXIS, gravity=GravityConfig(mode="none"))
    m = build_coupled(aft, fwd, cfg)
    y0, mode0 = initial_coupled_state(m, a0, f0)
    lm = build_lumped(m, n_beads=n_beads)
    y, mode = initial_lumped_state(lm, y0, mode0)
    return lm, y, mode


def _rel(x: np.ndarray, scale: float) -> float:
    return float(np.abs(x - x[0]).max() / scale)


def test_fixed_length_chain_conserves_momentum_and_energy():
    """Spool held (fixed length), no gravity, brake slip, damping: P, H and E of payloads + beads conserved."""
    lm, y, mode = _system(3, brake=100.0)
    mode[1:] = (0.0, 0.0, 1.0)  # spool stuck, brake holding
    tr = simulate_lumped(lm, y, mode, t_end=10.0, sample_dt=0.5, options=LumpedOptions(rtol=1e-10, atol=1e-12))
    assert not tr.events
    E = tr.energy_terms["total_mechanical"]
    P, Lm = tr.linear_momentum, tr.angular_momentum
    eE, eP, eL = _rel(E, abs(E[0])), _rel(P, 1.0), _rel(Lm, np.linalg.norm(Lm[0]))
    print(f"\nfixed length, N = 3: E {eE:.1e}, P {eP:.1e} kg m/s, H {eL:.1e} (relative)")
    assert eE < 1e-7 and eP < 1e-9 and eL < 1e-7


def test_deploying_chain_momentum_and_energy_to_the_level_of_the_scheme():
    """Spool free (brake off), no gravity or damping, wire paying out: linear momentum conserved exactly; energy
    conserved once the scheme's accretion loss D_deploy (>= 0) is added; angular momentum conserved once the
    scheme's source is added -- and both scheme terms are small (stated)."""
    lm, y, mode = _system(4, brake=0.0)
    mode[1:] = (0.0, 1.0, 0.0)  # spool slipping forward, brake off
    y[13] = 1.0 / lm.coupled.config.spool.radius(y[12])
    tr = simulate_lumped(lm, y, mode, t_end=10.0, sample_dt=0.5, options=LumpedOptions(rtol=1e-10, atol=1e-12))
    assert tr.length[-1] > tr.length[0] + 5.0
    E = tr.energy_terms["total_mechanical"]
    loss = tr.integrals["deploy_loss"]
    P, Lm, Ls = tr.linear_momentum, tr.angular_momentum, tr.scheme_angular_momentum
    eP = _rel(P, 1.0)
    eE = _rel(E + loss, abs(E[0]))
    eL = _rel(Lm - Ls, np.linalg.norm(Lm[0]))
    print(f"\ndeploying, N = 4, {tr.length[0]:.1f} -> {tr.length[-1]:.1f} m: P {eP:.1e} kg m/s; E + D_deploy {eE:.1e}; "
          f"H - H_scheme {eL:.1e}; scheme terms: D_deploy/E = {loss[-1] / E[0]:.1e}, "
          f"|H_scheme|/|H| = {np.linalg.norm(Ls[-1]) / np.linalg.norm(Lm[0]):.1e}")
    assert eP < 1e-9 and eE < 1e-7 and eL < 1e-7
    assert np.all(np.diff(loss) >= -1e-15)
    assert loss[-1] / E[0] < 1e-3 and np.linalg.norm(Ls[-1]) / np.linalg.norm(Lm[0]) < 1e-2


def test_energy_balance_per_body():
    """Boom loss (aft), line damping, brake slipping: for each payload, the integral of F . v at its attachment
    (plus the spool pull, minus brake and wire for the forward one) = its energy change + boom dissipation."""
    lm, y, mode = _system(3, brake=0.02, aft_loss=0.10, line_damping=0.01)
    mode[1:] = (0.0, 1.0, 1.0)
    y[13] = 1.0 / lm.coupled.config.spool.radius(y[12])
    tr = simulate_lumped(lm, y, mode, t_end=10.0, sample_dt=0.5, options=LumpedOptions(rtol=1e-10, atol=1e-12))
    s = energy_summary(tr)
    e = tr.energy_terms
    scale_a = abs(e["attach_power_aft"]).max() + e["boom_dissipation_aft"][-1]
    scale_f = abs(e["attach_power_forward"]).max() + abs(e["spool_pull_work"]).max()
    print(f"\nper-body balance: aft residual {s['aft_balance_residual_J']:.2e} J (scale {scale_a:.2e}), forward "
          f"{s['forward_balance_residual_J']:.2e} J (scale {scale_f:.2e}); boom loss {e['boom_dissipation_aft'][-1]:.3e} J, "
          f"brake {e['brake_work'][-1]:.3e} J, line damping {e['tether_damping'][-1]:.3e} J")
    assert e["boom_dissipation_aft"][-1] > 0 and e["brake_work"][-1] > 0 and e["tether_damping"][-1] > 0
    assert abs(s["aft_balance_residual_J"]) < 1e-6 * scale_a
    assert abs(s["forward_balance_residual_J"]) < 1e-6 * scale_f
    total = e["total_mechanical"] + e["brake_work"] + e["boom_dissipation_aft"] + e["tether_damping"] + e["deploy_loss"]
    assert _rel(total, abs(e["total_mechanical"][0])) < 1e-7
