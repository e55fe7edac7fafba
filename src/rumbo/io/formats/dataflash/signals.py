"""The signals of an ArduPilot log besides the compass, as :class:`~rumbo.io.resample.Stream` s.

From ArduPilot's log definitions (``LogStructure.h`` of AP_InertialSensor, AP_AHRS,
AP_GPS, AP_BattMonitor, ArduCopter's ``Log.cpp``):

- ``IMU`` ``AccX..Z`` (m/s²) and ``GyrX..Z`` (rad/s), body frame (FRD, after
  ``AHRS_ORIENTATION``), instance 0; ``ACC`` when there is no ``IMU``;
- attitude: ``ATT`` ``Roll, Pitch, Yaw`` (degrees, ZYX, FRD → NED), the AHRS's canonical
  attitude, the one the vehicle flew on; when a log has no ``ATT``, EKF3's ``XKQ`` (core 0,
  ``Q1..Q4`` = w, x, y, z), EKF2's ``NKQ``, then the backup AHRS's ``AHR2``;
- ``GPS`` instance 0 ``Lat, Lng`` (degrees) and ``Alt`` (metres above mean sea level)
  where ``Status`` is a 3D fix or better; ``GWk, GMS`` (GPS week and milliseconds) give UTC
  with the leap seconds of the date (:mod:`rumbo.io.gnss_time`);
- current: ``BAT.Curr`` (A), else ``CURR.Curr`` of older logs (centiamperes when it is a
  16-bit integer);
- throttle: ArduCopter's ``CTUN.ThO`` (0–1; ``ThrOut`` 0–1000 in old logs), else the mean
  of the ``RCOU`` motor channels (``SERVOn_FUNCTION`` 33–40, 82–85; throttle 70, 73, 74)
  scaled from ``MOT_PWM_MIN..MAX`` (``RC3_MIN..MAX`` when those are 0, 1000–2000 µs
  without either; ``SERVOn_MIN..MAX`` for throttle channels);
- metadata: ``SYSID_THISMAV``, ``BRD_SERIAL_NUM``, ``COMPASS_DEV_ID``, the firmware and
  board lines of ``MSG``;
- the estimator's health: EKF3's ``XKF4`` (core 0), else EKF2's ``NKF4``: healthy where its
  solution status ``SS`` has the attitude bit (``NavFilterStatusBit`` 0) and its fault
  status ``FS`` is 0.
"""

from __future__ import annotations

import datetime
import re

import numpy as np
from scipy.spatial.transform import Rotation

from ...gnss_time import gps_to_utc
from ...resample import Stream
from .messages import Collected

__all__ = ["streams", "start_utc", "metadata", "estimator_health"]

_FIX_3D = 3
_MOTORS = {*range(33, 41), *range(82, 86)}
_THROTTLES = {70, 73, 74}
_FIRMWARE = re.compile(r"^(Ardu\w+|Blimp|AntennaTracker|AP_Periph)\s+V\S+")
_BOARD = re.compile(r"^(\S+)\s+([0-9A-Fa-f]{8}(?:\s+[0-9A-Fa-f]{8}){2})\s*$")


def _integer(value) -> int | None:
    """A parameter's value as an integer, or None when it is absent, zero or not a finite number."""
    try:
        number = int(value)
    except (TypeError, ValueError, OverflowError):
        return None
    return number or None


def _array(found: Collected, kind: str, notes: list[str]) -> np.ndarray | None:
    rows = found.rows.get(kind)
    if kind in found.damaged:
        notes.append(f"{kind} messages are damaged (their format definition does not fit them): left out")
        return None
    if not rows:
        return None
    try:
        with np.errstate(invalid="ignore", over="ignore"):
            return np.array(rows, dtype=float)
    except (TypeError, ValueError, OverflowError):
        notes.append(f"{kind} fields that should be numbers are not (the format messages, FMT, are damaged): left out")
        return None


def _stamps(values: np.ndarray) -> np.ndarray:
    return values[:, 0] * 1e-6


def _format_char(found: Collected, kind: str, column: str) -> str:
    columns, characters = found.formats.get(kind, ([], ""))
    return characters[columns.index(column)] if column in columns and columns.index(column) < len(characters) else ""


