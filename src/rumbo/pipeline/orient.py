"""The one way from a log to its orientation: calibrate → remove the motors' field → choose
the filter → fuse (or tilt-compensate each sample) → declination.

:func:`orient` is what ``rumbo heading`` and ``rumbo evaluate`` run, as
:func:`rumbo.pipeline.calibrate` is for fitting; :func:`compare_in_motion` runs it four ways
(the chosen filter and the per-sample heading, each on the raw and the calibrated field)
against a log's reference orientation, for ``rumbo evaluate`` and ``rumbo report``. Neither
prints: what a user should read is in ``notes`` and ``warnings``.
"""

from __future__ import annotations

import dataclasses
import warnings
from typing import Any

import numpy as np

from ..assess.orientation_errors import OrientationErrors, orientation_errors
from ..assess.reference_alignment import ReferenceAlignment, align_reference, aligned_reference
from ..errors import InputError
from ..io import SensorLog, in_units_of
from ..model import Calibration
from ..orientation.fused import FILTERS, fuse
from ..orientation.fused.sampling import median_gravity, sampling
from ..orientation.level_frame import DegenerateSampleWarning
from ..orientation.per_sample import Orientation
from ..orientation.per_sample import orient as orient_per_sample
from .interference import compensated_field, compensated_log

__all__ = [
    "OrientationSettings",
    "OrientationResult",
    "MotionComparison",
    "orient",
    "compare_in_motion",
    "default_filter",
    "log_gravity",
    "log_estimate",
    "FILTER_CHOICES",
    "FIELDS",
]

#: What ``--filter`` takes: a fused estimator of :mod:`rumbo.orientation.fused`, or ``none``
#: (each sample's accelerometer and magnetometer alone).
FILTER_CHOICES = (*FILTERS, "none")

#: The fields compared in motion: the log's magnetometer as read, and with the calibration applied.
FIELDS = ("raw", "calibrated")


@dataclasses.dataclass(frozen=True)
class OrientationSettings:
    """How :func:`orient` turns a log into orientations.

    Attributes
    ----------
    calibration : Calibration
        The magnetometer's calibration (``rumbo fit -o``); its motors' field, if any, is removed
        with the log's current or throttle.
    accelerometer_calibration : Calibration, optional
        Applied to the accelerometer before use.
    filter : {"vqf", "fusion", "none"}, optional
        The estimator; default :func:`default_filter` of the log.
    causal : bool
        VQF sample by sample, as a vehicle computes it (``filter="vqf"`` only).
    gravity : float, optional
        The size of 1 g in accelerometer units: for ``none`` a check (samples more than 10 % off
        are NaN), for a filter its scale (default :func:`log_gravity`).
    declination_deg : float, optional
        East-positive declination; with it the result also holds true headings.
    """

    calibration: Calibration
    accelerometer_calibration: Calibration | None = None
    filter: str | None = None
    causal: bool = False
    gravity: float | None = None
    declination_deg: float | None = None

    def check(self) -> None:
        """One clear line for settings that cannot work together."""
        if self.calibration.sensor != "magnetometer":
            raise InputError(
                f"the calibration is an {self.calibration.sensor} calibration; orientation needs the magnetometer's "
                "(give it as the accelerometer calibration)"
            )
        accelerometer = self.accelerometer_calibration
        if accelerometer is not None and accelerometer.sensor != "accelerometer":
            raise InputError(
                f"the accelerometer calibration is a {accelerometer.sensor} calibration, not an accelerometer's"
            )
        if self.filter is not None and self.filter not in FILTER_CHOICES:
            raise InputError(f"unknown filter {self.filter!r}; use one of {', '.join(FILTER_CHOICES)}")
        if self.causal and self.filter not in (None, "vqf"):
            raise InputError("--causal applies to --filter vqf (fusion is always causal, none has no memory)")


