"""The calibration model: the equation, inverse, composition, polar split, JSON."""

from __future__ import annotations

import json

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from scipy.spatial.transform import Rotation

from rumbo import Calibration
from rumbo.errors import FileFormatError, InputError
from rumbo.model import SCHEMA_VERSION


def random_calibration(rng: np.random.Generator) -> Calibration:
    rotation = Rotation.random(random_state=int(rng.integers(1 << 31))).as_matrix()
    stretch = np.diag(rng.uniform(0.5, 2.0, 3))
    return Calibration(
        rng.normal(0, 100, 3), rotation @ stretch @ rotation.T @ Rotation.random(random_state=1).as_matrix()
    )


def test_apply_is_the_written_equation(rng):
    cal = random_calibration(rng)
    raw = rng.normal(0, 300, (50, 3))
    expected = np.array([cal.soft_iron_matrix @ (m - cal.hard_iron_offset) for m in raw])
    np.testing.assert_allclose(cal.apply(raw), expected, rtol=1e-12)


def test_apply_accepts_lists_ints_float32_and_does_not_mutate(rng):
    cal = Calibration([1, 2, 3], np.eye(3) * 2)
    raw32 = np.array([[3, 4, 5]], dtype=np.float32)
    before = raw32.copy()
    np.testing.assert_allclose(cal.apply(raw32), [[4.0, 4.0, 4.0]])
    np.testing.assert_array_equal(raw32, before)
    np.testing.assert_allclose(cal.apply([3, 4, 5]), [[4.0, 4.0, 4.0]])


def test_parameters_are_read_only_copies():
    offset = np.array([1.0, 2.0, 3.0])
    cal = Calibration(offset, np.eye(3))
    offset[0] = 99.0
    assert cal.hard_iron_offset[0] == 1.0
    with pytest.raises(ValueError):
        cal.hard_iron_offset[0] = 5.0


@pytest.mark.parametrize(
    "kwargs, message",
    [
        (dict(hard_iron_offset=[0, 0], soft_iron_matrix=np.eye(3)), "hard_iron_offset"),
        (dict(hard_iron_offset=[0, 0, np.nan], soft_iron_matrix=np.eye(3)), "finite"),
        (dict(hard_iron_offset=[0, 0, 0], soft_iron_matrix=np.zeros((3, 3))), "singular"),
        (dict(hard_iron_offset=[0, 0, 0], soft_iron_matrix=np.eye(2)), "3×3"),
        (dict(hard_iron_offset=[0, 0, 0], soft_iron_matrix=np.eye(3), field_strength=-1), "field_strength"),
    ],
)
def test_invalid_parameters_raise_input_error(kwargs, message):
    with pytest.raises(InputError, match=message):
        Calibration(**kwargs)


def test_apply_rejects_nan_samples():
    with pytest.raises(InputError, match="NaN"):
        Calibration([0, 0, 0], np.eye(3)).apply([[1.0, np.nan, 0.0]])


finite = st.floats(-1e3, 1e3, allow_nan=False)


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), raw=arrays(np.float64, (7, 3), elements=finite))
def test_inverse_undoes_apply(seed, raw):
    cal = random_calibration(np.random.default_rng(seed))
    np.testing.assert_allclose(cal.inverse().apply(cal.apply(raw)), raw, atol=1e-9 * (1 + np.abs(raw).max()))


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), raw=arrays(np.float64, (5, 3), elements=finite))
def test_compose_equals_applying_in_sequence(seed, raw):
    rng = np.random.default_rng(seed)
    old, new = random_calibration(rng), random_calibration(rng)
    combined = new.compose(old)
    np.testing.assert_allclose(combined.apply(raw), new.apply(old.apply(raw)), rtol=1e-9, atol=1e-9)
    # the closed form
    np.testing.assert_allclose(combined.soft_iron_matrix, new.soft_iron_matrix @ old.soft_iron_matrix)
    np.testing.assert_allclose(
        combined.hard_iron_offset,
        old.hard_iron_offset + np.linalg.inv(old.soft_iron_matrix) @ new.hard_iron_offset,
    )


def test_polar_split_is_rotation_times_symmetric(rng):
    cal = random_calibration(rng)
    rotation, symmetric = cal.polar()
    np.testing.assert_allclose(rotation @ symmetric, cal.soft_iron_matrix, atol=1e-12)
    np.testing.assert_allclose(rotation.T @ rotation, np.eye(3), atol=1e-12)
    np.testing.assert_allclose(symmetric, symmetric.T, atol=1e-12)
    assert np.all(np.linalg.eigvalsh(symmetric) > 0)


def test_rotation_angle_matches_scipy():
    angle = 7.5
    rotation = Rotation.from_rotvec(np.radians(angle) * np.array([1.0, 2.0, -0.5]) / np.linalg.norm([1.0, 2.0, -0.5]))
    k = rotation.as_matrix() @ np.diag([1.1, 0.9, 1.0])
    cal = Calibration(np.zeros(3), k)
    assert cal.rotation_deg == pytest.approx(angle, abs=1e-9)
    assert Calibration(np.zeros(3), np.diag([1.0, 2.0, 3.0])).rotation_deg == pytest.approx(0.0, abs=1e-7)
    assert not cal.is_reflection
    assert Calibration(np.zeros(3), np.diag([1.0, 1.0, -1.0])).is_reflection


def test_json_round_trip(tmp_path, rng):
    cal = Calibration(rng.normal(size=3), np.eye(3) + 0.01 * rng.normal(size=(3, 3)), 23.1, "uT", "counts", "test")
    path = tmp_path / "cal.json"
    cal.save(path, quality={"verdict": "good"})
    document = json.loads(path.read_text())
    assert document["schema_version"] == SCHEMA_VERSION and document["quality"]["verdict"] == "good"
    loaded = Calibration.load(path)
    assert loaded.allclose(cal, rtol=0, atol=0)
    assert (loaded.units, loaded.raw_units, loaded.method) == ("uT", "counts", "test")


@pytest.mark.parametrize(
    "text, message",
    [
        ("{not json", "not valid JSON"),
        ('{"schema": "other"}', "not a rumbo calibration"),
        ('{"schema": "rumbo.calibration", "schema_version": 99}', "schema_version 99"),
        ('{"schema": "rumbo.calibration", "schema_version": 1}', "missing hard_iron_offset"),
        ("[1, 2]", "JSON object"),
    ],
)
def test_bad_calibration_files_raise_file_format_error(text, message):
    with pytest.raises(FileFormatError, match=message):
        Calibration.from_json(text)
