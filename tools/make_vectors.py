"""Write the cross-language test vectors: ``vectors/*.json`` and ``c/tests/RumboTestVectors.h``.

Python (float64) is the reference and the C library (float) the port; both test suites
check every vector under the tolerance recorded in its file, and a test fails if running
this script changes the committed files. Inputs are rounded to float32 first so that both
languages see exactly the same numbers; expected values are written with 10 significant
digits (far finer than every tolerance, and immune to last-bit differences between BLAS
builds, so regeneration is reproducible across machines).

Usage: ``python tools/make_vectors.py [--output-dir DIR]`` (default: the repository root).
"""

from __future__ import annotations

import argparse
import json
import math
import pathlib
import warnings
from typing import Any

import numpy as np
from scipy.spatial.transform import Rotation

from rumbo.assess.coverage import SphereCells
from rumbo.data import __file__ as _data_init
from rumbo.errors import DegenerateDataError, InputError, NotAnEllipsoidError
from rumbo.fit import EllipsoidCalibrator
from rumbo.model import Calibration
from rumbo.orientation.attitude import triad
from rumbo.orientation.heading import tilt_compensated
from rumbo.sim import MONTEVIDEO_2012_FIELD_NED_UT, Magnetometer, simulate_recording

__all__ = ["build_vectors", "write_vectors", "main", "VECTOR_FILES", "HEADER_PATH", "SCHEMA_VERSION"]

SCHEMA_VERSION = 1
VECTOR_FILES = ("apply.json", "heading.json", "triad.json", "coverage.json", "online.json")
HEADER_PATH = "c/tests/RumboTestVectors.h"
_ROOT = pathlib.Path(__file__).resolve().parents[1]
_DIGITS = 10

# Field of the heading/TRIAD cases, NED, µT: Montevideo-like (inclination about -37°).
_FIELD_NED = np.array([17.0, -2.9, -13.2])


def _f32(values: Any) -> np.ndarray:
    """Round to float32 and back: the inputs both languages share."""
    return np.asarray(values, dtype=np.float32).astype(np.float64)


def _number(value: float) -> float | None:
    value = float(value)
    if math.isnan(value):
        return None
    if math.isinf(value):
        return value
    return float(f"{value:.{_DIGITS}g}")


def _input(values: Any) -> Any:
    """Float32-exact inputs; non-finite values as the strings "nan", "inf", "-inf" (JSON has none)."""
    array = np.asarray(values, dtype=np.float64)
    if array.ndim == 0:
        value = float(array)
        return str(value) if not math.isfinite(value) else float(np.float32(value))
    return [_input(v) for v in array]


def _output(values: Any) -> Any:
    array = np.asarray(values, dtype=np.float64)
    if array.ndim == 0:
        return _number(float(array))
    return [_output(v) for v in array]


# --------------------------------------------------------------------------- apply
def _apply_vectors(rng: np.random.Generator) -> dict:
    cases = []
    calibrations = []
    for scale in (1.0, 40.0, 3000.0):
        offset = _f32(rng.normal(0.0, 3.0 * scale, 3))
        rotation = Rotation.random(random_state=rng).as_matrix()
        matrix = _f32(rotation @ np.diag(rng.uniform(0.7, 1.4, 3)) @ rotation.T / scale)
        calibrations.append((offset, matrix))
    for index, (offset, matrix) in enumerate(calibrations):
        calibration = Calibration(hard_iron_offset=offset, soft_iron_matrix=matrix)
        scale = 1.0 / float(np.abs(matrix).max())
        raw = _f32(offset + rng.normal(0.0, scale, (4, 3)))
        for row, value in zip(raw, calibration.apply(raw)):
            cases.append(
                {
                    "name": f"calibration {index}",
                    "hard_iron_offset": _input(offset),
                    "soft_iron_matrix": _input(matrix),
                    "raw": _input(row),
                    "result": "Ok",
                    "calibrated": _output(value),
                }
            )
    offset, matrix = calibrations[1]
    cases.append(
        {
            "name": "NaN raw sample",
            "hard_iron_offset": _input(offset),
            "soft_iron_matrix": _input(matrix),
            "raw": ["nan", 1.0, 2.0],
            "result": "NonFiniteInput",
            "calibrated": None,
        }
    )
    cases.append(
        {
            "name": "infinite raw sample",
            "hard_iron_offset": _input(offset),
            "soft_iron_matrix": _input(matrix),
            "raw": [1.0, "inf", 2.0],
            "result": "NonFiniteInput",
            "calibrated": None,
        }
    )
    bad = matrix.copy()
    bad[1, 1] = np.nan
    cases.append(
        {
            "name": "NaN in the soft iron matrix",
            "hard_iron_offset": _input(offset),
            "soft_iron_matrix": _input(bad),
            "raw": [1.0, 2.0, 3.0],
            "result": "NonFiniteInput",
            "calibrated": None,
        }
    )
    return {
        "description": "Calibration.apply: calibrated = K (raw - b) for one sample",
        "tolerance": {
            "relative": 1e-5,
            "why": "the issue's bound: |C - Python| <= 1e-5 |Python| (float32 rounding of raw - b and of the "
            "9 products is a few 1e-7 of the inputs' size)",
        },
        "cases": cases,
    }


