"""Small valid logs of every format rumbo reads, and the mutations the reader fuzzers apply.

Each seed is a complete, readable file of a few samples written from the format's
description (the writers in ``tests/support/ulog_writer.py`` and ``tests/support/dataflash_writer.py``,
``h5py`` and ``rosbags`` for HDF5 and MCAP, ``tests/support/matlab_writer.py`` for MATLAB
v5 and v7.3), with every signal its reader takes beside the
magnetometer (gyroscope, attitude, position and UTC, current, throttle, metadata). The
fuzzers truncate, flip, overwrite, splice and append bytes to them, so the readers meet
damaged files that still start with their format's magic header — the inputs that reach
deep into the parsers.
"""

from __future__ import annotations

import random
import tempfile
from pathlib import Path

import numpy as np

from support.dataflash_writer import write_bin, write_text
from support.ulog_writer import (
    ACTUATOR_MOTORS,
    BATTERY_STATUS,
    INFO,
    SENSOR_ACCEL,
    SENSOR_GPS,
    SENSOR_GYRO,
    SENSOR_MAG,
    VEHICLE_ATTITUDE,
    write_ulog,
)

__all__ = ["build_seeds", "mutate", "SUFFIXES", "legacy_dataflash_seed"]

#: Format → file name suffix the seed is written with (the CLI sniffs and uses it).
SUFFIXES = {
    "csv": ".csv",
    "mongoose": ".txt",
    "uquad": ".log",
    "ulog": ".ulg",
    "dataflash": ".bin",
    "dataflash-text": ".log",
    "hdf5": ".hdf5",
    "ros2": ".mcap",
    "matlab": ".mat",
    "matlab-v73": ".mat",
}

_N = 12


def _rows(rng: np.random.Generator) -> np.ndarray:
    return rng.integers(-400, 400, size=(_N, 9)).astype(float)


def _csv(path: Path, rng: np.random.Generator) -> None:
    rows = _rows(rng)
    path.write_text(
        "t,ax,ay,az,mx,my,mz\n"
        + "\n".join(",".join(f"{v:g}" for v in [i * 0.02, *r[:6]]) for i, r in enumerate(rows))
        + "\n"
    )


def _mongoose(path: Path, rng: np.random.Generator) -> None:
    rows = _rows(rng)
    path.write_text("".join(f"!ANG:1.50,-2.25,181.00,RAW:,{','.join(f'{v:.0f}' for v in r)},***\n" for r in rows))


def _uquad(path: Path, rng: np.random.Generator) -> None:
    rows = _rows(rng)
    path.write_text(
        "".join("\t".join(["A", "10000", *(f"{v:.0f}" for v in r), "215", "101325", "Z"]) + "\n" for r in rows)
    )


def _ulog(path: Path, rng: np.random.Generator) -> None:
    stamps = np.arange(_N, dtype=np.uint64) * 20_000 + 1_000_000
    mag = {
        "timestamp": stamps,
        "timestamp_sample": stamps,
        "device_id": np.full(_N, 7, dtype=np.uint32),
        "x": rng.normal(0, 0.3, _N).astype(np.float32),
        "y": rng.normal(0, 0.3, _N).astype(np.float32),
        "z": rng.normal(0, 0.3, _N).astype(np.float32),
        "temperature": np.zeros(_N, np.float32),
        "error_count": np.zeros(_N, np.uint32),
    }
    acc = {
        "timestamp": stamps,
        "timestamp_sample": stamps,
        "device_id": np.full(_N, 8, dtype=np.uint32),
        "x": np.zeros(_N, np.float32),
        "y": np.zeros(_N, np.float32),
        "z": np.full(_N, -9.8, np.float32),
        "temperature": np.zeros(_N, np.float32),
    }
    gyro = {**acc, "device_id": np.full(_N, 9, dtype=np.uint32), "z": rng.normal(0, 0.5, _N).astype(np.float32)}
    gyro["error_count"] = np.zeros(_N, np.uint32)
    half = np.sqrt(0.5)
    attitude = {"timestamp": stamps, "timestamp_sample": stamps, "quat_reset_counter": np.zeros(_N, np.uint8)}
    for k, value in enumerate((half, 0.0, 0.0, half)):
        attitude[f"q[{k}]"] = np.full(_N, value, np.float32)
        attitude[f"delta_q_reset[{k}]"] = np.zeros(_N, np.float32)
    slow = stamps[::3]
    gps = {
        "timestamp": slow,
        "timestamp_sample": slow,
        "device_id": np.full(len(slow), 11, np.uint32),
        "latitude_deg": -34.9 + 1e-6 * np.arange(len(slow)),
        "longitude_deg": np.full(len(slow), -56.16),
        "altitude_msl_m": np.full(len(slow), 43.0),
        "altitude_ellipsoid_m": np.full(len(slow), 58.0),
        "fix_type": np.full(len(slow), 3, np.uint8),
        "timestamp_time_relative": np.zeros(len(slow), np.int32),
        "time_utc_usec": (1_710_079_200_000_000 + slow).astype(np.uint64),
        "satellites_used": np.full(len(slow), 12, np.uint8),
    }
    battery = {
        "timestamp": slow,
        "voltage_v": np.full(len(slow), 16.0, np.float32),
        "current_a": np.linspace(5.0, 12.0, len(slow)).astype(np.float32),
        "remaining": np.full(len(slow), 0.8, np.float32),
        "connected": np.ones(len(slow), bool),
    }
    motors = {"timestamp": slow, "timestamp_sample": slow, "reversible_flags": np.zeros(len(slow), np.uint16)}
    for k in range(12):
        motors[f"control[{k}]"] = np.full(len(slow), 0.4 if k < 4 else np.nan, np.float32)
    topics = [
        ("sensor_mag", 0, SENSOR_MAG, mag),
        ("sensor_accel", 0, SENSOR_ACCEL, acc),
        ("sensor_gyro", 0, SENSOR_GYRO, gyro),
        ("vehicle_attitude", 0, VEHICLE_ATTITUDE, attitude),
        ("sensor_gps", 0, SENSOR_GPS, gps),
        ("battery_status", 0, BATTERY_STATUS, battery),
        ("actuator_motors", 0, ACTUATOR_MOTORS, motors),
    ]
    write_ulog(path, topics, info=INFO)


