"""ArduPilot DataFlash logs, binary ``.bin`` and text ``.log``, through ``pymavlink``
(``pip install 'rumbo[dataflash]'``).

ArduPilot logs the *corrected* field: ``MAG = s·D·(m + OFS) + MOT`` in milligauss, in the
board frame after ``COMPASS_ORIENT``, with ``OFS`` and ``MOT`` in the same ``MAG``
message and ``D`` (``COMPASS_DIA_*``, ``COMPASS_ODI_*``) and ``s`` (``COMPASS_SCALE``)
in ``PARM`` messages. The reader undoes the correction,
``m = (s·D)⁻¹ (MAG − MOT) − OFS``, with the parameter values in force at each sample,
so a calibration fitted to the result can be exported with ``--format ardupilot``.
When the log holds no ``COMPASS_DIA``/``ODI`` parameters only the offsets are undone
and the log says so in its notes.

Compass ``instance`` 0, 1, 2 is ``MAG`` with ``I = instance`` (or the older ``MAG``,
``MAG2``, ``MAG3``). Beside it (:mod:`rumbo.io.formats.dataflash.signals`): the
accelerometer (m/s², converted to g) and gyroscope (rad/s) of ``IMU`` instance 0, the
attitude (``ATT``), GNSS position and UTC (``GPS``), battery current (``BAT``) and
throttle (``CTUN`` or ``RCOU``), resampled onto the compass's stamps
(:mod:`rumbo.io.resample`), the vehicle's identity in ``metadata``, and the EKF's health
(``XKF4``/``NKF4``) as the extra column ``estimator_healthy``.
"""

from __future__ import annotations

import contextlib
import io
import os

import numpy as np

from ....errors import FileFormatError, one_line
from ...log import SensorLog
from ...resample import timed_log, with_estimator_health
from . import signals
from .correction import undo_correction
from .messages import collect, compass_instances, open_log

__all__ = ["read_dataflash", "dataflash_instances", "undo_correction"]


def read_dataflash(path: str | os.PathLike[str], *, instance: int = 0) -> SensorLog:
    """Read compass ``instance`` of an ArduPilot log as raw milligauss (see the module notes)."""
    reader = open_log(path)
    suffix = "" if instance == 0 else str(instance + 1)
    try:
        with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
            found = collect(reader, instance)
    except Exception as exc:
        raise FileFormatError(
            f"{path}: the DataFlash log is damaged ({one_line(exc)}); nothing usable was read"
        ) from None
    if not found.magnetometer:
        raise FileFormatError(
            f"{path}: no MAG messages for compass instance {instance}; check the instance, or whether this "
            "is an ArduPilot log with the compass logged (LOG_BITMASK)"
        )
    try:  # a damaged FMT message can declare a field as text ('n', 'Z'): it then reads as a string
        with np.errstate(invalid="ignore", over="ignore"):
            table = np.array(found.magnetometer, dtype=float).reshape(-1, 10)
    except (ValueError, TypeError, OverflowError):
        raise FileFormatError(
            f"{path}: MAG fields that should be numbers are not (the format messages, FMT, are damaged)"
        ) from None
    stamps, field, offsets, motor = table[:, 0] * 1e-6, table[:, 1:4], table[:, 4:7], table[:, 7:10]
    try:
        with np.errstate(invalid="ignore", over="ignore"):
            raw = undo_correction(field, offsets, motor, np.array(found.matrices))
    except np.linalg.LinAlgError:
        raise FileFormatError(
            f"{path}: the COMPASS_DIA{suffix}/ODI{suffix}/SCALE{suffix} parameters give a singular correction matrix, "
            "which ArduPilot could not have applied; the log is damaged"
        ) from None
    if not (np.isfinite(raw).all() and np.isfinite(stamps).all()):
        raise FileFormatError(f"{path}: MAG or COMPASS_* values are not finite; the log is damaged")
    notes = [
        "ArduPilot's correction undone: raw = (s·D)⁻¹ (MAG − MOT) − OFS, in the board frame (after COMPASS_ORIENT)"
    ]
    if not found.seen_matrix:
        notes = [
            f"the log holds no COMPASS_DIA{suffix}/ODI{suffix} parameters: only the offsets and motor "
            "compensation were undone; if a soft-iron matrix was set, the data is still corrected by it"
        ]
    streams, attitude_source, stream_notes = signals.streams(found)
    log = timed_log(
        raw,
        stamps,
        "mgauss",
        streams=streams,
        source=str(path),
        notes=[*notes, *stream_notes],
        attitude_source=attitude_source,
        start_utc=signals.start_utc(found, float(stamps[0])),
        metadata=signals.metadata(found, instance),
    )
    return with_estimator_health(log, signals.estimator_health(found), stamps)


def dataflash_instances(path: str | os.PathLike[str]) -> tuple[int, ...]:
    """The compass instances with ``MAG`` messages in an ArduPilot log, in order (for
    ``instance=``; used by ``rumbo batch`` to give each compass its row)."""
    return compass_instances(open_log(path), path)
