"""Coupled two-body model against independent results (docs/COUPLED.md's verification list).

Every reference here is analytic (textbook two-body / tidal results) or a
conservation law; none compares with the code's own earlier output.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from coupled_helpers import fit_frequency, point_body, relative_state, separation, two_point_masses
from oedipus_ros.coupled import CoupledConfig, CoupledOptions, GravityConfig, LineConfig, SeparationConfig, SpoolConfig, ThrustConfig, build_coupled, simulate_coupled
from oedipus_ros.errors import ParameterError
from oedipus_ros.coupled.kernel import gravity_k
from oedipus_ros.dynamics import kernel
from oedipus_ros.dynamics.equations import rhs_python, rotation_matrix
from oedipus_ros.dynamics.integrate import build_model, initial_state
from oedipus_ros.dynamics.payload import oedipus_aft

TIGHT = CoupledOptions(rtol=1e-12, atol=1e-13)
TAUT_STUCK = np.array([1.0, 0.0, 0.0, 1.0])  # taut, no thrust, spool stuck, brake on


def test_general_kernel_reproduces_single_payload_rhs():
    """The payload kernel driven through its external inputs (the torque of the Eq. 11 force formed here,
    no rotor, no gravity) = the equations in matrix form (rhs_python) with that tether."""
    model = build_model(oedipus_aft(n_modes=3), tether_attachment=(0.1, -0.05, 0.5))
    c = model.coefficients
    rng = np.random.default_rng(3)
    y = initial_state(model, spin_rate=4.46, coning_half_angle=math.radians(5)).vector
    y[7:] += 1e-3 * rng.standard_normal(2 * c.n)
    tether = np.array([1.3, 0.2, 0.4, 0.01])
    t = 7.0
    ref = rhs_python(t, y, c.I0, c.I1, c.I2, c.g, c.G, c.M, c.K, c.D, tether, model.tether_attachment)
    F, th, ph = tether[0], tether[1], tether[2] + tether[3] * t
    f_n = F * np.array([np.sin(th) * np.cos(ph), np.sin(th) * np.sin(ph), np.cos(th)])
    torque = np.cross(model.tether_attachment, rotation_matrix(y[0:4]).T @ f_n)
    work = np.zeros(kernel.work_size(c.n))
    work[kernel.IN_TORQUE: kernel.IN_TORQUE + 3] = torque
    got = np.empty_like(y)
    kernel.payload_rhs(y, 0, model.rhs_buffer, 0, work, 0, got, 0)
    np.testing.assert_allclose(got, ref, rtol=1e-13, atol=1e-13 * np.abs(ref).max())


def test_spinning_two_masses_longitudinal_frequency():
    """Two point masses spinning at Omega on an elastic line: omega^2 = EA/(ell mu) + 3 Omega^2 (1e-6 rel)."""
    m = two_point_masses(EA=200.0)
    mu, EA, ell, Om = m.reduced_mass, 200.0, 10.0, 0.3
    r0 = ell * EA / (EA - mu * Om**2 * ell)  # mu Om^2 r0 = EA (r0 - ell) / ell
    h = mu * r0**2 * Om
    r1 = r0 * (1 + 1e-5)
    y0 = relative_state(m, [r1, 0, 0], [0, h / (mu * r1), 0], ell)
    w = math.sqrt(EA / (ell * mu) + 3 * Om**2)
    P = 2 * math.pi / w
    tr = simulate_coupled(m, y0, TAUT_STUCK, t_end=20 * P, sample_dt=P / 50, options=TIGHT)
    assert not tr.events
    r = np.linalg.norm(separation(tr), axis=1)
    assert fit_frequency(tr.t, r, w) == pytest.approx(w, rel=1e-6)
    # without the 3 Omega^2 term the frequency would be off by far more than the tolerance
    assert abs(math.sqrt(EA / (ell * mu)) / w - 1) > 0.1


def test_radial_line_in_gravity_gradient_frequency():
    """Radial line, no spin, R fixed: omega^2 = EA/(ell mu) - 2 mu_E/R^3 (1e-6 rel)."""
    g = GravityConfig(mode="fixed", vertical_from_field=0.3, vertical_azimuth=0.7)
    e = np.array(g.vertical)
    EA, ell = 0.03, 100.0
    m = two_point_masses(EA=EA, gravity=g)
    mu, k = m.reduced_mass, gravity_k(0.0, m.params)
    assert k == pytest.approx(3.986004418e14 / (6.3710088e6 + 512e3) ** 3, rel=1e-12)
    r0 = EA / (EA / ell - 2 * k * mu)  # 2 k mu r0 = EA (r0 - ell) / ell
    y0 = relative_state(m, e * r0 * (1 + 1e-5), [0, 0, 0], ell)
    w = math.sqrt(EA / (ell * mu) - 2 * k)
    P = 2 * math.pi / w
    tr = simulate_coupled(m, y0, TAUT_STUCK, t_end=20 * P, sample_dt=P / 50, options=TIGHT)
    assert fit_frequency(tr.t, separation(tr) @ e, w) == pytest.approx(w, rel=1e-6)
    assert abs(math.sqrt(EA / (ell * mu)) / w - 1) > 0.1


def test_slack_line_is_free_flight():
    """A slack line exerts nothing: straight-line flight of both mass centres (and no events)."""
    m = two_point_masses(EA=2e4)
    y0 = relative_state(m, [0.3, -0.2, 5.0], [0.01, 0.02, -0.03], ell=50.0)
    mode = np.array([0.0, 0.0, 0.0, 1.0])
    tr = simulate_coupled(m, y0, mode, t_end=100.0, sample_dt=1.0, options=TIGHT)
    assert not tr.events
    for s in (slice(0, 3), slice(6, 9)):
        v = s.start + 3
        expect = y0[s][None, :] + tr.t[:, None] * y0[v:v + 3][None, :]
        np.testing.assert_allclose(tr.y[:, s], expect, rtol=0, atol=1e-12)
    assert np.all(tr.tension == 0.0)


def test_constant_brake_tension_limit():
    """Massless spool, fixed radius, no gravity: d = d0 + v0 t - T t^2/(2 mu), ell = d/(1 + T/EA) (1e-8 rel)."""
    T, EA, rc = 0.9, 2e4, 0.05
    cfg = CoupledConfig(
        line=LineConfig(EA=EA, damping_time=0.0),
        # the spool pull of a line at tension T is T (1 + T/(2 EA)) (strain energy, kernel docstring)
        spool=SpoolConfig(inertia=0.0, brake_torque=rc * (T + T**2 / (2 * EA)), fixed_radius=True, core_radius=rc),
        thrust=ThrustConfig(force=0.0, shutoff_rate=0.0),
        separation=SeparationConfig(attachment_aft=(0, 0, 0), attachment_forward=(0, 0, 0)),
        gravity=GravityConfig(mode="none"),
    )
    m = build_coupled(point_body("a", 131.0), point_body("f", 84.0), cfg)
    mu, d0, v0 = m.reduced_mass, 2.0, 6.0
    y0 = relative_state(m, [0, 0, d0], [0, 0, v0], d0 / (1 + T / EA))
    t_stop = mu * v0 / T
    tr = simulate_coupled(m, y0, np.array([1.0, 0.0, 1.0, 1.0]), t_end=0.999 * t_stop, sample_dt=1.0, options=TIGHT)
    d = separation(tr)[:, 2]
    exact = d0 + v0 * tr.t - T * tr.t**2 / (2 * mu)
    np.testing.assert_allclose(d, exact, rtol=1e-8)
    np.testing.assert_allclose(tr.length, exact / (1 + T / EA), rtol=1e-8)
    np.testing.assert_allclose(tr.tension, T, rtol=1e-8)
    # the brake absorbs the relative kinetic energy minus the line's strain energy change
    assert tr.work["brake"][-1] > 0.99 * 0.5 * mu * v0**2 * (1 - (1 - 0.999) ** 2) * 0.99


def test_gravity_gradient_equilibrium_tension_and_angle_law():
    """R fixed, no spin. Radial line: equilibrium tension 2 mu k ell (1 + T/EA); a line momentarily at rest at
    angle alpha from the vertical accelerates along itself at k L (3 cos^2 alpha - 1)."""
    g = GravityConfig(mode="fixed", vertical_from_field=math.radians(12))
    e = np.array(g.vertical)
    EA, ell = 2e4, 958.0
    m = two_point_masses(EA=EA, gravity=g)
    mu, k = m.reduced_mass, gravity_k(0.0, m.params)
    # Equilibrium: T = 2 k mu L with L = ell (1 + T/EA)  ->  T = 2 k mu ell / (1 - 2 k mu ell / EA)
    T_eq = 2 * k * mu * ell / (1 - 2 * k * mu * ell / EA)
    L = ell * (1 + T_eq / EA)
    y = relative_state(m, e * L, [0, 0, 0], ell)
    dy = m.derivative(0.0, y, TAUT_STUCK)
    rel_acc = dy[9:12] - dy[3:6]
    assert np.abs(rel_acc).max() < 1e-9 * 2 * k * L  # vs the tidal acceleration 2 k L itself
    assert float(m.line(0.0, y, TAUT_STUCK)[4]) == pytest.approx(2 * mu * k * ell, rel=2 * T_eq / EA)
    assert 0.11 < T_eq < 0.13  # the paper's "approximately 0.13 N" is this order (reduced mass 51.2 kg, 958 m)
    # Angle law with a slack line (no tension), at rest.
    perp = np.cross(e, [0.0, 1.0, 0.0])
    perp /= np.linalg.norm(perp)
    for alpha in np.radians([0.0, 20.0, 54.7356103172, 70.0, 90.0]):
        u = math.cos(alpha) * e + math.sin(alpha) * perp
        y = relative_state(m, 100.0 * u, [0, 0, 0], 200.0)
        dy = m.derivative(0.0, y, np.array([0.0, 0.0, 0.0, 1.0]))
        along = (dy[9:12] - dy[3:6]) @ u
        assert along == pytest.approx(k * 100.0 * (3 * math.cos(alpha) ** 2 - 1), abs=1e-12 * k * 100.0)
