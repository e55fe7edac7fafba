"""The calibration from motion's reported uncertainty covers its true error (the Monte Carlo
of tests/assess/test_uncertainty_coverage.py, for rumbo.fit.motion): over simulated tumbling
logs at three noise levels, the truth lies within the reported 1σ of each offset component
and gyroscope-bias component in about 68 % of cases and within 2σ in about 95 %."""

from __future__ import annotations

import functools

import numpy as np
import pytest

from rumbo.fit.motion import MotionCalibrator
from rumbo.fit.uncertainty import fit_uncertainty
from rumbo.sim import Gyroscope, Magnetometer, simulate_recording

NOISES = (0.3, 1.0, 3.0)
SEEDS = 14  # 3 noises × 14 seeds × 6 parameters = 252 z-scores
GYRO_BIAS = np.array([0.01, -0.02, 0.005])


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
            mapped = fit_uncertainty(fit, rec.magnetometer, model="motion").offset_std
            np.testing.assert_allclose(mapped, standard[9:12], rtol=1e-6)
            out.append(np.concatenate([offset, bias]))
    return np.abs(np.array(out))


@pytest.mark.parametrize("columns", [slice(0, 3), slice(3, 6)], ids=["offset", "gyroscope-bias"])
def test_reported_sigma_covers_the_truth(columns):
    z = z_scores()[:, columns].ravel()
    assert 0.58 <= np.mean(z <= 1.0) <= 0.82
    assert np.mean(z <= 2.0) >= 0.9
