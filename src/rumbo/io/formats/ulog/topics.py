"""The signals of a PX4 ULog besides the magnetometer, as :class:`~rumbo.io.resample.Stream` s.

Field meanings and units are PX4's ``msg/*.msg`` definitions:

- ``sensor_gyro`` ``x, y, z``: angular velocity in rad/s in the FRD board frame (else
  ``sensor_combined.gyro_rad[0..2]``);
- ``sensor_accel`` ``x, y, z`` in m/s² (else ``sensor_combined.accelerometer_m_s2``, at
  ``timestamp + accelerometer_timestamp_relative``);
- ``vehicle_attitude.q[0..3]``: Hamilton quaternion (w, x, y, z) rotating FRD body vectors
  into NED, rumbo's own convention;
- ``vehicle_gps_position`` (else ``sensor_gps``): ``latitude_deg``, ``longitude_deg``,
  ``altitude_msl_m`` (PX4 1.14 on), or ``lat``, ``lon`` in 1e-7 degrees and ``alt`` in
  millimetres (earlier versions), kept where ``fix_type`` is a 3D fix or better;
  ``time_utc_usec`` (UTC, 0 before the receiver knows it) at ``timestamp +
  timestamp_time_relative`` gives the log's UTC;
- ``battery_status.current_a`` in amperes (−1 when unknown);
- ``actuator_motors.control[0..11]`` (from −1 to 1, NaN for a stopped or unused motor),
  else ``actuator_outputs.output[..]`` (PWM µs) scaled by the PWM range parameters;
- ``estimator_status`` (instance 0): healthy where ``solution_status_flags`` has the attitude
  bit (0) and ``filter_fault_flags`` is 0.

Stamps are ``timestamp_sample`` (the time the data was sampled) where the topic has it
and it is set, else ``timestamp``, in seconds since boot. The ``sensor_*`` topics are in
the board's frame (FRD, after the driver's rotation), ``vehicle_attitude`` in the
vehicle's: a note says when ``SENS_BOARD_ROT`` or the board offsets turn one into the other.
"""

from __future__ import annotations

import datetime

import numpy as np

from ...resample import Stream

__all__ = ["topic", "stamps_of", "vectors", "streams", "start_utc", "metadata", "estimator_health", "TOPICS_USED"]

#: Topics read besides the magnetometer.
TOPICS_USED = (
    "sensor_accel",
    "sensor_gyro",
    "sensor_combined",
    "vehicle_attitude",
    "vehicle_gps_position",
    "sensor_gps",
    "battery_status",
    "actuator_motors",
    "actuator_outputs",
    "estimator_status",
)
_EPOCH = datetime.datetime(1970, 1, 1, tzinfo=datetime.timezone.utc)
_FIX_3D = 3
_MOTOR_FUNCTIONS = range(101, 113)  # PWM_MAIN_FUNCn: Motor 1..12


def topic(ulog, name: str, instance: int = 0):
    """The data of topic ``name`` with ``multi_id == instance``, or None."""
    for data in ulog.data_list:
        if data.name == name and data.multi_id == instance:
            return data
    return None


def _column(data, field: str) -> np.ndarray:
    with np.errstate(invalid="ignore", over="ignore"):  # a damaged value: a NaN row, dropped later
        return np.asarray(data.data[field], dtype=float)


def stamps_of(data) -> np.ndarray:
    """Seconds since boot: ``timestamp_sample`` where set for every row, else ``timestamp``."""
    field = "timestamp"
    if "timestamp_sample" in data.data and len(data.data["timestamp_sample"]):
        if np.all(np.asarray(data.data["timestamp_sample"]) > 0):
            field = "timestamp_sample"
    return _column(data, field) * 1e-6


def vectors(data, fields: tuple[str, ...]) -> np.ndarray | None:
    """The columns ``fields`` stacked (N×k), or None when one is missing."""
    if data is None or any(field not in data.data for field in (*fields, "timestamp")):
        return None
    return np.column_stack([_column(data, field) for field in fields])


def _vector_stream(ulog, name: str, fields: tuple[str, ...], label: str) -> Stream | None:
    data = topic(ulog, name)
    values = vectors(data, fields)
    return None if values is None else Stream(stamps_of(data), values, label)


def _accelerometer(ulog) -> Stream | None:
    stream = _vector_stream(ulog, "sensor_accel", ("x", "y", "z"), "sensor_accel")
    if stream is not None:
        return stream
    data = topic(ulog, "sensor_combined")
    values = vectors(data, tuple(f"accelerometer_m_s2[{k}]" for k in range(3)))
    if values is None:
        return None
    relative = data.data.get("accelerometer_timestamp_relative")
    stamps = _column(data, "timestamp") * 1e-6
    if relative is not None:
        with np.errstate(invalid="ignore"):
            stamps = stamps + np.asarray(relative, dtype=float) * 1e-6
    return Stream(stamps, values, "sensor_combined.accelerometer_m_s2")


