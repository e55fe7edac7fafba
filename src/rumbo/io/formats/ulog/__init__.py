"""PX4 ULog files (``.ulg``), through ``pyulog`` (``pip install 'rumbo[ulog]'``).

The magnetometer comes from ``sensor_mag`` (raw, uncalibrated, gauss, in the sensor's
frame after the driver's rotation; ``instance`` picks the ``multi_id``). Beside it
(:mod:`rumbo.io.formats.ulog.topics`): the accelerometer (m/s², converted to g), gyroscope
(rad/s, FRD), the estimator's attitude (``vehicle_attitude``, FRD → NED), GNSS position
and UTC, battery current and throttle, all resampled onto the magnetometer's stamps
(:mod:`rumbo.io.resample`), the vehicle's identity in ``metadata``, and the EKF's health
(``estimator_status``) as the extra column ``estimator_healthy``.
``vehicle_magnetometer`` is already calibrated by PX4:
it is read only when asked for with ``topic="vehicle_magnetometer"``, and the log is
marked as calibrated data.

PX4 before 1.9 logged no ``sensor_mag``: the field is only in
``sensor_combined.magnetometer_ga`` (gauss, at ``timestamp +
magnetometer_timestamp_relative``), already calibrated by PX4 (the ``CAL_MAGn_*`` offsets
and scales applied, as in ``vehicle_magnetometer``). It is read when the log has no
``sensor_mag``, or with ``topic="sensor_combined"``; each magnetometer sample once (the
topic repeats it at the gyroscope's rate until the next), and a note gives the
calibration PX4 had applied.

PX4's default log profile records ``sensor_mag`` at about 1 Hz, too slow for a
calibration dance; enable the high-rate or "sensor comparison" logging profile
(``SDLOG_PROFILE``) before recording.
"""

from __future__ import annotations

import contextlib
import io
import os

import numpy as np

from ...._optional import require
from ....errors import FileFormatError, one_line
from ...log import SensorLog
from ...resample import timed_log, with_estimator_health
from . import topics

__all__ = ["read_ulog", "ulog_instances", "TOPICS"]

#: Magnetometer topics and the names of their x, y, z fields.
TOPICS = {
    "sensor_mag": ("x", "y", "z"),
    "vehicle_magnetometer": ("magnetometer_ga[0]", "magnetometer_ga[1]", "magnetometer_ga[2]"),
    "sensor_combined": ("magnetometer_ga[0]", "magnetometer_ga[1]", "magnetometer_ga[2]"),
}
#: sensor_combined's ``*_timestamp_relative`` when that sensor's values are invalid (PX4's msg).
_RELATIVE_TIMESTAMP_INVALID = 2147483647
#: CAL_MAGn_* parameters PX4 applies, in the order they are noted.
_CALIBRATION = ("XOFF", "YOFF", "ZOFF", "XSCALE", "YSCALE", "ZSCALE")
_SLOW_HZ = 5.0


def _parse(path: str | os.PathLike[str], names: tuple[str, ...] | None = None):
    """The ULog (only the ``names`` topics: by default every topic the reader uses) and whether pyulog found damage."""
    names = (*TOPICS, *topics.TOPICS_USED) if names is None else names
    pyulog = require("pyulog", "ulog", "reading PX4 ULog files")
    if not os.path.isfile(path):
        raise FileFormatError(f"log {path} does not exist; check the path")
    chatter = io.StringIO()  # pyulog prints its complaints; keep them out of rumbo's output
    try:
        with contextlib.redirect_stdout(chatter):
            ulog = pyulog.ULog(str(path), message_name_filter_list=list(names))
    except Exception as exc:  # pyulog raises several types for a damaged file
        raise FileFormatError(
            f"{path} is not a readable ULog file ({one_line(exc)}); check --format or the file"
        ) from None
    return ulog, "corrupt" in chatter.getvalue().lower()


