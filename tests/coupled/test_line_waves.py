"""The beaded line's waves against independent references (short lines, short windows).

- Taut string between fixed ends: transverse standing-wave frequencies f_n = n / (2 L) sqrt(T / rho) (any
  first-year text; Elmore & Heald, *Physics of Waves*), every mode up to twice the spin frequency within 1 %, at a
  resolution where the chain's own dispersion error is below that (h <= lambda(2 Omega) / 12.8); and the beaded
  string's exact 2 sqrt(T / (m h)) sin(n pi / (2 (N + 1))) (Fitzpatrick, *Oscillations and Waves*, "Normal modes
  of a beaded string") as a check of the chain itself.
- Wave radiation: the end of a long undamped line driven in a circle of radius a at omega absorbs
  sqrt(T rho) omega^2 a^2 (a circular wave is two linear polarisations in quadrature, each carrying half), within
  5 %, measured over whole periods before the far end's reflection returns. a = 2 mm at 1 N keeps the
  Kirchhoff-Carrier tension rise EA (k a)^2 / 2 at 0.2 %; h = lambda / 52, where the chain carries
  cos(k h / 2) = 0.998 of the continuum's power.
- Slack: two bodies joined by a beaded line that goes slack and snatches again; the run carries on through the
  slack phases with no events, and conserves energy (no damping) to 1e-7.

The chain is the kernel's own (:func:`oedipus_ros.coupled.line.chain_forces`), integrated by the one stepper
(compiled DOP853; the radiation and the slack runs with the IMEX method as well, its stiff part the kernel's own,
:func:`oedipus_ros.coupled.line.chain_solve`) as a small test model with prescribed end motion. Tables are printed
(pytest -s).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pytest

from oedipus_ros.coupled.line import chain_forces, chain_jac_size, chain_linearise, chain_solve
from oedipus_ros.coupled.line_law import LAW, LAW_SIZE, law_vector
from oedipus_ros.stepping import COMPILED, Model, Stepper
from oedipus_ros.stepping.jit import njit, purge_stale_cache

# this module's compiled test models call the line kernels: drop their cache when those changed
purge_stale_cache(__file__, ("oedipus_ros.coupled.line",))

SPIN = 2 * math.pi * 0.71
RHO = 2.9e-3  # kg/m, the flight wire
EA = 2.0e4  # N
#: EA of the radiation test's line (N): its axial waves (415 m/s) 22x faster than the transverse ones, which keeps
#: the explicit step 6x longer than at the flight's EA; the Kirchhoff-Carrier rise EA (k a)^2 / 2 is then 6e-5 N.
AXIAL_EA = 500.0

# driven-chain parameters: n, h (unstretched, m), bead mass (kg), a (m), omega (rad/s), ramp (s), far end x (m),
# then the law block
_N, _H, _MB, _A, _W, _RAMP, _XEND, _LAW = 0, 1, 2, 3, 4, 5, 6, 8
_ARMS, _E0 = _LAW + LAW["arms"], _LAW + LAW["E0"]


@njit(cache=True)
def _end(t, p, x, v):  # noqa: ANN001
    """The driven end: a circle of radius a at omega in the y-z plane, its amplitude ramped up smoothly."""
    a, w, tr = p[_A], p[_W], p[_RAMP]
    if t < tr:
        r = 0.5 * (1.0 - math.cos(math.pi * t / tr))
        rd = 0.5 * math.pi / tr * math.sin(math.pi * t / tr)
    else:
        r, rd = 1.0, 0.0
    c, s = math.cos(w * t), math.sin(w * t)
    x[0], x[1], x[2] = 0.0, a * r * c, a * r * s
    v[0], v[1], v[2] = 0.0, a * (rd * c - r * w * s), a * (rd * s + r * w * c)


@njit(cache=True)
def _driven_chain_rhs(t, y, p, work, dy) -> None:  # noqa: ANN001
    """y = [X (3n), V (3n), dashpot strains ((n + 1) m), work done by the driver (J), the driver's clock (s)]: the
    driven end a function of the clock state (= t), so that the IMEX split sees it as an explicit state."""
    n = int(p[_N])
    m = int(p[_ARMS])
    h = p[_H]
    pf, vpf = work[0:3], work[3:6]
    pa, vpa = work[6:9], work[9:12]
    _end(y[y.shape[0] - 1], p, pf, vpf)
    pa[0], pa[1], pa[2] = p[_XEND], 0.0, 0.0
    vpa[0], vpa[1], vpa[2] = 0.0, 0.0, 0.0
    F = work[12: 12 + 3 * (n + 2)].reshape(n + 2, 3)
    T = work[12 + 3 * (n + 2): 12 + 3 * (n + 2) + n + 1]
    X = y[0: 3 * n].reshape(n, 3)
    V = y[3 * n: 6 * n].reshape(n, 3)
    oq = 6 * n
    chain_forces(pf, vpf, pa, vpa, X, V, h, 0.0, h, p[_E0], 0.0, p, _LAW, y, oq, oq + m, dy, oq,
                 oq + m, F, T)
    for i in range(3 * n):
        dy[i] = y[3 * n + i]
    mb = p[_MB]
    for j in range(n):
        for i in range(3):
            dy[3 * n + 3 * j + i] = F[j + 1, i] / mb
    dy[y.shape[0] - 2] = -(F[0, 0] * vpf[0] + F[0, 1] * vpf[1] + F[0, 2] * vpf[2])
    dy[y.shape[0] - 1] = 1.0


@njit(cache=True)
def _driven_chain_linearise(t, y, p, work, jac) -> None:  # noqa: ANN001
    """The chain's stiff part (line.chain_linearise) on the work of the right-hand side; the clock kept."""
    n = int(p[_N])
    m = int(p[_ARMS])
    X = y[0: 3 * n].reshape(n, 3)
    V = y[3 * n: 6 * n].reshape(n, 3)
    T = work[12 + 3 * (n + 2): 12 + 3 * (n + 2) + n + 1]
    chain_linearise(work[0:3], work[3:6], work[6:9], work[9:12], X, V, p[_H], 0.0, p[_H], p[_E0], 0.0, p, _LAW, y,
                    6 * n, 6 * n + m, n, 0, p[_MB], jac)
    o = chain_jac_size(n)
    jac[o] = y[y.shape[0] - 1]
    for i in range(6):
        jac[o + 1 + i] = work[i]


@njit(cache=True)
def _driven_chain_solve(g, p, jac, r, x) -> None:  # noqa: ANN001
    """The stage solve: the clock and the driver's work explicit; the driven end at the stage's clock."""
    for i in range(r.shape[0]):
        x[i] = r[i]
    n = int(p[_N])
    o = chain_jac_size(n)
    e = jac[o + 7: o + 13]
    _end(jac[o] + r[r.shape[0] - 1], p, e[0:3], e[3:6])
    for i in range(6):
        e[i] -= jac[o + 1 + i]
    z3 = jac[o + 13: o + 16]
    for i in range(3):
        z3[i] = 0.0
    chain_solve(g, jac, r, x, e[0:3], e[3:6], z3, z3, 0.0, 0.0)


class _DrivenChain(Model):
    rhs = staticmethod(_driven_chain_rhs)
    stiff_linearise = staticmethod(_driven_chain_linearise)
    stiff_solve = staticmethod(_driven_chain_solve)

    def __init__(self, p: np.ndarray) -> None:
        self.p = p

    def work_for(self, y: np.ndarray) -> np.ndarray:
        n = int(self.p[_N])
        return np.zeros(12 + 4 * (n + 2))

    def stiff_work_for(self, y: np.ndarray) -> np.ndarray:
        return np.zeros(chain_jac_size(int(self.p[_N])) + 16)


@dataclass(frozen=True)
class _Options:
    method: str = COMPILED
    rtol: float = 1e-8
    atol: float = 1e-12
    max_step: float = math.inf


def _chain(n: int, length: float, tension: float, law: np.ndarray, *, a: float = 0.0, omega: float = 0.0,
           ramp: float = 1.0):
    """A straight chain of n beads along x from the driven end (0) to the fixed end (``length``, m) at
    ``tension`` (N) with the law ``law`` (its relaxed state for Zener): (model, y0, unstretched h)."""
    m = int(law[LAW["arms"]])
    static = law[LAW["E0"]]  # relaxed modulus: the static tension is E0 eps
    eps = tension / static
    h = length / (n + 1) / (1.0 + eps)
    p = np.zeros(_LAW + LAW_SIZE)
    p[_N], p[_H], p[_MB], p[_A], p[_W], p[_RAMP], p[_XEND] = n, h, RHO * h, a, omega, ramp, length
    p[_LAW:] = law
    y0 = np.zeros(6 * n + (n + 1) * m + 2)
    y0[0: 3 * n: 3] = np.arange(1, n + 1) * length / (n + 1)
    y0[6 * n: 6 * n + (n + 1) * m] = eps  # every arm relaxed at the static strain
    return _DrivenChain(np.ascontiguousarray(p)), y0, h


def _transverse_frequencies(model: _DrivenChain, y0: np.ndarray) -> np.ndarray:
    """Transverse (y) normal-mode frequencies (rad/s) of the chain at rest, ends fixed: eigenvalues of the
    kernel's force Jacobian (central differences, the law's internal states held)."""
    n = int(model.p[_N])
    work, dy = model.work_for(y0), np.empty_like(y0)
    p = model.p.copy()
    p[_A] = 0.0
    J = np.empty((n, n))
    d = 1e-7
    for j in range(n):
        col = []
        for sgn in (1.0, -1.0):
            y = y0.copy()
            y[3 * j + 1] += sgn * d
            _driven_chain_rhs(0.0, y, p, work, dy)
            col.append(dy[3 * n + 1: 6 * n: 3].copy())
        J[:, j] = (col[0] - col[1]) / (2 * d)
    return np.sort(np.sqrt(-np.linalg.eigvals(J).real))


@pytest.mark.parametrize("model_name", ["kelvin_voigt", "zener"])
def test_taut_string_standing_waves_up_to_twice_the_spin(model_name):
    """L = 50 m at 1 N, h = 0.5 m (lambda(2 Omega) / 26): every transverse mode with omega_n <= 2 Omega within 1 %
    of n pi c / L (c = sqrt(T / rho_stretched)), and equal to the beaded string's exact frequencies to 1e-6."""
    L, T, n = 50.0, 1.0, 99
    law = law_vector(model_name, EA, loss_factor=0.1)
    model, y0, h = _chain(n, L, T, law)
    w = _transverse_frequencies(model, y0)
    rho_s = RHO * h / (L / (n + 1))  # mass per stretched length
    c = math.sqrt(T / rho_s)
    k = np.arange(1, n + 1)
    continuum = k * math.pi * c / L
    exact = 2 * math.sqrt(T / (RHO * h * L / (n + 1))) * np.sin(k * math.pi / (2 * (n + 1)))
    sel = continuum <= 2 * SPIN
    err = w[sel] / continuum[sel] - 1
    print(f"\n{model_name}: {sel.sum()} modes up to 2 Omega = {2 * SPIN:.3f} rad/s, h = {h:.4f} m "
          f"(lambda(2 Omega) = {2 * math.pi * c / (2 * SPIN):.2f} m); errors vs n pi c / L: "
          + " ".join(f"{e:+.2e}" for e in err))
    assert sel.sum() >= 7
    assert np.all(np.abs(err) < 0.01)
    assert np.allclose(w, exact, rtol=1e-6)


@pytest.mark.parametrize("method", [COMPILED, "IMEX"])
@pytest.mark.parametrize("model_name", ["kelvin_voigt"])
def test_end_driven_in_a_circle_radiates_sqrt_T_rho_omega2_a2(model_name, method):
    """A 60 m line at 1 N (EA = 500 N), its end driven in a circle of a = 2 mm at the spin frequency (amplitude ramped over two
    periods): the driver's mean power over the next two whole periods, before the reflection from the far end
    returns (2 L / c = 6.5 s), within 5 % of sqrt(T rho) omega^2 a^2 (and within 1.5 % of the chain's own
    cos(k h / 2) times it). (The Zener law at eta = 0.1, axial, gave the same -0.18 %: material damping does not
    reach transverse waves; left out here for the suite's time.)"""
    L, T, n, a = 60.0, 1.0, 119, 2e-3
    law = law_vector(model_name, AXIAL_EA, loss_factor=0.1)
    period = 2 * math.pi / SPIN
    ramp = 2 * period
    model, y0, h = _chain(n, L, T, law, a=a, omega=SPIN, ramp=ramp)
    rho_s = RHO * h / (L / (n + 1))
    c = math.sqrt(T / rho_s)
    t1, t2 = ramp, ramp + 2 * period
    assert t2 < 2 * L / c - 0.3 * period  # the reflection's front returns after 2 L / c
    st = Stepper(model, y0, 0.0, _Options(method))
    w1 = st.advance_to(t1).y[-1, -2]
    w2 = st.advance_to(t2).y[-1, -2]
    P = (w2 - w1) / (t2 - t1)
    Z = math.sqrt(T * rho_s)
    ref = Z * SPIN**2 * a**2
    kd = 2 * math.asin(SPIN * (L / (n + 1)) / (2 * c))  # the chain's wavenumber at omega (times the spacing)
    print(f"\n{model_name} ({method}): radiated {P * 1e6:.4f} uW, sqrt(T rho) omega^2 a^2 = {ref * 1e6:.4f} uW "
          f"({P / ref - 1:+.2%}); chain's cos(k h / 2) = {math.cos(kd / 2):.4f}; window {t1:.2f}-{t2:.2f} s, "
          f"reflection back at {2 * L / c:.2f} s")
    assert abs(P / ref - 1) < 0.05
    assert abs(P / (ref * math.cos(kd / 2)) - 1) < 0.015


@pytest.mark.parametrize("method", ["DOP853C", "IMEX"])
def test_a_beaded_line_carries_on_through_slack_and_snatch(method):
    """Two bodies (131 kg, 84 kg) joined by a 20-bead undamped line at 20 m, flying apart with a sideways
    velocity: the line stretches, recoils, goes slack and snatches again, again and again. The tension law is
    continuous in the state (no per-segment events): the run finishes with no events, the line slack (some segment
    at zero tension) in a good part of the samples and taut in others, and energy conserved to 1e-7 (no damping);
    with the Zener law (eta = 0.1) the run also finishes, and its energy plus its dissipation is conserved; with
    the compiled DOP853 and with the IMEX method (the segments' taut or slack state inside its implicit solve)."""
    from oedipus_ros.coupled import (CoupledConfig, GravityConfig, LineConfig, SeparationConfig, SpoolConfig,
                                     ThrustConfig, build_coupled)
    from oedipus_ros.coupled.kernel import OFF
    from oedipus_ros.coupled.lumped import LumpedOptions, build_lumped, initial_lumped_state, simulate_lumped
    from oedipus_ros.dynamics.integrate import PayloadState, build_model
    from oedipus_ros.dynamics.payload import Payload
    import dataclasses

    def body(name, mass):  # noqa: ANN001, ANN202
        return build_model(Payload(name=name, hub_inertia=((1.0, 0, 0), (0, 1.0, 0), (0, 0, 1.0)), mass=mass))

    rows = []
    for name in ("kelvin_voigt", "zener"):
        cfg = CoupledConfig(line=LineConfig(EA=500.0, damping_time=0.0, damping_model=name, loss_factor=0.1),
                            spool=SpoolConfig(inertia=1e-3, brake_torque=100.0, fixed_radius=True),
                            thrust=ThrustConfig(force=0.0, shutoff_rate=0.0),
                            separation=SeparationConfig(attachment_aft=(0, 0, 0), attachment_forward=(0, 0, 0)),
                            gravity=GravityConfig(mode="none"))
        m = build_coupled(body("a", 131.0), body("f", 84.0), cfg)
        ma, mf = m.aft_mass, m.forward_mass
        d, dd = np.array([0.0, 0.0, 20.0]), np.array([0.25, 0.0, 0.3])  # forward minus aft
        y0 = np.zeros(m.n_state)
        y0[OFF["r_a"]:OFF["r_a"] + 3], y0[OFF["r_f"]:OFF["r_f"] + 3] = -mf / (ma + mf) * d, ma / (ma + mf) * d
        y0[OFF["v_a"]:OFF["v_a"] + 3], y0[OFF["v_f"]:OFF["v_f"] + 3] = -mf / (ma + mf) * dd, ma / (ma + mf) * dd
        y0[OFF["ell"]] = 20.0
        rest = PayloadState(0.0, np.array([0.0, 0.0, 0.0, 1.0]), np.zeros(3), np.zeros(0), np.zeros(0)).vector
        y0[m.aft_slice], y0[m.forward_slice] = rest, rest
        lm = dataclasses.replace(build_lumped(m, n_beads=20, reference_length=20.0), ell0=20.0)
        y, mode = initial_lumped_state(lm, y0, np.array([1.0, 0.0, 0.0, 1.0]))
        tr = simulate_lumped(lm, y, mode, t_end=60.0, sample_dt=0.05, options=LumpedOptions(method=method, rtol=1e-9,
                                                                                      atol=1e-12))
        Tseg = np.nan_to_num(tr.tension_segments, nan=1.0)
        slack = (Tseg <= 0.0).any(axis=1).mean()
        taut = (Tseg > 0.0).all(axis=1).mean()
        e = tr.energy_terms
        total = e["total_mechanical"] + e["tether_damping"]
        drift = float(np.abs(total - total[0]).max() / abs(e["total_mechanical"][0]))
        rows.append((name, tr.t[-1], len(tr.events), slack, taut, float(tr.tension_aft.max()), drift))
        print(f"\n{name} ({method}): to t = {tr.t[-1]:.1f} s, {len(tr.events)} events, slack in {slack:.0%} of the "
              f"samples, fully "
              f"taut in {taut:.0%}, peak tension {tr.tension_aft.max():.2f} N, energy drift {drift:.1e} (relative)")
        assert tr.t[-1] == pytest.approx(60.0) and not tr.events
        assert slack > 0.2 and taut > 0.05
        assert drift < 1e-7
    assert rows[1][-2] < rows[0][-2]  # the Zener line loses energy in the snatches


def test_transverse_damping_has_its_stated_loss_factor():
    """line.transverse_loss_factor = 1e-2 (a viscous bending damping B_d d/dt u'', line_law): the loss factor of
    every transverse mode of a 50 m string at 1 N up to twice the spin frequency (-2 Re(lambda) / |lambda| of the
    damped chain's eigenvalues) equals the continuum's B_d rho omega^3 / T^2 within 2 %, so 1e-2 at the spin
    frequency and 1 N, and it is the only transverse damping: with the key at 0 the modes are undamped."""
    L, T, n = 50.0, 1.0, 99
    rows = []
    for eta_t in (1e-2, 0.0):
        law = law_vector("kelvin_voigt", EA, transverse_loss_factor=eta_t, linear_density=RHO)
        model, y0, h = _chain(n, L, T, law)
        p = model.p.copy()
        work, dy = model.work_for(y0), np.empty_like(y0)
        A = np.zeros((2 * n, 2 * n))
        d = 1e-7
        for j in range(2 * n):  # columns: the y components of X, then of V
            col = []
            for sgn in (1.0, -1.0):
                y = y0.copy()
                y[3 * (j % n) + 1 + (3 * n if j >= n else 0)] += sgn * d
                _driven_chain_rhs(0.0, y, p, work, dy)
                col.append(np.concatenate([dy[1: 3 * n: 3], dy[3 * n + 1: 6 * n: 3]]))
            A[:, j] = (col[0] - col[1]) / (2 * d)
        lam = np.linalg.eigvals(A)
        lam = lam[lam.imag > 0]
        lam = lam[np.argsort(np.abs(lam))]
        w = np.abs(lam)
        eta = -2 * lam.real / w
        rho_s = RHO * h / (L / (n + 1))
        ref = law[LAW["bending"]] * rho_s * w**3 / T**2
        sel = w <= 2 * SPIN
        rows.append((eta_t, eta[sel], ref[sel], w[sel]))
        print(f"\ntransverse_loss_factor {eta_t:g}: B_d = {law[LAW['bending']]:.4g} N m^2 s; modes up to 2 Omega: "
              + " ".join(f"{e:.3e}/{r:.3e}" for e, r in zip(eta[sel], ref[sel])))
    eta, ref = rows[0][1], rows[0][2]
    assert len(eta) >= 7 and np.all(np.abs(eta / ref - 1) < 0.02)
    at_spin = math.exp(np.interp(math.log(SPIN), np.log(rows[0][3]), np.log(eta)))  # eta ~ omega^3: log-log
    assert at_spin == pytest.approx(1e-2, rel=0.02)  # the key's definition: 1e-2 at the spin and 1 N
    assert np.all(np.abs(rows[1][1]) < 1e-8)
