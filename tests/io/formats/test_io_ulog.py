"""PX4 ULog reader on files written by tests/support/ulog_writer.py (from the format specification)."""

from __future__ import annotations

import numpy as np
import pytest

from rumbo.cli import main
from rumbo.errors import FileFormatError
from rumbo.io import read_log

pytest.importorskip("pyulog")
from support.ulog_writer import SENSOR_ACCEL, SENSOR_MAG, VEHICLE_MAGNETOMETER, write_ulog  # noqa: E402


def _topic(fields, t, vectors, names=("x", "y", "z"), device=396825):
    data = {"timestamp": t, "timestamp_sample": t, "device_id": np.full(len(t), device, dtype=np.uint32)}
    for k, name in enumerate(names):
        data[name] = vectors[:, k].astype(np.float32)
    for kind, field in fields:
        data.setdefault(field, np.zeros(len(t), dtype=np.float32 if kind == "float" else np.uint32))
    return data


@pytest.fixture
def flight(tmp_path, rng):
    n = 200
    t_mag = 1_000_000 + np.arange(n, dtype=np.uint64) * 20_000  # 50 Hz, microseconds
    mag = rng.normal(0.0, 0.3, size=(n, 3))  # gauss
    t_acc = 995_000 + np.arange(4 * n + 10, dtype=np.uint64) * 5_000  # 200 Hz, starts before the magnetometer
    acc = np.column_stack([np.sin(t_acc * 1e-6), np.cos(t_acc * 1e-6), -9.80665 + 0 * t_acc])
    path = tmp_path / "flight.ulg"
    write_ulog(
        path,
        [
            ("sensor_mag", 0, SENSOR_MAG, _topic(SENSOR_MAG, t_mag, mag)),
            ("sensor_mag", 1, SENSOR_MAG, _topic(SENSOR_MAG, t_mag, 2 * mag, device=12345)),
            ("sensor_accel", 0, SENSOR_ACCEL, _topic(SENSOR_ACCEL, t_acc, acc)),
        ],
    )
    return path, mag.astype(np.float32).astype(float), t_mag, (t_acc, acc)


def test_round_trip(flight):
    path, mag, t_mag, (t_acc, acc) = flight
    log = read_log(path)
    assert log.magnetometer_units == "gauss" and log.accelerometer_units == "g"
    np.testing.assert_array_equal(log.magnetometer, mag)  # float32 in the file, exactly
    np.testing.assert_allclose(log.time, (t_mag - t_mag[0]) * 1e-6, rtol=0, atol=1e-9)
    # The accelerometer at 200 Hz is interpolated linearly onto the 50 Hz magnetometer
    # stamps; the magnetometer stamps coincide with accelerometer stamps (every 4th, offset 1),
    # so the result is the float32 accelerometer sample itself, divided by g.
    expected = acc.astype(np.float32).astype(float)[1::4][: len(mag)] / 9.80665
    np.testing.assert_allclose(log.accelerometer, expected, rtol=0, atol=1e-12)
    assert any("device_id 396825" in note for note in log.notes)
    second = read_log(path, instance=1, units="mgauss")
    np.testing.assert_allclose(second.magnetometer, 2 * mag * 1000.0, rtol=1e-6)


def test_slow_default_profile_is_noted(tmp_path, rng):
    t = 1_000_000 + np.arange(30, dtype=np.uint64) * 1_000_000  # 1 Hz
    path = tmp_path / "default.ulg"
    write_ulog(path, [("sensor_mag", 0, SENSOR_MAG, _topic(SENSOR_MAG, t, rng.normal(size=(30, 3))))])
    log = read_log(path)
    assert any("logged at 1.0 Hz" in note and "SDLOG_PROFILE" in note for note in log.notes)


def test_calibrated_topic_only(tmp_path, rng):
    t = 1_000_000 + np.arange(30, dtype=np.uint64) * 20_000
    names = ("magnetometer_ga[0]", "magnetometer_ga[1]", "magnetometer_ga[2]")
    vectors = rng.normal(size=(30, 3))
    path = tmp_path / "calibrated.ulg"
    write_ulog(
        path, [("vehicle_magnetometer", 0, VEHICLE_MAGNETOMETER, _topic(VEHICLE_MAGNETOMETER, t, vectors, names))]
    )
    with pytest.raises(FileFormatError, match="vehicle_magnetometer, which PX4 has already calibrated"):
        read_log(path)
    log = read_log(path, topic="vehicle_magnetometer")
    np.testing.assert_array_equal(log.magnetometer, vectors.astype(np.float32).astype(float))
    assert any("already calibrated" in note for note in log.notes)


def test_truncated_and_wrong_topic(tmp_path, flight, capsys):
    path, *_ = flight
    cut = tmp_path / "cut.ulg"
    cut.write_bytes(path.read_bytes()[:40])
    assert main(["fit", str(cut)]) == 2
    captured = capsys.readouterr()
    assert captured.out == "" and captured.err.count("\n") == 1 and "truncated or damaged" in captured.err
    with pytest.raises(FileFormatError, match="no sensor_mag instance 3"):
        read_log(path, instance=3)
