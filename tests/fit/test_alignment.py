"""Gravity- and pose-aided alignment against the simulator's truth."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from rumbo.earth.geomag import field
from rumbo.errors import DegenerateDataError, InputError
from rumbo.fit import EllipsoidCalibrator
from rumbo.fit.alignment import align_to_gravity, align_to_poses, check_accelerometer, static_mask
from rumbo.io import read_log
from rumbo.model import Calibration
from rumbo.sim import Accelerometer, Magnetometer, seed_table_positions, simulate_recording

FIELD = np.array([17.4369, -3.0207, -14.7896])  # µT
STRENGTH = float(np.linalg.norm(FIELD))
DIP = float(np.degrees(np.arcsin(FIELD[2] / STRENGTH)))
MISALIGNMENT = np.array([1.5, -2.5, 3.8])  # rotation vector, degrees (|.| = 4.8 deg)


def sensor(noise: float = 0.0) -> Magnetometer:
    return Magnetometer(
        hard_iron=(33.0, -120.0, 5.0),
        scale=(1.0, 1.05, 0.9),
        nonorthogonality_deg=(1.0, -0.5, 0.7),
        misalignment_deg=tuple(MISALIGNMENT),
        gain=9.2,
        noise=noise,
    )


def rotation_error_deg(calibration: Calibration, magnetometer: Magnetometer) -> float:
    """Angle of the rotation left between the calibrated frame and the body (polar part of
    K K_true⁻¹, both normalised)."""
    truth = magnetometer.true_calibration(1.0, earth_field=STRENGTH)
    relative = (calibration.soft_iron_matrix / calibration.field_strength) @ np.linalg.inv(truth.soft_iron_matrix)
    return Calibration(np.zeros(3), relative).rotation_deg


def sweep(magnetometer: Magnetometer, *, attitude="sphere", n=1500, accelerometer_noise=0.0, seed=0, max_tilt_deg=30.0):
    return simulate_recording(
        magnetometer, n=n, attitude=attitude, field_ned=FIELD, accelerometer=Accelerometer(noise=accelerometer_noise),
        seed=seed, max_tilt_deg=max_tilt_deg,
    )  # fmt: skip


def test_noise_free_gravity_alignment_recovers_the_body_frame():
    magnetometer = sensor()
    recording = sweep(magnetometer)
    fitted = EllipsoidCalibrator().fit(recording.magnetometer).calibration_
    assert rotation_error_deg(fitted, magnetometer) > 3.0  # the ellipsoid alone leaves the misalignment
    result = align_to_gravity(fitted, recording.magnetometer, recording.accelerometer, inclination_deg=DIP)
    # Noise-free: exact up to the solvers' tolerances.
    assert rotation_error_deg(result.calibration, magnetometer) < 1e-5
    truth = magnetometer.true_calibration(1.0, earth_field=STRENGTH)
    assert np.allclose(result.calibration.soft_iron_matrix, truth.soft_iron_matrix, rtol=1e-6, atol=1e-9)
    assert result.dip_deg == pytest.approx(DIP, abs=1e-6) and result.dip_std_deg < 1e-5
    assert result.dip_source == "given" and result.method == "gravity"
    # The rotation reported is the one between the ellipsoid's frame and the body.
    relative = result.calibration.soft_iron_matrix @ np.linalg.inv(fitted.soft_iron_matrix)
    assert np.isclose(result.angle_deg, Calibration(np.zeros(3), relative).rotation_deg, atol=1e-6)


def test_free_dip_is_recovered_without_a_location():
    magnetometer = sensor()
    recording = sweep(magnetometer, seed=1)
    fitted = EllipsoidCalibrator().fit(recording.magnetometer).calibration_
    result = align_to_gravity(fitted, recording.magnetometer, recording.accelerometer)
    assert result.dip_source == "fitted"
    assert result.dip_deg == pytest.approx(DIP, abs=1e-5)
    assert rotation_error_deg(result.calibration, magnetometer) < 1e-4


@pytest.mark.parametrize("attitude", ["sphere", "vehicle"])
def test_noisy_alignment_error_is_within_its_reported_uncertainty(attitude):
    # 1 % magnetometer noise, 0.5 % accelerometer noise: the remaining rotation must lie
    # within 4 standard deviations of the uncertainty the fit reports, and be far below
    # the 4.8 deg the ellipsoid leaves.
    magnetometer = sensor(noise=0.01 * 9.2 * STRENGTH)
    recording = sweep(magnetometer, attitude=attitude, accelerometer_noise=0.005, seed=4)
    fitted = EllipsoidCalibrator().fit(recording.magnetometer).calibration_
    result = align_to_gravity(fitted, recording.magnetometer, recording.accelerometer, inclination_deg=DIP)
    error = rotation_error_deg(result.calibration, magnetometer)
    assert 0 < result.worst_uncertainty_deg < 0.2
    assert error < 4 * result.worst_uncertainty_deg
    assert result.tilt_spread_deg > 10.0


def test_samples_taken_in_motion_are_rejected():
    # 15 % of the samples have the accelerometer tilted 6 deg by motion (|a| unchanged, so
    # the magnitude test cannot see it); the residual test must drop them.
    magnetometer = sensor()
    recording = sweep(magnetometer, seed=2)
    rng = np.random.default_rng(0)
    moving = rng.random(len(recording.accelerometer)) < 0.15
    axes = rng.normal(size=(int(moving.sum()), 3))
    axes /= np.linalg.norm(axes, axis=1, keepdims=True)
    accelerometer = recording.accelerometer.copy()
    accelerometer[moving] = Rotation.from_rotvec(np.radians(6.0) * axes).apply(accelerometer[moving])
    fitted = EllipsoidCalibrator().fit(recording.magnetometer).calibration_
    result = align_to_gravity(fitted, recording.magnetometer, accelerometer, inclination_deg=DIP)
    assert result.n_used <= int((~moving).sum()) + 0.02 * len(moving)
    assert rotation_error_deg(result.calibration, magnetometer) < 0.01


def test_a_board_turned_on_a_table_is_refused():
    # Turned about the vertical with at most 2 deg of tilt: the rotation about the vertical
    # is unobservable from gravity.
    magnetometer = sensor(noise=1.0)
    fitted = EllipsoidCalibrator().fit(sweep(magnetometer).magnetometer).calibration_
    recording = sweep(magnetometer, attitude="vehicle", max_tilt_deg=2.0, accelerometer_noise=0.003)
    with pytest.raises(DegenerateDataError, match="tilt by only .*align poses"):
        align_to_gravity(fitted, recording.magnetometer, recording.accelerometer, inclination_deg=DIP)


def test_an_uncertain_alignment_is_refused():
    magnetometer = sensor(noise=1.0)
    recording = sweep(magnetometer, attitude="vehicle", max_tilt_deg=15.0, n=60, accelerometer_noise=0.01)
    fitted = EllipsoidCalibrator().fit(recording.magnetometer).calibration_
    with pytest.raises(DegenerateDataError, match="too uncertain"):
        align_to_gravity(
            fitted, recording.magnetometer, recording.accelerometer, max_uncertainty_deg=0.01, min_tilt_deg=1.0
        )


def test_too_few_quasi_static_samples():
    magnetometer = sensor()
    recording = sweep(magnetometer, n=200)
    accelerometer = recording.accelerometer * 1.3  # the board was shaken: |a| = 1.3 g ...
    accelerometer[:10] = recording.accelerometer[:10]  # ... except for 10 samples
    fitted = EllipsoidCalibrator().fit(recording.magnetometer).calibration_
    with pytest.raises(DegenerateDataError, match="only 10 of 200 samples are quasi-static"):
        align_to_gravity(fitted, recording.magnetometer, accelerometer, gravity=1.0)


def test_static_mask_rate():
    # Level, turning about the vertical at 5 deg per sample (250 deg/s at 50 Hz), then still.
    yaw = np.concatenate([np.arange(0, 50, 5.0), np.full(10, 50.0)])
    attitude = Rotation.from_euler("ZYX", np.column_stack([yaw, np.full(20, 20.0), np.zeros(20)]), degrees=True)
    accelerometer = Accelerometer().read(attitude, np.random.default_rng(0))
    field_dirs = attitude.inv().apply(FIELD / STRENGTH)
    time = np.arange(20) / 50.0
    mask = static_mask(accelerometer, time=time, max_rate_dps=30.0, directions=field_dirs)
    # The rate is measured across 0.2 s (5 samples either side), so the 5 samples after
    # the turn still see it.
    assert not mask[:10].any() and mask[15:].all()
    assert static_mask(accelerometer).all()


def test_constant_accelerometer_column():
    a = np.column_stack([np.linspace(-1, 1, 30), np.zeros(30), np.linspace(-1, 0, 30)])
    with pytest.raises(InputError, match="axis y is constant"):
        check_accelerometer(a)


def test_shape_mismatch_and_bad_dip():
    magnetometer = sensor(0.5)
    recording = sweep(magnetometer, n=100)
    fitted = EllipsoidCalibrator().fit(recording.magnetometer).calibration_
    with pytest.raises(InputError, match="simultaneous"):
        align_to_gravity(fitted, recording.magnetometer, recording.accelerometer[:-1])
    with pytest.raises(InputError, match="inclination_deg"):
        align_to_gravity(fitted, recording.magnetometer, recording.accelerometer, inclination_deg=120.0)


def test_inputs_are_not_mutated_and_lists_are_accepted():
    magnetometer = sensor(0.5)
    recording = sweep(magnetometer, n=300)
    m, a = recording.magnetometer.copy(), recording.accelerometer.astype(np.float32)
    before = (m.copy(), a.copy())
    fitted = EllipsoidCalibrator().fit(m).calibration_
    result = align_to_gravity(fitted, m.tolist(), a, inclination_deg=DIP)
    assert np.array_equal(m, before[0]) and np.array_equal(a, before[1])
    assert result.to_dict()["dip_source"] == "given"


# ------------------------------------------------------------------ poses
def test_pose_alignment_noise_free_gives_the_physical_calibration():
    magnetometer = sensor()
    recording = sweep(magnetometer)
    positions = seed_table_positions()
    poses = simulate_recording(magnetometer, attitude=positions, field_ned=FIELD, seed=3)
    fitted = EllipsoidCalibrator().fit(recording.magnetometer).calibration_
    result = align_to_poses(fitted, poses.magnetometer, positions, FIELD, units="uT")
    truth = magnetometer.true_calibration(STRENGTH, earth_field=STRENGTH, units="uT")
    assert np.allclose(result.calibration.soft_iron_matrix, truth.soft_iron_matrix, rtol=1e-8, atol=1e-12)
    assert result.calibration.units == "uT" and result.calibration.field_strength == pytest.approx(STRENGTH)
    assert result.residual_rms_deg < 1e-6
    assert result.angle_deg == pytest.approx(rotation_error_deg(fitted, magnetometer), abs=1e-6)


def test_pose_alignment_with_few_poses_is_refused_when_they_agree():
    magnetometer = sensor()
    recording = sweep(magnetometer, n=300)
    fitted = EllipsoidCalibrator().fit(recording.magnetometer).calibration_
    one_pose = Rotation.from_euler("z", [[30.0]] * 5, degrees=True)
    poses = simulate_recording(magnetometer, attitude=one_pose, field_ned=FIELD, seed=3)
    with pytest.raises(DegenerateDataError, match="same field direction"):
        align_to_poses(fitted, poses.magnetometer, one_pose, FIELD)
    with pytest.raises(InputError, match="zero length"):
        align_to_poses(fitted, poses.magnetometer, one_pose, [0, 0, 0])


# ------------------------------------------------------------------ a real recording
def test_real_recording_alignment_reduces_the_dip_spread(shared_data):
    # CK-Explorer's simultaneous accelerometer (g) and magnetometer (gauss) log, no truth:
    # the alignment is the rotation that makes the field's angle to gravity most constant,
    # so over the same quasi-static samples the dip spreads less than in the ellipsoid's frame.
    log = read_log(shared_data("ck-explorer", "acc_mag_log.csv"))
    fitted = EllipsoidCalibrator().fit(log.magnetometer).calibration_
    result = align_to_gravity(fitted, log.magnetometer, log.accelerometer, refine=False)
    assert result.worst_uncertainty_deg < 0.5 and result.tilt_spread_deg > 10.0
    static = static_mask(log.accelerometer)
    down = -log.accelerometer[static] / np.linalg.norm(log.accelerometer[static], axis=1, keepdims=True)

    def dip_spread(calibration: Calibration) -> float:
        field = calibration.apply(log.magnetometer[static])
        field /= np.linalg.norm(field, axis=1, keepdims=True)
        return float(np.degrees(np.arcsin(np.clip(np.einsum("ij,ij->i", down, field), -1, 1))).std())

    assert dip_spread(result.calibration) < dip_spread(fitted)


BROAD_ROTATION_TRIALS = ("02_undisturbed_slow_rotation_B", "05_undisturbed_slow_rotation_with_breaks_B")


def broad_trial(shared_data, name: str):
    h5py = pytest.importorskip("h5py")
    with h5py.File(shared_data("broad", f"{name}.hdf5"), "r") as trial:
        rate = float(trial.attrs["sampling_rate"])
        accelerometer, magnetometer, quaternion = (trial[key][:] for key in ("imu_acc", "imu_mag", "opt_quat"))
    return accelerometer, magnetometer, quaternion, np.arange(len(accelerometer)) / rate


@pytest.mark.parametrize("name", BROAD_ROTATION_TRIALS)
def test_broad_static_samples_carry_gravity(shared_data, name):
    # Optical motion capture is the oracle: in quasi-static samples the accelerometer's up
    # direction, turned into ENU by the optical attitude, points up far better than in the
    # samples the detector calls moving.
    accelerometer, magnetometer, quaternion, time = broad_trial(shared_data, name)
    tracked = np.isfinite(quaternion).all(axis=1)
    attitude = Rotation.from_quat(quaternion[tracked][:, [1, 2, 3, 0]])
    fitted = EllipsoidCalibrator().fit(magnetometer).calibration_
    field = fitted.apply(magnetometer[tracked])
    static = static_mask(accelerometer[tracked], time=time[tracked], max_rate_dps=10.0,
                         directions=field / np.linalg.norm(field, axis=1, keepdims=True))  # fmt: skip
    up = attitude.apply(accelerometer[tracked] / np.linalg.norm(accelerometer[tracked], axis=1, keepdims=True))
    error = np.degrees(np.arccos(np.clip(up[:, 2], -1.0, 1.0)))
    assert 0.1 < static.mean() < 0.9
    assert np.percentile(error[static], 90) < 1.0 < np.percentile(error[~static], 90)


@pytest.mark.parametrize("name", BROAD_ROTATION_TRIALS)
def test_broad_rotations_about_the_vertical_are_refused(shared_data, name):
    # BROAD's "rotation" trials turn the IMU mostly about the vertical and pause near level:
    # the real case where a free solver finds a wrong rotation. The answer must be a refusal.
    accelerometer, magnetometer, _, time = broad_trial(shared_data, name)
    fitted = EllipsoidCalibrator().fit(magnetometer).calibration_
    berlin_dip = field(52.51, 13.33, 50.0, "2020-06-01").inclination_deg  # TU Berlin; the data set is from 2020-21
    with pytest.raises(DegenerateDataError, match="tilt by only"):
        align_to_gravity(fitted, magnetometer, accelerometer, time=time, inclination_deg=berlin_dip)
