"""A calibration checked against a recording with known orientations.

The reference log carries the true attitude as ``yaw_deg, pitch_deg, roll_deg`` (ZYX,
body FRD relative to NED, the columns ``rumbo simulate`` writes), or as a reference
orientation quaternion (``SensorLog.attitude`` with ``attitude_reference``, or the
``reference_qw..qz`` columns: BROAD's optical reference), which :func:`with_reference_angles`
turns into those columns. From it:

- the **tilt** of each sample (angle between the body z axis and down);
- the **reference heading** (the yaw) and, when :mod:`rumbo.orientation.heading` and accelerometer
  columns are available, the **measured** tilt-compensated heading;
- for runs at a few fixed poses, the **field error per pose**: the angle between the
  calibrated field and the field expected in that pose, and the magnitude error. The
  expected field is the world-frame field estimated from the run itself (the mean of
  the calibrated samples rotated to NED), so no field model is needed.
"""

from __future__ import annotations

import dataclasses
import warnings

import numpy as np
from scipy.spatial.transform import Rotation

from ..errors import InputError
from ..io import SensorLog
from ..model import Calibration
from ..orientation.heading import tilt_compensated
from ..orientation.quaternion import euler_zyx
from .quality import Quality, assess

__all__ = [
    "ReferenceAnalysis",
    "analyse_reference",
    "reference_attitude",
    "reference_angles",
    "with_reference_angles",
    "REFERENCE_COLUMNS",
    "MAX_POSES",
    "VERTICAL_NOSE_DEG",
]

#: Columns holding the true attitude, in degrees.
REFERENCE_COLUMNS = ("yaw_deg", "pitch_deg", "roll_deg")

#: A run with at most this many distinct attitudes is a known-orientation run (per-pose errors).
MAX_POSES = 60

#: Samples whose nose is within this angle of vertical have no defined heading; they are
#: left out of the heading comparison (the seed's poses 1–6 stand the board on its tail).
VERTICAL_NOSE_DEG = 15.0
#: A reference sample turning slower than this (by its own attitudes) is at rest: the
#: accelerometer then measures gravity alone, and the per-sample heading is a check of the
#: calibration. In motion its tilt is off by degrees and the heading error is the motion's.
REST_RATE_DPS = 5.0


@dataclasses.dataclass(frozen=True, eq=False)
class ReferenceAnalysis:
    """What a known-orientation recording says about a calibration."""

    source: str
    quality: Quality
    tilt_deg: np.ndarray
    reference_heading_deg: np.ndarray
    measured_heading_deg: np.ndarray | None
    heading_note: str
    field_inclination_deg: float
    field_declination_deg: float
    pose_labels: tuple[str, ...] | None
    pose_direction_error_deg: np.ndarray | None
    pose_magnitude_error_percent: np.ndarray | None


def reference_attitude(log: SensorLog) -> Rotation:
    """The body→NED attitude of every sample from the log's reference columns."""
    missing = [name for name in REFERENCE_COLUMNS if name not in log.extra]
    if missing:
        raise InputError(
            f"reference log {log.source or ''} has no {', '.join(missing)} column"
            f"{'s' if len(missing) > 1 else ''}; a reference log needs the true attitude as yaw_deg, "
            "pitch_deg, roll_deg (ZYX degrees, body FRD relative to NED, as 'rumbo simulate' writes)"
        )
    angles = np.column_stack([np.asarray(log.extra[name], dtype=float) for name in REFERENCE_COLUMNS])
    if not np.isfinite(angles).all():
        raise InputError(f"reference log {log.source} has missing or non-numeric attitude values; repair them")
    return Rotation.from_euler("ZYX", angles, degrees=True)


