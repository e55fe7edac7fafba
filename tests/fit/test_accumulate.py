"""The one-pass moment accumulation: merging, re-framing, far offsets, inputs (the kernel
against the numpy oracle, DesignMoments.from_samples, is in tests/test_implementations.py)."""

import numpy as np
import pytest

from rumbo import EllipsoidCalibrator
from rumbo.errors import InputError
from rumbo.fit import accumulate
from rumbo.fit.accumulate import MomentAccumulator, sample_moments
from rumbo.fit.base import as_fit_samples
from rumbo.fit.moments import DesignMoments

from support.kernel_support import require_kernel
from support.moment_support import samples


def test_kernel_is_built():
    # make test sets RUMBO_REQUIRE_KERNEL=1 when a C compiler is on PATH: then this fails without the kernel.
    require_kernel(accumulate._kernels)
    assert accumulate.KERNEL == "compiled"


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
