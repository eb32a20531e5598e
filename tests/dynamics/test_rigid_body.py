"""Torque-free rigid body against analytic solutions and conservation laws.

References: the axisymmetric torque-free solution (Hughes, Spacecraft Attitude
Dynamics, sec. 3.3): w_z constant and the transverse rate rotating in the body
frame at lambda = (C - A)/A w_z; for an asymmetric body |H| and T are
integrals of motion (Euler's equations).
"""

from __future__ import annotations

import numpy as np

from oedipus_ros.dynamics import IntegratorOptions, Payload, build_model, initial_state, simulate

TIGHT = IntegratorOptions(method="DOP853", rtol=1e-12, atol=1e-14)


def test_axisymmetric_analytic_solution_1e8_over_100s():
    A, C, spin = 36.59, 5.88, 2 * np.pi * 0.71
    model = build_model(Payload(name="rigid", hub_inertia=((A, 0, 0), (0, A, 0), (0, 0, C))))
    s0 = initial_state(model, spin_rate=spin, coning_half_angle=np.radians(3.5))
    tr = simulate(model, s0, t_end=100.0, sample_dt=0.5, options=TIGHT)
    lam = (C - A) / A * spin
    wt = s0.omega[0]
    exact = np.stack([wt * np.cos(lam * tr.t), wt * np.sin(lam * tr.t), np.full_like(tr.t, spin)], axis=1)
    rel = np.abs(tr.omega - exact).max() / np.linalg.norm(s0.omega)
    assert rel < 1e-8, rel
    # The coning half-angle of a rigid axisymmetric body is constant: tan(theta) = A w_t / (C w_z).
    np.testing.assert_allclose(tr.coning, np.arctan(A * wt / (C * spin)), atol=1e-9)


def test_asymmetric_rigid_body_conserves_H_and_T_over_679s():
    I = np.array([[36.59, 0.3, -0.2], [0.3, 39.24, 0.1], [-0.2, 0.1, 5.88]])
    model = build_model(Payload(name="asym", hub_inertia=tuple(map(tuple, I))))
    s0 = initial_state(model, spin_rate=2 * np.pi * 0.71, coning_half_angle=np.radians(10.0), nutation_phase=0.4)
    tr = simulate(model, s0, t_end=679.0, sample_dt=1.0, options=TIGHT)
    H = np.linalg.norm(tr.h_inertial, axis=1)
    T = tr.kinetic_energy
    assert np.abs(H / H[0] - 1).max() < 1e-9
    assert np.abs(T / T[0] - 1).max() < 1e-9
    # And the inertial vector itself, not only its norm.
    assert np.abs(tr.h_inertial - tr.h_inertial[0]).max() / H[0] < 1e-9


def test_stiff_booms_converge_to_rigid_body_like_one_over_EI():
    """Booms with EI -> infinity behave as part of a rigid body with the same total inertia.

    The residual flexibility scales like Omega^2 / omega_boom^2, i.e. 1 / EI: a
    tenfold stiffer boom must bring the rate history ~10x closer to the rigid one.
    """
    from oedipus_ros.dynamics import radial_pair

    spin = 2 * np.pi * 0.71
    rigid = Payload(name="rigid", hub_inertia=((36.59, 0, 0), (0, 39.24, 0), (0, 0, 5.88)))
    opts = IntegratorOptions(method="DOP853", rtol=1e-10, atol=1e-12)

    def run(p):
        m = build_model(p)
        s0 = initial_state(m, spin_rate=spin, coning_half_angle=np.radians(5.0))
        return simulate(m, s0, t_end=20.0, sample_dt=0.5, options=opts).omega

    ref = run(rigid)
    errs = []
    for EI in (5.74e3, 5.74e4):
        booms = radial_pair("b", along="x", root_offset=0.18, length=2.57, density=0.134, EI=EI,
                            tip_mass=0.054, n_modes=2)
        errs.append(np.abs(run(Payload.from_total_inertia("stiff", (36.59, 39.24, 5.88), booms)) - ref).max() / spin)
    assert errs[1] < 1e-5
    assert 9.0 < errs[0] / errs[1] < 11.0, errs
