"""A text log's reference attitude: its convention declared (``--reference-convention``),
converted to body FRD → NED, and checked against the log's own sensors.

A reference quaternion (``reference_qw..qz``, or the columns mapped to those roles) can be
written in many conventions: world NED, ENU or NWU; body FRD or FLU (or any frame
:func:`rumbo.conventions.body_frame_matrix` names); scalar first or last; body → world or
world → body. :func:`in_reference_convention` turns it into rumbo's (body FRD → NED,
``w x y z``) once, at the reader. The body side follows the log's ``--body-frame`` unless the
convention states it, so ``--body-frame flu`` turns the reference's body as it turns the vectors.

:func:`convention_scores` tells a wrong convention by what the sensors themselves say:

- **gravity**: at rest (``|a|`` within 5 % of its median, and the gyroscope under
  0.2 rad/s when there is one) the reference's down, ``Rᵀ (0, 0, 1)``, against the
  accelerometer's, ``−a/|a|``: the median angle between them (all samples when fewer than
  ten are at rest). A constant tilt between the reference's body and the sensor adds to it.
- **rate**: with a gyroscope and sample times, the body rate of consecutive reference
  attitudes, ``log(Rₖᵀ Rₖ₊₁)/Δt``, turned by the one constant rotation that best matches it
  to the gyroscope (a mounting turn between the reference's body and the sensor is no
  disagreement), against the gyroscope: the median of ``|C ω_ref − ω_gyro|`` over the median
  ``|ω_gyro|`` (samples turning faster than 0.2 rad/s). This separates body → world from
  world → body and a wrong scalar position, which gravity cannot for turns about the vertical.
- **dip** (given the field and the expected inclination, e.g. the World Magnetic Model's at
  ``--location``): the calibrated field turned into the reference's world, the median of its
  dip's distance from the expected one (a wrong world smears the dip, whose median alone may still be near).

World frames with the same vertical (ENU and NWU) differ only by a turn about it, which no
check sees and which ``rumbo evaluate`` removes as the reference frame's constant heading
offset; :func:`check_reference_convention` prefers the declared convention among those that fit.
"""

from __future__ import annotations

import dataclasses
import warnings
from collections.abc import Iterable, Sequence

import numpy as np

from ..conventions import DEFAULT_REFERENCE_CONVENTION, Frame, ReferenceConvention, reference_to_frd_ned
from ..errors import DataWarning
from .log import REFERENCE_ATTITUDE_COLUMNS, SensorLog

__all__ = [
    "in_reference_convention",
    "raw_reference",
    "candidate_conventions",
    "convention_scores",
    "ConventionScore",
    "check_reference_convention",
    "GRAVITY_LIMIT_DEG",
    "RATE_LIMIT",
    "DIP_LIMIT_DEG",
]

#: A convention fits when the median angle between the two downs is under this.
GRAVITY_LIMIT_DEG = 20.0
#: ... and the reference's body rate is within this fraction of the gyroscope's.
RATE_LIMIT = 0.5
#: ... and the field's dip in the reference's world within this of the expected dip.
DIP_LIMIT_DEG = 10.0
_STATIC = 0.05
_STILL_RAD_S = 0.2


def raw_reference(log: SensorLog) -> np.ndarray | None:
    """The reference quaternions as the log holds them (N×4, in whatever convention), or None."""
    if all(name in log.extra for name in REFERENCE_ATTITUDE_COLUMNS):
        return np.column_stack([np.asarray(log.extra[name], dtype=float) for name in REFERENCE_ATTITUDE_COLUMNS])
    if log.attitude is not None and log.attitude_reference:
        return np.asarray(log.attitude, dtype=float)
    return None


