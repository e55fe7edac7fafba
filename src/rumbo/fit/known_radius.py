"""A geometric fit with the field's radius fixed: the constrained model of partial coverage.

A vehicle that only tilts ±30° sees the field on a band of its ellipsoid. A band of a big,
far sphere and of a small, near one look alike to a free fit, so its offset and scale are
confounded. When the raw samples are in a physical unit (µT, gauss, ...) and the local
field's magnitude ``F`` is known (World Magnetic Model), the ellipsoid's size is known
too: its geometric-mean radius ``det(A)^(-1/6)`` is ``F`` in raw units. Holding it there
leaves the fit only the offset and the ellipsoid's shape, which the band determines.

:func:`fit_known_radius` minimises the radial residual ``|U (y - c)| - 1`` (as
:mod:`rumbo.fit.refine` does) over the centre ``c`` and an upper-triangular ``U`` whose
diagonal is ``exp(d)`` with ``d₀ + d₁ + d₂ = -3 ln F`` — so ``det(U^T U)^(-1/6) = F``
exactly. The diagonal model keeps only ``U``'s diagonal; the sphere only the centre.

The constraint is only as good as the sensor's overall gain: a magnetometer whose
geometric-mean gain is off by 2 % has a raw radius 2 % away from the WMM's, and the
cross-validation of ``--method auto`` sees that as a larger held-out error.
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import InputError, NotAnEllipsoidError
from .quadric import Ellipsoid

__all__ = ["fit_known_radius", "check_known_radius", "geometric_mean_radius"]

_OFF_DIAGONAL = ((0, 1), (0, 2), (1, 2))


def check_known_radius(value: object) -> float:
    """``value`` as a positive finite float, or :class:`~rumbo.errors.InputError`."""
    try:
        radius = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        radius = math.nan
    if not (math.isfinite(radius) and radius > 0):
        raise InputError(f"known_radius must be a positive number in the raw unit; got {value!r}")
    return radius


def geometric_mean_radius(shape: np.ndarray) -> float:
    """``det(A)^(-1/6)``: the radius of the sphere with the ellipsoid's volume.

    Examples
    --------
    >>> geometric_mean_radius(np.diag([1 / 4.0, 1 / 16.0, 1.0]))
    2.0
    """
    return float(np.linalg.det(shape) ** (-1.0 / 6.0))


def fit_known_radius(
    samples: np.ndarray, start: Ellipsoid, radius: float, *, diagonal: bool = False, sphere: bool = False
) -> Ellipsoid:
    """The ellipsoid nearest (radially) to ``samples`` (N×3) with geometric-mean radius ``radius``.

    ``start`` (e.g. the algebraic fit) gives the initial centre and shape; its size is
    rescaled to ``radius`` before the Levenberg–Marquardt iterations.

    Examples
    --------
    >>> from rumbo.fit.quadric import Ellipsoid
    >>> rng = np.random.default_rng(0)
    >>> d = rng.normal(size=(400, 3)); d[:, 2] = np.abs(d[:, 2]) + 1.5   # a band near the top only
    >>> x = 50.0 * d / np.linalg.norm(d, axis=1, keepdims=True) + [10.0, -5.0, 3.0]
    >>> fitted = fit_known_radius(x, Ellipsoid(centre=np.zeros(3), shape=np.eye(3) / 900.0), 50.0, sphere=True)
    >>> np.round(fitted.centre, 6) + 0.0
    array([10., -5.,  3.])
    """
    import scipy.optimize

    radius = check_known_radius(radius)
    shift = np.asarray(start.centre, dtype=float)
    y = samples - shift
    scale = float(np.sqrt(np.mean(np.einsum("ij,ij->i", y, y))))
    if not (np.isfinite(scale) and scale > 0):
        raise NotAnEllipsoidError("the samples do not spread around the start: no radius-fixed fit is possible")
    y = y / scale
    log_volume = -3.0 * math.log(radius / scale)  # sum of ln diag(U) in scaled units
    upper = np.linalg.cholesky(start.shape * scale**2).T
    upper = upper / (np.prod(np.diag(upper)) ** (1.0 / 3.0) * radius / scale)
    logs = np.log(np.diag(upper))
    if sphere:
        theta0 = np.zeros(3)
    elif diagonal:
        theta0 = np.concatenate([np.zeros(3), logs[:2]])
    else:
        theta0 = np.concatenate([np.zeros(3), logs[:2], [upper[j, k] for j, k in _OFF_DIAGONAL]])

    def unpack(theta: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        if sphere:
            return theta[:3], np.eye(3) * math.exp(log_volume / 3.0)
        d = np.array([theta[3], theta[4], log_volume - theta[3] - theta[4]])
        matrix = np.diag(np.exp(d))
        if not diagonal:
            for (j, k), value in zip(_OFF_DIAGONAL, theta[5:]):
                matrix[j, k] = value
        return theta[:3], matrix

    def residuals(theta: np.ndarray) -> np.ndarray:
        centre, matrix = unpack(theta)
        e = (y - centre) @ matrix.T
        return np.sqrt(np.einsum("ij,ij->i", e, e)) - 1.0

    with np.errstate(all="ignore"):
        result = scipy.optimize.least_squares(residuals, theta0, method="lm", xtol=1e-12, ftol=1e-12)
    centre, matrix = unpack(result.x)
    shape = matrix.T @ matrix
    if not (np.all(np.isfinite(shape)) and np.all(np.isfinite(centre)) and np.linalg.eigvalsh(shape)[0] > 0):
        raise NotAnEllipsoidError(
            "the radius-fixed fit did not converge to an ellipsoid; check the known field magnitude and its unit"
        )
    return Ellipsoid(centre=shift + scale * centre, shape=shape / scale**2)
