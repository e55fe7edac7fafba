"""Applying a calibration's motors' field in the commands that calibrate a log (``apply``,
``heading``, ``evaluate``): the log's current or throttle is needed, and said so when missing."""

from __future__ import annotations

import sys

import numpy as np

from ..io import SensorLog
from ..model import Calibration
from ..pipeline.compensate import interference_signal

__all__ = ["calibrated_field"]

_WORDS = {"current": "battery current", "throttle": "throttle"}


def calibrated_field(log: SensorLog, calibration: Calibration) -> np.ndarray:
    """``K (raw - b - d s)`` for every sample of ``log``; with an interference term, ``s``
    is the log's current or throttle (an error naming where it comes from when the log
    has none), and samples where it is unknown come out NaN, with a warning line."""
    if calibration.interference is None:
        return calibration.apply(log.magnetometer)
    source = calibration.interference_source
    values = interference_signal(log, source)
    known = np.isfinite(values)
    calibrated = np.full(log.magnetometer.shape, np.nan)
    calibrated[known] = calibration.apply(log.magnetometer[known], values[known])
    if not known.all():
        print(
            f"rumbo: warning: {np.count_nonzero(~known)} of {len(values)} samples have no known {_WORDS[source]}: "
            "the motors' field cannot be removed there, so they are written as nan",
            file=sys.stderr,
        )
    return calibrated
