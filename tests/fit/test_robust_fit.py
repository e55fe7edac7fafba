"""Robust fitting (rumbo.fit.robust and the calibrators' ``robust`` setting) against the simulator's truth."""

from __future__ import annotations

import functools

import numpy as np
import pytest

from rumbo.errors import InputError
from rumbo.fit import EllipsoidCalibrator, SphereCalibrator
from rumbo.fit.quadric import Ellipsoid, fit_full_moments
from rumbo.fit.robust import LOSSES, REJECTION_LIMIT, loss_weights, radial_residuals, robust_fit
from rumbo.sim import SEED_MAGNETOMETER, Magnetometer, simulate_recording
from rumbo.sim.faults import near_magnet, segment

N = 3000
SEEDS = range(5)


@functools.cache
def magnet_case(seed: int, contiguous: bool):
    """10 % of the samples with the field 30 % stronger (a stray field of 0.3 B along B)."""
    attitude = "tumble" if contiguous else "sphere"
    clean = simulate_recording(SEED_MAGNETOMETER, n=N, attitude=attitude, seed=seed)
    rng = np.random.default_rng(seed + 1000)
    where = segment(N, 0.1, start=rng.uniform(0.0, 0.9)) if contiguous else rng.choice(N, N // 10, replace=False)
    disturbed = near_magnet(clean, SEED_MAGNETOMETER, where=where, disturbance_ned=0.3 * clean.field_ned, seed=seed)
    bad = np.zeros(N, dtype=bool)
    bad[where] = True
    return clean, disturbed, bad


def rms_offset_error(contiguous: bool, settings: dict, disturbed_log: bool) -> float:
    errors = []
    for seed in SEEDS:
        clean, disturbed, _ = magnet_case(seed, contiguous)
        samples = disturbed.magnetometer if disturbed_log else clean.magnetometer
        fit = EllipsoidCalibrator(**settings).fit(samples)
        errors.append(np.linalg.norm(fit.calibration_.hard_iron_offset - clean.truth.hard_iron_offset))
    return float(np.sqrt(np.mean(np.square(errors))))


@pytest.mark.parametrize("contiguous", [False, True], ids=["scattered", "one-segment"])
def test_acceptance_robust_within_twice_clean_plain_several_fold_worse(contiguous):
    # The acceptance: robust within 2x of the clean fit's error, plain several-fold worse.
    # Five seeds: the RMS over 5 x 3 offset components is known to about ±20 %, so 2x is a real bound.
    clean = rms_offset_error(contiguous, {}, disturbed_log=False)
    robust = rms_offset_error(contiguous, {"robust": "biweight"}, disturbed_log=True)
    plain = rms_offset_error(contiguous, {}, disturbed_log=True)
    assert robust <= 2.0 * clean
    assert plain >= 4.0 * clean


def test_biweight_rejects_exactly_the_disturbed_samples():
    clean, disturbed, bad = magnet_case(0, contiguous=True)
    fit = EllipsoidCalibrator(robust="biweight").fit(disturbed.magnetometer)
    # 30 % of the field is ~30 noise standard deviations of the radius: every disturbed sample
    # is rejected; a clean one is beyond 4.685 sigma with probability 3e-6, so none of 2700 is.
    assert np.array_equal(~fit.inlier_mask_, bad)
    assert fit.rejected_fraction_ == pytest.approx(0.1)
    assert "robust-biweight" in fit.calibration_.method


@pytest.mark.parametrize("loss", LOSSES)
def test_clean_data_robust_equals_plain_within_noise(loss):
    rec = simulate_recording(SEED_MAGNETOMETER, n=N, attitude="sphere", seed=7)
    plain = EllipsoidCalibrator().fit(rec.magnetometer).calibration_
    robust = EllipsoidCalibrator(robust=loss).fit(rec.magnetometer)
    # Offsets of both fits scatter by ~0.07 counts (2 counts noise, 3000 samples); they
    # share the data, so they differ by far less than that.
    assert np.abs(robust.calibration_.hard_iron_offset - plain.hard_iron_offset).max() < 0.07
    assert robust.rejected_fraction_ < 0.002


def test_sphere_calibrator_robust():
    sensor = Magnetometer(hard_iron=[40.0, -10.0, 5.0], noise=0.3)
    rec = simulate_recording(sensor, n=N, seed=2)
    bad = near_magnet(rec, sensor, where=slice(0, 300), disturbance_ned=0.3 * rec.field_ned, seed=2)
    plain = SphereCalibrator().fit(bad.magnetometer)
    robust = SphereCalibrator(robust="biweight").fit(bad.magnetometer)
    error = lambda fit: np.linalg.norm(fit.calibration_.hard_iron_offset - rec.truth.hard_iron_offset)  # noqa: E731
    # 0.3 noise on a 23-unit field, 2700 clean samples: offset std ≈ 0.3·sqrt(3/2700) ≈ 0.01
    assert error(robust) < 0.05 < error(plain)
    assert robust.rejected_fraction_ == pytest.approx(0.1)
    assert robust.n_samples_ == 2700


def test_robust_setting_follows_the_estimator_contract():
    calibrator = EllipsoidCalibrator(robust="cauchy")
    assert calibrator.get_params()["robust"] == "cauchy"
    assert "robust='cauchy'" in repr(calibrator)
    with pytest.raises(InputError, match="robust must be None or one of biweight"):
        EllipsoidCalibrator(robust="tukey").fit(np.random.default_rng(0).normal(size=(50, 3)))
    with pytest.raises(InputError, match="robust must be"):
        SphereCalibrator(robust=True).fit(np.random.default_rng(0).normal(size=(50, 3)))
    samples = simulate_recording(SEED_MAGNETOMETER, n=200, seed=1).magnetometer
    before = samples.copy()
    EllipsoidCalibrator(robust="biweight").fit(samples)
    assert np.array_equal(samples, before)


def test_magneto_rule_is_still_selectable_and_named():
    _, disturbed, _ = magnet_case(0, contiguous=False)
    fit = EllipsoidCalibrator(outlier_rejection="magneto").fit(disturbed.magnetometer)
    assert "magneto-2sigma" in fit.calibration_.method
    assert 0.0 < fit.rejected_fraction_ < 0.2


def test_weights_and_residuals_closed_forms():
    z = np.array([0.0, 1.0, 2.0, REJECTION_LIMIT, 10.0])
    biweight = [1.0, (1 - (1 / 4.685) ** 2) ** 2, (1 - (2 / 4.685) ** 2) ** 2, 0.0, 0.0]
    np.testing.assert_allclose(loss_weights(z, "biweight"), biweight)
    np.testing.assert_allclose(loss_weights(z, "cauchy"), 1.0 / (1.0 + (z / 2.385) ** 2))
    ellipsoid = Ellipsoid(centre=np.array([1.0, 0.0, 0.0]), shape=np.diag([1.0, 0.25, 1.0]))
    np.testing.assert_allclose(radial_residuals(np.array([[2.0, 0, 0], [1.0, 4.0, 0]]), ellipsoid), [0.0, 1.0])


def test_robust_fit_needs_enough_good_samples():
    from rumbo.errors import DegenerateDataError

    x = np.random.default_rng(0).normal(size=(12, 3))
    with pytest.raises(DegenerateDataError, match="fewer than 20 samples"):
        robust_fit(x, fit_full_moments, min_samples=20)
