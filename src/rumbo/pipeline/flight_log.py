"""What a vehicle's own log gives a known-orientation fit: the attitudes, the Earth's field
where and when it was recorded, how far each attitude can be trusted, and the lag its
residuals show.

A vehicle that cannot be tumbled (a heavy rover, a boat, a large multicopter) logs its
attitude — the autopilot's estimator, aided by GPS — and its position. Those attitudes are
the seed's known orientations (:class:`~rumbo.fit.known_orientations.OrientationCalibrator`) and
the World Magnetic Model at the logged position and date is the field they see.

**Yaw and true north.** An autopilot's yaw is relative to true north when its estimator
uses GPS and a declination (ArduPilot's table or ``COMPASS_DEC``, PX4's ``EKF2_MAG_DECL``
from the WMM): the WMM field is in true-north NED, so the two agree. A constant yaw bias
(a GPS-derived yaw's, an optical reference's frame offset) is what ``heading_offset``
estimates.

**How far an attitude is trusted** (:func:`attitude_weights`). Each row's attitude error is
taken as ``σ² = σ0² + (τ ω)² + (β Δa)²``: the estimator's own error :data:`ATTITUDE_ERROR_DEG`,
a timing error :data:`TIMING_ERROR_S` between the attitude's and the magnetometer's stamps
times the turn rate ``ω`` (gyroscope, else the attitude's own rate), and the tilt error
:data:`TILT_ERROR_PER_G_DEG` per g of specific force the attitude does not explain,
``Δa = |a − Rᵀ(0, 0, −1 g)|`` (an accelerating vehicle, whose estimator may take the
acceleration for tilt, or an attitude whose tilt is simply wrong; at rest with a right
attitude it is the accelerometer's noise). The row's weight is ``σ0² / σ²``.

**Lag** (:func:`estimate_lag`). The fit assumes none. An attitude that is ``τ`` late predicts
``h(t − τ) ≈ h + τ (h × ω)`` for the body field ``h`` turning at body rate ``ω``, so the
residuals' component along ``h × ω`` estimates ``τ``; its standard error comes from a
jackknife over time blocks.
"""

from __future__ import annotations

import dataclasses
import datetime
from typing import TYPE_CHECKING, Any

import numpy as np

from ..conventions import wrap180
from ..earth.geomag import field as geomagnetic_field
from ..errors import InputError
from ..fit.known_orientations import OrientationCalibrator, attitudes_from_euler
from ..io import SensorLog
from ..io.log import ESTIMATED_ATTITUDE_COLUMNS, REFERENCE_ATTITUDE_COLUMNS
from ..io.resample import ESTIMATOR_HEALTH
from .settings import EarthField, Settings

if TYPE_CHECKING:
    from scipy.spatial.transform import Rotation

__all__ = [
    "LoggedPoses",
    "logged_poses",
    "field_of_log",
    "attitude_weights",
    "attitude_summary",
    "unhealthy_rows",
    "AttitudeWeights",
    "body_rates",
    "estimate_lag",
    "POSE_COLUMNS",
    "ATTITUDE_ERROR_DEG",
    "TIMING_ERROR_S",
    "TILT_ERROR_PER_G_DEG",
]

#: Columns that carry the known attitude of each row (ZYX degrees, body FRD relative to NED).
POSE_COLUMNS = ("yaw_deg", "pitch_deg", "roll_deg")
#: The attitude error of an estimator at rest (σ0), degrees: a GPS-aided EKF's typical.
ATTITUDE_ERROR_DEG = 0.5
#: The timing error assumed between an attitude's stamp and the magnetometer's (τ), seconds.
TIMING_ERROR_S = 0.01
#: Tilt error per g of acceleration the estimator does not see (β), degrees per g.
TILT_ERROR_PER_G_DEG = 5.0
#: The fewest rows a known-orientation fit needs with a weight above zero.
MIN_TRUSTED_ROWS = 10
#: Time blocks of the lag's jackknife.
_BLOCKS = 10


