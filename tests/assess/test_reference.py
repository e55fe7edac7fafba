"""A calibration against known orientations: per-pose field errors and heading errors."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from rumbo import Calibration
from rumbo.assess.reference import VERTICAL_NOSE_DEG, analyse_reference
from rumbo.errors import InputError
from rumbo.io import SensorLog
from rumbo.sim import MONTEVIDEO_2012_FIELD_NED_UT

from support.report_helpers import as_log, seed_runs

FIELD = np.array(MONTEVIDEO_2012_FIELD_NED_UT) / np.linalg.norm(MONTEVIDEO_2012_FIELD_NED_UT)
DECLINATION = float(np.degrees(np.arctan2(FIELD[1], FIELD[0])))


@pytest.fixture(scope="module")
def exact():
    """Noise-free table run and its true calibration."""
    _, table = seed_runs(noise=False)
    return as_log(table, "table.csv"), table.truth


def test_true_calibration_has_no_field_error(exact):
    log, truth = exact
    result = analyse_reference(log, truth)
    assert result.pose_labels == tuple(str(i) for i in range(1, 19))
    # Noise-free: only rounding error remains (1e-6 degrees is far above float64 rounding).
    np.testing.assert_allclose(result.pose_direction_error_deg, 0.0, atol=1e-6)
    np.testing.assert_allclose(result.pose_magnitude_error_percent, 0.0, atol=1e-9)
    assert result.field_inclination_deg == pytest.approx(np.degrees(np.arcsin(FIELD[2])), abs=1e-9)
    assert result.field_declination_deg == pytest.approx(DECLINATION, abs=1e-9)


def test_a_scale_error_is_a_magnitude_error_in_every_pose(exact):
    log, truth = exact
    scaled = Calibration(truth.hard_iron_offset, 1.02 * truth.soft_iron_matrix)
    result = analyse_reference(log, scaled)
    np.testing.assert_allclose(result.pose_magnitude_error_percent, 2.0, rtol=1e-9)
    np.testing.assert_allclose(result.pose_direction_error_deg, 0.0, atol=1e-6)


def test_an_offset_error_shows_in_the_poses(exact):
    log, truth = exact
    # 10 counts of offset left in x adds e = K (10, 0, 0) to every calibrated sample (|e|
    # about 5 % of the field). Each sample turns by at most asin|e|, and the world field
    # estimated from them (their mean rotated to NED) by at most as much again.
    offset = np.array([10.0, 0.0, 0.0])
    shifted = Calibration(truth.hard_iron_offset + offset, truth.soft_iron_matrix)
    result = analyse_reference(log, shifted)
    bound = 2.0 * np.degrees(np.arcsin(np.linalg.norm(truth.soft_iron_matrix @ offset)))
    assert 1.0 < result.pose_direction_error_deg.max() < bound


def test_heading_against_the_reference(exact):
    log, truth = exact
    result = analyse_reference(log, truth, declination_deg=DECLINATION)
    # Poses 1-6 stand on the tail (pitch -90°): no heading, left out.
    assert len(result.measured_heading_deg) == 12 * 10
    assert f"within {VERTICAL_NOSE_DEG:g}° of vertical left out" in result.heading_note
    error = np.mod(result.measured_heading_deg - result.reference_heading_deg + 180.0, 360.0) - 180.0
    np.testing.assert_allclose(error, 0.0, atol=1e-6)
    np.testing.assert_allclose(np.sort(np.unique(np.round(result.tilt_deg, 4))), [90.0, 180.0])


def test_heading_needs_an_accelerometer(exact):
    log, truth = exact
    result = analyse_reference(dataclasses.replace(log, accelerometer=None), truth)
    assert result.measured_heading_deg is None
    assert "no accelerometer" in result.heading_note


def test_a_continuous_run_has_no_poses():
    sweep, _ = seed_runs(sweep_samples=300)
    result = analyse_reference(as_log(sweep, "sweep.csv"), sweep.truth)
    assert result.pose_labels is None and result.pose_direction_error_deg is None


def test_missing_attitude_columns_are_named(exact):
    log, truth = exact
    partial = SensorLog(log.magnetometer, extra={"yaw_deg": log.extra["yaw_deg"]}, source="poses.csv")
    with pytest.raises(InputError, match="poses.csv has no pitch_deg, roll_deg columns"):
        analyse_reference(partial, truth)