def in_reference_convention(
    log: SensorLog, convention: ReferenceConvention | None, body_frame: str | None = None
) -> SensorLog:
    """``log`` with its reference attitude converted from ``convention`` (None: the default,
    ``ned-BODY-wxyz-body2world``) into body FRD → NED; unchanged when that is what it holds."""
    raw = raw_reference(log)
    convention = (convention or DEFAULT_REFERENCE_CONVENTION).with_body(body_frame)
    if raw is None or convention == DEFAULT_REFERENCE_CONVENTION.with_body("frd"):
        return log
    converted = reference_to_frd_ned(raw, convention)
    extra = dict(log.extra)
    if all(name in extra for name in REFERENCE_ATTITUDE_COLUMNS):
        extra.update({name: converted[:, k] for k, name in enumerate(REFERENCE_ATTITUDE_COLUMNS)})
    return dataclasses.replace(
        log,
        attitude=converted,
        attitude_reference=True,
        attitude_source=f"{log.attitude_source or 'reference columns'}, read as {convention.label()}",
        extra=extra,
        notes=(*log.notes, f"reference attitude read as {convention.label()}, turned into body FRD to NED"),
    )


def candidate_conventions(body_frame: str | None = None) -> list[ReferenceConvention]:
    """Every convention tried: world NED, ENU, NWU × body the log's, FRD, FLU × scalar first or
    last × body → world or world → body."""
    bodies = list(dict.fromkeys([(body_frame or "frd").lower(), "frd", "flu"]))
    return [
        ReferenceConvention(world, body, scalar_first, body_to_world)
        for world in Frame
        for body in bodies
        for scalar_first in (True, False)
        for body_to_world in (True, False)
    ]


@dataclasses.dataclass(frozen=True)
class ConventionScore:
    """How well one convention agrees with the sensors (NaN: that check could not run).

    ``gravity_deg``: median angle between the reference's and the accelerometer's down;
    ``rate``: median relative disagreement with the gyroscope; ``dip_error_deg``: the median
    distance of the field's dip in the reference's world from the expected dip."""

    convention: ReferenceConvention
    gravity_deg: float = float("nan")
    rate: float = float("nan")
    dip_error_deg: float = float("nan")

    @property
    def fits(self) -> bool:
        """Every check that ran is within its limit (and at least one ran)."""
        checks = [
            (self.gravity_deg, GRAVITY_LIMIT_DEG),
            (self.rate, RATE_LIMIT),
            (abs(self.dip_error_deg), DIP_LIMIT_DEG),
        ]
        ran = [(value, limit) for value, limit in checks if np.isfinite(value)]
        return bool(ran) and all(value < limit for value, limit in ran)

    @property
    def badness(self) -> float:
        """The checks' values over their limits, summed (lower is better)."""
        parts = [self.gravity_deg / GRAVITY_LIMIT_DEG, self.rate / RATE_LIMIT, abs(self.dip_error_deg) / DIP_LIMIT_DEG]
        parts = [p for p in parts if np.isfinite(p)]
        return float(sum(parts)) if parts else float("inf")

    def words(self) -> str:
        """The checks' values, for a message."""
        out = []
        if np.isfinite(self.gravity_deg):
            out.append(f"its down {self.gravity_deg:.0f} deg from the accelerometer's at rest")
        if np.isfinite(self.rate):
            out.append(f"its turn rate {self.rate:.0%} off the gyroscope's")
        if np.isfinite(self.dip_error_deg):
            out.append(f"the field's dip in its world {self.dip_error_deg:.0f} deg off the expected")
        return ", ".join(out) or "nothing to check it against"


def _procrustes(m: np.ndarray) -> np.ndarray:
    """The rotation ``C`` maximising ``trace(Cᵀ m)`` (Kabsch)."""
    u, _, vt = np.linalg.svd(m)
    return u @ np.diag([1.0, 1.0, np.sign(np.linalg.det(u @ vt)) or 1.0]) @ vt


def _matrices(quaternions_wxyz: np.ndarray) -> np.ndarray:
    from scipy.spatial.transform import Rotation

    return Rotation.from_quat(quaternions_wxyz[:, [1, 2, 3, 0]]).as_matrix()


def _static(log: SensorLog) -> np.ndarray | None:
    """Samples at rest (a boolean mask), or None without an accelerometer."""
    if log.accelerometer is None:
        return None
    a = np.asarray(log.accelerometer, dtype=float)
    with np.errstate(invalid="ignore"):
        size = np.linalg.norm(a, axis=1)
        median = np.nanmedian(size) if np.isfinite(size).any() else np.nan
        still = np.isfinite(size) & (np.abs(size / median - 1.0) < _STATIC)
        if log.gyroscope is not None:
            still &= np.linalg.norm(np.asarray(log.gyroscope, dtype=float), axis=1) < _STILL_RAD_S
    return still


