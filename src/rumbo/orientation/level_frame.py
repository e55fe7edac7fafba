"""Gravity and field observations: validation, degenerate samples, and the level frame.

Shared by :mod:`rumbo.orientation.heading` and :mod:`rumbo.orientation.attitude`. Conventions are those of
:mod:`rumbo.conventions` (see ``docs/conventions.md``): body FRD, world NED, and an
accelerometer that reads specific force, so a level board at rest reads ``(0, 0, -g)``.

From one accelerometer sample ``a`` and one magnetometer sample ``m`` (both in the
body frame) the level frame is, written in body coordinates::

    d = -a / |a|                  down
    e = (d × m) / |d × m|         east (magnetic)
    n = e × d                     north (magnetic)

The rotation whose rows are ``n, e, d`` maps body vectors to NED (``world = R @ body``).

A sample is *degenerate* when this frame does not exist or cannot be trusted: a zero
or non-finite vector, an accelerometer magnitude far from 1 g (when the size of 1 g in
the accelerometer's units is given), or a field within ``min_field_angle_deg`` of
gravity. Vectorised functions return NaN for such samples and emit one
:class:`DegenerateSampleWarning` that counts them by reason; a single sample (shape
``(3,)``) raises :class:`~rumbo.errors.DegenerateDataError` instead.
"""

from __future__ import annotations

import dataclasses
import warnings
from collections.abc import Callable
from typing import Any

import numpy as np

from ..errors import DegenerateDataError, InputError

__all__ = [
    "DegenerateSampleWarning",
    "LevelFrame",
    "level_frame",
    "as_samples",
    "report_degenerate",
    "checked_level_frame",
    "DEFAULT_GRAVITY_TOLERANCE",
    "DEFAULT_MIN_FIELD_ANGLE_DEG",
]

#: Largest accepted relative deviation of |a| from 1 g (when 1 g is known): a linear
#: acceleration of 0.1 g tilts the gravity estimate by up to atan(0.1) = 5.7°.
DEFAULT_GRAVITY_TOLERANCE = 0.1

#: Smallest accepted angle between the field and gravity. Within 1° of vertical the
#: horizontal field is under 1.7 % of the total, so 1 % sensor noise already moves the
#: heading by tens of degrees.
DEFAULT_MIN_FIELD_ANGLE_DEG = 1.0


class DegenerateSampleWarning(UserWarning):
    """Some samples of a vectorised call were set to NaN; the message counts them by reason."""


def as_samples(values: Any, name: str) -> tuple[np.ndarray, bool]:
    """``values`` as a new float64 (N, 3) array (NaN allowed) and whether it was one sample."""
    try:
        array = np.array(values, dtype=np.float64, copy=True, order="C")
    except (TypeError, ValueError) as exc:
        raise InputError(f"{name} must be numbers shaped (N, 3) or (3,); could not convert: {exc}") from None
    single = array.shape == (3,)
    if single:
        array = array.reshape(1, 3)
    if array.ndim != 2 or array.shape[1] != 3:
        raise InputError(f"{name} must have shape (N, 3) or (3,); got shape {array.shape}")
    return array, single


@dataclasses.dataclass(frozen=True, eq=False)
class LevelFrame:
    """The level frame of each sample, in body coordinates.

    Attributes
    ----------
    north, east, down : ndarray, shape (N, 3)
        Unit vectors (NaN rows for degenerate samples).
    reasons : dict of str to ndarray of bool
        For each reason, which samples are degenerate because of it.
    single : bool
        Whether the input was one sample of shape (3,).
    """

    north: np.ndarray
    east: np.ndarray
    down: np.ndarray
    reasons: dict[str, np.ndarray]
    single: bool

    @property
    def degenerate(self) -> np.ndarray:
        """Boolean mask of the samples whose frame is undefined."""
        mask = np.zeros(self.north.shape[0], dtype=bool)
        for flags in self.reasons.values():
            mask |= flags
        return mask

    @property
    def matrix(self) -> np.ndarray:
        """(N, 3, 3) body→NED rotation matrices, rows north, east, down."""
        return np.stack([self.north, self.east, self.down], axis=1)


