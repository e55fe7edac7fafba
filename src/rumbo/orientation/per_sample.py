"""Everything the heading command writes, for a whole log: heading, pitch, roll, attitude.

One call combines :func:`rumbo.orientation.attitude.triad`, :func:`rumbo.orientation.heading.tilt_compensated`
and :func:`rumbo.orientation.heading.on_end_heading` (conventions: ``docs/conventions.md``). Where
the board stands on end (|pitch| > 85°) the forward heading, yaw and roll are undefined
(NaN) and ``on_end_heading_deg`` gives the heading of the nose pitched back to level
instead; elsewhere ``on_end_heading_deg`` is NaN. Degenerate samples (zero/NaN vectors,
``|a|`` far from 1 g, field parallel to gravity) are NaN in every column, with one
counted :class:`~rumbo.orientation.level_frame.DegenerateSampleWarning`.
"""

from __future__ import annotations

import dataclasses
import warnings
from collections.abc import Mapping
from typing import Any

import numpy as np

from .attitude import euler_zyx, quaternion_axis_heading, triad
from .heading import on_end_heading, tilt_compensated, true_heading
from .level_frame import DEFAULT_GRAVITY_TOLERANCE, DegenerateSampleWarning

__all__ = ["Orientation", "orient", "from_attitude"]


@dataclasses.dataclass(frozen=True, eq=False)
class Orientation:
    """Per-sample orientation of a log (see :func:`orient`).

    Attributes
    ----------
    heading_deg : ndarray
        Magnetic heading of the forward axis, ``[0, 360)``; NaN on end or degenerate.
    on_end_heading_deg : ndarray
        Magnetic heading of the nose pitched back to level, only where |pitch| > 85°.
    pitch_deg, roll_deg : ndarray
        ZYX Euler pitch and roll (roll NaN on end).
    quaternion : ndarray, shape (N, 4)
        Body→NED attitude (w, x, y, z) relative to magnetic north (TRIAD).
    declination_deg : float or None
        East-positive declination, when known.
    signals : mapping of str to ndarray
        Per-sample signals of the estimator that made the attitude (a fusion filter's rest
        and disturbance flags, its gyroscope bias), written after the other columns.
    """

    heading_deg: np.ndarray
    on_end_heading_deg: np.ndarray
    pitch_deg: np.ndarray
    roll_deg: np.ndarray
    quaternion: np.ndarray
    declination_deg: float | None = None
    signals: Mapping[str, np.ndarray] = dataclasses.field(default_factory=dict)

    @property
    def true_heading_deg(self) -> np.ndarray | None:
        """Heading relative to true north (None without a declination)."""
        if self.declination_deg is None:
            return None
        return true_heading(self.heading_deg, self.declination_deg)

    @property
    def true_on_end_heading_deg(self) -> np.ndarray | None:
        """On-end heading relative to true north (None without a declination)."""
        if self.declination_deg is None:
            return None
        return true_heading(self.on_end_heading_deg, self.declination_deg)

    @property
    def true_quaternion(self) -> np.ndarray | None:
        """Body→NED attitude relative to true north, ``Rz(declination) · R(quaternion)``
        (None without a declination): the magnetic frame turned by the declination about down.

        Examples
        --------
        A level board facing magnetic north where the declination is 90° east faces true east:

        >>> o = Orientation(*(np.zeros(1),) * 4, np.array([[1.0, 0, 0, 0]]), declination_deg=90.0)
        >>> o.true_quaternion.round(6)
        array([[0.707107, 0.      , 0.      , 0.707107]])
        """
        if self.declination_deg is None:
            return None
        half = np.radians(self.declination_deg) / 2
        c, s = np.cos(half), np.sin(half)
        w, x, y, z = self.quaternion.T
        q = np.column_stack([c * w - s * z, c * x - s * y, c * y + s * x, c * z + s * w])
        return np.where(q[:, :1] < 0, -q, q)

    def yaw_deg(self, *, true_north: bool = True) -> np.ndarray:
        """The best defined heading per sample: forward heading, or the on-end heading where the
        board stands on end; relative to true north when the declination is known and ``true_north``."""
        heading = np.where(np.isnan(self.heading_deg), self.on_end_heading_deg, self.heading_deg)
        if true_north and self.declination_deg is not None:
            return true_heading(heading, self.declination_deg)
        return heading

    def columns(self) -> dict[str, np.ndarray]:
        """The columns of ``rumbo heading``, in order."""
        columns = {
            "heading_deg": self.heading_deg,
            "pitch_deg": self.pitch_deg,
            "roll_deg": self.roll_deg,
            "quaternion_w": self.quaternion[:, 0],
            "quaternion_x": self.quaternion[:, 1],
            "quaternion_y": self.quaternion[:, 2],
            "quaternion_z": self.quaternion[:, 3],
            "on_end_heading_deg": self.on_end_heading_deg,
        }
        if self.declination_deg is not None:
            columns["true_heading_deg"] = self.true_heading_deg
            columns["true_on_end_heading_deg"] = self.true_on_end_heading_deg
            for name, values in zip("wxyz", self.true_quaternion.T):
                columns[f"true_quaternion_{name}"] = values
        columns.update(self.signals)
        return columns


