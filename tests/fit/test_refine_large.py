"""Geometric refinement of large logs: LM on a balanced subsample, then full-data Gauss–Newton."""

import numpy as np
import pytest

from rumbo import EllipsoidCalibrator, SphereCalibrator
from rumbo.fit import refine
from rumbo.sim import Magnetometer, simulate_recording

NOISE = 2.0  # counts per axis
SENSOR = Magnetometer(hard_iron=(33.0, -120.0, 5.0), scale=(1.0, 1.04, 0.885), gain=9.2, noise=NOISE)
N = 100_000  # > 2 × refine.SUBSAMPLE: the subsampled path


def centre_error_floor(n):
    # Smallest standard error of a centre coordinate from n samples with per-axis noise NOISE
    # on a whole sphere (sigma * sqrt(3 / n)); partial coverage only makes it larger, so
    # 1 % of it is a strict bound for "the same optimum".
    return NOISE * np.sqrt(3.0 / n)


@pytest.mark.parametrize("attitude", ["sphere", "vehicle"])
@pytest.mark.parametrize("calibrator", [EllipsoidCalibrator, SphereCalibrator])
def test_subsampled_refinement_reaches_the_full_optimum(attitude, calibrator, monkeypatch):
    x = simulate_recording(SENSOR, n=N, seed=4, attitude=attitude).magnetometer
    fast = calibrator(estimator="li-griffiths", refine=True).fit(x)
    monkeypatch.setattr(refine, "SUBSAMPLE", 10**9)  # LM on every sample: the unoptimised fit
    full = calibrator(estimator="li-griffiths", refine=True).fit(x)
    fast_offset, full_offset = fast.calibration_.hard_iron_offset, full.calibration_.hard_iron_offset
    assert np.abs(fast_offset - full_offset).max() < 0.01 * centre_error_floor(N)
    assert np.allclose(fast.calibration_.soft_iron_matrix, full.calibration_.soft_iron_matrix, rtol=1e-5)
    if attitude == "sphere" and calibrator is EllipsoidCalibrator:
        # and against the simulator's truth: within 5 standard errors
        assert np.abs(fast_offset - SENSOR.hard_iron).max() < 5 * centre_error_floor(N)


def test_balanced_subsample_spreads_over_directions():
    rng = np.random.default_rng(0)
    y = rng.normal(size=(200_000, 3))
    y[:150_000, 2] = np.abs(y[:150_000, 2])  # three quarters of the log in the upper half
    picked = refine.balanced_subsample(y, 20_000)
    assert 15_000 < picked.size < 25_000
    upper = np.mean(y[picked, 2] > 0)
    assert 0.4 < upper < 0.6  # the balance of directions, not of the log (0.875)
    assert np.unique(picked).size == picked.size
