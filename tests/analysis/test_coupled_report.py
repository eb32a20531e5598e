"""The coupled report: its arithmetic against direct integration, the facts' helpers against closed-form
signals, the comparison's verdicts as data, the rendered rows and the section splicing."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from oedipus_ros.analysis.coupled_facts import (
    CoupledFacts, ForceAngles, PayloadFacts, PrescribedTether, compare_coupled, deployment_arithmetic,
    direction_steps_deg, fft_period, force_angles, recoil_speed, time_mean,
)
from oedipus_ros.reports.reproduction import COUPLED_BEGIN, COUPLED_END, coupled_section, splice_coupled


def _deploy(mu: float, tension, v0: float, t_end: float) -> tuple[float, float]:
    """Integrate mu x'' = -T(t) from x = 0, x' = v0: (x, x') at t_end."""
    sol = solve_ivp(lambda t, y: [y[1], -tension(t) / mu], (0.0, t_end), [0.0, v0], rtol=1e-12, atol=1e-12)
    return float(sol.y[0, -1]), float(sol.y[1, -1])


def test_deployment_arithmetic_matches_direct_integration():
    mu, ell, t = 131.0 * 84.0 / 215.0, 958.0, 327.0
    a = deployment_arithmetic(mu, ell, t)
    x, v = _deploy(mu, lambda s: a.mean_tension_N, a.initial_speed_m_s, t)
    assert abs(x - ell) < 1e-6 * ell and abs(v) < 1e-9
    # linear 1 -> 2 N: the start speed that ends at rest, then the length it covers
    ramp = lambda s: 1.0 + s / t  # noqa: E731
    v0 = 1.5 * t / mu
    x, v = _deploy(mu, ramp, v0, t)
    assert abs(v) < 1e-9
    assert abs(x - a.length_if_1_to_2_N_m) < 1e-6 * x
    assert 0.9 < a.mean_tension_N < 1.0 and 1700 < x < 1780  # the "0.9-1.0 N" and "~1740 m" of the arithmetic


def test_the_helpers_on_closed_form_signals():
    t = np.arange(0.0, 1000.0, 0.05)
    assert fft_period(t, 3.0 + np.sin(2 * np.pi * t / 100.0)) == pytest.approx(100.0, rel=1e-9)
    ramp = 2.0 * t + 1.0
    assert time_mean(t, ramp, t <= 10.0) == pytest.approx(11.0, rel=1e-12)  # mean of 1 + 2t over [0, 10]
    assert time_mean(t, ramp, t < 0.05) is None  # one sample
    assert recoil_speed(t, 500.0 - 0.25 * t, t > 1.0) == pytest.approx(0.25, rel=1e-9)
    # a direction turning about Z at 0.5 deg/s, 30 deg from Z: each step is the chord angle of the cone
    psi, beta = np.radians(0.5) * t, math.radians(30.0)
    H = 7.0 * np.column_stack([np.sin(beta) * np.cos(psi), np.sin(beta) * np.sin(psi), np.full_like(t, np.cos(beta))])
    step = math.degrees(2 * math.asin(math.sin(beta) * math.sin(math.radians(0.5 * 0.05) / 2)))
    np.testing.assert_allclose(direction_steps_deg(H), step, rtol=1e-6)


def test_force_angles_of_a_force_turning_about_the_field():
    t = np.linspace(100.0, 500.0, 4001)
    theta, rate = math.radians(7.0), 0.65
    phi = np.radians(rate * (t - 100.0)) + 0.3
    F = 1.2 * np.column_stack([np.sin(theta) * np.cos(phi), np.sin(theta) * np.sin(phi), np.full_like(t, np.cos(theta))])
    F[::10] *= 0.01  # below the 0.05 N floor: left out
    fa = force_angles(t, F, np.array([0.0, 0.0, 1.0]), 150.0, 450.0)
    assert fa.t.size == sum(1 for i, x in enumerate(t) if 150.0 < x < 450.0 and i % 10)
    assert fa.theta_stats["mean"] == pytest.approx(7.0, abs=1e-9)
    assert fa.phi_rate_deg_s == pytest.approx(rate, rel=1e-9)
    assert fa.phi_span_deg == pytest.approx(rate * (fa.t[-1] - fa.t[0]), rel=1e-9)


def _payload(**over: float) -> PayloadFacts:
    base = dict(precession_during_deg_s=0.6, precession_after_deg_s=0.1, coning_T800_deg=4.0, deviation_T800_deg=9.0,
                mean_deviation_separation_deg=7.4, mean_deviation_after_deg=8.0, momentum_offset_period_s=104.0,
                deviation_period_s=98.0)
    return PayloadFacts(**{**base, **over})


def _facts(**over) -> CoupledFacts:  # noqa: ANN003
    t = np.linspace(121.0, 800.0, 5)
    force = ForceAngles(np.array([130.0, 200.0, 300.0]), np.array([6.0, 7.5, 9.0]), np.array([10.0, 12.0, 14.5]))
    base = dict(thrust_off_T_s=126.5, separation_end_T_s=448.2, deployed_length_at_end_m=958.3,
                deployed_length_final_m=958.9, tension_just_after_thrust_off_N=0.85, tension_mean_braking_N=0.95,
                tension_min_braking_N=0.8, tension_max_braking_N=1.02,
                tension_1s_before_end_N=1.0, tension_at_T={f"T+{x}": 0.9 for x in (130, 150, 200, 250, 300, 350, 400, 440)},
                tension_max_N=31.0, recoil_speed_max_m_s=0.12, first_slack_after_end_T_s=449.1,
                tension_mean_after_end_plus_50s_N=0.11, slack_fraction_after_end_plus_50s=0.4,
                line_angle_mean_after_end_deg=7.6, line_angle_min_max_after_end_deg=(5.1, 9.9),
                aft=_payload(), forward=_payload(), aft_force=force, t=t, tension=t * 0, length=t * 0,
                line_angle=t * 0)
    return CoupledFacts(**{**base, **over})


PRESCRIBED = PrescribedTether(1.0, 7.0, 0.65, 0.5, 0.0, 450.0)


def _compare(facts: CoupledFacts):  # noqa: ANN202
    return compare_coupled(facts, PRESCRIBED, aft_mass_kg=131.0, forward_mass_kg=84.0, separation_start_T_s=121.0)


def test_the_comparison_verdicts_as_data():
    c = _compare(_facts())
    assert not c.tension_rises_to_2N and c.recoils and c.residual_tension_agrees and c.line_angle_agrees
    assert c.precession_slows_after and c.precession_slowdown == pytest.approx(6.0)
    assert c.forward_period_agrees and c.forward_mean_deviation_agrees
    assert c.force_theta_agrees and c.force_theta_offset_deg == pytest.approx(0.5)
    phi_rate = float(np.polyfit([130.0, 200.0, 300.0], [10.0, 12.0, 14.5], 1)[0])
    assert c.phi_rate_contradicts == (abs(phi_rate) < 0.5 * 0.65)
    assert c.arithmetic.duration == pytest.approx(448.0 - 121.0)
    assert c.arithmetic.mu == pytest.approx(131.0 * 84.0 / 215.0)
    # each verdict flips on its side of its tolerance
    flipped = _compare(_facts(tension_max_braking_N=1.7, first_slack_after_end_T_s=None,
                              tension_mean_after_end_plus_50s_N=0.181, line_angle_mean_after_end_deg=10.1,
                              aft=_payload(precession_after_deg_s=0.31), forward=_payload(momentum_offset_period_s=120.5,
                                                                                          mean_deviation_separation_deg=8.01)))
    assert flipped.tension_rises_to_2N and not flipped.recoils and not flipped.residual_tension_agrees
    assert not flipped.line_angle_agrees and not flipped.precession_slows_after
    assert not flipped.forward_period_agrees and not flipped.forward_mean_deviation_agrees


def test_the_coupled_section_renders_its_rows(tmp_path):
    c = _compare(_facts())
    sec = coupled_section(c, {"tension_length": "a.png", "coning": "b.png"}, bag=tmp_path / "c.mcap",
                          simulated_s=679.0, wall_s=24.4)
    rows = {ln.split(" | ")[0]: ln for ln in sec.splitlines() if ln.startswith("| ")}
    assert rows["| 958 m deployed, deployment stops at T+448 s"] == (
        "| 958 m deployed, deployment stops at T+448 s | 958.3 m, spool stopped at T+448.20 s | not modelled (tension "
        "ends at T+450 s) | agrees by construction: these are the **calibration targets** (brake torque and shut-off "
        "rate, `oedipus-sim calibrate-coupled`) |")
    assert rows["| tension during separation starts just below 1 N and rises to nearly 2 N"].endswith(
        "| 1 N constant | **contradicts** the rise to ~2 N: the tension stays below 1.02 N (see the arithmetic below) at "
        "this run's T+121 s start and default spool; the joint reconstruction re-tests it with the start and the spool "
        "uncertain (its verdict: the last section of this page) |")
    assert rows["| ~0.13 N after separation"] == (
        "| ~0.13 N after separation | mean 0.110 N from 50 s after the stop (slack 40 % of the time) | 0 N | agrees "
        "(a mean of a bouncing line, not a steady tension) |")
    assert rows["| aft momentum precesses until ~T+450 s, fixed after"].endswith(
        "| agrees in kind: 6.0× slower after (not zero: the bouncing line still pulls) |")
    assert "(679 s of flight in 24 s; bag `" in sec and sec.startswith(COUPLED_BEGIN)
    flipped = _compare(_facts(tension_max_braking_N=1.8, line_angle_mean_after_end_deg=11.0))
    sec = coupled_section(flipped, {"tension_length": "a.png", "coning": "b.png"}, bag=tmp_path / "c.mcap",
                          simulated_s=679.0, wall_s=24.4)
    assert "| 1 N constant | agrees |" in sec and "| θ = 7° (during separation) | differs (the mean" in sec


def test_coupled_section_is_replaced_in_place_or_appended():
    sec = f"{COUPLED_BEGIN}\nnew\n{COUPLED_END}\n"
    doc = f"# R\n\nbefore\n\n{COUPLED_BEGIN}\nold\n{COUPLED_END}\n\nafter\n"
    out = splice_coupled(doc, sec)
    assert "new" in out and "old" not in out and out.index("before") < out.index("new") < out.index("after")
    assert splice_coupled("# R\n", sec).endswith(sec)


def test_the_tension_row_names_the_runs_own_start_and_only_samples_after_it(tmp_path):
    c = compare_coupled(_facts(), PRESCRIBED, aft_mass_kg=131.0, forward_mass_kg=84.0, separation_start_T_s=170.0)
    sec = coupled_section(c, {"tension_length": "a.png", "coning": "b.png"}, bag=tmp_path / "c.mcap",
                          simulated_s=630.0, wall_s=24.4)
    row = next(ln for ln in sec.splitlines() if ln.startswith("| tension during separation"))
    assert "at this run's T+170 s start" in row and "T+150" not in row
    assert "T+200 0.90, T+250 0.90, T+300 0.90, T+350 0.90, T+400 0.90, T+440 0.90 N" in row
    assert c.arithmetic.duration == pytest.approx(448.0 - 170.0)
