"""Units at the reader boundary: declare what a text log holds, convert what a binary log states.

A reader that knows its file's unit (ULog: gauss, DataFlash: milligauss, ROS: tesla,
BROAD: microtesla) labels the :class:`SensorLog` with it; text formats (CSV, Mongoose,
uQuad) are labelled ``"counts"``, the unknown unit (unless the file states one). :func:`with_units` then either
*declares* the unit of an unknown-unit log (no number changes) or *converts* a log
whose unit is known; ``counts:0.15uT`` declares counts of a stated size
(:mod:`rumbo.io.sensitivity`). Accelerometers end in ``g`` whenever their unit is known.

:func:`in_units_of` puts a log in the raw unit of a calibration made earlier, converting
what can be converted and refusing the rest (a µT calibration on counts of unknown size).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from ..conventions import FIELD_UNITS, STANDARD_GRAVITY, Sensitivity, unit_scale
from ..errors import InputError
from .log import SensorLog
from .sensitivity import parse_units

__all__ = ["MAGNETOMETER_UNITS", "ACCELEROMETER_UNITS", "with_units", "accelerometer_to_g", "in_units_of"]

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
    >>> with_units(SensorLog(np.array([[1.0, 2.0, 3.0]])), "counts:0.15uT").magnetometer_sensitivity.per_count
    0.15
    """
    magnetometer = log.magnetometer
    magnetometer_units = log.magnetometer_units
    units, sensitivity = parse_units(units)
    if sensitivity is not None:
        if magnetometer_units != "counts":
            raise InputError(
                f"{log.source or 'the log'} records the magnetometer in {magnetometer_units}; a sensitivity "
                "(--units counts:...) applies to a log of counts"
            )
        log = dataclasses.replace(log, magnetometer_sensitivity=sensitivity)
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


def _field_per_count(units: str, sensitivity: Sensitivity | None) -> tuple[str, float] | None:
    """(field unit, size of one raw unit in it), or None for counts of unknown size."""
    if units in FIELD_UNITS:
        return units, 1.0
    if units == "counts" and sensitivity is not None:
        return sensitivity.units, sensitivity.per_count
    return None


def in_units_of(
    log: SensorLog, raw_units: str, sensitivity: Sensitivity | None = None, *, sensor: str = "magnetometer"
) -> tuple[SensorLog, str]:
    """``log`` with its ``sensor`` in ``raw_units`` (a calibration's), and a note when converted.

    Logs in field units are converted; counts are converted through a stated sensitivity
    (the log's or the calibration's). Refused, with what to do: a calibration in a field
    unit on counts of unknown size, and a calibration of counts of unknown size on a log in
    a field unit (the numbers would be off by the sensor's gain, silently).

    Examples
    --------
    >>> log = SensorLog(np.array([[20000.0, 0.0, 40000.0]]), magnetometer_units="nT", source="a.csv")
    >>> converted, note = in_units_of(log, "uT")
    >>> converted.magnetometer
    array([[20.,  0., 40.]])
    >>> print(note)
    a.csv: the magnetometer converted from nT to uT, the calibration's raw unit
    >>> in_units_of(SensorLog(np.ones((1, 3)), magnetometer_units="counts"), "uT")
    Traceback (most recent call last):
    ...
    rumbo.errors.InputError: the calibration takes the magnetometer in uT, but the log's unit is not known (counts): declare it with --units uT if it is in uT, or --units counts:SIZE (e.g. counts:0.15uT) for counts of a known size
    """
    source = log.source or "the log"
    if sensor == "accelerometer":
        held = log.accelerometer_units
        if log.accelerometer is None or held == raw_units:
            return log, ""
        if "counts" in (held, raw_units):
            raise InputError(
                f"the accelerometer calibration takes {raw_units}, but {source} holds the accelerometer in {held}; "
                f"declare its unit with --accelerometer-units{' ' + raw_units if raw_units != 'counts' else ''} "
                "or apply a calibration fitted on this kind of log"
            )
        return dataclasses.replace(log, accelerometer=accelerometer_to_g(log.accelerometer, held)[0]), ""
    held, own = log.magnetometer_units, log.magnetometer_sensitivity
    if held == raw_units and (held != "counts" or own is None or sensitivity is None or own == sensitivity):
        return log, ""
    have, want = _field_per_count(held, own), _field_per_count(raw_units, sensitivity)
    if have is None:
        raise InputError(
            f"the calibration takes the magnetometer in {raw_units}, but the log's unit is not known (counts): "
            f"declare it with --units {raw_units} if it is in {raw_units}, or --units counts:SIZE (e.g. "
            "counts:0.15uT) for counts of a known size"
        )
    if want is None:
        raise InputError(
            f"the calibration was fitted on counts of unknown size, but {source} holds the magnetometer in {held}: "
            "apply it to the raw counts it was fitted on, or refit (rumbo fit) on this log; a calibration fitted "
            "with --units counts:SIZE converts"
        )
    factor = have[1] * unit_scale(have[0], want[0]) / want[1]
    described = held if own is None else f"{held} of {own.label()}"
    target = raw_units if sensitivity is None else f"{raw_units} of {sensitivity.label()}"
    note = f"{source}: the magnetometer converted from {described} to {target}, the calibration's raw unit"
    return dataclasses.replace(log, magnetometer=log.magnetometer * factor, magnetometer_units=raw_units,
                               magnetometer_sensitivity=sensitivity), note  # fmt: skip
