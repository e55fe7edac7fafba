"""How good is a calibration? The seed's sphere-fit numbers and more.

For calibrated samples normalised to unit field strength:

- **sphere fit** (the seed's §1.4.3): centre, radius, mean and standard deviation of the
  radius error ``|c - centre| - radius``; a perfect calibration gives centre 0, radius 1;
- **radial spread**: standard deviation of ``|c|`` in percent of the field — noise plus
  what the model could not remove (disturbances, a wrong model);
- **coverage**: fraction of equal-area cells of the sphere of directions that hold
  samples; below about half, a full ellipsoid is guesswork in the missing directions.
  The samples in each cell (``Quality.coverage_counts``) are kept: the coverage maps of
  the report and the live page, and the missing directions, read them rather than
  counting again on other samples.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np

from .._validate import as_vectors
from ..model import Calibration
from .coverage import DEFAULT_CELLS, SphereCells, occupied_fraction
from .grading import grade, verdict_of

__all__ = ["SphereFit", "Quality", "fit_sphere", "assess", "with_numbers_of"]


@dataclasses.dataclass(frozen=True, eq=False)
class SphereFit:
    """Least-squares sphere through a set of points."""

    centre: np.ndarray
    radius: float
    radius_error_mean: float
    radius_error_std: float
    n_samples: int

    def to_dict(self) -> dict[str, Any]:
        return {
            "centre": self.centre.tolist(),
            "radius": self.radius,
            "radius_error_mean": self.radius_error_mean,
            "radius_error_std": self.radius_error_std,
            "n_samples": self.n_samples,
        }


def fit_sphere(points: Any) -> SphereFit:
    """Fit a sphere by linear least squares and report the seed's radius statistics.

    Examples
    --------
    >>> rng = np.random.default_rng(0)
    >>> u = rng.normal(size=(1000, 3))
    >>> p = 2.0 * u / np.linalg.norm(u, axis=1, keepdims=True) + [1.0, 0.0, 0.0]
    >>> fit = fit_sphere(p)
    >>> np.round(fit.centre, 6) + 0.0, round(fit.radius, 6)
    (array([1., 0., 0.]), 2.0)
    """
    x = as_vectors(points, "points", min_samples=4)
    # |x|² = 2 c·x + (r² − |c|²) is linear in (c, r² − |c|²); centred on the mean for conditioning.
    mean = x.mean(axis=0)
    y = x - mean
    design = np.column_stack([2.0 * y, np.ones(len(y))])
    solution, *_ = np.linalg.lstsq(design, np.einsum("ij,ij->i", y, y), rcond=None)
    centre = solution[:3] + mean
    radius = float(np.sqrt(max(solution[3] + solution[:3] @ solution[:3], 0.0)))
    errors = np.linalg.norm(x - centre, axis=1) - radius
    return SphereFit(
        centre=centre,
        radius=radius,
        radius_error_mean=float(errors.mean()),
        radius_error_std=float(errors.std(ddof=1)) if len(errors) > 1 else 0.0,
        n_samples=int(len(x)),
    )


@dataclasses.dataclass(frozen=True, eq=False)
class Quality:
    """Quality numbers of a calibration on a set of raw samples, with a verdict."""

    n_samples: int
    sphere: SphereFit
    radial_spread_percent: float
    radial_rms_error_percent: float
    coverage_fraction: float
    rotation_deg: float
    condition_number: float | None
    verdict: str
    warnings: tuple[str, ...]
    #: Robustness, disturbance, uncertainty and coverage findings (a
    #: :class:`rumbo.assess.trust.TrustReport`, set by :func:`rumbo.assess.trust.assess_fit`).
    trust: Any = None
    #: The sensor calibrated (:func:`rumbo.assess.wording.in_words_of` sets an accelerometer's).
    sensor: str = "magnetometer"
    #: The motors' field, for a calibration with an interference term (a
    #: :class:`rumbo.assess.interference.InterferenceReport`, set by ``with_interference``).
    interference: Any = None
    #: Samples in each of the :data:`~rumbo.assess.coverage.DEFAULT_CELLS` coverage cells (the
    #: samples judged, calibrated): what ``coverage_fraction`` counts and every coverage map shows.
    coverage_counts: np.ndarray | None = None

    def to_dict(self) -> dict[str, Any]:
        """Every number (:data:`rumbo.assess.reported_numbers.NUMBERS`), the verdict and warnings, and
        the trust report's findings."""
        from .reported_numbers import document  # the table reads Quality; imported here to keep one direction

        out = document(self)
        out["verdict"] = self.verdict
        out["warnings"] = list(self.warnings)
        if self.trust is not None:
            out.update(self.trust.to_dict())
        return out


