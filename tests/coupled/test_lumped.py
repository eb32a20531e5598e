"""Lumped-mass tether: verification against analytic results and conservation laws.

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
from oedipus_ros.coupled.lumped import (LumpedOptions, LumpedTrajectory, build_lumped, initial_lumped_state,
                                        simulate_lumped)
from oedipus_ros.coupled.lumped import chain_state as chain_forces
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
    lm = dataclasses.replace(build_lumped(m, n_beads=4, reference_length=10.0), ell0=10.0)  # 4 beads at 10 m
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
        F = chain_forces(pf, z, pa, z, X, np.zeros_like(X), ell / (n + 1), 0.0, ell / (n + 1), EA, 0.0)[0]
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
        F = chain_forces(pf, z, pa, z, np.ascontiguousarray(X), np.ascontiguousarray(V), ell / (n + 1), 0.0, ell / (n + 1),
                         EA, 0.0)[0]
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
        F = chain_forces(pf, z, pa, z, X, np.zeros_like(X), L0 / (n + 1), 0.0, L0 / (n + 1), EA, 0.0)[0]
        return np.concatenate([F[1:-1, 0], F[1:-1, 2] - mb * g]) / (rho * g * L0)

    sol = root(res, np.concatenate([x, guess]), method="hybr", tol=1e-12)
    assert np.abs(res(sol.x)).max() < 1e-10, sol.message
    X = np.column_stack([sol.x[:n], np.zeros(n), sol.x[n:]])
    T = chain_forces(pf, z, pa, z, X, np.zeros_like(X), L0 / (n + 1), 0.0, L0 / (n + 1), EA, 0.0)[1]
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
            rho: float = 2.9e-3, reference_length: float = 5.0, gravity: GravityConfig | None = None):
    """Off-axis attachments, no gravity, no thrust; ``n_beads`` beads out at ``reference_length`` (5 m: all of them
    from the start; longer: inserted while deploying)."""
    aft = build_model(oedipus_aft(n_modes=1, loss_per_cycle=aft_loss))
    fwd = build_model(oedipus_forward(n_modes=0))
    a0 = initial_state(aft, spin_rate=SPIN, coning_half_angle=math.radians(3.5))
    f0 = initial_state(fwd, spin_rate=SPIN, coning_half_angle=math.radians(7.0))
    cfg = CoupledConfig(line=LineConfig(EA=EA, damping_time=line_damping, linear_density=rho),
                        spool=SpoolConfig(brake_torque=brake), thrust=ThrustConfig(force=0.0, shutoff_rate=0.0),
                        separation=OFF_AXIS, gravity=gravity or GravityConfig(mode="none"))
    m = build_coupled(aft, fwd, cfg)
    y0, mode0 = initial_coupled_state(m, a0, f0)
    lm = build_lumped(m, n_beads=n_beads, reference_length=reference_length)
    y, mode = initial_lumped_state(lm, y0, mode0)
    return lm, y, mode


def _rel(x: np.ndarray, scale: float) -> float:
    return float(np.abs(x - x[0]).max() / scale)


def _deploying(lm, y, mode, *, t_end: float = 10.0, brake_on: float = 0.0):
    """Spool slipping forward at 1 m/s of pay-out at the start."""
    mode[1:] = (0.0, 1.0, brake_on)
    y[13] = 1.0 / lm.coupled.config.spool.radius(y[12])
    return simulate_lumped(lm, y, mode, t_end=t_end, sample_dt=0.5, options=LumpedOptions(rtol=1e-10, atol=1e-12))


def test_fixed_length_chain_conserves_momentum_and_energy():
    """Spool held (fixed length), no gravity, no damping: P, H and E of payloads + beads conserved."""
    lm, y, mode = _system(3, brake=100.0)
    assert lm.n_active(y) == 3
    mode[1:] = (0.0, 0.0, 1.0)  # spool stuck, brake holding
    tr = simulate_lumped(lm, y, mode, t_end=10.0, sample_dt=0.5, options=LumpedOptions(rtol=1e-10, atol=1e-12))
    assert not tr.events
    E = tr.energy_terms["total_mechanical"]
    P, Lm = tr.linear_momentum, tr.angular_momentum
    eE, eP, eL = _rel(E, abs(E[0])), _rel(P, 1.0), _rel(Lm, np.linalg.norm(Lm[0]))
    print(f"\nfixed length, N = 3: E {eE:.1e}, P {eP:.1e} kg m/s, H {eL:.1e} (relative)")
    assert eE < 1e-7 and eP < 1e-9 and eL < 1e-7


def test_deploying_chain_momentum_and_energy_to_the_level_of_the_scheme():
    """Spool free (brake off), no gravity or damping, wire paying out through several insertions: linear momentum
    conserved exactly (also across insertions); energy conserved once the insertions' recorded energy E_insert
    (>= 0, growing at each insertion) is subtracted; angular momentum once the recorded H_insert is subtracted --
    between insertions all three are exactly those of a closed system. The scheme's terms are stated (printed) and
    bounded: E_insert < 1e-2 of the energy, |H_insert| < 5e-2 of |H|."""
    lm, y, mode = _system(4, brake=0.0, reference_length=15.0)
    assert lm.n_active(y) == 0
    tr = _deploying(lm, y, mode)
    ins = [e for e in tr.events if e.kind == "bead_insert"]
    assert len(ins) >= 2 and tr.n_active[-1] == len(ins)
    E = tr.energy_terms["total_mechanical"]
    Ei = tr.integrals["insertion_energy"]
    P, Lm, Ls = tr.linear_momentum, tr.angular_momentum, tr.scheme_angular_momentum
    eP = _rel(P, 1.0)
    eE = _rel(E - Ei, abs(E[0]))
    eL = _rel(Lm - Ls, np.linalg.norm(Lm[0]))
    print(f"\ndeploying, N = 4, h = {lm.segment_length:.3f} m, {tr.length[0]:.1f} -> {tr.length[-1]:.1f} m, {len(ins)} "
          f"insertions: P {eP:.1e} kg m/s; E - E_insert {eE:.1e}; H - H_insert {eL:.1e}; scheme terms: E_insert/E = "
          f"{Ei[-1] / E[0]:.1e}, |H_insert|/|H| = {np.linalg.norm(Ls[-1]) / np.linalg.norm(Lm[0]):.1e}")
    assert eP < 1e-9 and eE < 1e-7 and eL < 1e-7
    assert np.all(np.diff(Ei) >= 0) and Ei[-1] > 0
    assert Ei[-1] / E[0] < 1e-2 and np.linalg.norm(Ls[-1]) / np.linalg.norm(Lm[0]) < 5e-2


@pytest.mark.parametrize("damping", [0.0, 0.01])
def test_an_insertion_conserves_what_the_scheme_says(damping):
    """One insertion (lumped.insert_bead) on a deformed, moving chain at s = 2h: mass and linear momentum
    exactly conserved; elastic energy and every tension unchanged (the new bead at the material point, with the wire's
    material velocity) except the spool segment's Kelvin-Voigt part, which changes by exactly c e.(-dv_f) / h from the
    forward payload's recoil dv_f; kinetic energy up by (1/2) m_b |w - v_f|^2 m_f / (m_f - m_b) = the recorded
    E_insert; angular momentum by m_b (x - r_f) x w = the recorded H_insert."""
    lm, y, mode = _system(3, brake=0.0, line_damping=damping, reference_length=15.0)
    tr = _deploying(lm, y, mode, t_end=2.5)
    ya = lm.active(tr.y[-1])
    n, h = lm.n_active(ya), lm.segment_length
    ob = lm.extra.stop
    rng = np.random.default_rng(1)
    ya[ob: ob + 6 * n] += 0.05 * rng.standard_normal(6 * n)  # a deformed, moving chain
    ya[12] = (n + 2) * h  # the event: spool segment at 2h
    mode = tr.modes[-1]
    pf = lm.coupled.line(0.0, ya[: lm.n_coupled], mode)[14:17]
    x1 = ya[ob: ob + 3] - pf
    ya[ob: ob + 3] = pf + 2 * h * 1.001 * x1 / np.linalg.norm(x1)  # spool segment taut (strain 1e-3)
    yb = lm.insert(ya)
    assert lm.n_active(yb) == n + 1
    c = lm.coupled
    mb, mf = lm.bead_mass_value, float(lm.forward_mass(n))

    def totals(v):
        t = LumpedTrajectory(lm, np.zeros(1), lm.pad(v)[None, :], mode[None, :])
        k = lm.n_active(v)
        mass = c.aft_mass + float(lm.forward_mass(k)) + k * mb
        return mass, t.linear_momentum[0], t.angular_momentum[0], t.energy_terms, lm.evaluate(0.0, v, mode)[1]

    m0, P0, H0, E0, T0 = totals(ya)
    m1, P1, H1, E1, T1 = totals(yb)
    x, w = yb[ob: ob + 3], yb[ob + 3 * (n + 1): ob + 3 * (n + 1) + 3]
    vf0, vf1 = ya[9:12], yb[9:12]
    dE = 0.5 * mb * (w - vf0) @ (w - vf0) * mf / (mf - mb)
    kin = ("aft_translational", "forward_translational", "tether_kinetic")
    gain = sum(E1[k][0] - E0[k][0] for k in kin)
    e = (x - lm.coupled.line(0.0, ya[: lm.n_coupled], mode)[14:17])
    e = e / np.linalg.norm(e)
    dT1 = c.config.line.EA * damping * (e @ (vf0 - vf1)) / h
    print(f"\ninsertion (tau = {damping}): |w - v_f| = {np.linalg.norm(w - vf0):.3f} m/s, E_insert {dE:.3e} J, "
          f"|dv_f| = {np.linalg.norm(vf1 - vf0):.2e} m/s, spool-segment tension {T0[0]:.4f} -> {T1[0]:.4f} N")
    assert m1 == pytest.approx(m0, rel=1e-15)
    assert np.abs(P1 - P0).max() < 1e-13 * max(1.0, np.abs(P0).max())
    assert E1["tether_elastic"][0] == pytest.approx(E0["tether_elastic"][0], rel=1e-12)
    assert gain == pytest.approx(dE, rel=1e-9) and dE > 0
    assert E1["insertion_energy"][0] - E0["insertion_energy"][0] == pytest.approx(dE, rel=1e-9)
    assert np.allclose(T1[2:], T0[1:], rtol=1e-9, atol=1e-12) and T1[1] == pytest.approx(T0[0], rel=1e-9)
    assert T1[0] == pytest.approx(T0[0] + dT1, rel=1e-9, abs=1e-12)
    dH = mb * np.cross(x - ya[6:9], w)
    assert np.allclose(H1 - H0, dH, rtol=1e-9, atol=1e-12)
    o = lm.extra.start + 5
    assert np.allclose(yb[o: o + 3] - ya[o: o + 3], dH, rtol=1e-12, atol=1e-15)


def test_flight_before_the_first_insertion_is_the_massless_line():
    """coupled_flight, N = 10 (h = 958 / 11.5 m): until the deployed length first reaches 2h the line is the massless
    one -- the state equals simulate_coupled's to 1e-5 relative (integration accuracy), and the first bead appears at ell = 2h."""
    from oedipus_ros.scenario.coupled_build import lumped_from_scenario
    from oedipus_ros.scenario import load_scenario
    from oedipus_ros.scenario.coupled_build import build_coupled_simulation

    sc = load_scenario("coupled_flight")
    sim = build_coupled_simulation(sc)
    f = sim.factory(sim.config)
    lm, y, mode = lumped_from_scenario(sc, n_beads=10)
    h = lm.segment_length
    assert h == pytest.approx(958.0 / 11.5)
    opts = LumpedOptions(rtol=sim.options.rtol, atol=sim.options.atol)
    tr = simulate_lumped(lm, y, mode, t_end=45.0, sample_dt=1.0, options=opts)
    first = [e for e in tr.events if e.kind == "bead_insert"][0]
    ct = simulate_coupled(f.model, f.y0, f.mode0, t_end=first.t, sample_dt=1.0, options=sim.options)
    k = tr.t <= first.t
    nc = lm.n_coupled
    d = np.abs(tr.y[k, :nc] - ct.y[: k.sum()]).max(0) / np.maximum(np.abs(ct.y).max(0), 1e-3)
    print(f"\ncoupled_flight N = 10: first insertion at t = {first.t:.2f} s, ell = {ct.length[-1]:.4f} m (2h = {2 * h:.4f}); "
          f"max relative state difference before it {d.max():.1e} (component {int(d.argmax())})")
    assert d.max() < 1e-5  # both integrated to rtol 1e-9 over ~37 s through the thrust-off event
    assert tr.n_active[k].max() == 0 and tr.n_active[-1] >= 1
    assert ct.length[-1] == pytest.approx(2 * h, rel=1e-6)  # the massless line reaches 2h at the event time