def _dataflash_messages(rng: np.random.Generator, signals: bool = True) -> list:
    messages = [
        ("PARM", [0, "COMPASS_DIA_X", 1.0]),
        ("PARM", [0, "COMPASS_DIA_Y", 1.0]),
        ("PARM", [0, "COMPASS_DIA_Z", 1.0]),
    ]
    if signals:
        messages += [("PARM", [0, name, value]) for name, value in _DATAFLASH_PARAMETERS.items()]
        messages += [
            ("MSG", [0, "ArduCopter V4.5.7 (2a3dc4b7)"]),
            ("MSG", [0, "CubeOrange 003A0021 3331510A 39363430"]),
        ]
    for i in range(_N):
        field = [int(v) for v in rng.integers(-400, 400, 3)]
        messages.append(("MAG", [i * 20_000, 0, *field, 5, -3, 2, 0, 0, 0, 1, 0]))
        messages.append(("IMU", [i * 20_000, 0, 0.0, 0.0, 0.1, 0.0, 0.0, -9.8, 0, 0, 25.0, 1, 1, 400, 400]))
        if signals and i % 3 == 0:
            t = i * 20_000
            messages.append(("ATT", [t, 0.0, 1.5, 0.0, -2.0, 0.0, 181.0 + i, 3]))
            gps = [t, 0, 3, 356_400_000 + t // 1000, 2305, 12, 0.8, -34.9, -56.16, 43.0, 5.0, 0.0, 0.0, 0.0, 1]
            messages.append(("GPS", gps))
            messages.append(("BAT", [t, 0, 16.0, 16.1, 8.0 + i, 0.0, 0.0, 25.0, 0.01]))
            messages.append(("CTUN", [t, 0.0, 0.0, 0.4, 0.4, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0, 0]))
            messages.append(("RCOU", [t, 1420, 1430, 1440, 1450, 1500, 1500, *([0] * 8)]))
    return messages


_DATAFLASH_PARAMETERS = {
    "SYSID_THISMAV": 3.0,
    "COMPASS_DEV_ID": 97539.0,
    "MOT_PWM_MIN": 1100.0,
    "MOT_PWM_MAX": 1900.0,
    **{f"SERVO{k}_FUNCTION": 32.0 + k for k in range(1, 5)},
}


def legacy_dataflash_seed(path: Path) -> None:
    """The DataFlash seed as it was when fuzzing found a file pymavlink loops on (before the
    seeds carried more than MAG, IMU and PARM), its random draws replayed in order."""
    rng = np.random.default_rng(9)
    for _ in range(3):  # the csv, mongoose and uquad seeds
        rng.integers(-400, 400, size=(_N, 9))
    for _ in range(3):  # the ulog seed's magnetometer
        rng.normal(0, 0.3, _N)
    write_bin(path, _dataflash_messages(rng, signals=False))


def _hdf5(path: Path, rng: np.random.Generator) -> None:
    import h5py

    with h5py.File(path, "w") as handle:
        handle["imu_mag"] = rng.normal(0, 30, (_N, 3))
        handle["imu_acc"] = np.tile([0.0, 0.0, 9.81], (_N, 1))
        handle["imu_gyr"] = rng.normal(0, 0.5, (_N, 3))
        quat = np.tile([np.sqrt(0.5), 0.0, 0.0, np.sqrt(0.5)], (_N, 1))
        quat[4] = np.nan  # optical tracking dropped out
        handle["opt_quat"] = quat
        handle["movement"] = np.arange(_N) % 2 == 0
        handle.attrs["sampling_rate"] = 100.0


def _ros2(path: Path, rng: np.random.Generator) -> None:
    from support.ros2_writer import battery_state, imu, magnetic_field, nav_sat_fix, odometry_message, write_bag

    folder = path.parent / "bag"
    orientation = (np.sqrt(0.5), 0.0, 0.0, np.sqrt(0.5))
    timed = []
    for i in range(_N):
        ns = 1_700_000_000 * 10**9 + i * 10_000_000
        timed.append((ns, "/imu/mag", magnetic_field(ns, rng.normal(0, 3e-5, 3))))
        timed.append((ns, "/imu/data", imu(ns, orientation=orientation, rate=(0.0, 0.0, 0.3))))
        if i % 3 == 0:
            timed.append((ns, "/odom", odometry_message(ns, orientation)))
            timed.append((ns, "/fix", nav_sat_fix(ns, -34.9, -56.16, 58.0)))
            timed.append((ns, "/battery", battery_state(ns, 8.0)))
    write_bag(folder, timed)
    storage = next(folder.glob("*.mcap"))
    path.write_bytes(storage.read_bytes())


def _matlab_variables(rng: np.random.Generator) -> dict:
    stamps = np.arange(_N) * 0.02
    directions = rng.normal(size=(_N, 3))  # a board turned between samples: m/s² by its size, in no frame
    return {
        "mag": np.column_stack([stamps, rng.normal(0, 30, (_N, 3))]),
        "acc": np.column_stack([stamps, 9.8 * directions / np.linalg.norm(directions, axis=1, keepdims=True)]),
        "gyro": np.column_stack([stamps, rng.normal(0, 0.5, (_N, 3))]),
        "fs": 50.0,
        "note": "hand turn",
    }


def _matlab(path: Path, rng: np.random.Generator) -> None:
    from support.matlab_writer import write_v5

    write_v5(path, _matlab_variables(rng))


def _matlab_v73(path: Path, rng: np.random.Generator) -> None:
    from support.matlab_writer import write_v73

    write_v73(path, _matlab_variables(rng))


def build_seeds() -> dict[str, bytes]:
    """Format → bytes of a small valid log (formats whose library is missing are left out)."""
    rng = np.random.default_rng(9)
    writers = {
        "csv": _csv,
        "mongoose": _mongoose,
        "uquad": _uquad,
        "ulog": _ulog,
        "dataflash": lambda path, rng: write_bin(path, _dataflash_messages(rng)),
        "dataflash-text": lambda path, rng: write_text(path, _dataflash_messages(rng)),
        "hdf5": _hdf5,
        "ros2": _ros2,
        "matlab": _matlab,
        "matlab-v73": _matlab_v73,
    }
    seeds = {}
    with tempfile.TemporaryDirectory() as folder:
        for name, write in writers.items():
            path = Path(folder) / f"seed{SUFFIXES[name]}"
            try:
                write(path, rng)
            except ImportError:
                continue
            seeds[name] = path.read_bytes()
    return seeds


#: Values that break parsers: lengths, sign bits, NaN/inf patterns, zeros.
_SPECIAL = [
    b"\x00",
    b"\xff",
    b"\x7f",
    b"\x80",
    b"\x00\x00\xc0\x7f",
    b"\x00\x00\x80\x7f",
    b"\xff\xff\xff\xff",
    b"\n",
    b",",
]


def mutate(seed: bytes, rng: random.Random, keep_header: int = 8) -> bytes:
    """One damaged copy of ``seed``: truncated, bit-flipped, overwritten with special values,
    spliced, or followed by random bytes; the first ``keep_header`` bytes (the magic) stay."""
    data = bytearray(seed)
    for _ in range(rng.choice([1, 1, 2, 3, 8])):
        kind = rng.randrange(6)
        start = rng.randrange(min(keep_header, len(data)), max(len(data), keep_header + 1))
        if kind == 0:
            del data[start:]
        elif kind == 1 and start < len(data):
            data[start] ^= 1 << rng.randrange(8)
        elif kind == 2:
            data[start : start + 4] = rng.choice(_SPECIAL)
        elif kind == 3:
            other = rng.randrange(len(data) + 1)
            data[start:start] = data[other : other + rng.randrange(1, 64)]
        elif kind == 4:
            data += bytes(rng.randrange(256) for _ in range(rng.randrange(1, 64)))
        else:
            del data[start : start + rng.randrange(1, 32)]
    return bytes(data)
