"""Hard iron only: the best sphere through the samples."""

from __future__ import annotations

from typing import Any

import numpy as np

from ..errors import InputError
from .accumulate import sample_moments
from .als import ALSFit, fit_als, fit_als_known_radius, parameter_covariance
from .base import MIN_SAMPLES, BaseCalibrator, as_fit_samples, fit_input, with_sensitivity
from .ellipsoid import check_estimator
from .forms import calibration_from_ellipsoid, resolve_units
from .known_radius import check_known_radius, fit_known_radius
from .moments import DesignMoments
from .quadric import fit_sphere_moments
from .refine import refine_ellipsoid
from .robust import check_loss, robust_fit

__all__ = ["SphereCalibrator"]


class SphereCalibrator(BaseCalibrator):
    """Fit a sphere: the hard-iron offset and one common scale (4 parameters).

    The right model when the sensor's axes are already well matched (a factory-
    calibrated IMU) or when the data cover too few directions for a full ellipsoid.

    Parameters
    ----------
    field_strength : float, optional
        Radius the calibrated field should have, in ``units``. Default: 1 (normalised).
    units : str, optional
        Unit of the calibrated output. Default: ``"normalised"``, or ``raw_units`` when
        ``field_strength`` is given.
    raw_units : str, default "counts"
        Unit of the raw samples, recorded in the calibration.
    estimator : {"als", "li-griffiths"}, default "als"
        ``"als"``: adjusted least squares, free of the noise's bias (:mod:`rumbo.fit.als`);
        ``"li-griffiths"``: plain linear least squares (the name of its family, for symmetry
        with the ellipsoid).
    refine : bool, default False
        With ``estimator="li-griffiths"`` only: follow the linear fit with a geometric
        (radial-residual) refinement.
    robust : {None, "biweight", "huber", "cauchy"}, default None
        Fit by iteratively re-weighted least squares with this loss on the radial
        residual (:mod:`rumbo.fit.robust`).
    known_radius : float, optional
        The field magnitude in *raw* units (from the World Magnetic Model for a log in a
        physical unit): the radius is held at this value and only the offset is fitted,
        geometrically (:mod:`rumbo.fit.known_radius`).

    Attributes
    ----------
    calibration_ : Calibration
        The fitted calibration, ``K = (F / r) I``.
    radius_ : float
        Radius of the fitted sphere in raw units.
    n_samples_ : int
        Number of samples used.
    inlier_mask_ : ndarray of bool, shape (N,)
        Samples used by the fit.
    rejected_fraction_ : float
        Share of the samples set aside by ``robust``.

    Examples
    --------
    >>> from rumbo.sim import simulate_recording, Magnetometer
    >>> rec = simulate_recording(Magnetometer(hard_iron=[30.0, -120.0, 5.0], noise=0.5), n=500, seed=1)
    >>> cal = SphereCalibrator().fit(rec.magnetometer).calibration_
    >>> np.round(cal.hard_iron_offset)
    array([  30., -120.,    5.])
    """

    def __init__(
        self,
        *,
        field_strength: float | None = None,
        units: str | None = None,
        raw_units: str = "counts",
        estimator: str = "als",
        refine: bool = False,
        robust: str | None = None,
        known_radius: float | None = None,
    ) -> None:
        self.field_strength = field_strength
        self.units = units
        self.raw_units = raw_units
        self.estimator = estimator
        self.refine = refine
        self.robust = robust
        self.known_radius = known_radius

    def fit(self, samples: Any, *, moments: DesignMoments | None = None) -> SphereCalibrator:
        """Fit the sphere to raw samples (N×3); returns ``self``.

        ``moments``: those of a whole log of which ``samples`` is a thinned copy, as in
        :meth:`EllipsoidCalibrator.fit <rumbo.fit.ellipsoid.EllipsoidCalibrator.fit>`.
        """
        self._forget()
        samples, raw_units, sensitivity = fit_input(samples, self.raw_units)
        if self.known_radius is not None:
            check_known_radius(self.known_radius)
        if moments is not None and self.robust is not None:
            raise InputError("robust needs every sample; fit the samples, not their moments")
        # The plain fit reads the samples once (the moment kernel); the robust one needs them all.
        if moments is None:
            x, moments = sample_moments(samples) if self.robust is None else (as_fit_samples(samples), None)
        else:
            x = as_fit_samples(samples)
        check_estimator(self.estimator, self.refine)
        strength, units = resolve_units(self.field_strength, self.units, raw_units)
        inliers = np.ones(x.shape[0], dtype=bool)
        als = self.estimator == "als"
        fit_moments = (lambda data: fit_als(data, "sphere").ellipsoid) if als else fit_sphere_moments
        method = f"sphere/{self.estimator}"
        if self.robust is not None:
            robust = robust_fit(x, fit_moments, loss=check_loss(self.robust), min_samples=MIN_SAMPLES)
            ellipsoid, inliers = robust.ellipsoid, robust.inliers
            moments = DesignMoments.from_samples(x[inliers])  # the estimate is the plain fit of the kept samples
            method += f"/robust-{self.robust}"
        fitted: ALSFit | None = None
        if als:
            fitted = (
                fit_als(moments, "sphere")
                if self.known_radius is None
                else fit_als_known_radius(moments, self.known_radius, "sphere")
            )
            ellipsoid = fitted.ellipsoid
        elif self.robust is None:
            ellipsoid = fit_sphere_moments(moments)
        if self.known_radius is not None:
            if not als:
                ellipsoid = fit_known_radius(x[inliers], ellipsoid, self.known_radius, sphere=True)
            method += f"{'' if als else '+geometric'}/known-radius-{self.known_radius:.6g}"
        elif self.refine:
            ellipsoid = refine_ellipsoid(x[inliers], ellipsoid, sphere=True)
            method += "+geometric"
        self.calibration_ = calibration_from_ellipsoid(
            ellipsoid, form="symmetric", field_strength=strength, units=units, raw_units=raw_units, method=method
        )
        self.calibration_ = with_sensitivity(self.calibration_, sensitivity)
        self.radius_ = float(1.0 / np.sqrt(ellipsoid.shape[0, 0]))
        self.n_samples_ = int(np.count_nonzero(inliers)) if moments is None else int(moments.count)
        self.inlier_mask_ = inliers
        self.rejected_fraction_ = float(1.0 - np.count_nonzero(inliers) / x.shape[0])
        self.noise_std_ = None if fitted is None else fitted.noise_std
        self.parameter_covariance_ = None if fitted is None else parameter_covariance(fitted)
        return self
