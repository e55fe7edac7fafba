"""The calibration value with the motors' field: K (raw - b - d s), its source, its JSON
(schema version 2 only when it has the term) and its algebra (inverse, compose)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from rumbo.errors import FileFormatError, InputError
from rumbo.model import INTERFERENCE_SCHEMA_VERSION, SCHEMA_VERSION, Calibration

K = np.array([[2.0, 0.1, 0.0], [0.1, 1.8, 0.2], [0.0, 0.2, 2.2]])
B = np.array([10.0, -5.0, 2.0])
D = np.array([0.5, -0.25, 0.75])


def motors(d=D, source="current", k=K, b=B, **rest):
    return Calibration(b, k, interference=d, interference_source=source, **rest)


@pytest.fixture
def samples(rng):
    return rng.normal(size=(50, 3)) * 30.0, rng.uniform(0.0, 40.0, 50)


def test_apply_subtracts_the_field_at_each_source_value(samples):
    raw, current = samples
    expected = (raw - B - current[:, None] * D) @ K.T  # the model, written out
    np.testing.assert_allclose(motors().apply(raw, current), expected, rtol=1e-14)
    np.testing.assert_allclose(motors().compensate(raw, current), raw - current[:, None] * D)
    # At zero source it is the calibration without the term; a calibration without it ignores the source.
    np.testing.assert_allclose(motors().apply(raw, np.zeros(50)), motors().without_interference().apply(raw))
    np.testing.assert_array_equal(Calibration(B, K).apply(raw, current), Calibration(B, K).apply(raw))


def test_a_missing_or_bad_source_is_refused_clearly(samples):
    raw, current = samples
    with pytest.raises(InputError, match=r"the battery current \(A\); give the current of every sample"):
        motors().apply(raw)
    with pytest.raises(InputError, match=r"the throttle \(0 to 1\)"):
        motors(source="throttle").apply(raw)
    with pytest.raises(InputError, match="one value per sample"):
        motors().apply(raw, current[:-1])
    bad = current.copy()
    bad[4] = np.nan
    with pytest.raises(InputError, match=r"unknown \(NaN or infinite\) at 1 sample \(first at index 4\)"):
        motors().apply(raw, bad)


def test_the_term_and_its_source_go_together():
    with pytest.raises(InputError, match="go together"):
        Calibration(B, K, interference=D)
    with pytest.raises(InputError, match="go together"):
        Calibration(B, K, interference_source="current")
    with pytest.raises(InputError, match="'current' or 'throttle'"):
        Calibration(B, K, interference=D, interference_source="voltage")
    with pytest.raises(InputError, match="interference must be finite"):
        Calibration(B, K, interference=[np.nan, 0, 0], interference_source="current")


def test_inverse_returns_raw_samples_at_the_same_source(samples):
    raw, current = samples
    calibration = motors()
    np.testing.assert_allclose(calibration.inverse().apply(calibration.apply(raw, current), current), raw, atol=1e-10)


@pytest.mark.parametrize("inner_term, outer_term", [(True, False), (False, True), (True, True)])
def test_compose_adds_the_terms(samples, inner_term, outer_term):
    raw, current = samples
    inner = motors() if inner_term else Calibration(B, K)
    outer_k = np.diag([0.9, 1.1, 1.0])
    outer = (
        motors(d=[0.1, 0.2, -0.3], k=outer_k, b=[0.5, 0.0, -1.0])
        if outer_term
        else Calibration([0.5, 0.0, -1.0], outer_k)
    )
    composed = outer.compose(inner)
    assert composed.interference_source == "current"
    np.testing.assert_allclose(
        composed.apply(raw, current), outer.apply(inner.apply(raw, current), current), atol=1e-10
    )


def test_compose_refuses_two_sources():
    with pytest.raises(InputError, match="different sources"):
        motors(source="throttle").compose(motors())


def test_symmetric_keeps_the_term_and_allclose_compares_it():
    calibration = motors()
    assert np.array_equal(calibration.symmetric().interference, D)
    assert not calibration.allclose(calibration.without_interference())
    assert not calibration.allclose(motors(d=D * 1.01))
    assert not calibration.allclose(motors(source="throttle"))
    assert calibration.allclose(motors())


def test_json_version_2_carries_the_term_and_version_1_is_unchanged(tmp_path):
    document = motors().to_dict()
    assert document["schema_version"] == INTERFERENCE_SCHEMA_VERSION == 2
    assert document["interference"] == D.tolist() and document["interference_source"] == "current"
    assert "interference" in document["model"]
    assert Calibration.from_dict(document).allclose(motors())
    plain = Calibration(B, K).to_dict()
    assert plain["schema_version"] == SCHEMA_VERSION == 1 and "interference" not in plain
    path = tmp_path / "cal.json"
    motors(source="throttle").save(path)
    assert Calibration.load(path).allclose(motors(source="throttle"))


def test_a_version_2_file_without_the_term_is_refused():
    document = motors().to_dict()
    del document["interference"]
    with pytest.raises(FileFormatError, match="missing interference"):
        Calibration.from_dict(document)
    with pytest.raises(FileFormatError, match="reads versions 1 and 2"):
        Calibration.from_json(json.dumps({**document, "schema_version": 3}))
    with pytest.raises(FileFormatError, match="version 1 has no interference term"):
        Calibration.from_dict({**motors().to_dict(), "schema_version": 1})
