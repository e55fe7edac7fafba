"""What a fit knows about the motors' field, and whether the log can tell it from the offset.

An :class:`InterferenceEstimate` holds the fitted field per unit of source ``d``, its
covariance, how strongly it is tied to the hard-iron offset and how far the source
varied; :func:`require_identifiable` refuses an estimate the log cannot support. The
joint fit (:class:`rumbo.fit.interference.InterferenceCalibrator`) and known orientations
with a source column (:func:`orientation_estimate`) both produce one.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np

from .._validate import as_vectors
from ..errors import DegenerateDataError
from ..model import Calibration
from .base import MIN_SAMPLES

__all__ = [
    "InterferenceEstimate",
    "MAX_STD_PERCENT",
    "require_identifiable",
    "canonical_correlation",
    "orientation_estimate",
]

_WORDS = {"current": "battery current", "throttle": "throttle"}
_UNITS = {"current": "A", "throttle": ""}

#: Largest standard error of the interference at the log's largest source, in percent of
#: the field, for which the estimate is returned: the poor limit of the offset's own
#: standard error (``rumbo.assess.grading.LIMITS["offset_std_percent"]``), the same kind of number.
MAX_STD_PERCENT = 3.0


def canonical_correlation(covariance: np.ndarray) -> float:
    """The largest correlation between a linear combination of the first three and one of
    the last three parameters of a 6×6 ``covariance`` (1: one is a copy of the other).

    Examples
    --------
    >>> canonical_correlation(np.eye(6))
    0.0
    >>> coupled = np.eye(6)
    >>> coupled[0, 5] = coupled[5, 0] = 0.9  # b_x and d_z
    >>> round(canonical_correlation(coupled), 6)
    0.9
    """

    def inverse_root(block: np.ndarray) -> np.ndarray:
        values, vectors = np.linalg.eigh(block)
        values = np.maximum(values, 1e-300 * max(values.max(), 1e-300))
        return (vectors / np.sqrt(values)) @ vectors.T

    cross = inverse_root(covariance[:3, :3]) @ covariance[:3, 3:] @ inverse_root(covariance[3:, 3:])
    return float(min(np.linalg.svd(cross, compute_uv=False)[0], 1.0))


@dataclasses.dataclass(frozen=True, eq=False)
class InterferenceEstimate:
    """What a joint fit says about the motors' field ``d`` and how well it knows it.

    Attributes
    ----------
    source : {"current", "throttle"}
        What ``d`` is per unit of.
    interference : ndarray, shape (3,)
        ``d``, raw units per unit of source.
    covariance : ndarray, shape (3, 3)
        Its covariance (raw units² per unit²).
    offset_correlation : float
        Largest correlation between ``d`` and the offset ``b`` at zero source (near 1
        when the log never comes near zero source, so ``b`` is extrapolated along ``d``).
    condition_number : float
        Of the joint information matrix ``JᵀJ`` with unit columns.
    to_field : ndarray, shape (3, 3)
        Maps a raw vector to the field's units normalised to the field (the fit's ``K / F``),
        so ``to_field @ d * s`` is the interference at ``s`` as a fraction of the field.
    source_peak : float
        The log's largest ``|s|``.
    source_min, source_max, source_std : float
        The source's range and standard deviation over the fitted samples.
    n_samples : int
        Samples fitted.
    """

    source: str
    interference: np.ndarray
    covariance: np.ndarray
    offset_correlation: float
    condition_number: float
    to_field: np.ndarray
    source_peak: float
    source_min: float
    source_max: float
    source_std: float
    n_samples: int

    @property
    def std(self) -> np.ndarray:
        """Standard error of each component of ``d`` (raw units per unit of source)."""
        return np.sqrt(np.maximum(np.diag(self.covariance), 0.0))

    @property
    def std_percent(self) -> float:
        """Largest standard error of the interference at :attr:`source_peak`, in percent of
        the field (the longest semi-axis of its error ellipsoid)."""
        spread = self.to_field @ self.covariance @ self.to_field.T
        if not np.all(np.isfinite(spread)):
            return float("inf")
        return float(100.0 * self.source_peak * np.sqrt(max(np.linalg.eigvalsh(spread)[-1], 0.0)))


def require_identifiable(estimate: InterferenceEstimate) -> None:
    """Refuse an estimate the log cannot support: a source that never varies, or an
    interference whose standard error at the log's largest source exceeds
    :data:`MAX_STD_PERCENT` of the field."""
    name, unit = estimate.source, _UNITS[estimate.source]
    words = _WORDS[name]
    span = f"{estimate.source_min:.4g}–{estimate.source_max:.4g}{' ' + unit if unit else ''}"
    advice = (
        f"log a flight where the {words} changes (idle on the ground, spin-up, hover, climbs), or fit without "
        "--compensate"
    )
    if not estimate.source_std > 0:
        raise DegenerateDataError(
            f"the {words} never varies in this log ({span}): the motors' field cannot be told from the hard-iron "
            f"offset, which absorbs it; {advice}"
        )
    if not estimate.std_percent <= MAX_STD_PERCENT:
        raise DegenerateDataError(
            f"the {words} varies too little ({span}, standard deviation {estimate.source_std:.3g}"
            f"{' ' + unit if unit else ''}) to separate the motors' field from the hard-iron offset: at the "
            f"largest {words} it is known only to ±{_percent(estimate.std_percent)} of the field (the correlation of "
            f"the two is {estimate.offset_correlation:.3f}); {advice}"
        )


def _percent(value: float) -> str:
    """``"4.2%"``, ``"110%"``, ``"∞%"``."""
    if not np.isfinite(value):
        return "∞%"
    return f"{value:.2g}%" if value < 10 else f"{value:.0f}%"


def orientation_estimate(
    samples: Any, source: np.ndarray, name: str, calibration: Calibration, residuals: np.ndarray, weights: np.ndarray
) -> InterferenceEstimate:
    """The estimate of a known-orientations fit with a source column (linear least
    squares ``[K | c | e] [m; 1; s] = h``, ``d = -K⁻¹ e``): the covariance of ``e`` is
    ``σ² G`` per output axis (``G`` the design's inverse normal matrix), mapped to raw units
    through ``K⁻¹`` (``K``'s own uncertainty is left out: it is second order)."""
    x = as_vectors(samples, "samples", min_samples=MIN_SAMPLES)
    design = np.column_stack([x, np.ones(len(x)), source]) * np.sqrt(weights)[:, None]
    inverse_normal = np.linalg.pinv(design.T @ design)
    dof = max(len(x) - design.shape[1], 1)
    variance = np.einsum("ij,ij->j", residuals * weights[:, None], residuals) / dof
    calibrated_covariance = np.diag(variance) * inverse_normal[4, 4]
    to_raw = np.linalg.inv(calibration.soft_iron_matrix)
    offset_correlation = abs(inverse_normal[3, 4]) / np.sqrt(inverse_normal[3, 3] * inverse_normal[4, 4])
    columns = design / np.maximum(np.linalg.norm(design, axis=0), 1e-300)
    return InterferenceEstimate(
        source=name,
        interference=calibration.interference,
        covariance=to_raw @ calibrated_covariance @ to_raw.T,
        offset_correlation=float(offset_correlation),
        condition_number=float(np.linalg.cond(columns.T @ columns)),
        to_field=calibration.soft_iron_matrix / calibration.field_strength,
        source_peak=float(np.abs(source).max()),
        source_min=float(source.min()),
        source_max=float(source.max()),
        source_std=float(source.std()),
        n_samples=int(len(x)),
    )
