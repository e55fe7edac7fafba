"""One table per number (rumbo.assess.reported_numbers) and one grading table (rumbo.assess.grading)."""

from __future__ import annotations

import numpy as np
import pytest

from rumbo import Calibration
from rumbo.assess.grading import LIMITS, VERDICTS, grade
from rumbo.assess.quality import assess
from rumbo.assess.reported_numbers import INTERFERENCE_NUMBERS, NUMBERS, document, rows, text_lines
from rumbo.io import SensorLog
from rumbo.pipeline import Settings, calibrate, judge
from rumbo.report.sections import what_to_do
from rumbo.sim import Accelerometer, Magnetometer, Motors, simulate_recording


def directions(rng, n=6000):
    u = rng.normal(size=(n, 3))
    return u / np.linalg.norm(u, axis=1, keepdims=True)


@pytest.mark.parametrize("key", LIMITS)
def test_grades_change_exactly_at_the_limits(key):
    limit, step = LIMITS[key], 1e-6
    sign = -1.0 if limit.higher_is_better else 1.0
    assert grade(key, limit.marginal - sign * step) == 0
    assert grade(key, limit.marginal + sign * step) == 1
    assert grade(key, limit.poor + sign * step) == 2


def test_every_graded_number_has_a_limit_and_every_limit_a_number():
    graded = {item.limit for item in NUMBERS if item.limit}
    assert graded == set(LIMITS)


def fitted(seed=0, **sensor):
    rec = simulate_recording(
        Magnetometer(hard_iron=[30.0, 0.0, 0.0], noise=0.2, **sensor), n=1500, accelerometer=Accelerometer(), seed=seed
    )
    log = SensorLog(rec.magnetometer, accelerometer=rec.accelerometer, time=rec.time, source="simulated")
    return log, calibrate(log)


def fitted_with_motors(seed=0):
    rec = simulate_recording(
        Magnetometer(hard_iron=[30.0, 0.0, 0.0], noise=0.2),
        n=1500,
        accelerometer=Accelerometer(),
        motors=Motors(field_per_ampere=[0.2, 0.0, -0.1]),
        seed=seed,
    )
    log = SensorLog(rec.magnetometer, accelerometer=rec.accelerometer, time=rec.time, current=rec.current)
    return log, calibrate(log, Settings(compensate="current"))


@pytest.mark.parametrize("motors", [False, True], ids=["plain", "motors"])
def test_the_json_holds_every_number_at_its_key(motors):
    _, result = fitted_with_motors() if motors else fitted()
    out = result.quality.to_dict()
    absent = {item.key for item in NUMBERS if not item.exists(result.quality)}
    assert absent == (set() if motors else {item.key for item in INTERFERENCE_NUMBERS})
    for item in NUMBERS:
        if item.key in absent:
            continue
        place = out
        for part in item.key.split("."):
            place = place[part]
        assert place == item.value(result.quality)


@pytest.mark.parametrize("motors", [False, True], ids=["plain", "motors"])
def test_text_and_html_show_the_same_numbers(motors):
    _, result = fitted_with_motors() if motors else fitted()
    quality = result.quality
    shown = [item for item in NUMBERS if item.applies(quality)]
    lines = text_lines(quality, "counts")
    table = rows(quality, "counts")
    assert [line[:18].strip() for line in lines] == [row[0] for row in table] == [item.label for item in shown]
    for line, row in zip(lines, table):
        assert row[1] in line  # the same text in both
    assert all(row[3].endswith(".") and len(row[3]) > 20 for row in table)  # one sentence each


def test_a_judged_calibration_has_no_fit_uncertainty():
    log, result = fitted()
    judged = judge(log, result.calibration)
    out = judged.quality.to_dict()
    assert "offset_std" not in out["uncertainty"] and out["uncertainty"]["heading_error_deg"] is None
    assert "heading error" not in [row[0] for row in rows(judged.quality)]
    assert "missing directions" in [row[0] for row in rows(judged.quality)]


def test_plain_quality_has_no_trust_numbers(rng):
    quality = assess(Calibration(np.zeros(3), np.eye(3)), directions(rng, 500))
    assert "rejected_fraction" not in document(quality)
    assert "rejected" not in [row[0] for row in rows(quality)]


def test_verdicts_of_graded_rows_follow_the_grading_table(rng):
    u = directions(rng)
    half = u[u[:, 2] > 0.0]
    quality = assess(Calibration(np.zeros(3), np.eye(3)), half)
    verdicts = {row[0]: row[2] for row in rows(quality)}
    assert verdicts["coverage"] == VERDICTS[grade("coverage_fraction", quality.coverage_fraction)] != "good"


def test_what_to_do_is_the_warnings_or_nothing(rng):
    u = directions(rng)
    half = u[u[:, 2] > 0.0]
    quality = assess(Calibration(np.zeros(3), np.eye(3)), half)
    advice = what_to_do(quality)
    assert quality.verdict in ("marginal", "poor")
    assert [line.lower() for line in advice] == [w.lower() for w in quality.warnings]
    good = assess(Calibration(np.zeros(3), np.eye(3)), u)
    assert what_to_do(good) == ["Nothing to do: this calibration fits its samples well; use it."]


def test_missing_directions_are_one_rule_in_the_json_text_and_warnings():
    rec = simulate_recording(Magnetometer(noise=0.2), n=3000, attitude="vehicle", max_tilt_deg=30.0, seed=1)
    log = SensorLog(rec.magnetometer, time=rec.time, source="vehicle")
    quality = calibrate(log).quality
    words = quality.to_dict()["missing_directions"]
    assert words == ["the field along the underside (+z)"]
    assert any(words[0] in warning for warning in quality.warnings)
    assert dict((row[0], row[1]) for row in rows(quality))["missing directions"] == words[0]
