"""Map bearings: the seed's points, closed-form convergence, consistency of grid and true bearing."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("pyproj", reason="pyproj is installed by the test extra (pip install 'rumbo[geodesy]')")

from rumbo.earth.geodesy import (
    bearing_from_grid,
    bearing_from_latlon,
    bearing_from_utm,
    grid_bearing,
    parse_utm_zone,
    utm_zone_for,
)
from rumbo.errors import InputError

SEED_FROM, SEED_TO = (576039.0, 6135625.0), (572118.0, 6136415.0)


def test_seed_grid_bearing_is_78_6_west_of_north():
    # the seed prints one decimal: agree to half a unit of it
    assert grid_bearing(SEED_FROM, SEED_TO) - 360.0 == pytest.approx(-78.6, abs=0.05)


def test_seed_convergence_matches_the_closed_form():
    bearing = bearing_from_utm(SEED_FROM, SEED_TO, "21S")
    lat, lon = bearing.from_latlon
    assert lat == pytest.approx(-34.92, abs=0.01) and lon == pytest.approx(-56.17, abs=0.01)
    # γ = atan(tan(λ − λ0) sin φ) on the sphere; the ellipsoid adds terms of order
    # (λ − λ0)³ e'² cos² φ ≈ 1e-6 rad here, so 1e-3° is a wide margin.
    central = -57.0
    closed = np.degrees(np.arctan(np.tan(np.radians(lon - central)) * np.sin(np.radians(lat))))
    assert bearing.convergence_deg == pytest.approx(closed, abs=1e-3)
    assert -0.6 < bearing.convergence_deg < -0.4  # "about half a degree"


def test_true_bearing_is_grid_plus_convergence_up_to_arc_to_chord():
    bearing = bearing_from_utm(SEED_FROM, SEED_TO, "21S")
    # the arc-to-chord correction of a 4 km line 80 km from the central meridian is
    # Δn (2 E1 + E2) / (6 k0² R²) ≈ 790 m · 150 km / 2.4e14 m² ≈ 5e-7 rad ≈ 3e-5°
    assert bearing.true_bearing_deg == pytest.approx(bearing.grid_bearing_deg + bearing.convergence_deg, abs=1e-3)
    assert bearing.distance_m == pytest.approx(np.hypot(3921, 790), rel=1e-3)  # scale factor ≈ 0.9997


def test_latlon_input_gives_the_same_bearing():
    utm = bearing_from_utm(SEED_FROM, SEED_TO, "21S")
    latlon = bearing_from_latlon(utm.from_latlon, utm.to_latlon)
    assert latlon.zone == "21S"
    for name in ("grid_bearing_deg", "convergence_deg", "true_bearing_deg", "distance_m"):
        assert getattr(latlon, name) == pytest.approx(getattr(utm, name), abs=1e-6)


def test_closed_form_geodesics():
    east = bearing_from_latlon((0.0, 9.0), (0.0, 9.1))  # along the equator, on the central meridian's zone
    assert east.true_bearing_deg == pytest.approx(90.0, abs=1e-9)
    assert east.convergence_deg == pytest.approx(0.0, abs=1e-9)
    south = bearing_from_latlon((10.0, 15.0), (9.0, 15.0))  # along the central meridian of zone 33
    assert south.true_bearing_deg == pytest.approx(180.0, abs=1e-9)
    assert south.grid_bearing_deg == pytest.approx(180.0, abs=1e-9)
    # northern hemisphere, east of the central meridian: grid north is east of true north (γ > 0)
    assert bearing_from_latlon((45.0, 17.0), (45.1, 17.0)).convergence_deg > 0


def test_zones():
    assert parse_utm_zone(" 21s ") == (21, True)
    assert utm_zone_for(52.0, 13.4) == "33N"
    for bad in ("21H", "61N", "0S", "21", "zone"):
        with pytest.raises(InputError, match="UTM zone"):
            parse_utm_zone(bad)


def test_bad_points():
    with pytest.raises(InputError, match="same"):
        grid_bearing((1, 2), (1, 2))
    with pytest.raises(InputError, match="two numbers"):
        grid_bearing((1, 2, 3), (1, 2))
    with pytest.raises(InputError, match="not a UTM coordinate"):
        bearing_from_utm((576039, -1e9), (572118, 6136415), "21S")
    with pytest.raises(InputError, match="not a UTM coordinate"):
        bearing_from_utm((6135625, 576039), (6136415, 572118), "21S")  # northing first
    with pytest.raises(InputError, match="latitude"):
        bearing_from_latlon((95.0, 0.0), (0.0, 0.0))


def _lambert_cone_constant(phi1_deg: float, phi2_deg: float, e2: float) -> float:
    """Snyder (1987), eqs. 14-15, 15-9: the cone constant n of a two-parallel Lambert conformal conic."""
    e = np.sqrt(e2)

    def m(phi):
        return np.cos(phi) / np.sqrt(1 - e2 * np.sin(phi) ** 2)

    def t(phi):
        return np.tan(np.pi / 4 - phi / 2) / ((1 - e * np.sin(phi)) / (1 + e * np.sin(phi))) ** (e / 2)

    p1, p2 = np.radians(phi1_deg), np.radians(phi2_deg)
    return float((np.log(m(p1)) - np.log(m(p2))) / (np.log(t(p1)) - np.log(t(p2))))


def test_any_projected_grid_lambert_93_convergence_in_closed_form():
    # RGF93 / Lambert-93 (EPSG:2154): parallels 44 and 49 deg N, central meridian 3 deg E, GRS 80.
    # On a Lambert conic the convergence is exactly n (lon - lon0); its sign is PROJ's (true = grid + gamma).
    n = _lambert_cone_constant(44.0, 49.0, 0.00669438002290)
    to_grid = __import__("pyproj").Transformer.from_crs("EPSG:4326", "EPSG:2154", always_xy=True)
    start, end = to_grid.transform(7.75, 48.58), to_grid.transform(7.80, 48.60)  # Strasbourg, 4.3 km
    bearing = bearing_from_grid(start, end, "EPSG:2154")
    assert bearing.zone.startswith("EPSG:2154")
    lat, lon = bearing.from_latlon
    assert (lat, lon) == pytest.approx((48.58, 7.75), abs=1e-6)  # RGF93 and WGS 84 agree to centimetres
    assert abs(bearing.convergence_deg) == pytest.approx(n * (7.75 - 3.0), abs=1e-6)
    # true = grid + convergence up to the arc-to-chord correction, < 1e-3 deg over 4 km
    assert bearing.true_bearing_deg == pytest.approx(bearing.grid_bearing_deg + bearing.convergence_deg, abs=1e-3)


def test_grid_on_another_datum_reports_that_datums_coordinates():
    # British National Grid (OSGB 1936, Airy ellipsoid): a line due north along its true-origin
    # meridian (2 deg W) has grid bearing 0, no convergence and true bearing 0.
    bearing = bearing_from_grid((400000, 100000), (400000, 200000), "EPSG:27700")
    assert bearing.grid_bearing_deg == pytest.approx(0.0, abs=1e-12)
    assert bearing.convergence_deg == pytest.approx(0.0, abs=1e-9)
    assert bearing.true_bearing_deg == pytest.approx(0.0, abs=1e-9)
    assert bearing.from_latlon[1] == pytest.approx(-2.0, abs=1e-9)


def test_bad_grids():
    with pytest.raises(InputError, match="unknown coordinate reference system"):
        bearing_from_grid((1, 2), (3, 4), "EPSG:99999")
    with pytest.raises(InputError, match="not a projected map grid"):
        bearing_from_grid((1, 2), (3, 4), "EPSG:4326")