@dataclasses.dataclass(frozen=True, eq=False)
class LoggedPoses:
    """The known orientation of a log's rows.

    Attributes
    ----------
    rotation : Rotation
        Body → NED attitudes of the rows in ``rows``.
    rows : ndarray of bool, shape (N,)
        Rows that have one (NaN attitudes, where the log lost it, are left out).
    source : str
        ``"yaw_deg, pitch_deg, roll_deg columns"`` or the log's ``attitude_source``.
    logged : bool
        True when the attitude is the log's own (``SensorLog.attitude``), not stated poses.
    reference : bool
        True when it is a reference (ground truth), not the vehicle's estimate.
    """

    rotation: Rotation
    rows: np.ndarray
    source: str
    logged: bool
    reference: bool

    @property
    def missing(self) -> int:
        """Rows without an attitude."""
        return int(np.count_nonzero(~self.rows))


def _missing_poses(log: SensorLog) -> InputError:
    missing = [name for name in POSE_COLUMNS if name not in log.extra]
    return InputError(
        f"{log.source} has no attitude and no numeric {', '.join(missing)} column: known orientations need the "
        "attitude of every row, from the log (an autopilot's ATT, vehicle_attitude, Imu.orientation) or in "
        "yaw_deg,pitch_deg,roll_deg (ZYX degrees, body FRD relative to NED); a column with an empty or non-numeric "
        "cell is not read as numbers"
    )


def logged_poses(log: SensorLog) -> LoggedPoses:
    """The poses of ``log``: its ``yaw_deg, pitch_deg, roll_deg`` columns when it has them
    (stated poses, every row), else its attitude (rows where it is known; in a table that
    ``rumbo apply`` wrote, the ``reference_qw..qz`` or ``attitude_qw..qz`` columns), else a
    clear error.

    Examples
    --------
    >>> log = SensorLog(np.zeros((3, 3)), attitude=np.array([[1.0, 0, 0, 0], [np.nan] * 4, [0, 0, 0, 1.0]]),
    ...                 attitude_source="ArduPilot ATT")
    >>> poses = logged_poses(log)
    >>> poses.rows.tolist(), poses.missing, poses.source, float(poses.rotation.as_euler("ZYX", degrees=True)[1, 0])
    ([True, False, True], 1, 'ArduPilot ATT', 180.0)
    """
    from scipy.spatial.transform import Rotation

    if all(name in log.extra for name in POSE_COLUMNS):
        angles = np.column_stack([log.extra[name] for name in POSE_COLUMNS])
        return LoggedPoses(
            attitudes_from_euler(angles),
            np.ones(len(log), dtype=bool),
            ", ".join(POSE_COLUMNS) + " columns",
            False,
            False,
        )
    quaternions = log.attitude
    reference = bool(log.attitude_reference)
    source = log.attitude_source
    for names, is_reference in ((REFERENCE_ATTITUDE_COLUMNS, True), (ESTIMATED_ATTITUDE_COLUMNS, False)):
        if quaternions is None and all(name in log.extra for name in names):  # a table rumbo apply wrote
            quaternions = np.column_stack([log.extra[name] for name in names])
            reference, source = is_reference, ", ".join(names) + " columns"
    if quaternions is None:
        raise _missing_poses(log)
    quaternions = np.asarray(quaternions, dtype=float)
    norms = np.linalg.norm(quaternions, axis=1)
    rows = np.isfinite(quaternions).all(axis=1) & (np.abs(norms - 1.0) < 0.1)
    if not rows.any():
        raise InputError(f"{log.source}: its attitude ({source or 'unnamed'}) is unknown at every sample")
    rotation = Rotation.from_quat(quaternions[rows][:, [1, 2, 3, 0]])
    return LoggedPoses(rotation, rows, source or "the log's attitude", True, reference)


def _median_longitude(longitude: np.ndarray) -> float:
    """The median of longitudes that may straddle ±180°."""
    first = float(longitude[0])
    return float(wrap180(first + np.median(wrap180(longitude - first))))


