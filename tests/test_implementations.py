"""rumbo's three implementations on the same inputs, each test taking the implementation
as its parameter (as VQF tests its own): numpy (the reference, float64), the compiled
kernel rumbo._kernels (float64: the moment sums and the heading) and the C library c/Rumbo
(float32, loaded with ctypes). The shared vectors (vectors/*.json) are written by the
Python reference (tools/make_vectors.py) with the tolerance each file states; the kernel
is also held to the numpy path itself, to its rounding. An implementation that does not
have the function under test is not among its parameters (the kernel applies no
calibration and computes no TRIAD; the C library has no float64 heading of any axis).

Skips: the kernel when it was not built (fails under RUMBO_REQUIRE_KERNEL=1), the C library
without a C compiler. The C library's own runner (c/tests/RumboTests.c, run by
test_c_library.py and on the microcontrollers by c/firmware/firmware.py) checks the same
vectors in C, in every axis convention."""

from __future__ import annotations

import ctypes
import math
import warnings

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from rumbo import EllipsoidCalibrator, SphereCalibrator
from rumbo import heading as heading_module
from rumbo.assess.coverage import SphereCells
from rumbo.errors import DegenerateDataError, InputError, NotAnEllipsoidError
from rumbo.fit import accumulate
from rumbo.fit.als import fit_als
from rumbo.fit.moments import DesignMoments
from rumbo.fit.quadric import fit_full_moments
from rumbo.model import Calibration
from rumbo.orientation.attitude import triad
from rumbo.orientation.heading import axis_heading, tilt_compensated
from rumbo.sim import MONTEVIDEO_2012_FIELD_NED_UT

from support import c_support
from support.kernel_support import require_kernel
from support.moment_support import SENSOR, samples
from support.vector_support import APPLY, COVERAGE, HEADING, HEADING_REASONS, ONLINE, TRIAD, array, ids

NUMPY, KERNEL, C = "numpy", "kernel", "c"
SENTINEL = -12345.0  # written into the C outputs before a call that must fail: it must survive


@pytest.fixture(scope="module")
def c_library(tmp_path_factory) -> ctypes.CDLL:
    return c_support.shared_library(tmp_path_factory.mktemp("c"))


@pytest.fixture
def implementation(request, monkeypatch):
    """The implementation's name, with rumbo set to use it: numpy (no kernel), the kernel
    (which must be built), or the C library (loaded: request.getfixturevalue("c_library"))."""
    if request.param == NUMPY:
        monkeypatch.setattr(accumulate, "_kernels", None)
        monkeypatch.setattr(heading_module, "_kernels", None)
    elif request.param == KERNEL:
        require_kernel(accumulate._kernels)
        require_kernel(heading_module._kernels)
    else:
        request.getfixturevalue("c_library")
    return request.param


def implementations(*names: str):
    return pytest.mark.parametrize("implementation", names, indirect=True)


def _vector(library_values) -> c_support.Vector:
    return c_support.Vector(*(float(v) for v in library_values))


# ---- apply: calibrated = K (raw - b) -------------------------------------------------


@implementations(NUMPY, C)
@pytest.mark.parametrize("case", APPLY["cases"], ids=ids(APPLY))
def test_apply_vector(case, implementation, request):
    offset = array(case["hard_iron_offset"])
    matrix = array(case["soft_iron_matrix"])
    raw = array(case["raw"])
    tolerance = APPLY["tolerance"]["relative"]
    if implementation == C:
        library = request.getfixturevalue("c_library")
        calibration = c_support.Calibration()
        calibration.hard_iron_offset[:] = offset.tolist()
        for i in range(3):
            calibration.soft_iron_matrix[i][:] = matrix[i].tolist()
        calibrated = c_support.Vector(SENTINEL, SENTINEL, SENTINEL)
        result = library.RumboCalibrationApply(ctypes.byref(calibration), _vector(raw), ctypes.byref(calibrated))
        assert c_support.RESULTS[result] == case["result"]
        got = np.array([calibrated.x, calibrated.y, calibrated.z])
        if case["result"] != "Ok":
            assert np.all(got == SENTINEL)  # the output is left untouched
            return
    elif case["result"] == "Ok":
        got = Calibration(offset, matrix).apply(raw)[0]
    else:
        with pytest.raises(InputError):
            Calibration(offset, matrix).apply(raw)
        return
    expected = np.array(case["calibrated"])
    assert np.all(np.abs(got - expected) <= tolerance * np.linalg.norm(expected))


