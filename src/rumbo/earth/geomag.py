"""The Earth's main field from the World Magnetic Model, through :mod:`pygeomag`.

:func:`field` evaluates the WMM edition valid on the date given (there is no default
date and no default place): WMM2010 for 2010.0–2015.0 (the seed's 2012 experiment),
WMM2015v2, WMM2020, and WMM2025 up to 2030.0. Dates outside every edition's five-year
life span are refused with :class:`~rumbo.errors.InputError`: the WMM's secular
variation is a linear extrapolation, not meant to be used beyond its edition.

Units: nanotesla for the field (``rumbo.conventions.FIELD_UNITS`` converts), degrees for
angles, metres for altitude (height above the WGS 84 ellipsoid, as the WMM defines it).
Components are in the local NED frame of :mod:`rumbo.conventions`: north, east, down;
declination is east-positive and inclination (dip) is positive downward.
"""

from __future__ import annotations

import dataclasses
import datetime as _dt
import functools
import math
import numbers
from typing import Any

import numpy as np

from ..conventions import unit_scale
from ..errors import InputError

__all__ = ["GeomagneticField", "field", "decimal_year", "edition_for", "EDITIONS"]

#: WMM editions rumbo uses: (name, pygeomag module, coefficient table, epoch). Each is
#: valid from its epoch for five years. WMM2015v2 (the 2019 out-of-cycle release)
#: replaces WMM2015.
EDITIONS = (
    ("WMM-2010", "wmm_2010", "WMM_2010", 2010.0),
    ("WMM-2015v2", "wmm_2015v2", "WMM_2015v2", 2015.0),
    ("WMM-2020", "wmm_2020", "WMM_2020", 2020.0),
    ("WMM-2025", "wmm_2025", "WMM_2025", 2025.0),
)
_LIFE_SPAN_YEARS = 5.0
#: The WMM is defined from 1 km below the ellipsoid to 850 km above it.
_ALTITUDE_RANGE_M = (-1000.0, 850_000.0)
#: Horizontal intensity below which a compass is unreliable (NOAA's blackout zone) and
#: below which its accuracy degrades (caution zone), in nT.
BLACKOUT_NT = 2000.0
CAUTION_NT = 6000.0


@dataclasses.dataclass(frozen=True)
class GeomagneticField:
    """The WMM field at one place and time (all components in nT, angles in degrees).

    Attributes
    ----------
    north_nT, east_nT, down_nT : float
        Components in the local NED frame (the WMM's X, Y, Z).
    total_nT, horizontal_nT : float
        Total intensity F and horizontal intensity H.
    inclination_deg : float
        Dip I, positive when the field points below the horizon (northern hemisphere).
    declination_deg : float
        D, east-positive: true heading = magnetic heading + declination.
    latitude_deg, longitude_deg, altitude_m, decimal_year : float
        Where and when (geodetic WGS 84 latitude and longitude, height above the ellipsoid).
    model : str
        The WMM edition used, e.g. ``"WMM-2010"``.
    zone : str
        ``"normal"``, or NOAA's ``"caution"`` (H < 6000 nT) or ``"blackout"`` (H < 2000 nT)
        near the magnetic poles, where heading from a magnetometer is unreliable.
    """

    north_nT: float
    east_nT: float
    down_nT: float
    total_nT: float
    horizontal_nT: float
    inclination_deg: float
    declination_deg: float
    latitude_deg: float
    longitude_deg: float
    altitude_m: float
    decimal_year: float
    model: str
    zone: str

    def vector(self, units: str = "nT") -> np.ndarray:
        """The field as a NED vector (shape (3,)) in ``units`` (``"nT"``, ``"uT"``, ``"gauss"`` ...)."""
        scale = unit_scale("nT", units)
        return np.array([self.north_nT, self.east_nT, self.down_nT]) * scale

    def to_dict(self, units: str = "nT") -> dict[str, Any]:
        """A JSON-ready dictionary; field values in ``units``."""
        scale = unit_scale("nT", units)
        return {
            "model": self.model,
            "latitude_deg": self.latitude_deg,
            "longitude_deg": self.longitude_deg,
            "altitude_m": self.altitude_m,
            "decimal_year": self.decimal_year,
            "units": units,
            "north": self.north_nT * scale,
            "east": self.east_nT * scale,
            "down": self.down_nT * scale,
            "horizontal": self.horizontal_nT * scale,
            "total": self.total_nT * scale,
            "inclination_deg": self.inclination_deg,
            "declination_deg": self.declination_deg,
            "zone": self.zone,
        }


