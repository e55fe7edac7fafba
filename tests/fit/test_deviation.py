"""The deviation card (rumbo.fit.deviation): Smith's exact equation against the simulator's
level compass, its coefficients in closed form, the classic five-term formula for small
deviations, the jackknife's standard deviation, and the card's JSON."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from rumbo.errors import DegenerateDataError, InputError
from rumbo.fit.deviation import CARD_KIND, DeviationCard, fit_deviation
from rumbo.orientation.heading import level_heading
from rumbo.sim import MONTEVIDEO_2012_FIELD_NED_UT, Magnetometer

FIELD = np.array(MONTEVIDEO_2012_FIELD_NED_UT)
HORIZONTAL = float(np.hypot(FIELD[0], FIELD[1]))
DECLINATION = float(np.degrees(np.arctan2(FIELD[1], FIELD[0])))


def level_swing(sensor: Magnetometer, yaw_deg: np.ndarray, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """Compass headings of ``sensor`` held level at each true heading, and the deviations."""
    attitude = Rotation.from_euler("z", np.asarray(yaw_deg)[:, None], degrees=True)
    compass = level_heading(sensor.read(attitude.inv().apply(FIELD), np.random.default_rng(seed)))
    return compass, (yaw_deg - DECLINATION - compass + 180.0) % 360.0 - 180.0


def test_the_exact_equation_holds_for_any_linear_distortion_of_the_horizontal_field():
    # Hard iron of 60 % of the horizontal field, scale, skew, mounting and soft iron: up to 40° of
    # deviation, which the exact equation reproduces to rounding (the classic five terms do not).
    sensor = Magnetometer(
        hard_iron=(8.0, -5.0, 30.0),
        scale=(1.0, 1.1, 0.9),
        misalignment_deg=(0.0, 0.0, 3.0),
        soft_iron=((1.0, 0.1, 0.05), (0.0, 0.95, 0.1), (0.02, 0.0, 1.0)),
    )
    compass, deviation = level_swing(sensor, np.arange(0.0, 360.0, 0.5))
    assert np.abs(deviation).max() > 35.0
    fit = fit_deviation(compass, deviation)
    assert fit.residual_rms_deg < 1e-9 and fit.n_samples == 720 and fit.largest_gap_deg < 2.0
    # Held-out headings: the card between the swing's samples.
    compass_between, deviation_between = level_swing(sensor, np.arange(0.25, 360.0, 0.5))
    np.testing.assert_allclose(fit.card.deviation_deg(compass_between), deviation_between, atol=1e-9)
    magnetic = fit.card.magnetic_heading_deg(compass_between)
    assert np.abs((magnetic - np.arange(0.25, 360.0, 0.5) + DECLINATION + 180.0) % 360.0 - 180.0).max() < 1e-9
    classic = np.column_stack([np.ones_like(compass), np.sin(np.radians(compass)), np.cos(np.radians(compass)),
                               np.sin(np.radians(2 * compass)), np.cos(np.radians(2 * compass))])  # fmt: skip
    coefficients, *_ = np.linalg.lstsq(classic, deviation, rcond=None)
    assert np.sqrt(np.mean((classic @ coefficients - deviation) ** 2)) > 0.5


def test_coefficients_in_closed_form():
    # P = diag(sx, sy) and hard iron q: A = E = 0, B = asin(2 qx / (sx + sy) H), C likewise, D = asin((sx − sy)/(sx + sy)).
    sx, sy, qx, qy = 1.0, 0.9, 2.5, -1.5
    sensor = Magnetometer(hard_iron=(qx, qy, 7.0), scale=(sx, sy, 1.0))
    compass, deviation = level_swing(sensor, np.arange(0.0, 360.0, 3.0))
    card = fit_deviation(compass, deviation).card
    lam = (sx + sy) / 2
    expected = [0.0, qx / (lam * HORIZONTAL), qy / (lam * HORIZONTAL), (sx - sy) / (sx + sy), 0.0]
    np.testing.assert_allclose(card.coefficients, expected, atol=1e-12)
    # A sensor turned by γ about z (its nose γ to the right of the body's) reads every heading γ
    # high: a constant deviation of −γ, A = −tan γ exactly.
    turned = Magnetometer(misalignment_deg=(0.0, 0.0, 2.0))
    compass, deviation = level_swing(turned, np.arange(0.0, 360.0, 3.0))
    np.testing.assert_allclose(deviation, -2.0, atol=1e-9)
    card = fit_deviation(compass, deviation).card
    assert card.coefficients[0] == pytest.approx(-np.tan(np.radians(2.0)), abs=1e-12)


def test_small_deviations_follow_the_classic_five_terms():
    # For coefficients of about a degree the exact card and A + B sin h + ... differ by their
    # squares: (1.2° in radians)² ≈ 4e-4 rad ≈ 0.03°.
    card = DeviationCard(tuple(np.sin(np.radians([0.5, 1.2, -0.8, 0.6, -0.4]))))
    h = np.arange(0.0, 360.0, 1.0)
    a, b, c, d, e = card.coefficients_deg.values()
    r = np.radians(h)
    classic = a + b * np.sin(r) + c * np.cos(r) + d * np.sin(2 * r) + e * np.cos(2 * r)
    assert np.abs(card.deviation_deg(h) - classic).max() < 0.05


def test_noise_and_the_jackknife():
    # Reference headings with 1° of noise at 720 headings: the card errs by about
    # 1° · √(5/720) = 0.08°; the jackknife's standard deviation says so at every heading.
    truth = DeviationCard((0.02, 0.15, -0.1, 0.04, 0.01))
    rng = np.random.default_rng(1)
    compass = np.mod(np.arange(720) * 0.5 + rng.uniform(0, 0.5, 720), 360.0)
    observed = truth.deviation_deg(compass) + rng.normal(0.0, 1.0, 720)
    fit = fit_deviation(compass, observed)
    headings = np.arange(0.0, 360.0, 15.0)
    error = fit.card.deviation_deg(headings) - truth.deviation_deg(headings)
    assert np.sqrt(np.mean(error**2)) < 3 * np.sqrt(5 / 720)
    assert np.all(np.abs(error) < 4 * fit.card_std_deg)
    assert np.all((fit.card_std_deg > 0.02) & (fit.card_std_deg < 0.3))
    assert fit.residual_rms_deg == pytest.approx(1.0, rel=0.1)


def test_outlying_references_are_down_weighted():
    truth = DeviationCard((0.0, 0.1, 0.05, 0.02, 0.0))
    rng = np.random.default_rng(2)
    compass = rng.uniform(0.0, 360.0, 600)
    observed = truth.deviation_deg(compass) + rng.normal(0.0, 0.5, 600)
    wrong = rng.random(600) < 0.05
    observed[wrong] += rng.choice([-40.0, 40.0], wrong.sum())  # a drifting course, a glitch
    fit = fit_deviation(compass, observed)
    headings = np.arange(0.0, 360.0, 15.0)
    assert np.abs(fit.card.deviation_deg(headings) - truth.deviation_deg(headings)).max() < 0.3
    assert np.all(fit.weights[wrong] < 0.1)


def test_a_swing_with_a_gap_says_so():
    truth = DeviationCard((0.0, 0.1, 0.05, 0.02, 0.0))
    compass = np.concatenate([np.arange(0.0, 150.0, 1.0), np.arange(250.0, 360.0, 1.0)])
    fit = fit_deviation(compass, truth.deviation_deg(compass) + np.random.default_rng(3).normal(0, 0.5, compass.size))
    assert fit.largest_gap_deg == pytest.approx(101.0)
    std = dict(zip(np.arange(0.0, 360.0, 15.0), fit.card_std_deg))
    assert std[195.0] > 3 * std[60.0]  # less known across the gap


def test_a_heading_the_compass_never_shows_has_no_deviation():
    # Hard iron to the right 1.3 times the horizontal field: the measured field always points
    # right, so the compass shows only headings within asin(1/1.3) = 50° of 270°.
    card = DeviationCard((0.0, 0.0, 1.3, 0.0, 0.0))
    deviation = card.deviation_deg([0.0, 90.0, 180.0, 230.0, 270.0])
    assert np.isnan(deviation[:3]).all() and deviation[4] == pytest.approx(0.0, abs=1e-12)
    # At 230° the compass shows two headings' fields (the field nearly against the hard iron or
    # with it): the card takes the smaller deviation.
    assert np.isfinite(deviation[3]) and abs(deviation[3]) < 90.0
    sensor = Magnetometer(hard_iron=(0.0, 1.3 * HORIZONTAL, 0.0))
    compass, deviation_truth = level_swing(sensor, np.arange(0.0, 360.0, 1.0))
    assert np.abs((compass - 270.0 + 180.0) % 360.0 - 180.0).max() < 50.3


def test_json_round_trip_and_table():
    card = DeviationCard((0.01, -0.05, 0.03, 0.002, -0.004), compass="a fluxgate")
    document = card.to_dict()
    assert document["kind"] == CARD_KIND and len(document["card"]) == 24
    assert document["card"][6]["compass_heading_deg"] == 90.0
    row = document["card"][6]
    assert row["magnetic_heading_deg"] == pytest.approx((90.0 + row["deviation_deg"]) % 360.0)
    again = DeviationCard.from_dict(document)
    assert again == card
    with pytest.raises(InputError, match="not a deviation card"):
        DeviationCard.from_dict({"hard_iron_offset": [0, 0, 0]})
    with pytest.raises(InputError, match="incomplete"):
        DeviationCard.from_dict({"kind": CARD_KIND, "coefficients": {"A": 0.0}})


def test_bad_input():
    with pytest.raises(DegenerateDataError, match="at least 20"):
        fit_deviation(np.arange(10.0), np.zeros(10))
    with pytest.raises(InputError, match="deviations must be 30 numbers"):
        fit_deviation(np.arange(30.0), np.zeros(29))
    with pytest.raises(InputError, match="finite"):
        fit_deviation(np.r_[np.arange(29.0), np.nan], np.zeros(30))
    with pytest.raises(InputError, match="non-negative"):
        fit_deviation(np.arange(30.0), np.zeros(30), weights=-np.ones(30))
    with pytest.raises(DegenerateDataError, match="do not determine"):
        fit_deviation(np.full(30, 45.0), np.zeros(30))  # one heading only
