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

from ..errors import InputError
from ..fit.moments import DesignMoments
from ..fit.select import MethodChoice
from ..io import SensorLog
from ..model import Calibration
from .interference import calibrate_compensated, judge_compensated
from .load import Loaded
from .result import Result
from .settings import Settings
from .steps import fit_plain, judge_plain

__all__ = ["calibrate", "judge"]


def calibrate(
    log: SensorLog | Loaded,
    settings: Settings | None = None,
    *,
    moments: DesignMoments | None = None,
    simpler: bool | MethodChoice = True,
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
        log, moments, streamed = log.log, log.moments, log.streamed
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
        if settings.compensate is not None:
            return calibrate_compensated(log, settings)
        if settings.method == "orientations":
            return fit_plain(log, settings)
        if settings.method == "deviation":
            raise InputError(
                "--method deviation makes a deviation card, not a calibration: rumbo fit writes it "
                "(rumbo.pipeline.deviation_card from Python)"
            )
        result = fit_plain(log, settings, moments, simpler)
    return result if streamed is None else dataclasses.replace(result, streamed=streamed)


def judge(log: SensorLog, calibration: Calibration, *, condition_number: float | None = None) -> Result:
    """A calibration made earlier, assessed on ``log`` (disturbances, defects, missing
    directions; no fit uncertainty, which only the fit's own samples have). The log is put
    in the calibration's raw unit first (:func:`rumbo.io.in_units_of`: converted, or refused).
    A calibration with a motors' field is assessed on the samples with it removed (the log
    must have its current or throttle), and its report joins the quality."""
    if calibration.interference is not None:
        return judge_compensated(log, calibration, condition_number=condition_number)
    return judge_plain(log, calibration, condition_number=condition_number)