def _unit_rows(vectors: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    norm = np.linalg.norm(vectors, axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        return vectors / norm[:, None], norm


def level_frame(
    accelerometer: Any,
    magnetometer: Any,
    *,
    gravity: float | None = None,
    gravity_tolerance: float = DEFAULT_GRAVITY_TOLERANCE,
    min_field_angle_deg: float = DEFAULT_MIN_FIELD_ANGLE_DEG,
) -> LevelFrame:
    """North, east and down in body coordinates for each accelerometer/magnetometer pair.

    Parameters
    ----------
    accelerometer, magnetometer : array_like, shape (N, 3) or (3,)
        Body-frame samples (any units; the magnetometer should be calibrated).
    gravity : float, optional
        The size of 1 g in the accelerometer's units (1.0 for g, 9.80665 for m/s²).
        When given, samples with ``| |a| / gravity - 1 | > gravity_tolerance`` are degenerate.
    gravity_tolerance : float
        See ``gravity``.
    min_field_angle_deg : float
        Samples whose field lies within this angle of gravity are degenerate.

    Examples
    --------
    >>> frame = level_frame([0, 0, -1], [0.2, 0.0, 0.4])   # level, facing magnetic north
    >>> frame.north.round(6), frame.east.round(6)
    (array([[1., 0., 0.]]), array([[0., 1., 0.]]))
    """
    a, single_a = as_samples(accelerometer, "accelerometer")
    m, single_m = as_samples(magnetometer, "magnetometer")
    if a.shape != m.shape:
        raise InputError(
            f"accelerometer and magnetometer must have the same number of samples; got {a.shape[0]} and {m.shape[0]}"
        )
    if gravity is not None and not (np.isfinite(gravity) and gravity > 0):
        raise InputError(f"gravity (the size of 1 g in accelerometer units) must be positive; got {gravity}")
    if not (0.0 <= min_field_angle_deg < 90.0):
        raise InputError(f"min_field_angle_deg must be in [0, 90); got {min_field_angle_deg}")
    down, a_norm = _unit_rows(-a)
    m_unit, m_norm = _unit_rows(m)
    reasons = {
        "zero or non-finite accelerometer": ~(np.isfinite(a).all(axis=1) & (a_norm > 0)),
        "zero or non-finite magnetometer": ~(np.isfinite(m).all(axis=1) & (m_norm > 0)),
    }
    if gravity is not None:
        with np.errstate(invalid="ignore"):
            far = np.abs(a_norm / gravity - 1.0) > gravity_tolerance
        reasons[f"accelerometer magnitude more than {gravity_tolerance:g} g from 1 g"] = (
            far & ~reasons["zero or non-finite accelerometer"]
        )
    east_raw = np.cross(down, m_unit)
    east, sin_angle = _unit_rows(east_raw)
    with np.errstate(invalid="ignore"):
        parallel = ~(sin_angle > np.sin(np.radians(min_field_angle_deg)))
    valid_inputs = ~(reasons["zero or non-finite accelerometer"] | reasons["zero or non-finite magnetometer"])
    reasons[f"field within {min_field_angle_deg:g}° of gravity"] = parallel & valid_inputs
    north = np.cross(east, down)
    frame = LevelFrame(north=north, east=east, down=down, reasons=reasons, single=single_a and single_m)
    bad = frame.degenerate
    for vectors in (north, east, down):
        vectors[bad] = np.nan
    return frame


def report_degenerate(reasons: dict[str, np.ndarray], single: bool, what: str) -> None:
    """Raise (single sample) or warn once with counts (vectorised) about degenerate samples."""
    counts = {reason: int(np.count_nonzero(flags)) for reason, flags in reasons.items() if np.any(flags)}
    if not counts:
        return
    if single:
        reason = next(iter(counts))
        raise DegenerateDataError(f"{what} is undefined for this sample: {reason}; check the sensor readings")
    total = int(np.count_nonzero(np.any(np.stack(list(reasons.values())), axis=0)))
    n = next(iter(reasons.values())).shape[0]
    detail = ", ".join(f"{count} {reason}" for reason, count in counts.items())
    warnings.warn(
        f"{what}: {total} of {n} samples set to NaN ({detail})",
        DegenerateSampleWarning,
        stacklevel=3,
    )


def checked_level_frame(
    accelerometer: Any,
    magnetometer: Any,
    what: str,
    *,
    gravity: float | None,
    gravity_tolerance: float,
    min_field_angle_deg: float,
    more_reasons: Callable[[LevelFrame], dict[str, np.ndarray]] | None = None,
) -> tuple[LevelFrame, np.ndarray]:
    """:func:`level_frame`, then :func:`report_degenerate` about ``what``.

    ``more_reasons(frame)`` may add reasons of the caller's own. Returns the frame and the
    mask of every degenerate sample.
    """
    frame = level_frame(
        accelerometer,
        magnetometer,
        gravity=gravity,
        gravity_tolerance=gravity_tolerance,
        min_field_angle_deg=min_field_angle_deg,
    )
    reasons = dict(frame.reasons)
    if more_reasons is not None:
        reasons.update(more_reasons(frame))
    report_degenerate(reasons, frame.single, what)
    return frame, np.any(np.stack(list(reasons.values())), axis=0)