# --------------------------------------------------------------------------- heading and TRIAD
def _body_vectors(yaw: float, pitch: float, roll: float, field: np.ndarray = _FIELD_NED) -> tuple:
    attitude = Rotation.from_euler("ZYX", [yaw, pitch, roll], degrees=True)  # body→NED
    accelerometer = attitude.inv().apply([0.0, 0.0, -9.80665])
    magnetometer = attitude.inv().apply(field)
    return _f32(accelerometer), _f32(magnetometer)


def _attitude_cases(rng: np.random.Generator) -> list[dict]:
    """(name, accelerometer, magnetometer, declination, designed result)."""
    cases = []
    for yaw, pitch, roll in zip(rng.uniform(0, 360, 24), rng.uniform(-80, 80, 24), rng.uniform(-170, 170, 24)):
        a, m = _body_vectors(yaw, pitch, roll)
        cases.append(("random attitude", a, m, float(np.float32(rng.uniform(-20, 20))), "Ok"))
    for yaw in (0.0, 90.0, 180.0, 270.0):
        a, m = _body_vectors(yaw, 0.0, 0.0)
        cases.append((f"level, yaw {yaw:g}", a, m, 0.0, "Ok"))
    no_east = np.array([17.0, 0.0, -13.2])  # magnetic north = true north: the yaw is the heading
    for yaw in (359.9995, 0.0004):
        a, m = _body_vectors(yaw, 3.0, -2.0, no_east)
        cases.append((f"0/360 wrap, yaw {yaw:.4f}", a, m, 0.0, "Ok"))
    a, m = _body_vectors(5.0, 0.0, 0.0, no_east)
    cases.append(("0/360 wrap, 5 deg plus declination -5 deg", a, m, -5.0, "Ok"))
    cases.append(("0/360 wrap, 5 deg plus declination -5.0004 deg", a, m, float(np.float32(-5.0004)), "Ok"))
    a, m = _body_vectors(30.0, 84.0, 10.0)
    cases.append(("pitch 84 deg (inside the 85 deg limit)", a, m, 0.0, "Ok"))
    for pitch in (90.0, -90.0, 87.0):
        a, m = _body_vectors(40.0, pitch, 0.0)
        cases.append((f"pitch {pitch:g} deg", a, m, 0.0, "HeadingUndefined"))
    level_a = _f32([0.0, 0.0, -9.80665])
    cases.append(("field parallel to gravity", level_a, _f32([0.0, 0.0, 40.0]), 0.0, "FieldParallelToGravity"))
    tilt = math.radians(0.5)
    cases.append(
        (
            "field 0.5 deg from gravity",
            level_a,
            _f32([40.0 * math.sin(tilt), 0.0, 40.0 * math.cos(tilt)]),
            0.0,
            "FieldParallelToGravity",
        )
    )
    tilt = math.radians(2.0)
    cases.append(
        ("field 2 deg from gravity", level_a, _f32([40.0 * math.sin(tilt), 0.0, 40.0 * math.cos(tilt)]), 0.0, "Ok")
    )
    a, m = _body_vectors(10.0, 5.0, 5.0)
    cases.append(("zero accelerometer", _f32([0.0, 0.0, 0.0]), m, 0.0, "ZeroVector"))
    cases.append(("zero magnetometer", a, _f32([0.0, 0.0, 0.0]), 0.0, "ZeroVector"))
    cases.append(("NaN accelerometer", _f32([np.nan, 0.0, -9.8]), m, 0.0, "NonFiniteInput"))
    cases.append(("NaN magnetometer", a, _f32([1.0, np.nan, 2.0]), 0.0, "NonFiniteInput"))
    cases.append(("infinite magnetometer", a, _f32([1.0, np.inf, 2.0]), 0.0, "NonFiniteInput"))
    return cases


