"""The one-pass moment accumulation against the numpy oracle (DesignMoments.from_samples)."""

import numpy as np
import pytest

from rumbo import EllipsoidCalibrator, SphereCalibrator
from rumbo.errors import InputError
from rumbo.fit import accumulate
from rumbo.fit.accumulate import MomentAccumulator, sample_moments
from rumbo.fit.als import fit_als
from rumbo.fit.base import as_fit_samples
from rumbo.fit.moments import DesignMoments
from rumbo.fit.quadric import fit_full_moments
from rumbo.sim import Magnetometer, simulate_recording

from support.kernel_support import require_kernel

SENSOR = Magnetometer(hard_iron=(33.0, -120.0, 5.0), scale=(1.0, 1.04, 0.885), gain=9.2, noise=2.0)

# Sums of N terms of size <= ~16 (|y| <= 2 in the chunk's frame) agree to about N·eps of the
# largest entry between two summation orders; 1e-12 relative leaves a margin of 50 at N = 1e4.
RTOL = 1e-12


def samples(n, seed=1):
    return simulate_recording(SENSOR, n=n, seed=seed).magnetometer


@pytest.mark.parametrize("n", [1, 2, 3, 4, 5, 7, 1023, 1024, 1025, 4099, 10_000])
def test_chunk_matches_numpy(n):
    x = samples(max(n, 10))[:n]
    shift, scale = np.array([30.0, -100.0, 1.0]), 150.0
    scatter, largest = accumulate._chunk(x, shift, scale)
    oracle = DesignMoments.from_samples(x, shift=shift, scale=scale).scatter
    assert np.allclose(scatter, oracle, rtol=RTOL, atol=RTOL * np.abs(oracle).max())
    assert largest == np.abs(x).max()


def test_kernel_is_built():
    # make test sets RUMBO_REQUIRE_KERNEL=1 when a C compiler is on PATH: then this fails without the kernel.
    require_kernel(accumulate._kernels)
    assert accumulate.KERNEL == "compiled"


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


def test_chunks_merge_exactly_and_reframe():
    x = samples(20_000)
    ordered = x[np.argsort(x[:, 0])]  # chunks far from each other: the frame must move
    acc = MomentAccumulator()
    first_shift = None
    for start in range(0, len(ordered), 2000):
        acc.add(ordered[start : start + 2000])
        first_shift = acc._moments.shift if first_shift is None else first_shift
    assert not np.allclose(acc._moments.shift, first_shift)  # it re-framed
    whole = DesignMoments.from_samples(x).centred()
    assert acc.count == len(x)
    assert np.allclose(acc.moments.scatter, whole.scatter, rtol=1e-10, atol=1e-10 * whole.count)
    halves = MomentAccumulator().add(x[:7000]).merge(MomentAccumulator().add(x[7000:]))
    assert np.allclose(halves.moments.scatter, whole.scatter, rtol=1e-10, atol=1e-10 * whole.count)


def test_far_offset_is_numerically_safe():
    # Samples 1e6 radii from the origin: raw fourth powers would lose every digit.
    x = samples(5000) * 1e-3 + 1e5
    _, moments = sample_moments(x)
    oracle = DesignMoments.from_samples(x).centred()
    assert np.allclose(moments.scatter, oracle.scatter, rtol=1e-8, atol=1e-8 * oracle.count)


def test_fits_equal_the_numpy_path():
    x = samples(5000)
    for estimator, fit_moments in (("als", lambda m: fit_als(m).ellipsoid), ("li-griffiths", fit_full_moments)):
        reference = fit_moments(DesignMoments.from_samples(x))
        fitted = EllipsoidCalibrator(estimator=estimator).fit(x)
        assert np.allclose(fitted.centre_, reference.centre, rtol=0, atol=1e-9 * 200)  # 200 counts field
        assert np.allclose(fitted.shape_matrix_, reference.shape, rtol=1e-9)
    sphere = SphereCalibrator().fit(x)
    assert np.abs(sphere.calibration_.hard_iron_offset - SENSOR.hard_iron).max() < 1.0


def test_inputs_are_not_mutated_and_any_layout_is_accepted():
    x = samples(2000)
    copy = x.copy()
    a = EllipsoidCalibrator().fit(x).centre_
    assert np.array_equal(x, copy)
    b = EllipsoidCalibrator().fit(np.asfortranarray(x)).centre_
    c = EllipsoidCalibrator().fit(x.astype(np.float32).tolist()).centre_
    assert np.allclose(a, b, atol=1e-9) and np.allclose(a, c, atol=1e-3)


@pytest.mark.parametrize(
    "bad",
    [
        np.full((20, 3), np.nan),
        np.vstack([samples(100), [[np.inf, 0.0, 0.0]]]),
        np.ones((5, 3)),
        samples(100) * 1e120,
        samples(100) * 1e-120,
    ],
)
def test_errors_are_those_of_as_fit_samples(bad):
    with pytest.raises(InputError) as expected:
        as_fit_samples(bad)
    with pytest.raises(InputError) as got:
        sample_moments(bad)
    assert str(got.value) == str(expected.value)
