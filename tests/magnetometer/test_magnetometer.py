"""Magnetometer model: frames, error chain, noise stream, saturation, quantisation, timing.

References are independent of the implementation: hand-rotated vectors,
the chain written out with explicit matrices, exact rational sample times,
the statistics of white noise and of a uniform quantisation error (LSB^2/12),
and NASA 42's ``(long)(x / Q + 0.5)`` rounding as the counter-example.
"""

from __future__ import annotations

import pathlib

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from oedipus_ros.magnetometer import Magnetometer, MagnetometerConfig, interpolate_attitude, noise_std_from_density, quantise, sample_indices, sample_times, standard_normals
from oedipus_ros.errors import ParameterError

B = 5.3e-5
ROT_X90 = Rotation.from_euler("x", 90, degrees=True).as_quat()  # body -> inertial
ROT_Z90 = Rotation.from_euler("z", 90, degrees=True).as_quat()


def random_quats(n: int, seed: int = 0) -> np.ndarray:
    return Rotation.random(n, random_state=seed).as_quat()


# -- frames and the deterministic chain ---------------------------------------------------------
def test_ideal_field_in_body_and_sensor_frames_by_hand():
    # Body rotated +90 deg about inertial x: body y points along inertial Z, so the field (Z)
    # reads (0, |B|, 0) in the body.
    mag = Magnetometer(MagnetometerConfig(field_strength=B))
    np.testing.assert_allclose(mag.body_field(ROT_X90), [[0.0, B, 0.0]], atol=1e-18)
    np.testing.assert_allclose(mag.ideal(ROT_X90), [[0.0, B, 0.0]], atol=1e-18)
    # Sensor rotated +90 deg about body z (sensor x = body y): the field reads along sensor x.
    mounted = Magnetometer(MagnetometerConfig(field_strength=B, mount=tuple(ROT_Z90)))
    np.testing.assert_allclose(mounted.ideal(ROT_X90), [[B, 0.0, 0.0]], atol=1e-18)
    # Identity attitude: the field along body z; a custom field direction is normalised.
    tilted = Magnetometer(MagnetometerConfig(field_inertial=(3.0, 0.0, 4.0), field_strength=B))
    np.testing.assert_allclose(tilted.ideal([0, 0, 0, 1.0]), [[0.6 * B, 0.0, 0.8 * B]], atol=1e-18)


def test_chain_matches_explicit_matrices_and_calibrate_inverts_it():
    M = np.array([[0.0, 0.01, -0.02], [0.005, 0.0, 0.015], [-0.01, 0.02, 0.0]])
    cfg = MagnetometerConfig(
        field_inertial=(0.1, -0.2, 1.0), field_strength=B, mount=tuple(Rotation.from_euler("zyx", [30, 10, -5], degrees=True).as_quat()),
        bias=(1e-7, -2e-7, 3e-7), scale_factor=(1.01, 0.98, 1.02), misalignment=tuple(map(tuple, M)),
    )
    mag = Magnetometer(cfg)
    q = random_quats(50)
    f = np.array([0.1, -0.2, 1.0]) / np.linalg.norm([0.1, -0.2, 1.0])
    C_NB = Rotation.from_quat(q).as_matrix()  # body -> inertial
    C_BS = Rotation.from_quat(cfg.mount).as_matrix()  # sensor -> body
    b_body = np.einsum("nji,j->ni", C_NB, B * f)  # C_NB^T (B f)
    b_sensor = b_body @ C_BS  # C_BS^T b_body
    expected = b_sensor @ (np.diag(cfg.scale_factor) @ (np.eye(3) + M)).T + np.array(cfg.bias)
    out = mag.measure(q)
    np.testing.assert_allclose(out, expected, rtol=0, atol=1e-19)
    np.testing.assert_allclose(mag.calibrate(out), mag.body_field(q), rtol=0, atol=1e-19)


# -- noise ----------------------------------------------------------------------------------------
def test_noise_statistics_per_axis():
    sig = np.array([1e-7, 2e-7, 5e-8])
    mag = Magnetometer(MagnetometerConfig(noise_std=tuple(sig), seed=11))
    n = 40_000
    e = mag.measure(np.tile([0, 0, 0, 1.0], (n, 1))) - mag.ideal([0, 0, 0, 1.0])
    np.testing.assert_allclose(e.std(axis=0), sig, rtol=0.02)  # std of a std estimate ~ 1/sqrt(2n) = 0.35 %
    assert np.all(np.abs(e.mean(axis=0)) < 5 * sig / np.sqrt(n))
    corr = np.corrcoef(e.T)
    assert np.abs(corr - np.eye(3)).max() < 5 / np.sqrt(n)


def test_standard_normal_stream_is_normal_and_counter_based():
    z = standard_normals(3, np.arange(30_000)).ravel()
    assert abs(z.mean()) < 5 / np.sqrt(z.size) and abs(z.std() - 1) < 0.01
    # Kurtosis of a normal is 3 (checks the tails, not only the variance).
    assert abs(np.mean(z**4) - 3.0) < 0.1
    # Sample k's triple depends on k only: any subset, in any order, draws the same values.
    k = np.array([29_999, 5, 6, 7, 0, 12_345])
    np.testing.assert_array_equal(standard_normals(3, k), standard_normals(3, np.arange(30_000))[k])


