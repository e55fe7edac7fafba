"""A 2-D compass's deviation card: the classic compass swing.

A compass held level reads the heading ``h`` (the compass heading) of the horizontal
field it measures; the vehicle's own iron and the sensor's errors make that differ from the
magnetic heading by the **deviation** ``d`` (magnetic = compass + deviation, east
positive). Sailors fit the swing with five coefficients,

    d ≈ A + B sin h + C cos h + D sin 2h + E cos 2h,

the small-deviation form of Archibald Smith's exact equation (Admiralty Manual of
Navigation; Bowditch, *The American Practical Navigator*, ch. 6),

    sin d = 𝔄 cos d + 𝔅 sin h + ℭ cos h + 𝔇 sin(2h + d) + 𝔈 cos(2h + d),

which holds exactly for any linear distortion of the horizontal field, ``m = P f + q``
(2×2 soft iron, hard iron): with ``λ = (P11 + P22)/2`` and the horizontal field ``H``,
``𝔄 = (P21 − P12)/2λ``, ``𝔅 = q_x/λH``, ``ℭ = q_y/λH``, ``𝔇 = (P11 − P22)/2λ``,
``𝔈 = (P21 + P12)/2λ`` (body x forward, y right). It is linear in the five coefficients,
so one least-squares solve fits it; rumbo fits the exact equation, so the card stays right
when the deviation is tens of degrees, and reports 𝔄..𝔈 in degrees (× 180/π) as the classic
A..E. Given ``h`` the deviation is closed-form: ``α sin d − β cos d = γ`` with
``α = 1 − 𝔇 cos 2h + 𝔈 sin 2h``, ``β = 𝔄 + 𝔇 sin 2h + 𝔈 cos 2h``, ``γ = 𝔅 sin h + ℭ cos h``;
of its two roots the one whose field points along the compass counts (Smith's denominator
``cos d + 𝔄 sin d + 𝔅 cos h − ℭ sin h + 𝔇 cos(2h + d) − 𝔈 sin(2h + d)`` positive), and a
heading with none is one the compass never shows (hard iron stronger than the horizontal field).

The fit weighs each equation by ``1/R²`` (``R = |(α, β)|``, the equation's slope in ``d``), so
it minimises the deviations' own residuals, with Huber weights against outlying references;
the card's standard deviation at each heading comes from a jackknife over time blocks.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np

from .._validate import as_vector
from ..conventions import wrap180
from ..errors import DegenerateDataError, InputError

__all__ = ["DeviationCard", "DeviationFit", "fit_deviation", "CARD_STEP_DEG", "COEFFICIENT_NAMES", "CARD_KIND"]

#: The card's table: a deviation every 15° of compass heading.
CARD_STEP_DEG = 15.0
#: Smith's coefficients, in the order of the equation.
COEFFICIENT_NAMES = ("A", "B", "C", "D", "E")
#: The ``kind`` of a deviation card's JSON document.
CARD_KIND = "deviation_card"
#: The fewest samples a card is fitted to (five coefficients, and a jackknife over blocks).
MIN_CARD_SAMPLES = 20
_BLOCKS = 10
_HUBER_K = 1.345
_PASSES = 10


@dataclasses.dataclass(frozen=True)
class DeviationCard:
    """A compass's deviation at every heading, from Smith's exact coefficients.

    Attributes
    ----------
    coefficients : tuple of 5 floats
        𝔄, 𝔅, ℭ, 𝔇, 𝔈 (dimensionless: the classic A..E in radians, for small deviations).
    compass : str
        Which compass heading the card corrects.

    Examples
    --------
    A compass whose hard iron gives 3° of easterly deviation heading east (B):

    >>> card = DeviationCard((0.0, np.sin(np.radians(3.0)), 0.0, 0.0, 0.0))
    >>> np.round(card.deviation_deg([0.0, 90.0, 180.0, 270.0]), 6) + 0.0
    array([ 0.,  3.,  0., -3.])
    >>> card.coefficients_deg["B"]
    3.0
    """

    coefficients: tuple[float, float, float, float, float]
    compass: str = "level heading of the raw magnetometer, atan2(-my, mx) (body FRD)"

    @property
    def coefficients_deg(self) -> dict[str, float]:
        """The classic A..E in degrees: the exact coefficients as radians (the small-deviation
        form ``d ≈ 𝔄 + 𝔅 sin h + ...``), rounded to 0.001°."""
        return {name: round(float(np.degrees(value)), 3) for name, value in zip(COEFFICIENT_NAMES, self.coefficients)}

    def deviation_deg(self, compass_heading_deg: Any) -> np.ndarray:
        """The deviation (degrees, east positive) to add to each compass heading; NaN where
        the card has no solution (a compass heading this compass never shows)."""
        a, b, c, d, e = self.coefficients
        h = np.radians(np.asarray(compass_heading_deg, dtype=float))
        alpha = 1.0 - d * np.cos(2 * h) + e * np.sin(2 * h)
        beta = a + d * np.sin(2 * h) + e * np.cos(2 * h)
        gamma = b * np.sin(h) + c * np.cos(h)
        radius = np.hypot(alpha, beta)
        with np.errstate(invalid="ignore", divide="ignore"):
            ratio = gamma / radius
        angle = np.arcsin(np.where(np.abs(ratio) <= 1.0, ratio, np.nan))
        phase = np.arctan2(beta, alpha)
        # The equation says the measured field is parallel to the compass's direction, or opposite to
        # it: a solution counts where it points along (Smith's denominator is positive).
        candidates = np.stack([phase + angle, phase + np.pi - angle])
        along = (
            np.cos(candidates)
            + d * np.cos(2 * h + candidates)
            - e * np.sin(2 * h + candidates)
            + a * np.sin(candidates)
            + b * np.cos(h)
            - c * np.sin(h)
        )
        wrapped = np.degrees(np.arctan2(np.sin(candidates), np.cos(candidates)))
        ranked = np.where(along > 0, np.abs(wrapped), np.inf)
        best = np.take_along_axis(wrapped, np.argmin(ranked, axis=0)[None], axis=0)[0]
        return np.where(np.isfinite(ranked.min(axis=0)), best, np.nan)

    def magnetic_heading_deg(self, compass_heading_deg: Any) -> np.ndarray:
        """Compass heading + deviation, in ``[0, 360)``."""
        return np.mod(np.asarray(compass_heading_deg, dtype=float) + self.deviation_deg(compass_heading_deg), 360.0)

    def table(self, step_deg: float = CARD_STEP_DEG) -> list[dict[str, float]]:
        """The card: compass heading, deviation and magnetic heading every ``step_deg``."""
        headings = np.arange(0.0, 360.0, step_deg)
        deviations = self.deviation_deg(headings)
        return [
            {"compass_heading_deg": float(h), "deviation_deg": float(d), "magnetic_heading_deg": float((h + d) % 360.0)}
            for h, d in zip(headings, deviations)
        ]

    def to_dict(self) -> dict[str, Any]:
        """A JSON-ready document (``kind`` ``"deviation_card"``) with the card's table."""
        return {
            "kind": CARD_KIND,
            "model": "sin d = A cos d + B sin h + C cos h + D sin(2h + d) + E cos(2h + d) (Smith's exact equation; "
            "d = magnetic - compass heading, east positive)",
            "compass": self.compass,
            "coefficients": dict(zip(COEFFICIENT_NAMES, map(float, self.coefficients))),
            "coefficients_deg": self.coefficients_deg,
            "card": self.table(),
        }

    @classmethod
    def from_dict(cls, document: dict[str, Any]) -> DeviationCard:
        """The card of a document written by :meth:`to_dict` (or ``rumbo fit --method deviation -o``)."""
        if not isinstance(document, dict) or document.get("kind") != CARD_KIND:
            raise InputError('not a deviation card: its JSON has no "kind": "deviation_card"')
        try:
            values = as_vector([document["coefficients"][name] for name in COEFFICIENT_NAMES], "coefficients", size=5)
        except (KeyError, TypeError) as exc:
            raise InputError(f"the deviation card's coefficients A..E are incomplete: {exc}") from None
        return cls(tuple(float(v) for v in values), str(document.get("compass", cls.compass)))  # type: ignore[arg-type]


