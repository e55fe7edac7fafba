"""OrientationCalibrator (the seed's first method) against the simulator's truth."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from rumbo import OrientationCalibrator
from rumbo.data import demo_path
from rumbo.errors import DegenerateDataError, InputError, NotFittedError
from rumbo.fit.known_orientations import attitudes_from_euler
from rumbo.io import read_log
from rumbo.model import Calibration
from rumbo.sim import SEED_MAGNETOMETER, SEED_TABLE_POSES_DEG, Magnetometer, seed_table_positions, simulate_recording

FIELD = np.array([17.4369, -3.0207, -14.7896])  # µT, the simulator's Montevideo 2012
STRENGTH = float(np.linalg.norm(FIELD))


def sensor(noise: float = 0.0) -> Magnetometer:
    return Magnetometer(
        hard_iron=(33.0, -120.0, 5.0),
        scale=(1.0, 1.05, 0.9),
        nonorthogonality_deg=(1.0, -0.5, 0.7),
        misalignment_deg=(1.5, -2.0, 4.0),
        gain=9.2,
        noise=noise,
    )


def truth(magnetometer: Magnetometer):
    """The calibration that returns the body field in µT."""
    return magnetometer.true_calibration(STRENGTH, earth_field=STRENGTH, units="uT")


def table(magnetometer: Magnetometer, per_pose: int = 25, seed: int = 1):
    rotations = seed_table_positions()
    attitude = rotations[np.repeat(np.arange(len(rotations)), per_pose)]
    return simulate_recording(magnetometer, attitude=attitude, field_ned=FIELD, seed=seed)


def test_noise_free_poses_give_the_true_calibration():
    # Closed form: without noise the linear model is exact, so K and b are recovered to rounding.
    magnetometer = sensor()
    recording = table(magnetometer, per_pose=2)
    fit = OrientationCalibrator(field_ned=FIELD).fit(recording.magnetometer, recording.attitude)
    expected = truth(magnetometer)
    assert np.allclose(fit.calibration_.soft_iron_matrix, expected.soft_iron_matrix, rtol=1e-9, atol=1e-12)
    assert np.allclose(fit.calibration_.hard_iron_offset, expected.hard_iron_offset, atol=1e-8)
    assert fit.calibration_.units == "uT" and fit.calibration_.field_strength == pytest.approx(STRENGTH)
    assert fit.field_error_.rms_vector < 1e-9
    assert fit.n_poses_ == 18 and fit.n_samples_ == 36


def test_noisy_recovery_is_within_the_noise():
    # Each output component is a 4-parameter linear regression on N rows, so the RMS
    # prediction error at the design points is sigma_h * sqrt(4 / N) per component,
    # sigma_h = noise / gain. Held-out directions are extrapolations from 18 poses: allow 5x.
    noise = 2.0
    magnetometer = sensor(noise)
    recording = table(magnetometer)
    fit = OrientationCalibrator(field_ned=FIELD, robust=False).fit(recording.magnetometer, recording.attitude)
    sigma_h = noise / magnetometer.gain
    n = len(recording.magnetometer)
    bound = 5.0 * sigma_h * np.sqrt(3 * 4 / n)
    held_out = Rotation.random(500, random_state=3)
    exact = Magnetometer(**{**magnetometer.__dict__, "noise": 0.0})
    raw = exact.read(held_out.inv().apply(FIELD), np.random.default_rng(0))
    error = fit.calibration_.apply(raw) - truth(magnetometer).apply(raw)
    assert np.sqrt(np.mean(np.sum(error**2, axis=1))) < bound
    # The seed's statistic: the residual spread equals the noise (within 10 % for 1350 residuals).
    assert fit.field_error_.std == pytest.approx(sigma_h, rel=0.1)
    assert abs(fit.field_error_.mean) < 4 * sigma_h / np.sqrt(3 * n)


def test_bundled_table_reproduces_the_seed_statistic():
    # The bundled table is 18 poses x 25 samples of SEED_MAGNETOMETER (2 counts of noise,
    # integer output: variance 2^2 + 1/12 counts^2), so the field error's spread is that
    # noise divided by the gain; the seed, on its real sensor, reports 0.014 G.
    log = read_log(demo_path("table"))
    poses = np.column_stack([log.extra[name] for name in ("yaw_deg", "pitch_deg", "roll_deg")])
    fit = OrientationCalibrator(field_ned=FIELD, robust=False).fit(log.magnetometer, poses)
    expected = np.sqrt(2.0**2 + 1.0 / 12.0) / SEED_MAGNETOMETER.gain
    assert fit.field_error_.std == pytest.approx(expected, rel=0.1)
    assert np.allclose(fit.calibration_.hard_iron_offset, SEED_MAGNETOMETER.hard_iron, atol=1.0)


def test_heading_offset_noise_free_is_exact():
    magnetometer = sensor()
    recording = table(magnetometer, per_pose=2)
    with pytest.warns(UserWarning):  # scipy's gimbal-lock note for the poses on end
        # the stated yaws are 7.3 deg short of the true ones
        stated = (Rotation.from_euler("z", -7.3, degrees=True) * recording.attitude).as_euler("ZYX", degrees=True)
    fit = OrientationCalibrator(field_ned=FIELD, estimate_heading_offset=True).fit(recording.magnetometer, stated)
    # The poses on end pass through ZYX angles at pitch +-90 deg, where pitch = asin(~1) keeps only
    # sqrt(eps) ~ 1.5e-8 rad (~1e-6 deg) of precision: the offset is exact to that, not to eps.
    assert fit.heading_offset_deg_ == pytest.approx(7.3, abs=1e-5)
    assert np.allclose(fit.calibration_.soft_iron_matrix, truth(magnetometer).soft_iron_matrix, rtol=1e-6, atol=1e-10)


def test_heading_offset_with_noise_is_within_its_reported_uncertainty():
    magnetometer = sensor(2.0)
    recording = table(magnetometer, seed=5)
    stated = Rotation.from_euler("z", 12.0, degrees=True) * recording.attitude
    fit = OrientationCalibrator(field_ned=FIELD, estimate_heading_offset=True).fit(recording.magnetometer, stated)
    assert 0 < fit.heading_offset_std_deg_ < 0.5
    assert abs(fit.heading_offset_deg_ - (-12.0)) < 4 * fit.heading_offset_std_deg_
    plain = OrientationCalibrator(field_ned=FIELD).fit(recording.magnetometer, stated)
    assert plain.field_error_.angle_rms_deg > 5 * fit.field_error_.angle_rms_deg


def test_poses_stated_to_a_few_tenths_of_a_degree_stay_stable():
    # Each pose is stated 0.3 deg RMS per axis off its true attitude. Every axis of the
    # fitted rotation averages the 18 independent pose errors, sigma ~ 0.3 / sqrt(18)
    # = 0.07 deg; allow 4 sigma on each of the 3 axes: 4 * sqrt(3) * 0.07 = 0.49 deg.
    magnetometer = sensor(1.0)
    recording = table(magnetometer, seed=7)
    errors = Rotation.from_rotvec(np.radians(np.random.default_rng(7).normal(0.0, 0.3, (18, 3))))
    stated = recording.attitude * errors[np.repeat(np.arange(18), 25)]
    fit = OrientationCalibrator(field_ned=FIELD).fit(recording.magnetometer, stated)
    relative = fit.calibration_.soft_iron_matrix @ np.linalg.inv(truth(magnetometer).soft_iron_matrix)
    assert Calibration(np.zeros(3), relative).rotation_deg < 4 * np.sqrt(3) * 0.3 / np.sqrt(18)


def test_robust_weights_ignore_a_wrongly_stated_pose():
    magnetometer = sensor(1.0)
    recording = table(magnetometer)
    wrong = np.arange(6 * 25, 7 * 25)  # pose 7 written down 90 deg off in yaw
    turn = np.zeros((len(recording.magnetometer), 3))
    turn[wrong, 2] = np.radians(90.0)
    stated = Rotation.from_rotvec(turn) * recording.attitude
    expected = truth(magnetometer)
    held_out = Rotation.random(200, random_state=4)
    raw = Magnetometer(**{**magnetometer.__dict__, "noise": 0.0}).read(
        held_out.inv().apply(FIELD), np.random.default_rng(0)
    )

    def rms_error(fit) -> float:
        return float(np.sqrt(np.mean((fit.calibration_.apply(raw) - expected.apply(raw)) ** 2)))

    robust = OrientationCalibrator(field_ned=FIELD).fit(recording.magnetometer, stated)
    plain = OrientationCalibrator(field_ned=FIELD, robust=False).fit(recording.magnetometer, stated)
    assert rms_error(robust) < 0.2 * rms_error(plain)
    assert robust.weights_[wrong].max() < 0.2 and np.median(robust.weights_) == 1.0


def test_poses_about_one_axis_only_are_refused():
    magnetometer = sensor(0.5)
    yaw_only = Rotation.from_euler("z", np.linspace(0, 330, 12).repeat(3)[:, None], degrees=True)
    recording = simulate_recording(magnetometer, attitude=yaw_only, field_ned=FIELD, seed=0)
    with pytest.raises(DegenerateDataError, match="plane"):
        OrientationCalibrator(field_ned=FIELD).fit(recording.magnetometer, yaw_only)


@pytest.mark.parametrize(
    "field_ned, message",
    [(None, "field_ned is required"), ([0.0, 0.0, 0.0], "zero length"), ([1.0, float("nan"), 0.0], "finite")],
)
def test_bad_reference_field(field_ned, message):
    recording = table(sensor(), per_pose=1)
    with pytest.raises(InputError, match=message):
        OrientationCalibrator(field_ned=field_ned).fit(recording.magnetometer, recording.attitude)


def test_missing_and_out_of_range_poses():
    recording = table(sensor(), per_pose=1)
    poses = np.array(SEED_TABLE_POSES_DEG)
    missing = poses.copy()
    missing[4, 1] = np.nan
    with pytest.raises(InputError, match="no pose .* first at row 5"):
        OrientationCalibrator(field_ned=FIELD).fit(recording.magnetometer, missing)
    steep = poses.copy()
    steep[2, 1] = 95.0
    with pytest.raises(InputError, match="pitch_deg must be within ±90 degrees.*row 3 has 95"):
        OrientationCalibrator(field_ned=FIELD).fit(recording.magnetometer, steep)
    with pytest.raises(InputError, match="one pose per sample"):
        OrientationCalibrator(field_ned=FIELD).fit(recording.magnetometer, poses[:-1])


def test_estimator_contract():
    recording = table(sensor(1.0), per_pose=3)
    raw = recording.magnetometer.astype(np.float32)
    poses = np.array(SEED_TABLE_POSES_DEG).repeat(3, axis=0)
    raw_before, poses_before = raw.copy(), poses.copy()
    calibrator = OrientationCalibrator(field_ned=list(FIELD), units="uT")
    assert calibrator.get_params()["field_ned"] == list(FIELD)
    with pytest.raises(NotFittedError):
        calibrator.transform(raw)
    assert calibrator.fit(raw.tolist(), poses.tolist()) is calibrator
    first = calibrator.calibration_
    assert np.array_equal(raw, raw_before) and np.array_equal(poses, poses_before)
    calibrator.set_params(estimate_heading_offset=True).fit(raw, poses)
    assert calibrator.calibration_ is not first and "heading-offset" in calibrator.calibration_.method
    assert np.isfinite(calibrator.heading_offset_std_deg_)
    calibrator.set_params(estimate_heading_offset=False).fit(raw, poses)
    assert calibrator.heading_offset_deg_ == 0.0 and np.isnan(calibrator.heading_offset_std_deg_)


def test_attitudes_from_euler_matches_scipy():
    angles = np.array([[30.0, 10.0, -20.0], [-170.0, -45.0, 120.0]])
    expected = Rotation.from_euler("ZYX", angles, degrees=True).as_matrix()
    assert np.allclose(attitudes_from_euler(angles).as_matrix(), expected)
    single = attitudes_from_euler(Rotation.from_euler("z", 10, degrees=True))
    assert len(single) == 1


def test_sample_weights_of_zero_leave_rows_out_exactly():
    recording = table(sensor(noise=1.0), per_pose=10)
    weights = np.ones(len(recording.magnetometer))
    weights[::3] = 0.0
    kept = weights > 0
    weighted = OrientationCalibrator(field_ned=FIELD, robust=False, estimate_heading_offset=True).fit(
        recording.magnetometer, recording.attitude, sample_weight=weights
    )
    dropped = OrientationCalibrator(field_ned=FIELD, robust=False, estimate_heading_offset=True).fit(
        recording.magnetometer[kept], recording.attitude[kept]
    )
    assert weighted.calibration_.allclose(dropped.calibration_, atol=1e-10)
    assert weighted.heading_offset_deg_ == pytest.approx(
        dropped.heading_offset_deg_, abs=1e-7
    )  # the minimiser's tolerance
    # A common scale of the weights changes nothing, robust or not.
    for robust in (False, True):
        one = OrientationCalibrator(field_ned=FIELD, robust=robust).fit(
            recording.magnetometer, recording.attitude, sample_weight=weights
        )
        ten = OrientationCalibrator(field_ned=FIELD, robust=robust).fit(
            recording.magnetometer, recording.attitude, sample_weight=10.0 * weights
        )
        assert one.calibration_.allclose(ten.calibration_, atol=1e-10)
        assert np.allclose(one.robust_weights_, ten.robust_weights_)
    # The expected field is Rᵀ F of each pose (F turned by the offset when one is estimated).
    assert np.allclose(one.expected_, recording.attitude.inv().apply(FIELD), atol=1e-12)


def test_a_down_weighted_wrong_pose_is_outweighed_without_robust_weights():
    recording = table(sensor(noise=0.5), per_pose=10)
    angles = np.repeat(np.array(SEED_TABLE_POSES_DEG), 10, axis=0)
    angles[:10, 0] += 20.0  # the first pose's yaw written wrongly
    weights = np.ones(len(angles))
    weights[:10] = 1e-6
    plain = OrientationCalibrator(field_ned=FIELD, robust=False).fit(recording.magnetometer, angles)
    weighted = OrientationCalibrator(field_ned=FIELD, robust=False).fit(recording.magnetometer, angles, weights)
    expected = truth(sensor())
    assert not plain.calibration_.allclose(expected, atol=0.02)
    assert np.allclose(weighted.calibration_.hard_iron_offset, expected.hard_iron_offset, atol=0.5)


@pytest.mark.parametrize(
    "weights, message",
    [
        (np.ones(5), "must be 180 numbers"),
        (-np.ones(180), "non-negative"),
        (np.full(180, np.nan), "must be finite"),
        (np.r_[np.ones(3), np.zeros(177)], "fewer than"),
    ],
)
def test_bad_sample_weights(weights, message):
    recording = table(sensor(), per_pose=10)
    with pytest.raises(InputError, match=message):
        OrientationCalibrator(field_ned=FIELD).fit(recording.magnetometer, recording.attitude, sample_weight=weights)