def _vectorised(function: Any, *args: Any, **kwargs: Any) -> np.ndarray:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return function(*args, **kwargs)


def _heading_vectors(rng: np.random.Generator) -> dict:
    cases = []
    for name, a, m, declination, result in _attitude_cases(rng):
        heading = float(_vectorised(tilt_compensated, a[None], m[None], declination)[0])
        if (result == "Ok") != np.isfinite(heading):
            raise AssertionError(f"heading case {name!r}: designed {result} but Python gives {heading}")
        cases.append(
            {
                "name": name,
                "accelerometer": _input(a),
                "magnetometer": _input(m),
                "declination_deg": declination,
                "result": result,
                "heading_deg": _output(heading) if result == "Ok" else None,
            }
        )
    return {
        "description": "rumbo.orientation.heading.tilt_compensated(accelerometer, magnetometer, declination_deg) for one "
        "sample; C: RumboHeadingTiltCompensated (frame NED) then RumboHeadingTrue",
        "tolerance": {
            "degrees": 1e-3,
            "why": "the issue's bound; compared on the circle (0 and 360 are the same heading). float32 "
            "rounding of the unit vectors gives about 1e-5 deg",
        },
        "cases": cases,
    }


def _triad_vectors(rng: np.random.Generator) -> dict:
    cases = []
    for name, a, m, _, result in _attitude_cases(rng):
        if result == "HeadingUndefined":
            result = "Ok"  # TRIAD is defined at pitch ±90°
        quaternion = _vectorised(triad, a[None], m[None])[0]
        if (result == "Ok") != bool(np.all(np.isfinite(quaternion))):
            raise AssertionError(f"TRIAD case {name!r}: designed {result} but Python gives {quaternion}")
        cases.append(
            {
                "name": name,
                "accelerometer": _input(a),
                "magnetometer": _input(m),
                "result": result,
                "quaternion": _output(quaternion) if result == "Ok" else None,
            }
        )
    return {
        "description": "rumbo.orientation.attitude.triad(accelerometer, magnetometer): body→NED quaternion (w, x, y, z), w >= 0",
        "tolerance": {
            "absolute": 2e-5,
            "why": "per component, q and -q equal; float32 rounding of the unit vectors and of Shepperd's "
            "square root gives a few 1e-7, amplified near w = 0 where the sign choice flips",
        },
        "cases": cases,
    }


# --------------------------------------------------------------------------- coverage cells
def _coverage_vectors(rng: np.random.Generator) -> dict:
    cells = SphereCells(100)
    starts = np.concatenate([[0], np.cumsum(cells.counts)[:-1]])
    directions = _f32(rng.normal(size=(400, 3)) * rng.uniform(0.01, 1000.0, (400, 1)))
    unit = directions / np.linalg.norm(directions, axis=1, keepdims=True)
    margin = 1e-4  # keep clear of cell edges: float32 and float64 may disagree within ~1e-7 of one
    z_clear = np.min(np.abs(unit[:, 2:3] - cells.boundaries[None, 1:-1]), axis=1) > margin
    index = cells.index(directions)
    zone = np.searchsorted(starts, index, side="right") - 1
    counts = np.asarray(cells.counts)[zone]
    longitude = np.mod(np.arctan2(directions[:, 1], directions[:, 0]), 2 * np.pi) / (2 * np.pi) * counts
    lon_clear = (counts == 1) | (np.abs(longitude - np.round(longitude)) * 2 * np.pi / counts > margin)
    keep = z_clear & lon_clear
    poles = _f32([[0.0, 0.0, 3.0], [0.0, 0.0, -0.2], [1.0, 0.0, 0.0], [0.0, -2.0, 0.0]])
    chosen = np.vstack([poles, directions[keep]])
    return {
        "description": "rumbo.assess.coverage.SphereCells(100).index(direction): the equal-area cell of a direction",
        "tolerance": {"cells": 0, "why": "exact: the directions are more than 1e-4 from every cell edge"},
        "cases": [{"direction": _input(d), "cell": int(c)} for d, c in zip(chosen, cells.index(chosen))],
    }


