"""The geometry of a level (2-D) compass: the heading it shows, the error tilt gives it, a
tilted sample levelled, and the course over ground that can stand in for its heading.

A level compass shows ``atan2(−y, x)`` of its horizontal readings (:func:`level_heading`).
Tilted by ``θ`` it reads the Earth's vertical field into its horizontal axes and errs, heading
north and rolled, by ``atan(tan|I| sin θ)`` at inclination ``I`` (:func:`heeling_error_deg` gives
a perfect compass's error at any attitude, :func:`tilt_limit_deg` the tilt at which it reaches a
given error). :func:`levelled` takes that change of the body field out of raw samples, in raw
units (:func:`horizontal_scale`, :func:`card_soft_iron`).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from ..fit.deviation import DeviationCard

if TYPE_CHECKING:
    from scipy.spatial.transform import Rotation

__all__ = [
    "wrap180",
    "level_heading",
    "tilt_limit_deg",
    "heeling_error_deg",
    "horizontal_scale",
    "levelled",
    "card_soft_iron",
    "course_over_ground",
    "HEELING_ERROR_LIMIT_DEG",
    "COURSE_WINDOW_S",
]

#: The heeling error (deg) a deviation card's tilt limit allows.
HEELING_ERROR_LIMIT_DEG = 1.0
#: Positions this far apart in time give the course over ground.
COURSE_WINDOW_S = 2.0
_WGS84_A, _WGS84_E2 = 6378137.0, 6.69437999014e-3


def wrap180(degrees: Any) -> np.ndarray:
    """Angles wrapped to [−180, 180) degrees."""
    return (np.asarray(degrees, dtype=float) + 180.0) % 360.0 - 180.0


def level_heading(body: Any) -> np.ndarray:
    """The heading a level compass shows for body-frame field vectors (FRD), degrees in
    ``[0, 360)``: ``atan2(−y, x)``.

    Examples
    --------
    >>> level_heading([[1.0, 0.0, 0.5], [0.0, -1.0, 0.5]])
    array([ 0., 90.])
    """
    vectors = np.asarray(body, dtype=float).reshape(-1, 3)
    return np.mod(np.degrees(np.arctan2(-vectors[:, 1], vectors[:, 0])), 360.0)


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


def course_over_ground(
    position: np.ndarray, time: np.ndarray, window_s: float = COURSE_WINDOW_S
) -> tuple[np.ndarray, np.ndarray]:
    """True course (deg) and ground speed (m/s) at each row from the positions ``window_s``
    apart around it (NaN where the window leaves the data or a position is unknown).

    Examples
    --------
    Due east at 2 m/s on the equator:

    >>> t = np.arange(10.0)
    >>> p = np.column_stack([np.zeros(10), t * 2.0 / 111319.49, np.zeros(10)])
    >>> course, speed = course_over_ground(p, t)
    >>> float(course[5]), round(float(speed[5]), 3), bool(np.isnan(course[0]))
    (90.0, 2.0, True)
    """
    position = np.asarray(position, dtype=float)
    time = np.asarray(time, dtype=float)
    known = np.isfinite(position[:, :2]).all(axis=1) & np.isfinite(time)
    course = np.full(len(time), np.nan)
    speed = np.full(len(time), np.nan)
    if np.count_nonzero(known) < 2:
        return course, speed
    t, latitude, longitude = time[known], position[known, 0], position[known, 1]
    phi = np.radians(np.median(latitude))
    denominator = 1.0 - _WGS84_E2 * np.sin(phi) ** 2
    meridian = _WGS84_A * (1.0 - _WGS84_E2) / denominator**1.5
    parallel = _WGS84_A / np.sqrt(denominator) * np.cos(phi)
    north = np.radians(latitude - latitude[0]) * meridian
    east = np.radians(wrap180(longitude - longitude[0])) * parallel
    half = window_s / 2.0
    inside = (time - half >= t[0]) & (time + half <= t[-1]) & known
    ahead, behind = time[inside] + half, time[inside] - half
    d_north = np.interp(ahead, t, north) - np.interp(behind, t, north)
    d_east = np.interp(ahead, t, east) - np.interp(behind, t, east)
    course[inside] = np.mod(np.degrees(np.arctan2(d_east, d_north)), 360.0)
    speed[inside] = np.hypot(d_north, d_east) / window_s
    return course, speed
