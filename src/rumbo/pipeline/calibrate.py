"""The one calibration pipeline: choose → fit → assess → advise → align → re-assess.

:func:`calibrate` is what ``rumbo fit`` runs, and ``rumbo report``, ``rumbo demo`` and the
library call it too; :func:`judge` assesses a calibration made earlier on a new log.
Both return a :class:`~rumbo.pipeline.result.Result`. The steps are in
:mod:`rumbo.pipeline.steps`; with a motors' field (``Settings.compensate``, or a
calibration that carries one) :mod:`rumbo.pipeline.interference` runs the same steps on
the samples with that field removed. The pipeline never prints.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from ..conventions import FIELD_UNITS, unit_scale
from ..errors import ImplausibleResultError, InputError, RumboError
from ..fit.checks import check_moved, check_plausible
from ..fit.models import model_of_calibration
from ..fit.moments import DesignMoments
from ..fit.select import MethodChoice
from ..io import SensorLog
from ..model import Calibration
from .interference import calibrate_compensated, judge_compensated
from .load import EveryRow, Loaded
from .result import Result
from .settings import Settings
from .steps import fit_plain, judge_plain

__all__ = ["calibrate", "judge", "check_result", "check_document"]


def calibrate(
    log: SensorLog | Loaded,
    settings: Settings | None = None,
    *,
    moments: DesignMoments | None = None,
    simpler: bool | MethodChoice = True,
    every_row: EveryRow | None = None,
) -> Result:
    """Fit, assess and (when asked) align a calibration of ``log``.

    Parameters
    ----------
    log : SensorLog or Loaded
        The recording, in time order (several logs joined by :func:`rumbo.io.join_logs`),
        or what :func:`rumbo.pipeline.load_logs` read (a streamed log brings its moments).
    settings : Settings, optional
        What to do (default: the full ellipsoid, symmetric K, normalised output).
    moments : DesignMoments, optional
        The moments of every row when ``log`` is a thinned copy of a longer log
        (:func:`rumbo.pipeline.load_logs` streams large CSV files); plain fits only.
    simpler : bool or MethodChoice, default True
        When the coverage is poor, whether to weigh the simpler models and advise one that
        predicts held-out samples as well (``quality.trust.safer_method``): True to weigh
        them (up to six models refitted on five folds), False not to, or the advice an
        earlier call found on (most of) the same samples, given again without refitting
        (``rumbo live`` weighs them every few seconds and refits twice a second).
    every_row : EveryRow, optional
        With ``moments``: what the thinned copy cannot show of every row (the share of
        repeated samples; every raw sample, for the coverage, when at hand).

    Examples
    --------
    >>> from rumbo.sim import Magnetometer, simulate_recording
    >>> rec = simulate_recording(Magnetometer(hard_iron=[30.0, -12.0, 4.0], noise=0.2), n=2000, attitude="tumble", seed=0)
    >>> result = calibrate(SensorLog(rec.magnetometer, time=rec.time, source="example"))
    >>> result.verdict, np.round(result.calibration.hard_iron_offset)
    ('good', array([ 30., -12.,   4.]))
    """
    settings = Settings() if settings is None else settings
    settings.check()
    streamed = None
    if isinstance(log, Loaded):
        log, moments, streamed, every_row = log.log, log.moments, log.streamed, log.every_row
    if moments is not None and settings.method == "motion":
        raise InputError(
            "--method motion needs every sample of the log in time order with its gyroscope, not a thinned copy "
            "and its moments: read the log whole (a smaller file, or rumbo.io.read_log)"
        )
    if moments is not None and not settings.plain:
        raise InputError("only a plain fit (no --align, --robust, --reject or bootstrap) can use a log's moments")
    # On absurd input (values near the float range, identical samples) numpy warns about
    # overflow on the way to the specific error the checks raise; the user sees only that.
    with np.errstate(all="ignore"):
        if settings.method == "deviation":
            raise InputError(
                "--method deviation makes a deviation card, not a calibration: rumbo fit writes it "
                "(rumbo.pipeline.deviation_card from Python)"
            )
        if settings.sensor == "magnetometer":
            check_moved(log.magnetometer)
        elif log.accelerometer is not None:
            check_moved(log.accelerometer, "accelerometer")
        if settings.compensate is not None:
            result = calibrate_compensated(log, settings)
        elif settings.method == "orientations":
            result = fit_plain(log, settings)
        else:
            result = fit_plain(log, settings, moments, simpler, every_row)
        check_result(result, settings)
    return result if streamed is None else dataclasses.replace(result, streamed=streamed)


def check_result(result: Result, settings: Settings) -> None:
    """Refuse a result no sensor can have, whatever method made it (one check for every
    method: :func:`rumbo.fit.checks.check_plausible`): K that mirrors the frame, an offset
    far beyond the field, a fit from too few samples for its parameters."""
    magnitude = None
    calibration = result.calibration
    if calibration.sensor == "magnetometer" and settings.earth_field is not None:
        magnitude = settings.earth_field.magnitude_in(calibration.raw_units)
    _check(calibration, result.quality.n_samples, result.orientations, magnitude)


def check_document(calibration: Calibration, document: dict) -> None:
    """:func:`check_result` for a calibration file (``rumbo export``, ``rumbo apply``): the
    samples it was fitted from and its field are read from the document when it has them."""
    orientations = document.get("orientations") if isinstance(document.get("orientations"), dict) else None
    quality = document.get("quality") if isinstance(document.get("quality"), dict) else {}
    sphere = document.get("sphere_fit") if isinstance(document.get("sphere_fit"), dict) else {}
    n_samples = quality.get("n_samples", sphere.get("n_samples"))
    if orientations is not None:
        n_samples = orientations.get("n_poses", n_samples)
    n_samples = n_samples if isinstance(n_samples, int) and not isinstance(n_samples, bool) else None
    magnitude = None
    field = orientations.get("field_ned") if orientations is not None else None
    if calibration.sensor == "magnetometer" and field is not None and calibration.raw_units in FIELD_UNITS:
        try:  # the field is in the calibration's output unit
            magnitude = float(np.linalg.norm(np.asarray(field, dtype=float)))
            magnitude *= unit_scale(calibration.units, calibration.raw_units)
        except (TypeError, ValueError, RumboError):
            magnitude = None
    _check(calibration, n_samples, orientations, magnitude)


def _check(calibration: Calibration, n_samples: int | None, orientations: dict | None, magnitude: float | None) -> None:
    if orientations is not None:
        # Known orientations: each sample gives the whole vector; K (9) and b (3), and a heading offset.
        parameters: int | None = 12 + (1 if orientations.get("heading_offset_deg") is not None else 0)
        per_sample = 3
    else:
        fitted = model_of_calibration(calibration)
        parameters = None if fitted is None else fitted.parameters - ("known-radius" in calibration.method)
        per_sample = 1
    if calibration.interference is not None and parameters is not None:
        parameters += 3  # the motors' field per unit of current or throttle
    if calibration.raw_units not in FIELD_UNITS:
        magnitude = None
    try:
        check_plausible(
            calibration,
            n_samples=n_samples,
            parameters=parameters,
            equations_per_sample=per_sample,
            field_magnitude=magnitude,
        )
        if orientations is not None:
            _check_offset_determined(orientations)
    except ImplausibleResultError as error:
        if orientations is None:
            raise
        # Known poses fit whatever field they are given: a wrong one is the likeliest cause.
        raise type(error)(
            f"{error}; with known orientations also check the field (the site and date, or --field) and the "
            "poses' frame (body FRD relative to NED, yaw from true north)"
        ) from None


#: Known orientations whose offset's standard error exceeds this fraction of the field do not
#: determine the offset: its 2σ interval spans the field itself, so the calibration is a guess.
UNDETERMINED_OFFSET_FRACTION = 0.25


def _check_offset_determined(orientations: dict) -> None:
    """Refuse known orientations that leave the offset undetermined (poses that turn about
    one axis and tilt too little: the fit then finds an offset of many fields, as plausible
    to the equations as the true one)."""
    ratio = orientations.get("offset_determination")
    if not isinstance(ratio, (int, float)) or isinstance(ratio, bool):
        return  # an older calibration file, written before the test
    if not ratio <= UNDETERMINED_OFFSET_FRACTION:
        raise ImplausibleResultError(
            f"the poses do not determine the hard-iron offset: its standard error is {ratio:.3g} times the "
            f"field (at most {UNDETERMINED_OFFSET_FRACTION:g} is usable); record poses that tilt (nose up and "
            "down, each side down) as well as turn"
        )


def judge(log: SensorLog, calibration: Calibration, *, condition_number: float | None = None) -> Result:
    """A calibration made earlier, assessed on ``log`` (disturbances, defects, missing
    directions; no fit uncertainty, which only the fit's own samples have). The log is put
    in the calibration's raw unit first (:func:`rumbo.io.in_units_of`: converted, or refused).
    A calibration with a motors' field is assessed on the samples with it removed (the log
    must have its current or throttle), and its report joins the quality."""
    if calibration.interference is not None:
        return judge_compensated(log, calibration, condition_number=condition_number)
    return judge_plain(log, calibration, condition_number=condition_number)
