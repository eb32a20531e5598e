"""The beaded line's stiff part for the IMEX method (:func:`oedipus_ros.coupled.line.chain_solve`), checked against
the chain's own forces (:func:`oedipus_ros.coupled.line.chain_forces`, the one copy of the tension laws).

A taut straight chain (its transverse, geometric stiffness acts across the line only): the stage solve's x must
satisfy x = r + g (f(y_n + x) - f(y_n)) for the chain's right-hand side f (positions' rate V, beads' F / m_b, the
Zener arms' rates) to the accuracy of the linearisation, with the ends moved (the attachment points' displacement
and velocity, the spool-end segment's pay-out) as the explicit states do in a stage; and a segment that snatches
taut within the stage is found taut. On the resolved flight line paying out against the brake: the whole system's
stage solve is the linearised stage equation for the pay-out's own increments too (deployed length, spool rate), and
each payload's energy balance (its energy change against the work the kernel records on it) closes to the flight's
bound.
"""

from __future__ import annotations

import numpy as np
import pytest

from oedipus_ros.coupled.line import chain_forces, chain_jac_size, chain_linearise, chain_solve
from oedipus_ros.coupled.line_law import LAW, law_vector

RHO, EA = 2.9e-3, 2.0e4


def _chain(n: int, law: np.ndarray, tension: float, c: float = 0.0):
    """Straight chain along x between pf = 0 and pa = (length, 0, 0): state [X, V, q_1 (m), q_2.. (n m)]."""
    m = int(law[LAW["arms"]])
    eps = tension / law[LAW["E0"]]
    length = 20.0
    h = length / (n + 1) / (1 + eps)
    X = np.zeros((n, 3))
    X[:, 0] = np.arange(1, n + 1) * length / (n + 1)
    y = np.concatenate([X.ravel(), np.zeros(3 * n), np.full((n + 1) * m, eps)])
    return dict(n=n, m=m, h=h, law=law, c=c, y=y, pf=np.zeros(3), pa=np.array([length, 0.0, 0.0]), mb=RHO * h)


def _rhs(ch, y, pf, vpf, pa, vpa, s, sd):  # noqa: ANN001, ANN202 - the chain's f and its segment tensions
    n, m, h = ch["n"], ch["m"], ch["h"]
    X, V = y[: 3 * n].reshape(n, 3), y[3 * n: 6 * n].reshape(n, 3)
    F, T = np.empty((n + 2, 3)), np.empty(n + 1)
    f = np.zeros_like(y)
    chain_forces(pf, vpf, pa, vpa, X, V, s, sd, h, EA, ch["c"], ch["law"], 0, y, 6 * n, 6 * n + m, f, 6 * n,
                 6 * n + m, F, T)
    f[: 3 * n] = V.ravel()
    f[3 * n: 6 * n] = (F[1: n + 1] / ch["mb"]).ravel()
    return f, T


@pytest.mark.parametrize("law_name", ["kelvin_voigt", "zener"])
def test_the_stage_solve_is_the_linearised_stage_equation(law_name):
    """x = r + g (f(y_n + x) - f(y_n)) along the line (random r of 1e-7 m and m/s, g = 5e-4 s: g omega_axial ~ 3),
    the ends displaced by 1e-7 m and the pay-out by 1e-7 m: the residual is below 1e-5 of the terms (measured
    1.5e-7 Zener, 1.5e-6 Kelvin-Voigt; the
    linearisation's error is second order in x)."""
    law = law_vector(law_name, EA, loss_factor=0.1)
    ch = _chain(20, law, 1.0, c=EA * 0.05 if law_name == "kelvin_voigt" else 0.0)
    n, m, h, y = ch["n"], ch["m"], ch["h"], ch["y"]
    z3 = np.zeros(3)
    f0, T0 = _rhs(ch, y, ch["pf"], z3, ch["pa"], z3, h, 0.0)
    assert np.all(T0 > 0)
    jac = np.zeros(chain_jac_size(n))
    chain_linearise(ch["pf"], z3, ch["pa"], z3, y[: 3 * n].reshape(n, 3), y[3 * n: 6 * n].reshape(n, 3), h, 0.0, h,
                    EA, ch["c"], law, 0, y, 6 * n, 6 * n + m, n, 0, ch["mb"], jac)
    rng = np.random.default_rng(1)
    r = np.zeros_like(y)
    r[0: 3 * n: 3] = 1e-7 * rng.standard_normal(n)  # along the line: X_x, V_x, the arms
    r[3 * n: 6 * n: 3] = 1e-7 * rng.standard_normal(n)
    r[6 * n:] = 1e-9 * rng.standard_normal((n + 1) * m)
    dpf, dvf, dpa, dva = np.array([1e-7, 0, 0]), np.array([2e-7, 0, 0]), np.array([-1e-7, 0, 0]), z3
    ds, dsd = 1e-7, -1e-7
    g = 5e-4
    x = r.copy()
    chain_solve(g, jac, r, x, dpf, dvf, dpa, dva, ds, dsd)
    f1, _ = _rhs(ch, y + x, ch["pf"] + dpf, dvf, ch["pa"] + dpa, dva, h + ds, dsd)
    resid = x - r - g * (f1 - f0)
    scale = np.abs(x).max() + np.abs(r).max()
    print(f"\n{law_name}: |x| {np.abs(x).max():.2e}, residual {np.abs(resid).max():.2e} "
          f"({np.abs(resid).max() / scale:.1e})")
    assert np.abs(resid).max() < 1e-5 * scale
    # the same solve at another g (a new factorisation), and again at the first (the cached one) agree
    x2 = r.copy()
    chain_solve(2 * g, jac, r, x2, dpf, dvf, dpa, dva, ds, dsd)
    x3 = r.copy()
    chain_solve(g, jac, r, x3, dpf, dvf, dpa, dva, ds, dsd)
    assert not np.allclose(x2, x) and np.array_equal(x3, x)