# ---- heading: the shared vectors -----------------------------------------------------


def _kernel_heading(accelerometer, magnetometer, axis=(1.0, 0.0, 0.0), declination=0.0, gravity=0.0, tolerance=0.1,
                    min_field_angle_deg=1.0, max_elevation_deg=85.0):  # fmt: skip
    """rumbo._kernels.heading itself: headings, NaN for the samples it leaves to numpy, and their count."""
    compiled = require_kernel(heading_module._kernels)
    out = np.empty(len(accelerometer))
    u = np.asarray(axis, dtype=float) / np.linalg.norm(axis)
    bad = compiled.heading(
        np.ascontiguousarray(accelerometer, dtype=float), np.ascontiguousarray(magnetometer, dtype=float), out, *u,
        declination, gravity, tolerance, np.sin(np.radians(min_field_angle_deg)), np.sin(np.radians(max_elevation_deg)),
    )  # fmt: skip
    return out, bad


def _c_heading(library, accelerometer, magnetometer, declination) -> tuple[str, float]:
    """RumboHeadingTiltCompensated (NED axes) then RumboHeadingTrue: the result and the heading."""
    magnetic = ctypes.c_float(SENTINEL)
    result = library.RumboHeadingTiltCompensated(
        _vector(accelerometer), _vector(magnetometer), c_support.FRAME_NED, ctypes.byref(magnetic)
    )
    if c_support.RESULTS[result] != "Ok":
        return c_support.RESULTS[result], magnetic.value
    heading = ctypes.c_float(SENTINEL)
    assert library.RumboHeadingTrue(magnetic, declination, ctypes.byref(heading)) == 0
    return "Ok", heading.value


@implementations(NUMPY, KERNEL, C)
@pytest.mark.parametrize("case", HEADING["cases"], ids=ids(HEADING))
def test_heading_vector(case, implementation, request):
    a = array(case["accelerometer"])
    m = array(case["magnetometer"])
    if implementation == C:
        result, heading = _c_heading(request.getfixturevalue("c_library"), a, m, case["declination_deg"])
        assert result == case["result"]
        if result != "Ok":
            assert heading == SENTINEL  # the output is left untouched
            return
    elif implementation == KERNEL:
        got, bad = _kernel_heading(a[None], m[None], declination=case["declination_deg"], gravity=0.0)
        heading = float(got[0])
        if case["result"] != "Ok":
            assert bad == 1 and math.isnan(heading)  # left to numpy, which names the reason
            return
    elif case["result"] == "Ok":
        heading = float(tilt_compensated(a, m, case["declination_deg"]))
    else:
        with pytest.raises(DegenerateDataError, match=HEADING_REASONS[case["result"]]):
            tilt_compensated(a, m, case["declination_deg"])
        return
    difference = abs(heading - case["heading_deg"]) % 360.0
    assert min(difference, 360.0 - difference) <= HEADING["tolerance"]["degrees"]
    assert 0.0 <= heading < 360.0


# ---- heading: the kernel against numpy, its oracle -----------------------------------

FIELD = np.array(MONTEVIDEO_2012_FIELD_NED_UT)
# Both paths compute atan2 of O(1) numbers from the same float64 inputs in different orders
# (normalised or not, libm's atan2 or the kernel's rational approximation, relative error
# ~1e-16): the headings agree to ~1e-14 deg. 1e-12 deg leaves a margin of 100; a wrong sign
# or convention would be whole degrees.
AGREE_DEG = 1e-12


def angle_difference(a, b):
    return (np.asarray(a) - np.asarray(b) + 180.0) % 360.0 - 180.0


