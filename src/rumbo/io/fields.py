"""The :class:`SensorLog` fields of a text table's columns, in rumbo's units.

A text log's columns come with a role (:mod:`rumbo.io.columns`) and, when the file says so
(a unit in the header, a units row), a unit. Here each role's numbers become their field:
time in seconds, the accelerometer in g (or its counts), the gyroscope in rad/s, current
in amperes, throttle from 0 to 1, attitude quaternions of unit length, GNSS position. The
magnetometer keeps the log's unit (:func:`rumbo.io.with_units` declares or converts it).
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Callable, Mapping, Sequence

import numpy as np

from ..errors import DataWarning, FileFormatError
from .columns import GROUPS, unit_of
from .log import SensorLog

__all__ = ["GYROSCOPE_UNITS", "log_from_columns", "throttle_fraction"]

#: What ``--gyroscope-units`` declares for a text log whose file does not say.
GYROSCOPE_UNITS = {"rad/s": 1.0, "deg/s": math.pi / 180.0}
#: Angular rate (rad/s) no hand-turned or flown board reaches: beyond it the numbers are deg/s.
_MOST_RAD_PER_S = 20.0
#: A gyroscope reading no sensor gives in any unit (16-bit counts reach 5.7e4): a damaged column.
_MOST_GYROSCOPE = 1e6


def throttle_fraction(values: np.ndarray, unit: str | None) -> tuple[np.ndarray, str]:
    """Throttle from 0 to 1, and a note on how it was read (``""`` when already 0–1).

    ``unit`` is what the file says (``"%"``, ``"us"`` for PWM microseconds, ``"fraction"``)
    or None: then values up to 1 are a fraction, up to 100 a percentage, and 800–2200 a PWM
    pulse width (1000 µs = 0, 2000 µs = 1).

    Examples
    --------
    >>> throttle_fraction(np.array([1100.0, 1500.0, 1900.0]), None)[0].tolist()
    [0.1, 0.5, 0.9]
    >>> throttle_fraction(np.array([0.0, 55.0]), None)
    (array([0.  , 0.55]), 'throttle read as a percentage (0-100)')
    """
    finite = values[np.isfinite(values)]
    low, high = (float(finite.min()), float(finite.max())) if finite.size else (0.0, 0.0)
    if unit is None:
        if high <= 1.0 and low >= 0.0:
            unit = "fraction"
        elif low >= 800.0 and high <= 2200.0:
            unit = "us"
        elif high <= 100.0 and low >= 0.0:
            unit = "%"
        else:
            raise FileFormatError(
                f"throttle runs from {low:g} to {high:g}: not 0-1, 0-100 % or a 1000-2000 us PWM pulse; "
                "rename the column or state its unit in the header (throttle (%), throttle (us))"
            )
    if unit == "%":
        return values / 100.0, "throttle read as a percentage (0-100)"
    if unit == "us":
        return (values - 1000.0) / 1000.0, "throttle read as a PWM pulse width (1000 us = 0, 2000 us = 1)"
    return values, ""


def _quaternions(values: np.ndarray) -> np.ndarray:
    """Rows scaled to unit length; rows of zeros or with NaN are NaN (unknown attitude)."""
    norms = np.linalg.norm(values, axis=1, keepdims=True)
    known = np.isfinite(norms[:, 0]) & (norms[:, 0] > 0)
    out = np.full_like(values, np.nan)
    out[known] = values[known] / norms[known]
    return out


def _check_rate(gyroscope: np.ndarray, source: str) -> None:
    with np.errstate(over="ignore", invalid="ignore"):  # a damaged file's 1e300: infinite, left out
        magnitude = np.linalg.norm(gyroscope, axis=1)
    magnitude = magnitude[np.isfinite(magnitude)]
    if magnitude.size and float(np.percentile(magnitude, 99)) > _MOST_RAD_PER_S:
        warnings.warn(
            f"{source}: the gyroscope reads up to {float(magnitude.max()):.0f} rad/s "
            f"({math.degrees(float(magnitude.max())):.0f} deg/s), faster than any board is turned by hand or flown: "
            "the numbers look like deg/s; give --gyroscope-units deg/s",
            DataWarning,
            stacklevel=3,
        )


def log_from_columns(
    take: Callable[[Sequence[str]], np.ndarray],
    roles: Mapping[str, int],
    units: Mapping[str, str],
    *,
    source: str,
    extra: Mapping[str, np.ndarray],
    magnetometer_units: str = "counts",
    accelerometer_units: str = "counts",
    gyroscope_units: str | None = None,
    rows: int,
) -> SensorLog:
    """The log of a table whose ``take(roles)`` gives the columns of those roles (N×k).

    ``units`` holds what the file says of a role's unit (``{"mx": "uT", "t": "ms"}``);
    ``magnetometer_units``, ``accelerometer_units`` and ``gyroscope_units`` are what the
    command line declares where the file says nothing.
    """
    notes: list[str] = []

    def scaled(names: Sequence[str], default: tuple[str, float]) -> tuple[np.ndarray, str]:
        unit, factor = unit_of(units[names[0]], names[0]) if names[0] in units else default
        values = take(names)
        return (values * factor if factor != 1.0 else values), unit

    magnetometer = np.full((rows, 3), np.nan)
    if "mx" in roles:
        magnetometer = take(GROUPS["magnetometer"])
        if "mx" in units:
            magnetometer_units = unit_of(units["mx"], "mx")[0]
        bad = ~np.isfinite(magnetometer).all(axis=1)
        if bad.any():
            raise FileFormatError(
                f"{source}: {int(bad.sum())} rows have NaN or infinite magnetometer values "
                f"(first at data row {int(np.flatnonzero(bad)[0]) + 1}); remove or repair them"
            )
    accelerometer = None
    if "ax" in roles:
        accelerometer, accelerometer_units = scaled(GROUPS["accelerometer"], (accelerometer_units, 1.0))
    gyroscope = None
    if "gx" in roles:
        declared = gyroscope_units or "rad/s"
        if declared not in GYROSCOPE_UNITS:
            raise FileFormatError(f"unknown gyroscope unit {declared!r}; use one of {', '.join(GYROSCOPE_UNITS)}")
        gyroscope, _ = scaled(GROUPS["gyroscope"], ("rad/s", GYROSCOPE_UNITS[declared]))
        with np.errstate(invalid="ignore"):
            largest = float(np.nanmax(np.abs(gyroscope))) if np.isfinite(gyroscope).any() else 0.0
        if largest > _MOST_GYROSCOPE:
            notes.append(
                f"the gyroscope columns reach {largest:.3g}, beyond any gyroscope's reading in rad/s, deg/s or "
                "counts: left out (a damaged column?)"
            )
            gyroscope = None
        elif "gx" not in units:
            _check_rate(gyroscope, source)
    time = scaled(("t",), ("s", 1.0))[0][:, 0] if "t" in roles else None
    current = scaled(("current",), ("A", 1.0))[0][:, 0] if "current" in roles else None
    throttle = None
    if "throttle" in roles:
        given = unit_of(units["throttle"], "throttle")[0] if "throttle" in units else None
        throttle, note = throttle_fraction(take(("throttle",))[:, 0], given)
        notes += [note] if note else []
    attitude, attitude_source, reference = None, "", False
    for group, is_reference in (("reference attitude", True), ("attitude", False)):
        names = GROUPS[group]
        if names[0] in roles and attitude is None:
            attitude, reference = _quaternions(take(names)), is_reference
            attitude_source = f"columns {','.join(names)} (body FRD to NED)"
    position = None
    if "lat" in roles:
        position = np.column_stack([take(("lat", "lon")), take(("alt",))[:, 0] if "alt" in roles else np.nan])
    return SensorLog(
        magnetometer=magnetometer,
        accelerometer=accelerometer,
        gyroscope=gyroscope,
        time=time,
        attitude=attitude,
        attitude_source=attitude_source,
        attitude_reference=reference,
        position=position,
        current=current,
        throttle=throttle,
        extra=dict(extra),
        magnetometer_units=magnetometer_units,
        accelerometer_units=accelerometer_units,
        source=source,
        notes=tuple(notes),
    )
