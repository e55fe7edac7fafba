"""Reference bearings from map coordinates (UTM, any projected CRS, or latitude/longitude), through pyproj.

A map gives *grid* bearings: the angle of the straight line between two points measured
from the grid's north (its y axis). True north differs from grid north by the
*meridian convergence* γ, so ``true ≈ grid + γ`` (γ as PROJ reports it; about −0.48° at
Montevideo in UTM zone 21 south, which the seed ignored). The true bearing reported
here is the geodesic forward azimuth on the grid's ellipsoid (WGS 84 for UTM), computed
by PROJ's geodesic solver, not from γ. A map in another projected system (a national
grid, SIRGAS, ETRS89 / UTM, a state plane) is given by its CRS, e.g. ``EPSG:5382``. Bearings are degrees clockwise from north in ``[0, 360)``
(``docs/conventions.md``).

Zones are written ``21S`` / ``21N``: the letter is the hemisphere. (MGRS latitude-band
letters C–X are not accepted, since ``S`` would then mean a northern band.)
"""

from __future__ import annotations

import dataclasses
import re
from collections.abc import Sequence
from typing import Any

import numpy as np

from ..conventions import wrap180, wrap_heading
from ..errors import InputError

__all__ = [
    "Bearing",
    "parse_utm_zone",
    "utm_zone_for",
    "grid_bearing",
    "bearing_from_utm",
    "bearing_from_grid",
    "bearing_from_latlon",
    "course_over_ground",
    "COURSE_WINDOW_S",
    "WGS84_A",
    "WGS84_E2",
]

#: The WGS 84 ellipsoid: semi-major axis (m) and first eccentricity squared.
WGS84_A, WGS84_E2 = 6378137.0, 6.69437999014e-3
#: Positions this far apart in time give the course over ground (s).
COURSE_WINDOW_S = 2.0

_ZONE = re.compile(r"^\s*(\d{1,2})\s*([NnSs])\s*$")


def _pyproj():
    try:
        import pyproj
    except ImportError:  # pragma: no cover - exercised only without the extra
        raise InputError("map bearings need pyproj: pip install 'rumbo[geodesy]'") from None
    return pyproj


def parse_utm_zone(text: str) -> tuple[int, bool]:
    """``"21S"`` → ``(21, True)`` (zone number, southern hemisphere).

    Examples
    --------
    >>> parse_utm_zone("21S"), parse_utm_zone("33n")
    ((21, True), (33, False))
    """
    match = _ZONE.match(str(text))
    if not match or not 1 <= int(match.group(1)) <= 60:
        raise InputError(
            f"UTM zone must be a number 1-60 and a hemisphere letter, like 21S (south) or 33N (north); got {text!r}"
        )
    return int(match.group(1)), match.group(2).upper() == "S"


def utm_zone_for(latitude_deg: float, longitude_deg: float) -> str:
    """The standard UTM zone of a point, like ``"21S"`` (no Norway/Svalbard exceptions).

    Examples
    --------
    >>> utm_zone_for(-34.9, -56.17)
    '21S'
    """
    number = int(np.floor((float(longitude_deg) + 180.0) / 6.0)) % 60 + 1
    return f"{number}{'S' if latitude_deg < 0 else 'N'}"


def _crs(zone: str):
    number, south = parse_utm_zone(zone)
    return _pyproj().CRS.from_epsg((32700 if south else 32600) + number)  # WGS 84 / UTM


def _projected_crs(text: str):
    """A projected CRS from ``EPSG:NNNN``, a PROJ string or WKT; InputError otherwise."""
    pyproj = _pyproj()
    try:
        crs = pyproj.CRS.from_user_input(text)
    except pyproj.exceptions.CRSError:
        raise InputError(
            f"unknown coordinate reference system {text!r}; give one like EPSG:32721 or EPSG:5382"
        ) from None
    if not crs.is_projected:
        raise InputError(
            f"{text} ({crs.name}) is not a projected map grid; give latitude/longitude with --from-latlon/--to-latlon"
        )
    return crs


def _point(values: Sequence[float], name: str) -> tuple[float, float]:
    try:
        a, b = (float(v) for v in values)
    except (TypeError, ValueError):
        raise InputError(f"{name} must be two numbers; got {values!r}") from None
    if not (np.isfinite(a) and np.isfinite(b)):
        raise InputError(f"{name} must be finite; got {values!r}")
    return a, b