# --------------------------------------------------------------------------- online calibrator
_RESULTS = {
    "too few samples": "NotEnoughSamples",
    "point": "SamplesOnAPoint",
    "line": "SamplesOnALine",
    "plane": "SamplesOnAPlane",
}
# The C library's Solve and SolveLiGriffiths, and the Python estimator each one ports.
_ESTIMATORS = {"als": "adjusted least squares", "li-griffiths": "Li-Griffiths"}


def _online_fit(samples: np.ndarray, field_strength: float, estimator: str) -> tuple[str, Calibration | None]:
    """(result, calibration) of EllipsoidCalibrator with this estimator, the result as the C status."""
    try:
        fit = EllipsoidCalibrator(estimator=estimator, field_strength=field_strength).fit(samples)
    except NotAnEllipsoidError:
        return "NotAnEllipsoid", None
    except DegenerateDataError as error:
        text = str(error)
        return next(code for key, code in _RESULTS.items() if key in text.replace("same vector", "point")), None
    except InputError:
        return "NotEnoughSamples", None
    return "Ok", fit.calibration_


def _stream(
    name: str,
    samples: np.ndarray,
    field_strength: float,
    *,
    designed: str = "Ok",
    designed_li_griffiths: str | None = None,
    coverage_centre: Any = (0.0, 0.0, 0.0),
) -> dict:
    """One online vector: the adjusted least squares fit (Solve) and Li-Griffiths' (SolveLiGriffiths)."""
    samples = _f32(samples)
    finite = np.all(np.isfinite(samples), axis=1)
    case: dict[str, Any] = {
        "name": name,
        "field_strength": field_strength,
        "coverage_centre": _input(coverage_centre),
        "samples": _input(samples),
    }
    designs = {"als": designed, "li-griffiths": designed_li_griffiths or designed}
    fits = {estimator: _online_fit(samples[finite], field_strength, estimator) for estimator in _ESTIMATORS}
    for estimator, (result, _) in fits.items():
        if result != designs[estimator]:
            raise AssertionError(
                f"online case {name!r}: designed {designs[estimator]} but Python's {estimator} gives {result}"
            )
    case["result"] = fits["als"][0]
    fitted = fits["als"][1] or fits["li-griffiths"][1]
    if fits["als"][0] == "Ok":
        case["hard_iron_offset"] = _output(fits["als"][1].hard_iron_offset)
        case["soft_iron_matrix"] = _output(fits["als"][1].soft_iron_matrix)
    if fitted is not None:
        direction = samples[finite] - np.asarray(coverage_centre)
        case["field_magnitude"] = _output(np.mean(np.linalg.norm(samples[finite] - fitted.hard_iron_offset, axis=1)))
        case["coverage_cells"] = int(np.count_nonzero(SphereCells(100).occupancy(direction)))
    result, calibration = fits["li-griffiths"]
    case["li_griffiths"] = {"result": result}
    if calibration is not None:
        case["li_griffiths"]["hard_iron_offset"] = _output(calibration.hard_iron_offset)
        case["li_griffiths"]["soft_iron_matrix"] = _output(calibration.soft_iron_matrix)
    return case


def _noisy_sensor(noise_share: float) -> Magnetometer:
    """The tumble's sensor with white noise of ``noise_share`` of Montevideo's field (23.06 µT)."""
    return Magnetometer(
        hard_iron=[12.0, -30.0, 7.5],
        scale=[1.1, 0.95, 1.02],
        nonorthogonality_deg=[2.0, -1.0, 1.5],
        noise=noise_share * float(np.linalg.norm(MONTEVIDEO_2012_FIELD_NED_UT)),
    )


