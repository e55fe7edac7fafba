"""The geometry of a level (2-D) compass: the error tilt gives the heading it shows, and a
tilted sample levelled (the course over ground that can stand in for its heading is
:func:`rumbo.earth.geodesy.course_over_ground`).

A level compass shows ``atan2(−y, x)`` of its horizontal readings (:func:`rumbo.orientation.heading.level_heading`).
Tilted by ``θ`` it reads the Earth's vertical field into its horizontal axes and errs, heading
north and rolled, by ``atan(tan|I| sin θ)`` at inclination ``I`` (:func:`heeling_error_deg` gives
a perfect compass's error at any attitude, :func:`tilt_limit_deg` the tilt at which it reaches a
given error). :func:`levelled` takes that change of the body field out of raw samples, in raw
units (:func:`horizontal_scale`, :func:`card_soft_iron`).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from ..conventions import wrap180
from ..fit.deviation import DeviationCard
from ..orientation.heading import level_heading

if TYPE_CHECKING:
    from scipy.spatial.transform import Rotation

__all__ = [
    "tilt_limit_deg",
    "heeling_error_deg",
    "horizontal_scale",
    "levelled",
    "card_soft_iron",
    "HEELING_ERROR_LIMIT_DEG",
]

#: The heeling error (deg) a deviation card's tilt limit allows.
HEELING_ERROR_LIMIT_DEG = 1.0


def tilt_limit_deg(inclination_deg: float, error_deg: float = HEELING_ERROR_LIMIT_DEG) -> float:
    """The tilt at which a level compass errs by ``error_deg`` at inclination ``I``:
    ``asin(tan(error) / tan|I|)`` (90 when even a vertical compass errs less).

    Examples
    --------
    >>> round(tilt_limit_deg(-39.9), 2), round(tilt_limit_deg(60.0), 2), round(tilt_limit_deg(60.0, 8.63), 1)
    (1.2, 0.58, 5.0)
    """
    ratio = np.tan(np.radians(error_deg)) / max(abs(np.tan(np.radians(inclination_deg))), 1e-12)
    return float(np.degrees(np.arcsin(min(ratio, 1.0))))


def heeling_error_deg(attitude: Rotation, field_ned: Any) -> np.ndarray:
    """What a perfect level compass errs (deg) at each attitude: the level heading of the
    body field ``Rᵀ F`` minus the magnetic heading of the body's x axis."""
    field = np.asarray(field_ned, dtype=float)
    shown = level_heading(attitude.inv().apply(field))
    nose = attitude.apply([1.0, 0.0, 0.0])
    magnetic = np.degrees(np.arctan2(nose[:, 1], nose[:, 0]) - np.arctan2(field[1], field[0]))
    return wrap180(shown - magnetic)


def horizontal_scale(samples: Any, field_ned: Any) -> float:
    """Raw units per field unit of a compass's horizontal axes: the radius of the circle its
    horizontal readings trace over a swing (a least-squares circle, so hard iron does not
    count) over the horizontal field; the median reading's when the circle is undetermined.

    Examples
    --------
    >>> angle = np.radians(np.arange(0.0, 360.0, 10.0))
    >>> readings = np.column_stack([5 + 30 * np.cos(angle), -8 - 30 * np.sin(angle), np.zeros(36)])
    >>> round(horizontal_scale(readings, [3.0, 4.0, 10.0]), 9)
    6.0
    """
    horizontal = np.asarray(samples, dtype=float)[:, :2]
    horizontal = horizontal[np.isfinite(horizontal).all(axis=1)]
    field = float(np.hypot(*np.asarray(field_ned, dtype=float)[:2]))
    design = np.column_stack([2 * horizontal, np.ones(len(horizontal))])
    solution, _, rank, _ = np.linalg.lstsq(design, np.sum(horizontal**2, axis=1), rcond=None)
    radius_squared = solution[2] + solution[0] ** 2 + solution[1] ** 2
    if rank == 3 and radius_squared > 0:
        return float(np.sqrt(radius_squared)) / field
    return float(np.median(np.hypot(horizontal[:, 0], horizontal[:, 1]))) / field


def levelled(samples: Any, attitude: Rotation, field_ned: Any, matrix: Any) -> np.ndarray:
    """Raw samples as the compass would read them level at the same heading: each minus
    ``P (Rᵀ F − R_levelᵀ F)``, the change its tilt makes in the body field, turned into raw units
    by ``matrix`` ``P`` (2×2 on the horizontal axes, or a number: ``P = λ I``).

    Examples
    --------
    A compass with a gain of 10 rolled 10° at heading north reads the vertical field on its y
    axis; levelled, it reads the level field:

    >>> from scipy.spatial.transform import Rotation
    >>> field = np.array([17.4, -3.0, -14.8])
    >>> rolled = Rotation.from_euler("ZYX", [[0.0, 0.0, 10.0]], degrees=True)
    >>> np.round(levelled(10 * rolled.inv().apply(field), rolled, field, 10.0), 6) + 0.0
    array([[ 174.,  -30., -148.]])
    """
    from scipy.spatial.transform import Rotation

    samples = np.array(samples, dtype=float)
    field = np.asarray(field_ned, dtype=float)
    nose = attitude.apply([1.0, 0.0, 0.0])
    level = Rotation.from_euler("z", np.arctan2(nose[:, 1], nose[:, 0])[:, None])
    change = attitude.inv().apply(field) - level.inv().apply(field)
    scale = np.asarray(matrix, dtype=float) * (np.eye(2) if np.ndim(matrix) == 0 else 1.0)
    samples[:, :2] -= change[:, :2] @ scale.T
    samples[:, 2] -= change[:, 2] * float(np.sqrt(abs(np.linalg.det(scale))))
    return samples


def card_soft_iron(card: DeviationCard, scale: float) -> np.ndarray:
    """The horizontal soft iron ``P`` a card implies, at ``scale`` raw units per field unit."""
    a, _, _, d, e = card.coefficients
    return scale * np.array([[1.0 + d, e - a], [e + a, 1.0 - d]])
