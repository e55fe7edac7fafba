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
from typing import Callable

from ..fit import make_calibrator
from ..io import SensorLog
from ..io.atomic import write_text_atomic
from ..model import Calibration
from ..quality import Quality
from ..trust import assess_calibration, assess_fit
from . import html
from .figures import ReportFigure, figure_plan, render
from .reference import ReferenceAnalysis, analyse_reference
from .sections import (
    SECTIONS,
    command_section,
    exports_section,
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


@dataclasses.dataclass(frozen=True, eq=False)
class Report:
    """A built report: the HTML page and what went into it."""

    html: str
    calibration: Calibration
    quality: Quality
    figures: tuple[ReportFigure, ...]
    reference: ReferenceAnalysis | None

    def save(self, path: str | os.PathLike[str]) -> None:
        """Write the HTML file atomically."""
        write_text_atomic(path, self.html)


def build_report(
    log: SensorLog,
    *,
    calibration: Calibration | None = None,
    method: str = "ellipsoid",
    matrix: str = "symmetric",
    reference: SensorLog | None = None,
    declination_deg: float = 0.0,
    condition_number: float | None = None,
    quality: Quality | None = None,
    command: str = "",
    title: str = "rumbo calibration report",
    progress: Progress | None = None,
) -> Report:
    """Evaluate a calibration on a log and build the HTML report.

    Parameters
    ----------
    log : SensorLog
        The recording to judge the calibration on (and to fit it, when none is given).
    calibration : Calibration, optional
        The calibration to judge; by default one is fitted to ``log`` with ``method`` and
        ``matrix`` (see :func:`rumbo.fit.make_calibrator`).
    reference : SensorLog, optional
        A recording with the true attitude (``yaw_deg, pitch_deg, roll_deg`` columns):
        cross-application, heading error and per-pose field error.
    declination_deg : float
        East-positive declination added to the measured magnetic heading before it is
        compared with the reference heading.
    condition_number : float, optional
        The fit's condition number, shown when ``calibration`` is given (a fit made here
        reports its own).
    quality : Quality, optional
        Quality numbers already computed for ``calibration`` on ``log`` (e.g. with the trust
        findings of :func:`rumbo.trust.assess_fit`); a fit made here gets them itself.
    command : str
        The command line that produced the report, shown in it.
    progress : callable, optional
        ``progress(done, total, what)`` before each step (the CLI draws a bar with it).

    Examples
    --------
    >>> from rumbo.simulate import Magnetometer, simulate_recording
    >>> rec = simulate_recording(Magnetometer(hard_iron=[20.0, -5.0, 3.0], gain=4.0, noise=0.5), n=1000, attitude="tumble")
    >>> report = build_report(SensorLog(rec.magnetometer, time=rec.time, source="example"), command="python example.py")
    >>> report.quality.verdict, report.html.startswith("<!DOCTYPE html>")
    ('good', True)
    """
    from .. import __version__

    report_progress = progress or (lambda done, total, what: None)
    report_progress(0, 0, "fitting" if calibration is None else "assessing")
    if calibration is None:
        calibrator = make_calibrator(method, matrix=matrix, raw_units=log.magnetometer_units).fit(log.magnetometer)
        calibration = calibrator.calibration_
        quality = assess_fit(calibrator, log.magnetometer, accelerometer=log.accelerometer, time=log.time)
    elif quality is None:
        quality = assess_calibration(
            calibration, log.magnetometer, accelerometer=log.accelerometer, time=log.time, condition_number=condition_number
        )
    analysis = None
    if reference is not None:
        analysis = analyse_reference(reference, calibration, declination_deg=declination_deg)
    plan = figure_plan(
        log.magnetometer, calibration, None if reference is None else reference.magnetometer, analysis
    )
    total = len(plan) + 2  # the numbers, each figure, the page
    figures = tuple(render(plan, lambda position, name: report_progress(1 + position, total, name)))
    report_progress(total - 1, total, "page")
    main = [item for item in figures if item.name not in _REFERENCE_FIGURES]
    beside_reference = [item for item in figures if item.name in _REFERENCE_FIGURES]
    calibrated = calibration.apply(log.magnetometer)
    body = [
        f"<header><h1>{html.escape(title)}</h1>",
        html.paragraph(f"Calibration of {log.source or 'the samples'}, {len(log)} samples, by rumbo {__version__}."),
        "<nav>" + "".join(f"<a href=\"#{key}\">{html.escape(heading)}</a>" for key, heading in SECTIONS) + "</nav>",
        "</header>",
        "<main>",
        verdict_section(quality, calibrated, log.source),
        parameters_section(calibration),
        quality_section(quality, calibration.raw_units),
        plots_section(main),
        reference_section(analysis, beside_reference),
        exports_section(calibration),
        command_section(command, __version__),
        "</main>",
    ]
    page = html.page(title, body)
    report_progress(total, total, "done")
    return Report(html=page, calibration=calibration, quality=quality, figures=figures, reference=analysis)
