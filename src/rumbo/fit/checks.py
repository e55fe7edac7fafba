"""Checks every fitted result passes before a calibrator returns it.

A fit can finish and still be wrong: a quadric that is not an ellipsoid, a matrix that
mirrors the frame (``magyc``'s Fang fit does this in 1 to 4 runs out of 5), values that
overflowed, or a field strength no Earth field has. Each check raises a specific
:class:`~rumbo.errors.RumboError` whose message names the cause and what to do.
"""

from __future__ import annotations

import numpy as np

from ..conventions import FIELD_UNITS
from ..errors import (
    DegenerateDataError,
    FieldStrengthError,
    ImplausibleResultError,
    MirrorImageError,
    NotAnEllipsoidError,
)
from ..model import Calibration
from .quadric import Ellipsoid

__all__ = [
    "EARTH_FIELD_NT",
    "MAX_AXIS_RATIO",
    "MAX_OFFSET_FIELDS",
    "EQUATIONS_PER_PARAMETER",
    "check_ellipsoid",
    "check_calibration",
    "check_plausible",
    "check_moved",
    "readings_field_strength",
    "field_radius",
    "STATIC_CONE_DEG",
]

#: Range of field magnitudes a calibration may fit, in nT. The Earth's surface field is
#: 22 000–67 000 nT (WMM); the margin admits sensor gain errors of 2× and a vehicle's
#: own steady field, and still catches a unit mistake (a factor of 10 or more).
EARTH_FIELD_NT = (8_000.0, 200_000.0)

#: The Earth's surface field (WMM: 22 000–67 000 nT), widened by a factor of 1.5 each way for
#: a sensor's gain error and a vehicle's steady field: readings of this size are in the unit
#: they are declared in, whatever a fit of them says (:func:`readings_field_strength`).
PLAUSIBLE_FIELD_NT = (22_000.0 / 1.5, 67_000.0 * 1.5)

#: Largest ratio of the ellipsoid's longest to shortest axis accepted. Real soft iron
#: and gain mismatch distort by tens of percent; a ratio of 10 means the fit has made
#: up a direction the samples never visited.
MAX_AXIS_RATIO = 10.0

#: Largest hard-iron offset accepted, in multiples of the field's radius. An offset is the
#: reading of a field the sensor carries with it, so it lies within the sensor's range, and
#: the widest ranges of common magnetometers are ±16 G (LIS3MDL, IST8310, MMC5983), 25 to 80
#: times an Earth field of 0.2–0.65 G. Beyond 50 times the field either the fit has run away
#: (a handful of samples, poses that do not determine K) or a magnet sits on the board, which
#: no calibration should absorb.
MAX_OFFSET_FIELDS = 50.0

#: Fewest scalar equations per free parameter a fit is kept from. A radial fit gets one
#: equation per sample (its length), a fit to known orientations three (the whole vector).
#: With N equations for p parameters a least-squares fit absorbs p/N of the noise's variance
#: and estimates what is left on N − p degrees of freedom; at N = 5p it absorbs a fifth and
#: knows the noise to about ±sqrt(1/(2(N − p))), 12 % for the ellipsoid's 9 parameters (45
#: samples), so the uncertainty it reports still describes it. With fewer, the fit mostly
#: fits its own noise. The same rule for every model: 10 samples for the identity, 20 for a
#: sphere, 30 for the diagonal, 45 for the ellipsoid, 20 known orientations (12 parameters).
EQUATIONS_PER_PARAMETER = 5


#: Cone (degrees about the readings' mean direction) within which 95 % of the readings of a
#: sensor that did not move fall. Turning a sensor by an angle turns its readings by at least
#: that angle times field/(field + offset): a calibration sweep turns them by tens of degrees,
#: while a static sensor's readings differ by its noise only (0.1–1 % of the field, 0.06–0.6°).
STATIC_CONE_DEG = 2.0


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


def field_radius(calibration: Calibration) -> float:
    """The raw field's radius the calibration implies, in its raw unit: the output radius
    divided by K's scale (the geometric mean of its singular values)."""
    scale = abs(float(np.linalg.det(calibration.soft_iron_matrix))) ** (1.0 / 3.0)
    return float(calibration.field_strength) / scale if scale > 0 else float("inf")