def test_a_slack_segment_snatched_taut_in_the_stage_is_found_taut():
    """A chain slack in one segment (its beads 0.2 mm too close), pulled apart in the stage by 1 mm: the solve's
    taut set includes it and x satisfies the stage equation with the clipped tensions (residual below 1e-4 of the
    terms: the snatched segment's tension is linear in the stage, the chain's only to first order)."""
    law = law_vector("kelvin_voigt", EA)
    ch = _chain(10, law, 1.0)
    n, m, h, y = ch["n"], ch["m"], ch["h"], ch["y"].copy()
    y[3 * 4] += 2.0e-4 + (1.0 / EA) * h  # bead 5 moved towards bead 6: segment 6 (bead 5 - bead 6) slack
    z3 = np.zeros(3)
    f0, T0 = _rhs(ch, y, ch["pf"], z3, ch["pa"], z3, h, 0.0)
    assert T0[5] == 0.0 and np.all(np.delete(T0, 5) > 0)
    jac = np.zeros(chain_jac_size(n))
    chain_linearise(ch["pf"], z3, ch["pa"], z3, y[: 3 * n].reshape(n, 3), y[3 * n: 6 * n].reshape(n, 3), h, 0.0, h,
                    EA, 0.0, law, 0, y, 6 * n, 6 * n + m, n, 0, ch["mb"], jac)
    r = np.zeros_like(y)
    r[3 * 4] = -1e-3  # bead 5 pulled back 1 mm in the stage: segment 6 stretched past taut
    g = 5e-4
    x = r.copy()
    chain_solve(g, jac, r, x, z3, z3, z3, z3, 0.0, 0.0)
    f1, T1 = _rhs(ch, y + x, ch["pf"], z3, ch["pa"], z3, h, 0.0)
    assert T1[5] > 0
    resid = x - r - g * (f1 - f0)
    scale = np.abs(x).max()
    print(f"\nsnatch: T6 {T0[5]:.3f} -> {T1[5]:.3f} N, residual {np.abs(resid).max() / scale:.1e} of |x|")
    assert np.abs(resid).max() < 1e-4 * scale


