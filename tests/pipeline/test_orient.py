"""rumbo.pipeline.orient, the heading path as one call, against the simulator's known attitude
(scipy's Rotation gives the oracle's yaw): calibrations applied, the motors' field removed,
the filter chosen, declination, and notes returned rather than printed."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from rumbo.errors import InputError
from rumbo.io import SensorLog
from rumbo.model import Calibration
from rumbo.orientation.fused import fuse
from rumbo.pipeline import OrientationSettings, compare_in_motion, orient
from rumbo.sim import Accelerometer, Gyroscope, Magnetometer, simulate_recording

FIELD_NED = (18.0, -3.0, -15.0)  # µT: declination atan2(-3, 18) = -9.46°
DECLINATION = float(np.degrees(np.arctan2(FIELD_NED[1], FIELD_NED[0])))
SENSOR = Magnetometer(hard_iron=[30.0, -12.0, 4.0], scale=[1.1, 0.95, 1.02], noise=0.0)


def recording(n: int = 400, gyroscope: bool = False, **options):
    return simulate_recording(
        options.pop("sensor", SENSOR),
        n=n,
        attitude="vehicle",
        field_ned=FIELD_NED,
        accelerometer=Accelerometer(noise=0.0),
        gyroscope=Gyroscope() if gyroscope else None,
        rate_hz=100.0,
        seed=5,
        **options,
    )


def yaw_deg(rotation: Rotation) -> np.ndarray:
    return rotation.as_euler("ZYX", degrees=True)[:, 0]


def wrapped(degrees: np.ndarray) -> np.ndarray:
    return (np.asarray(degrees) + 180.0) % 360.0 - 180.0


def test_the_per_sample_heading_is_the_attitudes_yaw_less_the_declination():
    rec = recording()
    result = orient(SensorLog(rec.magnetometer, accelerometer=rec.accelerometer), OrientationSettings(rec.truth))
    assert result.method == "none" and result.notes == () and result.warnings == ()
    error = wrapped(result.orientation.heading_deg - (yaw_deg(rec.attitude) - DECLINATION))
    assert np.abs(error).max() < 1e-6  # noiseless sensors and the true calibration: exact to rounding


def test_a_declination_gives_the_true_heading():
    rec = recording()
    settings = OrientationSettings(rec.truth, declination_deg=DECLINATION)
    columns = orient(SensorLog(rec.magnetometer, accelerometer=rec.accelerometer), settings).orientation.columns()
    assert np.abs(wrapped(columns["true_heading_deg"] - yaw_deg(rec.attitude))).max() < 1e-6


def test_a_log_with_a_gyroscope_and_times_is_fused_with_vqf_by_default():
    pytest.importorskip("vqf")
    rec = recording(gyroscope=True)
    log = SensorLog(rec.magnetometer, accelerometer=rec.accelerometer, gyroscope=rec.gyroscope, time=rec.time)
    result = orient(log, OrientationSettings(rec.truth))
    assert result.method == "vqf"
    direct = fuse(rec.gyroscope, rec.accelerometer, rec.truth.apply(rec.magnetometer), time=rec.time, method="vqf")
    np.testing.assert_array_equal(result.orientation.quaternion, direct.quaternion)
    assert any("unit is not known" in note for note in result.notes)  # counts: 1 g taken from the data


def test_the_accelerometer_calibration_is_applied_before_use():
    rec = recording()
    distortion = Calibration(hard_iron_offset=np.zeros(3), soft_iron_matrix=np.diag([1.2, 0.9, 1.05]))
    skewed = distortion.apply(rec.accelerometer) + [0.05, -0.02, 0.01]  # raw = D a + o
    undo = Calibration(
        hard_iron_offset=np.array([0.05, -0.02, 0.01]),
        soft_iron_matrix=np.linalg.inv(distortion.soft_iron_matrix),
        sensor="accelerometer",
    )
    log = SensorLog(rec.magnetometer, accelerometer=skewed)
    plain = orient(log, OrientationSettings(rec.truth)).orientation.heading_deg
    fixed = orient(log, OrientationSettings(rec.truth, accelerometer_calibration=undo))
    truth = yaw_deg(rec.attitude) - DECLINATION
    np.testing.assert_allclose(fixed.accelerometer, rec.accelerometer, atol=1e-12)
    assert np.abs(wrapped(fixed.orientation.heading_deg - truth)).max() < 1e-6
    assert np.abs(wrapped(plain - truth)).max() > 1.0  # the check can fail: uncorrected, it errs


def test_the_motors_field_is_removed_and_unknown_current_rows_are_nan_with_a_warning(capsys):
    rec = recording()
    per_ampere = np.array([0.4, -0.2, 0.6])
    current = np.linspace(1.0, 30.0, len(rec.magnetometer))
    raw = rec.magnetometer + current[:, None] * per_ampere
    current[:10] = np.nan
    calibration = dataclasses.replace(rec.truth, interference=per_ampere, interference_source="current")
    log = SensorLog(raw, accelerometer=rec.accelerometer, current=current)
    result = orient(log, OrientationSettings(calibration))
    heading = result.orientation.heading_deg
    assert np.isnan(heading[:10]).all()
    assert np.abs(wrapped(heading[10:] - (yaw_deg(rec.attitude)[10:] - DECLINATION))).max() < 1e-6
    assert result.warnings[0] == (
        "10 of 400 samples have no known battery current: the motors' field cannot be removed there, so they are "
        "left out (nan in per-sample outputs)"
    )
    assert "10 of 400 samples set to NaN" in result.warnings[1]  # and the heading says which it could not compute
    assert capsys.readouterr() == ("", "")  # the library never prints


def test_a_log_in_another_unit_is_converted_with_a_note():
    rec = recording()
    calibration = dataclasses.replace(rec.truth, raw_units="uT")
    log = SensorLog(
        rec.magnetometer * 10.0, accelerometer=rec.accelerometer, magnetometer_units="mgauss", source="a.csv"
    )
    result = orient(log, OrientationSettings(calibration))
    assert result.notes == ("a.csv: the magnetometer converted from mgauss to uT, the calibration's raw unit",)
    assert np.abs(wrapped(result.orientation.heading_deg - (yaw_deg(rec.attitude) - DECLINATION))).max() < 1e-6


@pytest.mark.parametrize(
    ("settings", "message"),
    [
        ({"filter": "fusion", "causal": True}, "--causal applies to --filter vqf"),
        ({"filter": "madgwick"}, "unknown filter 'madgwick'"),
        ({"accelerometer_calibration": Calibration(np.zeros(3), np.eye(3))}, "not an accelerometer's"),
    ],
)
def test_settings_that_cannot_work_are_one_clear_error(settings, message):
    rec = recording(n=20)
    with pytest.raises(InputError, match=message):
        orient(SensorLog(rec.magnetometer, accelerometer=rec.accelerometer), OrientationSettings(rec.truth, **settings))


def test_a_log_without_an_accelerometer_or_gyroscope_says_what_is_missing():
    rec = recording(n=20)
    with pytest.raises(InputError, match="has no accelerometer"):
        orient(SensorLog(rec.magnetometer, source="m.csv"), OrientationSettings(rec.truth))
    log = SensorLog(rec.magnetometer, accelerometer=rec.accelerometer, time=rec.time)
    with pytest.raises(InputError, match="has no gyroscope"):
        orient(log, OrientationSettings(rec.truth, filter="vqf"))


def test_in_motion_the_calibration_is_measured_against_the_reference():
    rec = recording(n=2000)
    reference = rec.attitude.as_quat()[:, [3, 0, 1, 2]]  # w, x, y, z: body FRD to NED
    log = SensorLog(rec.magnetometer, accelerometer=rec.accelerometer, attitude=reference, attitude_reference=True)
    motion = compare_in_motion(log, OrientationSettings(rec.truth))
    assert set(motion.errors) == {"none"}
    calibrated, raw = motion.errors["none"]["calibrated"], motion.errors["none"]["raw"]
    assert (
        calibrated.heading_rms_deg < 1e-6 and abs(calibrated.heading_offset_deg + DECLINATION) < 1e-6
    )  # magnetic - true
    assert raw.heading_rms_deg > 1.0  # the hard iron, uncorrected