def assess(
    calibration: Calibration,
    raw: Any,
    *,
    condition_number: float | None = None,
    coverage_needed: bool = True,
    coverage_of: Any = None,
    fitted: str | None = None,
    chosen: bool = False,
) -> Quality:
    """Evaluate ``calibration`` on raw samples and say whether it can be trusted.

    The verdict is ``"good"``, ``"marginal"`` or ``"poor"``; each warning says what is
    wrong and what to do. ``coverage_needed=False`` leaves the coverage out of the verdict
    (known orientations fix K in the directions they visit whatever the coverage).
    ``coverage_of``, the raw samples of the whole log when ``raw`` thins it, is what the
    coverage counts (a thinned copy misses cells the log visited briefly).
    ``fitted``: the model the calibration was fitted with on these very samples (None: a
    calibration made earlier, judged on a new log), and ``chosen`` whether ``--method auto``
    chose it, so that the advice never proposes what was done already.
    """
    calibrated = calibration.apply(raw) / calibration.field_strength
    sphere = fit_sphere(calibrated)
    radius = np.linalg.norm(calibrated, axis=1)
    spread = float(100.0 * radius.std() / radius.mean())
    rms = float(100.0 * np.sqrt(np.mean((radius - 1.0) ** 2)))
    counted = calibrated if coverage_of is None else calibration.apply(coverage_of) / calibration.field_strength
    counts = SphereCells(DEFAULT_CELLS).occupancy(counted)
    counts.flags.writeable = False
    coverage = occupied_fraction(counts)
    offset = float(np.linalg.norm(sphere.centre))
    grades: list[int] = []
    warnings: list[str] = []
    grades.append(grade("coverage_fraction", coverage) if coverage_needed else 0)
    if grades[-1]:
        simplest = chosen or fitted in ("identity", "sphere")
        warnings.append(
            f"the samples cover only {coverage:.0%} of the sphere of directions: rotate the sensor through "
            "more orientations (nose up and down, each side down, upside down) "
            + (
                "before trusting any fit of them"
                if simplest
                else "before trusting a full ellipsoid; with this data a sphere fit (--method sphere) is safer"
            )
        )
    grades.append(grade("radial_spread_percent", spread))
    if grades[-1]:
        warnings.append(
            f"the calibrated field magnitude varies by {spread:.1f}% (standard deviation): look for iron, "
            "magnets or current-carrying wires near the sensor during the recording, or a noisy sensor"
        )
    grades.append(grade("centre_offset", offset))
    if grades[-1]:
        warnings.append(
            f"the calibrated samples are centred {offset:.3f} field units off the origin: {_off_centre(fitted, chosen)}"
        )
    if calibration.is_reflection:
        grades.append(2)
        warnings.append("the soft-iron matrix mirrors the sensor frame (negative determinant); refit")
    return Quality(
        n_samples=int(calibrated.shape[0]),
        sphere=sphere,
        radial_spread_percent=spread,
        radial_rms_error_percent=rms,
        coverage_fraction=coverage,
        rotation_deg=calibration.rotation_deg,
        coverage_counts=counts,
        condition_number=condition_number,
        verdict=verdict_of(grades),
        warnings=tuple(warnings),
    )


def _off_centre(fitted: str | None, chosen: bool) -> str:
    """What a calibration whose samples are off-centre should be told: refit (a calibration made
    earlier), fit an offset (the identity has none), or record more (a fit that cannot centre
    its own samples)."""
    if fitted is None:
        return "this calibration does not fit these samples; refit on them"
    if fitted == "identity":
        if chosen:
            return (
                "the sensor has a hard-iron offset that no calibration (the identity, which --method auto kept "
                "because no fitted model was trustworthy on these samples) removes; record a fuller sweep so that "
                "one can be fitted"
            )
        return "the sensor has a hard-iron offset that no calibration (the identity) removes; fit one (--method auto)"
    return (
        f"the {fitted} fit does not centre its own samples (disturbances, or too few directions to fix the "
        "offset); record a fuller sweep away from metal"
    )


def with_numbers_of(quality: Quality, final: Quality) -> Quality:
    """``quality`` (with its verdict, warnings and trust findings) carrying the sphere-fit
    numbers of ``final``: for a calibration that was rotated after its fit (an alignment),
    whose samples, coverage and disturbances are those of the fit."""
    return dataclasses.replace(
        quality,
        sphere=final.sphere,
        radial_spread_percent=final.radial_spread_percent,
        radial_rms_error_percent=final.radial_rms_error_percent,
        rotation_deg=final.rotation_deg,
    )
