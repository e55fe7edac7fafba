"""Unit quaternions (w, x, y, z), scalar first, for body→world attitudes.

Conventions (``docs/conventions.md``): a quaternion ``q`` stands for the rotation
matrix ``R(q)`` that maps body vectors to world vectors, ``v_world = R(q) @ v_body``
(Hamilton product, active rotation; the same rotation as
``scipy.spatial.transform.Rotation.from_quat([x, y, z, w])``). Functions return the
representative with ``w >= 0``. Euler angles are the ZYX (yaw, pitch, roll) sequence,
``R = Rz(yaw) · Ry(pitch) · Rx(roll)``, in degrees, and are for display only: at pitch
±90° yaw and roll are not separately defined, and :func:`euler_zyx` says so.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np

from ..errors import InputError

__all__ = [
    "as_quaternions",
    "quaternion_to_matrix",
    "matrix_to_quaternion",
    "EulerAngles",
    "euler_zyx",
    "from_euler_zyx",
    "GIMBAL_LOCK_PITCH_DEG",
]

#: :func:`euler_zyx` reports yaw and roll as undefined when |pitch| exceeds this. Within
#: 5° of ±90° any error of the attitude is amplified by tan(pitch) > 11 in yaw and roll.
GIMBAL_LOCK_PITCH_DEG = 85.0


def as_quaternions(values: Any, name: str = "quaternion") -> tuple[np.ndarray, bool]:
    """``values`` as a new float64 (N, 4) array of unit quaternions and whether it was one."""
    try:
        q = np.array(values, dtype=np.float64, copy=True)
    except (TypeError, ValueError) as exc:
        raise InputError(
            f"{name} must be numbers (w, x, y, z) shaped (N, 4) or (4,); could not convert: {exc}"
        ) from None
    single = q.shape == (4,)
    q = q.reshape(1, 4) if single else q
    if q.ndim != 2 or q.shape[1] != 4:
        raise InputError(f"{name} must have shape (N, 4) or (4,) as (w, x, y, z); got shape {q.shape}")
    norm = np.linalg.norm(q, axis=1)
    with np.errstate(invalid="ignore"):
        bad = np.isfinite(norm) & (np.abs(norm - 1.0) > 1e-6)
    if np.any(bad):
        raise InputError(
            f"{name} must be unit quaternions; row {int(np.flatnonzero(bad)[0])} has norm "
            f"{norm[bad][0]:.6g} (normalise it first)"
        )
    return q / norm[:, None], single


def quaternion_to_matrix(quaternion: Any) -> np.ndarray:
    """Rotation matrices ``R(q)`` (body→world), shape (N, 3, 3) or (3, 3).

    Examples
    --------
    >>> quaternion_to_matrix([np.cos(np.pi / 4), 0, 0, np.sin(np.pi / 4)]).round(12)  # yaw 90°
    array([[ 0., -1.,  0.],
           [ 1.,  0.,  0.],
           [ 0.,  0.,  1.]])
    """
    q, single = as_quaternions(quaternion)
    w, x, y, z = q.T
    matrix = np.empty((q.shape[0], 3, 3))
    matrix[:, 0, 0] = 1 - 2 * (y * y + z * z)
    matrix[:, 0, 1] = 2 * (x * y - w * z)
    matrix[:, 0, 2] = 2 * (x * z + w * y)
    matrix[:, 1, 0] = 2 * (x * y + w * z)
    matrix[:, 1, 1] = 1 - 2 * (x * x + z * z)
    matrix[:, 1, 2] = 2 * (y * z - w * x)
    matrix[:, 2, 0] = 2 * (x * z - w * y)
    matrix[:, 2, 1] = 2 * (y * z + w * x)
    matrix[:, 2, 2] = 1 - 2 * (x * x + y * y)
    return matrix[0] if single else matrix


def matrix_to_quaternion(matrix: Any) -> np.ndarray:
    """Quaternions (w, x, y, z), ``w >= 0``, of rotation matrices (Shepperd's method); NaN rows stay NaN.

    Examples
    --------
    >>> matrix_to_quaternion(np.diag([1.0, -1.0, -1.0]))  # roll 180°
    array([0., 1., 0., 0.])
    """
    r = np.array(matrix, dtype=np.float64, copy=True)
    single = r.shape == (3, 3)
    r = r.reshape(1, 3, 3) if single else r
    if r.ndim != 3 or r.shape[1:] != (3, 3):
        raise InputError(f"matrix must have shape (N, 3, 3) or (3, 3); got {r.shape}")
    diagonal = np.stack([r[:, 0, 0] + r[:, 1, 1] + r[:, 2, 2], r[:, 0, 0], r[:, 1, 1], r[:, 2, 2]], axis=1)
    choice = np.argmax(np.nan_to_num(diagonal, nan=-np.inf), axis=1)
    q = np.full((r.shape[0], 4), np.nan)
    skew = np.stack([r[:, 2, 1] - r[:, 1, 2], r[:, 0, 2] - r[:, 2, 0], r[:, 1, 0] - r[:, 0, 1]], axis=1)
    sym = np.stack([r[:, 0, 1] + r[:, 1, 0], r[:, 0, 2] + r[:, 2, 0], r[:, 1, 2] + r[:, 2, 1]], axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        rows = choice == 0
        s = 2.0 * np.sqrt(1.0 + diagonal[rows, 0])
        q[rows] = np.column_stack([s / 4, skew[rows, 0] / s, skew[rows, 1] / s, skew[rows, 2] / s])
        for axis in (1, 2, 3):
            rows = choice == axis
            trace_part = 1.0 + 2.0 * diagonal[rows, axis] - diagonal[rows, 0]
            s = 2.0 * np.sqrt(trace_part)
            block = np.empty((int(rows.sum()), 4))
            block[:, 0] = skew[rows, axis - 1] / s
            block[:, axis] = s / 4
            others = [i for i in (1, 2, 3) if i != axis]
            pairs = {(1, 2): 0, (1, 3): 1, (2, 3): 2}
            for other in others:
                block[:, other] = sym[rows, pairs[tuple(sorted((axis, other)))]] / s
            q[rows] = block
        q = q / np.linalg.norm(q, axis=1)[:, None]
    q = np.where(q[:, :1] < 0, -q, q)
    return q[0] if single else q


@dataclasses.dataclass(frozen=True, eq=False)
class EulerAngles:
    """ZYX Euler angles for display, in degrees.

    Attributes
    ----------
    yaw_deg : ndarray
        Heading of the forward axis, clockwise from north in ``[0, 360)``; NaN at gimbal lock.
    pitch_deg : ndarray
        Nose up positive, in ``[-90, 90]``; always defined.
    roll_deg : ndarray
        Right wing down positive, in ``(-180, 180]``; NaN at gimbal lock.
    gimbal_lock : ndarray of bool
        Where |pitch| exceeds the gimbal-lock limit, so yaw and roll are undefined; use
        :func:`rumbo.orientation.attitude.quaternion_axis_heading` with a horizontal body axis there.
    """

    yaw_deg: np.ndarray
    pitch_deg: np.ndarray
    roll_deg: np.ndarray
    gimbal_lock: np.ndarray


def euler_zyx(quaternion: Any, *, gimbal_lock_pitch_deg: float = GIMBAL_LOCK_PITCH_DEG) -> EulerAngles:
    """ZYX Euler angles (yaw, pitch, roll) of body→NED attitudes, for display.

    Where ``|pitch| > gimbal_lock_pitch_deg`` yaw and roll are NaN and ``gimbal_lock`` is
    True: there only their sum or difference is defined, and an attitude error ε moves
    them by about ε·tan(pitch).

    Examples
    --------
    >>> angles = euler_zyx(from_euler_zyx(30.0, 10.0, -5.0))
    >>> [round(float(v), 9) for v in (angles.yaw_deg, angles.pitch_deg, angles.roll_deg)]
    [30.0, 10.0, -5.0]
    >>> bool(euler_zyx(from_euler_zyx(30.0, -90.0, 0.0)).gimbal_lock)
    True
    """
    q, single = as_quaternions(quaternion)
    r = quaternion_to_matrix(q)
    pitch = np.degrees(np.arctan2(-r[:, 2, 0], np.hypot(r[:, 0, 0], r[:, 1, 0])))
    yaw = np.mod(np.degrees(np.arctan2(r[:, 1, 0], r[:, 0, 0])), 360.0)
    yaw = np.where(yaw >= 360.0, 0.0, yaw)
    roll = np.degrees(np.arctan2(r[:, 2, 1], r[:, 2, 2]))
    with np.errstate(invalid="ignore"):
        locked = np.abs(pitch) > gimbal_lock_pitch_deg
    yaw[locked] = np.nan
    roll[locked] = np.nan
    if single:
        return EulerAngles(yaw[0], pitch[0], roll[0], locked[0])
    return EulerAngles(yaw, pitch, roll, locked)


def from_euler_zyx(yaw_deg: Any, pitch_deg: Any, roll_deg: Any) -> np.ndarray:
    """Quaternions of ``R = Rz(yaw) · Ry(pitch) · Rx(roll)`` (angles in degrees, broadcast).

    Examples
    --------
    >>> from_euler_zyx(90.0, 0.0, 0.0).round(6)
    array([0.707107, 0.      , 0.      , 0.707107])
    """
    yaw, pitch, roll = np.broadcast_arrays(
        *(np.radians(np.asarray(v, dtype=float)) / 2 for v in (yaw_deg, pitch_deg, roll_deg))
    )
    cy, sy, cp, sp, cr, sr = np.cos(yaw), np.sin(yaw), np.cos(pitch), np.sin(pitch), np.cos(roll), np.sin(roll)
    q = np.stack(
        [
            cy * cp * cr + sy * sp * sr,
            cy * cp * sr - sy * sp * cr,
            cy * sp * cr + sy * cp * sr,
            sy * cp * cr - cy * sp * sr,
        ],
        axis=-1,
    )
    return np.where(q[..., :1] < 0, -q, q)
