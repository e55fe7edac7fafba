"""The motors' and battery current's field (*interference*): fitted with the calibration
(``rumbo fit --compensate current|throttle``), and removed from a log.

The run has two steps:

1. **the joint fit** of hard iron, soft iron and the motors' field ``d`` — the geometric
   fit of :class:`rumbo.fit.interference.InterferenceCalibrator` for the ellipsoid
   models, or known orientations with a source column (linear in ``d``) — and the
   check that the log's current (or throttle) varies enough to tell ``d`` from the
   offset (:func:`rumbo.fit.interference_estimate.require_identifiable`);
2. **the ordinary pipeline** (:func:`rumbo.pipeline.steps.fit_plain` with the same settings:
   ``--method auto``, ``--robust``, ``--align``, the uncertainty and every check) on the
   compensated samples ``raw - d s``; its calibration carries ``d``.

For the geometric fit the second step's ``K, b`` are the joint optimum's whenever it
fits geometrically too (``--refine``): given ``d``, the joint optimum is the conditional
one. ``--method auto`` first fits the full ellipsoid jointly (or the richest model that
converges), lets the pipeline choose on the compensated samples, and fits the chosen
model jointly again; a robust fit that sets samples aside is fitted jointly again on
the samples it kept. The report of the motors' field
(:mod:`rumbo.assess.interference`) joins the quality.

Samples whose source (current or throttle) is unknown cannot have the field removed: every
computation over samples (the fit, a judgement, orientation in motion) leaves them out and
per-sample outputs write NaN for them, with one note from :func:`known_source`.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from ..assess.interference import interference_report, with_interference
from ..assess.reported_numbers import document
from ..errors import InputError, RumboError
from ..fit.interference import InterferenceCalibrator
from ..fit.interference_estimate import InterferenceEstimate, orientation_estimate, require_identifiable
from ..fit.known_orientations import OrientationCalibrator
from ..io import SensorLog
from ..model import Calibration
from .result import Result
from .settings import Settings
from .steps import fit_plain, judge_plain, poses_of, required_field

__all__ = [
    "calibrate_compensated",
    "judge_compensated",
    "interference_signal",
    "known_source",
    "compensated_log",
    "compensated_field",
    "SOURCE_READERS",
]

#: Where each source comes from, for messages.
SOURCE_READERS = {
    "current": "ArduPilot BAT.Curr or CURR.Curr, PX4 battery_status.current_a, ROS 2 BatteryState, a CSV column "
    "'current' in amperes",
    "throttle": "ArduCopter CTUN.ThO or the RCOU motor outputs, PX4 actuator_motors or actuator_outputs, a CSV "
    "column 'throttle' from 0 to 1",
}
_SHAPES = {"ellipsoid": "full", "diagonal": "diagonal", "sphere": "sphere", "identity": "sphere"}
_WORDS = {"current": "battery current", "throttle": "throttle"}


def interference_signal(log: SensorLog, source: str) -> np.ndarray:
    """The log's current (A) or throttle (0 to 1), or one clear line naming where it comes from."""
    values = getattr(log, source, None) if source in SOURCE_READERS else None
    if source not in SOURCE_READERS:
        raise InputError(f"the interference source must be 'current' or 'throttle'; got {source!r}")
    if values is None:
        raise InputError(
            f"{log.source or 'the log'} has no {_WORDS[source]}: the motors' field is removed in proportion to it "
            f"({SOURCE_READERS[source]})"
        )
    return np.asarray(values, dtype=float)


def known_source(log: SensorLog, source: str) -> tuple[np.ndarray, np.ndarray, str | None]:
    """The log's current or throttle, the rows where it is known, and a note when some are
    not (the one rule for such rows: left out of computations over samples, NaN in
    per-sample outputs); an error when it is unknown everywhere.

    Examples
    --------
    >>> log = SensorLog(np.zeros((4, 3)), current=np.array([1.0, np.nan, 2.0, 3.0]))
    >>> values, known, note = known_source(log, "current")
    >>> known.tolist()
    [True, False, True, True]
    >>> print(note)
    1 of 4 samples have no known battery current: the motors' field cannot be removed there, so they are left out (nan in per-sample outputs)
    """
    values = interference_signal(log, source)
    known = np.isfinite(values)
    if not known.any():
        raise InputError(
            f"{log.source or 'the log'}'s {_WORDS[source]} is unknown at every sample; the motors' field cannot be removed"
        )
    note = None
    if not known.all():
        note = (
            f"{np.count_nonzero(~known)} of {len(values)} samples have no known {_WORDS[source]}: the motors' field "
            "cannot be removed there, so they are left out (nan in per-sample outputs)"
        )
    return values, known, note


def compensated_log(log: SensorLog, calibration: Calibration) -> tuple[SensorLog, np.ndarray, str | None]:
    """``log`` with the motors' field of ``calibration`` removed from its magnetometer
    (``raw - d s``), keeping the rows whose source is known (:func:`known_source`); the
    source of those rows; and the note when some were left out."""
    values, known, note = known_source(log, calibration.interference_source)
    if not known.all():
        log, values = log.rows(known), values[known]
    compensated = calibration.compensate(log.magnetometer, values)
    return dataclasses.replace(log, magnetometer=compensated), values, note