def field_of_log(log: SensorLog, settings: Settings, what: str) -> tuple[EarthField, str | None]:
    """The Earth's field of a run: ``settings.earth_field`` when given, else the World
    Magnetic Model at the log's median GPS position on the date of its first sample
    (in ``settings.field_units``), with a note saying so; a clear error when the log has
    neither a position nor a date.

    Examples
    --------
    >>> import datetime
    >>> log = SensorLog(np.zeros((2, 3)), position=np.array([[-34.9, -56.16, 0.0], [np.nan] * 3]),
    ...                 start_utc=datetime.datetime(2012, 7, 1, tzinfo=datetime.timezone.utc))
    >>> field, note = field_of_log(log, Settings(method="orientations"), "--method orientations")
    >>> np.round(field.ned, 2), field.geomagnetic.model
    (array([ 17.44,  -3.02, -14.79]), 'WMM-2010')
    """
    if settings.earth_field is not None:
        return settings.earth_field, None
    position = np.full((0, 3), np.nan) if log.position is None else np.asarray(log.position, dtype=float)
    known = np.isfinite(position[:, :2]).all(axis=1)
    start = log.start_utc
    if not known.any() or start is None:
        lacking = " or ".join(
            name for name, absent in (("GPS position", not known.any()), ("date", start is None)) if absent
        )
        raise InputError(
            f"{what} needs the Earth's field and {log.source or 'the log'} has no {lacking}: give "
            "--field N,E,D (in --field-units) or --location LAT,LON --date YYYY-MM-DD"
        )
    latitude = float(np.median(position[known, 0]))
    longitude = _median_longitude(position[known, 1])
    heights = position[known, 2]
    altitude = float(np.median(heights[np.isfinite(heights)])) if np.isfinite(heights).any() else 0.0
    date = start.astimezone(datetime.timezone.utc)
    geomagnetic = geomagnetic_field(latitude, longitude, altitude, date)
    field = EarthField.from_model(geomagnetic, settings.field_units)
    note = (
        f"the Earth's field is {geomagnetic.model}'s at the log's median GPS position ({latitude:.5f}, "
        f"{longitude:.5f}, {altitude:.0f} m) on {date:%Y-%m-%d}: {geomagnetic.total_nT / 1000:.2f} uT, declination "
        f"{geomagnetic.declination_deg:+.2f} deg, inclination {geomagnetic.inclination_deg:+.2f} deg "
        "(--field or --location/--date override it)"
    )
    return field, note


def body_rates(log: SensorLog, poses: LoggedPoses) -> np.ndarray | None:
    """The body angular rate (rad/s) of the rows in ``poses.rows``: the gyroscope's, else the
    attitudes' own (consecutive rotations over their time step); None without times."""
    if log.gyroscope is not None:
        rates = np.asarray(log.gyroscope, dtype=float)[poses.rows]
        if np.isfinite(rates).all():
            return rates
    if log.time is None or len(poses.rotation) < 3:
        return None
    time = np.asarray(log.time, dtype=float)[poses.rows]
    steps = (poses.rotation[:-1].inv() * poses.rotation[1:]).as_rotvec()
    dt = np.diff(time)
    with np.errstate(divide="ignore", invalid="ignore"):
        forward = np.where(dt[:, None] > 0, steps / dt[:, None], 0.0)
    rates = np.empty((len(time), 3))
    rates[0], rates[-1] = forward[0], forward[-1]
    rates[1:-1] = 0.5 * (forward[:-1] + forward[1:])
    return rates


@dataclasses.dataclass(frozen=True, eq=False)
class AttitudeWeights:
    """Each row's weight (``σ0² / σ²``, 0 where the estimator flagged itself unhealthy) and how
    many rows each cause halved or more."""

    weights: np.ndarray
    turning: int
    accelerating: int
    unhealthy: int
    rate_source: str
    acceleration_checked: bool
    health_checked: bool

    def to_dict(self) -> dict[str, object]:
        return {
            "model": f"sigma^2 = {ATTITUDE_ERROR_DEG:g}^2 + ({TIMING_ERROR_S:g} s * rate)^2 + "
            f"({TILT_ERROR_PER_G_DEG:g} deg/g * |a - R^T g|)^2 deg^2; weight 0 where the estimator is unhealthy",
            "halved_by_turning": self.turning,
            "halved_by_acceleration": self.accelerating,
            "left_out_unhealthy": self.unhealthy,
            "rate_from": self.rate_source,
            "acceleration_checked": self.acceleration_checked,
            "health_checked": self.health_checked,
        }


