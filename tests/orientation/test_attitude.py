"""Attitude against scipy's Rotation (an independent implementation) and closed forms."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from rumbo.errors import DegenerateDataError, InputError
from rumbo.orientation.attitude import (
    euler_zyx,
    from_euler_zyx,
    magnetometer_only,
    matrix_to_quaternion,
    quaternion_axis_heading,
    quaternion_to_matrix,
    roll_pitch,
    triad,
    wahba,
)
from rumbo.orientation.level_frame import DegenerateSampleWarning
from rumbo.sim import MONTEVIDEO_2012_FIELD_NED_UT, seed_table_positions, tilt_limited

FIELD = np.array(MONTEVIDEO_2012_FIELD_NED_UT)
DECLINATION = np.degrees(np.arctan2(FIELD[1], FIELD[0]))
# Noise-free float64: the only error is rounding, ~1e-15 per operation; 1e-9 leaves a
# margin of a million while any convention error (sign, order, transpose) is O(1).
EXACT = 1e-9


def scalar_first(rotation: Rotation) -> np.ndarray:
    xyzw = np.atleast_2d(rotation.as_quat())
    q = np.column_stack([xyzw[:, 3], xyzw[:, :3]])
    return np.where(q[:, :1] < 0, -q, q)


def same_rotation(q1: np.ndarray, q2: np.ndarray) -> np.ndarray:
    """Angle in radians between the rotations of two quaternion arrays (sign-free)."""
    q1, q2 = np.atleast_2d(q1), np.atleast_2d(q2)
    chord = np.minimum(np.linalg.norm(q1 - q2, axis=1), np.linalg.norm(q1 + q2, axis=1))
    return 4 * np.arcsin(np.clip(chord / 2, 0.0, 1.0))  # |q1 - q2| = 2 sin(angle / 4), well conditioned


def readings(attitude: Rotation, field=FIELD):
    accelerometer = attitude.inv().apply([0.0, 0.0, -1.0])
    magnetometer = attitude.inv().apply(field)
    return np.atleast_2d(accelerometer), np.atleast_2d(magnetometer)


@pytest.fixture
def attitudes() -> Rotation:
    return tilt_limited(500, 180.0, seed=7)


def test_matrix_quaternion_round_trip_matches_scipy(attitudes):
    # include half turns, where Shepperd's method must leave the trace branch
    rotations = Rotation.concatenate(
        [attitudes, Rotation.from_rotvec(np.pi * np.eye(3)), Rotation.from_rotvec([[np.pi, 1e-9, 0]])]
    )
    q = matrix_to_quaternion(rotations.as_matrix())
    assert same_rotation(q, scalar_first(rotations)).max() < EXACT
    assert np.allclose(quaternion_to_matrix(q), rotations.as_matrix(), atol=EXACT)
    assert np.all(q[:, 0] >= 0)


def test_euler_zyx_matches_scipy_away_from_gimbal_lock(attitudes):
    angles = euler_zyx(scalar_first(attitudes))
    reference = attitudes.as_euler("ZYX", degrees=True)
    ok = ~angles.gimbal_lock
    assert ok.sum() > 450
    yaw_difference = (angles.yaw_deg[ok] - reference[ok, 0] + 180) % 360 - 180
    assert np.abs(yaw_difference).max() < 1e-7
    assert np.allclose(angles.pitch_deg, reference[:, 1], atol=1e-7)
    assert np.allclose(angles.roll_deg[ok], reference[ok, 2], atol=1e-7)
    assert np.all((angles.yaw_deg[ok] >= 0) & (angles.yaw_deg[ok] < 360))
    assert np.all(np.isnan(angles.yaw_deg[~ok]) & np.isnan(angles.roll_deg[~ok]))


def test_from_euler_zyx_matches_scipy(rng):
    angles = rng.uniform([-180, -90, -180], [180, 90, 180], (200, 3))
    q = from_euler_zyx(angles[:, 0], angles[:, 1], angles[:, 2])
    assert same_rotation(q, scalar_first(Rotation.from_euler("ZYX", angles, degrees=True))).max() < EXACT


def test_triad_is_the_magnetic_north_attitude(attitudes):
    accelerometer, magnetometer = readings(attitudes)
    magnetic = Rotation.from_euler("z", -DECLINATION, degrees=True) * attitudes
    q = triad(accelerometer, magnetometer)
    assert same_rotation(q, scalar_first(magnetic)).max() < EXACT


def test_triad_rows_are_north_east_down():
    accelerometer, magnetometer = [0.0, 0.0, -9.81], [0.0, -20.0, 30.0]  # level, nose east
    matrix = quaternion_to_matrix(triad(accelerometer, magnetometer))
    # rows n, e, d in body coordinates: north is to the left (-y), east ahead (+x)
    assert np.allclose(matrix, [[0, -1, 0], [1, 0, 0], [0, 0, 1]], atol=EXACT)


@pytest.mark.parametrize("method", ["q-method", "svd"])
def test_wahba_with_reference_field_recovers_true_attitude(attitudes, method):
    accelerometer, magnetometer = readings(attitudes)
    q = wahba(accelerometer, magnetometer, FIELD, method=method)
    assert same_rotation(q, scalar_first(attitudes)).max() < EXACT


@pytest.mark.parametrize("method", ["q-method", "svd"])
def test_wahba_and_triad_agree_on_noise_free_data(attitudes, method):
    accelerometer, magnetometer = readings(attitudes)
    q = wahba(accelerometer * 3.0, magnetometer * 0.01, weights=(0.3, 2.0), method=method)
    assert same_rotation(q, triad(accelerometer, magnetometer)).max() < EXACT


def wahba_cost(q, g_body, m_body, weights):
    matrix = quaternion_to_matrix(q)
    g_world = np.array([0.0, 0.0, 1.0])
    m_world = FIELD / np.linalg.norm(FIELD)
    return weights[0] * np.sum((g_world - matrix @ g_body) ** 2) + weights[1] * np.sum((m_world - matrix @ m_body) ** 2)


def test_wahba_is_optimal_with_noise(rng, attitudes):
    accelerometer, magnetometer = readings(attitudes[:50])
    accelerometer = accelerometer + rng.normal(0, 0.02, accelerometer.shape)
    magnetometer = magnetometer + rng.normal(0, 0.5, magnetometer.shape)
    weights = (1.0, 0.5)
    q_method = wahba(accelerometer, magnetometer, FIELD, weights=weights)
    svd = wahba(accelerometer, magnetometer, FIELD, weights=weights, method="svd")
    assert same_rotation(q_method, svd).max() < 1e-7  # same optimum, two algorithms
    for i in range(50):
        g = -accelerometer[i] / np.linalg.norm(accelerometer[i])
        m = magnetometer[i] / np.linalg.norm(magnetometer[i])
        best = wahba_cost(q_method[i], g, m, weights)
        for _ in range(5):  # any nearby attitude is worse
            nudge = Rotation.from_rotvec(rng.normal(0, 0.01, 3))
            other = scalar_first(nudge * Rotation.from_quat(np.r_[q_method[i, 1:], q_method[i, 0]]))[0]
            assert wahba_cost(other, g, m, weights) >= best - 1e-12


def test_roll_pitch_closed_form(attitudes):
    accelerometer, _ = readings(attitudes)
    roll, pitch = roll_pitch(accelerometer * 9.80665, gravity=9.80665)
    reference = attitudes.as_euler("ZYX", degrees=True)
    assert np.allclose(pitch, reference[:, 1], atol=1e-7)
    defined = ~np.isnan(roll)
    assert np.allclose(roll[defined], reference[defined, 2], atol=1e-7)
    assert np.all(np.abs(pitch[~defined]) > 85)


def test_seed_positions_on_end_are_gimbal_locked_with_a_defined_top_heading():
    positions = seed_table_positions()
    accelerometer, magnetometer = readings(positions)
    q = wahba(accelerometer, magnetometer, FIELD)
    angles = euler_zyx(q)
    assert angles.gimbal_lock.tolist() == [True] * 6 + [False] * 12
    assert np.all(np.isnan(angles.yaw_deg[:6]))
    expected_yaw = np.array([-101.39, -71.39, -56.39, -41.39, -11.39, 78.61])
    top = quaternion_axis_heading(q[:6], (0, 0, -1))
    assert np.allclose((top - expected_yaw + 180) % 360 - 180, 0, atol=1e-7)


def test_degenerate_samples_are_nan_with_a_counted_warning():
    accelerometer = np.array([[0, 0, -1.0], [0, 0, 0], [np.nan, 0, -1], [0, 0, -1], [0, 0, -3.0]])
    magnetometer = np.array([[0.2, 0, 0.4], [0.2, 0, 0.4], [0.2, 0, 0.4], [0, 0, 0.5], [0.2, 0, 0.4]])
    with pytest.warns(DegenerateSampleWarning, match=r"4 of 5 samples"):
        q = triad(accelerometer, magnetometer, gravity=1.0)
    assert np.isfinite(q[0]).all() and np.isnan(q[1:]).all()
    with pytest.warns(DegenerateSampleWarning, match=r"1 zero or non-finite accelerometer"):
        q = wahba(accelerometer[:2], magnetometer[:2])
    assert np.isnan(q[1]).all()


def test_single_degenerate_sample_raises():
    with pytest.raises(DegenerateDataError, match="field within"):
        triad([0, 0, -1.0], [0, 0, 0.4])
    with pytest.raises(DegenerateDataError, match="accelerometer"):
        roll_pitch([0.0, 0.0, 0.0])
    with pytest.raises(InputError, match="same number"):
        triad(np.zeros((3, 3)), np.zeros((2, 3)))
    with pytest.raises(InputError, match="method"):
        wahba([0, 0, -1.0], [0.2, 0, 0.4], method="quest")


def test_inputs_lists_float32_and_not_mutated(attitudes):
    accelerometer, magnetometer = readings(attitudes[:10])
    a32, m32 = accelerometer.astype(np.float32), magnetometer.astype(np.float32)
    before = a32.copy(), m32.copy()
    q32 = triad(a32, m32)
    q_list = triad(accelerometer.tolist(), magnetometer.tolist())
    assert np.array_equal(a32, before[0]) and np.array_equal(m32, before[1])
    assert same_rotation(q32, q_list).max() < 1e-5  # float32 rounding, 6e-8 relative


def test_magnetometer_only_explains_the_reading_but_not_the_attitude(attitudes):
    _, magnetometer = readings(attitudes[:100])
    q = magnetometer_only(magnetometer, FIELD)
    unit = FIELD / np.linalg.norm(FIELD)
    predicted = quaternion_to_matrix(q) @ (magnetometer / np.linalg.norm(magnetometer, axis=1)[:, None])[:, :, None]
    assert np.allclose(predicted[:, :, 0], unit, atol=EXACT)  # the reading is explained exactly ...
    assert np.degrees(same_rotation(q, scalar_first(attitudes[:100]))).mean() > 30  # ... the attitude is not


@settings(max_examples=50, deadline=None)
@given(
    yaw=st.floats(-180, 180),
    pitch=st.floats(-80, 80),
    roll=st.floats(-180, 180),
)
def test_euler_round_trip_property(yaw, pitch, roll):
    angles = euler_zyx(from_euler_zyx(yaw, pitch, roll))
    assert abs((float(angles.yaw_deg) - yaw + 180) % 360 - 180) < 1e-7
    assert abs(float(angles.pitch_deg) - pitch) < 1e-7
    assert abs((float(angles.roll_deg) - roll + 180) % 360 - 180) < 1e-7


@pytest.mark.parametrize("frame", ["NED", "ENU", "nwu"])
def test_in_frame_expresses_world_vectors_in_that_frame(attitudes, frame):
    from rumbo.conventions import to_ned
    from rumbo.orientation.attitude import in_frame

    q = scalar_first(attitudes)
    body = np.random.default_rng(1).normal(size=(len(attitudes), 3))
    world_ned = attitudes.apply(body)
    world_frame = np.einsum("nij,nj->ni", quaternion_to_matrix(in_frame(q, frame)), body)
    assert np.allclose(to_ned(world_frame, frame.upper()), world_ned, atol=EXACT)


def test_in_frame_known_answer_and_bad_frame():
    from rumbo.orientation.attitude import in_frame

    nose_east = from_euler_zyx(90.0, 0.0, 0.0)
    assert np.allclose(quaternion_to_matrix(in_frame(nose_east, "ENU")) @ [1, 0, 0], [1, 0, 0], atol=EXACT)
    with pytest.raises(InputError, match="frame"):
        in_frame(nose_east, "XYZ")


def test_magnetometer_only_fails_on_the_seed_positions_as_the_seed_found():
    # tables 1.1/1.2: Euler angles from the magnetometer alone are tens of degrees off;
    # with the accelerometer (tables 1.3/1.4) the same noise-free readings are exact.
    positions = seed_table_positions()
    accelerometer, magnetometer = readings(positions)
    wrong = np.degrees(same_rotation(magnetometer_only(magnetometer, FIELD), scalar_first(positions)))
    right = np.degrees(same_rotation(wahba(accelerometer, magnetometer, FIELD), scalar_first(positions)))
    assert np.median(wrong) > 20 and right.max() < 1e-6


def test_triad_matches_scipy_align_vectors_with_gravity_primary(attitudes):
    # scipy >= 1.11: an infinite weight makes the first vector pair exact, which is TRIAD
    accelerometer, magnetometer = readings(attitudes[:100])
    down = np.array([0.0, 0.0, 1.0])
    try:
        reference = [
            Rotation.align_vectors([down, FIELD], [-a, m], weights=[np.inf, 1.0])[0]
            for a, m in zip(accelerometer, magnetometer)
        ]
    except ValueError:
        pytest.skip("this scipy has no infinite-weight (primary vector) align_vectors")
    expected = scalar_first(Rotation.concatenate(reference))
    assert same_rotation(triad(accelerometer, magnetometer), expected).max() > 0.1  # scipy's uses the true field ...
    magnetic = scalar_first(Rotation.from_euler("z", -DECLINATION, degrees=True) * Rotation.concatenate(reference))
    assert same_rotation(triad(accelerometer, magnetometer), magnetic).max() < EXACT  # ... TRIAD's magnetic north


@settings(max_examples=50, deadline=None)
@given(
    angles=st.tuples(st.floats(-180, 180), st.floats(-89, 89), st.floats(-180, 180)),
    scales=st.tuples(st.floats(1e-3, 1e3), st.floats(1e-3, 1e3)),
    weights=st.tuples(st.floats(0.01, 100), st.floats(0.01, 100)),
)
def test_q_method_svd_and_triad_agree_on_noise_free_data_property(angles, scales, weights):
    attitude = Rotation.from_euler("ZYX", angles, degrees=True)
    accelerometer, magnetometer = readings(attitude)
    a, m = accelerometer * scales[0], magnetometer * scales[1]
    reference = triad(a, m)
    for method in ("q-method", "svd"):
        assert same_rotation(wahba(a, m, weights=weights, method=method), reference).max() < 1e-8
    assert same_rotation(wahba(a, m, FIELD, weights=weights), scalar_first(attitude)).max() < 1e-8
