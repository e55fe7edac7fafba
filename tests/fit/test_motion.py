"""The calibration from motion (rumbo.fit.motion) on simulated logs with known truth: it is
consistent (no error that grows with the noise's variance), finds the gyroscope's bias and
the magnetometer's mounting (every right-angle one), works with partial and planar motion
where an ellipsoid is undetermined, and says where the sensor's own field changed."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from rumbo.errors import DegenerateDataError, InputError
from rumbo.fit import EllipsoidCalibrator
from rumbo.fit.changes import field_changes
from rumbo.fit.motion import MotionCalibrator, _linear, motion_pairs
from rumbo.fit.select import choose_method
from rumbo.fit.uncertainty import fit_uncertainty
from rumbo.mounting import ORIENTATIONS, mounting_of, orientation_matrix
from rumbo.sim import Gyroscope, Magnetometer, simulate_recording

GYRO_BIAS = np.array([0.01, -0.02, 0.005])
SENSOR = dict(hard_iron=(30.0, -12.0, 4.0), scale=(1.1, 0.9, 1.0), misalignment_deg=(0.0, 0.0, 90.0))


def _record(noise=0.5, n=3000, seed=0, attitude="tumble", **sensor):
    errors = {**SENSOR, **sensor}
    return simulate_recording(
        Magnetometer(noise=noise, **errors),
        n=n,
        attitude=attitude,
        gyroscope=Gyroscope(bias=GYRO_BIAS, noise=0.002),
        seed=seed,
    )


def _unit_k(matrix):
    return matrix / np.linalg.norm(matrix)


def _errors(noise, seeds, linear=False):
    offsets, matrices = [], []
    for seed in seeds:
        rec = _record(noise=noise, seed=seed)
        if linear:
            pairs = motion_pairs(rec.magnetometer, rec.gyroscope - GYRO_BIAS, rec.time)
            k, c, _ = _linear(rec.magnetometer, pairs)
            offset = np.linalg.solve(k, c)
        else:
            fit = MotionCalibrator().fit(rec.magnetometer, rec.gyroscope, rec.time)
            k, offset = fit.calibration_.soft_iron_matrix, fit.calibration_.hard_iron_offset
        offsets.append(offset - rec.truth.hard_iron_offset)
        matrices.append((_unit_k(k) - _unit_k(rec.truth.soft_iron_matrix)).ravel())
    return np.array(offsets), np.array(matrices)


@pytest.mark.parametrize("noise", [0.5, 2.0, 4.0])
def test_consistent_at_every_noise_level(noise):
    """The mean error over independent logs is within its own standard error at every noise
    level (the field is 23 µT: 4 µT is a very noisy sensor): no σ² bias."""
    offsets, matrices = _errors(noise, range(100, 108))
    for errors in (offsets, matrices):
        mean, standard = errors.mean(axis=0), errors.std(axis=0, ddof=1) / np.sqrt(len(errors))
        assert np.all(np.abs(mean) < 4.0 * standard + 1e-4 * noise), (mean, standard)


def test_the_linear_start_alone_is_biased_by_the_noise():
    """What the maximum-likelihood step removes: the prototype's least squares leans with σ²."""
    matrices = _errors(6.0, range(100, 106), linear=True)[1]
    mean, standard = matrices.mean(axis=0), matrices.std(axis=0, ddof=1) / np.sqrt(len(matrices))
    assert np.max(np.abs(mean) / standard) > 3.0


def test_finds_the_gyroscope_bias_and_the_offset():
    rec = _record(noise=0.3)
    fit = MotionCalibrator().fit(rec.magnetometer, rec.gyroscope, rec.time)
    bias_standard = np.sqrt(np.diag(fit.covariance_)[12:15])
    assert np.all(np.abs(fit.gyroscope_bias_ - GYRO_BIAS) < 4.0 * bias_standard + 1e-4)
    assert np.all(bias_standard < 2e-3)
    np.testing.assert_allclose(fit.calibration_.hard_iron_offset, rec.truth.hard_iron_offset, atol=0.1)
    calibrated = fit.transform(rec.magnetometer)
    truth = rec.truth.apply(rec.magnetometer)
    angle = np.degrees(np.arccos(np.clip(np.sum(_unit(calibrated) * _unit(truth), axis=1), -1, 1)))
    assert np.sqrt(np.mean(angle**2)) < 0.3  # the field comes out in the gyroscope's frame


def _unit(v):
    return v / np.linalg.norm(v, axis=1, keepdims=True)


@pytest.mark.parametrize("number", sorted(ORIENTATIONS))
def test_every_right_angle_mounting_is_found(number):
    rotation = orientation_matrix(number)
    fine = Rotation.from_euler("xyz", [1.0, -2.0, 0.5], degrees=True).as_matrix()
    misalignment = Rotation.from_matrix(rotation @ fine).as_rotvec(degrees=True)
    rec = _record(noise=0.3, n=2000, seed=number, misalignment_deg=misalignment, scale=(1.0, 1.0, 1.0))
    fit = MotionCalibrator().fit(rec.magnetometer, rec.gyroscope, rec.time)
    mounting = mounting_of(fit.calibration_.soft_iron_matrix)
    np.testing.assert_allclose(orientation_matrix(mounting.orientation), rotation, atol=1e-9)
    true_fine = np.degrees(Rotation.from_matrix(fine).magnitude())
    assert abs(mounting.residual_deg - true_fine) < 0.3