def _online_vectors(rng: np.random.Generator) -> dict:
    recording = np.genfromtxt(pathlib.Path(_data_init).with_name("montevideo_sweep.csv"), delimiter=",", names=True)
    sweep = np.column_stack([recording["mx"], recording["my"], recording["mz"]])
    streams = [
        _stream(
            "montevideo_sweep.csv (bundled recording, raw counts)", sweep, 1.0, coverage_centre=[180.0, -120.0, -60.0]
        ),
    ]
    sensor = Magnetometer(
        hard_iron=[12.0, -30.0, 7.5], scale=[1.1, 0.95, 1.02], nonorthogonality_deg=[2.0, -1.0, 1.5], noise=0.3
    )
    tumble = simulate_recording(sensor, n=1500, attitude="tumble", seed=11).magnetometer
    streams.append(_stream("simulated hand tumble, µT", tumble, 23.0, coverage_centre=[12.0, -30.0, 7.5]))
    far = Magnetometer(hard_iron=[2500.0, -1800.0, 900.0], scale=[1.0, 1.2, 0.8], noise=0.2)
    streams.append(
        _stream("simulated, offset 100x the field", simulate_recording(far, n=1200, seed=12).magnetometer, 1.0)
    )
    # A vehicle's sweep (tilts within ±30°, every heading) at three noise levels, and a rover's (±10°):
    # the noise biases Li-Griffiths' fit by percents of the field there, adjusted least squares not.
    for noise_share, seed in ((0.01, 21), (0.02, 22), (0.03, 23)):
        vehicle = simulate_recording(
            _noisy_sensor(noise_share), n=1000, attitude="vehicle", max_tilt_deg=30.0, seed=seed
        )
        streams.append(
            _stream(
                f"vehicle tilting ±30°, noise {100 * noise_share:g} % of the field",
                vehicle.magnetometer,
                23.0,
                coverage_centre=[12.0, -30.0, 7.5],
            )
        )
    rover = simulate_recording(_noisy_sensor(0.01), n=1000, attitude="vehicle", max_tilt_deg=10.0, seed=24)
    streams.append(_stream("rover tilting ±10°, noise 1 % of the field", rover.magnetometer, 23.0))
    # Too few samples on too narrow a band for their noise: the adjusted fit is a hyperboloid
    # (its shape's eigenvalues -4 : 1), which Solve refuses; Li-Griffiths forces an ellipsoid.
    narrow = simulate_recording(_noisy_sensor(0.03), n=300, attitude="vehicle", max_tilt_deg=10.0, seed=12)
    streams.append(
        _stream(
            "not an ellipsoid: rover ±10°, 300 samples, noise 3 % of the field",
            narrow.magnetometer,
            1.0,
            designed="NotAnEllipsoid",
            designed_li_griffiths="Ok",
        )
    )
    with_nan = simulate_recording(sensor, n=300, seed=13).magnetometer
    with_nan[[5, 77, 150]] = np.nan
    with_nan[200, 1] = np.inf
    streams.append(
        _stream("simulated with NaN and infinite samples (skipped)", with_nan, 1.0, coverage_centre=[12.0, -30.0, 7.5])
    )
    streams.append(_stream("too few samples", tumble[:9], 1.0, designed="NotEnoughSamples"))
    streams.append(_stream("point", np.tile([10.0, -4.0, 3.0], (50, 1)), 1.0, designed="SamplesOnAPoint"))
    line = np.outer(np.linspace(-1.0, 1.0, 60), [3.0, 1.0, -2.0]) + [5.0, 5.0, 5.0]
    streams.append(_stream("line", line, 1.0, designed="SamplesOnALine"))
    yaw_only = Rotation.from_euler("z", np.linspace(0.0, 360.0, 200, endpoint=False)[:, None], degrees=True)
    plane = simulate_recording(sensor, attitude=yaw_only, seed=14).magnetometer
    streams.append(_stream("plane (turned about one axis only)", plane, 1.0, designed="SamplesOnAPlane"))
    return {
        "description": "RumboOnlineCalibrator fed the samples in order (non-finite ones are rejected), then "
        "Solve(field_strength) == rumbo.EllipsoidCalibrator(field_strength=...).fit(finite samples) (adjusted "
        "least squares, symmetric K) and SolveLiGriffiths(field_strength) == the same with "
        "estimator='li-griffiths' (li_griffiths); coverage cells of samples - coverage_centre",
        "tolerance": {
            "offset_relative_to_field": 1e-4,
            "matrix_relative": 1e-4,
            "coverage_cells": 1,
            "why": "float32: the C library sums the 35 moments in float (unit roundoff 6e-8; two-level sums, "
            "about 1e-7 relative for these sample counts) and solves in float; the fit amplifies that rounding by "
            "its conditioning, most on narrow bands (the rover's ±10°) and in the adjusted fit's correction, a "
            "difference of terms the noise's relative size apart. Measured, C against this file: below 2e-5 of "
            "the field (tests and targets report the largest error as a fraction of the tolerance); a float32 "
            "emulation of the adjusted fit moves the offset by at most 0.014 of its standard error below "
            "30 000 samples. The bound stays at least 30 times below the difference between the two fits "
            "on the vehicle and rover cases (tests/test_vectors.py checks it), so passing means C runs adjusted "
            "least squares. The offset is compared relative to the field magnitude (mean |raw - b|), K relative "
            "to max|K|. A sample within float32 rounding of a cell edge may fall on either side: one cell of slack",
        },
        "cases": streams,
    }


