"""What a worker sends back besides the numbers, so logs can be merged later without reading them again:
the magnetometer's moments, packed, and a thinned copy of its samples.

The moments of a log (:class:`~rumbo.fit.moments.DesignMoments`, what the plain fits
need) travel as :data:`PACKED_SIZE` floats: the sample count, the frame (shift and scale) and
the 35 monomial sums of degree 0 to 4 of the framed samples (:data:`~rumbo.fit.accumulate.MONOMIALS`),
from which the 10×10 scatter is rebuilt exactly (:func:`~rumbo.fit.accumulate.scatter_from_sums`).
Moments of several logs merge exactly (:meth:`~rumbo.fit.accumulate.MomentAccumulator.merge`),
so a vehicle's logs give one calibration from their moments; the assessment of that
calibration runs on the thinned copies (:func:`thinned`), as a streamed log's does.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from ..fit.accumulate import MONOMIALS, MomentAccumulator, scatter_from_sums
from ..fit.moments import DesignMoments

__all__ = ["pack_moments", "unpack_moments", "merge_moments", "moments_of", "thinned", "PACKED_SIZE"]

#: Floats in packed moments: count, shift (3), scale and the monomial sums.
PACKED_SIZE = 5 + len(MONOMIALS)


def _places() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """For each monomial, one (row, column) of the scatter that holds it and its coefficient there."""
    rows, columns, coefficients = [], [], []
    for k in range(len(MONOMIALS)):
        unit = np.zeros(len(MONOMIALS))
        unit[k] = 1.0
        picture = scatter_from_sums(unit)
        i, j = np.argwhere(picture != 0)[0]
        rows.append(i)
        columns.append(j)
        coefficients.append(picture[i, j])
    return np.array(rows), np.array(columns), np.array(coefficients)


def pack_moments(moments: DesignMoments) -> list[float]:
    """``moments`` as :data:`PACKED_SIZE` floats (count, shift, scale, sums).

    Examples
    --------
    >>> x = np.random.default_rng(0).normal(size=(200, 3)) * 30 + [100.0, -40.0, 7.0]
    >>> moments = MomentAccumulator().add(x).moments
    >>> again = unpack_moments(pack_moments(moments))
    >>> bool(np.allclose(again.scatter, moments.scatter, rtol=1e-13, atol=1e-13 * moments.count)), again.count
    (True, 200.0)
    """
    rows, columns, coefficients = _places()
    sums = moments.scatter[rows, columns] / coefficients
    return [float(moments.count), *map(float, moments.shift), float(moments.scale), *map(float, sums)]


def unpack_moments(values: Sequence[float]) -> DesignMoments:
    """The moments :func:`pack_moments` packed."""
    packed = np.asarray(values, dtype=float)
    if packed.shape != (PACKED_SIZE,):
        raise ValueError(f"packed moments hold {PACKED_SIZE} floats; got {packed.shape}")
    return DesignMoments(scatter_from_sums(packed[5:]), float(packed[0]), packed[1:4].copy(), float(packed[4]))


def merge_moments(parts: Sequence[DesignMoments]) -> DesignMoments:
    """The moments of every part's samples together, about their joint mean (as
    :attr:`MomentAccumulator.moments <rumbo.fit.accumulate.MomentAccumulator.moments>` gives them)."""
    if not parts:
        raise ValueError("no moments to merge")
    merged = parts[0]
    for part in parts[1:]:
        merged = merged.merge(part)
    return merged.centred()


def moments_of(samples: Any) -> DesignMoments | None:
    """The moments of raw samples (N×3), or None when they are not sound (non-finite, absurd)."""
    accumulator = MomentAccumulator().add(samples)
    return accumulator.moments if accumulator.sound else None


def thinned(count: int, keep: int) -> np.ndarray:
    """Indices of at most ``keep`` of ``count`` rows, evenly spread in time order.

    Examples
    --------
    >>> thinned(10, 4).tolist(), thinned(3, 4).tolist(), thinned(5, 0).tolist()
    ([0, 3, 6, 9], [0, 1, 2], [])
    """
    if keep <= 0 or count == 0:
        return np.zeros(0, dtype=int)
    if count <= keep:
        return np.arange(count)
    return np.unique(np.round(np.linspace(0, count - 1, keep)).astype(int))
