"""Hard and soft iron: the best ellipsoid through the samples (the seed's second method)."""

from __future__ import annotations

from typing import Any

import numpy as np

from ..errors import InputError, NotAnEllipsoidError
from .accumulate import sample_moments
from .als import ALSFit, fit_als, fit_als_known_radius, parameter_covariance
from .base import MIN_SAMPLES, BaseCalibrator, as_fit_samples, fit_input, with_sensitivity
from .forms import MATRIX_FORMS, calibration_from_ellipsoid, resolve_units
from .known_radius import check_known_radius, fit_known_radius
from .moments import DIAGONAL_TERMS, DesignMoments
from .quadric import fit_diagonal_moments, fit_full_moments, fit_sphere_moments
from .refine import refine_ellipsoid
from .robust import check_loss, robust_fit

__all__ = ["EllipsoidCalibrator", "SHAPES", "OUTLIER_REJECTIONS", "ESTIMATORS", "check_estimator"]

SHAPES = ("full", "diagonal")
OUTLIER_REJECTIONS = (None, "magneto")
#: The algebraic estimators: adjusted least squares (bias-free, :mod:`rumbo.fit.als`, the
#: default) and Li & Griffiths' ellipsoid-specific least squares (:mod:`rumbo.fit.quadric`,
#: Magneto's and the seed's family, biased by the noise on partial coverage).
ESTIMATORS = ("als", "li-griffiths")


def _als_or(specific, form: str):
    """ALS for the re-weighting's iterations, Li & Griffiths' ellipsoid-specific fit where ALS
    finds no ellipsoid (disturbed samples still in): the weights need an ellipsoid to start from."""

    def fit(moments: DesignMoments) -> Any:
        try:
            return fit_als(moments, form).ellipsoid
        except NotAnEllipsoidError:
            return specific(moments)

    return fit


def check_estimator(estimator: str, refine: bool) -> str:
    """``estimator`` if it is one of :data:`ESTIMATORS` and goes with ``refine``."""
    if estimator not in ESTIMATORS:
        raise InputError(f"estimator must be one of {', '.join(ESTIMATORS)}; got {estimator!r}")
    if refine and estimator == "als":
        raise InputError(
            "refine applies to the li-griffiths estimator: the default estimator (als) is already free of the "
            "noise's bias, and the radial refinement adds a bias of its own on partial coverage; drop --refine, "
            "or give --estimator li-griffiths with it"
        )
    return estimator


def magneto_inliers(samples: np.ndarray, sigma: float) -> np.ndarray:
    """Magneto 1.4's rule: keep samples whose raw length is within ``sigma`` standard
    deviations of the mean raw length."""
    lengths = np.linalg.norm(samples, axis=1)
    spread = lengths.std()
    if spread == 0:
        return np.ones(len(samples), dtype=bool)
    return np.abs(lengths - lengths.mean()) / spread <= sigma


