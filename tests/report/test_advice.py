"""Verdicts and what to do: per-number grades and the directions the sensor never saw."""

from __future__ import annotations

import numpy as np
import pytest

from rumbo import Calibration
from rumbo.quality import THRESHOLDS, assess
from rumbo.report.advice import AXIS_PARTS, coverage_gaps, missing_axes
from rumbo.report.meanings import QUALITY_ITEMS, grade, quality_rows
from rumbo.report.sections import what_to_do

AXES = {"+x": [1, 0, 0], "-x": [-1, 0, 0], "+y": [0, 1, 0], "-y": [0, -1, 0], "+z": [0, 0, 1], "-z": [0, 0, -1]}


def directions(rng, n=6000):
    u = rng.normal(size=(n, 3))
    return u / np.linalg.norm(u, axis=1, keepdims=True)


@pytest.mark.parametrize("axis", AXES)
def test_a_missing_cap_is_named_by_its_axis(rng, axis):
    u = directions(rng)
    kept = u[u @ np.array(AXES[axis], dtype=float) < np.cos(np.radians(60.0))]  # a 60° cap never visited
    assert missing_axes(kept) == [axis]
    (advice,) = coverage_gaps(kept)
    assert f"sensor's {axis} axis (its {AXIS_PARTS[axis]}): point it along" in advice


def test_full_coverage_needs_no_advice(rng):
    assert coverage_gaps(directions(rng)) == []


def test_vehicle_run_gets_turning_advice(rng):
    # Only the upper half of directions, as a board that never turns over: advice for -z
    # (its top) and nothing about the seen +z side.
    u = directions(rng)
    missing = missing_axes(u[u[:, 2] > 0.0])
    assert "-z" in missing and "+z" not in missing


def test_what_to_do_combines_warnings_and_gaps(rng):
    u = directions(rng)
    half = u[u[:, 2] > 0.0]
    quality = assess(Calibration(np.zeros(3), np.eye(3)), half)
    advice = what_to_do(quality, half)
    assert quality.verdict in ("marginal", "poor")
    assert [line.lower() for line in advice[: len(quality.warnings)]] == [w.lower() for w in quality.warnings]
    assert any("its top" in line for line in advice[len(quality.warnings):])
    good = assess(Calibration(np.zeros(3), np.eye(3)), u)
    assert what_to_do(good, u) == ["Nothing to do: this calibration fits its samples well; use it."]


@pytest.mark.parametrize("key, higher", [("coverage_fraction", True), ("radial_spread_percent", False), ("centre_offset", False)])
def test_grades_follow_the_library_thresholds(key, higher):
    marginal, poor = THRESHOLDS[key]
    step = 1e-6
    if higher:
        assert [grade(marginal + step, key, True), grade(marginal - step, key, True), grade(poor - step, key, True)] == [
            "good", "marginal", "poor"]
    else:
        assert [grade(marginal - step, key, False), grade(marginal + step, key, False), grade(poor + step, key, False)] == [
            "good", "marginal", "poor"]


def test_every_quality_number_has_a_row(rng):
    quality = assess(Calibration(np.zeros(3), np.eye(3)), directions(rng, 500))
    rows = quality_rows(quality)
    assert [row[0] for row in rows] == [item.label for item in QUALITY_ITEMS]
    assert all(row[3].endswith(".") and len(row[3]) > 20 for row in rows)  # one sentence each
    # Every number of Quality.to_dict (bar the verdict, warnings and fixed cell count) is shown.
    shown = {item.key.split(".")[-1] for item in QUALITY_ITEMS}
    expected = set(quality.to_dict()) - {"verdict", "warnings", "coverage_cells", "sphere_fit"}
    expected |= set(quality.sphere.to_dict()) - {"n_samples"}
    assert expected <= shown
