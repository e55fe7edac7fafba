"""PX4 ULogs from before 1.9 (issue 26, item 3c): no sensor_mag, the magnetometer only in
sensor_combined.magnetometer_ga, written by tests/support/ulog_writer.py in v1.8's layout."""

from __future__ import annotations

import numpy as np
import pytest

from rumbo.cli import main
from rumbo.errors import FileFormatError
from rumbo.io import read_log

pytest.importorskip("pyulog")
from support.ulog_writer import SENSOR_MAG, old_px4_topics, write_ulog  # noqa: E402

_CALIBRATION = {
    "CAL_MAG_PRIME": 196608.0,
    "CAL_MAG0_ID": 196608.0,
    "CAL_MAG0_XOFF": 0.052,
    "CAL_MAG0_YOFF": -0.013,
    "CAL_MAG0_ZOFF": 0.11,
    "CAL_MAG0_XSCALE": 1.02,
    "CAL_MAG0_YSCALE": 0.99,
    "CAL_MAG0_ZSCALE": 1.01,
}


def _old_log(path, rng, n=400, every=4, extra_topics=()):
    stamps = 2_000_000 + np.arange(n, dtype=np.uint64) * 4_000  # 250 Hz, microseconds
    gyro = rng.normal(0.0, 0.2, (n, 3))
    acc = rng.normal(0.0, 0.2, (n, 3)) + [0.0, 0.0, -9.80665]
    directions = rng.normal(size=(n, 3))
    mag = 0.5 * directions / np.linalg.norm(directions, axis=1, keepdims=True) + [0.05, -0.02, 0.1]  # a turned board
    write_ulog(path, [*old_px4_topics(stamps, gyro, acc, mag, every), *extra_topics], parameters=_CALIBRATION)
    return stamps, gyro, acc, mag


def test_the_magnetometer_from_sensor_combined(tmp_path, rng):
    path = tmp_path / "px4_v1_8.ulg"
    stamps, gyro, acc, mag = _old_log(path, rng)
    log = read_log(path)
    # One sample per magnetometer reading (the topic repeats it 4 times), at its own stamp.
    np.testing.assert_array_equal(log.magnetometer, mag[::4].astype(np.float32).astype(float))
    np.testing.assert_allclose(log.time, (stamps[::4] - stamps[0]) * 1e-6, atol=1e-9)
    assert log.magnetometer_units == "gauss" and log.accelerometer_units == "g"
    np.testing.assert_allclose(np.median(log.accelerometer[:, 2]), -1.0, atol=0.02)
    assert log.gyroscope is not None and log.gyroscope.shape == log.magnetometer.shape
    note = next(note for note in log.notes if "sensor_combined.magnetometer_ga" in note)
    assert "already calibrated by PX4" in note and "CAL_MAG0_* applied: XOFF 0.052" in note and "ZSCALE 1.01" in note
    again = read_log(path, topic="sensor_combined")
    np.testing.assert_array_equal(again.magnetometer, log.magnetometer)


def test_topic_sensor_combined_on_the_command_line(tmp_path, rng, capsys):
    path = tmp_path / "old.ulg"
    _old_log(path, rng)
    out = tmp_path / "cal.json"
    status = main(["fit", str(path), "--topic", "sensor_combined", "--quiet", "-o", str(out)])
    err = capsys.readouterr().err
    assert status == 0, err
    assert '"raw_units": "gauss"' in out.read_text()


def test_sensor_mag_wins_when_the_log_has_both(tmp_path, rng):
    path = tmp_path / "both.ulg"
    t = 2_000_000 + np.arange(100, dtype=np.uint64) * 16_000
    raw = rng.normal(0.0, 0.3, (100, 3))
    data = {"timestamp": t, "timestamp_sample": t, "device_id": np.full(100, 7, np.uint32)}
    data.update({axis: raw[:, k].astype(np.float32) for k, axis in enumerate("xyz")})
    data.update(temperature=np.zeros(100, np.float32), error_count=np.zeros(100, np.uint32))
    _old_log(path, rng, extra_topics=[("sensor_mag", 0, SENSOR_MAG, data)])
    log = read_log(path)
    np.testing.assert_array_equal(log.magnetometer, raw.astype(np.float32).astype(float))
    assert not any("sensor_combined.magnetometer_ga" in note for note in log.notes)
    np.testing.assert_array_equal(read_log(path, topic="sensor_combined").magnetometer.shape, (100, 3))


def test_a_new_sensor_combined_has_no_magnetometer(tmp_path, rng):
    path = tmp_path / "new.ulg"
    t = 2_000_000 + np.arange(50, dtype=np.uint64) * 4_000
    fields = [("uint64_t", "timestamp"), ("float[3]", "gyro_rad"), ("float[3]", "accelerometer_m_s2")]
    data = {"timestamp": t}
    data.update({f"gyro_rad[{k}]": np.zeros(50, np.float32) for k in range(3)})
    data.update({f"accelerometer_m_s2[{k}]": np.zeros(50, np.float32) for k in range(3)})
    write_ulog(path, [("sensor_combined", 0, fields, data)])
    with pytest.raises(FileFormatError, match="no sensor_mag instance 0"):
        read_log(path)
    with pytest.raises(FileFormatError, match="leave out --topic sensor_combined"):
        read_log(path, topic="sensor_combined")
