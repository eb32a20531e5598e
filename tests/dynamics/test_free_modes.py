"""Free-system eigenvalues about steady spin: nutation and the minor-axis instability.

References: rigid-body nutation frequency in body axes,
Omega sqrt((A - C)(B - C)/(A B)) (Euler's equations linearised); the
major-axis rule (Hughes ch. 5): with internal dissipation a minor-axis spinner's
nutation grows, a major-axis spinner's decays; undamped, the linearisation of a
conservative gyroscopic system has purely imaginary eigenvalues. The growth
rate is also checked against a time-domain run of the nonlinear model.
"""

from __future__ import annotations

import numpy as np

from oedipus_ros.dynamics import IntegratorOptions, Payload, build_model, initial_state, oedipus_aft, radial_pair, simulate
from oedipus_ros.dynamics.modal import free_modes

SPIN = 2 * np.pi * 0.71


def test_undamped_nutation_is_neutral_and_near_rigid_frequency():
    fm = free_modes(build_model(oedipus_aft(loss_per_cycle=0.0)), SPIN)
    assert abs(fm.nutation.real) < 1e-8 * fm.nutation_frequency
    # Flexibility shifts it by well under 1 % for these booms.
    assert abs(fm.nutation_frequency / fm.rigid_nutation_frequency - 1) < 0.01
    assert np.all(np.abs(fm.eigenvalues.real) < 1e-6 * np.abs(fm.eigenvalues).max())


def test_stiff_limit_recovers_rigid_nutation_frequency():
    booms = radial_pair("b", along="x", root_offset=0.18, length=2.57, density=0.134, EI=5.74e5, tip_mass=0.054)
    fm = free_modes(build_model(Payload.from_total_inertia("stiff", (36.59, 39.24, 5.88), booms)), SPIN)
    assert abs(fm.nutation_frequency / fm.rigid_nutation_frequency - 1) < 1e-4


def test_minor_axis_spinner_with_damping_is_unstable_major_axis_is_stable():
    minor = free_modes(build_model(oedipus_aft(loss_per_cycle=0.1)), SPIN)
    assert minor.nutation_growth_rate > 0
    booms = radial_pair("b", along="x", root_offset=0.18, length=2.57, density=0.134, EI=57.4,
                        tip_mass=0.054, loss_per_cycle=0.1)
    major = free_modes(build_model(Payload.from_total_inertia("major", (36.59, 39.24, 60.0), booms)), SPIN)
    assert major.nutation_growth_rate < 0
    # More loss, faster growth.
    assert free_modes(build_model(oedipus_aft(loss_per_cycle=1.6)), SPIN).nutation_growth_rate > 5 * minor.nutation_growth_rate


def test_growth_rate_matches_nonlinear_simulation_in_linear_regime():
    model = build_model(oedipus_aft(loss_per_cycle=1.6))
    sigma = free_modes(model, SPIN).nutation_growth_rate
    s0 = initial_state(model, spin_rate=SPIN, coning_half_angle=np.radians(0.5))
    tr = simulate(model, s0, t_end=300.0, sample_dt=0.05, options=IntegratorOptions(method="DOP853", rtol=1e-9, atol=1e-12))
    # Window means over whole nutation periods, then a log-linear fit.
    period = 2 * np.pi / free_modes(model, SPIN).nutation_frequency
    k = int(round(period / 0.05))
    m = len(tr.t) // k
    th = tr.coning[: m * k].reshape(m, k).mean(axis=1)
    tm = tr.t[: m * k].reshape(m, k).mean(axis=1)
    fit = np.polyfit(tm[5:], np.log(th[5:]), 1)[0]
    assert abs(fit / sigma - 1) < 0.05, (fit, sigma)