# --------------------------------------------------------------------------- writing
def build_vectors() -> dict[str, dict]:
    """All vector documents, keyed by file name (deterministic: fixed seeds)."""
    builders = {
        "apply.json": (_apply_vectors, 801),
        "heading.json": (_heading_vectors, 802),
        "triad.json": (_triad_vectors, 802),
        "coverage.json": (_coverage_vectors, 804),
        "online.json": (_online_vectors, 805),
    }
    documents = {}
    for name, (builder, seed) in builders.items():
        document = {
            "schema": SCHEMA_VERSION,
            "generator": "tools/make_vectors.py",
            **builder(np.random.default_rng(seed)),
        }
        documents[name] = document
    return documents


def _json_text(document: dict) -> str:
    return json.dumps(document, indent=1, ensure_ascii=False, allow_nan=False) + "\n"


def _c_float(value: float | str | None) -> str:
    if value is None or value == "nan":
        return "NAN"
    if value in ("inf", "-inf"):
        return "INFINITY" if value == "inf" else "-INFINITY"
    text = f"{value:.9g}"
    if "e" not in text and "." not in text and "n" not in text:
        text += ".0"
    return text + "f"


def _c_array(values: Any) -> str:
    if isinstance(values, list):
        return "{" + ", ".join(_c_array(v) for v in values) + "}"
    return _c_float(values)


def _zeros(shape: tuple[int, ...]) -> Any:
    return [0.0] * shape[0] if len(shape) == 1 else [_zeros(shape[1:]) for _ in range(shape[0])]


