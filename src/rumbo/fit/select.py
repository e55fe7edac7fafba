"""Which model the data support, judged by what a heading needs: ``rumbo fit --method auto``.

A heading is a direction, and a calibration can make the field's magnitude constant while
turning its direction (a full ellipsoid on a partial sweep does). So the candidates are
judged by direction wherever the log allows it:

- **With an accelerometer** (and no gyroscope) and enough quasi-static samples in varied orientations, the
  angle between gravity and the field — the dip — is the same in every orientation at
  one site. Each candidate is fitted to all but one of :data:`FOLDS` consecutive time
  blocks and predicts the dips of the quasi-static samples of the block it did not see;
  its score is the spread (standard deviation) of all those held-out dips, in degrees.
- **With a gyroscope** (and the body turning), the kinematic residual: the angle between
  each held-out sample's calibrated field and the field :data:`JUDGE_INTERVAL_S` earlier
  turned by the gyroscope (:mod:`rumbo.fit.motion`), RMS over the block, in degrees. It measures the
  direction in the IMU's frame at every sample, which is what a heading needs; a model
  that leaves the field in the magnetometer's frame (an unfound mounting) scores badly.
  The ``motion`` model is a candidate only then; a richer model must beat a simpler one by
  :data:`KINEMATIC_MARGIN` of the score as well as by one standard error, and offsets are
  gated at :data:`KINEMATIC_OFFSET_LIMIT_PERCENT` instead of :data:`OFFSET_LIMIT_PERCENT`.
- **Otherwise** only the magnitude can be checked: the score is the robust spread of the
  held-out samples' radial error (``1.4826 · median |r|``, relative to the field).

Blocks in time are also blocks of orientation, so a model that extrapolates badly into
directions it did not see scores badly — which an in-sample criterion cannot see. Each
score carries its standard error from a block jackknife. Models whose offset the data do
not determine to :data:`OFFSET_LIMIT_PERCENT` of the field
(:func:`rumbo.fit.uncertainty.fit_uncertainty`), or whose fit fails a check, are
left out; of the rest, the simplest one whose score is within one standard error of the
best is chosen (the one-standard-error rule). The candidates, from the simplest, are the
models of :data:`rumbo.fit.models.MODELS` — the **identity** first (the readings left as
they are), so a sensor that is already calibrated comes out unchanged unless a richer
model predicts its data better. When the field's magnitude is known in the raw unit
(``known_radius``: a log in µT and the World Magnetic Model), each model is also tried
with its radius fixed there, one parameter simpler than its free form.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import numpy as np

from .._validate import as_vectors
from ..errors import DegenerateDataError, ImplausibleResultError, InputError
from ._geometry import angle_between, unit
from .base import MIN_SAMPLES
from .models import MODELS, make_calibrator
from .motion import gyroscope_bias_for, kinematic_residual_deg, motion_pairs
from .rest import static_mask
from .uncertainty import TRUST_LIMIT_PERCENT, fit_uncertainty

__all__ = [
    "MethodChoice",
    "choose_method",
    "Score",
    "OFFSET_LIMIT_PERCENT",
    "FOLDS",
    "CANDIDATES",
    "STATIC_RATE_DPS",
    "MIN_DIP_SAMPLES",
    "MIN_DIRECTION_SPREAD_DEG",
    "simplicity",
    "describe",
]

#: ``--method auto`` trusts a model only if its offset is known to this share of the field.
OFFSET_LIMIT_PERCENT = 1.0
#: Consecutive time blocks of the cross-validation.
FOLDS = 5
#: ... with the kinematic criterion, which judges the held-out direction itself, as far as
#: a covariance is trusted at all (:data:`rumbo.fit.uncertainty.TRUST_LIMIT_PERCENT`): a
#: vehicle's flight determines the motion model's offset to about 1.5 % of the field and
#: its heading to a tenth of a degree, where the sphere that passes a 1 % gate is 4° off.
KINEMATIC_OFFSET_LIMIT_PERCENT = TRUST_LIMIT_PERCENT
#: Quasi-static samples for the dip turn slower than this (°/s), when the log has times.
STATIC_RATE_DPS = 10.0
#: Fewest quasi-static samples (in at least three blocks) for the dip criterion.
MIN_DIP_SAMPLES = 50
#: The quasi-static field directions must spread this much (RMS angle from their mean, in
#: the body) for the dip to tell calibrations apart: at one orientation every calibration
#: gives the same dip.
MIN_DIRECTION_SPREAD_DEG = 10.0

#: (model name, radius fixed) from the simplest to the richest: each model of the table,
#: its radius-fixed form counting as one parameter simpler than its free form.
CANDIDATES = tuple(
    (m.name, fixed) for m in MODELS for fixed in ((True, False) if "known_radius" in m.settings else (False,))
)

#: With the kinematic criterion a richer model must also beat a simpler one by this share of
#: its score. The score is the noise's floor and the calibration's direction error added in
#: quadrature, and its scatter between time blocks is small: 5 % of a 2° score asks for about
#: 0.6° less direction error, below which a factory calibration is not worth replacing (at
#: 3 % BROAD trial 05 took a diagonal fit 0.04° worse in the world frame than its raw field).
KINEMATIC_MARGIN = 0.05
#: Seconds between the kinematic criterion's two samples: long enough that a calibration's
#: direction error, a smooth function of the orientation, differs between the two (over
#: 0.2 s the noise hides it), short enough that the gyroscope's bias integrates to little.
JUDGE_INTERVAL_S = 2.0
#: Pairs the kinematic criterion uses at most, and fewest turning by 2° or more.
KINEMATIC_PAIRS = 8000
MIN_KINEMATIC_PAIRS = 100

_FIT_ERRORS = (DegenerateDataError, ImplausibleResultError, InputError)


def simplicity(name: str, fixed: bool) -> int:
    """Rank of a candidate in :data:`CANDIDATES` (0 the simplest)."""
    return CANDIDATES.index((name, fixed))


def describe(method: str, fixed: bool) -> str:
    """``"ellipsoid"`` or ``"ellipsoid with the radius fixed"``."""
    return f"{method} with the radius fixed" if fixed else method


@dataclasses.dataclass(frozen=True)
class MethodChoice:
    """What ``--method auto`` chose, and why (one sentence); ``known_radius`` (raw units)
    when the chosen fit holds the radius at the known field magnitude; ``criterion``
    ``"dip"`` or ``"radial"``."""

    method: str
    reason: str
    known_radius: float | None = None
    criterion: str = "radial"

    @property
    def label(self) -> str:
        """The choice in words, e.g. ``"sphere with the radius fixed"``."""
        return describe(self.method, self.known_radius is not None)

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)


@dataclasses.dataclass(frozen=True)
class Score:
    """A candidate's held-out score, its jackknife standard error and its offset's."""

    value: float
    error: float
    offset_std_percent: float

    @property
    def usable(self) -> bool:
        return self.usable_within(OFFSET_LIMIT_PERCENT)

    def usable_within(self, limit_percent: float) -> bool:
        return math.isfinite(self.value) and self.offset_std_percent <= limit_percent


def _blocks(n: int, folds: int) -> np.ndarray:
    """Block number (0..folds-1) of each of ``n`` samples in time order."""
    return np.minimum((np.arange(n) * folds) // max(n, 1), folds - 1)


def _jackknife(values: np.ndarray, blocks: np.ndarray, statistic) -> tuple[float, float]:
    """``statistic(values)`` and its block-jackknife standard error."""
    whole = statistic(values)
    present = np.unique(blocks)
    if len(present) < 2:
        return whole, math.inf
    leave_out = np.array([statistic(values[blocks != b]) for b in present])
    k = len(present)
    return whole, float(np.sqrt((k - 1) / k * np.sum((leave_out - leave_out.mean()) ** 2)))


def _robust_spread(values: np.ndarray) -> float:
    return 1.4826 * float(np.median(np.abs(values)))


def _dip_samples(x: np.ndarray, accelerometer: Any, time: Any) -> np.ndarray | None:
    """The quasi-static samples usable for the dip criterion (a mask), or None."""
    if accelerometer is None:
        return None
    a = np.asarray(accelerometer, dtype=float)
    if a.shape != x.shape:
        raise InputError(f"accelerometer has shape {a.shape}, the magnetometer {x.shape}; they must match")
    finite = np.isfinite(a).all(axis=1) & (np.linalg.norm(a, axis=1) > 0)
    if np.count_nonzero(finite) < MIN_DIP_SAMPLES:
        return None
    rough = unit(x - (x.max(axis=0) + x.min(axis=0)) / 2.0)  # a rough hard-iron estimate, for turn rates
    times = None if time is None else np.asarray(time, dtype=float)[finite]
    blocks = _blocks(len(x), FOLDS)
    # Samples turning slowly first; a log that never pauses (a hand turning it steadily) falls
    # back to every sample whose |a| is near 1 g: motion adds the same accelerometer error to
    # every candidate's dips, so the comparison stays fair, only less sharp.
    for rate in (STATIC_RATE_DPS, None) if times is not None else (None,):
        static = np.zeros(len(x), dtype=bool)
        try:
            static[finite] = static_mask(a[finite], time=times, max_rate_dps=rate, directions=rough[finite])
        except InputError:  # times that do not increase: judge the magnitude alone
            return None
        if (
            np.count_nonzero(static) >= MIN_DIP_SAMPLES
            and len(np.unique(blocks[static])) >= 3
            and _direction_spread_deg(rough[static]) >= MIN_DIRECTION_SPREAD_DEG
        ):
            return static
    return None


def _direction_spread_deg(directions: np.ndarray) -> float:
    """RMS angle of unit ``directions`` from their mean direction, degrees."""
    mean = unit(directions.mean(axis=0, keepdims=True))
    return float(np.degrees(np.sqrt(np.mean(angle_between(directions, np.repeat(mean, len(directions), 0)) ** 2))))


def _held_out(
    x: np.ndarray, method: str, settings: dict[str, Any], down: np.ndarray | None, static: np.ndarray | None
) -> tuple[float, float]:
    """The candidate's held-out score and its standard error (see the module notes)."""
    blocks = _blocks(len(x), FOLDS)
    predicted = np.full(len(x), np.nan)
    for block in range(FOLDS):
        held = blocks == block
        if static is not None and not static[held].any():
            continue
        try:
            calibration = make_calibrator(method, **settings).fit(x[~held]).calibration_
        except _FIT_ERRORS:
            return math.inf, math.inf
        if static is None:
            predicted[held] = np.linalg.norm(calibration.apply(x[held]), axis=1) / calibration.field_strength - 1.0
        else:
            rows = held & static
            field = unit(calibration.apply(x[rows]))
            predicted[rows] = 90.0 - np.degrees(angle_between(down[rows], field))
    used = np.isfinite(predicted)
    statistic = _robust_spread if static is None else (lambda dips: float(np.std(dips, ddof=1)))
    return _jackknife(predicted[used], blocks[used], statistic)


