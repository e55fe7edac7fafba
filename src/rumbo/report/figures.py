"""The report's figures, each rendered to PNG bytes."""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Iterator

import numpy as np

from .. import plot
from ..assess.reference import ReferenceAnalysis
from ..model import Calibration
from ..pipeline.orient import MotionComparison

__all__ = ["ReportFigure", "figure_plan", "render"]


@dataclasses.dataclass(frozen=True)
class ReportFigure:
    """One rendered figure: a file-name-like identifier, a caption and the PNG bytes."""

    name: str
    caption: str
    png: bytes


def figure_plan(
    raw: np.ndarray,
    calibration: Calibration,
    reference_raw: np.ndarray | None,
    reference: ReferenceAnalysis | None,
    motion: MotionComparison | None = None,
    coverage_counts: np.ndarray | None = None,
    reference_fitted: bool = False,
) -> list[tuple[str, str, Callable[[], object]]]:
    """``(name, caption, draw)`` for every figure this report can show; ``draw()`` returns axes.
    ``coverage_counts`` (``Quality.coverage_counts``) shades the coverage map's cells, so its
    title is the quality table's coverage; ``reference_fitted`` says the reference recording
    is the log the calibration was fitted on (its captions then do not call it unseen data)."""
    plan: list[tuple[str, str, Callable[[], object]]] = [
        (
            "raw-ellipsoid",
            "Raw samples and the ellipsoid the calibration maps onto the sphere (the seed's figure 1.1a).",
            lambda: plot.raw_ellipsoid(raw, calibration),
        ),
        (
            "calibrated-sphere",
            "Calibrated samples and the unit sphere (figure 1.1b): a thin shell centred on the origin is a good fit.",
            lambda: plot.calibrated_sphere(raw, calibration),
        ),
        (
            "radius-error",
            "Calibrated field magnitude error of every sample; its width is the radial spread.",
            lambda: plot.radius_error_histogram(raw, calibration),
        ),
        (
            "coverage-map",
            "Directions the field took in sensor axes, on an equal-area map; hatched cells hold none of the samples the quality numbers judge (its title is their coverage).",
            lambda: plot.coverage_map(calibration.apply(raw), counts=coverage_counts),
        ),
    ]
    if reference_raw is not None:
        plan.append(
            (
                "cross-application",
                "This calibration applied to the reference recording"
                + (
                    " (the log it was fitted on: not an independent check)"
                    if reference_fitted
                    else ", which it was not fitted on"
                )
                + ", normalised as in the seed's figure 1.1c, with the sphere fitted to it.",
                lambda: plot.cross_application(reference_raw, calibration, label="reference data"),
            )
        )
    if reference is not None and reference.measured_heading_deg is not None:
        plan += [
            (
                "heading-error",
                "Heading error against the reference heading: a constant is an offset, one period per turn "
                "hard iron, two soft iron.",
                lambda: plot.heading_error(reference.reference_heading_deg, reference.measured_heading_deg),
            ),
            (
                "heading-error-tilt",
                "Heading error against tilt: growth with tilt points at the vertical axis or at the tilt itself.",
                lambda: plot.heading_error_vs_tilt(
                    reference.tilt_deg, reference.reference_heading_deg, reference.measured_heading_deg
                ),
            ),
        ]
    if reference is not None and reference.pose_labels is not None:
        plan.append(
            (
                "pose-field-error",
                "Per pose of the known-orientation run: angle between the calibrated field and the field "
                "expected there (bars), and the magnitude error (dots).",
                lambda: plot.pose_field_error(
                    reference.pose_direction_error_deg,
                    reference.pose_magnitude_error_percent,
                    labels=reference.pose_labels,
                ),
            )
        )
    if motion is not None:
        plan.append(
            (
                "heading-error-over-time",
                f"Heading error against the log's reference orientation over time, offset removed: {motion.method} "
                "and the per-sample heading (none), on the raw and the calibrated field; a long log's as the median in time "
                "windows over its 5–95 % band.",
                lambda: plot.heading_error_over_time(
                    motion.time if motion.time is not None else np.arange(len(_first(motion))),
                    {
                        f"{name}, {field}": errors.heading_error_deg
                        for name, fields in motion.errors.items()
                        for field, errors in fields.items()
                    },
                ),
            )
        )
    return plan


def _first(motion: MotionComparison) -> np.ndarray:
    return next(iter(next(iter(motion.errors.values())).values())).heading_error_deg


def render(
    plan: list[tuple[str, str, Callable[[], object]]], on_each: Callable[[int, str], None]
) -> Iterator[ReportFigure]:
    """Draw and encode each planned figure, calling ``on_each(position, name)`` before each."""
    for position, (name, caption, draw) in enumerate(plan):
        on_each(position, name)
        yield ReportFigure(name=name, caption=caption, png=plot.figure_png(draw()))