def grid_bearing(from_easting_northing: Sequence[float], to_easting_northing: Sequence[float]) -> float:
    """Bearing of the grid line between two map points, degrees clockwise from grid north in ``[0, 360)``.

    Examples
    --------
    The seed's experiment point and alignment target (Montevideo, UTM 21S): 78.6° west of
    grid north.

    >>> round(grid_bearing((576039, 6135625), (572118, 6136415)) - 360, 1)
    -78.6
    """
    e1, n1 = _point(from_easting_northing, "from point (easting, northing)")
    e2, n2 = _point(to_easting_northing, "to point (easting, northing)")
    if e1 == e2 and n1 == n2:
        raise InputError("the two points are the same; a bearing needs two distinct points")
    return float(wrap_heading(np.degrees(np.arctan2(e2 - e1, n2 - n1))))


@dataclasses.dataclass(frozen=True)
class Bearing:
    """A reference bearing between two points.

    Attributes
    ----------
    grid_bearing_deg : float
        Clockwise from grid north, ``[0, 360)``.
    convergence_deg : float
        Meridian convergence at the start point (PROJ's sign: ``true ≈ grid + convergence``).
    true_bearing_deg : float
        Geodesic forward azimuth at the start point (WGS 84), clockwise from true north.
    distance_m : float
        Geodesic distance.
    zone : str
        The UTM zone of the grid, like ``"21S"``, or the name of another projected CRS.
    from_latlon, to_latlon : tuple of float
        The points as (latitude, longitude) in degrees, on the grid's own geographic datum.
    """

    grid_bearing_deg: float
    convergence_deg: float
    true_bearing_deg: float
    distance_m: float
    zone: str
    from_latlon: tuple[float, float]
    to_latlon: tuple[float, float]

    def to_dict(self) -> dict[str, Any]:
        """A JSON-ready mapping."""
        document = dataclasses.asdict(self)
        document["from_latlon"] = list(self.from_latlon)
        document["to_latlon"] = list(self.to_latlon)
        return document


def _bearing(crs, name: str, from_en: tuple[float, float], to_en: tuple[float, float], from_ll, to_ll) -> Bearing:
    pyproj = _pyproj()
    lat1, lon1 = from_ll
    lat2, lon2 = to_ll
    factors = pyproj.Proj(crs).get_factors(lon1, lat1)
    azimuth, _, distance = crs.get_geod().inv(lon1, lat1, lon2, lat2)
    return Bearing(
        grid_bearing_deg=grid_bearing(from_en, to_en),
        convergence_deg=float(factors.meridian_convergence),
        true_bearing_deg=float(wrap_heading(azimuth)),
        distance_m=float(distance),
        zone=name,
        from_latlon=(float(lat1), float(lon1)),
        to_latlon=(float(lat2), float(lon2)),
    )


def bearing_from_utm(
    from_easting_northing: Sequence[float], to_easting_northing: Sequence[float], zone: str
) -> Bearing:
    """Grid bearing, meridian convergence and true bearing between two UTM points (WGS 84).

    Examples
    --------
    >>> b = bearing_from_utm((576039, 6135625), (572118, 6136415), "21S")
    >>> round(b.grid_bearing_deg, 2), round(b.convergence_deg, 2), round(b.true_bearing_deg, 2)
    (281.39, -0.48, 280.91)
    """
    from_en = _point(from_easting_northing, "from point (easting, northing)")
    to_en = _point(to_easting_northing, "to point (easting, northing)")
    for name, (easting, northing) in (("from", from_en), ("to", to_en)):
        if not (0.0 < easting < 1_000_000.0 and 0.0 <= northing <= 10_000_000.0):
            raise InputError(
                f"the {name} point ({easting:g}, {northing:g}) is not a UTM coordinate: easting must be "
                "0-1,000,000 m and northing 0-10,000,000 m (give metres, easting first)"
            )
    return _grid_bearing(_crs(zone), zone.strip().upper(), from_en, to_en, f"UTM zone {zone}")


def bearing_from_grid(
    from_easting_northing: Sequence[float], to_easting_northing: Sequence[float], crs: str
) -> Bearing:
    """The same for two points of any projected map grid, named by its CRS (``EPSG:5382``, a PROJ string, WKT).

    The true bearing is the geodesic azimuth on that CRS's ellipsoid; the convergence is the
    grid's own (zero on a grid whose north is true north along its central meridian).

    Examples
    --------
    The seed's points read on SIRGAS-ROU98 / UTM 21S, Uruguay's national grid (the same
    projection on a datum that differs from WGS 84 by centimetres):

    >>> b = bearing_from_grid((576039, 6135625), (572118, 6136415), "EPSG:5382")
    >>> round(b.grid_bearing_deg, 2), round(b.convergence_deg, 2), round(b.true_bearing_deg, 2)
    (281.39, -0.48, 280.91)
    """
    from_en = _point(from_easting_northing, "from point (easting, northing)")
    to_en = _point(to_easting_northing, "to point (easting, northing)")
    projected = _projected_crs(crs)
    name = projected.name if projected.to_epsg() is None else f"EPSG:{projected.to_epsg()} ({projected.name})"
    return _grid_bearing(projected, name, from_en, to_en, projected.name)


