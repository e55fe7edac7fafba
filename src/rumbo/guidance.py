"""What the recording is missing, in the board's own terms, and which model it supports.

:func:`missing_directions` names the orientations a recording never visited. With an
accelerometer it speaks of poses ("the nose pointing down", "upside down"); without one
it speaks of where the Earth's field entered the board ("the field along the nose").

:func:`choose_method` is ``rumbo fit --method auto``: it fits the sphere, the diagonal
and the full ellipsoid, keeps the models whose hard-iron offset the data determine to
:data:`OFFSET_LIMIT_PERCENT` of the field (from :func:`rumbo.uncertainty.parameter_covariance`),
and of those picks the one with the lowest Bayesian information criterion
``N ln(RSS / N) + p ln N`` on the radial residual — a richer model must earn its extra
parameters. It says what it chose and why.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import numpy as np

from ._validate import as_vectors
from .errors import DegenerateDataError, ImplausibleResultError
from .fit import make_calibrator
from .fit.base import MIN_SAMPLES
from .uncertainty import parameter_covariance

__all__ = ["POSES", "FIELD_FACES", "missing_directions", "MethodChoice", "choose_method", "OFFSET_LIMIT_PERCENT"]

#: Body-frame down directions (FRD) and the pose they mean.
POSES = (
    ((0.0, 0.0, 1.0), "the board level, right way up"),
    ((0.0, 0.0, -1.0), "the board upside down"),
    ((1.0, 0.0, 0.0), "the nose pointing down"),
    ((-1.0, 0.0, 0.0), "the nose pointing up"),
    ((0.0, 1.0, 0.0), "the right side down"),
    ((0.0, -1.0, 0.0), "the left side down"),
)

#: Body-frame directions of the field (FRD) and how to say them.
FIELD_FACES = (
    ((1.0, 0.0, 0.0), "the field along the nose (nose pointing along the field: north and down in the northern hemisphere)"),
    ((-1.0, 0.0, 0.0), "the field along the tail (nose pointing away from the field)"),
    ((0.0, 1.0, 0.0), "the field along the right side"),
    ((0.0, -1.0, 0.0), "the field along the left side"),
    ((0.0, 0.0, 1.0), "the field through the bottom (bottom facing along the field)"),
    ((0.0, 0.0, -1.0), "the field through the top (top facing along the field)"),
)

#: A direction counts as visited when this many samples lie within 45° of it.
VISITS = 3
_CONE = math.cos(math.radians(45.0))

#: ``--method auto`` trusts a model only if its offset is known to this share of the field.
OFFSET_LIMIT_PERCENT = 1.0

_PARAMETERS = {"sphere": 4, "diagonal": 6, "ellipsoid": 9}
_MODEL = {"sphere": "sphere", "diagonal": "diagonal", "ellipsoid": "full"}


def _unvisited(directions: np.ndarray, table: tuple) -> tuple[str, ...]:
    unit = directions / np.linalg.norm(directions, axis=1, keepdims=True)
    missing = []
    for axis, words in table:
        if np.count_nonzero(unit @ np.asarray(axis) > _CONE) < VISITS:
            missing.append(words)
    return tuple(missing)


def missing_directions(calibrated: Any, accelerometer: Any = None) -> tuple[str, ...]:
    """The orientations the recording never visited, in words.

    ``calibrated`` are calibrated magnetometer samples (body frame); ``accelerometer``, if
    given, the simultaneous accelerometer samples (a board at rest reads ``(0, 0, -g)``).

    Examples
    --------
    >>> level = np.tile([0.0, 0.0, -1.0], (50, 1))
    >>> missing_directions(np.tile([1.0, 0.0, 0.5], (50, 1)), level)[:2]
    ('the board upside down', 'the nose pointing down')
    """
    if accelerometer is not None:
        a = np.asarray(accelerometer, dtype=float)
        usable = np.linalg.norm(a, axis=1) > 0
        return _unvisited(-a[usable], POSES)
    return _unvisited(np.asarray(calibrated, dtype=float), FIELD_FACES)


@dataclasses.dataclass(frozen=True)
class MethodChoice:
    """What ``--method auto`` chose, and why (one sentence)."""

    method: str
    reason: str

    def to_dict(self) -> dict[str, str]:
        return dataclasses.asdict(self)


def choose_method(samples: Any, **settings: Any) -> MethodChoice:
    """Choose ``"ellipsoid"``, ``"diagonal"`` or ``"sphere"`` for raw ``samples`` (N×3).

    ``settings`` go to each candidate calibrator (e.g. ``robust="biweight"``). Candidates are
    refined geometrically (``refine=True`` unless ``settings`` say otherwise), so that each
    one's residual is the least its model allows and the criterion compares like with like.

    Examples
    --------
    >>> from rumbo.simulate import Magnetometer, simulate_recording
    >>> def chosen(**errors):
    ...     recording = simulate_recording(Magnetometer(noise=0.2, **errors), n=2000, seed=0)
    ...     return choose_method(recording.magnetometer).method
    >>> chosen(hard_iron=[30.0, 0.0, 0.0])
    'sphere'
    >>> chosen(scale=[1.0, 1.1, 0.9])
    'diagonal'
    >>> chosen(soft_iron=[[1.0, 0.1, 0.0], [0.1, 1.0, 0.0], [0.0, 0.0, 0.9]])
    'ellipsoid'
    """
    x = as_vectors(samples, "samples", min_samples=MIN_SAMPLES)
    scores: dict[str, tuple[float, float]] = {}
    failures: dict[str, str] = {}
    for method, parameters in _PARAMETERS.items():
        try:
            calibrator = make_calibrator(method, **{"refine": True, **settings}).fit(x)
        except (DegenerateDataError, ImplausibleResultError) as exc:
            failures[method] = str(exc)
            continue
        used = x[getattr(calibrator, "inlier_mask_", np.ones(len(x), dtype=bool))]
        uncertainty = parameter_covariance(used, calibrator.calibration_, model=_MODEL[method])
        n = used.shape[0]
        rss = max(uncertainty.residual_std**2 * (n - parameters), 1e-300)
        scores[method] = (n * math.log(rss / n) + parameters * math.log(n), uncertainty.offset_std_percent)
    if not scores:
        raise DegenerateDataError(failures.get("sphere", "no model fits these samples; record a fuller sweep"))
    determined = {m: s for m, s in scores.items() if s[1] <= OFFSET_LIMIT_PERCENT}
    described = "; ".join(f"{m}: offset ±{s[1]:.2g}% of the field, BIC {s[0]:.0f}" for m, s in scores.items())
    if not determined:
        best = min(scores, key=lambda m: scores[m][1])
        return MethodChoice(
            best,
            f"no model's offset is determined to {OFFSET_LIMIT_PERCENT:g}% of the field, so the best-determined one "
            f"was chosen; record a fuller sweep ({described})",
        )
    best = min(determined, key=lambda m: determined[m][0])
    undetermined = [m for m in scores if m not in determined] + list(failures)
    why = f"lowest BIC among the models whose offset is determined to {OFFSET_LIMIT_PERCENT:g}% of the field"
    if undetermined:
        why += f" ({', '.join(undetermined)} left out: too uncertain for this coverage)"
    return MethodChoice(best, f"{why}; {described}")
