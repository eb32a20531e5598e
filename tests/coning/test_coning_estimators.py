"""Coning estimators from the magnetometer alone, against exact and simulated truth.

References:
- exact: a rigid axisymmetric torque-free body built in closed form (Euler 3-1-3 angles
  about H: phi = |H|/A t, constant theta, psi = (A - C)/A w_z t; H tilted beta from the
  field), no integrator; its h = I w is checked against H, so the reference is physical;
- simulated: the dynamics core (``oedipus_aft``, one mode per boom, no loss) with the true
  ``Trajectory.coning`` / ``.momentum_offset`` averaged over the same windows.

Tolerances (measured values in docs/ESTIMATORS.md):
- exact motion, ideal sensor: 1e-9 rad (the model is exact, only round-off remains);
- simulated aft payload, ideal sensor: 0.01 deg. The aft payload is not axisymmetric
  (A = 36.59, B = 39.24 kg m^2) and has booms, so the true coning half-angle itself swings by
  0.07 deg inside a window; the fit of the axisymmetric model returns its mean to ~1e-4 deg
  (measured), and 0.01 deg leaves margin while staying well below that swing;
- noisy sensor (1e-7 T noise, 1e-7 T LSB, |B| = 5.3e-5 T): per-axis angle noise
  sigma_a = sqrt(1e-14 + 1e-14/12) / 5.3e-5 = 1.96e-3 rad; the fit's standard error is
  sigma_a / sqrt(N) (N samples per window; derived from the fit's Jacobian, checked here
  within 25 %); errors must be < 5 standard errors + the 0.01 deg model allowance. A zero
  angle comes out positive (it is a magnitude; measured mean 2 sigma), bound 6 sigma;
- tethered phase: 0.3 deg (see the test: a forced wobble the cone model does not have).
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from oedipus_ros.coning import ConeFitStream, SpinPrior, WindowConfig, coning_half_angle, deviation, deviation_envelope, field_deviation, fit_cone, momentum_offset, windowed_cone_fit, windowed_truth
from oedipus_ros.errors import ParameterError
from oedipus_ros.magnetometer import Magnetometer, MagnetometerConfig

SPIN = 2 * np.pi * 0.71
A_AFT, C_AFT = 36.59, 5.88
MODEL_ALLOWANCE = np.radians(0.01)


def rigid_cone(theta_deg, beta_deg, *, A=A_AFT, C=C_AFT, wz=SPIN, t_end=20.0, dt=0.05, phi0=0.3, psi0=1.1):
    """Closed-form torque-free axisymmetric motion; field along inertial Z.

    Returns t, quat (body -> inertial), body-frame unit field, and the exact rates."""
    theta, beta = np.radians(theta_deg), np.radians(beta_deg)
    t = np.arange(0.0, t_end + dt / 2, dt)
    H = C * wz / np.cos(theta)
    phidot, psidot = H / A, (A - C) / A * wz
    to_inertial = Rotation.from_euler("y", beta)  # H frame -> inertial: H at beta from Z
    euler = np.stack([phi0 + phidot * t, np.full_like(t, theta), psi0 + psidot * t], axis=1)
    rot = to_inertial * Rotation.from_euler("ZXZ", euler)
    # Physical check: h = I w equals the inertially fixed H seen in the body.
    h_body = rot.inv().apply(to_inertial.apply([0.0, 0.0, H]))
    w_body = phidot * h_body / H + psidot * np.array([0.0, 0.0, 1.0])
    np.testing.assert_allclose(w_body * [A, A, C], h_body, rtol=0, atol=1e-12 * H)
    np.testing.assert_allclose(coning_half_angle(h_body), theta, atol=1e-12)
    np.testing.assert_allclose(momentum_offset(to_inertial.apply([0.0, 0.0, H])[None]), beta, atol=1e-12)
    return t, rot.as_quat(), rot.inv().apply([0.0, 0.0, 1.0]), phidot, psidot


# -- exact reference ---------------------------------------------------------------------------
def test_per_sample_deviation_equals_the_true_deviation_also_through_a_mount():
    t, q, _, _, _ = rigid_cone(10, 3)
    mount = tuple(Rotation.from_euler("xyz", [20, -35, 50], degrees=True).as_quat())
    mag = Magnetometer(MagnetometerConfig(mount=mount))
    sensor = mag.measure(q)
    np.testing.assert_allclose(field_deviation(sensor, mount=mount), deviation(q), atol=1e-12)
    np.testing.assert_allclose(field_deviation(mag.calibrate(sensor)), deviation(q), atol=1e-12)
    # Without the mount the sensor-frame deviation is wrong: the mount matters.
    assert np.abs(field_deviation(sensor) - deviation(q)).max() > 0.1


@pytest.mark.parametrize("theta, beta", [(10, 3), (3, 10), (40, 15), (20, 25), (10, 10), (2, 0.5)])
def test_cone_fit_recovers_exact_angles_and_rates(theta, beta):
    t, _, b, phidot, psidot = rigid_cone(theta, beta)
    f = fit_cone(t, b)
    assert abs(f.coning - np.radians(theta)) < 1e-9
    assert abs(f.momentum_offset - np.radians(beta)) < 1e-9
    assert abs(f.precession_rate - phidot) < 1e-9 and abs(f.body_rate - psidot) < 1e-9
    assert not f.ambiguous and f.residual_rms < 1e-9


def test_cone_fit_oblate_and_forward_payload_inertias():
    for A, C in ((10.0, 15.0), (24.33, 1.84)):  # oblate (body rate reversed); forward payload
        t, _, b, phidot, _ = rigid_cone(8, 4, A=A, C=C)
        f = fit_cone(t, b)
        assert abs(f.coning - np.radians(8)) < 1e-9 and abs(f.momentum_offset - np.radians(4)) < 1e-9
        assert abs(f.precession_rate - phidot) < 1e-9


def test_deviation_envelope_cannot_tell_theta_from_beta_but_the_fit_can():
    cfg = WindowConfig(window=20.0)
    fits = {}
    for theta, beta in ((10, 3), (3, 10)):
        t, q, b, _, _ = rigid_cone(theta, beta)
        env = deviation_envelope(t, field_deviation(b), cfg)
        # max = theta + beta, min = |theta - beta| (sampling leaves < 0.01 deg).
        np.testing.assert_allclose(np.degrees(env.larger), 10.0, atol=0.01)
        np.testing.assert_allclose(np.degrees(env.smaller), 3.0, atol=0.01)
        fits[theta, beta] = windowed_cone_fit(t, b, cfg)
    np.testing.assert_allclose(np.degrees(fits[10, 3].coning), 10.0, atol=1e-7)
    np.testing.assert_allclose(np.degrees(fits[3, 10].coning), 3.0, atol=1e-7)


def test_cone_fit_follows_linear_drift_of_both_angles():
    """Kinematic reference: Euler angles about a field-tilted axis with theta and beta
    ramping linearly (as coning growth and tether precession make them)."""
    t = np.arange(0.0, 20.0 + 1e-9, 0.05)
    tc = 10.0
    th = np.radians(8.0) + np.radians(0.05) * (t - tc)
    be = np.radians(5.0) - np.radians(0.1) * (t - tc)
    rot = Rotation.from_euler("y", be[:, None]) * Rotation.from_euler(
        "ZXZ", np.stack([0.3 + 0.72 * t, th, 1.1 + 3.75 * t], axis=1))
    f = fit_cone(t, rot.inv().apply([0.0, 0.0, 1.0]), t_start=0.0, t_end=20.0)
    assert abs(f.coning - np.radians(8.0)) < 1e-9 and abs(f.momentum_offset - np.radians(5.0)) < 1e-9
    assert abs(f.coning_rate - np.radians(0.05)) < 1e-10 and abs(f.momentum_offset_rate + np.radians(0.1)) < 1e-10


@pytest.mark.parametrize("theta, beta", [(10, 0), (0, 10)])
def test_degenerate_cases_are_flagged_and_the_prior_labels_them(theta, beta):
    """Coning about a field-aligned H and a tilted pure spin give the same body-frame field;
    only the rates (body nutation (1 - C/A) w_z vs spin w_z) tell them apart."""
    t, _, b, _, _ = rigid_cone(theta, beta)
    assert fit_cone(t, b).ambiguous
    f = fit_cone(t, b, prior=SpinPrior(spin_rate=SPIN, inertia_ratio=C_AFT / A_AFT))
    assert f.ambiguous
    assert abs(f.coning - np.radians(theta)) < 1e-9 and abs(f.momentum_offset - np.radians(beta)) < 1e-9
    assert np.isnan(f.precession_rate)  # not observable with one angle zero


# -- simulated aft payload -----------------------------------------------------------------------
@pytest.fixture(scope="module")
def aft_runs():
    from oedipus_ros.dynamics import build_model, initial_state, oedipus_aft, simulate

    model = build_model(oedipus_aft(loss_per_cycle=0.0, n_modes=1))
    I0 = model.coefficients.I0
    prior = SpinPrior(spin_rate=SPIN, inertia_ratio=I0[2, 2] / (0.5 * (I0[0, 0] + I0[1, 1])))
    runs = {}
    for attitude in ("momentum_aligned", "body_aligned"):  # beta = 0 and beta = theta = 10 deg
        s0 = initial_state(model, spin_rate=SPIN, coning_half_angle=np.radians(10.0), attitude=attitude)
        runs[attitude] = simulate(model, s0, t_end=60.0, sample_dt=0.05)
    return runs, prior


@pytest.mark.parametrize("attitude", ["momentum_aligned", "body_aligned"])
def test_simulated_aft_payload_ideal_sensor(aft_runs, attitude):
    runs, prior = aft_runs
    tr = runs[attitude]
    cfg = WindowConfig(window=20.0)
    mag = Magnetometer(MagnetometerConfig(sample_rate=20.0))
    b = mag.calibrate(mag.measure(tr.quat))
    np.testing.assert_allclose(field_deviation(b), tr.deviation, atol=1e-12)
    fit = windowed_cone_fit(tr.t, b, cfg, prior=prior)
    truth = windowed_truth(tr.t, tr.coning, tr.momentum_offset, cfg)
    assert fit.t.size == truth.t.size == 3
    np.testing.assert_array_equal(fit.t, [10.0, 30.0, 50.0])
    assert np.abs(fit.coning - truth.coning).max() < MODEL_ALLOWANCE
    assert np.abs(fit.momentum_offset - truth.momentum_offset).max() < MODEL_ALLOWANCE
    assert np.all(truth.coning_max - truth.coning_min > 5 * MODEL_ALLOWANCE)  # the body is not axisymmetric


@pytest.mark.parametrize("attitude", ["momentum_aligned", "body_aligned"])
def test_simulated_aft_payload_noisy_quantised_sensor(aft_runs, attitude):
    runs, prior = aft_runs
    tr = runs[attitude]
    cfg = WindowConfig(window=20.0)
    noise, lsb, B = 1e-7, 1e-7, 5.3e-5
    mag = Magnetometer(MagnetometerConfig(field_strength=B, noise_std=noise, lsb=lsb, saturation=1e-4, seed=2024))
    b = mag.calibrate(mag.measure(tr.quat))
    fit = windowed_cone_fit(tr.t, b, cfg, prior=prior)
    truth = windowed_truth(tr.t, tr.coning, tr.momentum_offset, cfg)
    sigma_a = np.sqrt(noise**2 + lsb**2 / 12) / B
    np.testing.assert_allclose(fit.coning_std, sigma_a / np.sqrt(fit.n_samples), rtol=0.25)
    np.testing.assert_allclose(fit.momentum_offset_std, sigma_a / np.sqrt(fit.n_samples), rtol=0.25)
    assert np.all(np.abs(fit.coning - truth.coning) < 5 * fit.coning_std + MODEL_ALLOWANCE)
    if attitude == "momentum_aligned":  # beta = 0: a magnitude, biased positive
        assert np.all(fit.momentum_offset < 6 * fit.momentum_offset_std + MODEL_ALLOWANCE)
    else:
        assert np.all(np.abs(fit.momentum_offset - truth.momentum_offset) < 5 * fit.momentum_offset_std + MODEL_ALLOWANCE)
    # Per-sample deviation error is the along-meridian angle noise.
    err = field_deviation(b) - tr.deviation
    assert abs(err.std() / sigma_a - 1) < 0.1


def test_tethered_aft_payload_during_and_after_separation():
    """1 N tether for 60 s (theta_t = 7 deg, as aft_tether_damped), then free; 160 % loss.

    During tension the inertially fixed torque forces a wobble of theta and beta at the
    spin frequency (d theta/dt swings by +/- 0.2 deg/s) that the cone model does not have:
    measured window errors up to 0.09 deg (coning) and 0.25 deg (offset); bound 0.3 deg.
    Once free, the model holds again: measured < 0.001 deg; bound MODEL_ALLOWANCE."""
    from oedipus_ros.dynamics import build_model, initial_state, oedipus_aft, simulate
    from oedipus_ros.tether import TetherProfile

    model = build_model(oedipus_aft(loss_per_cycle=1.6, n_modes=1))
    I0 = model.coefficients.I0
    prior = SpinPrior(spin_rate=SPIN, inertia_ratio=I0[2, 2] / (0.5 * (I0[0, 0] + I0[1, 1])))
    tether = TetherProfile(tension=1.0, theta=np.radians(7.0), phi0=np.radians(126.0), phi_rate=np.radians(0.65),
                           separation_duration=60.0)
    s0 = initial_state(model, spin_rate=SPIN, coning_half_angle=np.radians(3.5))
    tr = simulate(model, s0, t_end=120.0, sample_dt=0.05, tether=tether)
    cfg = WindowConfig(window=20.0)
    mag = Magnetometer()
    fit = windowed_cone_fit(tr.t, mag.calibrate(mag.measure(tr.quat)), cfg, prior=prior)
    truth = windowed_truth(tr.t, tr.coning, tr.momentum_offset, cfg)
    err = np.abs(np.stack([fit.coning - truth.coning, fit.momentum_offset - truth.momentum_offset]))
    tension = fit.t_end <= 60.0
    assert tension.sum() == 3 and (~tension).sum() == 3
    assert err[:, tension].max() < np.radians(0.3)
    assert err[:, ~tension].max() < MODEL_ALLOWANCE
    assert not fit.ambiguous.any()


def test_stream_gives_the_batch_result_bit_for_bit_for_any_chunking(aft_runs):
    runs, prior = aft_runs
    tr = runs["body_aligned"]
    mag = Magnetometer(MagnetometerConfig(noise_std=1e-7, seed=5))
    b = mag.calibrate(mag.measure(tr.quat))
    cfg = WindowConfig(window=20.0, step=10.0)  # overlapping windows
    batch = windowed_cone_fit(tr.t, b, cfg, prior=prior)
    assert batch.t.size == 5
    for chunk in (1, 7, 400):
        stream = ConeFitStream(cfg, prior=prior)
        fits = []
        for i in range(0, tr.t.size, chunk):
            fits += stream.push(tr.t[i : i + chunk], b[i : i + chunk])
        assert [f.t_center for f in fits] == list(batch.t)
        assert [(f.coning, f.momentum_offset, f.coning_std) for f in fits] == [
            (f.coning, f.momentum_offset, f.coning_std) for f in batch.fits
        ]


# -- windows, truth, errors ---------------------------------------------------------------------------
def test_windows_sit_on_an_absolute_grid_and_truth_is_the_window_mean():
    t = np.arange(3.0, 61.0, 0.5)
    cfg = WindowConfig(window=20.0, step=10.0, min_samples=12)
    assert list(cfg.covered(t[0], t[-1])) == [1, 2, 3, 4]  # [10,30) ... [40,60); [0,20) starts before t[0]
    vals = np.sin(t)
    tr = windowed_truth(t, vals, 2 * vals, cfg)
    np.testing.assert_array_equal(tr.t, [20.0, 30.0, 40.0, 50.0])
    m = (t >= 10.0) & (t < 30.0)
    assert tr.coning[0] == vals[m].mean() and tr.momentum_offset[0] == 2 * vals[m].mean()
    assert tr.n_samples[0] == 40


@pytest.mark.parametrize(
    "kwargs, field",
    [({"window": 0.0}, "window"), ({"window": 10.0, "step": 20.0}, "step"), ({"origin": float("nan")}, "origin"),
     ({"min_samples": 3}, "min_samples")],
)
def test_window_config_errors_name_the_field(kwargs, field):
    with pytest.raises(ParameterError, match=field):
        WindowConfig(**kwargs)


def test_input_errors_name_the_argument():
    t = np.arange(0.0, 10.0, 0.1)
    b = np.tile([0.1, 0.0, 1.0], (t.size, 1))
    with pytest.raises(ParameterError, match="field"):
        field_deviation(np.zeros((4, 2)))
    with pytest.raises(ParameterError, match="field"):
        field_deviation(np.zeros((4, 3)))
    with pytest.raises(ParameterError, match="mount"):
        field_deviation(b, mount=(0, 0, 0, 3.0))
    with pytest.raises(ParameterError, match="t"):
        fit_cone(t[::-1], b)
    with pytest.raises(ParameterError, match="field"):
        fit_cone(t[:5], b[:5])
    with pytest.raises(ParameterError, match="inertia_ratio"):
        SpinPrior(spin_rate=SPIN, inertia_ratio=1.0)
    stream = ConeFitStream()
    stream.push(t[50:], b[50:])
    with pytest.raises(ParameterError, match="time order"):
        stream.push(t[:50], b[:50])