def decimal_year(date: Any) -> float:
    """A date as a decimal year: ``"2012-07-01"``, a :class:`datetime.date` or
    :class:`datetime.datetime` (naive or UTC), or a number that already is one.

    Examples
    --------
    >>> decimal_year("2020-07-02")
    2020.5
    >>> decimal_year(2012.5)
    2012.5
    """
    if isinstance(date, bool) or date is None:
        raise InputError(f"date must be a date like 2012-07-01 or a decimal year; got {date!r}")
    if isinstance(date, numbers.Real):
        value = float(date)
        if not math.isfinite(value):
            raise InputError(f"date must be a finite decimal year; got {date!r}")
        return value
    if isinstance(date, str):
        text = date.strip()
        try:
            date = _dt.date.fromisoformat(text) if len(text) == 10 else _dt.datetime.fromisoformat(text)
        except ValueError:
            raise InputError(f"date must be written YYYY-MM-DD (e.g. 2012-07-01); got {text!r}") from None
    if isinstance(date, _dt.datetime):
        if date.tzinfo is not None:
            date = date.astimezone(_dt.timezone.utc).replace(tzinfo=None)
        start = _dt.datetime(date.year, 1, 1)
        length = (_dt.datetime(date.year + 1, 1, 1) - start).total_seconds()
        return date.year + (date - start).total_seconds() / length
    if isinstance(date, _dt.date):
        length = (_dt.date(date.year + 1, 1, 1) - _dt.date(date.year, 1, 1)).days
        return date.year + (date - _dt.date(date.year, 1, 1)).days / length
    raise InputError(f"date must be a date like 2012-07-01 or a decimal year; got {type(date).__name__}")


def edition_for(year: float) -> str:
    """Name of the WMM edition valid at decimal ``year``; refuses years none covers.

    Examples
    --------
    >>> edition_for(2012.5)
    'WMM-2010'
    >>> edition_for(2025.0)
    'WMM-2025'
    """
    for name, _, _, epoch in reversed(EDITIONS):
        if epoch <= year < epoch + _LIFE_SPAN_YEARS:
            return name
    first, last = EDITIONS[0][3], EDITIONS[-1][3] + _LIFE_SPAN_YEARS
    raise InputError(
        f"date {year:.3f} is outside every World Magnetic Model edition rumbo carries "
        f"({first:.0f}-01-01 to {last - 1:.0f}-12-31); give a date in that range, or give the field "
        "itself (--field N,E,D)"
    )


@functools.cache
def _model(name: str):  # -> pygeomag.GeoMag
    import importlib

    try:
        from pygeomag import GeoMag
    except ImportError:  # pragma: no cover - pygeomag is a core dependency
        raise InputError("the World Magnetic Model needs pygeomag: pip install pygeomag") from None
    for edition, module, table, _ in EDITIONS:
        if edition == name:
            coefficients = getattr(importlib.import_module(f"pygeomag.wmm.{module}"), table)
            return GeoMag(coefficients_data=coefficients)
    raise InputError(f"unknown WMM edition {name!r}; use one of {', '.join(e[0] for e in EDITIONS)}")


def _finite(value: Any, name: str) -> float:
    try:
        number = float(value)
    except (TypeError, ValueError):
        raise InputError(f"{name} must be a number; got {value!r}") from None
    if not math.isfinite(number):
        raise InputError(f"{name} must be finite; got {value!r}")
    return number


def field(latitude_deg: float, longitude_deg: float, altitude_m: float, date: Any) -> GeomagneticField:
    """The Earth's main field from the World Magnetic Model.

    Parameters
    ----------
    latitude_deg : float
        Geodetic latitude, −90 to 90 (north positive).
    longitude_deg : float
        Longitude, −180 to 360 (east positive).
    altitude_m : float
        Height above the WGS 84 ellipsoid in metres, −1000 to 850 000.
    date : str, datetime.date, datetime.datetime or float
        When: ``"YYYY-MM-DD"``, a date, or a decimal year. Always explicit. The edition
        valid on that date is used (WMM2010 … WMM2025).

    Returns
    -------
    GeomagneticField

    Examples
    --------
    The seed's site, Montevideo, in July 2012 (WMM2010):

    >>> f = field(-34.90, -56.16, 0.0, "2012-07-01")
    >>> f.model, round(f.total_nT), round(f.inclination_deg, 1), round(f.declination_deg, 1)
    ('WMM-2010', 23063, -39.9, -9.8)
    >>> np.round(f.vector("uT"), 2)
    array([ 17.44,  -3.02, -14.79])
    """
    latitude = _finite(latitude_deg, "latitude_deg")
    longitude = _finite(longitude_deg, "longitude_deg")
    altitude = _finite(altitude_m, "altitude_m")
    if not -90.0 <= latitude <= 90.0:
        raise InputError(f"latitude_deg must be between -90 and 90; got {latitude:g}")
    if not -180.0 <= longitude <= 360.0:
        raise InputError(f"longitude_deg must be between -180 and 360; got {longitude:g}")
    low, high = _ALTITUDE_RANGE_M
    if not low <= altitude <= high:
        raise InputError(
            f"altitude_m must be between {low:g} and {high:g} m (the WMM's range); got {altitude:g} "
            "(give metres, not kilometres or feet)"
        )
    year = decimal_year(date)
    name = edition_for(year)
    result = _model(name).calculate(glat=latitude, glon=longitude, alt=altitude / 1000.0, time=year)
    horizontal = float(result.h)
    zone = "blackout" if horizontal < BLACKOUT_NT else "caution" if horizontal < CAUTION_NT else "normal"
    return GeomagneticField(
        north_nT=float(result.x),
        east_nT=float(result.y),
        down_nT=float(result.z),
        total_nT=float(result.f),
        horizontal_nT=horizontal,
        inclination_deg=float(result.i),
        declination_deg=float(result.d),
        latitude_deg=latitude,
        longitude_deg=longitude,
        altitude_m=altitude,
        decimal_year=year,
        model=name,
        zone=zone,
    )