def test_energy_balance_per_body():
    """Boom loss (aft), line damping, brake slipping, beads inserted: for each payload, the integral of F . v at its
    attachment (plus the spool pull, minus brake and the translational energy it gave to inserted wire for the
    forward one) = its energy change + boom dissipation; and the whole system's energy plus its dissipations minus the
    insertions' energy is constant."""
    lm, y, mode = _system(3, brake=0.02, aft_loss=0.10, line_damping=0.01, reference_length=15.0)
    tr = _deploying(lm, y, mode, brake_on=1.0)
    assert any(e.kind == "bead_insert" for e in tr.events)
    s = energy_summary(tr)
    e = tr.energy_terms
    scale_a = abs(e["attach_power_aft"]).max() + e["boom_dissipation_aft"][-1]
    scale_f = abs(e["attach_power_forward"]).max() + abs(e["spool_pull_work"]).max()
    print(f"\nper-body balance: aft residual {s['aft_balance_residual_J']:.2e} J (scale {scale_a:.2e}), forward "
          f"{s['forward_balance_residual_J']:.2e} J (scale {scale_f:.2e}); boom loss {e['boom_dissipation_aft'][-1]:.3e} J, "
          f"brake {e['brake_work'][-1]:.3e} J, line damping {e['tether_damping'][-1]:.3e} J, insertions "
          f"{e['insertion_energy'][-1]:.3e} J, wire_out {e['wire_out'][-1]:.3e} J")
    assert e["boom_dissipation_aft"][-1] > 0 and e["brake_work"][-1] > 0 and e["tether_damping"][-1] > 0
    assert abs(s["aft_balance_residual_J"]) < 1e-6 * scale_a
    assert abs(s["forward_balance_residual_J"]) < 1e-6 * scale_f
    total = e["total_mechanical"] + e["brake_work"] + e["boom_dissipation_aft"] + e["tether_damping"] + e["deploy_loss"]
    assert _rel(total, abs(e["total_mechanical"][0])) < 1e-7


