"""Which model the data support: ``rumbo fit --method auto``.

:func:`choose_method` is ``rumbo fit --method auto``. For the sphere, the diagonal and
the full ellipsoid it measures how well the model *predicts samples it was not fitted
on*: the log is cut into :data:`FOLDS` consecutive time blocks, each block is predicted
by a fit to the others, and the score is the median over blocks of the held-out radial
error's robust spread (``1.4826 · median |r|``). Blocks in time are also blocks of
orientation, so a model that extrapolates badly into poorly covered directions scores
badly — which an in-sample criterion (residual, BIC) cannot see: on real logs, with
correlated residuals and tens of thousands of samples, BIC always favours the full
ellipsoid, even where its offset is wrong by several µT (BROAD trials 32 and 33).
Models whose offset is not determined to :data:`OFFSET_LIMIT_PERCENT` of the field
(:func:`rumbo.assess.uncertainty.parameter_covariance`) or whose fit fails a check are left out;
of the rest, the simplest one whose score is within :data:`SCORE_TOLERANCE` of the best is
chosen. The reason says what was compared.

When the field's magnitude is known in the raw unit (``known_radius``: a log in µT and
the World Magnetic Model), each model is also tried with its radius fixed there
(:mod:`rumbo.fit.known_radius`), and counts as one parameter simpler than its free form:
on a vehicle that only tilts, the free models' offsets are undetermined and the
radius-fixed ones are chosen; on a full sweep they predict as well as the free ones only
if the known magnitude matches the data, so a wrong magnitude (or unit) loses.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import numpy as np

from .._validate import as_vectors
from ..assess.uncertainty import parameter_covariance
from ..errors import DegenerateDataError, ImplausibleResultError
from .base import MIN_SAMPLES
from .models import MODELS, make_calibrator

__all__ = [
    "MethodChoice",
    "choose_method",
    "held_out_spread",
    "OFFSET_LIMIT_PERCENT",
    "FOLDS",
    "SCORE_TOLERANCE",
    "CANDIDATES",
    "simplicity",
    "describe",
]

#: ``--method auto`` trusts a model only if its offset is known to this share of the field.
OFFSET_LIMIT_PERCENT = 1.0
#: Consecutive time blocks of the cross-validation.
FOLDS = 5
#: A richer model must predict held-out blocks this much better (relative) to be chosen.
SCORE_TOLERANCE = 0.05

#: (model name, radius fixed) from the simplest to the richest: each model of the table,
#: its radius-fixed form counting as one parameter simpler than its free form.
CANDIDATES = tuple((m.name, fixed) for m in MODELS for fixed in (True, False))


def simplicity(name: str, fixed: bool) -> int:
    """Rank of a candidate in :data:`CANDIDATES` (0 the simplest)."""
    return CANDIDATES.index((name, fixed))


def describe(method: str, fixed: bool) -> str:
    """``"ellipsoid"`` or ``"ellipsoid with the radius fixed"``."""
    return f"{method} with the radius fixed" if fixed else method


_FIT_ERRORS = (DegenerateDataError, ImplausibleResultError)


@dataclasses.dataclass(frozen=True)
class MethodChoice:
    """What ``--method auto`` chose, and why (one sentence); ``known_radius`` (raw units)
    when the chosen fit holds the radius at the known field magnitude."""

    method: str
    reason: str
    known_radius: float | None = None

    @property
    def label(self) -> str:
        """The choice in words, e.g. ``"sphere with the radius fixed"``."""
        return describe(self.method, self.known_radius is not None)

    def to_dict(self) -> dict[str, str]:
        return dataclasses.asdict(self)


def held_out_spread(samples: np.ndarray, method: str, settings: dict[str, Any], folds: int = FOLDS) -> float:
    """Median over ``folds`` time blocks of the robust spread of the radial error of each
    block predicted by a ``method`` fit to the other blocks (relative to the field)."""
    edges = np.linspace(0, samples.shape[0], folds + 1).astype(int)
    spreads = []
    for start, stop in zip(edges[:-1], edges[1:]):
        held = np.zeros(samples.shape[0], dtype=bool)
        held[start:stop] = True
        try:
            calibration = make_calibrator(method, **settings).fit(samples[~held]).calibration_
        except _FIT_ERRORS:
            spreads.append(math.inf)
            continue
        radius = np.linalg.norm(calibration.apply(samples[held]), axis=1) / calibration.field_strength
        spreads.append(1.4826 * float(np.median(np.abs(radius - 1.0))))
    return float(np.median(spreads))


def choose_method(
    samples: Any, *, known_radius: float | None = None, models: Any = None, **settings: Any
) -> MethodChoice:
    """Choose ``"ellipsoid"``, ``"diagonal"`` or ``"sphere"`` for raw ``samples`` (N×3, in time order).

    ``settings`` go to each candidate calibrator (e.g. ``robust="biweight"``);
    ``known_radius``, the field magnitude in the raw unit, adds the radius-fixed candidates;
    ``models``, names of :data:`rumbo.fit.models.MODELS`, limits the candidates (default: all).

    Examples
    --------
    >>> from rumbo.sim import Magnetometer, simulate_recording
    >>> def chosen(**errors):
    ...     recording = simulate_recording(Magnetometer(noise=0.2, **errors), n=2000, seed=0)
    ...     return choose_method(recording.magnetometer).method
    >>> chosen(hard_iron=[30.0, 0.0, 0.0])
    'sphere'
    >>> chosen(scale=[1.0, 1.1, 0.9])
    'diagonal'
    >>> chosen(soft_iron=[[1.0, 0.1, 0.0], [0.1, 1.0, 0.0], [0.0, 0.0, 0.9]])
    'ellipsoid'

    A vehicle that only tilts ±30°, in µT, with the field's magnitude known:

    >>> sensor = Magnetometer(hard_iron=[12.0, -30.0, 8.0], noise=0.3)
    >>> vehicle = simulate_recording(sensor, n=2000, attitude="vehicle", seed=0).magnetometer
    >>> choose_method(vehicle, known_radius=23.06).label
    'sphere with the radius fixed'
    """
    x = as_vectors(samples, "samples", min_samples=MIN_SAMPLES)
    scores: dict[tuple[str, bool], tuple[float, float]] = {}
    failures: dict[tuple[str, bool], str] = {}
    for method, fixed in CANDIDATES:
        if (fixed and known_radius is None) or (models is not None and method not in models):
            continue
        candidate = {**settings, "known_radius": known_radius} if fixed else settings
        try:
            calibrator = make_calibrator(method, **candidate).fit(x)
        except _FIT_ERRORS as exc:
            failures[method, fixed] = str(exc)
            continue
        used = x[getattr(calibrator, "inlier_mask_", np.ones(len(x), dtype=bool))]
        spread = parameter_covariance(used, calibrator.calibration_, model=method, fixed_radius=fixed)
        scores[method, fixed] = (held_out_spread(x, method, candidate), spread.offset_std_percent)
    if not scores:
        raise DegenerateDataError(failures.get(("sphere", False), "no model fits these samples; record a fuller sweep"))
    described = "; ".join(
        f"{describe(*m)}: held-out error {100 * s[0]:.2g}%, offset ±{s[1]:.2g}% of the field" for m, s in scores.items()
    )
    determined = {m: s for m, s in scores.items() if s[1] <= OFFSET_LIMIT_PERCENT and math.isfinite(s[0])}

    def choice(best: tuple[str, bool], reason: str) -> MethodChoice:
        return MethodChoice(best[0], reason, known_radius if best[1] else None)

    if not determined:
        best = min(scores, key=lambda m: scores[m][1])
        return choice(
            best,
            f"no model's offset is determined to {OFFSET_LIMIT_PERCENT:g}% of the field, so the best-determined one "
            f"was chosen; record a fuller sweep ({described})",
        )
    lowest = min(score for score, _ in determined.values())
    best = next(m for m in determined if determined[m][0] <= (1.0 + SCORE_TOLERANCE) * lowest)
    why = (
        f"the simplest model that predicts held-out time blocks of the log within {SCORE_TOLERANCE:.0%} "
        f"of the best (median of {FOLDS} blocks)"
    )
    if best[1]:
        why += " (the radius held at the known field magnitude)"
    left_out = [describe(*m) for m in scores if m not in determined] + [describe(*m) for m in failures]
    if left_out:
        why += f"; {', '.join(left_out)} left out: too uncertain or implausible for this coverage"
    return choice(best, f"{why}; {described}")