def reference_angles(log: SensorLog) -> dict[str, np.ndarray] | None:
    """ZYX ``yaw_deg``, ``pitch_deg``, ``roll_deg`` of the log's reference orientation
    quaternion (NaN where it is unknown), or None when the log has none.

    The reference is ``log.attitude`` when ``attitude_reference``, else the
    ``reference_qw..qz`` columns.

    Examples
    --------
    >>> turn = np.array([[np.cos(np.pi / 8), 0.0, 0.0, np.sin(np.pi / 8)], [np.nan] * 4])  # 45° yaw
    >>> angles = reference_angles(SensorLog(np.ones((2, 3)), attitude=turn, attitude_reference=True))
    >>> np.round(angles["yaw_deg"], 6).tolist(), bool(np.isnan(angles["roll_deg"][1]))
    ([45.0, nan], True)
    """
    reference = log.reference_attitude
    if reference is None:
        return None
    quaternion = np.asarray(reference, dtype=float)
    angles = {name: np.full(len(quaternion), np.nan) for name in REFERENCE_COLUMNS}
    norms = np.linalg.norm(quaternion, axis=1)
    known = np.isfinite(quaternion).all(axis=1) & (norms > 0)
    if known.any():
        euler = euler_zyx(quaternion[known] / norms[known, None])
        for name, values in zip(REFERENCE_COLUMNS, (euler.yaw_deg, euler.pitch_deg, euler.roll_deg)):
            angles[name][known] = values
    return angles


def with_reference_angles(log: SensorLog) -> tuple[SensorLog, str]:
    """A log whose reference orientation is a quaternion, as one with ``yaw_deg, pitch_deg,
    roll_deg`` columns restricted to the samples where it is known, and a note; ``log``
    unchanged (and ``""``) when it has those columns or no reference orientation."""
    if all(name in log.extra for name in REFERENCE_COLUMNS):
        return log, ""
    angles = reference_angles(log)
    if angles is None:
        return log, ""
    known = np.isfinite(angles["yaw_deg"]) & np.isfinite(angles["pitch_deg"])
    if not known.any():
        raise InputError(f"{log.source or 'the log'}: its reference orientation is unknown (NaN) in every sample")
    restricted = dataclasses.replace(log, extra={**log.extra, **angles}).rows(known)
    source = log.attitude_source or "reference_qw..qz"
    return restricted, (
        f"{log.source}: reference attitude from its reference orientation ({source}), "
        f"{int(known.sum())} of {len(log)} samples where it is known"
    )


def _poses(log: SensorLog) -> tuple[np.ndarray, int]:
    """Pose index of every sample (in order of first appearance) and the number of poses."""
    angles = np.column_stack([np.asarray(log.extra[name], dtype=float) for name in REFERENCE_COLUMNS])
    _, first, inverse = np.unique(np.round(angles, 2), axis=0, return_index=True, return_inverse=True)
    order = np.argsort(np.argsort(first))  # renumber by first appearance
    return order[inverse.reshape(-1)], len(first)


def _heading(
    log: SensorLog, calibrated: np.ndarray, used: np.ndarray, declination_deg: float
) -> tuple[np.ndarray | None, str]:
    """Tilt-compensated heading of the ``used`` samples, and a note saying how it was found."""
    if log.accelerometer is None:
        return None, "the reference log has no accelerometer columns (ax, ay, az), so no tilt-compensated heading"
    if not used.any():
        return None, "every reference sample has the nose near vertical, where heading is undefined"
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        measured = tilt_compensated(log.accelerometer[used], calibrated[used], declination_deg=declination_deg)
    note = f"tilt-compensated heading from rumbo.orientation.heading, declination {declination_deg:+.2f}°"
    if caught:
        note += "; rumbo.orientation.heading warned: " + "; ".join(str(warning.message) for warning in caught[:3])
    return np.asarray(measured, dtype=float), note


def _at_rest(log: SensorLog, attitude: Rotation) -> np.ndarray | None:
    """Samples turning slower than :data:`REST_RATE_DPS` by the reference's own attitudes
    (None without sample times)."""
    if log.time is None or len(log) < 2:
        return None
    steps = np.diff(np.asarray(log.time, dtype=float))
    turned = np.degrees((attitude[1:] * attitude[:-1].inv()).magnitude())
    rate = np.where(steps > 0, turned / np.where(steps > 0, steps, 1.0), np.inf)
    slow = rate < REST_RATE_DPS
    # a sample rests when the steps on both sides of it are slow
    return np.concatenate([[slow[0]], slow[:-1] & slow[1:], [slow[-1]]])


