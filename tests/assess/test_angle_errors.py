"""Angle error statistics: the seed's tables 1.3 and 1.4, closed forms, wrapping."""

from __future__ import annotations

import csv

import numpy as np
import pytest
from conftest import shared_data_dir
from hypothesis import given, settings
from hypothesis import strategies as st

from rumbo.assess.angle_errors import angle_error_stats, angle_errors
from rumbo.conventions import wrap180
from rumbo.errors import InputError

TABLES = shared_data_dir().parent / "reference" / "seed_angle_tables.csv"


def seed_table(table: str, angle: str):
    if not TABLES.exists():
        pytest.skip(f"seed reference tables not found at {TABLES} (only present in the development setup)")
    with TABLES.open() as handle:
        rows = [row for row in csv.DictReader(handle) if row["table"] == table]
    return [float(r[f"{angle}_ref_deg"]) for r in rows], [float(r[f"{angle}_meas_deg"]) for r in rows]


# The seed prints two decimals: a reproduction must agree to half a unit of the last digit.
@pytest.mark.parametrize(
    "table, mean, std",
    [("1.4", -7.10, 3.28), ("1.3", -4.61, 3.83)],  # 1.3's text says μ = −61°: a typo, its table gives −4.61°
)
def test_seed_heading_statistics_reproduce(table, mean, std):
    stats = angle_error_stats(*seed_table(table, "heading"))
    assert stats.n == 18
    assert stats.mean_deg == pytest.approx(mean, abs=0.005)
    assert stats.std_deg == pytest.approx(std, abs=0.005)


def test_seed_roll_needs_wrapping():
    # roll 180° measured as −179.33°: a +0.67° error, not −359.33°
    stats = angle_error_stats(*seed_table("1.3", "roll"))
    assert stats.max_abs_deg < 5


def test_closed_form_values():
    stats = angle_error_stats([10, 20, 30, 40], [11, 23, 29, 41])  # errors 1, 3, -1, 1
    assert stats.mean_deg == pytest.approx(1.0)
    assert stats.std_deg == pytest.approx(np.sqrt(8 / 3))  # Σ(e − 1)² = 0 + 4 + 4 + 0, over n − 1
    assert stats.rms_deg == pytest.approx(np.sqrt(12 / 4))
    assert stats.max_abs_deg == pytest.approx(3.0)
    removed = angle_error_stats([10, 20, 30, 40], [11, 23, 29, 41], remove_bias=True)
    assert removed.mean_deg == pytest.approx(1.0) and removed.std_deg == pytest.approx(stats.std_deg)
    assert removed.rms_deg == pytest.approx(np.sqrt(8 / 4)) and removed.max_abs_deg == pytest.approx(2.0)
    assert removed.bias_removed and not stats.bias_removed


def test_wrap_range_is_half_open():
    assert wrap180([180.0, -180.0, 540.0, -540.0]).tolist() == [180.0, 180.0, 180.0, 180.0]
    assert angle_errors([350.0], [10.0]).tolist() == pytest.approx([20.0])


def test_nan_pairs_are_counted_not_used():
    stats = angle_error_stats([0.0, 10.0, np.nan], [1.0, np.nan, 5.0])
    assert stats.n == 1 and stats.n_undefined == 2 and np.isnan(stats.std_deg)


def test_bad_input():
    with pytest.raises(InputError, match="same length"):
        angle_error_stats([1, 2], [1])
    with pytest.raises(InputError, match="no pair"):
        angle_error_stats([np.nan], [1.0])
    with pytest.raises(InputError, match="infinite"):
        angle_error_stats([np.inf], [1.0])
    with pytest.raises(InputError, match="degrees"):
        angle_error_stats(["north"], [1.0])


@settings(max_examples=50, deadline=None)
@given(st.lists(st.floats(-179, 179), min_size=2, max_size=20), st.integers(-3, 3))
def test_whole_turns_do_not_change_errors(errors, turns):
    reference = np.linspace(0, 300, len(errors))
    base = angle_error_stats(reference, reference + np.array(errors))
    shifted = angle_error_stats(reference + 360 * turns, reference + np.array(errors) - 360 * turns)
    assert shifted.mean_deg == pytest.approx(base.mean_deg, abs=1e-9)
    assert shifted.std_deg == pytest.approx(base.std_deg, abs=1e-9)
