"""The calibration from motion's reported uncertainty covers its true error (the Monte Carlo
of tests/assess/test_uncertainty_coverage.py, for rumbo.fit.motion): over simulated tumbling
logs at three noise levels, the truth lies within the reported 1σ of each offset component
and gyroscope-bias component in about 68 % of cases and within 2σ in about 95 %, and the true
heading error of a level board (rotation of K included) within the reported 68 % and 95 %
bounds as often."""

from __future__ import annotations

import functools

import numpy as np
import pytest

from rumbo.assess.uncertainty import expected_heading_error
from rumbo.fit.motion import MotionCalibrator
from rumbo.fit.uncertainty import fit_uncertainty
from rumbo.sim import Gyroscope, Magnetometer, simulate_recording

NOISES = (0.3, 1.0, 3.0)
SEEDS = 14  # 3 noises × 14 seeds × 6 parameters = 252 z-scores
GYRO_BIAS = np.array([0.01, -0.02, 0.005])
INCLINATION_DEG = 60.0


def _true_heading_error(calibration, truth) -> float:
    """RMS heading error (deg) over 36 headings of a level board, against the true calibration."""
    inclination, psi = np.radians(INCLINATION_DEG), np.radians(np.arange(0.0, 360.0, 10.0))
    field = np.column_stack(
        [np.cos(inclination) * np.cos(psi), -np.cos(inclination) * np.sin(psi), np.full_like(psi, np.sin(inclination))]
    )
    calibrated = calibration.apply(field @ np.linalg.inv(truth.soft_iron_matrix).T + truth.hard_iron_offset)
    error = np.degrees(np.arctan2(-calibrated[:, 1], calibrated[:, 0]) - np.arctan2(-field[:, 1], field[:, 0]))
    return float(np.sqrt(np.mean(((error + 180.0) % 360.0 - 180.0) ** 2)))


@functools.cache
def z_scores() -> np.ndarray:
    out = []
    for k, noise in enumerate(NOISES):
        for seed in range(SEEDS):
            sensor = Magnetometer(
                hard_iron=(30.0, -12.0, 4.0), scale=(1.1, 0.9, 1.0), misalignment_deg=(5.0, 0.0, 90.0), noise=noise
            )
            rec = simulate_recording(
                sensor,
                n=2000,
                attitude="tumble",
                gyroscope=Gyroscope(bias=GYRO_BIAS, noise=0.002),
                seed=500 + 50 * k + seed,
            )
            fit = MotionCalibrator().fit(rec.magnetometer, rec.gyroscope, rec.time)
            standard = np.sqrt(np.diag(fit.covariance_))
            offset = (fit.calibration_.hard_iron_offset - rec.truth.hard_iron_offset) / standard[9:12]
            bias = (fit.gyroscope_bias_ - GYRO_BIAS) / standard[12:15]
            # the ellipsoid parameters the trust checks read give the same offset error
            spread = fit_uncertainty(fit, rec.magnetometer, model="motion")
            np.testing.assert_allclose(spread.offset_std, standard[9:12], rtol=1e-6)
            reported = expected_heading_error(fit.calibration_, spread, INCLINATION_DEG)
            true = _true_heading_error(fit.calibration_, rec.truth)
            out.append(np.concatenate([np.abs(offset), np.abs(bias), [true <= reported.deg, true <= reported.deg_95]]))
    return np.array(out)


@pytest.mark.parametrize("columns", [slice(0, 3), slice(3, 6)], ids=["offset", "gyroscope-bias"])
def test_reported_sigma_covers_the_truth(columns):
    z = z_scores()[:, columns].ravel()
    assert 0.58 <= np.mean(z <= 1.0) <= 0.82
    assert np.mean(z <= 2.0) >= 0.9


def test_reported_heading_error_covers_the_truth():
    within_68, within_95 = z_scores()[:, 6], z_scores()[:, 7]
    assert 0.55 <= np.mean(within_68) <= 0.85
    assert np.mean(within_95) >= 0.88
