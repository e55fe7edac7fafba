"""The shared test vectors, checked against the Python reference (the C tests check the
same files through the generated header), and regenerating them must not change them."""

from __future__ import annotations

import importlib.util
import json
import math
import pathlib

import numpy as np
import pytest

from rumbo.assess.coverage import SphereCells
from rumbo.errors import DegenerateDataError, InputError, NotAnEllipsoidError
from rumbo.fit import EllipsoidCalibrator
from rumbo.model import Calibration
from rumbo.orientation.attitude import triad
from rumbo.orientation.heading import tilt_compensated

ROOT = pathlib.Path(__file__).resolve().parents[1]
VECTORS = ROOT / "vectors"


def _load_tool():
    spec = importlib.util.spec_from_file_location("make_vectors", ROOT / "tools" / "make_vectors.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _document(name: str) -> dict:
    return json.loads((VECTORS / name).read_text(encoding="utf-8"))


def _array(values) -> np.ndarray:
    """JSON inputs back to floats ("nan", "inf" strings included)."""
    return np.array(values, dtype=object).astype(float)


def _ids(document: dict) -> list[str]:
    return [f"{i}-{case.get('name', 'case')}" for i, case in enumerate(document["cases"])]


APPLY = _document("apply.json")
HEADING = _document("heading.json")
TRIAD = _document("triad.json")
COVERAGE = _document("coverage.json")
ONLINE = _document("online.json")

# Python's reason for each degenerate C status (the DegenerateDataError message names it).
_HEADING_REASONS = {
    "NonFiniteInput": "zero or non-finite",
    "ZeroVector": "zero or non-finite",
    "FieldParallelToGravity": "of gravity",
    "HeadingUndefined": "of vertical",
}


def test_regenerating_changes_nothing(tmp_path):
    tool = _load_tool()
    written = tool.write_vectors(tmp_path)
    assert {p.relative_to(tmp_path).as_posix() for p in written} == {
        *(f"vectors/{name}" for name in tool.VECTOR_FILES),
        tool.HEADER_PATH,
    }
    for path in written:
        committed = ROOT / path.relative_to(tmp_path)
        assert path.read_bytes() == committed.read_bytes(), f"{committed} is stale: run `make vectors` and commit"


def test_every_file_states_its_tolerance():
    for document in (APPLY, HEADING, TRIAD, COVERAGE, ONLINE):
        assert document["schema"] == 1
        assert document["tolerance"]["why"]
        assert document["cases"]


def test_vectors_cover_the_degenerate_cases():
    heading_results = {case["result"] for case in HEADING["cases"]}
    assert heading_results == {"Ok", *_HEADING_REASONS}
    names = " ".join(case["name"] for case in HEADING["cases"])
    for topic in ("pitch 90", "pitch -90", "parallel to gravity", "NaN", "zero", "0/360 wrap"):
        assert topic in names
    assert {case["result"] for case in ONLINE["cases"]} >= {
        "Ok",
        "NotEnoughSamples",
        "SamplesOnAPoint",
        "SamplesOnALine",
        "SamplesOnAPlane",
    }


@pytest.mark.parametrize("case", APPLY["cases"], ids=_ids(APPLY))
def test_apply_vector(case):
    offset = _array(case["hard_iron_offset"])
    matrix = _array(case["soft_iron_matrix"])
    raw = _array(case["raw"])
    if case["result"] == "Ok":
        calibrated = Calibration(offset, matrix).apply(raw)[0]
        expected = np.array(case["calibrated"])
        assert np.all(np.abs(calibrated - expected) <= APPLY["tolerance"]["relative"] * np.linalg.norm(expected))
    else:
        with pytest.raises(InputError):
            Calibration(offset, matrix).apply(raw)


@pytest.mark.parametrize("case", HEADING["cases"], ids=_ids(HEADING))
def test_heading_vector(case):
    a = _array(case["accelerometer"])
    m = _array(case["magnetometer"])
    if case["result"] == "Ok":
        heading = float(tilt_compensated(a, m, case["declination_deg"]))
        difference = abs(heading - case["heading_deg"]) % 360.0
        assert min(difference, 360.0 - difference) <= HEADING["tolerance"]["degrees"]
        assert 0.0 <= heading < 360.0
    else:
        with pytest.raises(DegenerateDataError, match=_HEADING_REASONS[case["result"]]):
            tilt_compensated(a, m, case["declination_deg"])


@pytest.mark.parametrize("case", TRIAD["cases"], ids=_ids(TRIAD))
def test_triad_vector(case):
    a = _array(case["accelerometer"])
    m = _array(case["magnetometer"])
    if case["result"] == "Ok":
        q = triad(a, m)
        expected = np.array(case["quaternion"])
        assert min(np.abs(q - expected).max(), np.abs(q + expected).max()) <= TRIAD["tolerance"]["absolute"]
    else:
        with pytest.raises(DegenerateDataError):
            triad(a, m)


def test_coverage_vectors():
    directions = _array([case["direction"] for case in COVERAGE["cases"]])
    cells = [case["cell"] for case in COVERAGE["cases"]]
    assert SphereCells(100).index(directions).tolist() == cells
    assert len(set(cells)) > 90  # the vectors visit nearly every cell


_DEGENERATE_ONLINE = {
    "NotEnoughSamples": InputError,
    "SamplesOnAPoint": DegenerateDataError,
    "SamplesOnALine": DegenerateDataError,
    "SamplesOnAPlane": DegenerateDataError,
    "NotAnEllipsoid": NotAnEllipsoidError,
}
_ONLINE_MESSAGES = {
    "NotAnEllipsoid": "hyperboloid",
    "NotEnoughSamples": "at least 10",
    "SamplesOnAPoint": "same vector",
    "SamplesOnALine": "line",
    "SamplesOnAPlane": "plane",
}


def _online_expected(case: dict, estimator: str) -> dict:
    """The vector's result, offset and matrix for ``estimator`` (Solve's or SolveLiGriffiths')."""
    return case if estimator == "als" else case["li_griffiths"]


@pytest.mark.parametrize("estimator", ["als", "li-griffiths"])
@pytest.mark.parametrize("case", ONLINE["cases"], ids=_ids(ONLINE))
def test_online_vector(case, estimator):
    samples = _array(case["samples"])
    finite = samples[np.all(np.isfinite(samples), axis=1)]
    expected = _online_expected(case, estimator)
    calibrator = EllipsoidCalibrator(estimator=estimator, field_strength=case["field_strength"])
    if expected["result"] != "Ok":
        with pytest.raises(_DEGENERATE_ONLINE[expected["result"]], match=_ONLINE_MESSAGES[expected["result"]]):
            calibrator.fit(finite)
        return
    calibration = calibrator.fit(finite).calibration_
    tolerance = ONLINE["tolerance"]
    offset_error = np.abs(calibration.hard_iron_offset - expected["hard_iron_offset"]).max()
    assert offset_error <= tolerance["offset_relative_to_field"] * case["field_magnitude"]
    matrix = np.array(expected["soft_iron_matrix"])
    assert np.abs(calibration.soft_iron_matrix - matrix).max() <= tolerance["matrix_relative"] * np.abs(matrix).max()
    directions = finite - _array(case["coverage_centre"])
    assert np.count_nonzero(SphereCells(100).occupancy(directions)) == case["coverage_cells"]
    if estimator == "als" or case["result"] != "Ok":  # the magnitude is that of the fit that succeeded
        assert math.isclose(
            case["field_magnitude"], np.linalg.norm(finite - calibration.hard_iron_offset, axis=1).mean(), rel_tol=1e-9
        )