def compensated_field(log: SensorLog, calibration: Calibration) -> tuple[np.ndarray, str | None]:
    """``K (raw - b - d s)`` for every sample of ``log`` (``K (raw - b)`` for a calibration
    without a motors' field), NaN where the source is unknown, and the note of
    :func:`known_source` when some are."""
    if calibration.interference is None:
        return calibration.apply(log.magnetometer), None
    values, known, note = known_source(log, calibration.interference_source)
    calibrated = np.full(log.magnetometer.shape, np.nan)
    calibrated[known] = calibration.apply(log.magnetometer[known], values[known])
    return calibrated, note


def _joint(
    log: SensorLog, values: np.ndarray, settings: Settings, shape: str | None, fields: dict
) -> tuple[Calibration, InterferenceEstimate]:
    """The joint fit: known orientations with a source column, or the geometric ellipsoid."""
    source = settings.compensate
    if settings.method == "orientations":
        field = required_field(settings, "--method orientations")
        calibrator = OrientationCalibrator(
            field_ned=field.ned,
            units=field.units,
            raw_units=log.magnetometer_units,
            estimate_heading_offset=settings.heading_offset,
        ).fit(log.magnetometer, poses_of(log), source=values, source_name=source)
        calibration = calibrator.calibration_
        estimate = orientation_estimate(
            log.magnetometer, values, source, calibration, calibrator.residuals_, calibrator.weights_
        )
        return calibration, estimate
    calibrator = InterferenceCalibrator(shape=shape, source=source, raw_units=log.magnetometer_units, **fields).fit(
        log.magnetometer, values
    )
    return calibrator.calibration_, calibrator.estimate_


def _richest(log: SensorLog, values: np.ndarray, settings: Settings, fields: dict):
    """The richest shape whose joint fit converges (for ``--method auto``)."""
    error: RumboError | None = None
    for shape in ("full", "diagonal", "sphere"):
        try:
            return shape, _joint(log, values, settings, shape, fields)
        except RumboError as exc:
            error = exc
    raise error  # type: ignore[misc]


def _chosen_shape(result) -> str | None:
    """The shape of the model the pipeline chose (None when it did not choose)."""
    choice = None if result.quality.trust is None else result.quality.trust.method_choice
    return None if choice is None else _SHAPES.get(choice.method)


def calibrate_compensated(log: SensorLog, settings: Settings) -> Result:
    """The pipeline's :class:`~rumbo.pipeline.Result` of ``log`` with the motors' field
    fitted (see the module notes)."""
    source = settings.compensate
    values, known, note = known_source(log, source)
    notes: list[str] = [] if note is None else [note]
    if not known.all():
        log, values = log.rows(known), values[known]
    plain = settings.replace(compensate=None)
    fields = {"matrix": settings.matrix or "symmetric"}
    if settings.method == "auto":
        shape, (joint, estimate) = _richest(log, values, settings, fields)
    else:
        shape = _SHAPES.get(settings.method)
        joint, estimate = _joint(log, values, settings, shape, fields)
    require_identifiable(estimate)
    result = fit_plain(_without(log, joint, values), plain)
    chosen = _chosen_shape(result)
    if settings.method == "auto" and chosen is not None and chosen != shape:
        joint, estimate = _joint(log, values, settings, chosen, fields)
        require_identifiable(estimate)
        result = fit_plain(_without(log, joint, values), plain)
    inliers = getattr(result.calibrator, "inlier_mask_", None)
    if inliers is not None and not inliers.all() and settings.method != "orientations":
        kept = log.rows(inliers)
        joint, estimate = _joint(kept, values[inliers], settings, chosen or shape, fields)
        require_identifiable(estimate)
        result = fit_plain(_without(log, joint, values), plain)
    calibration = dataclasses.replace(
        result.calibration,
        interference=joint.interference,
        interference_source=source,
        method=f"{result.calibration.method}+interference-{source}",
    )
    report = interference_report(calibration, values, estimate)
    note = report.note()
    if note is not None:
        notes.append(note)
    quality = with_interference(result.quality, report)
    orientations = result.orientations
    if orientations is not None:  # its JSON holds no quality block: the field's numbers go with the poses'
        orientations = {**orientations, "interference": document(quality)["interference"]}
    return dataclasses.replace(
        result,
        calibration=calibration,
        quality=quality,
        orientations=orientations,
        notes=result.notes + tuple(notes),
    )


def _without(log: SensorLog, joint: Calibration, values: np.ndarray) -> SensorLog:
    """``log`` with ``joint``'s motors' field removed from the magnetometer."""
    return dataclasses.replace(log, magnetometer=joint.compensate(log.magnetometer, values))


def judge_compensated(log: SensorLog, calibration: Calibration, *, condition_number: float | None = None) -> Result:
    """A calibration with a motors' field judged on ``log``: the plain calibration judged on
    the compensated samples (:func:`rumbo.pipeline.steps.judge_plain`), with the report of
    the field."""
    compensated, values, note = compensated_log(log, calibration)
    result = judge_plain(compensated, calibration.without_interference(), condition_number=condition_number)
    return dataclasses.replace(
        result,
        calibration=calibration,
        quality=with_interference(result.quality, interference_report(calibration, values)),
        notes=result.notes + (() if note is None else (note,)),
    )
