"""Human-readable text for fits and quality numbers."""

from __future__ import annotations

import numpy as np

from ..model import Calibration
from ..quality import Quality, SphereFit

__all__ = ["format_calibration", "format_sphere", "format_quality"]


def _row(values: np.ndarray, width: int = 11, digits: int = 5) -> str:
    return "  ".join(f"{value:{width}.{digits}g}" for value in values)


def format_calibration(calibration: Calibration) -> str:
    """The parameters, with the model equation."""
    k = calibration.soft_iron_matrix
    lines = [
        f"method            {calibration.method}",
        "model             calibrated = K (raw - b)",
        f"b (hard iron)     {_row(calibration.hard_iron_offset)}   [{calibration.raw_units}]",
        f"K (soft iron)     {_row(k[0])}",
        f"                  {_row(k[1])}",
        f"                  {_row(k[2])}",
        f"field strength    {calibration.field_strength:g} {calibration.units}",
        f"rotation in K     {calibration.rotation_deg:.2f} deg (the rotation part R of K = R P)",
    ]
    return "\n".join(lines)


def format_sphere(sphere: SphereFit) -> str:
    """The seed's sphere-fit numbers (§1.4.3) of normalised calibrated samples."""
    return "\n".join(
        [
            f"samples           {sphere.n_samples}",
            f"sphere centre     {_row(sphere.centre, 10, 3)}   (0 0 0 when the offset is removed)",
            f"sphere radius     {sphere.radius:.4f}   (1 when the scale is right)",
            f"radius error      mean {sphere.radius_error_mean:+.2e}, std {sphere.radius_error_std:.2e}   "
            "(the seed's §1.4.3 numbers)",
        ]
    )


def format_quality(quality: Quality) -> str:
    """The seed's sphere-fit numbers, coverage and the verdict, each with its meaning."""
    lines = [
        format_sphere(quality.sphere),
        f"radial spread     {quality.radial_spread_percent:.2f} % of the field   (noise and what the model could not remove)",
        f"coverage          {quality.coverage_fraction:.0%} of the sphere of directions   (above ~65% is good)",
        f"verdict           {quality.verdict}",
    ]
    lines += [f"warning           {warning}" for warning in quality.warnings]
    return "\n".join(lines)