def read_ulog(path: str | os.PathLike[str], *, instance: int = 0, topic: str = "sensor_mag") -> SensorLog:
    """Read the magnetometer (gauss) of a PX4 ULog and the signals beside it (see the module notes)."""
    if topic not in TOPICS:
        raise FileFormatError(f"ULog topic must be one of {', '.join(TOPICS)}; got {topic!r}")
    ulog, damaged = _parse(path)
    if topic == "sensor_mag" and _old_combined(ulog):
        topic = "sensor_combined"  # PX4 before 1.9: the magnetometer is only there
    data = topics.topic(ulog, topic, instance)
    if data is None and damaged:
        raise FileFormatError(f"{path} is truncated or damaged before any {topic} data; nothing to read")
    if data is None:
        present = sorted({f"{d.name}[{d.multi_id}]" for d in ulog.data_list})
        hint = ""
        if topic == "sensor_mag" and any(d.name == "vehicle_magnetometer" for d in ulog.data_list):
            hint = (
                "; it has vehicle_magnetometer, which PX4 has already calibrated (read it anyway with "
                "topic='vehicle_magnetometer'), so log sensor_mag with a higher SDLOG_PROFILE"
            )
        raise FileFormatError(
            f"{path}: no {topic} instance {instance} (found: {', '.join(present) or 'no magnetometer or accelerometer topics'})"
            f"{hint}"
        )
    missing = [field for field in (*TOPICS[topic], "timestamp") if field not in data.data]
    if missing and topic == "sensor_combined":
        raise FileFormatError(
            f"{path}: sensor_combined has no field {', '.join(missing)} (PX4 1.9 on logs the magnetometer in "
            "sensor_mag): leave out --topic sensor_combined"
        )
    if missing:
        raise FileFormatError(f"{path}: {topic} has no field {', '.join(missing)}; is this a PX4 log?")
    with np.errstate(invalid="ignore"):  # a damaged field's values: the non-finite rows are dropped below
        magnetometer = np.column_stack([np.asarray(data.data[field], dtype=float) for field in TOPICS[topic]])
    stamps = topics.stamps_of(data) if topic != "sensor_combined" else _combined_stamps(data)
    finite = np.isfinite(magnetometer).all(axis=1) & np.isfinite(stamps)
    magnetometer, stamps = magnetometer[finite], stamps[finite]
    if topic == "sensor_combined":  # each sample once: the topic repeats it until the next one
        _, first = np.unique(stamps, return_index=True)
        first.sort()
        magnetometer, stamps = magnetometer[first], stamps[first]
    if magnetometer.shape[0] == 0:
        raise FileFormatError(f"{path}: {topic} has no finite samples")
    notes = ["the file is truncated or damaged; only its complete messages were read"] if damaged else []
    if topic == "vehicle_magnetometer":
        notes.append(
            "vehicle_magnetometer is already calibrated by PX4 (CAL_MAG* applied); fitting it refines that calibration"
        )
    if topic == "sensor_combined":
        notes.append(_combined_note(dict(ulog.initial_parameters)))
    if "device_id" in data.data and len(data.data["device_id"]):
        notes.append(f"device_id {int(data.data['device_id'][0])} (CAL_MAG{instance}_ID must match it)")
    if len(stamps) > 1:
        rate = 1.0 / float(np.median(np.diff(stamps))) if np.median(np.diff(stamps)) > 0 else float("inf")
        if rate < _SLOW_HZ:
            notes.append(
                f"{topic} was logged at {rate:.1f} Hz (PX4's default profile logs it at about 1 Hz); "
                "set SDLOG_PROFILE to high rate or sensor comparison for calibration flights"
            )
    streams, stream_notes = topics.streams(ulog)
    log = timed_log(
        magnetometer,
        stamps,
        "gauss",
        streams=streams,
        source=str(path),
        notes=[*notes, *stream_notes],
        attitude_source="PX4 vehicle_attitude" if streams["attitude"] is not None else "",
        start_utc=topics.start_utc(ulog, float(stamps[0])),
        metadata=topics.metadata(ulog, data),
    )
    return with_estimator_health(log, topics.estimator_health(ulog), stamps)


def _old_combined(ulog) -> bool:
    """Whether the log is PX4's before 1.9: no sensor_mag, and sensor_combined holds magnetometer_ga."""
    if any(data.name == "sensor_mag" for data in ulog.data_list):
        return False
    combined = topics.topic(ulog, "sensor_combined")
    return combined is not None and all(field in combined.data for field in TOPICS["sensor_combined"])


def _combined_stamps(data) -> np.ndarray:
    """Seconds since boot of sensor_combined's magnetometer: ``timestamp + magnetometer_timestamp_relative``
    (NaN where PX4 marked the values invalid)."""
    stamps = np.asarray(data.data["timestamp"], dtype=float)
    relative = data.data.get("magnetometer_timestamp_relative")
    if relative is not None:
        relative = np.asarray(relative, dtype=float)
        stamps = np.where(relative == _RELATIVE_TIMESTAMP_INVALID, np.nan, stamps + relative)
    return stamps * 1e-6


def _combined_note(parameters: dict) -> str:
    """What PX4 had applied to sensor_combined.magnetometer_ga: the primary magnetometer's CAL_MAGn_*."""
    prime = parameters.get("CAL_MAG_PRIME")
    index = next((n for n in range(4) if prime and parameters.get(f"CAL_MAG{n}_ID") == prime), 0)
    found = [f"{name} {float(parameters[f'CAL_MAG{index}_{name}']):g}" for name in _CALIBRATION
             if f"CAL_MAG{index}_{name}" in parameters]  # fmt: skip
    applied = f"CAL_MAG{index}_* applied: {', '.join(found)}, offsets in gauss" if found else "CAL_MAG* applied"
    return (
        "sensor_combined.magnetometer_ga (PX4 before 1.9, no sensor_mag logged) is already calibrated by PX4 "
        f"({applied}); fitting it refines that calibration"
    )


def ulog_instances(path: str | os.PathLike[str], topic: str = "sensor_mag") -> tuple[int, ...]:
    """The ``multi_id`` of every ``topic`` instance with data in a ULog, in order (for
    ``instance=``; used by ``rumbo batch`` to give each magnetometer its row)."""
    if topic not in TOPICS:
        raise FileFormatError(f"ULog topic must be one of {', '.join(TOPICS)}; got {topic!r}")
    ulog, _ = _parse(path, (topic,) if topic != "sensor_mag" else (topic, "sensor_combined"))
    if topic == "sensor_mag" and _old_combined(ulog):
        topic = "sensor_combined"
    return tuple(sorted({data.multi_id for data in ulog.data_list if data.name == topic}))
