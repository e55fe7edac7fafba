"""Geometric refinement of an algebraic ellipsoid.

Minimises the radial residual ``|U (y - c)| - 1`` over the centre ``c`` and an upper-
triangular ``U`` (so the shape is ``U^T U``), by Levenberg–Marquardt from the algebraic
solution. Unlike the algebraic distance, this residual is what the calibrated field's
magnitude error is, so it removes the algebraic fit's bias on partial coverage.
"""

from __future__ import annotations

import numpy as np

from ..errors import NotAnEllipsoidError
from .quadric import Ellipsoid

__all__ = ["refine_ellipsoid", "balanced_subsample", "SUBSAMPLE"]

_UPPER = np.triu_indices(3)


#: Above this many samples, Levenberg–Marquardt runs on a spatially balanced subsample of
#: about this size and Gauss–Newton steps on every sample finish the job (each one pass).
SUBSAMPLE = 20_000
#: Most full-data Gauss–Newton steps after the subsample's optimum; they stop when a step
#: moves every parameter by less than _POLISH_TOLERANCE of its standard error (the result
#: is then the full data's optimum to well within its own uncertainty). On a whole sphere
#: each step shrinks the gap by about the relative noise (one or two steps); on partial
#: coverage the weakly determined direction converges linearly, in a few more.
_POLISH_STEPS = 20
_POLISH_TOLERANCE = 1e-3
#: Rows per chunk of the full-data steps (memory stays fixed: ~10 arrays of this many rows × 9).
_POLISH_CHUNK = 65536
#: Cube-face direction cells of the balanced subsample: 6 faces × 8 × 8.
_CELLS = 8
_GOLDEN = 0.6180339887498949


def balanced_subsample(y: np.ndarray, size: int) -> np.ndarray:
    """Indices of about ``size`` rows of ``y`` (centred samples, N×3) spread evenly over
    directions: each of 384 cube-face cells keeps at most ``size / 384`` of its samples
    (all of them when it has fewer), chosen by the golden-ratio sequence of their index,
    which spreads them over the log's time too. Deterministic, O(N), no sort.
    """
    axis = np.argmax(np.abs(y), axis=1)
    rows = np.arange(y.shape[0])
    major = y[rows, axis]
    face = 2 * axis + (major < 0)
    safe = np.where(major == 0, 1.0, np.abs(major))
    u = y[rows, (axis + 1) % 3] / safe
    v = y[rows, (axis + 2) % 3] / safe
    to_cell = lambda t: np.minimum(((t + 1.0) * (_CELLS / 2)).astype(np.int64), _CELLS - 1)  # noqa: E731
    cell = (face * _CELLS + to_cell(u)) * _CELLS + to_cell(v)
    counts = np.bincount(cell, minlength=6 * _CELLS * _CELLS)
    quota = size / np.count_nonzero(counts)
    keep = np.minimum(1.0, quota / np.maximum(counts, 1))[cell]
    return np.flatnonzero((rows * _GOLDEN) % 1.0 < keep)