class _Kinematic:
    """The pairs of a log with a gyroscope, for the kinematic criterion."""

    def __init__(self, x: np.ndarray, gyroscope: Any, time: Any):
        self.gyroscope = np.asarray(gyroscope, dtype=float)
        self.time = np.asarray(time, dtype=float)
        self.pairs = motion_pairs(x, self.gyroscope, self.time, interval=JUDGE_INTERVAL_S, limit=KINEMATIC_PAIRS)
        blocks = _blocks(len(x), FOLDS)
        self.block = blocks[self.pairs.first]
        self.whole = blocks[self.pairs.first] == blocks[self.pairs.second]

    def held_out(self, x: np.ndarray, method: str, settings: dict[str, Any]) -> tuple[float, float]:
        predicted = np.full(len(self.pairs), np.nan)
        for block in range(FOLDS):
            held = _blocks(len(x), FOLDS) == block
            try:
                calibrator = make_calibrator(method, **settings)
                if method == "motion":
                    calibrator.fit(x[~held], self.gyroscope[~held], self.time[~held])
                else:
                    calibrator.fit(x[~held])
            except _FIT_ERRORS:
                return math.inf, math.inf
            calibrated = calibrator.calibration_.apply(x)
            training = self.pairs.subset((self.block != block) & self.whole)
            bias = gyroscope_bias_for(calibrated, training)
            rows = (self.block == block) & self.whole
            predicted[rows] = kinematic_residual_deg(calibrated, self.pairs.subset(rows), bias)
        used = np.isfinite(predicted)
        return _jackknife(predicted[used], self.block[used], lambda angles: float(np.sqrt(np.mean(angles**2))))