def _gyroscope(ulog) -> Stream | None:
    stream = _vector_stream(ulog, "sensor_gyro", ("x", "y", "z"), "sensor_gyro")
    if stream is not None:
        return stream
    return _vector_stream(
        ulog, "sensor_combined", tuple(f"gyro_rad[{k}]" for k in range(3)), "sensor_combined.gyro_rad"
    )


def _gps(ulog):
    for name in ("vehicle_gps_position", "sensor_gps"):
        data = topic(ulog, name)
        if data is not None and "timestamp" in data.data:
            return name, data
    return None, None


def _position(ulog) -> Stream | None:
    name, data = _gps(ulog)
    if data is None:
        return None
    modern = vectors(data, ("latitude_deg", "longitude_deg", "altitude_msl_m"))
    if modern is not None:
        position, label = modern, f"{name}.latitude_deg/longitude_deg/altitude_msl_m"
    else:
        older = vectors(data, ("lat", "lon", "alt"))
        if older is None:
            return None
        position, label = older * np.array([1e-7, 1e-7, 1e-3]), f"{name}.lat/lon/alt"
    if "fix_type" in data.data:
        position[_column(data, "fix_type") < _FIX_3D] = np.nan
    return Stream(stamps_of(data), position, label)


def _current(ulog) -> Stream | None:
    data = topic(ulog, "battery_status")
    values = vectors(data, ("current_a",))
    if values is None:
        return None
    current = values[:, 0]
    current[current == -1.0] = np.nan  # PX4: -1 when unknown
    return Stream(stamps_of(data), current, "battery_status.current_a")


def _throttle_from_motors(ulog) -> Stream | None:
    data = topic(ulog, "actuator_motors")
    if data is None or "timestamp" not in data.data:
        return None
    names = [f"control[{k}]" for k in range(12) if f"control[{k}]" in data.data]
    if not names:
        return None
    control = np.column_stack([_column(data, name) for name in names])
    used = np.isfinite(control).any(axis=0)  # a motor never commanded is not on this vehicle
    if not used.any():
        return None
    # NaN is a stopped (disarmed) motor; a reversible motor's thrust grows with |control|.
    throttle = np.clip(np.abs(np.nan_to_num(control[:, used], nan=0.0)), 0.0, 1.0).mean(axis=1)
    return Stream(stamps_of(data), throttle, f"actuator_motors (mean of {int(used.sum())} motors)")


def _pwm_range(parameters: dict, channel: int) -> tuple[float, float]:
    for low, high in ((f"PWM_MAIN_MIN{channel + 1}", f"PWM_MAIN_MAX{channel + 1}"), ("PWM_MAIN_MIN", "PWM_MAIN_MAX")):
        if parameters.get(low, 0) > 0 and parameters.get(high, 0) > parameters.get(low, 0):
            return float(parameters[low]), float(parameters[high])
    if parameters.get("PWM_MIN", 0) > 0 and parameters.get("PWM_MAX", 0) > parameters.get("PWM_MIN", 0):
        return float(parameters["PWM_MIN"]), float(parameters["PWM_MAX"])
    return 1000.0, 2000.0


def _throttle_from_outputs(ulog) -> tuple[Stream | None, list[str]]:
    data = topic(ulog, "actuator_outputs")
    if data is None or "timestamp" not in data.data:
        return None, []
    parameters = dict(ulog.initial_parameters)
    count = int(np.nanmax(_column(data, "noutputs"))) if "noutputs" in data.data and len(data.data["noutputs"]) else 16
    channels = [k for k in range(min(max(count, 0), 16)) if f"output[{k}]" in data.data]
    motors = [k for k in channels if int(parameters.get(f"PWM_MAIN_FUNC{k + 1}", 0)) in _MOTOR_FUNCTIONS]
    notes = []
    if not motors:
        motors = channels
        notes.append(
            f"throttle: every one of the {len(channels)} actuator_outputs channels is taken for a motor "
            "(the log has no PWM_MAIN_FUNCn parameters saying which are)"
        )
    if not motors:
        return None, []
    scaled = []
    for k in motors:
        low, high = _pwm_range(parameters, k)
        scaled.append((_column(data, f"output[{k}]") - low) / (high - low))
    throttle = np.clip(np.column_stack(scaled), 0.0, 1.0).mean(axis=1)
    return Stream(stamps_of(data), throttle, f"actuator_outputs (mean of {len(motors)} PWM outputs)"), notes


#: Smallest board offset (SENS_BOARD_X/Y/Z_OFF, degrees) worth a note: a hundredth of a degree
#: moves a heading by less than any compass resolves (0.1° at best), and the note prints two decimals.
BOARD_OFFSET_RESOLUTION_DEG = 0.01


