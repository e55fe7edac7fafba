"""The field in a reference orientation's world frame (rumbo.assess.world_field)."""

from __future__ import annotations

import json

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from rumbo.assess.world_field import world_field
from rumbo.cli import main
from rumbo.errors import InputError

FIELD_NED = np.array([18.0, 1.0, 44.0])  # Berlin-like: dip about 67.7°


def seen(turns: Rotation, offset=(0.0, 0.0, 0.0)):
    body = turns.inv().apply(FIELD_NED) + np.asarray(offset)
    return body, turns.as_quat()[:, [3, 0, 1, 2]]  # scipy is scalar-last


def test_an_exact_field_has_no_spread_and_its_own_dip():
    body, q = seen(Rotation.random(400, random_state=1))
    result = world_field(body, q)
    assert result.heading_spread_deg == pytest.approx(0.0, abs=1e-6)
    assert result.dip_spread_deg == pytest.approx(0.0, abs=1e-6)
    assert result.dip_deg == pytest.approx(np.degrees(np.arctan2(44.0, np.hypot(18.0, 1.0))), abs=1e-9)
    assert result.heading_deg == pytest.approx(np.degrees(np.arctan2(1.0, 18.0)), abs=1e-9)


def test_a_left_over_offset_scatters_heading_and_dip():
    # An offset of 10 % of the field in the body frame turns each sample by up to asin(0.1) = 5.7°.
    turns = Rotation.random(2000, random_state=2)
    body, q = seen(turns, offset=0.1 * np.linalg.norm(FIELD_NED) * np.array([1.0, 0.0, 0.0]))
    result = world_field(body, q)
    assert 1.0 < result.dip_spread_deg < 5.8
    assert 1.0 < result.heading_spread_deg < 5.8 / np.cos(np.radians(67.7)) * 1.5


def test_missing_reference_rows_are_left_out_and_the_scale_does_not_matter():
    body, q = seen(Rotation.random(100, random_state=3))
    q[::3] = np.nan
    a, b = world_field(body, q), world_field(1000.0 * body, q)
    assert a.n_samples == b.n_samples == 100 - 34
    assert np.allclose(list(a.to_dict().values()), list(b.to_dict().values()), atol=1e-6)


def test_bad_input_is_named():
    with pytest.raises(InputError, match="attitude has 3 rows, the field 2"):
        world_field(np.ones((2, 3)), np.tile([1.0, 0, 0, 0], (3, 1)))
    with pytest.raises(InputError, match="fewer than two samples"):
        world_field(np.ones((2, 3)), np.full((2, 4), np.nan))


def test_evaluate_prints_raw_beside_calibrated_on_a_broad_trial(shared_data, tmp_path, capsys):
    trial = str(shared_data("broad", "02_undisturbed_slow_rotation_B.hdf5"))
    assert main(["fit", trial, "-o", str(tmp_path / "cal.json"), "--quiet"]) == 0
    capsys.readouterr()
    assert main(["evaluate", trial, "--calibration", str(tmp_path / "cal.json"), "--json"]) == 0
    world = json.loads(capsys.readouterr().out)["world_field"]
    # BROAD's magnetometer is factory-calibrated: raw and calibrated within a degree, dip near Berlin's 69°.
    assert abs(world["raw"]["heading_spread_deg"] - world["calibrated"]["heading_spread_deg"]) < 1.0
    assert 66.0 < world["raw"]["dip_deg"] < 72.0
