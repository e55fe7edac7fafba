"""rumbo.earth.geomag against NOAA's official WMM test values.

The tables below are NOAA/NCEI's published test values (WMM2010testvalues.pdf,
WMM2020testvalues.pdf, WMM2025testvalues.pdf), copied by hand: decimal year, height above
the WGS 84 ellipsoid in km, latitude, longitude, then the printed results. NOAA prints
the field components to 0.1 nT and the angles to 0.01 degree, so a correct evaluation
differs from the printed value by at most half of that last digit: 0.05 nT and
0.005 degree (plus 1e-6 for binary rounding of the printed decimals).
"""

from __future__ import annotations

import datetime as dt
import json

import numpy as np
import pytest

from rumbo.cli import main
from rumbo.earth.geomag import GeomagneticField, decimal_year, edition_for, field
from rumbo.errors import InputError

NT_TOLERANCE = 0.05 + 1e-6
DEG_TOLERANCE = 0.005 + 1e-6

# year, alt_km, lat, lon, X, Y, Z, H, F, I, D  (WMM2010testvalues.pdf)
WMM2010 = [
    (2010.0, 0, 80, 0, 6649.5, -714.6, 54346.2, 6687.8, 54756.2, 82.98, -6.13),
    (2010.0, 0, 0, 120, 39428.8, 664.9, -11683.8, 39434.5, 41128.9, -16.50, 0.97),
    (2010.0, 0, -80, 240, 5657.7, 15727.3, -53407.5, 16714.0, 55961.8, -72.62, 70.21),
    (2010.0, 100, 80, 0, 6332.2, -729.1, 52194.9, 6374.0, 52582.6, 83.04, -6.57),
    (2010.0, 100, 0, 120, 37452.0, 611.9, -11180.8, 37457.0, 39090.1, -16.62, 0.94),
    (2010.0, 100, -80, 240, 5484.3, 14762.8, -50834.8, 15748.6, 53218.3, -72.79, 69.62),
    (2012.5, 0, 80, 0, 6658.0, -606.7, 54420.4, 6685.5, 54829.5, 83.00, -5.21),
    (2012.5, 0, 0, 120, 39423.9, 608.1, -11540.5, 39428.6, 41082.8, -16.31, 0.88),
    (2012.5, 0, -80, 240, 5713.6, 15731.8, -53184.3, 16737.2, 55755.7, -72.53, 70.04),
    (2012.5, 100, 80, 0, 6340.9, -625.1, 52261.9, 6371.6, 52648.9, 83.05, -5.63),
    (2012.5, 100, 0, 120, 37448.1, 559.7, -11044.2, 37452.2, 39046.7, -16.43, 0.86),
    (2012.5, 100, -80, 240, 5535.5, 14765.4, -50625.9, 15768.9, 53024.9, -72.70, 69.45),
]

# year, alt_km, lat, lon, X, Y, Z, H, F, I, D  (WMM2020testvalues.pdf)
WMM2020 = [
    (2020.0, 0, 80, 0, 6570.4, -146.3, 54606.0, 6572.0, 55000.1, 83.14, -1.28),
    (2020.0, 0, 0, 120, 39624.3, 109.9, -10932.5, 39624.4, 41104.9, -15.42, 0.16),
    (2020.0, 0, -80, 240, 5940.6, 15772.1, -52480.8, 16853.8, 55120.6, -72.20, 69.36),
    (2020.0, 100, 80, 0, 6261.8, -185.5, 52429.1, 6264.5, 52802.0, 83.19, -1.70),
    (2020.0, 100, 0, 120, 37636.7, 104.9, -10474.8, 37636.9, 39067.3, -15.55, 0.16),
    (2020.0, 100, -80, 240, 5744.9, 14799.5, -49969.4, 15875.4, 52430.6, -72.37, 68.78),
    (2022.5, 0, 80, 0, 6529.9, 1.1, 54713.4, 6529.9, 55101.7, 83.19, 0.01),
    (2022.5, 0, 0, 120, 39684.7, -42.2, -10809.5, 39684.7, 41130.5, -15.24, -0.06),
    (2022.5, 0, -80, 240, 6016.5, 15776.7, -52251.6, 16885.0, 54912.1, -72.09, 69.13),
    (2022.5, 100, 80, 0, 6224.0, -44.5, 52527.0, 6224.2, 52894.5, 83.24, -0.41),
    (2022.5, 100, 0, 120, 37694.0, -35.3, -10362.0, 37694.1, 39092.4, -15.37, -0.05),
    (2022.5, 100, -80, 240, 5815.0, 14803.0, -49755.3, 15904.1, 52235.4, -72.27, 68.55),
]

