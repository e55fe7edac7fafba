"""A minimal PX4 ULog writer, written from the file format specification (docs.px4.io,
"ULog File Format"), so tests can make logs without anyone's flight data.

Topics are declared with PX4's field types (``msg/*.msg``), arrays as ``"float[4]"`` whose
values are given as ``q[0]``, ``q[1]``, ...; :func:`flight_topics` writes a simulated flight
(``tests/support/flight_support.py``) as the topics a PX4 log carries."""

from __future__ import annotations

import datetime
import re
import struct
from collections.abc import Mapping, Sequence

import numpy as np

_TYPES = {
    "uint64_t": "Q",
    "int64_t": "q",
    "uint32_t": "I",
    "int32_t": "i",
    "uint16_t": "H",
    "int16_t": "h",
    "uint8_t": "B",
    "int8_t": "b",
    "float": "f",
    "double": "d",
    "bool": "?",
}
_ARRAY = re.compile(r"^(\w+)\[(\d+)\]$")
_EPOCH = datetime.datetime(1970, 1, 1, tzinfo=datetime.timezone.utc)


def _message(kind: bytes, payload: bytes) -> bytes:
    return struct.pack("<HB", len(payload), kind[0]) + payload


def _expand(fields: Sequence[tuple[str, str]]) -> list[tuple[str, str]]:
    """(scalar type, value key) of every packed value: arrays become name[0], name[1], ..."""
    expanded = []
    for kind, field in fields:
        array = _ARRAY.match(kind)
        if array:
            expanded += [(array.group(1), f"{field}[{k}]") for k in range(int(array.group(2)))]
        else:
            expanded.append((kind, field))
    return expanded


def _info(key: str, kind: str, value) -> bytes:
    text = f"{kind} {key}".encode()
    if kind.startswith("char["):
        payload = str(value).encode()
    else:
        payload = struct.pack("<" + _TYPES[kind], value)
    return _message(b"I", bytes([len(text)]) + text + payload)


def write_ulog(
    path,
    topics: Sequence[tuple[str, int, Sequence[tuple[str, str]], Mapping[str, np.ndarray]]],
    parameters: Mapping[str, float] = (),
    truncate_to: int | None = None,
    info: Mapping[str, tuple[str, object]] | None = None,
) -> None:
    """``topics``: (name, multi_id, [(type, field), ...], {field: values}); messages are
    written interleaved in timestamp order, as a logger would. ``info``: key → (type, value),
    e.g. ``{"sys_uuid": ("char[12]", "0123456789ab")}`` (default: ``sys_name``)."""
    out = bytearray(b"ULog\x01\x12\x35" + bytes([1]) + struct.pack("<Q", 0))
    out += _message(b"B", bytes(16) + struct.pack("<3Q", 0, 0, 0))
    for name, _, fields, _ in {t[0]: t for t in topics}.values():
        text = f"{name}:" + "".join(f"{kind} {field};" for kind, field in fields)
        out += _message(b"F", text.encode())
    for key, (kind, value) in (info or {"sys_name": ("char[6]", "rumbo!")}).items():
        out += _info(key, kind, value)
    for key, value in dict(parameters).items():
        key_text = f"float {key}".encode()
        out += _message(b"P", bytes([len(key_text)]) + key_text + struct.pack("<f", value))
    rows = []
    for msg_id, (name, multi_id, fields, data) in enumerate(topics):
        out += _message(b"A", struct.pack("<BH", multi_id, msg_id) + name.encode())
        packed = _expand(fields)
        layout = "<" + "".join(_TYPES[kind] for kind, _ in packed)
        for i in range(len(data["timestamp"])):
            values = [data[field][i].item() for _, field in packed]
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
SENSOR_GYRO = [*SENSOR_ACCEL, ("uint32_t", "error_count")]
VEHICLE_MAGNETOMETER = [
    ("uint64_t", "timestamp"),
    ("uint64_t", "timestamp_sample"),
    ("uint32_t", "device_id"),
    ("float", "magnetometer_ga[0]"),
    ("float", "magnetometer_ga[1]"),
    ("float", "magnetometer_ga[2]"),
]
#: PX4 before 1.9 (v1.8's msg/sensor_combined.msg): the magnetometer only here, calibrated, in gauss.
SENSOR_COMBINED_1_8 = [
    ("uint64_t", "timestamp"),
    ("float[3]", "gyro_rad"),
    ("uint32_t", "gyro_integral_dt"),
    ("int32_t", "accelerometer_timestamp_relative"),
    ("float[3]", "accelerometer_m_s2"),
    ("uint32_t", "accelerometer_integral_dt"),
    ("int32_t", "magnetometer_timestamp_relative"),
    ("float[3]", "magnetometer_ga"),
    ("int32_t", "baro_timestamp_relative"),
    ("float", "baro_alt_meter"),
    ("float", "baro_temp_celcius"),
]
#: sensor_combined's relative timestamp of a sensor whose values are invalid.
RELATIVE_TIMESTAMP_INVALID = 2147483647
VEHICLE_ATTITUDE = [
    ("uint64_t", "timestamp"),
    ("uint64_t", "timestamp_sample"),
    ("float[4]", "q"),
    ("float[4]", "delta_q_reset"),
    ("uint8_t", "quat_reset_counter"),
]
#: PX4 1.14 on (msg/SensorGps.msg): degrees and metres as float64.
SENSOR_GPS = [
    ("uint64_t", "timestamp"),
    ("uint64_t", "timestamp_sample"),
    ("uint32_t", "device_id"),
    ("double", "latitude_deg"),
    ("double", "longitude_deg"),
    ("double", "altitude_msl_m"),
    ("double", "altitude_ellipsoid_m"),
    ("uint8_t", "fix_type"),
    ("int32_t", "timestamp_time_relative"),
    ("uint64_t", "time_utc_usec"),
    ("uint8_t", "satellites_used"),
]
#: PX4 up to 1.13 (msg/vehicle_gps_position.msg): 1e-7 degrees and millimetres as int32.
VEHICLE_GPS_POSITION_1_13 = [
    ("uint64_t", "timestamp"),
    ("uint64_t", "time_utc_usec"),
    ("int32_t", "lat"),
    ("int32_t", "lon"),
    ("int32_t", "alt"),
    ("int32_t", "alt_ellipsoid"),
    ("uint8_t", "fix_type"),
    ("int32_t", "timestamp_time_relative"),
]
BATTERY_STATUS = [
    ("uint64_t", "timestamp"),
    ("float", "voltage_v"),
    ("float", "current_a"),
    ("float", "remaining"),
    ("bool", "connected"),
]
ACTUATOR_MOTORS = [
    ("uint64_t", "timestamp"),
    ("uint64_t", "timestamp_sample"),
    ("uint16_t", "reversible_flags"),
    ("float[12]", "control"),
]
INFO = {
    "sys_name": ("char[3]", "PX4"),
    "sys_uuid": ("char[36]", "000200000000203331354e30501000450029"),
    "ver_hw": ("char[10]", "PX4_FMU_V5"),
    "ver_sw_release": ("uint32_t", 0x010E0300),  # v1.14.3
}


