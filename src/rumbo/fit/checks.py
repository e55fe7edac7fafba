"""Checks every fitted result passes before a calibrator returns it.

A fit can finish and still be wrong: a quadric that is not an ellipsoid, a matrix that
mirrors the frame (``magyc``'s Fang fit does this in 1 to 4 runs out of 5), values that
overflowed, or a field strength no Earth field has. Each check raises a specific
:class:`~rumbo.errors.RumboError` whose message names the cause and what to do.
"""

from __future__ import annotations

import numpy as np

from ..conventions import FIELD_UNITS
from ..errors import FieldStrengthError, ImplausibleResultError, MirrorImageError, NotAnEllipsoidError
from ..model import Calibration
from .quadric import Ellipsoid

__all__ = ["EARTH_FIELD_NT", "MAX_AXIS_RATIO", "check_ellipsoid", "check_calibration"]

#: Range of field magnitudes a calibration may fit, in nT. The Earth's surface field is
#: 22 000–67 000 nT (WMM); the margin admits sensor gain errors of 2× and a vehicle's
#: own steady field, and still catches a unit mistake (a factor of 10 or more).
EARTH_FIELD_NT = (8_000.0, 200_000.0)

#: Largest ratio of the ellipsoid's longest to shortest axis accepted. Real soft iron
#: and gain mismatch distort by tens of percent; a ratio of 10 means the fit has made
#: up a direction the samples never visited.
MAX_AXIS_RATIO = 10.0


def check_ellipsoid(ellipsoid: Ellipsoid, raw_units: str) -> None:
    """Refuse an ellipsoid that is not finite, not positive definite, absurdly elongated,
    or whose size is no Earth field in ``raw_units`` (skipped for unknown units such as counts).

    Examples
    --------
    >>> check_ellipsoid(Ellipsoid(np.zeros(3), np.eye(3) / 45.0**2), "uT")   # 45 µT: fine
    >>> check_ellipsoid(Ellipsoid(np.zeros(3), np.eye(3) / 0.45**2), "uT")
    Traceback (most recent call last):
    ...
    rumbo.errors.FieldStrengthError: the fitted field strength is 0.45 uT, ...
    """
    if not (np.all(np.isfinite(ellipsoid.centre)) and np.all(np.isfinite(ellipsoid.shape))):
        raise ImplausibleResultError(
            "the fit produced non-finite values (the samples may be huge or nearly identical); "
            "check the log's units and that the sensor moved"
        )
    eigenvalues = np.linalg.eigvalsh((ellipsoid.shape + ellipsoid.shape.T) / 2)
    if not eigenvalues[0] > 0:
        raise NotAnEllipsoidError(
            "the fitted surface is not an ellipsoid (shape not positive definite); record a fuller sweep"
        )
    ratio = float(np.sqrt(eigenvalues[-1] / eigenvalues[0]))
    if ratio > MAX_AXIS_RATIO:
        raise ImplausibleResultError(
            f"the fitted ellipsoid's axes differ by a factor of {ratio:.3g} (real soft iron distorts by tens of "
            "percent): the samples leave directions unvisited; record a fuller sweep or use --method sphere"
        )
    if raw_units in FIELD_UNITS:
        radius = float(np.prod(eigenvalues) ** (-1.0 / 6.0))  # geometric mean of the semi-axes
        low, high = (limit / FIELD_UNITS[raw_units] for limit in EARTH_FIELD_NT)
        if not low <= radius <= high:
            raise FieldStrengthError(
                f"the fitted field strength is {radius:.3g} {raw_units}, outside the {low:.3g}–{high:.3g} "
                f"{raw_units} any Earth field gives: the log's unit is probably not {raw_units} "
                "(or a strong magnet dominated the recording); check the unit"
            )


def check_calibration(calibration: Calibration) -> None:
    """Refuse a calibration that mirrors the sensor frame (``det K < 0``).

    Examples
    --------
    >>> check_calibration(Calibration(np.zeros(3), np.diag([1.0, 1.0, -1.0])))
    Traceback (most recent call last):
    ...
    rumbo.errors.MirrorImageError: the soft-iron matrix mirrors the sensor frame ...
    """
    if calibration.is_reflection:
        raise MirrorImageError(
            "the soft-iron matrix mirrors the sensor frame (negative determinant), so headings would run "
            "backwards; the fit is wrong: refit, or check that no axis of the log was flipped"
        )
