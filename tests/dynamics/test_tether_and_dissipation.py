"""Tether torque and energy dissipation against closed-form results.

References:
- Gyroscopic precession (e.g. Wiesel, Spaceflight Dynamics, sec. 4.8): a
  spinner with momentum H and a constant inertial force F applied at a_t along
  its spin axis has dH/dt = a_t z x F, so H precesses about the force line at
  a_t F / H.
- Energy-sink law for a near-axisymmetric body (Kaplan, Modern Spacecraft
  Dynamics and Control, sec. 5.4; Hughes ch. 5): with |H| fixed,
  T = H^2/2 (sin^2 th / I_t + cos^2 th / I_s), so
  th' = 2 I_s I_t T' / (H^2 (I_s - I_t) sin 2 th).
"""

from __future__ import annotations

import numpy as np
from scipy.integrate import trapezoid

from oedipus_ros.dynamics import IntegratorOptions, Payload, build_model, initial_state, oedipus_aft, simulate
from oedipus_ros.tether import TetherProfile

SPIN = 2 * np.pi * 0.71


def _precession_rate(F, theta, a_t=0.5, t_end=300.0):
    I = ((36.59, 0, 0), (0, 36.59, 0), (0, 0, 5.88))
    model = build_model(Payload(name="rigid", hub_inertia=I), tether_attachment=a_t)
    s0 = initial_state(model, spin_rate=SPIN, coning_half_angle=0.0)
    tether = TetherProfile(tension=F, theta=theta, phi0=np.radians(40.0), phi_rate=0.0, separation_duration=1e9)
    tr = simulate(model, s0, t_end=t_end, sample_dt=0.5, tether=tether,
                  options=IntegratorOptions(method="DOP853", rtol=1e-10, atol=1e-12))
    f = tether.direction(0.0)
    H = tr.h_inertial
    Hperp = H - np.outer(H @ f, f)
    e1 = Hperp[0] / np.linalg.norm(Hperp[0])
    e2 = np.cross(f, e1)
    ang = np.unwrap(np.arctan2(Hperp @ e2, Hperp @ e1))
    cone = np.arccos(np.clip(H @ f / np.linalg.norm(H, axis=1), -1, 1))
    return np.polyfit(tr.t, ang, 1)[0], np.linalg.norm(H[0]), cone


def test_rigid_spinner_precesses_about_force_line_at_aF_over_H():
    """Fast-top regime (precession / spin ~ 1e-3): rate = -a_t F / H within 1 %.

    dH/dt = a_t z x F = -(a_t F / H) f x H: a rotation about the force line f at
    -a_t F / H. The angle between H and f is preserved.
    """
    a_t, F = 0.5, 0.25
    rate, H, cone = _precession_rate(F, np.radians(30.0), a_t, t_end=600.0)
    assert abs(rate / (-a_t * F / H) - 1) < 0.01, (rate, -a_t * F / H)
    assert np.ptp(cone) < np.radians(0.05)


def test_precession_matches_exact_steady_top_solution():
    """At 1 N the gyroscopic limit is 2 % off; the exact steady precession of a
    symmetric top (Goldstein sec. 5.7: a F = p (C w3 - A p cos g), g the angle
    between spin axis and the force line) must hold to 0.1 %.
    """
    a_t, F, g = 0.5, 1.0, np.radians(30.0)
    rate, H, _ = _precession_rate(F, g, a_t)
    A, C = 36.59, 5.88
    # p < 0 (about +f): A cos(g) p^2 - C w3 p - a F = 0, slow root.
    k = A * np.cos(g)
    p = (C * SPIN - np.sqrt((C * SPIN) ** 2 + 4 * k * a_t * F)) / (2 * k)
    assert abs(rate / p - 1) < 1e-3, (rate, p)
    assert abs(rate / (-a_t * F / H) - 1) > 0.01  # the exact solution is what distinguishes


def test_no_torque_when_force_along_attachment_axis():
    """F parallel to r_t (theta = 0 with the spin axis on inertial Z): N = r_t x F = 0."""
    model = build_model(Payload(name="rigid", hub_inertia=((30.0, 0, 0), (0, 30.0, 0), (0, 0, 6.0))))
    s0 = initial_state(model, spin_rate=SPIN, coning_half_angle=0.0)
    tether = TetherProfile(tension=2.0, theta=0.0, separation_duration=1e9)
    tr = simulate(model, s0, t_end=50.0, sample_dt=1.0, tether=tether)
    assert np.abs(tr.h_inertial - tr.h_inertial[0]).max() < 1e-9


def _window_mean(t, x, period):
    edges = np.arange(t[0], t[-1] + 1e-9, period)
    idx = np.digitize(t, edges) - 1
    tm = np.array([t[idx == k].mean() for k in range(len(edges) - 1)])
    xm = np.array([x[idx == k].mean() for k in range(len(edges) - 1)])
    return tm, xm


def test_coning_growth_matches_energy_sink_law_within_10_percent():
    model = build_model(oedipus_aft(loss_per_cycle=1.6))
    s0 = initial_state(model, spin_rate=SPIN, coning_half_angle=np.radians(6.0))
    tr = simulate(model, s0, t_end=400.0, sample_dt=0.02,
                  options=IntegratorOptions(method="DOP853", rtol=1e-9, atol=1e-11))
    E = tr.energy
    assert np.all(np.diff(E) <= 1e-12 * E[0])
    H = np.linalg.norm(tr.h_inertial, axis=1)
    assert np.abs(H / H[0] - 1).max() < 1e-8
    I0 = model.coefficients.I0
    Is, It = I0[2, 2], 0.5 * (I0[0, 0] + I0[1, 1])
    # Average over whole nutation cycles (body-frame period 2 pi / |lambda|).
    lam = (Is - It) / It * SPIN
    period = 2 * np.pi / abs(lam) * 10
    tm, th = _window_mean(tr.t, tr.coning, period)
    _, Tdot = _window_mean(tr.t, -tr.dissipation, period)
    assert np.all(np.diff(th) > 0), "coning must grow (minor-axis spinner with damping)"
    law = 2 * Is * It * Tdot / (H[0] ** 2 * (Is - It) * np.sin(2 * th))
    predicted = trapezoid(law, tm)
    measured = th[-1] - th[0]
    assert measured > np.radians(1.0)
    assert abs(predicted / measured - 1) < 0.10, (np.degrees(predicted), np.degrees(measured))