def analyse_reference(log: SensorLog, calibration: Calibration, *, declination_deg: float = 0.0) -> ReferenceAnalysis:
    """Compare ``calibration`` applied to a known-orientation ``log`` with its true attitudes.

    ``declination_deg`` (east-positive) turns the measured magnetic heading into a true
    heading comparable with the reference yaw.

    Examples
    --------
    >>> from rumbo.sim import Magnetometer, simulate_recording, recording_columns
    >>> sensor = Magnetometer(hard_iron=(5.0, 0.0, 0.0))
    >>> run = simulate_recording(sensor, n=180, attitude="table")
    >>> columns = recording_columns(run)
    >>> log = SensorLog(run.magnetometer, extra={k: columns[k] for k in REFERENCE_COLUMNS})
    >>> result = analyse_reference(log, run.truth)
    >>> len(result.pose_labels), round(float(result.pose_direction_error_deg.max()), 6)
    (18, 0.0)
    """
    attitude = reference_attitude(log)
    calibrated = calibration.apply(log.magnetometer) / calibration.field_strength
    quality = assess(calibration, log.magnetometer)
    matrices = attitude.as_matrix().reshape(-1, 3, 3)
    tilt = np.degrees(np.arccos(np.clip(matrices[:, 2, 2], -1.0, 1.0)))
    nose_down = matrices[:, 2, 0]  # down component of the body x axis = -sin(pitch)
    level_enough = np.abs(nose_down) < np.cos(np.radians(VERTICAL_NOSE_DEG))
    reference_heading = np.mod(np.asarray(log.extra["yaw_deg"], dtype=float), 360.0)
    at_rest = _at_rest(log, attitude)
    moving = None if at_rest is None else int(np.count_nonzero(~at_rest))
    if moving is not None and moving > len(log) / 2:  # a recording in motion: compare its rests only
        level_enough = level_enough & at_rest
    else:
        moving = None
    measured, note = _heading(log, calibrated, level_enough, float(declination_deg))
    left_out = int(np.count_nonzero(~level_enough)) - (moving or 0)
    if measured is not None and left_out > 0:
        note += f"; {left_out} samples with the nose within {VERTICAL_NOSE_DEG:g}° of vertical left out"
    if moving is not None:
        note += (
            f"; {moving} of {len(log)} samples turn faster than {REST_RATE_DPS:g}°/s and are left out: in motion "
            "the accelerometer's tilt is off and the per-sample heading measures the motion, not the calibration "
            "(rumbo report --reference-orientation compares the fused heading in motion)"
        )
    world = np.einsum("nij,nj->ni", matrices, calibrated).mean(axis=0)
    field = world / np.linalg.norm(world)
    labels = direction_error = magnitude_error = None
    index, count = _poses(log)
    if count <= MAX_POSES:
        direction_error = np.empty(count)
        magnitude_error = np.empty(count)
        for pose in range(count):
            members = index == pose
            mean = calibrated[members].mean(axis=0)
            expected = attitude[np.flatnonzero(members)[0]].inv().apply(field)
            # atan2(|a × b|, a · b): accurate for small angles, unlike arccos
            direction_error[pose] = np.degrees(np.arctan2(np.linalg.norm(np.cross(mean, expected)), mean @ expected))
            magnitude_error[pose] = 100.0 * (np.linalg.norm(calibrated[members], axis=1).mean() - 1.0)
        labels = tuple(str(pose + 1) for pose in range(count))
    return ReferenceAnalysis(
        source=log.source,
        quality=quality,
        tilt_deg=tilt[level_enough],
        reference_heading_deg=reference_heading[level_enough],
        measured_heading_deg=measured,
        heading_note=note,
        field_inclination_deg=float(np.degrees(np.arcsin(np.clip(field[2], -1.0, 1.0)))),
        field_declination_deg=float(np.degrees(np.arctan2(field[1], field[0]))),
        pose_labels=labels,
        pose_direction_error_deg=direction_error,
        pose_magnitude_error_percent=magnitude_error,
    )
