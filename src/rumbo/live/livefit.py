"""The live fit: the pipeline run on what a session holds now, as the page shows it.

:func:`refit` runs :func:`rumbo.pipeline.calibrate` — the model table, the assessment and
the verdict of ``rumbo fit`` — on a :class:`~rumbo.live.session.Snapshot`. A plain fit
(a model of the table, no alignment, re-weighting or rejection) takes the moments of
*every* sample and assesses the thinned copy, as ``rumbo fit`` does for a streamed log;
other settings fit the thinned copy. With an accelerometer, a gravity alignment
(``Settings(align="gravity")``) is tried too, at most every :data:`ALIGN_EVERY_S`, for the
alignment status. While the coverage is poor the pipeline also weighs the simpler models
(refitting each on held-out folds, several times a refit's cost); the controller asks for
that at most every :data:`ADVICE_EVERY_S` and gives the advice found to the refits between.
:func:`fit_message` turns the outcome into the JSON the page reads.
"""

from __future__ import annotations

import dataclasses
import time
from typing import Any

import numpy as np

from ..assess.coverage import SphereCells
from ..assess.reported_numbers import rows
from ..errors import RumboError, whole_line
from ..fit.base import MIN_SAMPLES
from ..fit.select import MethodChoice
from ..pipeline import Result, Settings, calibrate
from .guidance import next_turns
from .session import Snapshot

__all__ = [
    "LiveFit",
    "refit",
    "align",
    "fit_message",
    "ALIGN_EVERY_S",
    "ALIGN_ROWS",
    "ADVICE_EVERY_S",
]

#: Seconds between two alignment attempts, and the most rows they read (every k-th of the copy).
ALIGN_EVERY_S = 10.0
ALIGN_ROWS = 1500
#: Seconds between two weighings of the simpler models (the advice of a safer model).
ADVICE_EVERY_S = 5.0


@dataclasses.dataclass(frozen=True, eq=False)
class LiveFit:
    """One refit.

    Attributes
    ----------
    count : int
        Samples in the segment when it was made.
    stride : int
        The assessment read every ``stride``-th sample.
    segment : int
        The session's segment.
    result : Result or None
        The pipeline's result (None until enough samples, or when the fit failed).
    error : str
        Why there is no result, in one line ("" with one).
    seconds : float
        How long the refit took.
    """

    count: int
    stride: int
    segment: int
    result: Result | None
    error: str
    seconds: float


def refit(snapshot: Snapshot, settings: Settings, simpler: bool | MethodChoice = True) -> LiveFit:
    """Fit and assess ``snapshot`` with ``settings`` (see the module notes); never raises a
    RumboError. ``simpler`` is :func:`rumbo.pipeline.calibrate`'s: weigh the simpler models
    (True), not (False), or give the advice an earlier refit found."""
    began = time.perf_counter()
    result, error = None, ""
    if snapshot.count < MIN_SAMPLES or (settings.plain and snapshot.moments is None):
        error = f"waiting for samples ({snapshot.count} so far)"
    else:
        try:
            moments = snapshot.moments if settings.plain else None
            result = calibrate(snapshot.log, settings, moments=moments, simpler=simpler, every_row=snapshot.every_row)
        except RumboError as exc:
            error = whole_line(exc)
    return LiveFit(snapshot.count, snapshot.stride, snapshot.segment, result, error, time.perf_counter() - began)


def align(snapshot: Snapshot, settings: Settings) -> dict[str, Any]:
    """What a gravity alignment of ``snapshot`` (at most :data:`ALIGN_ROWS` of its rows) gives
    now: ``{"ok": True, ...}`` with the alignment's numbers, or ``{"ok": False, "message": why not}``."""
    log = snapshot.log
    if log.accelerometer is None:
        return {"ok": False, "message": "no accelerometer in this stream"}
    log = log.rows(slice(None, None, -(-len(log) // ALIGN_ROWS)))
    try:
        result = calibrate(log, settings.replace(align="gravity"))
    except RumboError as exc:
        return {"ok": False, "message": whole_line(exc)}
    alignment = result.alignment.to_dict()
    return {
        "ok": True,
        "message": (
            f"turns the fit {alignment['angle_deg']:.1f}° onto the body (±{alignment['worst_uncertainty_deg']:.1f}°) "
            f"from {alignment['n_used']} still samples"
        ),
        **{
            key: alignment[key]
            for key in ("angle_deg", "worst_uncertainty_deg", "n_used", "dip_deg", "tilt_spread_deg")
        },
    }


def _numbers(value: Any) -> list[float | None]:
    """An array's values, flat, for JSON (which has no NaN: None)."""
    return [float(v) if np.isfinite(v) else None for v in np.asarray(value, dtype=float).reshape(-1)]


def _samples_text(fit: LiveFit, text: str) -> str:
    """The samples row: every sample is fitted (by its moments) and counted by the coverage and
    the repeats; the other numbers read every stride-th."""
    if fit.stride == 1:
        return text
    return (
        f"{fit.count} fitted, all counted by the coverage and the repeats; the other numbers read "
        f"every {fit.stride}th ({text})"
    )


def fit_message(fit: LiveFit) -> dict[str, Any]:
    """The page's view of a refit: the calibration and its ellipsoid, the numbers, the
    verdict, warnings and disturbances, the coverage cells and the next turns — each as the
    pipeline's result has it (the header, the table and the map show one coverage: that of
    the samples the numbers read)."""
    message: dict[str, Any] = {
        "type": "fit",
        "count": fit.count,
        "stride": fit.stride,
        "segment": fit.segment,
        "seconds": round(fit.seconds, 4),
        "error": fit.error,
    }
    if fit.result is None:
        return message
    result = fit.result
    calibration, quality = result.calibration, result.quality
    strength = float(calibration.field_strength)
    counts = quality.coverage_counts
    cells = SphereCells(len(counts))
    trust = quality.trust
    inclination = None if trust is None else trust.inclination_deg
    message.update(
        calibration={
            "offset": _numbers(calibration.hard_iron_offset),
            "matrix": _numbers(calibration.soft_iron_matrix),
            "field_strength": strength,
            "units": calibration.units,
            "raw_units": calibration.raw_units,
            "method": calibration.method,
            # the raw ellipsoid: raw = offset + ellipsoid @ u for u on the unit sphere
            "ellipsoid": _numbers(np.linalg.inv(calibration.soft_iron_matrix / strength)),
        },
        verdict=quality.verdict,
        warnings=list(quality.warnings),
        numbers=[
            {
                "label": label,
                "text": _samples_text(fit, text) if label == "samples" else text,
                "verdict": verdict,
                "meaning": meaning,
            }
            for label, text, verdict, meaning in rows(quality, calibration.raw_units)
        ],
        disturbances=[]
        if trust is None
        else [
            {"kind": f.kind, "message": f.message, "severity": f.severity, "start": f.start, "stop": f.stop}
            for f in trust.findings
        ],
        coverage={"fraction": quality.coverage_fraction, "counts": counts.tolist()},
        missing=[] if trust is None else [{"words": m.words, "advice": m.advice} for m in trust.missing_directions],
        turns=[turn.to_dict() for turn in next_turns(counts, inclination_deg=inclination, cells=cells)],
        inclination_deg=inclination,
    )
    return message
