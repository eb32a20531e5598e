"""Conservation laws of the flexible model (exact Euler-Lagrange of the truncated Lagrangian).

Without damping and torque the equations conserve T + V and the inertial angular
momentum vector exactly; the integrator's error is the only drift. With damping
|H| is still conserved while T + V decreases at the dissipated power.
"""

from __future__ import annotations

import numpy as np

from oedipus_ros.dynamics import IntegratorOptions, build_model, initial_state, oedipus_aft, simulate
from oedipus_ros.dynamics.payload import three_orthogonal_pairs

OPTS = IntegratorOptions(method="DOP853", rtol=1e-9, atol=1e-11)
SPIN = 2 * np.pi * 0.71


def test_flexible_undamped_aft_conserves_H_and_energy_1e7_over_679s():
    model = build_model(oedipus_aft(loss_per_cycle=0.0))
    s0 = initial_state(model, spin_rate=SPIN, coning_half_angle=np.radians(3.5), booms="rest")
    tr = simulate(model, s0, t_end=679.0, sample_dt=1.0, options=OPTS)
    H0 = np.linalg.norm(tr.h_inertial[0])
    E = tr.energy
    # The booms really move (starting undeformed, they vibrate): the test is not vacuous.
    assert np.abs(tr.q).max() > 1e-4
    assert np.abs(tr.h_inertial - tr.h_inertial[0]).max() / H0 < 1e-7
    assert np.abs(E / E[0] - 1).max() < 1e-7


def test_three_pairs_with_plane_offset_conserves_H_and_energy():
    """General layout (x and y pairs, axial +z/-z booms, plane offset d): same laws, 60 s."""
    model = build_model(three_orthogonal_pairs(d=0.12, n_modes=2))
    s0 = initial_state(model, spin_rate=3.0, coning_half_angle=np.radians(8.0), nutation_phase=0.7, booms="rest")
    tr = simulate(model, s0, t_end=60.0, sample_dt=0.5, options=OPTS)
    H0 = np.linalg.norm(tr.h_inertial[0])
    assert np.abs(tr.q).max() > 1e-5
    assert np.abs(tr.h_inertial - tr.h_inertial[0]).max() / H0 < 1e-8
    assert np.abs(tr.energy / tr.energy[0] - 1).max() < 1e-8


def test_damped_energy_decreases_at_dissipated_power_and_H_conserved():
    model = build_model(oedipus_aft(loss_per_cycle=1.6))
    s0 = initial_state(model, spin_rate=SPIN, coning_half_angle=np.radians(3.5))
    tr = simulate(model, s0, t_end=200.0, sample_dt=0.05, options=OPTS)
    H = np.linalg.norm(tr.h_inertial, axis=1)
    assert np.abs(H / H[0] - 1).max() < 1e-8
    E = tr.energy
    assert np.all(np.diff(E) <= 1e-12 * E[0]), "T + V must not increase with damping"
    # dE/dt = -qdot^T D qdot: compare the energy drop with the integrated dissipation.
    from scipy.integrate import trapezoid

    lost = E[0] - E[-1]
    dissipated = trapezoid(tr.dissipation, tr.t)
    assert lost > 0
    assert abs(dissipated / lost - 1) < 1e-3