def unhealthy_rows(log: SensorLog) -> np.ndarray:
    """Rows at or near which the log's estimator flagged itself unhealthy (its
    ``estimator_healthy`` column below 1; all False without one)."""
    health = log.extra.get(ESTIMATOR_HEALTH)
    if health is None:
        return np.zeros(len(log), dtype=bool)
    health = np.asarray(health, dtype=float)
    return np.isfinite(health) & (health < 1.0)


def _acceleration_g(log: SensorLog, poses: LoggedPoses) -> np.ndarray | None:
    """``|a − Rᵀ(0, 0, −1 g)|`` in g per row of ``poses``: the specific force the attitude does
    not explain (a linear acceleration, or an attitude whose tilt is wrong); the accelerometer
    is scaled by its median magnitude when it is not in g."""
    if log.accelerometer is None:
        return None
    measured = np.asarray(log.accelerometer, dtype=float)[poses.rows]
    magnitude = np.linalg.norm(measured, axis=1)
    finite = np.isfinite(magnitude)
    if not finite.any():
        return None
    one_g = 1.0 if log.accelerometer_units == "g" else float(np.median(magnitude[finite]))
    if not one_g > 0:
        return None
    expected = poses.rotation.inv().apply([0.0, 0.0, -1.0])
    return np.where(finite, np.linalg.norm(measured / one_g - expected, axis=1), 0.0)


def attitude_weights(log: SensorLog, poses: LoggedPoses, rates: np.ndarray | None) -> AttitudeWeights:
    """The weights of the rows in ``poses.rows`` by the attitude error model of the module, 0
    where the estimator flagged itself unhealthy."""
    n = int(np.count_nonzero(poses.rows))
    base = ATTITUDE_ERROR_DEG**2
    turning_part = np.zeros(n)
    if rates is not None:
        turning_part = (TIMING_ERROR_S * np.degrees(np.linalg.norm(rates, axis=1))) ** 2
    excess = _acceleration_g(log, poses)
    accelerating_part = np.zeros(n) if excess is None else (TILT_ERROR_PER_G_DEG * excess) ** 2
    unhealthy = unhealthy_rows(log)[poses.rows]
    weights = np.where(unhealthy, 0.0, base / (base + turning_part + accelerating_part))
    if np.count_nonzero(weights) < MIN_TRUSTED_ROWS:
        raise InputError(
            f"{log.source}: the estimator flagged itself unhealthy at {int(unhealthy.sum())} of the {n} samples with "
            f"an attitude, leaving fewer than {MIN_TRUSTED_ROWS} to trust; fly (or log) longer with a healthy EKF"
        )
    return AttitudeWeights(
        weights=weights,
        turning=int(np.count_nonzero((turning_part >= base) & ~unhealthy)),
        accelerating=int(np.count_nonzero((accelerating_part >= base) & ~unhealthy)),
        unhealthy=int(unhealthy.sum()),
        rate_source="none" if rates is None else ("gyroscope" if log.gyroscope is not None else "attitude"),
        acceleration_checked=excess is not None,
        health_checked=ESTIMATOR_HEALTH in log.extra,
    )


