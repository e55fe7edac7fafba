"""Human-readable text for calibrations, their quality and the pipeline's other results."""

from __future__ import annotations

from typing import Any

import numpy as np

from ..assess.quality import Quality
from ..assess.reported_numbers import text_lines
from ..model import Calibration

__all__ = ["format_calibration", "format_quality", "format_orientations", "format_alignment"]


def _row(values: np.ndarray, width: int = 11, digits: int = 5) -> str:
    return "  ".join(f"{value:{width}.{digits}g}" for value in values)


def format_calibration(calibration: Calibration) -> str:
    """The parameters, with the model equation."""
    k = calibration.soft_iron_matrix
    magnetometer = calibration.sensor == "magnetometer"
    motors = calibration.interference is not None
    lines = [
        f"method            {calibration.method}",
        "model             calibrated = K (raw - b - d s)" if motors else "model             calibrated = K (raw - b)",
        f"{'b (hard iron)' if magnetometer else 'b (offset)':18s}{_row(calibration.hard_iron_offset)}   "
        f"[{calibration.raw_units}]",
        f"{'K (soft iron)' if magnetometer else 'K (scale, axes)':18s}{_row(k[0])}",
        f"                  {_row(k[1])}",
        f"                  {_row(k[2])}",
        f"{'field strength' if magnetometer else 'gravity':18s}{calibration.field_strength:g} {calibration.units}",
    ]
    if calibration.raw_sensitivity is not None:
        lines.append(f"raw counts        {calibration.raw_sensitivity.label()}")
    if motors:
        per = "A" if calibration.interference_source == "current" else "full throttle"
        lines.insert(
            3,
            f"d (motors)        {_row(calibration.interference)}   [{calibration.raw_units} per {per}], "
            f"s = {calibration.interference_source}",
        )
    return "\n".join(lines)


def format_quality(quality: Quality, raw_units: str = "counts") -> str:
    """Every number that applies (:data:`rumbo.assess.reported_numbers.NUMBERS`), what ``--method auto``
    chose, the verdict and the warnings."""
    lines = []
    trust = quality.trust
    if trust is not None and trust.method_choice is not None:
        lines.append(f"method auto       chose {trust.method_choice.label}: {trust.method_choice.reason}")
    lines += text_lines(quality, raw_units)
    lines.append(f"verdict           {quality.verdict}")
    lines += [f"warning           {warning}" for warning in quality.warnings]
    return "\n".join(lines)


def format_orientations(summary: dict[str, Any], units: str) -> str:
    """The seed's field-error numbers, the heading offset and, for a log's own attitude, how far
    it can be trusted, for the terminal."""
    error = summary["field_error"]
    attitude = summary.get("attitude") or {"logged": False}
    outliers = (
        f", {summary['downweighted_rows']} rows down-weighted as outliers" if summary["downweighted_rows"] else ""
    )
    if attitude["logged"]:
        whose = "a reference" if attitude["reference"] else "the vehicle's estimate"
        first = f"attitude          {attitude['source']} ({whose}), {attitude['rows']} samples{outliers}"
    else:
        first = f"poses             {summary['n_poses']} distinct{outliers}"
    lines = [
        first,
        f"field error       mean {error['mean']:+.2e} {units}, std {error['std']:.3g} {units}   (the seed's numbers)",
        f"angle error       {error['angle_rms_deg']:.2f} deg RMS, {error['angle_max_deg']:.2f} deg max "
        "(calibrated vs expected field)",
    ]
    if summary["heading_offset_deg"] is not None:
        lines.append(
            f"heading offset    {summary['heading_offset_deg']:+.2f} ± {summary['heading_offset_std_deg']:.2f} deg "
            "(true yaw = stated yaw + offset)"
        )
    if attitude["logged"]:
        lines += _logged_attitude_lines(attitude)
    return "\n".join(lines)


def _logged_attitude_lines(attitude: dict[str, Any]) -> list[str]:
    """Where a log's attitudes came from and how far its residuals say they can be trusted."""
    lag = "lag assumed none"
    if attitude["lag_estimate_s"] is not None:
        lag += f"; the residuals show {1000 * attitude['lag_estimate_s']:+.0f} ± {1000 * attitude['lag_std_s']:.0f} ms"
    lines = [
        f"attitude trust    {attitude['residual_angle_rms_deg']:.2f} deg RMS, {attitude['residual_angle_p95_deg']:.2f} "
        f"deg at the 95th percentile (calibrated field vs the field the attitude predicts; {lag})",
    ]
    weights = attitude.get("weights")
    if weights and (weights["halved_by_turning"] or weights["halved_by_acceleration"] or weights["left_out_unhealthy"]):
        lines.append(
            f"down-weighted     {weights['halved_by_turning']} samples turning fast, "
            f"{weights['halved_by_acceleration']} accelerating (weight halved or less); "
            f"{weights['left_out_unhealthy']} left out, the estimator unhealthy"
        )
    return lines


def format_alignment(alignment: dict[str, Any]) -> str:
    """The rotation found, its uncertainty and (for gravity) the dip."""
    axis = ", ".join(f"{value:+.3f}" for value in alignment["axis"])
    lines = [
        f"alignment         {alignment['method']}: rotated {alignment['angle_deg']:.2f} deg about ({axis}), "
        f"± {alignment['worst_uncertainty_deg']:.2g} deg on its weakest axis",
    ]
    if alignment["method"] == "gravity":
        source = "held at the site's inclination" if alignment["dip_source"] == "given" else "fitted"
        rate = (
            f"turning slower than {alignment['rate_limit_dps']:g} deg/s"
            if alignment["rate_limit_dps"]
            else "turn rate not checked (no time column, or --max-rate-dps 0)"
        )
        lines += [
            f"dip               {alignment['dip_deg']:+.2f} deg, spread {alignment['dip_std_deg']:.2f} deg over "
            f"{alignment['n_used']} of {alignment['n_samples']} samples (quasi-static; {source})",
            f"tilt spread       {alignment['tilt_spread_deg']:.1f} deg RMS of the static down directions",
            f"quasi-static      |a| within 5% of g, {rate}",
        ]
    else:
        lines.append(
            f"poses fit         {alignment['n_used']} rows, {alignment['residual_rms_deg']:.2f} deg RMS direction residual, "
            f"scale {alignment['scale']:.5g}"
        )
    return "\n".join(lines)