def numpy_heading(monkeypatch, *args, **kwargs):
    with monkeypatch.context() as patch:
        patch.setattr(heading_module, "_kernels", None)
        return axis_heading(*args, **kwargs)


def readings(n, seed, max_tilt_deg=89.0, scale=(9.80665, 1.0)):
    rng = np.random.default_rng(seed)
    yaw = rng.uniform(-180.0, 180.0, n)
    tilt = rng.uniform(-max_tilt_deg, max_tilt_deg, (n, 2))
    attitude = Rotation.from_euler("ZYX", np.column_stack([yaw, tilt]), degrees=True)
    accelerometer = attitude.inv().apply([0.0, 0.0, -scale[0]])
    magnetometer = attitude.inv().apply(FIELD * scale[1]) + rng.normal(0.0, 0.2, (n, 3))
    return accelerometer, magnetometer


@implementations(KERNEL)
@pytest.mark.parametrize("axis", [(1.0, 0.0, 0.0), (0.0, 0.0, -1.0), (0.3, -2.0, 0.7)])
@pytest.mark.parametrize("declination", [0.0, -9.74, 400.0])
def test_heading_equals_numpy_on_clear_samples(monkeypatch, implementation, axis, declination):
    accelerometer, magnetometer = readings(20_000, seed=5, max_tilt_deg=80.0)
    got, bad = _kernel_heading(accelerometer, magnetometer, axis, declination, max_elevation_deg=90.0)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the (few) nearly vertical axes: compared below
        oracle = numpy_heading(monkeypatch, accelerometer, magnetometer, axis, declination, max_elevation_deg=90.0)
    clear = ~np.isnan(got)
    assert bad == np.count_nonzero(~clear) < 0.01 * len(got)  # only nearly vertical axes are left to numpy
    assert np.abs(angle_difference(got[clear], oracle[clear])).max() < AGREE_DEG
    assert np.all((got[clear] >= 0.0) & (got[clear] < 360.0))


@implementations(KERNEL)
def test_axis_heading_uses_the_kernel_and_equals_numpy(monkeypatch, implementation):
    accelerometer, magnetometer = readings(5000, seed=6, max_tilt_deg=60.0, scale=(1.0, 48.0))
    calls = []
    real = heading_module._kernels.heading

    class Spy:
        @staticmethod
        def heading(*args):
            calls.append(len(args[0]))
            return real(*args)

    monkeypatch.setattr(heading_module, "_kernels", Spy)
    fast = tilt_compensated(accelerometer, magnetometer, -9.74, gravity=1.0)
    assert calls == [5000]
    slow = numpy_heading(monkeypatch, accelerometer, magnetometer, (1, 0, 0), -9.74, gravity=1.0)
    assert np.abs(angle_difference(fast, slow)).max() < AGREE_DEG


@implementations(KERNEL)
def test_wrap_at_north_is_that_of_numpy(monkeypatch, implementation):
    # Level board, nose a hair either side of magnetic north: headings just below 360 and at 0.
    offsets = np.array([-1e-9, -1e-13, -1e-15, 0.0, 1e-15, 1e-13, 1e-9, 1e-3])  # radians
    magnetometer = np.column_stack([20.0 * np.cos(offsets), -20.0 * np.sin(offsets), np.full(len(offsets), -30.0)])
    accelerometer = np.tile([0.0, 0.0, -9.8], (len(offsets), 1))
    for declination in (0.0, 360.0, -360.0, 1e-14, -1e-14):
        got, bad = _kernel_heading(accelerometer, magnetometer, declination=declination)
        oracle = numpy_heading(monkeypatch, accelerometer, magnetometer, declination_deg=declination)
        assert bad == 0 and np.all((got >= 0.0) & (got < 360.0))
        assert np.abs(angle_difference(got, oracle)).max() < AGREE_DEG


