"""ROS 2 reader on bags the test writes with rosbags' own writer (MCAP and SQLite3)."""

from __future__ import annotations

import shutil

import numpy as np
import pytest

from rumbo.cli import main
from rumbo.errors import FileFormatError
from rumbo.io import read_log

pytest.importorskip("rosbags")
from rosbags.rosbag2 import StoragePlugin, Writer  # noqa: E402
from rosbags.typesys import Stores, get_typestore  # noqa: E402

STORE = get_typestore(Stores.ROS2_HUMBLE)
T = STORE.types


def _header(ns):
    return T["std_msgs/msg/Header"](
        stamp=T["builtin_interfaces/msg/Time"](sec=ns // 10**9, nanosec=ns % 10**9), frame_id="imu_link"
    )


def _write_bag(path, rng, storage=StoragePlugin.MCAP, n=60, extra_topic=False, extra_imu=False):
    field = rng.normal(0.0, 3e-5, size=(n, 3))  # tesla
    acc = np.column_stack([rng.normal(0, 0.1, n), rng.normal(0, 0.1, n), np.full(n, 9.80665)])  # z up at rest
    vector = T["geometry_msgs/msg/Vector3"]
    with Writer(path, version=9, storage_plugin=storage) as writer:
        mag = writer.add_connection("/imu/mag", "sensor_msgs/msg/MagneticField", typestore=STORE)
        imu = writer.add_connection("/imu/data", "sensor_msgs/msg/Imu", typestore=STORE)
        other = (
            writer.add_connection("/other/mag", "sensor_msgs/msg/MagneticField", typestore=STORE)
            if extra_topic
            else None
        )
        other_imu = writer.add_connection("/other/imu", "sensor_msgs/msg/Imu", typestore=STORE) if extra_imu else None
        for i in range(n):
            ns = 1_700_000_000 * 10**9 + i * 10_000_000  # 100 Hz
            message = T["sensor_msgs/msg/MagneticField"](
                header=_header(ns),
                magnetic_field=vector(x=field[i, 0], y=field[i, 1], z=field[i, 2]),
                magnetic_field_covariance=np.zeros(9),
            )
            writer.write(mag, ns, STORE.serialize_cdr(message, message.__msgtype__))
            if other is not None:
                writer.write(other, ns, STORE.serialize_cdr(message, message.__msgtype__))
            imu_message = T["sensor_msgs/msg/Imu"](
                header=_header(ns),
                orientation=T["geometry_msgs/msg/Quaternion"](x=0, y=0, z=0, w=1),
                orientation_covariance=np.zeros(9),
                angular_velocity=vector(x=0, y=0, z=0),
                angular_velocity_covariance=np.zeros(9),
                linear_acceleration=vector(x=acc[i, 0], y=acc[i, 1], z=acc[i, 2]),
                linear_acceleration_covariance=np.zeros(9),
            )
            writer.write(imu, ns, STORE.serialize_cdr(imu_message, imu_message.__msgtype__))
            if other_imu is not None:  # the same vehicle's second IMU, upside down
                imu_message.linear_acceleration.z = -acc[i, 2]
                writer.write(other_imu, ns, STORE.serialize_cdr(imu_message, imu_message.__msgtype__))
    return field, acc


@pytest.mark.parametrize("storage", [StoragePlugin.MCAP, StoragePlugin.SQLITE3])
def test_round_trip_tesla_to_units_and_frd(tmp_path, rng, storage):
    field, acc = _write_bag(tmp_path / "bag", rng, storage)
    log = read_log(tmp_path / "bag", units="nT")
    flip = np.array([1.0, -1.0, -1.0])  # REP 103 FLU → FRD
    # 1 T = 1e9 nT; the product of a float64 and 1e9 rounds to ~1e-16 relative.
    np.testing.assert_allclose(log.magnetometer, field * flip * 1e9, rtol=1e-12)
    np.testing.assert_allclose(log.accelerometer, acc * flip / 9.80665, rtol=1e-12)
    np.testing.assert_allclose(log.time, np.arange(60) * 0.01, atol=1e-6)


def test_single_mcap_file_without_metadata(tmp_path, rng):
    field, _ = _write_bag(tmp_path / "bag", rng)
    alone = tmp_path / "alone.mcap"
    shutil.copy(next((tmp_path / "bag").glob("*.mcap")), alone)
    log = read_log(alone)
    np.testing.assert_allclose(log.magnetometer[:, 0], field[:, 0] * 1e6, rtol=1e-12)


def test_topics_and_damage(tmp_path, rng, capsys):
    _write_bag(tmp_path / "bag", rng, extra_topic=True)
    with pytest.raises(FileFormatError, match="several sensor_msgs/msg/MagneticField topics"):
        read_log(tmp_path / "bag")
    assert len(read_log(tmp_path / "bag", topic="/other/mag")) == 60
    with pytest.raises(FileFormatError, match="holds sensor_msgs/msg/Imu"):
        read_log(tmp_path / "bag", topic="/imu/data")
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(next((tmp_path / "bag").glob("*.mcap")).read_bytes()[:200])
    assert main(["fit", str(cut)]) == 2
    captured = capsys.readouterr()
    assert captured.err.count("\n") == 1 and "not a readable ROS 2 bag" in captured.err


def test_several_imu_topics_need_a_choice(tmp_path, rng):
    _, acc = _write_bag(tmp_path / "bag", rng, extra_imu=True)
    log = read_log(tmp_path / "bag")
    assert log.accelerometer is None and any("--imu-topic" in note for note in log.notes)
    chosen = read_log(tmp_path / "bag", imu_topic="/other/imu")
    np.testing.assert_allclose(chosen.accelerometer[:, 2], acc[:, 2] / 9.80665, rtol=1e-12)  # FLU z up -> FRD
    with pytest.raises(FileFormatError, match="no topic /nope"):
        read_log(tmp_path / "bag", imu_topic="/nope")


def test_imu_topic_option_reaches_the_reader():
    from rumbo.cli import build_parser
    from rumbo.cli.common import reading_of

    args = build_parser().parse_args(["fit", "bag", "--imu-topic", "/other/imu"])
    assert reading_of(args)["imu_topic"] == "/other/imu"


def test_a_field_beyond_float_range_in_microtesla_is_refused(tmp_path):
    # Found by make fuzz: 1e303 T is finite but overflows to inf in µT, with a numpy warning.
    class Huge:
        @staticmethod
        def normal(loc, scale, size):
            return np.full(size, 1e303)

    _write_bag(tmp_path / "bag", Huge())
    with np.errstate(all="raise"), pytest.raises(FileFormatError, match="beyond any field"):
        read_log(tmp_path / "bag")
