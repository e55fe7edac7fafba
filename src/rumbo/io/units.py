"""Units at the reader boundary: declare what a text log holds, convert what a binary log states.

A reader that knows its file's unit (ULog: gauss, DataFlash: milligauss, ROS: tesla,
BROAD: microtesla) labels the :class:`SensorLog` with it; text formats (CSV, Mongoose,
uQuad) are labelled ``"counts"``, the unknown unit. :func:`with_units` then either
*declares* the unit of an unknown-unit log (no number changes) or *converts* a log
whose unit is known. Accelerometers end in ``g`` whenever their unit is known.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from ..conventions import FIELD_UNITS, STANDARD_GRAVITY, unit_scale
from ..errors import InputError
from .log import SensorLog

__all__ = ["MAGNETOMETER_UNITS", "ACCELEROMETER_UNITS", "with_units", "accelerometer_to_g"]

#: Units a magnetometer log may be read in (``counts`` = unknown, raw ADC values).
MAGNETOMETER_UNITS = ("counts", *FIELD_UNITS)
#: Units an accelerometer log may hold.
ACCELEROMETER_UNITS = ("counts", "g", "m/s2")
_ACCELEROMETER_ALIASES = {"m/s^2": "m/s2", "m/s²": "m/s2", "mps2": "m/s2", "ms2": "m/s2"}


def accelerometer_to_g(values: np.ndarray | None, units: str) -> tuple[np.ndarray | None, str]:
    """Convert accelerometer samples in ``units`` to g (``counts`` stays as it is).

    Examples
    --------
    >>> accelerometer_to_g(np.array([[0.0, 0.0, -9.80665]]), "m/s2")
    (array([[ 0.,  0., -1.]]), 'g')
    """
    units = _ACCELEROMETER_ALIASES.get(units, units)
    if units not in ACCELEROMETER_UNITS:
        raise InputError(f"unknown accelerometer unit {units!r}; use one of {', '.join(ACCELEROMETER_UNITS)}")
    if values is None or units in ("g", "counts"):
        return values, units
    return np.asarray(values, dtype=float) / STANDARD_GRAVITY, "g"


def with_units(log: SensorLog, units: str | None = None, accelerometer_units: str | None = None) -> SensorLog:
    """The log with its magnetometer in ``units`` and its accelerometer in g when known.

    ``units`` declares the unit of a log labelled ``"counts"`` (numbers unchanged) and
    converts a log whose unit is known. ``accelerometer_units`` declares what an
    unknown-unit accelerometer holds (``g`` or ``m/s2``); it is then converted to g.

    Examples
    --------
    >>> log = SensorLog(np.array([[0.2, 0.0, 0.4]]), magnetometer_units="gauss")
    >>> with_units(log, "uT").magnetometer
    array([[20.,  0., 40.]])
    >>> with_units(SensorLog(np.array([[1.0, 2.0, 3.0]])), "mgauss").magnetometer_units
    'mgauss'
    """
    magnetometer = log.magnetometer
    magnetometer_units = log.magnetometer_units
    if units is not None and units != magnetometer_units:
        if units not in MAGNETOMETER_UNITS:
            raise InputError(f"unknown magnetometer unit {units!r}; use one of {', '.join(MAGNETOMETER_UNITS)}")
        if magnetometer_units == "counts":
            pass  # a declaration: the numbers are already in this unit
        elif units == "counts":
            raise InputError(
                f"{log.source or 'the log'} records the magnetometer in {magnetometer_units}; it cannot be "
                "turned back into counts (leave out --units, or give a field unit)"
            )
        else:
            magnetometer = magnetometer * unit_scale(magnetometer_units, units)
        magnetometer_units = units
    accelerometer = log.accelerometer
    current = log.accelerometer_units
    if accelerometer_units is not None:
        declared = _ACCELEROMETER_ALIASES.get(accelerometer_units, accelerometer_units)
        if declared not in ACCELEROMETER_UNITS:
            raise InputError(
                f"unknown accelerometer unit {accelerometer_units!r}; use one of {', '.join(ACCELEROMETER_UNITS)}"
            )
        if current == "counts":
            current = declared
    accelerometer, current = accelerometer_to_g(accelerometer, current)
    return dataclasses.replace(
        log,
        magnetometer=magnetometer,
        magnetometer_units=magnetometer_units,
        accelerometer=accelerometer,
        accelerometer_units=current,
    )
