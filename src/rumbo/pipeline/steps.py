"""The pipeline's steps without a motors' field: fit a model (choose, fit, assess, advise,
align, re-assess), fit to known orientations, judge a calibration made earlier.

:mod:`rumbo.pipeline.calibrate` runs them on a log; :mod:`rumbo.pipeline.interference`
runs the same steps on the samples with the motors' field removed. None of them prints:
what a user should read is in ``Result.notes`` and in the quality's warnings.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np

from ..assess.grading import grade
from ..assess.quality import assess, with_numbers_of
from ..assess.trust import assess_calibration, assess_fit, needs_advice, with_safer_method
from ..assess.wording import in_words_of
from ..conventions import FIELD_UNITS, unit_scale
from ..errors import DegenerateDataError, FieldStrengthError, InputError, RumboError
from ..fit.alignment import Alignment, align_to_poses
from ..fit.alignment_check import AlignmentCheck, check_gravity_alignment
from ..fit.base import with_sensitivity
from ..fit.changes import FieldChanges, field_changes
from ..fit.checks import readings_field_strength
from ..fit.known_orientations import OrientationCalibrator
from ..fit.models import MODELS, model
from ..fit.moments import DesignMoments
from ..fit.rest import check_accelerometer
from ..fit.select import MethodChoice, choose_method, simplicity
from ..io import SensorLog, in_units_of
from ..model import Calibration
from ..mounting import mounting_of
from .flight_log import POSE_COLUMNS, attitude_summary, attitude_weights, body_rates, field_of_log, logged_poses
from .load import EveryRow
from .result import Result
from .settings import EarthField, Settings

__all__ = ["fit_plain", "judge_plain", "poses_of", "required_field", "ADVICE_MIN_SAMPLES", "POSE_DISAGREEMENT_DEG"]

#: Known orientations whose residual angle (calibrated vs expected field) is above this RMS, in
#: degrees, get a note: several times an estimator's attitude error plus a sensor's noise.
POSE_DISAGREEMENT_DEG = 5.0

#: Fewest samples for which poor coverage triggers the comparison with simpler models (five
#: cross-validation blocks of at least 20 samples).
ADVICE_MIN_SAMPLES = 100


def judge_plain(log: SensorLog, calibration: Calibration, *, condition_number: float | None = None) -> Result:
    """A calibration made earlier, assessed on ``log`` (disturbances, defects, missing
    directions; no fit uncertainty, which only the fit's own samples have). The log is put
    in the calibration's raw unit first (:func:`rumbo.io.in_units_of`: converted, or refused).
    A calibration with a motors' field is judged by :func:`rumbo.pipeline.interference.judge_compensated`."""
    log, converted = in_units_of(log, calibration.raw_units, calibration.raw_sensitivity, sensor=calibration.sensor)
    samples = log.magnetometer if calibration.sensor == "magnetometer" else _accelerometer_of(log)
    accelerometer = log.accelerometer if calibration.sensor == "magnetometer" else None
    with np.errstate(all="ignore"):
        quality = assess_calibration(
            calibration, samples, accelerometer=accelerometer, time=log.time, condition_number=condition_number
        )
    quality = in_words_of(quality, calibration.sensor)
    return Result(calibration=calibration, quality=quality, source=log.source, notes=(converted,) if converted else ())


def fit_plain(
    log: SensorLog,
    settings: Settings,
    moments: DesignMoments | None = None,
    simpler: bool | MethodChoice = True,
    every_row: EveryRow | None = None,
) -> Result:
    """The pipeline without a motors' field: known orientations, or a model fitted, assessed,
    advised and aligned (:func:`rumbo.pipeline.calibrate` runs it, and
    :mod:`rumbo.pipeline.interference` on the compensated samples)."""
    if settings.method == "orientations":
        return _known_orientations(log, settings)
    return _fit(log, settings, moments, simpler, every_row)


def poses_of(log: SensorLog) -> np.ndarray:
    """The (N, 3) yaw, pitch, roll columns of ``log``, or a clear error."""
    missing = [name for name in POSE_COLUMNS if name not in log.extra]
    if missing:
        raise InputError(
            f"{log.source} has no numeric {', '.join(missing)} column: known orientations need the attitude of "
            "every row in yaw_deg,pitch_deg,roll_deg (ZYX degrees, body FRD relative to NED); a column with an "
            "empty or non-numeric cell is not read as numbers"
        )
    return np.column_stack([log.extra[name] for name in POSE_COLUMNS])


def required_field(settings: Settings, what: str) -> EarthField:
    """The run's Earth's field, or one line saying how to give it."""
    if settings.earth_field is None:
        raise InputError(
            f"{what} needs the Earth's field: give --field N,E,D (in --field-units) or --location LAT,LON --date YYYY-MM-DD"
        )
    return settings.earth_field


def _known_orientations(log: SensorLog, settings: Settings) -> Result:
    """The seed's first method: K and b from samples at known orientations — stated in
    pose columns, or the log's own attitude against the WMM field where it was recorded
    (:mod:`rumbo.pipeline.flight_log`)."""
    poses = logged_poses(log)
    field, field_note = field_of_log(log, settings, "--method orientations")
    samples = log.magnetometer[poses.rows]
    rates = body_rates(log, poses) if poses.logged else None
    prior = attitude_weights(log, poses, rates) if poses.logged else None
    calibrator = OrientationCalibrator(
        field_ned=field.ned,
        units=field.units,
        raw_units=log.magnetometer_units,
        estimate_heading_offset=settings.heading_offset,
    ).fit(samples, poses.rotation, sample_weight=None if prior is None else prior.weights)
    summary = {
        "field_ned": np.asarray(field.ned, dtype=float).tolist(),
        "field_error": calibrator.field_error_.to_dict(),
        "n_poses": calibrator.n_poses_,
        "heading_offset_deg": calibrator.heading_offset_deg_ if settings.heading_offset else None,
        "heading_offset_std_deg": calibrator.heading_offset_std_deg_ if settings.heading_offset else None,
        "downweighted_rows": int(np.count_nonzero(calibrator.robust_weights_ < 0.5)),
        # A test of determination, not an uncertainty to quote: the first-order standard error
        # understates the error of poses that tilt little (the samples' noise biases the fit).
        "offset_determination": float(np.max(calibrator.offset_std_) / calibrator.field_raw_),
        "attitude": attitude_summary(log, samples, poses, calibrator, rates, prior),
    }
    notes = tuple(note for note in (field_note,) if note)
    disagreement = summary["attitude"]["residual_angle_rms_deg"]
    if disagreement > POSE_DISAGREEMENT_DEG:
        notes += (
            f"the calibrated field and the field the poses predict differ by {disagreement:.1f} deg RMS: check the field "
            "(the site and date, or --field), the poses' frame (body FRD relative to NED, yaw from true north) and iron "
            "or magnets near the sensor",
        )
    if poses.missing:
        notes += (f"{poses.missing} of {len(log)} samples have no attitude in the log: left out",)
    calibration = with_sensitivity(calibrator.calibration_, log.magnetometer_sensitivity)
    quality = assess(calibration, samples, coverage_needed=False)
    if grade("coverage_fraction", quality.coverage_fraction):
        notes += (
            f"the poses cover {quality.coverage_fraction:.0%} of the sphere of directions: the calibration is fitted "
            "in the attitudes they visit and extrapolated beyond them (a vehicle that only tilts never sees the field "
            "upside down)",
        )
    return Result(
        calibration=calibration,
        quality=quality,
        source=log.source,
        calibrator=calibrator,
        orientations=summary,
        earth_field=field,
        notes=notes,
    )


def _accelerometer_of(log: SensorLog) -> np.ndarray:
    if log.accelerometer is None:
        raise InputError(
            f"{log.source} has no accelerometer columns; name them ax,ay,az or map them with --columns "
            "(a file of three bare accelerometer columns: --columns mx=1,my=2,mz=3,ax=1,ay=2,az=3)"
        )
    return check_accelerometer(log.accelerometer, min_samples=10)


def _output_scale(settings: Settings, raw_units: str) -> tuple[float | None, str | None]:
    """The calibrated field's radius and unit: given, or the Earth's field's magnitude."""
    if settings.field_strength is not None:
        return settings.field_strength, settings.units or raw_units
    if settings.sensor == "accelerometer":
        return None, "g"
    if settings.earth_field is not None:
        return float(np.linalg.norm(settings.earth_field.ned)), settings.earth_field.units
    return None, None


def _known_magnitude(settings: Settings, raw_units: str) -> tuple[float | None, float | None]:
    """(radius to hold fixed or None, the field's known magnitude or None), in ``raw_units``.

    The magnitude is known when the log is in a field unit and the Earth's field or
    ``fix_radius`` gives it; holding the radius on a log in counts is refused.
    """
    fix = settings.fix_radius
    physical = raw_units in FIELD_UNITS
    if fix and not physical:
        raise InputError(
            f"--fix-radius needs the log in a field unit (uT, gauss, ...), but it is in {raw_units}: the World "
            "Magnetic Model's magnitude says nothing about counts; declare the log's unit with --units if it is "
            "one, or fit without --fix-radius"
        )
    magnitude = None if settings.earth_field is None else settings.earth_field.magnitude_in(raw_units)
    if isinstance(fix, tuple):
        value, unit = fix
        magnitude = float(value) * unit_scale(unit or raw_units, raw_units)
    if fix and magnitude is None:
        raise InputError(
            "--fix-radius needs the field's magnitude: give --location LAT,LON --date YYYY-MM-DD, --field N,E,D, "
            "or a value like --fix-radius 23.06uT"
        )
    if magnitude is not None and not (np.isfinite(magnitude) and magnitude > 0):
        raise InputError(f"the field's magnitude must be positive; got {magnitude:g} {raw_units}")
    return (magnitude if fix else None), magnitude


def _calibrator_settings(name: str, settings: Settings, base: dict[str, Any]) -> dict[str, Any]:
    """The calibrator settings of model ``name`` for a run's settings."""
    chosen = dict(base)
    if settings.matrix is not None and "matrix" in model(name).settings:
        chosen["matrix"] = settings.matrix  # a sphere's K is a scale: symmetric and triangular alike
    if settings.estimator is not None:
        chosen["estimator"] = settings.estimator
    if settings.refine:
        chosen["refine"] = True
    if settings.reject is not None:
        chosen["outlier_rejection"] = settings.reject
    if settings.robust is not None:
        chosen["robust"] = settings.robust
    return chosen


def _choose(log: SensorLog, samples: np.ndarray, settings: Settings, magnitude: float | None) -> MethodChoice:
    """``--method auto`` over the models that take every requested setting (Magneto's rule and
    re-weighting need a fit to apply to: the identity and, for Magneto's, the sphere take none)."""
    wanted = {
        "outlier_rejection": settings.reject,
        "robust": settings.robust,
        "refine": settings.refine or None,
        "estimator": settings.estimator,
    }
    asked = [name for name, value in wanted.items() if value is not None]
    candidates = [m.name for m in MODELS if all(name in m.settings for name in asked)]
    given = {name: value for name, value in wanted.items() if value is not None}
    magnetic = settings.sensor == "magnetometer"
    return choose_method(
        samples,
        accelerometer=log.accelerometer if magnetic else None,
        time=log.time,
        known_radius=magnitude,
        models=candidates,
        gyroscope=log.gyroscope if magnetic else None,
        **given,
    )


def _fit(
    log: SensorLog,
    settings: Settings,
    moments: DesignMoments | None,
    simpler: bool | MethodChoice = True,
    every_row: EveryRow | None = None,
) -> Result:
    changes = _field_changes(log, settings) if moments is None else None
    if changes is None or not changes.changed:
        result = _fit_log(log, settings, moments, simpler, every_row)
    else:  # fit the longest configuration alone: one calibration of both parts fits neither
        kept = changes.mask(log.time, changes.largest_configuration())
        result = _fit_log(log.rows(kept), settings, None, simpler)
        result = dataclasses.replace(result, notes=(changes.describe(), *result.notes))
    return result if changes is None else dataclasses.replace(result, field_changes=changes)


def _field_changes(log: SensorLog, settings: Settings) -> FieldChanges | None:
    """Where the sensor's own field changed, for ``auto`` and ``motion`` on a log with a
    gyroscope (None when it cannot be told)."""
    if settings.sensor != "magnetometer" or settings.method not in ("auto", "motion"):
        return None
    if log.gyroscope is None or log.time is None or len(log) < ADVICE_MIN_SAMPLES:
        return None
    try:
        return field_changes(log.magnetometer, log.gyroscope, log.time, units=log.magnetometer_units)
    except (RumboError, np.linalg.LinAlgError):
        return None


def _fit_log(
    log: SensorLog,
    settings: Settings,
    moments: DesignMoments | None,
    simpler: bool | MethodChoice = True,
    every_row: EveryRow | None = None,
) -> Result:
    """One model fitted, assessed, advised and aligned; ``every_row`` counts coverage, repeats
    and the sample rate over the whole log when ``log`` is a thinned copy (None: ``log`` is all)."""
    magnetic = settings.sensor == "magnetometer"
    samples = log.magnetometer if magnetic else _accelerometer_of(log)
    raw_units = log.magnetometer_units if magnetic else log.accelerometer_units
    strength, units = _output_scale(settings, raw_units)
    base: dict[str, Any] = dict(field_strength=strength, units=units, raw_units=raw_units)
    fixed_radius, magnitude = _known_magnitude(settings, raw_units) if magnetic else (None, None)
    choice = None
    name = settings.method
    try:
        if name == "auto":
            choice = _choose(log, samples, settings, magnitude)
            name, fixed_radius = choice.method, choice.known_radius
        if fixed_radius is not None:
            base["known_radius"] = fixed_radius
        calibrator = model(name).calibrator_for(**_calibrator_settings(name, settings, base))
        if name == "motion":
            calibrator = calibrator.fit(samples, log.gyroscope, log.time)
        else:
            calibrator = calibrator.fit(samples) if moments is None else calibrator.fit(samples, moments=moments)
    except FieldStrengthError as error:
        raise readings_field_strength(error, samples, raw_units, magnitude) from None
    inclination = _site_inclination(settings) if magnetic else None
    quality = assess_fit(
        calibrator,
        samples,
        accelerometer=log.accelerometer if magnetic else None,
        time=log.time,
        inclination_deg=inclination,
        uncertainty=settings.uncertainty,
        method_choice=choice,
        repeated_share=None if every_row is None else every_row.repeated_share,
        every_sample=None if every_row is None or not magnetic else every_row.magnetometer,
        every_time=None if every_row is None else every_row.time,
    )
    rank = simplicity(name, fixed_radius is not None)
    if choice is None and rank > 0 and len(samples) >= ADVICE_MIN_SAMPLES and needs_advice(quality) and simpler:
        safer = _safer_model(log, samples, settings, magnitude) if simpler is True else simpler
        if safer is not None and simplicity(safer.method, safer.known_radius is not None) < rank:
            quality = with_safer_method(quality, safer, name)
    calibration = calibrator.calibration_
    if not magnetic:
        calibration = dataclasses.replace(calibration, sensor="accelerometer")
        quality = in_words_of(quality, "accelerometer")
    alignment, check, notes = None, None, ()
    if settings.align == "poses":
        alignment = _align_to_poses(calibration, settings)
    elif settings.align:
        check = _check_gravity(log, calibration, settings)
        if check.applied:
            alignment = check.alignment
        elif settings.align == "gravity":
            raise DegenerateDataError(
                f"--align gravity refused: {check.reason}; fit without --align to keep the unaligned calibration, "
                "or give --align auto to apply the alignment only when it helps"
            )
        else:
            notes = (f"no alignment applied: {check.reason}",)
    if alignment is not None:
        calibration = alignment.calibration
        inliers = getattr(calibrator, "inlier_mask_", np.ones(len(samples), dtype=bool))
        quality = with_numbers_of(quality, assess(calibration, samples[inliers]))
    if magnetic:
        calibration = with_sensitivity(calibration, log.magnetometer_sensitivity)
    return Result(
        calibration=calibration,
        quality=quality,
        source=log.source,
        calibrator=calibrator,
        alignment=alignment,
        earth_field=settings.earth_field,
        notes=notes,
        alignment_check=check,
        mounting=mounting_of(calibration.soft_iron_matrix) if name == "motion" and alignment is None else None,
    )


def _site_inclination(settings: Settings) -> float | None:
    """The site's inclination: given, or the Earth's field's (None: measure it)."""
    if settings.inclination_deg is not None:
        return settings.inclination_deg
    return None if settings.earth_field is None else settings.earth_field.inclination_deg


def _safer_model(
    log: SensorLog, samples: np.ndarray, settings: Settings, magnitude: float | None
) -> MethodChoice | None:
    """The model :func:`choose_method` prefers for these samples (None if it finds none)."""
    try:
        return _choose(log, samples, settings, magnitude)
    except RumboError:
        return None


def _check_gravity(log: SensorLog, calibration: Calibration, settings: Settings) -> AlignmentCheck:
    if log.accelerometer is None:
        raise InputError(
            f"{log.source} has no accelerometer columns: --align gravity needs ax,ay,az recorded with the "
            "magnetometer (or map them with --columns)"
        )
    accelerometer_calibration = settings.accelerometer_calibration
    if accelerometer_calibration is not None and accelerometer_calibration.sensor != "accelerometer":
        raise InputError(
            f"the accelerometer calibration is a {accelerometer_calibration.sensor} calibration, not an accelerometer's"
        )
    return check_gravity_alignment(
        calibration,
        log.magnetometer,
        log.accelerometer,
        time=log.time,
        max_rate_dps=settings.max_rate_dps,
        inclination_deg=_site_inclination(settings),
        accelerometer_calibration=accelerometer_calibration,
    )


def _align_to_poses(calibration: Calibration, settings: Settings) -> Alignment:
    field = required_field(settings, "--align poses")
    poses = settings.poses
    return align_to_poses(calibration, poses.magnetometer, poses_of(poses), field.ned, units=field.units)