@dataclasses.dataclass(frozen=True, eq=False)
class DeviationFit:
    """A card fitted to a swing, and how well it fits.

    Attributes
    ----------
    card : DeviationCard
    residuals_deg : ndarray
        Observed minus card deviation per sample.
    weights : ndarray
        The final Huber weights.
    residual_rms_deg : float
        RMS of the residuals (weighted by the Huber weights).
    card_std_deg : ndarray
        The jackknife standard deviation of the card at each of its headings (every
        :data:`CARD_STEP_DEG`), over time blocks.
    largest_gap_deg : float
        The widest arc of compass headings without a sample.
    n_samples : int
    """

    card: DeviationCard
    residuals_deg: np.ndarray
    weights: np.ndarray
    residual_rms_deg: float
    card_std_deg: np.ndarray
    largest_gap_deg: float
    n_samples: int


def _largest_gap(headings_deg: np.ndarray) -> float:
    ordered = np.sort(np.mod(headings_deg, 360.0))
    gaps = np.diff(np.concatenate([ordered, [ordered[0] + 360.0]]))
    return float(gaps.max())


def _solve(compass: np.ndarray, deviation: np.ndarray, weights: np.ndarray) -> np.ndarray | None:
    h, d = np.radians(compass), np.radians(deviation)
    design = np.column_stack([np.cos(d), np.sin(h), np.cos(h), np.sin(2 * h + d), np.cos(2 * h + d)])
    root = np.sqrt(weights)
    solution, _, rank, _ = np.linalg.lstsq(design * root[:, None], np.sin(d) * root, rcond=None)
    return solution if rank == 5 else None


