"""Never a wrong answer in silence: the result checks of rumbo.fit.checks, and refusals that say what motion is missing."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from rumbo.cli import main
from rumbo.errors import (
    DegenerateDataError,
    FieldStrengthError,
    ImplausibleResultError,
    MirrorImageError,
    NotAnEllipsoidError,
)
from rumbo.fit import EllipsoidCalibrator, SphereCalibrator
from rumbo.fit.checks import MAX_AXIS_RATIO, check_calibration, check_ellipsoid
from rumbo.fit.quadric import Ellipsoid
from rumbo.io import write_delimited
from rumbo.model import Calibration
from rumbo.sim import Magnetometer, simulate_recording


def test_mirror_image_is_refused():
    mirrored = Calibration(np.zeros(3), np.diag([1.0, -1.0, 1.0]))
    with pytest.raises(MirrorImageError, match="mirrors the sensor frame"):
        check_calibration(mirrored)
    check_calibration(Calibration(np.zeros(3), np.diag([1.0, 2.0, 3.0])))


def test_non_finite_and_non_ellipsoids_are_refused():
    with pytest.raises(ImplausibleResultError, match="non-finite"):
        check_ellipsoid(Ellipsoid(np.array([np.nan, 0.0, 0.0]), np.eye(3)), "counts")
    with pytest.raises(NotAnEllipsoidError, match="not positive definite"):
        check_ellipsoid(Ellipsoid(np.zeros(3), np.diag([1.0, 1.0, -1.0])), "counts")


def test_absurd_axis_ratio_is_refused():
    ratio = 2 * MAX_AXIS_RATIO
    with pytest.raises(ImplausibleResultError, match=f"factor of {ratio:.3g} "):
        check_ellipsoid(Ellipsoid(np.zeros(3), np.diag([1.0, 1.0, ratio**-2])), "counts")
    with pytest.raises(ImplausibleResultError, match=r"factor of 1e\+150 "):  # not 151 digits
        check_ellipsoid(Ellipsoid(np.zeros(3), np.diag([1.0, 1.0, 1e-300])), "counts")
    check_ellipsoid(Ellipsoid(np.zeros(3), np.diag([1.0, 1.0, 0.5])), "counts")


def test_field_strength_in_the_wrong_unit_is_refused():
    # Montevideo's 23 µT field recorded in nT (gain 1000) but labelled µT: 23 000 "µT".
    rec = simulate_recording(Magnetometer(gain=1000.0, noise=5.0), n=500, seed=0)
    with pytest.raises(FieldStrengthError, match=r"2.31e\+04 uT, outside the 8–200 uT"):
        EllipsoidCalibrator(raw_units="uT").fit(rec.magnetometer)
    with pytest.raises(FieldStrengthError, match="probably not gauss"):
        SphereCalibrator(raw_units="gauss").fit(rec.magnetometer)
    fit = EllipsoidCalibrator(raw_units="nT").fit(rec.magnetometer)
    assert fit.calibration_.raw_units == "nT"
    EllipsoidCalibrator(raw_units="counts").fit(rec.magnetometer)  # unknown unit: not checked


def one_axis_rotation(n: int = 500) -> np.ndarray:
    """The board turned on a table about its vertical axis only."""
    yaw = Rotation.from_euler("z", np.linspace(0.0, 720.0, n)[:, None], degrees=True)
    rec = simulate_recording(Magnetometer(hard_iron=[30.0, -10.0, 4.0], noise=0.1), attitude=yaw, seed=0)
    return rec.magnetometer


def test_one_axis_rotation_is_refused_naming_the_missing_motion():
    with pytest.raises(DegenerateDataError, match="turned about one axis only; also tilt it"):
        EllipsoidCalibrator().fit(one_axis_rotation())
    with pytest.raises(DegenerateDataError, match="one axis only"):
        EllipsoidCalibrator(robust="biweight").fit(one_axis_rotation())


@pytest.mark.parametrize(
    "samples, message",
    [
        (one_axis_rotation(), "turned about one axis only; also tilt it"),
        (
            np.random.default_rng(0).normal(size=(5, 3)),
            "5 samples; at least 10 are needed (record more orientations: turn the sensor nose up and down",
        ),
    ],
    ids=["one-axis", "five-samples"],
)
def test_cli_refuses_with_one_line(tmp_path, capsys, samples, message):
    log = tmp_path / "log.csv"
    write_delimited(log, {"mx": samples[:, 0], "my": samples[:, 1], "mz": samples[:, 2]})
    output = tmp_path / "cal.json"
    status = main(["fit", str(log), "--robust", "-o", str(output)])
    err = capsys.readouterr().err
    assert status == 2
    assert err.count("\n") == 1 and err.startswith("rumbo: error: ")
    assert message in err
    assert not output.exists()


@pytest.mark.parametrize("value", [5.0, 1e99, -3e-90, 123456.789])
@pytest.mark.parametrize("calibrator", [EllipsoidCalibrator, SphereCalibrator])
def test_identical_samples_at_any_magnitude_are_one_point(value, calibrator):
    # Found by make fuzz: 35 samples of 1e99 left rounding-level covariance that a unit
    # re-scaling blew up (LAPACK then failed to converge) instead of "one point".
    with pytest.raises(DegenerateDataError, match="all samples are the same vector"):
        calibrator().fit(np.full((35, 3), value))
    x = np.full((35, 3), value)
    x[:, 0] += np.arange(35) * abs(value) * 1e-13  # a spread below rounding of the samples' size
    with pytest.raises(DegenerateDataError, match="same vector|along a line"):
        calibrator().fit(x)
