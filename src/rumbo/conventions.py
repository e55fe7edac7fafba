"""Frames, units and sign conventions, declared once for the whole package.

See ``docs/conventions.md`` for the prose version. In short:

- **Body frame**: x forward, y right, z down (FRD).
- **World frame**: north, east, down (NED). :class:`Frame` names the alternatives.
- **Attitude**: a rotation ``R`` maps body vectors to world vectors,
  ``v_world = R @ v_body``; Euler angles are ZYX (yaw, pitch, roll), for display only.
- **Accelerometer**: reads specific force, so a level board at rest reads ``(0, 0, -g)``.
- **Heading**: degrees clockwise from north, in ``[0, 360)``; declination is east-positive
  and ``true = magnetic + declination``.
- **Angles** are degrees at every public boundary, radians inside.
- **Magnetic field** inside the library: whatever unit the raw samples carry; a
  :class:`~rumbo.model.Calibration` records its input and output units.
"""

from __future__ import annotations

import enum

import numpy as np

__all__ = [
    "Frame",
    "STANDARD_GRAVITY",
    "FIELD_UNITS",
    "unit_scale",
    "to_ned",
    "FLU_TO_FRD",
    "ENU_TO_NED",
    "flu_to_frd",
    "flu_enu_to_frd_ned",
]

#: Standard gravity in m/s² (the accelerometer's "1 g").
STANDARD_GRAVITY = 9.80665


class Frame(str, enum.Enum):
    """A world frame convention, named by the directions of its x, y and z axes."""

    NED = "NED"
    ENU = "ENU"
    NWU = "NWU"


# Rows: the world-frame axes of each convention expressed in NED.
_TO_NED = {
    Frame.NED: np.eye(3),
    Frame.ENU: np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]]),
    Frame.NWU: np.array([[1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, -1.0]]),
}


def to_ned(vectors: np.ndarray, frame: Frame | str) -> np.ndarray:
    """Express world-frame vectors given in ``frame`` in NED.

    Examples
    --------
    >>> to_ned(np.array([1.0, 2.0, 3.0]), "ENU")  # east=1, north=2, up=3
    array([ 2.,  1., -3.])
    """
    return np.asarray(vectors, dtype=float) @ _TO_NED[Frame(frame)].T


#: A z-up body frame (x forward, y left, z up: ROS REP 103, BROAD's IMU) expressed in FRD:
#: a 180° turn about x, so x (and the heading it defines) is unchanged. Readers of logs in
#: such a frame convert at their boundary; everything after them is FRD.
FLU_TO_FRD = np.diag([1.0, -1.0, -1.0])


#: ENU world vectors expressed in NED (east and north swap, up becomes down): a rotation of
#: 180° about the horizontal axis halfway between north and east.
ENU_TO_NED = _TO_NED[Frame.ENU].copy()


def flu_to_frd(vectors: np.ndarray | None) -> np.ndarray | None:
    """Vectors (N×3) in a z-up FLU body frame, expressed in FRD (None stays None).

    Examples
    --------
    >>> flu_to_frd(np.array([[1.0, 2.0, 9.81]]))
    array([[ 1.  , -2.  , -9.81]])
    """
    return None if vectors is None else np.asarray(vectors, dtype=float) @ FLU_TO_FRD.T


def flu_enu_to_frd_ned(quaternions_wxyz: np.ndarray) -> np.ndarray:
    """Attitudes of a z-up body (FLU) in ENU as attitudes of the FRD body in NED.

    ``quaternions_wxyz`` (N×4, scalar first, Hamilton) rotate FLU body vectors into ENU
    (ROS REP 103 ``sensor_msgs/Imu.orientation``, BROAD's ``opt_quat``). The result rotates
    FRD body vectors into NED: ``R_ned = ENU_TO_NED · R_enu · FLU_TO_FRD`` (``FLU_TO_FRD``
    is its own inverse), normalised, with ``w >= 0``. Rows that are not finite or have a
    norm below 0.5 (no orientation) become NaN rows.

    Examples
    --------
    A level z-up board with x pointing east (identity in ENU) heads 90°: a turn of 90°
    about down.

    >>> flu_enu_to_frd_ned(np.array([[1.0, 0.0, 0.0, 0.0]])).round(6) + 0.0
    array([[0.707107, 0.      , 0.      , 0.707107]])
    """
    from scipy.spatial.transform import Rotation

    q = np.asarray(quaternions_wxyz, dtype=float).reshape(-1, 4)
    out = np.full(q.shape, np.nan)
    with np.errstate(over="ignore", invalid="ignore"):
        norm = np.linalg.norm(q, axis=1)
    good = np.isfinite(q).all(axis=1) & np.isfinite(norm) & (norm > 0.5)
    if good.any():
        attitude = Rotation.from_quat(q[good][:, [1, 2, 3, 0]] / norm[good, None])
        converted = Rotation.from_matrix(ENU_TO_NED) * attitude * Rotation.from_matrix(FLU_TO_FRD)
        wxyz = converted.as_quat()[:, [3, 0, 1, 2]]
        wxyz *= np.where(wxyz[:, :1] < 0, -1.0, 1.0)
        out[good] = wxyz
    return out


#: Magnetic-field units rumbo understands, with their size in nanotesla.
FIELD_UNITS = {
    "T": 1e9,
    "mT": 1e6,
    "uT": 1e3,
    "nT": 1.0,
    "gauss": 1e5,
    "mgauss": 1e2,
}


def unit_scale(from_unit: str, to_unit: str) -> float:
    """Factor that converts a field value from ``from_unit`` to ``to_unit``.

    Examples
    --------
    >>> unit_scale("gauss", "uT")
    100.0
    """
    from .errors import InputError

    for unit in (from_unit, to_unit):
        if unit not in FIELD_UNITS:
            raise InputError(f"unknown field unit {unit!r}; use one of {', '.join(FIELD_UNITS)}")
    return FIELD_UNITS[from_unit] / FIELD_UNITS[to_unit]