class EllipsoidCalibrator(BaseCalibrator):
    """Fit an ellipsoid and map it onto a sphere: hard iron ``b`` and soft iron ``K``.

    The fit is adjusted least squares (:mod:`rumbo.fit.als`): the algebraic fit with the
    noise's bias removed, the noise variance estimated from the data. Li & Griffiths'
    ellipsoid-specific least squares (the family of Barraud's algorithm that the seed used,
    and Magneto's) is ``estimator="li-griffiths"``.

    Parameters
    ----------
    shape : {"full", "diagonal"}, default "full"
        ``"full"``: 9 parameters (offset, scales, cross-axis terms). ``"diagonal"``:
        offset and one scale per axis (6 parameters), for sensors whose axes are
        orthogonal.
    matrix : {"symmetric", "cholesky"}, default "symmetric"
        Form of ``K`` (see :mod:`rumbo.fit.forms`): the symmetric root adds no rotation;
        ``"cholesky"`` is the seed's upper-triangular form, which rotates the sensor frame.
    field_strength : float, optional
        Radius of the calibrated sphere in ``units``. Default: 1 (the seed's unit sphere).
    units : str, optional
        Unit of the calibrated output (default ``"normalised"``, or ``raw_units`` when
        ``field_strength`` is given).
    raw_units : str, default "counts"
        Unit of the raw samples, recorded in the calibration.
    estimator : {"als", "li-griffiths"}, default "als"
        The algebraic estimator (:data:`ESTIMATORS`).
    refine : bool, default False
        With ``estimator="li-griffiths"`` only: follow the fit with a geometric
        (radial-residual) Levenberg–Marquardt refinement. On partial coverage the radial
        residual is biased too; the default estimator needs no refinement.
    outlier_rejection : {None, "magneto"}, default None
        ``"magneto"``: before fitting, drop samples whose raw length is more than
        ``rejection_sigma`` standard deviations from the mean (Magneto 1.4's rule).
    rejection_sigma : float, default 2.0
        Threshold of ``outlier_rejection``.
    robust : {None, "biweight", "huber", "cauchy"}, default None
        Fit by iteratively re-weighted least squares with this loss on the radial
        residual (:mod:`rumbo.fit.robust`), down-weighting samples taken near iron,
        magnets or wires; ``rejected_fraction_`` reports the share set aside.
    known_radius : float, optional
        The field magnitude in *raw* units (e.g. the World Magnetic Model's 23.06 µT for
        a log in µT): the geometric fit then holds the ellipsoid's geometric-mean radius
        ``det(A)^(-1/6)`` at this value (:mod:`rumbo.fit.known_radius`), which resolves
        the offset/scale confounding of partial coverage. Implies a geometric fit.

    Attributes
    ----------
    calibration_ : Calibration
        The fitted calibration.
    centre_ : ndarray, shape (3,)
        Centre of the fitted ellipsoid (= ``calibration_.hard_iron_offset``).
    shape_matrix_ : ndarray, shape (3, 3)
        ``A`` in ``(m - b)^T A (m - b) = 1``.
    inlier_mask_ : ndarray of bool, shape (N,)
        Samples used by the fit.
    n_samples_ : int
        Number of samples used.
    rejected_fraction_ : float
        Share of the samples set aside (by ``outlier_rejection`` or ``robust``).
    condition_number_ : float
        Condition number of the centred design scatter matrix (large: poorly determined).
    rotation_deg_ : float
        Rotation that ``K`` applies on top of its symmetric part (0 for ``"symmetric"``).

    Examples
    --------
    >>> from rumbo.sim import Magnetometer, simulate_recording
    >>> sensor = Magnetometer(hard_iron=[33.0, -120.0, 5.0], scale=[1.0, 1.05, 0.9], noise=0.5)
    >>> rec = simulate_recording(sensor, n=2000, seed=3)
    >>> fit = EllipsoidCalibrator().fit(rec.magnetometer)
    >>> np.round(fit.calibration_.hard_iron_offset)
    array([  33., -120.,    5.])
    >>> radius = np.linalg.norm(fit.transform(rec.magnetometer), axis=1)
    >>> bool(abs(radius.mean() - 1.0) < 1e-3)
    True
    """

    def __init__(
        self,
        *,
        shape: str = "full",
        matrix: str = "symmetric",
        estimator: str = "als",
        field_strength: float | None = None,
        units: str | None = None,
        raw_units: str = "counts",
        refine: bool = False,
        outlier_rejection: str | None = None,
        rejection_sigma: float = 2.0,
        robust: str | None = None,
        known_radius: float | None = None,
    ) -> None:
        self.shape = shape
        self.matrix = matrix
        self.estimator = estimator
        self.field_strength = field_strength
        self.units = units
        self.raw_units = raw_units
        self.refine = refine
        self.outlier_rejection = outlier_rejection
        self.rejection_sigma = rejection_sigma
        self.robust = robust
        self.known_radius = known_radius

    def _check_settings(self) -> None:
        if self.shape not in SHAPES:
            raise InputError(f"shape must be one of {', '.join(SHAPES)}; got {self.shape!r}")
        if self.matrix not in MATRIX_FORMS:
            raise InputError(f"matrix must be one of {', '.join(MATRIX_FORMS)}; got {self.matrix!r}")
        if self.outlier_rejection not in OUTLIER_REJECTIONS:
            raise InputError(f"outlier_rejection must be None or 'magneto'; got {self.outlier_rejection!r}")
        if not (isinstance(self.rejection_sigma, (int, float)) and self.rejection_sigma > 0):
            raise InputError(f"rejection_sigma must be a positive number; got {self.rejection_sigma!r}")
        check_estimator(self.estimator, self.refine)
        if self.robust is not None:
            check_loss(self.robust)
        if self.known_radius is not None:
            check_known_radius(self.known_radius)

    def fit(self, samples: Any, *, moments: DesignMoments | None = None) -> EllipsoidCalibrator:
        """Fit the ellipsoid to raw samples (N×3); returns ``self``.

        ``moments``: the moments of a whole log of which ``samples`` is a thinned copy (see
        :mod:`rumbo.io.stream`); the algebraic fit then uses them, and the refinement and
        the reported inliers use ``samples``.
        """
        self._forget()
        samples, raw_units, sensitivity = fit_input(samples, self.raw_units)
        self._check_settings()
        plain = self.outlier_rejection is None and self.robust is None
        if moments is not None and not plain:
            raise InputError("outlier_rejection and robust need every sample; fit the samples, not their moments")
        # The plain fit reads the samples once (the moment kernel); the others need them all.
        if moments is None:
            x, moments = sample_moments(samples) if plain else (as_fit_samples(samples), None)
        else:
            x = as_fit_samples(samples)
        strength, units = resolve_units(self.field_strength, self.units, raw_units)
        inliers = np.ones(x.shape[0], dtype=bool)
        if self.outlier_rejection == "magneto":
            inliers = magneto_inliers(x, float(self.rejection_sigma))
        used = x if plain else x[inliers]
        if used.shape[0] < MIN_SAMPLES:
            raise InputError(
                f"only {used.shape[0]} samples remain after outlier rejection; at least {MIN_SAMPLES} are needed"
            )
        diagonal = self.shape == "diagonal"
        form = "diagonal" if diagonal else "full"
        als = self.estimator == "als"
        specific = fit_diagonal_moments if diagonal else fit_full_moments
        fit_moments = _als_or(specific, form) if als else specific
        if self.robust is not None:
            robust = robust_fit(used, fit_moments, loss=self.robust, min_samples=MIN_SAMPLES)
            inliers[np.flatnonzero(inliers)[~robust.inliers]] = False
            used = x[inliers]
            moments = DesignMoments.from_samples(used)
            ellipsoid = robust.ellipsoid
        else:
            moments = moments if plain else DesignMoments.from_samples(used)
        fitted: ALSFit | None = None
        if als:
            # The re-weighting's weights depend on the noise, so the estimate is the plain
            # (unit-weight) fit of the samples it kept.
            fitted = (
                fit_als(moments, form)
                if self.known_radius is None
                else fit_als_known_radius(moments, self.known_radius, form)
            )
            ellipsoid = fitted.ellipsoid
        elif self.robust is None:
            try:
                ellipsoid = fit_moments(moments)
            except NotAnEllipsoidError:
                if self.known_radius is None:
                    raise
                ellipsoid = fit_sphere_moments(moments)  # a start only: the radius-fixed fit follows
        method = f"{'diagonal' if diagonal else 'ellipsoid'}/{self.estimator}"
        if self.robust is not None:
            method += f"/robust-{self.robust}"
        if self.known_radius is not None:
            if not als:
                ellipsoid = fit_known_radius(used, ellipsoid, self.known_radius, diagonal=diagonal)
            method += f"{'' if als else '+geometric'}/known-radius-{self.known_radius:.6g}"
        elif self.refine:
            ellipsoid = refine_ellipsoid(used, ellipsoid, diagonal=diagonal)
            method += "+geometric"
        if self.outlier_rejection:
            method += f"/{self.outlier_rejection}-{self.rejection_sigma:g}sigma"
        method += f"/{self.matrix}"
        self.calibration_ = calibration_from_ellipsoid(
            ellipsoid, form=self.matrix, field_strength=strength, units=units, raw_units=raw_units, method=method
        )
        self.calibration_ = with_sensitivity(self.calibration_, sensitivity)
        centred = moments.centred().scatter
        terms = np.array(DIAGONAL_TERMS) if diagonal else np.arange(10)
        self.centre_ = ellipsoid.centre
        self.shape_matrix_ = ellipsoid.shape
        self.inlier_mask_ = inliers
        self.n_samples_ = int(moments.count) if plain else int(used.shape[0])
        self.rejected_fraction_ = float(1.0 - used.shape[0] / x.shape[0])
        self.condition_number_ = float(np.linalg.cond(centred[np.ix_(terms, terms)]))
        self.rotation_deg_ = self.calibration_.rotation_deg
        self.noise_std_ = None if fitted is None else fitted.noise_std
        self.parameter_covariance_ = None if fitted is None else parameter_covariance(fitted)
        return self
