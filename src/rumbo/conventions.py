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

__all__ = ["Frame", "STANDARD_GRAVITY", "FIELD_UNITS", "unit_scale", "to_ned", "FLU_TO_FRD", "flu_to_frd"]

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


def flu_to_frd(vectors: np.ndarray | None) -> np.ndarray | None:
    """Vectors (N×3) in a z-up FLU body frame, expressed in FRD (None stays None).

    Examples
    --------
    >>> flu_to_frd(np.array([[1.0, 2.0, 9.81]]))
    array([[ 1.  , -2.  , -9.81]])
    """
    return None if vectors is None else np.asarray(vectors, dtype=float) @ FLU_TO_FRD.T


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
