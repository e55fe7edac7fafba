"""Map bearings: the seed's points, closed-form convergence, consistency of grid and true bearing."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("pyproj", reason="pyproj is installed by the test extra (pip install 'rumbo[geodesy]')")

from rumbo.errors import InputError
from rumbo.geodesy import bearing_from_latlon, bearing_from_utm, grid_bearing, parse_utm_zone, utm_zone_for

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
