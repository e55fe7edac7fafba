"""Geometric refinement of an algebraic ellipsoid.

Minimises the radial residual ``|U (y - c)| - 1`` over the centre ``c`` and an upper-
triangular ``U`` (so the shape is ``U^T U``), by Levenberg–Marquardt from the algebraic
solution. Unlike the algebraic distance, this residual is what the calibrated field's
magnitude error is, so it removes the algebraic fit's bias on partial coverage.
"""

from __future__ import annotations

import numpy as np
import scipy.optimize

from ..errors import NotAnEllipsoidError
from .quadric import Ellipsoid

__all__ = ["refine_ellipsoid"]

_UPPER = np.triu_indices(3)


def refine_ellipsoid(samples: np.ndarray, start: Ellipsoid, *, diagonal: bool = False, sphere: bool = False) -> Ellipsoid:
    """Refine ``start`` against raw ``samples`` (N×3)."""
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

    def unpack(theta: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        centre = theta[:3]
        if sphere:
            matrix = theta[3] * np.eye(3)
        elif diagonal:
            matrix = np.diag(theta[3:6])
        else:
            matrix = np.zeros((3, 3))
            matrix[_UPPER] = theta[3:]
        return centre, matrix

    def residuals(theta: np.ndarray) -> np.ndarray:
        centre, matrix = unpack(theta)
        e = (y - centre) @ matrix.T
        return np.sqrt(np.einsum("ij,ij->i", e, e)) - 1.0

    def jacobian(theta: np.ndarray) -> np.ndarray:
        centre, matrix = unpack(theta)
        d = y - centre
        e = d @ matrix.T
        norm = np.sqrt(np.einsum("ij,ij->i", e, e))
        norm = np.where(norm > 0, norm, 1.0)
        unit = e / norm[:, None]
        columns = [-(unit @ matrix)]
        if sphere:
            columns.append(np.einsum("ij,ij->i", unit, d)[:, None])
        elif diagonal:
            columns.append(unit * d)
        else:
            columns.append(np.column_stack([unit[:, j] * d[:, k] for j, k in zip(*_UPPER)]))
        return np.hstack(columns)

    result = scipy.optimize.least_squares(residuals, theta0, jac=jacobian, method="lm", xtol=1e-12, ftol=1e-12)
    centre, matrix = unpack(result.x)
    shape = matrix.T @ matrix
    if not (np.all(np.isfinite(shape)) and np.linalg.eigvalsh(shape)[0] > 0):
        raise NotAnEllipsoidError("the geometric refinement did not converge to an ellipsoid; try without --refine")
    return Ellipsoid(centre=shift + scale * centre, shape=shape / scale**2)