# year, alt_km, lat, lon, X, Y, Z, D  (WMM2025testvalues.pdf)
WMM2025 = [
    (2025.0, 0, 80, 0, 6521.6, 145.9, 54791.5, 1.28),
    (2025.0, 0, 0, 120, 39677.8, -109.6, -10580.2, -0.16),
    (2025.0, 0, -80, 240, 6117.5, 15751.9, -52022.5, 68.78),
    (2025.0, 100, 80, 0, 6216.0, 92.4, 52598.8, 0.85),
    (2025.0, 100, 0, 120, 37688.6, -96.2, -10152.1, -0.15),
    (2025.0, 100, -80, 240, 5907.6, 14780.3, -49540.7, 68.21),
    (2027.5, 0, 80, 0, 6500.8, 294.5, 54869.4, 2.59),
    (2027.5, 0, 0, 120, 39701.6, -167.4, -10381.8, -0.24),
    (2027.5, 0, -80, 240, 6200.7, 15730.3, -51783.7, 68.49),
    (2027.5, 100, 80, 0, 6196.7, 233.8, 52670.5, 2.16),
    (2027.5, 100, 0, 120, 37711.5, -148.7, -9969.8, -0.23),
    (2027.5, 100, -80, 240, 5984.0, 14760.1, -49317.7, 67.93),
]


@pytest.mark.parametrize("row", WMM2010 + WMM2020, ids=lambda r: f"{r[0]}-{r[1]}km-{r[2]}-{r[3]}")
def test_full_noaa_tables(row):
    year, alt_km, lat, lon, x, y, z, h, f, inclination, declination = row
    result = field(lat, lon, alt_km * 1000.0, year)
    assert result.model == edition_for(year)
    for got, want in ((result.north_nT, x), (result.east_nT, y), (result.down_nT, z),
                      (result.horizontal_nT, h), (result.total_nT, f)):  # fmt: skip
        assert abs(got - want) <= NT_TOLERANCE
    assert abs(result.inclination_deg - inclination) <= DEG_TOLERANCE
    assert abs(result.declination_deg - declination) <= DEG_TOLERANCE


@pytest.mark.parametrize("row", WMM2025, ids=lambda r: f"{r[0]}-{r[1]}km-{r[2]}-{r[3]}")
def test_wmm2025_table(row):
    year, alt_km, lat, lon, x, y, z, declination = row
    result = field(lat, lon, alt_km * 1000.0, year)
    assert result.model == "WMM-2025"
    assert abs(result.north_nT - x) <= NT_TOLERANCE
    assert abs(result.east_nT - y) <= NT_TOLERANCE
    assert abs(result.down_nT - z) <= NT_TOLERANCE
    assert abs(result.declination_deg - declination) <= DEG_TOLERANCE


def test_components_are_consistent_closed_form():
    f = field(-34.9, -56.16, 30.0, "2012-07-01")
    assert np.isclose(np.hypot(f.north_nT, f.east_nT), f.horizontal_nT, rtol=1e-12)
    assert np.isclose(np.linalg.norm(f.vector()), f.total_nT, rtol=1e-12)
    assert np.isclose(np.degrees(np.arctan2(f.east_nT, f.north_nT)), f.declination_deg, atol=1e-9)
    assert np.isclose(np.degrees(np.arctan2(f.down_nT, f.horizontal_nT)), f.inclination_deg, atol=1e-9)
    assert np.allclose(f.vector("gauss"), f.vector() * 1e-5)
    assert np.allclose(f.vector("uT"), f.vector() * 1e-3)


def test_seed_site_matches_the_simulator_constant():
    # The simulator's Montevideo 2012 field (the bundled demo's) is WMM2010 at the seed's
    # site; its coordinates are given to 0.01 deg (about 1 km), over which the field changes
    # by a few nT, so the two agree to 5 nT (0.005 uT).
    from rumbo.sim import MONTEVIDEO_2012_FIELD_NED_UT

    f = field(-34.90, -56.16, 0.0, "2012-07-01")
    assert np.allclose(f.vector("uT"), MONTEVIDEO_2012_FIELD_NED_UT, atol=5e-3)