def _header_text(documents: dict[str, dict]) -> str:
    lines = [
        "/**",
        " * @file RumboTestVectors.h",
        " * @brief GENERATED by tools/make_vectors.py from the files in vectors/; do not edit.",
        " */",
        "",
        "#ifndef RUMBO_TEST_VECTORS_H",
        "#define RUMBO_TEST_VECTORS_H",
        "",
        "//------------------------------------------------------------------------------",
        "// Includes",
        "",
        '#include "../Rumbo/Rumbo.h"',
        "#include <math.h>",
        "",
        "//------------------------------------------------------------------------------",
        "// Definitions",
        "",
    ]
    apply = documents["apply.json"]
    lines += [
        f"#define APPLY_RELATIVE_TOLERANCE ({_c_float(apply['tolerance']['relative'])})",
        "typedef struct { const char *name; float hardIronOffset[3]; float softIronMatrix[3][3]; float raw[3]; "
        "RumboResult result; float calibrated[3]; } ApplyVector;",
        "static const ApplyVector applyVectors[] = {",
    ]
    for case in apply["cases"]:
        calibrated = case["calibrated"] or [0.0, 0.0, 0.0]
        lines.append(
            f'    {{"{case["name"]}", {_c_array(case["hard_iron_offset"])}, {_c_array(case["soft_iron_matrix"])}, '
            f"{_c_array(case['raw'])}, RumboResult{case['result']}, {_c_array(calibrated)}}},"
        )
    lines += ["};", ""]
    heading = documents["heading.json"]
    lines += [
        f"#define HEADING_TOLERANCE_DEGREES ({_c_float(heading['tolerance']['degrees'])})",
        "typedef struct { const char *name; float accelerometer[3]; float magnetometer[3]; float declinationDegrees; "
        "RumboResult result; float headingDegrees; } HeadingVector;",
        "static const HeadingVector headingVectors[] = {",
    ]
    for case in heading["cases"]:
        value = case["heading_deg"] if case["heading_deg"] is not None else 0.0
        lines.append(
            f'    {{"{case["name"]}", {_c_array(case["accelerometer"])}, {_c_array(case["magnetometer"])}, '
            f"{_c_float(case['declination_deg'])}, RumboResult{case['result']}, {_c_float(value)}}},"
        )
    lines += ["};", ""]
    attitude = documents["triad.json"]
    lines += [
        f"#define TRIAD_TOLERANCE ({_c_float(attitude['tolerance']['absolute'])})",
        "typedef struct { const char *name; float accelerometer[3]; float magnetometer[3]; RumboResult result; "
        "float quaternion[4]; } TriadVector;",
        "static const TriadVector triadVectors[] = {",
    ]
    for case in attitude["cases"]:
        quaternion = case["quaternion"] or [0.0, 0.0, 0.0, 0.0]
        lines.append(
            f'    {{"{case["name"]}", {_c_array(case["accelerometer"])}, {_c_array(case["magnetometer"])}, '
            f"RumboResult{case['result']}, {_c_array(quaternion)}}},"
        )
    lines += ["};", ""]
    coverage = documents["coverage.json"]
    lines += [
        "typedef struct { float direction[3]; int cell; } CoverageVector;",
        "static const CoverageVector coverageVectors[] = {",
    ]
    lines += [f"    {{{_c_array(case['direction'])}, {case['cell']}}}," for case in coverage["cases"]]
    lines += ["};", ""]
    online = documents["online.json"]
    tolerance = online["tolerance"]
    lines += [
        f"#define ONLINE_OFFSET_TOLERANCE ({_c_float(tolerance['offset_relative_to_field'])})",
        f"#define ONLINE_MATRIX_TOLERANCE ({_c_float(tolerance['matrix_relative'])})",
        f"#define ONLINE_COVERAGE_CELLS_TOLERANCE ({tolerance['coverage_cells']})",
    ]
    for index, case in enumerate(online["cases"]):
        lines.append(f"static const float onlineSamples{index}[][3] = {{")
        lines += [f"    {_c_array(row)}," for row in case["samples"]]
        lines += ["};"]
    lines += [
        "typedef struct { const char *name; const float (*samples)[3]; int numberOfSamples; float fieldStrength; "
        "float coverageCentre[3]; RumboResult result; float hardIronOffset[3]; float softIronMatrix[3][3]; "
        "float fieldMagnitude; int coverageCells; RumboResult liGriffithsResult; float liGriffithsHardIronOffset[3]; "
        "float liGriffithsSoftIronMatrix[3][3]; } OnlineVector;",
        "static const OnlineVector onlineVectors[] = {",
    ]
    for index, case in enumerate(online["cases"]):
        li_griffiths = case["li_griffiths"]
        lines.append(
            f'    {{"{case["name"]}", onlineSamples{index}, {len(case["samples"])}, {_c_float(case["field_strength"])}, '
            f"{_c_array(case['coverage_centre'])}, RumboResult{case['result']}, "
            f"{_c_array(case.get('hard_iron_offset', _zeros((3,))))}, "
            f"{_c_array(case.get('soft_iron_matrix', _zeros((3, 3))))}, "
            f"{_c_float(case.get('field_magnitude', 0.0))}, {case.get('coverage_cells', 0)}, "
            f"RumboResult{li_griffiths['result']}, {_c_array(li_griffiths.get('hard_iron_offset', _zeros((3,))))}, "
            f"{_c_array(li_griffiths.get('soft_iron_matrix', _zeros((3, 3))))}}},"
        )
    lines += [
        "};",
        "",
        "#endif",
        "",
        "//------------------------------------------------------------------------------",
        "// End of file",
        "",
    ]
    return "\n".join(lines)


def write_vectors(output_dir: str | pathlib.Path) -> list[pathlib.Path]:
    """Write every vector file and the C header under ``output_dir``; returns their paths."""
    root = pathlib.Path(output_dir)
    documents = build_vectors()
    written = []
    (root / "vectors").mkdir(parents=True, exist_ok=True)
    for name, document in documents.items():
        path = root / "vectors" / name
        path.write_text(_json_text(document), encoding="utf-8")
        written.append(path)
    header = root / HEADER_PATH
    header.parent.mkdir(parents=True, exist_ok=True)
    header.write_text(_header_text(documents), encoding="utf-8")
    written.append(header)
    return written


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--output-dir", default=str(_ROOT), help="repository root to write into (default: this one)")
    args = parser.parse_args(argv)
    for path in write_vectors(args.output_dir):
        print(path)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
