"""The compiled heading kernel (rumbo._kernels.heading) against the numpy path, its oracle."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from rumbo import heading as heading_module
from rumbo.orientation.heading import axis_heading, tilt_compensated
from rumbo.sim import MONTEVIDEO_2012_FIELD_NED_UT

from support.kernel_support import require_kernel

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


def kernel(accelerometer, magnetometer, axis=(1.0, 0.0, 0.0), declination=0.0, gravity=0.0, tolerance=0.1,
           min_field_angle_deg=1.0, max_elevation_deg=85.0):  # fmt: skip
    compiled = require_kernel(heading_module._kernels)
    out = np.empty(len(accelerometer))
    u = np.asarray(axis, dtype=float) / np.linalg.norm(axis)
    bad = compiled.heading(
        np.ascontiguousarray(accelerometer, dtype=float), np.ascontiguousarray(magnetometer, dtype=float), out, *u,
        declination, gravity, tolerance, np.sin(np.radians(min_field_angle_deg)), np.sin(np.radians(max_elevation_deg)),
    )  # fmt: skip
    return out, bad


def readings(n, seed, max_tilt_deg=89.0, scale=(9.80665, 1.0)):
    rng = np.random.default_rng(seed)
    yaw = rng.uniform(-180.0, 180.0, n)
    tilt = rng.uniform(-max_tilt_deg, max_tilt_deg, (n, 2))
    attitude = Rotation.from_euler("ZYX", np.column_stack([yaw, tilt]), degrees=True)
    accelerometer = attitude.inv().apply([0.0, 0.0, -scale[0]])
    magnetometer = attitude.inv().apply(FIELD * scale[1]) + rng.normal(0.0, 0.2, (n, 3))
    return accelerometer, magnetometer


@pytest.mark.parametrize("axis", [(1.0, 0.0, 0.0), (0.0, 0.0, -1.0), (0.3, -2.0, 0.7)])
@pytest.mark.parametrize("declination", [0.0, -9.74, 400.0])
def test_kernel_equals_numpy_on_clear_samples(monkeypatch, axis, declination):
    accelerometer, magnetometer = readings(20_000, seed=5, max_tilt_deg=80.0)
    got, bad = kernel(accelerometer, magnetometer, axis, declination, max_elevation_deg=90.0)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the (few) nearly vertical axes: compared below
        oracle = numpy_heading(monkeypatch, accelerometer, magnetometer, axis, declination, max_elevation_deg=90.0)
    clear = ~np.isnan(got)
    assert bad == np.count_nonzero(~clear) < 0.01 * len(got)  # only nearly vertical axes are left to numpy
    assert np.abs(angle_difference(got[clear], oracle[clear])).max() < AGREE_DEG
    assert np.all((got[clear] >= 0.0) & (got[clear] < 360.0))


def test_axis_heading_uses_the_kernel_and_equals_numpy(monkeypatch):
    require_kernel(heading_module._kernels)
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


def test_wrap_at_north_is_that_of_numpy(monkeypatch):
    # Level board, nose a hair either side of magnetic north: headings just below 360 and at 0.
    offsets = np.array([-1e-9, -1e-13, -1e-15, 0.0, 1e-15, 1e-13, 1e-9, 1e-3])  # radians
    magnetometer = np.column_stack([20.0 * np.cos(offsets), -20.0 * np.sin(offsets), np.full(len(offsets), -30.0)])
    accelerometer = np.tile([0.0, 0.0, -9.8], (len(offsets), 1))
    for declination in (0.0, 360.0, -360.0, 1e-14, -1e-14):
        got, bad = kernel(accelerometer, magnetometer, declination=declination)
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


def test_degenerate_samples_are_left_to_numpy(monkeypatch):
    accelerometer, magnetometer = degenerate_cases()
    got, bad = kernel(accelerometer, magnetometer, gravity=1.0)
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


def test_kernel_refuses_other_layouts():
    compiled = require_kernel(heading_module._kernels)
    a = np.zeros((4, 3))
    with pytest.raises(ValueError, match="N x 3"):
        compiled.heading(a, a, np.empty(5), 1.0, 0.0, 0.0, 0.0, 0.0, 0.1, 0.0, 1.0)
    with pytest.raises(ValueError, match="float64"):
        compiled.heading(a.astype(np.float32), a, np.empty(4), 1.0, 0.0, 0.0, 0.0, 0.0, 0.1, 0.0, 1.0)


def test_other_inputs_take_the_numpy_path(monkeypatch):
    accelerometer, magnetometer = readings(50, seed=8, max_tilt_deg=60.0)
    expected = numpy_heading(monkeypatch, accelerometer, magnetometer)
    # A list, and a Fortran-ordered array (the kernel gets a C-ordered copy): the same float64 values.
    for a in (accelerometer.tolist(), np.asfortranarray(accelerometer)):
        assert np.abs(angle_difference(axis_heading(a, magnetometer), expected)).max() < AGREE_DEG
    # float32 inputs (numpy converts them): rounded to ~6e-8 relative, ~1e-5 deg of heading.
    got = axis_heading(accelerometer.astype(np.float32), magnetometer)
    assert np.abs(angle_difference(got, expected)).max() < 1e-4