def orient(
    accelerometer: Any,
    magnetometer: Any,
    declination_deg: float | None = None,
    *,
    gravity: float | None = None,
    gravity_tolerance: float = DEFAULT_GRAVITY_TOLERANCE,
) -> Orientation:
    """Heading, pitch, roll and attitude for (N, 3) accelerometer and calibrated magnetometer samples.

    Examples
    --------
    A level board facing magnetic east, then one standing on its nose with its top face east:

    >>> o = orient([[0, 0, -1.0], [-1.0, 0, 0]], [[0, -0.2, 0.4], [0.4, -0.2, 0.0]], declination_deg=-9.74)
    >>> o.heading_deg.round(6).tolist(), o.on_end_heading_deg.round(6).tolist()
    ([90.0, nan], [nan, 90.0])
    >>> o.true_heading_deg.round(2).tolist(), o.pitch_deg.round(6).tolist()
    ([80.26, nan], [0.0, -90.0])
    """
    options = dict(gravity=gravity, gravity_tolerance=gravity_tolerance)
    quaternion = np.atleast_2d(triad(accelerometer, magnetometer, **options))  # warns once for degenerate samples
    with warnings.catch_warnings():  # the samples these set to NaN are either counted above or covered by the other
        warnings.simplefilter("ignore", DegenerateSampleWarning)
        heading = np.atleast_1d(tilt_compensated(accelerometer, magnetometer, **options))
        on_end = np.atleast_1d(on_end_heading(accelerometer, magnetometer, **options))
    angles = euler_zyx(quaternion)
    locked = np.asarray(angles.gimbal_lock)
    on_end = np.where(locked, on_end, np.nan)
    if declination_deg is not None:
        true_heading(0.0, declination_deg)  # validates it
    return Orientation(
        heading_deg=heading,
        on_end_heading_deg=on_end,
        pitch_deg=np.atleast_1d(angles.pitch_deg),
        roll_deg=np.atleast_1d(angles.roll_deg),
        quaternion=quaternion,
        declination_deg=None if declination_deg is None else float(declination_deg),
    )


def from_attitude(
    quaternion: Any, declination_deg: float | None = None, *, signals: Mapping[str, np.ndarray] | None = None
) -> Orientation:
    """The :class:`Orientation` of body→NED attitudes (N×4, w x y z; NaN rows stay NaN), with the
    same columns as :func:`orient`: heading and roll are NaN where |pitch| > 85°, and the on-end
    heading there is the heading of the body axis ``sign(pitch) · z`` (the nose pitched back to level).

    Examples
    --------
    Level facing magnetic east, then standing on its nose with its top face east:

    >>> from rumbo.orientation.quaternion import from_euler_zyx
    >>> o = from_attitude(from_euler_zyx([90.0, 90.0], [0.0, -90.0], [0.0, 0.0]))
    >>> o.heading_deg.round(6).tolist(), o.on_end_heading_deg.round(6).tolist(), o.pitch_deg.round(6).tolist()
    ([90.0, nan], [nan, 90.0], [0.0, -90.0])
    """
    q = np.array(quaternion, dtype=float, copy=True).reshape(-1, 4)
    n = q.shape[0]
    known = np.isfinite(q).all(axis=1)
    heading, on_end, pitch, roll = (np.full(n, np.nan) for _ in range(4))
    if known.any():
        angles = euler_zyx(q[known])
        heading[known], pitch[known], roll[known] = angles.yaw_deg, angles.pitch_deg, angles.roll_deg
        belly, top = quaternion_axis_heading(q[known], (0, 0, 1)), quaternion_axis_heading(q[known], (0, 0, -1))
        on_end[known] = np.where(angles.gimbal_lock, np.where(angles.pitch_deg > 0, belly, top), np.nan)
    if declination_deg is not None:
        true_heading(0.0, declination_deg)  # validates it
    return Orientation(
        heading_deg=heading,
        on_end_heading_deg=on_end,
        pitch_deg=pitch,
        roll_deg=roll,
        quaternion=q,
        declination_deg=None if declination_deg is None else float(declination_deg),
        signals=dict(signals or {}),
    )