def degenerate_cases():
    """Samples on every rule of level_frame and the elevation limit, each just inside and outside."""
    g, field = np.array([0.0, 0.0, -1.0]), np.array([20.0, 0.0, -30.0])
    one_degree = np.radians(1.0)
    parallel = lambda angle: 30.0 * np.array([np.sin(angle), 0.0, np.cos(angle)])  # noqa: E731
    pitched = lambda deg: np.array([np.sin(np.radians(deg)), 0.0, -np.cos(np.radians(deg))])  # noqa: E731
    cases = [
        ([0.0, 0.0, 0.0], field),
        (g, [0.0, 0.0, 0.0]),
        ([np.nan, 0.0, -1.0], field),
        (g, [np.inf, 0.0, 1.0]),
        ([0.0, 0.0, -1.2], field),
        ([0.0, 0.0, -1.1000000001], field),
        ([0.0, 0.0, -0.9], field),
        (g, parallel(one_degree)),
        (g, parallel(one_degree * (1 + 1e-12))),
        (g, parallel(one_degree * (1 - 1e-12))),
        (g, parallel(0.0)),
        (pitched(85.0), field),
        (pitched(85.0 - 1e-9), field),
        (pitched(85.0 + 1e-9), field),
        (pitched(90.0), field),
        ([0.0, 0.0, -1e-200], field),
        (g, [1e200, 0.0, 1e200]),
        (g * 1e-60, field * 1e-60),
        (g, field * 1e80),
    ]
    clear = [(g, field), ([0.0, 0.0, -1.05], field), (pitched(84.0), field), (g, parallel(1.01 * one_degree))]
    cases = clear + cases  # the first len(clear) are clearly inside every limit
    return np.array([a for a, _ in cases], dtype=float), np.array([m for _, m in cases], dtype=float)


@implementations(KERNEL)
def test_degenerate_samples_are_left_to_numpy(monkeypatch, implementation):
    accelerometer, magnetometer = degenerate_cases()
    got, bad = _kernel_heading(accelerometer, magnetometer, gravity=1.0)
    with warnings.catch_warnings(record=True) as numpy_warnings:
        warnings.simplefilter("always")
        oracle = numpy_heading(monkeypatch, accelerometer, magnetometer, gravity=1.0)
    # Every sample numpy flags, the kernel flags too; what it accepts equals numpy.
    assert np.all(np.isnan(got[np.isnan(oracle)]))
    clear = ~np.isnan(got)
    assert bad == np.count_nonzero(~clear) and np.array_equal(np.flatnonzero(clear), np.arange(4))
    assert np.abs(angle_difference(got[clear], oracle[clear])).max() < AGREE_DEG
    # Through axis_heading the numpy path then decides the whole call: same values, same warning.
    with warnings.catch_warnings(record=True) as kernel_warnings:
        warnings.simplefilter("always")
        through = axis_heading(accelerometer, magnetometer, gravity=1.0)
    np.testing.assert_array_equal(through, oracle)
    assert [str(w.message) for w in kernel_warnings] == [str(w.message) for w in numpy_warnings]


@implementations(NUMPY, KERNEL)
def test_other_inputs_take_the_numpy_path(monkeypatch, implementation):
    accelerometer, magnetometer = readings(50, seed=8, max_tilt_deg=60.0)
    expected = numpy_heading(monkeypatch, accelerometer, magnetometer)
    # A list, and a Fortran-ordered array (the kernel gets a C-ordered copy): the same float64 values.
    for a in (accelerometer.tolist(), np.asfortranarray(accelerometer)):
        assert np.abs(angle_difference(axis_heading(a, magnetometer), expected)).max() < AGREE_DEG
    # float32 inputs (numpy converts them): rounded to ~6e-8 relative, ~1e-5 deg of heading.
    got = axis_heading(accelerometer.astype(np.float32), magnetometer)
    assert np.abs(angle_difference(got, expected)).max() < 1e-4


# ---- TRIAD and coverage cells --------------------------------------------------------


