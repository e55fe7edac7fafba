"""One pass, fixed memory: the fits' moments accumulated chunk by chunk.

A :class:`MomentAccumulator` takes samples in chunks of any size (an array in memory, the
chunks of a file larger than memory, several files) and keeps only a 10×10 scatter matrix.
Its frame is numerically safe: the first chunk fixes the shift (its mean) and scale (its
RMS distance from that mean), and whenever the running mean drifts more than a quarter of
the scale from the shift, the moments are re-framed exactly onto the running mean
(:meth:`~rumbo.fit.moments.DesignMoments.in_frame`), so later chunks are centred too.

Each chunk is read once by the compiled kernel ``rumbo._kernels`` (35 monomial sums of
degree 0..4 plus the largest component, four samples per step); without it (no C compiler
when rumbo was installed) the numpy path :meth:`DesignMoments.from_samples` does the same
work, more slowly. ``KERNEL`` says which one is in use; the tests hold the kernel to the
numpy path.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .._validate import as_vectors
from .base import MAX_MAGNITUDE, MIN_MAGNITUDE, MIN_SAMPLES, as_fit_samples
from .moments import DesignMoments

try:  # built by pip install from setup.py; optional
    from .. import _kernels
except ImportError:  # pragma: no cover - depends on the installation
    _kernels = None

__all__ = ["MomentAccumulator", "sample_moments", "KERNEL", "MONOMIALS", "scatter_from_sums"]

#: Which implementation accumulates the moments: ``"compiled"`` or ``"numpy"``.
KERNEL = "numpy" if _kernels is None else "compiled"

#: Exponents (of y1, y2, y3) of the kernel's 35 monomial sums, in its order.
MONOMIALS = (
    (0, 0, 0), (1, 0, 0), (0, 1, 0), (0, 0, 1),
    (2, 0, 0), (0, 2, 0), (0, 0, 2), (1, 1, 0), (1, 0, 1), (0, 1, 1),
    (3, 0, 0), (0, 3, 0), (0, 0, 3), (2, 1, 0), (2, 0, 1), (1, 2, 0), (0, 2, 1), (1, 0, 2), (0, 1, 2), (1, 1, 1),
    (4, 0, 0), (0, 4, 0), (0, 0, 4), (3, 1, 0), (3, 0, 1), (1, 3, 0), (0, 3, 1), (1, 0, 3), (0, 1, 3),
    (2, 2, 0), (2, 0, 2), (0, 2, 2), (2, 1, 1), (1, 2, 1), (1, 1, 2),
)  # fmt: skip

# The design vector [y1², y2², y3², 2y2y3, 2y1y3, 2y1y2, 2y1, 2y2, 2y3, 1] as (coefficient, exponent).
_DESIGN = (
    (1, (2, 0, 0)), (1, (0, 2, 0)), (1, (0, 0, 2)), (2, (0, 1, 1)), (2, (1, 0, 1)), (2, (1, 1, 0)),
    (2, (1, 0, 0)), (2, (0, 1, 0)), (2, (0, 0, 1)), (1, (0, 0, 0)),
)  # fmt: skip
_INDEX = {exponent: k for k, exponent in enumerate(MONOMIALS)}
_TERM = np.array([[_INDEX[tuple(np.add(ei, ej))] for _, ej in _DESIGN] for _, ei in _DESIGN])
_COEFFICIENT = np.array([[ci * cj for cj, _ in _DESIGN] for ci, _ in _DESIGN], dtype=float)

#: Rows of the first chunk that fix the frame.
_FRAME_ROWS = 4096
#: Running-mean drift (in units of the scale) beyond which the moments are re-framed.
_DRIFT = 0.25


def scatter_from_sums(sums: Any) -> np.ndarray:
    """The 10×10 design scatter from the 35 monomial sums (in :data:`MONOMIALS` order)."""
    return np.asarray(sums, dtype=float)[_TERM] * _COEFFICIENT


def _chunk(samples: np.ndarray, shift: np.ndarray, scale: float) -> tuple[np.ndarray, float]:
    """Scatter of one chunk in the frame (shift, scale) and its largest |component|."""
    if _kernels is not None:
        sums, largest = _kernels.moments(samples, float(shift[0]), float(shift[1]), float(shift[2]), 1.0 / scale)
        return scatter_from_sums(sums), float(largest)
    moments = DesignMoments.from_samples(samples, shift=shift, scale=scale)  # the fallback (no C compiler)
    return moments.scatter, float(np.abs(samples).max(initial=0.0))


class MomentAccumulator:
    """Moments of samples given chunk by chunk; memory does not grow with the samples.

    Examples
    --------
    >>> from rumbo.sim import Magnetometer, simulate_recording
    >>> x = simulate_recording(Magnetometer(hard_iron=[30.0, -120.0, 5.0], noise=0.5), n=3000, seed=1).magnetometer
    >>> acc = MomentAccumulator()
    >>> for start in range(0, 3000, 1000):
    ...     _ = acc.add(x[start : start + 1000])
    >>> whole = DesignMoments.from_samples(x).centred()
    >>> bool(np.allclose(acc.moments.scatter, whole.scatter, rtol=1e-9, atol=1e-9 * whole.count))
    True
    """

    def __init__(self) -> None:
        self._moments: DesignMoments | None = None
        self.largest = 0.0

    @property
    def count(self) -> float:
        """Samples accumulated so far."""
        return 0.0 if self._moments is None else self._moments.count

    def add(self, samples: Any) -> MomentAccumulator:
        """Accumulate one chunk of raw samples (N×3); returns ``self``."""
        x = np.ascontiguousarray(samples, dtype=np.float64)
        if x.ndim != 2 or x.shape[1] != 3 or x.shape[0] == 0:
            x = as_vectors(x, "samples")
        if self._moments is None:
            head = x[:_FRAME_ROWS]
            with np.errstate(all="ignore"):  # non-finite input is reported by the caller
                shift = head.mean(axis=0)
                spread = float(np.sqrt(np.mean(np.einsum("ij,ij->i", head - shift, head - shift))))
            scale = spread if np.isfinite(spread) and spread > 0 else max(float(np.abs(head).max()), 1.0)
            self._moments = DesignMoments(np.zeros((10, 10)), 0.0, shift, scale)
        frame = self._moments
        scatter, largest = _chunk(x, frame.shift, frame.scale)
        self.largest = max(self.largest, largest) if np.isfinite(largest) else largest
        self._moments = DesignMoments(frame.scatter + scatter, frame.count + x.shape[0], frame.shift, frame.scale)
        if self.sound:
            mean = self._moments.mean
            if np.linalg.norm(mean - frame.shift) > _DRIFT * frame.scale:
                self._moments = self._moments.in_frame(mean, frame.scale)
        return self

    @property
    def sound(self) -> bool:
        """Whether the moments are finite and the samples of a plausible magnitude."""
        return bool(
            self._moments is not None
            and np.all(np.isfinite(self._moments.scatter))
            and MIN_MAGNITUDE <= self.largest <= MAX_MAGNITUDE
        )

    def merge(self, other: MomentAccumulator) -> MomentAccumulator:
        """A new accumulator holding both sets of samples (e.g. of two files or threads)."""
        merged = MomentAccumulator()
        parts = [part._moments for part in (self, other) if part._moments is not None]
        merged._moments = parts[0].merge(parts[1]) if len(parts) == 2 else (parts[0] if parts else None)
        merged.largest = max(self.largest, other.largest)
        return merged

    @property
    def moments(self) -> DesignMoments:
        """The accumulated moments, about the samples' mean at unit RMS distance."""
        if self._moments is None:
            raise ValueError("no samples accumulated yet")
        return self._moments.centred()


def sample_moments(samples: Any) -> tuple[np.ndarray, DesignMoments]:
    """Validated samples and their moments in one pass, for the calibrators.

    A C-contiguous float64 (N, 3) array is read in place (never written); anything else is
    converted as :func:`~rumbo.fit.base.as_fit_samples` does. Bad input raises the same
    errors, in the same order, as ``as_fit_samples``.
    """
    if isinstance(samples, np.ndarray) and samples.dtype == np.float64 and samples.ndim == 2 and samples.shape[1] == 3:
        x = np.ascontiguousarray(samples).view()
        x.flags.writeable = False
    else:
        x = as_fit_samples(samples)
    if x.shape[0] < MIN_SAMPLES:
        as_fit_samples(x)  # raises its message
    accumulator = MomentAccumulator().add(x)
    if accumulator.sound:
        return x, accumulator.moments
    as_fit_samples(x)  # raises the specific error (non-finite values, absurd magnitude)
    return x, DesignMoments.from_samples(x).centred()  # finite data that overflowed the first chunk's frame