def test_imex_agrees_with_dop853c_on_the_resolved_flight_line():
    """Regression-style comparison (the code against its own explicit integration, not an independent result):
    coupled_flight with the resolved Zener line (line.per_wavelength 10: h = 0.94 m, 787 beads out at the first
    spool stop), 2 s from that stop (the beads on the straight line between the attachments, the brake holding: the
    most expensive part of the flight per simulated second), IMEX at rtol 1e-7 against the compiled DOP853 at
    1e-9. The convergence table's criterion is 0.5 deg or 2 %; IMEX differs by less than 1e-5 deg in both payloads'
    coning and deviation and by less than 1e-3 N in both end tensions (measured 3e-7 deg, 9e-5 N over 3 s)."""
    import dataclasses as dc

    from oedipus_ros.coupled.lumped import LumpedOptions, build_lumped, initial_lumped_state, simulate_lumped
    from oedipus_ros.coupled.system import simulate_coupled
    from oedipus_ros.scenario import load_scenario, parse_set_args
    from oedipus_ros.scenario.coupled_build import HOLD_BRAKE_TORQUE, build_coupled_simulation, line_resolution

    sc = load_scenario("coupled_flight", overrides=parse_set_args(["line.damping_model=zener",
                                                                   "line.per_wavelength=10"]))
    sim = build_coupled_simulation(sc)
    n, h = line_resolution(sc)
    s = sim.factory(sim.config)
    c = simulate_coupled(s.model, s.y0, s.mode0, t_end=sim.t_end, sample_dt=sim.sample_dt, options=sim.options,
                         field=sim.field, stop_at="spool_stop")
    t0 = float(c.t[-1])
    held = sim.factory(dc.replace(sim.config, spool=dc.replace(sim.config.spool, brake_torque=HOLD_BRAKE_TORQUE)))
    lm = dc.replace(build_lumped(held.model, n_beads=n, segment_length=h), ell0=float(c.y[-1, 12]))
    y, m = initial_lumped_state(lm, c.y[-1], c.modes[-1])
    runs = {}
    for method, rtol in (("DOP853C", 1e-9), ("IMEX", 1e-7)):
        tr = simulate_lumped(lm, y, m, t0=t0, t_end=t0 + 2.0, sample_dt=0.1,
                             options=LumpedOptions(method=method, rtol=rtol, atol=rtol / 100), field=sim.field)
        cc = tr.coupled
        runs[method] = (np.degrees(np.stack([cc.aft.coning, cc.aft.deviation, cc.forward.coning,
                                             cc.forward.deviation])), np.stack([tr.tension, tr.tension_aft]),
                        tr.cpu_time)
    da = np.abs(runs["IMEX"][0] - runs["DOP853C"][0]).max()
    dT = np.abs(runs["IMEX"][1] - runs["DOP853C"][1]).max()
    print(f"\n{tr.n_active[-1]} beads from T+{t0 + sim.flight_time_offset:.1f} s: max |d angle| {da:.1e} deg, "
          f"max |d tension| {dT:.1e} N (tension {runs['DOP853C'][1].min():.3f}..{runs['DOP853C'][1].max():.3f} N); "
          f"CPU DOP853C@1e-9 {runs['DOP853C'][2]:.1f} s, IMEX@1e-7 {runs['IMEX'][2]:.1f} s")
    assert da < 1e-5 and dT < 1e-3


@pytest.fixture(scope="module")
def paying_out():
    """coupled_flight's resolved Kelvin-Voigt line (line.per_wavelength 10: h = 0.94 m) with 100 m out (105 beads), the
    thrust off and the spool slipping against the brake, paying out 20 % faster than the springs part the payloads:
    the line starts slack, snatches taut (up to 2.7 N) and pays out 15 more beads; 20 s at the integrator
    suggested_options gives the resolved line (IMEX, rtol 1e-7), sampled every 0.5 s."""
    from oedipus_ros.coupled.line import spool_radius
    from oedipus_ros.coupled.lumped import simulate_lumped, suggested_options
    from oedipus_ros.scenario import load_scenario, parse_set_args
    from oedipus_ros.scenario.coupled_build import lumped_from_scenario

    sc = load_scenario("coupled_flight", overrides=parse_set_args(["line.per_wavelength=10",
                                                                   "separation.initial_length=100"]))
    lm, y, mode = lumped_from_scenario(sc)
    mode = np.array(mode, float)
    mode[1:] = (0.0, 1.0, 1.0)  # thrust off, spool slipping forward, brake on
    y = np.array(y)
    y[13] = 1.2 * np.linalg.norm(y[3:6] - y[9:12]) / spool_radius(y[12], lm.p(mode))
    options = suggested_options(lm)
    assert options.method == "IMEX"
    return lm, simulate_lumped(lm, y, mode, t_end=20.0, sample_dt=0.5, options=options)


