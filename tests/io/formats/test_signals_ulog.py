"""PX4 ULog: gyroscope, attitude, position, UTC, current, throttle and metadata of a simulated
flight written by tests/support/ulog_writer.py, against the simulation's truth."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from rumbo.io import read_log

pytest.importorskip("pyulog")
from support.flight_support import check_signals, simulate_flight  # noqa: E402
from support.ulog_writer import INFO, SENSOR_MAG, VEHICLE_ATTITUDE, flight_topics, write_ulog  # noqa: E402

F32 = np.finfo(np.float32).eps


@pytest.fixture(scope="module")
def flight():
    return simulate_flight()


@pytest.mark.parametrize("legacy_gps", [False, True])
def test_every_signal_matches_the_flight(tmp_path, flight, legacy_gps):
    path = tmp_path / "flight.ulg"
    write_ulog(path, flight_topics(flight, legacy_gps=legacy_gps), info=INFO)
    log = read_log(path)
    # float32 in the file: half an ulp of the largest values (gyro < 1 rad/s, acc < 12 m/s²,
    # unit quaternions, current < 40 A); legacy GPS stores 1e-7 degrees and millimetres.
    position = (0.5e-7, 0.5e-7, 0.5e-3) if legacy_gps else (1e-9, 1e-9, 1e-9)
    quantum = {
        "gyroscope": F32,
        "accelerometer": 12 * F32 / 9.80665,
        "attitude": 4 * F32,
        "position": position,
        "current": 40 * F32,
        "throttle": F32,
    }
    check_signals(log, flight, attitude_every=40, quantum=quantum)
    assert log.attitude_source == "PX4 vehicle_attitude" and not log.attitude_reference
    assert abs((log.start_utc - flight.start_utc()).total_seconds()) < 1e-6
    assert log.metadata == {
        "format": "ulog",
        "vehicle": "000200000000203331354e30501000450029",
        "hardware": "PX4_FMU_V5",
        "firmware": "v1.14.3",
        "compass": "396825",
    }
    assert "slerp" in " ".join(log.notes)
    assert "board is rotated" not in " ".join(log.notes)


def test_a_rotated_board_is_noted(tmp_path, flight):
    path = tmp_path / "rotated.ulg"
    write_ulog(path, flight_topics(flight), parameters={"SENS_BOARD_ROT": 4.0}, info=INFO)
    assert any("SENS_BOARD_ROT = 4" in note and "board's frame" in note for note in read_log(path).notes)


def test_a_level_board_keeps_px4s_convention(tmp_path):
    # vehicle_attitude is FRD → NED, Hamilton, w first: rumbo's own. A board pitched 10° nose
    # up and heading 30° sees its nose rise (negative down component) toward north-east.
    t = (1_000_000 + np.arange(50) * 20_000).astype(np.uint64)
    q = Rotation.from_euler("ZYX", [30.0, 10.0, 0.0], degrees=True).as_quat()[[3, 0, 1, 2]]
    attitude = {"timestamp": t, "timestamp_sample": t, "quat_reset_counter": np.zeros(50, np.uint8)}
    attitude.update({f"q[{k}]": np.full(50, q[k], np.float32) for k in range(4)})
    attitude.update({f"delta_q_reset[{k}]": np.zeros(50, np.float32) for k in range(4)})
    mag = {"timestamp": t, "timestamp_sample": t, "device_id": np.full(50, 1, np.uint32)}
    mag.update({name: np.full(50, value, np.float32) for name, value in zip("xyz", (0.2, 0.0, 0.4))})
    mag.update({"temperature": np.zeros(50, np.float32), "error_count": np.zeros(50, np.uint32)})
    path = tmp_path / "level.ulg"
    write_ulog(path, [("sensor_mag", 0, SENSOR_MAG, mag), ("vehicle_attitude", 0, VEHICLE_ATTITUDE, attitude)])
    nose = Rotation.from_quat(read_log(path).attitude[:, [1, 2, 3, 0]]).apply([1.0, 0.0, 0.0])
    expected = [
        np.cos(np.radians(10)) * np.cos(np.radians(30)),
        np.cos(np.radians(10)) * np.sin(np.radians(30)),
        -np.sin(np.radians(10)),
    ]
    np.testing.assert_allclose(nose, np.tile(expected, (50, 1)), atol=1e-6)


def test_unknown_current_and_a_late_gps_are_left_out_with_notes(tmp_path, flight):
    topics = flight_topics(flight)
    battery = dict(topics[5][3])
    battery["current_a"] = np.full(len(battery["timestamp"]), -1.0, np.float32)  # PX4: unknown
    gps_name, _, gps_fields, gps = topics[4]
    gps = dict(gps)
    late = np.arange(len(gps["timestamp"])) < 0.7 * len(gps["timestamp"])
    gps["fix_type"] = np.where(late, 1, 3).astype(np.uint8)  # no fix for the first 70 %
    topics[5] = (topics[5][0], 0, topics[5][2], battery)
    topics[4] = (gps_name, 0, gps_fields, gps)
    path = tmp_path / "partial.ulg"
    write_ulog(path, topics, info=INFO)
    log = read_log(path)
    assert log.current is None and log.position is None and log.gyroscope is not None
    notes = " ".join(log.notes)
    assert "current (battery_status.current_a)" in notes and "position (sensor_gps" in notes
    assert log.start_utc is not None  # the receiver knew the time before its fix