def check_plausible(
    calibration: Calibration,
    *,
    n_samples: int | None = None,
    parameters: int | None = None,
    equations_per_sample: int = 1,
    field_magnitude: float | None = None,
) -> None:
    """Refuse a calibration no sensor can have, whatever fitted it: K that mirrors the frame or
    is singular (``det K <= 0``), an offset more than :data:`MAX_OFFSET_FIELDS` times the field's
    radius (``field_magnitude`` in the raw unit when known, else the radius K implies), or a fit
    from fewer than :data:`EQUATIONS_PER_PARAMETER` equations per free parameter.

    Examples
    --------
    >>> check_plausible(Calibration(np.array([30.0, 0, 0]), np.eye(3) / 45.0, field_strength=1.0))
    >>> check_plausible(Calibration(np.array([9000.0, 0, 0]), np.eye(3) / 45.0, field_strength=1.0))
    Traceback (most recent call last):
    ...
    rumbo.errors.ImplausibleResultError: the hard-iron offset is 200 times the field's radius ...
    """
    matrix = np.asarray(calibration.soft_iron_matrix, dtype=float)
    offset = np.asarray(calibration.hard_iron_offset, dtype=float)
    if not (np.all(np.isfinite(matrix)) and np.all(np.isfinite(offset))):
        raise ImplausibleResultError("the calibration holds non-finite values; refit it")
    determinant = float(np.linalg.det(matrix))
    if not determinant > 0:
        raise MirrorImageError(
            f"the soft-iron matrix {'mirrors the sensor frame' if determinant < 0 else 'is singular'} "
            f"(det K = {determinant:.3g}), so headings would run backwards or collapse; the fit is wrong: refit "
            "on a fuller sweep, or check that no axis of the log was flipped"
        )
    radius = field_radius(calibration)
    if field_magnitude is not None and np.isfinite(field_magnitude) and field_magnitude > 0:
        radius = float(field_magnitude)
    size = float(np.linalg.norm(offset))
    if size > MAX_OFFSET_FIELDS * radius:
        raise ImplausibleResultError(
            f"the hard-iron offset is {size / radius:.3g} times the field's radius ({size:.4g} against "
            f"{radius:.4g} {calibration.raw_units}; a sensor's own offset lies within its range, at most "
            f"{MAX_OFFSET_FIELDS:g} times the field): the fit ran away; record more samples in more orientations"
        )
    if n_samples is not None and parameters is not None:
        needed = -(-EQUATIONS_PER_PARAMETER * parameters // equations_per_sample)
        if n_samples < needed:
            raise ImplausibleResultError(
                f"{n_samples} samples fitted {parameters} parameters: a fit needs {EQUATIONS_PER_PARAMETER} "
                f"equations per parameter to be more than its own noise, here {needed} samples; record longer "
                "(or log faster), or fit a simpler model"
            )


def check_moved(samples: np.ndarray, sensor: str = "magnetometer") -> None:
    """Refuse the readings of a sensor that did not move: 95 % of them within
    :data:`STATIC_CONE_DEG` of their mean, as seen from zero (so within that angle of one
    direction, and of one length to the same fraction). Said first, because every fit of such
    readings fails for a reason that misleads (a hyperboloid, a field of the wrong size).

    Examples
    --------
    >>> still = np.array([20.0, -3.0, -40.0]) + np.random.default_rng(0).normal(0.0, 0.1, (50, 3))
    >>> check_moved(still)
    Traceback (most recent call last):
    ...
    rumbo.errors.DegenerateDataError: the sensor did not move: ...
    """
    x = np.asarray(samples, dtype=float)
    if x.ndim != 2 or x.shape[1] != 3:
        return
    x = x[np.all(np.isfinite(x), axis=1)]
    if len(x) < 2:
        return
    mean = x.mean(axis=0)
    length = float(np.linalg.norm(mean))
    if not length > 0:
        return
    spread = float(np.degrees(np.arctan(np.percentile(np.linalg.norm(x - mean, axis=1), 95) / length)))
    if spread < STATIC_CONE_DEG:
        raise DegenerateDataError(
            f"the sensor did not move: 95 % of its {sensor} readings lie within {spread:.2g} deg of their mean "
            "(a static recording, or turned by less than a few degrees), and a calibration needs them turned "
            "through many orientations; rotate it (every heading, nose up and down, each side down) while recording"
        )


def readings_field_strength(
    error: FieldStrengthError, samples: np.ndarray, raw_units: str, expected: float | None = None
) -> FieldStrengthError:
    """``error`` (a fitted field strength no Earth field has) said for what the readings show.

    The log's unit is doubted only when the readings' own size contradicts it: the Earth's
    field at the log's place (``expected``, in ``raw_units``, within a factor of 1.5) or,
    where that is unknown, :data:`PLAUSIBLE_FIELD_NT`. Readings of the Earth's size in their
    unit mean the samples do not determine the field's size, not that the unit is wrong.
    """
    if raw_units not in FIELD_UNITS:
        return error
    x = np.asarray(samples, dtype=float)
    size = float(np.median(np.linalg.norm(x[np.all(np.isfinite(x), axis=1)], axis=1)))
    if expected is not None and expected > 0:
        low, high = expected / 1.5, expected * 1.5
        where = f"the Earth's field here ({expected:.3g} {raw_units})"
    else:
        low, high = (limit / FIELD_UNITS[raw_units] for limit in PLAUSIBLE_FIELD_NT)
        where = f"an Earth field ({low:.2g}–{high:.2g} {raw_units})"
    if not low <= size <= high:
        return error
    fitted = str(error).split(",")[0]
    return FieldStrengthError(
        f"{fitted}, but the readings are {size:.3g} {raw_units} long, the size of {where}: the unit is right "
        "and these samples (too few, or too few directions) do not fix the field's size; record a fuller "
        "sweep, or fix the radius (--fix-radius with --location)"
    )