def test_the_stage_solve_follows_the_pay_out(paying_out):
    """The whole beaded system's stage solve (oedipus_ros.coupled.kernel.beaded_solve) against its own right-hand
    side at a taut, paying-out state (t = 5 s of the run above): a stage that moves only the deployed length (1 um),
    or only the spool rate (1e-5 rad/s), must satisfy x = r + g (f(y_n + x) - f(y_n)) on the first bead's rows (the
    pay-out drives the spool-end segment), g = 1 ms and 2 ms: residual below 1e-3 of its response |x - r| (measured
    at most 1.4e-4; further along the line the explicit transverse terms leave up to ~8e-4 at 2 ms). The spool-end
    segment's tension depends on the pay-out rate sdot = r(ell) sigma, whose winding radius shrinks with ell, and its
    strain rate (Ldot - L sdot / s) / s on L through sdot as well. The code before had neither derivative in the
    stiff part (ds drove the strain only, d(sdot) = r d(sigma)): residual 14 times the response for a stage of the
    deployed length. What the stiff part leaves out, the explicit stages carry: a steadily growing stray force on the
    3-g first bead, which left it off its slow manifold at every step."""
    from oedipus_ros.coupled.kernel import N_EXTRA, beaded_linearise, beaded_rhs, beaded_solve
    from oedipus_ros.coupled.lumped import LumpedSystem

    lm, tr = paying_out
    i = int(np.flatnonzero(np.isclose(tr.t, 5.0))[0])
    y = np.ascontiguousarray(lm.active(tr.y[i]))
    t = float(tr.t[i])
    system = LumpedSystem(lm, tr.modes[i])
    p, work, jac = system.p, system.work_for(y), system.stiff_work_for(y)
    assert tr.modes[i][2] == 1.0 and tr.tension_segments[i, :2].min() > 0.3  # slipping; the spool end taut
    ob = lm.n_coupled + N_EXTRA
    n = (y.size - ob) // 6
    bead1 = np.r_[ob: ob + 3, ob + 3 * n: ob + 3 * n + 3]  # its position and velocity rows
    f0, f1, x = np.empty(y.size), np.empty(y.size), np.empty(y.size)
    for g in (1e-3, 2e-3):
        for name, k, dk in (("deployed length", 12, 1e-6), ("spool rate", 13, 1e-5)):
            beaded_rhs(t, y, p, work, f0)
            beaded_linearise(t, y, p, work, jac)
            r = np.zeros(y.size)
            r[k] = dk
            beaded_solve(g, p, jac, r, x)
            beaded_rhs(t, y + x, p, work, f1)
            resid = np.abs(x - r - g * (f1 - f0))[bead1].max()
            response = np.abs(x - r)[bead1].max()
            print(f"\ng = {g * 1e3:.0f} ms, a stage of the {name}: first bead's response {response:.2e}, residual "
                  f"{resid:.2e} ({resid / response:.1e})")
            assert resid < 1e-3 * response


def test_the_forward_energy_balance_closes_while_paying_out(paying_out):
    """Energy conservation per body, from the run above: the change of each payload's energy (translation, rotation,
    and the forward one's spool rotor, from the states) against the work the kernel integrates on it (the line's
    force at its attachment, the pull on the spool, the brake, the wire leaving it, gravity): both residuals below
    3e-8 J, the flight's bound (1e-6 J over its 679 s) for these 20 s, with some 12 J through the spool (measured:
    forward 3.0e-9 J, aft 6.5e-11 J; the code before, with the stiff part missing the spool-end segment's
    dependence on the pay-out, forward 2.0e-7 J)."""
    from oedipus_ros.coupled.energy import energy_summary

    lm, tr = paying_out
    s = energy_summary(tr)
    e = tr.energy_terms
    print(f"\n{tr.n_active[0]} -> {tr.n_active[-1]} beads, tension up to {tr.tension.max():.2f} N; spool pull work "
          f"{e['spool_pull_work'][-1]:.2f} J, brake {e['brake_work'][-1]:.2f} J; balance residuals: forward "
          f"{s['forward_balance_residual_J']:.2e} J, aft {s['aft_balance_residual_J']:.2e} J")
    assert e["spool_pull_work"][-1] > 10.0 and tr.n_active[-1] > tr.n_active[0] + 10
    assert abs(s["forward_balance_residual_J"]) < 3e-8
    assert abs(s["aft_balance_residual_J"]) < 3e-8


@pytest.mark.parametrize("sets, method", [
    (["line.per_wavelength=10"], "IMEX"),  # the resolved Kelvin-Voigt line
    (["line.per_wavelength=10", "line.damping_model=zener"], "IMEX"),  # the resolved Zener line
    (["line.per_wavelength=10", "line.damping_time=3e-4"], "IMEX"),  # a damping rate below RESOLVED_DAMPING_RATE
    (["line.beads=40"], "Radau"),  # N = 40 keeps its measured integrators: damping rate ~2600 1/s
    (["line.beads=40", "line.damping_model=zener"], "DOP853C"),
    (["line.beads=10"], "DOP853C"),
])
def test_suggested_options_gives_the_resolved_line_imex_whatever_its_law(sets, method):
    """lumped.suggested_options: a segment's axial frequency 2c/h from RESOLVED_AXIAL_FREQUENCY on (the resolved
    line, h ~ 0.94 m: ~5500 rad/s) gives IMEX to either law and any damping; the coarse chains (N = 40: ~230 rad/s,
    N = 10) keep their rules (docs/COUPLED.md)."""
    from oedipus_ros.coupled.lumped import suggested_options
    from oedipus_ros.scenario import load_scenario, parse_set_args
    from oedipus_ros.scenario.coupled_build import lumped_from_scenario

    lm, _, _ = lumped_from_scenario(load_scenario("coupled_flight", overrides=parse_set_args(sets)))
    assert suggested_options(lm).method == method