@dataclasses.dataclass(frozen=True, eq=False)
class OrientationResult:
    """What :func:`orient` produced.

    Attributes
    ----------
    orientation : Orientation
        Heading, pitch, roll and attitude of every sample.
    log : SensorLog
        The log as used: in the calibration's raw units.
    accelerometer : ndarray, shape (N, 3)
        The accelerometer as used (calibrated when an accelerometer calibration was given).
    magnetometer : ndarray, shape (N, 3)
        The calibrated field, NaN where the motors' field could not be removed.
    method : str
        The filter that ran (``vqf``, ``fusion`` or ``none``).
    notes : tuple of str
        How the run went (a unit converted, gravity's size estimated, the sampling).
    warnings : tuple of str
        What is wrong with some samples (an unknown current, samples with no defined heading).
    """

    orientation: Orientation
    log: SensorLog
    accelerometer: np.ndarray
    magnetometer: np.ndarray
    method: str
    notes: tuple[str, ...] = ()
    warnings: tuple[str, ...] = ()


def default_filter(log: SensorLog) -> str:
    """``vqf`` for a log with a gyroscope and sample times, ``none`` (per sample) otherwise.

    Examples
    --------
    >>> default_filter(SensorLog(np.zeros((2, 3))))
    'none'
    """
    return "vqf" if log.gyroscope is not None and log.time is not None else "none"


def log_gravity(log: SensorLog, gravity: float | None = None) -> tuple[float, str | None]:
    """The size of 1 g in the log's accelerometer units, and a note when it had to be estimated.

    Given ``gravity`` wins; a log in g has 1; a log of unknown units (``counts``) gets its
    median magnitude (:func:`~rumbo.orientation.fused.sampling.median_gravity`), with a note.
    """
    if gravity is not None:
        return float(gravity), None
    if log.accelerometer is None:
        raise InputError(f"{log.source or 'the log'} has no accelerometer; orientation needs gravity")
    if log.accelerometer_units == "g":
        return 1.0, None
    size = median_gravity(log.accelerometer)
    return size, (
        f"the accelerometer's unit is not known: 1 g taken as its median magnitude, {size:.5g} "
        "(give --gravity or --accelerometer-units)"
    )


def log_estimate(
    log: SensorLog,
    magnetometer: np.ndarray,
    *,
    method: str,
    accelerometer: np.ndarray | None = None,
    gravity: float | None = None,
    causal: bool = False,
    declination_deg: float | None = None,
) -> Orientation:
    """The orientation of every sample of ``log`` from ``magnetometer`` (its field, calibrated or
    not) and ``accelerometer`` (default: the log's), by ``method`` (``vqf``, ``fusion`` or ``none``).

    ``gravity`` is the size of 1 g in accelerometer units: for ``none`` only a check (samples more
    than 10 % off it are NaN; None checks nothing), for a filter its scale (None: :func:`log_gravity`).
    """
    accelerometer = log.accelerometer if accelerometer is None else accelerometer
    if accelerometer is None:
        raise InputError(f"{log.source or 'the log'} has no accelerometer; orientation needs gravity")
    if method == "none":
        return orient_per_sample(accelerometer, magnetometer, declination_deg, gravity=gravity)
    if method not in FILTERS:
        raise InputError(f"unknown filter {method!r}; use one of {', '.join(FILTER_CHOICES)}")
    if log.gyroscope is None:
        raise InputError(
            f"{log.source or 'the log'} has no gyroscope, so --filter {method} has nothing to fuse; "
            "use --filter none (the per-sample heading)"
        )
    if log.time is None:
        raise InputError(
            f"{log.source or 'the log'} has no sample times, so the gyroscope cannot be integrated; "
            "use --filter none (the per-sample heading)"
        )
    size = log_gravity(dataclasses.replace(log, accelerometer=accelerometer), gravity)[0]
    return fuse(
        log.gyroscope,
        accelerometer,
        magnetometer,
        time=log.time,
        method=method,
        causal=causal,
        gravity=size,
        declination_deg=declination_deg,
    )


