"""ROS 2: Imu gyroscope and orientation, Odometry, NavSatFix, BatteryState and the bag's UTC
of a simulated flight written by tests/support/ros2_writer.py in ROS's frames (FLU, ENU)."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from rumbo.io import read_log

pytest.importorskip("rosbags")
from rosbags.rosbag2 import StoragePlugin  # noqa: E402

from support.flight_support import check_signals, simulate_flight  # noqa: E402
from support.ros2_writer import imu, magnetic_field, write_bag, write_flight_bag  # noqa: E402


@pytest.fixture(scope="module")
def flight():
    return simulate_flight(seconds=6.0)


@pytest.mark.parametrize("storage", [StoragePlugin.MCAP, StoragePlugin.SQLITE3])
def test_every_signal_matches_the_flight(tmp_path, flight, storage):
    write_flight_bag(tmp_path / "bag", flight, storage=storage)
    log = read_log(tmp_path / "bag", units="gauss")
    # float64 throughout, converted FLU/ENU → FRD/NED here and in the writer: rounding only.
    # The Imu's orientation is at every base sample (no interpolation); the battery's current is float32.
    check_signals(
        log,
        flight,
        attitude_every=1,
        quantum={"attitude": 1e-12, "current": 40 * np.finfo(np.float32).eps},
        absent=("throttle",),
    )
    np.testing.assert_allclose(log.magnetometer, flight.at_magnetometer("magnetometer_gauss"), rtol=1e-12)
    assert log.attitude_source == "ROS /imu/data (Imu.orientation)" and log.throttle is None
    assert abs((log.start_utc - flight.start_utc()).total_seconds()) < 1e-6
    assert log.metadata == {"format": "ros2", "compass": "/imu/mag"}


def test_odometry_when_the_imu_has_no_orientation(tmp_path, flight):
    write_flight_bag(tmp_path / "bag", flight, imu_orientation=False, odometry=True)
    log = read_log(tmp_path / "bag", units="gauss")
    check_signals(
        log, flight, attitude_every=40, quantum={"current": 40 * np.finfo(np.float32).eps}, absent=("throttle",)
    )
    assert log.attitude_source == "ROS /odom (Odometry.pose)"
    assert any("yaw origin may be arbitrary" in note for note in log.notes)


def test_a_level_board_turning_left(tmp_path):
    # A level board facing east (FLU x = east: the identity orientation in ENU) turns at
    # 0.5 rad/s about z up: counter-clockwise seen from above, to the left.
    timed = []
    for i in range(40):
        ns = 1_700_000_000 * 10**9 + i * 10_000_000
        timed.append((ns, "/mag", magnetic_field(ns, (2e-5, 0.0, -4e-5))))
        timed.append((ns, "/imu", imu(ns, orientation=(1.0, 0.0, 0.0, 0.0), rate=(0.0, 0.0, 0.5))))
    write_bag(tmp_path / "bag", timed)
    log = read_log(tmp_path / "bag")
    attitude = Rotation.from_quat(log.attitude[:, [1, 2, 3, 0]])
    east = Rotation.from_euler("ZYX", [90.0, 0.0, 0.0], degrees=True)  # rumbo: heading 90°, FRD → NED
    assert (attitude.inv() * east).magnitude().max() < 1e-12
    np.testing.assert_allclose(log.gyroscope, np.tile([0.0, 0.0, -0.5], (40, 1)), atol=1e-12)  # z down: −0.5
    # The FRD rate through the FRD → NED attitude turns the heading from east toward north.
    later = attitude[0] * Rotation.from_rotvec(log.gyroscope[0] * 0.1)
    assert later.as_euler("ZYX", degrees=True)[0] == pytest.approx(90.0 - np.degrees(0.05), abs=1e-9)
    np.testing.assert_allclose(log.accelerometer, np.tile([0.0, 0.0, -1.0], (40, 1)), atol=1e-12)


def test_sim_time_and_unknown_rates(tmp_path):
    timed = []
    for i in range(30):
        ns = 5 * 10**9 + i * 20_000_000  # simulated time: 5 s after the simulation's start
        timed.append((ns, "/mag", magnetic_field(ns, (2e-5, 0.0, -4e-5))))
        timed.append((ns, "/imu", imu(ns, orientation=None, rate_known=False)))  # covariances −1
    write_bag(tmp_path / "bag", timed)
    log = read_log(tmp_path / "bag")
    assert log.start_utc is None and any("not wall-clock time" in note for note in log.notes)
    assert log.gyroscope is None and log.attitude is None and log.accelerometer is not None


def test_frames_named_ned_are_not_converted(tmp_path):
    # REP 103: a frame id ending in _ned is FRD (body) / NED (world) already.
    timed = []
    for i in range(30):
        ns = 1_700_000_000 * 10**9 + i * 20_000_000
        field = magnetic_field(ns, (2e-5, 1e-5, 4e-5))
        field.header.frame_id = "imu_link_ned"
        message = imu(ns, orientation=(1.0, 0.0, 0.0, 0.0), rate=(0.1, 0.2, 0.3), acceleration=(0.0, 0.0, -9.80665))
        message.header.frame_id = "imu_link_ned"
        timed += [(ns, "/mag", field), (ns, "/imu", message)]
    write_bag(tmp_path / "bag", timed)
    log = read_log(tmp_path / "bag")
    np.testing.assert_allclose(log.magnetometer, np.tile([20.0, 10.0, 40.0], (30, 1)), rtol=1e-12)
    np.testing.assert_allclose(log.gyroscope, np.tile([0.1, 0.2, 0.3], (30, 1)), rtol=1e-12)
    np.testing.assert_allclose(log.attitude, np.tile([1.0, 0.0, 0.0, 0.0], (30, 1)), atol=1e-12)
    assert "_ned suffix" in log.notes[0]