def test_same_seed_same_output_and_chunking_does_not_matter():
    cfg = MagnetometerConfig(noise_std=1e-7, lsb=1e-8, saturation=1e-4, seed=42)
    q = random_quats(100, seed=1)
    whole = Magnetometer(cfg).measure(q)
    chunked_sensor = Magnetometer(cfg)
    chunked = np.concatenate([chunked_sensor.measure(q[i : i + 10]) for i in range(0, 100, 10)])
    np.testing.assert_array_equal(whole, chunked)  # bit-identical
    assert chunked_sensor.next_index == 100
    # Explicit counters, out of order, from a fresh instance: the same values again.
    perm = np.random.default_rng(0).permutation(100)
    np.testing.assert_array_equal(Magnetometer(cfg).measure(q[perm], index=perm), whole[perm])
    # A replay resumed at sample 60 continues the same stream.
    resumed = Magnetometer(cfg)
    resumed.reset(60)
    np.testing.assert_array_equal(resumed.measure(q[60:]), whole[60:])
    # A different seed gives different noise.
    other = Magnetometer(MagnetometerConfig(noise_std=1e-7, lsb=1e-8, saturation=1e-4, seed=43)).measure(q)
    assert not np.array_equal(other, whole)


# -- saturation and quantisation ------------------------------------------------------------------
def test_saturation_clips_symmetrically_and_output_stays_on_the_code_grid():
    lsb, sat = 1e-7, 3.05e-5  # full scale not a multiple of the LSB
    mag = Magnetometer(MagnetometerConfig(field_strength=B, saturation=sat, lsb=lsb, noise_std=2e-7, seed=1))
    out = mag.measure(random_quats(5000, seed=2))
    assert np.abs(out).max() <= sat
    codes = out / lsb
    np.testing.assert_allclose(codes, np.round(codes), atol=1e-6)
    top = np.floor(sat / lsb) * lsb
    assert np.isclose(out.max(), top) and np.isclose(out.min(), -top)  # both rails reached
    # Without quantisation the rails are exactly +/- saturation.
    raw = Magnetometer(MagnetometerConfig(field_strength=B, saturation=sat)).measure(random_quats(2000, seed=3))
    assert raw.max() == sat and raw.min() == -sat


def test_quantiser_is_odd_and_rounds_half_away_from_zero():
    lsb = 1e-7
    x = np.random.default_rng(5).normal(0.0, 5 * lsb, 10_000)
    x = np.concatenate([x, np.arange(-5.5, 6.0, 1.0) * lsb])  # exact half-LSB points
    np.testing.assert_array_equal(quantise(-x, lsb), -quantise(x, lsb))
    np.testing.assert_allclose(quantise(np.array([0.5, -0.5, 1.5, -1.5, 0.49, -0.49]) * lsb, lsb),
                               np.array([1, -1, 2, -2, 0, 0]) * lsb, rtol=0, atol=1e-22)
    assert np.abs(quantise(x, lsb) - x).max() <= 0.5 * lsb * (1 + 1e-9)
    np.testing.assert_array_equal(quantise(x, 0.0), x)


def test_quantised_zero_mean_noise_stays_zero_mean_unlike_42():
    """NASA 42 computes (long)(x / Q + 0.5): truncation toward zero maps (-1.5, 0.5) LSB to 0 and
    biases negative inputs by +LSB/2. Ours must show no bias at a sensitivity that sees 42's."""
    lsb, n = 1e-7, 200_000
    x = np.random.default_rng(9).normal(0.0, 0.8 * lsb, n)
    se = 0.8 * lsb / np.sqrt(n)
    ours = quantise(x, lsb)
    assert abs(ours.mean()) < 5 * se
    forty_two = np.trunc(x / lsb + 0.5) * lsb
    assert forty_two.mean() > 50 * se  # the reference rule is visibly biased at this sensitivity
    # The whole sensor, a field component near zero: the quantised mean equals the true value.
    mag = Magnetometer(MagnetometerConfig(field_strength=B, noise_std=0.8 * lsb, lsb=lsb, seed=4))
    q = np.tile(ROT_X90, (n, 1))  # field along body y: x and z components are 0
    out = mag.measure(q)
    assert abs(out[:, 0].mean()) < 5 * se and abs(out[:, 2].mean()) < 5 * se


