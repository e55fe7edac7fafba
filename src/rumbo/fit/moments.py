"""The data's moments up to fourth order: everything the algebraic fits need.

Every algebraic fit in rumbo (sphere, diagonal and full ellipsoid) minimises
``p^T S p`` for the 10×10 scatter matrix ``S = D^T D`` of the design vectors

    v(y) = [y1², y2², y3², 2 y2 y3, 2 y1 y3, 2 y1 y2, 2 y1, 2 y2, 2 y3, 1]

of normalised samples ``y = (x - shift) / scale``. Moments of two sets add, and a change
of ``shift``/``scale`` is a linear map of the design vector (``S' = T S T^T``), so
chunks, files and threads can be fitted separately and merged exactly.
"""

from __future__ import annotations

import dataclasses

import numpy as np

__all__ = ["DesignMoments", "design_matrix", "design_rows", "SPHERE_MAP", "DIAGONAL_TERMS"]

#: Samples per chunk when accumulating moments (10 rows × 8192 doubles ≈ 640 kB).
_CHUNK = 8192

#: Rows of the 10-term design kept by the axis-aligned (diagonal) ellipsoid.
DIAGONAL_TERMS = (0, 1, 2, 6, 7, 8, 9)

#: Maps the 10-term design to the sphere's [y·y, 2y1, 2y2, 2y3, 1].
SPHERE_MAP = np.zeros((5, 10))
SPHERE_MAP[0, :3] = 1.0
SPHERE_MAP[1:, 6:] = np.eye(4)


def design_rows(y: np.ndarray) -> np.ndarray:
    """The 10×N transposed design matrix of normalised samples ``y`` (N×3), row by row
    (contiguous rows are cheaper to fill than the columns of an N×10 array)."""
    rows = np.empty((10, y.shape[0]))
    x1, x2, x3 = y[:, 0], y[:, 1], y[:, 2]
    np.multiply(x1, x1, out=rows[0])
    np.multiply(x2, x2, out=rows[1])
    np.multiply(x3, x3, out=rows[2])
    np.multiply(x2, x3, out=rows[3])
    np.multiply(x1, x3, out=rows[4])
    np.multiply(x1, x2, out=rows[5])
    rows[3:6] *= 2.0
    np.multiply(x1, 2.0, out=rows[6])
    np.multiply(x2, 2.0, out=rows[7])
    np.multiply(x3, 2.0, out=rows[8])
    rows[9] = 1.0
    return rows


def design_matrix(y: np.ndarray) -> np.ndarray:
    """The N×10 design matrix of normalised samples ``y`` (N×3)."""
    return design_rows(y).T


def _change_of_frame(gain: float, offset: np.ndarray) -> np.ndarray:
    """T with ``v(gain * y + offset) = T v(y)``."""
    a = gain
    t = offset
    transform = np.zeros((10, 10))
    for i in range(3):  # y_i'^2 = a² y_i² + 2 a t_i y_i + t_i²
        transform[i, i] = a * a
        transform[i, 6 + i] = a * t[i]
        transform[i, 9] = t[i] * t[i]
    for row, (j, k) in zip((3, 4, 5), ((1, 2), (0, 2), (0, 1))):  # 2 y_j' y_k'
        transform[row, row] = a * a
        transform[row, 6 + j] = a * t[k]
        transform[row, 6 + k] = a * t[j]
        transform[row, 9] = 2 * t[j] * t[k]
    for i in range(3):  # 2 y_i' = 2 a y_i + 2 t_i
        transform[6 + i, 6 + i] = a
        transform[6 + i, 9] = 2 * t[i]
    transform[9, 9] = 1.0
    return transform


@dataclasses.dataclass(frozen=True, eq=False)
class DesignMoments:
    """Scatter matrix of the design vectors of ``(x - shift) / scale``.

    Attributes
    ----------
    scatter : ndarray, shape (10, 10)
        ``Σ w v(y) v(y)^T``.
    count : float
        Number (or total weight) of samples.
    shift : ndarray, shape (3,)
        Reference point subtracted from the raw samples.
    scale : float
        Length the shifted samples are divided by.
    """

    scatter: np.ndarray
    count: float
    shift: np.ndarray
    scale: float

    @classmethod
    def from_samples(
        cls,
        samples: np.ndarray,
        *,
        shift: np.ndarray | None = None,
        scale: float | None = None,
        weights: np.ndarray | None = None,
    ) -> DesignMoments:
        """Moments of raw samples (N×3), centred on ``shift`` (default: their mean)."""
        x = np.asarray(samples, dtype=float)
        if shift is None:
            shift = x.mean(axis=0) if weights is None else np.average(x, axis=0, weights=weights)
        y = x - shift
        if scale is None:
            scale = float(np.sqrt(np.mean(np.einsum("ij,ij->i", y, y)))) or 1.0
        y /= scale
        w = None if weights is None else np.asarray(weights, dtype=float)
        scatter = np.zeros((10, 10))
        for start in range(0, y.shape[0], _CHUNK):  # chunks keep the design rows in cache
            rows = design_rows(y[start : start + _CHUNK])
            if w is None:
                scatter += rows @ rows.T
            else:
                scatter += (rows * w[start : start + _CHUNK]) @ rows.T
        count = float(x.shape[0]) if w is None else float(w.sum())
        return cls(scatter=scatter, count=count, shift=np.array(shift, dtype=float), scale=float(scale))

    def in_frame(self, shift: np.ndarray, scale: float) -> DesignMoments:
        """The same moments expressed for another ``shift`` and ``scale``."""
        shift = np.asarray(shift, dtype=float)
        transform = _change_of_frame(self.scale / scale, (self.shift - shift) / scale)
        return DesignMoments(transform @ self.scatter @ transform.T, self.count, shift, float(scale))

    def merge(self, other: DesignMoments) -> DesignMoments:
        """Moments of both sample sets together (in this object's frame)."""
        moved = other.in_frame(self.shift, self.scale)
        return DesignMoments(self.scatter + moved.scatter, self.count + other.count, self.shift, self.scale)

    @property
    def mean(self) -> np.ndarray:
        """Mean of the raw samples."""
        return self.shift + self.scale * self.scatter[9, 6:9] / (2.0 * self.count)

    @property
    def covariance(self) -> np.ndarray:
        """Covariance of the raw samples (3×3, population normalisation)."""
        s = self.scatter[9]
        second = (
            np.array([[s[0], s[5] / 2, s[4] / 2], [s[5] / 2, s[1], s[3] / 2], [s[4] / 2, s[3] / 2, s[2]]]) / self.count
        )
        first = s[6:9] / (2.0 * self.count)
        return self.scale**2 * (second - np.outer(first, first))

    @property
    def mean_square_norm(self) -> float:
        """Mean of ``|x|²`` over the raw samples: ``|mean|² + trace(covariance)``."""
        mean = self.mean
        return float(mean @ mean + np.trace(self.covariance))

    def centred(self) -> DesignMoments:
        """Re-expressed about the samples' own mean, scaled to unit RMS distance from it."""
        with np.errstate(all="ignore"):  # samples at one point: no spread to scale by
            spread = float(np.sqrt(max(np.trace(self.covariance), 0.0)))
        # Without a spread (all samples at one point, up to rounding) the frame keeps its
        # scale: a unit scale would multiply the fourth moments by the shift's size^4.
        scale = spread if np.isfinite(spread) and spread > 1e-12 * self.scale else self.scale
        return self.in_frame(self.mean, scale)
