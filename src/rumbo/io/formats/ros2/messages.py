"""What rumbo takes from each ROS 2 message type, in rumbo's frames.

Message definitions are ROS 2's ``sensor_msgs`` and ``nav_msgs`` (Humble):

- ``MagneticField.magnetic_field`` (tesla);
- ``Imu``: ``linear_acceleration`` (m/s²), ``angular_velocity`` (rad/s) unless
  ``angular_velocity_covariance[0]`` is −1 (no estimate), ``orientation`` unless
  ``orientation_covariance[0]`` is −1;
- ``Odometry.pose.pose.orientation`` (of ``child_frame_id`` in ``header.frame_id``);
- ``NavSatFix``: ``latitude``, ``longitude`` (degrees), ``altitude`` (metres above the
  WGS 84 ellipsoid), where ``status.status`` is a fix (≥ 0);
- ``BatteryState.current`` (A, negative when discharging: rumbo's current is positive
  when discharging, so its sign is turned).

Frames (REP 103): body frames are x forward, y left, z up (FLU) and world frames ENU,
except frames whose ``frame_id`` ends in ``_ned``, which are FRD / NED already. Vectors
become FRD (:func:`rumbo.conventions.flu_to_frd`), orientations FRD → NED
(:func:`rumbo.conventions.flu_enu_to_frd_ned`), each exactly once, here.
"""

from __future__ import annotations

import numpy as np

from ....conventions import flu_enu_to_frd_ned, flu_to_frd

__all__ = [
    "MAGNETIC_FIELD",
    "IMU",
    "ODOMETRY",
    "NAV_SAT_FIX",
    "BATTERY_STATE",
    "stamp",
    "is_ned",
    "body_vectors",
    "attitudes",
    "VALUES",
]

MAGNETIC_FIELD = "sensor_msgs/msg/MagneticField"
IMU = "sensor_msgs/msg/Imu"
ODOMETRY = "nav_msgs/msg/Odometry"
NAV_SAT_FIX = "sensor_msgs/msg/NavSatFix"
BATTERY_STATE = "sensor_msgs/msg/BatteryState"

_NAN3 = (np.nan, np.nan, np.nan)
_NAN4 = (np.nan, np.nan, np.nan, np.nan)


def stamp(message, bag_time_ns: int) -> int:
    """The message's ``header.stamp`` in integer nanoseconds (the bag's receive time when it
    is zero): integers, since seconds since 1970 as a float lose the sub-microsecond part."""
    header_stamp = message.header.stamp
    nanoseconds = int(header_stamp.sec) * 1_000_000_000 + int(header_stamp.nanosec)
    return nanoseconds if nanoseconds > 0 else int(bag_time_ns)


def is_ned(frame_id: str) -> bool:
    """REP 103: a frame id ending in ``_ned`` is NED (world) or FRD (body)."""
    return str(frame_id).lower().endswith("_ned")


def _vector(vector) -> tuple[float, float, float]:
    return (vector.x, vector.y, vector.z)


def _quaternion(quaternion) -> tuple[float, float, float, float]:
    return (quaternion.w, quaternion.x, quaternion.y, quaternion.z)


def _known(covariance) -> bool:
    return len(covariance) == 0 or covariance[0] != -1.0


def _imu(message) -> tuple:
    acceleration = _vector(message.linear_acceleration)
    rate = _vector(message.angular_velocity) if _known(message.angular_velocity_covariance) else _NAN3
    orientation = _quaternion(message.orientation) if _known(message.orientation_covariance) else _NAN4
    return (*acceleration, *rate, *orientation)


def _fix(message) -> tuple:
    if message.status.status < 0:
        return _NAN3
    return (message.latitude, message.longitude, message.altitude)


#: Message type → a function of one message giving the numbers rumbo keeps of it (a row).
VALUES = {
    MAGNETIC_FIELD: lambda message: _vector(message.magnetic_field),
    IMU: _imu,
    ODOMETRY: lambda message: _quaternion(message.pose.pose.orientation),
    NAV_SAT_FIX: _fix,
    BATTERY_STATE: lambda message: (-message.current,),
}


def body_vectors(values: np.ndarray, ned: bool) -> np.ndarray:
    """Body-frame vectors (N×3) in FRD: FLU ones turned, ``_ned`` ones as they are."""
    return np.asarray(values, dtype=float) if ned else flu_to_frd(values)


def attitudes(values_wxyz: np.ndarray, ned: bool) -> np.ndarray:
    """Orientations (N×4, w x y z) as FRD → NED quaternions, NaN where unknown."""
    if not ned:
        return flu_enu_to_frd_ned(values_wxyz)
    q = np.array(values_wxyz, dtype=float)
    with np.errstate(invalid="ignore", over="ignore"):
        norm = np.linalg.norm(q, axis=1)
        good = np.isfinite(norm) & (norm > 0.5)
        q[good] /= norm[good, None]
    q[~good] = np.nan
    return q