@implementations(NUMPY, C)
@pytest.mark.parametrize("case", TRIAD["cases"], ids=ids(TRIAD))
def test_triad_vector(case, implementation, request):
    a = array(case["accelerometer"])
    m = array(case["magnetometer"])
    if implementation == C:
        quaternion = (ctypes.c_float * 4)(SENTINEL, SENTINEL, SENTINEL, SENTINEL)
        library = request.getfixturevalue("c_library")
        result = library.RumboAttitudeTriad(_vector(a), _vector(m), c_support.FRAME_NED, ctypes.byref(quaternion))
        assert c_support.RESULTS[result] == case["result"]
        q = np.array(quaternion[:])
        if case["result"] != "Ok":
            assert np.all(q == SENTINEL)  # the output is left untouched
            return
        assert q[0] >= 0.0
    elif case["result"] == "Ok":
        q = triad(a, m)
    else:
        with pytest.raises(DegenerateDataError):
            triad(a, m)
        return
    expected = np.array(case["quaternion"])
    assert min(np.abs(q - expected).max(), np.abs(q + expected).max()) <= TRIAD["tolerance"]["absolute"]


@implementations(NUMPY, C)
def test_coverage_vectors(implementation, request):
    directions = array([case["direction"] for case in COVERAGE["cases"]])
    cells = [case["cell"] for case in COVERAGE["cases"]]
    if implementation == C:
        library = request.getfixturevalue("c_library")
        assert [library.RumboCoverageCell(_vector(direction)) for direction in directions] == cells
    else:
        assert SphereCells(100).index(directions).tolist() == cells
    assert len(set(cells)) > 90  # the vectors visit nearly every cell


# ---- the ellipsoid fit: the shared vectors -------------------------------------------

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


def _c_online(library, case: dict, estimator: str) -> tuple[str, c_support.Calibration | None, int]:
    """The C online calibrator fed the vector's samples in order: Solve's (or
    SolveLiGriffiths') result and calibration, and the occupied coverage cells; with the
    checks of c/tests/RumboVectorChecks.c along the way (AddSample's results, the count, an
    untouched output on failure, a second Solve identical to the first, refused field strengths)."""
    state = ctypes.create_string_buffer(library.RumboTestOnlineCalibratorSize())
    library.RumboOnlineCalibratorInitialise(state, _vector(case["coverage_centre"]))
    samples = array(case["samples"])
    finite = np.all(np.isfinite(samples), axis=1)
    added = [c_support.RESULTS[library.RumboOnlineCalibratorAddSample(state, _vector(sample))] for sample in samples]
    assert added == ["Ok" if ok else "NonFiniteInput" for ok in finite]
    assert library.RumboOnlineCalibratorSampleCount(state) == np.count_nonzero(finite)
    solve = library.RumboOnlineCalibratorSolve if estimator == "als" else library.RumboOnlineCalibratorSolveLiGriffiths
    calibration = c_support.Calibration()
    calibration.hard_iron_offset[0] = SENTINEL
    result = c_support.RESULTS[solve(state, case["field_strength"], ctypes.byref(calibration))]
    if result != "Ok":
        assert calibration.hard_iron_offset[0] == SENTINEL  # the output is left untouched
        return result, None, 0
    again = c_support.Calibration()
    assert solve(state, case["field_strength"], ctypes.byref(again)) == 0
    assert bytes(again) == bytes(calibration)  # Solve leaves the state unchanged
    for strength in (-1.0, math.nan):
        assert c_support.RESULTS[solve(state, strength, ctypes.byref(again))] == "InvalidFieldStrength"
    cells = int(library.RumboOnlineCalibratorCoverageFraction(state) * 100 + 0.5)
    return result, calibration, cells


