"""Tilt-compensated heading against scipy's Rotation, closed forms and the issue's properties."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from rumbo.conventions import wrap_heading
from rumbo.errors import DegenerateDataError, InputError
from rumbo.orientation.attitude import euler_zyx, triad
from rumbo.orientation.heading import axis_heading, on_end_heading, tilt_compensated, true_heading
from rumbo.orientation.level_frame import DegenerateSampleWarning
from rumbo.sim import MONTEVIDEO_2012_FIELD_NED_UT, SEED_TABLE_POSES_DEG, seed_table_positions, tilt_limited

FIELD = np.array(MONTEVIDEO_2012_FIELD_NED_UT)
DECLINATION = np.degrees(np.arctan2(FIELD[1], FIELD[0]))  # the field's own declination, −9.83°
# Noise-free float64; heading is atan2 of O(1) numbers, rounding ~1e-14°; convention
# errors would be whole degrees.
EXACT_DEG = 1e-7


def angle_difference(a, b):
    return (np.asarray(a) - np.asarray(b) + 180.0) % 360.0 - 180.0


def readings(attitude: Rotation):
    return np.atleast_2d(attitude.inv().apply([0.0, 0.0, -1.0])), np.atleast_2d(attitude.inv().apply(FIELD))


def test_heading_is_scipy_yaw_relative_to_magnetic_north():
    attitudes = tilt_limited(1000, 80.0, seed=3)  # tilts up to 80°: never at gimbal lock
    accelerometer, magnetometer = readings(attitudes)
    heading = tilt_compensated(accelerometer, magnetometer)
    yaw = attitudes.as_euler("ZYX", degrees=True)[:, 0]
    assert np.abs(angle_difference(heading, yaw - DECLINATION)).max() < EXACT_DEG
    true = tilt_compensated(accelerometer, magnetometer, declination_deg=DECLINATION)
    assert np.abs(angle_difference(true, yaw)).max() < EXACT_DEG
    assert np.all((heading >= 0) & (heading < 360))


def test_heading_agrees_with_triad_yaw():
    accelerometer, magnetometer = readings(tilt_limited(300, 60.0, seed=4))
    yaw = euler_zyx(triad(accelerometer, magnetometer)).yaw_deg
    assert np.abs(angle_difference(tilt_compensated(accelerometer, magnetometer), yaw)).max() < EXACT_DEG


@pytest.mark.parametrize("heading", [0.0, 30.0, 90.0, 179.0, 180.0, 270.0, 359.5])
def test_level_closed_form(heading):
    h = np.radians(heading)
    horizontal, vertical = 0.2, -0.4
    magnetometer = [horizontal * np.cos(h), -horizontal * np.sin(h), vertical]
    assert abs(angle_difference(float(tilt_compensated([0, 0, -9.8], magnetometer)), heading)) < EXACT_DEG


@settings(max_examples=60, deadline=None)
@given(
    yaw=st.floats(0, 360),
    pitch=st.floats(-80, 80),
    roll=st.floats(-180, 180),
    turn=st.floats(-720, 720),
    scale=st.floats(1e-3, 1e4),
)
def test_turning_about_gravity_adds_the_turn_and_scale_does_not_matter(yaw, pitch, roll, turn, scale):
    attitude = Rotation.from_euler("ZYX", [yaw, pitch, roll], degrees=True)
    turned = Rotation.from_euler("z", turn, degrees=True) * attitude  # a turn about the world down axis
    a0, m0 = readings(attitude)
    a1, m1 = readings(turned)
    before = tilt_compensated(a0, m0)[0]
    after = tilt_compensated(a1 * 9.80665, m1 * scale)[0]
    assert abs(angle_difference(after - before, turn)) < 1e-6


def test_declination_is_added_east_positive():
    accelerometer, magnetometer = readings(tilt_limited(20, 30.0, seed=5))
    magnetic = tilt_compensated(accelerometer, magnetometer)
    assert np.allclose(
        angle_difference(tilt_compensated(accelerometer, magnetometer, -9.74), magnetic - 9.74), 0, atol=1e-9
    )
    assert np.allclose(true_heading(magnetic, -9.74), wrap_heading(magnetic - 9.74))
    with pytest.raises(InputError, match="declination"):
        true_heading(magnetic, np.nan)


def test_wrap_heading_range():
    wrapped = wrap_heading([-1e-17, -360.0, 359.9999999, 720.5, np.nan])
    assert wrapped[:4].tolist() == [0.0, 0.0, 359.9999999, 0.5] and np.isnan(wrapped[4])


def test_degenerate_samples_nan_with_counted_warning():
    accelerometer = np.array([[0, 0, -1.0], [0, 0, 0], [0, 0, -1], [0, 0, -1.6], [0, 0, -1], [-1, 0, 0], [0, 0, -1]])
    magnetometer = np.array(
        [[0.2, 0, 0.4], [0.2, 0, 0.4], [np.nan, 0, 0.4], [0.2, 0, 0.4], [0, 0, 0.4], [0.2, 0, 0.4], [0.0, 0, 0]]
    )
    with pytest.warns(DegenerateSampleWarning) as record:
        heading = tilt_compensated(accelerometer, magnetometer, gravity=1.0)
    assert len(record) == 1
    message = str(record[0].message)
    assert "6 of 7 samples" in message
    for part in (
        "2 zero or non-finite magnetometer",
        "1 zero or non-finite accelerometer",
        "1 accelerometer magnitude",
        "1 field within",
        "1 nose within 5° of vertical",
    ):
        assert part in message
    assert heading[0] == pytest.approx(0.0) and np.isnan(heading[1:]).all()


def test_without_gravity_scale_magnitude_is_not_checked():
    assert float(tilt_compensated([0, 0, -1.6], [0.2, 0, 0.4])) == pytest.approx(0.0)


@pytest.mark.parametrize(
    "accelerometer, magnetometer, match",
    [
        ([0, 0, 0], [0.2, 0, 0.4], "accelerometer"),
        ([0, 0, -1], [np.nan, 0, 0.4], "magnetometer"),
        ([0, 0, -1], [0, 0, 0.4], "field within"),
        ([-1, 0, 0], [0.2, 0, 0.4], "vertical"),
    ],
)
def test_single_degenerate_sample_raises(accelerometer, magnetometer, match):
    with pytest.raises(DegenerateDataError, match=match):
        tilt_compensated(accelerometer, magnetometer)


def test_single_far_from_one_g_raises():
    with pytest.raises(DegenerateDataError, match="magnitude"):
        tilt_compensated([0, 0, -12.0], [0.2, 0, 0.4], gravity=9.80665)


def test_bad_shapes_and_arguments():
    with pytest.raises(InputError, match="shape"):
        tilt_compensated([[0, 0, -1, 0]], [[0.2, 0, 0.4, 0]])
    with pytest.raises(InputError, match="same number"):
        tilt_compensated(np.zeros((2, 3)), np.zeros((3, 3)))
    with pytest.raises(InputError, match="gravity"):
        tilt_compensated([0, 0, -1], [0.2, 0, 0.4], gravity=-1.0)
    with pytest.raises(InputError, match="axis"):
        axis_heading([0, 0, -1], [0.2, 0, 0.4], axis=(0, 0, 0))


def test_pitch_90_gives_nan_heading_and_the_top_face_heading_instead():
    positions = seed_table_positions()
    accelerometer, magnetometer = readings(positions)
    with pytest.warns(DegenerateSampleWarning, match="6 of 18"):
        forward = tilt_compensated(accelerometer, magnetometer, declination_deg=DECLINATION)
    assert np.isnan(forward[:6]).all() and np.isfinite(forward[6:]).all()
    reference = np.array([pose[0] for pose in SEED_TABLE_POSES_DEG])
    assert np.abs(angle_difference(forward[6:12], reference[6:12])).max() < EXACT_DEG
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        top = axis_heading(accelerometer[:6], magnetometer[:6], axis=(0, 0, -1), declination_deg=DECLINATION)
    assert np.abs(angle_difference(top, reference[:6])).max() < EXACT_DEG


def test_lists_float32_and_no_mutation():
    accelerometer, magnetometer = readings(tilt_limited(10, 30.0, seed=6))
    a32, m32 = accelerometer.astype(np.float32), (magnetometer * 100).astype(np.float32)
    copies = a32.copy(), m32.copy()
    h32 = tilt_compensated(a32, m32)
    assert np.array_equal(a32, copies[0]) and np.array_equal(m32, copies[1])
    # float32 input rounding (6e-8 relative) moves heading by < 1e-5°
    assert np.abs(angle_difference(h32, tilt_compensated(accelerometer.tolist(), magnetometer.tolist()))).max() < 1e-4


def test_heading_noise_matches_first_order_prediction(rng):
    # Level board, field noise σ_m on a horizontal field H: heading noise ≈ σ_m / H radians.
    n, horizontal, sigma = 20000, 0.2, 0.002
    magnetometer = np.tile([horizontal, 0.0, -0.4], (n, 1)) + rng.normal(0, sigma, (n, 3))
    heading = angle_difference(tilt_compensated(np.tile([0, 0, -1.0], (n, 1)), magnetometer), 0.0)
    predicted = np.degrees(sigma / horizontal)
    # the sample std of 20000 draws is within 3·σ/√(2n) = 1.5 % of the truth; 5 % allows for 2nd order terms
    assert np.std(heading) == pytest.approx(predicted, rel=0.05)
    assert abs(np.mean(heading)) < 4 * predicted / np.sqrt(n)


@pytest.mark.parametrize("pitch", [90.0, -90.0])
def test_on_end_heading_is_scipy_gimbal_lock_yaw(rng, pitch):
    yaw, roll = rng.uniform(-180, 180, 50), rng.uniform(-180, 180, 50)
    attitudes = Rotation.from_euler("ZYX", np.column_stack([yaw, np.full(50, pitch), roll]), degrees=True)
    accelerometer, magnetometer = readings(attitudes)
    heading = on_end_heading(accelerometer, magnetometer, declination_deg=DECLINATION)
    # the on-end heading is the yaw with roll folded in: ψ − φ nose up, ψ + φ nose down
    expected = yaw - roll if pitch > 0 else yaw + roll
    assert np.abs(angle_difference(heading, expected)).max() < 1e-6
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)  # scipy: gimbal lock detected
        scipy_yaw = attitudes.as_euler("ZYX", degrees=True)[:, 0]
    assert np.abs(angle_difference(heading, scipy_yaw)).max() < 1e-6


@pytest.mark.parametrize("pitch", [88.0, -87.0, 40.0, -20.0])
def test_on_end_heading_without_roll_is_the_yaw(rng, pitch):
    yaw = rng.uniform(-180, 180, 50)
    attitudes = Rotation.from_euler("ZYX", np.column_stack([yaw, np.full(50, pitch), np.zeros(50)]), degrees=True)
    heading = on_end_heading(*readings(attitudes), declination_deg=DECLINATION)
    assert np.abs(angle_difference(heading, yaw)).max() < EXACT_DEG


def test_on_end_heading_of_a_level_board_is_undefined():
    with pytest.raises(DegenerateDataError, match="level"):
        on_end_heading([0, 0, -1.0], [0.2, 0, 0.4])