def _euler_to_quaternions(degrees_rpy: np.ndarray) -> np.ndarray:
    out = np.full((len(degrees_rpy), 4), np.nan)
    good = np.isfinite(degrees_rpy).all(axis=1)
    if good.any():
        roll, pitch, yaw = degrees_rpy[good].T
        rotation = Rotation.from_euler("ZYX", np.column_stack([yaw, pitch, roll]), degrees=True)
        out[good] = rotation.as_quat()[:, [3, 0, 1, 2]]
    return out


def _attitude(found: Collected, notes: list[str]) -> tuple[Stream | None, str]:
    for kind in ("ATT", "XKQ", "NKQ", "AHR2"):
        values = _array(found, kind, notes)
        if values is None:
            continue
        if kind in ("XKQ", "NKQ"):
            stream = Stream(_stamps(values), values[:, 1:5], f"{kind}.Q1..Q4")
        else:
            stream = Stream(_stamps(values), _euler_to_quaternions(values[:, 1:4]), f"{kind}.Roll/Pitch/Yaw")
        others = [other for other in ("ATT", "XKQ", "NKQ", "AHR2") if other != kind and found.rows.get(other)]
        if others:
            notes.append(f"attitude from {kind} ({', '.join(others)} also in the log, not used)")
        return stream, f"ArduPilot {kind}"
    return None, ""


def _position(found: Collected, notes: list[str]) -> Stream | None:
    values = _array(found, "GPS", notes)
    if values is None:
        return None
    position = values[:, 4:7].copy()
    position[~(values[:, 1] >= _FIX_3D)] = np.nan
    return Stream(_stamps(values), position, "GPS.Lat/Lng/Alt")


def _current(found: Collected, notes: list[str]) -> Stream | None:
    for kind in ("BAT", "CURR"):
        values = _array(found, kind, notes)
        if values is None:
            continue
        current = values[:, 1].copy()
        if _format_char(found, kind, "Curr") == "h":  # an int16 in ArduPilot 3.2-3.4: centiamperes
            current = current / 100.0
            notes.append(f"{kind}.Curr is a 16-bit integer (ArduPilot before 3.5): read as centiamperes")
        return Stream(_stamps(values), current, f"{kind}.Curr")
    return None


def _pwm_range(parameters: dict[str, float], channel: int, function: int) -> tuple[float, float]:
    if function in _MOTORS:
        pairs = [("MOT_PWM_MIN", "MOT_PWM_MAX"), ("RC3_MIN", "RC3_MAX")]
    else:
        pairs = [(f"SERVO{channel}_MIN", f"SERVO{channel}_MAX")]
    for low, high in pairs:
        if parameters.get(low, 0.0) > 0 and parameters.get(high, 0.0) > parameters.get(low, 0.0):
            return parameters[low], parameters[high]
    return 1000.0, 2000.0


def _throttle(found: Collected, notes: list[str]) -> Stream | None:
    columns, _ = found.formats.get("CTUN", ([], ""))
    copter = "ThH" in columns or "ThrOut" in columns  # Plane's CTUN.ThO is a percentage of its own
    values = _array(found, "CTUN", notes) if copter else None
    if values is not None:
        throttle = values[:, 1].copy()
        if "ThrOut" in columns and "ThO" not in columns:
            throttle = throttle / 1000.0  # ArduCopter before 3.3: 0-1000
        outside = ~((throttle >= 0.0) & (throttle <= 1.0))
        if outside.any():
            notes.append(f"CTUN.ThO: {int(outside.sum())} values outside 0..1 (damaged) dropped")
            throttle[outside] = np.nan
        return Stream(_stamps(values), throttle, "CTUN.ThO")
    values = _array(found, "RCOU", notes)
    if values is None:
        return None
    parameters = found.parameters
    functions = {
        channel: _integer(parameters.get(f"SERVO{channel}_FUNCTION", parameters.get(f"RC{channel}_FUNCTION")))
        for channel in range(1, 15)
    }
    chosen = [channel for channel, function in functions.items() if function in _MOTORS | _THROTTLES]
    if not chosen:
        notes.append("RCOU is in the log but no SERVOn_FUNCTION parameter names a motor: no throttle")
        return None
    scaled = []
    for channel in chosen:
        low, high = _pwm_range(parameters, channel, functions[channel])
        scaled.append((values[:, channel] - low) / (high - low))
    throttle = np.clip(np.column_stack(scaled), 0.0, 1.0).mean(axis=1)
    label = f"RCOU (mean of {', '.join(f'C{channel}' for channel in chosen)})"
    return Stream(_stamps(values), throttle, label)


