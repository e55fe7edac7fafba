"""Parameter covariance and expected heading error (rumbo.assess.uncertainty) against Monte Carlo over simulated recordings."""

from __future__ import annotations

import functools

import numpy as np
import pytest

from rumbo.assess.uncertainty import expected_heading_error
from rumbo.errors import InputError
from rumbo.fit import EllipsoidCalibrator, SphereCalibrator
from rumbo.fit.uncertainty import bootstrap_covariance, fit_uncertainty, parameter_covariance
from rumbo.sim import Magnetometer, simulate_recording

# A symmetric distortion (scale only), so the truth's K is the symmetric form rumbo fits
# and heading errors against the truth measure the fit alone.
SENSOR = Magnetometer(hard_iron=[30.0, -10.0, 5.0], scale=[1.0, 1.1, 0.9], noise=0.5)
RUNS = 40
INCLINATION = 60.0


def level_headings(inclination_deg: float) -> tuple[np.ndarray, np.ndarray]:
    """Body-frame unit fields of a level board at 36 headings, and those headings (deg)."""
    i, h = np.radians(inclination_deg), np.radians(np.arange(0.0, 360.0, 10.0))
    field = np.column_stack([np.cos(i) * np.cos(h), -np.cos(i) * np.sin(h), np.full_like(h, np.sin(i))])
    return field, np.degrees(h)


@functools.cache
def monte_carlo(attitude: str):
    """Offsets, predicted offset stds, heading errors and predicted heading errors over RUNS recordings."""
    field, headings = level_headings(INCLINATION)
    offsets, predicted, errors, predicted_heading = [], [], [], []
    for seed in range(RUNS):
        rec = simulate_recording(SENSOR, n=1000, attitude=attitude, max_tilt_deg=60.0, seed=seed)
        fit = EllipsoidCalibrator().fit(rec.magnetometer)
        calibration = fit.calibration_
        spread = fit_uncertainty(fit, rec.magnetometer, model="ellipsoid")
        offsets.append(calibration.hard_iron_offset)
        predicted.append(spread.offset_std)
        raw = field @ np.linalg.inv(rec.truth.soft_iron_matrix).T + rec.truth.hard_iron_offset
        c = calibration.apply(raw)
        error = np.degrees(np.arctan2(-c[:, 1], c[:, 0])) - headings
        errors.append((error + 180.0) % 360.0 - 180.0)
        if seed < 5:
            predicted_heading.append(expected_heading_error(calibration, spread, INCLINATION).rms_deg)
    return np.array(offsets), np.array(predicted), np.array(errors), np.array(predicted_heading)


@pytest.mark.parametrize("attitude", ["sphere", "vehicle"])
def test_offset_std_matches_monte_carlo(attitude):
    offsets, predicted, _, _ = monte_carlo(attitude)
    actual = offsets.std(axis=0, ddof=1)
    # A standard deviation from 40 runs is known to ±1/sqrt(2·39) ≈ 11 %; allow 3 of those.
    np.testing.assert_allclose(predicted.mean(axis=0), actual, rtol=0.35)


@pytest.mark.parametrize("attitude", ["sphere", "vehicle"])
def test_expected_heading_error_matches_monte_carlo(attitude):
    _, _, errors, predicted = monte_carlo(attitude)
    actual = float(np.sqrt(np.mean(np.square(errors))))
    # RMS over 40 runs × 36 headings (headings within a run are correlated, so ~40·3
    # independent values: ±7 %), and 400 draws in the prediction (±4 %); allow 25 %.
    assert predicted.mean() == pytest.approx(actual, rel=0.25)


def test_bootstrap_agrees_with_the_estimators_own_covariance():
    rec = simulate_recording(SENSOR, n=1000, seed=11)
    fit = EllipsoidCalibrator().fit(rec.magnetometer)
    own = fit_uncertainty(fit, rec.magnetometer, model="ellipsoid")
    bootstrap = bootstrap_covariance(rec.magnetometer, fit, resamples=100, seed=1)
    # 100 resamples estimate a standard deviation to ±7 %; allow 3 of those.
    np.testing.assert_allclose(bootstrap.offset_std, own.offset_std, rtol=0.25)
    assert (bootstrap.method, own.method) == ("bootstrap", "als")


