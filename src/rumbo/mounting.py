"""The magnetometer's mounting on the IMU: the nearest right-angle rotation and the rest
(a convention of the autopilots, beside :mod:`rumbo.conventions`; exports and fits read it).

A calibration from motion (:mod:`rumbo.fit.motion`) gives ``K = R S`` with ``R`` the
rotation from the magnetometer's axes to the IMU's (the gyroscope's). Autopilots name the
usual mountings by a number: ArduPilot's ``COMPASS_ORIENT`` (``enum Rotation``,
``AP_Math/rotations.h``) and PX4's ``CAL_MAGn_ROT`` (``enum Rotation``,
``lib/conversion/rotation.h``) share MAVLink's ``MAV_SENSOR_ORIENTATION`` numbering, each
entry the rotation ``Rz(yaw) Ry(pitch) Rx(roll)`` that takes a vector from the sensor's
axes to the board's. :data:`ORIENTATIONS` lists the entries whose angles are right
angles; they hold each of the 24 right-angle rotations at least once (the first number is
used). :func:`mounting_of` finds the nearest and the fine angle left over, which ArduPilot
can take as a custom rotation (``COMPASS_ORIENT 101``, ``CUST_ROT1_ROLL/PITCH/YAW``).
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np

__all__ = ["Mounting", "ORIENTATIONS", "mounting_of", "orientation_matrix", "CUSTOM_ROTATION"]

#: MAV_SENSOR_ORIENTATION entries of right angles: number → (name, roll, pitch, yaw), degrees.
ORIENTATIONS: dict[int, tuple[str, float, float, float]] = {
    0: ("NONE", 0, 0, 0),
    2: ("YAW_90", 0, 0, 90),
    4: ("YAW_180", 0, 0, 180),
    6: ("YAW_270", 0, 0, 270),
    8: ("ROLL_180", 180, 0, 0),
    10: ("ROLL_180_YAW_90", 180, 0, 90),
    12: ("PITCH_180", 0, 180, 0),
    14: ("ROLL_180_YAW_270", 180, 0, 270),
    16: ("ROLL_90", 90, 0, 0),
    18: ("ROLL_90_YAW_90", 90, 0, 90),
    20: ("ROLL_270", 270, 0, 0),
    22: ("ROLL_270_YAW_90", 270, 0, 90),
    24: ("PITCH_90", 0, 90, 0),
    25: ("PITCH_270", 0, 270, 0),
    26: ("PITCH_180_YAW_90", 0, 180, 90),
    27: ("PITCH_180_YAW_270", 0, 180, 270),
    28: ("ROLL_90_PITCH_90", 90, 90, 0),
    29: ("ROLL_180_PITCH_90", 180, 90, 0),
    30: ("ROLL_270_PITCH_90", 270, 90, 0),
    31: ("ROLL_90_PITCH_180", 90, 180, 0),
    32: ("ROLL_270_PITCH_180", 270, 180, 0),
    33: ("ROLL_90_PITCH_270", 90, 270, 0),
    34: ("ROLL_180_PITCH_270", 180, 270, 0),
    35: ("ROLL_270_PITCH_270", 270, 270, 0),
    36: ("ROLL_90_PITCH_180_YAW_90", 90, 180, 90),
    37: ("ROLL_90_YAW_270", 90, 0, 270),
}
#: ArduPilot's first custom rotation (firmware 4.3 on): COMPASS_ORIENT value.
CUSTOM_ROTATION = 101


def orientation_matrix(number: int) -> np.ndarray:
    """The rotation (sensor axes → board axes) of a MAV_SENSOR_ORIENTATION number.

    Examples
    --------
    >>> orientation_matrix(2).round(12).tolist()   # YAW_90: x → y, y → -x
    [[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]]
    """
    from scipy.spatial.transform import Rotation  # scipy only when a mounting is asked for

    _, roll, pitch, yaw = ORIENTATIONS[number]
    return Rotation.from_euler("ZYX", [yaw, pitch, roll], degrees=True).as_matrix()


@dataclasses.dataclass(frozen=True)
class Mounting:
    """How the magnetometer sits on the IMU.

    Attributes
    ----------
    rotation : ndarray (3, 3)
        Magnetometer axes → IMU axes.
    orientation : int
        The nearest right-angle MAV_SENSOR_ORIENTATION number (ArduPilot's
        ``COMPASS_ORIENT``, PX4's ``CAL_MAGn_ROT``).
    name : str
        Its name, e.g. ``"ROLL_180_YAW_90"``.
    residual_deg : float
        Angle between the mounting and that orientation, degrees.
    roll_deg, pitch_deg, yaw_deg : float
        The whole mounting as ZYX angles (a custom rotation).
    """

    rotation: np.ndarray
    orientation: int
    name: str
    residual_deg: float
    roll_deg: float
    pitch_deg: float
    yaw_deg: float

    @property
    def fine(self) -> np.ndarray:
        """The rotation left after the right-angle one: ``rotation = orientation · fine``."""
        return orientation_matrix(self.orientation).T @ self.rotation

    def to_dict(self) -> dict[str, Any]:
        return {
            "rotation": np.asarray(self.rotation).tolist(),
            "orientation": self.orientation,
            "name": self.name,
            "residual_deg": self.residual_deg,
            "roll_deg": self.roll_deg,
            "pitch_deg": self.pitch_deg,
            "yaw_deg": self.yaw_deg,
        }

    def describe(self) -> str:
        return (
            f"the magnetometer is mounted {self.name} on the IMU (COMPASS_ORIENT / CAL_MAGn_ROT {self.orientation}) "
            f"and {self.residual_deg:.2g}° off it; the whole mounting is roll {self.roll_deg:.1f}°, "
            f"pitch {self.pitch_deg:.1f}°, yaw {self.yaw_deg:.1f}°"
        )


def mounting_of(matrix: Any) -> Mounting:
    """The mounting of a calibration matrix ``K`` (its polar rotation) or of a rotation.

    Examples
    --------
    >>> turned = np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])   # x ↔ y, z → -z
    >>> from scipy.spatial.transform import Rotation
    >>> m = mounting_of(2.0 * turned @ Rotation.from_euler("x", 1.5, degrees=True).as_matrix())
    >>> m.orientation, m.name, round(m.residual_deg, 6)
    (10, 'ROLL_180_YAW_90', 1.5)

    A matrix that mirrors the axes (``det K < 0``) has no mounting; its negative's is given
    (a calibration from motion cannot tell a field from its opposite).
    """
    from scipy.spatial.transform import Rotation

    k = np.asarray(matrix, dtype=float)
    if np.linalg.det(k) < 0:
        k = -k
    u, _, vt = np.linalg.svd(k)
    rotation = u @ vt
    if np.linalg.det(rotation) < 0:
        u[:, -1] *= -1
        rotation = u @ vt
    angles = {
        number: float(np.degrees(Rotation.from_matrix(orientation_matrix(number).T @ rotation).magnitude()))
        for number in ORIENTATIONS
    }
    best = min(angles, key=lambda n: (round(angles[n], 9), n))
    yaw, pitch, roll = Rotation.from_matrix(rotation).as_euler("ZYX", degrees=True)
    return Mounting(rotation, best, ORIENTATIONS[best][0], angles[best], float(roll), float(pitch), float(yaw))