def _accelerometer(log: SensorLog, settings: OrientationSettings) -> tuple[SensorLog, np.ndarray]:
    """The log (its accelerometer in the accelerometer calibration's raw unit) and the
    accelerometer as used."""
    if log.accelerometer is None:
        raise InputError(_no_accelerometer(log))
    calibration = settings.accelerometer_calibration
    if calibration is None:
        return log, log.accelerometer
    log, _ = in_units_of(log, calibration.raw_units, sensor="accelerometer")
    return log, calibration.apply(log.accelerometer)


#: Where each binary format keeps its accelerometer (the readers set ``metadata["format"]``;
#: CSV and the text formats do not, and only CSV columns can be mapped with --columns).
_ACCELEROMETER_SOURCES = {
    "ulog": "a sensor_accel or sensor_combined topic",
    "dataflash": "an IMU or ACC message",
    "ros2": "a sensor_msgs/Imu topic",
    "hdf5": "an accelerometer dataset",
}


def _no_accelerometer(log: SensorLog) -> str:
    """The line for a log without an accelerometer: --columns only where it applies (CSV)."""
    name = log.source or "the log"
    kind = log.metadata.get("format")
    if kind is None or kind == "csv":
        return (
            f"{name} has no accelerometer columns (ax, ay, az); heading needs gravity: "
            "map them with --columns ax=...,ay=...,az=..."
        )
    where = _ACCELEROMETER_SOURCES.get(kind, "an accelerometer")
    return (
        f"{name} has no accelerometer ({kind} logs keep it in {where}); heading needs gravity: log the "
        "accelerometer with the magnetometer, or export both to CSV"
    )


def orient(log: SensorLog, settings: OrientationSettings) -> OrientationResult:
    """The orientation of every sample of ``log``, calibrated by ``settings``.

    The log is put in the calibration's raw unit (:func:`rumbo.io.in_units_of`: converted,
    or refused), the accelerometer calibrated, the motors' field removed
    (:func:`rumbo.pipeline.interference.compensated_field`), and the filter run:
    :func:`rumbo.orientation.fused.fuse` or, per sample,
    :func:`rumbo.orientation.per_sample.orient`.

    Examples
    --------
    >>> from rumbo.sim import Accelerometer, Magnetometer, simulate_recording
    >>> sensor = Magnetometer(hard_iron=[30.0, -12.0, 4.0], noise=0.0)
    >>> field = [20.0, 0.0, -15.0]  # NED, µT: no declination, so magnetic heading is the yaw
    >>> rec = simulate_recording(sensor, accelerometer=Accelerometer(noise=0.0), n=50, field_ned=field, seed=0)
    >>> result = orient(SensorLog(rec.magnetometer, accelerometer=rec.accelerometer), OrientationSettings(rec.truth))
    >>> yaw = rec.attitude.as_euler("ZYX", degrees=True)[:, 0] % 360.0
    >>> result.method, bool(np.allclose(result.orientation.heading_deg, yaw))
    ('none', True)
    """
    settings.check()
    notes: list[str] = []
    log, converted = in_units_of(log, settings.calibration.raw_units, settings.calibration.raw_sensitivity)
    if converted:
        notes.append(converted)
    log, accelerometer = _accelerometer(log, settings)
    method = settings.filter or default_filter(log)
    if settings.causal and method != "vqf":
        raise InputError("--causal applies to --filter vqf (fusion is always causal, none has no memory)")
    magnetometer, unknown = compensated_field(log, settings.calibration)
    problems = [] if unknown is None else [unknown]
    if method != "none":
        note = log_gravity(dataclasses.replace(log, accelerometer=accelerometer), settings.gravity)[1]
        notes += [note] if note else []
        if log.time is not None:
            notes += sampling(len(log), time=log.time).notes
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", DegenerateSampleWarning)
        orientation = log_estimate(
            log,
            magnetometer,
            method=method,
            accelerometer=accelerometer,
            gravity=settings.gravity,
            causal=settings.causal,
            declination_deg=settings.declination_deg,
        )
    problems += [str(w.message) for w in caught if issubclass(w.category, DegenerateSampleWarning)]
    return OrientationResult(
        orientation=orientation,
        log=log,
        accelerometer=accelerometer,
        magnetometer=magnetometer,
        method=method,
        notes=tuple(notes),
        warnings=tuple(problems),
    )


