"""A minimal PX4 ULog writer, written from the file format specification (docs.px4.io,
"ULog File Format"), so tests can make logs without anyone's flight data."""

from __future__ import annotations

import struct
from collections.abc import Mapping, Sequence

import numpy as np

_TYPES = {"uint64_t": "Q", "uint32_t": "I", "uint8_t": "B", "float": "f", "int32_t": "i", "bool": "?"}


def _message(kind: bytes, payload: bytes) -> bytes:
    return struct.pack("<HB", len(payload), kind[0]) + payload


def write_ulog(
    path,
    topics: Sequence[tuple[str, int, Sequence[tuple[str, str]], Mapping[str, np.ndarray]]],
    parameters: Mapping[str, float] = (),
    truncate_to: int | None = None,
) -> None:
    """``topics``: (name, multi_id, [(type, field), ...], {field: values}); messages are
    written interleaved in timestamp order, as a logger would."""
    out = bytearray(b"ULog\x01\x12\x35" + bytes([1]) + struct.pack("<Q", 0))
    out += _message(b"B", bytes(16) + struct.pack("<3Q", 0, 0, 0))
    for name, _, fields, _ in {t[0]: t for t in topics}.values():
        text = f"{name}:" + "".join(f"{kind} {field};" for kind, field in fields)
        out += _message(b"F", text.encode())
    out += _message(b"I", bytes([len("char[6] sys_name")]) + b"char[6] sys_name" + b"rumbo!")
    for key, value in dict(parameters).items():
        key_text = f"float {key}".encode()
        out += _message(b"P", bytes([len(key_text)]) + key_text + struct.pack("<f", value))
    rows = []
    for msg_id, (name, multi_id, fields, data) in enumerate(topics):
        out += _message(b"A", struct.pack("<BH", multi_id, msg_id) + name.encode())
        layout = "<" + "".join(_TYPES[kind] for kind, _ in fields)
        for i in range(len(data["timestamp"])):
            values = [data[field][i].item() for _, field in fields]
            rows.append((int(data["timestamp"][i]), msg_id, struct.pack(layout, *values)))
    for _, msg_id, payload in sorted(rows, key=lambda row: (row[0], row[1])):
        out += _message(b"D", struct.pack("<H", msg_id) + payload)
    with open(path, "wb") as stream:
        stream.write(bytes(out[:truncate_to]) if truncate_to else bytes(out))


SENSOR_MAG = [
    ("uint64_t", "timestamp"),
    ("uint64_t", "timestamp_sample"),
    ("uint32_t", "device_id"),
    ("float", "x"),
    ("float", "y"),
    ("float", "z"),
    ("float", "temperature"),
    ("uint32_t", "error_count"),
]
SENSOR_ACCEL = [
    ("uint64_t", "timestamp"),
    ("uint64_t", "timestamp_sample"),
    ("uint32_t", "device_id"),
    ("float", "x"),
    ("float", "y"),
    ("float", "z"),
    ("float", "temperature"),
]
VEHICLE_MAGNETOMETER = [
    ("uint64_t", "timestamp"),
    ("uint64_t", "timestamp_sample"),
    ("uint32_t", "device_id"),
    ("float", "magnetometer_ga[0]"),
    ("float", "magnetometer_ga[1]"),
    ("float", "magnetometer_ga[2]"),
]
