"""Attitude from an accelerometer at rest and a calibrated magnetometer.

Conventions (``docs/conventions.md``): body FRD, world NED, and the attitude is the
rotation ``R`` with ``v_world = R @ v_body``, returned as a unit quaternion
``(w, x, y, z)``, scalar first (see :mod:`rumbo.orientation.quaternion`). The accelerometer reads
specific force: a level board at rest reads ``(0, 0, -g)``. Euler angles (ZYX) are
derived only for display (:func:`euler_zyx`), and are reported as undefined at pitch ±90°.

- :func:`roll_pitch`: the two angles gravity alone determines.
- :func:`triad`: gravity exact, the field fixes the rotation about it (the rows of ``R``
  are the level frame ``n, e, d`` of :func:`rumbo.orientation.level_frame.level_frame`).
- :func:`wahba`: the optimal least-squares attitude from both vectors (Davenport's
  q-method or the SVD method), optionally against a reference field in NED, so that the
  attitude is relative to true north when that field includes the declination.
- :func:`magnetometer_only`: the seed's first attempt; it cannot work (see there).

Degenerate samples (zero/NaN vectors, ``|a|`` far from 1 g, the field parallel to
gravity) get NaN with one counted :class:`~rumbo.orientation.level_frame.DegenerateSampleWarning`
in vectorised calls, and raise :class:`~rumbo.errors.DegenerateDataError` for a single
sample of shape ``(3,)``.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from ..conventions import Frame, to_ned, wrap_heading
from ..errors import InputError
from .heading import MAX_ELEVATION_DEG
from .level_frame import (
    DEFAULT_GRAVITY_TOLERANCE,
    DEFAULT_MIN_FIELD_ANGLE_DEG,
    as_samples,
    checked_level_frame,
    report_degenerate,
)
from .quaternion import (
    GIMBAL_LOCK_PITCH_DEG,
    EulerAngles,
    as_quaternions,
    euler_zyx,
    from_euler_zyx,
    matrix_to_quaternion,
    quaternion_to_matrix,
)

__all__ = [
    "roll_pitch",
    "triad",
    "wahba",
    "magnetometer_only",
    "quaternion_axis_heading",
    "in_frame",
    "euler_zyx",
    "from_euler_zyx",
    "EulerAngles",
    "quaternion_to_matrix",
    "matrix_to_quaternion",
]


def roll_pitch(
    accelerometer: Any,
    *,
    gravity: float | None = None,
    gravity_tolerance: float = DEFAULT_GRAVITY_TOLERANCE,
) -> tuple[np.ndarray, np.ndarray]:
    """Roll and pitch (ZYX, degrees) from a static accelerometer.

    With ``d = -a/|a|`` (down in body coordinates), ``pitch = atan2(-d_x, √(d_y² + d_z²))``
    and ``roll = atan2(d_y, d_z)``. Gravity says nothing about yaw. Roll is undefined at
    pitch ±90° (``d_y = d_z = 0``); it is NaN beyond ±85° (where ``euler_zyx`` reports
    gimbal lock). Zero/NaN samples, or magnitudes more than ``gravity_tolerance`` from
    ``gravity`` when it is given, get NaN (counted warning) or raise for one sample.

    Examples
    --------
    >>> roll, pitch = roll_pitch([[0, 0, -1], [0.5, 0.0, -0.8660254]])  # level; nose up 30°
    >>> roll.round(6).tolist(), pitch.round(6).tolist()
    ([0.0, 0.0], [0.0, 30.0])
    """
    a, single = as_samples(accelerometer, "accelerometer")
    norm = np.linalg.norm(a, axis=1)
    zero = ~(np.isfinite(a).all(axis=1) & (norm > 0))
    reasons = {"zero or non-finite accelerometer": zero}
    if gravity is not None:
        if not (np.isfinite(gravity) and gravity > 0):
            raise InputError(f"gravity (the size of 1 g in accelerometer units) must be positive; got {gravity}")
        with np.errstate(invalid="ignore"):
            reasons[f"accelerometer magnitude more than {gravity_tolerance:g} g from 1 g"] = (
                np.abs(norm / gravity - 1.0) > gravity_tolerance
            ) & ~zero
    report_degenerate(reasons, single, "roll and pitch")
    bad = np.any(np.stack(list(reasons.values())), axis=0)
    with np.errstate(invalid="ignore", divide="ignore"):
        d = -a / norm[:, None]
    d[bad] = np.nan
    pitch = np.degrees(np.arctan2(-d[:, 0], np.hypot(d[:, 1], d[:, 2]))) + 0.0
    roll = np.degrees(np.arctan2(d[:, 1], d[:, 2])) + 0.0
    with np.errstate(invalid="ignore"):
        roll[np.abs(pitch) > GIMBAL_LOCK_PITCH_DEG] = np.nan
    if single:
        return roll[0], pitch[0]
    return roll, pitch


def triad(
    accelerometer: Any,
    magnetometer: Any,
    *,
    gravity: float | None = None,
    gravity_tolerance: float = DEFAULT_GRAVITY_TOLERANCE,
    min_field_angle_deg: float = DEFAULT_MIN_FIELD_ANGLE_DEG,
) -> np.ndarray:
    """TRIAD attitude: quaternions (w, x, y, z) of the body→NED rotation whose rows are ``n, e, d``.

    Gravity is the primary vector (kept exactly); the field only fixes the rotation
    about it, so north is magnetic north (apply the declination with
    :func:`rumbo.orientation.heading.true_heading` or use :func:`wahba` with a reference field).

    Examples
    --------
    Level, nose to magnetic east:

    >>> triad([0.0, 0.0, -1.0], [0.0, -0.2, 0.4]).round(6) + 0.0
    array([0.707107, 0.      , 0.      , 0.707107])
    """
    frame, _ = checked_level_frame(
        accelerometer,
        magnetometer,
        "TRIAD attitude",
        gravity=gravity,
        gravity_tolerance=gravity_tolerance,
        min_field_angle_deg=min_field_angle_deg,
    )
    q = matrix_to_quaternion(frame.matrix)
    return q[0] if frame.single else q


def _svd_rotation(profile: np.ndarray) -> np.ndarray:
    """The rotation R maximising tr(Rᵀ B) for each (3, 3) ``profile`` B (Markley's SVD method)."""
    u, _, vt = np.linalg.svd(profile)
    sign = np.linalg.det(u) * np.linalg.det(vt)
    middle = np.zeros_like(profile)
    middle[:, 0, 0] = 1.0
    middle[:, 1, 1] = 1.0
    middle[:, 2, 2] = sign
    return u @ middle @ vt


def _davenport(profile: np.ndarray) -> np.ndarray:
    """Davenport's q-method for R maximising tr(Rᵀ B): the top eigenvector of K(Bᵀ)."""
    b = np.swapaxes(profile, 1, 2)  # Markley's B = Σ w b rᵀ, for the world→body matrix Rᵀ
    k = np.zeros((profile.shape[0], 4, 4))
    sigma = np.trace(b, axis1=1, axis2=2)
    k[:, :3, :3] = b + np.swapaxes(b, 1, 2) - sigma[:, None, None] * np.eye(3)
    z = np.stack([b[:, 1, 2] - b[:, 2, 1], b[:, 2, 0] - b[:, 0, 2], b[:, 0, 1] - b[:, 1, 0]], axis=1)
    k[:, :3, 3] = z
    k[:, 3, :3] = z
    k[:, 3, 3] = sigma
    _, vectors = np.linalg.eigh(k)
    top = vectors[:, :, -1]  # (x, y, z, w) with Markley's convention equals R's Hamilton quaternion
    q = np.column_stack([top[:, 3], top[:, :3]])
    return np.where(q[:, :1] < 0, -q, q)


def wahba(
    accelerometer: Any,
    magnetometer: Any,
    field_ned: Sequence[float] | None = None,
    *,
    weights: Sequence[float] = (1.0, 1.0),
    method: str = "q-method",
    gravity: float | None = None,
    gravity_tolerance: float = DEFAULT_GRAVITY_TOLERANCE,
    min_field_angle_deg: float = DEFAULT_MIN_FIELD_ANGLE_DEG,
) -> np.ndarray:
    """Optimal attitude from gravity and field (Wahba's problem), quaternions (w, x, y, z).

    Minimises ``w_g |ĝ_world - R ĝ_body|² + w_m |m̂_world - R m̂_body|²`` with the body
    observations ``ĝ_body = -a/|a|`` and ``m̂_body = m/|m|``, the world references
    ``ĝ_world = (0, 0, 1)`` and ``m̂_world = field_ned/|field_ned|``.

    Parameters
    ----------
    accelerometer, magnetometer : array_like, shape (N, 3) or (3,)
        Body-frame samples.
    field_ned : 3 floats, optional
        The local field in NED (e.g. from :func:`rumbo.earth.geomag.field`), any scale. It
        carries the declination, so the attitude is then relative to true north. When
        omitted, each sample's reference is magnetic north with that sample's own
        measured inclination: the attitude is relative to magnetic north and equals
        :func:`triad` exactly.
    weights : 2 floats
        ``(w_g, w_m)``, e.g. inverse variances of the two unit vectors.
    method : {"q-method", "svd"}
        Davenport's eigenvector solution or the SVD solution (the same optimum).

    Examples
    --------
    >>> field = [0.2, 0.0, 0.4]                      # the field in NED
    >>> q = wahba([0.0, 0.0, -1.0], [0.0, -0.2, 0.4], field)   # nose to east
    >>> q.round(6) + 0.0
    array([0.707107, 0.      , 0.      , 0.707107])
    """
    w = np.array(weights, dtype=float).reshape(-1)
    if w.shape != (2,) or not np.all(np.isfinite(w)) or np.any(w < 0) or not np.any(w > 0):
        raise InputError(f"weights must be two non-negative numbers (gravity, field), not both zero; got {weights!r}")
    if method not in ("q-method", "svd"):
        raise InputError(f"method must be 'q-method' or 'svd'; got {method!r}")
    frame, bad = checked_level_frame(
        accelerometer,
        magnetometer,
        "Wahba attitude",
        gravity=gravity,
        gravity_tolerance=gravity_tolerance,
        min_field_angle_deg=min_field_angle_deg,
    )
    m, _ = as_samples(magnetometer, "magnetometer")
    with np.errstate(invalid="ignore", divide="ignore"):
        m_body = m / np.linalg.norm(m, axis=1)[:, None]
    g_body = frame.down
    n = g_body.shape[0]
    if field_ned is None:
        sin_dip = np.einsum("ij,ij->i", g_body, m_body)
        m_world = np.column_stack([np.sqrt(np.clip(1 - sin_dip**2, 0.0, None)), np.zeros(n), sin_dip])
    else:
        f = np.array(field_ned, dtype=float).reshape(-1)
        if f.shape != (3,) or not np.all(np.isfinite(f)) or not np.any(f):
            raise InputError(f"field_ned must be 3 finite numbers (north, east, down), not all zero; got {field_ned!r}")
        m_world = np.tile(f / np.linalg.norm(f), (n, 1))
        if np.linalg.norm(np.cross(f / np.linalg.norm(f), [0.0, 0.0, 1.0])) < np.sin(np.radians(min_field_angle_deg)):
            raise InputError("field_ned is parallel to gravity (a magnetic pole): heading is undefined there")
    g_world = np.tile([0.0, 0.0, 1.0], (n, 1))
    profile = w[0] * g_world[:, :, None] * g_body[:, None, :] + w[1] * m_world[:, :, None] * m_body[:, None, :]
    profile[bad] = np.eye(3)
    if method == "svd":
        q = matrix_to_quaternion(_svd_rotation(profile))
    else:
        q = _davenport(profile)
    q[bad] = np.nan
    return q[0] if frame.single else q


def magnetometer_only(magnetometer: Any, field_ned: Sequence[float]) -> np.ndarray:
    """The seed's first attempt (tables 1.1, 1.2): attitude from the magnetometer alone. It cannot work.

    One vector observation fixes only two of the three angles: every rotation about the
    field direction leaves the reading unchanged. This returns the *smallest* rotation
    that turns the measured field direction onto ``field_ned`` — one arbitrary member of
    a one-parameter family of attitudes that all explain the reading equally well. It is
    here to show the failure; use :func:`triad` or :func:`wahba` with an accelerometer.

    Examples
    --------
    Two boards, level and tilted 60° about the field, read exactly the same field, so no
    magnetometer-only method can tell them apart:

    >>> field = np.array([0.6, 0.0, 0.8])
    >>> level = np.eye(3)
    >>> turned = quaternion_to_matrix(np.r_[np.cos(np.pi / 6), np.sin(np.pi / 6) * field])
    >>> np.allclose(level.T @ field, turned.T @ field)
    True
    >>> q = magnetometer_only(turned.T @ field, field)
    >>> bool(np.allclose(quaternion_to_matrix(q), turned))   # it cannot recover the attitude
    False
    """
    m, single = as_samples(magnetometer, "magnetometer")
    f = np.array(field_ned, dtype=float).reshape(-1)
    if f.shape != (3,) or not np.all(np.isfinite(f)) or not np.any(f):
        raise InputError(f"field_ned must be 3 finite numbers (north, east, down), not all zero; got {field_ned!r}")
    norm = np.linalg.norm(m, axis=1)
    bad = ~(np.isfinite(m).all(axis=1) & (norm > 0))
    report_degenerate({"zero or non-finite magnetometer": bad}, single, "magnetometer-only attitude")
    with np.errstate(invalid="ignore", divide="ignore"):
        b = m / norm[:, None]
    r = f / np.linalg.norm(f)
    q = np.column_stack([1.0 + b @ r, np.cross(b, r)])
    opposite = np.abs(q[:, 0]) < 1e-12
    if np.any(opposite):  # a half turn about any axis perpendicular to the field
        perpendicular = np.cross(r, [1.0, 0.0, 0.0] if abs(r[0]) < 0.9 else [0.0, 1.0, 0.0])
        q[opposite] = np.r_[0.0, perpendicular / np.linalg.norm(perpendicular)]
    with np.errstate(invalid="ignore"):
        q = q / np.linalg.norm(q, axis=1)[:, None]
    return q[0] if single else q


def quaternion_axis_heading(quaternion: Any, axis: Sequence[float]) -> np.ndarray:
    """Heading (degrees in ``[0, 360)``) of a body axis for body→NED attitudes; NaN when it is within 5° of vertical.

    This is the defined heading to report where Euler yaw is not (a board on end: the
    heading of its top face, ``axis=(0, 0, -1)``).

    Examples
    --------
    >>> float(quaternion_axis_heading(from_euler_zyx(120.0, -90.0, 0.0), (0, 0, -1)))
    120.0
    """
    u = np.array(axis, dtype=float).reshape(-1)
    if u.shape != (3,) or not np.all(np.isfinite(u)) or not np.any(u):
        raise InputError(f"axis must be a non-zero body vector of 3 numbers; got {axis!r}")
    q, single = as_quaternions(quaternion)
    world = quaternion_to_matrix(q) @ (u / np.linalg.norm(u))
    heading = wrap_heading(np.degrees(np.arctan2(world[:, 1], world[:, 0])))
    with np.errstate(invalid="ignore"):
        heading[np.abs(world[:, 2]) > np.sin(np.radians(MAX_ELEVATION_DEG))] = np.nan
    return heading[0] if single else heading


def in_frame(quaternion: Any, frame: str) -> np.ndarray:
    """Re-express body→NED attitudes as body→``frame`` attitudes (``"NED"``, ``"ENU"`` or ``"NWU"``).

    The body frame stays FRD; only the world axes change (``v_frame = T v_ned``), so the
    rotation becomes ``T R``. Headings are unaffected: they are always clockwise from north.

    Examples
    --------
    A level board facing north, in ENU: its body x (north) is the world's y axis.

    >>> quaternion_to_matrix(in_frame([1.0, 0.0, 0.0, 0.0], "ENU")).round(12) + 0.0
    array([[ 0.,  1.,  0.],
           [ 1.,  0.,  0.],
           [ 0.,  0., -1.]])
    """
    try:
        target = Frame(str(frame).upper())
    except ValueError:
        raise InputError(f"frame must be one of {', '.join(f.value for f in Frame)}; got {frame!r}") from None
    q, single = as_quaternions(quaternion)
    ned_to_frame = to_ned(np.eye(3), target).T  # rows: the frame's axes in NED
    # NED, ENU and NWU are all right-handed (det T = +1), so T R is a proper rotation
    matrices = ned_to_frame @ quaternion_to_matrix(q)
    result = matrix_to_quaternion(matrices)
    return result[0] if single else result