@dataclasses.dataclass(frozen=True, eq=False)
class MotionComparison:
    """Orientation errors against a reference, by filter (the chosen one and ``none``) and field.

    Attributes
    ----------
    method : str
        The chosen filter.
    errors : dict
        ``errors[filter][field]``, ``field`` in :data:`FIELDS`.
    time : ndarray or None
        The samples' times (s), for plotting the errors over time.
    """

    method: str
    errors: dict[str, dict[str, OrientationErrors]]
    time: np.ndarray | None
    alignment: ReferenceAlignment | None = None
    aligned_errors: dict[str, dict[str, OrientationErrors]] | None = None

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready: ``{"filter": method, "errors": {filter: {field: numbers}}}``, and with the
        alignment ``"alignment"`` and ``"aligned_errors"`` (the same, against the aligned reference)."""

        def table(errors: dict[str, dict[str, OrientationErrors]]) -> dict[str, Any]:
            return {name: {field: e.to_dict() for field, e in fields.items()} for name, fields in errors.items()}

        out: dict[str, Any] = {"filter": self.method, "errors": table(self.errors)}
        if self.alignment is not None and self.aligned_errors is not None:
            out["alignment"] = self.alignment.to_dict()
            out["aligned_errors"] = table(self.aligned_errors)
        return out


def compare_in_motion(log: SensorLog, settings: OrientationSettings, *, align: bool = False) -> MotionComparison:
    """BROAD's heading and inclination errors of the settings' filter and of the per-sample
    heading, on the raw and the calibrated field of ``log``, against its reference orientation
    (:attr:`rumbo.io.SensorLog.reference_attitude`). With a motors' field, on the samples
    where it can be removed (:func:`rumbo.pipeline.interference.compensated_log`).

    With ``align``, also the constant world and body rotations between the reference and the
    chosen filter's calibrated estimate (:func:`rumbo.assess.reference_alignment.align_reference`,
    as BROAD's evaluation removes them) and every error again against the reference so aligned."""
    settings.check()
    reference = log.reference_attitude
    if reference is None:
        raise InputError(
            f"{log.source or 'the log'} has no reference orientation (a BROAD recording's optical reference, "
            "or reference_qw..qz columns)"
        )
    calibration = settings.calibration
    if calibration.interference is not None:  # on samples with the motors' field removed
        log = compensated_log(log, calibration)[0]
        calibration = calibration.without_interference()
        reference = log.reference_attitude
    accelerometer = log.accelerometer
    if settings.accelerometer_calibration is not None:
        accelerometer = settings.accelerometer_calibration.apply(accelerometer)
    method = settings.filter or default_filter(log)
    fields = {"raw": log.magnetometer, "calibrated": calibration.apply(log.magnetometer)}
    errors: dict[str, dict[str, OrientationErrors]] = {}
    estimates: dict[tuple[str, str], np.ndarray] = {}
    for name in dict.fromkeys((method, "none")):
        errors[name] = {}
        for field, magnetometer in fields.items():
            with warnings.catch_warnings():  # degenerate samples are NaN, counted as undefined
                warnings.simplefilter("ignore", DegenerateSampleWarning)
                estimate = log_estimate(
                    log,
                    magnetometer,
                    method=name,
                    accelerometer=accelerometer,
                    gravity=settings.gravity,
                    causal=settings.causal,
                )
            estimates[name, field] = estimate.quaternion
            errors[name][field] = orientation_errors(estimate.quaternion, reference)
    if not align:
        return MotionComparison(method=method, errors=errors, time=log.time)
    alignment = align_reference(estimates[method, "calibrated"], reference)
    turned = aligned_reference(reference, alignment)
    aligned = {
        name: {field: orientation_errors(estimates[name, field], turned) for field in fields}
        for name, fields in errors.items()
    }
    return MotionComparison(method=method, errors=errors, time=log.time, alignment=alignment, aligned_errors=aligned)
