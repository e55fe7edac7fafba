"""Recovery of known distortions from simulated data, with tolerances from the noise.

Error model (whole-sphere coverage, N samples, per-axis noise sigma on a field of radius
R): a radial residual's sensitivity to the centre along an axis is u_i with E[u_i²] = 1/3,
so the centre's standard error is sigma·sqrt(3/N); to a diagonal shape term (relative)
it is u_i²/2 with E[u_i⁴/4] = 1/20, giving (sigma/R)·sqrt(20/N); to an off-diagonal
term u_i u_j with E[u_i² u_j²] = 1/15, giving (sigma/R)·sqrt(15/N). Quantisation adds
1/12 count² of variance. Tests allow 5 standard errors (false-alarm rate ~1e-6 each).
"""

from __future__ import annotations

import numpy as np
import pytest

from rumbo import EllipsoidCalibrator, SphereCalibrator
from rumbo.errors import DegenerateDataError, InputError, NotAnEllipsoidError
from rumbo.sim import Magnetometer, simulate_recording

SIGMAS = 5.0
DISTORTED = Magnetometer(
    hard_iron=(33.0, -120.0, 5.0),
    scale=(1.0, 1.04, 0.885),
    nonorthogonality_deg=(0.8, -0.6, 1.1),
    misalignment_deg=(1.2, -1.8, 2.5),
    gain=9.2,
    noise=2.0,
    quantise=True,
)


def effective_noise(sensor: Magnetometer) -> float:
    return float(np.sqrt(sensor.noise**2 + (1 / 12 if sensor.quantise else 0.0)))


def field_radius(sensor: Magnetometer, recording) -> float:
    return float(np.mean(np.linalg.norm(recording.magnetometer - np.asarray(sensor.hard_iron), axis=1)))


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_sphere_recovers_hard_iron(seed):
    sensor = Magnetometer(hard_iron=(150.0, -80.0, 40.0), gain=10.0, noise=3.0, quantise=True)
    rec = simulate_recording(sensor, n=2000, seed=seed)
    fit = SphereCalibrator().fit(rec.magnetometer)
    tolerance = SIGMAS * effective_noise(sensor) * np.sqrt(3 / 2000)
    np.testing.assert_allclose(fit.calibration_.hard_iron_offset, sensor.hard_iron, atol=tolerance)
    radius = field_radius(sensor, rec)
    assert fit.radius_ == pytest.approx(radius, abs=SIGMAS * effective_noise(sensor) / np.sqrt(2000))


@pytest.mark.parametrize("seed", [1, 2, 3])
@pytest.mark.parametrize("refine", [False, True])
def test_full_ellipsoid_recovers_offset_and_shape(seed, refine):
    n = 3000
    rec = simulate_recording(DISTORTED, n=n, seed=seed)
    fit = (EllipsoidCalibrator(estimator="li-griffiths", refine=True) if refine else EllipsoidCalibrator()).fit(
        rec.magnetometer
    )
    sigma = effective_noise(DISTORTED)
    np.testing.assert_allclose(
        fit.calibration_.hard_iron_offset, DISTORTED.hard_iron, atol=SIGMAS * sigma * np.sqrt(3 / n) * 1.2
    )
    # the shape A = KᵀK is what an ellipsoid determines; compare it relative to its size
    truth = rec.truth.soft_iron_matrix.T @ rec.truth.soft_iron_matrix
    fitted = fit.calibration_.soft_iron_matrix.T @ fit.calibration_.soft_iron_matrix
    relative = (fitted - truth) / np.sqrt(np.outer(np.diag(truth), np.diag(truth)))
    noise_ratio = sigma / field_radius(DISTORTED, rec)
    diagonal_tolerance = SIGMAS * 2 * noise_ratio * np.sqrt(20 / n)  # A ∝ K², so twice the relative error
    off_diagonal_tolerance = SIGMAS * 2 * noise_ratio * np.sqrt(15 / n)
    assert np.all(np.abs(np.diag(relative)) < diagonal_tolerance)
    assert np.all(np.abs(relative[~np.eye(3, dtype=bool)]) < off_diagonal_tolerance)


