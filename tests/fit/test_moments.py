"""DesignMoments: merging and re-framing are exact."""

from __future__ import annotations

import numpy as np

from rumbo.fit.moments import DesignMoments, design_matrix


def test_scatter_is_design_gram_matrix(rng):
    x = rng.normal(100, 30, (500, 3))
    moments = DesignMoments.from_samples(x)
    design = design_matrix((x - moments.shift) / moments.scale)
    np.testing.assert_allclose(moments.scatter, design.T @ design, rtol=1e-12)


def test_mean_and_covariance_match_numpy(rng):
    x = rng.normal([30.0, -120.0, 5.0], [200.0, 150.0, 100.0], (1000, 3))
    moments = DesignMoments.from_samples(x, shift=x[0], scale=57.0)
    np.testing.assert_allclose(moments.mean, x.mean(axis=0), rtol=1e-10)
    np.testing.assert_allclose(moments.covariance, np.cov(x.T, bias=True), rtol=1e-9)


def test_merge_of_chunks_equals_whole(rng):
    x = rng.normal(50, 200, (3000, 3))
    whole = DesignMoments.from_samples(x)
    parts = [DesignMoments.from_samples(chunk) for chunk in np.array_split(x, 4)]  # each its own frame
    merged = parts[0]
    for part in parts[1:]:
        merged = merged.merge(part)
    moved = merged.in_frame(whole.shift, whole.scale)
    np.testing.assert_allclose(moved.scatter, whole.scatter, rtol=1e-9, atol=1e-9 * np.abs(whole.scatter).max())
    assert moved.count == whole.count


def test_weights_scale_the_scatter(rng):
    x = rng.normal(0, 1, (200, 3))
    plain = DesignMoments.from_samples(x, shift=np.zeros(3), scale=1.0)
    doubled = DesignMoments.from_samples(x, shift=np.zeros(3), scale=1.0, weights=np.full(200, 2.0))
    np.testing.assert_allclose(doubled.scatter, 2 * plain.scatter)
    assert doubled.count == 400