def _kinematic(x: np.ndarray, gyroscope: Any, time: Any) -> _Kinematic | None:
    """The kinematic criterion's pairs, or None without a gyroscope or enough turning."""
    if gyroscope is None or time is None or np.shape(gyroscope) != x.shape:
        return None
    if not (np.isfinite(gyroscope).all() and np.isfinite(time).all() and np.all(np.diff(time) > 0)):
        return None
    kinematic = _Kinematic(x, gyroscope, time)
    turned = kinematic.pairs.angles() > np.radians(2.0)
    if np.count_nonzero(turned & kinematic.whole) < MIN_KINEMATIC_PAIRS:
        return None
    return kinematic


def choose_method(
    samples: Any,
    *,
    accelerometer: Any = None,
    time: Any = None,
    known_radius: float | None = None,
    models: Any = None,
    gyroscope: Any = None,
    **settings: Any,
) -> MethodChoice:
    """Choose a model of :data:`rumbo.fit.models.MODELS` for raw ``samples`` (N×3, in time order).

    ``accelerometer`` (N×3, simultaneous) and ``time`` (s) let the dip judge the
    candidates; ``settings`` go to each candidate calibrator (e.g. ``robust="biweight"``);
    ``known_radius``, the field magnitude in the raw unit, adds the radius-fixed
    candidates; ``models``, names of the table, limits the candidates (default: all).

    Examples
    --------
    >>> from rumbo.sim import Magnetometer, simulate_recording
    >>> def chosen(**errors):
    ...     recording = simulate_recording(Magnetometer(noise=0.2, **errors), n=2000, seed=0)
    ...     return choose_method(recording.magnetometer).method
    >>> chosen()
    'identity'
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
    kinematic = _kinematic(x, gyroscope, time)
    static = None if kinematic is not None else _dip_samples(x, accelerometer, time)
    down = None if static is None else unit(-np.asarray(accelerometer, dtype=float))
    criterion = "kinematic" if kinematic is not None else "radial" if static is None else "dip"
    scores: dict[tuple[str, bool], Score] = {}
    failures: dict[tuple[str, bool], str] = {}
    for method, fixed in CANDIDATES:
        if (fixed and known_radius is None) or (models is not None and method not in models):
            continue
        if method == "motion" and kinematic is None:
            continue
        candidate = {**settings, "known_radius": known_radius} if fixed else dict(settings)
        try:
            calibrator = make_calibrator(method, **candidate)
            if method == "motion":
                calibrator.fit(x, kinematic.gyroscope, kinematic.time)
            else:
                calibrator.fit(x)
        except _FIT_ERRORS as exc:
            failures[method, fixed] = str(exc)
            continue
        used = x[getattr(calibrator, "inlier_mask_", np.ones(len(x), dtype=bool))]
        spread = fit_uncertainty(calibrator, used, model=method, fixed_radius=fixed)
        if kinematic is not None:
            value, error = kinematic.held_out(x, method, candidate)
        else:
            value, error = _held_out(x, method, candidate, down, static)
        scores[method, fixed] = Score(value, error, spread.offset_std_percent)
    if not scores:
        raise DegenerateDataError(failures.get(("sphere", False), "no model fits these samples; record a fuller sweep"))
    return _choice(scores, failures, known_radius, criterion)


def _choice(
    scores: dict[tuple[str, bool], Score], failures: dict, known_radius: float | None, criterion: str
) -> MethodChoice:
    unit_text = "%" if criterion == "radial" else "°"
    scale = 100.0 if criterion == "radial" else 1.0

    def score_text(s: Score) -> str:
        if not math.isfinite(s.value):  # refused when fitted without one of the time blocks
            return f"no fit without one of the blocks, offset ±{s.offset_std_percent:.2g}%"
        return f"{scale * s.value:.3g} ± {scale * s.error:.2g}{unit_text}, offset ±{s.offset_std_percent:.2g}%"

    described = "; ".join(f"{describe(*m)}: {score_text(s)}" for m, s in scores.items())
    what = {
        "kinematic": "the held-out kinematic residual (the calibrated field against the gyroscope's turn, RMS)",
        "dip": "the held-out dip spread at quasi-static samples",
        "radial": "the held-out radial error (no accelerometer, or too few quasi-static samples in varied orientations)",
    }[criterion]

    def choice(best: tuple[str, bool], reason: str) -> MethodChoice:
        return MethodChoice(best[0], reason, known_radius if best[1] else None, criterion)

    limit = KINEMATIC_OFFSET_LIMIT_PERCENT if criterion == "kinematic" else OFFSET_LIMIT_PERCENT
    determined = {m: s for m, s in scores.items() if s.usable_within(limit)}
    if not determined:
        best = min(scores, key=lambda m: scores[m].offset_std_percent)
        return choice(
            best,
            f"no model's offset is determined to {limit:g}% of the field, so the best-determined one "
            f"was chosen; record a fuller sweep (judged by {what}: {described})",
        )
    lowest = min(determined, key=lambda m: determined[m].value)
    margin = determined[lowest].error
    if criterion == "kinematic":  # an improvement too small to matter does not replace a simpler model
        margin = max(margin, KINEMATIC_MARGIN * determined[lowest].value)
    threshold = determined[lowest].value + margin
    best = next(m for m in determined if determined[m].value <= threshold)
    why = f"the simplest model within one standard error of the best by {what} (over {FOLDS} time blocks)"
    if best[1]:
        why += ", the radius held at the known field magnitude"
    left_out = [describe(*m) for m in scores if m not in determined] + [describe(*m) for m in failures]
    if left_out:
        why += f"; {', '.join(left_out)} left out: too uncertain or implausible for this coverage"
    return choice(best, f"{why}; {described}")
