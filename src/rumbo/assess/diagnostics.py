"""Disturbances and defects in a recording, found after the fit.

Each detector returns :class:`Finding` values that say what is wrong, where (sample
indices, and seconds when the log has times) and what to do:

- :func:`magnitude_segments` — time segments where the calibrated field's magnitude
  departs from the rest (a magnet, steel or a current near the sensor);
- :func:`dip_segments` — segments where the angle between the field and gravity (the
  dip, or inclination) departs from the rest: a disturbance that changes the field's
  direction without changing its size; needs an accelerometer;
- :func:`saturation` — readings piled up at an axis's extreme value (clipped at the
  sensor's range);
- :func:`repeats` — samples identical to the previous one (a sample-and-hold driver) and
  runs of a frozen output;
- :func:`sample_rate` — a log sampled too slowly for the motion.

A segment is a run of samples whose smoothed deviation exceeds both
:data:`SEGMENT_SIGMAS` robust standard deviations and an absolute floor; short gaps
are bridged and runs shorter than ``max(5, N / 200)`` samples are ignored as noise.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np

__all__ = [
    "Finding",
    "SEGMENT_SIGMAS",
    "MAGNITUDE_FLOOR",
    "DIP_FLOOR_DEG",
    "magnitude_segments",
    "usable_accelerometer",
    "dip_angles_deg",
    "dip_segments",
    "saturation",
    "repeats",
    "RepeatCount",
    "sample_rate",
    "diagnose",
]

#: Robust standard deviations a smoothed deviation must exceed to start a segment.
SEGMENT_SIGMAS = 5.0
#: Smallest relative magnitude departure reported (3 %: well above a good calibration's
#: radial spread of about 1 %, well below the 30 % of a magnet a few centimetres away).
MAGNITUDE_FLOOR = 0.03
#: Smallest dip-angle departure reported, in degrees. A magnetometer mounted a few
#: degrees off the accelerometer changes the apparent dip by that much with orientation.
DIP_FLOOR_DEG = 5.0
#: Share of samples repeating the previous one above which repeats are reported.
REPEAT_LIMIT = 0.05
#: Median angle between consecutive field directions above which the log is too sparse.
STEP_LIMIT_DEG = 30.0
#: Sample rate below which a timed log is reported, in Hz.
RATE_LIMIT_HZ = 5.0

#: Segments of one kind reported one by one; later ones are summarised in one finding.
MAX_SEGMENTS = 3

_SMOOTHING = 5  # samples in the running median that suppresses single-sample noise
_GAP = 5  # flagged runs closer than this many samples are one segment


@dataclasses.dataclass(frozen=True)
class Finding:
    """One problem found in a recording.

    Attributes
    ----------
    kind : str
        ``"magnitude"``, ``"dip"``, ``"saturation"``, ``"repeats"``, ``"stuck"`` or ``"sample-rate"``.
    message : str
        One sentence: what, where, and what to do.
    severity : str
        ``"marginal"`` (trust the result less) or ``"poor"`` (do not trust it).
    start, stop : int or None
        The affected samples ``start:stop`` for a segment.
    fraction : float
        Share of the samples affected.
    """

    kind: str
    message: str
    severity: str = "marginal"
    start: int | None = None
    stop: int | None = None
    fraction: float = 0.0

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)


def _robust_sigma(values: np.ndarray) -> float:
    return 1.4826 * float(np.median(np.abs(values - np.median(values))))


def _runs(flags: np.ndarray, gap: int) -> list[tuple[int, int]]:
    """``(start, stop)`` of the runs of True in ``flags``, gaps under ``gap`` samples bridged.

    The same as a morphological closing with ``gap`` samples away from the ends (without its
    border effect), in O(N) rather than O(N·gap).

    Examples
    --------
    >>> _runs(np.array([1, 0, 1, 1, 0, 0, 0, 1, 0, 0], dtype=bool), 3)
    [(0, 4), (7, 8)]
    """
    edges = np.diff(np.concatenate([[0], np.asarray(flags, dtype=np.int8), [0]]))
    starts, stops = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)
    if starts.size == 0:
        return []
    opens = np.concatenate([[True], starts[1:] - stops[:-1] >= gap])  # a run not bridged to the one before
    closes = np.concatenate([opens[1:], [True]])
    return list(zip(starts[opens].tolist(), stops[closes].tolist()))


def _where(start: int, stop: int, time: np.ndarray | None) -> str:
    if time is not None and len(time) >= stop:
        return f"samples {start}–{stop - 1} (t = {time[start]:.1f}–{time[stop - 1]:.1f} s)"
    return f"samples {start}–{stop - 1}"


def _running_median(values: np.ndarray, size: int) -> np.ndarray:
    """The median of each odd ``size`` window centred on each value, the ends repeated
    (``scipy.ndimage.median_filter(values, size, mode="nearest")``, without importing scipy).

    Examples
    --------
    >>> _running_median(np.array([0.0, 9.0, 0.0, 0.0, 5.0, 5.0]), 3).tolist()
    [0.0, 0.0, 0.0, 0.0, 5.0, 5.0]
    """
    half = size // 2
    windows = np.lib.stride_tricks.sliding_window_view(np.pad(values, half, mode="edge"), size)
    return np.median(windows, axis=1)


def _segments(deviation: np.ndarray, floor: float) -> list[tuple[int, int, float]]:
    """Segments ``(start, stop, median deviation)`` where ``deviation`` (about 0) departs from 0.

    Runs closer than ``max(5, N / 100)`` samples are one segment (a disturbance that comes
    and goes as the board turns); runs shorter than ``max(5, N / 200)`` are ignored.
    """
    n = deviation.size
    if n < 2 * _SMOOTHING:
        return []
    smooth = _running_median(deviation, _SMOOTHING)
    limit = max(SEGMENT_SIGMAS * _robust_sigma(deviation), floor)
    flagged = np.abs(smooth) > limit
    found = []
    for start, stop in _runs(flagged, max(_GAP, n // 100)):
        if np.count_nonzero(flagged[start:stop]) >= max(5, n // 200):
            found.append((start, stop, float(np.median(smooth[start:stop][flagged[start:stop]]))))
    return found


def _segment_findings(kind: str, segments: list, n: int, time: np.ndarray | None, describe) -> list[Finding]:
    """One finding per segment, the :data:`MAX_SEGMENTS`-th and later ones merged into one."""

    def message(a: int, b: int, level: float) -> str:
        return f"{_where(a, b, time)}: {describe(level)}; leave them out with --exclude {a}:{b - 1}"

    findings = [
        Finding(kind=kind, message=message(a, b, level), start=a, stop=b, fraction=(b - a) / n)
        for a, b, level in segments[: MAX_SEGMENTS - 1]
    ]
    rest = segments[MAX_SEGMENTS - 1 :]
    if len(rest) == 1:
        a, b, level = rest[0]
        findings.append(Finding(kind=kind, message=message(a, b, level), start=a, stop=b, fraction=(b - a) / n))
    elif rest:
        a, b = rest[0][0], rest[-1][1]
        levels = np.array([level for *_, level in rest])
        share = sum(stop - start for start, stop, _ in rest) / n
        typical = float(levels[np.argmax(np.abs(levels))])
        findings.append(
            Finding(
                kind=kind,
                message=f"{len(rest)} more segments in {_where(a, b, time)}, {share:.0%} of the log, up to: {describe(typical)}",
                start=a,
                stop=b,
                fraction=share,
            )
        )
    return findings


def magnitude_segments(calibrated: Any, *, time: np.ndarray | None = None) -> list[Finding]:
    """Segments where ``|calibrated|`` departs from its median by more than
    :data:`MAGNITUDE_FLOOR` (and :data:`SEGMENT_SIGMAS` robust standard deviations).

    Examples
    --------
    >>> rng = np.random.default_rng(0)
    >>> u = rng.normal(size=(1000, 3))
    >>> c = u / np.linalg.norm(u, axis=1, keepdims=True)
    >>> c[400:500] *= 1.3
    >>> [(f.start, f.stop) for f in magnitude_segments(c)]
    [(400, 500)]
    """
    c = np.asarray(calibrated, dtype=float)
    magnitude = np.linalg.norm(c, axis=1)
    deviation = magnitude / np.median(magnitude) - 1.0

    def describe(level: float) -> str:
        return (
            f"the field is {abs(level):.0%} {'stronger' if level > 0 else 'weaker'} than in the rest of the recording "
            "— a magnet, iron or a current was near the sensor; record again away from it "
            "(a robust fit, --robust, sets such samples aside)"
        )

    return _segment_findings("magnitude", _segments(deviation, MAGNITUDE_FLOOR), c.shape[0], time, describe)


def usable_accelerometer(accelerometer: Any) -> np.ndarray:
    """Rows of ``accelerometer`` (N×3) that are finite and not zero: those gravity can be read from.

    Examples
    --------
    >>> usable_accelerometer([[0.0, 0.0, -1.0], [0.0, 0.0, 0.0], [np.nan, 0.0, 1.0]])
    array([ True, False, False])
    """
    a = np.asarray(accelerometer, dtype=float)
    return np.isfinite(a).all(axis=1) & (np.linalg.norm(np.nan_to_num(a), axis=1) > 0)


def dip_angles_deg(calibrated: Any, accelerometer: Any) -> np.ndarray:
    """Angle of the field below the horizontal (inclination), per sample, in degrees.

    Down is ``-accelerometer`` (a board at rest reads ``(0, 0, -g)``), so a field pointing
    into the ground gives a positive dip.

    Examples
    --------
    >>> dip_angles_deg([[1.0, 0.0, 1.0]], [[0.0, 0.0, -1.0]])
    array([45.])
    """
    c = np.asarray(calibrated, dtype=float)
    a = np.asarray(accelerometer, dtype=float)
    down = -a / np.linalg.norm(a, axis=1, keepdims=True)
    sine = np.einsum("ij,ij->i", c, down) / np.linalg.norm(c, axis=1)
    return np.degrees(np.arcsin(np.clip(sine, -1.0, 1.0)))


def dip_segments(calibrated: Any, accelerometer: Any, *, time: np.ndarray | None = None) -> list[Finding]:
    """Segments where the dip angle departs from its median by more than :data:`DIP_FLOOR_DEG`.

    Rows whose accelerometer reading is zero or not finite count as undisturbed.
    """
    a = np.asarray(accelerometer, dtype=float)
    usable = usable_accelerometer(a)
    if np.count_nonzero(usable) < 2 * _SMOOTHING:
        return []
    dip = np.full(a.shape[0], np.nan)
    dip[usable] = dip_angles_deg(np.asarray(calibrated, dtype=float)[usable], a[usable])
    median = float(np.median(dip[usable]))

    def describe(level: float) -> str:
        return (
            f"the field dips {abs(level):.0f}° {'more' if level > 0 else 'less'} than elsewhere ({median:.0f}°) — "
            "its direction was disturbed (iron nearby), or the board was accelerating; record again away from it"
        )

    deviation = np.where(usable, dip - median, 0.0)
    return _segment_findings("dip", _segments(deviation, DIP_FLOOR_DEG), dip.size, time, describe)


def saturation(raw: Any) -> list[Finding]:
    """Axes whose extreme value holds a pile of samples: the sensor clipped at its range.

    An extreme is a pile when it holds at least ``max(5, N / 200)`` samples and three times
    as many as the next value in from it (an unclipped sensor thins out towards its extremes).

    Examples
    --------
    >>> rng = np.random.default_rng(0)
    >>> x = np.round(rng.normal(0.0, 100.0, size=(2000, 3)))
    >>> saturation(x)
    []
    >>> [f.kind for f in saturation(np.clip(x, -150, 150))]
    ['saturation']
    """
    x = np.asarray(raw, dtype=float)
    n = x.shape[0]
    rails = []
    for axis, name in enumerate("xyz"):
        values, counts = np.unique(x[:, axis], return_counts=True)
        if values.size < 3:
            continue
        for end, sign, neighbour in ((values[-1], "+", counts[-2]), (values[0], "-", counts[1])):
            pile = counts[-1] if sign == "+" else counts[0]
            if pile >= max(5, n // 200) and pile >= 3 * neighbour:
                rails.append((name, sign, end, int(pile)))
    if not rails:
        return []
    clipped = sum(pile for *_, pile in rails)
    listed = ", ".join(f"{sign}{name} at {end:g} ({pile} samples)" for name, sign, end, pile in rails)
    return [
        Finding(
            kind="saturation",
            message=(
                f"readings pile up at the sensor's range ({listed}): the sensor saturated; these samples are "
                "wrong — choose a larger range, or move the sensor away from the magnet, and record again"
            ),
            severity="poor",
            fraction=min(1.0, clipped / n),
        )
    ]


class RepeatCount:
    """Rows repeating the previous one exactly, counted chunk by chunk over a whole log (what
    :func:`repeats` counts, for a log whose assessment reads only a thinned copy).

    Examples
    --------
    >>> x = np.repeat(np.random.default_rng(0).normal(size=(500, 3)), 2, axis=0)
    >>> count = RepeatCount().add(x[:301]).merge(RepeatCount().add(x[301:]))
    >>> count.rows, count.repeated, count.share
    (1000, 500, 0.5)
    """

    def __init__(self) -> None:
        self.rows, self.repeated = 0, 0
        self.first: np.ndarray | None = None
        self.last: np.ndarray | None = None

    def add(self, samples: Any) -> RepeatCount:
        x = np.asarray(samples, dtype=float).reshape(-1, 3)
        if not len(x):
            return self
        self.repeated += int(np.count_nonzero(np.all(x[1:] == x[:-1], axis=1)))
        if self.last is not None and np.all(x[0] == self.last):
            self.repeated += 1
        if self.first is None:
            self.first = x[0].copy()
        self.last = x[-1].copy()
        self.rows += len(x)
        return self

    def merge(self, other: RepeatCount) -> RepeatCount:
        """The count of this log followed by ``other`` (joined, as :func:`rumbo.io.join_logs` does)."""
        if other.rows:
            self.repeated += other.repeated + int(self.last is not None and np.all(other.first == self.last))
            self.first = other.first if self.first is None else self.first
            self.last, self.rows = other.last, self.rows + other.rows
        return self

    @property
    def share(self) -> float:
        """The fraction of the rows repeating the previous one (0 for no rows)."""
        return self.repeated / self.rows if self.rows else 0.0


def repeats(raw: Any, *, time: np.ndarray | None = None, share: float | None = None) -> list[Finding]:
    """Samples equal to the previous one (sample-and-hold) and frozen stretches.

    ``share``, the fraction of every row of the log repeating the previous row when ``raw``
    is a thinned copy of it (every k-th row has no repeats left to see), replaces the copy's.

    Examples
    --------
    >>> x = np.repeat(np.random.default_rng(0).normal(size=(500, 3)), 2, axis=0)
    >>> [(f.kind, round(f.fraction, 2)) for f in repeats(x)]
    [('repeats', 0.5)]
    """
    x = np.asarray(raw, dtype=float)
    n = x.shape[0]
    if n < 2:
        return []
    same = np.concatenate([[False], np.all(x[1:] == x[:-1], axis=1)])
    findings = []
    share = float(same.mean()) if share is None else float(share)
    if share > REPEAT_LIMIT:
        findings.append(
            Finding(
                kind="repeats",
                message=(
                    f"{share:.0%} of the samples repeat the previous one exactly: the driver is polled faster than "
                    "the sensor updates (sample-and-hold); log at the sensor's own rate or drop the repeats (--drop-repeats)"
                ),
                fraction=share,
            )
        )
    edges = np.diff(np.concatenate([[0], same.astype(np.int8), [0]]))
    starts, stops = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)
    if starts.size:
        longest = int(np.argmax(stops - starts))
        start, stop = int(starts[longest]) - 1, int(stops[longest])
        if stop - start >= max(20, n // 20):
            findings.append(
                Finding(
                    kind="stuck",
                    message=(
                        f"{_where(start, stop, time)}: the output is frozen at one value for {stop - start} samples — "
                        f"the sensor or its driver stopped updating; check the wiring and driver, and record again (or leave "
                        f"them out with --exclude {start}:{stop - 1})"
                    ),
                    severity="poor",
                    start=start,
                    stop=stop,
                    fraction=(stop - start) / n,
                )
            )
    return findings


def sample_rate(calibrated: Any, *, time: np.ndarray | None = None) -> list[Finding]:
    """A log too sparse for its motion: consecutive field directions a median
    :data:`STEP_LIMIT_DEG` or more apart, or a timed log below :data:`RATE_LIMIT_HZ`."""
    c = np.asarray(calibrated, dtype=float)
    findings = []
    if time is not None and len(time) > 1:
        steps = np.diff(np.asarray(time, dtype=float))
        positive = steps[steps > 0]
        if positive.size and 1.0 / np.median(positive) < RATE_LIMIT_HZ:
            rate = 1.0 / float(np.median(positive))
            findings.append(
                Finding(
                    kind="sample-rate",
                    message=(
                        f"the log is sampled at {rate:.2g} Hz, below {RATE_LIMIT_HZ:g} Hz: disturbances shorter "
                        "than a few seconds go unseen and the accelerometer and magnetometer may not be "
                        "simultaneous while turning; log faster"
                    ),
                )
            )
    if c.shape[0] > 2:
        unit = c / np.linalg.norm(c, axis=1, keepdims=True)
        cosine = np.clip(np.einsum("ij,ij->i", unit[1:], unit[:-1]), -1.0, 1.0)
        step = float(np.degrees(np.median(np.arccos(cosine))))
        if step > STEP_LIMIT_DEG:
            findings.append(
                Finding(
                    kind="sample-rate",
                    message=(
                        f"consecutive samples are a median {step:.0f}° apart: the log is too sparse for the motion "
                        "(or its rows are not in time order), so disturbances cannot be located in time; "
                        "log faster or turn the sensor more slowly"
                    ),
                )
            )
    return findings


def diagnose(
    calibrated: Any,
    raw: Any,
    *,
    accelerometer: Any = None,
    time: Any = None,
    repeated_share: float | None = None,
    every_row: tuple[Any, Any] | None = None,
) -> tuple[Finding, ...]:
    """Every detector of this module, in order; ``accelerometer`` enables the dip check.
    For a thinned copy of a log, ``repeated_share`` is :func:`repeats`' ``share`` and
    ``every_row`` the calibrated samples and times (or None) of every row, which
    :func:`sample_rate` reads (every k-th row is k times sparser than the log).

    Examples
    --------
    >>> from rumbo.sim import Magnetometer, simulate_recording
    >>> rec = simulate_recording(Magnetometer(noise=0.005), n=2000, attitude="tumble", seed=0)
    >>> diagnose(rec.magnetometer / 23.06, rec.magnetometer, time=rec.time)
    ()
    """
    c = np.asarray(calibrated, dtype=float)
    t = None if time is None else np.asarray(time, dtype=float)
    findings = [
        *magnitude_segments(c, time=t),
        *(dip_segments(c, accelerometer, time=t) if accelerometer is not None else []),
        *saturation(raw),
        *repeats(raw, time=t, share=repeated_share),
        *(sample_rate(c, time=t) if every_row is None else sample_rate(every_row[0], time=every_row[1])),
    ]
    return tuple(findings)
