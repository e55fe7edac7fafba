"""The report's sections, each a piece of HTML. Section ids are listed in :data:`SECTIONS`."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from ..assess.quality import Quality
from ..assess.reference import ReferenceAnalysis
from ..assess.reported_numbers import rows as number_rows
from ..conventions import wrap180
from ..errors import RumboError
from ..export import EXPORTERS
from ..model import INTERFERENCE_MODEL_EQUATION, MODEL_EQUATION, Calibration
from ..pipeline.inspect import LogInspection
from ..pipeline.orient import MotionComparison
from . import html
from .figures import ReportFigure

__all__ = [
    "SECTIONS",
    "log_section",
    "verdict_section",
    "parameters_section",
    "quality_section",
    "plots_section",
    "reference_section",
    "motion_section",
    "exports_section",
    "command_section",
    "what_to_do",
]

#: ``(id, heading)`` of every section, in page order.
SECTIONS = (
    ("log", "What was read"),
    ("verdict", "Verdict"),
    ("parameters", "Parameters"),
    ("quality", "Quality numbers"),
    ("plots", "Plots"),
    ("reference", "Against the reference orientations"),
    ("motion", "Heading in motion"),
    ("exports", "Exports for autopilots and firmware"),
    ("command", "Command"),
)
_HEADINGS = dict(SECTIONS)


def what_to_do(quality: Quality) -> list[str]:
    """The library's warnings (each says what to do), or that there is nothing to do."""
    advice = [warning[0].upper() + warning[1:] for warning in quality.warnings]
    if not advice:
        advice.append("Nothing to do: this calibration fits its samples well; use it.")
    return advice


def log_section(inspection: LogInspection) -> str:
    """How the log was read and what it holds, as ``rumbo inspect`` shows it."""
    body = [
        html.paragraph(
            "How rumbo read the log and what its samples hold; in brackets, the option that changes a decision "
            "(rumbo inspect prints the same)."
        ),
        html.table(("", "read"), inspection.rows()),
    ]
    return html.section("log", _HEADINGS["log"], body)


def verdict_section(quality: Quality, source: str) -> str:
    body = [
        html.paragraph(
            f"Verdict on {html.escape(source or 'the samples')}: {html.verdict_badge(quality.verdict)}", raw=True
        ),
        html.paragraph("What to do:"),
        html.items(what_to_do(quality)),
    ]
    return html.section("verdict", _HEADINGS["verdict"], body)


def _numbers(values: Sequence[float]) -> str:
    return "  ".join(f"{value:+.6g}" for value in values)


def parameters_section(calibration: Calibration) -> str:
    k = calibration.soft_iron_matrix
    motors = calibration.interference is not None
    rows = [
        ("model", INTERFERENCE_MODEL_EQUATION if motors else MODEL_EQUATION),
        ("method", calibration.method or "(not recorded)"),
        (f"hard_iron_offset b [{calibration.raw_units}]", _numbers(calibration.hard_iron_offset)),
        ("soft_iron_matrix K, row 1", _numbers(k[0])),
        ("soft_iron_matrix K, row 2", _numbers(k[1])),
        ("soft_iron_matrix K, row 3", _numbers(k[2])),
        ("field_strength", f"{calibration.field_strength:g} {calibration.units}"),
        ("rotation in K (K = R P)", f"{calibration.rotation_deg:.3f}°"),
        ("mirrors the frame (det K < 0)", "yes — refit" if calibration.is_reflection else "no"),
    ]
    if motors:
        per = "A" if calibration.interference_source == "current" else "full throttle"
        rows.insert(3, (f"interference d [{calibration.raw_units} per {per}]", _numbers(calibration.interference)))
    body = [
        html.paragraph(
            "Calibrated field = K (raw − b): b is removed first (hard iron), then K rescales and straightens "
            "the axes (soft iron). The calibration as JSON:"
        ),
        html.table(("parameter", "value"), rows, numeric=(1,)),
        html.pre(calibration.to_json(), "calibration-json"),
    ]
    return html.section("parameters", _HEADINGS["parameters"], body)


def _quality_table(quality: Quality, raw_units: str = "counts") -> str:
    rows = [
        (label, value, html.verdict_badge(verdict), meaning)
        for label, value, verdict, meaning in number_rows(quality, raw_units)
    ]
    return html.table(("number", "value", "verdict", "what it means"), rows, numeric=(1,), raw=(2,))


def _findings_table(quality: Quality) -> list[str]:
    """The disturbances and defects the trust checks found."""
    if quality.trust is None or not quality.trust.findings:
        return []
    rows = [(finding.kind, finding.severity, finding.message) for finding in quality.trust.findings]
    return [
        html.paragraph("What a bad log can hide (rumbo.assess.diagnostics): disturbances and defects found."),
        html.table(("finding", "severity", "what it means"), rows),
    ]


def quality_section(quality: Quality, raw_units: str = "counts") -> str:
    body = [
        html.paragraph(
            "Every number rumbo computes about this calibration on these samples. Graded numbers use the "
            f"limits of rumbo.assess.grading; the overall verdict is the worst of them and of the warnings: "
            f"{quality.verdict}."
        ),
        _quality_table(quality, raw_units),
        *_findings_table(quality),
    ]
    return html.section("quality", _HEADINGS["quality"], body)


def plots_section(figures: Sequence[ReportFigure]) -> str:
    body = [html.figure(item.png, item.name, item.caption) for item in figures]
    return html.section("plots", _HEADINGS["plots"], body or [html.paragraph("No plots.")])