def _grid_bearing(crs, name: str, from_en, to_en, where: str) -> Bearing:
    to_geographic = _pyproj().Transformer.from_crs(crs, crs.geodetic_crs, always_xy=True)
    lon1, lat1 = to_geographic.transform(*from_en)
    lon2, lat2 = to_geographic.transform(*to_en)
    if not np.all(np.isfinite([lon1, lat1, lon2, lat2])) or max(abs(lat1), abs(lat2)) > 90.0:
        raise InputError(f"the points are not valid coordinates in {where}; check easting, northing and the grid")
    return _bearing(crs, name, from_en, to_en, (lat1, lon1), (lat2, lon2))


def bearing_from_latlon(from_latlon: Sequence[float], to_latlon: Sequence[float], zone: str | None = None) -> Bearing:
    """The same for two (latitude, longitude) points; the grid is ``zone`` or the start point's UTM zone.

    Examples
    --------
    >>> b = bearing_from_latlon((-34.91898, -56.16754), (-34.91215, -56.21053))
    >>> b.zone, round(b.true_bearing_deg, 1)
    ('21S', 280.9)
    """
    lat1, lon1 = _point(from_latlon, "from point (latitude, longitude)")
    lat2, lon2 = _point(to_latlon, "to point (latitude, longitude)")
    for lat, lon in ((lat1, lon1), (lat2, lon2)):
        if not (-80.0 <= lat <= 84.0 and -180.0 <= lon <= 360.0):
            raise InputError(f"latitude must be within UTM's -80..84 and longitude -180..360 degrees; got {lat}, {lon}")
    zone = zone if zone is not None else utm_zone_for(lat1, lon1)
    to_grid = _pyproj().Transformer.from_crs("EPSG:4326", _crs(zone), always_xy=True)
    from_en = to_grid.transform(lon1, lat1)
    to_en = to_grid.transform(lon2, lat2)
    return _bearing(_crs(zone), zone.strip().upper(), from_en, to_en, (lat1, lon1), (lat2, lon2))


def course_over_ground(
    position: np.ndarray, time: np.ndarray, window_s: float = COURSE_WINDOW_S
) -> tuple[np.ndarray, np.ndarray]:
    """True course (deg) and ground speed (m/s) at each row from the positions ``window_s``
    apart around it (NaN where the window leaves the data or a position is unknown).

    Examples
    --------
    Due east at 2 m/s on the equator:

    >>> t = np.arange(10.0)
    >>> p = np.column_stack([np.zeros(10), t * 2.0 / 111319.49, np.zeros(10)])
    >>> course, speed = course_over_ground(p, t)
    >>> float(course[5]), round(float(speed[5]), 3), bool(np.isnan(course[0]))
    (90.0, 2.0, True)
    """
    position = np.asarray(position, dtype=float)
    time = np.asarray(time, dtype=float)
    known = np.isfinite(position[:, :2]).all(axis=1) & np.isfinite(time)
    course = np.full(len(time), np.nan)
    speed = np.full(len(time), np.nan)
    if np.count_nonzero(known) < 2:
        return course, speed
    t, latitude, longitude = time[known], position[known, 0], position[known, 1]
    phi = np.radians(np.median(latitude))
    denominator = 1.0 - WGS84_E2 * np.sin(phi) ** 2
    meridian = WGS84_A * (1.0 - WGS84_E2) / denominator**1.5
    parallel = WGS84_A / np.sqrt(denominator) * np.cos(phi)
    north = np.radians(latitude - latitude[0]) * meridian
    east = np.radians(wrap180(longitude - longitude[0])) * parallel
    half = window_s / 2.0
    inside = (time - half >= t[0]) & (time + half <= t[-1]) & known
    ahead, behind = time[inside] + half, time[inside] - half
    d_north = np.interp(ahead, t, north) - np.interp(behind, t, north)
    d_east = np.interp(ahead, t, east) - np.interp(behind, t, east)
    course[inside] = np.mod(np.degrees(np.arctan2(d_east, d_north)), 360.0)
    speed[inside] = np.hypot(d_north, d_east) / window_s
    return course, speed
