"""From a fitted ellipsoid to a calibration: the soft-iron matrix forms.

The ellipsoid ``(m - b)^T A (m - b) = 1`` fixes only ``A = K^T K / F²``; any rotation
``Q K`` fits equally well. Two choices of ``K`` are offered:

- ``"symmetric"``: ``K = F A^{1/2}``, the unique symmetric positive-definite root. It adds
  no rotation of its own, so the calibrated frame stays as close as possible to the
  sensor frame.
- ``"cholesky"``: ``K = F U`` with ``U`` upper triangular and ``U^T U = A``, the seed's
  second method (Barraud's code). It rotates the sensor frame by an angle that depends on
  the distortion (``Calibration.rotation_deg`` reports it).
"""

from __future__ import annotations

import numpy as np

from ..errors import InputError
from ..model import Calibration
from .checks import check_calibration, check_ellipsoid
from .quadric import Ellipsoid

__all__ = ["MATRIX_FORMS", "soft_iron_from_shape", "calibration_from_ellipsoid", "resolve_units"]

MATRIX_FORMS = ("symmetric", "cholesky")


def soft_iron_from_shape(shape: np.ndarray, form: str) -> np.ndarray:
    """``K`` with ``K^T K = shape`` in the requested ``form``."""
    if form == "symmetric":
        eigenvalues, eigenvectors = np.linalg.eigh(shape)
        return (eigenvectors * np.sqrt(eigenvalues)) @ eigenvectors.T
    if form == "cholesky":
        return np.linalg.cholesky(shape).T
    raise InputError(f"matrix must be one of {', '.join(MATRIX_FORMS)}; got {form!r}")


def resolve_units(field_strength: float | None, units: str | None, raw_units: str) -> tuple[float, str]:
    """The target field strength and output unit implied by a calibrator's settings."""
    if field_strength is None:
        return 1.0, units or "normalised"
    strength = float(field_strength)
    if not (np.isfinite(strength) and strength > 0):
        raise InputError(f"field_strength must be a positive number; got {field_strength!r}")
    return strength, units or raw_units


def calibration_from_ellipsoid(
    ellipsoid: Ellipsoid,
    *,
    form: str,
    field_strength: float,
    units: str,
    raw_units: str,
    method: str,
) -> Calibration:
    """The calibration mapping ``ellipsoid`` onto a sphere of radius ``field_strength``,
    after the checks of :mod:`rumbo.fit.checks`."""
    check_ellipsoid(ellipsoid, raw_units)
    matrix = field_strength * soft_iron_from_shape(ellipsoid.shape, form)
    calibration = Calibration(
        hard_iron_offset=ellipsoid.centre,
        soft_iron_matrix=matrix,
        field_strength=field_strength,
        units=units,
        raw_units=raw_units,
        method=method,
    )
    check_calibration(calibration)
    return calibration