def test_the_radial_jacobian_agrees_where_the_fit_is_unbiased():
    # On a whole sphere the radial residual's Jacobian and ALS's covariance estimate the same
    # spread (they differ on partial coverage, where only ALS's covers the error).
    rec = simulate_recording(SENSOR, n=3000, seed=12)
    fit = EllipsoidCalibrator().fit(rec.magnetometer)
    jacobian = parameter_covariance(rec.magnetometer, fit.calibration_)
    own = fit_uncertainty(fit, rec.magnetometer, model="ellipsoid")
    np.testing.assert_allclose(jacobian.offset_std, own.offset_std, rtol=0.25)


def test_sphere_heading_error_closed_form():
    # With the sphere model only the offset moves the heading: a horizontal offset error δ
    # turns a level heading by δ⊥ / H, so the RMS over headings is sqrt((σx² + σy²) / 2) / (F cos I).
    rec = simulate_recording(Magnetometer(hard_iron=[5.0, 3.0, -2.0], noise=0.5), n=300, seed=2)
    calibration = SphereCalibrator().fit(rec.magnetometer).calibration_
    spread = parameter_covariance(rec.magnetometer, calibration, model="sphere")
    for inclination in (0.0, 45.0, 70.0):
        radius = 1.0 / np.linalg.norm(calibration.soft_iron_matrix[0])
        expected = np.degrees(np.sqrt(np.mean(spread.offset_std[:2] ** 2)) / (radius * np.cos(np.radians(inclination))))
        # 2000 draws: the RMS is estimated to about ±3 %.
        error = expected_heading_error(calibration, spread, inclination, draws=2000)
        assert error.rms_deg == pytest.approx(expected, rel=0.1)
        assert error.deg < error.deg_95


def test_sphere_model_has_only_offset_and_radius_free():
    rec = simulate_recording(Magnetometer(noise=0.5), n=300, seed=2)
    calibration = SphereCalibrator().fit(rec.magnetometer).calibration_
    spread = parameter_covariance(rec.magnetometer, calibration, model="sphere")
    assert np.linalg.matrix_rank(spread.covariance) == 4
    with pytest.raises(InputError, match="unknown model"):
        parameter_covariance(rec.magnetometer, calibration, model="cube")
    with pytest.raises(InputError, match="inclination_deg"):
        expected_heading_error(calibration, spread, 90.0)


class Flaky(SphereCalibrator):
    """A sphere fit that fails on every ``period``-th refit after the first fit."""

    calls = 0
    period = 2

    def fit(self, samples):
        type(self).calls += 1
        if type(self).calls > 1 and type(self).calls % type(self).period == 0:
            from rumbo.errors import DegenerateDataError

            raise DegenerateDataError("simulated failure")
        return super().fit(samples)


def test_bootstrap_skips_resamples_that_cannot_be_fitted():
    rec = simulate_recording(Magnetometer(hard_iron=[5.0, 3.0, -2.0], noise=0.5), n=300, seed=2)
    Flaky.calls, Flaky.period = 0, 2  # half of the 40 refits fail: enough remain
    fit = Flaky().fit(rec.magnetometer)
    spread = bootstrap_covariance(rec.magnetometer, fit, resamples=40, seed=0)
    assert np.isfinite(spread.offset_std).all()
    Flaky.calls, Flaky.period = 0, 1  # every refit fails
    from rumbo.errors import DegenerateDataError

    with pytest.raises(DegenerateDataError, match="only 0 of 40 resampled logs could be fitted"):
        bootstrap_covariance(rec.magnetometer, Flaky().fit(rec.magnetometer), resamples=40, seed=0)