def _columns(stamps_us: np.ndarray, **values: np.ndarray) -> dict[str, np.ndarray]:
    data = {"timestamp": stamps_us.astype(np.uint64)}
    for name, column in values.items():
        data[name] = np.asarray(column)
    return data


def _vectors(names: str, values: np.ndarray) -> dict[str, np.ndarray]:
    return {name: values[:, k].astype(np.float32) for k, name in enumerate(names.split(","))}


def flight_topics(flight, *, legacy_gps: bool = False) -> list:
    """The topics of a PX4 log of ``flight`` (``tests/support/flight_support.Flight``), each at its rate."""
    n_of = {name: flight.every(name) for name in ("magnetometer", "attitude", "position", "current", "throttle")}
    every = np.arange(len(flight.stamps_us))
    stamps = flight.stamps_us.astype(np.uint64)

    def sensor(index, names, values, device):
        return _columns(
            stamps[index],
            timestamp_sample=stamps[index],
            device_id=np.full(len(index), device, dtype=np.uint32),
            temperature=np.zeros(len(index), np.float32),
            error_count=np.zeros(len(index), np.uint32),
            **_vectors(names, values[index]),
        )

    mag, att, gps, bat = n_of["magnetometer"], n_of["attitude"], n_of["position"], n_of["current"]
    attitude = _columns(
        stamps[att],
        timestamp_sample=stamps[att],
        quat_reset_counter=np.zeros(len(att), np.uint8),
        **_vectors("q[0],q[1],q[2],q[3]", flight.attitude[att]),
        **_vectors("delta_q_reset[0],delta_q_reset[1],delta_q_reset[2],delta_q_reset[3]", 0 * flight.attitude[att]),
    )
    utc_us = np.array([(t - _EPOCH) // datetime.timedelta(microseconds=1) for t in flight.utc(gps)], dtype=np.uint64)
    if legacy_gps:
        gps_topic = (
            "vehicle_gps_position",
            VEHICLE_GPS_POSITION_1_13,
            _columns(
                stamps[gps],
                time_utc_usec=utc_us,
                lat=np.round(flight.position[gps, 0] * 1e7).astype(np.int32),
                lon=np.round(flight.position[gps, 1] * 1e7).astype(np.int32),
                alt=np.round(flight.position[gps, 2] * 1e3).astype(np.int32),
                alt_ellipsoid=np.round(flight.position[gps, 2] * 1e3).astype(np.int32),
                fix_type=np.full(len(gps), 3, np.uint8),
                timestamp_time_relative=np.zeros(len(gps), np.int32),
            ),
        )
    else:
        gps_topic = (
            "sensor_gps",
            SENSOR_GPS,
            _columns(
                stamps[gps],
                timestamp_sample=stamps[gps],
                device_id=np.full(len(gps), 11, np.uint32),
                latitude_deg=flight.position[gps, 0],
                longitude_deg=flight.position[gps, 1],
                altitude_msl_m=flight.position[gps, 2],
                altitude_ellipsoid_m=flight.position[gps, 2] + 15.0,
                fix_type=np.full(len(gps), 3, np.uint8),
                timestamp_time_relative=np.zeros(len(gps), np.int32),
                time_utc_usec=utc_us,
                satellites_used=np.full(len(gps), 12, np.uint8),
            ),
        )
    controls = np.full((len(bat), 12), np.nan, dtype=np.float32)
    controls[:, :4] = flight.throttle[bat, None]  # a quadcopter: four motors at the mean output
    motors = _columns(
        stamps[bat],
        timestamp_sample=stamps[bat],
        reversible_flags=np.zeros(len(bat), np.uint16),
        **{f"control[{k}]": controls[:, k] for k in range(12)},
    )
    battery = _columns(
        stamps[bat],
        voltage_v=np.full(len(bat), 16.0, np.float32),
        current_a=flight.current[bat].astype(np.float32),
        remaining=np.full(len(bat), 0.8, np.float32),
        connected=np.ones(len(bat), bool),
    )
    return [
        ("sensor_mag", 0, SENSOR_MAG, sensor(mag, "x,y,z", flight.magnetometer_gauss, 396825)),
        ("sensor_accel", 0, SENSOR_ACCEL, sensor(every, "x,y,z", flight.accelerometer_mps2, 1310988)),
        ("sensor_gyro", 0, SENSOR_GYRO, sensor(every, "x,y,z", flight.gyroscope, 2490378)),
        ("vehicle_attitude", 0, VEHICLE_ATTITUDE, attitude),
        (gps_topic[0], 0, gps_topic[1], gps_topic[2]),
        ("battery_status", 0, BATTERY_STATUS, battery),
        ("actuator_motors", 0, ACTUATOR_MOTORS, motors),
    ]


def old_px4_topics(
    stamps_us: np.ndarray,
    gyroscope: np.ndarray,
    accelerometer_mps2: np.ndarray,
    magnetometer_gauss: np.ndarray,
    magnetometer_every: int = 4,
) -> list:
    """A PX4 1.8 log's sensor_combined: one row per gyroscope sample (``stamps_us``); the
    magnetometer is sampled every ``magnetometer_every`` rows and repeated in between, its
    own stamp ``timestamp + magnetometer_timestamp_relative`` (1 ms before the row's), and
    invalid (RELATIVE_TIMESTAMP_INVALID) before its first sample."""
    n = len(stamps_us)
    sampled = (np.arange(n) // magnetometer_every) * magnetometer_every
    relative = (stamps_us[sampled].astype(np.int64) - stamps_us.astype(np.int64) - 1000).astype(np.int32)
    if n:
        relative[0] = RELATIVE_TIMESTAMP_INVALID
    data = {
        "timestamp": stamps_us.astype(np.uint64),
        "gyro_integral_dt": np.full(n, 4000, np.uint32),
        "accelerometer_timestamp_relative": np.zeros(n, np.int32),
        "accelerometer_integral_dt": np.full(n, 4000, np.uint32),
        "magnetometer_timestamp_relative": relative,
        "baro_timestamp_relative": np.zeros(n, np.int32),
        "baro_alt_meter": np.full(n, 43.0, np.float32),
        "baro_temp_celcius": np.full(n, 25.0, np.float32),
    }
    data.update(_vectors("gyro_rad[0],gyro_rad[1],gyro_rad[2]", gyroscope))
    data.update(_vectors("accelerometer_m_s2[0],accelerometer_m_s2[1],accelerometer_m_s2[2]", accelerometer_mps2))
    data.update(_vectors("magnetometer_ga[0],magnetometer_ga[1],magnetometer_ga[2]", magnetometer_gauss[sampled]))
    return [("sensor_combined", 0, SENSOR_COMBINED_1_8, data)]
