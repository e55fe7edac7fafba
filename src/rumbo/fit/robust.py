"""Robust fitting: iteratively re-weighted least squares on the radial residual.

A sample taken near a magnet, a steel table or a current-carrying wire does not lie on
the ellipsoid of the undisturbed field. Ordinary least squares lets such samples pull the
fit; an M-estimator down-weights them. Each iteration

1. computes each sample's radial residual ``r = sqrt((x - c)^T A (x - c)) - 1`` against
   the current ellipsoid (the relative error of the calibrated field's magnitude),
2. scales it by a robust spread ``s = 1.4826 · median |r|`` (the standard deviation
   for Gaussian noise, unaffected by a minority of outliers),
3. turns ``z = r / s`` into weights with the chosen loss, and
4. refits the algebraic ellipsoid from the weighted moments ``Σ w v(x) v(x)^T`` (the
   :class:`~rumbo.fit.moments.DesignMoments` of ``x`` with weights ``w``).

Losses (Holland & Welsch 1977 tuning constants, 95 % efficiency for Gaussian noise):

- ``"biweight"`` (Tukey): ``w = (1 - (z/4.685)²)²`` inside ``|z| < 4.685``, else 0. It
  rejects outright; it is redescending, so it starts from converged Huber weights.
- ``"huber"``: ``w = min(1, 1.345 / |z|)``; convex, never rejects.
- ``"cauchy"``: ``w = 1 / (1 + (z / 2.385)²)``.

For every loss the *rejected* samples are those beyond :data:`REJECTION_LIMIT` robust
standard deviations (the biweight's zero-weight limit), so ``rejected_fraction`` means
the same thing whichever loss was used.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable

import numpy as np

from ..errors import DegenerateDataError, InputError
from .moments import DesignMoments, design_matrix
from .quadric import Ellipsoid

__all__ = [
    "LOSSES",
    "REJECTION_LIMIT",
    "RobustFit",
    "radial_residuals",
    "robust_spread",
    "loss_weights",
    "robust_fit",
    "check_loss",
]

#: Loss names accepted by ``robust=`` and ``rumbo fit --robust``.
LOSSES = ("biweight", "huber", "cauchy")

#: Samples with ``|r| / s`` beyond this are counted as rejected (Tukey's 4.685).
REJECTION_LIMIT = 4.685

_TUNING = {"biweight": 4.685, "huber": 1.345, "cauchy": 2.385}
# Radial residuals are relative (1 = the whole field); below this the spread is
# floating-point noise of an exact fit, not a measurement.
_SPREAD_FLOOR = 1e-9


@dataclasses.dataclass(frozen=True, eq=False)
class RobustFit:
    """The outcome of :func:`robust_fit`.

    Attributes
    ----------
    ellipsoid : Ellipsoid
        The fitted ellipsoid (raw coordinates).
    weights : ndarray, shape (N,)
        Final weight of each sample, in [0, 1].
    inliers : ndarray of bool, shape (N,)
        Samples within :data:`REJECTION_LIMIT` robust standard deviations.
    spread : float
        Robust standard deviation of the radial residual (relative to the field).
    iterations : int
        Re-weighting iterations performed.
    """

    ellipsoid: Ellipsoid
    weights: np.ndarray
    inliers: np.ndarray
    spread: float
    iterations: int

    @property
    def rejected_fraction(self) -> float:
        """Share of samples rejected as not belonging to the ellipsoid."""
        return float(1.0 - np.count_nonzero(self.inliers) / self.inliers.size)


def radial_residuals(samples: np.ndarray, ellipsoid: Ellipsoid) -> np.ndarray:
    """``sqrt((x - c)^T A (x - c)) - 1`` for each sample: the calibrated magnitude's
    relative error.

    Examples
    --------
    >>> sphere = Ellipsoid(centre=np.zeros(3), shape=np.eye(3) / 4.0)
    >>> radial_residuals(np.array([[2.0, 0, 0], [0, 3.0, 0]]), sphere)
    array([0. , 0.5])
    """
    d = samples - ellipsoid.centre
    return np.sqrt(np.maximum(np.einsum("ij,jk,ik->i", d, ellipsoid.shape, d), 0.0)) - 1.0


def robust_spread(residuals: np.ndarray) -> float:
    """``1.4826 · median |r|``: the standard deviation of Gaussian residuals, unmoved by outliers."""
    return max(1.4826 * float(np.median(np.abs(residuals))), _SPREAD_FLOOR)


def loss_weights(z: np.ndarray, loss: str) -> np.ndarray:
    """IRLS weights ``ψ(z)/z`` of standardised residuals ``z`` for ``loss``.

    Examples
    --------
    >>> loss_weights(np.array([0.0, 1.0, 10.0]), "huber")
    array([1.    , 1.    , 0.1345])
    >>> loss_weights(np.array([0.0, 5.0]), "biweight")
    array([1., 0.])
    """
    c = _TUNING[loss]
    a = np.abs(z)
    if loss == "biweight":
        return np.where(a < c, (1.0 - (a / c) ** 2) ** 2, 0.0)
    if loss == "huber":
        return np.minimum(1.0, c / np.maximum(a, 1e-300))
    return 1.0 / (1.0 + (a / c) ** 2)


def check_loss(loss: object) -> str:
    """``loss`` if it names a loss; an :class:`~rumbo.errors.InputError` otherwise."""
    if loss not in LOSSES:
        raise InputError(f"robust must be None or one of {', '.join(LOSSES)}; got {loss!r}")
    return str(loss)


class _WeightedMoments:
    """Weighted moments of fixed samples: the design matrix is built once, each weighting
    costs one 10×N by N×10 product."""

    def __init__(self, samples: np.ndarray) -> None:
        self.shift = samples.mean(axis=0)
        y = samples - self.shift
        self.scale = float(np.sqrt(np.mean(np.einsum("ij,ij->i", y, y)))) or 1.0
        self.rows = np.ascontiguousarray(design_matrix(y / self.scale).T)  # 10×N: the fastest product

    def __call__(self, weights: np.ndarray) -> DesignMoments:
        scatter = (self.rows * weights) @ self.rows.T
        return DesignMoments(scatter=scatter, count=float(weights.sum()), shift=self.shift, scale=self.scale)


def _iterate(
    samples: np.ndarray,
    moments: _WeightedMoments,
    fit_moments: Callable[[DesignMoments], Ellipsoid],
    ellipsoid: Ellipsoid,
    loss: str,
    max_iterations: int,
    tolerance: float,
    min_samples: int,
) -> tuple[Ellipsoid, np.ndarray, float, int]:
    weights = np.ones(samples.shape[0])
    spread = robust_spread(radial_residuals(samples, ellipsoid))
    for iteration in range(1, max_iterations + 1):
        residuals = radial_residuals(samples, ellipsoid)
        spread = robust_spread(residuals)
        new_weights = loss_weights(residuals / spread, loss)
        if np.count_nonzero(new_weights) < min_samples:
            raise DegenerateDataError(
                f"the robust fit kept fewer than {min_samples} samples: most of the recording is disturbed; "
                "record again away from iron, magnets and wires"
            )
        ellipsoid = fit_moments(moments(new_weights))
        change = float(np.max(np.abs(new_weights - weights)))
        weights = new_weights
        if change < tolerance:
            return ellipsoid, weights, spread, iteration
    return ellipsoid, weights, spread, max_iterations


def robust_fit(
    samples: np.ndarray,
    fit_moments: Callable[[DesignMoments], Ellipsoid],
    *,
    loss: str = "biweight",
    max_iterations: int = 50,
    tolerance: float = 1e-3,
    min_samples: int = 10,
) -> RobustFit:
    """Fit ``fit_moments``'s model to ``samples`` (N×3) by iteratively re-weighted least squares.

    Parameters
    ----------
    samples : ndarray, shape (N, 3)
        Raw samples (already validated).
    fit_moments : callable
        One of the algebraic fits of :mod:`rumbo.fit.quadric` (moments → ellipsoid).
    loss : {"biweight", "huber", "cauchy"}
        The robust loss (see the module notes).
    max_iterations : int
        Upper bound on re-weightings per stage (the fit usually converges in under 20).
    tolerance : float
        Stop when no weight changes by more than this.
    min_samples : int
        Fewest samples with non-zero weight the fit accepts.

    Examples
    --------
    >>> from rumbo.fit.quadric import fit_full_moments
    >>> rng = np.random.default_rng(1)
    >>> u = rng.normal(size=(1000, 3))
    >>> x = 100.0 * u / np.linalg.norm(u, axis=1, keepdims=True) + [20.0, -5.0, 3.0]
    >>> x += rng.normal(0.0, 0.5, x.shape)
    >>> x[:100] *= 1.3                      # 10 % of the samples near a magnet
    >>> result = robust_fit(x, fit_full_moments)
    >>> np.round(result.ellipsoid.centre)
    array([20., -5.,  3.])
    >>> round(result.rejected_fraction, 2)
    0.1
    """
    loss = check_loss(loss)
    moments = _WeightedMoments(samples)
    ellipsoid = fit_moments(moments(np.ones(samples.shape[0])))
    iterations = 0
    if loss == "biweight":  # redescending: start it from the convex Huber solution
        ellipsoid, _, _, iterations = _iterate(
            samples, moments, fit_moments, ellipsoid, "huber", max_iterations, tolerance, min_samples
        )
    ellipsoid, weights, spread, more = _iterate(
        samples, moments, fit_moments, ellipsoid, loss, max_iterations, tolerance, min_samples
    )
    residuals = radial_residuals(samples, ellipsoid)
    spread = robust_spread(residuals)
    inliers = np.abs(residuals) / spread < REJECTION_LIMIT
    return RobustFit(ellipsoid=ellipsoid, weights=weights, inliers=inliers, spread=spread, iterations=iterations + more)
