"""Every number of :class:`rumbo.quality.Quality`, with one sentence saying what it means
and, where the library grades it, its own verdict."""

from __future__ import annotations

import dataclasses
from typing import Callable

import numpy as np

from ..coverage import DEFAULT_CELLS
from ..quality import THRESHOLDS, Quality, _grade  # the library's own grading, not a copy

__all__ = ["QualityItem", "QUALITY_ITEMS", "quality_rows", "grade"]

VERDICTS = ("good", "marginal", "poor")


@dataclasses.dataclass(frozen=True)
class QualityItem:
    """One quality number: a label, how to show it, what it means, how it is graded."""

    key: str
    label: str
    value: Callable[[Quality], str]
    meaning: str
    threshold: str | None = None  # a key of rumbo.quality.THRESHOLDS
    higher_is_better: bool = False
    raw: Callable[[Quality], float] | None = None


def grade(value: float, key: str, higher_is_better: bool) -> str:
    """``"good"``, ``"marginal"`` or ``"poor"`` for ``value`` against ``THRESHOLDS[key]``.

    Examples
    --------
    >>> grade(0.9, "coverage_fraction", True), grade(0.5, "coverage_fraction", True)
    ('good', 'marginal')
    >>> grade(6.0, "radial_spread_percent", False)
    'poor'
    """
    return VERDICTS[_grade(value, THRESHOLDS[key], higher_is_better)]


def _vector(values: np.ndarray) -> str:
    return "(" + ", ".join(f"{value:+.4f}" for value in values) + ")"


QUALITY_ITEMS: tuple[QualityItem, ...] = (
    QualityItem(
        "n_samples", "samples", lambda q: f"{q.n_samples}",
        "How many raw samples the numbers below were computed from.",
    ),
    QualityItem(
        "sphere.centre", "sphere centre", lambda q: _vector(q.sphere.centre),
        "Centre of the sphere fitted to the calibrated samples, in field units: (0, 0, 0) when the "
        "hard-iron offset is fully removed (the seed's §1.4.3 check).",
        threshold="centre_offset", raw=lambda q: float(np.linalg.norm(q.sphere.centre)),
    ),
    QualityItem(
        "sphere.radius", "sphere radius", lambda q: f"{q.sphere.radius:.4f}",
        "Radius of that sphere in field units: 1 when the scale is right.",
    ),
    QualityItem(
        "sphere.radius_error_mean", "radius error mean", lambda q: f"{q.sphere.radius_error_mean:+.2e}",
        "Mean distance of the samples from the fitted sphere's surface (near 0 for any least-squares fit).",
    ),
    QualityItem(
        "sphere.radius_error_std", "radius error std", lambda q: f"{q.sphere.radius_error_std:.2e}",
        "Standard deviation of that distance: how thick the shell of calibrated samples is.",
    ),
    QualityItem(
        "radial_spread_percent", "radial spread", lambda q: f"{q.radial_spread_percent:.2f} %",
        "Standard deviation of the calibrated field magnitude in percent of its mean: sensor noise plus "
        "whatever the model could not remove (nearby iron, currents, a wrong model).",
        threshold="radial_spread_percent",
        raw=lambda q: q.radial_spread_percent,
    ),
    QualityItem(
        "radial_rms_error_percent", "radial RMS error", lambda q: f"{q.radial_rms_error_percent:.2f} %",
        "Root-mean-square difference between the calibrated magnitude and 1, in percent: spread and scale "
        "error together.",
    ),
    QualityItem(
        "coverage_fraction", "coverage", lambda q: f"{q.coverage_fraction:.0%} of {DEFAULT_CELLS} cells",
        "Fraction of equal-area cells of the sphere of field directions that hold a sample: how much of "
        "the ellipsoid the recording actually saw.",
        threshold="coverage_fraction", higher_is_better=True, raw=lambda q: q.coverage_fraction,
    ),
    QualityItem(
        "rotation_deg", "rotation in K", lambda q: f"{q.rotation_deg:.2f}°",
        "Angle of the rotation part R of K = R P: 0 for the symmetric form; any other value turns the "
        "sensor frame and so shifts the heading unless it is a real mounting correction.",
    ),
    QualityItem(
        "condition_number", "condition number",
        lambda q: "not computed" if q.condition_number is None else f"{q.condition_number:.3g}",
        "Condition number of the fit's normal equations: larger means the samples pin the parameters "
        "down less firmly (shown only when this report made the fit).",
    ),
)


def quality_rows(quality: Quality) -> list[tuple[str, str, str, str]]:
    """``(label, value, verdict, meaning)`` for every quality number; verdict ``""`` when ungraded.

    Examples
    --------
    >>> from rumbo import Calibration
    >>> from rumbo.quality import assess
    >>> u = np.random.default_rng(0).normal(size=(2000, 3))
    >>> rows = quality_rows(assess(Calibration(np.zeros(3), np.eye(3)), u / np.linalg.norm(u, axis=1)[:, None]))
    >>> [row[:3] for row in rows if row[0] == "coverage"]
    [('coverage', '100% of 100 cells', 'good')]
    """
    rows = []
    for item in QUALITY_ITEMS:
        verdict = ""
        if item.threshold is not None and item.raw is not None:
            verdict = grade(item.raw(quality), item.threshold, item.higher_is_better)
        rows.append((item.label, item.value(quality), verdict, item.meaning))
    return rows