def estimate_lag(
    samples: np.ndarray,
    time: np.ndarray,
    rates: np.ndarray,
    expected: np.ndarray,
    residuals: np.ndarray,
    weights: np.ndarray,
) -> tuple[float, float] | None:
    """The attitude's lag behind the magnetometer (s, positive: late) that the residuals of a
    known-orientation fit show, and its jackknife standard error over time blocks; None when
    the motion is too slow to show one.

    ``samples`` are the raw samples the fit used and ``weights`` its weights: the part of
    the lag's signal ``h × ω`` that ``K`` and ``b`` could absorb is taken out of it first
    (the residuals already are free of it), so the estimate is the lag's share of a joint fit.

    Examples
    --------
    A body field turning about a wandering axis, seen by a perfect sensor (the samples are the
    field ``h`` itself), whose attitude is 20 ms late:

    >>> t = np.arange(500) * 0.02
    >>> h = np.column_stack([np.cos(t), -np.sin(t), 0.5 + 0.1 * np.sin(3 * t)])
    >>> w = np.column_stack([0.3 * np.sin(2 * t), 0.2 * np.cos(3 * t), np.ones(500)])
    >>> late = h - 0.02 * np.cross(h, w)
    >>> lag, std = estimate_lag(h, t, w, late, h - late, np.ones(500))
    >>> round(lag, 6)
    0.02

    A turn about one body axis only is a rotation of the sensor to ``K``: it shows no lag.

    >>> still = np.tile([0.0, 0.0, 1.0], (500, 1))
    >>> estimate_lag(h, t, still, h, 0.02 * np.cross(h, still), np.ones(500)) is None
    True
    """
    design = np.column_stack([samples, np.ones(len(samples))]) * np.sqrt(weights)[:, None]
    q, _ = np.linalg.qr(design)
    signal = np.cross(expected, rates) * np.sqrt(weights)[:, None]
    direction = signal - q @ (q.T @ signal)  # what K and b could not absorb
    if not np.sum(direction**2) > 1e-9 * np.sum(signal**2):
        return None
    weighted = residuals * np.sqrt(weights)[:, None]
    blocks = np.array_split(np.arange(len(time)), _BLOCKS)
    if min(len(block) for block in blocks) < 3:
        return None
    products = np.einsum("ij,ij->i", direction, weighted)
    squares = np.einsum("ij,ij->i", direction, direction)
    total_products, total_squares = float(products.sum()), float(squares.sum())
    partial = np.array([total_squares - squares[block].sum() for block in blocks])
    if not (total_squares > 0 and (partial > 0).all()):
        return None
    lag = total_products / total_squares
    partial_lags = np.array([total_products - products[block].sum() for block in blocks]) / partial
    std = float(np.sqrt((_BLOCKS - 1) / _BLOCKS * np.sum((partial_lags - partial_lags.mean()) ** 2)))
    return lag, std


def attitude_summary(
    log: SensorLog,
    samples: np.ndarray,
    poses: LoggedPoses,
    calibrator: OrientationCalibrator,
    rates: np.ndarray | None,
    prior: AttitudeWeights | None,
) -> dict[str, Any]:
    """Where a known-orientation fit's poses came from and how far its residuals say they can
    be trusted: the residual angle between the calibrated and the expected field (RMS weighted
    as fitted, and its 95th percentile), the lag assumed (none) and the one the residuals show,
    and the weights' model and counts."""
    expected, residuals, weights = calibrator.expected_, calibrator.residuals_, calibrator.weights_
    calibrated = expected + residuals
    cosine = np.einsum("ij,ij->i", calibrated, expected) / (
        np.linalg.norm(calibrated, axis=1) * np.linalg.norm(expected, axis=1)
    )
    angle = np.degrees(np.arccos(np.clip(cosine, -1.0, 1.0)))
    summary: dict[str, Any] = {
        "source": poses.source,
        "logged": poses.logged,
        "reference": poses.reference,
        "rows": int(len(angle)),
        "rows_without_attitude": poses.missing,
        "residual_angle_rms_deg": float(np.sqrt(np.sum(weights * angle**2) / np.sum(weights))),
        "residual_angle_p95_deg": float(np.percentile(angle, 95)),
        "lag_assumed_s": 0.0,
    }
    if prior is not None:
        summary["weights"] = prior.to_dict()
    time = None if log.time is None else np.asarray(log.time, dtype=float)[poses.rows]
    lag = None if rates is None or time is None else estimate_lag(samples, time, rates, expected, residuals, weights)
    summary["lag_estimate_s"], summary["lag_std_s"] = (None, None) if lag is None else lag
    return summary
