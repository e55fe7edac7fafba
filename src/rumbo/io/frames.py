"""The body frame of a text log: declared (``--body-frame flu``), converted to FRD, and checked.

Binary logs say their frame and their readers convert it; a text log's frame is what the
user declares, FRD by default. :func:`in_body_frame` turns every vector of the log
(magnetometer, accelerometer, gyroscope) from the declared frame into FRD, and
:func:`check_body_frame` warns when the accelerometer at rest contradicts it: in FRD a
level board at rest reads (0, 0, −1 g), so a log whose static samples mostly read +1 g on
z comes from a z-up body (FLU, many phone and IMU loggers) or an upside-down board.
"""

from __future__ import annotations

import dataclasses
import warnings

import numpy as np

from ..conventions import body_frame_matrix
from ..errors import DataWarning
from .log import SensorLog

__all__ = ["in_body_frame", "check_body_frame", "TEXT_FORMATS"]

#: Formats whose body frame is declared by the user (the others state their own).
TEXT_FORMATS = ("csv", "mongoose", "uquad", "matlab")
#: Static samples: |a| within this fraction of its median.
_STATIC = 0.05
#: A static sample is level (right way up or upside down) within this many degrees.
_LEVEL_DEG = 30.0


def in_body_frame(log: SensorLog, frame: str | None) -> SensorLog:
    """``log`` with its vectors turned from body frame ``frame`` into FRD (unchanged for None or FRD).

    The attitude quaternion columns are body FRD to NED by their definition and are not turned.

    Examples
    --------
    >>> log = SensorLog(np.array([[20.0, 1.0, -40.0]]), accelerometer=np.array([[0.0, 0.0, 1.0]]))
    >>> moved = in_body_frame(log, "flu")
    >>> moved.magnetometer, moved.accelerometer
    (array([[20., -1., 40.]]), array([[ 0.,  0., -1.]]))
    """
    if frame is None:
        return log
    matrix = body_frame_matrix(frame)
    if np.array_equal(matrix, np.eye(3)):
        return log

    def turned(values: np.ndarray | None) -> np.ndarray | None:
        return None if values is None else np.asarray(values, dtype=float) @ matrix.T

    return dataclasses.replace(
        log,
        magnetometer=turned(log.magnetometer),
        accelerometer=turned(log.accelerometer),
        gyroscope=turned(log.gyroscope),
        notes=(*log.notes, f"vectors turned from body frame {frame.upper()} into FRD"),
    )


def check_body_frame(log: SensorLog, frame: str | None) -> None:
    """Warn (:class:`~rumbo.errors.DataWarning`) when the static accelerometer reads +1 g on z
    in most level samples: then the log is not in FRD after ``frame`` (None: FRD, the default)."""
    accelerometer = log.accelerometer
    if accelerometer is None or len(accelerometer) < 10:
        return
    a = np.asarray(accelerometer, dtype=float)
    a = a[np.isfinite(a).all(axis=1)]
    with np.errstate(over="ignore", invalid="ignore"):  # a damaged file's 1e300s: infinite sizes, left out
        size = np.linalg.norm(a, axis=1)
    a, size = a[np.isfinite(size)], size[np.isfinite(size)]
    if not a.size or not np.median(size) > 0:
        return
    static = np.abs(size / np.median(size) - 1.0) < _STATIC
    if np.count_nonzero(static) < 10:
        return
    z = a[static, 2] / size[static]  # +1: z up (the board reads +1 g on z), -1: z down
    level = np.cos(np.radians(_LEVEL_DEG))
    up, down = float(np.mean(z > level)), float(np.mean(z < -level))
    if up > 0.5 and up > 3 * down:
        name = "FRD (the default)" if frame is None else frame.upper()
        warnings.warn(
            f"{log.source or 'the log'}: at rest the accelerometer reads +1 g on z in {up:.0%} of the static samples, "
            f"but the log is read in body frame {name}, where a level board reads (0, 0, -1 g): headings and roll "
            "would be wrong (roll near 180 deg for a level board); give --body-frame flu (or the frame the logger "
            "uses), unless the board was upside down or the logger records gravity instead of specific force",
            DataWarning,
            stacklevel=2,
        )
