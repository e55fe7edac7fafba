"""One contract suite over every calibrator (scikit-learn's estimator checks, in small)."""

from __future__ import annotations

import numpy as np
import pytest

from rumbo import EllipsoidCalibrator, SphereCalibrator
from rumbo.errors import InputError, NotFittedError
from rumbo.model import Calibration
from rumbo.simulate import Magnetometer, simulate_recording

CALIBRATORS = [
    lambda: SphereCalibrator(),
    lambda: SphereCalibrator(refine=True, field_strength=23.0, units="uT"),
    lambda: EllipsoidCalibrator(),
    lambda: EllipsoidCalibrator(matrix="cholesky"),
    lambda: EllipsoidCalibrator(shape="diagonal"),
    lambda: EllipsoidCalibrator(refine=True),
    lambda: EllipsoidCalibrator(outlier_rejection="magneto"),
]
IDS = ["sphere", "sphere-refined", "ellipsoid", "cholesky", "diagonal", "refined", "magneto"]

SENSOR = Magnetometer(hard_iron=(20.0, -50.0, 10.0), scale=(1.0, 1.1, 0.9), gain=4.0, noise=0.5)


@pytest.fixture(scope="module")
def samples() -> np.ndarray:
    return simulate_recording(SENSOR, n=600, seed=42).magnetometer


@pytest.fixture(params=CALIBRATORS, ids=IDS)
def calibrator(request):
    return request.param()


def test_init_stores_parameters_unchanged(calibrator):
    params = calibrator.get_params()
    clone = type(calibrator)(**params)
    assert clone.get_params() == params
    assert not [name for name in vars(calibrator) if name.endswith("_")]


def test_fit_returns_self_and_sets_calibration(calibrator, samples):
    assert calibrator.fit(samples) is calibrator
    assert isinstance(calibrator.calibration_, Calibration)
    assert calibrator.n_samples_ <= len(samples)


def test_unfitted_use_raises_not_fitted(calibrator, samples):
    with pytest.raises(NotFittedError) as info:
        calibrator.transform(samples)
    assert isinstance(info.value, ValueError) and isinstance(info.value, AttributeError)


def test_fit_does_not_mutate_input(calibrator, samples):
    before = samples.copy()
    calibrator.fit(samples)
    np.testing.assert_array_equal(samples, before)


def test_refit_forgets_previous_fit(calibrator, samples):
    calibrator.fit(samples)
    shifted = samples + 1000.0
    calibrator.fit(shifted)
    fresh = type(calibrator)(**calibrator.get_params()).fit(shifted)
    assert calibrator.calibration_.allclose(fresh.calibration_)


def test_nan_is_rejected(calibrator, samples):
    bad = samples.copy()
    bad[3, 1] = np.nan
    with pytest.raises(InputError, match="NaN"):
        calibrator.fit(bad)


def test_lists_float32_and_ints_give_the_same_fit(calibrator, samples):
    reference = type(calibrator)(**calibrator.get_params()).fit(np.round(samples)).calibration_
    for variant in (np.round(samples).astype(np.float32), np.round(samples).astype(int), np.round(samples).tolist()):
        fitted = type(calibrator)(**calibrator.get_params()).fit(variant).calibration_
        assert fitted.allclose(reference, rtol=1e-9)


def test_transform_equals_calibration_apply(calibrator, samples):
    calibrator.fit(samples)
    np.testing.assert_array_equal(calibrator.transform(samples), calibrator.calibration_.apply(samples))


def test_set_params_rejects_unknown_names(calibrator):
    with pytest.raises(InputError, match="no setting"):
        calibrator.set_params(colour="red")
