"""Units at the reader boundary: declare what a text log holds, convert what a binary log states.

A reader that knows its file's unit (ULog: gauss, DataFlash: milligauss, ROS: tesla,
BROAD: microtesla) labels the :class:`SensorLog` with it; text formats (CSV, Mongoose,
uQuad) are labelled ``"counts"``, the unknown unit (unless the file states one). :func:`with_units` then either
*declares* the unit of an unknown-unit log (no number changes) or *converts* a log
whose unit is known; ``counts:0.15uT`` declares counts of a stated size
(:mod:`rumbo.io.sensitivity`). Accelerometers end in ``g`` whenever their unit is known.

An accelerometer whose unit nobody states gets it from its magnitude at rest
(:func:`accelerometer_units_at_rest`): about 1 is g, about 9.8 m/s², about 1000 mg, anything
else stays counts; a note says which was taken and how to say otherwise.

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

__all__ = [
    "MAGNETOMETER_UNITS",
    "ACCELEROMETER_UNITS",
    "REST_MAGNITUDES",
    "with_units",
    "accelerometer_to_g",
    "accelerometer_units_at_rest",
    "in_units_of",
]

#: Units a magnetometer log may be read in (``counts`` = unknown, raw ADC values).
MAGNETOMETER_UNITS = ("counts", *FIELD_UNITS)
#: Units an accelerometer log may hold.
ACCELEROMETER_UNITS = ("counts", "g", "m/s2", "mg")
_ACCELEROMETER_ALIASES = {"m/s^2": "m/s2", "m/s²": "m/s2", "mps2": "m/s2", "ms2": "m/s2"}
#: Unit → (|a| at rest in it, relative tolerance). 5 % takes an uncalibrated accelerometer's
#: scale errors and local gravity (9.78–9.83 m/s²); mg's 2 % leaves out 1024 counts per g, a
#: common raw scale (12-bit parts at ±2 g), which stays counts.
REST_MAGNITUDES = {"g": (1.0, 0.05), "m/s2": (STANDARD_GRAVITY, 0.05), "mg": (1000.0, 0.02)}
#: A quasi-static sample: the step to each neighbouring sample within this fraction of its |a|.
_REST_TOLERANCE = 0.05
#: Fewest quasi-static samples whose median |a| is used (else the median |a| of all samples).
_FEWEST_AT_REST = 10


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
    return np.asarray(values, dtype=float) / (STANDARD_GRAVITY if units == "m/s2" else 1000.0), "g"


def _rest_magnitude(values: np.ndarray) -> tuple[float, int]:
    """(median |a| of the quasi-static samples, how many) or (median |a| of all, 0) when fewer
    than :data:`_FEWEST_AT_REST` are found; NaN when no sample is finite."""
    a = np.asarray(values, dtype=float).reshape(-1, 3)
    a = a[np.isfinite(a).all(axis=1)]
    if not len(a):
        return float("nan"), 0
    with np.errstate(over="ignore", invalid="ignore"):  # a damaged file's 1e300s: infinite sizes
        magnitude = np.linalg.norm(a, axis=1)
        middle = float(np.median(magnitude))
        if len(a) < 3 or not middle > 0:
            return middle, 0
        step = np.linalg.norm(np.diff(a, axis=0), axis=1)
    still = np.zeros(len(a), dtype=bool)  # each sample against its own size: shaking moves the median
    still[1:-1] = (np.maximum(step[:-1], step[1:]) <= _REST_TOLERANCE * magnitude[1:-1]) & (magnitude[1:-1] > 0)
    if np.count_nonzero(still) < _FEWEST_AT_REST:
        return middle, 0
    return float(np.median(magnitude[still])), int(np.count_nonzero(still))


def accelerometer_units_at_rest(values: np.ndarray | None) -> tuple[str, str]:
    """The unit an accelerometer of unknown unit reads in, told by its magnitude at rest, and a note.

    The magnitude is the median ``|a|`` of the quasi-static samples (the step to each
    neighbouring sample within 5 % of the sample's ``|a|``; at least 10 of them), else of
    every sample. Within :data:`REST_MAGNITUDES`' tolerance of 1 it is ``g``, of 9.80665
    ``m/s2``, of 1000 ``mg``; otherwise ``counts``. The note (``""`` when no number changes:
    g, or counts as before) says which unit was taken from what magnitude.

    Examples
    --------
    >>> accelerometer_units_at_rest(np.tile([0.0, 0.3, -9.79], (20, 1)))
    ('m/s2', 'accelerometer read as m/s2, converted to g: it reads 9.795 at rest (median of 18 quasi-static samples); give --accelerometer-units if it is another unit')
    >>> accelerometer_units_at_rest(np.tile([0.0, 0.0, 1.0], (20, 1))), accelerometer_units_at_rest(np.full((20, 3), 150.0))
    (('g', ''), ('counts', ''))
    """
    if values is None:
        return "counts", ""
    size, still = _rest_magnitude(values)
    if not np.isfinite(size):
        return "counts", ""
    for unit, (expected, tolerance) in REST_MAGNITUDES.items():
        if abs(size / expected - 1.0) <= tolerance:
            if unit == "g":
                return unit, ""
            how = f"median of {still} quasi-static samples" if still else "median of all samples: none found at rest"
            return unit, (
                f"accelerometer read as {unit}, converted to g: it reads {size:.4g} at rest ({how}); "
                "give --accelerometer-units if it is another unit"
            )
    return "counts", ""


def with_units(log: SensorLog, units: str | None = None, accelerometer_units: str | None = None) -> SensorLog:
    """The log with its magnetometer in ``units`` and its accelerometer in g when known.

    ``units`` declares the unit of a log labelled ``"counts"`` (numbers unchanged) and
    converts a log whose unit is known. ``accelerometer_units`` declares what an
    unknown-unit accelerometer holds (``g``, ``m/s2``, ``mg``, or ``counts`` to keep it
    raw); it is then converted to g. Left out, an unknown unit is read from the
    accelerometer's magnitude at rest (:func:`accelerometer_units_at_rest`), with a note.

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
    notes = log.notes
    if accelerometer_units is None and current == "counts" and accelerometer is not None:
        current, note = accelerometer_units_at_rest(accelerometer)
        notes = (*notes, note) if note else notes
    accelerometer, current = accelerometer_to_g(accelerometer, current)
    return dataclasses.replace(
        log,
        notes=notes,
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
