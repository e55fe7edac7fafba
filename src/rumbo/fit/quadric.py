"""Algebraic fits on :class:`~rumbo.fit.moments.DesignMoments`: sphere, diagonal and full
ellipsoid, each returning the ellipsoid ``(y - c)^T M (y - c) = 1`` in normalised coordinates.

The full fit is Li & Griffiths' ellipsoid-specific least squares (2004), the method
Magneto and Barraud's MATLAB code implement: minimise ``p^T S p`` subject to
``4J - I² = 1`` (I, J the rotation invariants of the quadratic part), a generalised
eigenproblem. The constraint depends only on the quadratic part, so the fit is
equivariant under translation; centring the data is for numerical conditioning.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from ..errors import DegenerateDataError, NotAnEllipsoidError
from .moments import DIAGONAL_TERMS, SPHERE_MAP, DesignMoments

__all__ = ["Ellipsoid", "fit_sphere_moments", "fit_diagonal_moments", "fit_full_moments", "check_spread"]

# Thickness ratio (smallest/largest standard deviation of the samples) below which they
# are treated as lying in a plane or on a line: about 1 part in 30.
_FLATNESS_LIMIT = 1e-3


@dataclasses.dataclass(frozen=True)
class Ellipsoid:
    """``(x - centre)^T shape (x - centre) = 1`` (raw coordinates)."""

    centre: np.ndarray
    shape: np.ndarray


def check_spread(moments: DesignMoments) -> None:
    """Refuse samples that lie (nearly) on a point, a line or a plane."""
    covariance = moments.covariance
    # A spread below 1e-9 of the samples' distance from zero is rounding, not motion (a 16-bit
    # sensor's one count is 3e-5 of its range); NaN/inf covariances come from such samples too.
    size = 1e-9 * max(float(np.linalg.norm(moments.mean)), float(np.finfo(float).tiny))
    if not np.all(np.isfinite(covariance)) or not np.trace(covariance) > size * size:
        raise DegenerateDataError("all samples are the same vector; rotate the sensor while recording")
    eigenvalues = np.linalg.eigvalsh(covariance)
    largest = eigenvalues[-1]
    if eigenvalues[1] < _FLATNESS_LIMIT * largest:
        raise DegenerateDataError(
            "the samples lie along a line: the sensor barely moved; rotate it through many orientations"
        )
    if eigenvalues[0] < _FLATNESS_LIMIT * largest:
        raise DegenerateDataError(
            "the samples lie in a plane: the sensor was turned about one axis only; "
            "also tilt it (nose up and down, each side down) while recording"
        )


def _to_raw(moments: DesignMoments, centre: np.ndarray, shape: np.ndarray) -> Ellipsoid:
    return Ellipsoid(centre=moments.shift + moments.scale * centre, shape=shape / moments.scale**2)


def _ellipsoid_from_quadric(
    quadratic: np.ndarray, linear: np.ndarray, constant: float
) -> tuple[np.ndarray, np.ndarray]:
    """Centre and normalised shape of ``y^T Q y + 2 u^T y + d = 0``."""
    try:
        centre = -np.linalg.solve(quadratic, linear)
    except np.linalg.LinAlgError:
        raise NotAnEllipsoidError(
            "the fitted surface has no centre (degenerate quadric); rotate the sensor through more orientations"
        ) from None
    level = float(centre @ quadratic @ centre - constant)
    if level == 0.0 or not np.isfinite(level):
        raise NotAnEllipsoidError("the fitted surface is degenerate; rotate the sensor through more orientations")
    shape = quadratic / level
    shape = (shape + shape.T) / 2
    eigenvalues = np.linalg.eigvalsh(shape)
    if not eigenvalues[0] > 0:
        raise NotAnEllipsoidError(
            "the fitted surface is not an ellipsoid (its shape matrix is not positive definite): "
            "the samples do not cover enough directions or are disturbed; record a fuller sweep"
        )
    return centre, shape


def _constraint(k: float = 4.0) -> np.ndarray:
    """Li & Griffiths' C1 (6×6) for the terms [a, b, c, f, g, h]."""
    c = np.zeros((6, 6))
    c[:3, :3] = k / 2 - 1
    np.fill_diagonal(c[:3, :3], -1.0)
    c[3:, 3:] = -k * np.eye(3)
    return c