def reference_section(
    reference: ReferenceAnalysis | None, figures: Sequence[ReportFigure], *, fitted: bool = False
) -> str:
    """The calibration against a recording of known attitudes; ``fitted``: that recording is
    the log the calibration was fitted on (then no independent check, and said so)."""
    if reference is None:
        body = [
            html.paragraph(
                "No reference recording was given. Pass --reference REF.csv, a recording with the true attitude "
                "in yaw_deg, pitch_deg, roll_deg columns (for example the seed's table positions), to see this "
                "calibration on data it was not fitted on, its heading error and its field error per pose."
            )
        ]
        return html.section("reference", _HEADINGS["reference"], body)
    body = [
        html.paragraph(
            f"Reference recording: {reference.source or '(unnamed)'}, "
            + (
                "the log the calibration was fitted on: these numbers show how well it fits its own samples, not "
                "how it does on data it has not seen (give a recording made apart from the fit)."
                if fitted
                else "which the calibration was not fitted on."
            )
        ),
        html.paragraph(
            f"Field direction estimated from it (NED): inclination {reference.field_inclination_deg:+.2f}°, "
            f"declination {reference.field_declination_deg:+.2f}°."
        ),
        html.paragraph(
            "The calibration's numbers on the reference recording (its coverage says how many directions the "
            "reference checks, not how good the calibration is):"
        ),
        _quality_table(reference.quality),
    ]
    if reference.measured_heading_deg is not None:
        error = wrap180(np.asarray(reference.measured_heading_deg) - np.asarray(reference.reference_heading_deg))
        valid = error[np.isfinite(error)]
        if valid.size:
            spread = float(valid.std(ddof=1)) if valid.size > 1 else 0.0
            body.append(
                html.paragraph(
                    f"Heading error over {valid.size} samples: mean {valid.mean():+.2f}°, standard deviation "
                    f"{spread:.2f}°, largest {np.abs(valid).max():.2f}° ({reference.heading_note})."
                )
            )
    else:
        body.append(html.paragraph(f"No heading comparison: {reference.heading_note}."))
    if reference.pose_labels is not None:
        rows = [
            (label, f"{direction:.2f}", f"{magnitude:+.2f}")
            for label, direction, magnitude in zip(
                reference.pose_labels, reference.pose_direction_error_deg, reference.pose_magnitude_error_percent
            )
        ]
        body.append(html.table(("pose", "direction error [deg]", "magnitude error [%]"), rows, numeric=(1, 2)))
    body += [html.figure(item.png, item.name, item.caption) for item in figures]
    return html.section("reference", _HEADINGS["reference"], body)


def motion_section(motion: MotionComparison | None, figures: Sequence[ReportFigure]) -> str:
    """The orientation errors of the fused and the per-sample heading against the log's reference orientation."""
    if motion is None:
        body = [
            html.paragraph(
                "No orientation in motion was compared. For a log with a gyroscope and a reference orientation "
                "(a BROAD recording's optical reference, or reference_qw..qz columns), pass --reference-orientation "
                "to see the heading a moving vehicle gets from this calibration: a fusion filter's and the "
                "per-sample one, on the raw and the calibrated field."
            )
        ]
        return html.section("motion", _HEADINGS["motion"], body)
    rows = [
        (
            name,
            field,
            str(errors.n),
            f"{errors.heading_rms_deg:.2f}",
            f"{errors.heading_max_deg:.2f}",
            f"{errors.heading_offset_deg:+.2f}",
            f"{errors.inclination_rms_deg:.2f}",
        )
        for name, fields in motion.errors.items()
        for field, errors in fields.items()
    ]
    body = [
        html.paragraph(
            f"Orientation of every sample by {motion.method} (gyroscope, accelerometer and magnetometer fused) and by "
            "none (each sample's accelerometer and magnetometer alone, right only at rest), against the log's "
            "reference orientation, as BROAD reports it: the error quaternion q_est ⊗ q_ref⁻¹ in the world frame "
            "gives the heading error 2·atan|z/w| and the inclination error 2·acos√(w² + z²). The constant heading "
            "offset between the reference's frame and magnetic north is removed from each row first."
        ),
        html.table(
            ("filter", "field", "n", "heading RMS [deg]", "heading max [deg]", "offset [deg]", "inclination RMS [deg]"),
            rows,
            numeric=(2, 3, 4, 5, 6),
        ),
    ]
    body += [html.figure(item.png, item.name, item.caption) for item in figures]
    return html.section("motion", _HEADINGS["motion"], body)


def exports_section(calibration: Calibration) -> str:
    body = [
        html.paragraph("The calibration in the formats of common autopilots and firmware (rumbo export --format NAME).")
    ]
    for name in sorted(EXPORTERS):
        body.append(f'<h3 id="export-{html.escape(name)}">{html.escape(name)}</h3>')
        try:
            body.append(html.pre(str(EXPORTERS[name](calibration))))
        except RumboError as exc:
            body.append(html.paragraph(f"Not exported: {exc}"))
    return html.section("exports", _HEADINGS["exports"], body)


def command_section(command: str, version: str) -> str:
    body = [
        html.paragraph(f"Produced by rumbo {version} with:"),
        html.pre(command or "(called from Python)", "command-line"),
    ]
    return html.section("command", _HEADINGS["command"], body)
