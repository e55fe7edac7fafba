"""Every number rumbo reports about a calibration, once: its key, label, text, meaning and grade.

:data:`NUMBERS` drives the three places a number is shown — ``rumbo fit``'s text
(:func:`text_lines`), the HTML report (:func:`rows`) and the JSON document
(:func:`document`, the body of :meth:`rumbo.assess.quality.Quality.to_dict`) — so a number
is written once. Each :class:`Number` reads its value from a
:class:`~rumbo.assess.quality.Quality` (and its ``trust`` report, when there is one).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from typing import Any

import numpy as np

from .coverage import DEFAULT_CELLS
from .grading import LIMITS, VERDICTS, grade

__all__ = ["Number", "NUMBERS", "INTERFERENCE_NUMBERS", "number", "document", "text_lines", "rows", "graded_verdict"]


#: What a number needs to exist: the quality alone, a trust report, a fit's own
#: uncertainty (a calibration judged on a new log has a trust report but no uncertainty),
#: or an interference term (``quality.interference``).
NEEDS = ("quality", "trust", "fit", "interference")


def _has(quality: Any, needs: str) -> bool:
    if needs == "quality":
        return True
    if needs == "interference":
        return getattr(quality, "interference", None) is not None
    if quality.trust is None:
        return False
    return needs == "trust" or quality.trust.uncertainty is not None


@dataclasses.dataclass(frozen=True)
class Number:
    """One reported number.

    Attributes
    ----------
    key : str
        Its place in the JSON document, a dotted path (``"sphere_fit.radius"``).
    label : str
        Its name in the text and the HTML.
    value : callable
        ``value(quality)``: the JSON value.
    text : callable
        ``text(quality, raw_units)``: the value as shown.
    hint : str
        What it should be, for the terminal (a few words).
    meaning : str
        What it means, one sentence, for the HTML.
    limit : str or None
        Its key in :data:`rumbo.assess.grading.LIMITS` when it is graded; ``graded(quality)``
        is then the value graded (default ``value``).
    needs : {"quality", "trust", "fit"}
        What it needs to exist (see :data:`NEEDS`).
    shown : bool or callable
        Whether the text and the HTML show it (``shown(quality)``); the JSON holds every number.
    """

    key: str
    label: str
    value: Callable[[Any], Any]
    text: Callable[[Any, str], str]
    hint: str
    meaning: str
    limit: str | None = None
    graded: Callable[[Any], float] | None = None
    needs: str = "quality"
    shown: bool | Callable[[Any], bool] = True

    def exists(self, quality: Any) -> bool:
        """Whether ``quality`` has this number."""
        return _has(quality, self.needs)

    def applies(self, quality: Any) -> bool:
        """Whether the text and the HTML show it for ``quality``."""
        return self.exists(quality) and (self.shown(quality) if callable(self.shown) else self.shown)

    def verdict(self, quality: Any) -> str:
        """The grade of this number for ``quality`` (``""`` when it is not graded)."""
        if self.limit is None:
            return ""
        value = (self.graded or self.value)(quality)
        return "" if value is None else VERDICTS[grade(self.limit, value)]


def _vector(values: Any, digits: int = 3) -> str:
    return "  ".join(f"{value:10.{digits}g}" for value in np.asarray(values, dtype=float))


def _samples(quality: Any) -> str:
    used = quality.sphere.n_samples
    if used == quality.n_samples:
        return f"{quality.n_samples}"
    return f"{quality.n_samples} ({used} used by the fit, {quality.n_samples - used} set aside)"


def _magnetometer(quality: Any) -> bool:
    return getattr(quality, "sensor", "magnetometer") == "magnetometer"


def _field(quality: Any) -> str:
    """What the calibrated magnitude is, in words."""
    return "the field" if _magnetometer(quality) else "gravity"


def _heading_error(quality: Any, raw_units: str) -> str:
    trust = quality.trust
    if trust.withheld is not None:
        return f"not given: {trust.withheld}"
    if trust.heading_error_deg is None:
        return "unknown: give --inclination DEG (or log an accelerometer)"
    return (
        f"up to {trust.heading_error_deg:.2f} deg (68 %), {trust.heading_error_95_deg:.2f} deg (95 %) at inclination "
        f"{trust.inclination_deg:.1f} deg ({trust.inclination_source})"
    )


def _offset_std(quality: Any, raw_units: str) -> str:
    uncertainty = quality.trust.uncertainty
    if quality.trust.withheld is not None:
        return f"not given: {quality.trust.withheld}"
    return (
        f"{_vector(uncertainty.offset_std)}   [{raw_units}] ({uncertainty.offset_std_percent:.2g}% of {_field(quality)}, "
        f"{uncertainty.method})"
    )


def _per_unit(quality: Any, raw_units: str) -> str:
    report = quality.interference
    unit = "A" if report.source == "current" else "full throttle"
    spread = "" if report.per_unit_std is None else " ± " + " ".join(f"{v:.2g}" for v in report.per_unit_std)
    return f"{_vector(report.per_unit)}   [{raw_units} per {unit}]{spread}"


def _interference(quality: Any, raw_units: str) -> str:
    report = quality.interference
    spread = "" if report.std_percent is None else f" ± {report.std_percent:.2g}%"
    return f"{report.percent:.1f}%{spread} of the Earth's field at {report.peak_words}"


#: The motors' field (``rumbo fit --compensate``), in :data:`NUMBERS` after the uncertainty.
INTERFERENCE_NUMBERS: tuple[Number, ...] = (
    Number(
        "interference.source",
        "motor source",
        lambda q: q.interference.source,
        lambda q, u: q.interference.source,
        "",
        "What the motors' field is proportional to: battery current (A) or throttle (0 to 1).",
        needs="interference",
        shown=False,
    ),
    Number(
        "interference.per_unit",
        "motor field",
        lambda q: q.interference.per_unit.tolist(),
        _per_unit,
        "removed from the raw samples",
        "The motors' field d in raw units per ampere (or per full throttle), removed as raw − b − d·s "
        "(with its standard errors when fitted on these samples).",
        needs="interference",
    ),
    Number(
        "interference.per_unit_std",
        "motor field std",
        lambda q: None if q.interference.per_unit_std is None else q.interference.per_unit_std.tolist(),
        lambda q, u: "",
        "",
        "Standard errors of the motors' field per unit of source.",
        needs="interference",
        shown=False,
    ),
    Number(
        "interference.percent",
        "interference",
        lambda q: q.interference.percent,
        _interference,
        "compassmot: below 30% acceptable, above 60% bad",
        "Size of the motors' field at the log's largest current (or throttle) in percent of the Earth's "
        "field, as ArduPilot's compassmot reports it.",
        limit="interference_percent",
        needs="interference",
    ),
    Number(
        "interference.at_peak_percent",
        "interference/axis",
        lambda q: q.interference.at_peak_percent.tolist(),
        lambda q, u: f"{_vector(q.interference.at_peak_percent)}   [% of the field, calibrated x y z]",
        "",
        "The motors' field at the largest current (or throttle) on each calibrated axis, percent of the field.",
        needs="interference",
    ),
    Number(
        "interference.std_percent",
        "motor field std %",
        lambda q: q.interference.std_percent,
        lambda q, u: "",
        "",
        "Largest standard error of the motors' field at the largest source, percent of the field.",
        needs="interference",
        shown=False,
    ),
    Number(
        "interference.source_peak",
        "largest source",
        lambda q: q.interference.source_peak,
        lambda q, u: f"{q.interference.source_peak:.3g}",
        "",
        "The log's largest current (A) or throttle the interference is reported at.",
        needs="interference",
        shown=False,
    ),
    Number(
        "interference.source_range",
        "source range",
        lambda q: [q.interference.source_min, q.interference.source_max],
        lambda q, u: f"{q.interference.source_min:.3g} to {q.interference.source_max:.3g}",
        "",
        "Smallest and largest current (or throttle) in the log.",
        needs="interference",
        shown=False,
    ),
    Number(
        "interference.source_std",
        "source std",
        lambda q: q.interference.source_std,
        lambda q, u: f"{q.interference.source_std:.3g}",
        "",
        "Standard deviation of the current (or throttle): what separates the motors' field from the offset.",
        needs="interference",
        shown=False,
    ),
    Number(
        "interference.offset_correlation",
        "offset correlation",
        lambda q: q.interference.offset_correlation,
        lambda q, u: "",
        "",
        "Largest correlation of the motors' field with the hard-iron offset at zero source (near 1: the log "
        "never came near zero current, so the offset is extrapolated along the motors' field).",
        needs="interference",
        shown=False,
    ),
    Number(
        "interference.condition_number",
        "joint condition",
        lambda q: q.interference.condition_number,
        lambda q, u: "",
        "",
        "Condition number of the joint fit's information matrix (columns scaled to unit length).",
        needs="interference",
        shown=False,
    ),
)


#: Every number, in the order it is shown.
NUMBERS: tuple[Number, ...] = (
    Number(
        "n_samples",
        "samples",
        lambda q: q.n_samples,
        lambda q, u: _samples(q),
        "",
        "How many raw samples were judged (and how many of them the fit used).",
    ),
    Number(
        "sphere_fit.centre",
        "sphere centre",
        lambda q: q.sphere.centre.tolist(),
        lambda q, u: _vector(q.sphere.centre),
        "0 0 0 when the offset is removed",
        "Centre of the sphere fitted to the calibrated samples, in field units: (0, 0, 0) when the "
        "hard-iron offset is fully removed (the seed's §1.4.3 check).",
        limit="centre_offset",
        graded=lambda q: float(np.linalg.norm(q.sphere.centre)),
    ),
    Number(
        "sphere_fit.radius",
        "sphere radius",
        lambda q: q.sphere.radius,
        lambda q, u: f"{q.sphere.radius:.4f}",
        "1 when the scale is right",
        "Radius of that sphere in field units: 1 when the scale is right.",
    ),
    Number(
        "sphere_fit.radius_error_mean",
        "radius error mean",
        lambda q: q.sphere.radius_error_mean,
        lambda q, u: f"{q.sphere.radius_error_mean:+.2e}",
        "the seed's §1.4.3 'error promedio'",
        "Mean distance of the samples from the fitted sphere's surface (near 0 for any least-squares fit).",
    ),
    Number(
        "sphere_fit.radius_error_std",
        "radius error std",
        lambda q: q.sphere.radius_error_std,
        lambda q, u: f"{q.sphere.radius_error_std:.2e}",
        "the seed's 'desviación estándar': the noise",
        "Standard deviation of that distance: how thick the shell of calibrated samples is.",
    ),
    Number(
        "sphere_fit.n_samples",
        "samples fitted",
        lambda q: q.sphere.n_samples,
        lambda q, u: f"{q.sphere.n_samples}",
        "",
        "Samples the sphere was fitted through (those the calibration's fit used).",
        shown=False,  # within "samples"
    ),
    Number(
        "radial_spread_percent",
        "radial spread",
        lambda q: q.radial_spread_percent,
        lambda q, u: f"{q.radial_spread_percent:.2f} % of {_field(q)}",
        "noise and what the model could not remove",
        "Standard deviation of the calibrated field magnitude in percent of its mean: sensor noise plus "
        "whatever the model could not remove (nearby iron, currents, a wrong model).",
        limit="radial_spread_percent",
    ),
    Number(
        "radial_rms_error_percent",
        "radial RMS error",
        lambda q: q.radial_rms_error_percent,
        lambda q, u: f"{q.radial_rms_error_percent:.2f} %",
        "spread and scale error together",
        "Root-mean-square difference between the calibrated magnitude and 1, in percent: spread and scale "
        "error together.",
    ),
    Number(
        "coverage_fraction",
        "coverage",
        lambda q: q.coverage_fraction,
        lambda q, u: f"{q.coverage_fraction:.0%} of the sphere of directions ({DEFAULT_CELLS} cells)",
        f"above ~{LIMITS['coverage_fraction'].marginal:.0%} is good",
        "Fraction of equal-area cells of the sphere of field directions that hold a sample: how much of "
        "the ellipsoid the recording actually saw.",
        limit="coverage_fraction",
    ),
    Number(
        "coverage_cells",
        "coverage cells",
        lambda q: DEFAULT_CELLS,
        lambda q, u: f"{DEFAULT_CELLS}",
        "",
        "Number of equal-area cells the coverage counts.",
        shown=False,
    ),
    Number(
        "rotation_deg",
        "rotation in K",
        lambda q: q.rotation_deg,
        lambda q, u: f"{q.rotation_deg:.2f} deg",
        "the rotation part R of K = R P",
        "Angle of the rotation part R of K = R P: 0 for the symmetric form; any other value turns the "
        "sensor frame and so shifts the heading unless it is a real mounting correction.",
    ),
    Number(
        "condition_number",
        "condition number",
        lambda q: q.condition_number,
        lambda q, u: "not computed" if q.condition_number is None else f"{q.condition_number:.3g}",
        "of the fit's normal equations",
        "Condition number of the fit's normal equations: larger means the samples pin the parameters "
        "down less firmly (shown only when the fit was made on these samples).",
        shown=lambda q: q.condition_number is not None,
    ),
    Number(
        "rejected_fraction",
        "rejected",
        lambda q: q.trust.rejected_fraction,
        lambda q, u: f"{q.trust.rejected_fraction:.1%} of the samples",
        "set aside as disturbed",
        "Share of the samples the fit set aside as disturbed.",
        limit="rejected_fraction",
        needs="fit",
    ),
    Number(
        "uncertainty.offset_std",
        "offset std",
        lambda q: q.trust.uncertainty.offset_std.tolist(),
        _offset_std,
        "",
        "Standard error of the hard-iron offset from the fit's residuals: how well these samples pin it.",
        limit="offset_std_percent",
        graded=lambda q: q.trust.uncertainty.offset_std_percent,
        needs="fit",
    ),
    Number(
        "uncertainty.offset_std_percent",
        "offset std %",
        lambda q: q.trust.uncertainty.offset_std_percent,
        lambda q, u: f"{q.trust.uncertainty.offset_std_percent:.2g} %",
        "",
        "The offset's largest standard error in percent of the field.",
        needs="fit",
        shown=False,
    ),
    Number(
        "uncertainty.method",
        "uncertainty method",
        lambda q: q.trust.uncertainty.method,
        lambda q, u: q.trust.uncertainty.method,
        "",
        "How the uncertainty was estimated.",
        needs="fit",
        shown=False,
    ),
    Number(
        "uncertainty.residual_std",
        "residual std",
        lambda q: q.trust.uncertainty.residual_std,
        lambda q, u: f"{q.trust.uncertainty.residual_std:.3g}",
        "",
        "Spread of the radial residual, relative to the field.",
        needs="fit",
        shown=False,
    ),
    Number(
        "uncertainty.n_samples",
        "uncertainty samples",
        lambda q: q.trust.uncertainty.n_samples,
        lambda q, u: f"{q.trust.uncertainty.n_samples}",
        "",
        "Samples the uncertainty rests on.",
        needs="fit",
        shown=False,
    ),
    Number(
        "uncertainty.inclination_deg",
        "inclination",
        lambda q: q.trust.inclination_deg,
        lambda q, u: f"{q.trust.inclination_deg:.1f} deg",
        "",
        "The site's inclination used for the heading error.",
        needs="trust",
        shown=False,
    ),
    Number(
        "uncertainty.inclination_source",
        "inclination source",
        lambda q: q.trust.inclination_source,
        lambda q, u: f"{q.trust.inclination_source}",
        "",
        "Where the inclination came from.",
        needs="trust",
        shown=False,
    ),
    Number(
        "uncertainty.heading_error_deg",
        "heading error",
        lambda q: q.trust.heading_error_deg,
        _heading_error,
        "from the calibration alone",
        "Heading error the calibration's own uncertainty causes on a level board: 68 % and 95 % of the "
        "calibrations the data allow keep their RMS heading error within these bounds.",
        limit="heading_error_deg",
        needs="trust",
        shown=lambda q: q.trust.uncertainty is not None and _magnetometer(q),  # a heading needs a magnetometer
    ),
    Number(
        "uncertainty.withheld",
        "uncertainty withheld",
        lambda q: q.trust.withheld,
        lambda q, u: f"{q.trust.withheld}",
        "",
        "Why no error estimate is given, when none is.",
        needs="trust",
        shown=False,
    ),
    Number(
        "uncertainty.heading_error_95_deg",
        "heading error 95 %",
        lambda q: q.trust.heading_error_95_deg,
        lambda q, u: f"{q.trust.heading_error_95_deg}",
        "",
        "The 95 % bound of the heading error.",
        needs="trust",
        shown=False,
    ),
    *INTERFERENCE_NUMBERS,
    Number(
        "missing_directions",
        "missing directions",
        lambda q: [m.words for m in q.trust.missing_directions],
        lambda q, u: "; ".join(m.words for m in q.trust.missing_directions) or "none",
        "",
        f"Field directions the recording hardly visited (under {LIMITS['coverage_fraction'].poor:.0%} of the "
        "coverage cells nearest each hold a sample, the coverage's poor limit); the fit extrapolates there.",
        needs="trust",
    ),
)


def number(key: str) -> Number:
    """The number with JSON key ``key``."""
    return next(item for item in NUMBERS if item.key == key)


def document(quality: Any) -> dict[str, Any]:
    """Every number ``quality`` has, as a JSON-ready nested dictionary (keys: the dotted paths).

    Examples
    --------
    >>> from rumbo import Calibration
    >>> from rumbo.assess.quality import assess
    >>> u = np.random.default_rng(0).normal(size=(500, 3))
    >>> sorted(document(assess(Calibration(np.zeros(3), np.eye(3)), u))["sphere_fit"])
    ['centre', 'n_samples', 'radius', 'radius_error_mean', 'radius_error_std']
    """
    out: dict[str, Any] = {}
    for item in NUMBERS:
        if not item.exists(quality):
            continue
        place = out
        *parents, leaf = item.key.split(".")
        for parent in parents:
            place = place.setdefault(parent, {})
        place[leaf] = item.value(quality)
    return out


def text_lines(quality: Any, raw_units: str = "counts") -> list[str]:
    """``label  text   (hint)`` for every number that applies, for the terminal."""
    lines = []
    for item in NUMBERS:
        if not item.applies(quality):
            continue
        hint = f"   ({item.hint})" if item.hint else ""
        lines.append(f"{item.label:<17} {item.text(quality, raw_units)}{hint}")
    return lines


def rows(quality: Any, raw_units: str = "counts") -> list[tuple[str, str, str, str]]:
    """``(label, text, verdict, meaning)`` for every number that applies; verdict ``""`` when ungraded.

    Examples
    --------
    >>> from rumbo import Calibration
    >>> from rumbo.assess.quality import assess
    >>> u = np.random.default_rng(0).normal(size=(2000, 3))
    >>> table = rows(assess(Calibration(np.zeros(3), np.eye(3)), u / np.linalg.norm(u, axis=1)[:, None]))
    >>> [row[:3] for row in table if row[0] == "coverage"]
    [('coverage', '100% of the sphere of directions (100 cells)', 'good')]
    """
    return [
        (item.label, item.text(quality, raw_units), item.verdict(quality), item.meaning)
        for item in NUMBERS
        if item.applies(quality)
    ]


def graded_verdict(quality: Any) -> str:
    """The worst grade of the graded numbers that apply (the warnings' grades come on top)."""
    grades = [VERDICTS.index(item.verdict(quality)) for item in NUMBERS if item.limit and item.applies(quality)]
    return VERDICTS[max(grades, default=0)]