class _Model:
    """The radial residual ``|U (y - c)| - 1`` of centred, scaled samples and its Jacobian."""

    def __init__(self, *, diagonal: bool, sphere: bool) -> None:
        self.diagonal, self.sphere = diagonal, sphere

    def unpack(self, theta: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        centre = theta[:3]
        if self.sphere:
            matrix = theta[3] * np.eye(3)
        elif self.diagonal:
            matrix = np.diag(theta[3:6])
        else:
            matrix = np.zeros((3, 3))
            matrix[_UPPER] = theta[3:]
        return centre, matrix

    def residuals(self, theta: np.ndarray, y: np.ndarray) -> np.ndarray:
        centre, matrix = self.unpack(theta)
        e = (y - centre) @ matrix.T
        return np.sqrt(np.einsum("ij,ij->i", e, e)) - 1.0

    def jacobian(self, theta: np.ndarray, y: np.ndarray) -> np.ndarray:
        centre, matrix = self.unpack(theta)
        d = y - centre
        e = d @ matrix.T
        norm = np.sqrt(np.einsum("ij,ij->i", e, e))
        norm = np.where(norm > 0, norm, 1.0)
        unit = e / norm[:, None]
        columns = [-(unit @ matrix)]
        if self.sphere:
            columns.append(np.einsum("ij,ij->i", unit, d)[:, None])
        elif self.diagonal:
            columns.append(unit * d)
        else:
            columns.append(np.column_stack([unit[:, j] * d[:, k] for j, k in zip(*_UPPER)]))
        return np.hstack(columns)

    def gauss_newton_step(self, theta: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """One Gauss–Newton step on every row of ``y``, accumulated chunk by chunk, and the
        parameters' standard errors (``sqrt(diag((JᵀJ)⁻¹) · mean r²)``)."""
        normal = np.zeros((theta.size, theta.size))
        gradient = np.zeros(theta.size)
        squares = 0.0
        for start in range(0, y.shape[0], _POLISH_CHUNK):
            part = y[start : start + _POLISH_CHUNK]
            jac = self.jacobian(theta, part)
            residual = self.residuals(theta, part)
            normal += jac.T @ jac
            gradient += jac.T @ residual
            squares += float(residual @ residual)
        try:
            inverse = np.linalg.inv(normal)
        except np.linalg.LinAlgError:
            return np.zeros_like(theta), np.full_like(theta, np.inf)
        return -inverse @ gradient, np.sqrt(np.abs(np.diag(inverse)) * squares / y.shape[0])


def refine_ellipsoid(
    samples: np.ndarray, start: Ellipsoid, *, diagonal: bool = False, sphere: bool = False
) -> Ellipsoid:
    """Refine ``start`` against raw ``samples`` (N×3).

    Up to :data:`SUBSAMPLE` samples, Levenberg–Marquardt on all of them. Beyond, LM on a
    :func:`balanced_subsample` and then full-data Gauss–Newton steps, so the cost is a few
    passes over the data instead of one per iteration, and the result is the full data's
    optimum (the tests hold it to the all-sample LM).
    """
    import scipy.optimize

    shift = start.centre
    y = samples - shift
    scale = float(np.sqrt(np.mean(np.einsum("ij,ij->i", y, y))))
    y = y / scale
    upper = np.linalg.cholesky(start.shape * scale**2).T
    if sphere:
        theta0 = np.concatenate([np.zeros(3), [np.sqrt(np.mean(np.diag(upper) ** 2))]])
    elif diagonal:
        theta0 = np.concatenate([np.zeros(3), np.sqrt(np.diag(start.shape)) * scale])
    else:
        theta0 = np.concatenate([np.zeros(3), upper[_UPPER]])
    model = _Model(diagonal=diagonal, sphere=sphere)
    subsampled = y.shape[0] > 2 * SUBSAMPLE
    fitted = y[balanced_subsample(y, SUBSAMPLE)] if subsampled else y
    result = scipy.optimize.least_squares(
        model.residuals, theta0, jac=model.jacobian, args=(fitted,), method="lm", xtol=1e-12, ftol=1e-12
    )
    theta = result.x
    if subsampled:
        for _ in range(_POLISH_STEPS):
            step, error = model.gauss_newton_step(theta, y)
            theta = theta + step
            if np.all(np.abs(step) <= _POLISH_TOLERANCE * error):
                break
    centre, matrix = model.unpack(theta)
    shape = matrix.T @ matrix
    if not (np.all(np.isfinite(shape)) and np.linalg.eigvalsh(shape)[0] > 0):
        raise NotAnEllipsoidError("the geometric refinement did not converge to an ellipsoid; try without --refine")
    return Ellipsoid(centre=shift + scale * centre, shape=shape / scale**2)