def test_symmetric_form_adds_no_rotation_and_cholesky_is_upper_triangular():
    rec = simulate_recording(DISTORTED, n=2000, seed=5)
    symmetric = EllipsoidCalibrator(matrix="symmetric").fit(rec.magnetometer)
    cholesky = EllipsoidCalibrator(matrix="cholesky").fit(rec.magnetometer)
    k_sym, k_chol = symmetric.calibration_.soft_iron_matrix, cholesky.calibration_.soft_iron_matrix
    np.testing.assert_allclose(k_sym, k_sym.T, atol=1e-15)
    assert symmetric.rotation_deg_ == pytest.approx(0.0, abs=1e-6)
    np.testing.assert_array_equal(np.tril(k_chol, -1), 0.0)
    np.testing.assert_allclose(k_chol.T @ k_chol, k_sym.T @ k_sym, rtol=1e-10)
    assert cholesky.rotation_deg_ > 0.1


def test_diagonal_recovers_axis_aligned_distortion():
    sensor = Magnetometer(hard_iron=(-40.0, 10.0, 70.0), scale=(1.1, 0.95, 0.9), gain=5.0, noise=1.0)
    rec = simulate_recording(sensor, n=3000, seed=7)
    fit = EllipsoidCalibrator(shape="diagonal").fit(rec.magnetometer)
    k = fit.calibration_.soft_iron_matrix
    np.testing.assert_array_equal(k - np.diag(np.diag(k)), 0.0)
    np.testing.assert_allclose(fit.calibration_.hard_iron_offset, sensor.hard_iron, atol=SIGMAS * np.sqrt(3 / 3000))
    np.testing.assert_allclose(
        np.diag(k), np.diag(rec.truth.soft_iron_matrix), rtol=SIGMAS * (1 / 100) * np.sqrt(20 / 3000)
    )


def test_fit_is_translation_equivariant():
    rec = simulate_recording(DISTORTED, n=800, seed=9)
    shift = np.array([5000.0, -3000.0, 12000.0])
    a = EllipsoidCalibrator().fit(rec.magnetometer).calibration_
    b = EllipsoidCalibrator().fit(rec.magnetometer + shift).calibration_
    np.testing.assert_allclose(b.hard_iron_offset, a.hard_iron_offset + shift, rtol=1e-9)
    np.testing.assert_allclose(b.soft_iron_matrix, a.soft_iron_matrix, rtol=1e-7)


def test_vehicle_tilt_keeps_radial_error_at_the_noise():
    """The issue's case: a vehicle that only tilts ±30°; centred fit keeps the calibrated
    magnitude error at the noise level on the data it saw (noise ratio ≈ 1 %)."""
    rec = simulate_recording(DISTORTED, n=3000, attitude="vehicle", seed=11)
    fit = EllipsoidCalibrator().fit(rec.magnetometer)
    radius = np.linalg.norm(fit.transform(rec.magnetometer), axis=1)
    noise_ratio = effective_noise(DISTORTED) / field_radius(DISTORTED, rec)
    assert np.sqrt(np.mean((radius - 1) ** 2)) < 1.1 * noise_ratio


def test_field_strength_sets_units_and_radius():
    rec = simulate_recording(DISTORTED, n=1000, seed=2)
    fit = EllipsoidCalibrator(field_strength=23.06, units="uT").fit(rec.magnetometer)
    radius = np.linalg.norm(fit.transform(rec.magnetometer), axis=1)
    assert radius.mean() == pytest.approx(23.06, rel=1e-3)
    assert fit.calibration_.units == "uT"


def ring(n: int, rng: np.random.Generator) -> np.ndarray:
    angle = rng.uniform(0, 2 * np.pi, n)
    return np.column_stack([200 * np.cos(angle), 200 * np.sin(angle), 0.5 * rng.normal(size=n)]) + [30, -100, 10]


@pytest.mark.parametrize(
    "calibrator", [SphereCalibrator(), EllipsoidCalibrator(), EllipsoidCalibrator(shape="diagonal")]
)
def test_rotation_about_one_axis_is_refused(calibrator, rng):
    with pytest.raises(DegenerateDataError, match="one axis"):
        calibrator.fit(ring(500, rng))


