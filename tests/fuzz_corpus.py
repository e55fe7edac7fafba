"""Small valid logs of every format rumbo reads, and the mutations the reader fuzzers apply.

Each seed is a complete, readable file of a few samples written from the format's
description (the writers in ``tests/ulog_writer.py`` and ``tests/dataflash_writer.py``,
``h5py`` and ``rosbags`` for HDF5 and MCAP). The fuzzers truncate, flip, overwrite,
splice and append bytes to them, so the readers meet damaged files that still start with
their format's magic header — the inputs that reach deep into the parsers.
"""

from __future__ import annotations

import random
import tempfile
from pathlib import Path

import numpy as np
from dataflash_writer import write_bin, write_text
from ulog_writer import SENSOR_ACCEL, SENSOR_MAG, write_ulog

__all__ = ["build_seeds", "mutate", "SUFFIXES"]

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
    write_ulog(path, [("sensor_mag", 0, SENSOR_MAG, mag), ("sensor_accel", 0, SENSOR_ACCEL, acc)])


def _dataflash_messages(rng: np.random.Generator) -> list:
    messages = [
        ("PARM", [0, "COMPASS_DIA_X", 1.0]),
        ("PARM", [0, "COMPASS_DIA_Y", 1.0]),
        ("PARM", [0, "COMPASS_DIA_Z", 1.0]),
    ]
    for i in range(_N):
        field = [int(v) for v in rng.integers(-400, 400, 3)]
        messages.append(("MAG", [i * 20_000, 0, *field, 5, -3, 2, 0, 0, 0, 1, 0]))
        messages.append(("IMU", [i * 20_000, 0, 0.0, 0.0, 0.0, 0.0, 0.0, -9.8, 0, 0, 25.0, 1, 1, 400, 400]))
    return messages


def _hdf5(path: Path, rng: np.random.Generator) -> None:
    import h5py

    with h5py.File(path, "w") as handle:
        handle["imu_mag"] = rng.normal(0, 30, (_N, 3))
        handle["imu_acc"] = np.tile([0.0, 0.0, 9.81], (_N, 1))
        handle.attrs["sampling_rate"] = 100.0


def _ros2(path: Path, rng: np.random.Generator) -> None:
    from rosbags.rosbag2 import StoragePlugin, Writer
    from rosbags.typesys import Stores, get_typestore

    store = get_typestore(Stores.ROS2_HUMBLE)
    types = store.types
    folder = path.parent / "bag"
    with Writer(folder, version=9, storage_plugin=StoragePlugin.MCAP) as writer:
        connection = writer.add_connection("/imu/mag", "sensor_msgs/msg/MagneticField", typestore=store)
        for i in range(_N):
            ns = 1_700_000_000 * 10**9 + i * 10_000_000
            stamp = types["builtin_interfaces/msg/Time"](sec=ns // 10**9, nanosec=ns % 10**9)
            field = rng.normal(0, 3e-5, 3)
            message = types["sensor_msgs/msg/MagneticField"](
                header=types["std_msgs/msg/Header"](stamp=stamp, frame_id="imu"),
                magnetic_field=types["geometry_msgs/msg/Vector3"](x=field[0], y=field[1], z=field[2]),
                magnetic_field_covariance=np.zeros(9),
            )
            writer.write(connection, ns, store.serialize_cdr(message, message.__msgtype__))
    storage = next(folder.glob("*.mcap"))
    path.write_bytes(storage.read_bytes())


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