def convention_scores(
    log: SensorLog,
    conventions: Iterable[ReferenceConvention],
    *,
    raw: np.ndarray | None = None,
    field: np.ndarray | None = None,
    expected_dip_deg: float | None = None,
    max_samples: int = 3000,
    checks: Sequence[str] = ("gravity", "rate", "dip"),
) -> list[ConventionScore]:
    """How well each convention's reading of the reference (``raw``: the log's as held, by
    default) agrees with the log's accelerometer and gyroscope (in FRD), and with ``field``
    (calibrated, FRD, N×3) given ``expected_dip_deg``. Long logs are thinned to ``max_samples``."""
    raw = raw_reference(log) if raw is None else np.asarray(raw, dtype=float)
    if raw is None:
        return []
    n = len(raw)
    stride = max(1, int(np.ceil(n / max_samples)))
    index = np.arange(0, n, stride)
    still = _static(log) if "gravity" in checks else None
    gravity_rows = None
    if still is not None:
        a = np.asarray(log.accelerometer, dtype=float)
        rows = index[still[index]] if np.count_nonzero(still[index]) >= 10 else index
        rows = rows[np.isfinite(a[rows]).all(axis=1) & (np.linalg.norm(a[rows], axis=1) > 0)]
        if rows.size >= 10:
            gravity_rows = rows
            down_acc = -a[rows] / np.linalg.norm(a[rows], axis=1)[:, None]
    rate_pairs = None
    if "rate" in checks and log.gyroscope is not None and log.time is not None and n > 2:
        t = np.asarray(log.time, dtype=float)
        first = index[index < n - 1]
        dt = t[first + 1] - t[first]
        gyro = np.asarray(log.gyroscope, dtype=float)
        mid = 0.5 * (gyro[first] + gyro[first + 1])
        moving = (
            np.isfinite(dt) & (dt > 0) & np.isfinite(mid).all(axis=1) & (np.linalg.norm(mid, axis=1) > _STILL_RAD_S)
        )
        if np.count_nonzero(moving) >= 10:
            rate_pairs = (first[moving], dt[moving], mid[moving])
    dip_rows = None
    if "dip" in checks and field is not None and expected_dip_deg is not None:
        f = np.asarray(field, dtype=float)
        rows = index[np.isfinite(f[index]).all(axis=1)]
        if rows.size >= 10:
            dip_rows, field_rows = rows, f[rows]
    used = np.unique(np.concatenate([index, index[index < n - 1] + 1]))  # the rows any check reads
    scores = []
    for convention in conventions:
        q = np.full(raw.shape, np.nan)
        q[used] = reference_to_frd_ned(raw[used], convention)
        gravity = rate = dip = float("nan")
        if gravity_rows is not None:
            rq = q[gravity_rows]
            known = np.isfinite(rq).all(axis=1)
            if np.count_nonzero(known) >= 10:
                down_ref = _matrices(rq[known])[:, 2, :]  # Rᵀ (0, 0, 1): the third row of R
                cosine = np.clip(np.einsum("ij,ij->i", down_ref, down_acc[known]), -1.0, 1.0)
                gravity = float(np.degrees(np.median(np.arccos(cosine))))
        if rate_pairs is not None:
            from scipy.spatial.transform import Rotation

            first, dt, gyro = rate_pairs
            a0, a1 = q[first], q[first + 1]
            known = np.isfinite(a0).all(axis=1) & np.isfinite(a1).all(axis=1)
            if np.count_nonzero(known) >= 10:
                r0 = Rotation.from_quat(a0[known][:, [1, 2, 3, 0]])
                r1 = Rotation.from_quat(a1[known][:, [1, 2, 3, 0]])
                omega = (r0.inv() * r1).as_rotvec() / dt[known, None]
                turn = _procrustes(gyro[known].T @ omega)  # a constant mounting turn is no disagreement
                miss = np.linalg.norm(omega @ turn.T - gyro[known], axis=1)
                rate = float(np.median(miss) / np.median(np.linalg.norm(gyro[known], axis=1)))
        if dip_rows is not None:
            rq = q[dip_rows]
            known = np.isfinite(rq).all(axis=1)
            if np.count_nonzero(known) >= 10:
                world = np.einsum("nij,nj->ni", _matrices(rq[known]), field_rows[known])
                dips = np.degrees(np.arctan2(world[:, 2], np.hypot(world[:, 0], world[:, 1])))
                dip = float(np.median(np.abs(dips - expected_dip_deg)))
        scores.append(ConventionScore(convention, gravity, rate, dip))
    return scores


