"""How well the data determine a calibration: the covariance of its parameters.

Parameters are ``θ = (b, U)``: the hard-iron offset ``b`` (raw units) and the six upper-
triangular entries of ``U`` with ``U^T U = A``, the ellipsoid's shape
(``(x - b)^T A (x - b) = 1``). Their covariance comes from

- **the estimator itself** when it has one (:func:`fit_uncertainty`): the adjusted
  least squares fit's first-order covariance from its sums, noise estimate included
  (:func:`rumbo.fit.als.parameter_covariance`), which covers the true error in the Monte
  Carlo of ``tests/assess/test_uncertainty_coverage.py``; or

- **the Jacobian** of the geometric (radial) residual ``r = |U (x - b)| - 1`` at the
  fit: ``Σ = s² (J^T J)^{-1}`` with ``s²`` the residual variance (Gauss–Newton; exact to
  first order for Gaussian noise, and cheap), or
- **a bootstrap**: refit on resampled logs and take the spread of ``θ`` (slower, makes no
  linearity assumption and includes the algebraic fit's own behaviour).

What that covariance means for heading is :func:`rumbo.assess.uncertainty.expected_heading_error`.
A covariance whose offset error exceeds :data:`TRUST_LIMIT_PERCENT` of the field is not
trusted: the coverage does not determine the model, the first-order covariance no longer
covers the error, and no small number is printed for it.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np

from .._validate import as_vectors
from ..errors import DegenerateDataError, RumboError
from ..model import Calibration
from .models import model as model_named

__all__ = [
    "Uncertainty",
    "fit_uncertainty",
    "parameter_covariance",
    "bootstrap_covariance",
    "TRUST_LIMIT_PERCENT",
    "UPPER",
]

#: Largest offset standard error, in percent of the field, for which a covariance is
#: trusted (beyond it the Monte Carlo coverage of the first-order estimate degrades).
TRUST_LIMIT_PERCENT = 2.0

#: Positions of ``U``'s upper triangle within ``θ[3:]``.
UPPER = np.triu_indices(3)
_DIAGONAL = np.array([3, 6, 8])  # positions of U's diagonal within θ


@dataclasses.dataclass(frozen=True, eq=False)
class Uncertainty:
    """Covariance of ``θ = (b, U upper)`` (9 values) and what it says about the offset.

    Attributes
    ----------
    parameters : ndarray, shape (9,)
        ``θ`` at the fit.
    covariance : ndarray, shape (9, 9)
        Its covariance (singular for the sphere and diagonal models, whose ``U`` is constrained).
    offset_std : ndarray, shape (3,)
        Standard error of each offset component, raw units.
    field_radius : float
        Radius of the fitted ellipsoid (geometric mean of its semi-axes), raw units.
    residual_std : float
        Standard deviation of the radial residual, relative to the field.
    n_samples : int
        Samples the estimate rests on.
    method : str
        ``"als"`` (the estimator's own), ``"sandwich"`` (the motion fit's own, robust to
        pairs sharing samples), ``"jacobian"`` or ``"bootstrap"``.
    """

    parameters: np.ndarray
    covariance: np.ndarray
    offset_std: np.ndarray
    field_radius: float
    residual_std: float
    n_samples: int
    method: str

    @property
    def offset_std_percent(self) -> float:
        """Largest offset standard error in percent of the field radius."""
        return float(100.0 * self.offset_std.max() / self.field_radius)

    @property
    def trusted(self) -> bool:
        """Whether the data determine the model well enough for this covariance to hold
        (offset error within :data:`TRUST_LIMIT_PERCENT` of the field)."""
        return bool(np.isfinite(self.offset_std_percent) and self.offset_std_percent <= TRUST_LIMIT_PERCENT)

    def to_dict(self) -> dict[str, Any]:
        return {
            "method": self.method,
            "offset_std": self.offset_std.tolist(),
            "offset_std_percent": self.offset_std_percent,
            "trusted": self.trusted,
            "residual_std": self.residual_std,
            "n_samples": self.n_samples,
        }


def _theta(calibration: Calibration) -> np.ndarray:
    k = calibration.soft_iron_matrix / calibration.field_strength
    upper = np.linalg.cholesky(k.T @ k).T
    return np.concatenate([calibration.hard_iron_offset, upper[UPPER]])


def _unpack(theta: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    upper = np.zeros((3, 3))
    upper[UPPER] = theta[3:]
    return theta[:3], upper


def _jacobian(samples: np.ndarray, theta: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Radial residuals and their Jacobian with respect to the 9 values of ``θ``."""
    centre, upper = _unpack(theta)
    d = samples - centre
    e = d @ upper.T
    norm = np.linalg.norm(e, axis=1)
    unit = e / np.where(norm > 0, norm, 1.0)[:, None]
    columns = [-(unit @ upper), np.column_stack([unit[:, j] * d[:, k] for j, k in zip(*UPPER)])]
    return norm - 1.0, np.hstack(columns)


def _reduction(shape: str) -> np.ndarray:
    """``M`` (9×p) with ``θ = M φ`` for the free parameters ``φ`` of a model's ``shape``
    (:attr:`rumbo.fit.models.Model.shape`)."""
    if shape == "full":
        return np.eye(9)
    if shape == "identity":  # the offset is held at zero: one common scale is free
        return np.eye(9)[:, _DIAGONAL].sum(axis=1, keepdims=True)
    columns = [np.eye(9)[:, i] for i in range(3)]
    if shape == "diagonal":
        columns += [np.eye(9)[:, i] for i in _DIAGONAL]
    else:
        columns.append(np.eye(9)[:, _DIAGONAL].sum(axis=1))
    return np.column_stack(columns)