def test_energy_balance_per_body_with_gravity():
    """As above with a strong gravity gradient on a ballistic arc (k = mu / R^3 ~ 4e-5 1/s^2, apogee mid-run, so
    dk/dt changes sign): each payload's balance closes once the recorded work of gravity on it (tidal force on its
    mass centre + gravity-gradient work, energy.gravity_work) is added; both parts of that work, the tidal and the
    much smaller gravity-gradient one, are far above the residual (without either the balance would fail)."""
    from oedipus_ros.coupled.energy import gravity_work

    grav = GravityConfig(mode="arc", mu=1e16, apogee_height=0.0, apogee_time=5.0)
    lm, y, mode = _system(3, brake=0.02, aft_loss=0.10, line_damping=0.01, reference_length=15.0, gravity=grav)
    tr = _deploying(lm, y, mode, brake_on=1.0)
    s = energy_summary(tr)
    e = tr.energy_terms
    ga, gf = gravity_work(e)
    scale_a = abs(e["attach_power_aft"]).max() + e["boom_dissipation_aft"][-1]
    scale_f = abs(e["attach_power_forward"]).max() + abs(e["spool_pull_work"]).max()
    print(f"\nwith gravity: gravity work aft {ga[-1]:.3e} J, forward {gf[-1]:.3e} J (tidal {e['tidal_work_aft'][-1]:.3e}, "
          f"{e['tidal_work_forward'][-1]:.3e}; gravity gradient {ga[-1] - e['tidal_work_aft'][-1]:.3e}, "
          f"{gf[-1] - e['tidal_work_forward'][-1]:.3e}); residuals aft {s['aft_balance_residual_J']:.2e}, forward "
          f"{s['forward_balance_residual_J']:.2e} J")
    assert abs(ga[-1]) > 1e3 * 1e-6 * scale_a and abs(gf[-1]) > 1e3 * 1e-6 * scale_f
    assert abs(s["aft_balance_residual_J"]) < 1e-6 * scale_a
    assert abs(s["forward_balance_residual_J"]) < 1e-6 * scale_f
    for b, r in (("aft", s["aft_balance_residual_J"]), ("forward", s["forward_balance_residual_J"])):
        g_gg = (ga if b == "aft" else gf)[-1] - e[f"tidal_work_{b}"][-1]  # the gravity-gradient part alone
        assert abs(r) < 1e-3 * abs(g_gg), (b, r, g_gg)


