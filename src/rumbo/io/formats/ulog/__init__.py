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
}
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
    if missing:
        raise FileFormatError(f"{path}: {topic} has no field {', '.join(missing)}; is this a PX4 log?")
    with np.errstate(invalid="ignore"):  # a damaged field's values: the non-finite rows are dropped below
        magnetometer = np.column_stack([np.asarray(data.data[field], dtype=float) for field in TOPICS[topic]])
    stamps = topics.stamps_of(data)
    finite = np.isfinite(magnetometer).all(axis=1)
    magnetometer, stamps = magnetometer[finite], stamps[finite]
    if magnetometer.shape[0] == 0:
        raise FileFormatError(f"{path}: {topic} has no finite samples")
    notes = ["the file is truncated or damaged; only its complete messages were read"] if damaged else []
    if topic == "vehicle_magnetometer":
        notes.append(
            "vehicle_magnetometer is already calibrated by PX4 (CAL_MAG* applied); fitting it refines that calibration"
        )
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


def ulog_instances(path: str | os.PathLike[str], topic: str = "sensor_mag") -> tuple[int, ...]:
    """The ``multi_id`` of every ``topic`` instance with data in a ULog, in order (for
    ``instance=``; used by ``rumbo batch`` to give each magnetometer its row)."""
    if topic not in TOPICS:
        raise FileFormatError(f"ULog topic must be one of {', '.join(TOPICS)}; got {topic!r}")
    ulog, _ = _parse(path, (topic,))
    return tuple(sorted({data.multi_id for data in ulog.data_list if data.name == topic}))