def _board_rotation_note(ulog) -> list[str]:
    """``sensor_*`` topics are in the board's frame; ``vehicle_attitude`` in the vehicle's, which
    ``SENS_BOARD_ROT`` and ``SENS_BOARD_X/Y/Z_OFF`` turn the board's into."""
    parameters = ulog.initial_parameters
    names = ("SENS_BOARD_ROT", "SENS_BOARD_X_OFF", "SENS_BOARD_Y_OFF", "SENS_BOARD_Z_OFF")
    # ROT is an enumeration (0: none); the offsets are degrees stored as float32, whose rounding
    # leaves values like 1e-06: below BOARD_OFFSET_RESOLUTION_DEG no board is rotated.
    turned = [
        f"{name} = {parameters[name]:.2f}" if name != "SENS_BOARD_ROT" else f"{name} = {parameters[name]:g}"
        for name in names
        if parameters.get(name) is not None
        and abs(parameters[name]) >= (BOARD_OFFSET_RESOLUTION_DEG if name != "SENS_BOARD_ROT" else 0.5)
    ]
    if not turned:
        return []
    return [
        f"the board is rotated in the vehicle ({', '.join(turned)}): the sensor topics are in the board's frame, "
        "vehicle_attitude in the vehicle's"
    ]


def streams(ulog) -> tuple[dict[str, Stream | None], list[str]]:
    """Every signal the log has besides the magnetometer, and notes on how it was found."""
    throttle = _throttle_from_motors(ulog)
    notes: list[str] = []
    if throttle is None:
        throttle, notes = _throttle_from_outputs(ulog)
    found = {
        "accelerometer": _accelerometer(ulog),
        "gyroscope": _gyroscope(ulog),
        "attitude": _vector_stream(ulog, "vehicle_attitude", tuple(f"q[{k}]" for k in range(4)), "vehicle_attitude"),
        "position": _position(ulog),
        "current": _current(ulog),
        "throttle": throttle,
    }
    if found["attitude"] is not None:
        notes += _board_rotation_note(ulog)
    return found, notes


def estimator_health(ulog) -> Stream | None:
    """1 where the EKF says its attitude is valid and it has no fault, else 0 (``estimator_status``)."""
    values = vectors(topic(ulog, "estimator_status"), ("solution_status_flags", "filter_fault_flags"))
    if values is None:
        return None
    known = np.isfinite(values).all(axis=1)
    healthy = np.full(len(values), np.nan)
    healthy[known] = ((values[known, 0].astype(np.int64) & 1) == 1) & (values[known, 1] == 0)
    return Stream(stamps_of(topic(ulog, "estimator_status")), healthy, "estimator_status")


def start_utc(ulog, first_stamp: float) -> datetime.datetime | None:
    """UTC of ``first_stamp`` (seconds since boot) from the GPS topic's ``time_utc_usec``."""
    _, data = _gps(ulog)
    if data is None or "time_utc_usec" not in data.data:
        return None
    utc = np.asarray(data.data["time_utc_usec"], dtype=float)
    at = _column(data, "timestamp")
    if "timestamp_time_relative" in data.data:
        at = at + np.asarray(data.data["timestamp_time_relative"], dtype=float)
    known = (utc > 0) & np.isfinite(at)
    if not known.any():
        return None
    boot_utc_us = float(np.median(utc[known] - at[known]))  # UTC of boot, in microseconds
    try:
        return _EPOCH + datetime.timedelta(microseconds=boot_utc_us + first_stamp * 1e6)
    except (OverflowError, ValueError):  # a damaged time: no start time rather than a wrong one
        return None


def metadata(ulog, magnetometer) -> dict[str, str]:
    """What the log says about the vehicle: ``vehicle`` (``sys_uuid``), ``hardware``
    (``ver_hw``), ``firmware`` (``ver_sw_release`` or ``ver_sw``), ``compass`` (the
    magnetometer's ``device_id``) and ``format``."""
    info = ulog.msg_info_dict
    found = {"format": "ulog"}
    for key, name in (("vehicle", "sys_uuid"), ("hardware", "ver_hw"), ("firmware", "ver_sw")):
        value = info.get(name)
        if value not in (None, ""):
            found[key] = str(value).strip()
    release = info.get("ver_sw_release")
    if isinstance(release, int) and release > 0:  # 0xAABBCCTT: major, minor, patch, type
        found["firmware"] = f"v{release >> 24 & 0xFF}.{release >> 16 & 0xFF}.{release >> 8 & 0xFF}"
    if "device_id" in magnetometer.data and len(magnetometer.data["device_id"]):
        found["compass"] = str(int(magnetometer.data["device_id"][0]))
    return found