def test_a_removal_conserves_mass_and_momentum_and_records_its_loss():
    """Retrieval merge (lumped.remove_bead): bead 1 back into the forward payload, perfectly inelastic --
    mass and linear momentum exactly conserved, the kinetic energy lost (1/2) m_b |V_1 - v_f|^2 m_f / (m_f + m_b)
    recorded (E_insert falls by it), the angular momentum change recorded in H_insert."""
    lm, y, mode = _system(3, brake=0.0, reference_length=15.0)
    tr = _deploying(lm, y, mode, t_end=6.0)
    ya = lm.active(tr.y[-1])
    n = lm.n_active(ya)
    assert n >= 1
    mode = tr.modes[-1]
    yb = lm.remove(ya)
    assert lm.n_active(yb) == n - 1
    mb, mf = lm.bead_mass_value, float(lm.forward_mass(n))
    ob = lm.extra.stop
    V1 = ya[ob + 3 * n: ob + 3 * n + 3]
    ta, tb = (LumpedTrajectory(lm, np.zeros(1), lm.pad(v)[None, :], mode[None, :]) for v in (ya, yb))
    assert np.abs(tb.linear_momentum - ta.linear_momentum).max() < 1e-12  # kg m/s; each payload carries ~100
    kin = ("aft_translational", "forward_translational", "tether_kinetic")
    dK = sum(tb.energy_terms[k][0] - ta.energy_terms[k][0] for k in kin)
    d = V1 - ya[9:12]
    assert dK == pytest.approx(-0.5 * mb * d @ d * mf / (mf + mb), rel=1e-9) and dK < 0
    assert tb.integrals["insertion_energy"][0] - ta.integrals["insertion_energy"][0] == pytest.approx(dK, rel=1e-9)
    dH = tb.angular_momentum[0] - ta.angular_momentum[0]
    assert np.allclose(dH, tb.scheme_angular_momentum[0] - ta.scheme_angular_momentum[0], rtol=1e-9, atol=1e-12)