def test_covariance_rep145_diagonal_and_empirical():
    sig, lsb = np.array([1e-7, 1.5e-7, 0.7e-7]), 1e-7
    mag = Magnetometer(MagnetometerConfig(noise_std=tuple(sig), lsb=lsb, seed=8))
    cov = mag.covariance()
    np.testing.assert_allclose(cov, np.diag(sig**2 + lsb**2 / 12), rtol=1e-15)
    assert mag.covariance_row_major() == tuple(cov.ravel())
    n = 60_000
    q = random_quats(n, seed=6)
    e = mag.measure(q) - mag.ideal(q)
    emp = np.cov(e.T)
    np.testing.assert_allclose(np.diag(emp), np.diag(cov), rtol=0.03)  # se of a variance: sqrt(2/n) = 0.6 %
    s = np.sqrt(np.diag(cov))
    off = ~np.eye(3, dtype=bool)
    assert np.all(np.abs(emp[off]) < 5 * np.outer(s, s)[off] / np.sqrt(n))
    assert Magnetometer().covariance_row_major() == (0.0,) * 9  # ideal: REP 145 "unknown"


def test_noise_density_conversion():
    assert noise_std_from_density(1e-9, 200.0) == pytest.approx(1e-8)


# -- timing ------------------------------------------------------------------------------------------
def test_sample_grid_is_exact_and_partitions_consecutive_steps():
    k = sample_indices(0.3, 1.0, 10.0)  # 0.3 * 10 = 3.0000000000000004: still sample 3
    np.testing.assert_array_equal(k, np.arange(4, 11))
    np.testing.assert_array_equal(sample_indices(0.3, 1.0, 10.0, include_start=True), np.arange(3, 11))
    # Consecutive half-open steps neither repeat nor skip a sample, whatever dt.
    dt, rate = 0.37, 23.0
    steps = [sample_indices(i * dt, (i + 1) * dt, rate) for i in range(200)]
    np.testing.assert_array_equal(np.concatenate(steps), sample_indices(0.0, 200 * dt, rate))
    # No drift: a long run's times are exactly k / rate.
    t = sample_times(0.0, 800.0, 200.0, include_start=True)
    assert t.size == 160_001 and t[-1] == 800.0
    np.testing.assert_array_equal(t, np.arange(160_001) / 200.0)
    mag = Magnetometer(MagnetometerConfig(sample_rate=20.0))
    np.testing.assert_array_equal(mag.sample_times(0.0, 0.2), [0.05, 0.1, 0.15, 0.2])


def test_interpolated_attitude_of_a_uniform_spin_is_exact():
    w = 2 * np.pi * 0.71
    t = np.arange(0.0, 5.01, 0.1)
    q = Rotation.from_euler("z", (w * t)[:, None]).as_quat()
    tn = sample_times(0.0, 5.0, 23.0)
    qi = interpolate_attitude(t, q, tn)
    ang = (Rotation.from_quat(qi).inv() * Rotation.from_euler("z", (w * tn)[:, None])).magnitude()
    assert ang.max() < 1e-12
    with pytest.raises(ParameterError, match="t_new"):
        interpolate_attitude(t, q, [6.0])


# -- validation ----------------------------------------------------------------------------------
@pytest.mark.parametrize(
    "kwargs, field",
    [
        ({"field_inertial": (0.0, 0.0, 0.0)}, "field_inertial"),
        ({"field_inertial": (1.0, 2.0)}, "field_inertial"),
        ({"field_strength": 0.0}, "field_strength"),
        ({"field_strength": float("nan")}, "field_strength"),
        ({"mount": (0.0, 0.0, 0.0, 2.0)}, "mount"),
        ({"bias": (1.0, float("inf"), 0.0)}, "bias"),
        ({"scale_factor": 0.0}, "scale_factor"),
        ({"misalignment": ((0.1, 0, 0), (0, 0, 0), (0, 0, 0))}, "misalignment"),
        ({"misalignment": ((0, 0.5, 0), (0, 0, 0), (0, 0, 0))}, "misalignment"),
        ({"noise_std": -1e-9}, "noise_std"),
        ({"saturation": 0.0}, "saturation"),
        ({"lsb": -1e-7}, "lsb"),
        ({"lsb": 1e-4, "saturation": 5e-5}, "lsb"),
        ({"sample_rate": 0.0}, "sample_rate"),
        ({"seed": -1}, "seed"),
        ({"seed": 1.5}, "seed"),
    ],
)
def test_config_errors_name_the_field(kwargs, field):
    with pytest.raises(ParameterError, match=field):
        MagnetometerConfig(**kwargs)


def test_input_errors_name_the_argument():
    mag = Magnetometer()
    with pytest.raises(ParameterError, match="quat"):
        mag.measure(np.zeros((3, 3)))
    with pytest.raises(ParameterError, match="index"):
        mag.measure(random_quats(3), index=[0, 1])
    with pytest.raises(ParameterError, match="index"):
        mag.measure(random_quats(2), index=[-1, 0])
    with pytest.raises(ParameterError, match="t1"):
        sample_indices(1.0, 0.0, 10.0)


def test_core_modules_do_not_import_ros():
    root = pathlib.Path(__file__).resolve().parents[2] / "oedipus_ros"
    for sub in ("magnetometer", "coning"):
        for path in (root / sub).glob("*.py"):
            assert "rclpy" not in path.read_text(), path