def _solve_constrained(scatter: np.ndarray, quadratic_terms: int, constraint: np.ndarray) -> np.ndarray:
    """Li–Griffiths generalised eigen-solution; returns the coefficient vector."""
    q = quadratic_terms
    s11, s12, s22 = scatter[:q, :q], scatter[:q, q:], scatter[q:, q:]
    try:
        s22_inv_s21 = np.linalg.solve(s22, s12.T)
    except np.linalg.LinAlgError:
        raise DegenerateDataError(
            "the samples do not determine a centre; rotate the sensor through more orientations"
        ) from None
    reduced = s11 - s12 @ s22_inv_s21
    _, eigenvectors = np.linalg.eig(np.linalg.solve(constraint, reduced))
    eigenvectors = np.real(eigenvectors)
    # Minimise v^T M v subject to v^T C v = 1: among eigenvectors on the feasible side
    # (v^T C v > 0) take the one with the smallest objective. Li & Griffiths show there is
    # one with a positive eigenvalue; on exact, noise-free data it is the null vector of M,
    # whose eigenvalue is zero up to rounding, so the choice is made on the objective.
    feasibility = np.einsum("ij,ik,kj->j", eigenvectors, constraint, eigenvectors)
    objective = np.einsum("ij,ik,kj->j", eigenvectors, reduced, eigenvectors)
    scale = np.einsum("ij,ij->j", eigenvectors, eigenvectors)
    feasible = feasibility > 1e-9 * scale
    if not feasible.any():
        raise NotAnEllipsoidError("no ellipsoid fits these samples; they may be disturbed or cover too few directions")
    ratio = np.where(feasible, objective / np.where(feasible, feasibility, 1.0), np.inf)
    v1 = eigenvectors[:, int(np.argmin(ratio))]
    v2 = -s22_inv_s21 @ v1
    return np.concatenate([v1, v2])


def _check_prefers_ellipsoid(scatter: np.ndarray, quadratic_terms: int) -> None:
    """Refuse data whose best unconstrained quadric is a hyperboloid.

    The unconstrained fit minimises ``p^T S p`` with the trace of the quadratic part fixed
    to 1 (a Euclidean-invariant normalisation); an indefinite result means no ellipsoid
    describes the samples, and the ellipsoid-specific answer would be a forced guess.
    """
    trace = np.zeros(scatter.shape[0])
    trace[:3] = 1.0
    try:
        p = np.linalg.solve(scatter, trace)
    except np.linalg.LinAlgError:
        return
    if quadratic_terms == 6:
        a, b, c, f, g, h = p[:6]
        quadratic = np.array([[a, h, g], [h, b, f], [g, f, c]])
        linear, constant = p[6:9], p[9]
    else:
        quadratic, linear, constant = np.diag(p[:3]), p[3:6], p[6]
    try:
        _ellipsoid_from_quadric(quadratic, linear, float(constant))
    except NotAnEllipsoidError:
        raise NotAnEllipsoidError(
            "the samples fit a hyperboloid better than any ellipsoid: they are disturbed (iron, magnets, "
            "currents nearby) or cover too few directions; record a fuller sweep away from metal, "
            "or try --method sphere"
        ) from None


def fit_full_moments(moments: DesignMoments) -> Ellipsoid:
    """Full 10-term ellipsoid (Li & Griffiths), from centred moments."""
    centred = moments.centred()
    check_spread(centred)
    _check_prefers_ellipsoid(centred.scatter, 6)
    p = _solve_constrained(centred.scatter, 6, _constraint())
    a, b, c, f, g, h = p[:6]
    quadratic = np.array([[a, h, g], [h, b, f], [g, f, c]])
    centre, shape = _ellipsoid_from_quadric(quadratic, p[6:9], float(p[9]))
    return _to_raw(centred, centre, shape)


def fit_diagonal_moments(moments: DesignMoments) -> Ellipsoid:
    """Axis-aligned ellipsoid (7 terms, same constraint without cross terms)."""
    centred = moments.centred()
    check_spread(centred)
    index = np.array(DIAGONAL_TERMS)
    _check_prefers_ellipsoid(centred.scatter[np.ix_(index, index)], 3)
    p = _solve_constrained(centred.scatter[np.ix_(index, index)], 3, _constraint()[:3, :3])
    quadratic = np.diag(p[:3])
    centre, shape = _ellipsoid_from_quadric(quadratic, p[3:6], float(p[6]))
    return _to_raw(centred, centre, shape)


def fit_sphere_moments(moments: DesignMoments, *, check: bool = True) -> Ellipsoid:
    """Sphere by linear least squares: ``|y|² + 2 u·y + d = 0``."""
    centred = moments.centred()
    if check:
        check_spread(centred)
    scatter = SPHERE_MAP @ centred.scatter @ SPHERE_MAP.T
    try:
        rest = np.linalg.solve(scatter[1:, 1:], -scatter[1:, 0])
    except np.linalg.LinAlgError:
        raise DegenerateDataError(
            "the samples do not determine a sphere; rotate the sensor through more orientations"
        ) from None
    centre, shape = _ellipsoid_from_quadric(np.eye(3), rest[:3], float(rest[3]))
    return _to_raw(centred, centre, shape)