def _changes(convention: ReferenceConvention, given: ReferenceConvention) -> int:
    return sum(
        getattr(convention, name) != getattr(given, name) for name in ("world", "body", "scalar_first", "body_to_world")
    )


def _best(scores: Sequence[ConventionScore], given: ReferenceConvention) -> list[ConventionScore]:
    """The fitting scores, best first; among those within 10 % of the best (which the sensors cannot
    tell apart), the given one first, then the fewest changes from it, then NED, ENU, NWU."""
    fitting = sorted((s for s in scores if s.fits), key=lambda s: s.badness)
    worlds = list(Frame)
    return sorted(
        fitting,
        key=lambda s: (
            s.badness > 1.1 * fitting[0].badness + 0.05,
            _changes(s.convention, given),
            worlds.index(Frame(s.convention.world)),
        ),
    )


def check_reference_convention(
    log: SensorLog,
    convention: ReferenceConvention | None,
    body_frame: str | None = None,
    *,
    option: str = "--reference-convention",
    field: np.ndarray | None = None,
    expected_dip_deg: float | None = None,
    warn: bool = True,
    raw: np.ndarray | None = None,
    checks: Sequence[str] = ("gravity", "rate", "dip"),
) -> tuple[ReferenceConvention | None, list[ConventionScore]]:
    """The convention of ``log``'s raw reference (as held, before :func:`in_reference_convention`)
    that fits the sensors best, and every candidate's score; a :class:`DataWarning` naming the
    fitting one (and ``option``) when the declared ``convention`` (None: the default) does not fit.
    ``raw`` is the reference as written (default: the log's, :func:`raw_reference`); ``checks`` the
    checks to run. Returns (None, scores) when nothing can be checked or nothing fits."""
    given = (convention or DEFAULT_REFERENCE_CONVENTION).with_body(body_frame)
    candidates = candidate_conventions(body_frame)
    if given not in candidates:
        candidates.insert(0, given)
    scores = convention_scores(log, candidates, raw=raw, field=field, expected_dip_deg=expected_dip_deg, checks=checks)
    if not scores or all(s.badness == float("inf") for s in scores):
        return None, scores
    mine = next(s for s in scores if s.convention == given)
    best = _best(scores, given)
    source = log.source or "the log"
    if mine.fits and (not best or best[0].convention == given or best[0].badness > 0.5 * mine.badness):
        return given, scores
    if not warn:
        return (best[0].convention if best else None), scores
    if not best:
        warnings.warn(
            f"{source}: the reference attitude, read as {given.label()}, disagrees with the sensors ({mine.words()}), "
            f"and no common convention fits it (tried world NED/ENU/NWU, body {'/'.join(sorted({c.body or '' for c in candidates}))}, "
            "scalar first or last, either direction): check the reference columns and their time alignment",
            DataWarning,
            stacklevel=2,
        )
        return None, scores
    alike = [s.convention.label() for s in best[1:4] if s.badness <= 1.1 * best[0].badness + 0.05]
    also = f" (so do {', '.join(alike)}: the sensors cannot tell these apart)" if alike else ""
    warnings.warn(
        f"{source}: the reference attitude, read as {given.label()}, disagrees with the sensors ({mine.words()}); "
        f"read as {best[0].convention.label()} it fits ({best[0].words()}){also}: "
        f"give {option} {best[0].convention.label()}",
        DataWarning,
        stacklevel=2,
    )
    return best[0].convention, scores
