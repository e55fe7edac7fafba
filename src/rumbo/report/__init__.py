"""One self-contained HTML file that says whether a calibration can be trusted.

The page holds the parameters, every quality number with its meaning and verdict, what
to do about it, the plots (PNG images embedded as base64, nothing fetched from the
network), the comparison with a known-orientation reference when there is one, the
exports for autopilots and the command that produced it. Needs matplotlib
(``pip install 'rumbo[plot]'``).
"""

from __future__ import annotations

import dataclasses
import os
from collections.abc import Callable

import numpy as np

from ..assess.quality import Quality
from ..assess.reference import ReferenceAnalysis, analyse_reference
from ..io import SensorLog
from ..io.atomic import write_text_atomic
from ..model import Calibration
from ..pipeline import Result
from ..pipeline.inspect import inspect_log
from ..pipeline.interference import compensated_log
from ..pipeline.orient import MotionComparison
from . import html
from .figures import ReportFigure, figure_plan, render
from .sections import (
    SECTIONS,
    command_section,
    exports_section,
    log_section,
    motion_section,
    parameters_section,
    plots_section,
    quality_section,
    reference_section,
    verdict_section,
)

__all__ = ["Report", "ReportFigure", "build_report", "SECTIONS", "Progress"]

#: ``progress(done, total, what)``: called before each step of :func:`build_report`.
Progress = Callable[[int, int, str], None]

_REFERENCE_FIGURES = ("cross-application", "heading-error", "heading-error-tilt", "pose-field-error")
_MOTION_FIGURES = ("heading-error-over-time",)


@dataclasses.dataclass(frozen=True, eq=False)
class Report:
    """A built report: the HTML page and what went into it."""

    html: str
    calibration: Calibration
    quality: Quality
    figures: tuple[ReportFigure, ...]
    reference: ReferenceAnalysis | None
    motion: MotionComparison | None = None

    def save(self, path: str | os.PathLike[str]) -> None:
        """Write the HTML file atomically."""
        write_text_atomic(path, self.html)


def _same_samples(reference: SensorLog, log: SensorLog) -> bool:
    """Whether the reference recording is the log the calibration was judged on (the same
    file, or the same samples)."""
    if reference.source and reference.source == log.source:
        return True
    return len(reference) == len(log) and bool(np.array_equal(reference.magnetometer, log.magnetometer))


def build_report(
    log: SensorLog,
    result: Result,
    *,
    reference: SensorLog | None = None,
    declination_deg: float = 0.0,
    motion: MotionComparison | None = None,
    command: str = "",
    title: str = "rumbo calibration report",
    progress: Progress | None = None,
) -> Report:
    """The HTML report of a pipeline result on the log it judged.

    Parameters
    ----------
    log : SensorLog
        The recording the calibration was fitted to or judged on.
    result : Result
        From :func:`rumbo.pipeline.calibrate` (a fit of ``log``) or :func:`rumbo.pipeline.judge`
        (a calibration made earlier, judged on ``log``).
    reference : SensorLog, optional
        A recording with the true attitude (``yaw_deg, pitch_deg, roll_deg`` columns):
        cross-application, heading error and per-pose field error.
    declination_deg : float
        East-positive declination added to the measured magnetic heading before it is
        compared with the reference heading.
    motion : MotionComparison, optional
        The orientation errors in motion against the log's reference orientation
        (:func:`rumbo.pipeline.orient.compare_in_motion`): a table and the heading error over time.
    command : str
        The command line that produced the report, shown in it.
    progress : callable, optional
        ``progress(done, total, what)`` before each step (the CLI draws a bar with it).

    Examples
    --------
    >>> from rumbo.pipeline import calibrate
    >>> from rumbo.sim import Magnetometer, simulate_recording
    >>> rec = simulate_recording(Magnetometer(hard_iron=[20.0, -5.0, 3.0], gain=4.0, noise=0.5), n=1000, attitude="tumble")
    >>> log = SensorLog(rec.magnetometer, time=rec.time, source="example")
    >>> report = build_report(log, calibrate(log), command="python example.py")
    >>> report.quality.verdict, report.html.startswith("<!DOCTYPE html>")
    ('good', True)
    """
    from .. import __version__

    report_progress = progress or (lambda done, total, what: None)
    inspection = inspect_log(log)
    reference_fitted = reference is not None and _same_samples(reference, log)
    calibration, quality = result.calibration, result.quality
    plotted = calibration.without_interference()  # on samples with the motors' field removed
    if calibration.interference is not None:
        log = compensated_log(log, calibration)[0]
        reference = None if reference is None else compensated_log(reference, calibration)[0]
    analysis = None
    if reference is not None:
        report_progress(0, 0, "reference")
        analysis = analyse_reference(reference, plotted, declination_deg=declination_deg)
    plan = figure_plan(
        log.magnetometer,
        plotted,
        None if reference is None else reference.magnetometer,
        analysis,
        motion,
        coverage_counts=quality.coverage_counts,
        reference_fitted=reference_fitted,
    )
    total = len(plan) + 2  # the numbers, each figure, the page
    figures = tuple(render(plan, lambda position, name: report_progress(1 + position, total, name)))
    report_progress(total - 1, total, "page")
    main = [item for item in figures if item.name not in _REFERENCE_FIGURES + _MOTION_FIGURES]
    beside_reference = [item for item in figures if item.name in _REFERENCE_FIGURES]
    beside_motion = [item for item in figures if item.name in _MOTION_FIGURES]
    body = [
        f"<header><h1>{html.escape(title)}</h1>",
        html.paragraph(f"Calibration of {log.source or 'the samples'}, {len(log)} samples, by rumbo {__version__}."),
        "<nav>" + "".join(f'<a href="#{key}">{html.escape(heading)}</a>' for key, heading in SECTIONS) + "</nav>",
        "</header>",
        "<main>",
        log_section(inspection),
        verdict_section(quality, log.source),
        parameters_section(calibration),
        quality_section(quality, calibration.raw_units),
        plots_section(main),
        reference_section(analysis, beside_reference, fitted=reference_fitted),
        motion_section(motion, beside_motion),
        exports_section(calibration),
        command_section(command, __version__),
        "</main>",
    ]
    page = html.page(title, body)
    report_progress(total, total, "done")
    return Report(
        html=page, calibration=calibration, quality=quality, figures=figures, reference=analysis, motion=motion
    )
