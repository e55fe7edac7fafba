"""No correction: the raw readings as they are, only scaled (the model of a calibrated sensor).

Many IMUs calibrate their magnetometer in the factory or in their own firmware (BROAD's
sensor, a phone, an autopilot that applies its stored offsets before logging): the raw
magnitude is already constant to within the noise. Any fit to such data can only add
its own errors in the directions the recording missed, so the honest answer is to
leave the readings alone. :class:`IdentityCalibrator` is that answer as a model — the
offset held at zero and one common scale — so ``--method auto`` can choose it when no
richer model predicts the data better.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..model import Calibration
from .accumulate import sample_moments
from .base import BaseCalibrator, as_fit_samples
from .checks import check_calibration, check_ellipsoid
from .forms import resolve_units
from .known_radius import check_known_radius
from .quadric import Ellipsoid, check_spread

__all__ = ["IdentityCalibrator"]


class IdentityCalibrator(BaseCalibrator):
    """Leave the readings as they are: ``b = 0`` and ``K = (F / r) I`` (one parameter).

    Parameters
    ----------
    field_strength : float, optional
        Radius the calibrated field should have, in ``units``. Default: 1 (normalised).
    units : str, optional
        Unit of the calibrated output (default ``"normalised"``, or ``raw_units`` with
        ``field_strength``).
    raw_units : str, default "counts"
        Unit of the raw samples.
    known_radius : float, optional
        The field magnitude in raw units: the scale is then fixed by it, not fitted.

    Attributes
    ----------
    calibration_ : Calibration
    radius_ : float
        The raw field's radius: the RMS magnitude of the samples (or ``known_radius``).
    n_samples_ : int
    inlier_mask_ : ndarray of bool
        Every sample (nothing is set aside).

    Examples
    --------
    >>> u = np.random.default_rng(0).normal(size=(100, 3))
    >>> cal = IdentityCalibrator().fit(45.0 * u / np.linalg.norm(u, axis=1, keepdims=True)).calibration_
    >>> cal.hard_iron_offset, round(float(cal.soft_iron_matrix[0, 0]) * 45.0, 12)
    (array([0., 0., 0.]), 1.0)
    """

    def __init__(
        self,
        *,
        field_strength: float | None = None,
        units: str | None = None,
        raw_units: str = "counts",
        known_radius: float | None = None,
    ) -> None:
        self.field_strength = field_strength
        self.units = units
        self.raw_units = raw_units
        self.known_radius = known_radius

    def fit(self, samples: Any, *, moments: Any = None) -> IdentityCalibrator:
        """Measure the raw field's radius (RMS magnitude) of ``samples`` (N×3); returns ``self``.

        ``moments`` (those of a whole log of which ``samples`` is a thinned copy) give the
        RMS magnitude of every row.
        """
        self._forget()
        x, sample_moments_ = sample_moments(samples) if moments is None else (as_fit_samples(samples), moments)
        # Constant magnitude on samples in a plane (or on a line) does not show the sensor is
        # calibrated: an offset along the missing direction would look the same.
        check_spread(sample_moments_)
        if self.known_radius is not None:
            radius = check_known_radius(self.known_radius)
            method = f"identity/known-radius-{radius:.6g}"
        else:
            radius = float(np.sqrt(sample_moments_.mean_square_norm))
            method = "identity/scale"
        strength, units = resolve_units(self.field_strength, self.units, self.raw_units)
        ellipsoid = Ellipsoid(np.zeros(3), np.eye(3) / radius**2)
        check_ellipsoid(ellipsoid, self.raw_units)
        calibration = Calibration(
            hard_iron_offset=np.zeros(3),
            soft_iron_matrix=(strength / radius) * np.eye(3),
            field_strength=strength,
            units=units,
            raw_units=self.raw_units,
            method=method,
        )
        check_calibration(calibration)
        self.calibration_ = calibration
        self.radius_ = float(radius)
        self.n_samples_ = int(x.shape[0]) if moments is None else int(moments.count)
        self.inlier_mask_ = np.ones(x.shape[0], dtype=bool)
        return self