def test_line_and_point_are_refused(rng):
    line = np.outer(rng.normal(size=100), [1.0, 2.0, 3.0]) + 0.001 * rng.normal(size=(100, 3))
    with pytest.raises(DegenerateDataError, match="line"):
        EllipsoidCalibrator().fit(line)
    with pytest.raises(DegenerateDataError, match="same vector"):
        EllipsoidCalibrator().fit(np.tile([1.0, 2.0, 3.0], (50, 1)))


def test_too_few_samples_are_refused(rng):
    with pytest.raises(InputError, match="at least 10"):
        EllipsoidCalibrator().fit(rng.normal(size=(9, 3)))


def test_hyperboloid_is_not_an_ellipsoid(rng):
    u = rng.uniform(-2, 2, 2000)
    angle = rng.uniform(0, 2 * np.pi, 2000)
    radius = np.sqrt(1 + u**2)  # x² + y² − z² = 1
    points = np.column_stack([radius * np.cos(angle), radius * np.sin(angle), u])
    with pytest.raises(NotAnEllipsoidError, match="hyperboloid"):
        EllipsoidCalibrator().fit(points)
    with pytest.raises(NotAnEllipsoidError, match="hyperboloid"):
        EllipsoidCalibrator(shape="diagonal").fit(points)


def test_magneto_rejection_drops_outliers():
    rec = simulate_recording(DISTORTED, n=1000, seed=4)
    raw = rec.magnetometer.copy()
    raw[:20] += 1000.0  # a burst far beyond the field's magnitude
    fit = EllipsoidCalibrator(outlier_rejection="magneto").fit(raw)
    assert not fit.inlier_mask_[:20].any()
    assert fit.n_samples_ < 1000


from hypothesis import given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402
from scipy.spatial.transform import Rotation  # noqa: E402


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), shift=st.lists(st.floats(-1e4, 1e4), min_size=3, max_size=3))
def test_fit_is_equivariant_under_rotation_and_translation(seed, shift):
    """Rotating the raw samples by Q and shifting them by t rotates and shifts the ellipsoid:
    b' = Q b + t and, for the symmetric form, K' = Q K Qᵀ."""
    rec = simulate_recording(DISTORTED, n=400, seed=seed % 1000)
    q = Rotation.random(random_state=seed).as_matrix()
    moved = rec.magnetometer @ q.T + np.asarray(shift)
    a = EllipsoidCalibrator().fit(rec.magnetometer).calibration_
    b = EllipsoidCalibrator().fit(moved).calibration_
    np.testing.assert_allclose(
        b.hard_iron_offset, q @ a.hard_iron_offset + shift, atol=1e-6 * (1 + np.abs(shift).max())
    )
    np.testing.assert_allclose(b.soft_iron_matrix, q @ a.soft_iron_matrix @ q.T, atol=1e-8)


def test_missing_cap_recording_still_recovers_offset():
    rec = simulate_recording(DISTORTED, n=3000, attitude="cap", cap_deg=60, seed=2)
    fit = EllipsoidCalibrator().fit(rec.magnetometer)
    # a quarter of the attitudes (those within 60° of upside down) are missing, so the centre's
    # standard error grows along the cap's axis: allow 1.5× the whole-sphere value (20 seeds
    # measured 1.1×)
    tolerance = 1.5 * SIGMAS * effective_noise(DISTORTED) * np.sqrt(3 / 3000)
    np.testing.assert_allclose(fit.calibration_.hard_iron_offset, DISTORTED.hard_iron, atol=tolerance)


@pytest.mark.parametrize("n", [10, 100, 1500])
def test_exact_noise_free_ellipsoid_is_recovered_exactly(n, rng):
    """On exact data the Li–Griffiths solution is the null vector of the reduced scatter
    (eigenvalue zero up to rounding); it must be chosen, not refused."""
    u = rng.normal(size=(n, 3))
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    fit = EllipsoidCalibrator().fit(u * [100.0, 90.0, 80.0] + [20.0, -5.0, 3.0])
    np.testing.assert_allclose(fit.calibration_.hard_iron_offset, [20.0, -5.0, 3.0], atol=1e-9)
    np.testing.assert_allclose(fit.calibration_.soft_iron_matrix, np.diag([1 / 100, 1 / 90, 1 / 80]), atol=1e-12)
