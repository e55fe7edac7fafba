"""Quality numbers: the seed's sphere fit, coverage on an equal-area partition, verdicts."""

from __future__ import annotations

import numpy as np
import pytest

from rumbo import EllipsoidCalibrator
from rumbo.assess.coverage import SphereCells, coverage_fraction
from rumbo.assess.quality import assess, fit_sphere
from rumbo.model import Calibration
from rumbo.sim import Magnetometer, simulate_recording


def unit_vectors(rng, n):
    v = rng.normal(size=(n, 3))
    return v / np.linalg.norm(v, axis=1, keepdims=True)


def test_sphere_fit_closed_form(rng):
    points = 3.0 * unit_vectors(rng, 500) + [1.0, -2.0, 0.5]
    fit = fit_sphere(points)
    np.testing.assert_allclose(fit.centre, [1.0, -2.0, 0.5], atol=1e-12)
    assert fit.radius == pytest.approx(3.0, abs=1e-12)
    assert abs(fit.radius_error_mean) < 1e-12 and fit.radius_error_std < 1e-12


def test_sphere_fit_statistics_follow_the_noise(rng):
    sigma = 0.01
    points = unit_vectors(rng, 20000) * (1 + sigma * rng.normal(size=(20000, 1)))
    fit = fit_sphere(points)
    assert fit.radius_error_std == pytest.approx(sigma, rel=0.05)  # 20000 samples: std known to ~0.5 %
    assert abs(fit.radius_error_mean) < 5 * sigma / np.sqrt(20000)


@pytest.mark.parametrize("n", [2, 3, 12, 100, 400])
def test_partition_cells_have_equal_area(n, rng):
    cells = SphereCells(n)
    assert sum(cells.counts) == n
    samples = 2000 * n
    counts = cells.occupancy(rng.normal(size=(samples, 3)))
    expected = samples / n
    # each count is binomial: 6 standard deviations over n cells keeps false alarms ~1e-9·n
    assert np.all(np.abs(counts - expected) < 6 * np.sqrt(expected))


def test_coverage_of_hemisphere_and_point(rng):
    v = rng.normal(size=(50000, 3))
    assert coverage_fraction(v[v[:, 2] > 0]) == pytest.approx(0.5, abs=0.06)  # cells straddle the equator
    assert coverage_fraction(np.tile([1.0, 0.0, 0.0], (10, 1))) == pytest.approx(0.01)


def test_good_calibration_gets_good_verdict():
    sensor = Magnetometer(hard_iron=(30, -40, 10), scale=(1, 1.05, 0.95), gain=5, noise=0.5)
    rec = simulate_recording(sensor, n=2000, seed=1)
    cal = EllipsoidCalibrator().fit(rec.magnetometer).calibration_
    quality = assess(cal, rec.magnetometer)
    assert quality.verdict == "good" and not quality.warnings
    assert quality.coverage_fraction > 0.95
    assert quality.sphere.radius == pytest.approx(1.0, abs=1e-3)


def test_poor_coverage_and_wrong_calibration_are_flagged():
    sensor = Magnetometer(hard_iron=(30, -40, 10), gain=5, noise=0.5)
    rec = simulate_recording(sensor, n=2000, attitude="vehicle", max_tilt_deg=10, seed=1)
    cal = EllipsoidCalibrator().fit(rec.magnetometer).calibration_
    quality = assess(cal, rec.magnetometer)
    assert quality.verdict == "poor"
    assert any("cover only" in warning and "--method sphere" in warning for warning in quality.warnings)
    wrong = Calibration([0.0, 0.0, 0.0], np.eye(3) / 115.0)  # ignores the 50-count offset
    verdict = assess(wrong, simulate_recording(sensor, n=2000, seed=2).magnetometer)
    assert verdict.verdict == "poor"
    assert any("off the origin" in warning for warning in verdict.warnings)
    assert any("varies by" in warning for warning in verdict.warnings)
