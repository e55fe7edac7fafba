"""Tilt-compensated heading from an accelerometer and a calibrated magnetometer.

Conventions (``docs/conventions.md``): body FRD, world NED; the accelerometer reads
specific force, so a level board at rest reads ``(0, 0, -g)``; heading is degrees
clockwise from north in ``[0, 360)``; declination is east-positive and
``true = magnetic + declination``.

The heading of a body axis ``u`` is the azimuth of its horizontal projection: with the
level frame ``n, e, d`` of :func:`rumbo.orientation.level_frame.level_frame`,
``heading = atan2(e · u, n · u)``. The heading of the vehicle is that of the forward
axis ``x``. When ``u`` is nearly vertical its heading is undefined (at pitch ±90° the
forward axis points straight up or down): such samples get NaN with a counted
:class:`~rumbo.orientation.level_frame.DegenerateSampleWarning`, and :func:`axis_heading` gives the
heading of another, horizontal, body axis instead.

For float64 ``(N, 3)`` arrays :func:`axis_heading` (and so :func:`tilt_compensated`) runs
one pass of the compiled kernel ``rumbo._kernels.heading`` when it is built; a call with
any sample near a degeneracy limit is redone by the numpy path, which is the kernel's test
oracle and names the reasons.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from ..conventions import wrap_heading
from ..errors import InputError

try:  # the compiled kernel (see rumbo.fit.accumulate); the numpy path is its oracle
    from .. import _kernels
except ImportError:  # pragma: no cover - depends on the installation
    _kernels = None
from .level_frame import DEFAULT_GRAVITY_TOLERANCE, DEFAULT_MIN_FIELD_ANGLE_DEG, LevelFrame, checked_level_frame

__all__ = ["level_heading", "tilt_compensated", "axis_heading", "on_end_heading", "true_heading", "MAX_ELEVATION_DEG"]

#: An axis tilted more than this from horizontal has no trustworthy heading: at
#: elevation θ a tilt error δ of the gravity estimate moves the heading by about
#: δ·tan θ, 11× at 85° (and the heading is undefined at 90°).
MAX_ELEVATION_DEG = 85.0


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


def true_heading(magnetic_heading_deg: Any, declination_deg: Any) -> np.ndarray:
    """True heading = magnetic heading + declination (east positive), in ``[0, 360)``.

    Examples
    --------
    >>> true_heading(5.0, -9.74)  # Montevideo, 2012: declination 9.74° west
    array(355.26)
    """
    declination = np.asarray(declination_deg, dtype=float)
    if not np.all(np.isfinite(declination)):
        raise InputError(f"declination_deg must be finite degrees (east positive); got {declination_deg!r}")
    return wrap_heading(np.asarray(magnetic_heading_deg, dtype=float) + declination)


def axis_heading(
    accelerometer: Any,
    magnetometer: Any,
    axis: Any = (1.0, 0.0, 0.0),
    declination_deg: float = 0.0,
    *,
    gravity: float | None = None,
    gravity_tolerance: float = DEFAULT_GRAVITY_TOLERANCE,
    min_field_angle_deg: float = DEFAULT_MIN_FIELD_ANGLE_DEG,
    max_elevation_deg: float = MAX_ELEVATION_DEG,
) -> np.ndarray:
    """Heading of the horizontal projection of a body axis, in degrees in ``[0, 360)``.

    Parameters
    ----------
    accelerometer, magnetometer : array_like, shape (N, 3) or (3,)
        Body-frame samples; the magnetometer calibrated (any scale).
    axis : 3 floats
        The body axis, e.g. ``(1, 0, 0)`` forward or ``(0, 0, -1)`` the board's top face.
    declination_deg : float
        Added to the magnetic heading (east positive); 0 gives magnetic heading.
    gravity : float, optional
        The size of 1 g in accelerometer units; when given, samples whose magnitude is
        more than ``gravity_tolerance`` (relative) from it are rejected.
    gravity_tolerance, min_field_angle_deg : float
        See :func:`rumbo.orientation.level_frame.level_frame`.
    max_elevation_deg : float
        Samples where ``axis`` is more than this from horizontal get NaN.

    Returns
    -------
    ndarray, shape (N,) (or a 0-d array for a single sample)
        NaN for degenerate samples, counted in one warning; a single degenerate sample raises
        :class:`~rumbo.errors.DegenerateDataError`.

    Examples
    --------
    A board standing on its nose (pitch −90°) whose top face looks east, where the field
    points north and down:

    >>> float(axis_heading([-1.0, 0.0, 0.0], [0.4, -0.2, 0.0], axis=(0, 0, -1)))
    90.0
    """
    u = np.array(axis, dtype=float).reshape(-1)
    if u.shape != (3,) or not np.all(np.isfinite(u)) or not np.any(u):
        raise InputError(f"axis must be a non-zero body vector of 3 numbers; got {axis!r}")
    u = u / np.linalg.norm(u)
    if not (0.0 < max_elevation_deg <= 90.0):
        raise InputError(f"max_elevation_deg must be in (0, 90]; got {max_elevation_deg}")
    fast = _compiled_heading(
        accelerometer,
        magnetometer,
        u,
        declination_deg,
        gravity,
        gravity_tolerance,
        min_field_angle_deg,
        max_elevation_deg,
    )
    if fast is not None:
        return fast
    return _heading(
        accelerometer,
        magnetometer,
        declination_deg,
        "heading",
        (
            f"nose within {90 - max_elevation_deg:g}° of vertical (|pitch| > {max_elevation_deg:g}°; see on_end_heading)"
            if np.array_equal(u, [1.0, 0.0, 0.0])
            else f"axis {np.round(u, 3).tolist()} within {90 - max_elevation_deg:g}° of vertical"
        ),
        lambda frame: np.abs(frame.down @ u) > np.sin(np.radians(max_elevation_deg)),
        lambda frame: (frame.east @ u, frame.north @ u),
        dict(gravity=gravity, gravity_tolerance=gravity_tolerance, min_field_angle_deg=min_field_angle_deg),
    )


def _is_vectors(values: Any) -> bool:
    return isinstance(values, np.ndarray) and values.dtype == np.float64 and values.ndim == 2 and values.shape[1] == 3


def _compiled_heading(
    accelerometer: Any,
    magnetometer: Any,
    axis: np.ndarray,
    declination_deg: Any,
    gravity: float | None,
    gravity_tolerance: float,
    min_field_angle_deg: float,
    max_elevation_deg: float,
) -> np.ndarray | None:
    """One pass of the compiled kernel for float64 (N, 3) inputs with no degenerate sample;
    None otherwise (the numpy path then checks the inputs and names the reasons)."""
    if _kernels is None or not (_is_vectors(accelerometer) and _is_vectors(magnetometer)):
        return None
    if accelerometer.shape != magnetometer.shape or accelerometer.shape[0] < 2:
        return None
    if not (np.ndim(declination_deg) == 0 and np.isfinite(declination_deg)):
        return None
    if gravity is not None and not (np.isfinite(gravity) and gravity > 0) or not 0.0 <= min_field_angle_deg < 90.0:
        return None
    out = np.empty(accelerometer.shape[0])
    bad = _kernels.heading(
        np.ascontiguousarray(accelerometer), np.ascontiguousarray(magnetometer), out, *map(float, axis),
        float(declination_deg), 0.0 if gravity is None else float(gravity), float(gravity_tolerance),
        float(np.sin(np.radians(min_field_angle_deg))), float(np.sin(np.radians(max_elevation_deg))),
    )  # fmt: skip
    return out if bad == 0 else None


def _heading(
    accelerometer: Any,
    magnetometer: Any,
    declination_deg: float,
    what: str,
    reason: str,
    undefined: Callable[[LevelFrame], np.ndarray],
    east_north: Callable[[LevelFrame], tuple[np.ndarray, np.ndarray]],
    limits: dict[str, Any],
) -> np.ndarray:
    """The shared body of the heading functions: level frame, degenerate samples, atan2, declination."""

    def more_reasons(frame: LevelFrame) -> dict[str, np.ndarray]:
        with np.errstate(invalid="ignore"):
            return {reason: undefined(frame)}

    frame, bad = checked_level_frame(accelerometer, magnetometer, what, more_reasons=more_reasons, **limits)
    east, north = east_north(frame)
    heading = np.degrees(np.arctan2(east, north))
    heading[bad] = np.nan
    result = true_heading(heading, declination_deg)
    return result[0] if frame.single else result


def tilt_compensated(
    accelerometer: Any,
    magnetometer: Any,
    declination_deg: float = 0.0,
    *,
    gravity: float | None = None,
    gravity_tolerance: float = DEFAULT_GRAVITY_TOLERANCE,
    min_field_angle_deg: float = DEFAULT_MIN_FIELD_ANGLE_DEG,
    max_pitch_deg: float = MAX_ELEVATION_DEG,
) -> np.ndarray:
    """Tilt-compensated heading of the forward (x) axis, degrees clockwise from north in ``[0, 360)``.

    ``d = -a/|a|``, ``e = (d × m)/|d × m|``, ``n = e × d``, heading ``= atan2(e_x, n_x)``
    plus ``declination_deg``, wrapped to ``[0, 360)``. With ``declination_deg=0`` this
    is the magnetic heading; with the local declination it is the true heading.

    Vectorised: degenerate samples (zero/NaN vectors, ``|a|`` more than
    ``gravity_tolerance`` from ``gravity`` when ``gravity`` is given, field within
    ``min_field_angle_deg`` of gravity, pitch beyond ``±max_pitch_deg`` where the
    forward axis has no heading) get NaN with one counted
    :class:`~rumbo.orientation.level_frame.DegenerateSampleWarning`; a single sample of shape
    ``(3,)`` raises :class:`~rumbo.errors.DegenerateDataError` instead. For a board on
    end use :func:`axis_heading` with a horizontal body axis.

    Parameters are those of :func:`axis_heading` (``max_pitch_deg`` is its
    ``max_elevation_deg`` for the forward axis).

    Examples
    --------
    Level, nose 30° east of magnetic north, field dipping 40° (southern hemisphere: up):

    >>> import numpy as np
    >>> h = np.radians(30.0)
    >>> field = [0.766 * np.cos(h), -0.766 * np.sin(h), -0.643]   # body frame
    >>> float(tilt_compensated([0.0, 0.0, -1.0], field))
    30.0
    >>> float(tilt_compensated([0.0, 0.0, -1.0], field, declination_deg=-9.74))
    20.26
    """
    return axis_heading(
        accelerometer,
        magnetometer,
        (1.0, 0.0, 0.0),
        declination_deg,
        gravity=gravity,
        gravity_tolerance=gravity_tolerance,
        min_field_angle_deg=min_field_angle_deg,
        max_elevation_deg=max_pitch_deg,
    )


def on_end_heading(
    accelerometer: Any,
    magnetometer: Any,
    declination_deg: float = 0.0,
    *,
    gravity: float | None = None,
    gravity_tolerance: float = DEFAULT_GRAVITY_TOLERANCE,
    min_field_angle_deg: float = DEFAULT_MIN_FIELD_ANGLE_DEG,
    max_elevation_deg: float = MAX_ELEVATION_DEG,
) -> np.ndarray:
    """Heading of a board standing on end: where the nose would point if pitched back to level.

    At pitch ±90° the forward axis is vertical and has no heading, but the body axis
    ``sign(pitch) · z`` is horizontal: the belly (+z) when the nose is up, the top face
    (−z) when the nose is down. Its heading is what the nose would read after pitching
    back to level, and equals the yaw of the ZYX Euler angles with roll set to zero (the
    convention of scipy's ``as_euler`` at gimbal lock, and of the seed's positions 1–6).
    Samples where that axis is within ``90 - max_elevation_deg`` degrees of vertical
    (a nearly level board) get NaN with a counted warning; use :func:`tilt_compensated`
    there. Other parameters are those of :func:`axis_heading`.

    Examples
    --------
    Nose down (pitch −90°), top face looking east, the field north and down:

    >>> float(on_end_heading([-1.0, 0.0, 0.0], [0.4, -0.2, 0.0]))
    90.0
    """
    if not (0.0 < max_elevation_deg <= 90.0):
        raise InputError(f"max_elevation_deg must be in (0, 90]; got {max_elevation_deg}")

    def east_north(frame: LevelFrame) -> tuple[np.ndarray, np.ndarray]:
        sign = np.where(frame.down[:, 0] < 0, 1.0, -1.0)  # sign(pitch), pitch = asin(-d_x)
        return sign * frame.east[:, 2], sign * frame.north[:, 2]

    return _heading(
        accelerometer,
        magnetometer,
        declination_deg,
        "on-end heading",
        f"board within {90 - max_elevation_deg:g}° of level (not on end: use tilt_compensated)",
        lambda frame: np.abs(frame.down[:, 2]) > np.sin(np.radians(max_elevation_deg)),
        east_north,
        dict(gravity=gravity, gravity_tolerance=gravity_tolerance, min_field_angle_deg=min_field_angle_deg),
    )
