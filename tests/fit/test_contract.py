"""One contract suite over every calibrator (scikit-learn's estimator checks, in small).

Each case is a calibrator factory and the data its ``fit`` takes: raw samples alone, or
raw samples with their known attitudes (the seed's first method).
"""

from __future__ import annotations

import numpy as np
import pytest

from rumbo import EllipsoidCalibrator, OrientationCalibrator, SphereCalibrator
from rumbo.errors import InputError, NotFittedError
from rumbo.fit.interference import InterferenceCalibrator
from rumbo.fit.motion import MotionCalibrator
from rumbo.model import Calibration
from rumbo.sim import SEED_TABLE_POSES_DEG, Gyroscope, Magnetometer, Motors, simulate_recording

SENSOR = Magnetometer(hard_iron=(20.0, -50.0, 10.0), scale=(1.0, 1.1, 0.9), gain=4.0, noise=0.5)
FIELD_NED = [17.44, -3.02, -14.79]  # µT, Montevideo 2012

CASES = {
    "sphere": (lambda: SphereCalibrator(), "free"),
    "sphere-refined": (
        lambda: SphereCalibrator(estimator="li-griffiths", refine=True, field_strength=23.0, units="uT"),
        "free",
    ),
    "sphere-robust": (lambda: SphereCalibrator(robust="biweight"), "free"),
    "ellipsoid": (lambda: EllipsoidCalibrator(), "free"),
    "cholesky": (lambda: EllipsoidCalibrator(matrix="cholesky"), "free"),
    "diagonal": (lambda: EllipsoidCalibrator(shape="diagonal"), "free"),
    "refined": (lambda: EllipsoidCalibrator(estimator="li-griffiths", refine=True), "free"),
    "magneto": (lambda: EllipsoidCalibrator(outlier_rejection="magneto"), "free"),
    "robust-huber": (lambda: EllipsoidCalibrator(robust="huber"), "free"),
    "orientations": (lambda: OrientationCalibrator(field_ned=FIELD_NED, units="uT"), "poses"),
    "orientations-offset": (
        lambda: OrientationCalibrator(field_ned=FIELD_NED, units="uT", estimate_heading_offset=True),
        "poses",
    ),
    "interference": (lambda: InterferenceCalibrator(), "motors"),
    "interference-sphere": (lambda: InterferenceCalibrator(shape="sphere", source="throttle"), "motors"),
    "motion": (lambda: MotionCalibrator(), "gyroscope"),
}


@pytest.fixture(scope="module")
def data() -> dict[str, tuple[np.ndarray, ...]]:
    free = simulate_recording(SENSOR, n=600, seed=42).magnetometer
    table = simulate_recording(SENSOR, n=18 * 10, attitude="table", field_ned=FIELD_NED, seed=43)
    poses = np.repeat(np.array(SEED_TABLE_POSES_DEG), 10, axis=0)
    motors = simulate_recording(SENSOR, n=600, motors=Motors(field_per_ampere=(0.5, -0.3, 0.2)), seed=44)
    turning = simulate_recording(SENSOR, n=600, attitude="tumble", gyroscope=Gyroscope(bias=(0.01, 0.0, 0.0)), seed=45)
    return {
        "free": (free,),
        "poses": (table.magnetometer, poses),
        "motors": (motors.magnetometer, motors.current),
        "gyroscope": (turning.magnetometer, turning.gyroscope, turning.time),
    }


@pytest.fixture(params=sorted(CASES))
def case(request, data):
    factory, kind = CASES[request.param]
    return factory, data[kind]


def test_init_stores_parameters_unchanged(case):
    factory, _ = case
    calibrator = factory()
    params = calibrator.get_params()
    assert type(calibrator)(**params).get_params() == params
    assert not [name for name in vars(calibrator) if name.endswith("_")]


def test_fit_returns_self_and_sets_calibration(case):
    factory, args = case
    calibrator = factory()
    assert calibrator.fit(*args) is calibrator
    assert isinstance(calibrator.calibration_, Calibration)


def test_unfitted_use_raises_not_fitted(case):
    factory, args = case
    with pytest.raises(NotFittedError) as info:
        factory().transform(args[0])
    assert isinstance(info.value, ValueError) and isinstance(info.value, AttributeError)


def test_fit_does_not_mutate_input(case):
    factory, args = case
    before = [a.copy() for a in args]
    factory().fit(*args)
    for array, copy in zip(args, before):
        np.testing.assert_array_equal(array, copy)


def test_refit_forgets_previous_fit(case):
    factory, args = case
    calibrator = factory().fit(*args)
    shifted = (args[0] + 1000.0, *args[1:])
    calibrator.fit(*shifted)
    fresh = factory().fit(*shifted)
    assert calibrator.calibration_.allclose(fresh.calibration_)


def test_nan_is_rejected(case):
    factory, args = case
    bad = args[0].copy()
    bad[3, 1] = np.nan
    with pytest.raises(InputError, match="NaN"):
        factory().fit(bad, *args[1:])


def test_lists_float32_and_ints_give_the_same_fit(case):
    factory, args = case
    rounded = np.round(args[0])
    reference = factory().fit(rounded, *args[1:]).calibration_
    for variant in (rounded.astype(np.float32), rounded.astype(int), rounded.tolist()):
        rest = [a.tolist() for a in args[1:]]
        assert factory().fit(variant, *rest).calibration_.allclose(reference, rtol=1e-9)


def test_transform_equals_calibration_apply(case):
    factory, args = case
    calibrator = factory().fit(*args)
    # the motors' field also needs each sample's source (a gyroscope and times are the fit's only)
    used = args if len(args) == 2 and np.ndim(args[-1]) == 1 else args[:1]
    np.testing.assert_array_equal(calibrator.transform(*used), calibrator.calibration_.apply(*used))


def test_set_params_rejects_unknown_names(case):
    factory, _ = case
    with pytest.raises(InputError, match="no setting"):
        factory().set_params(colour="red")
