"""Putting other signals on the magnetometer's clock (rumbo.io.resample): linear and slerp
interpolation against closed forms, gaps, spans, and the notes."""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

from rumbo.io.resample import MIN_HOLD_SECONDS, Stream, on_magnetometer_clock, resample, resample_attitude


def _wxyz(rotation: Rotation) -> np.ndarray:
    q = rotation.as_quat()[:, [3, 0, 1, 2]]
    return q * np.where(q[:, :1] < 0, -1.0, 1.0)


def test_linear_interpolation_is_exact_on_a_line_and_holds_the_ends():
    source = np.arange(0.0, 10.0, 0.5)
    values = np.column_stack([2 * source + 1, -source, np.full_like(source, 3.0)])
    times = np.array([-0.2, 0.25, 4.1, 9.6])  # before, inside, inside, after the source's span
    out = resample(times, source, values)
    inside = 2 * times[1:3] + 1
    np.testing.assert_allclose(out[1:3, 0], inside, rtol=1e-15)
    np.testing.assert_array_equal(out[0], values[0])  # nearest sample outside the span
    np.testing.assert_array_equal(out[-1], values[-1])


def test_long_gaps_are_unknown_with_max_gap():
    source = np.array([0.0, 1.0, 2.0, 6.0, 7.0])
    values = source * 10.0
    times = np.array([0.5, 3.0, 6.5, 7.4, 9.0])
    out = resample(times, source, values, max_gap=1.5)
    np.testing.assert_allclose(out[[0, 2, 3]], [5.0, 65.0, 70.0])  # 7.4 is within 1.5 s of the end
    assert np.isnan(out[[1, 4]]).all()  # inside the 4 s gap; 2 s past the end


def test_a_source_covering_less_than_half_the_span_is_none():
    times = np.linspace(0.0, 10.0, 101)
    assert resample(times, np.linspace(0.0, 4.0, 20), np.zeros((20, 3))) is None
    assert resample(times, np.linspace(0.0, 6.0, 20), np.zeros((20, 3))) is not None


def test_slerp_follows_a_constant_rate_rotation_exactly():
    # A constant body rate is a geodesic on SO(3): slerp between its samples is exact.
    rate = np.array([0.3, -0.2, 0.5])  # rad/s, body frame
    source = np.arange(0.0, 5.0, 0.25)
    start = Rotation.from_euler("ZYX", [40.0, 10.0, -20.0], degrees=True)
    truth = lambda t: start * Rotation.from_rotvec(np.outer(t, rate))  # noqa: E731
    times = np.linspace(0.1, 4.6, 37)
    out = resample_attitude(times, source, _wxyz(truth(source)), max_gap=1.0)
    error = (Rotation.from_quat(out[:, [1, 2, 3, 0]]).inv() * truth(times)).magnitude()
    assert error.max() < 1e-12 and (out[:, 0] >= 0).all()


def test_slerp_drops_non_finite_rows_and_marks_long_gaps():
    source = np.arange(10.0)
    q = _wxyz(Rotation.from_euler("z", source[:, None] * 5.0, degrees=True))
    q[4] = np.nan  # one lost sample: bridged (2 s < max_gap 3 s)
    q[6:9] = np.nan  # three lost: a 4 s gap
    out = resample_attitude(np.array([4.0, 7.0, 9.0]), source, q, max_gap=3.0)
    yaw = Rotation.from_quat(out[:1][:, [1, 2, 3, 0]]).as_euler("ZYX", degrees=True)[0, 0]
    assert abs(yaw - 20.0) < 1e-9  # halfway from 15° (sample 3) to 25° (sample 5)
    assert np.isnan(out[1]).all() and np.isfinite(out[2]).all()


def test_the_clock_notes_what_was_done_and_left_out():
    times = np.arange(0.0, 10.0, 0.02)
    gyro = Stream(np.arange(0.0, 10.0, 0.0025), np.zeros((4000, 3)), "IMU.GyrX..Z")
    gyro.values[100] = np.nan  # a damaged sample
    gps = Stream(np.arange(7.0, 10.0, 0.2), np.tile([-34.9, -56.2, 30.0], (15, 1)), "GPS")
    slow = Stream(np.array([0.0, 1.0, 5.0, 9.9]), np.array([1.0, 2.0, 3.0, 4.0]), "BAT.Curr")
    fields, notes = on_magnetometer_clock(times, {"gyroscope": gyro, "position": gps, "current": slow})
    assert set(fields) == {"gyroscope", "current"} and fields["gyroscope"].shape == (500, 3)
    assert "gyroscope from IMU.GyrX..Z at 400 Hz (linear)" in notes[0]
    # Current at about 0.4 Hz: a hold time of 5 median intervals; none of its gaps is longer.
    assert "current from BAT.Curr" in notes[0] and np.isfinite(fields["current"]).all()
    assert any("position (GPS) covers less than half" in note for note in notes)
    assert any("1 non-finite samples dropped" in note for note in notes)
    assert MIN_HOLD_SECONDS == 0.5