def streams(found: Collected) -> tuple[dict[str, Stream | None], str, list[str]]:
    """The signals, the attitude's source and notes on what was chosen or left out."""
    notes: list[str] = []
    imu = _array(found, "IMU", notes)
    accelerometer = gyroscope = None
    if imu is not None:
        accelerometer = Stream(_stamps(imu), imu[:, 1:4], "IMU.AccX..Z")
        gyroscope = Stream(_stamps(imu), imu[:, 4:7], "IMU.GyrX..Z")
    else:
        acc = _array(found, "ACC", notes)
        accelerometer = None if acc is None else Stream(_stamps(acc), acc[:, 1:4], "ACC.AccX..Z")
    attitude, attitude_source = _attitude(found, notes)
    found_streams = {
        "accelerometer": accelerometer,
        "gyroscope": gyroscope,
        "attitude": attitude,
        "position": _position(found, notes),
        "current": _current(found, notes),
        "throttle": _throttle(found, notes),
    }
    return found_streams, attitude_source, notes


def estimator_health(found: Collected) -> Stream | None:
    """1 where the EKF says its attitude is valid and it has no fault, else 0 (``XKF4``, else ``NKF4``)."""
    for kind in ("XKF4", "NKF4"):
        values = _array(found, kind, [])
        if values is None:
            continue
        status, faults = values[:, 1], values[:, 2]
        known = np.isfinite(status) & np.isfinite(faults)
        healthy = np.full(len(values), np.nan)
        healthy[known] = ((status[known].astype(np.int64) & 1) == 1) & (faults[known] == 0)
        return Stream(_stamps(values), healthy, f"{kind}.SS/FS")
    return None


def start_utc(found: Collected, first_stamp: float) -> datetime.datetime | None:
    """UTC of ``first_stamp`` (seconds since boot) from the ``GPS`` messages' week and
    milliseconds (the median over the first 50 with a GPS time)."""
    values = _array(found, "GPS", [])
    if values is None:
        return None
    offsets = []
    for row in values[:, [0, 2, 3]]:
        stamp_us, milliseconds, week = row
        if not (np.isfinite(row).all() and week > 0):
            continue
        utc = gps_to_utc(int(week), float(milliseconds))
        if utc is not None:
            offsets.append(
                (utc - datetime.datetime(1970, 1, 1, tzinfo=datetime.timezone.utc)).total_seconds() - stamp_us * 1e-6
            )
        if len(offsets) == 50:
            break
    if not offsets:
        return None
    try:
        return datetime.datetime.fromtimestamp(float(np.median(offsets)) + first_stamp, datetime.timezone.utc)
    except (OverflowError, ValueError, OSError):
        return None


def metadata(found: Collected, instance: int) -> dict[str, str]:
    """``vehicle`` (``BRD_SERIAL_NUM`` when set, else the board's unique id from ``MSG``, else
    ``sysid N``), ``system_id``, ``compass`` (``COMPASS_DEV_ID`` of the instance),
    ``firmware``, ``hardware`` and ``format``."""
    parameters = found.parameters
    found_metadata = {"format": "dataflash"}
    for text in found.texts:
        text = text.strip()
        if "firmware" not in found_metadata and _FIRMWARE.match(text):
            found_metadata["firmware"] = text
        board = _BOARD.match(text)
        if board and "hardware" not in found_metadata:
            found_metadata["hardware"], found_metadata["board_id"] = board.group(1), " ".join(board.group(2).split())
    device = _integer(parameters.get("COMPASS_DEV_ID" if instance == 0 else f"COMPASS_DEV_ID{instance + 1}"))
    if device:
        found_metadata["compass"] = str(device)
    system_id, serial = _integer(parameters.get("SYSID_THISMAV")), _integer(parameters.get("BRD_SERIAL_NUM"))
    if system_id:
        found_metadata["system_id"] = str(system_id)
    if serial:
        found_metadata["vehicle"] = f"serial {serial}"
    elif "board_id" in found_metadata:
        found_metadata["vehicle"] = found_metadata["board_id"]
    elif "system_id" in found_metadata:
        found_metadata["vehicle"] = f"sysid {found_metadata['system_id']}"
    return found_metadata