def _volume_preserving(theta: np.ndarray, reduction: np.ndarray) -> np.ndarray:
    """Basis of the free parameters' directions that keep ``ln det U`` (the radius) fixed."""
    gradient = np.zeros(9)
    gradient[_DIAGONAL] = 1.0 / theta[_DIAGONAL]
    _, _, vt = np.linalg.svd((gradient @ reduction)[None, :])
    return vt[1:].T


def _summary(theta: np.ndarray, covariance: np.ndarray, residual_std: float, n: int, method: str) -> Uncertainty:
    _, upper = _unpack(theta)
    radius = float(abs(np.prod(np.diag(upper))) ** (-1.0 / 3.0))
    return Uncertainty(
        parameters=theta,
        covariance=covariance,
        offset_std=np.sqrt(np.maximum(np.diag(covariance)[:3], 0.0)),
        field_radius=radius,
        residual_std=residual_std,
        n_samples=n,
        method=method,
    )


def fit_uncertainty(calibrator: Any, samples: Any, *, model: str, fixed_radius: bool = False) -> Uncertainty:
    """The uncertainty of a fitted calibrator on the raw ``samples`` it used: its estimator's
    own covariance when it has one (``parameter_covariance_``, the adjusted least squares
    fit's), else the radial residual's Jacobian (:func:`parameter_covariance`)."""
    own = getattr(calibrator, "parameter_covariance_", None)
    if own is None:
        return parameter_covariance(samples, calibrator._check_fitted(), model=model, fixed_radius=fixed_radius)
    x = as_vectors(samples, "samples", min_samples=10)
    theta, covariance = own
    residuals, _ = _jacobian(x, _theta(calibrator._check_fitted()))
    method = getattr(calibrator, "covariance_method_", "als")
    return _summary(theta, covariance, float(residuals.std()), int(x.shape[0]), method)


def parameter_covariance(
    samples: Any, calibration: Calibration, *, model: str = "ellipsoid", fixed_radius: bool = False
) -> Uncertainty:
    """Covariance of the calibration's parameters from the geometric residual's Jacobian.

    ``samples`` are the raw samples the fit used (inliers only, for a robust fit);
    ``model`` names the fitted model (:data:`rumbo.fit.models.MODELS`).
    ``fixed_radius``: the fit held the geometric-mean radius at a known value
    (``known_radius``), so the parameters move only where ``det U`` stays constant.

    Examples
    --------
    >>> from rumbo.sim import Magnetometer, simulate_recording
    >>> from rumbo.fit import EllipsoidCalibrator
    >>> rec = simulate_recording(Magnetometer(hard_iron=[30.0, 0.0, 0.0], noise=0.23), n=1000, seed=0)
    >>> fit = EllipsoidCalibrator().fit(rec.magnetometer)
    >>> u = parameter_covariance(rec.magnetometer, fit.calibration_)
    >>> bool(0.005 < u.offset_std[0] < 0.02)   # ≈ σ·sqrt(3/N)·(1+…) for 0.23 noise, N = 1000
    True
    """
    shape = model_named(model).shape
    x = as_vectors(samples, "samples", min_samples=10)
    theta = _theta(calibration)
    residuals, jacobian = _jacobian(x, theta)
    reduction = _reduction(shape)
    if fixed_radius:
        reduction = reduction @ _volume_preserving(theta, reduction)
    reduced = jacobian @ reduction
    dof = x.shape[0] - reduction.shape[1]
    variance = float(residuals @ residuals / max(dof, 1))
    information = reduced.T @ reduced
    try:
        inverse = np.linalg.inv(information)
    except np.linalg.LinAlgError:
        inverse = np.full_like(information, np.inf)
    covariance = variance * reduction @ inverse @ reduction.T
    return _summary(theta, covariance, float(np.sqrt(variance)), int(x.shape[0]), "jacobian")


def bootstrap_covariance(samples: Any, calibrator: Any, *, resamples: int = 100, seed: int = 0) -> Uncertainty:
    """Covariance of the parameters by refitting ``calibrator``'s settings on ``resamples``
    logs drawn with replacement from ``samples`` (``calibrator`` must be fitted on them).

    Resamples that cannot be fitted are skipped; if fewer than half (or 10) succeed, the
    fit is unstable and :class:`~rumbo.errors.DegenerateDataError` says so."""
    x = as_vectors(samples, "samples", min_samples=10)
    reference = calibrator._check_fitted()
    rng = np.random.default_rng(seed)
    clone = type(calibrator)(**calibrator.get_params())
    thetas = []
    for _ in range(int(resamples)):
        pick = rng.integers(0, x.shape[0], x.shape[0])
        try:
            thetas.append(_theta(clone.fit(x[pick]).calibration_))
        except RumboError:  # this resample cannot be fitted: count it, keep going
            continue
    if len(thetas) < max(10, int(resamples) // 2):
        raise DegenerateDataError(
            f"the fit is unstable: only {len(thetas)} of {int(resamples)} resampled logs could be fitted; "
            "record a fuller sweep (or use --uncertainty jacobian)"
        )
    draws = np.array(thetas)
    theta = _theta(reference)
    residuals, _ = _jacobian(x, theta)
    return _summary(theta, np.cov(draws.T), float(residuals.std()), int(x.shape[0]), "bootstrap")