@pytest.mark.parametrize(
    "year, edition",
    [(2010.0, "WMM-2010"), (2014.999, "WMM-2010"), (2015.0, "WMM-2015v2"), (2019.9, "WMM-2015v2"),
     (2020.0, "WMM-2020"), (2024.99, "WMM-2020"), (2025.0, "WMM-2025"), (2029.999, "WMM-2025")],
)  # fmt: skip
def test_edition_choice(year, edition):
    assert edition_for(year) == edition


@pytest.mark.parametrize("date", ["2009-12-31", 2030.0, "2031-05-01", 1999.0])
def test_dates_outside_every_edition_are_refused(date):
    with pytest.raises(InputError, match="outside every World Magnetic Model edition"):
        field(0.0, 0.0, 0.0, date)


def test_decimal_year_forms_agree():
    assert decimal_year("2012-07-01") == decimal_year(dt.date(2012, 7, 1)) == 2012 + 182 / 366
    assert decimal_year(dt.datetime(2021, 1, 1, 12)) == pytest.approx(2021 + 0.5 / 365)
    aware = dt.datetime(2021, 1, 1, 14, tzinfo=dt.timezone(dt.timedelta(hours=2)))
    assert decimal_year(aware) == pytest.approx(2021 + 0.5 / 365)


@pytest.mark.parametrize(
    "args, message",
    [
        ((91.0, 0.0, 0.0, 2012.5), "latitude_deg"),
        ((0.0, -200.0, 0.0, 2012.5), "longitude_deg"),
        ((0.0, 0.0, 900_000.0, 2012.5), "altitude_m"),
        ((0.0, 0.0, float("nan"), 2012.5), "altitude_m"),
        ((0.0, 0.0, 0.0, "12/07/2012"), "YYYY-MM-DD"),
        ((0.0, 0.0, 0.0, None), "date"),
        ((0.0, 0.0, 0.0, True), "date"),
        (("north", 0.0, 0.0, 2012.5), "latitude_deg"),
    ],
)
def test_bad_input(args, message):
    with pytest.raises(InputError, match=message):
        field(*args)


def test_result_is_frozen_and_accepts_ints():
    f = field(-35, -56, 0, 2012)
    assert isinstance(f, GeomagneticField)
    with pytest.raises(AttributeError):
        f.north_nT = 0.0  # type: ignore[misc]


def test_zone_near_the_magnetic_pole():
    # Near the south magnetic pole (about 64 S, 135 E in 2025) H is far below 2000 nT.
    assert field(-64.0, 135.9, 0.0, 2025.5).zone == "blackout"
    assert field(-34.9, -56.16, 0.0, 2025.5).zone == "normal"


# ------------------------------------------------------------------ CLI
def test_cli_field_json(capsys):
    assert main(["field", "--location", "-34.90,-56.16", "--date", "2012-07-01", "--json", "--units", "uT"]) == 0
    document = json.loads(capsys.readouterr().out)
    assert document["model"] == "WMM-2010"
    assert document["units"] == "uT"
    expected = field(-34.90, -56.16, 0.0, "2012-07-01")
    assert document["north"] == pytest.approx(expected.north_nT / 1000.0)
    assert document["inclination_deg"] == pytest.approx(expected.inclination_deg)


def test_cli_field_text_with_altitude(capsys):
    assert main(["field", "--location", "80,0,100000", "--date", "2012-07-02"]) == 0
    out = capsys.readouterr().out
    expected = field(80, 0, 100_000, "2012-07-02")
    assert "WMM-2010" in out and f"{expected.north_nT:.1f}" in out


@pytest.mark.parametrize(
    "argv, message",
    [
        (["field", "--location", "-34.9", "--date", "2012-07-01"], "--location"),
        (["field", "--location", "-34.9,x", "--date", "2012-07-01"], "--location"),
        (["field", "--location", "-34.9,-56.2", "--date", "2040-01-01"], "outside every"),
        (["field", "--location", "-34.9,-56.2", "--date", "2012-07-01", "--units", "furlong"], "unit"),
    ],
)
def test_cli_field_errors(argv, message, capsys):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.startswith("rumbo: error:") and message in err and err.count("\n") == 1


def test_cli_field_requires_a_date(capsys):
    with pytest.raises(SystemExit) as exit_info:
        main(["field", "--location", "-34.9,-56.2"])
    assert exit_info.value.code == 2
    assert "--date" in capsys.readouterr().err