def _slope(coefficients: np.ndarray, compass: np.ndarray) -> np.ndarray:
    """``R``, the exact equation's derivative in the deviation (1 for a small card)."""
    a, _, _, d, e = coefficients
    h = np.radians(compass)
    return np.hypot(1.0 - d * np.cos(2 * h) + e * np.sin(2 * h), a + d * np.sin(2 * h) + e * np.cos(2 * h))


def _fit(compass: np.ndarray, deviation: np.ndarray, prior: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Coefficients, residuals (deg) and Huber weights by re-weighted least squares."""
    robust = np.ones(len(compass))
    coefficients = _solve(compass, deviation, prior)
    if coefficients is None:
        raise DegenerateDataError("the headings do not determine the deviation card; swing through every heading")
    for _ in range(_PASSES):
        card = DeviationCard(tuple(coefficients))  # type: ignore[arg-type]
        residuals = wrap180(deviation - card.deviation_deg(compass))
        residuals = np.where(np.isfinite(residuals), residuals, 180.0)
        scale = 1.4826 * np.median(np.abs(residuals[prior > 0]))
        updated = np.minimum(1.0, _HUBER_K * scale / np.maximum(np.abs(residuals), 1e-12)) if scale > 0 else robust
        refit = _solve(compass, deviation, prior * updated / _slope(coefficients, compass) ** 2)
        if refit is None:
            break
        converged = np.allclose(refit, coefficients, atol=1e-10) and np.allclose(updated, robust, atol=1e-6)
        coefficients, robust = refit, updated
        if converged:
            break
    card = DeviationCard(tuple(coefficients))  # type: ignore[arg-type]
    residuals = wrap180(deviation - card.deviation_deg(compass))
    return coefficients, residuals, robust


def fit_deviation(
    compass_heading_deg: Any,
    deviation_deg: Any,
    *,
    weights: Any = None,
    compass: str = DeviationCard.compass,
) -> DeviationFit:
    """Fit a deviation card to compass headings and the deviations observed at them
    (reference magnetic heading minus compass heading, degrees), in time order.

    Examples
    --------
    A swing of a compass with hard iron (B, C) and soft iron (D) deviations, every 5°:

    >>> truth = DeviationCard((0.01, 0.08, -0.05, 0.03, 0.0))
    >>> compass = np.arange(0.0, 360.0, 5.0)
    >>> fit = fit_deviation(compass, truth.deviation_deg(compass))
    >>> np.round(fit.card.coefficients, 6) + 0.0
    array([ 0.01,  0.08, -0.05,  0.03,  0.  ])
    >>> {name: round(value, 2) for name, value in fit.card.coefficients_deg.items()}
    {'A': 0.57, 'B': 4.59, 'C': -2.87, 'D': 1.72, 'E': 0.0}
    """
    headings = as_vector(compass_heading_deg, "compass headings", size=np.size(compass_heading_deg))
    deviations = as_vector(deviation_deg, "deviations", size=headings.size)
    prior = np.ones(headings.size) if weights is None else as_vector(weights, "weights", size=headings.size)
    if prior.min(initial=0.0) < 0:
        raise InputError("weights must be non-negative")
    used = prior > 0
    if np.count_nonzero(used) < MIN_CARD_SAMPLES:
        raise DegenerateDataError(
            f"a deviation card needs at least {MIN_CARD_SAMPLES} headings; got {np.count_nonzero(used)}"
        )
    coefficients, residuals, robust = _fit(headings, deviations, prior)
    final = prior * robust
    card = DeviationCard(tuple(float(v) for v in coefficients), compass)  # type: ignore[arg-type]
    table_headings = np.arange(0.0, 360.0, CARD_STEP_DEG)
    partial = []
    for block in np.array_split(np.arange(headings.size), _BLOCKS):
        keep = final.copy()
        keep[block] = 0.0
        solved = _solve(headings, deviations, keep / _slope(coefficients, headings) ** 2)
        if solved is not None:
            partial.append(DeviationCard(tuple(solved)).deviation_deg(table_headings))  # type: ignore[arg-type]
    if len(partial) == _BLOCKS:
        values = np.array(partial)
        spread = wrap180(values - values.mean(axis=0))
        card_std = np.sqrt((_BLOCKS - 1) / _BLOCKS * np.sum(spread**2, axis=0))
    else:  # a block holds every sample of some heading: the card is not determined without it
        card_std = np.full(table_headings.size, np.inf)
    return DeviationFit(
        card=card,
        residuals_deg=residuals,
        weights=robust,
        residual_rms_deg=float(np.sqrt(np.sum(final * residuals**2) / np.sum(final))),
        card_std_deg=card_std,
        largest_gap_deg=_largest_gap(headings[used]),
        n_samples=int(np.count_nonzero(used)),
    )
