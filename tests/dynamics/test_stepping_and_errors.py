"""Stepping API semantics and failure reporting.

The stepping API holds the *inertial* tether force over a step and evaluates
the torque from the current attitude in every RHS call. Reference: the
whole-run API with the same inertial force. With 0.5 s steps the body turns
128 deg per step at 0.71 rev/s, so a body-frame-held torque could not agree.
"""

from __future__ import annotations

import numpy as np
import pytest

from oedipus_ros.dynamics import IntegratorOptions, PayloadState, Stepper, build_model, initial_state, oedipus_aft, simulate
from oedipus_ros.errors import IntegrationError, ParameterError
from oedipus_ros.tether import TetherProfile

SPIN = 2 * np.pi * 0.71
OPTS = IntegratorOptions(method="DOP853", rtol=1e-10, atol=1e-12)


@pytest.fixture(scope="module")
def aft():
    model = build_model(oedipus_aft(loss_per_cycle=0.1, n_modes=2))
    return model, initial_state(model, spin_rate=SPIN, coning_half_angle=np.radians(3.5))


def test_stepper_with_constant_inertial_force_equals_whole_run(aft):
    model, s0 = aft
    theta, phi0 = np.radians(7.0), np.radians(126.0)
    tether = TetherProfile(tension=1.0, theta=theta, phi0=phi0, phi_rate=0.0, separation_duration=1e9)
    whole = simulate(model, s0, t_end=20.0, sample_dt=0.5, tether=tether, options=OPTS)
    force = tether.force(0.0)
    for dt in (0.5, 0.05):  # 0.5 s: the body turns 128 deg within one step
        st = Stepper(model, s0, options=OPTS)
        ys = [s0.vector]
        for _ in range(int(round(20.0 / dt))):
            ys.append(st.step(dt, force).y[-1])
        ys = np.array(ys)[:: int(round(0.5 / dt))]
        assert np.abs(ys[:, 4:7] - whole.omega).max() / SPIN < 1e-8
        assert np.abs(ys[:, :4] - whole.quat).max() < 1e-8


def test_rotating_force_held_per_step_converges_first_order(aft):
    """phi rotates at 0.65 deg/s; holding it per step is a first-order (in dt) approximation."""
    model, s0 = aft
    tether = TetherProfile(tension=1.0, theta=np.radians(7.0), phi0=np.radians(126.0),
                           phi_rate=np.radians(0.65), separation_duration=1e9)
    whole = simulate(model, s0, t_end=40.0, sample_dt=40.0, tether=tether, options=OPTS)
    errs = []
    for dt in (2.0, 1.0):
        st = Stepper(model, s0, options=OPTS)
        t = 0.0
        while t < 40.0 - 1e-9:
            st.step(dt, tether.force(t + 0.5 * dt))  # midpoint hold
            t += dt
        errs.append(np.linalg.norm(st.state.omega - whole.omega[-1]))
    assert errs[1] < errs[0]


def test_nan_initial_state_raises_integration_error_naming_time(aft):
    model, s0 = aft
    y = s0.vector.copy()
    y[8] = np.nan
    bad = PayloadState.from_vector(0.0, y, model.n)
    with pytest.raises(IntegrationError) as ei:
        simulate(model, bad, t_end=1.0, sample_dt=0.1)
    assert "t = " in str(ei.value) and ei.value.reason in {"non-finite state", "solver failure"}


def test_divergence_beyond_small_deflections_is_reported(aft):
    model, s0 = aft
    y = s0.vector.copy()
    y[7] = 0.2  # tip deflection 0.4 l
    bad = PayloadState.from_vector(0.0, y, model.n)
    with pytest.raises(IntegrationError) as ei:
        simulate(model, bad, t_end=1.0, sample_dt=0.1)
    assert ei.value.reason == "divergence"
    assert "boom" in str(ei.value) and "tip deflection" in str(ei.value)


def test_bad_arguments_name_the_field(aft):
    model, s0 = aft
    with pytest.raises(ParameterError, match="rtol"):
        IntegratorOptions(rtol=2.0)
    with pytest.raises(ParameterError, match="method"):
        IntegratorOptions(method="Euler")  # type: ignore[arg-type]
    with pytest.raises(ParameterError, match="dt"):
        Stepper(model, s0).step(-1.0)
    with pytest.raises(ParameterError, match="coning"):
        initial_state(model, spin_rate=SPIN, coning_half_angle=np.radians(95))