def test_vehicle_motion_determines_what_an_ellipsoid_cannot():
    """A vehicle's turning flight (tilts within ±30°): the ellipsoid's offset is uncertain to
    several percent of the field, the motion's to about one."""
    rec = _record(noise=0.3, attitude="flight", seed=1)
    motion = MotionCalibrator().fit(rec.magnetometer, rec.gyroscope, rec.time)
    ellipsoid = EllipsoidCalibrator().fit(rec.magnetometer)
    assert fit_uncertainty(ellipsoid, rec.magnetometer, model="ellipsoid").offset_std_percent > 4.0
    assert fit_uncertainty(motion, rec.magnetometer, model="motion").offset_std_percent < 2.5
    np.testing.assert_allclose(motion.calibration_.hard_iron_offset, rec.truth.hard_iron_offset, atol=0.6)


def test_planar_motion_fits_the_plane_and_says_the_vertical_is_free():
    t = np.arange(3000) / 50.0
    yaw = 200.0 * np.sin(2 * np.pi * t / 40.0) + 30.0 * t
    attitude = Rotation.from_euler("ZYX", np.column_stack([yaw, 0 * t, 0 * t]), degrees=True)
    rec = _record(noise=0.3, attitude=attitude, seed=1)
    fit = MotionCalibrator().fit(rec.magnetometer, rec.gyroscope, rec.time)
    # The heading in the plane is determined (the offset's parametrisation is not: rows of K
    # may lean along the plane's normal, which the data never leave)
    calibrated, truth = fit.transform(rec.magnetometer), rec.truth.apply(rec.magnetometer)
    heading = np.degrees(np.arctan2(calibrated[:, 1], calibrated[:, 0]) - np.arctan2(truth[:, 1], truth[:, 0]))
    heading = (heading + 180.0) % 360.0 - 180.0
    assert np.std(heading) < 0.5
    standard = np.sqrt(np.diag(fit.covariance_)[9:12])
    assert standard[2] > 5.0  # the offset along the turning axis: not determined, and said so
    assert fit_uncertainty(fit, rec.magnetometer, model="motion").offset_std_percent > 10.0


def test_refuses_a_log_that_does_not_turn_or_has_no_gyroscope():
    rec = _record(n=500)
    with pytest.raises(DegenerateDataError, match="turning"):
        MotionCalibrator().fit(rec.magnetometer, np.zeros_like(rec.gyroscope), rec.time)
    with pytest.raises(InputError, match="gyroscope"):
        MotionCalibrator().fit(rec.magnetometer)


def test_a_magnet_attached_midway_is_found_to_the_second():
    rec = _record(noise=0.3, n=6000, scale=(1.0, 1.0, 1.0), misalignment_deg=(0.0, 0.0, 0.0))
    samples = rec.magnetometer.copy()
    attached = (rec.time >= 40.0) & (rec.time < 80.0)
    samples[attached] += [8.0, -5.0, 10.0]  # a magnet on the board: 14 µT in a 23 µT field
    changes = field_changes(samples, rec.gyroscope, rec.time)
    assert changes.changed
    assert np.allclose(changes.times_s, [40.0, 80.0], atol=1.0)
    assert changes.largest_configuration() == changes.parts[0].configuration
    assert not field_changes(rec.magnetometer, rec.gyroscope, rec.time).changed


def test_auto_chooses_motion_for_a_mounted_magnetometer_and_identity_for_a_calibrated_one():
    mounted = _record(noise=0.3, hard_iron=(0.0, 0.0, 0.0), scale=(1.0, 1.0, 1.0))
    choice = choose_method(mounted.magnetometer, gyroscope=mounted.gyroscope, time=mounted.time)
    assert choice.method == "motion" and choice.criterion == "kinematic"
    plain = _record(noise=0.3, hard_iron=(0.0, 0.0, 0.0), scale=(1.0, 1.0, 1.0), misalignment_deg=(0.0, 0.0, 0.0))
    assert choose_method(plain.magnetometer, gyroscope=plain.gyroscope, time=plain.time).method == "identity"


def test_auto_takes_the_motion_fit_on_a_vehicle_flight():
    """Tilts within ±30°: the ellipsoid is undetermined and the sphere 4° off; the motion fit's
    offset is known to under 2 % and its held-out turn is the best."""
    rec = _record(noise=0.3, attitude="flight", seed=3, n=6000, misalignment_deg=(0.0, 0.0, 0.0))
    assert choose_method(rec.magnetometer, gyroscope=rec.gyroscope, time=rec.time).method == "motion"