@implementations(NUMPY, KERNEL, C)
@pytest.mark.parametrize("estimator", ["als", "li-griffiths"])
@pytest.mark.parametrize("case", ONLINE["cases"], ids=ids(ONLINE))
def test_online_vector(case, estimator, implementation, request):
    samples = array(case["samples"])
    finite = samples[np.all(np.isfinite(samples), axis=1)]
    expected = _online_expected(case, estimator)
    tolerance = ONLINE["tolerance"]
    if implementation == C:
        result, fitted, cells = _c_online(request.getfixturevalue("c_library"), case, estimator)
        assert result == expected["result"]
        if result != "Ok":
            return
        offset, matrix = np.array(fitted.hard_iron_offset[:]), np.array([row[:] for row in fitted.soft_iron_matrix])
        # A sample within float32 rounding of a cell edge may fall on either side.
        assert abs(cells - case["coverage_cells"]) <= tolerance["coverage_cells"]
    else:
        calibrator = EllipsoidCalibrator(estimator=estimator, field_strength=case["field_strength"])
        if expected["result"] != "Ok":
            with pytest.raises(_DEGENERATE_ONLINE[expected["result"]], match=_ONLINE_MESSAGES[expected["result"]]):
                calibrator.fit(finite)
            return
        calibration = calibrator.fit(finite).calibration_
        offset, matrix = calibration.hard_iron_offset, calibration.soft_iron_matrix
        directions = finite - array(case["coverage_centre"])
        assert np.count_nonzero(SphereCells(100).occupancy(directions)) == case["coverage_cells"]
        if estimator == "als" or case["result"] != "Ok":  # the magnitude is that of the fit that succeeded
            assert math.isclose(
                case["field_magnitude"], np.linalg.norm(finite - offset, axis=1).mean(), rel_tol=1e-9
            )  # fmt: skip
    offset_error = np.abs(offset - expected["hard_iron_offset"]).max()
    assert offset_error <= tolerance["offset_relative_to_field"] * case["field_magnitude"]
    reference = np.array(expected["soft_iron_matrix"])
    assert np.abs(matrix - reference).max() <= tolerance["matrix_relative"] * np.abs(reference).max()


# ---- the moments and the fits: the kernel against numpy ------------------------------

# Sums of N terms of size <= ~16 (|y| <= 2 in the chunk's frame) agree to about N·eps of the
# largest entry between two summation orders; 1e-12 relative leaves a margin of 50 at N = 1e4.
RTOL = 1e-12


@implementations(NUMPY, KERNEL)
@pytest.mark.parametrize("n", [1, 2, 3, 4, 5, 7, 1023, 1024, 1025, 4099, 10_000])
def test_chunk_matches_numpy(n, implementation):
    x = samples(max(n, 10))[:n]
    shift, scale = np.array([30.0, -100.0, 1.0]), 150.0
    scatter, largest = accumulate._chunk(x, shift, scale)
    oracle = DesignMoments.from_samples(x, shift=shift, scale=scale).scatter
    assert np.allclose(scatter, oracle, rtol=RTOL, atol=RTOL * np.abs(oracle).max())
    assert largest == np.abs(x).max()


@implementations(NUMPY, KERNEL)
def test_fits_equal_the_numpy_path(implementation):
    x = samples(5000)
    for estimator, fit_moments in (("als", lambda m: fit_als(m).ellipsoid), ("li-griffiths", fit_full_moments)):
        reference = fit_moments(DesignMoments.from_samples(x))
        fitted = EllipsoidCalibrator(estimator=estimator).fit(x)
        assert np.allclose(fitted.centre_, reference.centre, rtol=0, atol=1e-9 * 200)  # 200 counts field
        assert np.allclose(fitted.shape_matrix_, reference.shape, rtol=1e-9)
    sphere = SphereCalibrator().fit(x)
    assert np.abs(sphere.calibration_.hard_iron_offset - SENSOR.hard_iron).max() < 1.0


def test_numpy_fallback_fits_the_same(monkeypatch):
    # The path of an installation without a C compiler, forced here.
    x = samples(30_000)
    compiled = EllipsoidCalibrator().fit(x)
    monkeypatch.setattr(accumulate, "_kernels", None)
    _, largest = accumulate._chunk(x[:1000], np.array([30.0, -100.0, 1.0]), 150.0)
    assert largest == np.abs(x[:1000]).max()
    fallback = EllipsoidCalibrator().fit(x)
    # Two summation orders of the same moments: the fits agree to rounding (1e-9 of the 200-count field).
    assert np.allclose(fallback.centre_, compiled.centre_, rtol=0, atol=1e-9 * 200)
    assert np.allclose(fallback.shape_matrix_, compiled.shape_matrix_, rtol=1e-9)
